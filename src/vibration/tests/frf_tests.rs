//! FRF: SDOF closed forms (eqs. 19–28), direct solve, peaks vs modes, participation.

use nalgebra::{Complex, DMatrix, DVector, Vector3};
use std::f64::consts::PI;

use super::{coupled_block, preset_block, rel, symmetric_block};
use crate::domain::Output;
use crate::report::db;
use crate::vibration::{
    FrequencyGrid, System, VibrationError, frf, modal, point_mobility, receptance, refine_maximum,
};

/// Driving point of the FRF tests (m from the COG), off every symmetry plane so that
/// every mode shows in some output, as the crank bearing does.
fn point() -> Vector3<f64> {
    Vector3::new(0.2, 0.1, 0.15)
}

#[test]
fn decoupled_translation_follows_the_sdof_formulas() {
    // x at the COG of the symmetric layout is a SDOF of Σk_x, Σc_x, m. Heavier damping
    // (ζ ≈ 0.1) makes the receptance peak shift √(1 − 2ζ²) ≈ 1 % visible.
    let block = symmetric_block([1200.0, 1900.0, 2600.0], [0.6, 0.1, 0.1]);
    let system = System::assemble(&block).unwrap();
    let (k, c, m) = (4.0 * 1.2e6, 4.0 * 600.0, block.mass);
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    for r in [0.3, 0.9, 1.0, 1.1, 2.5] {
        let w = r * wn;
        let h = receptance(&system, w).unwrap()[(0, 0)];
        // eq. (25) with δ = F0/k (eq. 27) and eq. (26): the displacement lags by ∅.
        let amplitude = (1.0 / k) / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let lag = (2.0 * zeta * r).atan2(1.0 - r * r);
        assert!(rel(h.norm(), amplitude) < 1e-12);
        assert!((-h.arg() - lag).abs() < 1e-12);
        let y = point_mobility(&system, &Vector3::zeros(), w).unwrap()[0];
        assert!((y - Complex::new(0.0, w) * h).norm() < 1e-12 * y.norm());
    }
    // Receptance maximum at ω_n√(1 − 2ζ²), height (F0/k)/(2ζ√(1 − ζ²)); mobility maximum
    // at ω_n exactly, height 1/c. Golden-section to 1e-12 relative bracket.
    let h_abs = |w: f64| receptance(&system, w).unwrap()[(0, 0)].norm();
    let (w_peak, h_peak) = refine_maximum(h_abs, 0.5 * wn, 1.5 * wn, 200);
    assert!(
        rel(w_peak, wn * (1.0 - 2.0 * zeta * zeta).sqrt()) < 1e-6,
        "{w_peak} {wn} {zeta} {}",
        wn * (1.0 - 2.0 * zeta * zeta).sqrt()
    );
    assert!(
        rel(
            h_peak,
            (1.0 / k) / (2.0 * zeta * (1.0 - zeta * zeta).sqrt())
        ) < 1e-10
    );

    let modal = modal(&system).unwrap();
    let grid = FrequencyGrid {
        f_min_hz: 1.0,
        f_max_hz: 200.0,
        points: 400,
    };
    let result = frf(&system, Vector3::zeros(), &grid, false, &modal, Output::Yx).unwrap();
    let peak = result
        .peaks
        .iter()
        .find(|p| p.output == Output::Yx)
        .unwrap();
    // The peak is refined between grid points 0.5 Hz apart; the bracket's end tolerance
    // (1e-12) and the flat top (|Y| varies by ζ²-order) give ~1e-6 in frequency.
    assert!(rel(peak.frequency_hz, wn / (2.0 * PI)) < 1e-6);
    assert!((20.0 * peak.magnitude.log10() - 20.0 * (1.0 / c).log10()).abs() < 1e-9);
}

#[test]
fn mobility_equals_i_omega_times_the_direct_solve() {
    // Independent solve: (K − ω²M + iωC) x = f written as the real 12×12 system
    // [[K − ω²M, −ωC], [ωC, K − ω²M]] [Re x; Im x] = [f; 0], then Y = iω·eᵀT x.
    let system = System::assemble(&coupled_block()).unwrap();
    let p = point();
    let t = crate::vibration::point_transform(&p);
    for f_hz in [3.7, 11.0, 42.0, 75.3] {
        let w = 2.0 * PI * f_hz;
        let mobility = point_mobility(&system, &p, w).unwrap();
        let d = system.k - system.m * (w * w);
        let a = DMatrix::from_fn(12, 12, |i, j| match (i < 6, j < 6) {
            (true, true) => d[(i, j)],
            (true, false) => -w * system.c[(i, j - 6)],
            (false, true) => w * system.c[(i - 6, j)],
            (false, false) => d[(i - 6, j - 6)],
        });
        for (axis, y) in mobility.iter().enumerate() {
            let f = t.row(axis).transpose();
            let rhs = DVector::from_fn(12, |i, _| if i < 6 { f[i] } else { 0.0 });
            let x = a.clone().lu().solve(&rhs).unwrap();
            let u_re: f64 = (0..6).map(|i| t[(axis, i)] * x[i]).sum();
            let u_im: f64 = (0..6).map(|i| t[(axis, i)] * x[6 + i]).sum();
            let expected = Complex::new(0.0, w) * Complex::new(u_re, u_im);
            // Both are LU solves of a matrix with condition ~1e4 near resonance.
            assert!(
                (y - expected).norm() < 1e-9 * expected.norm(),
                "{f_hz} Hz axis {axis}"
            );
        }
    }
}

