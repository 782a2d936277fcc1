//! Wire → domain: every rule of SPEC §1–3 checked, all violations collected, units
//! converted to SI.

use super::domain::*;
use super::error::{Checker, ValidationError};
use super::wire::*;
use crate::units::{KG_MM2, MM, euler_zyx_deg, rpm_to_rad_s, sin_cos_deg};
use nalgebra::{Matrix3, Vector3};

/// Counterweights a job may have (solvers keep masses in fixed buffers of this size).
pub const MAX_COUNTERWEIGHTS: usize = 8;

/// Hard caps that keep one job bounded in memory and time. The server may lower them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Kinematic samples per job, summed over the evaluation profiles.
    pub max_samples: usize,
    /// Solver iterations.
    pub max_iters: u64,
    /// Particle-swarm population.
    pub max_swarm: usize,
    /// Points per trace series.
    pub max_points: usize,
    /// Counterweights per job.
    pub max_counterweights: usize,
    /// FRF grid points.
    pub max_frequency_points: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_samples: 2_000_000,
            max_iters: 1_000_000,
            max_swarm: 1_000,
            max_points: 100_000,
            max_counterweights: MAX_COUNTERWEIGHTS,
            max_frequency_points: 100_000,
        }
    }
}

/// Optimisation settings (SPEC §3), validated.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceSettings {
    pub mode: ModeDto,
    pub solver: SolverDto,
    pub metric: MetricDto,
    pub normalize: NormalizeDto,
    pub force_weight: f64,
    pub moment_weight: f64,
    pub compare: bool,
    pub max_iters: u64,
    pub tolerance: f64,
    pub swarm_size: usize,
    pub seed: u64,
    /// Polish a particle swarm's best point with Nelder–Mead.
    pub polish: bool,
}

pub const DEFAULT_NELDER_MEAD_ITERS: u64 = 2_000;
pub const DEFAULT_SWARM_ITERS: u64 = 200;
pub const DEFAULT_SWARM_SIZE: usize = 40;
pub const DEFAULT_TOLERANCE: f64 = 1e-12;

/// A validated job: SI throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub kind: JobKind,
    pub block: Block,
    pub mechanism: Mechanism,
    pub counterweights: Vec<Counterweight>,
    pub sample_rate: f64,
    pub vs: SpeedProfile,
    pub cs: SpeedProfile,
    pub balance: BalanceSettings,
    pub analysis: super::analysis::AnalysisSettings,
    pub max_points: usize,
}

impl SpeedProfile {
    pub fn duration(&self) -> f64 {
        match *self {
            SpeedProfile::Constant { duration, .. } => duration,
            SpeedProfile::Ramp { ramp, hold, .. } => ramp + hold,
        }
    }

    /// N = round(duration · fs) samples at t_k = k / fs (SPEC §2).
    pub fn sample_count(&self, sample_rate: f64) -> usize {
        let n = (self.duration() * sample_rate).round();
        if n.is_finite() && n > 0.0 {
            n as usize
        } else {
            0
        }
    }
}

