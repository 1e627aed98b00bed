//! The pictures a run writes, read back: the z = 0 slice PNGs, the movie `impact.gif` and
//! `trajectory.svg`.
//!
//! A coarse impact (12.5 mm meshes, sound speed 300 m/s, 16.83 m/s at 20 deg, 6 ms, a movie
//! frame every millisecond). Checked: the slice at t = 0 shows water below the undisturbed
//! surface and void above it ahead of the sphere, and the sphere's section in the colour
//! map with the area of a disc of radius R at the picture's scale; the margins carry ink
//! (tick labels, axis names, time stamp) and two pictures' time stamps differ; the PNGs
//! decode to the documented size with the shared palette; the GIF decodes with one frame
//! per millisecond of the run, each of the movie's size, the first and the last differing;
//! the SVG names its axes and curves.
use ricochet_solver::cel::output::{MOVIE_PLOT_WIDTH, OutputOptions, SLICE_PLOT_WIDTH};
use ricochet_solver::cel::{CelSimulation, run_with_outputs};
use ricochet_solver::output::raster::{self, BLACK, Canvas, MAP_BASE, MAP_LEVELS, WHITE};
use ricochet_solver::output::slice::{SliceStyle, slice_picture};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::Scenario;

fn coarse() -> Scenario {
    let mut s = Scenario::default();
    s.sphere.mesh_size = 0.0125;
    s.tank.mesh_size = 0.0125;
    s.water.sound_speed = 300.0;
    s.duration = 0.006;
    s.outputs.snapshot_times = vec![0.0, 0.006];
    s.outputs.vtk = false;
    s
}

/// The plot area's pixel of a point (m) in a picture of `style`: the view is 10 R wide from
/// 6 R behind the centre `xc`, 7 R high from 4 R below the surface; margins 112 px left,
/// 44 px top.
fn pixel(style: &SliceStyle, r: f64, xc: f64, x: f64, y: f64) -> (usize, usize) {
    let scale = style.plot_width as f64 / (10.0 * r);
    (
        112 + ((x - (xc - 6.0 * r)) * scale) as usize,
        44 + ((3.0 * r - y) * scale) as usize,
    )
}

fn inked(c: &Canvas, xs: std::ops::Range<usize>, ys: std::ops::Range<usize>) -> usize {
    ys.flat_map(|y| xs.clone().map(move |x| (x, y)))
        .filter(|&(x, y)| c.get(x, y) == BLACK)
        .count()
}

#[test]
fn slice_shows_water_void_and_the_sphere_at_scale() {
    let s = coarse();
    let sim = CelSimulation::from_scenario(&s).unwrap();
    let style = SliceStyle::for_scenario(&s, SLICE_PLOT_WIDTH);
    let img = slice_picture(&sim.slice_scene(), &style);
    assert_eq!((img.width, img.height), style.size());
    assert_eq!(
        style.size(),
        (1136, 640),
        "the documented picture size (docs/guide/running.md)"
    );
    let r = s.sphere.radius;
    let xc = {
        use ricochet_solver::fem::LagrangianBody;
        sim.body().metrics().centre_of_mass[0]
    };
    let (px, py) = pixel(&style, r, xc, xc + 3.0 * r, -2.0 * r);
    assert_eq!(img.get(px, py), raster::water_index(1.0), "water below the surface");
    let (px, py) = pixel(&style, r, xc, xc + 3.0 * r, 2.0 * r);
    assert_eq!(img.get(px, py), raster::water_index(0.0), "void above it");
    // The section at rest: the colour map's zero, and its outline.
    let (xs, ys) = (112..112 + style.plot_width, 44..44 + style.plot_height());
    let section = ys
        .clone()
        .flat_map(|y| xs.clone().map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) == MAP_BASE)
        .count();
    let outline = inked(&img, xs, ys);
    let scale = style.plot_width as f64 / (10.0 * r);
    let disc = std::f64::consts::PI * (r * scale).powi(2);
    let area = (section + outline / 2) as f64;
    assert!(
        (area / disc - 1.0).abs() < 0.08,
        "section {area} px against a disc of {disc} px"
    );
    assert!(img.pixels.iter().all(|&p| p < MAP_BASE + MAP_LEVELS));
    // Ink in the margins: time stamp and title, tick labels, axis names, legend.
    let (w, h) = style.size();
    let right = 112 + style.plot_width;
    assert!(inked(&img, 112..w, 0..40) > 200, "time stamp and title");
    assert!(
        inked(&img, 112..right, 44 + style.plot_height() + 2..h) > 200,
        "x ticks and name"
    );
    assert!(
        inked(&img, 0..110, 44..44 + style.plot_height()) > 200,
        "y ticks and name"
    );
    assert!(inked(&img, right + 2..w, 44..h) > 400, "legend");
    assert_eq!(img.get(w - 1, h - 1), WHITE);
}

