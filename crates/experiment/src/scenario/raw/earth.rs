//! The Earth-mode part of the schema: the world, the motion over it, the
//! IMU's output, GNSS, the recorded logs, the motion constraints and the
//! aided filter's start.

use serde::{Deserialize, Serialize};

use super::Choice;

/// Which world the scenario lives in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EarthModelName {
    /// Paper mode: flat, non-rotating, constant gravity.
    Flat,
    /// The rotating WGS-84 ellipsoid with normal gravity.
    Wgs84,
}

/// The vertical channel of the Earth mechanization.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerticalName {
    /// Free inertial (unstable).
    Free,
    /// Height and vertical velocity held.
    Fixed,
}

/// `[earth]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthSpec {
    /// `flat` or `wgs84`.
    pub model: Choice<EarthModelName>,
    /// `free` or `fixed`.
    pub vertical: Choice<VerticalName>,
    /// 1σ of the initial position error per NED axis (`run`), m.
    pub initial_position_sigma_m: f64,
    /// 1σ of the initial velocity error per NED axis, m/s.
    pub initial_velocity_sigma_mps: f64,
    /// 1σ of the initial attitude error per axis, degrees.
    pub initial_attitude_sigma_deg: f64,
}

/// `[motion]`: a start on the Earth and segments of constant commands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Ellipsoidal height, m.
    pub h_m: f64,
    /// Velocity in body axes (forward, right, down), m/s.
    pub velocity_body_mps: [f64; 3],
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Yaw (heading), degrees.
    pub yaw_deg: f64,
    /// GPS time at the start, s since 1980-01-06 (for `t_gps_s` columns).
    pub start_gps_s: f64,
    /// The segments.
    pub segments: Vec<MotionSegmentSpec>,
}

/// One segment of `[motion]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSegmentSpec {
    /// s.
    pub duration_s: f64,
    /// Forward, right, down acceleration in body axes, m/s².
    #[serde(default)]
    pub accel_body_mps2: [f64; 3],
    /// Roll, pitch, yaw rates, °/s.
    #[serde(default)]
    pub euler_rate_dps: [f64; 3],
    /// Amplitudes of an oscillation of roll, pitch, yaw on top, degrees
    /// (vibration; coning with roll and pitch in quadrature).
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub oscillation_deg: [f64; 3],
    /// Its frequency, Hz.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub oscillation_hz: f64,
    /// Its phases of roll, pitch, yaw, degrees.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub oscillation_phase_deg: [f64; 3],
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero3(v: &[f64; 3]) -> bool {
    *v == [0.0; 3]
}

/// What the IMU outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImuOutputName {
    /// Specific force and rate at the sample times.
    Rates,
    /// Velocity and angle increments over each interval.
    Increments,
}

/// `[imu]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSpec {
    /// `rates` or `increments` (Earth mode).
    pub output: Choice<ImuOutputName>,
    /// The sensor axes' orientation in the body (roll, pitch, yaw of
    /// `C_s^b`), degrees.
    pub mount_rpy_deg: [f64; 3],
    /// Added to the IMU's time stamps on input, s.
    pub time_offset_s: f64,
    /// The mechanization's second-order corrections: any of `coning`,
    /// `sculling`, `rotation`.
    pub corrections: Vec<String>,
}

/// `[gnss]`: simulated GNSS, and how the aided filters use GNSS epochs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssSpec {
    /// Epochs per second (0: no GNSS); the IMU rate must be a multiple.
    pub rate_hz: f64,
    /// 1σ of the horizontal position noise per axis, m.
    pub sigma_horizontal_m: f64,
    /// 1σ of the vertical position noise, m.
    pub sigma_vertical_m: f64,
    /// 1σ of the velocity noise per axis, m/s.
    pub sigma_velocity_mps: f64,
    /// From the IMU to the antenna in body axes (forward, right, down), m.
    pub lever_arm_m: [f64; 3],
    /// Whether the GNSS velocity is used (when the log has it).
    pub use_velocity: bool,
    /// How long before its epoch the GNSS velocity refers to, s.
    pub velocity_latency_s: f64,
    /// σ multiplier of RTK-float (and PPP) epochs.
    pub float_sigma_factor: f64,
    /// σ multiplier of single-point (and SBAS, DGPS) epochs.
    pub single_sigma_factor: f64,
    /// Least σ per axis of a position, m (after the factors).
    pub position_sigma_floor_m: f64,
    /// Least σ per axis of a velocity, m/s.
    pub velocity_sigma_floor_mps: f64,
    /// χ² gate of each update: the probability of the gate (1: no gate).
    pub gate_probability: f64,
    /// Simulated outages.
    pub outages: OutageSpec,
}

/// `[gnss.outages]`: periodic (`length_s > 0`) or a list, seconds relative
/// to the first GNSS epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutageSpec {
    /// The first outage starts here, s.
    pub start_s: f64,
    /// Length of each, s (0: no periodic outages).
    pub length_s: f64,
    /// One every this many seconds.
    pub period_s: f64,
    /// Each ends at least this long before the last epoch, s.
    pub end_margin_s: f64,
    /// Or explicit intervals `[t0, t1)`.
    pub list: Vec<[f64; 2]>,
}

