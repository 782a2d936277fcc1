//! Modal analysis: orthogonality, energy table, repeated frequencies, rotation invariance.

use nalgebra::{Matrix3, Matrix6};

use super::{coupled_block, preset_block, random_rotations, rel, rotated};
use crate::domain::Dof;
use crate::vibration::{System, modal};

/// Rounding of the Cholesky reduction and the eigen solve, ~1e-14 relative.
const TOL: f64 = 1e-9;

#[test]
fn shapes_are_m_orthonormal_and_diagonalise_k() {
    for block in [preset_block(), coupled_block()] {
        let system = System::assemble(&block).unwrap();
        let modal = modal(&system).unwrap();
        let phi = modal.shapes();
        let identity = phi.transpose() * system.m * phi;
        assert!((identity - Matrix6::identity()).abs().max() < TOL);
        let omega_sq = Matrix6::from_diagonal(&nalgebra::Vector6::from_iterator(
            modal.modes.iter().map(|m| m.omega_rad_s.powi(2)),
        ));
        let scale = omega_sq.max();
        assert!((phi.transpose() * system.k * phi - omega_sq).abs().max() < TOL * scale);
        for pair in modal.modes.windows(2) {
            assert!(pair[0].frequency_hz <= pair[1].frequency_hz);
        }
        for mode in &modal.modes {
            let total: f64 = mode.energy_pct.iter().sum();
            assert!((total - 100.0).abs() < TOL, "row sums to {total}");
            let dominant = mode.dominant.index();
            assert!(
                mode.energy_pct
                    .iter()
                    .all(|&e| e <= mode.energy_pct[dominant])
            );
        }
    }
}

#[test]
fn preset_triple_translational_frequency_has_three_independent_shapes() {
    let block = preset_block();
    let system = System::assemble(&block).unwrap();
    let modal = modal(&system).unwrap();
    let k_total: f64 = block.mounts.iter().map(|m| m.stiffness.x).sum();
    let omega = (k_total / block.mass).sqrt();
    let translational: Vec<_> = modal
        .modes
        .iter()
        .filter(|m| rel(m.omega_rad_s, omega) < TOL)
        .collect();
    assert_eq!(translational.len(), 3);
    // Their translational parts span the three directions: with φᵀMφ = I and pure
    // translation, the 3×3 block is orthogonal/√m, so |det| = m^(−3/2).
    let t = Matrix3::from_fn(|i, j| translational[j].shape[i]);
    assert!(rel(t.determinant().abs(), block.mass.powf(-1.5)) < TOL);
    for mode in translational {
        let share: f64 = mode.energy_pct[..3].iter().sum();
        assert!((share - 100.0).abs() < TOL);
    }
}

#[test]
fn frequencies_are_invariant_under_a_rigid_rotation_of_the_whole_system() {
    // Rotating positions, mount frames and the inertia tensor together is a change of
    // engine frame: K and M transform by the same orthogonal map, ω cannot change.
    let block = coupled_block();
    let reference = modal(&System::assemble(&block).unwrap()).unwrap();
    for r in random_rotations(0x5eed, 8) {
        let turned = modal(&System::assemble(&rotated(&block, &r)).unwrap()).unwrap();
        for (a, b) in turned.modes.iter().zip(&reference.modes) {
            assert!(rel(a.frequency_hz, b.frequency_hz) < TOL);
            assert!((a.damping_ratio - b.damping_ratio).abs() < TOL * b.damping_ratio.max(1e-3));
        }
    }
}

#[test]
fn preset_frequencies_are_those_of_the_closed_forms() {
    // Paper Table 5 lists 9.9, 19.3, 25.0, 72.7, 74.6, 76.1 Hz from an FE model; the
    // rigid-body model (docs/decisions.md) gives rx, ry, rz, then the triple translation.
    let modal = modal(&System::assemble(&preset_block()).unwrap()).unwrap();
    let names: Vec<_> = modal.modes.iter().map(|m| m.dominant).collect();
    assert_eq!(&names[..3], &[Dof::Rx, Dof::Ry, Dof::Rz]);
    let f: Vec<f64> = modal.frequencies_hz();
    let two_pi = 2.0 * std::f64::consts::PI;
    let k = 4.0 * 1.9e6;
    assert!(rel(f[0], (k * 0.245f64.powi(2) / 120.0).sqrt() / two_pi) < TOL);
    assert!(rel(f[1], (k * 0.4f64.powi(2) / 88.0).sqrt() / two_pi) < TOL);
    assert!(
        rel(
            f[2],
            (k * (0.4f64.powi(2) + 0.245f64.powi(2)) / 64.0).sqrt() / two_pi
        ) < TOL
    );
    assert!(rel(f[5], (k / 30.5f64).sqrt() / two_pi) < TOL);
}

mod random_layouts {
    use nalgebra::{Matrix6, Rotation3, Vector3};
    use proptest::prelude::*;

    use crate::domain::Block;
    use crate::vibration::tests::{diagonal_inertia, mount, rel, rotated};
    use crate::vibration::{System, modal};

    fn layout() -> impl Strategy<Value = Block> {
        let one_mount = (
            prop::array::uniform3(-500.0..500.0f64),
            prop::array::uniform3(200.0..3000.0f64),
            prop::array::uniform3(0.05..1.0f64),
            prop::array::uniform3(-45.0..45.0f64),
        );
        (
            prop::collection::vec(one_mount, 4..=6),
            10.0..80.0f64,
            prop::array::uniform3(40e6..150e6f64),
        )
            .prop_map(|(mounts, mass, inertia)| Block {
                mass,
                cog: Vector3::zeros(),
                inertia: diagonal_inertia(inertia),
                mounts: mounts
                    .into_iter()
                    .map(|(p, k, c, o)| mount(p, k, c, o))
                    .collect(),
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn any_valid_layout_gives_orthonormal_modes_and_invariant_frequencies(
            block in layout(),
            axis in prop::array::uniform3(-1.0..1.0f64),
            angle in 0.1..3.0f64,
        ) {
            let system = System::assemble(&block).unwrap();
            let modal = modal(&system).unwrap();
            let phi = modal.shapes();
            // Rounding grows with the spread of ω² (condition of the reduced problem), so
            // 1e-8 rather than the 1e-9 of the hand-built layouts.
            prop_assert!((phi.transpose() * system.m * phi - Matrix6::identity()).abs().max() < 1e-8);
            for mode in &modal.modes {
                prop_assert!((mode.energy_pct.iter().sum::<f64>() - 100.0).abs() < 1e-8);
            }
            let axis = Vector3::from(axis);
            prop_assume!(axis.norm() > 0.1);
            let r = Rotation3::from_scaled_axis(axis.normalize() * angle).into_inner();
            let turned = modal_of(&rotated(&block, &r));
            for (a, b) in turned.iter().zip(modal.frequencies_hz()) {
                prop_assert!(rel(*a, b) < 1e-9);
            }
        }
    }

    fn modal_of(block: &Block) -> Vec<f64> {
        modal(&System::assemble(block).unwrap())
            .unwrap()
            .frequencies_hz()
    }
}
