//! What a CEL run writes into its output directory:
//!
//! * `summary.json`: the metrics, the scenario as given, stop reason, steps, wall time,
//!   sound speed, solver version, leakage and water-mass error;
//! * `series.csv`: the time series of [`crate::metrics::TimeSeries::to_csv`] (full sphere);
//! * `diagnostics.csv`: the coupling's and the water's books per sample (half model);
//! * at each snapshot time t (ms in the name): `slice_t{t}ms.png`, the z = 0 plane of the
//!   water fraction (white void to blue water, one block of pixels per cell, y up) around
//!   the sphere, whose section is coloured by its strain energy density, with axes in mm,
//!   the time, a scale bar and a legend ([`crate::output::slice`]), as the seed's Figures 6
//!   and 7; and with `outputs.vtk`,
//!   `water_t{t}ms.vtk` (legacy VTK structured points: water fraction, pressure, density,
//!   velocity) and `sphere_t{t}ms.vtu` (VTK XML unstructured grid of the deformed half mesh:
//!   displacement and velocity per node, Cauchy and von Mises stress and strain energy
//!   density per element, [`crate::output::paraview`]), which ParaView opens (apply its
//!   Reflect filter about z for the whole sphere and tank);
//! * with `outputs.vtk`, `sphere.pvd`: the collection of the sphere's files with their
//!   times, which ParaView opens as the impact's animation;
//! * `trajectory.svg`: the centre's height, the path angle and the energy ratios against
//!   time ([`crate::output::plots`]);
//! * with a movie ([`OutputOptions::movie_interval`]), `impact.gif`: the same slice every
//!   interval of simulated time from the start to the end of the run, an animated GIF that
//!   loops ([`MOVIE_PLOT_WIDTH`], [`MOVIE_FRAME_DELAY`]).
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{CelReport, CelSimulation, diagnostics_csv};
use crate::output::paraview::{Collection, write_sphere_vtu};
use crate::output::raster::GifMovie;
use crate::output::slice::{SliceScene, SliceStyle, slice_picture};
use crate::run_types::RunError;
use crate::scenario::Scenario;

fn io_err(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Output {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Width of the plot area of a movie frame (px); the frame is
/// [`SliceStyle::size`] of it, 856 x 444 px.
pub const MOVIE_PLOT_WIDTH: usize = 480;
/// How long each movie frame shows (hundredths of a second).
pub const MOVIE_FRAME_DELAY: u16 = 8;
/// Width of the plot area of a snapshot picture (px).
pub const SLICE_PLOT_WIDTH: usize = 760;

/// Where a run writes its files, and whether it writes a movie.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputOptions {
    /// The output directory (created with its parents).
    pub dir: PathBuf,
    /// Interval of simulated time between the frames of `impact.gif` (s); `None` writes no
    /// movie.
    pub movie_interval: Option<f64>,
}

impl OutputOptions {
    /// Outputs into `dir`, no movie.
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            movie_interval: None,
        }
    }
}

/// The movie being written: the GIF, its style and the time of its next frame.
#[derive(Debug)]
struct Movie {
    gif: GifMovie<BufWriter<File>>,
    path: PathBuf,
    style: SliceStyle,
    interval: f64,
    next: f64,
}

/// Writes the snapshots of a run and its summary files.
#[derive(Debug)]
pub struct SnapshotWriter {
    dir: PathBuf,
    vtk: bool,
    style: SliceStyle,
    sphere_files: Collection,
    movie: Option<Movie>,
    /// Files written so far.
    pub files: Vec<PathBuf>,
}

impl SnapshotWriter {
    /// Creates `dir` (and its parents) for the run of `scenario`.
    pub fn new(dir: &Path, scenario: &Scenario) -> Result<Self, RunError> {
        Self::with_options(&OutputOptions::new(dir), scenario)
    }

