//! `/mounts_design`: the design variables (every pointer, tie and bound) and the terms of
//! the objective, into SI.

use super::super::design::ranges::*;
use super::super::design::*;
use super::super::error::{Checker, Rule};
use super::super::ranges::*;
use super::super::wire::{EngineDto, JobDocument};
use super::Limits;
use crate::domain::*;
use crate::units::{MM, rpm_to_rad_s};

/// The field a pointer addresses, if it has the form of one (mount index unchecked).
pub fn parse_pointer(pointer: &str) -> Option<MountField> {
    let rest = pointer.strip_prefix("/engine/mounts/")?;
    let mut parts = rest.split('/');
    let (index, name, axis) = (parts.next()?, parts.next()?, parts.next()?);
    if parts.next().is_some() || (index.len() > 1 && index.starts_with('0')) {
        return None;
    }
    let mount = index
        .parse()
        .ok()
        .filter(|_| index.bytes().all(|b| b.is_ascii_digit()))?;
    let quantity = MountQuantity::ALL
        .into_iter()
        .find(|q| field_name(*q) == name)?;
    let axis = match axis {
        "0" => 0,
        "1" => 1,
        "2" => 2,
        _ => return None,
    };
    Some(MountField {
        mount,
        quantity,
        axis,
    })
}

/// The wire name of a mount field.
pub fn field_name(q: MountQuantity) -> &'static str {
    match q {
        MountQuantity::Position => "position_mm",
        MountQuantity::Stiffness => "stiffness_n_per_mm",
        MountQuantity::Damping => "damping_n_s_per_mm",
        MountQuantity::Orientation => "orientation_deg",
    }
}

/// The JSON pointer of a mount field.
pub fn pointer(f: MountField) -> String {
    format!(
        "/engine/mounts/{}/{}/{}",
        f.mount,
        field_name(f.quantity),
        f.axis
    )
}

/// The factor from the document's unit of a field to SI.
pub fn to_si(q: MountQuantity) -> f64 {
    match q {
        MountQuantity::Position => MM,
        MountQuantity::Stiffness | MountQuantity::Damping => 1.0 / MM,
        MountQuantity::Orientation => std::f64::consts::PI / 180.0,
    }
}

/// The admissible values of a field, in the document's unit.
fn field_range(q: MountQuantity) -> Range {
    match q {
        MountQuantity::Position => COORDINATE_MM,
        MountQuantity::Stiffness => STIFFNESS_N_PER_MM,
        MountQuantity::Damping => DAMPING_N_S_PER_MM,
        MountQuantity::Orientation => ANGLE_DEG,
    }
}

/// The document's value of a field (the variable's initial value), in its unit.
pub fn document_value(engine: &EngineDto, f: MountField) -> f64 {
    let m = &engine.mounts[f.mount];
    match f.quantity {
        MountQuantity::Position => m.position_mm[f.axis],
        MountQuantity::Stiffness => m.stiffness_n_per_mm[f.axis],
        MountQuantity::Damping => m.damping_n_s_per_mm[f.axis],
        MountQuantity::Orientation => m.orientation_deg[f.axis],
    }
}

/// A pointer that addresses an existing mount's listed field, or a violation.
fn field(ck: &mut Checker, at: &str, p: &str, mounts: usize) -> Option<MountField> {
    match parse_pointer(p) {
        Some(f) if f.mount < mounts => Some(f),
        Some(f) => {
            ck.cross(
                Rule::DesignPointer,
                at,
                format!(
                    "'{p}' addresses mount {} but the engine has {mounts} (indices 0..{mounts})",
                    f.mount
                ),
            );
            None
        }
        None => {
            ck.cross(
                Rule::DesignPointer,
                at,
                format!(
                    "'{p}' is not /engine/mounts/{{i}}/{{position_mm|stiffness_n_per_mm|\
                     damping_n_s_per_mm|orientation_deg}}/{{0|1|2}}"
                ),
            );
            None
        }
    }
}

