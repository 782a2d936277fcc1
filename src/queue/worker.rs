//! Workers: claim a job, run it on the blocking pool, heartbeat its lease, publish its
//! progress, and record its outcome fenced on the claimed attempt.

use super::model::*;
use super::store::{JobStore, Release, Signal};
use crate::domain::{ErrorCode, Limits};
use crate::kinds::Failure;
use crate::pipeline::{Control, Progress};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{Notify, Semaphore, broadcast, watch};
use tracing::Instrument;

/// A change to a job, published in-process for long-polls and event streams.
#[derive(Debug, Clone, PartialEq)]
pub struct JobEvent {
    pub id: String,
    pub status: Status,
    pub progress: JobProgress,
}

#[derive(Debug, Clone)]
pub struct WorkerConfig {
    pub workers: usize,
    /// A worker that stops heartbeating loses its job after this long.
    pub lease: Duration,
    pub heartbeat: Duration,
    /// Fallback poll when no wake-up arrives.
    pub poll: Duration,
    pub job_timeout: Duration,
    pub max_attempts: i64,
    /// Running jobs get this long to finish after a shutdown signal, then are released.
    pub shutdown_grace: Duration,
    pub limits: Limits,
    pub node: String,
    /// Finished jobs older than this are pruned with their results; None keeps them.
    pub retention: Option<Duration>,
    /// Jobs one tenant may have running at once over every node; 0: no cap.
    pub max_running_per_tenant: i64,
}

/// What the workers share with the HTTP side.
pub struct Runtime {
    pub store: Arc<dyn JobStore>,
    pub events: broadcast::Sender<JobEvent>,
    /// Rung when a job is queued, so an idle worker starts it without waiting to poll.
    pub wake: Notify,
    /// Cancel flags of the jobs running on this node, by id.
    pub running: Mutex<HashMap<String, Arc<AtomicBool>>>,
    pub shutdown: watch::Sender<bool>,
    pub config: WorkerConfig,
    /// Finished jobs on this node and their total run time (s), for metrics.
    pub durations: Mutex<(u64, f64)>,
    /// Worker loops running now: one that ended (a panic included) is no longer counted.
    alive: AtomicUsize,
    /// The node's memory budget (MB) and what running jobs hold of it.
    memory: Arc<Semaphore>,
    memory_mb: u32,
    /// Rung when a job gives its memory back.
    memory_freed: Notify,
}

/// Counts a worker loop as alive from its spawn until its task ends, a panic included.
struct AliveGuard(Arc<Runtime>);

impl AliveGuard {
    fn new(runtime: Arc<Runtime>) -> AliveGuard {
        runtime.alive.fetch_add(1, Ordering::SeqCst);
        AliveGuard(runtime)
    }
}

impl Drop for AliveGuard {
    fn drop(&mut self) {
        self.0.alive.fetch_sub(1, Ordering::SeqCst);
    }
}

impl Runtime {
    pub fn new(store: Arc<dyn JobStore>, config: WorkerConfig) -> Arc<Runtime> {
        let memory_mb =
            (config.limits.memory_budget_bytes >> 20).clamp(1, u32::MAX as u64 >> 4) as u32;
        Arc::new(Runtime {
            store,
            events: broadcast::channel(1024).0,
            wake: Notify::new(),
            running: Mutex::new(HashMap::new()),
            shutdown: watch::channel(false).0,
            config,
            durations: Mutex::new((0, 0.0)),
            alive: AtomicUsize::new(0),
            memory: Arc::new(Semaphore::new(memory_mb as usize)),
            memory_mb,
            memory_freed: Notify::new(),
        })
    }

    pub fn publish(&self, id: &str, status: Status, progress: JobProgress) {
        // No subscriber is fine: nobody is waiting.
        let _ = self.events.send(JobEvent {
            id: id.to_string(),
            status,
            progress,
        });
    }

    /// Raises the cancel flag of a job running on this node (others see it by heartbeat).
    pub fn cancel_local(&self, id: &str) {
        if let Some(flag) = self.running.lock().expect("running lock").get(id) {
            flag.store(true, Ordering::SeqCst);
        }
    }

