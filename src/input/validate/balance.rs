//! `/speeds/cs` and `/balance`: the constant-speed profile and the optimisation settings.

use super::super::error::{Checker, Rule};
use super::super::ranges::*;
use super::super::wire::*;
use super::Limits;
use crate::domain::*;
use crate::units::rpm_to_rad_s;

pub(super) fn check_cs(ck: &mut Checker, v: &CsDto) -> SpeedProfile {
    let ok = ck.within("/speeds/cs/rpm", v.rpm, &TURNING_RPM)
        & ck.within("/speeds/cs/revolutions", v.revolutions, &REVOLUTIONS);
    SpeedProfile::Constant {
        omega: rpm_to_rad_s(v.rpm),
        duration: if ok {
            v.revolutions * 60.0 / v.rpm
        } else {
            0.0
        },
    }
}

pub(super) fn check_balance(ck: &mut Checker, b: &BalanceDto, limits: &Limits) -> BalanceSettings {
    let o = &b.objective;
    let weights_ok = ck.within("/balance/objective/force_weight", o.force_weight, &WEIGHT)
        & ck.within("/balance/objective/moment_weight", o.moment_weight, &WEIGHT);
    if weights_ok && o.force_weight + o.moment_weight <= 0.0 {
        ck.cross(
            Rule::WeightsNotBothZero,
            "/balance/objective",
            "force_weight + moment_weight must be > 0: with both zero the objective is constant",
        );
    }
    let max_iters = b.max_iters.unwrap_or(SolverBudget::default_iters(b.solver));
    if max_iters == 0 || max_iters > limits.max_iters {
        ck.fail(
            "/balance/max_iters",
            format!(
                "must be in 1..={} (the iteration cap), got {max_iters}",
                limits.max_iters
            ),
        );
    }
    let max_evaluations = b.max_evaluations.unwrap_or(limits.max_evaluations);
    if max_evaluations == 0 || max_evaluations > limits.max_evaluations {
        ck.fail(
            "/balance/max_evaluations",
            format!(
                "must be in 1..={} (the evaluation cap), got {max_evaluations}",
                limits.max_evaluations
            ),
        );
    }
    let tolerance = b.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    ck.within("/balance/tolerance", tolerance, &TOLERANCE);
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
    if !SEED.contains(b.seed as f64) {
        ck.fail(
            "/balance/seed",
            format!(
                "{} (exact in every JSON client), got {}",
                SEED.rule(),
                b.seed
            ),
        );
    }
    BalanceSettings {
        mode: b.mode,
        solver: b.solver,
        objective: ObjectiveSettings {
            metric: o.metric,
            normalize: o.normalize,
            force_weight: o.force_weight,
            moment_weight: o.moment_weight,
        },
        compare: b.compare,
        budget: SolverBudget {
            max_iters,
            tolerance,
            swarm_size,
            seed: b.seed,
            polish: b.polish,
            max_evaluations,
        },
    }
}

pub(super) fn check_tradeoff(ck: &mut Checker, t: Option<&TradeoffDto>) -> TradeoffSettings {
    let t = t.cloned().unwrap_or_default();
    if !(MIN_TRADEOFF_POINTS..=MAX_TRADEOFF_POINTS).contains(&t.points) {
        ck.fail(
            "/tradeoff/points",
            format!(
                "must be in {MIN_TRADEOFF_POINTS}..={MAX_TRADEOFF_POINTS}, got {}",
                t.points
            ),
        );
    }
    TradeoffSettings {
        mode: t.mode,
        metric: t.metric,
        points: t.points,
    }
}