/// Checks `doc.mounts_design`; None when absent.
pub(crate) fn check_design(
    ck: &mut Checker,
    doc: &JobDocument,
    limits: &Limits,
) -> Option<MountDesign> {
    let d = doc.mounts_design.as_ref()?;
    let at = "/mounts_design";
    let mounts = doc.engine.mounts.len();
    if d.variables.is_empty() || d.variables.len() > MAX_VARIABLES {
        ck.fail(
            format!("{at}/variables"),
            format!(
                "must hold 1..={MAX_VARIABLES} variables, got {}",
                d.variables.len()
            ),
        );
    }
    // Every field addressed, by where: (variable, None) for its own, (variable, Some(tie)).
    let mut seen: Vec<(MountField, usize, Option<usize>)> = Vec::new();
    let mut variables = Vec::with_capacity(d.variables.len());
    let own: Vec<Option<MountField>> = d
        .variables
        .iter()
        .enumerate()
        .map(|(i, v)| {
            field(
                ck,
                &format!("{at}/variables/{i}/pointer"),
                &v.pointer,
                mounts,
            )
        })
        .collect();
    for (i, v) in d.variables.iter().enumerate() {
        let vat = format!("{at}/variables/{i}");
        let Some(f) = own[i] else { continue };
        if let Some(&(_, j, t)) = seen.iter().find(|(g, ..)| *g == f) {
            duplicate(ck, &format!("{vat}/pointer"), &v.pointer, j, t);
        }
        seen.push((f, i, None));
        let range = field_range(f.quantity);
        let min_ok = within_field(ck, &format!("{vat}/min"), v.min, &range);
        let max_ok = within_field(ck, &format!("{vat}/max"), v.max, &range);
        let initial = document_value(&doc.engine, f);
        if min_ok && max_ok && !(v.min <= initial && initial <= v.max) {
            ck.cross(
                Rule::BoundsOrder,
                vat.clone(),
                format!(
                    "min <= initial <= max is violated: {} <= {} <= {} (the initial value \
                     is the document's {})",
                    number(v.min),
                    number(initial),
                    number(v.max),
                    v.pointer
                ),
            );
        }
        let mut ties = Vec::with_capacity(v.tied.len());
        for (t, tie) in v.tied.iter().enumerate() {
            let tat = format!("{vat}/tied/{t}");
            ck.within(&format!("{tat}/scale"), tie.scale, &TIE_SCALE);
            let Some(g) = field(ck, &format!("{tat}/pointer"), &tie.pointer, mounts) else {
                continue;
            };
            if g == f {
                ck.cross(
                    Rule::TieToSelf,
                    format!("{tat}/pointer"),
                    format!("'{}' ties the variable to itself", tie.pointer),
                );
                continue;
            }
            if let Some(j) = own.iter().position(|o| *o == Some(g)) {
                if reaches(&own, d, j, i) {
                    ck.cross(
                        Rule::TieCycle,
                        format!("{tat}/pointer"),
                        format!(
                            "'{}' is variable {j}, whose ties lead back to variable {i}: \
                             the ties form a cycle",
                            tie.pointer
                        ),
                    );
                } else {
                    duplicate(ck, &format!("{tat}/pointer"), &tie.pointer, j, None);
                }
                continue;
            }
            if let Some(&(_, j, u)) = seen.iter().find(|(h, ..)| *h == g) {
                duplicate(ck, &format!("{tat}/pointer"), &tie.pointer, j, u);
                continue;
            }
            seen.push((g, i, Some(t)));
            if g.quantity != f.quantity {
                ck.cross(
                    Rule::TieUnits,
                    format!("{tat}/pointer"),
                    format!(
                        "'{}' is a {} field, the variable a {} field: a tie joins fields \
                         of one kind and unit",
                        tie.pointer,
                        field_name(g.quantity),
                        field_name(f.quantity)
                    ),
                );
                continue;
            }
            if min_ok && max_ok && TIE_SCALE.contains(tie.scale) {
                let (a, b) = (v.min * tie.scale, v.max * tie.scale);
                if !(range.contains(a) && range.contains(b)) {
                    ck.cross(
                        Rule::DesignRange,
                        format!("{tat}/scale"),
                        format!(
                            "the tied field would range over [{}, {}]: it {}",
                            number(a.min(b)),
                            number(a.max(b)),
                            range.rule()
                        ),
                    );
                }
            }
            ties.push(Tie {
                field: g,
                scale: tie.scale,
            });
        }
        let si = to_si(f.quantity);
        variables.push(DesignVariable {
            field: f,
            min: v.min * si,
            initial: initial * si,
            max: v.max * si,
            ties,
        });
    }
    let terms = check_terms(ck, doc, &d.objective);
    let cs_rpm = doc.speeds.cs.rpm;
    let rpm = d
        .objective
        .transmitted_force
        .as_ref()
        .and_then(|t| t.rpm)
        .unwrap_or(cs_rpm);
    let rpm_at = if d
        .objective
        .transmitted_force
        .as_ref()
        .is_some_and(|t| t.rpm.is_some())
    {
        format!("{at}/objective/transmitted_force/rpm")
    } else {
        "/speeds/cs/rpm".to_string()
    };
    if TURNING_RPM.contains(rpm) && RATE_HZ.contains(doc.sample_rate_hz) {
        let samples = revolution_samples(rpm, doc.sample_rate_hz);
        if samples > limits.max_samples as f64 {
            ck.cross(
                Rule::SampleCap,
                rpm_at,
                format!(
                    "one revolution at {} rpm takes {} samples at sample_rate_hz; the cap \
                     is {} samples per job",
                    number(rpm),
                    number(samples),
                    limits.max_samples
                ),
            );
        }
    }
    let budget = check_budget(ck, d, limits);
    let gravity = d
        .objective
        .static_deflection
        .as_ref()
        .map_or(DEFAULT_GRAVITY, |s| s.gravity_m_s2);
    Some(MountDesign {
        variables,
        terms,
        solver: d.solver,
        budget,
        report_omega: rpm_to_rad_s(rpm),
        report_gravity: gravity,
        orientations: doc
            .engine
            .mounts
            .iter()
            .map(|m| m.orientation_deg.map(f64::to_radians))
            .collect(),
    })
}

