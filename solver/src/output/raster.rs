//! A small indexed-colour canvas for the slice pictures and the impact's animation: filled
//! rectangles, lines, convex quads and text in an 8 x 8 pixel font (`font8x8`, scaled by an
//! integer), over one fixed palette of 256 colours ([`palette`]). One palette for every
//! picture lets a PNG store one byte per pixel and every GIF frame share the global colour
//! table, with no colour quantisation.
use std::io::Write;

use font8x8::{BASIC_FONTS, GREEK_FONTS, LATIN_FONTS, UnicodeFonts};

/// Palette index of white (the void, the background).
pub const WHITE: u8 = 0;
/// Palette index of black (text, axes, the sphere's outline).
pub const BLACK: u8 = 1;
/// Palette index of the mid grey drawn outside the water tank.
pub const OUTSIDE: u8 = 2;
/// Palette index of the light grey of a rigid sphere's section.
pub const RIGID: u8 = 3;
/// Palette index of the dark grey of tick marks and secondary text.
pub const DARK_GREY: u8 = 4;
/// First of the [`WATER_LEVELS`] palette entries blending white (void, water fraction 0) to
/// blue (water, fraction 1).
pub const WATER_BASE: u8 = 8;
/// Number of water-fraction levels.
pub const WATER_LEVELS: u8 = 64;
/// First of the [`MAP_LEVELS`] entries of the colour map of a field on the sphere (pale
/// yellow for 0 through orange and red to dark red for the top of the scale).
pub const MAP_BASE: u8 = 80;
/// Number of colour-map levels.
pub const MAP_LEVELS: u8 = 128;
// The ranges fit the palette and do not overlap.
const _: () = assert!(WATER_BASE as usize + WATER_LEVELS as usize <= MAP_BASE as usize);
const _: () = assert!(MAP_BASE as usize + MAP_LEVELS as usize <= 256);

/// Water at fraction 1.
const WATER_RGB: [u8; 3] = [30, 90, 200];
/// Colour-map anchors, evenly spaced from 0 to 1.
const MAP_ANCHORS: [[u8; 3]; 5] = [
    [255, 255, 204],
    [254, 217, 118],
    [253, 141, 60],
    [227, 26, 28],
    [128, 0, 38],
];

fn lerp(a: [u8; 3], b: [u8; 3], t: f64) -> [u8; 3] {
    let c = |i: usize| (a[i] as f64 + t * (b[i] as f64 - a[i] as f64)).round() as u8;
    [c(0), c(1), c(2)]
}

/// The 256 colours (RGB) every canvas indexes.
pub fn palette() -> Vec<[u8; 3]> {
    let mut p = vec![[255u8, 255, 255]; 256];
    p[BLACK as usize] = [0, 0, 0];
    p[OUTSIDE as usize] = [150, 150, 150];
    p[RIGID as usize] = [215, 215, 215];
    p[DARK_GREY as usize] = [80, 80, 80];
    for k in 0..WATER_LEVELS {
        let f = k as f64 / (WATER_LEVELS - 1) as f64;
        p[(WATER_BASE + k) as usize] = lerp([255, 255, 255], WATER_RGB, f);
    }
    for k in 0..MAP_LEVELS {
        let s = k as f64 / (MAP_LEVELS - 1) as f64 * (MAP_ANCHORS.len() - 1) as f64;
        let i = (s.floor() as usize).min(MAP_ANCHORS.len() - 2);
        p[(MAP_BASE + k) as usize] = lerp(MAP_ANCHORS[i], MAP_ANCHORS[i + 1], s - i as f64);
    }
    p
}

/// The palette as the flat `r, g, b, r, g, b, ...` bytes PNG and GIF encoders take.
pub fn palette_bytes() -> Vec<u8> {
    palette().into_iter().flatten().collect()
}

/// Palette index of water fraction `f` (clamped to [0, 1]).
pub fn water_index(f: f64) -> u8 {
    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
    WATER_BASE + (f * (WATER_LEVELS - 1) as f64).round() as u8
}

/// Palette index of the colour map at `s` in [0, 1] (clamped; NaN reads 0).
pub fn map_index(s: f64) -> u8 {
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.0 };
    MAP_BASE + (s * (MAP_LEVELS - 1) as f64).round() as u8
}

/// Width (px) of one character of text at `scale`.
pub const fn char_width(scale: usize) -> usize {
    8 * scale
}

