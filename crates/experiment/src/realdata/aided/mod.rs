//! GNSS-aided navigation over recorded logs: `sins navigate SCENARIO` with
//! `[log]` naming an IMU log and a GNSS log, and `filter.kind` an aided
//! filter (`ekf`, `ukf`, `srukf`; 15 or 21 error states).
//!
//! # Time
//!
//! Every time is turned into seconds since the first GNSS epoch of the
//! log ("relative time"). The IMU's stamps are placed in GPS time — a raw
//! CSV with its TIMETAG by the tag, a project CSV by `log.imu_start_gps_s`
//! (the GPS time of its `t = 0`), a KF-GINS text by its seconds of week in
//! the week of the GNSS log (or `log.gps_week`) — and shifted by
//! `imu.time_offset_s`. A GNSS log that does not overlap the IMU log is an
//! error that names both spans.
//!
//! # The run
//!
//! 1. **Start** (`aided.start = "align"`): the vehicle stands while the
//!    visible GNSS epochs (those outside the outages) report a speed below
//!    `aided.static_speed_mps`; the IMU samples of that first standing
//!    period (at least [`MIN_STATIC_S`]) give the roll and pitch, the gyro
//!    biases and the vertical accelerometer bias
//!    ([`sins_aided::init::static_alignment`]). The filter starts at the
//!    period's last epoch, at the GNSS position, with the heading unknown
//!    (σ = [`UNKNOWN_YAW_SIGMA`]) taken as 0, and the gyro biases the mean
//!    rate less the whole Earth rate of that heading. At the first visible
//!    epoch faster than `aided.yaw_speed_mps` the heading is set from the
//!    GNSS course ([`sins_aided::init::reset_heading`]), with σ from the
//!    velocity's σ over the speed and `aided.course_sigma_deg`, and the
//!    gyro biases lose the horizontal Earth rate of the standing period's
//!    heading now known, less that of heading 0
//!    ([`sins_aided::init::horizontal_earth_rate`]). A log that does not
//!    start with such a period, or `aided.start = "motion"`, is aligned in
//!    motion: at the first visible epoch faster than `aided.yaw_speed_mps`
//!    with another [`MOTION_WINDOW_S`] to twice that before it, roll and
//!    pitch from the IMU's mean specific force over that window less the
//!    GNSS acceleration ([`sins_aided::init::level_in_motion`]), the
//!    heading from the course, the biases unknown. With `"truth"` the
//!    filter starts from the truth at the first epoch it covers.
//! 2. **Filter**: each IMU interval is one prediction (split at every GNSS
//!    epoch inside it, the increments divided in proportion, so updates
//!    happen at the epochs' own times); at each epoch outside an outage,
//!    the position and then (`gnss.use_velocity`) the velocity at the
//!    antenna update the filter, each χ²-gated at `gnss.gate_probability`
//!    (3 degrees of freedom). Epochs inside an outage reach the filter in
//!    no form.
//! 3. **Scores** against the RTK-fixed epochs (or the `log.truth`
//!    trajectory, at the epoch times), at the antenna, per outage and
//!    overall — `docs/real-data.md` defines them.
//!
//! `nav.csv` has one row per GNSS epoch from the filter's start (or one per
//! IMU sample with `--rate imu`); epochs before it (the standing period of
//! the alignment, or before the IMU log begins) have none.

mod constraints;
mod inputs;
mod motion;
mod output;
mod report;
mod run;
mod runner;
mod sampler;
mod smooth;
mod start;
mod tally;

use sins_strapdown::paper::FilterKind;
use sins_ukf::rts::Rts;
use sins_ukf::{Ekf, SigmaScheme, SquareRootUkf, Ukf};

pub use self::output::{OUTAGE_COLUMNS, STATE_COLUMNS, UPDATE_COLUMNS};
pub use self::report::{
    AidedRun, AidedSummary, CountSummary, EpochError, GyroMeanSummary, NisSummary,
    OdometerScaleSummary, Scores, StartSummary, StillSummary,
};
use self::run::run;
use super::LogRunError;
use crate::scenario::Scenario;

