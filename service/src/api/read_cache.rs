//! A per-sweep cache of case rows for the reads that load a whole sweep (phase maps, case
//! lists, CSV), so that many readers of one sweep cost one query per change, not one per
//! request.
//!
//! An entry is the sweep's rows together with the sweep's state counts when they were read.
//! A read first asks the store for the sweep's summary (one small aggregate query); while its
//! counts are the entry's, the rows are served from memory. The counts move with every
//! transition a case makes that a phase map can see (the next completed case, a discard, a
//! cancel, a retry), so the entry is invalidated by exactly those. Rows whose attempts can
//! change without moving the counts (a running sweep's list) are cached only once the sweep
//! has finished: a finished sweep changes only through a retry, which moves the counts.
//!
//! At most [`MAX_SWEEPS`] sweeps are kept; the least recently used is dropped first.
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::store::{CaseRow, StateCounts, Store, StoreError};

/// Sweeps kept in memory.
pub const MAX_SWEEPS: usize = 64;

#[derive(Debug)]
struct Entry {
    counts: StateCounts,
    rows: Arc<Vec<CaseRow>>,
    used: u64,
}

/// The cache (cheap to clone; shared by every handler).
#[derive(Debug, Clone, Default)]
pub struct ReadCache {
    inner: Arc<Mutex<Inner>>,
}

#[derive(Debug, Default)]
struct Inner {
    entries: HashMap<i64, Entry>,
    clock: u64,
    hits: u64,
    misses: u64,
}

/// What a read through the cache was for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Use {
    /// Only the completed cases' metrics matter (phase maps): cached while the counts hold.
    Metrics,
    /// Every row's state and attempts matter (case lists): cached once the sweep finished.
    Rows,
}

impl ReadCache {
    /// The sweep's rows, from memory while still current (module docs), else from `store`.
    pub async fn cases<S: Store>(&self, store: &S, sweep_id: i64, usage: Use) -> Result<Arc<Vec<CaseRow>>, StoreError> {
        let counts = store.sweep(sweep_id).await?.counts;
        let cacheable = match usage {
            Use::Metrics => true,
            Use::Rows => counts.finished() == counts.total(),
        };
        if cacheable {
            let mut g = self.inner.lock().expect("the cache lock is never poisoned");
            g.clock += 1;
            let now = g.clock;
            if let Some(e) = g.entries.get_mut(&sweep_id)
                && e.counts == counts
            {
                e.used = now;
                let rows = e.rows.clone();
                g.hits += 1;
                return Ok(rows);
            }
            g.misses += 1;
        }
        let rows = Arc::new(store.cases(sweep_id).await?);
        // Cache only what matches the counts read before it (a transition in between is
        // then seen as a change at the next read).
        let fresh = store.sweep(sweep_id).await?.counts;
        if fresh == counts {
            let mut g = self.inner.lock().expect("the cache lock is never poisoned");
            g.clock += 1;
            let used = g.clock;
            if g.entries.len() >= MAX_SWEEPS && !g.entries.contains_key(&sweep_id) {
                let oldest: Option<i64> = g.entries.iter().min_by_key(|(_, e)| e.used).map(|(k, _)| *k);
                if let Some(oldest) = oldest {
                    g.entries.remove(&oldest);
                }
            }
            g.entries.insert(
                sweep_id,
                Entry {
                    counts,
                    rows: rows.clone(),
                    used,
                },
            );
        }
        Ok(rows)
    }

    /// (hits, misses) so far.
    pub fn stats(&self) -> (u64, u64) {
        let g = self.inner.lock().expect("the cache lock is never poisoned");
        (g.hits, g.misses)
    }
}
