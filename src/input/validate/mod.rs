//! Wire → domain: every rule checked, all violations collected, units
//! converted to SI. Rules on one field are the ranges the JSON Schema states as well;
//! rules between fields carry a [`Rule`].

pub mod analysis;
mod balance;
pub mod design;
mod engine;
mod mechanism;

use super::error::{Checker, Rule, ValidationError};
use super::wire::JobDocument;
pub use crate::domain::Limits;
use crate::domain::{BalanceSettings, Job, JobKind, MountDesign, TradeoffSettings};

/// Every section of a document in SI. A kind takes the sections it runs on.
#[derive(Debug, Clone, PartialEq)]
pub struct Validated {
    pub kind: JobKind,
    pub job: Job,
    pub balance: BalanceSettings,
    /// `tradeoff` (defaults when absent).
    pub tradeoff: TradeoffSettings,
    /// `mounts_design`, when the document has one.
    pub mounts: Option<MountDesign>,
}

/// Checks every section of `doc` against the document's rules and the server's `limits`.
pub fn validate(doc: &JobDocument, limits: &Limits) -> Result<Validated, ValidationError> {
    let mut ck = Checker::default();
    let block = engine::check_engine(&mut ck, &doc.engine);
    let mechanism = mechanism::check_mechanism(&mut ck, &doc.mechanism);
    let counterweights =
        mechanism::check_counterweights(&mut ck, &doc.counterweights, &doc.mechanism, limits);
    let sample_rate = doc.sample_rate_hz;
    ck.within("/sample_rate_hz", sample_rate, &super::ranges::RATE_HZ);
    let vs = analysis::ramp(&mut ck, "/speeds/vs", &doc.speeds.vs);
    let cs = balance::check_cs(&mut ck, &doc.speeds.cs);
    let analysis = analysis::check_analysis(&mut ck, &doc.analysis, &doc.speeds, limits);
    if ck.is_clean() {
        let total = vs
            .sample_count(sample_rate)
            .saturating_add(cs.sample_count(sample_rate))
            .saturating_add(analysis.time_steps(sample_rate));
        if total > limits.max_samples {
            ck.cross(
                Rule::SampleCap,
                "/sample_rate_hz",
                format!(
                    "the evaluation profiles and time responses need {} samples at this rate; \
                     the cap is {} samples per job",
                    if total == usize::MAX {
                        "more than 10^19".to_string()
                    } else {
                        total.to_string()
                    },
                    limits.max_samples
                ),
            );
        }
        let response = analysis.response.as_ref().map(|r| r.profile);
        let profiles = [
            ("/speeds/vs", Some(vs)),
            ("/speeds/cs", Some(cs)),
            ("/analysis/response/profile", response),
        ];
        for (pointer, p) in profiles {
            if p.is_some_and(|p| p.sample_count(sample_rate) < 2) {
                ck.cross(
                    Rule::ProfileSamples,
                    pointer,
                    "the profile must span at least 2 samples at sample_rate_hz",
                );
            }
        }
    }
    if doc.max_points < 2 || doc.max_points > limits.max_points {
        ck.fail(
            "/max_points",
            format!(
                "must be in 2..={}, got {}",
                limits.max_points, doc.max_points
            ),
        );
    }
    if let Some(problem) = doc
        .name
        .as_deref()
        .and_then(super::ranges::job_name_problem)
    {
        ck.fail("/name", problem);
    }
    let balance = balance::check_balance(&mut ck, &doc.balance, limits);
    let tradeoff = balance::check_tradeoff(&mut ck, doc.tradeoff.as_ref());
    let mounts = design::check_design(&mut ck, doc, limits);
    if ck.is_clean()
        && analysis.needs_block()
        && let Err(e) = engine::check_block(&block)
    {
        ck.extend(e);
    }
    ck.finish(|| Validated {
        kind: doc.kind,
        job: Job {
            block,
            mechanism,
            counterweights,
            sample_rate,
            vs,
            cs,
            analysis,
            max_points: doc.max_points,
            traces: doc.traces,
            trace_extrema: doc.trace_extrema,
        },
        balance,
        tradeoff,
        mounts,
    })
}
