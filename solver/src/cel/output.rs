//! What a CEL run writes into its output directory:
//!
//! * `summary.json`: the metrics, the scenario as given, stop reason, steps, wall time,
//!   sound speed, solver version, leakage and water-mass error;
//! * `series.csv`: the time series of [`crate::metrics::TimeSeries::to_csv`] (full sphere);
//! * `diagnostics.csv`: the coupling's and the water's books per sample (half model);
//! * at each snapshot time t (ms in the name): `slice_t{t}ms.png`, the z = 0 plane of the
//!   water fraction (white void to blue water, one block of pixels per cell, y up) around
//!   the sphere with its outline in red, as the seed's Figures 6 and 7; and with `outputs.vtk`,
//!   `water_t{t}ms.vtk` (legacy VTK structured points: water fraction, pressure, density,
//!   velocity) and `sphere_t{t}ms.vtu` (VTK XML unstructured grid of the deformed half mesh:
//!   displacement and velocity per node, Cauchy and von Mises stress and strain energy
//!   density per element, [`crate::output::paraview`]), which ParaView opens (apply its
//!   Reflect filter about z for the whole sphere and tank);
//! * with `outputs.vtk`, `sphere.pvd`: the collection of the sphere's files with their
//!   times, which ParaView opens as the impact's animation;
//! * `trajectory.svg`: the centre's height, the path angle and the energy ratios against
//!   time ([`crate::output::plots`]).
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::{CelReport, CelSimulation, diagnostics_csv};
use crate::fem::LagrangianBody;
use crate::output::paraview::{Collection, write_sphere_vtu};
use crate::run::RunError;
use crate::scenario::Scenario;

fn io_err(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Output {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes the snapshots of a run and its summary files.
#[derive(Debug)]
pub struct SnapshotWriter {
    dir: PathBuf,
    vtk: bool,
    sphere_files: Collection,
    /// Files written so far.
    pub files: Vec<PathBuf>,
}

impl SnapshotWriter {
    /// Creates `dir` (and its parents) for the run of `scenario`.
    pub fn new(dir: &Path, scenario: &Scenario) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            vtk: scenario.outputs.vtk,
            sphere_files: Collection::default(),
            files: Vec::new(),
        })
    }

    /// Writes the slice picture (and VTK files) of the simulation now.
    pub fn snapshot(&mut self, sim: &CelSimulation) -> Result<(), RunError> {
        let tag = format!("t{:07.3}ms", sim.time() * 1e3);
        let png = self.dir.join(format!("slice_{tag}.png"));
        write_slice_png(sim, &png).map_err(|e| io_err(&png, e))?;
        self.files.push(png);
        if self.vtk {
            let water = self.dir.join(format!("water_{tag}.vtk"));
            sim.water().write_vtk_file(&water).map_err(|e| io_err(&water, e))?;
            self.files.push(water);
            let name = format!("sphere_{tag}.vtu");
            let sphere = self.dir.join(&name);
            write_sphere_vtu(sim.body(), sim.time(), &sphere).map_err(|e| io_err(&sphere, e))?;
            self.files.push(sphere);
            self.sphere_files.push(sim.time(), name);
        }
        Ok(())
    }

    /// Writes `summary.json`, `series.csv`, `diagnostics.csv` and (with VTK files)
    /// `sphere.pvd`.
    pub fn finish(&mut self, report: &mut CelReport) -> Result<(), RunError> {
        if !self.sphere_files.entries.is_empty() {
            let pvd = self.dir.join("sphere.pvd");
            self.sphere_files.write(&pvd).map_err(|e| io_err(&pvd, e))?;
            self.files.push(pvd);
        }
        let summary = self.dir.join("summary.json");
        let text = serde_json::to_string_pretty(&summary_value(report)).map_err(|e| io_err(&summary, e))?;
        std::fs::write(&summary, text).map_err(|e| io_err(&summary, e))?;
        self.files.push(summary);
        let series = self.dir.join("series.csv");
        std::fs::write(&series, report.report.series.to_csv()).map_err(|e| io_err(&series, e))?;
        self.files.push(series);
        let plot = self.dir.join("trajectory.svg");
        let rep = &report.report;
        let title = format!(
            "V0 = {} m/s, beta = {} deg: {}",
            rep.scenario.impact.v0,
            rep.scenario.impact.beta,
            rep.summary.outcome.name()
        );
        crate::output::plots::write_trajectory_svg(&rep.series, &title, &plot).map_err(|e| io_err(&plot, e))?;
        self.files.push(plot);
        let diag = self.dir.join("diagnostics.csv");
        std::fs::write(&diag, diagnostics_csv(&report.diagnostics)).map_err(|e| io_err(&diag, e))?;
        self.files.push(diag);
        Ok(())
    }
}

