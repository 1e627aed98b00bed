//! A diagnosis's forward runs as cases on the queue ([`QueueForward`]): each batch of
//! scenarios the diagnosis asks for becomes one sweep per distinct scenario template, its
//! cases are run by whatever workers pull from the store (in-process slots, `ricochet worker`
//! processes on other hosts, Slurm array tasks), and the results come back in order. Every
//! forward run is then queued, leased, fenced, retried and stored like any sweep case, and a
//! forward run whose inputs match a stored result (the same impact under the same candidate
//! parameters, in this diagnosis or an earlier one) is reused rather than rerun.
//!
//! Each scenario is queued as run ([`Scenario::effective`]: the candidate's extensions
//! applied), so a stored result is reused whichever extensions reach the same run (a
//! diagnosis on a cut-cell base reuses the cut-cell runs of one on a penalty base with the
//! `cut_cell_coupling` switch, and its `penalty_coupling` switch the other's baseline).
//! A batch's scenarios differ, within one template, only in the per-case keys (`impact.v0`,
//! `impact.beta`, `sphere.shear_modulus`, `sphere.rigid`); everything else (model, material,
//! coupling, sampling) is the sweep's `scenario` table. The summary of a case is
//! read back from the stored result (`time_series.summary`, the solver's full
//! [`Summary`]), so the diagnosis sees exactly what a local run would give.
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use ricochet_solver::diagnosis::ForwardModel;
use ricochet_solver::metrics::Summary;
use ricochet_solver::run::RunError as SolverRunError;
use ricochet_solver::scenario::Scenario;
use serde_json::{Map, Value, json};

use crate::lease::CaseState;
use crate::lease::now_ms;
use crate::model::ModelRegistry;
use crate::store::Store;
use crate::sweep::{self, Limits};

/// Runs a diagnosis's batches as sweeps on a store's queue (module docs).
pub struct QueueForward<S: Store> {
    store: S,
    runtime: tokio::runtime::Handle,
    models: Arc<ModelRegistry>,
    /// How often the store is polled for the batch's progress.
    pub poll: Duration,
    /// A name prefix for the batch sweeps.
    pub name: String,
    /// Wakes an in-process worker pool when a batch is queued (remote workers poll).
    waker: Option<Arc<tokio::sync::Notify>>,
}

impl<S: Store> std::fmt::Debug for QueueForward<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QueueForward")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl<S: Store> QueueForward<S> {
    /// Forward runs on `store`'s queue; `runtime` runs the store's futures (the caller's
    /// thread blocks on them, so it must not be one of the runtime's own worker threads).
    pub fn new(store: S, runtime: tokio::runtime::Handle, models: Arc<ModelRegistry>, name: &str) -> Self {
        Self {
            store,
            runtime,
            models,
            poll: Duration::from_millis(20),
            name: name.to_owned(),
            waker: None,
        }
    }

    /// Also wake an in-process pool ([`crate::worker::WorkerPool::waker`]) at each batch, so
    /// its idle slots do not wait for their next poll.
    pub fn waking(mut self, waker: Arc<tokio::sync::Notify>) -> Self {
        self.waker = Some(waker);
        self
    }

    async fn run_async(&self, scenarios: &[Scenario]) -> Result<Vec<Result<Summary, SolverRunError>>, String> {
        let mut out: Vec<Option<Result<Summary, SolverRunError>>> = (0..scenarios.len()).map(|_| None).collect();
        // A scenario the solver rejects fails alone, with the solver's words, as a local run
        // does (a sweep with one invalid case would be rejected whole, failing every run of the
        // batch: a sigma point one V0 uncertainty above a scenario's speed limit, say).
        for (k, s) in scenarios.iter().enumerate() {
            if let Err(e) = s.validate().and_then(|()| s.effective().validate()) {
                out[k] = Some(Err(SolverRunError::Scenario(e)));
            }
        }
        let scenarios: Vec<Scenario> = scenarios.iter().map(Scenario::effective).collect();
        // Group by template (the scenario without its per-case keys), keeping batch order.
        let mut groups: BTreeMap<String, (Map<String, Value>, Vec<usize>)> = BTreeMap::new();
        for (k, s) in scenarios.iter().enumerate() {
            if out[k].is_some() {
                continue;
            }
            let template = template_of(s)?;
            let key = sweep::canonical_json(&Value::Object(template.clone()));
            groups.entry(key).or_insert_with(|| (template, Vec::new())).1.push(k);
        }
        let mut sweeps = Vec::with_capacity(groups.len());
        for (g, (template, members)) in groups.into_values().enumerate() {
            let cases: Vec<Value> = members
                .iter()
                .map(|&k| {
                    let s = &scenarios[k];
                    if s.sphere.rigid {
                        json!({ "v0": s.impact.v0, "beta": s.impact.beta, "rigid": true })
                    } else {
                        json!({ "v0": s.impact.v0, "beta": s.impact.beta, "shear_modulus": s.sphere.shear_modulus })
                    }
                })
                .collect();
            let spec = json!({
                "name": format!("{} batch {} ({} runs)", self.name, g + 1, members.len()),
                "scenario": Value::Object(template),
                "cases": cases,
                "max_attempts": 2,
            });
            let limits = Limits {
                max_cases: members.len().max(1),
                ..Limits::default()
            };
            let validated = sweep::validate(&spec, &self.models, &limits).map_err(|e| e.to_string())?;
            let created = self
                .store
                .create_sweep(&validated, now_ms())
                .await
                .map_err(|e| e.to_string())?;
            sweeps.push((created.id, members));
        }
        if let Some(w) = &self.waker {
            w.notify_waiters();
        }
        for (id, members) in sweeps {
            loop {
                let s = self.store.sweep(id).await.map_err(|e| e.to_string())?;
                if s.counts.finished() == s.counts.total() {
                    break;
                }
                tokio::time::sleep(self.poll).await;
            }
            let rows = self.store.cases(id).await.map_err(|e| e.to_string())?;
            for row in rows {
                let k = members[row.ordinal as usize];
                let result = if row.state == CaseState::Completed {
                    let detail = self.store.case(row.id).await.map_err(|e| e.to_string())?;
                    detail
                        .time_series
                        .as_ref()
                        .and_then(|t| t.get("summary"))
                        .and_then(|v| serde_json::from_value::<Summary>(v.clone()).ok())
                        .ok_or_else(|| SolverRunError::Remote {
                            case: row.id,
                            message: "the stored result holds no solver summary".into(),
                        })
                } else {
                    Err(SolverRunError::Remote {
                        case: row.id,
                        message: format!(
                            "{}: {}",
                            row.state.as_str(),
                            row.error.as_deref().unwrap_or("no result")
                        ),
                    })
                };
                out[k] = Some(result);
            }
        }
        Ok(out
            .into_iter()
            .enumerate()
            .map(|(k, r)| {
                r.unwrap_or_else(|| {
                    Err(SolverRunError::Remote {
                        case: -1,
                        message: format!("forward run {k} of the batch came back without a case"),
                    })
                })
            })
            .collect())
    }
}