impl JobDocument {
    pub fn validate(&self, limits: &Limits) -> Result<Job, ValidationError> {
        let mut ck = Checker::default();
        let block = check_engine(&mut ck, &self.engine);
        let mechanism = check_mechanism(&mut ck, &self.mechanism);
        let counterweights =
            check_counterweights(&mut ck, &self.counterweights, &self.mechanism, limits);
        let sample_rate = self.sample_rate_hz;
        ck.positive("/sample_rate_hz", sample_rate);
        let vs = super::analysis::ramp(&mut ck, "/speeds/vs", &self.speeds.vs);
        let cs = check_cs(&mut ck, &self.speeds.cs);
        let analysis =
            super::analysis::check_analysis(&mut ck, &self.analysis, &self.speeds, limits);
        if ck.is_clean() {
            let total = vs.sample_count(sample_rate)
                + cs.sample_count(sample_rate)
                + analysis.time_steps(sample_rate);
            if total > limits.max_samples {
                ck.fail(
                    "/sample_rate_hz",
                    format!(
                        "the evaluation profiles and time responses need {total} samples at this rate; \
                         the cap is {} samples per job",
                        limits.max_samples
                    ),
                );
            }
            for (name, p) in [("vs", &vs), ("cs", &cs)] {
                if p.sample_count(sample_rate) < 2 {
                    ck.fail(
                        format!("/speeds/{name}"),
                        "the profile must span at least 2 samples at sample_rate_hz",
                    );
                }
            }
        }
        if self.max_points < 2 || self.max_points > limits.max_points {
            ck.fail(
                "/max_points",
                format!(
                    "must be in 2..={}, got {}",
                    limits.max_points, self.max_points
                ),
            );
        }
        let balance = check_balance(&mut ck, &self.balance, limits);
        if self.kind == JobKind::Balance && self.counterweights.is_empty() {
            ck.fail(
                "/counterweights",
                "a balance job needs at least one counterweight",
            );
        }
        ck.finish(|| Job {
            kind: self.kind,
            block,
            mechanism,
            counterweights,
            sample_rate,
            vs,
            cs,
            balance,
            analysis,
            max_points: self.max_points,
        })
    }
}

fn check_engine(ck: &mut Checker, e: &EngineDto) -> Block {
    ck.positive("/engine/mass_kg", e.mass_kg);
    ck.finite_all("/engine/cog_mm", &e.cog_mm);
    let i = &e.inertia_kg_mm2;
    for (name, v) in [("xx", i.xx), ("yy", i.yy), ("zz", i.zz)] {
        ck.positive(&format!("/engine/inertia_kg_mm2/{name}"), v);
    }
    for (name, v) in [("xy", i.xy), ("yz", i.yz), ("zx", i.zx)] {
        ck.finite(&format!("/engine/inertia_kg_mm2/{name}"), v);
    }
    let inertia = Matrix3::new(
        i.xx, -i.xy, -i.zx, //
        -i.xy, i.yy, -i.yz, //
        -i.zx, -i.yz, i.zz,
    ) * KG_MM2;
    if e.mounts.is_empty() {
        ck.fail("/engine/mounts", "at least one mount is required");
    }
    let mounts = e
        .mounts
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let at = format!("/engine/mounts/{k}");
            ck.finite_all(&format!("{at}/position_mm"), &m.position_mm);
            for (j, v) in m.stiffness_n_per_mm.iter().enumerate() {
                ck.non_negative(&format!("{at}/stiffness_n_per_mm/{j}"), *v);
            }
            for (j, v) in m.damping_n_s_per_mm.iter().enumerate() {
                ck.non_negative(&format!("{at}/damping_n_s_per_mm/{j}"), *v);
            }
            ck.finite_all(&format!("{at}/orientation_deg"), &m.orientation_deg);
            let mount = Mount {
                position: Vector3::from(m.position_mm) * MM - Vector3::from(e.cog_mm) * MM,
                stiffness: Vector3::from(m.stiffness_n_per_mm) / MM,
                damping: Vector3::from(m.damping_n_s_per_mm) / MM,
                rotation: euler_zyx_deg(m.orientation_deg),
            };
            // N/mm → N/m multiplies by 1000: the largest doubles overflow.
            for (name, v) in [
                ("stiffness_n_per_mm", &mount.stiffness),
                ("damping_n_s_per_mm", &mount.damping),
            ] {
                if v.iter().any(|x| x.is_infinite()) {
                    ck.fail(
                        format!("{at}/{name}"),
                        "must be finite in SI units (too large)",
                    );
                }
            }
            mount
        })
        .collect();
    Block {
        mass: e.mass_kg,
        cog: Vector3::from(e.cog_mm) * MM,
        inertia,
        mounts,
    }
}

fn check_link(ck: &mut Checker, name: &str, l: &LinkDto) -> LinkBody {
    let at = format!("/mechanism/links/{name}");
    ck.positive(&format!("{at}/mass_kg"), l.mass_kg);
    ck.finite_all(&format!("{at}/cog_mm"), &l.cog_mm);
    ck.non_negative(&format!("{at}/inertia_kg_mm2"), l.inertia_kg_mm2);
    LinkBody {
        mass: l.mass_kg,
        cog: [l.cog_mm[0] * MM, l.cog_mm[1] * MM],
        inertia: l.inertia_kg_mm2 * KG_MM2,
    }
}

