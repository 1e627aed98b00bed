//! The store a database URL names: `sqlite://FILE` (the embedded default, one host) or
//! `postgres://USER@HOST:PORT/DB` (one queue for workers on many hosts). One enum that
//! delegates every [`Store`] method, so the worker pool, the API and the CLI stay generic
//! over `S: Store` and there is one code path for both backends.
use super::{
    CancelSummary, CaseDetail, CaseRow, Claim, DesignRow, HeartbeatAck, Lease, PostgresStore, SqliteStore, StateCounts,
    Store, StoreError, SweepCreated, SweepSummary, WorkerInfo, WorkerRow,
};
use crate::lease::{AfterFailure, QueuePolicy};
use crate::model::CaseOutput;
use crate::sweep::ValidatedSweep;

/// Either backend.
#[derive(Debug, Clone)]
pub enum AnyStore {
    /// A file on this host.
    Sqlite(SqliteStore),
    /// A server shared by many hosts.
    Postgres(PostgresStore),
}

/// Which backend a URL names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// `sqlite:...`
    Sqlite,
    /// `postgres://...` or `postgresql://...`
    Postgres,
}

impl Backend {
    /// The backend of `url`, or why there is none.
    pub fn of_url(url: &str) -> Result<Backend, StoreError> {
        if url.starts_with("sqlite:") {
            Ok(Backend::Sqlite)
        } else if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            Ok(Backend::Postgres)
        } else {
            Err(StoreError::BadUrl {
                url: url.to_owned(),
                reason: "expected sqlite://FILE or postgres://USER@HOST:PORT/DATABASE".into(),
            })
        }
    }
}

impl AnyStore {
    /// Opens the store `url` names and runs its migrations. `max_connections` bounds the
    /// Postgres pool, and SQLite's pool of readers (beside its one writer).
    pub async fn open(url: &str, policy: QueuePolicy, max_connections: u32) -> Result<AnyStore, StoreError> {
        Ok(match Backend::of_url(url)? {
            Backend::Sqlite => AnyStore::Sqlite(SqliteStore::open_with(url, policy, max_connections).await?),
            Backend::Postgres => AnyStore::Postgres(PostgresStore::open_with(url, policy, max_connections).await?),
        })
    }

    /// `sqlite` or `postgres`.
    pub fn backend_name(&self) -> &'static str {
        match self {
            AnyStore::Sqlite(_) => "sqlite",
            AnyStore::Postgres(_) => "postgres",
        }
    }

    /// The store's clock minus this host's, ms (0 for SQLite: it is this host's clock).
    pub fn clock_offset_ms(&self) -> i64 {
        match self {
            AnyStore::Sqlite(_) => 0,
            AnyStore::Postgres(p) => p.clock_offset_ms(),
        }
    }

    /// Closes the connections.
    pub async fn close(&self) {
        match self {
            AnyStore::Sqlite(s) => s.close().await,
            AnyStore::Postgres(p) => p.close().await,
        }
    }
}

/// `delegate!(self, s => s.method(args))` runs the call on whichever backend this is.
macro_rules! delegate {
    ($self:ident, $s:ident => $call:expr) => {
        match $self {
            AnyStore::Sqlite($s) => $call.await,
            AnyStore::Postgres($s) => $call.await,
        }
    };
}

impl Store for AnyStore {
    fn policy(&self) -> QueuePolicy {
        match self {
            AnyStore::Sqlite(s) => s.policy(),
            AnyStore::Postgres(p) => p.policy(),
        }
    }

    fn now_ms(&self) -> i64 {
        match self {
            AnyStore::Sqlite(s) => s.now_ms(),
            AnyStore::Postgres(p) => p.now_ms(),
        }
    }

    async fn create_sweep(&self, sweep: &ValidatedSweep, now: i64) -> Result<SweepCreated, StoreError> {
        delegate!(self, s => s.create_sweep(sweep, now))
    }

    async fn claim(&self, worker: &str, now: i64) -> Result<Option<Claim>, StoreError> {
        delegate!(self, s => s.claim(worker, now))
    }

    async fn heartbeat(&self, lease: &Lease, now: i64) -> Result<HeartbeatAck, StoreError> {
        delegate!(self, s => s.heartbeat(lease, now))
    }

    async fn complete(&self, lease: &Lease, output: &CaseOutput, now: i64) -> Result<(), StoreError> {
        delegate!(self, s => s.complete(lease, output, now))
    }

    async fn fail(&self, lease: &Lease, error: &str, permanent: bool, now: i64) -> Result<AfterFailure, StoreError> {
        delegate!(self, s => s.fail(lease, error, permanent, now))
    }

