//! The z = 0 plane of a CEL run as a picture, like the seed paper's Figures 6 and 7: the
//! water fraction (white void to blue water, one block of pixels per cell), grey outside
//! the tank, the sphere's section (the faces of the half mesh on the symmetry plane)
//! coloured by its elements' strain energy density, with its outline in black; axes in mm
//! (x along the tank, y the height above the undisturbed surface), the simulated time, a
//! title, a scale bar and a legend with the colour bar.
//!
//! The view follows the sphere: from 6 R behind its centre to 4 R ahead, from 4 R below the
//! undisturbed surface to 3 R above it, so every picture of a run has the same size and
//! scale ([`SliceStyle::size`]) and the pictures make an animation
//! ([`crate::output::raster::GifMovie`]).
use super::raster::{self, BLACK, Canvas, DARK_GREY, OUTSIDE, RIGID, WHITE, char_width};
use crate::fem::{Body, LagrangianBody};
use crate::fluid::Fluid;
use crate::mesh::HEX_FACES;
use crate::scenario::Scenario;

/// Left margin (px): the y tick labels and the y axis's name.
const LEFT: usize = 112;
/// Top margin (px): the time stamp and the title.
const TOP: usize = 44;
/// Bottom margin (px): the x tick labels and the x axis's name.
const BOTTOM: usize = 64;
/// Width of the legend panel right of the plot (px).
const LEGEND: usize = 264;
/// Text scale (each font pixel is TEXT x TEXT pixels: 16 px characters).
const TEXT: usize = 2;
/// The view, in sphere radii: behind, ahead of the centre, below and above the surface.
const VIEW: [f64; 4] = [6.0, 4.0, 4.0, 3.0];

/// How a slice is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceStyle {
    /// Width of the plot area (px); its height is 7/10 of it (the view is 10 R x 7 R).
    pub plot_width: usize,
    /// The line after the time stamp, e.g. the impact's speed and angle.
    pub title: String,
    /// Strain energy density at the top of the colour map (J/m^3); `None` takes the
    /// largest of the picture's elements (then pictures of one run are not comparable).
    pub energy_scale: Option<f64>,
}

impl Default for SliceStyle {
    fn default() -> Self {
        Self {
            plot_width: 760,
            title: "z = 0".into(),
            energy_scale: None,
        }
    }
}

impl SliceStyle {
    /// The style of a run's pictures: the title names the speed and angle, and the colour
    /// map spans 0 to a tenth of the impact's kinetic energy per volume of sphere,
    /// rho_s V0^2 / 20 (J/m^3), the same for every picture of the run.
    pub fn for_scenario(s: &Scenario, plot_width: usize) -> Self {
        let v0 = s.impact.v0;
        Self {
            plot_width,
            title: format!("V0 = {v0} m/s, \u{3b2} = {}\u{b0}, z = 0", s.impact.beta),
            energy_scale: Some(0.05 * s.sphere.density * v0 * v0),
        }
    }

    /// Height of the plot area (px).
    pub fn plot_height(&self) -> usize {
        (self.plot_width as f64 * (VIEW[2] + VIEW[3]) / (VIEW[0] + VIEW[1])).round() as usize
    }

    /// Size of the whole picture (px): width, height.
    pub fn size(&self) -> (usize, usize) {
        (
            LEFT + self.plot_width + LEGEND,
            (TOP + self.plot_height() + BOTTOM).max(TOP + 400),
        )
    }
}

/// A "nice" step (1, 2 or 5 times a power of ten) near `span / target`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = (span / target).max(f64::MIN_POSITIVE);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    k * p
}

fn tick_label(v: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{:.0}", v)
    } else {
        let digits = (-step.log10().floor()) as usize;
        format!("{v:.digits$}")
    }
}

/// The strain energy density of each element (J/m^3: stored energy over reference
/// volume); zero for a rigid sphere.
pub fn strain_energy_density(body: &Body) -> Vec<f64> {
    match body {
        Body::Rigid(_) => vec![0.0; body.mesh().element_count()],
        Body::Deformable(solid) => (0..body.mesh().element_count())
            .map(|e| solid.element_stored_energy(e) / solid.geometry().volume[e])
            .collect(),
    }
}

/// The faces of the mesh on the symmetry plane z = 0, each with its element.
fn plane_faces(body: &Body) -> Vec<(usize, [usize; 4])> {
    let mesh = body.mesh();
    let mut on_plane = vec![false; mesh.node_count()];
    for &a in &mesh.symmetry_nodes {
        on_plane[a] = true;
    }
    let mut out = Vec::new();
    for (e, conn) in mesh.elements.iter().enumerate() {
        for face in HEX_FACES {
            let f = [conn[face[0]], conn[face[1]], conn[face[2]], conn[face[3]]];
            if f.iter().all(|&a| on_plane[a]) {
                out.push((e, f));
            }
        }
    }
    out
}

