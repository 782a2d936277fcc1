//! `kind: "balance"`: optimise the counterweight masses over one profile (and with
//! `compare` over the other too), then analyse the block with the optimised masses.

use super::{AcceptedJob, Failure, JobHandler};
use crate::domain::{JobKind, PerProfile, Profile};
use crate::input::{Rule, ValidationError};
use crate::mechanism::Evaluations;
use crate::pipeline::{self, Control, RunError};
use crate::report::trade::Trade;
use crate::report::{BalanceSection, Comparison, ResultDocument, VibrationSections};

pub struct Balance;

impl JobHandler for Balance {
    fn kind(&self) -> JobKind {
        JobKind::Balance
    }

    fn check(&self, job: &AcceptedJob) -> Result<(), ValidationError> {
        if job.validated.job.counterweights.is_empty() {
            let mut e = ValidationError::single(
                "/counterweights",
                "a balance job needs at least one counterweight",
            );
            e.violations[0].rule = Some(Rule::CounterweightsRequired);
            return Err(e);
        }
        Ok(())
    }

    fn run(&self, accepted: &AcceptedJob, control: &Control) -> Result<ResultDocument, Failure> {
        let job = &accepted.validated.job;
        let settings = &accepted.validated.balance;
        let evals = Evaluations::new(job);
        let optimise = |mode: Profile| {
            pipeline::optimise(job, settings, evals.get(mode), mode, control)
                .map_err(RunError::from)
        };
        let mode = settings.mode;
        let main = optimise(mode)?;
        let section =
            |o: &pipeline::Optimisation| BalanceSection::new(&job.counterweights, settings, o);
        let mut cs_masses = None;
        let comparison = if settings.compare {
            let other = optimise(mode.other())?;
            let (vs, cs) = match mode {
                Profile::Vs => (&main, &other),
                Profile::Cs => (&other, &main),
            };
            cs_masses = Some(cs.coefficients.clone());
            let both = PerProfile {
                vs: section(vs),
                cs: section(cs),
            };
            Some(Comparison::new(&evals, vs, cs, both))
        } else {
            None
        };
        if control.is_cancelled() {
            return Err(Failure::Cancelled);
        }
        let coefficients = &main.coefficients;
        let vibration =
            pipeline::analyse(job, coefficients, cs_masses.as_deref()).map_err(RunError::from)?;
        let engine =
            ResultDocument::engine_at(JobKind::Balance, job, &evals, main.masses(), coefficients);
        Ok(ResultDocument {
            balance: Some(section(&main)),
            comparison,
            trade: engine.rms.as_ref().map(Trade::per_profile),
            ..engine
        }
        .with_vibration(VibrationSections::new(&vibration, job, &accepted.document)))
    }
}
