//! `kind: "tradeoff"`: the force–moment front of the counterweight designs over one
//! profile (`tradeoff.mode`), instead of one weighted optimum.

use super::{AcceptedJob, Failure, JobHandler};
use crate::domain::JobKind;
use crate::input::{Rule, ValidationError};
use crate::mechanism::ProfileEvaluation;
use crate::pipeline::{self, Control, RunError};
use crate::report::ResultDocument;
use crate::report::tradeoff::TradeoffSection;

pub struct Tradeoff;

impl JobHandler for Tradeoff {
    fn kind(&self) -> JobKind {
        JobKind::Tradeoff
    }

    fn check(&self, job: &AcceptedJob) -> Result<(), ValidationError> {
        if job.validated.job.counterweights.is_empty() {
            let mut e = ValidationError::single(
                "/counterweights",
                "a tradeoff job needs at least one counterweight",
            );
            e.violations[0].rule = Some(Rule::CounterweightsRequired);
            return Err(e);
        }
        Ok(())
    }

    fn run(&self, accepted: &AcceptedJob, control: &Control) -> Result<ResultDocument, Failure> {
        let job = &accepted.validated.job;
        let settings = &accepted.validated.tradeoff;
        let eval = ProfileEvaluation::new(job, job.profile(settings.mode));
        let _span = tracing::info_span!(
            "tradeoff",
            mode = settings.mode.as_str(),
            points = settings.points
        )
        .entered();
        let outcome = pipeline::tradeoff::tradeoff(
            job,
            &eval,
            settings,
            &accepted.validated.balance,
            control,
        )
        .map_err(RunError::from)?;
        tracing::info!(
            points = outcome.points.len(),
            certified = outcome.points.iter().filter(|p| p.certified).count(),
            "front traced"
        );
        Ok(ResultDocument {
            tradeoff: Some(TradeoffSection::new(&outcome, &job.counterweights)),
            ..ResultDocument::empty(JobKind::Tradeoff)
        })
    }
}