    /// Worker loops alive on this node (readiness needs at least one).
    pub fn workers_alive(&self) -> usize {
        self.alive.load(Ordering::SeqCst)
    }

    pub fn is_shutting_down(&self) -> bool {
        *self.shutdown.borrow()
    }

    /// Starts the workers and the lease sweeper; they stop after `shutdown` is sent.
    pub fn spawn(self: &Arc<Self>) -> Vec<tokio::task::JoinHandle<()>> {
        let mut handles: Vec<_> = (0..self.config.workers)
            .map(|n| {
                let rt = self.clone();
                let name = format!("{}-w{n}", rt.config.node);
                let alive = AliveGuard::new(rt.clone());
                tokio::spawn(async move {
                    let _alive = alive;
                    rt.worker_loop(name).await
                })
            })
            .collect();
        let rt = self.clone();
        handles.push(tokio::spawn(async move { rt.sweep_loop().await }));
        if let Some(signals) = self.store.signals() {
            let rt = self.clone();
            handles.push(tokio::spawn(async move { rt.signal_loop(signals).await }));
        }
        handles
    }

    /// Acts on changes other nodes announce through the database: wakes an idle worker
    /// for a new job, stops a job running here whose cancel was requested elsewhere, and
    /// wakes the long-polls and event streams of a changed job.
    async fn signal_loop(self: Arc<Self>, mut signals: broadcast::Receiver<Signal>) {
        use broadcast::error::RecvError;
        let mut shutdown = self.shutdown.subscribe();
        loop {
            let signal = tokio::select! {
                s = signals.recv() => s,
                _ = shutdown.changed() => return,
            };
            match signal {
                Ok(Signal::Queued) => self.wake.notify_one(),
                Ok(Signal::CancelRequested(id)) => {
                    self.cancel_local(&id);
                    self.publish(&id, Status::Running, JobProgress::default());
                }
                Ok(Signal::Changed(id, status)) => {
                    self.publish(&id, status, JobProgress::default())
                }
                // Missed some: polling catches up; make sure an idle worker looks.
                Err(RecvError::Lagged(_)) => self.wake.notify_waiters(),
                Err(RecvError::Closed) => return,
            }
        }
    }

    /// Deletes finished jobs past the retention age, a batch per sweep.
    async fn prune(&self) {
        let Some(retention) = self.config.retention else {
            return;
        };
        let cutoff = chrono::Utc::now().timestamp_millis() - retention.as_millis() as i64;
        match self.store.prune(cutoff, 1000).await {
            Ok(0) => {}
            Ok(n) => tracing::info!(pruned = n, "finished jobs past retention deleted"),
            Err(e) => store_failed(&e, "pruning failed"),
        }
    }

    async fn sweep_loop(self: Arc<Self>) {
        let mut shutdown = self.shutdown.subscribe();
        loop {
            match self.store.rescue_expired(self.config.max_attempts).await {
                Ok(0) => {}
                Ok(n) => {
                    tracing::warn!(rescued = n, "expired leases returned to the queue");
                    self.wake.notify_waiters();
                }
                Err(e) => store_failed(&e, "lease sweep failed"),
            }
            self.prune().await;
            tokio::select! {
                _ = tokio::time::sleep(self.config.lease / 2) => {}
                _ = shutdown.changed() => return,
            }
        }
    }

