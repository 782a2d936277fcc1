//! M, K and C of the block on its mounts, paper eqs. 1–7.

use nalgebra::{Cholesky, Matrix3, Matrix6, SMatrix, SymmetricEigen, Vector3, Vector6};

use super::VibrationError;
use crate::domain::{Block, Dof};

/// Iteration cap of every symmetric eigen solve (a 6×6 converges in a few dozen sweeps).
pub(crate) const EIGEN_MAX_ITER: usize = 1000;
/// A generalised eigenvalue ω² below this fraction of the largest counts as zero: the
/// rounding floor of L⁻¹KL⁻ᵀ is ~1e-16 relative, a real mount system stays above ~1e-6.
const RIGID_BODY_REL_TOL: f64 = 1e-10;

/// One mount's stiffness and damping in the engine frame, kept for the transmitted forces.
#[derive(Debug, Clone, PartialEq)]
pub struct MountMatrices {
    /// Position r_i relative to the centre of gravity (m).
    pub position: Vector3<f64>,
    /// A_i·k_i·A_iᵀ (N/m), paper eq. (6) with A⁻¹ = Aᵀ.
    pub stiffness: Matrix3<f64>,
    /// A_i·c_i·A_iᵀ (N·s/m), paper eq. (7).
    pub damping: Matrix3<f64>,
}

/// The validated 6-DOF system M ẍ + C ẋ + K x = F (paper eq. 1), x at the centre of gravity.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// Mass matrix (paper eq. 2): kg on the translations, kg·m² on the rotations.
    pub m: Matrix6<f64>,
    /// Stiffness matrix (N/m, N, N·m/rad blocks).
    pub k: Matrix6<f64>,
    /// Damping matrix (N·s/m, N·s, N·m·s/rad blocks).
    pub c: Matrix6<f64>,
    /// The mounts K and C were assembled from; empty for [`System::from_matrices`].
    pub mounts: Vec<MountMatrices>,
}

/// [r]×, the cross-product matrix: [r]× v = r × v.
pub(crate) fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// T = [I₃, −[r]×]: the displacement of the point r (relative to the centre of gravity) is
/// u = δ + θ × r = T x. Its transpose maps a force f at r to the wrench [f; r × f].
pub fn point_transform(r: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    let mut t = SMatrix::<f64, 3, 6>::zeros();
    t.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(r)));
    t
}

fn check_finite<const R: usize, const C: usize>(
    name: impl Fn() -> String,
    values: &SMatrix<f64, R, C>,
) -> Result<(), VibrationError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(VibrationError::NonFinite { name: name() })
    }
}

fn check_non_negative(
    name: impl Fn(usize) -> String,
    v: &Vector3<f64>,
) -> Result<(), VibrationError> {
    match v.iter().position(|&x| x < 0.0) {
        Some(axis) => Err(VibrationError::Negative {
            name: name(axis),
            value: v[axis],
        }),
        None => Ok(()),
    }
}

fn dominant_dof(m: &Matrix6<f64>, phi: &Vector6<f64>) -> Dof {
    let mphi = m * phi;
    let i = (0..6)
        .max_by(|&a, &b| {
            (phi[a] * mphi[a])
                .abs()
                .total_cmp(&(phi[b] * mphi[b]).abs())
        })
        .unwrap_or(0);
    Dof::ALL[i]
}

