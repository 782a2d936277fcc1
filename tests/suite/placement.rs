//! Counterweight placement as design variables: the generalised-coordinate evaluation
//! against re-simulated kinematics, Berkof–Lowen's full force balance, the relaxation
//! bound, validation, and balance jobs over angles.

use crate::support;

use dcr::balancing::Control;
use dcr::balancing::Objective;
use dcr::balancing::placement::DesignSpace;
use dcr::balancing::relaxation::{RelaxedSet, relaxation_bound};
use dcr::domain::{Metric, Normalize, ObjectiveSettings};
use dcr::input::Rule;
use dcr::mechanism::{Decomposition, ProfileEvaluation};
use dcr::report::ResultDocument;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::{Value, json};

/// A random Grashof crank-rocker (mm) in a random layout, with a counterweight on every
/// link of both mechanisms whose radius and angle are free.
fn random_engine() -> impl Strategy<Value = Value> {
    (
        (150.0f64..400.0, 200.0f64..500.0, 200.0f64..500.0, 0.2f64..0.9),
        (0.0f64..360.0, any::<bool>(), 0.0f64..90.0, -40.0f64..40.0),
        (0.0f64..30.0, any::<bool>()),
    )
        .prop_filter_map(
            "not a crank-rocker",
            |((b, c, d, frac), (phase, mirror, rot, z), (tilt, crossed))| {
                let room = (d - (b - c).abs()).min(b + c - d);
                (room > 30.0).then(|| {
                    let a = frac * room;
                    let cw = |name: &str, m: u8, link: &str, r: f64, angle: f64, rmax: f64| {
                        json!({"name": name, "mechanism": m, "link": link, "radius_mm": r,
                               "angle_deg": angle, "radius_min_mm": 0.0, "radius_max_mm": rmax,
                               "angle_min_deg": angle - 180.0, "angle_max_deg": angle + 180.0})
                    };
                    json!({
                        "kind": "analyze",
                        "sample_rate_hz": 2000,
                        "speeds": {"vs": {"ramp_s": 0.2}, "cs": {"revolutions": 2}},
                        "mechanism": {
                            "crank_mm": a, "coupler_mm": b, "rocker_joint_mm": c, "ground_mm": d,
                            "rocker_mm": c * 1.5, "branch": if crossed { "crossed" } else { "open" },
                            "orientation_deg": [tilt, 0.5 * tilt, 0],
                            "links": {"crank": {"cog_mm": [a / 3.0, 5]}, "coupler": {"cog_mm": [b / 2.0, 10]},
                                      "rocker": {"cog_mm": [c * 0.7, -4]}},
                            "layout": [
                                {"origin_mm": [-d / 2.0, 0], "z_mm": {"crank": 50, "coupler": 40.0 + z, "rocker": 60}, "phase_deg": 0},
                                {"origin_mm": [d / 2.0, 20], "rotation_deg": 180.0 + rot, "mirror": mirror, "z_mm": -50, "phase_deg": phase}
                            ]
                        },
                        "counterweights": [
                            cw("c1", 1, "crank", a * 0.8, 180.0, a * 1.5), cw("k1", 1, "coupler", b * 0.3, 45.0, b),
                            cw("r1", 1, "rocker", c * 0.5, 170.0, c * 1.5),
                            cw("c2", 2, "crank", a * 0.7, 200.0, a * 1.5), cw("k2", 2, "coupler", b * 0.6, -30.0, b),
                            cw("r2", 2, "rocker", c * 0.4, 190.0, c * 1.5)
                        ]
                    })
                })
            },
        )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    /// The wrench from the precomputed generalised-coordinate columns at any (m, r, φ)
    /// equals the wrench of the kinematics re-run with each counterweight moved there.
    #[test]
    fn generalised_coordinates_equal_resimulated_kinematics(doc in random_engine(), seed in 0u64..1000) {
        let job = support::preset_job(doc);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for profile in [job.vs, job.cs] {
            let free = Decomposition::compute(&job.mechanism, &job.counterweights, &job.block.cog, &profile, job.sample_rate);
            prop_assert_eq!(free.layout().columns, 2 * (3 + 4 + 3));
            let n = job.counterweights.len();
            let masses: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..5.0)).collect();
            let radii: Vec<f64> = job.counterweights.iter()
                .map(|c| rng.random_range(0.0..c.placement.radius_bounds.unwrap()[1])).collect();
            let angles: Vec<f64> = (0..n).map(|_| rng.random_range(-7.0..7.0)).collect();
            let positions: Vec<[f64; 2]> = radii.iter().zip(&angles)
                .map(|(r, a)| dcr::domain::Counterweight::position_at(*r, *a)).collect();
            let q = free.layout().coefficients(&masses, &positions);
            let moved = job.placed(&masses, &radii, &angles);
            let fixed = Decomposition::compute(&moved.mechanism, &moved.counterweights, &moved.block.cog, &profile, moved.sample_rate);
            prop_assert_eq!(fixed.counterweights(), n);
            for c in 0..6 {
                let a = free.component(&q, c);
                let b = fixed.component(&masses, c);
                let scale = max_abs(&b).max(max_abs(fixed.series(0, c))).max(1e-300);
                let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                // Both sum the same terms in a different order: rounding of the largest.
                prop_assert!(worst <= 1e-10 * scale, "component {}: {} of {}", c, worst, scale);
            }
        }
    }
}

