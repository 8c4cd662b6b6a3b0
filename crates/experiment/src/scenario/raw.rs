//! Stage one: the scenario as written (after `base` inheritance, overrides
//! and the defaults), typed by serde. Choices are enums; a choice the
//! schema does not know is kept ([`Choice::Unknown`]) so that stage two can
//! report it together with every other problem.

use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, IntoDeserializer};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
pub use sins_imu::Figure;

/// A choice among the names of `T` (a serde enum of unit variants). A name
/// the schema does not know is kept with serde's message ("unknown variant
/// `x`, expected one of …") for stage two to report.
#[derive(Clone, Debug, PartialEq)]
pub enum Choice<T> {
    /// A known name.
    Known(T),
    /// An unknown one: the text and why it was refused.
    Unknown {
        /// What the file says.
        text: String,
        /// Serde's message.
        message: String,
    },
}

impl<T: Copy> Choice<T> {
    /// The known value, or `Err(message)`.
    pub fn get(&self) -> Result<T, String> {
        match self {
            Self::Known(t) => Ok(*t),
            Self::Unknown { message, .. } => Err(message.clone()),
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Choice<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> de::Visitor<'de> for V<T> {
            type Value = Choice<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a name (a string)")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                let inner: de::value::StrDeserializer<'_, de::value::Error> = s.into_deserializer();
                Ok(match T::deserialize(inner) {
                    Ok(t) => Choice::Known(t),
                    Err(e) => Choice::Unknown {
                        text: s.to_owned(),
                        message: e.to_string(),
                    },
                })
            }
        }
        d.deserialize_str(V(PhantomData))
    }
}

impl<T: Serialize> Serialize for Choice<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Known(t) => t.serialize(s),
            Self::Unknown { text, .. } => s.serialize_str(text),
        }
    }
}

/// A scenario as written, every default filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Name, used in `summary.json`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Realisations.
    pub runs: u64,
    /// Scenario seed.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub threads: u64,
    /// Motion.
    pub trajectory: TrajectorySpec,
    /// Sensor.
    pub sensor: SensorChoice,
    /// Filter.
    pub filter: FilterSpec,
    /// Output.
    pub output: OutputSpec,
    /// The world: flat (paper mode) or WGS-84.
    pub earth: EarthSpec,
    /// The motion on the rotating Earth (`earth.model = "wgs84"`).
    pub motion: MotionSpec,
    /// The IMU's output and installation.
    pub imu: ImuSpec,
    /// GNSS: simulated, or how a log's epochs are used.
    pub gnss: GnssSpec,
    /// Recorded logs to navigate (`sins navigate SCENARIO`).
    pub log: LogSpec,
    /// Starting and running the aided filters on a log.
    pub aided: AidedSpec,
    /// Motion constraints of the aided filters.
    pub constraints: ConstraintSpec,
    /// How large a job may be.
    pub limits: LimitsSpec,
}

/// `[limits]`: the largest job `check` and `run` accept; raise them here,
/// explicitly, for a larger one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Steps per realisation (`duration_s / dt_s`).
    pub max_steps: f64,
    /// Realisations.
    pub max_runs: f64,
    /// Steps × realisations.
    pub max_work: f64,
    /// Rows of a result table: `rms.csv` (steps / `output.decimation` + 1),
    /// and the files of `simulate` (a row per step). They are held in
    /// memory, a few hundred bytes each.
    pub max_rows: f64,
}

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
    /// The truth at the first GNSS epoch it covers.
    Truth,
}

/// `[aided]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AidedSpec {
    /// `align` or `truth`.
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
}

/// How the truth is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthName {
    /// The exact motion.
    Analytic,
    /// `(r, V, q)` propagated with the filter's integrator from the exact
    /// IMU samples.
    SameDiscretisation,
}

/// The motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// `analytic` or `same_discretisation`.
    pub truth: Choice<TruthName>,
    /// m.
    pub initial_position_m: [f64; 3],
    /// m/s.
    pub initial_velocity_mps: [f64; 3],
    /// Yaw, pitch, roll in degrees.
    pub initial_attitude_deg: [f64; 3],
    /// Scalar-first `Q_b^E`; replaces the angles when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_quaternion: Option<[f64; 4]>,
    /// `g^E`, m/s².
    pub gravity_mps2: [f64; 3],
    /// The segments.
    pub segments: Vec<SegmentSpec>,
}

/// One segment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentSpec {
    /// Constant acceleration and body rate.
    Constant {
        /// s.
        duration_s: f64,
        /// m/s², navigation frame.
        accel_mps2: [f64; 3],
        /// °/s, body frame.
        #[serde(default)]
        rate_dps: [f64; 3],
    },
    /// Coning motion.
    Coning {
        /// s.
        duration_s: f64,
        /// m/s², navigation frame.
        #[serde(default)]
        accel_mps2: [f64; 3],
        /// Cone half-angle, degrees.
        half_angle_deg: f64,
        /// Coning frequency, Hz.
        frequency_hz: f64,
    },
}

/// Which error terms of the sensor are simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorsName {
    /// White noise only.
    Ideal,
    /// Noise, bias, scale factor (eq. 7).
    Real,
    /// Everything the sensor file gives.
    All,
}

/// How the sensor's samples are drawn for the filter's steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoisePathName {
    /// One sample per filter step, white noise of variance `N²/dt` (the
    /// paper's model).
    PerStep,
    /// The sensor simulated at `common_rate_hz` and averaged over each
    /// filter step: one physical noise for every `dt`.
    Common,
}