/// A bound within its field's range: a rule between the bound and the pointer.
fn within_field(ck: &mut Checker, at: &str, value: f64, range: &Range) -> bool {
    if range.contains(value) {
        return true;
    }
    ck.cross(
        Rule::DesignRange,
        at,
        format!("{} for this field, got {}", range.rule(), number(value)),
    );
    false
}

/// Samples of one crank revolution at `rpm`: round(60/rpm · fs), at least 8.
pub fn revolution_samples(rpm: f64, sample_rate_hz: f64) -> f64 {
    (60.0 / rpm * sample_rate_hz).round().max(8.0)
}

fn duplicate(ck: &mut Checker, at: &str, p: &str, variable: usize, tie: Option<usize>) {
    let first = match tie {
        None => format!("variable {variable}"),
        Some(t) => format!("tie {t} of variable {variable}"),
    };
    ck.cross(
        Rule::DuplicatePointer,
        at,
        format!("'{p}' is already set by {first}: a field takes one value"),
    );
}

/// Whether following ties from variable `from` reaches variable `to`.
fn reaches(own: &[Option<MountField>], d: &MountsDesignDto, from: usize, to: usize) -> bool {
    let mut stack = vec![from];
    let mut visited = vec![false; own.len()];
    while let Some(i) = stack.pop() {
        if i == to {
            return true;
        }
        if std::mem::replace(&mut visited[i], true) {
            continue;
        }
        for tie in &d.variables[i].tied {
            let g = parse_pointer(&tie.pointer);
            if let Some(j) = own.iter().position(|o| o.is_some() && *o == g) {
                stack.push(j);
            }
        }
    }
    false
}

