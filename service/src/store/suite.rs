//! The store test suite: one set of behavioural tests, generic over [`Store`], run against
//! every backend. A backend's tests call [`crate::store_suite!`] with an async function that
//! returns a fresh, empty store (and a guard that keeps its database alive):
//!
//! ```ignore
//! async fn fresh() -> (tempfile::TempDir, SqliteStore) { ... }
//! ricochet_service::store_suite!(fresh);
//! ```
//!
//! Every test drives the clock by hand (`now` in ms), using [`POLICY`]: lease 1 s, backoff
//! 100 ms doubling to a 400 ms cap. The expected values are those of the state machine in
//! [`crate::lease`], exact (integer milliseconds).
use std::collections::HashSet;
use std::time::Duration;

use serde_json::json;

use super::{Lease, Store, StoreError};
use crate::lease::{AfterFailure, CaseState, QueuePolicy};
use crate::model::{CancelFlag, CaseOutput, CaseRunner, ModelRegistry, ResolvedCase};
use crate::sweep::{Limits, ValidatedSweep, validate};

/// The queue timing the suite's stores must be opened with.
pub const POLICY: QueuePolicy = QueuePolicy {
    lease: Duration::from_millis(1000),
    backoff_base: Duration::from_millis(100),
    backoff_cap: Duration::from_millis(400),
};

/// An arbitrary origin for the hand-driven clock, ms.
pub const T0: i64 = 1_700_000_000_000;

/// A synthetic sweep over the given (v0, beta) cases.
pub fn synthetic_sweep(name: &str, cases: &[(f64, f64)], priority: i32, max_attempts: u32) -> ValidatedSweep {
    let cases: Vec<_> = cases
        .iter()
        .map(|&(v0, beta)| json!({ "v0": v0, "beta": beta }))
        .collect();
    let v = json!({
        "name": name, "priority": priority, "max_attempts": max_attempts,
        "scenario": { "model": "synthetic" }, "cases": cases,
    });
    validate(&v, &ModelRegistry::standard(), &Limits::default()).expect("valid test sweep")
}

/// A grid of `n` distinct synthetic cases for benchmarks: ceil(n / 50) speeds
/// v0 = 1 + i 90 / speeds + `tag` m/s times 50 angles beta = 1 + 1.7 j degrees, each
/// sleeping `delay` s. A different `tag` gives cases that reuse nothing of another sweep.
pub fn synthetic_grid(name: &str, n: usize, delay: f64, tag: f64) -> ValidatedSweep {
    let betas = 50;
    let speeds = n.div_ceil(betas);
    let v0: Vec<f64> = (0..speeds)
        .map(|i| 1.0 + i as f64 * (90.0 / speeds as f64) + tag)
        .collect();
    let beta: Vec<f64> = (0..betas).map(|j| 1.0 + j as f64 * 1.7).collect();
    let v = json!({"name": name, "scenario": {"model": "synthetic", "synthetic_delay": delay},
        "grid": {"v0": v0, "beta": beta}});
    let limits = Limits {
        max_cases: 100_000,
        ..Limits::default()
    };
    validate(&v, &ModelRegistry::standard(), &limits).expect("valid benchmark sweep")
}

/// Runs the synthetic model on a claim's input (what a worker would store).
pub fn run_synthetic(input: &str) -> CaseOutput {
    let case: ResolvedCase = serde_json::from_str(input).expect("a resolved case");
    ModelRegistry::standard()
        .run(&case, &CancelFlag::new())
        .expect("synthetic runs")
}

async fn claim_now<S: Store>(s: &S, worker: &str, now: i64) -> super::Claim {
    s.claim(worker, now).await.unwrap().expect("a claimable case")
}