/// The simulated sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorChoice {
    /// Preset name.
    pub preset: String,
    /// `ideal`, `real` or `all`.
    pub errors: Choice<ErrorsName>,
    /// `per_step` or `common`.
    pub noise_path: Choice<NoisePathName>,
    /// The rate of the common noise path, Hz (absent: the sensor file's
    /// `sample_rate_hz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub common_rate_hz: Option<f64>,
    /// Accelerometer figures over the preset's.
    pub accel: BTreeMap<String, Figure>,
    /// Gyro figures over the preset's.
    pub gyro: BTreeMap<String, Figure>,
}

/// Which filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindName {
    /// Unscented Kalman filter.
    Ukf,
    /// Square-root UKF.
    Srukf,
    /// Extended Kalman filter.
    Ekf,
    /// Plain strapdown.
    None,
}

/// The integrator of the filter's process model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// The paper's.
    Paper,
    /// Trapezoidal.
    Heun,
    /// Four-stage Runge–Kutta.
    Rk4,
}

/// Which code may run the UKF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImplementationName {
    /// The structured SIMD filter where it applies.
    Auto,
    /// Always the reference filter.
    Reference,
}

/// Whether `x̂₀` is perturbed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialErrorName {
    /// Random in `run`, zero in `navigate`.
    Auto,
    /// `x̂₀ = truth + N(0, P₀)`.
    Random,
    /// `x̂₀ = truth`.
    Zero,
}

/// Where the 28-state filter's sensor errors start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorStartName {
    /// `s = b = 0`.
    PriorMean,
    /// The true `s, b` plus the calibration residual.
    Calibrated,
    /// The true `s, b` exactly (`"true"`), `P₀` from `initial_sigma`.
    #[serde(rename = "true")]
    Exact,
}

/// The filter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// `ukf`, `srukf`, `ekf`, `none`.
    pub kind: Choice<KindName>,
    /// 16 or 28.
    pub states: u64,
    /// `paper`, `heun`, `rk4`.
    pub integrator: Choice<IntegratorName>,
    /// Closed-form update for a linear measurement.
    pub linear_shortcut: bool,
    /// `auto` or `reference`.
    pub implementation: Choice<ImplementationName>,
    /// `auto`, `random` or `zero`.
    pub initial_error: Choice<InitialErrorName>,
    /// `prior_mean` or `calibrated`.
    pub initial_sensor_errors: Choice<SensorStartName>,
    /// Sigma points.
    pub sigma_points: SigmaSpec,
    /// Process-noise densities.
    pub process_noise: ProcessNoiseSpec,
    /// Initial standard deviations.
    pub initial_sigma: InitialSigmaSpec,
    /// Assumed noise densities.
    pub assumed_noise: AssumedNoiseSpec,
}

fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}

/// The sigma-point scheme and its own parameters (the table is replaced
/// whole by a file that gives it, never merged key by key).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "scheme", rename_all = "snake_case", deny_unknown_fields)]
pub enum SigmaSpec {
    /// Scaled (Van der Merwe): `α`, `β`, `κ`.
    Merwe {
        /// α (default 1).
        #[serde(default = "one")]
        alpha: f64,
        /// β (default 2).
        #[serde(default = "two")]
        beta: f64,
        /// κ (default 0).
        #[serde(default)]
        kappa: f64,
    },
    /// Julier's symmetric set: `κ`.
    Julier {
        /// κ (default 0).
        #[serde(default)]
        kappa: f64,
    },
    /// Spherical cubature (no parameters).
    Cubature,
    /// Spherical simplex: `W₀`.
    Simplex {
        /// W₀ (default 0).
        #[serde(default)]
        w0: f64,
    },
}

/// Process-noise spectral densities per component, `Q = diag(q) dt`; each
/// key names its unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ProcessNoiseSpec {
    pub position_m2_per_s: f64,
    pub velocity_m2_per_s3: f64,
    pub quaternion_per_s: f64,
    pub specific_force_m2_per_s5: f64,
    pub rate_rad2_per_s3: f64,
    pub accel_scale_factor_per_s: f64,
    pub gyro_scale_factor_per_s: f64,
    pub accel_bias_m2_per_s5: f64,
    pub gyro_bias_rad2_per_s3: f64,
}

/// The process-noise keys before they named their units: `(old, new)`.
pub const RENAMED_PROCESS_NOISE: [(&str, &str); 9] = [
    ("position", "position_m2_per_s"),
    ("velocity", "velocity_m2_per_s3"),
    ("quaternion", "quaternion_per_s"),
    ("specific_force", "specific_force_m2_per_s5"),
    ("rate", "rate_rad2_per_s3"),
    ("accel_scale_factor", "accel_scale_factor_per_s"),
    ("gyro_scale_factor", "gyro_scale_factor_per_s"),
    ("accel_bias", "accel_bias_m2_per_s5"),
    ("gyro_bias", "gyro_bias_rad2_per_s3"),
];

/// Standard deviations of `P₀`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct InitialSigmaSpec {
    pub position_m: f64,
    pub velocity_mps: f64,
    pub quaternion: f64,
    pub specific_force_mps2: f64,
    pub rate_rad_s: f64,
    pub accel_scale_factor: f64,
    pub gyro_scale_factor: f64,
    pub accel_bias_mps2: f64,
    pub gyro_bias_rad_s: f64,
}

/// Noise densities the filter assumes (empty: the sensor's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedNoiseSpec {
    /// `noise_density_<unit>` for the accelerometers.
    pub accel: BTreeMap<String, Figure>,
    /// `noise_density_<unit>` for the gyros.
    pub gyro: BTreeMap<String, Figure>,
}

/// Output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Every k-th step is written.
    pub decimation: u64,
}

impl ScenarioSpec {
    /// The scenario as TOML that the loader accepts back.
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario serialises")
    }
}
