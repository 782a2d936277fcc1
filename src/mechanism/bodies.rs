//! Every moving body's state in the engine frame, body by body.
//!
//! This is the direct, unoptimised statement of the shaking wrench: the wrench and the momenta are
//! summed over explicit 3-D body states. [`super::Decomposition`] computes the same
//! wrench through a faster local-frame route; the two are checked against each other,
//! and the momenta here are what the momentum identity is tested with.

use super::fourbar::FourBarState;
use super::placement::Frame;
use super::profile::CrankMotion;
use crate::domain::{Counterweight, Link, Mechanism};
use nalgebra::{Complex, Vector3};

/// One rigid body (link or point-mass counterweight) at one instant, SI, engine frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    pub mass: f64,
    /// About its own centre of gravity, about its plane normal (kg·m²).
    pub inertia: f64,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    /// Angular velocity and acceleration about `normal` (rad/s, rad/s²).
    pub omega: f64,
    pub alpha: f64,
    pub normal: Vector3<f64>,
}

fn planar(z: Complex<f64>) -> [f64; 2] {
    [z.re, z.im]
}

/// All bodies of both mechanisms; counterweight j has mass `masses[j]`.
pub fn body_states(
    mechanism: &Mechanism,
    counterweights: &[Counterweight],
    masses: &[f64],
    crank: CrankMotion,
) -> Vec<BodyState> {
    let mut out = Vec::new();
    for (m, placement) in mechanism.placements.iter().enumerate() {
        let frame = Frame::new(mechanism, placement);
        let state = FourBarState::solve(
            &mechanism.linkage,
            frame.phase + crank.angle,
            crank.speed,
            crank.acceleration,
        );
        let mut push = |link: Link, local: [f64; 2], mass: f64, inertia: f64| {
            let p = state.point(&mechanism.linkage, link, local);
            out.push(BodyState {
                mass,
                inertia,
                position: frame.position(link, planar(p.position)),
                velocity: frame.vector(planar(p.velocity)),
                acceleration: frame.vector(planar(p.acceleration)),
                omega: state.angular_velocity(link),
                alpha: state.angular_acceleration(link),
                normal: frame.normal(),
            });
        };
        for link in Link::ALL {
            let body = mechanism.body(link);
            push(link, body.cog, body.mass, body.inertia);
        }
        for (cw, mass) in counterweights.iter().zip(masses) {
            if cw.mechanism == m {
                push(cw.link, cw.position, *mass, 0.0);
            }
        }
    }
    out
}

/// F_sh = −Σ m a, T_sh = −Σ [(r − r_cog) × m a + I α n] (N, N·m).
pub fn shaking_wrench(bodies: &[BodyState], cog: &Vector3<f64>) -> [f64; 6] {
    let mut f = Vector3::zeros();
    let mut t = Vector3::zeros();
    for b in bodies {
        let ma = b.acceleration * b.mass;
        f -= ma;
        t -= (b.position - cog).cross(&ma) + b.normal * (b.inertia * b.alpha);
    }
    [f.x, f.y, f.z, t.x, t.y, t.z]
}

/// Total linear momentum Σ m v and angular momentum about the COG
/// Σ [(r − r_cog) × m v + I ω n].
pub fn momenta(bodies: &[BodyState], cog: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let mut p = Vector3::zeros();
    let mut l = Vector3::zeros();
    for b in bodies {
        let mv = b.velocity * b.mass;
        p += mv;
        l += (b.position - cog).cross(&mv) + b.normal * (b.inertia * b.omega);
    }
    (p, l)
}
