//! One evaluation profile of a job, precomputed once: the wrench decomposition, and its
//! RMS forms when an objective needs them. Every later question (RMS tables,
//! objectives, traces) reads from here.

use super::cache::{self, Forms};
use super::{Decomposition, RmsForms, RmsValues};
use crate::domain::{Job, PerProfile, SpeedProfile};
use std::sync::{Arc, OnceLock};

#[derive(Debug, Clone)]
pub struct ProfileEvaluation {
    pub profile: SpeedProfile,
    /// Shared with the other jobs of this process on the same engine and profile while
    /// the evaluation cache keeps it (see [`cache`]).
    pub decomposition: Arc<Decomposition>,
    /// The QR forms, built on first use: only a profile that is optimised over needs
    /// them, a table at a few masses is cheaper summed directly.
    forms: Arc<Forms>,
    /// Whether this job asked for the forms. [`ProfileEvaluation::rms`] reads them only
    /// then: an earlier job on the same engine may have built them, and a table must not
    /// depend on which jobs ran before (the two ways agree to rounding, not bit for bit).
    forms_used: OnceLock<()>,
}

impl ProfileEvaluation {
    pub fn new(job: &Job, profile: SpeedProfile) -> ProfileEvaluation {
        let (mechanism, counterweights, cog) =
            (&job.mechanism, &job.counterweights, &job.block.cog);
        let (decomposition, forms) = cache::get_or_compute(
            || Decomposition::key(mechanism, counterweights, cog, &profile, job.sample_rate),
            || Decomposition::compute(mechanism, counterweights, cog, &profile, job.sample_rate),
        );
        ProfileEvaluation {
            profile,
            decomposition,
            forms,
            forms_used: OnceLock::new(),
        }
    }

    /// The RMS forms of the decomposition, for objectives evaluated many times.
    pub fn forms(&self) -> &RmsForms {
        self.forms_used.get_or_init(|| ());
        self.forms
            .get_or_init(|| RmsForms::new(&self.decomposition))
    }

    /// RMS table without counterweights (μ = 0).
    pub fn unbalanced(&self) -> RmsValues {
        self.rms(&vec![0.0; self.decomposition.counterweights()])
    }

    /// RMS table at masses μ: from the QR forms in O(J²) when an objective has built
    /// them, else summed over the samples (the two agree to rounding).
    pub fn rms(&self, masses: &[f64]) -> RmsValues {
        match (self.forms_used.get(), self.forms.get()) {
            (Some(()), Some(forms)) => forms.table(masses),
            _ => self.decomposition.rms(masses),
        }
    }
}

/// The job's two evaluation profiles, precomputed.
pub type Evaluations = PerProfile<ProfileEvaluation>;

impl Evaluations {
    pub fn new(job: &Job) -> Evaluations {
        PerProfile {
            vs: ProfileEvaluation::new(job, job.vs),
            cs: ProfileEvaluation::new(job, job.cs),
        }
    }
}
