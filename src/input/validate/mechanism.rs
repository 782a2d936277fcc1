//! `/mechanism` and `/counterweights`: the four-bar (a Grashof crank-rocker), its links,
//! the layout of the two mechanisms, and the counterweights on them.

use super::super::error::{Checker, Rule};
use super::super::ranges::*;
use super::super::wire::*;
use super::Limits;
use crate::domain::*;
use crate::units::{KG_MM2, MM, euler_zyx_deg, sin_cos_deg};

fn check_link(ck: &mut Checker, name: &str, l: &LinkDto) -> LinkBody {
    let at = format!("/mechanism/links/{name}");
    ck.within(&format!("{at}/mass_kg"), l.mass_kg, &MASS_KG);
    ck.within_all(&format!("{at}/cog_mm"), &l.cog_mm, &COORDINATE_MM);
    ck.within(
        &format!("{at}/inertia_kg_mm2"),
        l.inertia_kg_mm2,
        &LINK_INERTIA_KG_MM2,
    );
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
            ck.cross(
                Rule::Grashof,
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

pub(super) fn check_mechanism(ck: &mut Checker, m: &MechanismDto) -> Mechanism {
    let mut lengths_ok = true;
    for (name, v) in [
        ("crank_mm", m.crank_mm),
        ("coupler_mm", m.coupler_mm),
        ("rocker_mm", m.rocker_mm),
        ("rocker_joint_mm", m.rocker_joint_mm),
        ("ground_mm", m.ground_mm),
    ] {
        lengths_ok &= ck.within(&format!("/mechanism/{name}"), v, &LENGTH_MM);
    }
    ck.within(
        "/mechanism/plane_spacing_mm",
        m.plane_spacing_mm,
        &SPACING_MM,
    );
    if lengths_ok {
        check_grashof(ck, m);
        if m.rocker_joint_mm > m.rocker_mm {
            ck.cross(
                Rule::CouplerJointOnRocker,
                "/mechanism/rocker_joint_mm",
                format!(
                    "the coupler joint must lie on the rocker arm: rocker_joint_mm ({}) <= rocker_mm ({})",
                    m.rocker_joint_mm, m.rocker_mm
                ),
            );
        }
    }
    ck.within_all("/mechanism/orientation_deg", &m.orientation_deg, &ANGLE_DEG);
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
            branch: m.branch,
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
                ck.within_all(&format!("{at}/origin_mm"), &p.origin_mm, &COORDINATE_MM);
                ck.within(&format!("{at}/rotation_deg"), p.rotation_deg, &ANGLE_DEG);
                ck.within(&format!("{at}/phase_deg"), p.phase_deg, &ANGLE_DEG);
                let planes = match p.z_mm {
                    PlanesDto::Uniform(z) => {
                        ck.within(&format!("{at}/z_mm"), z, &COORDINATE_MM);
                        LinkPlanes::uniform(z * MM)
                    }
                    PlanesDto::PerLink(LinkPlanesDto {
                        crank,
                        coupler,
                        rocker,
                    }) => {
                        for (link, z) in
                            [("crank", crank), ("coupler", coupler), ("rocker", rocker)]
                        {
                            ck.within(&format!("{at}/z_mm/{link}"), z, &COORDINATE_MM);
                        }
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

pub(super) fn check_counterweights(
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
            if is_blank(&w.name) {
                ck.fail(
                    format!("{at}/name"),
                    "must not be empty or only spaces, tabs and line breaks",
                );
            } else if w.name.chars().count() > MAX_NAME_CHARS {
                ck.fail(
                    format!("{at}/name"),
                    format!("must be at most {MAX_NAME_CHARS} characters"),
                );
            } else if !seen.insert(w.name.as_str()) {
                ck.cross(Rule::UniqueNames, format!("{at}/name"), format!("duplicate counterweight name '{}'", w.name));
            }
            if w.mechanism != 1 && w.mechanism != 2 {
                ck.fail(
                    format!("{at}/mechanism"),
                    format!("unknown mechanism {}: must be 1 or 2", w.mechanism),
                );
            }
            let link = ck.choice(&format!("{at}/link"), &w.link, "link", &Link::ALL, Link::Crank);
            if ck.within(&format!("{at}/radius_mm"), w.radius_mm, &LENGTH_MM)
                && link == Link::Rocker
                && w.radius_mm > m.rocker_mm
            {
                ck.cross(
                    Rule::CounterweightOnRocker,
                    format!("{at}/radius_mm"),
                    format!(
                        "a counterweight on the rocker must sit on its arm: radius_mm ({}) <= rocker_mm ({})",
                        w.radius_mm, m.rocker_mm
                    ),
                );
            }
            ck.within(&format!("{at}/angle_deg"), w.angle_deg, &ANGLE_DEG);
            let bounds_finite = ck.within(&format!("{at}/min_kg"), w.min_kg, &COUNTERWEIGHT_KG)
                & ck.within(&format!("{at}/initial_kg"), w.initial_kg, &COUNTERWEIGHT_KG)
                & ck.within(&format!("{at}/max_kg"), w.max_kg, &COUNTERWEIGHT_KG);
            if bounds_finite {
                if w.min_kg < 0.0 {
                    ck.fail(format!("{at}/min_kg"), format!("must be >= 0, got {}", w.min_kg));
                }
                if w.initial_kg < w.min_kg {
                    ck.cross(
                        Rule::BoundsOrder,
                        format!("{at}/initial_kg"),
                        format!("bounds must satisfy min_kg <= initial_kg: {} < {}", w.initial_kg, w.min_kg),
                    );
                }
                if w.initial_kg > w.max_kg {
                    ck.cross(
                        Rule::BoundsOrder,
                        format!("{at}/initial_kg"),
                        format!("bounds must satisfy initial_kg <= max_kg: {} > {}", w.initial_kg, w.max_kg),
                    );
                }
                if w.min_kg > w.max_kg {
                    ck.cross(
                        Rule::BoundsOrder,
                        format!("{at}/max_kg"),
                        format!("bounds must satisfy min_kg <= max_kg: {} < {}", w.max_kg, w.min_kg),
                    );
                }
            }
            let mass = w.mass_kg.unwrap_or(w.initial_kg);
            if w.mass_kg.is_some() {
                ck.within(&format!("{at}/mass_kg"), mass, &COUNTERWEIGHT_KG);
            }
            let (s, c) = sin_cos_deg(w.angle_deg);
            let r = w.radius_mm * MM;
            let placement = check_placement(ck, &at, w, link, m);
            Counterweight {
                name: w.name.clone(),
                mechanism: (w.mechanism.clamp(1, 2) - 1) as usize,
                link,
                position: [r * c, r * s],
                min: w.min_kg,
                initial: w.initial_kg,
                max: w.max_kg,
                mass,
                placement,
            }
        })
        .collect()
}

/// `radius_min_mm`/`radius_max_mm` and `angle_min_deg`/`angle_max_deg`: each pair makes its
/// coordinate a design variable, starting from `radius_mm` or `angle_deg`.
fn check_placement(
    ck: &mut Checker,
    at: &str,
    w: &CounterweightDto,
    link: Link,
    m: &MechanismDto,
) -> CounterweightPlacement {
    let mut pair = |min: Option<f64>,
                    max: Option<f64>,
                    names: [&str; 3],
                    initial: f64,
                    range: &Range|
     -> Option<[f64; 2]> {
        let (lo, hi) = match (min, max) {
            (None, None) => return None,
            (Some(lo), Some(hi)) => (lo, hi),
            (given, _) => {
                let (missing, present) = if given.is_some() {
                    (names[1], names[0])
                } else {
                    (names[0], names[1])
                };
                ck.cross(
                    Rule::PlacementBoundsPaired,
                    format!("{at}/{missing}"),
                    format!("{present} is given: {missing} must be given with it"),
                );
                return None;
            }
        };
        let ok = ck.within(&format!("{at}/{}", names[0]), lo, range)
            & ck.within(&format!("{at}/{}", names[1]), hi, range);
        if !ok {
            return None;
        }
        let initial_name = names[2];
        if initial < lo {
            ck.cross(
                Rule::BoundsOrder,
                format!("{at}/{initial_name}"),
                format!(
                    "bounds must satisfy {} <= {initial_name}: {initial} < {lo}",
                    names[0]
                ),
            );
        }
        if initial > hi {
            ck.cross(
                Rule::BoundsOrder,
                format!("{at}/{initial_name}"),
                format!(
                    "bounds must satisfy {initial_name} <= {}: {initial} > {hi}",
                    names[1]
                ),
            );
        }
        if lo > hi {
            ck.cross(
                Rule::BoundsOrder,
                format!("{at}/{}", names[1]),
                format!(
                    "bounds must satisfy {} <= {}: {hi} < {lo}",
                    names[0], names[1]
                ),
            );
        }
        Some([lo, hi])
    };
    let radius = pair(
        w.radius_min_mm,
        w.radius_max_mm,
        ["radius_min_mm", "radius_max_mm", "radius_mm"],
        w.radius_mm,
        &SPACING_MM,
    );
    let angle = pair(
        w.angle_min_deg,
        w.angle_max_deg,
        ["angle_min_deg", "angle_max_deg", "angle_deg"],
        w.angle_deg,
        &PLACEMENT_ANGLE_DEG,
    );
    if let Some([_, hi]) = radius
        && link == Link::Rocker
        && hi > m.rocker_mm
    {
        ck.cross(
            Rule::CounterweightOnRocker,
            format!("{at}/radius_max_mm"),
            format!(
                "a counterweight on the rocker must sit on its arm: radius_max_mm ({hi}) <= rocker_mm ({})",
                m.rocker_mm
            ),
        );
    }
    if let Some([lo, hi]) = angle
        && hi - lo > 360.0
    {
        ck.cross(
            Rule::AngleSpan,
            format!("{at}/angle_max_deg"),
            format!(
                "the angle range must span at most 360 degrees: angle_max_deg - angle_min_deg = {}",
                hi - lo
            ),
        );
    }
    CounterweightPlacement {
        radius: w.radius_mm * MM,
        angle: w.angle_deg.to_radians(),
        radius_bounds: radius.map(|b| b.map(|v| v * MM)),
        angle_bounds: angle.map(|b| b.map(f64::to_radians)),
    }
}
