//! Assembly closed forms and every validation rule.

use nalgebra::{Matrix6, Vector3};

use super::{mount, preset_block, rel, symmetric_block};
use crate::domain::Dof;
use crate::vibration::{System, VibrationError, modal};

/// Rounding of a 6×6 symmetric eigen solve: ~1e-15 relative; 1e-9 leaves ample room.
const EIGEN_TOL: f64 = 1e-9;

#[test]
fn symmetric_layout_decouples_translations_into_sdof() {
    // Mounts in the plane of the COG, symmetric in x and y: x, y, z translate alone with
    // ω = √(Σk/m) (eq. 19) and ζ = Σc/(2√(Σk·m)) (eq. 20).
    let block = symmetric_block([1200.0, 1900.0, 2600.0], [0.3, 0.2, 0.1]);
    let system = System::assemble(&block).unwrap();
    let modes = modal(&system).unwrap().modes;
    for (axis, name) in [Dof::X, Dof::Y, Dof::Z].iter().enumerate() {
        let k: f64 = block.mounts.iter().map(|m| m.stiffness[axis]).sum();
        let c: f64 = block.mounts.iter().map(|m| m.damping[axis]).sum();
        let mode = modes.iter().find(|m| m.dominant == *name).unwrap();
        assert!(rel(mode.omega_rad_s, (k / block.mass).sqrt()) < EIGEN_TOL);
        assert!(rel(mode.damping_ratio, c / (2.0 * (k * block.mass).sqrt())) < EIGEN_TOL);
        assert!((mode.energy_pct[axis] - 100.0).abs() < EIGEN_TOL);
    }
}

#[test]
fn symmetric_layout_rotational_frequencies_are_sum_k_r2_over_i() {
    // θx stretches the z springs by y·θ and the y springs by z·θ (z = 0 here), and so on:
    // ω_rx² = Σ(k_z y² + k_y z²)/Ixx, ω_ry² = Σ(k_z x² + k_x z²)/Iyy,
    // ω_rz² = Σ(k_x y² + k_y x²)/Izz.
    let block = symmetric_block([1200.0, 1900.0, 2600.0], [0.1; 3]);
    let system = System::assemble(&block).unwrap();
    let modes = modal(&system).unwrap().modes;
    let sum = |f: &dyn Fn(&Vector3<f64>, &Vector3<f64>) -> f64| -> f64 {
        block
            .mounts
            .iter()
            .map(|m| f(&m.position, &m.stiffness))
            .sum()
    };
    let expected = [
        (
            Dof::Rx,
            sum(&|r, k| k.z * r.y * r.y + k.y * r.z * r.z) / block.inertia[(0, 0)],
        ),
        (
            Dof::Ry,
            sum(&|r, k| k.z * r.x * r.x + k.x * r.z * r.z) / block.inertia[(1, 1)],
        ),
        (
            Dof::Rz,
            sum(&|r, k| k.x * r.y * r.y + k.y * r.x * r.x) / block.inertia[(2, 2)],
        ),
    ];
    for (name, omega_sq) in expected {
        let mode = modes.iter().find(|m| m.dominant == name).unwrap();
        assert!(
            rel(mode.omega_rad_s, omega_sq.sqrt()) < EIGEN_TOL,
            "{name:?}"
        );
    }
}

#[test]
fn stiffness_is_symmetric_and_transforms_with_the_mount_frame() {
    // A mount turned 90° about z swaps its local x and y stiffness in the engine frame.
    let mut block = preset_block();
    block.mounts[0] = mount(
        [400.0, 245.0, 0.0],
        [1000.0, 3000.0, 1900.0],
        [0.1; 3],
        [0.0, 0.0, 90.0],
    );
    let turned = System::assemble(&block).unwrap();
    block.mounts[0] = mount(
        [400.0, 245.0, 0.0],
        [3000.0, 1000.0, 1900.0],
        [0.1; 3],
        [0.0; 3],
    );
    let swapped = System::assemble(&block).unwrap();
    assert!((turned.k - swapped.k).abs().max() < 1e-9 * swapped.k.abs().max());
    assert_eq!(turned.k, turned.k.transpose());
}

fn assemble_err(block: &crate::domain::Block) -> VibrationError {
    System::assemble(block).unwrap_err()
}