#[test]
fn run_writes_slice_pngs_a_movie_and_the_trajectory_plot() {
    let s = coarse();
    let dir = tempfile::tempdir().unwrap();
    let options = OutputOptions {
        dir: dir.path().to_path_buf(),
        movie_interval: Some(0.001),
    };
    let report = run_with_outputs(&s, &RunControl::default(), Some(&options)).unwrap();
    let end = report.report.summary.final_time;
    assert!(end > 0.0059, "the run ended at {end} s");

    // Slice PNGs: the documented size, the palette, and different time stamps.
    let mut pngs: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 2, "{pngs:?}");
    let style = SliceStyle::for_scenario(&s, SLICE_PLOT_WIDTH);
    let mut stamps = Vec::new();
    for p in &pngs {
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let info = reader.info();
        assert_eq!((info.width as usize, info.height as usize), style.size(), "{p:?}");
        assert_eq!(info.color_type, png::ColorType::Indexed);
        assert_eq!(info.palette.as_deref().unwrap(), raster::palette_bytes().as_slice());
        let mut buf = vec![0; reader.output_buffer_size()];
        let frame = reader.next_frame(&mut buf).unwrap();
        let (w, _) = style.size();
        let band: Vec<u8> = buf[..frame.line_size * 40].to_vec();
        assert!(band.iter().filter(|&&p| p == BLACK).count() > 200);
        stamps.push(band[..w * 40].to_vec());
    }
    assert_ne!(
        stamps[0], stamps[1],
        "the time stamps of t = 0 and t = 6 ms are the same picture"
    );

    // The movie: one frame per millisecond from 0 to the end, each of the movie's size.
    let gif_path = dir.path().join("impact.gif");
    assert!(report.files.contains(&gif_path), "{:?}", report.files);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(std::fs::File::open(&gif_path).unwrap()).unwrap();
    let (mw, mh) = SliceStyle::for_scenario(&s, MOVIE_PLOT_WIDTH).size();
    assert_eq!(
        (mw, mh),
        (856, 444),
        "the documented frame size (docs/guide/running.md)"
    );
    assert_eq!((decoder.width() as usize, decoder.height() as usize), (mw, mh));
    assert_eq!(decoder.global_palette().unwrap(), raster::palette_bytes().as_slice());
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((f.width as usize, f.height as usize), (mw, mh));
        assert!(f.delay > 0);
        frames.push(f.buffer.to_vec());
    }
    let expected = 1 + (end / 0.001 + 1e-6).floor() as usize;
    assert_eq!(frames.len(), expected, "frames over {end} s");
    assert_ne!(frames.first(), frames.last());
    // The sphere has struck by the last frame: some elements hold strain energy.
    let last = frames.last().unwrap();
    let movie = SliceStyle::for_scenario(&s, MOVIE_PLOT_WIDTH);
    let loaded = (44..44 + movie.plot_height())
        .flat_map(|y| (112..112 + movie.plot_width).map(move |x| last[y * mw + x]))
        .filter(|&p| p > MAP_BASE && p < MAP_BASE + MAP_LEVELS)
        .count();
    assert!(loaded > 50, "{loaded} px of the section above the colour map's zero");

    // The trajectory plot names its axes and curves.
    let svg = std::fs::read_to_string(dir.path().join("trajectory.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).map(str::trim).collect();
    for label in [
        "time (ms)",
        "height above the surface (mm)",
        "path angle, up positive (deg)",
        "energy ratio (-)",
        "centre height",
        "kinetic",
        "strain",
        "in contact",
    ] {
        assert!(texts.contains(&label), "`{label}` missing from the trajectory plot");
    }
    let lines = doc.descendants().filter(|n| n.has_tag_name("polyline")).count();
    assert!(lines >= 4, "{lines} curves");
}
