//! Scenarios: TOML files read in two stages.
//!
//! 1. [`raw`]: the values as written, after the `base` chain
//!    (`base = "other.toml"`, relative to the file that names it), laid
//!    over [`load::DEFAULTS`] and any [`Overrides`], typed by serde (choices
//!    are enums; unknown keys and wrong types are refused, against the file
//!    that holds them; keys of an earlier schema are refused with the name
//!    that replaced them).
//! 2. [`Scenario`]: every value validated and converted (units, presets,
//!    the trajectory, the filter's models), every problem reported at once
//!    as `{key, message}` ([`crate::Problem`]).

pub mod load;
pub mod raw;
mod validate;

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use sins_aided::ImuNoise;
use sins_aided::outage::Outages;
use sins_imu::ImuModel;
use sins_logs::imu::ImuKind;
use sins_strapdown::mechanization::wgs84::Mechanization;
use sins_strapdown::paper::batch::Isa;
use sins_strapdown::paper::initial::{
    InitialError, InitialSettings, InitialSigma, SensorErrors, SensorStart,
};
use sins_strapdown::paper::{
    FilterKind, Implementation, ImuMeasurement, PaperFilter, ProcessNoise, StateSize,
    StrapdownProcess,
};
use sins_strapdown::trajectory::earth::{MotionStart, Profile};
use sins_strapdown::{Integrator, Trajectory};
use sins_ukf::Scheme;

pub use self::load::Overrides;
use self::raw::ScenarioSpec;
use self::validate::Problems;
use crate::error::ScenarioError;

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
    /// Align on the log, or start from the truth.
    pub from_truth: bool,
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

