//! The in-motion alignment: where it can start (an epoch with a GNSS
//! velocity and another a second before it), and the state it starts from
//! (levelling from the IMU's specific force less the GNSS acceleration,
//! the heading from the course).

use nalgebra::Vector3;
use sins_aided::InsState;
use sins_aided::init::{AlignmentSigma, StaticAlignment, aligned_covariance, level_in_motion};
use sins_attitude::EulerAngles;
use sins_earth::Site;
use sins_strapdown::mechanization::wgs84::EarthNav;
use sins_ukf::Cov;

use super::inputs::{Epoch, imu_name, position_cov, velocity_cov};
use super::start::Method;
use super::{MOTION_WINDOW_S, input};
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings};

/// The first epoch an in-motion alignment can start at: visible, faster
/// than `aided.yaw_speed_mps`, with a velocity, and with a visible epoch
/// with a velocity [`MOTION_WINDOW_S`] to twice that before it, at or after
/// `first` (so inside the IMU log): the window whose GNSS acceleration and
/// IMU specific force level the start.
pub(super) fn motion_start(
    earth: &EarthSettings,
    epochs: &[Epoch],
    first: usize,
) -> Option<(usize, Method)> {
    let fast = earth.start_mode.yaw_speed_mps;
    (first + 1..epochs.len()).find_map(|i| {
        let e = &epochs[i];
        if e.outage.is_some() || e.speed < fast || velocity_of(earth, epochs, i).is_none() {
            return None;
        }
        let j = (first..i)
            .rev()
            .find(|&j| e.t - epochs[j].t >= MOTION_WINDOW_S)?;
        let ok = e.t - epochs[j].t <= 2.0 * MOTION_WINDOW_S
            && epochs[j].outage.is_none()
            && velocity_of(earth, epochs, j).is_some();
        ok.then_some((i, Method::Motion { from: j }))
    })
}

/// The velocity (NED, m/s) of epoch `k`, its 1σ per axis, and how long
/// before the epoch it refers to (s): the log's velocity
/// (`gnss.velocity_latency_s`), or the position change since the visible
/// epoch before (half that interval).
fn velocity_of(
    earth: &EarthSettings,
    epochs: &[Epoch],
    k: usize,
) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let e = &epochs[k];
    if let Some((v, c)) = e.rec.vel {
        let s = velocity_cov(&c, e.rec.quality, earth)
            .diagonal()
            .map(f64::sqrt);
        return Some((v, s, earth.aiding.velocity_latency_s));
    }
    let p = epochs.get(k.checked_sub(1)?)?;
    let dt = e.t - p.t;
    if p.outage.is_some() || !(dt > 0.0 && dt <= MOTION_WINDOW_S) {
        return None;
    }
    let s =
        (position_cov(p, earth).diagonal() + position_cov(e, earth).diagonal()).map(f64::sqrt) / dt;
    Some((p.rec.pos.ned_to(&e.rec.pos) / dt, s, 0.5 * dt))
}