/// The summary of a CEL run as JSON (everything but the series).
pub fn summary_value(r: &CelReport) -> serde_json::Value {
    let rep = &r.report;
    serde_json::json!({
        "model": rep.model,
        "summary": rep.summary,
        "stop_reason": rep.stop_reason,
        "steps": rep.steps,
        "wall_time": rep.wall_time,
        "sound_speed": rep.sound_speed,
        "solver_version": rep.solver_version,
        "max_leakage_ratio": r.max_leakage_ratio,
        "mass_error": r.mass_error,
        "scenario": rep.scenario,
    })
}

/// Picture of the z = 0 plane: water fraction, sphere outline (module docs). The picture
/// frames the sphere: from 6 R behind its centre to 4 R ahead, 4 R below the surface to
/// 3 R above it (clipped to the tank), about 800 pixels wide.
pub fn write_slice_png(sim: &CelSimulation, path: &Path) -> std::io::Result<()> {
    let water = sim.water();
    let g = *water.grid();
    let r = sim.radius();
    let centre = sim.body().metrics().centre_of_mass;
    let cell = |x: f64, a: usize| (((x - g.origin[a]) / g.h).floor().max(0.0) as usize).min(g.n[a]);
    let (i0, i1) = (
        cell(centre[0] - 6.0 * r, 0),
        cell(centre[0] + 4.0 * r, 0).max(cell(centre[0] - 6.0 * r, 0) + 1),
    );
    let (j0, j1) = (cell(-4.0 * r, 1), cell(3.0 * r, 1).max(cell(-4.0 * r, 1) + 1));
    let (i1, j1) = (i1.min(g.n[0]), j1.min(g.n[1]));
    let (nx, ny) = (i1 - i0, j1 - j0);
    let scale = (800 / nx.max(1)).clamp(1, 32);
    let (w, h) = (nx * scale, ny * scale);
    let slice = water.water_fraction_slice(0);
    let mut img = vec![255u8; w * h * 3];
    for j in 0..ny {
        for i in 0..nx {
            let f = slice[(i0 + i) + g.n[0] * (j0 + j)].clamp(0.0, 1.0);
            let rgb = [
                (255.0 - f * (255.0 - 30.0)) as u8,
                (255.0 - f * (255.0 - 90.0)) as u8,
                (255.0 - f * (255.0 - 200.0)) as u8,
            ];
            for py in 0..scale {
                let row = h - 1 - (j * scale + py);
                for px in 0..scale {
                    let o = 3 * (row * w + i * scale + px);
                    img[o..o + 3].copy_from_slice(&rgb);
                }
            }
        }
    }
    // Sphere outline: the surface face edges lying on z = 0.
    let body = sim.body();
    let mesh = body.mesh();
    let pos = body.positions();
    let mut on_plane = vec![false; mesh.node_count()];
    for &a in &mesh.symmetry_nodes {
        on_plane[a] = true;
    }
    let x0 = g.origin[0] + i0 as f64 * g.h;
    let y0 = g.origin[1] + j0 as f64 * g.h;
    let to_px = |a: usize| -> (f64, f64) {
        let x = (pos.x[a] - x0) / g.h * scale as f64;
        let y = h as f64 - (pos.y[a] - y0) / g.h * scale as f64;
        (x, y)
    };
    for f in &mesh.surface_faces {
        for e in 0..4 {
            let (a, b) = (f[e], f[(e + 1) % 4]);
            if on_plane[a] && on_plane[b] {
                draw_line(&mut img, w, h, to_px(a), to_px(b), [220, 20, 20]);
            }
        }
    }
    let file = File::create(path)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer.write_image_data(&img).map_err(std::io::Error::other)?;
    Ok(())
}

/// A 2-pixel line from `p` to `q` (pixel coordinates).
fn draw_line(img: &mut [u8], w: usize, h: usize, p: (f64, f64), q: (f64, f64), rgb: [u8; 3]) {
    let len = (q.0 - p.0).hypot(q.1 - p.1);
    let steps = (2.0 * len).ceil().max(1.0) as usize;
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let x = p.0 + t * (q.0 - p.0);
        let y = p.1 + t * (q.1 - p.1);
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (xi, yi) = ((x + dx - 0.5).floor(), (y + dy - 0.5).floor());
            if xi >= 0.0 && yi >= 0.0 && (xi as usize) < w && (yi as usize) < h {
                let o = 3 * (yi as usize * w + xi as usize);
                img[o..o + 3].copy_from_slice(&rgb);
            }
        }
    }
}
