//! The summary's tallies: the NIS statistics, how the filter started and
//! the updates made (`summary.json`'s `nis`, `start` and `counts`).

use sins_aided::Counts;
use sins_aided::init::StaticAlignment;
use sins_ukf::consistency::chi2_quantile_exact;

use super::constraints::StillState;
use super::inputs::Clock;
use super::report::{CountSummary, NisSummary, StartSummary};
use super::runner::{Runner, YawInfo};
use super::start::{Heading, Method};

/// Mean and fraction inside the two-sided 95 % χ²(3) interval.
fn nis_stats(v: &[f64], bounds: (f64, f64)) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let inside = v
        .iter()
        .filter(|x| (bounds.0..=bounds.1).contains(*x))
        .count();
    (mean, inside as f64 / v.len() as f64)
}

/// The position and velocity NIS: means and the fractions inside the
/// two-sided 95 % χ²(3) interval.
pub(super) fn nis_summary(pos: &[f64], vel: &[f64]) -> NisSummary {
    let bounds = (
        chi2_quantile_exact(0.025, 3.0),
        chi2_quantile_exact(0.975, 3.0),
    );
    let (pm, pi) = nis_stats(pos, bounds);
    let (vm, vi) = nis_stats(vel, bounds);
    NisSummary {
        position_mean: pm,
        position_inside_95: pi,
        velocity_mean: vm,
        velocity_inside_95: vi,
        bounds_95: [bounds.0, bounds.1],
    }
}

/// A warning when the position innovations disagree with the filter's
/// covariance far beyond chance: more than a quarter of the position NIS
/// values (at least 20 of them) above the 97.5 % point of χ²(3), where
/// 2.5 % belong. The cause is then in the input rather than the tuning —
/// gyros in °/s, a wrong time base, GNSS σ far too small.
pub(super) fn nis_warning(pos: &[f64]) -> Option<String> {
    let high = chi2_quantile_exact(0.975, 3.0);
    let above = pos.iter().filter(|v| **v > high).count();
    let share = above as f64 / pos.len().max(1) as f64;
    (pos.len() >= 20 && share > 0.25).then(|| {
        format!(
            "{:.0} % of the position updates' NIS lie above the 95 % interval's upper end \
             ({high:.2}), where 2.5 % belong: the GNSS disagrees with the filter far beyond its \
             covariance. Check the IMU's units (m/s², rad/s or rad and m/s increments), its \
             time base (log.imu_start_gps_s, imu.time_offset_s), the mount and the GNSS σ",
            100.0 * share
        )
    })
}

/// How the filter started, for `summary.json`.
pub(super) fn start_summary(
    method: &Method,
    clock: &Clock,
    t_start: f64,
    static_s: f64,
    found: &StaticAlignment,
    heading: Option<Heading>,
    yaw: YawInfo,
) -> StartSummary {
    StartSummary {
        method: method.name().to_owned(),
        t_gps_s: clock.gps(t_start),
        t_s: t_start,
        static_s,
        roll_deg: found.roll.to_degrees(),
        pitch_deg: found.pitch.to_degrees(),
        gyro_bias_dps: found.gyro_bias.map(f64::to_degrees).into(),
        accel_bias_mg: (found.accel_bias / 9.806_65e-3).into(),
        heading: match heading {
            None => "truth",
            Some(h) if h.compass => "gyrocompass",
            Some(_) => "course",
        }
        .to_owned(),
        gyrocompass_sigma_deg: heading
            .filter(|_| matches!(method, Method::Align { .. }))
            .map(|h| h.sigma.to_degrees().min(180.0)),
        yaw_t_s: yaw.map(|y| y.0),
        yaw_deg: yaw.map(|y| y.1.to_degrees()),
        yaw_sigma_deg: yaw.map(|y| y.2.to_degrees()),
        yaw_speed_mps: yaw.map(|y| y.3),
        gyro_bias_mean: None,
    }
}

/// The updates made, for `summary.json`.
pub(super) fn counts<F, const D: usize>(
    c: Counts,
    r: &Runner<'_, F, D>,
    still: Option<&StillState>,
    start_idx: usize,
) -> CountSummary {
    CountSummary {
        position_used: c.position_used,
        position_rejected: c.position_rejected,
        velocity_used: c.velocity_used,
        velocity_rejected: c.velocity_rejected,
        withheld: r.withheld,
        before_start: start_idx as u64,
        gate_nis: r.gate,
        gate_recoveries: r.fix_recovery.count,
        nhc_used: r.nhc.used,
        nhc_rejected: r.nhc.rejected,
        nhc_skipped: r.nhc.skipped,
        nhc_recoveries: r.nhc.recovery.count,
        zupt_used: still.map_or(0, |s| s.zupt.0),
        zupt_rejected: still.map_or(0, |s| s.zupt.1),
        zaru_used: still.map_or(0, |s| s.zaru.0),
        zaru_rejected: still.map_or(0, |s| s.zaru.1),
        fine_zupt_used: r.fine.0,
        fine_zupt_rejected: r.fine.1,
        odometer_used: r.odo.0,
        odometer_rejected: r.odo.1,
    }
}
