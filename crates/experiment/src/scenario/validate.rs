//! Stage two: every value of the raw scenario checked and typed, section by
//! section; every problem collected with its key.

use std::path::PathBuf;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use sins_aided::ImuNoise;
use sins_aided::outage::Outages;
use sins_attitude::EulerAngles;
use sins_imu::{ErrorTerms, ImuModel, SensorSpec, presets};
use sins_strapdown::paper::initial::{InitialError, InitialSigma, SensorStart};
use sins_strapdown::paper::{FilterKind, Implementation, ProcessNoise, StateSize};
use sins_strapdown::{Integrator, Segment, Trajectory};
use sins_ukf::{Cubature, JulierSymmetric, MerweScaled, Scheme, SigmaScheme, SphericalSimplex};

use sins_earth::Geodetic;
use sins_logs::imu::ImuKind;
use sins_strapdown::mechanization::wgs84::{Corrections, Mechanization, VerticalChannel};
use sins_strapdown::trajectory::earth::{MotionStart, Oscillation, Profile, ProfileSegment};

use super::raw::{
    Choice, EarthModelName, ErrorsName, FilterSpec, ImplementationName, ImuOutputName,
    InitialErrorName, IntegratorName, KindName, LimitsSpec, NoisePathName, RepeatsName,
    ScenarioSpec, SegmentSpec, SensorStartName, SigmaSpec, StartName, TruthName, VerticalName,
};
use super::{
    AidedFilter, AidedStart, AidingSettings, Constraints, EarthSettings, FilterSettings,
    GnssSettings, LogSettings, Nhc, NoisePath, Still, TruthMode,
};
use crate::error::Problem;

/// Problems found so far.
pub(super) struct Problems(pub Vec<Problem>);

impl Problems {
    fn push(&mut self, key: &str, message: impl AsRef<str>) {
        self.0.push(Problem::new(key, message.as_ref()));
    }

    /// `true` when every value is finite; else one problem for the first bad one.
    fn finite(&mut self, key: &str, v: &[f64]) -> bool {
        match v.iter().find(|x| !x.is_finite()) {
            Some(bad) => {
                self.push(key, format!("must be finite, got {bad}"));
                false
            }
            None => true,
        }
    }

    /// The known value of a choice, or a problem (and `fallback`).
    fn choice<T: Copy>(&mut self, key: &str, c: &Choice<T>, fallback: T) -> T {
        c.get().unwrap_or_else(|m| {
            self.push(key, m);
            fallback
        })
    }
}

