//! One evaluation profile of a job, precomputed once: the wrench decomposition, and its
//! RMS forms when an objective needs them. Every later question (RMS tables,
//! objectives, traces) reads from here.

use super::{Decomposition, RmsForms, RmsValues};
use crate::domain::{Job, PerProfile, SpeedProfile};
use std::sync::OnceLock;

#[derive(Debug, Clone)]
pub struct ProfileEvaluation {
    pub profile: SpeedProfile,
    pub decomposition: Decomposition,
    /// The QR forms, built on first use: only a profile that is optimised over needs
    /// them, a table at a few masses is cheaper summed directly.
    forms: OnceLock<RmsForms>,
}

impl ProfileEvaluation {
    pub fn new(job: &Job, profile: SpeedProfile) -> ProfileEvaluation {
        let decomposition = Decomposition::compute(
            &job.mechanism,
            &job.counterweights,
            &job.block.cog,
            &profile,
            job.sample_rate,
        );
        ProfileEvaluation {
            profile,
            decomposition,
            forms: OnceLock::new(),
        }
    }

    /// The RMS forms of the decomposition, for objectives evaluated many times.
    pub fn forms(&self) -> &RmsForms {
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
        match self.forms.get() {
            Some(forms) => forms.table(masses),
            None => self.decomposition.rms(masses),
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