/// The design space maps x to q as the layout does from (m, position), and its
/// Jacobian matches central differences.
#[test]
fn design_coefficients_and_their_jacobian() {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "counterweights": [
            {"name": "a", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 170,
             "radius_min_mm": 50, "radius_max_mm": 140, "angle_min_deg": 90, "angle_max_deg": 270},
            {"name": "b", "mechanism": 1, "link": "coupler", "radius_mm": 100, "angle_deg": 10,
             "angle_min_deg": -90, "angle_max_deg": 90},
            {"name": "c", "mechanism": 2, "link": "rocker", "radius_mm": 200, "angle_deg": 180}
        ]
    }));
    let eval = ProfileEvaluation::new(&job, job.cs);
    let space = DesignSpace::new(&job.counterweights, eval.decomposition.layout());
    assert_eq!(space.dim(), 3 + 2 + 1);
    assert_eq!(eval.decomposition.layout().columns, 3 + 4 + 1);
    let x = [1.5, 0.12, 3.0, 0.7, 0.4, 2.2];
    let d = space.design(&x);
    assert_eq!(d.masses, [1.5, 0.7, 2.2]);
    assert_eq!(d.radii, [0.12, 0.1, 0.2]);
    for (a, b) in space
        .coefficients(&x)
        .iter()
        .zip(space.layout().coefficients(&d.masses, &d.positions()))
    {
        // m·r² against m·(x² + y²): rounding only.
        assert!((a - b).abs() <= 1e-15 * a.abs().max(1e-3), "{a} vs {b}");
    }
    let jac = space.jacobian(&x);
    for i in 0..x.len() {
        let h = 1e-6;
        let (mut up, mut down) = (x.to_vec(), x.to_vec());
        up[i] += h;
        down[i] -= h;
        let (qu, qd) = (space.coefficients(&up), space.coefficients(&down));
        for r in 0..qu.len() {
            let fd = (qu[r] - qd[r]) / (2.0 * h);
            assert!(
                (fd - jac[(r, i)]).abs() <= 1e-8,
                "∂q{r}/∂x{i}: {fd} vs {}",
                jac[(r, i)]
            );
        }
    }
}