/// The sweep `scenario` table of a scenario: its JSON with the per-case keys removed.
fn template_of(s: &Scenario) -> Result<Map<String, Value>, String> {
    let Value::Object(mut map) = serde_json::to_value(s).map_err(|e| e.to_string())? else {
        return Err("a scenario serialises to a JSON object".into());
    };
    for (table, key) in [
        ("impact", "v0"),
        ("impact", "beta"),
        ("sphere", "shear_modulus"),
        ("sphere", "rigid"),
    ] {
        if let Some(Value::Object(t)) = map.get_mut(table) {
            t.remove(key);
        }
    }
    Ok(map)
}

impl<S: Store> ForwardModel for QueueForward<S> {
    fn label(&self) -> String {
        format!("queue ({})", self.name)
    }

    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, SolverRunError>> {
        match self.runtime.block_on(self.run_async(scenarios)) {
            Ok(results) => results,
            Err(message) => scenarios
                .iter()
                .map(|_| {
                    Err(SolverRunError::Remote {
                        case: -1,
                        message: format!("queue: {message}"),
                    })
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lease::QueuePolicy;
    use crate::store::SqliteStore;
    use crate::worker::{WorkerConfig, WorkerPool};
    use ricochet_solver::scenario::{Extension, Friction, ModelKind};

    /// Scenarios are queued as run: a base with friction and a frictionless base with the
    /// `interface_friction` extension are one stored run, so the second batch reuses the
    /// first's result (and gets the same summary), while a different run is computed.
    #[test]
    fn the_same_run_through_an_extension_reuses_the_stored_result() {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("q.db").display());
        let store = runtime
            .block_on(SqliteStore::open(&url, QueuePolicy::default()))
            .unwrap();
        let models = Arc::new(ModelRegistry::standard());
        let pool = {
            let _guard = runtime.enter();
            WorkerPool::start(
                store.clone(),
                models.clone(),
                WorkerConfig::new(1, Duration::from_secs(30)),
            )
        };
        let forward = QueueForward::new(store.clone(), runtime.handle().clone(), models, "test").waking(pool.waker());
        let plain = Scenario {
            model: ModelKind::Rom,
            ..Default::default()
        };
        let mut rough = plain.clone();
        rough.coupling.friction = Friction::Coulomb { mu: 0.3 };
        let mut switched = plain.clone();
        switched.extensions = vec![Extension::InterfaceFriction { mu: 0.3 }];

        // Beyond the water's speed limit (Mach 0.1): the solver rejects it.
        let mut too_fast = plain.clone();
        too_fast.water.sound_speed = 400.0;
        too_fast.impact.v0 = 40.5;

        let first = forward.run_batch(std::slice::from_ref(&rough));
        let mut second = forward.run_batch(&[switched, too_fast.clone(), plain]);
        runtime.block_on(pool.shutdown());
        // The invalid scenario fails alone, as a local run does; the others run.
        let local = ricochet_solver::run::run(&too_fast, &Default::default())
            .unwrap_err()
            .to_string();
        let err = second.remove(1).unwrap_err().to_string();
        assert!(err.contains("sound_speed") && err == local, "{err} vs {local}");
        let first = first[0].as_ref().expect("the first run");
        assert_eq!(second[0].as_ref().expect("the reused run"), first);
        assert_ne!(second[1].as_ref().expect("the frictionless run"), first);
        let mut sweeps = runtime.block_on(store.list_sweeps()).unwrap();
        sweeps.sort_by_key(|s| s.id);
        let reused: Vec<u64> = sweeps.iter().map(|s| s.reused).collect();
        // The first batch computes its run; of the second, the switched run is reused and
        // the frictionless one computed (each batch one sweep per template).
        assert_eq!(reused.iter().sum::<u64>(), 1, "{sweeps:?}");
        assert_eq!(reused[0], 0, "{sweeps:?}");
    }
}
