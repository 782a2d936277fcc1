//! The evaluation cache (`--evaluation-cache-mb`): jobs of one process on the same engine
//! share its wrench decomposition and QR forms. What it must never do is change a result:
//! every job here runs with the cache off, then twice with it on (a miss, then a hit
//! after other kinds used the same engine), and the three documents must be equal
//! byte for byte, elapsed_ms aside.
//!
//! The cache is process-wide, so every test of this binary that sets it takes `SERIAL`.

mod support;

use dcr::domain::{Limits, SpeedProfile};
use dcr::mechanism::cache;
use dcr::mechanism::{Decomposition, Evaluations};
use serde_json::{Value, json};
use std::sync::{Arc, Mutex};

static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn run(document: &Value) -> String {
    let job = dcr::kinds::accept(document.clone(), &Limits::default())
        .unwrap_or_else(|e| panic!("a valid job: {e}"));
    job.run(&Default::default())
        .unwrap_or_else(|e| panic!("the job runs: {e:?}"))
        .to_json(0)
        .expect("serialisable")
}

fn same(a: &str, b: &str) -> bool {
    support::strip_elapsed(a).0 == support::strip_elapsed(b).0
}

/// The golden set's documents, and a placement balance, a trade-off and a mount design on
/// the preset.
fn documents() -> Vec<(String, Value)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/jobs");
    let mut docs: Vec<(String, Value)> = std::fs::read_dir(dir)
        .expect("golden jobs")
        .map(|e| {
            let path = e.expect("entry").path();
            let text = std::fs::read_to_string(&path).expect("readable");
            (
                path.file_name().unwrap().to_string_lossy().into_owned(),
                serde_json::from_str(&text).expect("JSON"),
            )
        })
        .collect();
    docs.sort_by(|a, b| a.0.cmp(&b.0));
    docs.push((
        "tradeoff".into(),
        json!({"preset": "paper", "kind": "tradeoff", "analysis": false, "tradeoff": {"points": 5}}),
    ));
    // Radius and angle as design variables: the decomposition has the placement columns.
    let mut placement: Value =
        serde_json::from_str(dcr::input::presets::preset("paper").expect("the preset")).unwrap();
    placement["analysis"] = json!(false);
    let cw = &mut placement["counterweights"][0];
    cw["radius_min_mm"] = json!(50.0);
    cw["radius_max_mm"] = json!(140.0);
    cw["angle_min_deg"] = json!(90.0);
    cw["angle_max_deg"] = json!(270.0);
    docs.push(("placement".into(), placement));
    let ties: Vec<Value> = (1..4)
        .map(|m| json!({"pointer": format!("/engine/mounts/{m}/stiffness_n_per_mm/1"), "scale": 1.0}))
        .collect();
    docs.push((
        "mounts".into(),
        json!({"preset": "paper", "kind": "mounts", "analysis": false, "mounts_design": {
            "variables": [{"pointer": "/engine/mounts/0/stiffness_n_per_mm/1", "min": 20.0, "max": 3000.0, "tied": ties}],
            "objective": {
                "frequency_windows": {"windows": [{"dof": "y", "min_hz": 30, "max_hz": 40}]},
                "transmitted_force": {"weight": 0.01},
            },
            "max_iters": 20, "swarm_size": 8, "seed": 7,
        }}),
    ));
    docs
}

#[test]
fn a_hit_gives_the_same_document_as_a_fresh_computation() {
    let _serial = serial();
    let docs = documents();
    cache::set_capacity(0);
    let fresh: Vec<String> = docs.iter().map(|(_, d)| run(d)).collect();
    cache::set_capacity(256 << 20);
    let before = cache::usage();
    // Forward, then backward: the second pass finds every engine and profile kept, each
    // last used by a job of another kind (an analyze job after a balance job built the
    // QR forms of the same decomposition must still sum its tables over the samples).
    let order: Vec<usize> = (0..docs.len()).chain((0..docs.len()).rev()).collect();
    for i in order {
        let (name, doc) = &docs[i];
        let again = run(doc);
        assert!(
            same(&again, &fresh[i]),
            "{name}: the result with the cache on differs from the fresh one"
        );
    }
    let after = cache::usage();
    assert!(
        after.hits - before.hits >= docs.len() as u64,
        "the second pass hit the cache: {before:?} → {after:?}"
    );
    cache::set_capacity(0);
}

/// 100 samples of the preset at a constant speed.
fn decomposition() -> Decomposition {
    let job = support::preset_job(json!({}));
    let profile = SpeedProfile::Constant {
        omega: 100.0,
        duration: 100.0 / job.sample_rate,
    };
    Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &profile,
        job.sample_rate,
    )
}

