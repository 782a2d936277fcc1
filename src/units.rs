//! Unit conversions at the boundary and exact-where-possible rotations.
//!
//! The wire format carries units in field names (`_mm`, `_deg`, `_rpm`, …); the
//! kernels compute in SI. These helpers are the only place where the factors live.

use nalgebra::Matrix3;
use std::f64::consts::PI;

pub const MM: f64 = 1e-3;
/// kg·mm² → kg·m².
pub const KG_MM2: f64 = 1e-6;
/// N·m → N·mm, the unit of reported shaking moments.
pub const NMM_PER_NM: f64 = 1e3;
/// m/s → mm/s.
pub const MM_S_PER_M_S: f64 = 1e3;

pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

pub fn rad_s_to_rpm(omega: f64) -> f64 {
    omega * 60.0 / (2.0 * PI)
}

/// (sin, cos) of an angle in degrees, exact at multiples of 90° so that a layout
/// rotated by 180° or a mount turned by 90° produces exact zeros, not 1e-16 noise.
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let quarter = deg / 90.0;
    if quarter == quarter.round() && quarter.abs() < 1e15 {
        match (quarter as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        deg.to_radians().sin_cos()
    }
}

/// A = Rz(rz)·Ry(ry)·Rx(rx) for `orientation_deg: [rx, ry, rz]`, paper eq. 5.
/// A maps a vector from the rotated (local) frame into the engine frame.
pub fn euler_zyx_deg(angles: [f64; 3]) -> Matrix3<f64> {
    let (sx, cx) = sin_cos_deg(angles[0]);
    let (sy, cy) = sin_cos_deg(angles[1]);
    let (sz, cz) = sin_cos_deg(angles[2]);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_are_exact() {
        assert_eq!(sin_cos_deg(180.0), (0.0, -1.0));
        assert_eq!(sin_cos_deg(-90.0), (-1.0, 0.0));
        assert_eq!(sin_cos_deg(450.0), (1.0, 0.0));
        let (s, c) = sin_cos_deg(30.0);
        assert!((s - 0.5).abs() < 1e-15 && (c - 3f64.sqrt() / 2.0).abs() < 1e-15);
    }

    #[test]
    fn euler_matrix_matches_paper_eq5() {
        // Paper eq. (5) with α, β, γ the rotations about X, Y, Z, written out by
        // element; here rx = β-like, ry = γ-like, rz = α-like as the matrix uses them.
        let (rx, ry, rz) = (0.3f64, -0.7f64, 1.1f64);
        let a = euler_zyx_deg([rx.to_degrees(), ry.to_degrees(), rz.to_degrees()]);
        let (ca, sa) = (rz.cos(), rz.sin());
        let (cb, sb) = (rx.cos(), rx.sin());
        let (cg, sg) = (ry.cos(), ry.sin());
        let paper = Matrix3::new(
            ca * cg,
            -sa * cb + ca * sg * sb,
            sa * sb + ca * sg * cb,
            sa * cg,
            ca * cb + sa * sg * sb,
            -ca * sb + sa * sg * cb,
            -sg,
            cg * sb,
            cg * cb,
        );
        assert!((a - paper).abs().max() < 1e-14);
        assert!((a.transpose() * a - Matrix3::identity()).abs().max() < 1e-14);
    }
}
