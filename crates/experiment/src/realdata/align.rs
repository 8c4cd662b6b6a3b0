//! `sins align`: the static alignment of an IMU log — levelling from the
//! mean specific force, the heading by gyrocompassing from the mean rate
//! where the gyros can see the Earth's rotation — with the predicted σ of
//! each angle.
//!
//! Over the window (the whole log, or `from … to` in its own time stamps):
//!
//! ```text
//! roll, pitch  = level(f̄)                                σ = √(σ_ba² + N_a²/T) / g
//! yaw          = gyrocompass(ω̄, roll, pitch)             σ² = (√(σ_bg² + N_g²/T) / (Ω cos φ))² + (tan φ σ_level)²
//! ```
//!
//! `σ_ba`, `σ_bg`: the sensor's horizontal turn-on (and in-run) bias 1σ
//! (a preset); `N_a`, `N_g`: the white noise densities measured from the
//! window itself (the per-sample spread times `√dt`, so vibration counts);
//! `T` the window's length. Where the heading's σ exceeds the limit
//! (a MEMS gyro: a bias of 0.01 °/s is three times the Earth's horizontal
//! rate at 40° N) the heading is refused, with the reason: align it in
//! motion from the GNSS course (`sins navigate`, `aided.start = "align"`).

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use sins_aided::init::{gyrocompass, gyrocompass_sigma, level};
use sins_earth::Site;
use sins_imu::ImuModel;
use sins_logs::imu::{ImuKind, ImuRecord};

use super::LogRunError;
use sins_attitude::wrap_deg;

/// What to align.
#[derive(Clone, Copy, Debug)]
pub struct AlignRequest<'a> {
    /// The IMU log: the project's rates or increments CSV, a KF-GINS text,
    /// or a raw CSV with `timetag`.
    pub imu: &'a Path,
    /// The RTKLIB TIMETAG of a raw IMU CSV (g, °/s, logger ms).
    pub timetag: Option<&'a Path>,
    /// Latitude, rad.
    pub lat: f64,
    /// Longitude, rad (reported only).
    pub lon: f64,
    /// Ellipsoidal height, m.
    pub h: f64,
    /// The window, in the log's own time stamps (s): from …
    pub from: Option<f64>,
    /// … to.
    pub to: Option<f64>,
    /// IMU axes → body axes (`C_s^b`; the identity aligns the IMU itself).
    pub mount: Matrix3<f64>,
    /// Its bias figures (1σ), from a preset.
    pub sensor: &'a ImuModel,
    /// The sensor's name, for the report.
    pub sensor_name: &'a str,
    /// The largest heading σ accepted, rad.
    pub max_yaw_sigma: f64,
}

/// `alignment.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Alignment {
    /// `"levelling + gyrocompass"` or `"levelling (heading refused)"`.
    pub method: String,
    /// Roll, degrees (NED, Z-Y-X).
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Heading, degrees in (−180, 180], or `null` when refused.
    pub yaw_deg: Option<f64>,
    /// Predicted 1σ of the roll, degrees.
    pub roll_sigma_deg: f64,
    /// … of the pitch.
    pub pitch_sigma_deg: f64,
    /// … of the gyrocompass heading (also when refused; at most 180°: a
    /// heading that uncertain is no heading).
    pub yaw_sigma_deg: f64,
    /// Why the heading was refused, if it was.
    pub heading_refused: Option<String>,
    /// The gyrocompass heading even when refused (for inspection), degrees.
    pub yaw_gyrocompass_deg: f64,
    /// The site: latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Height, m.
    pub h_m: f64,
    /// The window used, in the log's time stamps, s.
    pub window_s: [f64; 2],
    /// Samples in it.
    pub samples: usize,
    /// Mean specific force (body axes), m/s².
    pub mean_specific_force_mps2: [f64; 3],
    /// Mean rate (body axes), °/s.
    pub mean_rate_dps: [f64; 3],
    /// The specific force's spread over the window (√ of its covariance's
    /// trace), m/s²: 0 for a still IMU but for noise and vibration.
    pub accel_spread_mps2: f64,
    /// White-noise density measured from the window, largest axis:
    /// gyros °/s/√Hz.
    pub gyro_noise_dps_rthz: f64,
    /// … accelerometers, mg/√Hz.
    pub accel_noise_mg_rthz: f64,
    /// The sensor whose bias figures give the σ.
    pub sensor: String,
    /// Its horizontal gyro bias 1σ, °/s.
    pub gyro_bias_sigma_dps: f64,
    /// Its horizontal accelerometer bias 1σ, mg.
    pub accel_bias_sigma_mg: f64,
    /// The heading σ limit, degrees.
    pub max_yaw_sigma_deg: f64,
    /// Things worth saying.
    pub warnings: Vec<String>,
}

