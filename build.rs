//! Compiles the PostgreSQL tests in (cfg `dcr_pg`) when `DCR_TEST_DATABASE_URL` is set;
//! without it they are marked ignored, so the test run reports them as skipped.
//!
//! Links `dcr` as a position-dependent executable: the static linker then resolves the
//! binary's internal pointers (vtables, string tables), which a PIE leaves to the dynamic
//! loader at every start (a tenth of a `dcr run` job's time, measured with perf).

fn main() {
    println!("cargo::rustc-check-cfg=cfg(dcr_pg)");
    println!("cargo::rerun-if-env-changed=DCR_TEST_DATABASE_URL");
    // sqlx::migrate! embeds these files: rebuild when one is added.
    println!("cargo::rerun-if-changed=migrations");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo::rustc-link-arg-bin=dcr=-no-pie");
    }
    if std::env::var_os("DCR_TEST_DATABASE_URL").is_some_and(|v| !v.is_empty()) {
        println!("cargo::rustc-cfg=dcr_pg");
    }
}
