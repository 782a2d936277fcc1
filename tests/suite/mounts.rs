//! `kind: "mounts"`: identification against known truth and the paper's Table 5, every
//! objective term against an independent computation, the order-margin example checked
//! from the result's modes, reruns, cancellation, and bad input.

use crate::support;

use dcr::domain::{
    DecouplingTarget, Dof, FrequencyWindow, Limits, Mount, OrderMargin, WindowTarget,
};
use dcr::mounts::terms::{self, DesignMode};
use dcr::mounts::{Harmonics, design_modes, stiffness_damping};
use dcr::pipeline::Control;
use dcr::vibration::{self, Discretised, System};
use nalgebra::{Matrix6, SMatrix, SymmetricEigen, Vector3, Vector6};
use serde_json::{Value, json};
use std::f64::consts::PI;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

const TABLE5: [f64; 6] = [9.898, 19.303, 24.952, 72.748, 74.600, 76.123];

fn example(name: &str) -> Value {
    let text = match name {
        "table5" => include_str!("../../examples/mounts/table5_identification.json"),
        "order_margin" => include_str!("../../examples/mounts/order_margin.json"),
        _ => unreachable!(),
    };
    serde_json::from_str(text).unwrap()
}

fn run(doc: Value) -> Value {
    let job = dcr::kinds::accept(doc, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    serde_json::to_value(job.run(&Control::default()).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn frequencies(design: &Value) -> Vec<f64> {
    design["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect()
}

/// The tie list setting mounts 1–3 to mount 0's value times the given signs.
fn ties(field: &str, axis: usize, signs: [f64; 3]) -> Value {
    (1..4)
        .zip(signs)
        .map(|(m, s)| json!({"pointer": format!("/engine/mounts/{m}/{field}/{axis}"), "scale": s}))
        .collect()
}

fn stiffness_variable(axis: usize, min: f64, max: f64) -> Value {
    json!({
        "pointer": format!("/engine/mounts/0/stiffness_n_per_mm/{axis}"),
        "min": min, "max": max,
        "tied": ties("stiffness_n_per_mm", axis, [1.0, 1.0, 1.0]),
    })
}

// ---------------------------------------------------------------------------------------
// Identification

/// Known anisotropic mounts at asymmetric positions, one of them turned, on a block with
/// products of inertia: every mode couples translations and rotations.
fn synthetic_engine(k: [f64; 3]) -> Value {
    let positions = [
        [420.0, 260.0, 35.0],
        [390.0, -230.0, -20.0],
        [-410.0, 250.0, 10.0],
        [-380.0, -270.0, -15.0],
    ];
    let mounts: Vec<Value> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            json!({
                "position_mm": p,
                "stiffness_n_per_mm": k,
                "damping_n_s_per_mm": [0.1, 0.1, 0.1],
                "orientation_deg": if i == 1 { [0.0, 0.0, 20.0] } else { [0.0, 0.0, 0.0] },
            })
        })
        .collect();
    json!({
        "mass_kg": 30.5,
        "cog_mm": [0, 0, 0],
        "inertia_kg_mm2": {"xx": 1.2e8, "yy": 8.8e7, "zz": 6.4e7, "xy": 4e6, "yz": -2e6, "zx": 1e6},
        "mounts": mounts,
    })
}

/// The six natural frequencies (Hz) of a validated engine section.
fn natural_frequencies(engine: Value) -> (Vec<f64>, System) {
    let job = support::preset_job(json!({"kind": "analyze", "engine": engine}));
    let system = System::assemble(&job.block).unwrap();
    (vibration::modal(&system).unwrap().frequencies_hz(), system)
}

/// Identifiable: K is linear in the three tied stiffnesses, K = Σ_a k_a K_a, so the
/// sensitivities of the eigenvalues are ∂ω_r²/∂k_a = φ_rᵀ K_a φ_r (mass-normalised φ).
/// Three parameters from six distinct frequencies are locally identifiable when this 6×3
/// Jacobian has full rank, which the test checks (its smallest singular value is well
/// away from zero relative to its largest); the asymmetric layout, the turned mount and
/// the products of inertia rule out the x↔y swaps a symmetric layout would allow.
#[test]
fn identification_recovers_the_tied_stiffnesses_from_a_wrong_start() {
    let truth = [1500.0, 900.0, 2200.0];
    let (measured, system) = natural_frequencies(synthetic_engine(truth));
    assert!(
        measured.windows(2).all(|w| w[1] - w[0] > 0.1),
        "{measured:?}"
    );

    // The Jacobian of ω² in the three per-axis stiffnesses, by linearity: K_a is K of
    // the same layout with only axis a stiff (1 N/m).
    let modal = vibration::modal(&system).unwrap();
    let phi = modal.shapes();
    let unit_k = |a: usize| {
        let mut k = [0.0; 3];
        k[a] = 1e-3; // 1 N/m in N/mm
        stiffness_of(synthetic_engine(k))
    };
    let jac = SMatrix::<f64, 6, 3>::from_fn(|r, a| {
        let ka = unit_k(a);
        (phi.column(r).transpose() * ka * phi.column(r))[(0, 0)]
    });
    let sv = jac.svd(false, false).singular_values;
    assert!(
        sv.min() > 1e-3 * sv.max(),
        "the Jacobian has full rank: {sv:?}"
    );

    let doc = json!({
        "preset": "paper",
        "kind": "mounts",
        "analysis": false,
        "engine": synthetic_engine([1000.0, 1000.0, 1000.0]),
        "mounts_design": {
            "variables": [
                stiffness_variable(0, 200.0, 5000.0),
                stiffness_variable(1, 200.0, 5000.0),
                stiffness_variable(2, 200.0, 5000.0),
            ],
            "objective": {"match": {"frequencies_hz": measured}},
        },
    });
    let result = run(doc);
    let vars = result["mounts"]["variables"].as_array().unwrap();
    for (v, k) in vars.iter().zip(truth) {
        let found = v["optimized"].as_f64().unwrap();
        assert!(
            ((found - k) / k).abs() < 1e-4,
            "{}: {found} against {k}",
            v["pointer"]
        );
        assert_eq!(v["initial"].as_f64().unwrap(), 1000.0);
    }
    // The tied mounts carry the same stiffness.
    for m in result["mounts"]["optimized"]["mounts"].as_array().unwrap() {
        let k = floats(&m["stiffness_n_per_mm"]);
        for (a, t) in k.iter().zip(truth) {
            assert!(((a - t) / t).abs() < 1e-4);
        }
    }
}

/// K of a validated engine (for the sensitivities).
fn stiffness_of(engine: Value) -> Matrix6<f64> {
    let job = support::preset_job(json!({"kind": "analyze", "analysis": false, "engine": engine}));
    stiffness_damping(&job.block.mounts).0
}

#[test]
fn the_papers_table_5_is_matched_to_its_stated_accuracy() {
    let result = run(example("table5"));
    let m = &result["mounts"];
    let f = frequencies(&m["optimized"]);
    let errors: Vec<f64> = f.iter().zip(TABLE5).map(|(a, b)| (a - b) / b).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / 6.0).sqrt();
    let worst = errors.iter().map(|e| e.abs()).fold(0.0, f64::max);
    assert!(rms <= 0.0040, "RMS error {:.4} %", 100.0 * rms);
    assert!(worst <= 0.0055, "worst error {:.4} %", 100.0 * worst);
    // The term is the sum of the squared relative errors the test recomputed.
    let term = m["objective"]["terms"]["match"]["optimized"]
        .as_f64()
        .unwrap();
    assert!((term - 6.0 * rms * rms).abs() < 1e-12);
    // The least-squares design: 1670.3 / 1580.7 / 1763.0 N/mm at (±426.8, ±256.2, 0) mm.
    let found: Vec<f64> = m["variables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["optimized"].as_f64().unwrap())
        .collect();
    for (x, expected) in found.iter().zip([1670.3, 1580.7, 1763.0, 426.8, 256.2]) {
        assert!(
            ((x - expected) / expected).abs() < 1e-3,
            "{found:?} against the stated least-squares design"
        );
    }
    // Mirrored positions stay mirrored.
    let mounts = m["optimized"]["mounts"].as_array().unwrap();
    let p: Vec<Vec<f64>> = mounts.iter().map(|m| floats(&m["position_mm"])).collect();
    assert_eq!(p[1][0], p[0][0]);
    assert_eq!(p[2][0], -p[0][0]);
    assert_eq!(p[3][1], -p[0][1]);
    // Table 1's isotropic 1900 N/mm puts all three translations at 79.45 Hz.
    let initial = frequencies(&m["initial"]);
    for f in &initial[3..] {
        assert!((f - 79.45).abs() < 0.01, "{initial:?}");
    }
    // The usual analyses ran on the optimised design.
    let modal: Vec<f64> = result["modal"]["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    for (a, b) in modal.iter().zip(&f) {
        assert!((a - b).abs() < 1e-9 * b);
    }
    assert!(result["frf"]["table"].as_array().unwrap().len() == 6);
    assert!(result["critical_speeds"]["crossings"].is_array());
    assert!(result["response"]["balanced"]["mount_force_rms_n"].is_array());
    for plot in ["decoupling", "campbell"] {
        let data: dcr::report::ResultDocument = serde_json::from_value(result.clone()).unwrap();
        let name = dcr::plots::PlotName::parse(plot).unwrap();
        let svg = dcr::plots::render(name, &data, &Default::default()).unwrap();
        roxmltree::Document::parse(&svg).unwrap();
    }
}

// ---------------------------------------------------------------------------------------
// The order-margin example

#[test]
fn the_order_margin_example_leaves_no_frequency_in_a_band() {
    let doc = example("order_margin");
    let result = run(doc.clone());
    let m = &result["mounts"];
    let om = &doc["mounts_design"]["objective"]["order_margin"];
    let range = floats(&om["rpm_range"]);
    let margin = om["margin_pct"].as_f64().unwrap() / 100.0;
    let f = frequencies(&m["optimized"]);
    for order in floats(&om["orders"]) {
        let lo = (1.0 - margin) * order * range[0] / 60.0;
        let hi = (1.0 + margin) * order * range[1] / 60.0;
        for fn_ in &f {
            assert!(
                !(*fn_ > lo && *fn_ < hi),
                "{fn_} Hz inside order {order}'s band [{lo}, {hi}]"
            );
        }
    }
    // Each excitation frequency of the range is at least the margin away from every
    // natural frequency, checked on a fine speed grid.
    for i in 0..=4200 {
        let rpm = range[0] + (range[1] - range[0]) * i as f64 / 4200.0;
        for order in [1.0, 2.0] {
            let fe = order * rpm / 60.0;
            for fn_ in &f {
                assert!((fn_ - fe).abs() >= margin * fe * (1.0 - 1e-12));
            }
        }
    }
    assert!(
        m["optimized"]["order_margin"]["inside"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    // Roll decoupled ≥ 90 %, or the result says by how much it is missed.
    let target = &m["optimized"]["decoupling"][0];
    assert_eq!(target["dof"], "rz");
    let share = target["energy_pct"].as_f64().unwrap();
    let shortfall = target["shortfall_pct"].as_f64().unwrap();
    assert_eq!(shortfall, (90.0 - share).max(0.0));
    assert_eq!(target["met"].as_bool().unwrap(), shortfall == 0.0);
    let mode = target["mode"].as_u64().unwrap() as usize;
    let row = floats(&m["optimized"]["modes"][mode - 1]["energy_pct"]);
    assert_eq!(row[5], share);
    assert!(target["met"].as_bool().unwrap(), "{target}");
    // Static sag ≤ 3 mm at every mount.
    for d in floats(&m["optimized"]["static_deflection_mm"]) {
        assert!(d <= 3.0 + 1e-9, "{d} mm");
    }
    // The initial design had modes in the bands: the term fell from positive to zero.
    let term = &m["objective"]["terms"]["order_margin"];
    assert!(term["initial"].as_f64().unwrap() > 0.0);
    assert_eq!(term["optimized"].as_f64().unwrap(), 0.0);
}

// ---------------------------------------------------------------------------------------
// Each term against an independent computation

/// A design with distinct frequencies and every mode coupled.
fn coupled_design() -> (Matrix6<f64>, Matrix6<f64>, Matrix6<f64>, Vec<Mount>) {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "engine": synthetic_engine([1500.0, 900.0, 2200.0]),
    }));
    let m = dcr::mounts::space::mass_matrix(&job.block);
    let (k, c) = stiffness_damping(&job.block.mounts);
    (m, k, c, job.block.mounts)
}

#[test]
fn the_energy_table_agrees_with_a_symmetric_square_root_reduction() {
    let (m, k, _, _) = coupled_design();
    let modes = design_modes(&m, &k).unwrap();
    // Second method: M^(-1/2) K M^(-1/2) by the eigen-decomposition of M (not Cholesky).
    let em = SymmetricEigen::new(m);
    let m_inv_sqrt = em.eigenvectors
        * Matrix6::from_diagonal(&em.eigenvalues.map(|v| 1.0 / v.sqrt()))
        * em.eigenvectors.transpose();
    let reduced = m_inv_sqrt * k * m_inv_sqrt;
    let e = SymmetricEigen::new((reduced + reduced.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    for (r, &j) in order.iter().enumerate() {
        let f = e.eigenvalues[j].sqrt() / (2.0 * PI);
        assert!((f - modes[r].frequency_hz).abs() < 1e-10 * f);
        let phi: Vector6<f64> = m_inv_sqrt * e.eigenvectors.column(j);
        let mphi = m * phi;
        let total = phi.dot(&mphi);
        let mut sum = 0.0_f64;
        for d in 0..6 {
            let pct = 100.0 * phi[d] * mphi[d] / total;
            assert!(
                (pct - modes[r].energy_pct[d]).abs() < 1e-8,
                "mode {r} dof {d}: {pct} vs {}",
                modes[r].energy_pct[d]
            );
            sum += modes[r].energy_pct[d];
        }
        assert!((sum - 100.0).abs() < 1e-9);
    }
    // The decoupling term from the table by hand: the mode with the largest rz share.
    let targets = [
        DecouplingTarget {
            dof: Dof::Rz,
            min_energy_pct: 99.5,
        },
        DecouplingTarget {
            dof: Dof::X,
            min_energy_pct: 10.0,
        },
    ];
    let mut expected = 0.0;
    for t in &targets {
        let share = modes
            .iter()
            .map(|m| m.energy_pct[t.dof.index()])
            .fold(f64::NEG_INFINITY, f64::max);
        expected += ((t.min_energy_pct - share).max(0.0) / 100.0).powi(2);
    }
    assert!(expected > 0.0);
    assert_eq!(terms::decoupling(&modes, &targets), expected);
}

fn modes_at(frequencies: &[f64]) -> Vec<DesignMode> {
    frequencies
        .iter()
        .enumerate()
        .map(|(r, &f)| {
            let mut energy_pct = [0.0; 6];
            energy_pct[r] = 100.0;
            DesignMode {
                frequency_hz: f,
                energy_pct,
                dominant: Dof::ALL[r],
            }
        })
        .collect()
}

#[test]
fn the_order_margin_penalty_is_zero_exactly_when_no_frequency_is_in_a_band() {
    // Orders 1, 2 over 800–5000 rpm, ±10 %: bands (12, 91.67) and (24, 183.33) Hz.
    let margin = OrderMargin {
        orders: vec![1, 2],
        speed_range: (800.0 * PI / 30.0, 5000.0 * PI / 30.0),
        margin: 0.1,
    };
    let clear = modes_at(&[3.0, 5.0, 8.0, 11.9, 190.0, 250.0]);
    assert_eq!(terms::order_margin(&clear, &margin), 0.0);
    // On a band's end is not inside it.
    let edge = modes_at(&[
        3.0,
        5.0,
        8.0,
        0.9 * 800.0 / 60.0,
        1.1 * 2.0 * 5000.0 / 60.0,
        250.0,
    ]);
    assert_eq!(terms::order_margin(&edge, &margin), 0.0);
    // 20 Hz: 8 Hz inside order 1's band, outside order 2's; 100 Hz: outside order 1's,
    // 76 Hz inside order 2's band (from 24) but 83.33 from its top.
    let inside = modes_at(&[3.0, 5.0, 8.0, 20.0, 100.0, 250.0]);
    let lo1 = 0.9 * 800.0 / 60.0;
    let hi2 = 1.1 * 2.0 * 5000.0 / 60.0;
    let lo2 = 0.9 * 2.0 * 800.0 / 60.0;
    let expected =
        ((20.0 - lo1) / 20.0_f64).powi(2) + ((100.0_f64 - lo2).min(hi2 - 100.0) / 100.0).powi(2);
    let got = terms::order_margin(&inside, &margin);
    assert!((got - expected).abs() < 1e-15, "{got} vs {expected}");
    assert!(got > 0.0);
}

#[test]
fn frequency_windows_and_match_are_their_sums_of_squares() {
    let modes = modes_at(&[4.0, 6.0, 9.0, 30.0, 40.0, 55.0]);
    let windows = [
        // rz's mode is the sixth (55 Hz): 5 Hz above [40, 50], centre 45.
        FrequencyWindow {
            target: WindowTarget::Dof(Dof::Rz),
            min_hz: 40.0,
            max_hz: 50.0,
        },
        // Mode 1 (4 Hz): 1 Hz below [5, 7], centre 6.
        FrequencyWindow {
            target: WindowTarget::Mode(1),
            min_hz: 5.0,
            max_hz: 7.0,
        },
        // Mode 3 (9 Hz) inside [8, 10].
        FrequencyWindow {
            target: WindowTarget::Mode(3),
            min_hz: 8.0,
            max_hz: 10.0,
        },
    ];
    let expected = (5.0f64 / 45.0).powi(2) + (1.0f64 / 6.0).powi(2);
    assert!((terms::frequency_windows(&modes, &windows) - expected).abs() < 1e-15);
    let measured = [4.4, 6.0, 9.0, 30.0, 40.0, 50.0];
    let expected = (0.4f64 / 4.4).powi(2) + (5.0f64 / 50.0).powi(2);
    assert!((terms::match_frequencies(&modes, &measured) - expected).abs() < 1e-15);
}

#[test]
fn static_deflection_is_the_weight_over_the_parallel_stiffness_on_a_symmetric_layout() {
    // The preset: four mounts at (±400, ±245, 0) mm about the centre of gravity. Make
    // them anisotropic: the weight along −y (or x) deflects every mount by m·g/(4 k_axis)
    // and the block does not turn.
    let k = [1200.0, 800.0, 1500.0];
    let job = support::preset_job(
        json!({"kind": "analyze", "analysis": false, "engine": {"mounts": [
            {"position_mm": [400, 245, 0], "stiffness_n_per_mm": k, "damping_n_s_per_mm": [0.1, 0.1, 0.1]},
            {"position_mm": [400, -245, 0], "stiffness_n_per_mm": k, "damping_n_s_per_mm": [0.1, 0.1, 0.1]},
            {"position_mm": [-400, 245, 0], "stiffness_n_per_mm": k, "damping_n_s_per_mm": [0.1, 0.1, 0.1]},
            {"position_mm": [-400, -245, 0], "stiffness_n_per_mm": k, "damping_n_s_per_mm": [0.1, 0.1, 0.1]},
        ]}}),
    );
    let (kk, _) = stiffness_damping(&job.block.mounts);
    let mass = job.block.mass;
    for (gravity, axis) in [([0.0, -9.81, 0.0], 1), ([3.0, 0.0, 0.0], 0)] {
        let u = terms::static_deflections(&kk, mass, gravity, &job.block.mounts).unwrap();
        let by_hand = mass * gravity[axis] / (4.0 * k[axis] * 1e3);
        for d in &u {
            let mut expected = Vector3::zeros();
            expected[axis] = by_hand;
            assert!(
                (d - expected).norm() < 1e-12 * by_hand.abs(),
                "{d} vs {expected}"
            );
        }
        // The penalty with max at half the sag: 4 mounts × ((2 max − max)/max)² = 4.
        let max = 0.5 * by_hand.abs();
        assert!((terms::static_deflection(&u, max) - 4.0).abs() < 1e-9);
        assert_eq!(terms::static_deflection(&u, 2.0 * by_hand.abs()), 0.0);
    }
}

#[test]
fn the_transmitted_force_equals_the_time_domain_periodic_steady_state() {
    // The coupled design, damped enough to have well-defined steady-state force peaks,
    // excited by one revolution of the preset's wrench at 2000 rpm (masses 2 kg).
    let job = support::preset_job(json!({
        "kind": "analyze",
        "engine": synthetic_engine([1500.0, 900.0, 2200.0]),
    }));
    let omega = 2000.0 * PI / 30.0;
    let (period, duration) =
        dcr::pipeline::mounts::revolution_wrench(&job, omega, &job.given_masses());
    let harmonics = Harmonics::new(&period, duration);
    let (m, k, c, mounts) = coupled_design();
    let by_harmonics = harmonics.mount_force_rms(&m, &k, &c, &mounts).unwrap();

    // Time domain: the exact FOH discretisation at the period's step, started from the
    // periodic state z₀ = (I − Φᴺ)⁻¹ d (d: one period from rest), stepped one period.
    let system = System::assemble(&job.block).unwrap();
    let np = period.len();
    let dt = duration / np as f64;
    let disc = Discretised::new(&system, dt).unwrap();
    let step = |z: &SMatrix<f64, 12, 1>, k: usize| {
        disc.step(
            z,
            &Vector6::from(period[k % np]),
            &Vector6::from(period[(k + 1) % np]),
        )
    };
    let mut d = SMatrix::<f64, 12, 1>::zeros();
    for i in 0..np {
        d = step(&d, i);
    }
    let mut power = SMatrix::<f64, 12, 12>::identity();
    for _ in 0..np {
        power = disc.phi * power;
    }
    let mut z = (SMatrix::<f64, 12, 12>::identity() - power)
        .lu()
        .solve(&d)
        .unwrap();
    let mut states = Vec::with_capacity(np);
    for i in 0..np {
        states.push(<[f64; 12]>::from(z));
        z = step(&z, i);
    }
    let forces = vibration::mount_forces(&system, &states);
    for (i, f) in forces.iter().enumerate() {
        let rms = (f.iter().map(|v| v.norm_squared()).sum::<f64>() / np as f64).sqrt();
        let diff = (by_harmonics[i] - rms).abs() / rms;
        assert!(
            diff <= 0.005,
            "mount {i}: harmonics {} N, time domain {rms} N ({:.4} %)",
            by_harmonics[i],
            100.0 * diff
        );
    }
    assert!(harmonics.terms.len() < harmonics.bins);
}

// ---------------------------------------------------------------------------------------
// The job: reruns, progress, cancel

fn quick_design() -> Value {
    json!({
        "preset": "paper",
        "kind": "mounts",
        "analysis": false,
        "mounts_design": {
            "variables": [stiffness_variable(1, 20.0, 3000.0)],
            "objective": {
                "frequency_windows": {"windows": [{"dof": "y", "min_hz": 30, "max_hz": 40}]},
                "transmitted_force": {"weight": 0.01},
            },
            "max_iters": 30,
            "swarm_size": 10,
            "seed": 7,
        },
    })
}

#[test]
fn a_mounts_job_reruns_bit_for_bit_and_reports_progress() {
    let job = dcr::kinds::accept(quick_design(), &Limits::default()).unwrap();
    let calls = Arc::new(AtomicUsize::new(0));
    let counter = calls.clone();
    let control = Control {
        progress: Some(Arc::new(move |_| {
            counter.fetch_add(1, Ordering::Relaxed);
        })),
        ..Control::default()
    };
    let strip = |mut v: Value| {
        v["mounts"]["solver"]["elapsed_ms"] = Value::Null;
        v
    };
    let a = strip(serde_json::to_value(job.run(&control).unwrap()).unwrap());
    let b = strip(serde_json::to_value(job.run(&Control::default()).unwrap()).unwrap());
    assert_eq!(a, b);
    assert!(calls.load(Ordering::Relaxed) >= 30);
    assert_eq!(a["kind"], "mounts");
    assert_eq!(a["mounts"]["solver"]["seed"], 7);
    // The transmitted-force term is 1 on the initial design by definition.
    let t = &a["mounts"]["objective"]["terms"]["transmitted_force"];
    assert_eq!(t["initial"].as_f64().unwrap(), 1.0);
    let f = &a["mounts"]["initial"]["transmitted_force_rms_n"];
    assert_eq!(f.as_array().unwrap().len(), 4);
    // The y mode moved into its window.
    let ky = a["mounts"]["variables"][0]["optimized"].as_f64().unwrap();
    assert!(ky < 1900.0);
    // The canonical document states the defaults it ran with.
    let canon = serde_json::to_value(&job.document).unwrap();
    assert_eq!(
        canon["mounts_design"]["objective"]["transmitted_force"]["rpm"],
        2000.0
    );
    assert_eq!(canon["mounts_design"]["tolerance"], 1e-12);
}

#[test]
fn a_cancelled_mounts_job_stops() {
    let job = dcr::kinds::accept(quick_design(), &Limits::default()).unwrap();
    let control = Control::default();
    control.cancel.store(true, Ordering::Relaxed);
    assert_eq!(job.run(&control), Err(dcr::kinds::Failure::Cancelled));
}

// ---------------------------------------------------------------------------------------
// Bad input: 422 naming the field and the rule

fn violation(design: Value) -> (String, Option<String>) {
    let doc = json!({"preset": "paper", "kind": "mounts", "mounts_design": design});
    let e = dcr::kinds::accept(doc, &Limits::default()).expect_err("rejected");
    let v = &e.violations[0];
    (
        v.pointer.clone(),
        v.rule.map(|r| {
            serde_json::to_value(r)
                .unwrap()
                .as_str()
                .unwrap()
                .to_string()
        }),
    )
}

fn with_variable(variable: Value) -> Value {
    json!({"variables": [variable], "objective": {"match": {"frequencies_hz": TABLE5}}})
}

#[test]
fn every_bad_design_is_named_with_its_field_and_rule() {
    let k0 = "/engine/mounts/0/stiffness_n_per_mm/0";
    let cases: Vec<(Value, &str, Option<&str>)> = vec![
        (
            with_variable(
                json!({"pointer": "/engine/mounts/7/stiffness_n_per_mm/0", "min": 1, "max": 2}),
            ),
            "/mounts_design/variables/0/pointer",
            Some("design_pointer"),
        ),
        (
            with_variable(json!({"pointer": "/engine/mass_kg", "min": 1, "max": 2})),
            "/mounts_design/variables/0/pointer",
            Some("design_pointer"),
        ),
        (
            with_variable(json!({"pointer": k0, "min": 100, "max": 1000})),
            "/mounts_design/variables/0",
            Some("bounds_order"),
        ),
        (
            with_variable(json!({"pointer": k0, "min": -5, "max": 3000})),
            "/mounts_design/variables/0/min",
            Some("design_range"),
        ),
        (
            with_variable(json!({"pointer": k0, "min": 100, "max": 3000,
                "tied": [{"pointer": k0}]})),
            "/mounts_design/variables/0/tied/0/pointer",
            Some("tie_to_self"),
        ),
        (
            with_variable(json!({"pointer": k0, "min": 100, "max": 3000,
                "tied": [{"pointer": "/engine/mounts/1/position_mm/0"}]})),
            "/mounts_design/variables/0/tied/0/pointer",
            Some("tie_units"),
        ),
        (
            with_variable(json!({"pointer": k0, "min": 100, "max": 3000,
                "tied": [{"pointer": "/engine/mounts/1/stiffness_n_per_mm/0", "scale": -1}]})),
            "/mounts_design/variables/0/tied/0/scale",
            Some("design_range"),
        ),
        (
            json!({"variables": [
                {"pointer": k0, "min": 100, "max": 3000,
                 "tied": [{"pointer": "/engine/mounts/1/stiffness_n_per_mm/0"}]},
                {"pointer": "/engine/mounts/1/stiffness_n_per_mm/0", "min": 100, "max": 3000,
                 "tied": [{"pointer": k0}]},
            ], "objective": {"match": {"frequencies_hz": TABLE5}}}),
            "/mounts_design/variables/0/tied/0/pointer",
            Some("tie_cycle"),
        ),
        (
            json!({"variables": [
                {"pointer": k0, "min": 100, "max": 3000},
                {"pointer": "/engine/mounts/1/stiffness_n_per_mm/1", "min": 100, "max": 3000,
                 "tied": [{"pointer": k0}]},
            ], "objective": {"match": {"frequencies_hz": TABLE5}}}),
            "/mounts_design/variables/1/tied/0/pointer",
            Some("duplicate_pointer"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}], "objective": {}}),
            "/mounts_design/objective",
            Some("terms_required"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"match": {"frequencies_hz": [1, 2, 3, 5, 4, 6]}}}),
            "/mounts_design/objective/match/frequencies_hz",
            Some("ascending"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"frequency_windows": {"windows": [
                       {"dof": "x", "mode": 2, "min_hz": 1, "max_hz": 2}]}}}),
            "/mounts_design/objective/frequency_windows/windows/0",
            Some("window_target"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"order_margin": {"orders": [1], "rpm_range": [3000, 800], "margin_pct": 5}}}),
            "/mounts_design/objective/order_margin/rpm_range",
            Some("interval_order"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"match": {"weight": 0, "frequencies_hz": TABLE5}}}),
            "/mounts_design/objective",
            Some("weights_not_both_zero"),
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"decoupling": {"targets": [{"dof": "yaw", "min_energy_pct": 90}]}}}),
            "/mounts_design/objective/decoupling/targets/0/dof",
            None,
        ),
        (
            json!({"variables": [{"pointer": k0, "min": 100, "max": 3000}],
                   "objective": {"transmitted_force": {"rpm": 1e-6}}}),
            "/mounts_design/objective/transmitted_force/rpm",
            Some("sample_cap"),
        ),
    ];
    for (design, pointer, rule) in cases {
        let (p, r) = violation(design.clone());
        assert_eq!(p, pointer, "{design}");
        assert_eq!(r.as_deref(), rule, "{design}");
    }
    // A mounts job without a design.
    let e = dcr::kinds::accept(
        json!({"preset": "paper", "kind": "mounts"}),
        &Limits::default(),
    )
    .unwrap_err();
    assert_eq!(e.violations[0].pointer, "/mounts_design");
    assert_eq!(
        e.violations[0].rule,
        Some(dcr::input::Rule::MountsDesignRequired)
    );
    // An initial design that does not hold the block (every stiffness tied to zero).
    let variables: Vec<Value> = (0..3)
        .map(|a| {
            json!({
                "pointer": format!("/engine/mounts/0/stiffness_n_per_mm/{a}"),
                "min": 0, "max": 3000,
                "tied": ties("stiffness_n_per_mm", a, [0.0, 0.0, 0.0]),
            })
        })
        .collect();
    let e = dcr::kinds::accept(
        json!({"preset": "paper", "kind": "mounts", "mounts_design": {
            "variables": variables,
            "objective": {"match": {"frequencies_hz": TABLE5}}}}),
        &Limits::default(),
    )
    .unwrap_err();
    assert_eq!(
        e.violations[0].rule,
        Some(dcr::input::Rule::MountsHoldBlock)
    );
}
