//! Group commit of submissions, for every backend: a submission joins the pending ones,
//! and whichever gets the commit turn first stores every pending one in one transaction
//! (one WAL flush for all, and on PostgreSQL one pass through the cross-node insert lock)
//! and answers each; a submission a group commit took while it waited finds its answer
//! ready.
//!
//! A backend whose commit is not durable when it returns (SQLite's WAL written but not
//! yet fsynced, [`Batch::sync`]) makes it durable after the turn is passed on, so the
//! next writer does not wait for the disk; each submission is answered only then.
//!
//! The commit runs in a task of its own, so a client that goes away cannot cut it off
//! halfway for the others. A submission whose caller went away before its group commit
//! began (a request that timed out waiting for its turn) is left out: it is not stored
//! behind the back of a client that was told it failed.

use super::model::NewJob;
use super::row::{JobRow, now_ms};
use super::store::{StoreError, StoreResult};
use async_trait::async_trait;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use tokio::sync::oneshot;

/// A submission waiting for a group commit, and where its outcome goes.
pub(super) struct Pending {
    pub job: NewJob,
    pub max_queued: i64,
    pub created_at: i64,
    done: oneshot::Sender<StoreResult<Option<JobRow>>>,
}

/// How a backend stores submissions.
#[async_trait]
pub(super) trait Batch: Send + Sync + 'static {
    /// Every submission of `batch` in one transaction, in order, so each one's queue-depth
    /// check sees those before it: a row for each stored, None for each refused (the queue
    /// was full, or its idempotency key was taken).
    async fn store(&self, batch: &[Pending]) -> StoreResult<Vec<Option<JobRow>>>;

    /// Makes what [`Batch::store`] committed durable, once the turn is passed on; nothing
    /// for a backend whose commit is durable when it returns.
    async fn sync(&self) -> StoreResult<()> {
        Ok(())
    }
}

pub(super) struct GroupCommit<B> {
    backend: Arc<B>,
    pending: std::sync::Mutex<Vec<Pending>>,
    /// Held by the group commit under way (on SQLite, the turn every write takes).
    turn: Arc<tokio::sync::Mutex<()>>,
    /// Transactions submissions were stored in so far.
    commits: Arc<AtomicU64>,
}

impl<B: Batch> GroupCommit<B> {
    pub fn new(backend: B, turn: Arc<tokio::sync::Mutex<()>>) -> GroupCommit<B> {
        GroupCommit {
            backend: Arc::new(backend),
            pending: Default::default(),
            turn,
            commits: Default::default(),
        }
    }

    /// Transactions submissions were stored in: fewer than the submissions when they
    /// arrive while one commits.
    pub fn commits(&self) -> u64 {
        self.commits.load(Ordering::Relaxed)
    }

    /// Stores `job` unless the queue already holds `max_queued` jobs: its row, or None
    /// when it was refused.
    pub async fn submit(&self, job: NewJob, max_queued: i64) -> StoreResult<Option<JobRow>> {
        let (done, mut answer) = oneshot::channel();
        self.pending
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(Pending {
                job,
                max_queued,
                created_at: now_ms(),
                done,
            });
        let turn = self.turn.clone().lock_owned().await;
        // A group commit holds the turn until it has answered every submission it took.
        if let Ok(taken) = answer.try_recv() {
            return taken;
        }
        let batch = std::mem::take(&mut *self.pending.lock().unwrap_or_else(|e| e.into_inner()));
        let (backend, commits) = (self.backend.clone(), self.commits.clone());
        let commit = tokio::spawn(async move {
            commit(&*backend, batch, turn, &commits).await;
        });
        let _ = commit.await;
        answer
            .await
            .map_err(|_| StoreError::Corrupt("the group commit ended without an answer".into()))?
    }
}