/// One sample: its interval (s), specific force (m/s²) and rate (rad/s),
/// body axes.
type Sample = (f64, Vector3<f64>, Vector3<f64>);

fn input(msg: impl Into<String>) -> LogRunError {
    LogRunError::Input(msg.into())
}

/// Reads the log and aligns it (see the module docs).
pub fn align(req: &AlignRequest<'_>) -> Result<Alignment, LogRunError> {
    let (kind, records) = match req.timetag {
        Some(tag) => {
            let (r, _, _) =
                sins_logs::timetag::read(req.imu, tag, sins_logs::timetag::Repeats::Keep)?;
            (ImuKind::Rates, r)
        }
        None => {
            let (format, r, _) = sins_logs::imu::read(req.imu)?;
            (format.kind(), r)
        }
    };
    align_records(&records, kind, req).map_err(|e| input(format!("{}: {e}", req.imu.display())))
}

/// Aligns records already read (rates, or increments over the interval
/// ending at each stamp).
pub fn align_records(
    records: &[ImuRecord],
    kind: ImuKind,
    req: &AlignRequest<'_>,
) -> Result<Alignment, String> {
    let (samples, [t0, t1], t) = static_window(records, kind, req)?;
    let Moments {
        f_mean,
        w_mean,
        sf,
        na,
        ng,
    } = moments(&samples, t);
    let (roll, pitch) = level(&f_mean);
    let site = Site::new(req.lat, req.h);
    let g = site.gravity;
    let horiz = |v: Vector3<f64>| v.x.max(v.y);
    let (bg, ba) = horizontal_bias_sigmas(req.sensor);
    let level_sigma = ba.hypot(horiz(na) / t.sqrt()) / g;
    let rate_sigma = bg.hypot(horiz(ng) / t.sqrt());
    let yaw = gyrocompass(&w_mean, roll, pitch);
    let yaw_sigma = gyrocompass_sigma(rate_sigma, level_sigma, req.lat);
    let accel_spread = sf.norm();
    let warnings = static_warnings(accel_spread, &f_mean, g);
    let refused = (yaw_sigma > req.max_yaw_sigma).then(|| refusal(req, bg, t, yaw_sigma));
    let mg = 9.806_65e-3;
    Ok(Alignment {
        method: if refused.is_some() {
            "levelling (heading refused)"
        } else {
            "levelling + gyrocompass"
        }
        .into(),
        roll_deg: roll.to_degrees(),
        pitch_deg: pitch.to_degrees(),
        yaw_deg: refused.is_none().then(|| wrap_deg(yaw.to_degrees())),
        roll_sigma_deg: level_sigma.to_degrees(),
        pitch_sigma_deg: level_sigma.to_degrees(),
        yaw_sigma_deg: yaw_sigma.to_degrees().min(180.0),
        heading_refused: refused,
        yaw_gyrocompass_deg: wrap_deg(yaw.to_degrees()),
        lat_deg: req.lat.to_degrees(),
        lon_deg: req.lon.to_degrees(),
        h_m: req.h,
        window_s: [t0, t1],
        samples: samples.len(),
        mean_specific_force_mps2: f_mean.into(),
        mean_rate_dps: w_mean.map(f64::to_degrees).into(),
        accel_spread_mps2: accel_spread,
        gyro_noise_dps_rthz: horiz(ng).to_degrees(),
        accel_noise_mg_rthz: horiz(na) / mg,
        sensor: req.sensor_name.into(),
        gyro_bias_sigma_dps: bg.to_degrees(),
        accel_bias_sigma_mg: ba / mg,
        max_yaw_sigma_deg: req.max_yaw_sigma.to_degrees(),
        warnings,
    })
}