fn assert_peaks_match_modes(system: &System) {
    let modal = modal(system).unwrap();
    let result = frf(
        system,
        point(),
        &FrequencyGrid::default(),
        false,
        &modal,
        Output::Yx,
    )
    .unwrap();
    for row in &result.table {
        // Light damping (ζ ≤ 1.5 %) puts a driving-point mobility peak within O(ζ²) of
        // ω_r plus a shift from the neighbouring modes' residues; 0.5 % is the bar.
        let diff = row.diff_pct.unwrap();
        assert!(
            diff.abs() < 0.5,
            "mode {} at {} Hz: FRF {:?}",
            row.mode,
            row.modal_hz,
            row.frf_hz
        );
    }
}

#[test]
fn frf_peaks_match_modal_frequencies_on_the_preset() {
    assert_peaks_match_modes(&System::assemble(&preset_block()).unwrap());
}

#[test]
fn frf_peaks_match_modal_frequencies_on_a_coupled_layout() {
    assert_peaks_match_modes(&System::assemble(&coupled_block()).unwrap());
}

#[test]
fn modal_participation_sums_to_the_direct_frf_under_proportional_damping() {
    // The preset's C is (c/k)·K, so the modes decouple C too and the modal superposition
    // Σ_r Y^r is exact; the sum matches the direct solve to rounding.
    let system = System::assemble(&preset_block()).unwrap();
    let modal = modal(&system).unwrap();
    let p = point();
    for f_hz in [5.0, 9.9, 30.0, 79.0] {
        let w = 2.0 * PI * f_hz;
        let direct = point_mobility(&system, &p, w).unwrap();
        for dir in Output::ALL {
            let sum: Complex<f64> = crate::vibration::frf::modal_terms(&p, &modal, dir, w)
                .iter()
                .sum();
            let d = direct[dir.axis().index()];
            assert!((sum - d).norm() < 1e-9 * d.norm());
        }
    }
    let grid = FrequencyGrid {
        f_min_hz: 1.0,
        f_max_hz: 100.0,
        points: 50,
    };
    let result = frf(&system, p, &grid, true, &modal, Output::Yy).unwrap();
    assert_eq!(result.participation.len(), 6);
    assert!(
        result
            .participation
            .iter()
            .all(|m| m.output == Output::Yy && m.magnitude.len() == 50)
    );
}

#[test]
fn full_cog_matrix_is_reciprocal_and_contains_the_cog_driving_point() {
    let system = System::assemble(&coupled_block()).unwrap();
    let modal = modal(&system).unwrap();
    let grid = FrequencyGrid {
        f_min_hz: 2.0,
        f_max_hz: 90.0,
        points: 40,
    };
    let at_cog = frf(&system, Vector3::zeros(), &grid, true, &modal, Output::Yx).unwrap();
    let cog = at_cog.cog.unwrap();
    for (j, m) in cog.magnitude.iter().enumerate() {
        for (axis, curve) in at_cog.outputs.iter().enumerate() {
            assert!((db(m[axis][axis]) - db(curve.values[j].norm())).abs() < 1e-9);
        }
        for (r, row) in m.iter().enumerate() {
            for (c, value) in row.iter().enumerate() {
                // Maxwell–Betti: M, K, C symmetric ⇒ H(ω) symmetric.
                assert!((db(*value) - db(m[c][r])).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn rejects_bad_grids_and_points() {
    let system = System::assemble(&preset_block()).unwrap();
    let modal = modal(&system).unwrap();
    let bad = [
        FrequencyGrid {
            f_min_hz: 0.0,
            f_max_hz: 100.0,
            points: 10,
        },
        FrequencyGrid {
            f_min_hz: 10.0,
            f_max_hz: 5.0,
            points: 10,
        },
        FrequencyGrid {
            f_min_hz: 1.0,
            f_max_hz: f64::INFINITY,
            points: 10,
        },
        FrequencyGrid {
            f_min_hz: 1.0,
            f_max_hz: 10.0,
            points: 2,
        },
    ];
    for grid in bad {
        let err = frf(&system, point(), &grid, false, &modal, Output::Yx).unwrap_err();
        assert!(
            matches!(err, VibrationError::InvalidParameter { .. }),
            "{grid:?}"
        );
    }
    let err = frf(
        &system,
        Vector3::new(f64::NAN, 0.0, 0.0),
        &FrequencyGrid::default(),
        false,
        &modal,
        Output::Yx,
    );
    assert!(matches!(err, Err(VibrationError::NonFinite { .. })));
}