fn check_budget(ck: &mut Checker, d: &MountsDesignDto, limits: &Limits) -> SolverBudget {
    let at = "/mounts_design";
    let max_iters = d.max_iters.unwrap_or(SolverBudget::default_iters(d.solver));
    if max_iters == 0 || max_iters > limits.max_iters {
        ck.fail(
            format!("{at}/max_iters"),
            format!(
                "must be in 1..={} (the iteration cap), got {max_iters}",
                limits.max_iters
            ),
        );
    }
    let tolerance = d.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    ck.within(&format!("{at}/tolerance"), tolerance, &TOLERANCE);
    let swarm_size = d.swarm_size.unwrap_or(DEFAULT_SWARM_SIZE);
    if !(2..=limits.max_swarm).contains(&swarm_size) {
        ck.fail(
            format!("{at}/swarm_size"),
            format!(
                "must be in 2..={} (the swarm cap), got {swarm_size}",
                limits.max_swarm
            ),
        );
    }
    if !SEED.contains(d.seed as f64) {
        ck.fail(
            format!("{at}/seed"),
            format!(
                "{} (exact in every JSON client), got {}",
                SEED.rule(),
                d.seed
            ),
        );
    }
    let max_evaluations = d.max_evaluations.unwrap_or(limits.max_evaluations);
    if max_evaluations == 0 || max_evaluations > limits.max_evaluations {
        ck.fail(
            format!("{at}/max_evaluations"),
            format!(
                "must be in 1..={} (the evaluation cap), got {max_evaluations}",
                limits.max_evaluations
            ),
        );
    }
    SolverBudget {
        max_iters,
        tolerance,
        swarm_size,
        seed: d.seed,
        polish: d.polish,
        max_evaluations,
    }
}