/// Every number of the resolved scenario that is not finite (`nan`,
/// `inf` in TOML), wherever it is — in keys the run uses or not — as a
/// problem at its dotted key, unless that key already has one.
pub(super) fn non_finite(spec: &ScenarioSpec, p: &mut Problems) {
    fn walk(v: &toml::Value, key: &str, out: &mut Vec<(String, f64)>) {
        match v {
            toml::Value::Float(x) if !x.is_finite() => out.push((key.to_owned(), *x)),
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let sub = if key.is_empty() {
                        k.clone()
                    } else {
                        format!("{key}.{k}")
                    };
                    walk(v, &sub, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(v, &format!("{key}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let Ok(v) = toml::Value::try_from(spec) else {
        return;
    };
    let mut bad = Vec::new();
    walk(&v, "", &mut bad);
    for (key, x) in bad {
        let reported =
            p.0.iter()
                .any(|q| key.starts_with(&q.key) || q.key.starts_with(&key));
        if !reported {
            p.push(&key, format!("{x} is not finite"));
        }
    }
}

/// A number as written by hand (`0.01`, `60`), or in exponent form when
/// that would be long (`1e-300`).
fn short(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Whether `runs` realisations of `steps` steps fit the limits; the
/// message names the limit.
pub(super) fn job_size(steps: f64, runs: u64, l: &LimitsSpec) -> Result<(), String> {
    let r = runs as f64;
    if runs == 0 {
        return Err("must be ≥ 1".into());
    }
    if r > l.max_runs {
        return Err(format!(
            "{runs} realisations is above limits.max_runs = {:.3e} (raise it to run this)",
            l.max_runs
        ));
    }
    if steps * r > l.max_work {
        return Err(format!(
            "{runs} realisations of {steps:.3e} steps is {:.3e} realisation-steps, above \
             limits.max_work = {:.3e} (raise it to run this)",
            steps * r,
            l.max_work
        ));
    }
    Ok(())
}

/// `dt`, the number of steps and the decimation.
pub(super) fn timing(spec: &ScenarioSpec, p: &mut Problems) -> (f64, u64) {
    let dt = spec.dt_s;
    if p.finite("dt_s", &[dt]) && dt <= 0.0 {
        p.push("dt_s", format!("must be > 0, got {dt}"));
    }
    let duration = spec.duration_s;
    if p.finite("duration_s", &[duration]) && dt > 0.0 && duration < dt {
        p.push(
            "duration_s",
            format!("must be at least dt_s = {dt}, got {duration}"),
        );
    }
    if spec.runs == 0 {
        p.push("runs", "must be ≥ 1");
    }
    if spec.output.decimation == 0 {
        p.push("output.decimation", "must be ≥ 1");
    }
    let l = &spec.limits;
    let limits_ok = p.finite("limits.max_steps", &[l.max_steps])
        & p.finite("limits.max_runs", &[l.max_runs])
        & p.finite("limits.max_work", &[l.max_work])
        & p.finite("limits.max_rows", &[l.max_rows]);
    let mut steps = if dt > 0.0 && dt.is_finite() && duration.is_finite() {
        duration / dt + 1e-9
    } else {
        0.0
    };
    if limits_ok {
        if steps.floor() > l.max_steps {
            p.push(
                "duration_s",
                format!(
                    "{} s at dt_s = {} s is {:.3e} steps per realisation, above \
                     limits.max_steps = {:.3e} (raise it to run this)",
                    short(duration),
                    short(dt),
                    steps.floor(),
                    l.max_steps
                ),
            );
            steps = 0.0;
        }
        // (`runs = 0` is reported above, once.)
        if spec.runs > 0
            && let Err(msg) = job_size(steps.floor(), spec.runs, l)
        {
            p.push("runs", msg);
        }
        let decimation = spec.output.decimation.max(1) as f64;
        let rows = (steps.floor() / decimation).floor() + 1.0;
        if rows > l.max_rows {
            p.push(
                "output.decimation",
                format!(
                    "{rows:.3e} rows of rms.csv ({:.3e} steps / decimation {decimation}), above \
                     limits.max_rows = {:.3e}: raise output.decimation (or limits.max_rows)",
                    steps.floor(),
                    l.max_rows
                ),
            );
        }
    }
    (dt, steps.floor() as u64)
}

fn segment(i: usize, s: &SegmentSpec, p: &mut Problems) -> Segment {
    let key = format!("trajectory.segments[{i}]");
    let k = |name: &str| format!("{key}.{name}");
    match s {
        SegmentSpec::Constant {
            duration_s,
            accel_mps2,
            rate_dps,
        } => {
            let ok = p.finite(&k("duration_s"), &[*duration_s])
                & p.finite(&k("accel_mps2"), accel_mps2)
                & p.finite(&k("rate_dps"), rate_dps);
            if ok && *duration_s <= 0.0 {
                p.push(&k("duration_s"), format!("must be > 0, got {duration_s}"));
            }
            Segment::Constant {
                duration: *duration_s,
                accel_nav: Vector3::from(*accel_mps2),
                rate_body: Vector3::from(*rate_dps).map(f64::to_radians),
            }
        }
        SegmentSpec::Coning {
            duration_s,
            accel_mps2,
            half_angle_deg,
            frequency_hz,
        } => {
            let ok = p.finite(&k("duration_s"), &[*duration_s])
                & p.finite(&k("accel_mps2"), accel_mps2)
                & p.finite(&k("half_angle_deg"), &[*half_angle_deg])
                & p.finite(&k("frequency_hz"), &[*frequency_hz]);
            if ok && *duration_s <= 0.0 {
                p.push(&k("duration_s"), format!("must be > 0, got {duration_s}"));
            }
            Segment::Coning {
                duration: *duration_s,
                accel_nav: Vector3::from(*accel_mps2),
                half_angle: half_angle_deg.to_radians(),
                rate: 2.0 * std::f64::consts::PI * frequency_hz,
            }
        }
    }
}

/// The motion and the truth mode.
pub(super) fn trajectory(spec: &ScenarioSpec, p: &mut Problems) -> (Option<Trajectory>, TruthMode) {
    let t = &spec.trajectory;
    let truth = match p.choice("trajectory.truth", &t.truth, TruthName::Analytic) {
        TruthName::Analytic => TruthMode::Analytic,
        TruthName::SameDiscretisation => TruthMode::SameDiscretisation,
    };
    p.finite("trajectory.initial_position_m", &t.initial_position_m);
    p.finite("trajectory.initial_velocity_mps", &t.initial_velocity_mps);
    p.finite("trajectory.gravity_mps2", &t.gravity_mps2);
    let mut q0 = UnitQuaternion::identity();
    if let Some(q) = t.initial_quaternion {
        if p.finite("trajectory.initial_quaternion", &q) {
            let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
            let n = quat.norm();
            if (n - 1.0).abs() > 1e-9 {
                p.push(
                    "trajectory.initial_quaternion",
                    format!("must be unit (norm within 1e-9 of 1), got norm {n}"),
                );
            } else {
                q0 = UnitQuaternion::new_normalize(quat);
            }
        }
    } else if p.finite("trajectory.initial_attitude_deg", &t.initial_attitude_deg) {
        let [y, pi, r] = t.initial_attitude_deg;
        q0 = EulerAngles::from_degrees(y, pi, r).to_quaternion();
    }
    let segments: Vec<Segment> = t
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| segment(i, s, p))
        .collect();
    if segments.is_empty() {
        p.push("trajectory.segments", "at least one segment is needed");
    }
    if !p.0.is_empty() {
        return (None, truth);
    }
    let tr = Trajectory::new(
        Vector3::from(t.initial_position_m),
        Vector3::from(t.initial_velocity_mps),
        q0,
        Vector3::from(t.gravity_mps2),
        segments,
    );
    match tr {
        Ok(tr) => {
            let earth_mode = spec.earth.model == Choice::Known(EarthModelName::Wgs84);
            if !earth_mode && tr.duration() + 1e-9 < spec.duration_s {
                p.push(
                    "duration_s",
                    format!(
                        "{} s is longer than the trajectory's segments ({} s)",
                        spec.duration_s,
                        tr.duration()
                    ),
                );
            }
            (Some(tr), truth)
        }
        Err(e) => {
            p.push("trajectory", e.to_string());
            (None, truth)
        }
    }
}

/// The simulated sensor with every figure (for range warnings), the error
/// terms chosen, and the sensor restricted to them.
pub(super) fn sensor(
    spec: &ScenarioSpec,
    wgs84: bool,
    p: &mut Problems,
) -> (Option<ImuModel>, ErrorTerms, NoisePath) {
    let s = &spec.sensor;
    let terms = match p.choice("sensor.errors", &s.errors, ErrorsName::Ideal) {
        ErrorsName::Ideal => ErrorTerms::NOISE_ONLY,
        ErrorsName::Real => ErrorTerms::PAPER_REAL,
        ErrorsName::All => ErrorTerms::ALL,
    };
    let base: SensorSpec = if s.preset.ends_with(".toml") {
        // A sensor file of the presets' form (relative to the scenario
        // that names it).
        let parsed = super::load::read_small_text(std::path::Path::new(&s.preset))
            .and_then(|text| toml::from_str::<SensorSpec>(&text).map_err(|e| e.to_string()));
        match parsed {
            Ok(spec) => spec,
            Err(e) => {
                p.push(
                    "sensor.preset",
                    format!("the sensor file `{}`: {e}", s.preset),
                );
                return (None, terms, NoisePath::PerStep);
            }
        }
    } else {
        let Some(text) = presets::source(&s.preset) else {
            p.push(
                "sensor.preset",
                format!(
                    "unknown preset `{}`; the presets are {}, or a sensor file `NAME.toml` \
                     (relative to the scenario)",
                    s.preset,
                    presets::names().collect::<Vec<_>>().join(", ")
                ),
            );
            return (None, terms, NoisePath::PerStep);
        };
        toml::from_str(text).expect("presets parse (tested)")
    };
    let top = SensorSpec {
        accel: s.accel.clone(),
        gyro: s.gyro.clone(),
        ..SensorSpec::default()
    };
    let path = noise_path(spec, base.sample_rate_hz, wgs84, p);
    match base.overlay(&top).and_then(|m| m.to_model()) {
        Ok(m) => (Some(m), terms, path),
        Err(errs) => {
            for e in errs {
                p.push(&format!("sensor.{}", e.key), e.message);
            }
            (None, terms, path)
        }
    }
}

/// `sensor.noise_path` and its rate (`sensor.common_rate_hz`, else the
/// sensor file's `sample_rate_hz`).
fn noise_path(
    spec: &ScenarioSpec,
    file_rate: Option<f64>,
    wgs84: bool,
    p: &mut Problems,
) -> NoisePath {
    let s = &spec.sensor;
    let name = p.choice("sensor.noise_path", &s.noise_path, NoisePathName::PerStep);
    if let Some(r) = s.common_rate_hz
        && !(r.is_finite() && r > 0.0)
    {
        p.push(
            "sensor.common_rate_hz",
            format!("must be finite and > 0 Hz, got {r}"),
        );
        return NoisePath::PerStep;
    }
    match name {
        NoisePathName::PerStep => NoisePath::PerStep,
        NoisePathName::Common if wgs84 => {
            p.push(
                "sensor.noise_path",
                "\"common\" is for paper mode; Earth mode simulates the sensor at dt_s (set \
                 noise_path = \"per_step\", or dt_s to the sensor's own interval)",
            );
            NoisePath::PerStep
        }
        NoisePathName::Common => match s.common_rate_hz.or(file_rate) {
            Some(rate_hz) => NoisePath::Common { rate_hz },
            None => {
                p.push(
                    "sensor.common_rate_hz",
                    format!(
                        "noise_path = \"common\" needs a rate: the sensor `{}` gives no \
                         sample_rate_hz; set sensor.common_rate_hz",
                        s.preset
                    ),
                );
                NoisePath::PerStep
            }
        },
    }
}

fn sigma(s: &SigmaSpec) -> Scheme {
    match *s {
        SigmaSpec::Merwe { alpha, beta, kappa } => {
            Scheme::Merwe(MerweScaled { alpha, beta, kappa })
        }
        SigmaSpec::Julier { kappa } => Scheme::Julier(JulierSymmetric { kappa }),
        SigmaSpec::Cubature => Scheme::Cubature(Cubature),
        SigmaSpec::Simplex { w0 } => Scheme::Simplex(SphericalSimplex { w0 }),
    }
}

fn process_noise(f: &FilterSpec, p: &mut Problems) -> ProcessNoise {
    let pn = &f.process_noise;
    let values = [
        ("position_m2_per_s", pn.position_m2_per_s),
        ("velocity_m2_per_s3", pn.velocity_m2_per_s3),
        ("quaternion_per_s", pn.quaternion_per_s),
        ("specific_force_m2_per_s5", pn.specific_force_m2_per_s5),
        ("rate_rad2_per_s3", pn.rate_rad2_per_s3),
        ("accel_scale_factor_per_s", pn.accel_scale_factor_per_s),
        ("gyro_scale_factor_per_s", pn.gyro_scale_factor_per_s),
        ("accel_bias_m2_per_s5", pn.accel_bias_m2_per_s5),
        ("gyro_bias_rad2_per_s3", pn.gyro_bias_rad2_per_s3),
    ];
    for (k, v) in values {
        if !(v.is_finite() && v >= 0.0) {
            p.push(
                &format!("filter.process_noise.{k}"),
                format!("must be finite and ≥ 0, got {v}"),
            );
        }
    }
    ProcessNoise {
        r: pn.position_m2_per_s,
        v: pn.velocity_m2_per_s3,
        q: pn.quaternion_per_s,
        a: pn.specific_force_m2_per_s5,
        w: pn.rate_rad2_per_s3,
        sa: pn.accel_scale_factor_per_s,
        sw: pn.gyro_scale_factor_per_s,
        ba: pn.accel_bias_m2_per_s5,
        bw: pn.gyro_bias_rad2_per_s3,
    }
}

fn initial_sigma(f: &FilterSpec, kind: FilterKind, p: &mut Problems) -> InitialSigma {
    let is = &f.initial_sigma;
    if kind != FilterKind::None {
        for (k, v) in [
            ("position_m", is.position_m),
            ("velocity_mps", is.velocity_mps),
            ("quaternion", is.quaternion),
            ("specific_force_mps2", is.specific_force_mps2),
            ("rate_rad_s", is.rate_rad_s),
            ("accel_scale_factor", is.accel_scale_factor),
            ("gyro_scale_factor", is.gyro_scale_factor),
            ("accel_bias_mps2", is.accel_bias_mps2),
            ("gyro_bias_rad_s", is.gyro_bias_rad_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                p.push(
                    &format!("filter.initial_sigma.{k}"),
                    format!("must be finite and > 0 (P₀ must be positive definite), got {v}"),
                );
            }
        }
    }
    InitialSigma {
        position_m: is.position_m,
        velocity_mps: is.velocity_mps,
        quaternion: is.quaternion,
        specific_force_mps2: is.specific_force_mps2,
        rate_rad_s: is.rate_rad_s,
        accel_scale_factor: is.accel_scale_factor,
        gyro_scale_factor: is.gyro_scale_factor,
        accel_bias_mps2: is.accel_bias_mps2,
        gyro_bias_rad_s: is.gyro_bias_rad_s,
    }
}

/// The white-noise densities the filter assumes: the sensor's unless
/// `filter.assumed_noise` gives them.
fn assumed_noise(
    f: &FilterSpec,
    kind: FilterKind,
    sensor: Option<&ImuModel>,
    p: &mut Problems,
) -> (Vector3<f64>, Vector3<f64>) {
    let assumed = SensorSpec {
        accel: f.assumed_noise.accel.clone(),
        gyro: f.assumed_noise.gyro.clone(),
        ..SensorSpec::default()
    };
    let m = match assumed.to_model() {
        Ok(m) => m,
        Err(errs) => {
            for e in errs {
                p.push(&format!("filter.assumed_noise.{}", e.key), e.message);
            }
            return (Vector3::zeros(), Vector3::zeros());
        }
    };
    let mut out = [Vector3::zeros(); 2];
    for (o, (name, tri, map)) in out.iter_mut().zip([
        ("accel", m.accel(), &f.assumed_noise.accel),
        ("gyro", m.gyro(), &f.assumed_noise.gyro),
    ]) {
        let key = format!("filter.assumed_noise.{name}");
        if tri.restricted(ErrorTerms::NOISE_ONLY) != *tri {
            p.push(&key, "only noise_density_<unit> figures are accepted here");
        }
        let from_sensor = sensor.map(|s| {
            if name == "accel" {
                s.accel().noise_density()
            } else {
                s.gyro().noise_density()
            }
        });
        *o = if map.is_empty() {
            from_sensor.unwrap_or_else(Vector3::zeros)
        } else {
            tri.noise_density()
        };
        if kind != FilterKind::None && sensor.is_some() && o.iter().any(|v| *v <= 0.0) {
            p.push(
                &key,
                format!(
                    "the filter's assumed noise density is zero (R would be singular); \
                     give {key}.noise_density_<unit> or a sensor with noise"
                ),
            );
        }
    }
    (out[0], out[1])
}

/// The filter's settings.
pub(super) fn filter(
    spec: &ScenarioSpec,
    sensor: Option<&ImuModel>,
    wgs84: bool,
    p: &mut Problems,
    warnings: &mut Vec<String>,
) -> FilterSettings {
    let f = &spec.filter;
    let kind = match p.choice("filter.kind", &f.kind, KindName::Ukf) {
        KindName::Ukf => FilterKind::Ukf,
        KindName::Srukf => FilterKind::SquareRootUkf,
        KindName::Ekf => FilterKind::Ekf,
        KindName::None => FilterKind::None,
    };
    // In Earth mode the aided filter's size (15 or 21) is checked with the
    // Earth settings.
    let states = usize::try_from(f.states)
        .ok()
        .and_then(StateSize::from_dim)
        .unwrap_or_else(|| {
            if !wgs84 {
                p.push(
                    "filter.states",
                    format!("must be 16 or 28, got {}", f.states),
                );
            }
            StateSize::Ideal16
        });
    let integrator = match p.choice("filter.integrator", &f.integrator, IntegratorName::Paper) {
        IntegratorName::Paper => Integrator::Paper,
        IntegratorName::Heun => Integrator::Heun,
        IntegratorName::Rk4 => Integrator::Rk4,
    };
    if kind == FilterKind::Ekf && integrator != Integrator::Paper {
        p.push(
            "filter.integrator",
            "the EKF has Jacobians for the \"paper\" integrator only",
        );
    }
    let implementation = match p.choice(
        "filter.implementation",
        &f.implementation,
        ImplementationName::Auto,
    ) {
        ImplementationName::Auto => Implementation::Auto,
        ImplementationName::Reference => Implementation::Reference,
    };
    let initial_error = match p.choice(
        "filter.initial_error",
        &f.initial_error,
        InitialErrorName::Auto,
    ) {
        InitialErrorName::Auto => None,
        InitialErrorName::Random => Some(InitialError::Random),
        InitialErrorName::Zero => Some(InitialError::Zero),
    };
    let sensor_start = match p.choice(
        "filter.initial_sensor_errors",
        &f.initial_sensor_errors,
        SensorStartName::PriorMean,
    ) {
        SensorStartName::PriorMean => SensorStart::PriorMean,
        SensorStartName::Calibrated => SensorStart::Calibrated,
        SensorStartName::Exact => SensorStart::Exact,
    };
    let sigma = sigma(&f.sigma_points);
    let set = match (wgs84, states) {
        (true, _) => Ok(Vec::new()),
        (false, StateSize::Ideal16) => sigma.sigma_set::<16>().map(|s| s.warnings().to_vec()),
        (false, StateSize::Real28) => sigma.sigma_set::<28>().map(|s| s.warnings().to_vec()),
    };
    match set {
        Ok(w) => warnings.extend(w),
        Err(e) => p.push("filter.sigma_points", e.to_string()),
    }
    let process_noise = process_noise(f, p);
    let initial_sigma = initial_sigma(f, kind, p);
    let (accel_density, gyro_density) = assumed_noise(f, kind, sensor, p);
    FilterSettings {
        kind,
        states,
        integrator,
        sigma,
        process_noise,
        initial_sigma,
        initial_error,
        sensor_start,
        accel_density,
        gyro_density,
        linear_shortcut: f.linear_shortcut,
        implementation,
    }
}

/// Warnings when the motion exceeds the sensor's range.
pub(super) fn range_warnings(
    spec: &ScenarioSpec,
    tr: &Trajectory,
    full: &ImuModel,
    terms: ErrorTerms,
    dt: f64,
) -> Vec<String> {
    let mut warnings = Vec::new();
    let (pf, pw) = tr.peak_signals_until(dt.max(spec.duration_s / 2000.0), spec.duration_s);
    for (name, peak, range, unit, scale) in [
        ("accelerometer", pf, full.accel().range(), "m/s²", 1.0),
        (
            "gyro",
            pw,
            full.gyro().range(),
            "°/s",
            180.0 / std::f64::consts::PI,
        ),
    ] {
        if let Some(r) = range
            && peak > r
        {
            let errors = toml::Value::try_from(&spec.sensor.errors)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            warnings.push(format!(
                "the motion needs {:.3} {unit} on an {name} axis, beyond the {} range of ±{:.3} {unit}{}",
                peak * scale,
                spec.sensor.preset,
                r * scale,
                if terms.saturation {
                    "; the output saturates".to_owned()
                } else {
                    format!(" (saturation is not simulated with sensor.errors = \"{errors}\")")
                }
            ));
        }
    }
    warnings
}

/// The Earth mode's settings (`earth.model = "wgs84"`), or `None` for the
/// flat paper mode.
pub(super) fn earth(
    spec: &ScenarioSpec,
    filter: &FilterSettings,
    sensor: Option<&ImuModel>,
    dt: f64,
    p: &mut Problems,
    warnings: &mut Vec<String>,
) -> Option<EarthSettings> {
    let e = &spec.earth;
    let model = p.choice("earth.model", &e.model, EarthModelName::Flat);
    let vertical = match p.choice("earth.vertical", &e.vertical, VerticalName::Free) {
        VerticalName::Free => VerticalChannel::Free,
        VerticalName::Fixed => VerticalChannel::Fixed,
    };
    let output = match p.choice("imu.output", &spec.imu.output, ImuOutputName::Increments) {
        ImuOutputName::Rates => ImuKind::Rates,
        ImuOutputName::Increments => ImuKind::Increments,
    };
    if model == EarthModelName::Flat {
        return None;
    }
    let aided = aided_filter(spec, filter, sensor, p, warnings);
    for (k, v) in [
        ("earth.initial_position_sigma_m", e.initial_position_sigma_m),
        (
            "earth.initial_velocity_sigma_mps",
            e.initial_velocity_sigma_mps,
        ),
        (
            "earth.initial_attitude_sigma_deg",
            e.initial_attitude_sigma_deg,
        ),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            p.push(k, format!("must be finite and ≥ 0, got {v}"));
        }
    }
    let m = &spec.motion;
    let ok = p.finite("motion.lat_deg", &[m.lat_deg])
        & p.finite("motion.lon_deg", &[m.lon_deg])
        & p.finite("motion.h_m", &[m.h_m])
        & p.finite("motion.velocity_body_mps", &m.velocity_body_mps)
        & p.finite("motion.roll_deg", &[m.roll_deg, m.pitch_deg, m.yaw_deg])
        & p.finite("motion.start_gps_s", &[m.start_gps_s]);
    if ok && !(-90.0..=90.0).contains(&m.lat_deg) {
        p.push(
            "motion.lat_deg",
            format!("must be in [−90, 90], got {}", m.lat_deg),
        );
    }
    if ok && !(-1.0e4..=1.0e6).contains(&m.h_m) {
        p.push(
            "motion.h_m",
            format!("must be between −10 km and 1000 km, got {} m", m.h_m),
        );
    }
    let mut segments = Vec::new();
    let mut pitch = m.pitch_deg;
    for (i, s) in m.segments.iter().enumerate() {
        let key = |n: &str| format!("motion.segments[{i}].{n}");
        let ok = p.finite(&key("duration_s"), &[s.duration_s])
            & p.finite(&key("accel_body_mps2"), &s.accel_body_mps2)
            & p.finite(&key("euler_rate_dps"), &s.euler_rate_dps);
        if ok && s.duration_s <= 0.0 {
            p.push(
                &key("duration_s"),
                format!("must be > 0, got {}", s.duration_s),
            );
        }
        pitch += s.euler_rate_dps[1] * s.duration_s;
        if ok && pitch.abs() >= 89.0 {
            p.push(
                &key("euler_rate_dps"),
                format!(
                    "the pitch reaches {pitch:.2}° at the end of this segment: it must stay within ±89° \
                     (Euler angles are singular at ±90°)"
                ),
            );
        }
        let osc = (s.oscillation_hz != 0.0 || s.oscillation_deg != [0.0; 3]).then(|| {
            if !(s.oscillation_hz.is_finite() && s.oscillation_hz > 0.0) {
                p.push(
                    &key("oscillation_hz"),
                    format!(
                        "must be finite and > 0 with an oscillation, got {}",
                        s.oscillation_hz
                    ),
                );
            }
            p.finite(&key("oscillation_deg"), &s.oscillation_deg);
            p.finite(&key("oscillation_phase_deg"), &s.oscillation_phase_deg);
            Oscillation {
                amplitude: Vector3::from(s.oscillation_deg).map(f64::to_radians),
                frequency_hz: s.oscillation_hz,
                phase: Vector3::from(s.oscillation_phase_deg).map(f64::to_radians),
            }
        });
        if ok
            && pitch.abs() + 2.0 * s.oscillation_deg[1].abs() >= 89.0
            && s.oscillation_deg[1] != 0.0
        {
            p.push(
                &key("oscillation_deg"),
                "the pitch oscillation takes the pitch beyond ±89° (Euler angles are singular at ±90°)",
            );
        }
        segments.push(ProfileSegment {
            duration: s.duration_s,
            accel_body: Vector3::from(s.accel_body_mps2),
            euler_rate: Vector3::from(s.euler_rate_dps).map(f64::to_radians),
            oscillation: osc,
        });
    }
    if m.pitch_deg.abs() >= 89.0 {
        p.push("motion.pitch_deg", "must stay within ±89°");
    }
    if segments.is_empty() {
        p.push("motion.segments", "at least one segment is needed");
    }
    let profile = match Profile::new(segments) {
        Ok(pr) => {
            if pr.duration() + 1e-9 < spec.duration_s {
                p.push(
                    "duration_s",
                    format!(
                        "{} s is longer than the motion's segments ({} s)",
                        spec.duration_s,
                        pr.duration()
                    ),
                );
            }
            Some(pr)
        }
        Err(msg) => {
            p.push("motion.segments", msg);
            None
        }
    };
    let imu = &spec.imu;
    p.finite("imu.mount_rpy_deg", &imu.mount_rpy_deg);
    p.finite("imu.time_offset_s", &[imu.time_offset_s]);
    let [r, pi, y] = imu.mount_rpy_deg;
    let mount = EulerAngles::from_degrees(y, pi, r).to_matrix();
    let gnss = gnss(spec, dt, p);
    let lever_arm = lever_arm(spec, p);
    let aiding = aiding(spec, p);
    let log = log(spec, p);
    let start_mode = start_mode(spec, p);
    let constraints = constraints(spec, p);
    Some(EarthSettings {
        start: MotionStart {
            pos: Geodetic::from_degrees(m.lat_deg, m.lon_deg, m.h_m),
            velocity_body: Vector3::from(m.velocity_body_mps),
            roll_pitch_yaw: Vector3::new(m.roll_deg, m.pitch_deg, m.yaw_deg).map(f64::to_radians),
        },
        profile: profile?,
        mechanization: Mechanization {
            vertical,
            corrections: corrections(&imu.corrections, p),
        },
        output,
        mount,
        time_offset_s: imu.time_offset_s,
        start_gps_s: m.start_gps_s,
        initial_sigma: [
            e.initial_position_sigma_m,
            e.initial_velocity_sigma_mps,
            e.initial_attitude_sigma_deg.to_radians(),
        ],
        lever_arm,
        gnss,
        aiding,
        log,
        start_mode,
        filter: aided,
        constraints,
    })
}

fn corrections(names: &[String], p: &mut Problems) -> Corrections {
    let mut c = Corrections {
        coning: false,
        sculling: false,
        rotation: false,
    };
    for n in names {
        match n.as_str() {
            "coning" => c.coning = true,
            "sculling" => c.sculling = true,
            "rotation" => c.rotation = true,
            other => p.push(
                "imu.corrections",
                format!("unknown correction `{other}`; expected coning, sculling, rotation"),
            ),
        }
    }
    c
}

/// The longest lever arm taken for real, m.
const MAX_LEVER_ARM_M: f64 = 50.0;

fn lever_arm(spec: &ScenarioSpec, p: &mut Problems) -> Vector3<f64> {
    let g = &spec.gnss;
    let arm = Vector3::from(g.lever_arm_m);
    if p.finite("gnss.lever_arm_m", &g.lever_arm_m) && arm.norm() > MAX_LEVER_ARM_M {
        p.push(
            "gnss.lever_arm_m",
            format!(
                "|l| = {:.1} m is not a lever arm on a vehicle (limit {MAX_LEVER_ARM_M} m): \
                 it is in metres, body axes forward, right, down",
                arm.norm()
            ),
        );
    }
    arm
}

fn gnss(spec: &ScenarioSpec, dt: f64, p: &mut Problems) -> Option<GnssSettings> {
    let g = &spec.gnss;
    let ok = p.finite("gnss.rate_hz", &[g.rate_hz]);
    for (k, v) in [
        ("gnss.sigma_horizontal_m", g.sigma_horizontal_m),
        ("gnss.sigma_vertical_m", g.sigma_vertical_m),
        ("gnss.sigma_velocity_mps", g.sigma_velocity_mps),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            p.push(k, format!("must be finite and ≥ 0, got {v}"));
        }
    }
    if !ok || g.rate_hz <= 0.0 {
        if g.rate_hz < 0.0 {
            p.push("gnss.rate_hz", format!("must be ≥ 0, got {}", g.rate_hz));
        }
        return None;
    }
    let period = 1.0 / g.rate_hz;
    let steps = (period / dt).round();
    if dt > 0.0 && (steps < 1.0 || (steps * dt - period).abs() > 1e-9 * period) {
        p.push(
            "gnss.rate_hz",
            format!(
                "the GNSS period {period} s must be a whole number of IMU intervals (dt_s = {dt})"
            ),
        );
        return None;
    }
    Some(GnssSettings {
        every: steps as u64,
        sigma_horizontal_m: g.sigma_horizontal_m,
        sigma_vertical_m: g.sigma_vertical_m,
        sigma_velocity_mps: g.sigma_velocity_mps,
    })
}

fn aiding(spec: &ScenarioSpec, p: &mut Problems) -> AidingSettings {
    let g = &spec.gnss;
    for (k, v) in [
        ("gnss.float_sigma_factor", g.float_sigma_factor),
        ("gnss.single_sigma_factor", g.single_sigma_factor),
    ] {
        if !(v.is_finite() && v >= 1.0) {
            p.push(
                k,
                format!("must be finite and ≥ 1 (it inflates σ), got {v}"),
            );
        }
    }
    for (k, v) in [
        ("gnss.position_sigma_floor_m", g.position_sigma_floor_m),
        ("gnss.velocity_sigma_floor_mps", g.velocity_sigma_floor_mps),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            p.push(k, format!("must be finite and ≥ 0, got {v}"));
        }
    }
    if !(g.velocity_latency_s.is_finite() && (0.0..=1.0).contains(&g.velocity_latency_s)) {
        p.push(
            "gnss.velocity_latency_s",
            format!(
                "must be between 0 and 1 s (the navigator keeps about a second of its velocity), got {}",
                g.velocity_latency_s
            ),
        );
    }
    if !(g.gate_probability > 0.0 && g.gate_probability <= 1.0) {
        p.push(
            "gnss.gate_probability",
            format!("must be in (0, 1] (1: no gate), got {}", g.gate_probability),
        );
    }
    let o = &g.outages;
    let periodic = o.length_s != 0.0;
    let ok = p.finite("gnss.outages.start_s", &[o.start_s])
        & p.finite("gnss.outages.length_s", &[o.length_s])
        & p.finite("gnss.outages.period_s", &[o.period_s])
        & p.finite("gnss.outages.end_margin_s", &[o.end_margin_s]);
    for (i, w) in o.list.iter().enumerate() {
        if p.finite(&format!("gnss.outages.list[{i}]"), w) && w[1] <= w[0] {
            p.push(
                &format!("gnss.outages.list[{i}]"),
                format!("must be [start, end] with end > start, got {w:?}"),
            );
        }
    }
    let outages = if periodic {
        if !o.list.is_empty() {
            p.push(
                "gnss.outages",
                "give either periodic outages (length_s > 0) or a list, not both \
                 (a scenario inheriting periodic ones sets length_s = 0 to use a list)",
            );
        }
        if ok && o.length_s < 0.0 {
            p.push(
                "gnss.outages.length_s",
                format!("must be ≥ 0, got {}", o.length_s),
            );
        }
        if ok && o.period_s < o.length_s {
            p.push(
                "gnss.outages.period_s",
                format!(
                    "must be at least length_s ({} s), got {}",
                    o.length_s, o.period_s
                ),
            );
        }
        if ok && o.end_margin_s < 0.0 {
            p.push(
                "gnss.outages.end_margin_s",
                format!("must be ≥ 0, got {}", o.end_margin_s),
            );
        }
        Outages::Periodic {
            start: o.start_s,
            length: o.length_s,
            period: o.period_s,
            end_margin: o.end_margin_s,
        }
    } else if o.list.is_empty() {
        Outages::None
    } else {
        Outages::List(o.list.iter().map(|w| (w[0], w[1])).collect())
    };
    AidingSettings {
        use_velocity: g.use_velocity,
        velocity_latency_s: g.velocity_latency_s,
        float_sigma_factor: g.float_sigma_factor,
        single_sigma_factor: g.single_sigma_factor,
        position_sigma_floor_m: g.position_sigma_floor_m,
        velocity_sigma_floor_mps: g.velocity_sigma_floor_mps,
        gate_probability: g.gate_probability,
        outages,
    }
}

fn log(spec: &ScenarioSpec, p: &mut Problems) -> LogSettings {
    let l = &spec.log;
    let path = |v: &str| (!v.is_empty()).then(|| PathBuf::from(v));
    p.finite("log.imu_start_gps_s", &[l.imu_start_gps_s]);
    if !l.imu_timetag.is_empty() && l.imu.is_empty() {
        p.push(
            "log.imu_timetag",
            "needs the raw IMU CSV it belongs to in log.imu",
        );
    }
    LogSettings {
        imu: path(&l.imu),
        imu_timetag: path(&l.imu_timetag),
        imu_repeats: match p.choice("log.imu_repeats", &l.imu_repeats, RepeatsName::Keep) {
            RepeatsName::Keep => sins_logs::timetag::Repeats::Keep,
            RepeatsName::Respace => sins_logs::timetag::Repeats::Respace,
        },
        imu_start_gps_s: l.imu_start_gps_s,
        gps_week: l.gps_week,
        gnss: path(&l.gnss),
        truth: path(&l.truth),
    }
}

fn constraints(spec: &ScenarioSpec, p: &mut Problems) -> Constraints {
    let c = &spec.constraints;
    let ok = p.finite("constraints.nhc_rate_hz", &[c.nhc_rate_hz])
        & p.finite("constraints.nhc_sigma_mps", &c.nhc_sigma_mps)
        & p.finite("constraints.nhc_lever_m", &c.nhc_lever_m)
        & p.finite(
            "constraints.nhc_max_yaw_rate_dps",
            &[c.nhc_max_yaw_rate_dps],
        );
    if ok && c.nhc {
        if c.nhc_rate_hz <= 0.0 {
            p.push(
                "constraints.nhc_rate_hz",
                format!("must be > 0, got {}", c.nhc_rate_hz),
            );
        }
        if c.nhc_sigma_mps.iter().any(|s| *s <= 0.0) {
            p.push(
                "constraints.nhc_sigma_mps",
                format!("must be > 0 (lateral, vertical), got {:?}", c.nhc_sigma_mps),
            );
        }
        if Vector3::from(c.nhc_lever_m).norm() > MAX_LEVER_ARM_M {
            p.push(
                "constraints.nhc_lever_m",
                format!("is not a lever arm on a vehicle (limit {MAX_LEVER_ARM_M} m)"),
            );
        }
        if c.nhc_max_yaw_rate_dps <= 0.0 {
            p.push(
                "constraints.nhc_max_yaw_rate_dps",
                format!("must be > 0, got {}", c.nhc_max_yaw_rate_dps),
            );
        }
    }
    let still_keys = [
        ("constraints.zupt_rate_hz", c.zupt_rate_hz),
        ("constraints.zupt_sigma_mps", c.zupt_sigma_mps),
        ("constraints.still_window_s", c.still_window_s),
        (
            "constraints.still_accel_sigma_mps2",
            c.still_accel_sigma_mps2,
        ),
        ("constraints.still_gyro_rms_dps", c.still_gyro_rms_dps),
        ("constraints.still_gnss_speed_mps", c.still_gnss_speed_mps),
    ];
    let odo_ok = p.finite("constraints.odometer_rate_hz", &[c.odometer_rate_hz])
        & p.finite("constraints.odometer_sigma_mps", &[c.odometer_sigma_mps]);
    if odo_ok && c.odometer {
        for (k, v) in [
            ("constraints.odometer_rate_hz", c.odometer_rate_hz),
            ("constraints.odometer_sigma_mps", c.odometer_sigma_mps),
        ] {
            if v <= 0.0 {
                p.push(k, format!("must be > 0, got {v}"));
            }
        }
    }
    let mut still_ok = p.finite("constraints.zaru_sigma_dps", &[c.zaru_sigma_dps]);
    for (k, v) in still_keys {
        still_ok &= p.finite(k, &[v]);
    }
    if still_ok && (c.zupt || c.zaru || spec.aided.fine_align_s > 0.0) {
        for (k, v) in still_keys {
            if k.starts_with("constraints.still_") && !(c.zupt || c.zaru) {
                continue;
            }
            if v <= 0.0 {
                p.push(k, format!("must be > 0, got {v}"));
            }
        }
        if c.zaru_sigma_dps < 0.0 {
            p.push(
                "constraints.zaru_sigma_dps",
                format!(
                    "must be ≥ 0 (0: from the noise density), got {}",
                    c.zaru_sigma_dps
                ),
            );
        }
        if c.still_window_s > 60.0 {
            p.push(
                "constraints.still_window_s",
                format!("must be at most 60 s, got {}", c.still_window_s),
            );
        }
    }
    Constraints {
        zupt: c.zupt.then_some((c.zupt_rate_hz, c.zupt_sigma_mps)),
        fine_zupt: (c.zupt_rate_hz, c.zupt_sigma_mps),
        odometer: c
            .odometer
            .then_some((c.odometer_rate_hz, c.odometer_sigma_mps)),
        odometer_lever: Vector3::from(c.nhc_lever_m),
        zaru: c.zaru.then(|| c.zaru_sigma_dps.to_radians()),
        still: Still {
            window_s: c.still_window_s,
            accel_sigma: c.still_accel_sigma_mps2,
            gyro_rms: c.still_gyro_rms_dps.to_radians(),
            gnss_speed: c.still_gnss_speed_mps,
        },
        nhc: c.nhc.then(|| Nhc {
            rate_hz: c.nhc_rate_hz,
            sigma: nalgebra::Vector2::from(c.nhc_sigma_mps),
            lever: Vector3::from(c.nhc_lever_m),
            max_yaw_rate: c.nhc_max_yaw_rate_dps.to_radians(),
        }),
    }
}

fn start_mode(spec: &ScenarioSpec, p: &mut Problems) -> AidedStart {
    let a = &spec.aided;
    let from_truth = p.choice("aided.start", &a.start, StartName::Align) == StartName::Truth;
    for (k, v) in [
        ("aided.static_speed_mps", a.static_speed_mps),
        ("aided.yaw_speed_mps", a.yaw_speed_mps),
        ("aided.course_sigma_deg", a.course_sigma_deg),
        ("aided.level_sigma_deg", a.level_sigma_deg),
        (
            "aided.gyrocompass_max_sigma_deg",
            a.gyrocompass_max_sigma_deg,
        ),
        ("aided.fine_align_s", a.fine_align_s),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            p.push(k, format!("must be finite and ≥ 0, got {v}"));
        }
    }
    if a.yaw_speed_mps <= a.static_speed_mps {
        p.push(
            "aided.yaw_speed_mps",
            format!(
                "must exceed aided.static_speed_mps ({} m/s), got {}",
                a.static_speed_mps, a.yaw_speed_mps
            ),
        );
    }
    if from_truth && spec.log.truth.is_empty() {
        p.push("aided.start", "\"truth\" needs a truth file in log.truth");
    }
    AidedStart {
        from_truth,
        static_speed_mps: a.static_speed_mps,
        yaw_speed_mps: a.yaw_speed_mps,
        course_sigma: a.course_sigma_deg.to_radians(),
        level_sigma: a.level_sigma_deg.to_radians(),
        gyrocompass_max_sigma: a.gyrocompass_max_sigma_deg.to_radians(),
        fine_align_s: a.fine_align_s,
    }
}

