//! The picture of a throw: the centre's path over the water line, each impact marked.
use std::fmt::Write;

use super::ThrowReport;
use crate::metrics::Outcome;

/// An SVG of the trajectory (downrange x horizontal, height y vertical exaggerated so the
/// highest flight fills a third of the picture), the water line y = 0, a marker at each
/// first contact (filled for a skip, open for the last, failed impact) and its number.
pub fn trajectory_svg(report: &ThrowReport) -> String {
    let (w, h, pad) = (1000.0, 360.0, 40.0);
    let xs = report.trajectory.iter().map(|p| p[1]);
    let (x_min, x_max) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let y_max = report.trajectory.iter().map(|p| p[2]).fold(0.0_f64, f64::max).max(1e-3);
    let y_min = report.trajectory.iter().map(|p| p[2]).fold(0.0_f64, f64::min);
    let span = (x_max - x_min).max(1e-3);
    let sx = |x: f64| pad + (x - x_min) / span * (w - 2.0 * pad);
    let water_y = h - pad - 0.25 * (h - 2.0 * pad);
    let scale = (water_y - pad) / y_max;
    let sy = |y: f64| water_y - y.max(y_min) * scale;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r##"<rect width="{w}" height="{h}" fill="white"/>"##);
    let _ = writeln!(
        s,
        r##"<rect x="0" y="{water_y}" width="{w}" height="{}" fill="#dbeafe"/>"##,
        h - water_y
    );
    let _ = writeln!(
        s,
        r##"<line x1="0" y1="{water_y}" x2="{w}" y2="{water_y}" stroke="#2563eb" stroke-width="1"/>"##
    );
    let mut d = String::new();
    for (i, p) in report.trajectory.iter().enumerate() {
        let _ = write!(d, "{}{:.1},{:.1} ", if i == 0 { "M" } else { "L" }, sx(p[1]), sy(p[2]));
    }
    let _ = writeln!(
        s,
        r##"<path d="{d}" fill="none" stroke="#111827" stroke-width="1.2"/>"##
    );
    for imp in &report.impacts {
        let (cx, cy) = (sx(imp.x_contact), water_y);
        let fill = if imp.outcome == Outcome::Skip {
            "#dc2626"
        } else {
            "white"
        };
        let _ = writeln!(
            s,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="3.5" fill="{fill}" stroke="#dc2626"/><text x="{cx:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            cy + 16.0,
            imp.index
        );
    }
    let _ = writeln!(
        s,
        r##"<text x="{pad}" y="20">{} skips over {:.2} m, ends: {:?}; height exaggerated x{:.0}</text>"##,
        report.skip_count,
        report.range,
        report.end,
        (scale * span / (w - 2.0 * pad)).max(1.0)
    );
    s.push_str("</svg>\n");
    s
}