fn check_terms(ck: &mut Checker, doc: &JobDocument, o: &DesignObjectiveDto) -> DesignTerms {
    let at = "/mounts_design/objective";
    let mut weights = Vec::new();
    let mut weight = |ck: &mut Checker, name: &str, w: f64| {
        let ok = ck.within(&format!("{at}/{name}/weight"), w, &WEIGHT);
        weights.push(if ok { w } else { 1.0 });
        w
    };
    let mut terms = DesignTerms::default();
    if let Some(d) = &o.decoupling {
        let w = weight(ck, "decoupling", d.weight);
        let targets = d
            .targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let tat = format!("{at}/decoupling/targets/{i}");
                let dof = ck.choice(&format!("{tat}/dof"), &t.dof, "dof", &Dof::ALL, Dof::X);
                ck.within(
                    &format!("{tat}/min_energy_pct"),
                    t.min_energy_pct,
                    &ENERGY_PCT,
                );
                DecouplingTarget {
                    dof,
                    min_energy_pct: t.min_energy_pct,
                }
            })
            .collect::<Vec<_>>();
        if targets.is_empty() || targets.len() > 6 {
            ck.fail(
                format!("{at}/decoupling/targets"),
                "must hold 1..=6 targets",
            );
        }
        terms.decoupling = Some((w, targets));
    }
    if let Some(f) = &o.frequency_windows {
        let w = weight(ck, "frequency_windows", f.weight);
        if f.windows.is_empty() || f.windows.len() > 64 {
            ck.fail(
                format!("{at}/frequency_windows/windows"),
                "must hold 1..=64 windows",
            );
        }
        let windows = f
            .windows
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let wat = format!("{at}/frequency_windows/windows/{i}");
                let lo = ck.within(&format!("{wat}/min_hz"), x.min_hz, &FREQUENCY_HZ);
                let hi = ck.within(&format!("{wat}/max_hz"), x.max_hz, &FREQUENCY_HZ);
                if lo && hi && x.max_hz <= x.min_hz {
                    ck.cross(
                        Rule::IntervalOrder,
                        wat.clone(),
                        format!(
                            "max_hz must be > min_hz, got [{}, {}]",
                            number(x.min_hz),
                            number(x.max_hz)
                        ),
                    );
                }
                let target = match (&x.dof, x.mode) {
                    (Some(dof), None) => WindowTarget::Dof(ck.choice(
                        &format!("{wat}/dof"),
                        dof,
                        "dof",
                        &Dof::ALL,
                        Dof::X,
                    )),
                    (None, Some(mode)) => {
                        if !(1..=6).contains(&mode) {
                            ck.fail(
                                format!("{wat}/mode"),
                                format!("must be in 1..=6, got {mode}"),
                            );
                        }
                        WindowTarget::Mode(mode.clamp(1, 6))
                    }
                    _ => {
                        ck.cross(
                            Rule::WindowTarget,
                            wat.clone(),
                            "a window names its mode by exactly one of dof and mode",
                        );
                        WindowTarget::Mode(1)
                    }
                };
                FrequencyWindow {
                    target,
                    min_hz: x.min_hz,
                    max_hz: x.max_hz,
                }
            })
            .collect();
        terms.frequency_windows = Some((w, windows));
    }
    if let Some(m) = &o.order_margin {
        let w = weight(ck, "order_margin", m.weight);
        let mat = format!("{at}/order_margin");
        if m.orders.is_empty() || m.orders.len() > MAX_ORDERS {
            ck.fail(
                format!("{mat}/orders"),
                format!("must hold 1..={MAX_ORDERS} orders"),
            );
        }
        for (i, &k) in m.orders.iter().enumerate() {
            if !(1..=super::analysis::MAX_ORDER).contains(&k) {
                ck.fail(
                    format!("{mat}/orders/{i}"),
                    format!("must be in 1..={}, got {k}", super::analysis::MAX_ORDER),
                );
            }
        }
        let range_ok = ck.within_all(&format!("{mat}/rpm_range"), &m.rpm_range, &SPEED_RPM);
        if range_ok && m.rpm_range[1] <= m.rpm_range[0] {
            ck.cross(
                Rule::IntervalOrder,
                format!("{mat}/rpm_range"),
                format!(
                    "rpm_range[1] must be > rpm_range[0], got [{}, {}]",
                    number(m.rpm_range[0]),
                    number(m.rpm_range[1])
                ),
            );
        }
        ck.within(&format!("{mat}/margin_pct"), m.margin_pct, &MARGIN_PCT);
        terms.order_margin = Some((
            w,
            OrderMargin {
                orders: m.orders.clone(),
                speed_range: (rpm_to_rad_s(m.rpm_range[0]), rpm_to_rad_s(m.rpm_range[1])),
                margin: m.margin_pct / 100.0,
            },
        ));
    }
    if let Some(t) = &o.transmitted_force {
        let w = weight(ck, "transmitted_force", t.weight);
        let rpm = t.rpm.unwrap_or(doc.speeds.cs.rpm);
        if let Some(r) = t.rpm {
            ck.within(&format!("{at}/transmitted_force/rpm"), r, &TURNING_RPM);
        }
        terms.transmitted_force = Some((
            w,
            TransmittedForce {
                omega: rpm_to_rad_s(rpm),
            },
        ));
    }
    if let Some(m) = &o.match_frequencies {
        let w = weight(ck, "match", m.weight);
        let ok = ck.within_all(
            &format!("{at}/match/frequencies_hz"),
            &m.frequencies_hz,
            &FREQUENCY_HZ,
        );
        if ok && m.frequencies_hz.windows(2).any(|p| p[1] < p[0]) {
            ck.cross(
                Rule::Ascending,
                format!("{at}/match/frequencies_hz"),
                "the measured frequencies must be in ascending order, as the modes are",
            );
        }
        terms.match_frequencies = Some((w, m.frequencies_hz));
    }
    if let Some(s) = &o.static_deflection {
        let w = weight(ck, "static_deflection", s.weight);
        ck.within(
            &format!("{at}/static_deflection/max_mm"),
            s.max_mm,
            &LENGTH_MM,
        );
        ck.within_all(
            &format!("{at}/static_deflection/gravity_m_s2"),
            &s.gravity_m_s2,
            &GRAVITY_M_S2,
        );
        terms.static_deflection = Some((
            w,
            StaticDeflection {
                max: s.max_mm * MM,
                gravity: s.gravity_m_s2,
            },
        ));
    }
    if weights.is_empty() {
        ck.cross(
            Rule::TermsRequired,
            at,
            "the objective needs at least one term (decoupling, frequency_windows, \
             order_margin, transmitted_force, match, static_deflection)",
        );
    } else if weights.iter().sum::<f64>() <= 0.0 {
        ck.cross(
            Rule::WeightsNotBothZero,
            at,
            "the terms' weights must not all be zero: the objective would be constant",
        );
    }
    terms
}
