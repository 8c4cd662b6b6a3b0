//! Stage two: the validated scenario, every value checked and typed.

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use sins_attitude::EulerAngles;
use sins_imu::{ErrorTerms, ImuModel, SensorSpec, presets};
use sins_strapdown::{Integrator, ProcessNoise, Segment, Trajectory};
use sins_ukf::{Cubature, JulierSymmetric, MerweScaled, SigmaScheme, SphericalSimplex};

use crate::error::ScenarioError;
use crate::spec::{InitialSigmaSpec, ScenarioSpec, SegmentSpec, load, parse};

/// Which filter runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterKind {
    /// Unscented Kalman filter.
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

/// How the truth is made (spec §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TruthMode {
    /// The exact motion.
    Analytic,
    /// Propagated with the filter's integrator from the exact IMU samples.
    SameDiscretisation,
}

/// The sigma-point scheme chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SigmaChoice {
    /// Scaled (Van der Merwe).
    Merwe(MerweScaled),
    /// Julier's symmetric set.
    Julier(JulierSymmetric),
    /// Spherical cubature.
    Cubature,
    /// Spherical simplex.
    Simplex(SphericalSimplex),
}

/// A validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The resolved raw scenario (every default filled in).
    pub spec: ScenarioSpec,
    /// Sample interval, s.
    pub dt: f64,
    /// Filter steps per realisation: samples at `t_1 … t_steps`.
    pub steps: u64,
    /// The motion.
    pub trajectory: Trajectory,
    /// Truth mode.
    pub truth: TruthMode,
    /// The simulated sensor, restricted to the chosen error terms.
    pub sensor: ImuModel,
    /// Filter kind.
    pub kind: FilterKind,
    /// 16 or 28.
    pub states: usize,
    /// Integrator of the filter's process model (and of `filter = "none"`).
    pub integrator: Integrator,
    /// Sigma points.
    pub sigma: SigmaChoice,
    /// Process-noise densities.
    pub process_noise: ProcessNoise,
    /// Initial standard deviations (SI).
    pub initial_sigma: InitialSigmaSpec,
    /// Whether `x̂₀` is perturbed by `N(0, P₀)`: `Some(true)` / `Some(false)`
    /// as the file says, `None` for `"auto"` (random in `run`, zero in
    /// `navigate`).
    pub random_initial_error: Option<bool>,
    /// Whether a 28-state filter starts from calibrated sensor errors.
    pub calibrated: bool,
    /// Accelerometer noise density the filter assumes, m/s²/√Hz.
    pub assumed_accel_density: Vector3<f64>,
    /// Gyro noise density the filter assumes, rad/s/√Hz.
    pub assumed_gyro_density: Vector3<f64>,
    /// Closed-form linear update.
    pub linear_shortcut: bool,
    /// Whether the fast path may run (`filter.implementation = "auto"`).
    pub fast: bool,
    /// Rows of `rms.csv` every this many steps.
    pub decimation: u64,
    /// Things worth saying that are not errors (e.g. the motion exceeds the
    /// sensor's range).
    pub warnings: Vec<String>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let spec = load(path)?;
        Self::from_spec(spec, path)
    }

    /// Parses and validates scenario text (no `base`).
    pub fn from_text(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let spec = parse(text, origin)?;
        Self::from_spec(spec, origin)
    }

    /// Validates a raw scenario, reporting every problem at once.
    pub fn from_spec(spec: ScenarioSpec, origin: &Path) -> Result<Self, ScenarioError> {
        let mut p: Vec<String> = Vec::new();
        let finite = |key: &str, v: &[f64], p: &mut Vec<String>| -> bool {
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                p.push(format!("{key}: must be finite, got {bad}"));
                false
            } else {
                true
            }
        };
        let dt = spec.dt_s;
        if finite("dt_s", &[dt], &mut p) && dt <= 0.0 {
            p.push(format!("dt_s: must be > 0, got {dt}"));
        }
        let duration = spec.duration_s;
        if finite("duration_s", &[duration], &mut p) && dt > 0.0 && duration < dt {
            p.push(format!(
                "duration_s: must be at least dt_s = {dt}, got {duration}"
            ));
        }
        if spec.runs == 0 {
            p.push("runs: must be ≥ 1".into());
        }
        if spec.output.decimation == 0 {
            p.push("output.decimation: must be ≥ 1".into());
        }
        let steps = if dt > 0.0 && dt.is_finite() && duration.is_finite() {
            (duration / dt + 1e-9).floor() as u64
        } else {
            0
        };

        // Trajectory.
        let t = &spec.trajectory;
        let truth = match t.truth.as_str() {
            "analytic" => TruthMode::Analytic,
            "same_discretisation" => TruthMode::SameDiscretisation,
            other => {
                p.push(format!(
                    "trajectory.truth: unknown `{other}`; expected \"analytic\" or \"same_discretisation\""
                ));
                TruthMode::Analytic
            }
        };
        finite(
            "trajectory.initial_position_m",
            &t.initial_position_m,
            &mut p,
        );
        finite(
            "trajectory.initial_velocity_mps",
            &t.initial_velocity_mps,
            &mut p,
        );
        finite("trajectory.gravity_mps2", &t.gravity_mps2, &mut p);
        let mut q0 = UnitQuaternion::identity();
        if let Some(q) = t.initial_quaternion {
            if finite("trajectory.initial_quaternion", &q, &mut p) {
                let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
                let n = quat.norm();
                if (n - 1.0).abs() > 1e-9 {
                    p.push(format!(
                        "trajectory.initial_quaternion: must be unit (norm within 1e-9 of 1), got norm {n}"
                    ));
                } else {
                    q0 = UnitQuaternion::new_normalize(quat);
                }
            }
        } else if finite(
            "trajectory.initial_attitude_deg",
            &t.initial_attitude_deg,
            &mut p,
        ) {
            let [y, pi, r] = t.initial_attitude_deg;
            q0 = EulerAngles::from_degrees(y, pi, r).to_quaternion();
        }
        let mut segments = Vec::new();
        for (i, s) in t.segments.iter().enumerate() {
            let key = format!("trajectory.segments[{i}]");
            match s {
                SegmentSpec::Constant {
                    duration_s,
                    accel_mps2,
                    rate_dps,
                } => {
                    let ok = finite(&format!("{key}.duration_s"), &[*duration_s], &mut p)
                        & finite(&format!("{key}.accel_mps2"), accel_mps2, &mut p)
                        & finite(&format!("{key}.rate_dps"), rate_dps, &mut p);
                    if ok && *duration_s <= 0.0 {
                        p.push(format!("{key}.duration_s: must be > 0, got {duration_s}"));
                    }
                    segments.push(Segment::Constant {
                        duration: *duration_s,
                        accel_nav: Vector3::from(*accel_mps2),
                        rate_body: Vector3::from(*rate_dps).map(f64::to_radians),
                    });
                }
                SegmentSpec::Coning {
                    duration_s,
                    accel_mps2,
                    half_angle_deg,
                    frequency_hz,
                } => {
                    let ok = finite(&format!("{key}.duration_s"), &[*duration_s], &mut p)
                        & finite(&format!("{key}.accel_mps2"), accel_mps2, &mut p)
                        & finite(&format!("{key}.half_angle_deg"), &[*half_angle_deg], &mut p)
                        & finite(&format!("{key}.frequency_hz"), &[*frequency_hz], &mut p);
                    if ok && *duration_s <= 0.0 {
                        p.push(format!("{key}.duration_s: must be > 0, got {duration_s}"));
                    }
                    segments.push(Segment::Coning {
                        duration: *duration_s,
                        accel_nav: Vector3::from(*accel_mps2),
                        half_angle: half_angle_deg.to_radians(),
                        rate: 2.0 * std::f64::consts::PI * frequency_hz,
                    });
                }
            }
        }
        if segments.is_empty() {
            p.push("trajectory.segments: at least one segment is needed".into());
        }
        let trajectory = if p.is_empty() {
            match Trajectory::new(
                Vector3::from(t.initial_position_m),
                Vector3::from(t.initial_velocity_mps),
                q0,
                Vector3::from(t.gravity_mps2),
                segments,
            ) {
                Ok(tr) => Some(tr),
                Err(e) => {
                    p.push(format!("trajectory: {e}"));
                    None
                }
            }
        } else {
            None
        };
        if let Some(tr) = &trajectory
            && tr.duration() + 1e-9 < duration
        {
            p.push(format!(
                "duration_s: {duration} s is longer than the trajectory's segments ({} s)",
                tr.duration()
            ));
        }

        // Sensor.
        let s = &spec.sensor;
        let terms = match s.errors.as_str() {
            "ideal" => ErrorTerms::NOISE_ONLY,
            "real" => ErrorTerms::PAPER_REAL,
            "all" => ErrorTerms::ALL,
            other => {
                p.push(format!(
                    "sensor.errors: unknown `{other}`; expected \"ideal\", \"real\" or \"all\""
                ));
                ErrorTerms::NOISE_ONLY
            }
        };
        let sensor = match presets::source(&s.preset) {
            None => {
                p.push(format!(
                    "sensor.preset: unknown preset `{}`; the presets are {}",
                    s.preset,
                    presets::names().collect::<Vec<_>>().join(", ")
                ));
                None
            }
            Some(text) => {
                let base: SensorSpec = toml::from_str(text).expect("presets parse (tested)");
                let top = SensorSpec {
                    accel: s.accel.clone(),
                    gyro: s.gyro.clone(),
                    ..SensorSpec::default()
                };
                match base.overlay(&top).and_then(|m| m.to_model()) {
                    Ok(m) => Some(m),
                    Err(errs) => {
                        p.extend(errs.iter().map(|e| format!("sensor.{e}")));
                        None
                    }
                }
            }
        };
        let full_sensor = sensor.clone();
        let sensor = sensor.map(|m| m.restricted(terms));

        // Filter.
        let f = &spec.filter;
        let kind = match f.kind.as_str() {
            "ukf" => FilterKind::Ukf,
            "srukf" => FilterKind::SquareRootUkf,
            "ekf" => FilterKind::Ekf,
            "none" => FilterKind::None,
            other => {
                p.push(format!(
                    "filter.kind: unknown `{other}`; expected \"ukf\", \"srukf\", \"ekf\" or \"none\""
                ));
                FilterKind::Ukf
            }
        };
        let states = match f.states {
            16 => 16,
            28 => 28,
            other => {
                p.push(format!("filter.states: must be 16 or 28, got {other}"));
                16
            }
        };
        let integrator: Integrator = f.integrator.parse().unwrap_or_else(|e: String| {
            p.push(format!("filter.integrator: {e}"));
            Integrator::Paper
        });
        if kind == FilterKind::Ekf && integrator != Integrator::Paper {
            p.push(
                "filter.integrator: the EKF has Jacobians for the \"paper\" integrator only".into(),
            );
        }
        let fast = match f.implementation.as_str() {
            "auto" => true,
            "reference" => false,
            other => {
                p.push(format!(
                    "filter.implementation: unknown `{other}`; expected \"auto\" or \"reference\""
                ));
                true
            }
        };
        let random_initial_error = match f.initial_error.as_str() {
            "random" => Some(true),
            "zero" => Some(false),
            "auto" => None,
            other => {
                p.push(format!(
                    "filter.initial_error: unknown `{other}`; expected \"auto\", \"random\" or \"zero\""
                ));
                None
            }
        };
        let calibrated = match f.initial_sensor_errors.as_str() {
            "prior_mean" => false,
            "calibrated" => true,
            other => {
                p.push(format!(
                    "filter.initial_sensor_errors: unknown `{other}`; expected \"prior_mean\" or \"calibrated\""
                ));
                false
            }
        };
        let sp = &f.sigma_points;
        let sigma = match sp.scheme.as_str() {
            "merwe" => SigmaChoice::Merwe(MerweScaled {
                alpha: sp.alpha,
                beta: sp.beta,
                kappa: sp.kappa,
            }),
            "julier" => SigmaChoice::Julier(JulierSymmetric { kappa: sp.kappa }),
            "cubature" => SigmaChoice::Cubature,
            "simplex" => SigmaChoice::Simplex(SphericalSimplex { w0: sp.w0 }),
            other => {
                p.push(format!(
                    "filter.sigma_points.scheme: unknown `{other}`; expected \"merwe\", \"julier\", \"cubature\" or \"simplex\""
                ));
                SigmaChoice::Cubature
            }
        };
        let mut warnings = Vec::new();
        if let Err(e) = check_sigma(sigma, states, &mut warnings) {
            p.push(format!("filter.sigma_points: {e}"));
        }
        let pn = &f.process_noise;
        let noise_values = [
            ("position", pn.position),
            ("velocity", pn.velocity),
            ("quaternion", pn.quaternion),
            ("specific_force", pn.specific_force),
            ("rate", pn.rate),
            ("accel_scale_factor", pn.accel_scale_factor),
            ("gyro_scale_factor", pn.gyro_scale_factor),
            ("accel_bias", pn.accel_bias),
            ("gyro_bias", pn.gyro_bias),
        ];
        for (k, v) in noise_values {
            if !(v.is_finite() && v >= 0.0) {
                p.push(format!(
                    "filter.process_noise.{k}: must be finite and ≥ 0, got {v}"
                ));
            }
        }
        let is = &f.initial_sigma;
        let sig_values = [
            ("position_m", is.position_m),
            ("velocity_mps", is.velocity_mps),
            ("quaternion", is.quaternion),
            ("specific_force_mps2", is.specific_force_mps2),
            ("rate_rad_s", is.rate_rad_s),
            ("accel_scale_factor", is.accel_scale_factor),
            ("gyro_scale_factor", is.gyro_scale_factor),
            ("accel_bias_mps2", is.accel_bias_mps2),
            ("gyro_bias_rad_s", is.gyro_bias_rad_s),
        ];
        if kind != FilterKind::None {
            for (k, v) in sig_values {
                if !(v.is_finite() && v > 0.0) {
                    p.push(format!(
                        "filter.initial_sigma.{k}: must be finite and > 0 (P₀ must be positive definite), got {v}"
                    ));
                }
            }
        }
        // Assumed noise densities: only noise_density figures.
        let assumed = SensorSpec {
            accel: f.assumed_noise.accel.clone(),
            gyro: f.assumed_noise.gyro.clone(),
            ..SensorSpec::default()
        };
        let (mut na, mut ng) = (Vector3::zeros(), Vector3::zeros());
        match assumed.to_model() {
            Err(errs) => p.extend(errs.iter().map(|e| format!("filter.assumed_noise.{e}"))),
            Ok(m) => {
                for (name, tri, map) in [
                    ("accel", m.accel(), &f.assumed_noise.accel),
                    ("gyro", m.gyro(), &f.assumed_noise.gyro),
                ] {
                    if tri.restricted(ErrorTerms::NOISE_ONLY) != *tri {
                        p.push(format!(
                            "filter.assumed_noise.{name}: only noise_density_<unit> figures are accepted here"
                        ));
                    }
                    let from_sensor = sensor.as_ref().map(|s| {
                        if name == "accel" {
                            s.accel().noise_density()
                        } else {
                            s.gyro().noise_density()
                        }
                    });
                    let d = if map.is_empty() {
                        from_sensor.unwrap_or_else(Vector3::zeros)
                    } else {
                        tri.noise_density()
                    };
                    if name == "accel" {
                        na = d;
                    } else {
                        ng = d;
                    }
                }
            }
        }
        if kind != FilterKind::None && sensor.is_some() {
            for (name, d) in [("accel", na), ("gyro", ng)] {
                if d.iter().any(|v| *v <= 0.0) {
                    p.push(format!(
                        "filter.assumed_noise.{name}: the filter's assumed noise density is zero (R would be singular); \
                         give filter.assumed_noise.{name}.noise_density_<unit> or a sensor with noise"
                    ));
                }
            }
        }

        if let (Some(tr), Some(full)) = (&trajectory, &full_sensor)
            && dt > 0.0
        {
            let (pf, pw) = tr.peak_signals(dt.max(duration / 2000.0));
            let saturating = terms.saturation;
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
                    warnings.push(format!(
                        "the motion needs {:.3} {unit} on an {name} axis, beyond the {} range of ±{:.3} {unit}{}",
                        peak * scale,
                        s.preset,
                        r * scale,
                        if saturating {
                            "; the output saturates".to_owned()
                        } else {
                            format!(
                                " (saturation is not simulated with sensor.errors = \"{}\")",
                                s.errors
                            )
                        }
                    ));
                }
            }
        }

        if !p.is_empty() {
            return Err(ScenarioError::Invalid {
                path: origin.to_owned(),
                problems: p,
            });
        }
        Ok(Self {
            dt,
            steps,
            trajectory: trajectory.expect("no problems"),
            truth,
            sensor: sensor.expect("no problems"),
            kind,
            states,
            integrator,
            sigma,
            process_noise: ProcessNoise {
                r: pn.position,
                v: pn.velocity,
                q: pn.quaternion,
                a: pn.specific_force,
                w: pn.rate,
                sa: pn.accel_scale_factor,
                sw: pn.gyro_scale_factor,
                ba: pn.accel_bias,
                bw: pn.gyro_bias,
            },
            initial_sigma: f.initial_sigma.clone(),
            random_initial_error,
            calibrated,
            assumed_accel_density: na,
            assumed_gyro_density: ng,
            linear_shortcut: f.linear_shortcut,
            fast,
            decimation: spec.output.decimation,
            warnings,
            spec,
        })
    }

    /// The name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.spec.name
    }
}

fn check_sigma(s: SigmaChoice, states: usize, warnings: &mut Vec<String>) -> Result<(), String> {
    fn go<S: SigmaScheme>(s: &S, states: usize, w: &mut Vec<String>) -> Result<(), String> {
        let ws = if states == 28 {
            s.sigma_set::<28>().map(|x| x.warnings().to_vec())
        } else {
            s.sigma_set::<16>().map(|x| x.warnings().to_vec())
        };
        w.extend(ws.map_err(|e| e.to_string())?);
        Ok(())
    }
    match s {
        SigmaChoice::Merwe(m) => go(&m, states, warnings),
        SigmaChoice::Julier(j) => go(&j, states, warnings),
        SigmaChoice::Cubature => go(&Cubature, states, warnings),
        SigmaChoice::Simplex(x) => go(&x, states, warnings),
    }
}
