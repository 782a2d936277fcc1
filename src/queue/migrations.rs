//! The backends' schema migrations, embedded in the binary (`migrations/<backend>/*.sql`).
//!
//! Built at run time the way sqlx's `migrate!` builds them at compile time: version and
//! description from the file name (`0002_job_name.sql`: 2, "job name"), the checksum the
//! SHA-384 of the file's text, no transaction when it starts with `-- no-transaction`. A
//! database migrated by an earlier build therefore validates against these. Without the
//! macro, sqlx's proc-macro crate is not built, and with it a second, host copy of sqlx's
//! drivers and of SQLite's C source.

use sqlx::SqlSafeStr;
use sqlx::migrate::{Migration, MigrationType, Migrator};
use std::borrow::Cow;

/// A migration file: its name in the backend's folder and its text.
type File = (&'static str, &'static str);

const SQLITE: &[File] = &[
    (
        "0001_jobs.sql",
        include_str!("../../migrations/sqlite/0001_jobs.sql"),
    ),
    (
        "0002_retention.sql",
        include_str!("../../migrations/sqlite/0002_retention.sql"),
    ),
    (
        "0003_result_in_jobs.sql",
        include_str!("../../migrations/sqlite/0003_result_in_jobs.sql"),
    ),
    (
        "0004_job_name.sql",
        include_str!("../../migrations/sqlite/0004_job_name.sql"),
    ),
    (
        "0005_name_before_result.sql",
        include_str!("../../migrations/sqlite/0005_name_before_result.sql"),
    ),
];

const POSTGRES: &[File] = &[
    (
        "0001_jobs.sql",
        include_str!("../../migrations/postgres/0001_jobs.sql"),
    ),
    (
        "0002_job_name.sql",
        include_str!("../../migrations/postgres/0002_job_name.sql"),
    ),
];

/// The SQLite backend's migrations.
pub(crate) fn sqlite() -> Migrator {
    migrator(SQLITE)
}

/// The PostgreSQL backend's migrations.
pub(crate) fn postgres() -> Migrator {
    migrator(POSTGRES)
}

fn migrator(files: &'static [File]) -> Migrator {
    Migrator::with_migrations(
        files
            .iter()
            .map(|&(name, sql)| migration(name, sql))
            .collect(),
    )
}

/// One file's migration, as sqlx's resolver reads `NNNN_description.sql`.
fn migration(name: &'static str, sql: &'static str) -> Migration {
    let stem = name
        .strip_suffix(".sql")
        .expect("a migration file ends in .sql");
    let (version, description) = stem
        .split_once('_')
        .expect("a migration file is named VERSION_DESCRIPTION.sql");
    let version = version
        .parse()
        .expect("a migration file's name starts with its version");
    Migration::new(
        version,
        Cow::Owned(description.replace('_', " ")),
        MigrationType::Simple,
        sql.into_sql_str(),
        sql.starts_with("-- no-transaction"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The embedded set is what sqlx's own resolver reads from the folder, file for file:
    /// the same versions, descriptions, types, transaction modes and checksums (so a
    /// database an earlier build migrated validates), and no file left out.
    async fn same_as_folder(embedded: Migrator, folder: &str) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
        let resolved = Migrator::new(dir.as_path())
            .await
            .expect("the folder resolves");
        let ours: Vec<&Migration> = embedded.iter().collect();
        let theirs: Vec<&Migration> = resolved.iter().collect();
        assert_eq!(ours.len(), theirs.len(), "{folder}: a file is missing");
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(a.version, b.version, "{folder}");
            assert_eq!(a.description, b.description, "{folder} {}", a.version);
            assert_eq!(a.migration_type, b.migration_type, "{folder} {}", a.version);
            assert_eq!(a.no_tx, b.no_tx, "{folder} {}", a.version);
            assert_eq!(a.checksum, b.checksum, "{folder} {}", a.version);
            assert_eq!(a.sql.as_str(), b.sql.as_str(), "{folder} {}", a.version);
        }
    }

    #[tokio::test]
    async fn embedded_migrations_are_the_folders() {
        same_as_folder(sqlite(), "migrations/sqlite").await;
        same_as_folder(postgres(), "migrations/postgres").await;
    }
}