/// Stores `batch` in one transaction, passes the turn on, makes the transaction durable
/// and answers each submission; when the transaction fails, each is tried on its own
/// (the turn still held), so each gets its own error.
async fn commit<B: Batch>(
    backend: &B,
    mut batch: Vec<Pending>,
    turn: tokio::sync::OwnedMutexGuard<()>,
    commits: &AtomicU64,
) {
    batch.retain(|p| !p.done.is_closed());
    if batch.is_empty() {
        return;
    }
    match backend.store(&batch).await {
        Ok(rows) if rows.len() == batch.len() => {
            commits.fetch_add(1, Ordering::Relaxed);
            drop(turn);
            match backend.sync().await {
                Ok(()) => {
                    for (p, row) in batch.into_iter().zip(rows) {
                        let _ = p.done.send(Ok(row));
                    }
                }
                Err(e) => {
                    // Committed but not known to be on disk: fsync failed, and the pages
                    // it could not write may be lost. Each submission is told so.
                    tracing::error!(error = %e, submissions = batch.len(), "making a group commit durable failed");
                    for p in batch {
                        let lost = std::io::Error::other(format!("making the commit durable: {e}"));
                        let _ = p
                            .done
                            .send(Err(StoreError::Database(sqlx::Error::Io(lost))));
                    }
                }
            }
        }
        together => {
            let error = match together {
                Ok(rows) => format!("{} rows for {} submissions", rows.len(), batch.len()),
                Err(e) => e.to_string(),
            };
            tracing::warn!(%error, submissions = batch.len(), "group commit failed; each submission alone");
            for p in batch {
                let mut alone = backend.store(std::slice::from_ref(&p)).await;
                if alone.is_ok()
                    && let Err(e) = backend.sync().await
                {
                    alone = Err(e);
                }
                commits.fetch_add(1, Ordering::Relaxed);
                let _ = p.done.send(alone.and_then(|rows| {
                    rows.into_iter().next().ok_or_else(|| {
                        StoreError::Corrupt("a submission stored without an answer".into())
                    })
                }));
            }
            drop(turn);
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::domain::JobKind;
    use std::time::Duration;

    /// Records the batches it is given; stores all but the ids it is told to refuse, and
    /// fails any batch holding an id it is told to fail on.
    #[derive(Default)]
    struct Recorder {
        batches: std::sync::Mutex<Vec<Vec<String>>>,
        fail_on: Option<&'static str>,
        /// When set, each sync takes a permit first (none are given until the test does).
        sync_gate: Option<Arc<tokio::sync::Semaphore>>,
        /// Each sync fails.
        sync_fails: bool,
        syncs: AtomicU64,
    }

    #[async_trait]
    impl Batch for Recorder {
        async fn store(&self, batch: &[Pending]) -> StoreResult<Vec<Option<JobRow>>> {
            let ids: Vec<String> = batch.iter().map(|p| p.job.id.clone()).collect();
            self.batches.lock().unwrap().push(ids.clone());
            if let Some(bad) = self.fail_on
                && ids.iter().any(|id| id == bad)
            {
                return Err(StoreError::Corrupt(format!("{bad} refused")));
            }
            Ok(batch.iter().map(|_| None).collect())
        }

        async fn sync(&self) -> StoreResult<()> {
            if let Some(gate) = &self.sync_gate {
                gate.acquire().await.unwrap().forget();
            }
            self.syncs.fetch_add(1, Ordering::SeqCst);
            if self.sync_fails {
                return Err(StoreError::Database(sqlx::Error::Io(
                    std::io::Error::other("fsync failed"),
                )));
            }
            Ok(())
        }
    }

    /// A submission of kind `JobKind::ALL[0]` whose request hash is its id.
    pub(crate) fn job(id: &str) -> NewJob {
        NewJob {
            id: id.into(),
            tenant: "t".into(),
            kind: JobKind::ALL[0],
            document: "{}".into(),
            idempotency_key: None,
            request_hash: id.into(),
            name: None,
        }
    }

    fn group(recorder: Recorder) -> (Arc<GroupCommit<Recorder>>, Arc<tokio::sync::Mutex<()>>) {
        let turn = Arc::new(tokio::sync::Mutex::new(()));
        (Arc::new(GroupCommit::new(recorder, turn.clone())), turn)
    }

    /// Starts a submission and lets it queue behind the held turn.
    async fn queued(
        g: &Arc<GroupCommit<Recorder>>,
        id: &'static str,
    ) -> tokio::task::JoinHandle<StoreResult<Option<JobRow>>> {
        let g = g.clone();
        let task = tokio::spawn(async move { g.submit(job(id), 10).await });
        tokio::time::sleep(Duration::from_millis(20)).await;
        task
    }

    #[tokio::test]
    async fn submissions_waiting_together_share_one_transaction() {
        let (g, turn) = group(Recorder::default());
        let held = turn.lock().await;
        let tasks = [
            queued(&g, "a").await,
            queued(&g, "b").await,
            queued(&g, "c").await,
        ];
        drop(held);
        for t in tasks {
            assert!(t.await.unwrap().unwrap().is_none());
        }
        let batches = g.backend.batches.lock().unwrap().clone();
        assert_eq!(batches, vec![vec!["a", "b", "c"]]);
        assert_eq!(g.commits(), 1);
    }

    /// The turn is passed on once the transaction is committed, before it is made
    /// durable; each submission is answered only after its sync.
    #[tokio::test]
    async fn the_next_writer_goes_on_while_a_commit_is_made_durable() {
        let gate = Arc::new(tokio::sync::Semaphore::new(0));
        let (g, turn) = group(Recorder {
            sync_gate: Some(gate.clone()),
            ..Default::default()
        });
        let a = {
            let g = g.clone();
            tokio::spawn(async move { g.submit(job("a"), 10).await })
        };
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(g.backend.batches.lock().unwrap().len(), 1, "stored");
        let next_writer = tokio::time::timeout(Duration::from_secs(5), turn.lock()).await;
        assert!(next_writer.is_ok(), "the turn is free while the sync waits");
        drop(next_writer);
        assert!(!a.is_finished(), "answered before its commit was durable");
        assert_eq!(g.backend.syncs.load(Ordering::SeqCst), 0);
        gate.add_permits(1);
        assert!(a.await.unwrap().unwrap().is_none());
        assert_eq!(g.backend.syncs.load(Ordering::SeqCst), 1);
    }

    /// A commit that could not be made durable is reported to every submission in it as
    /// the store being unavailable (a 503, to retry), never as stored.
    #[tokio::test]
    async fn a_failed_sync_fails_every_submission_of_its_commit() {
        let (g, turn) = group(Recorder {
            sync_fails: true,
            ..Default::default()
        });
        let held = turn.lock().await;
        let (a, b) = (queued(&g, "a").await, queued(&g, "b").await);
        drop(held);
        for t in [a, b] {
            let e = t.await.unwrap().unwrap_err();
            assert!(e.is_unavailable(), "{e}");
        }
        assert_eq!(
            g.backend.syncs.load(Ordering::SeqCst),
            1,
            "one sync for the group"
        );
    }

    #[tokio::test]
    async fn a_submission_whose_caller_left_before_its_commit_is_not_stored() {
        let (g, turn) = group(Recorder::default());
        let held = turn.lock().await;
        let (a, gone, c) = (
            queued(&g, "a").await,
            queued(&g, "gone").await,
            queued(&g, "c").await,
        );
        gone.abort();
        assert!(gone.await.unwrap_err().is_cancelled());
        drop(held);
        a.await.unwrap().unwrap();
        c.await.unwrap().unwrap();
        let batches = g.backend.batches.lock().unwrap().clone();
        assert_eq!(batches, vec![vec!["a", "c"]]);
    }

    #[tokio::test]
    async fn a_failed_transaction_gives_each_submission_its_own_answer() {
        let (g, turn) = group(Recorder {
            fail_on: Some("bad"),
            ..Default::default()
        });
        let held = turn.lock().await;
        let tasks = [
            queued(&g, "a").await,
            queued(&g, "bad").await,
            queued(&g, "c").await,
        ];
        drop(held);
        let answers: Vec<bool> = futures_util::future::join_all(tasks)
            .await
            .into_iter()
            .map(|t| t.unwrap().is_ok())
            .collect();
        assert_eq!(answers, [true, false, true]);
        let batches = g.backend.batches.lock().unwrap().clone();
        assert_eq!(
            batches,
            vec![vec!["a", "bad", "c"], vec!["a"], vec!["bad"], vec!["c"]]
        );
        assert_eq!(g.commits(), 3);
    }
}
