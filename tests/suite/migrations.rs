//! Upgrading a database: what an older release stored is still served, byte for byte,
//! after the store upgrades the schema.

use crate::support;

use dcr::queue::sqlite::SqliteStore;
use dcr::queue::{JobStore, ListQuery};
use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use std::str::FromStr;

/// A database in `dir` with the schema as the migrations `files` left it, and its URL.
async fn schema_of(dir: &support::TempDir, files: &[&str]) -> (SqlitePool, String) {
    let url = format!("sqlite://{}", dir.0.join("old.sqlite").display());
    let old = dir.0.join("old-migrations");
    std::fs::create_dir_all(&old).unwrap();
    for name in files {
        std::fs::copy(format!("migrations/sqlite/{name}"), old.join(name)).unwrap();
    }
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            SqliteConnectOptions::from_str(&url)
                .unwrap()
                .create_if_missing(true),
        )
        .await
        .unwrap();
    sqlx::migrate::Migrator::new(old.as_path())
        .await
        .unwrap()
        .run(&pool)
        .await
        .unwrap();
    (pool, url)
}

#[tokio::test]
async fn results_written_before_0003_survive_the_upgrade() {
    let dir = support::TempDir::new("migrations");
    // The schema as it was: only the migrations before 0003.
    let (pool, url) = schema_of(&dir, &["0001_jobs.sql", "0002_retention.sql"]).await;
    let result = r#"{"kind": "balance", "rms": {"vs": {"F": [1.5, 0.25]}}}"#;
    for (id, status) in [("j-done", "succeeded"), ("j-queued", "queued")] {
        sqlx::query(
            "INSERT INTO jobs (id, tenant, kind, status, document, request_hash, created_at, updated_at, finished_at)
             VALUES (?1, 'acme', 'balance', ?2, '{}', 'h', 1, 1, 2)",
        )
        .bind(id)
        .bind(status)
        .execute(&pool)
        .await
        .unwrap();
    }
    sqlx::query("INSERT INTO job_results (id, result) VALUES ('j-done', ?)")
        .bind(result)
        .execute(&pool)
        .await
        .unwrap();
    pool.close().await;

    let store = SqliteStore::connect(&url).await.unwrap();
    assert_eq!(
        store.result("acme", "j-done").await.unwrap().as_deref(),
        Some(result)
    );
    assert_eq!(store.result("other", "j-done").await.unwrap(), None);
    assert_eq!(store.result("acme", "j-queued").await.unwrap(), None);
    let queued = store.get("acme", "j-queued").await.unwrap().unwrap();
    assert_eq!(queued.status.as_str(), "queued");
}

/// 0004 added `name` after `result`; 0005 rebuilds the table with `result` last again, so
/// reading a record stops before the result's overflow pages. Every row, its result and
/// the indexes (the idempotency key's uniqueness among them) come through the rebuild.
#[tokio::test]
async fn the_rebuild_of_0005_keeps_every_job_and_puts_the_result_last() {
    let dir = support::TempDir::new("migrations-0005");
    let (pool, url) = schema_of(
        &dir,
        &[
            "0001_jobs.sql",
            "0002_retention.sql",
            "0003_result_in_jobs.sql",
            "0004_job_name.sql",
        ],
    )
    .await;
    let result: String = format!("{{\"x\": \"{}\"}}", "7".repeat(200_000));
    for (id, status, name, key) in [
        ("j-done", "succeeded", Some("Crank 2b"), Some("k1")),
        ("j-queued", "queued", None, None),
    ] {
        sqlx::query(
            "INSERT INTO jobs (id, tenant, kind, status, document, request_hash, created_at,
                               updated_at, finished_at, name, idempotency_key, result)
             VALUES (?1, 'acme', 'balance', ?2, '{}', 'h', 1, 1, 2, ?3, ?4, ?5)",
        )
        .bind(id)
        .bind(status)
        .bind(name)
        .bind(key)
        .bind((status == "succeeded").then_some(&result))
        .execute(&pool)
        .await
        .unwrap();
    }
    pool.close().await;

    let store = SqliteStore::connect(&url).await.unwrap();
    // The copy was checkpointed into the database when the store opened.
    let wal = std::fs::metadata(dir.0.join("old.sqlite-wal")).map_or(0, |m| m.len());
    assert!(
        wal < 64 << 10,
        "the WAL holds {wal} bytes after the upgrade"
    );
    assert_eq!(
        store.result("acme", "j-done").await.unwrap().as_deref(),
        Some(result.as_str())
    );
    let done = store.get("acme", "j-done").await.unwrap().unwrap();
    assert_eq!(done.name.as_deref(), Some("Crank 2b"));
    assert_eq!(done.status.as_str(), "succeeded");
    let (found, _) = store
        .list(&ListQuery {
            tenant: "acme".into(),
            status: None,
            kind: None,
            name_contains: Some("crank".into()),
            cursor: None,
            limit: 10,
        })
        .await
        .unwrap();
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].id, "j-done");
    drop(store);

    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(SqliteConnectOptions::from_str(&url).unwrap())
        .await
        .unwrap();
    let columns: Vec<String> = sqlx::query_scalar("SELECT name FROM pragma_table_info('jobs')")
        .fetch_all(&pool)
        .await
        .unwrap();
    assert_eq!(
        columns.last().map(String::as_str),
        Some("result"),
        "{columns:?}"
    );
    assert_eq!(columns.len(), 19, "{columns:?}");
    let mut indexes: Vec<String> = sqlx::query_scalar(
        "SELECT name FROM sqlite_master WHERE type = 'index' AND tbl_name = 'jobs' AND sql IS NOT NULL",
    )
    .fetch_all(&pool)
    .await
    .unwrap();
    indexes.sort();
    assert_eq!(
        indexes,
        [
            "jobs_finished",
            "jobs_idempotency",
            "jobs_queue",
            "jobs_tenant_created"
        ]
    );
    let duplicate = sqlx::query(
        "INSERT INTO jobs (id, tenant, kind, status, document, request_hash, created_at,
                           updated_at, idempotency_key)
         VALUES ('j-again', 'acme', 'balance', 'queued', '{}', 'h', 3, 3, 'k1')",
    )
    .execute(&pool)
    .await;
    assert!(
        duplicate.is_err(),
        "the idempotency key is still unique per tenant"
    );
}
