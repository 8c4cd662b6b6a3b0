//! The paper's filters behind one entry point: [`PaperFilter`] describes a
//! configuration, [`PaperFilter::batch`] builds a [`PaperBatch`] of any
//! number of independent realisations ("lanes"), and every caller — the
//! Monte Carlo runner, `navigate` over a log — steps it the same way.
//!
//! Which code runs is decided here and only here:
//!
//! - the **structured SIMD filter** ([`FastUkf`]: the UKF of the algorithm
//!   restructured exactly, 8 realisations per register, the widest
//!   instruction set of the CPU) where [`PaperFilter::structured`] says it
//!   applies: `kind = Ukf`, the paper integrator, a symmetric sigma set,
//!   [`Implementation::Auto`];
//! - otherwise the **reference filters** of `sins-ukf` ([`sins_ukf::Ukf`],
//!   [`sins_ukf::SquareRootUkf`], [`sins_ukf::Ekf`] through
//!   [`sins_ukf::Filter`]) on the reference models, one per lane;
//! - or **plain strapdown** (`FilterKind::None`): the integrator over the
//!   samples, the sample at `t_k` driving the step `k → k+1`.
//!
//! Lanes never mix: a lane's numbers do not depend on which other lanes
//! share its batch, how many there are, or which instruction set runs.

mod chunks;
mod fast;
mod isa;
mod kernel;
mod lanes;
mod reference;

use std::fmt;

use nalgebra::Matrix6;
use sins_ukf::{
    Cov, Ekf, FilterError, Options, Scheme, SchemeError, SigmaScheme, SquareRootUkf, Ukf,
};

pub use fast::{FastUkf, Status};
pub use isa::Isa;
pub use lanes::Lanes;

use self::chunks::FastBatch;
use self::reference::{ReferenceBatch, StrapdownBatch};
use super::initial::{InitialSettings, LaneStart};
use super::layout::{StateSize, normalise_quaternion};
use super::measurement::ImuMeasurement;
use super::process::StrapdownProcess;
use crate::mechanization::{Integrator, NavState};

/// Realisations per register of the structured filter (8 on every
/// instruction set: measured fastest, `benches/paper_step.rs`).
pub const FAST_LANES: usize = 8;

/// Which filter runs the paper's models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilterKind {
    /// Unscented Kalman filter (the paper's).
    Ukf,
    /// Square-root UKF.
    SquareRootUkf,
    /// Extended Kalman filter.
    Ekf,
    /// No filter: plain strapdown integration of the IMU samples.
    None,
}

impl FilterKind {
    /// The name in scenario files and `summary.json`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Ukf => "ukf",
            Self::SquareRootUkf => "srukf",
            Self::Ekf => "ekf",
            Self::None => "none",
        }
    }
}

/// Which code may run a UKF configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Implementation {
    /// The structured SIMD filter where it applies, the reference elsewhere.
    #[default]
    Auto,
    /// Always the reference filter (the algorithm as written).
    Reference,
}

/// Why the structured filter does not run a configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unsupported(pub &'static str);

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

impl std::error::Error for Unsupported {}

/// One configuration of the paper's filter: everything but the
/// realisations' starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperFilter {
    /// 16 or 28 states.
    pub states: StateSize,
    /// Which filter.
    pub kind: FilterKind,
    /// Sigma points (UKF, SR-UKF).
    pub sigma: Scheme,
    /// The process model (integrator, gravity, process noise).
    pub process: StrapdownProcess,
    /// The measurement model (`R`).
    pub measurement: ImuMeasurement,
    /// The step, s.
    pub dt: f64,
    /// The closed-form update for the linear 16-state measurement
    /// (reference UKF and SR-UKF).
    pub linear_shortcut: bool,
    /// Which code may run.
    pub implementation: Implementation,
    /// The instruction set of the structured filter (`None`: the widest
    /// this CPU has; one it lacks is ignored).
    pub isa: Option<Isa>,
    /// The initial estimate's settings.
    pub initial: InitialSettings,
}

/// One lane's estimate: the navigation state, the covariance of position
/// and velocity (`None` without a filter) and the attitude-error variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Position, velocity, attitude.
    pub nav: NavState,
    /// The 6 × 6 covariance of `(r, V)`.
    pub cov: Option<Matrix6<f64>>,
    /// The variance of the attitude-error angle the filter claims, rad²
    /// ([`crate::paper::layout::attitude_variance`] of its quaternion
    /// block); NaN without a filter.
    pub att_var: f64,
}

/// Independent realisations of one [`PaperFilter`], stepped together.
///
/// Call [`start`](Self::start) for every lane, then [`step`](Self::step)
/// once per IMU sample. A lane that fails stays failed
/// ([`failure`](Self::failure)); the others go on unaffected.
pub trait PaperBatch: Send {
    /// The number of lanes.
    fn lanes(&self) -> usize;

