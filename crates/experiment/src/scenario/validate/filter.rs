//! The sensor, its noise path and the paper-mode filter: `[sensor]` and
//! `[filter]`.

use nalgebra::Vector3;
use sins_imu::{ErrorTerms, ImuModel, SensorSpec, presets};
use sins_strapdown::Integrator;
use sins_strapdown::paper::initial::{InitialError, InitialSigma, SensorStart};
use sins_strapdown::paper::{FilterKind, Implementation, ProcessNoise, StateSize};
use sins_ukf::{Cubature, JulierSymmetric, MerweScaled, Scheme, SigmaScheme, SphericalSimplex};

use crate::scenario::raw::{
    ErrorsName, FilterSpec, ImplementationName, InitialErrorName, IntegratorName, KindName,
    NoisePathName, ScenarioSpec, SensorStartName, SigmaSpec,
};
use crate::scenario::{FilterSettings, NoisePath};

use super::Problems;

/// The simulated sensor with every figure (for range warnings), the error
/// terms chosen, and the sensor restricted to them.
pub(in crate::scenario) fn sensor(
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
        let parsed = crate::scenario::load::read_small_text(std::path::Path::new(&s.preset))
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
pub(super) fn noise_path(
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

pub(super) fn sigma(s: &SigmaSpec) -> Scheme {
    match *s {
        SigmaSpec::Merwe { alpha, beta, kappa } => {
            Scheme::Merwe(MerweScaled { alpha, beta, kappa })
        }
        SigmaSpec::Julier { kappa } => Scheme::Julier(JulierSymmetric { kappa }),
        SigmaSpec::Cubature => Scheme::Cubature(Cubature),
        SigmaSpec::Simplex { w0 } => Scheme::Simplex(SphericalSimplex { w0 }),
    }
}

pub(super) fn process_noise(f: &FilterSpec, p: &mut Problems) -> ProcessNoise {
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

pub(super) fn initial_sigma(f: &FilterSpec, kind: FilterKind, p: &mut Problems) -> InitialSigma {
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
pub(super) fn assumed_noise(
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
pub(in crate::scenario) fn filter(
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
