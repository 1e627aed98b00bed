//! The diagnosis report: a Markdown summary, SVG plots of the normalised residuals before
//! (baseline) and after (the chosen model) against V0, and each candidate's likelihood
//! profile (`profile-NAME.svg`: delta BIC over the baseline at every point the search
//! evaluated, per parameter the best over the others, with the evidence line).
use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::likelihood::impact_residuals;
use super::measured::{MeasuredData, MeasuredImpact, Observable};
use super::{CandidateScore, Diagnosis};
use crate::metrics::Summary;

/// Writes `summary.md`, `residuals-before.svg` and `residuals-after.svg` into `dir`.
pub fn write_report(diagnosis: &Diagnosis, data: &MeasuredData, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("summary.md"), markdown(diagnosis, data))?;
    plot(
        &dir.join("residuals-before.svg"),
        "Baseline: normalised residuals",
        data,
        &diagnosis.baseline_predictions,
    )?;
    plot(
        &dir.join("residuals-after.svg"),
        "Chosen model: normalised residuals",
        data,
        &diagnosis.chosen_predictions,
    )?;
    // A switch without parameters (a coupling, say) has one point: no profile to draw.
    for c in diagnosis.candidates.iter().filter(|c| !c.space.is_empty()) {
        profile_plot(&dir.join(format!("profile-{}.svg", c.name)), diagnosis, c)?;
    }
    Ok(())
}

/// delta BIC over the baseline of a point with NLL `nll` of candidate `c`.
fn delta_bic_at(d: &Diagnosis, c: &CandidateScore, nll: f64) -> f64 {
    let penalty = c.score.bic - 2.0 * c.score.nll;
    d.baseline.bic - (2.0 * nll + penalty)
}

