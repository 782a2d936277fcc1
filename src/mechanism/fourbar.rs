//! Analytic kinematics of one crank-rocker in its local frame.
//!
//! Crank pivot O2 = 0, rocker pivot O4 = d on the x axis. Points are complex numbers
//! z = x + i y. The loop closure a·e^{iθ2} + b·e^{iθ3} − c·e^{iθ4} − d = 0 and its
//! first and second time derivatives give θ3, θ4, their speeds and accelerations in
//! closed form; nothing here differentiates numerically.

use crate::domain::{Branch, Link, Linkage};
use nalgebra::Complex;

type C64 = Complex<f64>;

/// Angles (rad), angular velocities (rad/s) and accelerations (rad/s²) of the crank (2),
/// coupler (3) and rocker (4), and the joint positions A, B (m) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourBarState {
    /// Unit vectors e^{iθ} of the crank, coupler and rocker: the angles without the
    /// cost of atan2 in the hot loop.
    pub direction: [C64; 3],
    pub omega: [f64; 3],
    pub alpha: [f64; 3],
    pub a: C64,
    pub b: C64,
    /// Acceleration of joint A (m/s²), the coupler's body-frame origin.
    pub accel_a: C64,
    /// Velocity of joint A (m/s).
    pub vel_a: C64,
}

/// Position, velocity and acceleration of one point of a link, local frame (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMotion {
    pub position: C64,
    pub velocity: C64,
    pub acceleration: C64,
}

/// The linear system i·(b·x3·e^{iθ3} − c·x4·e^{iθ4}) = rhs for real (x3, x4), shared by
/// the velocity and acceleration loop equations. Its determinant b·c·sin(θ3 − θ4)
/// vanishes only when coupler and rocker are collinear, which a validated crank-rocker
/// never reaches; its inverse is computed once per instant.
struct LoopSystem {
    b: f64,
    c: f64,
    e3: C64,
    e4: C64,
    inv_det: f64,
}

impl LoopSystem {
    fn new(b: f64, c: f64, e3: C64, e4: C64) -> LoopSystem {
        LoopSystem {
            b,
            c,
            e3,
            e4,
            inv_det: 1.0 / (b * c * (e3.im * e4.re - e4.im * e3.re)),
        }
    }

    #[inline]
    fn solve(&self, rhs: C64) -> (f64, f64) {
        let (b, c, e3, e4) = (self.b, self.c, self.e3, self.e4);
        let x3 = (rhs.re * (-c * e4.re) - c * e4.im * rhs.im) * self.inv_det;
        let x4 = ((-b * e3.im) * rhs.im - b * e3.re * rhs.re) * self.inv_det;
        (x3, x4)
    }
}

impl FourBarState {
    /// Kinematics at crank angle θ2 (rad, counter-clockwise from O2→O4), crank speed ω2
    /// and acceleration α2.
    pub fn solve(link: &Linkage, theta2: f64, omega2: f64, alpha2: f64) -> FourBarState {
        Self::solve_direction(link, C64::from_polar(1.0, theta2), omega2, alpha2)
    }

    /// [`Self::solve`] with the crank direction e^{iθ2} given (a unit complex number), so
    /// that callers placing several mechanisms on one crank angle share its sin/cos.
    /// Inlined so that the wrench kernel's loop over samples vectorises through it.
    #[inline(always)]
    pub fn solve_direction(link: &Linkage, e2: C64, omega2: f64, alpha2: f64) -> FourBarState {
        let (a, b, c, d) = (link.crank, link.coupler, link.rocker_joint, link.ground);
        let pa = e2 * a;
        // B is where the circles (A, b) and (O4, c) meet, on the side the branch names.
        let to_o4 = C64::new(d, 0.0) - pa;
        // √(x² + y²) directly: `norm()` is hypot, whose overflow care costs here and
        // buys nothing at engine scales.
        let l = (to_o4.re * to_o4.re + to_o4.im * to_o4.im).sqrt();
        let inv_l = 1.0 / l;
        let along = 0.5 * (b * b - c * c + l * l) * inv_l;
        let across = (b * b - along * along).max(0.0).sqrt();
        let side = match link.branch {
            Branch::Open => 1.0,
            Branch::Crossed => -1.0,
        };
        let unit = to_o4 * inv_l;
        let pb = pa + unit * along + unit * C64::i() * (side * across);
        let e3 = (pb - pa) * (1.0 / b);
        let e4 = (pb - C64::new(d, 0.0)) * (1.0 / c);

        let system = LoopSystem::new(b, c, e3, e4);
        let vel_a = C64::i() * e2 * (a * omega2);
        let (omega3, omega4) = system.solve(-vel_a);
        let accel_a = (C64::i() * alpha2 - omega2 * omega2) * e2 * a;
        let rhs = -accel_a + e3 * (b * omega3 * omega3) - e4 * (c * omega4 * omega4);
        let (alpha3, alpha4) = system.solve(rhs);

        FourBarState {
            direction: [e2, e3, e4],
            omega: [omega2, omega3, omega4],
            alpha: [alpha2, alpha3, alpha4],
            a: pa,
            b: pb,
            accel_a,
            vel_a,
        }
    }