/// Berkof–Lowen: the linkage's centre of mass is stationary, for every crank angle, iff
///   m_c·r_c·e^{iφ_c} = −m₃·a·(1 − ρ₃/b) − m₂·ρ₂ and m_r·r_r·e^{iφ_r} = −m₃·c·ρ₃/b − m₄·ρ₄
/// (ρ_i the link's centre of gravity in its body frame as a complex number). Force-only
/// balancing over free radii and angles must find both products for both mechanisms. The
/// second mechanism is mirrored, so its crank turns the other way: on one crankshaft
/// turning one way, a phase only multiplies the crank's force by a constant e^{iψ} and
/// the two crank weights could trade their products against each other.
#[test]
fn force_only_balancing_recovers_berkof_lowen() {
    let free = |name: &str, m: u8, link: &str, r: f64, rmax: f64| {
        json!({"name": name, "mechanism": m, "link": link, "radius_mm": r, "angle_deg": 150,
               "radius_min_mm": 20, "radius_max_mm": rmax, "angle_min_deg": 0, "angle_max_deg": 360,
               "min_kg": 0.05, "max_kg": 10, "initial_kg": 1.0})
    };
    let accepted = support::accepted(json!({
        "sample_rate_hz": 2000,
        "analysis": false,
        "mechanism": {
            "links": {"crank": {"cog_mm": [40, 8]}, "coupler": {"cog_mm": [120, 15]}, "rocker": {"cog_mm": [320, -10]}},
            "layout": [
                {"origin_mm": [-225, 0], "z_mm": 50, "phase_deg": 0},
                {"origin_mm": [225, 0], "rotation_deg": 180, "mirror": true, "z_mm": -50, "phase_deg": 90}
            ]
        },
        "counterweights": [free("c1", 1, "crank", 100.0, 200.0), free("r1", 1, "rocker", 200.0, 600.0),
                           free("c2", 2, "crank", 100.0, 200.0), free("r2", 2, "rocker", 200.0, 600.0)],
        "balance": {"objective": {"force_weight": 1, "moment_weight": 0}}
    }));
    let m = &accepted.validated.job.mechanism;
    let (a, b, c) = (m.linkage.crank, m.linkage.coupler, m.linkage.rocker_joint);
    let z = |p: [f64; 2]| nalgebra::Complex::new(p[0], p[1]);
    let rho3 = z(m.coupler.cog);
    let one = nalgebra::Complex::new(1.0, 0.0);
    let crank = -(one - rho3 / b) * (m.coupler.mass * a) - z(m.crank.cog) * m.crank.mass;
    let rocker = -rho3 * (m.coupler.mass * c / b) - z(m.rocker.cog) * m.rocker.mass;
    for solver in ["nelder_mead", "particle_swarm"] {
        let mut job = accepted.clone();
        job.validated.balance.solver = serde_json::from_value(json!(solver)).unwrap();
        let doc = job.run(&Control::default()).unwrap();
        let balance = doc.balance.as_ref().unwrap();
        for (cw, want) in balance
            .counterweights
            .iter()
            .zip([crank, rocker, crank, rocker])
        {
            let r = cw.optimized_radius_mm.unwrap() * 1e-3;
            let phi = cw.optimized_angle_deg.unwrap().to_radians();
            let got = nalgebra::Complex::from_polar(cw.optimized_kg * r, phi);
            assert!(
                (got - want).norm() <= 1e-6 * want.norm(),
                "{solver} {}: m·r·e^(iφ) = {got} kg·m, Berkof–Lowen {want}",
                cw.name
            );
        }
        let rms = doc.rms.as_ref().unwrap();
        assert!(
            rms.vs.F.balanced <= 1e-5 * rms.vs.F.unbalanced,
            "{solver}: F left {}",
            rms.vs.F.balanced
        );
        assert!(balance.objective.lower_bound <= balance.objective.optimized);
    }
}

