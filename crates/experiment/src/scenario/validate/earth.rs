//! Earth mode: `[earth]`, the truth's `[motion]` and its segments, the
//! IMU's mount and corrections, the GNSS lever arm and `[gnss]`.

use nalgebra::Vector3;
use sins_attitude::EulerAngles;
use sins_imu::ImuModel;

use sins_earth::Geodetic;
use sins_logs::imu::ImuKind;
use sins_strapdown::mechanization::wgs84::{Corrections, Mechanization, VerticalChannel};
use sins_strapdown::trajectory::earth::{MotionStart, Oscillation, Profile, ProfileSegment};

use crate::scenario::raw::{
    EarthModelName, ImuOutputName, MotionSegmentSpec, ScenarioSpec, VerticalName,
};
use crate::scenario::{EarthSettings, FilterSettings, GnssSettings};

use super::Problems;
use super::aiding::{aided_filter, aiding, constraints, log, start_mode};

/// The Earth mode's settings (`earth.model = "wgs84"`), or `None` for the
/// flat paper mode.
pub(in crate::scenario) fn earth(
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
    let initial_sigma = initial_sigma(spec, p);
    let start = motion_start(spec, p);
    let profile = motion_profile(spec, p);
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
    let c = &spec.constraints;
    if c.odometer_scale_sigma_pct > 0.0 && !c.odometer {
        warnings.push(format!(
            "constraints.odometer_scale_sigma_pct = {} has no effect with constraints.odometer \
             = false",
            c.odometer_scale_sigma_pct
        ));
    }
    Some(EarthSettings {
        start,
        profile: profile?,
        mechanization: Mechanization {
            vertical,
            corrections: corrections(&imu.corrections, p),
        },
        output,
        mount,
        time_offset_s: imu.time_offset_s,
        start_gps_s: spec.motion.start_gps_s,
        initial_sigma,
        lever_arm,
        gnss,
        aiding,
        log,
        start_mode,
        filter: aided,
        constraints,
    })
}

/// `[earth]`'s initial σ of position (m), velocity (m/s) and attitude
/// (taken to rad), each finite and ≥ 0.
fn initial_sigma(spec: &ScenarioSpec, p: &mut Problems) -> [f64; 3] {
    let e = &spec.earth;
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
    [
        e.initial_position_sigma_m,
        e.initial_velocity_sigma_mps,
        e.initial_attitude_sigma_deg.to_radians(),
    ]
}

/// The truth's start, `[motion]`'s position, body velocity and attitude,
/// checked (finite, latitude in [−90°, 90°], height within −10 km…1000 km).
fn motion_start(spec: &ScenarioSpec, p: &mut Problems) -> MotionStart {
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
    MotionStart {
        pos: Geodetic::from_degrees(m.lat_deg, m.lon_deg, m.h_m),
        velocity_body: Vector3::from(m.velocity_body_mps),
        roll_pitch_yaw: Vector3::new(m.roll_deg, m.pitch_deg, m.yaw_deg).map(f64::to_radians),
    }
}

/// The Earth-mode truth's motion profile: `[motion]` segments, checked.
fn motion_profile(spec: &ScenarioSpec, p: &mut Problems) -> Option<Profile> {
    let m = &spec.motion;
    let mut segments = Vec::new();
    let mut pitch = m.pitch_deg;
    for (i, s) in m.segments.iter().enumerate() {
        segments.push(profile_segment(i, s, &mut pitch, p));
    }
    if m.pitch_deg.abs() >= 89.0 {
        p.push("motion.pitch_deg", "must stay within ±89°");
    }
    if segments.is_empty() {
        p.push("motion.segments", "at least one segment is needed");
    }
    match Profile::new(segments) {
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
    }
}

/// One segment of `[motion]`, checked; `pitch` is the pitch at its start
/// and becomes the pitch at its end.
fn profile_segment(
    i: usize,
    s: &MotionSegmentSpec,
    pitch: &mut f64,
    p: &mut Problems,
) -> ProfileSegment {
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
    *pitch += s.euler_rate_dps[1] * s.duration_s;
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
    if ok && pitch.abs() + 2.0 * s.oscillation_deg[1].abs() >= 89.0 && s.oscillation_deg[1] != 0.0 {
        p.push(
            &key("oscillation_deg"),
            "the pitch oscillation takes the pitch beyond ±89° (Euler angles are singular at ±90°)",
        );
    }
    ProfileSegment {
        duration: s.duration_s,
        accel_body: Vector3::from(s.accel_body_mps2),
        euler_rate: Vector3::from(s.euler_rate_dps).map(f64::to_radians),
        oscillation: osc,
    }
}

pub(super) fn corrections(names: &[String], p: &mut Problems) -> Corrections {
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
pub(super) const MAX_LEVER_ARM_M: f64 = 50.0;

pub(super) fn lever_arm(spec: &ScenarioSpec, p: &mut Problems) -> Vector3<f64> {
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

pub(super) fn gnss(spec: &ScenarioSpec, dt: f64, p: &mut Problems) -> Option<GnssSettings> {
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
