//! Errors: numerical failure is a value naming the stage and the step.

use std::fmt;

/// Where in the filter cycle a failure happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Building the filter from the initial estimate.
    Init,
    /// The time update.
    Predict,
    /// The measurement update.
    Update,
    /// The backward pass of a smoother ([`crate::rts`]).
    Smooth,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Init => "init",
            Self::Predict => "predict",
            Self::Update => "update",
            Self::Smooth => "smooth",
        })
    }
}

/// A numerical failure of a filter stage. The filter's estimate is left as
/// it was before the failing call.
#[derive(Clone, Debug, PartialEq)]
pub enum FilterError {
    /// A covariance (named by `what`) could not be factorised: it is not
    /// positive definite.
    NotPositiveDefinite {
        /// The stage.
        stage: Stage,
        /// The filter step (number of completed predictions).
        step: u64,
        /// Which matrix: `"state covariance"`, `"innovation covariance"`, …
        what: &'static str,
    },
    /// A value (named by `what`) is NaN or infinite.
    NonFinite {
        /// The stage.
        stage: Stage,
        /// The filter step.
        step: u64,
        /// Which value: `"measurement"`, `"propagated state"`, …
        what: &'static str,
    },
    /// The model lacks something this filter needs (e.g. an EKF Jacobian).
    Unsupported {
        /// The stage.
        stage: Stage,
        /// The filter step.
        step: u64,
        /// What is missing.
        what: &'static str,
    },
}

impl FilterError {
    /// The stage that failed.
    #[must_use]
    pub fn stage(&self) -> Stage {
        match self {
            Self::NotPositiveDefinite { stage, .. }
            | Self::NonFinite { stage, .. }
            | Self::Unsupported { stage, .. } => *stage,
        }
    }

    /// The step at which it failed.
    #[must_use]
    pub fn step(&self) -> u64 {
        match self {
            Self::NotPositiveDefinite { step, .. }
            | Self::NonFinite { step, .. }
            | Self::Unsupported { step, .. } => *step,
        }
    }
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositiveDefinite { stage, step, what } => {
                write!(
                    f,
                    "{stage} at step {step}: the {what} is not positive definite"
                )
            }
            Self::NonFinite { stage, step, what } => {
                write!(f, "{stage} at step {step}: the {what} is not finite")
            }
            Self::Unsupported { stage, step, what } => {
                write!(f, "{stage} at step {step}: {what}")
            }
        }
    }
}

impl std::error::Error for FilterError {}

/// Invalid sigma-point parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SchemeError {
    /// The scheme, e.g. `"scaled (Van der Merwe)"`.
    pub scheme: &'static str,
    /// What is wrong, naming the parameter.
    pub message: String,
}

impl fmt::Display for SchemeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} sigma points: {}", self.scheme, self.message)
    }
}

impl std::error::Error for SchemeError {}