/// What a slice shows: the water and the sphere of a CEL simulation at one time.
#[derive(Debug, Clone, Copy)]
pub struct SliceScene<'a> {
    /// The water.
    pub water: &'a Fluid,
    /// The sphere (the half model).
    pub body: &'a Body,
    /// Radius of the undeformed sphere (m): the view's unit.
    pub radius: f64,
    /// Simulated time (s), for the time stamp.
    pub time: f64,
}

/// Draws the z = 0 slice of `scene` (module docs).
pub fn slice_picture(scene: &SliceScene<'_>, style: &SliceStyle) -> Canvas {
    let (width, height) = style.size();
    let (pw, ph) = (style.plot_width, style.plot_height());
    let mut img = Canvas::new(width, height, WHITE);
    let water = scene.water;
    let g = *water.grid();
    let r = scene.radius;
    let centre = scene.body.metrics().centre_of_mass;
    // The view (m) and the pixel scale.
    let (x0, x1) = (centre[0] - VIEW[0] * r, centre[0] + VIEW[1] * r);
    let (y0, y1) = (-VIEW[2] * r, VIEW[3] * r);
    let px_per_m = pw as f64 / (x1 - x0);
    let to_px = |x: f64, y: f64| -> (f64, f64) { ((x - x0) * px_per_m, (y1 - y) * px_per_m) };

    // Water: nearest cell per pixel.
    let mut plot = Canvas::new(pw, ph, WHITE);
    let slice = water.water_fraction_slice(0);
    for py in 0..ph {
        let y = y1 - (py as f64 + 0.5) / px_per_m;
        let j = ((y - g.origin[1]) / g.h).floor();
        for px in 0..pw {
            let x = x0 + (px as f64 + 0.5) / px_per_m;
            let i = ((x - g.origin[0]) / g.h).floor();
            let colour = if i < 0.0 || j < 0.0 || i >= g.n[0] as f64 || j >= g.n[1] as f64 {
                OUTSIDE
            } else {
                raster::water_index(slice[i as usize + g.n[0] * j as usize])
            };
            plot.pixels[py * pw + px] = colour;
        }
    }

    // The sphere's section, coloured by the strain energy density, and its outline.
    let body = scene.body;
    let pos = body.positions();
    let rigid = matches!(body, Body::Rigid(_));
    let sed = strain_energy_density(body);
    let top = style
        .energy_scale
        .unwrap_or_else(|| sed.iter().copied().fold(0.0, f64::max))
        .max(f64::MIN_POSITIVE);
    let faces = plane_faces(body);
    for (e, f) in &faces {
        let q = f.map(|a| to_px(pos.x[a], pos.y[a]));
        let colour = if rigid { RIGID } else { raster::map_index(sed[*e] / top) };
        plot.fill_quad(q, colour);
    }
    let mesh = body.mesh();
    let mut on_plane = vec![false; mesh.node_count()];
    for &a in &mesh.symmetry_nodes {
        on_plane[a] = true;
    }
    for f in mesh.surface_faces.iter().chain(&mesh.cavity_faces) {
        for k in 0..4 {
            let (a, b) = (f[k], f[(k + 1) % 4]);
            if on_plane[a] && on_plane[b] {
                plot.line(to_px(pos.x[a], pos.y[a]), to_px(pos.x[b], pos.y[b]), 2, BLACK);
            }
        }
    }
    for py in 0..ph {
        let row = (TOP + py) * width + LEFT;
        img.pixels[row..row + pw].copy_from_slice(&plot.pixels[py * pw..(py + 1) * pw]);
    }

    // Frame, ticks and axis names (mm).
    let (l, t) = (LEFT as i64, TOP as i64);
    let (rgt, bot) = (l + pw as i64 - 1, t + ph as i64 - 1);
    img.rect(l - 1, t - 1, rgt + 1, bot + 1, BLACK);
    let cw = char_width(TEXT) as i64;
    let step = nice_step((x1 - x0) * 1e3, 6.0);
    let mut v = (x0 * 1e3 / step).ceil() * step;
    while v <= x1 * 1e3 {
        let px = l + ((v * 1e-3 - x0) * px_per_m).round() as i64;
        img.fill_rect(px, bot + 1, px + 2, bot + 8, BLACK);
        let label = tick_label(v, step);
        img.text(px - cw * label.len() as i64 / 2, bot + 12, &label, TEXT, BLACK);
        v += step;
    }
    let name = "x (mm)";
    img.text(
        l + pw as i64 / 2 - cw * name.len() as i64 / 2,
        bot + 36,
        name,
        TEXT,
        BLACK,
    );
    let step = nice_step((y1 - y0) * 1e3, 5.0);
    let mut v = (y0 * 1e3 / step).ceil() * step;
    while v <= y1 * 1e3 + 1e-9 {
        let py = t + ((y1 - v * 1e-3) * px_per_m).round() as i64;
        img.fill_rect(l - 8, py, l - 1, py + 2, BLACK);
        let label = tick_label(v, step);
        img.text(l - 12 - cw * label.len() as i64, py - cw / 2, &label, TEXT, BLACK);
        v += step;
    }
    let name = "y (mm)";
    img.text_up(8, t + ph as i64 / 2 + cw * name.len() as i64 / 2, name, TEXT, BLACK);

    // Time stamp and title.
    let stamp = format!("t = {:.2} ms", scene.time * 1e3);
    let w = img.text(l, 14, &stamp, TEXT, BLACK);
    img.text(l + w as i64 + 2 * cw, 14, &style.title, TEXT, DARK_GREY);

    // Legend: swatches, the colour bar, the scale bar.
    let lx = rgt + 24;
    let mut ly = t;
    let swatch = |img: &mut Canvas, ly: i64, colour: u8, label: &str| {
        img.fill_rect(lx, ly, lx + 28, ly + 16, colour);
        img.rect(lx, ly, lx + 27, ly + 15, BLACK);
        img.text(lx + 38, ly, label, TEXT, BLACK);
    };
    swatch(&mut img, ly, raster::water_index(1.0), "water");
    ly += 26;
    swatch(&mut img, ly, WHITE, "void");
    ly += 26;
    swatch(&mut img, ly, OUTSIDE, "no tank");
    ly += 26;
    if rigid {
        swatch(&mut img, ly, RIGID, "sphere");
        ly += 20;
        img.text(lx + 38, ly, "(rigid)", TEXT, DARK_GREY);
        ly += 36;
    } else {
        swatch(&mut img, ly, raster::map_index(0.5), "sphere:");
        ly += 26;
        img.text(lx, ly, "strain energy", TEXT, BLACK);
        ly += 20;
        img.text(lx, ly, "density kJ/m^3", TEXT, BLACK);
        ly += 28;
        let bar = (height as i64 - ly - 90).clamp(60, 180);
        for k in 0..bar {
            let s = 1.0 - k as f64 / (bar - 1) as f64;
            img.fill_rect(lx, ly + k, lx + 28, ly + k + 1, raster::map_index(s));
        }
        img.rect(lx, ly, lx + 27, ly + bar - 1, BLACK);
        let over = style.energy_scale.is_some();
        let top_label = format!("{}{:.3}", if over { ">=" } else { "" }, top * 1e-3);
        img.text(lx + 38, ly, &top_label, TEXT, BLACK);
        img.text(
            lx + 38,
            ly + bar / 2 - 8,
            &format!("{:.3}", 0.5 * top * 1e-3),
            TEXT,
            BLACK,
        );
        img.text(lx + 38, ly + bar - 16, "0", TEXT, BLACK);
        ly += bar + 24;
    }
    // Scale bar: the largest of 1, 2, 5 x 10^k mm that fits in 200 px.
    let mm_px = px_per_m * 1e-3;
    let mut bar_mm = nice_step(200.0 / mm_px, 1.0);
    if bar_mm * mm_px > 200.0 {
        bar_mm = nice_step(bar_mm / 2.0, 1.0);
    }
    let len = (bar_mm * mm_px).round() as i64;
    img.fill_rect(lx, ly + 6, lx + len, ly + 10, BLACK);
    img.fill_rect(lx, ly, lx + 2, ly + 16, BLACK);
    img.fill_rect(lx + len - 2, ly, lx + len, ly + 16, BLACK);
    img.text(lx, ly + 22, &format!("{} mm", tick_label(bar_mm, bar_mm)), TEXT, BLACK);
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_and_labels() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * b;
        assert!(close(nice_step(254.0, 6.0), 50.0));
        assert!(close(nice_step(177.8, 5.0), 50.0));
        assert!(close(nice_step(12.0, 6.0), 2.0));
        assert!(close(nice_step(0.8, 6.0), 0.1));
        assert_eq!(tick_label(-40.0, 20.0), "-40");
        assert_eq!(tick_label(0.4, 0.2), "0.4");
    }
}