    /// Sets lane `lane`'s initial estimate from its start (§6 of the
    /// algorithm: [`crate::paper::initial::initial_estimate`]). A start
    /// the filter refuses (e.g. `P₀` not positive definite) fails the lane
    /// at step 0.
    fn start(&mut self, lane: usize, start: &LaneStart);

    /// One step with the IMU sample `z[j] = [ỹ_a; ỹ_ω]` of every lane
    /// (`z.len() == lanes()`). Returns `true` when a lane failed in this
    /// step.
    fn step(&mut self, z: &[[f64; 6]]) -> bool;

    /// Lane `lane`'s current estimate.
    fn estimate(&self, lane: usize) -> Estimate;

    /// Lane `lane`'s estimates of the sensor errors, `s_a, s_ω, b_a, b_ω`
    /// (the 28-state filter's states 16..28); `None` for 16 states or
    /// plain strapdown.
    fn sensor_estimate(&self, _lane: usize) -> Option<[f64; 12]> {
        None
    }

    /// Why lane `lane` failed, if it did (the step is in the error).
    fn failure(&self, lane: usize) -> Option<&FilterError>;
}

impl PaperFilter {
    /// `Ok` when the structured SIMD filter runs this configuration, else
    /// why not.
    pub fn structured(&self) -> Result<(), Unsupported> {
        if self.implementation == Implementation::Reference {
            return Err(Unsupported("the reference implementation was asked for"));
        }
        if self.kind != FilterKind::Ukf {
            return Err(Unsupported(
                "only the UKF has a structured form (not the SR-UKF, the EKF or plain strapdown)",
            ));
        }
        if self.process.integrator != Integrator::Paper {
            return Err(Unsupported(
                "only the paper integrator has a structured form",
            ));
        }
        let symmetric = match self.states {
            StateSize::Ideal16 => self.sigma.sigma_set::<16>().map(|s| s.symmetric_weights()),
            StateSize::Real28 => self.sigma.sigma_set::<28>().map(|s| s.symmetric_weights()),
        };
        match symmetric {
            Ok(Some(_)) => Ok(()),
            Ok(None) => Err(Unsupported(
                "the sigma set is not symmetric (the structured form needs x ± γ Lᵢ)",
            )),
            Err(_) => Err(Unsupported("the sigma set is invalid")),
        }
    }

    /// Which code [`batch`](Self::batch) runs, on this CPU: `"reference"`
    /// or `"fast-<isa>-x<lanes>"` (e.g. `fast-avx512-x8`).
    #[must_use]
    pub fn implementation_name(&self) -> String {
        match self.structured() {
            Ok(()) => format!("fast-{}-x{FAST_LANES}", Isa::or_best(self.isa).name()),
            Err(_) => "reference".into(),
        }
    }

    /// A batch of `lanes` realisations (each to be started with
    /// [`PaperBatch::start`]). Fails only when the sigma scheme is invalid
    /// for the state size.
    pub fn batch(&self, lanes: usize) -> Result<Box<dyn PaperBatch>, SchemeError> {
        match self.states {
            StateSize::Ideal16 => self.batch_n::<16>(lanes),
            StateSize::Real28 => self.batch_n::<28>(lanes),
        }
    }

    fn batch_n<const N: usize>(&self, lanes: usize) -> Result<Box<dyn PaperBatch>, SchemeError>
    where
        StrapdownProcess: sins_ukf::Process<nalgebra::SVector<f64, N>, N>,
        ImuMeasurement: sins_ukf::Measurement<nalgebra::SVector<f64, N>, N, 6>,
    {
        let cfg = *self;
        if self.kind == FilterKind::None {
            return Ok(Box::new(StrapdownBatch::new(&cfg, lanes)));
        }
        let set = self.sigma.sigma_set::<N>()?;
        let opts = Options {
            linear_shortcut: self.linear_shortcut,
            ..Options::default()
        };
        Ok(match (self.structured().is_ok(), self.kind) {
            (true, _) => Box::new(FastBatch::<N>::new(&cfg, &set, lanes)),
            (false, FilterKind::SquareRootUkf) => {
                Box::new(ReferenceBatch::new(&cfg, lanes, move |x, p: Cov<N>| {
                    SquareRootUkf::new(x, p, set.clone())
                        .map(|f| f.with_options(opts).with_post_update(normalise_quaternion))
                }))
            }
            (false, FilterKind::Ekf) => {
                Box::new(ReferenceBatch::new(&cfg, lanes, |x, p: Cov<N>| {
                    Ekf::new(x, p).map(|f| f.with_post_update(normalise_quaternion))
                }))
            }
            (false, FilterKind::Ukf | FilterKind::None) => {
                Box::new(ReferenceBatch::new(&cfg, lanes, move |x, p: Cov<N>| {
                    Ukf::new(x, p, set.clone())
                        .map(|f| f.with_options(opts).with_post_update(normalise_quaternion))
                }))
            }
        })
    }
}