/// The glyph of `c`: basic Latin, Latin-1 (for the degree sign) or Greek (for beta); a
/// character none of them has draws as `?`.
fn glyph(c: char) -> [u8; 8] {
    BASIC_FONTS
        .get(c)
        .or_else(|| LATIN_FONTS.get(c))
        .or_else(|| GREEK_FONTS.get(c))
        .or_else(|| BASIC_FONTS.get('?'))
        .unwrap_or([0; 8])
}

/// A picture of `width` x `height` pixels, row 0 at the top, each pixel an index into
/// [`palette`].
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Palette indices, row by row from the top.
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `colour`.
    pub fn new(width: usize, height: usize, colour: u8) -> Self {
        Self {
            width,
            height,
            pixels: vec![colour; width * height],
        }
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.pixels[y * self.width + x]
    }

    /// Sets the pixel at (`x`, `y`) when it is on the canvas.
    pub fn set(&mut self, x: i64, y: i64, colour: u8) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = colour;
        }
    }

    /// Fills the rectangle of columns `x0..x1`, rows `y0..y1` (clipped to the canvas).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: u8) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.pixels[y as usize * self.width + x as usize] = colour;
            }
        }
    }

    /// The outline of the rectangle of columns `x0..=x1`, rows `y0..=y1`, one pixel wide.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: u8) {
        self.fill_rect(x0, y0, x1 + 1, y0 + 1, colour);
        self.fill_rect(x0, y1, x1 + 1, y1 + 1, colour);
        self.fill_rect(x0, y0, x0 + 1, y1 + 1, colour);
        self.fill_rect(x1, y0, x1 + 1, y1 + 1, colour);
    }

    /// A line `width` pixels wide from `p` to `q` (pixel coordinates, fractional).
    pub fn line(&mut self, p: (f64, f64), q: (f64, f64), width: usize, colour: u8) {
        let len = (q.0 - p.0).hypot(q.1 - p.1);
        let steps = (2.0 * len).ceil().max(1.0) as usize;
        let half = (width as f64 - 1.0) / 2.0;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let x = p.0 + t * (q.0 - p.0) - half;
            let y = p.1 + t * (q.1 - p.1) - half;
            for dy in 0..width {
                for dx in 0..width {
                    self.set((x + dx as f64).floor() as i64, (y + dy as f64).floor() as i64, colour);
                }
            }
        }
    }

    /// Fills the quadrilateral `q` (pixel coordinates, either orientation) as two triangles
    /// (0, 1, 2) and (0, 2, 3): every pixel whose centre lies inside.
    pub fn fill_quad(&mut self, q: [(f64, f64); 4], colour: u8) {
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let x0 = tri.iter().map(|p| p.0).fold(f64::INFINITY, f64::min).floor().max(0.0) as i64;
            let x1 = tri.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max).ceil() as i64;
            let y0 = tri.iter().map(|p| p.1).fold(f64::INFINITY, f64::min).floor().max(0.0) as i64;
            let y1 = tri.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max).ceil() as i64;
            let edge =
                |a: (f64, f64), b: (f64, f64), p: (f64, f64)| (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
            for y in y0..=y1.min(self.height as i64 - 1) {
                for x in x0..=x1.min(self.width as i64 - 1) {
                    let p = (x as f64 + 0.5, y as f64 + 0.5);
                    let e = [
                        edge(tri[0], tri[1], p),
                        edge(tri[1], tri[2], p),
                        edge(tri[2], tri[0], p),
                    ];
                    if e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0) {
                        self.set(x, y, colour);
                    }
                }
            }
        }
    }

    /// Writes `text` with its top-left corner at (`x`, `y`), each font pixel `scale` x
    /// `scale` pixels; returns the width drawn (px).
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, colour: u8) -> usize {
        let s = scale as i64;
        for (n, c) in text.chars().enumerate() {
            let g = glyph(c);
            let cx = x + (n * char_width(scale)) as i64;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        self.fill_rect(
                            cx + col * s,
                            y + row as i64 * s,
                            cx + (col + 1) * s,
                            y + (row as i64 + 1) * s,
                            colour,
                        );
                    }
                }
            }
        }
        text.chars().count() * char_width(scale)
    }

    /// Writes `text` turned a quarter left (reading upwards), its first character's
    /// bottom-left corner at (`x`, `y`).
    pub fn text_up(&mut self, x: i64, y: i64, text: &str, scale: usize, colour: u8) {
        let s = scale as i64;
        for (n, c) in text.chars().enumerate() {
            let g = glyph(c);
            let cy = y - (n * char_width(scale)) as i64;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        // Font (col, row) -> canvas (x + row, y - col): a left turn.
                        let px = x + row as i64 * s;
                        let py = cy - (col + 1) * s;
                        self.fill_rect(px, py, px + s, py + s, colour);
                    }
                }
            }
        }
    }

    /// Writes the canvas as an indexed-colour PNG with [`palette`].
    pub fn write_png(&self, w: impl Write) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette_bytes());
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer.write_image_data(&self.pixels).map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }
}

