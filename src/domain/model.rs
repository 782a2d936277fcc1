//! Validated, SI-unit model types. Numerical kernels only ever see these: every length
//! is in metres, mass in kilograms, inertia in kg·m², angle in radians, speed in rad/s,
//! time in seconds. All values are finite.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The engine block: a rigid body on elastic mounts.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Mass m (kg).
    pub mass: f64,
    /// Centre of gravity in the engine frame (m); moments are taken about it.
    pub cog: Vector3<f64>,
    /// Inertia tensor about the centre of gravity (kg·m²), the lower-right
    /// block of the paper's eq. (2): [Ixx, −Ixy, −Izx; −Ixy, Iyy, −Iyz; −Izx, −Iyz, Izz].
    pub inertia: Matrix3<f64>,
    pub mounts: Vec<Mount>,
}

/// One elastic mount (paper eqs. 3–7).
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    /// Position relative to the block's centre of gravity (m).
    pub position: Vector3<f64>,
    /// Diagonal local stiffness (N/m).
    pub stiffness: Vector3<f64>,
    /// Diagonal local damping (N·s/m).
    pub damping: Vector3<f64>,
    /// A = Rz·Ry·Rx: maps the mount's local frame into the engine frame.
    pub rotation: Matrix3<f64>,
}

/// Which of the two assembly configurations of the four-bar.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// B left of the directed line A→O4: cross(O4−A, B−A) > 0.
    #[default]
    Open,
    Crossed,
}

/// The three moving links of a crank-rocker.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    Crank,
    Coupler,
    Rocker,
}

impl Link {
    pub const ALL: [Link; 3] = [Link::Crank, Link::Coupler, Link::Rocker];
}

/// Inertial properties of one link, in its body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBody {
    pub mass: f64,
    /// Centre of gravity [u, v] in the link's body frame (m).
    pub cog: [f64; 2],
    /// Moment of inertia about its own centre of gravity, about the plane normal (kg·m²).
    pub inertia: f64,
}

/// Four-bar geometry, shared by both mechanisms. A validated `Linkage` is always a
/// Grashof crank-rocker: its crank turns fully and the coupler and rocker are never
/// collinear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linkage {
    /// a = |O2A| (m).
    pub crank: f64,
    /// b = |AB| (m).
    pub coupler: f64,
    /// c = |O4B| (m).
    pub rocker_joint: f64,
    /// d = |O2O4| (m).
    pub ground: f64,
    pub branch: Branch,
}

/// Per-link z planes (m) of one mechanism before the mechanism orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPlanes {
    pub crank: f64,
    pub coupler: f64,
    pub rocker: f64,
}

impl LinkPlanes {
    pub fn uniform(z: f64) -> Self {
        LinkPlanes {
            crank: z,
            coupler: z,
            rocker: z,
        }
    }

    pub fn of(&self, link: Link) -> f64 {
        match link {
            Link::Crank => self.crank,
            Link::Coupler => self.coupler,
            Link::Rocker => self.rocker,
        }
    }
}

/// Placement of one mechanism in the engine frame:
/// P = A_m · (origin + R(rotation)·S·p, z), S = diag(1, −1) when mirrored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub origin: [f64; 2],
    pub rotation: f64,
    pub mirror: bool,
    pub planes: LinkPlanes,
    /// Crank phase added to θ(t) (rad).
    pub phase: f64,
}

/// A point-mass counterweight on one link of one mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Counterweight {
    pub name: String,
    /// 0 or 1: index into the two placements.
    pub mechanism: usize,
    pub link: Link,
    /// Position in the link's body frame (m).
    pub position: [f64; 2],
    pub min: f64,
    pub initial: f64,
    pub max: f64,
    /// Fixed mass for `analyze` jobs (kg).
    pub mass: f64,
    /// The placement: radius r (m) and angle φ (rad) of `position` = r·(cos φ, sin φ),
    /// each fixed or a design variable within its bounds.
    pub placement: CounterweightPlacement,
}

/// A counterweight's radius and angle, and their bounds when they are design variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CounterweightPlacement {
    /// r (m), the initial value when it is a variable.
    pub radius: f64,
    /// φ (rad), the initial value when it is a variable.
    pub angle: f64,
    /// [r_min, r_max] (m), 0 ≤ r_min ≤ r ≤ r_max.
    pub radius_bounds: Option<[f64; 2]>,
    /// [φ_min, φ_max] (rad), φ_min ≤ φ ≤ φ_max ≤ φ_min + 2π.
    pub angle_bounds: Option<[f64; 2]>,
}

impl CounterweightPlacement {
    /// Whether the radius or the angle is a design variable.
    pub fn is_free(&self) -> bool {
        self.radius_bounds.is_some() || self.angle_bounds.is_some()
    }
}

impl Counterweight {
    /// Body-frame position at radius `r` (m) and angle `phi` (rad).
    pub fn position_at(r: f64, phi: f64) -> [f64; 2] {
        let (s, c) = phi.sin_cos();
        [r * c, r * s]
    }
}

/// Crank speed over time, paper eq. 31.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedProfile {
    /// Constant ω (rad/s) for `duration` seconds.
    Constant { omega: f64, duration: f64 },
    /// ω rises linearly from `omega_from` to `omega_to` over `ramp` s, then holds for `hold` s.
    Ramp {
        omega_from: f64,
        omega_to: f64,
        ramp: f64,
        hold: f64,
    },
}

/// The two moving crank-rocker mechanisms and their placement on the block.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    pub linkage: Linkage,
    pub crank: LinkBody,
    pub coupler: LinkBody,
    pub rocker: LinkBody,
    /// A_m = Rz·Ry·Rx of `mechanism.orientation_deg`.
    pub orientation: Matrix3<f64>,
    pub placements: [Placement; 2],
}

impl Mechanism {
    pub fn body(&self, link: Link) -> &LinkBody {
        match link {
            Link::Crank => &self.crank,
            Link::Coupler => &self.coupler,
            Link::Rocker => &self.rocker,
        }
    }
}
