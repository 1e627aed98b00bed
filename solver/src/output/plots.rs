//! The run at a glance: one SVG with the centre's height, the path angle and the energy
//! ratios against time, from a run's time series.
use std::path::Path;

use plotters::prelude::*;

use crate::metrics::TimeSeries;

const HEIGHT: RGBColor = RGBColor(31, 119, 180);
const ANGLE: RGBColor = RGBColor(214, 39, 40);
const KINETIC: RGBColor = RGBColor(44, 160, 44);
const STRAIN: RGBColor = RGBColor(148, 103, 189);
const CONTACT: RGBColor = RGBColor(200, 220, 240);

/// A panel: caption, y-axis label, and its curves (legend name, colour, values).
type Panel<'a> = (&'a str, &'a str, Vec<(&'a str, RGBColor, &'a Vec<f64>)>);

/// The spans of time (ms) the sphere touches the water.
fn contact_spans(series: &TimeSeries) -> Vec<(f64, f64)> {
    let mut spans = Vec::new();
    let mut start = None;
    for i in 0..series.len() {
        let t = series.time[i] * 1e3;
        match (series.contact[i] != 0, start) {
            (true, None) => start = Some(t),
            (false, Some(t0)) => {
                spans.push((t0, t));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(t0), Some(&t1)) = (start, series.time.last()) {
        spans.push((t0, t1 * 1e3));
    }
    spans
}

/// The axis range of `values` (finite ones) with `pad` of the span either side. A span
/// that is nearly nothing against the values' size widens to a millionth of that size (at
/// least 1e-9), so the axis always has room for its ticks.
fn range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-6 * lo.abs().max(hi.abs())).max(1e-9);
    (lo - pad * span, hi + pad * span)
}

/// Writes the plot of `series` to `path` (SVG, 900 x 900 px): (a) the centre's height above
/// the undisturbed surface (mm), (b) the path angle atan2(v_y, v_x) of the centre (deg, up
/// positive), (c) the kinetic and strain energies over the initial kinetic energy
/// `initial_kinetic_energy` (J, the scenario's 1/2 m V0^2: the first sample of a run need
/// not carry it); time in ms, the spans in contact with the water shaded.
pub fn write_trajectory_svg(
    series: &TimeSeries,
    initial_kinetic_energy: f64,
    title: &str,
    path: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    if series.is_empty() {
        return Err("an empty series has nothing to plot".into());
    }
    if !(initial_kinetic_energy.is_finite() && initial_kinetic_energy > 0.0) {
        return Err(format!("the initial kinetic energy must be positive, not {initial_kinetic_energy} J").into());
    }
    let root = SVGBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 20))?;
    let panels = root.split_evenly((3, 1));
    let t: Vec<f64> = series.time.iter().map(|t| t * 1e3).collect();
    let t_end = t.last().copied().unwrap_or(1.0).max(1e-6);
    let spans = contact_spans(series);
    let e0 = initial_kinetic_energy;
    let height: Vec<f64> = series.y.iter().map(|y| y * 1e3).collect();
    let angle: Vec<f64> = series
        .vx
        .iter()
        .zip(&series.vy)
        .map(|(vx, vy)| vy.atan2(*vx).to_degrees())
        .collect();
    let kinetic: Vec<f64> = series.kinetic.iter().map(|k| k / e0).collect();
    let strain: Vec<f64> = series.strain.iter().map(|s| s / e0).collect();
    let curves: [Panel<'_>; 3] = [
        (
            "(a) centre height",
            "height above the surface (mm)",
            vec![("centre height", HEIGHT, &height)],
        ),
        (
            "(b) path angle",
            "path angle, up positive (deg)",
            vec![("path angle", ANGLE, &angle)],
        ),
        (
            "(c) energy over the initial kinetic energy",
            "energy ratio (-)",
            vec![("kinetic", KINETIC, &kinetic), ("strain", STRAIN, &strain)],
        ),
    ];
    for (area, (caption, y_desc, lines)) in panels.iter().zip(curves) {
        let (lo, hi) = range(lines.iter().flat_map(|l| l.2.iter().copied()), 0.08);
        let (lo, hi) = if y_desc.starts_with("energy") {
            (lo.min(0.0), hi)
        } else {
            (lo, hi)
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t_end, lo..hi)?;
        chart.configure_mesh().x_desc("time (ms)").y_desc(y_desc).draw()?;
        chart
            .draw_series(
                spans
                    .iter()
                    .map(|&(a, b)| Rectangle::new([(a, lo), (b, hi)], CONTACT.mix(0.6).filled())),
            )?
            .label("in contact")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], CONTACT.filled()));
        if y_desc.starts_with("height") {
            chart.draw_series(LineSeries::new([(0.0, 0.0), (t_end, 0.0)], BLACK.mix(0.4)))?;
        }
        for (name, colour, values) in lines {
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(values.iter().copied()),
                    colour.stroke_width(2),
                ))?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Sample;

    /// A CEL series starts with a sample whose kinetic energy is not yet booked (0 J) and
    /// whose strain energy is a few ulps: the plot still scales by the given initial kinetic
    /// energy and its axes stay sane (no tick search over a range of 1e300).
    #[test]
    fn plot_scales_by_the_given_initial_energy() {
        let mut series = TimeSeries::with_capacity(50);
        for i in 0..50 {
            let t = i as f64 * 1e-4;
            series.push(&Sample {
                time: t,
                position: [t * 18.0, 0.025 - t],
                velocity: [18.0, -10.0 + 100.0 * t],
                kinetic: if i == 0 { 0.0 } else { 15.0 - 10.0 * t },
                strain: if i == 0 { 1e-320 } else { 0.1 * (i as f64) },
                contact: i > 10,
                ..Sample::default()
            });
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trajectory.svg");
        write_trajectory_svg(&series, 15.0, "t", &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("energy ratio (-)"));
        assert!(write_trajectory_svg(&series, 0.0, "t", &path).is_err());
        assert_eq!(range([2.0, 2.0].into_iter(), 0.1), (2.0 - 2e-7, 2.0 + 2e-7));
    }
}