#[test]
fn rejects_no_mounts_and_non_finite_values() {
    let mut block = preset_block();
    block.mounts.clear();
    assert_eq!(assemble_err(&block), VibrationError::NoMounts);

    let mut block = preset_block();
    block.mass = f64::NAN;
    assert!(
        matches!(assemble_err(&block), VibrationError::NonFinite { name } if name == "engine.mass")
    );

    let mut block = preset_block();
    block.inertia[(1, 1)] = f64::INFINITY;
    assert!(
        matches!(assemble_err(&block), VibrationError::NonFinite { name } if name == "engine.inertia")
    );

    let mut block = preset_block();
    block.mounts[1].position.z = f64::NAN;
    assert!(
        matches!(assemble_err(&block), VibrationError::NonFinite { name } if name == "mounts[2].position")
    );

    let mut block = preset_block();
    block.mounts[3].damping.x = f64::NEG_INFINITY;
    assert!(
        matches!(assemble_err(&block), VibrationError::NonFinite { name } if name == "mounts[4].damping")
    );
}

#[test]
fn rejects_negative_mount_stiffness_and_damping() {
    let mut block = preset_block();
    block.mounts[0].stiffness.y = -1.0;
    assert!(matches!(assemble_err(&block),
        VibrationError::Negative { name, value } if name == "mounts[1].stiffness[1]" && value == -1.0));
    let mut block = preset_block();
    block.mounts[2].damping.z = -0.5;
    assert!(matches!(assemble_err(&block),
        VibrationError::Negative { name, .. } if name == "mounts[3].damping[2]"));
}

#[test]
fn rejects_singular_or_indefinite_mass() {
    let mut block = preset_block();
    block.mass = 0.0;
    assert!(matches!(
        assemble_err(&block),
        VibrationError::MassNotPositiveDefinite { .. }
    ));

    let mut block = preset_block();
    block.inertia[(0, 0)] = -1.0;
    assert!(matches!(assemble_err(&block),
        VibrationError::MassNotPositiveDefinite { min_eigenvalue, dof: Dof::Rx } if (min_eigenvalue + 1.0).abs() < 1e-12));

    let mut block = preset_block();
    block.inertia[(2, 2)] = 0.0;
    assert!(matches!(
        assemble_err(&block),
        VibrationError::MassNotPositiveDefinite { dof: Dof::Rz, .. }
    ));
}

#[test]
fn rejects_a_rigid_body_mode_left_free_and_names_it() {
    // No mount resists x: the block slides freely along x.
    let block = symmetric_block([0.0, 1900.0, 1900.0], [0.1; 3]);
    assert!(matches!(
        assemble_err(&block),
        VibrationError::RigidBodyModeFree {
            count: 1,
            dof: Dof::X,
            ..
        }
    ));

    // One mount acting in z alone: only one of the six DOF is held.
    let mut block = preset_block();
    block.mounts = vec![mount([0.0; 3], [0.0, 0.0, 1900.0], [0.1; 3], [0.0; 3])];
    assert!(matches!(
        assemble_err(&block),
        VibrationError::RigidBodyModeFree { count: 5, .. }
    ));

    // One full mount at the COG holds translations only: three rotations are free.
    block.mounts = vec![mount([0.0; 3], [1900.0; 3], [0.1; 3], [0.0; 3])];
    match assemble_err(&block) {
        VibrationError::RigidBodyModeFree { count, dof, .. } => {
            assert_eq!(count, 3);
            assert!([Dof::Rx, Dof::Ry, Dof::Rz].contains(&dof));
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn from_matrices_rejects_asymmetric_indefinite_and_non_finite() {
    let ok = System::assemble(&preset_block()).unwrap();
    let mut k = ok.k;
    k[(0, 1)] += 1.0;
    assert!(matches!(
        System::from_matrices(ok.m, k, ok.c),
        Err(VibrationError::NotSymmetric { name: "K", .. })
    ));

    let mut k = ok.k;
    k[(2, 2)] = -1e5;
    assert!(matches!(
        System::from_matrices(ok.m, k, ok.c),
        Err(VibrationError::IndefiniteStiffness { dof: Dof::Z, .. })
    ));

    let mut c = ok.c;
    c[(4, 4)] = f64::NAN;
    assert!(matches!(System::from_matrices(ok.m, ok.k, c),
        Err(VibrationError::NonFinite { name }) if name == "C"));

    let m = Matrix6::from_diagonal_element(1.0) * -1.0;
    assert!(matches!(
        System::from_matrices(m, ok.k, ok.c),
        Err(VibrationError::MassNotPositiveDefinite { .. })
    ));
}
