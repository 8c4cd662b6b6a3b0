//! Scenarios, the Monte Carlo runner, statistics and result files.
//!
//! * **Scenarios** ([`scenario`]) are TOML files read in two stages: the raw
//!   values ([`scenario::raw`], after `base = "other.toml"` inheritance, the
//!   defaults of [`scenario::load::DEFAULTS`] and any [`Overrides`], with
//!   unknown keys refused) and [`Scenario`] (every value validated and
//!   typed; every problem reported at once with its key). Sensor presets
//!   are named as in `crates/imu/presets/`.
//! * **The Monte Carlo runner** ([`run()`], [`monte_carlo`]) walks
//!   realisations in fixed groups of [`monte_carlo::GROUP`], each group one
//!   batch of the paper filter (`sins_strapdown::paper::PaperFilter`);
//!   realisation `m` draws from ChaCha12 keyed by the scenario seed on
//!   stream `m` ([`realisation_rng`]), and the statistics are summed in the
//!   fixed grouping, so results are bit-identical for any thread count. A
//!   realisation whose filter fails is reported (index, step, reason) and
//!   left out of the statistics; the others go on.
//! * **Statistics** (algorithm §7): RMS over realisations of the position
//!   error (3-D and per axis), velocity error and attitude-error angle per
//!   recorded step, `RMS(t) = √((1/M) Σ_m |e_m(t)|²)`; the average NEES of
//!   position (3 dof) and of position with velocity (6 dof), with the 95 %
//!   χ² bounds for `M·dof`; the filter's mean σ beside each RMS (position,
//!   velocity, and the attitude from the quaternion block,
//!   `sins_strapdown::paper::layout::attitude_variance`); each kept
//!   realisation's final errors ([`Observer::final_error`], `finals.csv`)
//!   and their CEP50/95, SEP50/95; the wall time of the Monte Carlo loop.
//! * **Files** ([`files`]): CSV tables in, result files out (staged in a
//!   private directory and committed as a whole, [`output::ResultDir`]), and `simulate` / `navigate` / `allan`,
//!   which walk the same loop as `run`.
//! * **Stopping** ([`stop`]): a process-wide request (set on `SIGINT` /
//!   `SIGTERM` by the command line) that long loops obey at safe points.

mod error;
pub mod files;
pub mod monte_carlo;
pub mod realdata;
pub mod scenario;
pub mod stop;
pub mod sweep;

pub use error::{Problem, RunError, ScenarioError};
pub use files::{logs, output, table};
pub use monte_carlo::shard::{
    Merged, Shard, ShardOptions, ShardOutcome, merge, merge_observed, run_shard,
};
pub use monte_carlo::{
    Consistency, Divergence, FinalPercentiles, Metrics, MonteCarlo, Observer, Row, RunOptions,
    Silent, StepRecord, implementation, realisation_rng, run,
};
pub use scenario::{EarthSettings, GnssSettings, NoisePath, Overrides, Scenario, TruthMode};

/// The workers a `threads` setting asks for: 0 is every core the system
/// reports (1 where it reports none), any other number itself.
///
/// ```
/// assert_eq!(sins_experiment::worker_threads(3), 3);
/// assert!(sins_experiment::worker_threads(0) >= 1);
/// ```
#[must_use]
pub fn worker_threads(threads: u64) -> usize {
    match threads {
        0 => std::thread::available_parallelism().map_or(1, usize::from),
        t => usize::try_from(t).unwrap_or(usize::MAX),
    }
}