/// The crank turns fully iff |O4 − A| stays within [|b − c|, b + c] for every crank
/// angle: a + d < b + c and d − a > |b − c|. Those are the three inequalities
/// "crank plus any other link is shorter than the remaining two", i.e. Grashof with the
/// crank as the shortest link. Strict, so the coupler and rocker never fold flat.
fn check_grashof(ck: &mut Checker, m: &MechanismDto) {
    let (a, b, c, d) = (m.crank_mm, m.coupler_mm, m.rocker_joint_mm, m.ground_mm);
    let rules = [
        ("ground_mm", d, "coupler_mm", b, "rocker_joint_mm", c),
        ("coupler_mm", b, "ground_mm", d, "rocker_joint_mm", c),
        ("rocker_joint_mm", c, "ground_mm", d, "coupler_mm", b),
    ];
    for (xn, x, pn, p, qn, q) in rules {
        if a + x >= p + q {
            ck.fail(
                format!("/mechanism/{xn}"),
                format!(
                    "not a Grashof crank-rocker, the crank cannot make a full turn: \
                     crank_mm + {xn} < {pn} + {qn} fails ({a} + {x} = {} >= {p} + {q} = {})",
                    a + x,
                    p + q
                ),
            );
        }
    }
}

fn check_mechanism(ck: &mut Checker, m: &MechanismDto) -> Mechanism {
    let mut lengths_ok = true;
    for (name, v) in [
        ("crank_mm", m.crank_mm),
        ("coupler_mm", m.coupler_mm),
        ("rocker_mm", m.rocker_mm),
        ("rocker_joint_mm", m.rocker_joint_mm),
        ("ground_mm", m.ground_mm),
    ] {
        lengths_ok &= ck.positive(&format!("/mechanism/{name}"), v);
    }
    ck.non_negative("/mechanism/plane_spacing_mm", m.plane_spacing_mm);
    if lengths_ok {
        check_grashof(ck, m);
        if m.rocker_joint_mm > m.rocker_mm {
            ck.fail(
                "/mechanism/rocker_joint_mm",
                format!(
                    "the coupler joint must lie on the rocker arm: rocker_joint_mm ({}) <= rocker_mm ({})",
                    m.rocker_joint_mm, m.rocker_mm
                ),
            );
        }
    }
    ck.finite_all("/mechanism/orientation_deg", &m.orientation_deg);
    let crank = check_link(ck, "crank", &m.links.crank);
    let coupler = check_link(ck, "coupler", &m.links.coupler);
    let rocker = check_link(ck, "rocker", &m.links.rocker);
    let placements = check_layout(ck, m);
    Mechanism {
        linkage: Linkage {
            crank: m.crank_mm * MM,
            coupler: m.coupler_mm * MM,
            rocker_joint: m.rocker_joint_mm * MM,
            ground: m.ground_mm * MM,
            branch: match m.branch {
                BranchDto::Open => Branch::Open,
                BranchDto::Crossed => Branch::Crossed,
            },
        },
        crank,
        coupler,
        rocker,
        orientation: euler_zyx_deg(m.orientation_deg),
        placements,
    }
}