fn objective(eval: &ProfileEvaluation, metric: Metric, weights: [f64; 2]) -> Objective {
    Objective::new(
        eval,
        &ObjectiveSettings {
            metric,
            normalize: Normalize::Unbalanced,
            force_weight: weights[0],
            moment_weight: weights[1],
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The relaxation's bound, from any start, never exceeds the objective of any design.
    #[test]
    fn the_relaxation_bound_never_exceeds_any_design(
        doc in random_engine(),
        sigma in 0.0f64..1.0,
        metric in prop::sample::select(vec![Metric::Rms, Metric::Mean, Metric::Peak]),
        seed in 0u64..1000,
    ) {
        let job = support::preset_job(doc);
        let eval = ProfileEvaluation::new(&job, job.cs);
        let o = objective(&eval, metric, [sigma, 1.0 - sigma]);
        let space = DesignSpace::new(&job.counterweights, eval.decomposition.layout());
        let set = RelaxedSet::new(&job.counterweights, space.layout());
        let bounds = space.bounds();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut sample = || -> Vec<f64> {
            bounds.lower.iter().zip(&bounds.upper).map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>()).collect()
        };
        let start = space.coefficients(&sample());
        let bound = relaxation_bound(&o, &set, &start, 60);
        prop_assert!(bound.lower_bound <= bound.value);
        for _ in 0..300 {
            let x = sample();
            let f = o.value(&space.coefficients(&x));
            prop_assert!(bound.lower_bound <= f * (1.0 + 1e-12) + 1e-15, "bound {} above f {}", bound.lower_bound, f);
        }
    }
}

fn rules(e: &dcr::input::ValidationError) -> Vec<(String, Option<Rule>)> {
    e.violations
        .iter()
        .map(|v| (v.pointer.clone(), v.rule))
        .collect()
}

#[test]
fn placement_bounds_are_validated_with_field_and_rule() {
    let with = |extra: Value| {
        let mut cw = json!({"name": "mu1", "mechanism": 1, "link": "rocker", "radius_mm": 200, "angle_deg": 180});
        dcr::input::merge_patch(&mut cw, extra);
        support::rejected(json!({"counterweights": [cw]}))
    };
    let e = with(json!({"radius_min_mm": 10}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/radius_max_mm".into(),
            Some(Rule::PlacementBoundsPaired)
        )]
    );
    let e = with(json!({"angle_max_deg": 10}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/angle_min_deg".into(),
            Some(Rule::PlacementBoundsPaired)
        )]
    );
    let e = with(json!({"radius_min_mm": 250, "radius_max_mm": 300}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/radius_mm".into(),
            Some(Rule::BoundsOrder)
        )]
    );
    let e = with(json!({"radius_min_mm": 100, "radius_max_mm": 700}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/radius_max_mm".into(),
            Some(Rule::CounterweightOnRocker)
        )]
    );
    let e = with(json!({"angle_min_deg": 0, "angle_max_deg": 400}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/angle_max_deg".into(),
            Some(Rule::AngleSpan)
        )]
    );
    let e = with(json!({"angle_min_deg": 190, "angle_max_deg": 200}));
    assert_eq!(
        rules(&e),
        [(
            "/counterweights/0/angle_deg".into(),
            Some(Rule::BoundsOrder)
        )]
    );
    let e = with(json!({"radius_min_mm": -1, "radius_max_mm": 300}));
    assert_eq!(
        rules(&e),
        [("/counterweights/0/radius_min_mm".into(), None)]
    );
    let e = with(json!({"angle_min_deg": -4000, "angle_max_deg": 300}));
    assert_eq!(
        rules(&e),
        [("/counterweights/0/angle_min_deg".into(), None)]
    );
    // A radius range may start at the pivot, and a full turn is allowed.
    support::accepted(
        json!({"counterweights": [{"name": "mu1", "mechanism": 1, "link": "rocker",
        "radius_mm": 200, "angle_deg": 180, "radius_min_mm": 0, "radius_max_mm": 640.3,
        "angle_min_deg": 0, "angle_max_deg": 360}]}),
    );
}

