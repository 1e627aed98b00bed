//! The HTML pages: `/` lists the sweeps with their progress, `/sweeps/{id}` shows one
//! sweep's counts, its phase maps as pictures (the SVG endpoint) and its cases. Plain
//! server-rendered HTML that reloads itself every 5 s while a sweep runs; no scripts
//! beyond an `onload` attribute that marks each picture as loaded (checked by the e2e test
//! in a headless browser).
use std::fmt::Write as _;

use axum::Router;
use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::response::Html;
use axum::routing::get;

use super::sweeps::SweepView;
use super::{ApiError, AppState, path_id};
use crate::model::stiffness_label;
use crate::phase_map::Metric;
use crate::store::{ReferenceAgreement, Store};

/// The one piece of script on the pages: each phase map's `onload` attribute records the
/// decoded width. The content security policy allows exactly this handler, by its hash
/// ([`super::security`]).
pub const IMG_ONLOAD: &str = "this.dataset.loaded=this.naturalWidth";

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/", get(index::<S>))
        .route("/sweeps/{id}", get(sweep_page::<S>))
}

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// `YYYY-MM-DD HH:MM:SS` UTC of a time in ms since the epoch (civil-from-days, Hinnant).
pub fn utc(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:80em;color:#222}
table{border-collapse:collapse}td,th{padding:.25em .6em;border-bottom:1px solid #ddd;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}progress{width:10em}
.maps{display:flex;flex-wrap:wrap;gap:1em}.maps figure{margin:0}";

fn page(title: &str, refresh: bool, body: &str) -> Html<String> {
    let meta = if refresh {
        r#"<meta http-equiv="refresh" content="5">"#
    } else {
        ""
    };
    Html(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">{meta}<title>{}</title><style>{STYLE}</style></head>\
         <body>{body}<p><small><a href=\"/\">sweeps</a> · <a href=\"/api/openapi.json\">API (OpenAPI)</a></small></p></body></html>\n",
        escape(title)
    ))
}

fn counts_cells(v: &SweepView) -> String {
    let c = v.summary.counts;
    format!(
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>",
        c.queued, c.running, c.completed, c.retryable, c.discarded, c.cancelled
    )
}

const COUNT_HEADERS: &str =
    "<th>queued</th><th>running</th><th>completed</th><th>retryable</th><th>discarded</th><th>cancelled</th>";

/// The list of sweeps.
pub async fn index<S: Store>(State(st): State<AppState<S>>) -> Result<Html<String>, ApiError> {
    let sweeps: Vec<SweepView> = st.store.list_sweeps().await?.into_iter().map(SweepView::new).collect();
    let mut b = String::from("<h1>Ricochet sweeps</h1>");
    if sweeps.is_empty() {
        b.push_str(
            "<p id=\"empty\">No sweeps yet. Submit one with <code>ricochet submit FILE --server URL</code>.</p>",
        );
    } else {
        let _ = write!(
            b,
            "<table id=\"sweeps\"><tr><th>id</th><th class=\"l\">name</th><th class=\"l\">status</th><th>progress</th>{COUNT_HEADERS}<th>reused</th><th class=\"l\">submitted</th></tr>"
        );
        for v in &sweeps {
            let _ = write!(
                b,
                "<tr class=\"sweep\" data-id=\"{id}\" data-status=\"{status}\"><td>{id}</td><td class=\"l\"><a href=\"/sweeps/{id}\">{name}</a></td>\
                 <td class=\"l\">{status}</td><td><progress max=\"{total}\" value=\"{done}\"></progress> {pct:.0}%</td>{counts}<td>{reused}</td><td class=\"l\">{when}</td></tr>",
                id = v.summary.id,
                name = escape(&v.summary.name),
                status = v.status,
                total = v.total,
                done = v.summary.counts.finished(),
                pct = v.progress * 100.0,
                counts = counts_cells(v),
                reused = v.summary.reused,
                when = utc(v.summary.created_at),
            );
        }
        b.push_str("</table>");
    }
    let workers = super::workers::workers_now(&st.store, super::workers::DEFAULT_WITHIN).await?;
    workers_table(&mut b, &workers);
    let running = sweeps.iter().any(|v| v.status == "running" || v.status == "queued");
    Ok(page("Ricochet sweeps", running, &b))
}

/// The workers seen in the last hour: identity, status, last heartbeat, running cases.
fn workers_table(b: &mut String, workers: &[super::workers::WorkerView]) {
    b.push_str("<h2>Workers</h2>");
    if workers.is_empty() {
        b.push_str("<p id=\"no-workers\">No worker seen in the last hour.</p>");
        return;
    }
    b.push_str(
        "<table id=\"workers\"><tr><th class=\"l\">worker</th><th class=\"l\">host</th><th>pid</th><th class=\"l\">job</th>\
         <th>slots</th><th class=\"l\">status</th><th>last seen (s ago)</th><th class=\"l\">started</th><th class=\"l\">running</th></tr>",
    );
    for w in workers {
        let info = &w.worker.info;
        let running: Vec<String> = w
            .worker
            .running
            .iter()
            .map(|c| {
                format!(
                    "<a href=\"/api/cases/{0}\">case {0}</a> (sweep {1})",
                    c.case_id, c.sweep_id
                )
            })
            .collect();
        let status = serde_json::to_value(w.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        let _ = write!(
            b,
            "<tr class=\"worker\" data-id=\"{id}\" data-status=\"{status}\"><td class=\"l\">{id}</td><td class=\"l\">{host}</td><td>{pid}</td>\
             <td class=\"l\">{job}</td><td>{slots}</td><td class=\"l\">{status}</td><td>{ago:.1}</td><td class=\"l\">{started}</td><td class=\"l\">{running}</td></tr>",
            id = escape(&info.id),
            host = escape(&info.host),
            pid = info.pid,
            job = escape(info.job.as_deref().unwrap_or("")),
            slots = info.slots,
            ago = w.seen_ago,
            started = utc(w.worker.started_at),
            running = running.join(", "),
        );
    }
    b.push_str("</table>");
}

/// One sweep: counts, phase maps, cases.
pub async fn sweep_page<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Html<String>, ApiError> {
    let id = path_id(id)?;
    let v = SweepView::new(st.store.sweep(id).await?);
    let cases = st.store.cases(id).await?;
    let mut b = String::new();
    let _ = write!(
        b,
        "<h1>Sweep {id}: {}</h1><p id=\"status\" data-status=\"{}\">{} — <progress max=\"{}\" value=\"{}\"></progress> {:.0}% \
         ({} of {} cases finished{})</p>",
        escape(&v.summary.name),
        v.status,
        v.status,
        v.total,
        v.summary.counts.finished(),
        v.progress * 100.0,
        v.summary.counts.finished(),
        v.total,
        v.elapsed.map(|e| format!(", {e:.1} s")).unwrap_or_default(),
    );
    let _ = write!(
        b,
        "<table id=\"counts\"><tr>{COUNT_HEADERS}<th>reused</th></tr><tr>{}<td>{}</td></tr></table>",
        counts_cells(&v),
        v.summary.reused
    );
    let agreement = ReferenceAgreement::of(&cases);
    if let Some(sentence) = agreement.sentence() {
        let mut sources: Vec<&str> = Vec::new();
        for src in cases.iter().filter_map(|c| c.reference_source.as_deref()) {
            if !sources.contains(&src) {
                sources.push(src);
            }
        }
        let _ = write!(
            b,
            "<p id=\"reference-agreement\" data-agree=\"{}\" data-compared=\"{}\" data-with-reference=\"{}\"><strong>{}</strong>\
             <br><small>reference: {}</small></p>",
            agreement.agree,
            agreement.compared,
            agreement.with_reference,
            escape(&sentence),
            escape(&sources.join("; "))
        );
    }
    let mut stiffnesses: Vec<(f64, String)> = Vec::new();
    for c in &cases {
        let l = stiffness_label(c.shear_modulus, c.rigid);
        if !stiffnesses.iter().any(|s| s.1 == l) {
            stiffnesses.push((c.shear_modulus.unwrap_or(f64::INFINITY), l));
        }
    }
    stiffnesses.sort_by(|a, b| a.0.total_cmp(&b.0));
    b.push_str(&super::design::page_section(&st, id).await?);
    b.push_str("<h2>Phase maps</h2>");
    for (_, label) in &stiffnesses {
        let title = if label == "rigid" {
            "rigid sphere".to_owned()
        } else {
            format!("shear modulus {label} Pa")
        };
        let _ = write!(b, "<h3>{}</h3><div class=\"maps\">", escape(&title));
        for m in Metric::ALL {
            let src = format!(
                "/api/sweeps/{id}/phase-map.svg?metric={}&shear_modulus={label}",
                m.as_str()
            );
            let _ = write!(
                b,
                "<figure><img class=\"phase-map\" src=\"{src}\" alt=\"{alt}\" data-metric=\"{metric}\" \
                 onload=\"{IMG_ONLOAD}\"><figcaption>{alt}</figcaption></figure>",
                src = escape(&src),
                alt = escape(m.label()),
                metric = m.as_str(),
            );
        }
        b.push_str("</div>");
    }
    let _ = write!(
        b,
        "<h2>Cases</h2><p><a href=\"/api/sweeps/{id}/cases?format=csv\">CSV</a> · <a href=\"/api/sweeps/{id}/cases\">JSON</a></p>\
         <table id=\"cases\"><tr><th>case</th><th>V0 (m/s)</th><th>beta (deg)</th><th>G (Pa)</th><th class=\"l\">state</th>\
         <th class=\"l\">outcome</th><th class=\"l\">reference</th><th>energy ratio</th><th>t_c (ms)</th><th>t_d (ms)</th><th>wall (s)</th><th class=\"l\">note</th></tr>"
    );
    let f = |x: Option<f64>, s: f64| x.map(|x| format!("{:.3}", x * s)).unwrap_or_default();
    for c in cases.iter().take(2000) {
        let m = c.metrics.as_ref();
        let reference = match (c.reference_outcome, c.agrees_with_reference) {
            (None, _) => String::new(),
            (Some(r), Some(true)) => format!("{} ✓", r.name()),
            (Some(r), Some(false)) => format!("{} ✗", r.name()),
            (Some(r), None) => r.name().to_owned(),
        };
        let agrees = c.agrees_with_reference.map_or("", |a| if a { "yes" } else { "no" });
        let censored = m.is_some_and(|m| m.collision_time_censored);
        let _ = write!(
            b,
            "<tr class=\"case\" data-id=\"{}\" data-agrees=\"{agrees}\"><td><a href=\"/api/cases/{}\">{}</a></td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td>\
             <td class=\"l\">{}</td><td>{}</td><td{}>{}{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            c.id,
            c.id,
            c.id,
            c.v0,
            c.beta,
            stiffness_label(c.shear_modulus, c.rigid),
            c.state.as_str(),
            m.map(|m| m.outcome.name()).unwrap_or(""),
            reference,
            f(m.and_then(|m| m.energy_ratio), 1.0),
            if censored {
                " title=\"still in contact when the run ended: t_c is a lower bound\""
            } else {
                ""
            },
            if censored { "≥ " } else { "" },
            f(m.and_then(|m| m.collision_time), 1e3),
            f(m.and_then(|m| m.deformation_time), 1e3),
            f(c.wall_time, 1.0),
            escape(&if c.reused {
                "reused".to_owned()
            } else {
                c.error.clone().unwrap_or_default()
            }),
        );
    }
    b.push_str("</table>");
    Ok(page(
        &format!("Sweep {id}: {}", v.summary.name),
        v.status == "running" || v.status == "queued",
        &b,
    ))
}

#[cfg(test)]
mod tests {
    /// Known instants: the epoch, and 2024-02-29 12:34:56 UTC = 1709210096 s.
    #[test]
    fn utc_dates() {
        assert_eq!(super::utc(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(super::utc(1_709_210_096_000), "2024-02-29 12:34:56 UTC");
    }
}