fn check_layout(ck: &mut Checker, m: &MechanismDto) -> [Placement; 2] {
    let h = m.plane_spacing_mm / 2.0 * MM;
    let d = m.ground_mm * MM;
    let placement = |origin_x: f64, rotation: f64, mirror: bool, z: f64, phase: f64| Placement {
        origin: [origin_x, 0.0],
        rotation,
        mirror,
        planes: LinkPlanes::uniform(z),
        phase,
    };
    match &m.layout {
        LayoutDto::Preset(LayoutPreset::Twin180) => [
            placement(-d / 2.0, 0.0, false, h, 0.0),
            placement(-d / 2.0, 0.0, false, -h, 180.0),
        ],
        LayoutDto::Preset(LayoutPreset::Mirrored) => [
            placement(-d / 2.0, 0.0, false, h, 0.0),
            placement(d / 2.0, 180.0, true, -h, 0.0),
        ],
        LayoutDto::Placements(list) => {
            if list.len() != 2 {
                ck.fail(
                    "/mechanism/layout",
                    format!(
                        "a custom layout is a list of exactly two placements, got {}",
                        list.len()
                    ),
                );
            }
            let mut out = [placement(0.0, 0.0, false, 0.0, 0.0); 2];
            for (k, p) in list.iter().take(2).enumerate() {
                let at = format!("/mechanism/layout/{k}");
                ck.finite_all(&format!("{at}/origin_mm"), &p.origin_mm);
                ck.finite(&format!("{at}/rotation_deg"), p.rotation_deg);
                ck.finite(&format!("{at}/phase_deg"), p.phase_deg);
                let planes = match p.z_mm {
                    PlanesDto::Uniform(z) => {
                        ck.finite(&format!("{at}/z_mm"), z);
                        LinkPlanes::uniform(z * MM)
                    }
                    PlanesDto::PerLink {
                        crank,
                        coupler,
                        rocker,
                    } => {
                        ck.finite_all(&format!("{at}/z_mm"), &[crank, coupler, rocker]);
                        LinkPlanes {
                            crank: crank * MM,
                            coupler: coupler * MM,
                            rocker: rocker * MM,
                        }
                    }
                };
                out[k] = Placement {
                    origin: [p.origin_mm[0] * MM, p.origin_mm[1] * MM],
                    rotation: p.rotation_deg,
                    mirror: p.mirror,
                    planes,
                    phase: p.phase_deg,
                };
            }
            out
        }
    }
    .map(|p| Placement {
        // Angles travel in degrees up to here so that quarter turns stay exact.
        rotation: p.rotation.to_radians(),
        phase: p.phase.to_radians(),
        ..p
    })
}

fn parse_link(name: &str) -> Option<Link> {
    Link::ALL.into_iter().find(|l| l.name() == name)
}

fn check_counterweights(
    ck: &mut Checker,
    list: &[CounterweightDto],
    m: &MechanismDto,
    limits: &Limits,
) -> Vec<Counterweight> {
    let cap = limits.max_counterweights.min(MAX_COUNTERWEIGHTS);
    if list.len() > cap {
        ck.fail(
            "/counterweights",
            format!("at most {} counterweights per job, got {}", cap, list.len()),
        );
    }
    let mut seen = std::collections::HashSet::new();
    list.iter()
        .enumerate()
        .map(|(k, w)| {
            let at = format!("/counterweights/{k}");
            if w.name.trim().is_empty() {
                ck.fail(format!("{at}/name"), "must not be empty");
            } else if !seen.insert(w.name.as_str()) {
                ck.fail(format!("{at}/name"), format!("duplicate counterweight name '{}'", w.name));
            }
            if w.mechanism != 1 && w.mechanism != 2 {
                ck.fail(
                    format!("{at}/mechanism"),
                    format!("unknown mechanism {}: must be 1 or 2", w.mechanism),
                );
            }
            let link = parse_link(&w.link);
            if link.is_none() {
                ck.fail(
                    format!("{at}/link"),
                    format!("unknown link '{}': must be one of crank, coupler, rocker", w.link),
                );
            }
            if ck.positive(&format!("{at}/radius_mm"), w.radius_mm)
                && link == Some(Link::Rocker)
                && w.radius_mm > m.rocker_mm
            {
                ck.fail(
                    format!("{at}/radius_mm"),
                    format!(
                        "a counterweight on the rocker must sit on its arm: radius_mm ({}) <= rocker_mm ({})",
                        w.radius_mm, m.rocker_mm
                    ),
                );
            }
            ck.finite(&format!("{at}/angle_deg"), w.angle_deg);
            let bounds_finite = ck.finite(&format!("{at}/min_kg"), w.min_kg)
                & ck.finite(&format!("{at}/initial_kg"), w.initial_kg)
                & ck.finite(&format!("{at}/max_kg"), w.max_kg);
            if bounds_finite {
                if w.min_kg < 0.0 {
                    ck.fail(format!("{at}/min_kg"), format!("must be >= 0, got {}", w.min_kg));
                }
                if w.initial_kg < w.min_kg {
                    ck.fail(
                        format!("{at}/initial_kg"),
                        format!("bounds must satisfy min_kg <= initial_kg: {} < {}", w.initial_kg, w.min_kg),
                    );
                }
                if w.initial_kg > w.max_kg {
                    ck.fail(
                        format!("{at}/initial_kg"),
                        format!("bounds must satisfy initial_kg <= max_kg: {} > {}", w.initial_kg, w.max_kg),
                    );
                }
                if w.min_kg > w.max_kg {
                    ck.fail(
                        format!("{at}/max_kg"),
                        format!("bounds must satisfy min_kg <= max_kg: {} < {}", w.max_kg, w.min_kg),
                    );
                }
            }
            let mass = w.mass_kg.unwrap_or(w.initial_kg);
            if w.mass_kg.is_some() {
                ck.non_negative(&format!("{at}/mass_kg"), mass);
            }
            let (s, c) = sin_cos_deg(w.angle_deg);
            let r = w.radius_mm * MM;
            Counterweight {
                name: w.name.clone(),
                mechanism: (w.mechanism.clamp(1, 2) - 1) as usize,
                link: link.unwrap_or(Link::Crank),
                position: [r * c, r * s],
                min: w.min_kg,
                initial: w.initial_kg,
                max: w.max_kg,
                mass,
            }
        })
        .collect()
}

