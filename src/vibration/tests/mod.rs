//! Tests of the vibration kernels against closed forms, invariants and independent
//! computations. Fixtures are built in the wire units of the preset (mm, N/mm, kg·mm²)
//! and converted here, as the boundary will.

mod critical_tests;
mod frf_tests;
mod matrices_tests;
mod modal_tests;
mod response_tests;

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::domain::{Block, Mount};
use crate::units::{KG_MM2, MM, euler_zyx_deg};

/// N/mm → N/m and N·s/mm → N·s/m.
const PER_MM: f64 = 1e3;

pub(super) fn mount(
    position_mm: [f64; 3],
    stiffness_n_per_mm: [f64; 3],
    damping_n_s_per_mm: [f64; 3],
    orientation_deg: [f64; 3],
) -> Mount {
    Mount {
        position: Vector3::from(position_mm) * MM,
        stiffness: Vector3::from(stiffness_n_per_mm) * PER_MM,
        damping: Vector3::from(damping_n_s_per_mm) * PER_MM,
        rotation: euler_zyx_deg(orientation_deg),
    }
}

pub(super) fn diagonal_inertia(kg_mm2: [f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(kg_mm2)) * KG_MM2
}

/// Four identical mounts at (±400, ±245, 0) mm: the layout of the paper preset.
pub(super) fn symmetric_block(stiffness: [f64; 3], damping: [f64; 3]) -> Block {
    let mounts = [
        [400.0, 245.0],
        [400.0, -245.0],
        [-400.0, 245.0],
        [-400.0, -245.0],
    ]
    .iter()
    .map(|&[x, y]| mount([x, y, 0.0], stiffness, damping, [0.0; 3]))
    .collect();
    Block {
        mass: 30.5,
        cog: Vector3::zeros(),
        inertia: diagonal_inertia([120e6, 88e6, 64e6]),
        mounts,
    }
}

/// `reference/paper-preset.json`, engine section.
pub(super) fn preset_block() -> Block {
    symmetric_block([1900.0; 3], [0.1; 3])
}

/// Mounts below the centre of gravity, tilted, of unequal stiffness, with products of
/// inertia: every DOF couples to every other.
pub(super) fn coupled_block() -> Block {
    let mut inertia = diagonal_inertia([120e6, 88e6, 64e6]);
    inertia[(0, 1)] = -6e6 * KG_MM2;
    inertia[(1, 0)] = -6e6 * KG_MM2;
    inertia[(0, 2)] = -4e6 * KG_MM2;
    inertia[(2, 0)] = -4e6 * KG_MM2;
    Block {
        mass: 30.5,
        cog: Vector3::zeros(),
        inertia,
        mounts: vec![
            mount(
                [420.0, 230.0, -150.0],
                [1500.0, 900.0, 2200.0],
                [0.1; 3],
                [20.0, 0.0, 10.0],
            ),
            mount(
                [380.0, -260.0, -140.0],
                [1700.0, 1000.0, 2000.0],
                [0.1; 3],
                [-20.0, 5.0, 0.0],
            ),
            mount(
                [-410.0, 250.0, -160.0],
                [1300.0, 1100.0, 1900.0],
                [0.1; 3],
                [0.0, 15.0, -10.0],
            ),
            mount(
                [-390.0, -240.0, -130.0],
                [1600.0, 800.0, 2400.0],
                [0.1; 3],
                [10.0, -15.0, 30.0],
            ),
        ],
    }
}

/// The whole system turned by R: positions R·r, mount frames R·A, inertia R·I·Rᵀ.
pub(super) fn rotated(block: &Block, r: &Matrix3<f64>) -> Block {
    Block {
        mass: block.mass,
        cog: r * block.cog,
        inertia: r * block.inertia * r.transpose(),
        mounts: block
            .mounts
            .iter()
            .map(|m| Mount {
                position: r * m.position,
                stiffness: m.stiffness,
                damping: m.damping,
                rotation: r * m.rotation,
            })
            .collect(),
    }
}

/// Seeded random rotations (uniform axis direction, angle in (0, π)).
pub(super) fn random_rotations(seed: u64, count: usize) -> Vec<Matrix3<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let axis = Vector3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
            .normalize();
            let angle = rng.random::<f64>() * std::f64::consts::PI;
            Rotation3::from_scaled_axis(axis * angle).into_inner()
        })
        .collect()
}

pub(super) fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
