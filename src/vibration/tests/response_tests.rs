//! Time response: SDOF steady state, static limit, summary, verification.

use nalgebra::{Vector3, Vector6};
use std::f64::consts::PI;

use super::{coupled_block, preset_block, rel, symmetric_block};
use crate::vibration::{
    ChannelStats, Discretised, SpectrumOptions, Start, System, VibrationError, amplitude_spectrum,
    modal, mount_forces, settling_time_s, simulate, verification,
};

/// A rotating unbalance m·e·ω² at `point` (m from the COG) plus a second-order x force,
/// as a crank would give; the wrench about the COG is [F; r × F].
fn unbalance_wrench(t: f64, omega: f64, point: &Vector3<f64>) -> [f64; 6] {
    let me = 0.6 * 0.04;
    let f = Vector3::new(
        me * omega * omega * ((omega * t).cos() + 0.3 * (2.0 * omega * t).cos()),
        me * omega * omega * (omega * t).sin(),
        0.0,
    );
    let moment = point.cross(&f);
    [f.x, f.y, f.z, moment.x, moment.y, moment.z]
}

#[test]
fn sdof_harmonic_force_converges_to_the_analytic_steady_state() {
    // x at the COG of the symmetric layout is a SDOF (ζ = 5 %, f_n = 62.5 Hz), driven at
    // 50 Hz (r = 0.8). Transients decay as e^(−ζω_n t) = e^(−19.6 t): after 1 s they are
    // 3e-9 of the start. Eq. (25): X = (F0/k)/√((1 − r²)² + (2ζr)²), velocity ωX.
    let m = 30.5;
    let wn = 2.0 * PI * 62.5;
    let k_total = m * wn * wn;
    let c_total = 0.05 * 2.0 * (k_total * m).sqrt();
    let block = symmetric_block([k_total / 4e3, 1900.0, 2600.0], [c_total / 4e3, 0.1, 0.1]);
    let system = System::assemble(&block).unwrap();
    let dt = 1e-4;
    let (f0, w) = (100.0, 2.0 * PI * 50.0);
    let steps = 12_000;
    let excitation: Vec<[f64; 6]> = (0..steps)
        .map(|i| [f0 * (w * i as f64 * dt).cos(), 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let states = simulate(&Discretised::new(&system, dt).unwrap(), &excitation).unwrap();
    let r = w / wn;
    let amplitude = f0 / k_total / ((1.0 - r * r).powi(2) + (2.0 * 0.05 * r).powi(2)).sqrt();
    // RMS over the last 0.2 s = 10 whole periods of 200 samples: exactly amplitude/√2.
    let tail = &states[steps - 2000..];
    let rms_x = (tail.iter().map(|z| z[0] * z[0]).sum::<f64>() / 2000.0).sqrt();
    let rms_v = (tail.iter().map(|z| z[6] * z[6]).sum::<f64>() / 2000.0).sqrt();
    // The bar is 0.1 %; the first-order hold of a sampled cosine differs from the
    // cosine by (ω dt)²/12 ≈ 8e-5 relative, which is what remains.
    assert!(rel(rms_x * 2f64.sqrt(), amplitude) < 1e-3);
    assert!(rel(rms_v * 2f64.sqrt(), w * amplitude) < 1e-3);
    assert!(
        tail.iter()
            .all(|z| z[1].abs() < 1e-15 && z[3].abs() < 1e-15)
    );

    // The spectrum sees the same steady state: one line at 50 Hz of amplitude ω X (m/s)
    // over a window of whole periods that falls on a bin.
    let vx: Vec<f64> = states.iter().map(|z| z[6]).collect();
    let options = SpectrumOptions {
        window_s: 0.2,
        max_hz: 200.0,
        peaks: 5,
    };
    let spectrum = amplitude_spectrum(&vx, dt, &options);
    let peak = spectrum.peaks[0];
    assert!((peak.frequency_hz - 50.0).abs() < 1e-6);
    assert!(rel(peak.amplitude, w * amplitude) < 1e-3);
    assert!((spectrum.window_s - 0.2).abs() < 1e-12);
    assert_eq!(spectrum.frequencies_hz.len(), spectrum.amplitude.len());
    let stats = ChannelStats::of(vx.iter().copied());
    assert!(stats.peak >= stats.rms);
}

#[test]
fn constant_force_settles_to_the_static_deflection() {
    // Static limit of eq. (25): x → K⁻¹F (δ = F0/k, eq. 27) for a coupled layout with
    // heavy damping (slowest decay ζω ≈ 3 1/s: 10 s leaves e^-30).
    let mut block = coupled_block();
    for m in &mut block.mounts {
        m.damping = Vector3::repeat(20e3);
    }
    let system = System::assemble(&block).unwrap();
    let slowest = settling_time_s(&modal(&system).unwrap(), 1e-9);
    assert!(slowest < 10.0, "{slowest}");
    let f = [120.0, -80.0, 200.0, 15.0, -10.0, 5.0];
    let d = Discretised::new(&system, 1e-3).unwrap();
    let states = simulate(&d, &vec![f; 10_001]).unwrap();
    let x_static = system.k.lu().solve(&Vector6::from(f)).unwrap();
    let last = Vector6::from_column_slice(&states[10_000][..6]);
    assert!((last - x_static).norm() < 1e-9 * x_static.norm());
}

#[test]
fn mount_forces_balance_the_spring_and_damper_wrench() {
    // Synthetic steady state x = X cos ωt, ẋ = −ωX sin ωt along y: each mount carries
    // f = k_y u + c_y u̇ with u = δ_y, so RMS |f_i| = X √(k_y² + (c_y ω)²)/√2 over whole
    // periods; and the mount forces add up to the translational part of K x + C ẋ.
    let block = preset_block();
    let system = System::assemble(&block).unwrap();
    let (amp, w, dt) = (1e-4, 2.0 * PI * 40.0, 1e-4);
    let states: Vec<[f64; 12]> = (0..2500)
        .map(|i| {
            let t = i as f64 * dt;
            let mut z = [0.0; 12];
            z[1] = amp * (w * t).cos();
            z[7] = -amp * w * (w * t).sin();
            z
        })
        .collect();
    let forces = mount_forces(&system, &states);
    assert_eq!(forces.len(), 4);
    let (k, c) = (1.9e6, 100.0);
    for mount in &forces {
        let expected = amp * (k * k + (c * w).powi(2)).sqrt() / 2f64.sqrt();
        assert!(
            rel(
                ChannelStats::of(mount.iter().map(|f| f.norm())).rms,
                expected
            ) < 1e-9
        );
        for axis in [0, 2] {
            assert!(ChannelStats::of(mount.iter().map(|f| f[axis])).rms < 1e-9);
        }
    }
    let z = states[7];
    let wrench = system.k * Vector6::from_column_slice(&z[..6])
        + system.c * Vector6::from_column_slice(&z[6..]);
    let total: Vector3<f64> = system
        .mounts
        .iter()
        .map(|m| {
            let t = crate::vibration::point_transform(&m.position);
            m.stiffness * (t * Vector6::from_column_slice(&z[..6]))
                + m.damping * (t * Vector6::from_column_slice(&z[6..]))
        })
        .sum();
    assert!((total - wrench.fixed_rows::<3>(0)).norm() < 1e-9 * wrench.norm());
}

#[test]
fn verification_matches_the_harmonic_solution_on_the_preset_at_2000_rpm() {
    // The slowest preset mode (rx, 9.9 Hz) decays as e^(−ζω t) with ζω ≈ 0.1 1/s; the
    // settle time ln(1e3)/min ζω ≈ 69 s brings transients to 1e-3 of their start, then the
    // RMS is taken over a 1.5 s window (50 revolutions). Left over: the 1e-3 transient,
    // adding to the RMS in quadrature (≤ 1e-6), and the first-order hold of the sampled
    // excitation against its trigonometric interpolant, (hω dt)²/12 ≈ 4e-5 at order 1 and
    // 1.5e-4 at order 2 (≈ 0.012 % in Yx): far below the 0.5 %.
    let system = System::assemble(&preset_block()).unwrap();
    let modal = modal(&system).unwrap();
    let settle = settling_time_s(&modal, 1e-3);
    assert!(settle > 60.0 && settle < 80.0, "{settle}");
    let dt = 1e-4;
    let rpm = 2000.0;
    let omega = rpm * 2.0 * PI / 60.0;
    let point = Vector3::new(0.1, 0.05, 0.05);
    let period: Vec<[f64; 6]> = (0..300)
        .map(|i| unbalance_wrench(i as f64 * dt, omega, &point))
        .collect();
    let d = Discretised::new(&system, dt).unwrap();
    let revolution = 60.0 / rpm;
    let v = verification(
        &system,
        &d,
        &period,
        revolution,
        Start::Rest { settle_s: settle },
        1.5,
    )
    .unwrap();
    assert!((v.window_s - 1.5).abs() < 1e-9);
    let diff_pct = |v: &crate::vibration::Verification, c: usize| {
        100.0 * (v.time_domain_rms[c] - v.harmonic_rms[c]) / v.harmonic_rms[c]
    };
    for c in 0..2 {
        assert!(diff_pct(&v, c).abs() < 0.5, "{v:?}");
    }
    // Fz = 0 and the moments' z-coupling vanish in the preset: Yz is zero both ways.
    assert!(v.harmonic_rms[2] < 1e-12 && v.time_domain_rms[2] < 1e-12);
    assert!(v.harmonic_rms[0] > 1e-4);
    // The periodic steady state of the discretised system is where the 69 s settle is
    // heading: the same RMS to the 1e-3 transient left after it (in quadrature, 1e-6).
    let p = verification(
        &system,
        &d,
        &period,
        revolution,
        Start::PeriodicSteadyState,
        1.5,
    )
    .unwrap();
    for c in 0..2 {
        assert!(
            (p.time_domain_rms[c] - v.time_domain_rms[c]).abs() < 1e-5 * v.time_domain_rms[c],
            "{p:?} vs {v:?}"
        );
        assert!(diff_pct(&p, c).abs() < 0.5);
    }
    assert_eq!(p.settle_s, 0.0);
}

#[test]
fn rejects_bad_time_response_input() {
    let system = System::assemble(&preset_block()).unwrap();
    for dt in [0.0, -1e-4, f64::NAN] {
        assert!(matches!(
            Discretised::new(&system, dt),
            Err(VibrationError::InvalidParameter { name: "dt", .. })
        ));
    }
    let d = Discretised::new(&system, 1e-4).unwrap();
    let mut excitation = vec![[0.0; 6]; 10];
    excitation[4][3] = f64::NAN;
    assert_eq!(
        simulate(&d, &excitation),
        Err(VibrationError::NonFiniteExcitation { index: 4 })
    );
    // 250 samples at 1e-4 s is 25 ms, not a whole number of 30 ms revolutions at 2000 rpm.
    let period = vec![[1.0; 6]; 250];
    assert!(matches!(
        verification(
            &system,
            &d,
            &period,
            0.03,
            Start::Rest { settle_s: 1.0 },
            1.0
        ),
        Err(VibrationError::InvalidParameter { .. })
    ));
    let period = vec![[1.0; 6]; 300];
    assert!(matches!(
        verification(
            &system,
            &d,
            &period,
            0.03,
            Start::Rest { settle_s: -1.0 },
            1.0
        ),
        Err(VibrationError::InvalidParameter {
            name: "settle_s",
            ..
        })
    ));
    assert!(matches!(
        verification(
            &system,
            &d,
            &period,
            0.0,
            Start::Rest { settle_s: 1.0 },
            1.0
        ),
        Err(VibrationError::InvalidParameter {
            name: "revolution_s",
            ..
        })
    ));
}
