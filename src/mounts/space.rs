//! The design space: the block's mounts with every design variable (and its ties) set
//! to a point, and the 6×6 matrices of that design, re-assembled at every evaluation.

use crate::domain::{Block, DesignVariable, Mount, MountField, MountQuantity};
use crate::vibration::point_transform;
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The block and the variables that change it. A point of the space is one SI value per
/// variable; its ties take that value times their scale.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    pub block: Block,
    /// Euler angles [rx, ry, rz] (rad) of every mount, for those whose orientation is a
    /// design field; the others keep the block's rotation matrix as validated.
    pub orientations: Vec<[f64; 3]>,
    pub variables: Vec<DesignVariable>,
}

/// A = Rz(rz)·Ry(ry)·Rx(rx) for angles in radians.
pub fn rotation(angles: [f64; 3]) -> Matrix3<f64> {
    let (sx, cx) = angles[0].sin_cos();
    let (sy, cy) = angles[1].sin_cos();
    let (sz, cz) = angles[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

impl DesignSpace {
    pub fn dim(&self) -> usize {
        self.variables.len()
    }

    pub fn initial(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.initial).collect()
    }

    /// Every field a point sets and the value it gets: each variable's own, then its ties.
    pub fn assignments<'a>(
        &'a self,
        point: &'a [f64],
    ) -> impl Iterator<Item = (MountField, f64)> + 'a {
        self.variables.iter().zip(point).flat_map(|(v, &x)| {
            std::iter::once((v.field, x)).chain(v.ties.iter().map(move |t| (t.field, x * t.scale)))
        })
    }

    /// The mounts of the design at `point` (SI, positions relative to the centre of
    /// gravity, as the block holds them).
    pub fn mounts(&self, point: &[f64]) -> Vec<Mount> {
        let mut mounts = self.block.mounts.clone();
        let mut angles = self.orientations.clone();
        let mut turned = vec![false; mounts.len()];
        for (field, value) in self.assignments(point) {
            let m = &mut mounts[field.mount];
            let a = field.axis;
            match field.quantity {
                MountQuantity::Position => m.position[a] = value - self.block.cog[a],
                MountQuantity::Stiffness => m.stiffness[a] = value,
                MountQuantity::Damping => m.damping[a] = value,
                MountQuantity::Orientation => {
                    angles[field.mount][a] = value;
                    turned[field.mount] = true;
                }
            }
        }
        for ((m, a), turned) in mounts.iter_mut().zip(&angles).zip(turned) {
            if turned {
                m.rotation = rotation(*a);
            }
        }
        mounts
    }

    /// Every mount's Euler angles [rx, ry, rz] (rad) at `point`.
    pub fn angles(&self, point: &[f64]) -> Vec<[f64; 3]> {
        let mut angles = self.orientations.clone();
        for (field, value) in self.assignments(point) {
            if field.quantity == MountQuantity::Orientation {
                angles[field.mount][field.axis] = value;
            }
        }
        angles
    }

    /// The block with the mounts of `point`.
    pub fn block(&self, point: &[f64]) -> Block {
        Block {
            mounts: self.mounts(point),
            ..self.block.clone()
        }
    }
}

/// The mass matrix of the block (paper eq. 2).
pub fn mass_matrix(block: &Block) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * block.mass));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&block.inertia);
    m
}

/// One mount's engine-frame stiffness and damping, A·diag(k)·Aᵀ and A·diag(c)·Aᵀ.
pub fn mount_matrices(mount: &Mount) -> (Matrix3<f64>, Matrix3<f64>) {
    let a = mount.rotation;
    (
        a * Matrix3::from_diagonal(&mount.stiffness) * a.transpose(),
        a * Matrix3::from_diagonal(&mount.damping) * a.transpose(),
    )
}

/// K = Σ T_iᵀ (A_i k_i A_iᵀ) T_i and C likewise, T_i = [I₃, −[r_i]×], symmetrised, in
/// the same order of operations as the validated assembly.
pub fn stiffness_damping(mounts: &[Mount]) -> (Matrix6<f64>, Matrix6<f64>) {
    let mut k = Matrix6::zeros();
    let mut c = Matrix6::zeros();
    for mount in mounts {
        let (kg, cg) = mount_matrices(mount);
        let t = point_transform(&mount.position);
        k += t.transpose() * kg * t;
        c += t.transpose() * cg * t;
    }
    ((k + k.transpose()) * 0.5, (c + c.transpose()) * 0.5)
}

/// The displacement of each mount point for a COG displacement x: u_i = δ + θ × r_i.
pub fn mount_displacements(mounts: &[Mount], x: &nalgebra::Vector6<f64>) -> Vec<Vector3<f64>> {
    mounts
        .iter()
        .map(|m| point_transform(&m.position) * x)
        .collect()
}