/// A validated scenario: every value checked, converted and typed.
#[derive(Clone, Debug)]
pub struct Scenario {
    spec: ScenarioSpec,
    dt: f64,
    steps: u64,
    trajectory: Trajectory,
    truth: TruthMode,
    sensor: ImuModel,
    noise_path: NoisePath,
    filter: FilterSettings,
    earth: Option<EarthSettings>,
    warnings: Vec<String>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_file_with(path, &Overrides::none())
    }

    /// Reads a scenario file, lays `overrides` over it, and validates it.
    pub fn from_file_with(path: &Path, overrides: &Overrides) -> Result<Self, ScenarioError> {
        Self::from_spec(load::load(path, overrides)?, path)
    }

    /// [`Scenario::from_file_with`], and the resolved scenario as lines
    /// `dotted.key = value  # where it was set` (the file along the `base`
    /// chain, `default` or `override`), sorted by key: what
    /// `sins check --explain` prints.
    pub fn explain(path: &Path, overrides: &Overrides) -> Result<(Self, String), ScenarioError> {
        let (spec, origins) = load::load_explained(path, overrides)?;
        let sc = Self::from_spec(spec, path)?;
        let resolved: toml::Table = sc
            .spec
            .to_toml()
            .parse()
            .expect("the resolved scenario is TOML");
        let lines: Vec<(String, String)> = leaves(&resolved)
            .into_iter()
            .map(|(k, v)| (k, v.to_string()))
            .collect();
        let width = lines
            .iter()
            .map(|(k, v)| k.len() + v.len() + 3)
            .filter(|&n| n <= 64)
            .max()
            .unwrap_or(0);
        let mut out = String::new();
        for (key, value) in lines {
            // A value set as a whole (an array of tables) is found by prefix.
            let origin =
                std::iter::successors(Some(key.as_str()), |k| k.rsplit_once('.').map(|(a, _)| a))
                    .find_map(|k| origins.get(k))
                    .map_or("default", String::as_str);
            let text = format!("{key} = {value}");
            out.push_str(&format!("{text:<width$}  # {origin}\n"));
        }
        Ok((sc, out))
    }

    /// Parses and validates scenario text (no `base`).
    pub fn from_text(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        Self::from_spec(load::parse(text, origin, &Overrides::none())?, origin)
    }

    /// Validates a raw scenario, reporting every problem at once.
    pub fn from_spec(spec: ScenarioSpec, origin: &Path) -> Result<Self, ScenarioError> {
        let mut p = Problems(Vec::new());
        let (dt, steps) = validate::timing(&spec, &mut p);
        let (trajectory, truth) = validate::trajectory(&spec, &mut p);
        let wgs84 = matches!(
            spec.earth.model,
            raw::Choice::Known(raw::EarthModelName::Wgs84)
        );
        let (full_sensor, terms, noise_path) = validate::sensor(&spec, wgs84, &mut p);
        let sensor = full_sensor.as_ref().map(|m| m.restricted(terms));
        let mut warnings = Vec::new();
        let filter = validate::filter(&spec, sensor.as_ref(), wgs84, &mut p, &mut warnings);
        let earth = validate::earth(
            &spec,
            &filter,
            full_sensor.as_ref(),
            dt,
            &mut p,
            &mut warnings,
        );
        if let (Some(tr), Some(full), None) = (&trajectory, &full_sensor, &earth)
            && dt > 0.0
        {
            warnings.extend(validate::range_warnings(&spec, tr, full, terms, dt));
        }
        validate::non_finite(&spec, &mut p);
        match (p.0.is_empty(), trajectory, sensor) {
            (true, Some(trajectory), Some(sensor)) => Ok(Self {
                spec,
                dt,
                steps,
                trajectory,
                truth,
                sensor,
                noise_path,
                filter,
                earth,
                warnings,
            }),
            _ => Err(ScenarioError::Invalid {
                path: origin.to_owned(),
                problems: p.0,
            }),
        }
    }

    /// The resolved raw scenario (every default filled in): what `check`
    /// prints.
    #[must_use]
    pub fn spec(&self) -> &ScenarioSpec {
        &self.spec
    }

    /// The name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Sample interval, s.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Filter steps per realisation: samples at `t_1 … t_steps`.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Realisations.
    #[must_use]
    pub fn runs(&self) -> u64 {
        self.spec.runs
    }

    /// Whether `runs` realisations of this scenario fit its `[limits]`
    /// (a `--runs` override); the message names the limit to raise.
    pub fn check_runs(&self, runs: u64) -> Result<(), String> {
        validate::job_size(self.steps as f64, runs, &self.spec.limits)
    }

    /// The job's size: steps per realisation times realisations.
    #[must_use]
    pub fn work(&self) -> f64 {
        self.steps as f64 * self.spec.runs as f64
    }

    /// An upper estimate of the memory `run` needs on `threads` threads,
    /// bytes: the per-row sums of the groups in flight and waiting (at most
    /// `3 × threads + 1` of them, whatever the number of realisations) and
    /// the text of `rms.csv`. It does not grow with the realisations.
    #[must_use]
    pub fn run_memory(&self, threads: u64) -> f64 {
        let rows = (self.steps / self.spec.output.decimation.max(1) + 1) as f64;
        let sums = size_of::<crate::monte_carlo::Metrics>() as f64;
        rows * (sums * (3 * threads.max(1) + 1) as f64 + 220.0) + 8e6
    }

    /// Whether `simulate` (a row per step in each file) fits
    /// `limits.max_rows`; the message names the limit to raise.
    pub fn check_simulate_rows(&self) -> Result<(), String> {
        let rows = self.steps as f64 + 1.0;
        if rows > self.spec.limits.max_rows {
            return Err(format!(
                "simulate writes a row per step: {rows:.3e} rows, above limits.max_rows = {:.3e} \
                 (shorten duration_s, lengthen dt_s, or raise limits.max_rows)",
                self.spec.limits.max_rows
            ));
        }
        Ok(())
    }

    /// Scenario seed.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.spec.seed
    }

    /// Worker threads (0: all cores).
    #[must_use]
    pub fn threads(&self) -> u64 {
        self.spec.threads
    }

    /// Rows of `rms.csv` every this many steps.
    #[must_use]
    pub fn decimation(&self) -> u64 {
        self.spec.output.decimation
    }

    /// The motion.
    #[must_use]
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// How the truth is made.
    #[must_use]
    pub fn truth(&self) -> TruthMode {
        self.truth
    }

    /// The simulated sensor, restricted to the chosen error terms.
    #[must_use]
    pub fn sensor(&self) -> &ImuModel {
        &self.sensor
    }

    /// How the sensor's noise reaches the filter's steps.
    #[must_use]
    pub fn noise_path(&self) -> NoisePath {
        self.noise_path
    }

    /// Which filter.
    #[must_use]
    pub fn kind(&self) -> FilterKind {
        self.filter.kind
    }

    /// 16 or 28 states.
    #[must_use]
    pub fn states(&self) -> StateSize {
        self.filter.states
    }

    /// The integrator of the filter's process model (and of plain strapdown).
    #[must_use]
    pub fn integrator(&self) -> Integrator {
        self.filter.integrator
    }

    /// Process-noise densities.
    #[must_use]
    pub fn process_noise(&self) -> &ProcessNoise {
        &self.filter.process_noise
    }

    /// `P₀` groups (SI).
    #[must_use]
    pub fn initial_sigma(&self) -> &InitialSigma {
        &self.filter.initial_sigma
    }

    /// Whether a 28-state filter starts from calibrated sensor errors.
    #[must_use]
    pub fn sensor_start(&self) -> SensorStart {
        self.filter.sensor_start
    }

    /// The noise densities the filter assumes (accelerometer m/s²/√Hz, gyro
    /// rad/s/√Hz).
    #[must_use]
    pub fn assumed_densities(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.filter.accel_density, self.filter.gyro_density)
    }

    /// The Earth mode's settings, `None` in the flat paper mode.
    #[must_use]
    pub fn earth(&self) -> Option<&EarthSettings> {
        self.earth.as_ref()
    }

    /// Things worth saying that are not errors.
    #[must_use]
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The resolved scenario as TOML (what `check` prints) with the files
    /// it names (`[log]`, a sensor file as `sensor.preset`) made absolute,
    /// so that it loads from wherever it is copied: the body of an output
    /// directory's `scenario.toml`.
    #[must_use]
    pub fn resolved_toml(&self) -> String {
        let text = self.spec.to_toml();
        text.parse::<toml::Table>()
            .ok()
            .and_then(|mut t| {
                let abs = |v: &mut toml::Value| {
                    if let toml::Value::String(p) = v
                        && !p.is_empty()
                        && let Ok(a) = std::path::absolute(&*p)
                    {
                        *p = a.to_string_lossy().into_owned();
                    }
                };
                if let Some(log) = t.get_mut("log").and_then(toml::Value::as_table_mut) {
                    for k in ["imu", "imu_timetag", "gnss", "truth"] {
                        if let Some(v) = log.get_mut(k) {
                            abs(v);
                        }
                    }
                }
                if let Some(p) = t
                    .get_mut("sensor")
                    .and_then(toml::Value::as_table_mut)
                    .and_then(|s| s.get_mut("preset"))
                    && p.as_str().is_some_and(|n| n.ends_with(".toml"))
                {
                    abs(p);
                }
                toml::to_string(&t).ok()
            })
            .unwrap_or(text)
    }

    /// Replaces the warnings (a merge of shards reports those of the
    /// original load, which its re-read of the resolved text may not repeat).
    pub(crate) fn set_warnings(&mut self, warnings: Vec<String>) {
        self.warnings = warnings;
    }

    /// The paper filter this scenario runs at step `dt` (the scenario's, or
    /// a log's), with `default_error` where the scenario says
    /// `initial_error = "auto"`, on the instruction set `isa` (`None`: the
    /// widest).
    #[must_use]
    pub fn paper_filter(
        &self,
        dt: f64,
        default_error: InitialError,
        isa: Option<Isa>,
    ) -> PaperFilter {
        let f = &self.filter;
        let (acc, gyr) = (self.sensor.accel(), self.sensor.gyro());
        PaperFilter {
            states: f.states,
            kind: f.kind,
            sigma: f.sigma,
            process: StrapdownProcess {
                integrator: f.integrator,
                gravity: self.trajectory.gravity(),
                noise: f.process_noise,
            },
            measurement: ImuMeasurement::from_densities(&f.accel_density, &f.gyro_density, dt),
            dt,
            linear_shortcut: f.linear_shortcut,
            implementation: f.implementation,
            isa,
            initial: InitialSettings {
                sigma: f.initial_sigma,
                error: f.initial_error.unwrap_or(default_error),
                sensor: f.sensor_start,
                spreads: SensorErrors {
                    accel_scale_factor: acc.scale_factor_sigma(),
                    gyro_scale_factor: gyr.scale_factor_sigma(),
                    accel_bias: acc.bias_sigma(),
                    gyro_bias: gyr.bias_sigma(),
                },
            },
        }
    }
}

/// `prefix.key`, or `key` at the top (`prefix` empty): the dotted key of
/// a TOML value.
pub(crate) fn dotted(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_owned()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The leaves of a TOML table as `(dotted key, value)` in the table's
/// order: arrays whole, and an empty table a leaf of its own (so that it
/// is seen, not silently dropped). `sins check --explain` and the sweep
/// files read tables through it.
pub(crate) fn leaves(t: &toml::Table) -> Vec<(String, toml::Value)> {
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = dotted(prefix, k);
            match v {
                toml::Value::Table(sub) if !sub.is_empty() => walk(sub, &key, out),
                v => out.push((key, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk(t, "", &mut out);
    out
}
