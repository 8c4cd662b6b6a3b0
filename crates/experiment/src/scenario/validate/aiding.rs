//! The aided filter over a log: `[aided]`, `[log]`, `[constraints]`, the
//! start and the aided filter's settings.

use std::path::PathBuf;

use nalgebra::Vector3;
use sins_aided::ImuNoise;
use sins_aided::outage::Outages;
use sins_imu::ImuModel;
use sins_strapdown::paper::FilterKind;
use sins_ukf::SigmaScheme;

use crate::scenario::raw::{
    ConstraintSpec, GyroBiasName, OutageSpec, RepeatsName, ScenarioSpec, StartName,
};
use crate::scenario::{
    AidedFilter, AidedStart, AidingSettings, Constraints, FilterSettings, LogSettings, Nhc,
    StartMethod, Still,
};

use super::Problems;
use super::earth::MAX_LEVER_ARM_M;

pub(super) fn aiding(spec: &ScenarioSpec, p: &mut Problems) -> AidingSettings {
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
    let outages = outages(&g.outages, p);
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

/// `[gnss.outages]`: periodic ones or a list (not both), each window
/// finite and in order, the list's windows in time order without overlap.
fn outages(o: &OutageSpec, p: &mut Problems) -> Outages {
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
        // Each outage is scored once: in time order, none inside another.
        if i > 0 && w[0] < o.list[i - 1][1] {
            p.push(
                &format!("gnss.outages.list[{i}]"),
                format!(
                    "{w:?} starts before the previous outage {:?} ends: give the outages in time \
                     order, without overlap",
                    o.list[i - 1]
                ),
            );
        }
    }
    if periodic {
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
    }
}

pub(super) fn log(spec: &ScenarioSpec, p: &mut Problems) -> LogSettings {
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

pub(super) fn constraints(spec: &ScenarioSpec, p: &mut Problems) -> Constraints {
    let c = &spec.constraints;
    check_nhc(c, p);
    check_odometer(c, p);
    check_still(spec, p);
    Constraints {
        zupt: c.zupt.then_some((c.zupt_rate_hz, c.zupt_sigma_mps)),
        fine_zupt: (c.zupt_rate_hz, c.zupt_sigma_mps),
        odometer: c
            .odometer
            .then_some((c.odometer_rate_hz, c.odometer_sigma_mps)),
        odometer_lever: Vector3::from(c.nhc_lever_m),
        odometer_scale: (c.odometer && c.odometer_scale_sigma_pct > 0.0)
            .then_some(c.odometer_scale_sigma_pct / 100.0),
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

/// `constraints.nhc_*`: finite, and with NHC on, positive σ, rate and
/// turn limit and a lever arm of a vehicle's size.
fn check_nhc(c: &ConstraintSpec, p: &mut Problems) {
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
}

/// `constraints.odometer_*`: finite, and positive with the odometer on.
fn check_odometer(c: &ConstraintSpec, p: &mut Problems) {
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
    let k = "constraints.odometer_scale_sigma_pct";
    let s = c.odometer_scale_sigma_pct;
    if p.finite(k, &[s]) && !(0.0..=50.0).contains(&s) {
        p.push(k, format!("must be in [0, 50] %, got {s}"));
    }
}

/// The stationarity detector's and ZUPT/ZARU's keys: finite, and positive
/// (the ZARU σ ≥ 0, the window at most 60 s) where ZUPT, ZARU or a fine
/// alignment uses them.
fn check_still(spec: &ScenarioSpec, p: &mut Problems) {
    let c = &spec.constraints;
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
}

pub(super) fn start_mode(spec: &ScenarioSpec, p: &mut Problems) -> AidedStart {
    let a = &spec.aided;
    let method = match p.choice("aided.start", &a.start, StartName::Align) {
        StartName::Align => StartMethod::Align,
        StartName::Motion => StartMethod::Motion,
        StartName::Truth => StartMethod::Truth,
    };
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
    if method == StartMethod::Truth && spec.log.truth.is_empty() {
        p.push("aided.start", "\"truth\" needs a truth file in log.truth");
    }
    let gyro_bias_markov =
        p.choice("aided.gyro_bias", &a.gyro_bias, GyroBiasName::Held) == GyroBiasName::Markov;
    AidedStart {
        method,
        static_speed_mps: a.static_speed_mps,
        yaw_speed_mps: a.yaw_speed_mps,
        course_sigma: a.course_sigma_deg.to_radians(),
        level_sigma: a.level_sigma_deg.to_radians(),
        gyrocompass_max_sigma: a.gyrocompass_max_sigma_deg.to_radians(),
        fine_align_s: a.fine_align_s,
        gyro_bias_markov,
    }
}

/// The aided filter of an Earth scenario (`None` for `filter.kind = "none"`).
pub(super) fn aided_filter(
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
                 (and the scale factors), got {states}{}; filter.kind = \"none\" navigates \
                 free inertial",
                filter.kind.name(),
                if states == 16 {
                    " (paper mode's default, when the key is not set: set filter.states = 15 \
                     or 21)"
                } else {
                    ""
                }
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
    let in_run = matches!(noise.gyro.bias_markov, Some((s, tau)) if tau > 0.0 && s.max() > 0.0);
    if matches!(spec.aided.gyro_bias.get(), Ok(GyroBiasName::Markov)) && !in_run {
        p.push(
            "aided.gyro_bias",
            "\"markov\" needs the gyros' in-run Gauss–Markov process: \
             sensor.gyro.bias_instability_<unit> above 0 and bias_instability_tau_s",
        );
    }
    Some(AidedFilter {
        kind: filter.kind,
        states: states as usize,
        sigma: filter.sigma,
        noise,
    })
}