#[test]
fn the_least_recently_used_goes_first_and_a_large_entry_is_not_kept() {
    let _serial = serial();
    let one = decomposition().bytes();
    // Room for four entries (a one-byte key each), not five; each is a quarter of it.
    cache::set_capacity(4 * (one + 1) + 1);
    assert_eq!(cache::usage().entries, 0);
    let built = std::cell::Cell::new(0);
    let get = |key: &str| {
        cache::get_or_compute(
            || key.to_string(),
            || {
                built.set(built.get() + 1);
                decomposition()
            },
        )
    };
    let (a, forms_a) = get("a");
    let (a2, forms_a2) = get("a");
    assert!(Arc::ptr_eq(&a, &a2) && Arc::ptr_eq(&forms_a, &forms_a2));
    for key in ["b", "c", "d"] {
        get(key);
    }
    assert_eq!(cache::usage().entries, 4);
    assert_eq!(cache::usage().bytes, 4 * (one + 1));
    get("a"); // now "b" is the least recently used
    get("e");
    assert_eq!(cache::usage().entries, 4);
    let before = built.get();
    for key in ["a", "c", "d", "e"] {
        get(key);
    }
    assert_eq!(built.get(), before, "a, c, d and e stay kept");
    get("b");
    assert_eq!(built.get(), before + 1, "b was evicted and is built again");

    // Over a quarter of the capacity: built every time, never kept.
    cache::set_capacity(3 * one);
    assert_eq!(
        cache::usage().entries,
        2,
        "a lower capacity evicts down to what fits"
    );
    let (x, _) = cache::get_or_compute(|| "big".into(), decomposition);
    let (y, _) = cache::get_or_compute(|| "big".into(), decomposition);
    assert!(!Arc::ptr_eq(&x, &y));
    assert_eq!(cache::usage().entries, 2);

    // Off: every call builds, nothing is kept.
    cache::set_capacity(0);
    let (x, _) = cache::get_or_compute(|| "a".into(), decomposition);
    let (y, _) = cache::get_or_compute(|| "a".into(), decomposition);
    assert!(!Arc::ptr_eq(&x, &y));
    assert_eq!(cache::usage().bytes, 0);
}

/// The preset as `edit` changes it (`what` names the change), accepted.
fn preset_edited(what: &str, edit: impl FnOnce(&mut Value)) -> dcr::domain::Job {
    let mut doc: Value =
        serde_json::from_str(dcr::input::presets::preset("paper").expect("the preset")).unwrap();
    edit(&mut doc);
    dcr::kinds::accept(doc, &Limits::default())
        .unwrap_or_else(|e| panic!("{what}: a valid job: {e}"))
        .validated
        .job
}

/// The preset with the value at `pointer` replaced, accepted.
fn preset_with(pointer: &str, value: Value) -> dcr::domain::Job {
    preset_edited(pointer, |doc| {
        *doc.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("{pointer} in the preset")) = value;
    })
}

fn key_of(job: &dcr::domain::Job) -> String {
    Decomposition::key(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &job.vs,
        job.sample_rate,
    )
}

/// The key changes with every input the decomposition reads, and not with the masses and
/// bounds it does not read (a balance run with other bounds reuses the engine).
#[test]
fn the_key_follows_what_the_decomposition_reads() {
    // The last check builds decompositions: not while another test has the cache on.
    let _serial = serial();
    let base = key_of(&preset_with("/sample_rate_hz", json!(10000)));
    for (pointer, value) in [
        ("/mechanism/crank_mm", json!(141.5)),
        ("/mechanism/links/coupler/mass_kg", json!(0.36)),
        ("/mechanism/links/rocker/inertia_kg_mm2", json!(34166.0)),
        ("/mechanism/plane_spacing_mm", json!(101.0)),
        ("/mechanism/orientation_deg", json!([0, 0, 1])),
        ("/mechanism/branch", json!("crossed")),
        ("/counterweights/0/radius_mm", json!(100.5)),
        ("/counterweights/0/angle_deg", json!(179.0)),
        ("/counterweights/0/link", json!("rocker")),
        ("/counterweights/0/mechanism", json!(2)),
        ("/engine/cog_mm", json!([0, 0, 1])),
        ("/sample_rate_hz", json!(9000)),
    ] {
        let job = preset_with(pointer, value.clone());
        assert_ne!(key_of(&job), base, "{pointer} = {value}");
    }
    for (pointer, value) in [
        ("/counterweights/0/min_kg", json!(0.5)),
        ("/counterweights/0/max_kg", json!(5.0)),
        ("/counterweights/0/initial_kg", json!(1.0)),
        ("/counterweights/0/name", json!("renamed")),
        ("/engine/mass_kg", json!(40.0)),
    ] {
        let job = preset_with(pointer, value.clone());
        assert_eq!(
            key_of(&job),
            base,
            "{pointer} = {value} is not read by the decomposition"
        );
    }
    // And equal keys do mean equal decompositions: the same samples, bit for bit.
    let job = preset_with("/counterweights/0/max_kg", json!(5.0));
    let other = preset_with("/counterweights/0/min_kg", json!(0.5));
    let (a, b) = (Evaluations::new(&job), Evaluations::new(&other));
    assert!(*a.vs.decomposition == *b.vs.decomposition);
    let fixed_columns = a.vs.decomposition.counterweights();

    // A free placement's initial radius and angle are where its solver starts, not what
    // its columns are: jobs that differ only there share the engine, and the
    // decompositions are the same bit for bit. Freeing it changes the columns.
    let free = |radius: f64, angle: f64| {
        preset_edited("a free placement", |doc| {
            let cw = &mut doc["counterweights"][0];
            for (field, value) in [
                ("radius_min_mm", 50.0),
                ("radius_max_mm", 200.0),
                ("angle_min_deg", 90.0),
                ("angle_max_deg", 270.0),
                ("radius_mm", radius),
                ("angle_deg", angle),
            ] {
                cw[field] = json!(value);
            }
            doc["sample_rate_hz"] = json!(10000);
        })
    };
    let (start, elsewhere) = (free(100.0, 180.0), free(150.0, 200.0));
    assert_eq!(key_of(&start), key_of(&elsewhere));
    assert_ne!(key_of(&start), base);
    let (a, b) = (Evaluations::new(&start), Evaluations::new(&elsewhere));
    assert!(*a.vs.decomposition == *b.vs.decomposition);
    assert_ne!(a.vs.decomposition.counterweights(), fixed_columns);
}
