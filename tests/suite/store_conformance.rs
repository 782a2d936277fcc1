//! One conformance suite for every job-store backend: each test below runs on SQLite and
//! on PostgreSQL. The PostgreSQL half needs `DCR_TEST_DATABASE_URL` at build and run time
//! (each test gets a fresh schema); without it those tests are reported as ignored.

use crate::support;

use dcr::domain::{ErrorCode, JobKind};
use dcr::queue::postgres::PgStore;
use dcr::queue::sqlite::SqliteStore;
use dcr::queue::*;
use std::collections::HashSet;
use std::sync::Arc;
use std::time::Duration;
use support::{PgSchema, TempDir};

/// A database for one test, and a way to open more nodes on it.
enum Backend {
    Sqlite(TempDir),
    Postgres(PgSchema),
}

impl Backend {
    async fn open(&self) -> Arc<dyn JobStore> {
        match self {
            Backend::Sqlite(dir) => {
                Arc::new(SqliteStore::connect(&dir.database_url()).await.unwrap())
            }
            Backend::Postgres(schema) => Arc::new(PgStore::connect(&schema.url).await.unwrap()),
        }
    }

    async fn finish(self) {
        if let Backend::Postgres(schema) = self {
            schema.drop_schema().await;
        }
    }
}

macro_rules! conformance {
    ($($name:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $name() {
                    let backend = super::Backend::Sqlite(super::TempDir::new("conformance"));
                    super::$name(&backend).await;
                    backend.finish().await;
                }
            )*
        }
        mod postgres {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                #[cfg_attr(not(dcr_pg), ignore = "set DCR_TEST_DATABASE_URL to run the PostgreSQL conformance tests")]
                async fn $name() {
                    let backend = super::Backend::Postgres(super::PgSchema::new().await);
                    super::$name(&backend).await;
                    backend.finish().await;
                }
            )*
        }
    };
}

conformance!(
    insert_get_list_and_tenants,
    idempotency_keys,
    concurrent_inserts_respect_the_queue_depth,
    claims_are_fifo_and_never_shared,
    a_stale_attempt_changes_nothing,
    expired_leases_are_rescued,
    cancel_and_release,
    pruning_keeps_unfinished_jobs,
    nodes_share_one_queue,
    documents_are_kept_per_tenant,
    submissions_share_group_commits,
);

fn new_job(id: &str, tenant: &str) -> NewJob {
    NewJob {
        id: id.into(),
        tenant: tenant.into(),
        kind: JobKind::Balance,
        document: format!("{{\"doc\": \"{id}\"}}"),
        idempotency_key: None,
        request_hash: format!("hash-{id}"),
        name: None,
    }
}

fn keyed(id: &str, key: &str, hash: &str) -> NewJob {
    NewJob {
        idempotency_key: Some(key.into()),
        request_hash: hash.into(),
        ..new_job(id, "t")
    }
}

fn progress(iteration: u64) -> JobProgress {
    JobProgress {
        fraction: iteration as f64 / 100.0,
        iteration,
        max_iters: 100,
        evaluations: iteration * 3,
        best_objective: Some(0.5),
        phase: Phase::Optimise,
    }
}

async fn created(store: &Arc<dyn JobStore>, job: NewJob) -> JobRecord {
    match store.insert(job, i64::MAX).await.unwrap() {
        Inserted::Created(r) => r,
        other => panic!("expected a new job, got {other:?}"),
    }
}

async fn status(store: &Arc<dyn JobStore>, id: &str) -> (Status, i64) {
    let r = store.get("t", id).await.unwrap().expect("job exists");
    (r.status, r.attempt)
}

