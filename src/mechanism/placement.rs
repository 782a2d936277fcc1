//! From a mechanism's local plane to the engine frame (the layout):
//! P = A_m · (origin + R(rotation)·S·p, z), S = diag(1, −1) when mirrored.

use crate::domain::{Link, Mechanism, Placement};
use nalgebra::{Matrix3, Vector3};

/// The affine map of one placed mechanism: P = linear · (p_x, p_y, z) + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// A_m · blockdiag(R·S, 1); orthogonal, with determinant `handedness`.
    pub linear: Matrix3<f64>,
    /// A_m · (origin, 0) (m).
    pub offset: Vector3<f64>,
    /// det S: −1 for a mirrored mechanism, whose rotations reverse sense.
    pub handedness: f64,
    pub planes: crate::domain::LinkPlanes,
    pub phase: f64,
}

impl Frame {
    pub fn new(mechanism: &Mechanism, placement: &Placement) -> Frame {
        let (s, c) = placement.rotation.sin_cos();
        let (s, c) = snap_quarter(s, c);
        let m = if placement.mirror { -1.0 } else { 1.0 };
        // R·S with S = diag(1, m): second column scaled by m.
        let in_plane = Matrix3::new(c, -s * m, 0.0, s, c * m, 0.0, 0.0, 0.0, 1.0);
        Frame {
            linear: mechanism.orientation * in_plane,
            offset: mechanism.orientation
                * Vector3::new(placement.origin[0], placement.origin[1], 0.0),
            handedness: m,
            planes: placement.planes,
            phase: placement.phase,
        }
    }

    /// Engine-frame position of a local point of `link`.
    pub fn position(&self, link: Link, local: [f64; 2]) -> Vector3<f64> {
        self.linear * Vector3::new(local[0], local[1], self.planes.of(link)) + self.offset
    }

    /// Engine-frame image of an in-plane local vector (velocity, acceleration).
    pub fn vector(&self, local: [f64; 2]) -> Vector3<f64> {
        self.linear * Vector3::new(local[0], local[1], 0.0)
    }

    /// Unit normal of the plane of motion: n = A_m·ẑ, reversed by a mirror, so that a
    /// local angular velocity ω about +ẑ is the engine-frame vector ω·n.
    pub fn normal(&self) -> Vector3<f64> {
        self.linear.column(2) * self.handedness
    }
}

/// Rotations in the domain are radians converted from degrees; a quarter turn then has
/// sin/cos off by 1e-16. Snap those so twin and mirrored layouts cancel exactly.
pub(crate) fn snap_quarter(s: f64, c: f64) -> (f64, f64) {
    let snap = |x: f64| {
        if x.abs() < 1e-15 {
            0.0
        } else if (x.abs() - 1.0).abs() < 1e-15 {
            x.signum()
        } else {
            x
        }
    };
    (snap(s), snap(c))
}
