//! Compiles the PostgreSQL tests in (cfg `dcr_pg`) when `DCR_TEST_DATABASE_URL` is set;
//! without it they are marked ignored, so the test run reports them as skipped.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(dcr_pg)");
    println!("cargo::rerun-if-env-changed=DCR_TEST_DATABASE_URL");
    // sqlx::migrate! embeds these files: rebuild when one is added.
    println!("cargo::rerun-if-changed=migrations");
    if std::env::var_os("DCR_TEST_DATABASE_URL").is_some_and(|v| !v.is_empty()) {
        println!("cargo::rustc-cfg=dcr_pg");
    }
}
