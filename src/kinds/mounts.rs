//! `kind: "mounts"`: design or identify the mounts (`mounts_design`), then analyse the
//! block on the optimised mounts with the counterweights at their `mass_kg`.

use super::{AcceptedJob, Failure, JobHandler};
use crate::domain::JobKind;
use crate::input::{Rule, ValidationError};
use crate::mechanism::Evaluations;
use crate::pipeline::{self, Control};
use crate::report::{MountsSection, ResultDocument, VibrationSections};

pub struct Mounts;

impl JobHandler for Mounts {
    fn kind(&self) -> JobKind {
        JobKind::Mounts
    }

    fn check(&self, job: &AcceptedJob) -> Result<(), ValidationError> {
        let Some(design) = &job.validated.mounts else {
            let mut e = ValidationError::single(
                "/mounts_design",
                "a mounts job needs a mounts_design section (its variables and objective)",
            );
            e.violations[0].rule = Some(Rule::MountsDesignRequired);
            return Err(e);
        };
        // The optimisation starts from the initial design (ties applied): it must hold
        // the block, or no term is defined there.
        let space = pipeline::mounts::design_space(&job.validated.job, design);
        if let Err(why) = crate::vibration::System::assemble(&space.block(&space.initial())) {
            let mut e = ValidationError::single(
                "/engine/mounts",
                format!("the initial design (ties applied) does not hold the block: {why}"),
            );
            e.violations[0].rule = Some(Rule::MountsHoldBlock);
            return Err(e);
        }
        Ok(())
    }

    /// One optimisation over the design's variables (ties add none).
    fn estimated_evaluations(&self, job: &AcceptedJob) -> u64 {
        job.validated.mounts.as_ref().map_or(0, |d| {
            super::estimate::solver_evaluations(d.solver, &d.budget, d.variables.len() as u64)
        })
    }

    fn run(&self, accepted: &AcceptedJob, control: &Control) -> Result<ResultDocument, Failure> {
        let job = &accepted.validated.job;
        let design = accepted
            .validated
            .mounts
            .as_ref()
            .ok_or_else(|| Failure::Failed {
                code: crate::domain::ErrorCode::Invalid,
                message: "a mounts job needs a mounts_design section".into(),
            })?;
        let outcome = pipeline::design_mounts(job, design, control).map_err(Failure::from)?;
        if control.is_cancelled() {
            return Err(Failure::Cancelled);
        }
        let masses = job.given_masses();
        let evals = Evaluations::new(job);
        let section = MountsSection::new(&outcome, design, &accepted.document);
        Ok(ResultDocument {
            mounts: Some(section),
            ..ResultDocument::engine(JobKind::Mounts, job, &evals, &masses)
        }
        .with_vibration(VibrationSections::new(
            &outcome.vibration,
            &outcome.optimized_job,
            &accepted.document,
        )))
    }
}