/// Solves K φ = ω² M φ by the Cholesky reduction L⁻¹KL⁻ᵀ q = ω² q, φ = L⁻ᵀq (M = LLᵀ).
/// Returns ω² ascending and the M-orthonormal shapes as columns (Φᵀ M Φ = I), each with its
/// largest component positive. Repeated ω² get an orthonormal basis of their eigenspace.
pub(crate) fn generalised_eigen(
    m: &Matrix6<f64>,
    k: &Matrix6<f64>,
) -> Result<(Vector6<f64>, Matrix6<f64>), VibrationError> {
    let chol = Cholesky::new(*m).ok_or(VibrationError::MassNotPositiveDefinite {
        min_eigenvalue: f64::NAN,
        dof: Dof::X,
    })?;
    let l = chol.l();
    let linv = l.solve_lower_triangular(&Matrix6::identity()).ok_or(
        VibrationError::MassNotPositiveDefinite {
            min_eigenvalue: 0.0,
            dof: Dof::X,
        },
    )?;
    let reduced = linv * k * linv.transpose();
    let reduced = (reduced + reduced.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(reduced, f64::EPSILON, EIGEN_MAX_ITER).ok_or(
        VibrationError::EigenNotConverged {
            max_iter: EIGEN_MAX_ITER,
        },
    )?;
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lt_inv = linv.transpose();
    let mut values = Vector6::zeros();
    let mut shapes = Matrix6::zeros();
    for (col, &j) in order.iter().enumerate() {
        values[col] = eig.eigenvalues[j];
        let mut phi = lt_inv * eig.eigenvectors.column(j);
        let imax = phi.iamax();
        if phi[imax] < 0.0 {
            phi = -phi;
        }
        shapes.set_column(col, &phi);
    }
    Ok((values, shapes))
}

impl System {
    /// Assembles M (eq. 2) and K = Σ T_iᵀ (A_i k_i A_iᵀ) T_i, C likewise (eqs. 3–7 with the
    /// moment arms, docs/decisions.md), T_i = [I₃, −[r_i]×], then validates them.
    pub fn assemble(block: &Block) -> Result<System, VibrationError> {
        if block.mounts.is_empty() {
            return Err(VibrationError::NoMounts);
        }
        if !block.mass.is_finite() {
            return Err(VibrationError::NonFinite {
                name: "engine.mass".into(),
            });
        }
        check_finite(|| "engine.inertia".into(), &block.inertia)?;
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * block.mass));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&block.inertia);
        let mut k = Matrix6::zeros();
        let mut c = Matrix6::zeros();
        let mut mounts = Vec::with_capacity(block.mounts.len());
        for (i, mount) in block.mounts.iter().enumerate() {
            let n = i + 1;
            check_finite(|| format!("mounts[{n}].position"), &mount.position)?;
            check_finite(|| format!("mounts[{n}].stiffness"), &mount.stiffness)?;
            check_finite(|| format!("mounts[{n}].damping"), &mount.damping)?;
            check_finite(|| format!("mounts[{n}].rotation"), &mount.rotation)?;
            check_non_negative(|a| format!("mounts[{n}].stiffness[{a}]"), &mount.stiffness)?;
            check_non_negative(|a| format!("mounts[{n}].damping[{a}]"), &mount.damping)?;
            let a = mount.rotation;
            let kg = a * Matrix3::from_diagonal(&mount.stiffness) * a.transpose();
            let cg = a * Matrix3::from_diagonal(&mount.damping) * a.transpose();
            let t = point_transform(&mount.position);
            k += t.transpose() * kg * t;
            c += t.transpose() * cg * t;
            mounts.push(MountMatrices {
                position: mount.position,
                stiffness: kg,
                damping: cg,
            });
        }
        let mut system = System::from_matrices(m, k, c)?;
        system.mounts = mounts;
        Ok(system)
    }

    /// Validates given matrices: finite, symmetric, M positive definite, K positive
    /// semi-definite with no rigid-body mode left free, C symmetric.
    pub fn from_matrices(
        m: Matrix6<f64>,
        k: Matrix6<f64>,
        c: Matrix6<f64>,
    ) -> Result<System, VibrationError> {
        for (name, mat) in [("M", &m), ("K", &k), ("C", &c)] {
            check_finite(|| name.into(), mat)?;
            let scale = mat.abs().max().max(f64::MIN_POSITIVE);
            let asymmetry = (mat - mat.transpose()).abs().max();
            if asymmetry > 1e-12 * scale {
                return Err(VibrationError::NotSymmetric { name, asymmetry });
            }
        }
        let m = (m + m.transpose()) * 0.5;
        let k = (k + k.transpose()) * 0.5;
        let c = (c + c.transpose()) * 0.5;
        check_mass(&m)?;
        let (omega_sq, shapes) = generalised_eigen(&m, &k)?;
        let largest = omega_sq.max().max(0.0);
        let tol = RIGID_BODY_REL_TOL * largest;
        if omega_sq[0] < -tol {
            return Err(VibrationError::IndefiniteStiffness {
                min_omega_sq: omega_sq[0],
                dof: dominant_dof(&m, &shapes.column(0).into_owned()),
            });
        }
        let free = omega_sq.iter().filter(|&&w| w <= tol).count();
        if free > 0 {
            let phi: Vector6<f64> = shapes.column(0).into_owned();
            return Err(VibrationError::RigidBodyModeFree {
                count: free,
                dof: dominant_dof(&m, &phi),
                shape: phi.into(),
            });
        }
        Ok(System {
            m,
            k,
            c,
            mounts: Vec::new(),
        })
    }
}

/// M must be positive definite; a singular or indefinite M is reported with its smallest
/// eigenvalue and the DOF that eigenvector points along.
fn check_mass(m: &Matrix6<f64>) -> Result<(), VibrationError> {
    let eig = SymmetricEigen::try_new(*m, f64::EPSILON, EIGEN_MAX_ITER).ok_or(
        VibrationError::EigenNotConverged {
            max_iter: EIGEN_MAX_ITER,
        },
    )?;
    let i = eig.eigenvalues.imin();
    let min = eig.eigenvalues[i];
    let max = eig.eigenvalues.max();
    if min <= 1e-12 * max.abs() || max <= 0.0 {
        let dof = Dof::ALL[eig.eigenvectors.column(i).iamax()];
        return Err(VibrationError::MassNotPositiveDefinite {
            min_eigenvalue: min,
            dof,
        });
    }
    Ok(())
}