/// An animated GIF written frame by frame (every frame the same size, the global palette
/// [`palette`], looping forever).
pub struct GifMovie<W: Write> {
    encoder: gif::Encoder<W>,
    width: usize,
    height: usize,
    delay: u16,
    /// Frames written so far.
    pub frames: usize,
}

impl<W: Write> std::fmt::Debug for GifMovie<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifMovie")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("delay", &self.delay)
            .field("frames", &self.frames)
            .finish()
    }
}

impl<W: Write> GifMovie<W> {
    /// Starts a movie of `width` x `height` frames, each shown `delay` hundredths of a second.
    pub fn new(w: W, width: usize, height: usize, delay: u16) -> std::io::Result<Self> {
        let (gw, gh) = (dim(width)?, dim(height)?);
        let mut encoder = gif::Encoder::new(w, gw, gh, &palette_bytes()).map_err(std::io::Error::other)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        Ok(Self {
            encoder,
            width,
            height,
            delay,
            frames: 0,
        })
    }

    /// Appends `canvas` as the next frame; it must have the movie's size.
    pub fn push(&mut self, canvas: &Canvas) -> std::io::Result<()> {
        if canvas.width != self.width || canvas.height != self.height {
            return Err(std::io::Error::other(format!(
                "a {} x {} frame in a {} x {} movie",
                canvas.width, canvas.height, self.width, self.height
            )));
        }
        let frame = gif::Frame {
            width: dim(self.width)?,
            height: dim(self.height)?,
            delay: self.delay,
            buffer: std::borrow::Cow::Borrowed(&canvas.pixels),
            ..gif::Frame::default()
        };
        self.encoder.write_frame(&frame).map_err(std::io::Error::other)?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the GIF trailer and returns the writer.
    pub fn finish(self) -> std::io::Result<W> {
        self.encoder.into_inner()
    }
}

fn dim(n: usize) -> std::io::Result<u16> {
    u16::try_from(n).map_err(|_| std::io::Error::other(format!("{n} px is too large for a GIF")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_has_distinct_water_and_map_ends() {
        let p = palette();
        assert_eq!(p.len(), 256);
        assert_eq!(p[water_index(0.0) as usize], [255, 255, 255]);
        assert_eq!(p[water_index(1.0) as usize], WATER_RGB);
        assert_eq!(p[map_index(0.0) as usize], MAP_ANCHORS[0]);
        assert_eq!(p[map_index(1.0) as usize], MAP_ANCHORS[4]);
        assert_eq!(map_index(f64::NAN), MAP_BASE);
    }

    #[test]
    fn text_draws_inside_its_box_and_quads_fill() {
        let mut c = Canvas::new(100, 40, WHITE);
        let w = c.text(2, 3, "t = 1", 2, BLACK);
        assert_eq!(w, 5 * 16);
        let inked: Vec<(usize, usize)> = (0..40)
            .flat_map(|y| (0..100).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == BLACK)
            .collect();
        assert!(inked.len() > 20);
        assert!(inked.iter().all(|&(x, y)| (2..82).contains(&x) && (3..19).contains(&y)));
        let mut q = Canvas::new(20, 20, WHITE);
        q.fill_quad([(2.0, 2.0), (12.0, 2.0), (12.0, 12.0), (2.0, 12.0)], 9);
        assert_eq!(q.pixels.iter().filter(|&&p| p == 9).count(), 100);
        let mut up = Canvas::new(20, 60, WHITE);
        up.text_up(2, 50, "ab", 1, BLACK);
        let rows: Vec<usize> = (0..60).filter(|&y| (0..20).any(|x| up.get(x, y) == BLACK)).collect();
        assert!(*rows.first().unwrap() >= 34 && *rows.last().unwrap() < 50, "{rows:?}");
    }
}