/// The aided filter of an Earth scenario (`None` for `filter.kind = "none"`).
fn aided_filter(
    spec: &ScenarioSpec,
    filter: &FilterSettings,
    sensor: Option<&ImuModel>,
    p: &mut Problems,
    warnings: &mut Vec<String>,
) -> Option<AidedFilter> {
    if filter.kind == FilterKind::None {
        return None;
    }
    let states = spec.filter.states;
    if states != 15 && states != 21 {
        p.push(
            "filter.states",
            format!(
                "with earth.model = \"wgs84\" the aided filter (filter.kind = \"{}\") has 15 \
                 error states (position, velocity, attitude, gyro and accelerometer biases) or 21 \
                 (and the scale factors), got {states}; filter.kind = \"none\" navigates free \
                 inertial",
                filter.kind.name()
            ),
        );
        return None;
    }
    let set = if states == 15 {
        filter
            .sigma
            .sigma_set::<15>()
            .map(|s| s.warnings().to_vec())
    } else {
        filter
            .sigma
            .sigma_set::<21>()
            .map(|s| s.warnings().to_vec())
    };
    match set {
        Ok(w) => warnings.extend(w),
        Err(e) => p.push("filter.sigma_points", e.to_string()),
    }
    let mut noise = ImuNoise::from_model(sensor?);
    noise.accel.density = filter.accel_density;
    noise.gyro.density = filter.gyro_density;
    Some(AidedFilter {
        kind: filter.kind,
        states: states as usize,
        sigma: filter.sigma,
        noise,
    })
}
