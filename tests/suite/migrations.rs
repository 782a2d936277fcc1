//! Upgrading a database: results stored before migration 0003 (a separate table, plain
//! text) are still served, byte for byte, after the store upgrades the schema.

use crate::support;

use dcr::queue::JobStore;
use dcr::queue::sqlite::SqliteStore;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use std::str::FromStr;

#[tokio::test]
async fn results_written_before_0003_survive_the_upgrade() {
    let dir = support::TempDir::new("migrations");
    let url = format!("sqlite://{}", dir.0.join("old.sqlite").display());
    // The schema as it was: only the migrations before 0003.
    let old = dir.0.join("old-migrations");
    std::fs::create_dir_all(&old).unwrap();
    for name in ["0001_jobs.sql", "0002_retention.sql"] {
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