    /// Claims and runs jobs one at a time. Storing a result overlaps the next claim and
    /// computation (at most one store in flight per worker), so a worker's CPU share is
    /// not idle while SQLite commits; the loop awaits it before it exits.
    async fn worker_loop(self: Arc<Self>, name: String) {
        let mut shutdown = self.shutdown.subscribe();
        let mut storing: Option<tokio::task::JoinHandle<()>> = None;
        while !self.is_shutting_down() {
            // What the budget leaves before the claim: a job that did not fit then goes
            // back even if memory is freed before its estimate is known, so a started_at
            // (stamped by the claim) never predates the memory its run holds.
            let free_at_claim = self.memory.available_permits();
            match self
                .store
                .claim_within(
                    &name,
                    self.config.lease.as_millis() as i64,
                    self.config.max_running_per_tenant,
                )
                .await
            {
                Ok(Some(claim)) => {
                    let span = tracing::info_span!("job", id = %claim.id, attempt = claim.attempt, worker = %name);
                    let Some(next) = self.run_claim(claim, free_at_claim).instrument(span).await
                    else {
                        // It did not fit the memory left: wait until a job frees some.
                        tokio::select! {
                            _ = self.memory_freed.notified() => {}
                            _ = tokio::time::sleep(self.config.poll * 2) => {}
                            _ = shutdown.changed() => {}
                        }
                        continue;
                    };
                    if let Some(previous) = storing.take() {
                        let _ = previous.await;
                    }
                    storing = next;
                }
                Ok(None) => {
                    tokio::select! {
                        _ = self.wake.notified() => {}
                        _ = tokio::time::sleep(self.config.poll) => {}
                        _ = shutdown.changed() => {}
                    }
                }
                Err(e) if e.is_unavailable() => {
                    tracing::warn!(error = %e, "claim failed: the job store is unavailable");
                    tokio::time::sleep(self.config.poll).await;
                }
                Err(e) => {
                    tracing::error!(error = %e, "claim failed");
                    tokio::time::sleep(self.config.poll).await;
                }
            }
        }
        if let Some(previous) = storing {
            let _ = previous.await;
        }
    }

    /// Runs one claimed job. A successful result is stored by the returned task, which
    /// the caller awaits before it stores the next; every other outcome is recorded here.
    /// None: the job's memory estimate did not fit what the running jobs left of the
    /// budget when it was claimed (`free_at_claim`, MB) or leave now, and it went back to
    /// the queue without costing an attempt.
    async fn run_claim(
        self: &Arc<Self>,
        claim: Claim,
        free_at_claim: usize,
    ) -> Option<Option<tokio::task::JoinHandle<()>>> {
        let (id, attempt) = (claim.id.clone(), claim.attempt);
        let job = match crate::kinds::load(&claim.document, &self.config.limits) {
            Ok(job) => job,
            Err(e) => {
                // Validated when accepted; only a lowered limit can get here. Not retried.
                self.finish_failed(&id, attempt, ErrorCode::Invalid, &e.to_string())
                    .await;
                return Some(None);
            }
        };
        // Refused at submit when it exceeds the whole budget; a lowered budget runs it alone.
        let need = job
            .cost()
            .memory_bytes
            .div_ceil(1 << 20)
            .clamp(1, u64::from(self.memory_mb)) as u32;
        let permit = (need as usize <= free_at_claim)
            .then(|| self.memory.clone().try_acquire_many_owned(need).ok())
            .flatten();
        let Some(permit) = permit else {
            tracing::info!(
                memory_mb = need,
                "the job does not fit the memory budget now; back to the queue"
            );
            if let Ok(true) = self.store.release(&id, attempt, Release::Refunded).await {
                self.publish(&id, Status::Queued, JobProgress::at(Phase::Queued));
            }
            return None;
        };
        let this = self.clone();
        let storing = self.run_loaded(claim, job).await;
        Some(Some(tokio::spawn(async move {
            if let Some(task) = storing {
                let _ = task.await;
            }
            drop(permit);
            this.memory_freed.notify_waiters();
            // Hand the freed pages back to the system (glibc keeps them otherwise) after a
            // large job. Not after every job: the next small one would fault the same
            // pages in again, which cost more than the job's own arithmetic.
            if need >= TRIM_AFTER_MB {
                let _ = tokio::task::spawn_blocking(return_freed_memory).await;
            }
        })))
    }

