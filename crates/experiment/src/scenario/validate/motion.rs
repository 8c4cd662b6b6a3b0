//! The truth's motion of paper mode: `[trajectory]` and its segments.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use sins_attitude::EulerAngles;
use sins_strapdown::{Segment, Trajectory};

use crate::scenario::TruthMode;
use crate::scenario::raw::{Choice, EarthModelName, ScenarioSpec, SegmentSpec, TruthName};

use super::Problems;

pub(super) fn segment(i: usize, s: &SegmentSpec, p: &mut Problems) -> Segment {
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
pub(in crate::scenario) fn trajectory(
    spec: &ScenarioSpec,
    p: &mut Problems,
) -> (Option<Trajectory>, TruthMode) {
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
