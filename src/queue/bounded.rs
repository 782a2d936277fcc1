//! A store whose every operation answers within a bound: a database that stops answering
//! (a partition, a restart) turns into [`StoreError::TimedOut`] after the bound instead of
//! a request that hangs for the whole outage. Dropping a timed-out query closes its
//! connection; the pool opens another.

use super::model::*;
use super::store::{
    Counts, JobStore, Page, Release, Signal, StoreError, StoreResult, StoredResult,
};
use async_trait::async_trait;
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::broadcast;

pub struct Bounded {
    inner: Arc<dyn JobStore>,
    limit: Duration,
}

impl Bounded {
    pub fn new(inner: Arc<dyn JobStore>, limit: Duration) -> Bounded {
        Bounded { inner, limit }
    }

    async fn within<T>(&self, op: impl Future<Output = StoreResult<T>>) -> StoreResult<T> {
        tokio::time::timeout(self.limit, op)
            .await
            .unwrap_or(Err(StoreError::TimedOut(self.limit)))
    }
}

#[async_trait]
impl JobStore for Bounded {
    async fn insert(&self, job: NewJob, max_queued: i64) -> StoreResult<Inserted> {
        self.within(self.inner.insert(job, max_queued)).await
    }

    async fn find_by_key(
        &self,
        tenant: &str,
        key: &str,
        request_hash: &str,
    ) -> StoreResult<Option<Inserted>> {
        self.within(self.inner.find_by_key(tenant, key, request_hash))
            .await
    }

    async fn get(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        self.within(self.inner.get(tenant, id)).await
    }

    async fn result(&self, tenant: &str, id: &str) -> StoreResult<Option<String>> {
        self.within(self.inner.result(tenant, id)).await
    }

    async fn stored_result(&self, tenant: &str, id: &str) -> StoreResult<Option<StoredResult>> {
        self.within(self.inner.stored_result(tenant, id)).await
    }

    async fn document(&self, tenant: &str, id: &str) -> StoreResult<Option<String>> {
        self.within(self.inner.document(tenant, id)).await
    }

    async fn list(&self, query: &ListQuery) -> StoreResult<Page> {
        self.within(self.inner.list(query)).await
    }

    async fn claim_within(
        &self,
        worker: &str,
        lease_ms: i64,
        max_running_per_tenant: i64,
    ) -> StoreResult<Option<Claim>> {
        self.within(
            self.inner
                .claim_within(worker, lease_ms, max_running_per_tenant),
        )
        .await
    }

    async fn heartbeat(&self, id: &str, attempt: i64, lease_ms: i64) -> StoreResult<Heartbeat> {
        self.within(self.inner.heartbeat(id, attempt, lease_ms))
            .await
    }

    async fn progress(&self, id: &str, attempt: i64, progress: &JobProgress) -> StoreResult<bool> {
        self.within(self.inner.progress(id, attempt, progress))
            .await
    }

    /// Not bounded: a large result may take a while to write, and the lease (fenced on
    /// the attempt) already covers a store that never answers.
    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        result: StoredResult,
        progress: &JobProgress,
    ) -> StoreResult<bool> {
        self.inner.complete(id, attempt, result, progress).await
    }

    fn prepare_result(&self, json: String) -> StoredResult {
        self.inner.prepare_result(json)
    }

    async fn fail(&self, id: &str, attempt: i64, error: &JobError) -> StoreResult<bool> {
        self.within(self.inner.fail(id, attempt, error)).await
    }

    async fn mark_cancelled(&self, id: &str, attempt: i64) -> StoreResult<bool> {
        self.within(self.inner.mark_cancelled(id, attempt)).await
    }

    async fn release(&self, id: &str, attempt: i64, how: Release) -> StoreResult<bool> {
        self.within(self.inner.release(id, attempt, how)).await
    }

    async fn cancel(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        self.within(self.inner.cancel(tenant, id)).await
    }

    async fn rescue_expired(&self, max_attempts: i64) -> StoreResult<u64> {
        self.within(self.inner.rescue_expired(max_attempts)).await
    }

    async fn counts(&self) -> StoreResult<Counts> {
        self.within(self.inner.counts()).await
    }

    /// Not bounded: a batch delete on a large table is slow, never urgent.
    async fn prune(&self, finished_before_ms: i64, batch: i64) -> StoreResult<u64> {
        self.inner.prune(finished_before_ms, batch).await
    }

    fn signals(&self) -> Option<broadcast::Receiver<Signal>> {
        self.inner.signals()
    }

    fn submission_transactions(&self) -> Option<u64> {
        self.inner.submission_transactions()
    }
}