fn check_cs(ck: &mut Checker, v: &CsDto) -> SpeedProfile {
    let ok =
        ck.positive("/speeds/cs/rpm", v.rpm) & ck.positive("/speeds/cs/revolutions", v.revolutions);
    SpeedProfile::Constant {
        omega: rpm_to_rad_s(v.rpm),
        duration: if ok {
            v.revolutions * 60.0 / v.rpm
        } else {
            0.0
        },
    }
}

fn check_balance(ck: &mut Checker, b: &BalanceDto, limits: &Limits) -> BalanceSettings {
    let o = &b.objective;
    let weights_ok = ck.non_negative("/balance/objective/force_weight", o.force_weight)
        & ck.non_negative("/balance/objective/moment_weight", o.moment_weight);
    if weights_ok && o.force_weight + o.moment_weight <= 0.0 {
        ck.fail(
            "/balance/objective",
            "force_weight + moment_weight must be > 0: with both zero the objective is constant",
        );
    }
    let default_iters = match b.solver {
        SolverDto::NelderMead => DEFAULT_NELDER_MEAD_ITERS,
        SolverDto::ParticleSwarm => DEFAULT_SWARM_ITERS,
    };
    let max_iters = b.max_iters.unwrap_or(default_iters);
    if max_iters == 0 || max_iters > limits.max_iters {
        ck.fail(
            "/balance/max_iters",
            format!(
                "must be in 1..={} (the iteration cap), got {max_iters}",
                limits.max_iters
            ),
        );
    }
    let tolerance = b.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    if ck.finite("/balance/tolerance", tolerance) && tolerance < 0.0 {
        ck.fail(
            "/balance/tolerance",
            format!("must be >= 0, got {tolerance}"),
        );
    }
    let swarm_size = b.swarm_size.unwrap_or(DEFAULT_SWARM_SIZE);
    if !(2..=limits.max_swarm).contains(&swarm_size) {
        ck.fail(
            "/balance/swarm_size",
            format!(
                "must be in 2..={} (the swarm cap), got {swarm_size}",
                limits.max_swarm
            ),
        );
    }
    BalanceSettings {
        mode: b.mode,
        solver: b.solver,
        metric: o.metric,
        normalize: o.normalize,
        force_weight: o.force_weight,
        moment_weight: o.moment_weight,
        compare: b.compare,
        max_iters,
        tolerance,
        swarm_size,
        seed: b.seed,
        polish: b.polish,
    }
}