    async fn run_loaded(
        self: &Arc<Self>,
        claim: Claim,
        job: crate::kinds::AcceptedJob,
    ) -> Option<tokio::task::JoinHandle<()>> {
        let store = &self.store;
        let (id, attempt) = (claim.id.clone(), claim.attempt);
        let started = Instant::now();
        tracing::info!("job started");
        let cancel = Arc::new(AtomicBool::new(false));
        self.running
            .lock()
            .expect("running lock")
            .insert(id.clone(), cancel.clone());
        let (progress_tx, mut progress_rx) = watch::channel(None::<Progress>);
        let control = Control {
            cancel: cancel.clone(),
            progress: Some(Arc::new(move |p: &Progress| {
                let _ = progress_tx.send(Some(p.clone()));
            })),
        };
        let span = tracing::Span::current();
        let writer = store.clone();
        let mut task = tokio::task::spawn_blocking(move || {
            let _enter = span.enter();
            // The document in the store's form (compressed, for SQLite) on this thread,
            // while its text is in this core's cache.
            job.run(&control).map(|doc| {
                doc.to_json(job.cost().result_bytes)
                    .map(|json| writer.prepare_result(json))
            })
        });
        let deadline = started + self.config.job_timeout;
        let mut shutdown = self.shutdown.subscribe();
        let mut grace_end: Option<Instant> = self
            .is_shutting_down()
            .then(|| Instant::now() + self.config.shutdown_grace);
        let (mut timed_out, mut released, mut lost) = (false, false, false);
        // The claim just set the lease: the first heartbeat is due one period later.
        let mut beat = tokio::time::interval_at(
            tokio::time::Instant::now() + self.config.heartbeat,
            self.config.heartbeat,
        );
        let outcome = loop {
            tokio::select! {
                done = &mut task => break done,
                _ = beat.tick() => {
                    match store.heartbeat(&id, attempt, self.config.lease.as_millis() as i64).await {
                        Ok(Heartbeat::Held) => {}
                        Ok(Heartbeat::CancelRequested) => cancel.store(true, Ordering::SeqCst),
                        Ok(Heartbeat::Lost) => {
                            tracing::warn!("lease lost: another attempt owns the job now");
                            lost = true;
                            cancel.store(true, Ordering::SeqCst);
                        }
                        Err(e) => store_failed(&e, "heartbeat failed"),
                    }
                    if Instant::now() >= deadline && !timed_out {
                        timed_out = true;
                        cancel.store(true, Ordering::SeqCst);
                    }
                    if grace_end.is_some_and(|g| Instant::now() >= g) && !released {
                        released = true;
                        cancel.store(true, Ordering::SeqCst);
                    }
                    if progress_rx.has_changed().unwrap_or(false) && !lost {
                        let latest = progress_rx.borrow_and_update().clone();
                        if let Some(p) = latest {
                            let progress = job_progress(&p, Phase::Optimise);
                            if let Ok(true) = store.progress(&id, attempt, &progress).await {
                                self.publish(&id, Status::Running, progress);
                            }
                        }
                    }
                }
                _ = shutdown.changed(), if grace_end.is_none() => {
                    grace_end = Some(Instant::now() + self.config.shutdown_grace);
                }
            }
        };
        self.running.lock().expect("running lock").remove(&id);
        let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
        {
            let mut d = self.durations.lock().expect("durations lock");
            d.0 += 1;
            d.1 += elapsed_ms / 1e3;
        }
        if lost {
            return None;
        }
        match outcome {
            Ok(Ok(Ok(result))) => {
                let progress = JobProgress {
                    fraction: 1.0,
                    ..job_progress(
                        &progress_rx.borrow().clone().unwrap_or_else(empty_progress),
                        Phase::Done,
                    )
                };
                let this = self.clone();
                let store_result = async move {
                    match this.store.complete(&id, attempt, result, &progress).await {
                        Ok(true) => {
                            tracing::info!(elapsed_ms, "job succeeded");
                            this.publish(&id, Status::Succeeded, progress);
                        }
                        Ok(false) => {
                            tracing::warn!("result discarded: the attempt was fenced out")
                        }
                        Err(e) => store_failed(
                            &e,
                            "storing the result failed; the lease will expire and the job rerun",
                        ),
                    }
                };
                return Some(tokio::spawn(store_result.in_current_span()));
            }
            Ok(Ok(Err(e))) => {
                self.finish_failed(
                    &id,
                    attempt,
                    ErrorCode::Internal,
                    &format!("cannot serialise the result: {e}"),
                )
                .await
            }
            Ok(Err(Failure::Cancelled)) => {
                if timed_out {
                    let msg = format!(
                        "the job exceeded its wall-clock limit of {} s",
                        self.config.job_timeout.as_secs_f64()
                    );
                    self.finish_failed(&id, attempt, ErrorCode::Timeout, &msg)
                        .await;
                } else if released {
                    if let Ok(true) = store.release(&id, attempt, Release::Refunded).await {
                        tracing::info!(
                            "released at shutdown; it will run again without losing an attempt"
                        );
                        self.publish(&id, Status::Queued, JobProgress::at(Phase::Queued));
                    }
                } else if let Ok(true) = store.mark_cancelled(&id, attempt).await {
                    tracing::info!(elapsed_ms, "job cancelled");
                    self.publish(&id, Status::Cancelled, JobProgress::at(Phase::Cancelled));
                }
            }
            Ok(Err(Failure::Failed { code, message })) => {
                self.finish_failed(&id, attempt, code, &message).await;
            }
            Err(join) => {
                tracing::error!(error = %join, "job panicked");
                self.finish_failed(
                    &id,
                    attempt,
                    ErrorCode::Internal,
                    "the computation failed unexpectedly",
                )
                .await;
            }
        }
        None
    }

