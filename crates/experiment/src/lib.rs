//! Scenarios, the Monte Carlo runner, statistics and result files.
//!
//! * **Scenarios** are TOML files read in two stages: [`spec`] (the raw
//!   values, after `base = "other.toml"` inheritance and the defaults of
//!   [`spec::DEFAULTS`], with unknown keys refused) and [`Scenario`] (every
//!   value validated and typed; every problem reported at once with its key
//!   path). Sensor presets are named as in `configs/sensors/`.
//! * **The Monte Carlo runner** ([`run()`]) runs realisations in parallel
//!   (rayon); realisation `m` draws from ChaCha12 keyed by the scenario seed
//!   on stream `m` ([`realisation_rng`]), and the statistics are summed in a
//!   fixed grouping, so results are bit-identical for any thread count. A
//!   realisation whose filter fails is reported (index, step, reason) and
//!   left out of the statistics; the others go on.
//! * **Statistics** (spec §7): RMS over realisations of the position error
//!   (3-D and per axis), velocity error and attitude-error angle per
//!   recorded step, `RMS(t) = √((1/M) Σ_m |e_m(t)|²)`; the average NEES of
//!   position (3 dof) and of position with velocity (6 dof), with the 95 %
//!   χ² bounds for `M·dof`; the wall time of the Monte Carlo loop.
//! * **Result files** ([`output`]) as `interfaces.md` names them, written to
//!   a temporary name and renamed.

mod error;
pub mod logs;
pub mod output;
mod run;
mod scenario;
pub mod spec;
pub mod table;

pub use error::{RunError, ScenarioError};
pub use run::{
    Divergence, MonteCarlo, Observer, Row, RunOptions, Silent, StepRecord, implementation,
    realisation, realisation_observed, realisation_rng, run,
};
pub use scenario::{FilterKind, Scenario, SigmaChoice, TruthMode};