/// The shortest standing period an alignment accepts, s.
pub const MIN_STATIC_S: f64 = 1.0;
/// The window of an in-motion alignment, s: the GNSS acceleration over it
/// (the velocity's change) and the IMU's mean specific force over it level
/// the start (at least this long, at most twice; the GNSS velocity's noise
/// over 1 s is a few cm/s², a few hundredths of a degree of tilt).
pub const MOTION_WINDOW_S: f64 = 1.0;
/// The heading's σ before it is known, rad (a uniform angle has σ = π/√3;
/// the filter only needs it large: at rest the heading does not couple).
pub const UNKNOWN_YAW_SIGMA: f64 = 1.8;
/// When the position updates have been rejected by the gate for this long
/// without a break, the next one is applied without the gate (and
/// counted): a filter that has drifted beyond its own σ — after an outage,
/// say — would otherwise refuse every fix from then on. The same holds for
/// NHC while no fix has been applied for as long (`runner::Recovery`).
pub const GATE_RECOVERY_S: f64 = 1.0;

fn input(msg: impl Into<String>) -> LogRunError {
    LogRunError::Input(msg.into())
}

/// How [`navigate_aided`] runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AidedOptions {
    /// A `nav.csv` row per IMU sample instead of per GNSS epoch.
    pub rate_imu: bool,
    /// Run the Rauch–Tung–Striebel smoother ([`sins_ukf::rts`]) backwards
    /// over the whole log: `nav.csv`, `states.csv` and the scores are then
    /// the smoothed ones, and the forward `nav.csv` is kept as `forward`.
    /// Memory: one node (two states, three covariances) per update or
    /// output instant.
    pub smooth: bool,
}

/// Runs the aided filter of `sc` over its logs (see the module docs).
pub fn navigate_aided(sc: &Scenario, opts: AidedOptions) -> Result<AidedRun, LogRunError> {
    let earth = sc
        .earth()
        .ok_or_else(|| input("the aided run needs earth.model = \"wgs84\""))?;
    let af = earth.filter.as_ref().ok_or_else(|| {
        input("filter.kind = \"none\": the aided run needs \"ekf\", \"ukf\" or \"srukf\"")
    })?;
    let scheme = af.sigma;
    let rate_imu = opts.rate_imu;
    macro_rules! go {
        ($d:literal, $make:expr) => {
            if opts.smooth {
                run::<_, $d>(sc, earth, af, rate_imu, |x, p| ($make)(x, p).map(Rts::new))
            } else {
                run::<_, $d>(sc, earth, af, rate_imu, $make)
            }
        };
    }
    match (af.kind, af.states) {
        (FilterKind::Ekf, 15) => go!(15, |x, p| Ekf::new(x, p).map_err(|e| e.to_string())),
        (FilterKind::Ekf, _) => go!(21, |x, p| Ekf::new(x, p).map_err(|e| e.to_string())),
        (FilterKind::Ukf, 15) => go!(15, |x, p| Ukf::new(x, p, set::<15>(&scheme)?)
            .map_err(|e| e.to_string())),
        (FilterKind::Ukf, _) => go!(21, |x, p| Ukf::new(x, p, set::<21>(&scheme)?)
            .map_err(|e| e.to_string())),
        (FilterKind::SquareRootUkf, 15) => {
            go!(15, |x, p| SquareRootUkf::new(x, p, set::<15>(&scheme)?)
                .map_err(|e| e.to_string()))
        }
        (FilterKind::SquareRootUkf, _) => {
            go!(21, |x, p| SquareRootUkf::new(x, p, set::<21>(&scheme)?)
                .map_err(|e| e.to_string()))
        }
        (FilterKind::None, _) => Err(input("filter.kind = \"none\" is not an aided filter")),
    }
}

fn set<const D: usize>(s: &sins_ukf::Scheme) -> Result<sins_ukf::SigmaSet<D>, String> {
    s.sigma_set::<D>().map_err(|e| e.to_string())
}