fn profile_plot(path: &Path, d: &Diagnosis, c: &CandidateScore) -> std::io::Result<()> {
    let io = |e: String| std::io::Error::other(e);
    let k = c.space.len().max(1);
    let root = SVGBackend::new(path, (440 * k as u32 + 20, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| io(e.to_string()))?;
    if c.space.is_empty() || c.profile.is_empty() {
        return root.present().map_err(|e| io(e.to_string()));
    }
    let panels = root.split_evenly((1, k));
    for (j, (p, area)) in c.space.iter().zip(panels.iter()).enumerate() {
        let x_of = |v: f64| if p.log { v.log10() } else { v };
        // Per value of this parameter, the best point over the others.
        let mut best: Vec<(f64, f64)> = Vec::new();
        for pt in &c.profile {
            let x = x_of(pt.values[j]);
            let y = delta_bic_at(d, c, pt.nll);
            match best.iter_mut().find(|b| (b.0 - x).abs() <= 1e-9 * x.abs().max(1e-12)) {
                Some(b) => b.1 = b.1.max(y),
                None => best.push((x, y)),
            }
        }
        best.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (xlo, xhi) = (x_of(p.lo), x_of(p.hi));
        let ys: Vec<f64> = best.iter().map(|b| b.1).collect();
        let ymax = ys.iter().copied().fold(15.0_f64, f64::max);
        let ymin = ys
            .iter()
            .copied()
            .fold(-15.0_f64, f64::min)
            .max(-10.0 * ymax.abs().max(15.0));
        let pad = 0.05 * (ymax - ymin);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{}: {}", c.name, p.name), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(xlo..xhi, (ymin - pad)..(ymax + pad))
            .map_err(|e| io(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(if p.log {
                format!("log10 {}", p.name)
            } else {
                p.name.to_string()
            })
            .y_desc("delta BIC over the baseline")
            .draw()
            .map_err(|e| io(e.to_string()))?;
        let clamp = |y: f64| y.clamp(ymin - pad, ymax + pad);
        chart
            .draw_series(LineSeries::new(best.iter().map(|b| (b.0, clamp(b.1))), BLUE))
            .map_err(|e| io(e.to_string()))?;
        chart
            .draw_series(best.iter().map(|b| Circle::new((b.0, clamp(b.1)), 3, BLUE.filled())))
            .map_err(|e| io(e.to_string()))?;
        // The optimum, and the evidence line a cause must clear.
        if let Some(fitted) = c.parameters.iter().rev().find(|f| f.name == p.name) {
            let x = x_of(fitted.value).clamp(xlo, xhi);
            chart
                .draw_series([Cross::new((x, clamp(c.delta_bic)), 7, RED.stroke_width(2))])
                .map_err(|e| io(e.to_string()))?;
        }
        for (y, color) in [(0.0, BLACK.mix(0.4)), (10.0, RED.mix(0.5))] {
            chart
                .draw_series(LineSeries::new([(xlo, clamp(y)), (xhi, clamp(y))], color))
                .map_err(|e| io(e.to_string()))?;
        }
    }
    root.present().map_err(|e| io(e.to_string()))
}

fn markdown(d: &Diagnosis, data: &MeasuredData) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Diagnosis\n\nModel: {}; {} measured impacts; {} forward runs.\n",
        d.model, d.impacts, d.forward_runs
    );
    let _ = writeln!(s, "**Verdict:** {}\n", d.verdict);
    let _ = writeln!(s, "## Baseline residuals (normalised by the uncertainties)\n");
    let _ = writeln!(s, "| observable | n | mean | rms |\n| --- | ---: | ---: | ---: |");
    for r in &d.residuals {
        let _ = writeln!(s, "| {} | {} | {:.2} | {:.2} |", r.observable, r.count, r.mean, r.rms);
    }
    if data.impacts.iter().any(|m| m.outcome.is_some()) {
        let _ = writeln!(
            s,
            "\n## Outcomes\n\n| line | V0 (m/s) | beta (deg) | recorded | baseline | chosen model |\n| ---: | ---: | ---: | --- | --- | --- |"
        );
        let name = |p: Option<&Summary>| p.map(|p| p.outcome.name()).unwrap_or("failed");
        for (k, m) in data.impacts.iter().enumerate() {
            let Some(recorded) = m.outcome else { continue };
            let before = name(d.baseline_predictions.get(k).and_then(Option::as_ref));
            let after = name(d.chosen_predictions.get(k).and_then(Option::as_ref));
            let mark = |p: &str| {
                if p == recorded.name() {
                    p.to_string()
                } else {
                    format!("**{p}**")
                }
            };
            let _ = writeln!(
                s,
                "| {} | {:.2} | {:.1} | {} | {} | {} |",
                m.line,
                m.v0,
                m.beta,
                recorded.name(),
                mark(before),
                mark(after)
            );
        }
        let _ = writeln!(s, "\nA wrong prediction is in bold.");
    }
    let sig: Vec<_> = d.trends.iter().filter(|t| t.significant).collect();
    let _ = writeln!(s, "\n## Significant residual trends (|t| > 3)\n");
    if sig.is_empty() {
        let _ = writeln!(s, "None.");
    } else {
        let _ = writeln!(s, "| observable | against | slope | t |\n| --- | --- | ---: | ---: |");
        for t in sig {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3e} | {:.1} |",
                t.observable, t.against, t.slope, t.t_statistic
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Candidates (BIC = 2 NLL + k ln n; held-out NLL from cross-validation)\n"
    );
    let _ = writeln!(
        s,
        "| model | parameters | NLL | BIC | delta BIC | held-out NLL | held-out rms | explains |\n| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |"
    );
    let b = &d.baseline;
    let _ = writeln!(
        s,
        "| baseline | - | {:.1} | {:.1} | 0 | {:.1} | {:.2} | - |",
        b.nll, b.bic, b.heldout_nll, b.heldout_rms
    );
    for c in &d.candidates {
        let params: Vec<String> = c
            .parameters
            .iter()
            .map(|p| format!("{} = {:.4} +- {:.2e}", p.name, p.value, p.sigma))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {} |",
            c.name,
            params.join(", "),
            c.score.nll,
            c.score.bic,
            c.delta_bic,
            c.score.heldout_nll,
            c.score.heldout_rms,
            if c.explains { "yes" } else { "no" }
        );
    }
    if d.selection.len() > 1 {
        let _ = writeln!(
            s,
            "\n## Forward selection (each step: candidates fitted jointly with the causes so far)\n"
        );
        for (k, step) in d.selection.iter().enumerate().skip(1) {
            let _ = writeln!(
                s,
                "Step {}: extends {}; added: {}{}\n\n| candidate | NLL | delta BIC vs step {} | held-out NLL | held-out rms | explains |\n| --- | ---: | ---: | ---: | ---: | --- |",
                k + 1,
                step.extends.join(" + "),
                step.added.as_deref().unwrap_or("none"),
                if step.tie.is_empty() {
                    String::new()
                } else {
                    format!(" (tie: {})", step.tie.join(", "))
                },
                k
            );
            for c in &step.candidates {
                let _ = writeln!(
                    s,
                    "| {} | {:.1} | {:.1} | {:.1} | {:.2} | {} |",
                    c.name,
                    c.score.nll,
                    c.delta_bic,
                    c.score.heldout_nll,
                    c.score.heldout_rms,
                    if c.explains { "yes" } else { "no" }
                );
            }
            let _ = writeln!(s);
        }
    }
    let _ = writeln!(
        s,
        "\n## Impacts treated as outliers (worst residual's weight < {:.2} under the chosen model)\n",
        super::likelihood::OUTLIER_WEIGHT
    );
    if d.outliers.is_empty() {
        let _ = writeln!(s, "None.");
    } else {
        let _ = writeln!(
            s,
            "| line | V0 (m/s) | beta (deg) | residual (sigma) | weight | near a threshold |\n| ---: | ---: | ---: | ---: | ---: | --- |"
        );
        for o in &d.outliers {
            let _ = writeln!(
                s,
                "| {} | {:.2} | {:.1} | {:.1} | {:.3} | {} |",
                o.line,
                o.v0,
                o.beta,
                o.residual,
                o.weight,
                if o.near_threshold { "yes" } else { "no" }
            );
        }
    }
    let near: Vec<String> = d
        .conditions
        .iter()
        .filter(|c| c.near_threshold())
        .map(|c| c.line.to_string())
        .collect();
    let _ = writeln!(
        s,
        "\nImpacts within one standard uncertainty of V0 or beta of an outcome threshold (their outcome and observables carry the condition errors): {}.",
        if near.is_empty() {
            "none".to_string()
        } else {
            format!("lines {}", near.join(", "))
        }
    );
    let failed = d.failed_sigma_points();
    if !failed.is_empty() {
        let _ = writeln!(
            s,
            "\nSigma points the model could not run, left out of the condition errors (line, points): {}.",
            failed.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\nLikelihood profiles: {}.",
        d.candidates
            .iter()
            .map(|c| if c.space.is_empty() {
                format!("none for `{}` (a switch without parameters)", c.name)
            } else {
                format!("`profile-{}.svg`", c.name)
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "\n## Gain on held-out cases\n\nRMS normalised residual {:.2} -> {:.2}; NLL {:.1} -> {:.1}.\n\nPlots: `residuals-before.svg`, `residuals-after.svg`.",
        d.gain.before, d.gain.after, d.gain.before_nll, d.gain.after_nll
    );
    s
}

fn plot(path: &Path, title: &str, data: &MeasuredData, predictions: &[Option<Summary>]) -> std::io::Result<()> {
    let io = |e: String| std::io::Error::other(e);
    let mut points: Vec<(Observable, f64, f64)> = Vec::new();
    for (m, p) in data.impacts.iter().zip(predictions) {
        for obs in Observable::ALL {
            if m.get(obs).is_none() {
                continue;
            }
            let only = MeasuredImpact {
                values: std::array::from_fn(|k| if Observable::ALL[k] == obs { m.values[k] } else { None }),
                ..m.clone()
            };
            let mut r = Vec::new();
            impact_residuals(&only, p.as_ref(), &mut r);
            points.push((obs, m.v0, r[0].clamp(-12.0, 12.0)));
        }
    }
    let (xmin, xmax) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (xmin, xmax) = if xmin < xmax {
        (xmin - 1.0, xmax + 1.0)
    } else {
        (0.0, 50.0)
    };
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| io(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(xmin..xmax, -12.0..12.0)
        .map_err(|e| io(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("recorded V0 (m/s)")
        .y_desc("(model - measured) / sigma")
        .draw()
        .map_err(|e| io(e.to_string()))?;
    for (k, obs) in Observable::ALL.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.0 == *obs)
                    .map(|p| Circle::new((p.1, p.2), 4, color.filled())),
            )
            .map_err(|e| io(e.to_string()))?
            .label(obs.name())
            .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
    }
    for y in [-2.0, 2.0] {
        chart
            .draw_series(LineSeries::new([(xmin, y), (xmax, y)], BLACK.mix(0.3)))
            .map_err(|e| io(e.to_string()))?;
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| io(e.to_string()))?;
    root.present().map_err(|e| io(e.to_string()))
}
