//! Runs a validated job to its result document.

use crate::evaluation::Evaluations;
use crate::model::Job;
use crate::report::{self, CounterweightMass, ProfileInfo, ResultDocument};

/// The `analyze` computation: the given counterweight masses on both profiles.
pub fn run(job: &Job) -> ResultDocument {
    let evals = Evaluations::new(job);
    let masses: Vec<f64> = job.counterweights.iter().map(|c| c.mass).collect();
    ResultDocument {
        kind: job.kind,
        counterweights: job
            .counterweights
            .iter()
            .map(|c| CounterweightMass {
                name: c.name.clone(),
                mass_kg: c.mass,
            })
            .collect(),
        profiles: evals.map(ProfileInfo::of),
        rms: evals.map(|e| report::rms_table(&e.unbalanced(), &e.rms(&masses))),
        traces: evals.map(|e| report::traces(e, &masses, job.max_points)),
    }
}