fn four_angles_free(solver: &str, mode: &str) -> Value {
    let cw = |name: &str, m: u8, link: &str, r: f64| {
        json!({"name": name, "mechanism": m, "link": link, "radius_mm": r, "angle_deg": 180,
               "angle_min_deg": 0, "angle_max_deg": 360})
    };
    json!({
        "analysis": false,
        "counterweights": [cw("mu1", 1, "crank", 100.0), cw("mu2", 1, "rocker", 200.0),
                           cw("mu3", 2, "crank", 100.0), cw("mu4", 2, "rocker", 200.0)],
        "balance": {"solver": solver, "mode": mode}
    })
}

fn without_timing(doc: &ResultDocument) -> String {
    let (text, _) = support::strip_elapsed(&serde_json::to_string(doc).unwrap());
    text
}

/// With the four angles free the fixed 180° design is one candidate, so the optimum can
/// only improve on the masses-only certified optimum, and never beat the relaxation's
/// bound. Each solver reruns bit for bit; Table 2 gains the angle columns.
#[test]
fn free_angles_improve_on_fixed_placement_and_respect_the_bound() {
    let fixed = support::accepted(json!({"analysis": false, "balance": {"mode": "cs"}}))
        .run(&Control::default())
        .unwrap();
    let fixed_optimum = fixed.balance.as_ref().unwrap().objective.certified_optimum;
    for solver in ["nelder_mead", "particle_swarm"] {
        let job = support::accepted(four_angles_free(solver, "cs"));
        let doc = job.run(&Control::default()).unwrap();
        let again = job.run(&Control::default()).unwrap();
        assert_eq!(
            without_timing(&doc),
            without_timing(&again),
            "{solver} reruns bit for bit"
        );
        let b = doc.balance.as_ref().unwrap();
        let o = &b.objective;
        assert!(
            o.optimized <= fixed_optimum * (1.0 + 1e-9),
            "{solver}: {} vs fixed {fixed_optimum}",
            o.optimized
        );
        assert!(
            o.lower_bound <= o.optimized && o.lower_bound > 0.0,
            "{solver}: bound {}",
            o.lower_bound
        );
        assert_eq!(o.bound, dcr::report::balance::BoundKind::Relaxation);
        for c in &b.counterweights {
            let angle = c.optimized_angle_deg.expect("angle column");
            assert!((0.0..=360.0).contains(&angle) && c.angle_min_deg == Some(0.0));
            assert!(c.radius_min_mm.is_none() && c.optimized_radius_mm.is_none());
        }
        // The RMS table is the re-simulated wrench of the optimised design.
        let d = b
            .counterweights
            .iter()
            .map(|c| (c.optimized_kg, c.optimized_angle_deg.unwrap()))
            .collect::<Vec<_>>();
        let placed = support::preset_job(json!({
            "kind": "analyze",
            "counterweights": [
                {"name": "mu1", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": d[0].1, "mass_kg": d[0].0},
                {"name": "mu2", "mechanism": 1, "link": "rocker", "radius_mm": 200, "angle_deg": d[1].1, "mass_kg": d[1].0},
                {"name": "mu3", "mechanism": 2, "link": "crank", "radius_mm": 100, "angle_deg": d[2].1, "mass_kg": d[2].0},
                {"name": "mu4", "mechanism": 2, "link": "rocker", "radius_mm": 200, "angle_deg": d[3].1, "mass_kg": d[3].0}
            ]
        }));
        let eval = ProfileEvaluation::new(&placed, placed.cs);
        let rms = eval.decomposition.rms(&placed.given_masses());
        let table = &doc.rms.as_ref().unwrap().cs;
        assert!(support::rel(table.F.balanced, rms[6], rms[6].max(table.F.unbalanced)) < 1e-9);
        assert!(support::rel(table.T.balanced, rms[7] * 1e3, table.T.unbalanced) < 1e-9);
        let trade = doc.trade.as_ref().expect("trade summary");
        let _ = trade.cs.summary;
    }
}