/// The state and covariance of an in-motion start at epoch `i`, levelled
/// over the window since epoch `j` ([`motion_start`]) from the IMU's mean
/// specific force `f` in the last body frame
/// ([`ToStart::turned_mean_f`]) and mean rate `w`, and what the start found
/// (roll, pitch; no sensor error) with the heading's 1σ (rad).
///
/// The acceleration `a = (v_i − v_j) / (t_i − t_j) + 2 ω_ie × v` of the
/// GNSS velocity,
/// the heading the course of `v_i`, roll and pitch from
/// [`level_in_motion`]: the tilt's error is the horizontal accelerometer
/// bias over `g` (tied to it in the covariance, as at rest), the
/// acceleration's error `√(σ_i² + σ_j²) / Δt` over `g`, and
/// `aided.level_sigma_deg`. The velocity is `v_i` carried by `a` over the
/// time it lags the epoch ([`velocity_of`]), less the antenna's lever-arm
/// velocity; the biases start at zero with their turn-on and in-run σ.
pub(super) fn align_in_motion<const D: usize>(
    earth: &EarthSettings,
    af: &AidedFilter,
    epochs: &[Epoch],
    (i, j): (usize, usize),
    f: &Vector3<f64>,
    w: &Vector3<f64>,
) -> Result<(InsState, Cov<D>, StaticAlignment, f64), LogRunError> {
    let (e, ej) = (&epochs[i], &epochs[j]);
    let (Some((vi, si, age_i)), Some((vj, sj, age_j))) =
        (velocity_of(earth, epochs, i), velocity_of(earth, epochs, j))
    else {
        return Err(input("an in-motion start without a GNSS velocity"));
    };
    let window = (e.t - age_i) - (ej.t - age_j);
    let pos = e.rec.pos;
    let site = Site::new(pos.lat, pos.h);
    let g = site.gravity;
    // What the accelerometers feel beyond gravity: the velocity's change
    // and the Coriolis acceleration (2 ω_ie × v: 0.01° of tilt at 10 m/s).
    let a_n = (vi - vj) / window + 2.0 * site.earth_rate().cross(&(0.5 * (vi + vj)));
    let yaw = vi.y.atan2(vi.x);
    let yaw_sigma = (e.speed_sigma / e.speed).hypot(earth.start_mode.course_sigma);
    let (roll, pitch) = level_in_motion(f, &a_n, yaw);
    let att = EulerAngles { yaw, pitch, roll }.to_quaternion();
    let at_rest = f - att.inverse() * a_n;
    if (at_rest.norm() - g).abs() > 0.2 * g {
        return Err(input(format!(
            "{}: moving at t = {:.2} s, the accelerometers' mean specific force less the GNSS \
             acceleration is {:.3} m/s² where gravity is {g:.3} m/s²: check their units (m/s², \
             or g for a raw CSV), which columns hold them, and imu.mount_rpy_deg",
            imu_name(earth),
            e.t,
            at_rest.norm()
        )));
    }
    let n = &af.noise;
    let noise = (n.accel.density / window.sqrt()).max() / g;
    let accel = si.zip_map(&sj, f64::hypot).max() / window / g;
    let level = earth.start_mode.level_sigma.hypot(noise).hypot(accel);
    let gm = n.gyro.bias_markov.map_or_else(Vector3::zeros, |(s, _)| s);
    let am = n.accel.bias_markov.map_or(0.0, |(s, _)| s.max());
    let lever = earth.lever_arm;
    let pc = position_cov(e, earth);
    let sigma = AlignmentSigma {
        position: pc.diagonal().map(|v| v.sqrt() + lever.norm()),
        velocity: si.map(|v| v.max(0.01) + w.norm() * lever.norm()),
        level,
        yaw: yaw_sigma,
        gyro_bias: n
            .gyro
            .bias_sigma
            .zip_map(&gm, f64::hypot)
            .map(|v| v.max(1e-6)),
        accel_bias: n.accel.bias_sigma.map(|v| v.max(1e-3)),
        accel_bias_vertical: n.accel.bias_sigma.max().hypot(am).max(1e-3),
        gyro_scale: n.gyro.scale_sigma.map(|v| v.max(1e-4)),
        accel_scale: n.accel.scale_sigma.map(|v| v.max(1e-4)),
    };
    let x = InsState::new(EarthNav {
        pos: pos.offset_ned(&-(att * lever)),
        vel: vi + a_n * age_i - att * w.cross(&lever),
        att,
    });
    let found = StaticAlignment {
        roll,
        pitch,
        gyro_bias: Vector3::zeros(),
        accel_bias: Vector3::zeros(),
    };
    Ok((
        x,
        aligned_covariance::<D>(&att, g, &sigma),
        found,
        yaw_sigma,
    ))
}