    /// Records a failure. A retryable one returns the job to the queue while attempts
    /// remain (the attempt stays used); every other failure is final, since rerunning
    /// the same document fails the same way.
    async fn finish_failed(&self, id: &str, attempt: i64, code: ErrorCode, message: &str) {
        if code.is_retryable() && attempt < self.config.max_attempts {
            match self.store.release(id, attempt, Release::Counted).await {
                Ok(true) => {
                    tracing::warn!(?code, message, "job failed; it will run again");
                    self.publish(id, Status::Queued, JobProgress::at(Phase::Queued));
                    self.wake.notify_one();
                }
                Ok(false) => tracing::warn!("failure discarded: the attempt was fenced out"),
                Err(e) => store_failed(&e, "returning the job to the queue failed"),
            }
            return;
        }
        let error = JobError {
            code,
            message: message.into(),
        };
        match self.store.fail(id, attempt, &error).await {
            Ok(true) => {
                tracing::warn!(?code, message, "job failed");
                self.publish(id, Status::Failed, JobProgress::at(Phase::Failed));
            }
            Ok(false) => tracing::warn!("failure discarded: the attempt was fenced out"),
            Err(e) => store_failed(&e, "recording the failure failed"),
        }
    }
}

/// A store operation that failed: at warn while the store is unreachable (an outage the
/// leases and fencing ride out), at error otherwise.
fn store_failed(e: &super::store::StoreError, what: &str) {
    if e.is_unavailable() {
        tracing::warn!(error = %e, "{what}: the job store is unavailable");
    } else {
        tracing::error!(error = %e, "{what}");
    }
}

/// Jobs estimated at this many MiB or more give their memory back when they end; below
/// it, what they freed stays in the allocator for the next job (at most the workers'
/// count times this much).
const TRIM_AFTER_MB: u32 = 32;

/// Returns the allocator's free pages to the system: glibc's malloc keeps what a job freed
/// in its arenas, so a node's resident memory would stay at its largest job's peak.
fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only walks the allocator's own free lists; it has no
    // preconditions and is safe to call from any thread at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}

fn empty_progress() -> Progress {
    Progress {
        iteration: 0,
        max_iters: 0,
        evaluations: 0,
        best_objective: f64::NAN,
        best_masses: Vec::new(),
    }
}

fn job_progress(p: &Progress, phase: Phase) -> JobProgress {
    JobProgress {
        fraction: if p.max_iters > 0 {
            (p.iteration as f64 / p.max_iters as f64).min(1.0)
        } else {
            0.0
        },
        iteration: p.iteration,
        max_iters: p.max_iters,
        evaluations: p.evaluations,
        best_objective: p.best_objective.is_finite().then_some(p.best_objective),
        phase,
    }
}
