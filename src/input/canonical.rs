//! The canonical job document: the merged document with every default written out, so
//! that it states exactly what runs. The service stores it at submit and the worker only
//! deserialises it; `GET /v1/jobs/{id}/document` returns it, and posting it again runs
//! the same job.
//!
//! Defaults are filled in from the document's own values, never from numbers converted
//! to SI and back (a millimetre value through metres need not return to the same bits):
//! the one default that would need that, the FRF's driving point (the crank bearing of
//! mechanism 1), stays absent and keeps its meaning.

use super::validate::Validated;
use super::wire::*;

/// `doc` (merged, valid) with every default resolved as `validated` resolved it.
pub fn canonical(doc: &JobDocument, validated: &Validated) -> JobDocument {
    let mut out = doc.clone();
    let budget = &validated.balance.budget;
    out.balance.max_iters = Some(budget.max_iters);
    out.balance.tolerance = Some(budget.tolerance);
    out.balance.swarm_size = Some(budget.swarm_size);
    out.balance.max_evaluations = Some(budget.max_evaluations);
    for (wire, domain) in out
        .counterweights
        .iter_mut()
        .zip(&validated.job.counterweights)
    {
        wire.mass_kg = Some(domain.mass);
    }
    if validated.kind == crate::domain::JobKind::Tradeoff {
        out.tradeoff.get_or_insert_with(TradeoffDto::default);
    }
    if let (Some(d), Some(m)) = (out.mounts_design.as_mut(), validated.mounts.as_ref()) {
        d.resolve_defaults(&m.budget, doc.speeds.cs.rpm);
    }
    out.analysis = match doc.analysis.settings() {
        None => Toggle::Switch(false),
        Some(a) => Toggle::With(AnalysisDto {
            modal: Toggle::Switch(a.modal.settings().is_some()),
            frf: resolved(&a.frf, |f| f),
            critical_speeds: resolved(&a.critical_speeds, |mut c| {
                let vs = &doc.speeds.vs;
                c.rpm_range
                    .get_or_insert([vs.from_rpm.min(vs.to_rpm), vs.from_rpm.max(vs.to_rpm)]);
                c
            }),
            response: resolved(&a.response, |r| r),
            verification: resolved(&a.verification, |mut v| {
                let rpm = *v.rpm.get_or_insert(doc.speeds.cs.rpm);
                v.window_s.get_or_insert(600.0 / rpm);
                v
            }),
        }),
    };
    out
}

/// An analysis switched on, as an object with its defaults filled in by `fill`.
fn resolved<T: Default + Clone>(t: &Toggle<T>, fill: impl FnOnce(T) -> T) -> Toggle<T> {
    match t.settings() {
        None => Toggle::Switch(false),
        Some(settings) => Toggle::With(fill(settings)),
    }
}