/// The samples inside the request's `--from`/`--to` window, the first and
/// last stamps inside it and the samples' total time (s): at least two
/// samples and 1 s, or an error saying what the window holds.
fn static_window(
    records: &[ImuRecord],
    kind: ImuKind,
    req: &AlignRequest<'_>,
) -> Result<(Vec<Sample>, [f64; 2], f64), String> {
    let (from, to) = (
        req.from.unwrap_or(f64::NEG_INFINITY),
        req.to.unwrap_or(f64::INFINITY),
    );
    if from >= to {
        return Err(format!("--from {from} s is not before --to {to} s"));
    }
    let samples = window_samples(records, kind, req, (from, to));
    let t_first = records.iter().map(|r| r.t).find(|t| *t >= from);
    let t_last = records.iter().rev().map(|r| r.t).find(|t| *t <= to);
    let (Some(t0), Some(t1)) = (t_first, t_last) else {
        return Err(format!(
            "no sample inside the window {from} … {to} s (the log spans {} … {} s)",
            records.first().map_or(f64::NAN, |r| r.t),
            records.last().map_or(f64::NAN, |r| r.t)
        ));
    };
    let t: f64 = samples.iter().map(|s| s.0).sum();
    if samples.len() < 2 || t < 1.0 {
        return Err(format!(
            "the window {from} … {to} s holds {} samples ({t0:.3} … {t1:.3} s), {t:.3} s of \
             data: at least 1 s is needed",
            samples.len()
        ));
    }
    Ok((samples, [t0, t1], t))
}

/// Why the heading is refused: the gyrocompass σ `yaw_sigma` (rad) from a
/// horizontal gyro bias `bg` (rad/s, 1σ) and the noise over `t` seconds is
/// over the request's limit.
fn refusal(req: &AlignRequest<'_>, bg: f64, t: f64, yaw_sigma: f64) -> String {
    format!(
        "gyrocompassing needs the gyro to see the Earth's horizontal rate ({:.4} °/s here); \
         with a horizontal gyro bias of {:.4} °/s (1σ, {}) and the noise over {t:.1} s its \
         heading σ would be {:.1}° (limit {:.1}°): take the heading from the GNSS course \
         instead (sins navigate with aided.start = \"align\" levels while standing and \
         takes the heading from the course once the vehicle moves)",
        (sins_earth::wgs84::OMEGA_IE * req.lat.cos()).to_degrees(),
        bg.to_degrees(),
        req.sensor_name,
        yaw_sigma.to_degrees().min(180.0),
        req.max_yaw_sigma.to_degrees()
    )
}

/// The window's means, spreads and white-noise densities.
struct Moments {
    /// Mean specific force and rate (weighted by the intervals).
    f_mean: Vector3<f64>,
    w_mean: Vector3<f64>,
    /// The specific force's sample standard deviation.
    sf: Vector3<f64>,
    /// The noise densities they make at the mean interval (per √Hz).
    na: Vector3<f64>,
    ng: Vector3<f64>,
}

/// [`Moments`] of `samples`, `t` s in all.
fn moments(samples: &[Sample], t: f64) -> Moments {
    let n = samples.len() as f64;
    let f_mean = samples.iter().map(|s| s.1 * s.0).sum::<Vector3<f64>>() / t;
    let w_mean = samples.iter().map(|s| s.2 * s.0).sum::<Vector3<f64>>() / t;
    let dt_mean = t / n;
    let spread = |mean: &Vector3<f64>, pick: fn(&Sample) -> Vector3<f64>| {
        let var = samples
            .iter()
            .map(|s| (pick(s) - mean).component_mul(&(pick(s) - mean)))
            .sum::<Vector3<f64>>()
            / (n - 1.0);
        var.map(f64::sqrt)
    };
    let sf = spread(&f_mean, |s| s.1);
    let sw = spread(&w_mean, |s| s.2);
    let (na, ng) = (sf * dt_mean.sqrt(), sw * dt_mean.sqrt());
    Moments {
        f_mean,
        w_mean,
        sf,
        na,
        ng,
    }
}

