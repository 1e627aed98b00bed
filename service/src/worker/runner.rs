//! Running one claimed case: the model on a blocking thread under `catch_unwind`, the
//! lease renewed by heartbeats meanwhile, cancellation passed to the model through its
//! [`CancelFlag`], and the end recorded in the store, fenced by the lease token.
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::time::Duration;

use ricochet_solver::cost::CostLimits;
use tokio::sync::watch;
use tokio::time::{MissedTickBehavior, interval_at};

use crate::lease::AfterFailure;
use crate::model::{CancelFlag, CaseRunner, ResolvedCase, RunError};
use crate::store::{Claim, Store, StoreError};

/// How a claimed case ended on this worker.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseEnd {
    /// Result stored.
    Completed,
    /// Failed: retryable or discarded.
    Failed(AfterFailure),
    /// Stopped on the user's cancel request.
    Cancelled,
    /// Handed back unrun or half-run because the worker is shutting down.
    Released,
    /// The lease was lost (expired and rescued); whatever this worker had is dropped.
    LeaseLost,
    /// The store could not record the end; the lease will expire and the case be rescued.
    StoreError(String),
}

/// Why this worker raised the cancel flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StopReason {
    User,
    Shutdown,
    LeaseLost,
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_owned()
    }
}

/// Runs a claimed case to its end. Call inside a span that carries the case id.
pub async fn run_claim<S: Store>(
    store: &S,
    runner: &Arc<dyn CaseRunner>,
    claim: Claim,
    heartbeat: Duration,
    limits: &CostLimits,
    shutdown: &mut watch::Receiver<bool>,
) -> CaseEnd {
    let lease = claim.lease.clone();
    let case: ResolvedCase = match serde_json::from_str(&claim.input) {
        Ok(c) => c,
        Err(e) => {
            let msg = format!("stored input is not a resolved case: {e}");
            tracing::error!("{msg}");
            return record_failure(store, &lease, &msg, true).await;
        }
    };
    // Checked again here: the case may have been stored by an older build or under other
    // limits, and running it could take this process down.
    if let Err(e) = runner.check_cost(&case, limits) {
        let msg = format!("not run: {e}");
        tracing::warn!("{msg}");
        return record_failure(store, &lease, &msg, true).await;
    }
    tracing::info!(
        v0 = case.v0,
        beta = case.beta,
        stiffness = %case.stiffness_label(),
        model = case.model(),
        "claimed (attempt {})",
        claim.attempt
    );
    let cancel = CancelFlag::new();
    let span = tracing::Span::current();
    let mut task = tokio::task::spawn_blocking({
        let runner = Arc::clone(runner);
        let cancel = cancel.clone();
        move || {
            let _entered = span.enter();
            std::panic::catch_unwind(AssertUnwindSafe(|| runner.run(&case, &cancel)))
        }
    });
    let mut ticks = interval_at(tokio::time::Instant::now() + heartbeat, heartbeat);
    ticks.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let mut stop: Option<StopReason> = None;
    if *shutdown.borrow() {
        cancel.cancel();
        stop = Some(StopReason::Shutdown);
    }
    let joined = loop {
        tokio::select! {
            joined = &mut task => break joined,
            _ = ticks.tick() => match store.heartbeat(&lease, store.now_ms()).await {
                Ok(ack) => {
                    if ack.cancel_requested && stop.is_none() {
                        tracing::info!("cancel requested; asking the model to stop");
                        cancel.cancel();
                        stop = Some(StopReason::User);
                    }
                }
                Err(StoreError::LeaseLost { .. }) => {
                    tracing::warn!("lease lost (the case was rescued elsewhere); stopping the model");
                    cancel.cancel();
                    stop = Some(StopReason::LeaseLost);
                }
                Err(e) => tracing::warn!("heartbeat failed: {e}"),
            },
            changed = shutdown.changed(), if stop.is_none() => {
                if changed.is_err() || *shutdown.borrow() {
                    tracing::info!("shutting down; asking the model to stop so the case can be handed back");
                    cancel.cancel();
                    stop = Some(StopReason::Shutdown);
                }
            }
        }
    };
    let now = store.now_ms();
    match joined {
        Err(join_error) => {
            let msg = format!("the run's thread failed: {join_error}");
            tracing::error!("{msg}");
            record_failure(store, &lease, &msg, false).await
        }
        Ok(Err(panic)) => {
            let msg = format!("the model panicked: {}", panic_message(panic.as_ref()));
            tracing::error!("{msg}");
            record_failure(store, &lease, &msg, false).await
        }
        Ok(Ok(Ok(output))) => {
            if let Some(metric) = output.metrics.first_non_finite() {
                let msg = format!("the model returned a non-finite {metric}");
                tracing::error!("{msg}");
                return record_failure(store, &lease, &msg, true).await;
            }
            match store.complete(&lease, &output, now).await {
                Ok(()) => {
                    tracing::info!(
                        outcome = output.metrics.outcome.name(),
                        wall_time = output.wall_time,
                        "completed"
                    );
                    CaseEnd::Completed
                }
                Err(StoreError::LeaseLost { .. }) => {
                    tracing::warn!("result not recorded: the lease was lost and the case rescued (fenced)");
                    CaseEnd::LeaseLost
                }
                Err(e) => {
                    tracing::error!("could not record the result: {e}");
                    CaseEnd::StoreError(e.to_string())
                }
            }
        }
        Ok(Ok(Err(RunError::Cancelled))) => match stop {
            Some(StopReason::Shutdown) => match store.release(&lease, now).await {
                Ok(()) => {
                    tracing::info!("handed back to the queue");
                    CaseEnd::Released
                }
                Err(StoreError::LeaseLost { .. }) => CaseEnd::LeaseLost,
                Err(e) => CaseEnd::StoreError(e.to_string()),
            },
            Some(StopReason::User) => match store.mark_cancelled(&lease, now).await {
                Ok(()) => {
                    tracing::info!("cancelled");
                    CaseEnd::Cancelled
                }
                Err(StoreError::LeaseLost { .. }) => CaseEnd::LeaseLost,
                Err(e) => CaseEnd::StoreError(e.to_string()),
            },
            Some(StopReason::LeaseLost) => CaseEnd::LeaseLost,
            None => {
                record_failure(
                    store,
                    &lease,
                    "the model reported a cancellation nobody asked for",
                    true,
                )
                .await
            }
        },
        Ok(Ok(Err(RunError::Failed { message, permanent }))) => {
            tracing::warn!(permanent, "failed: {message}");
            record_failure(store, &lease, &message, permanent).await
        }
    }
}

async fn record_failure<S: Store>(store: &S, lease: &crate::store::Lease, msg: &str, permanent: bool) -> CaseEnd {
    match store.fail(lease, msg, permanent, store.now_ms()).await {
        Ok(after) => {
            match after {
                AfterFailure::Retryable { available_at } => {
                    tracing::info!("retryable in {} ms", available_at - store.now_ms())
                }
                AfterFailure::Discarded => tracing::warn!("discarded"),
            }
            CaseEnd::Failed(after)
        }
        Err(StoreError::LeaseLost { .. }) => CaseEnd::LeaseLost,
        Err(e) => {
            tracing::error!("could not record the failure: {e}");
            CaseEnd::StoreError(e.to_string())
        }
    }
}