    pub(crate) fn index(link: Link) -> usize {
        match link {
            Link::Crank => 0,
            Link::Coupler => 1,
            Link::Rocker => 2,
        }
    }

    /// Link angle in (−π, π] (rad).
    pub fn angle(&self, link: Link) -> f64 {
        self.direction[Self::index(link)].arg()
    }

    /// Angles of crank, coupler and rocker (rad).
    pub fn angles(&self) -> [f64; 3] {
        self.direction.map(|e| e.arg())
    }

    pub fn angular_velocity(&self, link: Link) -> f64 {
        self.omega[Self::index(link)]
    }

    pub fn angular_acceleration(&self, link: Link) -> f64 {
        self.alpha[Self::index(link)]
    }

    /// Position and acceleration of a body point (the wrench needs no velocity):
    /// r = O + e^{iθ}(u + iv), a = a_O + (iα − ω²)·(r − O).
    #[inline]
    pub fn point_acceleration(&self, link: &Linkage, which: Link, body: [f64; 2]) -> (C64, C64) {
        let k = Self::index(which);
        let arm = self.direction[k] * C64::new(body[0], body[1]);
        let (w, al) = (self.omega[k], self.alpha[k]);
        let turn = (C64::i() * al - w * w) * arm;
        match which {
            Link::Crank => (arm, turn),
            Link::Coupler => (self.a + arm, self.accel_a + turn),
            Link::Rocker => (C64::new(link.ground, 0.0) + arm, turn),
        }
    }

    /// Motion of the point with body-frame coordinates `body` = [u, v] (m) on `link`:
    /// r = O + e^{iθ}(u + iv), v = v_O + iω·(r − O), a = a_O + (iα − ω²)·(r − O).
    pub fn point(&self, link: &Linkage, which: Link, body: [f64; 2]) -> PointMotion {
        let k = Self::index(which);
        let (origin, v_origin, a_origin) = match which {
            Link::Crank => (C64::new(0.0, 0.0), C64::new(0.0, 0.0), C64::new(0.0, 0.0)),
            Link::Coupler => (self.a, self.vel_a, self.accel_a),
            Link::Rocker => (
                C64::new(link.ground, 0.0),
                C64::new(0.0, 0.0),
                C64::new(0.0, 0.0),
            ),
        };
        let arm = self.direction[k] * C64::new(body[0], body[1]);
        let (w, al) = (self.omega[k], self.alpha[k]);
        PointMotion {
            position: origin + arm,
            velocity: v_origin + C64::i() * w * arm,
            acceleration: a_origin + (C64::i() * al - w * w) * arm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preset() -> Linkage {
        Linkage {
            crank: 0.1414,
            coupler: 0.2828,
            rocker_joint: 0.4,
            ground: 0.45,
            branch: Branch::Open,
        }
    }

    #[test]
    fn loop_closes_and_branch_side_holds() {
        for branch in [Branch::Open, Branch::Crossed] {
            let l = Linkage { branch, ..preset() };
            for k in 0..64 {
                let s = FourBarState::solve(&l, k as f64 * 0.1, 3.0, 1.0);
                assert!(((s.b - s.a).norm() - l.coupler).abs() < 1e-12);
                assert!(((s.b - C64::new(l.ground, 0.0)).norm() - l.rocker_joint).abs() < 1e-12);
                let cross = {
                    let (u, v) = (C64::new(l.ground, 0.0) - s.a, s.b - s.a);
                    u.re * v.im - u.im * v.re
                };
                assert_eq!(cross > 0.0, branch == Branch::Open);
            }
        }
    }

    #[test]
    fn preset_transmission_angle_spans_about_50_to_119_degrees() {
        let l = preset();
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for k in 0..3600 {
            let s = FourBarState::solve(&l, (k as f64).to_radians() / 10.0, 1.0, 0.0);
            let th = s.angles();
            let mu = (th[1] - th[2])
                .rem_euclid(std::f64::consts::TAU)
                .to_degrees();
            let mu = if mu > 180.0 { 360.0 - mu } else { mu };
            lo = lo.min(mu);
            hi = hi.max(mu);
        }
        assert!(
            (lo - 50.0).abs() < 1.0 && (hi - 119.0).abs() < 1.0,
            "{lo} {hi}"
        );
    }
}
