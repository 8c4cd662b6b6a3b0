//! The settings a validated scenario holds, section by section: what the
//! runs read through [`Scenario`](super::Scenario)'s accessors.

use std::path::PathBuf;

use nalgebra::{Matrix3, Vector3};
use sins_aided::ImuNoise;
use sins_aided::outage::Outages;
use sins_logs::imu::ImuKind;
use sins_strapdown::Integrator;
use sins_strapdown::mechanization::wgs84::Mechanization;
use sins_strapdown::paper::initial::{InitialError, InitialSigma, SensorStart};
use sins_strapdown::paper::{FilterKind, Implementation, ProcessNoise, StateSize};
use sins_strapdown::trajectory::earth::{MotionStart, Profile};
use sins_ukf::Scheme;

/// How the truth is made (algorithm §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TruthMode {
    /// The exact motion.
    Analytic,
    /// Propagated with the filter's integrator from the exact IMU samples.
    SameDiscretisation,
}

/// How the sensor's noise reaches the filter's steps (`sensor.noise_path`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoisePath {
    /// One sample per filter step: white noise of variance `N²/dt` (the
    /// paper's model; a new draw for every `dt`).
    PerStep,
    /// The sensor simulated at `rate_hz` and averaged over each filter step
    /// ([`sins_imu::ResampledImu`]): every `dt` sees the same physical
    /// noise for a seed.
    Common {
        /// The native rate, Hz.
        rate_hz: f64,
    },
}

/// The filter part of a validated scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FilterSettings {
    pub kind: FilterKind,
    pub states: StateSize,
    pub integrator: Integrator,
    pub sigma: Scheme,
    pub process_noise: ProcessNoise,
    pub initial_sigma: InitialSigma,
    /// `None`: `"auto"` (random in `run`, zero in `navigate`).
    pub initial_error: Option<InitialError>,
    pub sensor_start: SensorStart,
    pub accel_density: Vector3<f64>,
    pub gyro_density: Vector3<f64>,
    pub linear_shortcut: bool,
    pub implementation: Implementation,
}

/// The Earth mode of a scenario (`earth.model = "wgs84"`).
#[derive(Clone, Debug, PartialEq)]
pub struct EarthSettings {
    /// Where the motion starts.
    pub start: MotionStart,
    /// The motion.
    pub profile: Profile,
    /// The mechanization (vertical channel).
    pub mechanization: Mechanization,
    /// What the simulated IMU outputs.
    pub output: ImuKind,
    /// `C_s^b`, sensor → body.
    pub mount: Matrix3<f64>,
    /// Added to the IMU's time stamps on input, s.
    pub time_offset_s: f64,
    /// GPS time at the start, s.
    pub start_gps_s: f64,
    /// 1σ initial errors of `run`: position per axis (m), velocity per axis
    /// (m/s), attitude per axis (rad).
    pub initial_sigma: [f64; 3],
    /// IMU → GNSS antenna, body axes, m.
    pub lever_arm: Vector3<f64>,
    /// Simulated GNSS, if any.
    pub gnss: Option<GnssSettings>,
    /// How the aided filters use GNSS epochs, and the outages.
    pub aiding: AidingSettings,
    /// The recorded logs of `[log]`.
    pub log: LogSettings,
    /// How an aided filter starts on a log.
    pub start_mode: AidedStart,
    /// The aided filter (`filter.kind` not `"none"`).
    pub filter: Option<AidedFilter>,
    /// Motion constraints.
    pub constraints: Constraints,
}

/// Motion constraints of the aided filters (`[constraints]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraints {
    /// The non-holonomic constraint, if on.
    pub nhc: Option<Nhc>,
    /// Zero-velocity updates, if on: (updates per second, 1σ m/s).
    pub zupt: Option<(f64, f64)>,
    /// Zero-rate updates, if on: 1σ per axis, rad/s (0: from the noise
    /// density over the window).
    pub zaru: Option<f64>,
    /// The stationarity detector (used when ZUPT or ZARU is on).
    pub still: Still,
    /// The zero-velocity updates of a fine alignment (`aided.fine_align_s`),
    /// on or off: (updates per second, 1σ m/s).
    pub fine_zupt: (f64, f64),
    /// Odometer updates, if on: (updates per second, 1σ m/s).
    pub odometer: Option<(f64, f64)>,
    /// IMU → the odometer's point, body axes, m (`nhc_lever_m`: the NHC's
    /// point).
    pub odometer_lever: Vector3<f64>,
    /// The odometer's scale factor, estimated beside the filter: its 1σ at
    /// the start, a fraction (`None`: readings taken as they are).
    pub odometer_scale: Option<f64>,
}

