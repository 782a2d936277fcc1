//! `kind: "analyze"`: the shaking wrench and the vibration analyses with the given
//! counterweight masses (`counterweights[].mass_kg`).

use super::{AcceptedJob, Failure, JobHandler};
use crate::domain::JobKind;
use crate::input::ValidationError;
use crate::mechanism::Evaluations;
use crate::pipeline::{self, Control, RunError};
use crate::report::{ResultDocument, VibrationSections};

pub struct Analyze;

impl JobHandler for Analyze {
    fn kind(&self) -> JobKind {
        JobKind::Analyze
    }

    fn check(&self, _job: &AcceptedJob) -> Result<(), ValidationError> {
        Ok(())
    }

    fn run(&self, accepted: &AcceptedJob, control: &Control) -> Result<ResultDocument, Failure> {
        let job = &accepted.validated.job;
        let evals = Evaluations::new(job);
        let masses = job.given_masses();
        if control.is_cancelled() {
            return Err(Failure::Cancelled);
        }
        let vibration = pipeline::analyse(job, &masses, None).map_err(RunError::from)?;
        Ok(
            ResultDocument::engine(JobKind::Analyze, job, &evals, &masses)
                .with_vibration(VibrationSections::new(&vibration, job, &accepted.document)),
        )
    }
}