    async fn release(&self, lease: &Lease, now: i64) -> Result<(), StoreError> {
        delegate!(self, s => s.release(lease, now))
    }

    async fn mark_cancelled(&self, lease: &Lease, now: i64) -> Result<(), StoreError> {
        delegate!(self, s => s.mark_cancelled(lease, now))
    }

    async fn rescue_expired(&self, now: i64) -> Result<u64, StoreError> {
        delegate!(self, s => s.rescue_expired(now))
    }

    async fn cancel_sweep(&self, sweep_id: i64, now: i64) -> Result<CancelSummary, StoreError> {
        delegate!(self, s => s.cancel_sweep(sweep_id, now))
    }

    async fn retry_sweep(&self, sweep_id: i64, now: i64) -> Result<u64, StoreError> {
        delegate!(self, s => s.retry_sweep(sweep_id, now))
    }

    async fn list_sweeps(&self) -> Result<Vec<SweepSummary>, StoreError> {
        delegate!(self, s => s.list_sweeps())
    }

    async fn sweep(&self, sweep_id: i64) -> Result<SweepSummary, StoreError> {
        delegate!(self, s => s.sweep(sweep_id))
    }

    async fn cases(&self, sweep_id: i64) -> Result<Vec<CaseRow>, StoreError> {
        delegate!(self, s => s.cases(sweep_id))
    }

    async fn design_rows(&self, sweep_id: i64) -> Result<Vec<DesignRow>, StoreError> {
        delegate!(self, s => s.design_rows(sweep_id))
    }

    async fn case_head(&self, case_id: i64) -> Result<(CaseDetail, Option<i64>), StoreError> {
        delegate!(self, s => s.case_head(case_id))
    }

    async fn series_chunks(&self, result_id: i64, from: i64, count: i64) -> Result<Vec<String>, StoreError> {
        delegate!(self, s => s.series_chunks(result_id, from, count))
    }

    async fn queue_counts(&self) -> Result<StateCounts, StoreError> {
        delegate!(self, s => s.queue_counts())
    }

    async fn register_worker(&self, info: &WorkerInfo, now: i64) -> Result<(), StoreError> {
        delegate!(self, s => s.register_worker(info, now))
    }

    async fn worker_seen(&self, id: &str, now: i64) -> Result<bool, StoreError> {
        delegate!(self, s => s.worker_seen(id, now))
    }

    async fn worker_stopped(&self, id: &str, now: i64) -> Result<(), StoreError> {
        delegate!(self, s => s.worker_stopped(id, now))
    }

    async fn list_workers(&self, seen_after: i64) -> Result<Vec<WorkerRow>, StoreError> {
        delegate!(self, s => s.list_workers(seen_after))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::scratch_schema::{ScratchSchema, test_postgres_url};

    /// The URL's scheme picks the backend; anything else is refused naming the forms.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_url_picks_the_backend() {
        let dir = tempfile::tempdir().unwrap();
        let sqlite = format!("sqlite://{}", dir.path().join("a.db").display());
        let s = AnyStore::open(&sqlite, QueuePolicy::default(), 4).await.unwrap();
        assert_eq!((s.backend_name(), s.clock_offset_ms()), ("sqlite", 0));
        let schema = ScratchSchema::create(&test_postgres_url()).await;
        let p = AnyStore::open(schema.url(), QueuePolicy::default(), 4).await.unwrap();
        assert_eq!(p.backend_name(), "postgres");
        p.close().await;
        for bad in ["mysql://x/y", "ricochet.db", "http://localhost"] {
            let e = AnyStore::open(bad, QueuePolicy::default(), 4).await.unwrap_err();
            assert!(
                matches!(&e, StoreError::BadUrl { reason, .. } if reason.contains("postgres://")),
                "{bad}: {e}"
            );
        }
    }

    async fn fresh_postgres() -> (ScratchSchema, AnyStore) {
        let schema = ScratchSchema::create(&test_postgres_url()).await;
        let store = AnyStore::open(schema.url(), crate::store::suite::POLICY, 8)
            .await
            .unwrap();
        (schema, store)
    }

    /// Through the enum too (one test of the suite per backend is enough to show the
    /// delegation; the suite itself runs on each store directly).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_suite_passes_through_the_enum() {
        let (_g, s) = fresh_postgres().await;
        crate::store::suite::completion_is_fenced_by_the_lease_token(&s).await;
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("q.db").display());
        let s = AnyStore::open(&url, crate::store::suite::POLICY, 8).await.unwrap();
        crate::store::suite::completion_is_fenced_by_the_lease_token(&s).await;
    }
}