async fn insert_get_list_and_tenants(backend: &Backend) {
    let store = backend.open().await;
    let r = created(&store, new_job("a", "t")).await;
    assert_eq!(
        (r.status, r.attempt, r.kind),
        (Status::Queued, 0, JobKind::Balance)
    );
    assert_eq!(r.progress.phase, Phase::Queued);
    assert!(r.started_at.is_none() && r.finished_at.is_none());
    for id in ["b", "c", "d", "e"] {
        created(&store, new_job(id, "t")).await;
        // Distinct creation times keep the order below independent of id order.
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    created(&store, new_job("other", "u")).await;
    // Another tenant's job does not exist for this one.
    assert!(store.get("t", "other").await.unwrap().is_none());
    assert!(store.get("u", "other").await.unwrap().is_some());
    assert!(store.get("t", "missing").await.unwrap().is_none());
    // Pages of two, newest first, cover the tenant's five jobs exactly once.
    let mut seen = Vec::new();
    let mut cursor = None;
    loop {
        let q = ListQuery {
            tenant: "t".into(),
            cursor: cursor.clone(),
            limit: 2,
            ..ListQuery::default()
        };
        let (page, next) = store.list(&q).await.unwrap();
        assert!(page.len() <= 2);
        seen.extend(page.into_iter().map(|r| r.id));
        match next {
            Some(c) => cursor = Some(c),
            None => break,
        }
    }
    assert_eq!(seen, ["e", "d", "c", "b", "a"]);
    // Filters.
    let claim = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(claim.id, "a");
    // Claimed, nothing reported yet: the phase is `running`.
    let claimed = store.get("t", "a").await.unwrap().unwrap();
    assert_eq!(
        (claimed.status, claimed.progress.phase),
        (Status::Running, Phase::Running)
    );
    let q = ListQuery {
        tenant: "t".into(),
        status: Some(Status::Running),
        limit: 10,
        ..ListQuery::default()
    };
    let (running, _) = store.list(&q).await.unwrap();
    assert_eq!(
        running.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(),
        ["a"]
    );
    let q = ListQuery {
        tenant: "t".into(),
        kind: Some(JobKind::Analyze),
        limit: 10,
        ..ListQuery::default()
    };
    assert!(store.list(&q).await.unwrap().0.is_empty());
    // Names: stored, listed, and searched as a substring, ASCII case ignored, with
    // LIKE's wildcards taken literally.
    for (id, name) in [
        ("n1", "Heavy Rockers"),
        ("n2", "light rockers"),
        ("n3", "100%_done"),
    ] {
        let job = NewJob {
            name: Some(name.into()),
            ..new_job(id, "t")
        };
        let Inserted::Created(r) = store.insert(job, i64::MAX).await.unwrap() else {
            panic!("{id} not created");
        };
        assert_eq!(r.name.as_deref(), Some(name));
    }
    let named = |text: &str| ListQuery {
        tenant: "t".into(),
        name_contains: Some(text.into()),
        limit: 10,
        ..ListQuery::default()
    };
    let ids = |page: Vec<dcr::queue::JobRecord>| page.into_iter().map(|r| r.id).collect::<Vec<_>>();
    assert_eq!(
        ids(store.list(&named("ROCKERS")).await.unwrap().0),
        ["n2", "n1"]
    );
    assert_eq!(ids(store.list(&named("heavy")).await.unwrap().0), ["n1"]);
    assert_eq!(ids(store.list(&named("%_")).await.unwrap().0), ["n3"]);
    assert_eq!(
        ids(store.list(&named("0%d")).await.unwrap().0),
        Vec::<String>::new()
    );
    assert!(store.get("t", "a").await.unwrap().unwrap().name.is_none());
    let counts = store.counts().await.unwrap();
    assert_eq!(
        counts.of(Status::Queued),
        5 + 3,
        "with the three named jobs"
    );
    assert_eq!(counts.of(Status::Running), 1);
    // The result appears with success, and only then.
    assert!(store.result("t", "a").await.unwrap().is_none());
    assert!(
        store
            .complete(
                "a",
                1,
                store.prepare_result("{\"ok\":1}".into()),
                &progress(100)
            )
            .await
            .unwrap()
    );
    assert_eq!(
        store.result("t", "a").await.unwrap().as_deref(),
        Some("{\"ok\":1}")
    );
    assert!(store.result("u", "a").await.unwrap().is_none());
    let done = store.get("t", "a").await.unwrap().unwrap();
    assert_eq!(done.status, Status::Succeeded);
    // The counters as the worker last reported them; the phase the status implies.
    assert_eq!(
        done.progress,
        JobProgress {
            phase: Phase::Done,
            ..progress(100)
        }
    );
    assert!(done.started_at.is_some() && done.finished_at.is_some());
}

async fn idempotency_keys(backend: &Backend) {
    let store = backend.open().await;
    let first = created(&store, keyed("k1", "key", "h1")).await;
    match store
        .insert(keyed("k2", "key", "h1"), i64::MAX)
        .await
        .unwrap()
    {
        Inserted::Replayed(r) => assert_eq!(r.id, first.id),
        other => panic!("expected a replay, got {other:?}"),
    }
    assert_eq!(
        store
            .insert(keyed("k3", "key", "h2"), i64::MAX)
            .await
            .unwrap(),
        Inserted::KeyConflict
    );
    // The same key under another tenant is another job.
    let other = NewJob {
        tenant: "u".into(),
        ..keyed("k4", "key", "h1")
    };
    assert!(matches!(
        store.insert(other, i64::MAX).await.unwrap(),
        Inserted::Created(_)
    ));
    // A replay is recognised even when the queue is full.
    assert!(matches!(
        store.insert(keyed("k5", "key", "h1"), 0).await.unwrap(),
        Inserted::Replayed(_)
    ));
    // Twenty concurrent inserts with one key, from two nodes: one job.
    let other_node = backend.open().await;
    let tasks: Vec<_> = (0..20)
        .map(|n| {
            let store = if n % 2 == 0 {
                store.clone()
            } else {
                other_node.clone()
            };
            tokio::spawn(async move {
                store
                    .insert(keyed(&format!("race-{n}"), "race", "hr"), i64::MAX)
                    .await
                    .unwrap()
            })
        })
        .collect();
    let mut ids = HashSet::new();
    let mut fresh = 0;
    for t in tasks {
        match t.await.unwrap() {
            Inserted::Created(r) => {
                fresh += 1;
                ids.insert(r.id);
            }
            Inserted::Replayed(r) => {
                ids.insert(r.id);
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!((fresh, ids.len()), (1, 1));
}

async fn concurrent_inserts_respect_the_queue_depth(backend: &Backend) {
    let (a, b) = (backend.open().await, backend.open().await);
    let tasks: Vec<_> = (0..24)
        .map(|n| {
            let store = if n % 2 == 0 { a.clone() } else { b.clone() };
            tokio::spawn(async move {
                store
                    .insert(new_job(&format!("q{n}"), "t"), 5)
                    .await
                    .unwrap()
            })
        })
        .collect();
    let mut accepted = 0;
    for t in tasks {
        match t.await.unwrap() {
            Inserted::Created(_) => accepted += 1,
            Inserted::QueueFull(n) => assert!(n >= 5, "full at {n}"),
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(accepted, 5);
    assert_eq!(a.counts().await.unwrap().of(Status::Queued), 5);
}

async fn claims_are_fifo_and_never_shared(backend: &Backend) {
    let store = backend.open().await;
    for n in 0..3 {
        created(&store, new_job(&format!("f{n}"), "t")).await;
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    for n in 0..3 {
        let c = store.claim("w", 60_000).await.unwrap().unwrap();
        assert_eq!((c.id.as_str(), c.attempt), (format!("f{n}").as_str(), 1));
        assert_eq!(c.document, format!("{{\"doc\": \"f{n}\"}}"));
    }
    assert!(store.claim("w", 60_000).await.unwrap().is_none());
    // 60 jobs, 12 claimers on three nodes at once: each job is claimed exactly once.
    for n in 0..60 {
        created(&store, new_job(&format!("c{n}"), "t")).await;
    }
    let nodes = [store.clone(), backend.open().await, backend.open().await];
    let tasks: Vec<_> = (0..12)
        .map(|w| {
            let store = nodes[w % 3].clone();
            tokio::spawn(async move {
                let mut mine = Vec::new();
                while let Some(c) = store.claim(&format!("w{w}"), 60_000).await.unwrap() {
                    mine.push(c.id);
                }
                mine
            })
        })
        .collect();
    let mut all = Vec::new();
    for t in tasks {
        all.extend(t.await.unwrap());
    }
    let unique: HashSet<_> = all.iter().collect();
    assert_eq!((all.len(), unique.len()), (60, 60));
}

async fn a_stale_attempt_changes_nothing(backend: &Backend) {
    let store = backend.open().await;
    created(&store, new_job("s", "t")).await;
    let first = store.claim("old", 1).await.unwrap().unwrap();
    tokio::time::sleep(Duration::from_millis(10)).await;
    assert_eq!(store.rescue_expired(3).await.unwrap(), 1);
    let second = store.claim("new", 60_000).await.unwrap().unwrap();
    assert_eq!((first.attempt, second.attempt), (1, 2));
    let p = progress(7);
    let error = JobError {
        code: ErrorCode::Solver,
        message: "stale".into(),
    };
    assert_eq!(
        store.heartbeat("s", 1, 60_000).await.unwrap(),
        Heartbeat::Lost
    );
    assert!(!store.progress("s", 1, &p).await.unwrap());
    assert!(
        !store
            .complete("s", 1, StoredResult::Text("{\"stale\":true}".into()), &p)
            .await
            .unwrap()
    );
    assert!(!store.fail("s", 1, &error).await.unwrap());
    assert!(!store.mark_cancelled("s", 1).await.unwrap());
    assert!(!store.release("s", 1, Release::Refunded).await.unwrap());
    assert!(!store.release("s", 1, Release::Counted).await.unwrap());
    assert_eq!(status(&store, "s").await, (Status::Running, 2));
    assert_eq!(
        store.heartbeat("s", 2, 60_000).await.unwrap(),
        Heartbeat::Held
    );
    assert!(store.progress("s", 2, &p).await.unwrap());
    assert_eq!(store.get("t", "s").await.unwrap().unwrap().progress, p);
    assert!(
        store
            .complete("s", 2, StoredResult::Text("{\"fresh\":true}".into()), &p)
            .await
            .unwrap()
    );
    assert_eq!(
        store.result("t", "s").await.unwrap().as_deref(),
        Some("{\"fresh\":true}")
    );
    // Finished: nobody moves it again, not even its own attempt.
    assert!(!store.fail("s", 2, &error).await.unwrap());
    assert_eq!(status(&store, "s").await, (Status::Succeeded, 2));
}

async fn expired_leases_are_rescued(backend: &Backend) {
    let (store, other) = (backend.open().await, backend.open().await);
    created(&store, new_job("held", "t")).await;
    tokio::time::sleep(Duration::from_millis(2)).await;
    created(&store, new_job("dying", "t")).await;
    let held = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(held.id, "held");
    // Any node rescues an expired lease; a live one is left alone.
    for attempt in 1..=2 {
        let c = store.claim("w", 1).await.unwrap().unwrap();
        assert_eq!((c.id.as_str(), c.attempt), ("dying", attempt));
        tokio::time::sleep(Duration::from_millis(10)).await;
        assert_eq!(other.rescue_expired(2).await.unwrap(), 1);
        let expected = if attempt < 2 {
            Status::Queued
        } else {
            Status::Failed
        };
        assert_eq!(status(&store, "dying").await, (expected, attempt));
    }
    let failed = store.get("t", "dying").await.unwrap().unwrap();
    assert_eq!(failed.error.unwrap().code, ErrorCode::LeaseExpired);
    assert_eq!(status(&store, "held").await, (Status::Running, 1));
    // A job whose cancel was requested is not rerun when its lease expires.
    created(&store, new_job("doomed", "t")).await;
    store.claim("w", 1).await.unwrap().unwrap();
    store.cancel("t", "doomed").await.unwrap();
    tokio::time::sleep(Duration::from_millis(10)).await;
    assert_eq!(other.rescue_expired(3).await.unwrap(), 1);
    assert_eq!(status(&store, "doomed").await.0, Status::Cancelled);
    assert!(store.claim("w", 60_000).await.unwrap().is_none());
}

async fn cancel_and_release(backend: &Backend) {
    let store = backend.open().await;
    created(&store, new_job("queued", "t")).await;
    let r = store.cancel("t", "queued").await.unwrap().unwrap();
    assert_eq!(r.status, Status::Cancelled);
    assert!(r.finished_at.is_some());
    // A cancelled queued job never runs.
    assert!(store.claim("w", 60_000).await.unwrap().is_none());
    // Unknown ids and other tenants' jobs are not found; a finished job stays as it is.
    assert!(store.cancel("t", "missing").await.unwrap().is_none());
    created(&store, new_job("theirs", "u")).await;
    assert!(store.cancel("t", "theirs").await.unwrap().is_none());
    assert_eq!(
        store.get("u", "theirs").await.unwrap().unwrap().status,
        Status::Queued
    );
    assert_eq!(
        store.cancel("t", "queued").await.unwrap().unwrap().status,
        Status::Cancelled
    );
    // A running job is asked to stop; its worker sees it at the next heartbeat.
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(c.id, "theirs");
    let r = store.cancel("u", "theirs").await.unwrap().unwrap();
    assert_eq!((r.status, r.cancel_requested), (Status::Running, true));
    assert_eq!(
        store.heartbeat("theirs", 1, 60_000).await.unwrap(),
        Heartbeat::CancelRequested
    );
    assert!(store.mark_cancelled("theirs", 1).await.unwrap());
    assert_eq!(
        store.get("u", "theirs").await.unwrap().unwrap().status,
        Status::Cancelled
    );
    // Release at shutdown: back to the queue without costing an attempt.
    created(&store, new_job("released", "t")).await;
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    assert!(
        store
            .release("released", c.attempt, Release::Refunded)
            .await
            .unwrap()
    );
    assert_eq!(status(&store, "released").await, (Status::Queued, 0));
    let again = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!((again.id.as_str(), again.attempt), ("released", 1));
    // Released after a failure that may be transient: the attempt stays used.
    created(&store, new_job("retried", "t")).await;
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!((c.id.as_str(), c.attempt), ("retried", 1));
    assert!(
        store
            .release("retried", c.attempt, Release::Counted)
            .await
            .unwrap()
    );
    assert_eq!(status(&store, "retried").await, (Status::Queued, 1));
    let again = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!((again.id.as_str(), again.attempt), ("retried", 2));
}

async fn pruning_keeps_unfinished_jobs(backend: &Backend) {
    let store = backend.open().await;
    for id in ["done", "failed", "cancelled", "running", "queued"] {
        created(&store, new_job(id, "t")).await;
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    store
        .complete(
            &c.id,
            c.attempt,
            StoredResult::Text("{}".into()),
            &progress(1),
        )
        .await
        .unwrap();
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    let error = JobError {
        code: ErrorCode::Solver,
        message: "x".into(),
    };
    store.fail(&c.id, c.attempt, &error).await.unwrap();
    store.cancel("t", "cancelled").await.unwrap();
    store.claim("w", 60_000).await.unwrap().unwrap();
    let now = chrono::Utc::now().timestamp_millis();
    // Nothing finished before an hour ago.
    assert_eq!(store.prune(now - 3_600_000, 1000).await.unwrap(), 0);
    // In batches: two, then the rest; the queued and running jobs stay.
    assert_eq!(store.prune(now + 1000, 2).await.unwrap(), 2);
    assert_eq!(store.prune(now + 1000, 1000).await.unwrap(), 1);
    assert_eq!(store.prune(now + 1000, 1000).await.unwrap(), 0);
    for id in ["done", "failed", "cancelled"] {
        assert!(store.get("t", id).await.unwrap().is_none(), "{id} kept");
    }
    assert!(store.result("t", "done").await.unwrap().is_none());
    assert_eq!(status(&store, "running").await.0, Status::Running);
    assert_eq!(status(&store, "queued").await.0, Status::Queued);
}

/// What one node does, another sees; with a backend that announces changes, the
/// announcements reach the other node too.
async fn nodes_share_one_queue(backend: &Backend) {
    let (a, b) = (backend.open().await, backend.open().await);
    let mut signals = b.signals();
    created(&a, new_job("x", "t")).await;
    let c = b.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(c.id, "x");
    assert_eq!(
        a.cancel("t", "x").await.unwrap().unwrap().status,
        Status::Running
    );
    assert_eq!(
        b.heartbeat("x", 1, 60_000).await.unwrap(),
        Heartbeat::CancelRequested
    );
    let Some(signals) = signals.as_mut() else {
        return;
    };
    let mut got = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
    while !got.contains(&Signal::CancelRequested("x".into())) {
        match tokio::time::timeout_at(deadline, signals.recv()).await {
            Ok(Ok(s)) => got.push(s),
            other => panic!("no cancel announced within 5 s: {other:?}, got {got:?}"),
        }
    }
    assert!(got.contains(&Signal::Queued), "{got:?}");
    assert!(
        got.contains(&Signal::Changed("x".into(), Status::Running)),
        "{got:?}"
    );
}

/// The document a job runs from is kept with it, for its tenant only, in every state.
async fn documents_are_kept_per_tenant(backend: &Backend) {
    let store = backend.open().await;
    created(&store, new_job("d", "t")).await;
    let document = |tenant: &'static str, id: &'static str| {
        let store = store.clone();
        async move { store.document(tenant, id).await.unwrap() }
    };
    assert_eq!(
        document("t", "d").await.as_deref(),
        Some("{\"doc\": \"d\"}")
    );
    assert!(document("u", "d").await.is_none());
    assert!(document("t", "missing").await.is_none());
    let c = store.claim("w", 60_000).await.unwrap().unwrap();
    assert_eq!(c.document, "{\"doc\": \"d\"}");
    assert!(
        store
            .complete(
                &c.id,
                c.attempt,
                StoredResult::Text("{}".into()),
                &progress(100)
            )
            .await
            .unwrap()
    );
    assert_eq!(
        document("t", "d").await.as_deref(),
        Some("{\"doc\": \"d\"}")
    );
}

/// Submissions that arrive while one commits share its successor's transaction (a group
/// commit: one WAL flush, and on PostgreSQL one pass through the cross-node insert lock),
/// and every one of them is stored and answered as created.
async fn submissions_share_group_commits(backend: &Backend) {
    let store = backend.open().await;
    assert_eq!(store.submission_transactions(), Some(0));
    let n = 64;
    let tasks: Vec<_> = (0..n)
        .map(|i| {
            let store = store.clone();
            tokio::spawn(async move { store.insert(new_job(&format!("g{i}"), "t"), 1000).await })
        })
        .collect();
    for t in tasks {
        match t.await.unwrap().unwrap() {
            Inserted::Created(r) => assert_eq!(r.status, Status::Queued),
            other => panic!("not created: {other:?}"),
        }
    }
    let commits = store.submission_transactions().unwrap();
    assert!(
        (1..n as u64).contains(&commits),
        "{n} concurrent submissions took {commits} commits"
    );
    // Stored: another store on the same database sees every one.
    drop(store);
    let other = backend.open().await;
    for i in 0..n {
        let id = format!("g{i}");
        assert!(other.get("t", &id).await.unwrap().is_some(), "{id}");
    }
    // The queue-depth check inside a group commit sees the submissions before it:
    // `concurrent_inserts_respect_the_queue_depth` above.
}