/// Claims go by priority (higher first), then submission order; nothing is claimable twice.
pub async fn claim_order_follows_priority<S: Store>(s: &S) {
    let low = s
        .create_sweep(&synthetic_sweep("low", &[(10.0, 20.0), (11.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let high = s
        .create_sweep(&synthetic_sweep("high", &[(12.0, 20.0)], 5, 3), T0)
        .await
        .unwrap();
    let order: Vec<i64> = [
        claim_now(s, "w", T0).await.sweep_id,
        claim_now(s, "w", T0).await.sweep_id,
        claim_now(s, "w", T0).await.sweep_id,
    ]
    .to_vec();
    assert_eq!(order, vec![high.id, low.id, low.id]);
    assert!(s.claim("w", T0).await.unwrap().is_none());
    let counts = s.queue_counts().await.unwrap();
    assert_eq!((counts.running, counts.queued), (3, 0));
}

/// A lease that expires is rescued on the next claim; the late worker's heartbeat and
/// completion are refused (fenced), the rescuer's are accepted, one result is stored.
pub async fn completion_is_fenced_by_the_lease_token<S: Store>(s: &S) {
    let sw = s
        .create_sweep(&synthetic_sweep("fence", &[(10.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let first = claim_now(s, "dead", T0).await;
    assert_eq!(first.attempt, 1);
    assert_eq!(first.lease_expires_at, T0 + 1000);
    // Not expired at exactly the expiry time.
    assert!(s.claim("other", T0 + 1000).await.unwrap().is_none());
    // After expiry: rescued as retryable (backoff 100 ms), then claimable.
    assert!(s.claim("other", T0 + 1001).await.unwrap().is_none());
    let row = &s.cases(sw.id).await.unwrap()[0];
    assert_eq!(row.state, CaseState::Retryable);
    assert_eq!(row.available_at, T0 + 1001 + 100);
    let second = claim_now(s, "other", T0 + 1101).await;
    assert_eq!(second.lease.case_id, first.lease.case_id);
    assert_eq!(second.attempt, 2);
    assert_ne!(second.lease.token, first.lease.token);

    let out = run_synthetic(&first.input);
    assert!(matches!(
        s.heartbeat(&first.lease, T0 + 1200).await,
        Err(StoreError::LeaseLost { .. })
    ));
    assert!(matches!(
        s.complete(&first.lease, &out, T0 + 1200).await,
        Err(StoreError::LeaseLost { .. })
    ));
    assert!(matches!(
        s.fail(&first.lease, "x", false, T0 + 1200).await,
        Err(StoreError::LeaseLost { .. })
    ));
    s.complete(&second.lease, &out, T0 + 1300).await.unwrap();
    // A second completion with the same token is refused too: exactly once.
    assert!(matches!(
        s.complete(&second.lease, &out, T0 + 1301).await,
        Err(StoreError::LeaseLost { .. })
    ));

    let d = s.case(first.lease.case_id).await.unwrap();
    assert_eq!(d.row.state, CaseState::Completed);
    assert_eq!(d.row.metrics.as_ref().unwrap(), &out.metrics);
    assert_eq!(d.time_series, out.time_series);
    let outcomes: Vec<_> = d
        .attempts
        .iter()
        .map(|a| a.outcome.clone().unwrap_or_default())
        .collect();
    assert_eq!(outcomes, vec!["lease_expired", "completed"]);
    assert_eq!(d.attempts[0].worker, "dead");
}

/// Heartbeats push the expiry to now + lease; rescue only takes leases past it.
pub async fn heartbeats_extend_the_lease<S: Store>(s: &S) {
    s.create_sweep(&synthetic_sweep("hb", &[(10.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let c = claim_now(s, "w", T0).await;
    for k in 1..=5 {
        let ack = s.heartbeat(&c.lease, T0 + 900 * k).await.unwrap();
        assert!(!ack.cancel_requested);
        assert_eq!(s.rescue_expired(T0 + 900 * k + 1000).await.unwrap(), 0);
    }
    assert_eq!(s.rescue_expired(T0 + 4500 + 1001).await.unwrap(), 1);
}

/// Failures back off exponentially (100, 200 ms) and the third discards the case.
pub async fn failures_back_off_then_discard<S: Store>(s: &S) {
    let sw = s
        .create_sweep(&synthetic_sweep("fail", &[(10.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let mut now = T0;
    let delays = [100, 200];
    for (i, &delay) in delays.iter().enumerate() {
        let c = claim_now(s, "w", now).await;
        assert_eq!(c.attempt as usize, i + 1);
        let after = s.fail(&c.lease, "boom", false, now).await.unwrap();
        assert_eq!(
            after,
            AfterFailure::Retryable {
                available_at: now + delay
            }
        );
        assert!(s.claim("w", now + delay - 1).await.unwrap().is_none());
        now += delay;
    }
    let c = claim_now(s, "w", now).await;
    assert_eq!(c.attempt, 3);
    assert_eq!(
        s.fail(&c.lease, "boom 3", false, now).await.unwrap(),
        AfterFailure::Discarded
    );
    let sum = s.sweep(sw.id).await.unwrap();
    assert_eq!(sum.counts.discarded, 1);
    assert_eq!(s.cases(sw.id).await.unwrap()[0].error.as_deref(), Some("boom 3"));
    assert!(s.claim("w", now + 10_000).await.unwrap().is_none());
}

/// A permanent failure discards at the first attempt.
pub async fn permanent_failure_discards_at_once<S: Store>(s: &S) {
    s.create_sweep(&synthetic_sweep("perm", &[(10.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let c = claim_now(s, "w", T0).await;
    assert_eq!(
        s.fail(&c.lease, "bad input", true, T0).await.unwrap(),
        AfterFailure::Discarded
    );
}

/// Cancelling a sweep cancels queued cases at once and flags running ones; the flag comes
/// back on the heartbeat; a flagged case whose lease expires is cancelled, not retried.
pub async fn cancel_stops_queued_and_running<S: Store>(s: &S) {
    let sw = s
        .create_sweep(
            &synthetic_sweep(
                "cancel",
                &[(10.0, 20.0), (11.0, 20.0), (12.0, 20.0), (13.0, 20.0)],
                0,
                3,
            ),
            T0,
        )
        .await
        .unwrap();
    let a = claim_now(s, "w", T0).await;
    let b = claim_now(s, "w", T0).await;
    let sum = s.cancel_sweep(sw.id, T0 + 10).await.unwrap();
    assert_eq!((sum.cancelled, sum.stopping), (2, 2));
    assert!(s.claim("w", T0 + 20).await.unwrap().is_none());
    assert!(s.heartbeat(&a.lease, T0 + 30).await.unwrap().cancel_requested);
    s.mark_cancelled(&a.lease, T0 + 40).await.unwrap();
    // b's worker died: rescue turns it cancelled.
    assert_eq!(s.rescue_expired(T0 + 2000).await.unwrap(), 1);
    let counts = s.sweep(sw.id).await.unwrap().counts;
    assert_eq!((counts.cancelled, counts.running, counts.queued), (4, 0, 0));
    assert!(s.sweep(sw.id).await.unwrap().cancelled_at.is_some());
    let _ = b;
    assert!(matches!(
        s.cancel_sweep(9999, T0).await,
        Err(StoreError::NotFound { .. })
    ));
}

/// Retry queues discarded and cancelled cases again with fresh attempts.
pub async fn retry_requeues_discarded_and_cancelled<S: Store>(s: &S) {
    let sw = s
        .create_sweep(&synthetic_sweep("retry", &[(10.0, 20.0), (11.0, 20.0)], 0, 1), T0)
        .await
        .unwrap();
    let c = claim_now(s, "w", T0).await;
    assert_eq!(s.fail(&c.lease, "x", false, T0).await.unwrap(), AfterFailure::Discarded);
    s.cancel_sweep(sw.id, T0).await.unwrap();
    assert_eq!(s.retry_sweep(sw.id, T0 + 5).await.unwrap(), 2);
    let sum = s.sweep(sw.id).await.unwrap();
    assert_eq!(sum.counts.queued, 2);
    assert!(sum.cancelled_at.is_none());
    let again = claim_now(s, "w", T0 + 5).await;
    assert_eq!(again.attempt, 1);
    assert!(matches!(
        s.retry_sweep(9999, T0).await,
        Err(StoreError::NotFound { .. })
    ));
}

/// A case handed back at shutdown is queued again and the attempt is not counted.
pub async fn release_hands_back_without_counting<S: Store>(s: &S) {
    let sw = s
        .create_sweep(&synthetic_sweep("release", &[(10.0, 20.0)], 0, 3), T0)
        .await
        .unwrap();
    let c = claim_now(s, "w", T0).await;
    s.release(&c.lease, T0 + 1).await.unwrap();
    assert!(matches!(
        s.release(&c.lease, T0 + 2).await,
        Err(StoreError::LeaseLost { .. })
    ));
    let row = &s.cases(sw.id).await.unwrap()[0];
    assert_eq!((row.state, row.attempt), (CaseState::Queued, 0));
    let c2 = claim_now(s, "w2", T0 + 3).await;
    assert_eq!(c2.attempt, 1);
    let d = s.case(c.lease.case_id).await.unwrap();
    assert_eq!(d.attempts[0].outcome.as_deref(), Some("released"));
}

/// A sweep submitted again after completion reuses every result at submission; an
/// identical case queued while its twin runs is completed by reuse at claim time.
pub async fn results_are_reused_by_input_hash<S: Store>(s: &S) {
    let spec = synthetic_sweep("reuse", &[(10.0, 20.0), (11.0, 20.0)], 0, 3);
    let first = s.create_sweep(&spec, T0).await.unwrap();
    assert_eq!(first.reused, 0);
    let twin = s.create_sweep(&spec, T0 + 1).await.unwrap();
    while let Some(c) = s.claim("w", T0 + 2).await.unwrap() {
        assert_eq!(c.sweep_id, first.id, "the twin's cases are reused, not run");
        s.complete(&c.lease, &run_synthetic(&c.input), T0 + 3).await.unwrap();
    }
    let t = s.sweep(twin.id).await.unwrap();
    assert_eq!((t.counts.completed, t.reused), (2, 2));
    let again = s.create_sweep(&spec, T0 + 4).await.unwrap();
    assert_eq!((again.cases, again.reused), (2, 2));
    let a = s.cases(first.id).await.unwrap();
    let b = s.cases(again.id).await.unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.input_hash, y.input_hash);
        assert_eq!(x.metrics, y.metrics);
        assert!(y.reused && !x.reused);
    }
    assert_eq!(s.sweep(again.id).await.unwrap().compute_time, 0.0);
}

/// A series longer than one piece is stored in pieces of at most [`super::SERIES_CHUNK`]
/// bytes, cut on character boundaries (the text holds three-byte characters, so a cut at a
/// fixed byte count would split one), read back piece by piece from any offset and whole by
/// [`Store::case`]; a twin case reusing the result reads the same pieces.
pub async fn long_series_is_stored_in_pieces<S: Store>(s: &S) {
    let spec = synthetic_sweep("series", &[(10.0, 20.0)], 0, 3);
    let sw = s.create_sweep(&spec, T0).await.unwrap();
    let c = claim_now(s, "w", T0).await;
    let mut out = run_synthetic(&c.input);
    let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1.25e-4).collect();
    let series = json!({"label": "\u{20ac}".repeat(50_000), "t": t});
    let text = series.to_string();
    out.time_series = Some(series);
    s.complete(&c.lease, &out, T0 + 1).await.unwrap();

    let d = s.case(c.lease.case_id).await.unwrap();
    assert_eq!(d.time_series, out.time_series);
    let (head, result_id) = s.case_head(c.lease.case_id).await.unwrap();
    assert!(head.time_series.is_none());
    let result_id = result_id.expect("a completed case with a series names its result");
    let pieces = s.series_chunks(result_id, 0, 1000).await.unwrap();
    assert!(
        pieces.len() >= 2 && pieces.len() >= text.len().div_ceil(super::SERIES_CHUNK),
        "{} bytes",
        text.len()
    );
    // Every piece but the last is full up to at most one character's bytes.
    let (last, full) = pieces.split_last().unwrap();
    assert!(
        full.iter()
            .all(|p| p.len() <= super::SERIES_CHUNK && p.len() > super::SERIES_CHUNK - 4)
    );
    assert!(!last.is_empty() && last.len() <= super::SERIES_CHUNK);
    assert!(
        full.iter().any(|p| p.len() < super::SERIES_CHUNK),
        "no cut fell inside a character"
    );
    assert_eq!(pieces.concat(), text);
    assert_eq!(s.series_chunks(result_id, 1, 1).await.unwrap(), vec![pieces[1].clone()]);
    let past = pieces.len() as i64;
    assert!(s.series_chunks(result_id, past, 10).await.unwrap().is_empty());

    // The twin is completed by reuse and reads the same stored pieces.
    let twin = s.create_sweep(&spec, T0 + 2).await.unwrap();
    assert_eq!(twin.reused, 1);
    let twin_case = s.cases(twin.id).await.unwrap()[0].id;
    assert_eq!(s.case_head(twin_case).await.unwrap().1, Some(result_id));
    assert_eq!(s.case(twin_case).await.unwrap().time_series, out.time_series);
    // A case without a series has none to read.
    let none = s
        .create_sweep(&synthetic_sweep("no-series", &[(11.0, 20.0)], 0, 3), T0 + 3)
        .await
        .unwrap();
    let c = claim_now(s, "w", T0 + 3).await;
    let mut out = run_synthetic(&c.input);
    out.time_series = None;
    s.complete(&c.lease, &out, T0 + 4).await.unwrap();
    let id = s.cases(none.id).await.unwrap()[0].id;
    assert_eq!(s.case_head(id).await.unwrap().1, None);
    assert!(s.case(id).await.unwrap().time_series.is_none());
    assert_eq!(s.cases(sw.id).await.unwrap()[0].state, CaseState::Completed);
}

/// The migration that introduced the series pieces is the fourth; the statements below
/// write, in the schema before it, one completed case whose series is stored inline.
pub const SERIES_PIECES_MIGRATION: usize = 4;

/// Rows of the schema before [`SERIES_PIECES_MIGRATION`] (both backends' SQL): sweep 1 with
/// one completed case whose result holds [`INLINE_SERIES`] in `results.time_series`.
pub const INLINE_SERIES_ROWS: [&str; 3] = [
    "INSERT INTO sweeps (id, name, spec, max_attempts, created_at) VALUES (1, 'old', '{}', 3, 0)",
    "INSERT INTO results (id, input_hash, solver_version, outcome, wall_time, created_at, time_series)
       VALUES (1, 'h', 'v', 'skip', 0.5, 0, '{\"t\":[0.0,0.001],\"series\":{\"contact\":[0,1]}}')",
    "INSERT INTO cases (id, sweep_id, ordinal, state, priority, input, input_hash, v0, beta, rigid, max_attempts,
       available_at, result_id, finished_at)
       VALUES (1, 1, 0, 'completed', 0, '{}', 'h', 10.0, 20.0, FALSE, 3, 0, 1, 1)",
];

/// The series of [`INLINE_SERIES_ROWS`].
pub const INLINE_SERIES: &str = r#"{"t":[0.0,0.001],"series":{"contact":[0,1]}}"#;

/// After the migrations ran over [`INLINE_SERIES_ROWS`], case 1's series is one stored
/// piece, read back as it was, and its collision time is marked censored (the series ends
/// in contact).
pub async fn inline_series_moved_to_pieces<S: Store>(s: &S) {
    let (head, result_id) = s.case_head(1).await.unwrap();
    assert_eq!(head.row.state, CaseState::Completed);
    assert_eq!(result_id, Some(1));
    assert_eq!(s.series_chunks(1, 0, 10).await.unwrap(), vec![INLINE_SERIES.to_owned()]);
    let expected: serde_json::Value = serde_json::from_str(INLINE_SERIES).unwrap();
    let detail = s.case(1).await.unwrap();
    assert_eq!(detail.time_series, Some(expected));
    assert!(detail.row.metrics.unwrap().collision_time_censored);
}

/// Summaries count by state and the lookups of missing ids are `NotFound`.
pub async fn summaries_and_lookups<S: Store>(s: &S) {
    let sw = s
        .create_sweep(
            &synthetic_sweep("sum", &[(10.0, 20.0), (11.0, 20.0), (12.0, 20.0)], 0, 3),
            T0,
        )
        .await
        .unwrap();
    let c = claim_now(s, "w", T0 + 10).await;
    let mut out = run_synthetic(&c.input);
    out.wall_time = 0.25;
    s.complete(&c.lease, &out, T0 + 20).await.unwrap();
    let _running = claim_now(s, "w", T0 + 30).await;
    let sum = s.sweep(sw.id).await.unwrap();
    assert_eq!(sum.name, "sum");
    assert_eq!((sum.counts.completed, sum.counts.running, sum.counts.queued), (1, 1, 1));
    assert_eq!(sum.counts.total(), 3);
    assert_eq!(sum.started_at, Some(T0 + 10));
    assert_eq!(sum.finished_at, None);
    assert_eq!(sum.compute_time, 0.25);
    assert_eq!(s.list_sweeps().await.unwrap().len(), 1);
    let cases = s.cases(sw.id).await.unwrap();
    assert_eq!(cases.iter().map(|c| c.ordinal).collect::<Vec<_>>(), vec![0, 1, 2]);
    assert_eq!(cases[0].v0, 10.0);
    assert!(matches!(
        s.sweep(42).await,
        Err(StoreError::NotFound { what: "sweep", id: 42 })
    ));
    assert!(matches!(s.cases(42).await, Err(StoreError::NotFound { .. })));
    assert!(matches!(
        s.case(4242).await,
        Err(StoreError::NotFound { what: "case", .. })
    ));
    let bogus = Lease {
        case_id: 4242,
        token: "nope".into(),
    };
    assert!(matches!(
        s.heartbeat(&bogus, T0).await,
        Err(StoreError::LeaseLost { .. })
    ));
}

/// A worker registers, its heartbeats renew `last_seen`, the cases its slots lease are
/// listed under it (and not under a worker whose id merely shares a prefix), a clean stop is
/// recorded, workers not seen since the cut-off are left out, and registering again (a
/// restart) clears the stop.
pub async fn workers_are_listed_with_their_cases<S: Store>(s: &S) {
    let info = |id: &str, pid: u32| super::WorkerInfo {
        id: id.to_owned(),
        host: "node7".into(),
        pid,
        slots: 2,
        job: Some("4242_3".into()),
        version: "test".into(),
    };
    s.register_worker(&info("node7:10", 10), T0).await.unwrap();
    s.register_worker(&info("node7:101", 101), T0 + 5).await.unwrap();
    let sw = s
        .create_sweep(
            &synthetic_sweep("workers", &[(10.0, 20.0), (11.0, 20.0), (12.0, 20.0)], 0, 3),
            T0,
        )
        .await
        .unwrap();
    let a = claim_now(s, "node7:10:0", T0 + 10).await;
    let b = claim_now(s, "node7:10:1", T0 + 20).await;
    let c = claim_now(s, "node7:101:0", T0 + 30).await;
    s.complete(&b.lease, &run_synthetic(&b.input), T0 + 40).await.unwrap();
    assert!(s.worker_seen("node7:10", T0 + 50).await.unwrap());
    assert!(!s.worker_seen("nobody:1", T0 + 50).await.unwrap());

    let ws = s.list_workers(T0).await.unwrap();
    assert_eq!(ws.len(), 2);
    assert_eq!(ws[0].info, info("node7:101", 101), "most recently started first");
    let w10 = &ws[1];
    assert_eq!((w10.started_at, w10.last_seen, w10.stopped_at), (T0, T0 + 50, None));
    assert_eq!(
        w10.running.len(),
        1,
        "the completed case is no longer listed: {:?}",
        w10.running
    );
    let r = &w10.running[0];
    assert_eq!(
        (r.case_id, r.sweep_id, r.slot.as_str()),
        (a.lease.case_id, sw.id, "node7:10:0")
    );
    assert_eq!((r.attempt, r.since, r.lease_expires_at), (1, T0 + 10, T0 + 10 + 1000));
    assert_eq!(
        ws[0].running.iter().map(|r| r.case_id).collect::<Vec<_>>(),
        vec![c.lease.case_id]
    );

    s.worker_stopped("node7:101", T0 + 60).await.unwrap();
    let ws = s.list_workers(T0 + 55).await.unwrap();
    assert_eq!(ws.len(), 1, "node7:10 was last seen at T0 + 50");
    assert_eq!((ws[0].info.id.as_str(), ws[0].stopped_at), ("node7:101", Some(T0 + 60)));
    s.register_worker(&info("node7:101", 101), T0 + 70).await.unwrap();
    let ws = s.list_workers(T0 + 55).await.unwrap();
    assert_eq!((ws[0].started_at, ws[0].stopped_at), (T0 + 70, None));
}

/// Many tasks claiming at once through two store handles lease every case exactly once.
pub async fn concurrent_claims_are_exclusive_across<S: Store>(a: &S, b: &S) {
    let n = 60;
    let cases: Vec<(f64, f64)> = (0..n).map(|i| (10.0 + f64::from(i) * 0.1, 20.0)).collect();
    a.create_sweep(&synthetic_sweep("many", &cases, 0, 3), T0)
        .await
        .unwrap();
    let mut tasks = Vec::new();
    for k in 0..8 {
        let s = if k % 2 == 0 { a.clone() } else { b.clone() };
        tasks.push(tokio::spawn(async move {
            let mut got = Vec::new();
            while let Some(c) = s.claim(&format!("w{k}"), T0).await.unwrap() {
                got.push(c.lease.case_id);
            }
            got
        }));
    }
    let mut all = Vec::new();
    for t in tasks {
        all.extend(t.await.unwrap());
    }
    let unique: HashSet<_> = all.iter().collect();
    assert_eq!(all.len(), n as usize);
    assert_eq!(unique.len(), n as usize);
}

/// The same, through one handle.
pub async fn concurrent_claims_are_exclusive<S: Store>(s: &S) {
    concurrent_claims_are_exclusive_across(s, s).await;
}

/// Instantiates the whole suite as `#[tokio::test]`s for a backend; `$fresh` is an async fn
/// returning `(guard, store)`.
#[macro_export]
macro_rules! store_suite {
    ($fresh:path) => {
        $crate::store_suite!(@tests $fresh;
            claim_order_follows_priority,
            completion_is_fenced_by_the_lease_token,
            heartbeats_extend_the_lease,
            failures_back_off_then_discard,
            permanent_failure_discards_at_once,
            cancel_stops_queued_and_running,
            retry_requeues_discarded_and_cancelled,
            release_hands_back_without_counting,
            results_are_reused_by_input_hash,
            long_series_is_stored_in_pieces,
            summaries_and_lookups,
            workers_are_listed_with_their_cases,
            concurrent_claims_are_exclusive,
        );
    };
    (@tests $fresh:path; $($name:ident),* $(,)?) => {
        $(
            #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
            async fn $name() {
                let (_guard, store) = $fresh().await;
                $crate::store::suite::$name(&store).await;
            }
        )*
    };
}