/// `[log]`: recorded logs for `sins navigate SCENARIO` (paths relative to
/// the scenario file that names them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogSpec {
    /// The IMU log ("": none).
    pub imu: String,
    /// The RTKLIB TIMETAG of a raw IMU CSV ("": the IMU log is one of the
    /// other formats).
    pub imu_timetag: String,
    /// Rows of a raw IMU CSV that repeat the previous one: `keep` or
    /// `respace`.
    pub imu_repeats: Choice<RepeatsName>,
    /// GPS time (s since 1980-01-06) of `t = 0` of a project IMU CSV.
    pub imu_start_gps_s: f64,
    /// The GPS week of logs stamped in seconds of week, when no other file
    /// gives it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gps_week: Option<u32>,
    /// The GNSS log ("": none).
    pub gnss: String,
    /// A truth trajectory to score against ("": the RTK-fixed GNSS epochs).
    pub truth: String,
}

/// `[constraints]`: motion constraints as filter updates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// The non-holonomic constraint of a land vehicle.
    pub nhc: bool,
    /// Its updates per second.
    pub nhc_rate_hz: f64,
    /// 1σ of the lateral and vertical velocity, m/s.
    pub nhc_sigma_mps: [f64; 2],
    /// IMU → the constrained point (the rear axle's middle), body axes, m.
    pub nhc_lever_m: [f64; 3],
    /// No NHC while the mean yaw rate since the last one exceeds this, °/s.
    pub nhc_max_yaw_rate_dps: f64,
    /// Zero-velocity updates while the stationarity detector fires.
    pub zupt: bool,
    /// Their updates per second.
    pub zupt_rate_hz: f64,
    /// Their 1σ per NED axis, m/s.
    pub zupt_sigma_mps: f64,
    /// Zero-rate updates (one per detector window) while it fires.
    pub zaru: bool,
    /// Their 1σ per axis, °/s (0: the gyro noise density over the window).
    pub zaru_sigma_dps: f64,
    /// The detector's window, s.
    pub still_window_s: f64,
    /// Still only if the specific force's spread over the window (the
    /// square root of its covariance's trace) is at most this, m/s².
    pub still_accel_sigma_mps2: f64,
    /// … and the rms of the rate's magnitude over the window at most this, °/s.
    pub still_gyro_rms_dps: f64,
    /// Not still while the last visible GNSS epoch (within the window)
    /// reports a faster speed, m/s.
    pub still_gnss_speed_mps: f64,
    /// Odometer updates from the IMU log's `odo_mps` column.
    pub odometer: bool,
    /// Their updates per second.
    pub odometer_rate_hz: f64,
    /// Their 1σ, m/s.
    pub odometer_sigma_mps: f64,
    /// The 1σ of the odometer's scale factor at the start, % (0: no scale
    /// estimated, the readings taken as they are).
    pub odometer_scale_sigma_pct: f64,
}

/// Rows of a raw IMU CSV that repeat the previous one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RepeatsName {
    /// Every row at its stamp.
    Keep,
    /// Repeats dropped, the samples evenly spaced.
    Respace,
}

/// How an aided filter starts on a log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartName {
    /// Levelling at rest, gyro biases at rest, yaw from the GNSS course.
    Align,
    /// In motion: the heading from the GNSS course, roll and pitch from the
    /// specific force less the GNSS acceleration.
    Motion,
    /// The truth at the first GNSS epoch it covers.
    Truth,
}

/// What the aided filter does with the gyro bias between updates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroBiasName {
    /// Held: the turn-on constant driven by the in-run noise.
    Held,
    /// A Gauss–Markov process around the turn-on bias of a standing
    /// alignment (its estimate relaxes towards it).
    Markov,
}

/// `[aided]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AidedSpec {
    /// `align`, `motion` or `truth`.
    pub start: Choice<StartName>,
    /// Below this GNSS speed the vehicle is standing (levelling), m/s.
    pub static_speed_mps: f64,
    /// The heading is taken from the course once the speed exceeds this, m/s.
    pub yaw_speed_mps: f64,
    /// 1σ of the heading from the course beyond what the velocity's σ
    /// gives (sideslip, the antenna's motion), degrees.
    pub course_sigma_deg: f64,
    /// 1σ of the initial roll and pitch beyond the accelerometer bias / g,
    /// degrees.
    pub level_sigma_deg: f64,
    /// The heading by gyrocompassing over the standing period when its
    /// predicted 1σ is at most this, degrees (else from the course).
    pub gyrocompass_max_sigma_deg: f64,
    /// Fine alignment: the filter starts this many seconds before the
    /// standing period ends and runs with zero-velocity updates until then
    /// (0: the coarse alignment over the whole period only).
    pub fine_align_s: f64,
    /// `held` or `markov` (see [`GyroBiasName`]).
    pub gyro_bias: Choice<GyroBiasName>,
}