/// The stationarity detector's settings (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Still {
    /// Window, s.
    pub window_s: f64,
    /// Largest spread of the specific force over the window, m/s².
    pub accel_sigma: f64,
    /// Largest rms of the rate's magnitude over the window, rad/s.
    pub gyro_rms: f64,
    /// Largest GNSS speed, m/s.
    pub gnss_speed: f64,
}

/// The non-holonomic constraint's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nhc {
    /// Updates per second.
    pub rate_hz: f64,
    /// 1σ lateral and vertical, m/s.
    pub sigma: nalgebra::Vector2<f64>,
    /// IMU → the constrained point, body axes, m.
    pub lever: Vector3<f64>,
    /// Largest mean yaw rate for an update, rad/s.
    pub max_yaw_rate: f64,
}

/// Simulated GNSS.
#[derive(Clone, Debug, PartialEq)]
pub struct GnssSettings {
    /// An epoch every this many IMU samples.
    pub every: u64,
    /// 1σ horizontal position noise per axis, m.
    pub sigma_horizontal_m: f64,
    /// 1σ vertical position noise, m.
    pub sigma_vertical_m: f64,
    /// 1σ velocity noise per axis, m/s.
    pub sigma_velocity_mps: f64,
}

/// How the aided filters use GNSS epochs (`[gnss]`).
#[derive(Clone, Debug, PartialEq)]
pub struct AidingSettings {
    /// Whether the velocity is an update too.
    pub use_velocity: bool,
    /// How long before its epoch the velocity refers to, s.
    pub velocity_latency_s: f64,
    /// σ multiplier of RTK-float and PPP epochs.
    pub float_sigma_factor: f64,
    /// σ multiplier of single-point, SBAS and DGPS epochs.
    pub single_sigma_factor: f64,
    /// Least position σ per axis, m.
    pub position_sigma_floor_m: f64,
    /// Least velocity σ per axis, m/s.
    pub velocity_sigma_floor_mps: f64,
    /// χ² gate probability (1: none).
    pub gate_probability: f64,
    /// The outages, relative to the first GNSS epoch.
    pub outages: Outages,
}

/// The files of `[log]` (resolved against the scenario that names them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogSettings {
    /// The IMU log.
    pub imu: Option<PathBuf>,
    /// The TIMETAG of a raw IMU CSV.
    pub imu_timetag: Option<PathBuf>,
    /// What to do with its repeated rows.
    pub imu_repeats: sins_logs::timetag::Repeats,
    /// GPS time of `t = 0` of a project IMU CSV, s.
    pub imu_start_gps_s: f64,
    /// The GPS week of logs in seconds of week.
    pub gps_week: Option<u32>,
    /// The GNSS log.
    pub gnss: Option<PathBuf>,
    /// The truth trajectory.
    pub truth: Option<PathBuf>,
}

/// How an aided filter starts (`[aided]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AidedStart {
    /// Align at rest (in motion if the log starts moving), in motion, or
    /// from the truth.
    pub method: StartMethod,
    /// Standing below this GNSS speed, m/s.
    pub static_speed_mps: f64,
    /// Heading from the course above this speed, m/s.
    pub yaw_speed_mps: f64,
    /// Extra 1σ of the course-derived heading, rad.
    pub course_sigma: f64,
    /// Extra 1σ of the levelled roll and pitch, rad.
    pub level_sigma: f64,
    /// Gyrocompass when its predicted heading σ is at most this, rad.
    pub gyrocompass_max_sigma: f64,
    /// Fine alignment over the last this many seconds of the standing
    /// period (0: none).
    pub fine_align_s: f64,
    /// `aided.gyro_bias = "markov"`: after a standing alignment the gyro
    /// bias is a Gauss–Markov process around its turn-on estimate
    /// (`sins_aided::InsProcess::gyro_mean`); else held.
    pub gyro_bias_markov: bool,
}

/// How an aided filter starts on a log (`aided.start`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartMethod {
    /// `"align"`: levelling over the first standing period; in motion when
    /// the log does not start with one.
    Align,
    /// `"motion"`: in motion, at the first visible GNSS epoch faster than
    /// `aided.yaw_speed_mps`, whether the vehicle stood before or not.
    Motion,
    /// `"truth"`: the truth at the first GNSS epoch it covers.
    Truth,
}

/// The aided filter of an Earth-mode scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct AidedFilter {
    /// EKF, UKF or square-root UKF.
    pub kind: FilterKind,
    /// 15 or 21 error states.
    pub states: usize,
    /// Sigma points of the UKFs.
    pub sigma: Scheme,
    /// What the filter assumes of the IMU: the scenario's sensor, every
    /// term (with `filter.assumed_noise` over its densities).
    pub noise: ImuNoise,
}