    /// Creates the output directory of `options` for the run of `scenario` and, with a movie
    /// interval, starts `impact.gif`.
    pub fn with_options(options: &OutputOptions, scenario: &Scenario) -> Result<Self, RunError> {
        let dir = &options.dir;
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        let movie = match options.movie_interval {
            Some(interval) if !(interval > 0.0 && interval.is_finite()) => {
                return Err(RunError::Output {
                    path: dir.display().to_string(),
                    message: format!("the movie's frame interval must be positive, not {interval} s"),
                });
            }
            Some(interval) => {
                let path = dir.join("impact.gif");
                let style = SliceStyle::for_scenario(scenario, MOVIE_PLOT_WIDTH);
                let (w, h) = style.size();
                let file = File::create(&path).map_err(|e| io_err(&path, e))?;
                let gif = GifMovie::new(BufWriter::new(file), w, h, MOVIE_FRAME_DELAY).map_err(|e| io_err(&path, e))?;
                Some(Movie {
                    gif,
                    path,
                    style,
                    interval,
                    next: 0.0,
                })
            }
            None => None,
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            vtk: scenario.outputs.vtk,
            style: SliceStyle::for_scenario(scenario, SLICE_PLOT_WIDTH),
            sphere_files: Collection::default(),
            movie,
            files: Vec::new(),
        })
    }

    /// Adds the movie's frame when its time has come (a frame at each multiple of the
    /// interval, drawn at the first step at or past it).
    pub fn movie_frame(&mut self, sim: &CelSimulation) -> Result<(), RunError> {
        let Some(m) = self.movie.as_mut() else {
            return Ok(());
        };
        if sim.time() < m.next * (1.0 - 1e-9) {
            return Ok(());
        }
        m.gif
            .push(&slice_picture(&sim.slice_scene(), &m.style))
            .map_err(|e| io_err(&m.path, e))?;
        while m.next <= sim.time() * (1.0 + 1e-9) {
            m.next += m.interval;
        }
        Ok(())
    }

    /// Frames of the movie so far (0 without one).
    pub fn movie_frames(&self) -> usize {
        self.movie.as_ref().map_or(0, |m| m.gif.frames)
    }

    /// Writes the slice picture (and VTK files) of the simulation now.
    pub fn snapshot(&mut self, sim: &CelSimulation) -> Result<(), RunError> {
        let tag = format!("t{:07.3}ms", sim.time() * 1e3);
        let png = self.dir.join(format!("slice_{tag}.png"));
        write_slice_png_styled(sim, &self.style, &png).map_err(|e| io_err(&png, e))?;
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

    /// Writes `summary.json`, `series.csv`, `trajectory.svg`, `diagnostics.csv`, (with VTK
    /// files) `sphere.pvd`, and closes `impact.gif`.
    pub fn finish(&mut self, report: &mut CelReport) -> Result<(), RunError> {
        if let Some(m) = self.movie.take() {
            let mut w = m.gif.finish().map_err(|e| io_err(&m.path, e))?;
            w.flush().map_err(|e| io_err(&m.path, e))?;
            self.files.push(m.path);
        }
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
        let e0 = rep.scenario.effective().initial_kinetic_energy();
        crate::output::plots::write_trajectory_svg(&rep.series, e0, &title, &plot).map_err(|e| io_err(&plot, e))?;
        self.files.push(plot);
        let diag = self.dir.join("diagnostics.csv");
        std::fs::write(&diag, diagnostics_csv(&report.diagnostics)).map_err(|e| io_err(&diag, e))?;
        self.files.push(diag);
        Ok(())
    }
}

impl CelSimulation {
    /// The water and the sphere now, for [`slice_picture`].
    pub fn slice_scene(&self) -> SliceScene<'_> {
        SliceScene {
            water: self.water(),
            body: self.body(),
            radius: self.radius(),
            time: self.time(),
        }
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

/// Writes the z = 0 slice of `sim` now as a PNG ([`crate::output::slice`]) in the default
/// style (its colour map spans the picture's own largest strain energy density).
pub fn write_slice_png(sim: &CelSimulation, path: &Path) -> std::io::Result<()> {
    write_slice_png_styled(sim, &SliceStyle::default(), path)
}

/// Writes the z = 0 slice of `sim` now as a PNG in `style`.
pub fn write_slice_png_styled(sim: &CelSimulation, style: &SliceStyle, path: &Path) -> std::io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    slice_picture(&sim.slice_scene(), style).write_png(&mut w)?;
    w.flush()
}