/// The larger horizontal gyro and accelerometer bias σ of `sensor`: its
/// turn-on spread and in-run instability together.
fn horizontal_bias_sigmas(sensor: &ImuModel) -> (f64, f64) {
    let gyro = sensor.gyro();
    let accel = sensor.accel();
    let in_run = |gm: Option<sins_imu::GaussMarkov>| gm.map_or_else(Vector3::zeros, |m| m.sigma);
    let horiz = |v: Vector3<f64>| v.x.max(v.y);
    let bg = horiz(
        (gyro.bias_sigma().component_mul(&gyro.bias_sigma())
            + in_run(gyro.bias_instability()).component_mul(&in_run(gyro.bias_instability())))
        .map(f64::sqrt),
    );
    let ba = horiz(
        (accel.bias_sigma().component_mul(&accel.bias_sigma())
            + in_run(accel.bias_instability()).component_mul(&in_run(accel.bias_instability())))
        .map(f64::sqrt),
    );
    (bg, ba)
}

/// The samples of `records` inside `[from, to]` as rates in the vehicle's
/// axes (`req.mount` applied) with their intervals: a rate sample's
/// interval reaches the next stamp (the last one's, back to the previous),
/// an increment's the interval ending at its stamp.
fn window_samples(
    records: &[ImuRecord],
    kind: ImuKind,
    req: &AlignRequest<'_>,
    (from, to): (f64, f64),
) -> Vec<Sample> {
    let mut samples: Vec<Sample> = Vec::new();
    for (k, r) in records.iter().enumerate() {
        if r.t < from || r.t > to {
            continue;
        }
        let (f, w, dt) = match kind {
            ImuKind::Rates => {
                let dt = match (records.get(k + 1), k.checked_sub(1).map(|j| records[j])) {
                    (Some(n), _) => n.t - r.t,
                    (None, Some(p)) => r.t - p.t,
                    (None, None) => continue,
                };
                (r.accel, r.gyro, dt)
            }
            ImuKind::Increments => {
                let Some(p) = k.checked_sub(1).map(|j| records[j]) else {
                    continue;
                };
                let dt = r.t - p.t;
                (r.accel / dt, r.gyro / dt, dt)
            }
        };
        if dt > 0.0 {
            samples.push((dt, req.mount * f, req.mount * w));
        }
    }
    samples
}

/// What looks wrong with a window that should be static: a specific force
/// that spreads (`accel_spread`, m/s²) or whose mean `f_mean` is not
/// gravity `g`.
fn static_warnings(accel_spread: f64, f_mean: &Vector3<f64>, g: f64) -> Vec<String> {
    let mut warnings = Vec::new();
    if accel_spread > 0.5 {
        warnings.push(format!(
            "the specific force spreads by {accel_spread:.2} m/s² over the window: it does not look \
             static (a standing vehicle with its engine on: 0.1–0.2 m/s²); pick a static window \
             with --from/--to"
        ));
    }
    if ((f_mean.norm() - g) / g).abs() > 0.05 {
        warnings.push(format!(
            "the mean specific force is {:.3} m/s² where gravity is {g:.3} m/s²: check the \
             accelerometer units, or whether the window is static",
            f_mean.norm()
        ));
    }
    warnings
}

/// A sensor preset's model by name (`sins_imu::presets`), with every error
/// term.
pub fn preset(name: &str) -> Result<ImuModel, String> {
    let text = sins_imu::presets::source(name).ok_or_else(|| {
        format!(
            "unknown sensor preset \"{name}\" (known: {})",
            sins_imu::presets::names().collect::<Vec<_>>().join(", ")
        )
    })?;
    let spec: sins_imu::SensorSpec =
        toml::from_str(text).map_err(|e| format!("preset \"{name}\": {e}"))?;
    spec.to_model().map_err(|e| {
        format!(
            "preset \"{name}\": {}",
            e.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ")
        )
    })
}

/// `C_s^b` from the mount's roll, pitch, yaw in degrees (as
/// `imu.mount_rpy_deg` of a scenario).
#[must_use]
pub fn mount_from_rpy_deg(rpy: [f64; 3]) -> Matrix3<f64> {
    sins_attitude::EulerAngles::from_degrees(rpy[2], rpy[1], rpy[0]).to_matrix()
}

impl Alignment {
    /// `alignment.json`: pretty-printed.
    #[must_use]
    pub fn json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("the alignment serialises");
        s.push('\n');
        s
    }
}
