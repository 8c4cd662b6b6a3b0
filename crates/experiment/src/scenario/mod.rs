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
mod overrides;
pub mod raw;
mod settings;
mod validate;

use std::path::Path;

use nalgebra::Vector3;
use sins_imu::ImuModel;
use sins_strapdown::paper::batch::Isa;
use sins_strapdown::paper::initial::{
    InitialError, InitialSettings, InitialSigma, SensorErrors, SensorStart,
};
use sins_strapdown::paper::{
    FilterKind, ImuMeasurement, PaperFilter, ProcessNoise, StateSize, StrapdownProcess,
};
use sins_strapdown::{Integrator, Trajectory};

pub use self::overrides::Overrides;
use self::raw::ScenarioSpec;
pub(crate) use self::settings::FilterSettings;
pub use self::settings::{
    AidedFilter, AidedStart, AidingSettings, Constraints, EarthSettings, GnssSettings, LogSettings,
    Nhc, NoisePath, StartMethod, Still, TruthMode,
};
use self::validate::Problems;
use crate::error::ScenarioError;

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
