//! The in-motion alignment: where it can start (an epoch with a GNSS
//! velocity and another a second before it), and the state it starts from
//! (levelling from the IMU's specific force less the GNSS acceleration,
//! the heading from the course).

use nalgebra::{UnitQuaternion, Vector3};
use sins_aided::InsState;
use sins_aided::init::{AlignmentSigma, StaticAlignment, aligned_covariance, level_in_motion};
use sins_attitude::EulerAngles;
use sins_earth::Site;
use sins_strapdown::mechanization::wgs84::EarthNav;
use sins_ukf::Cov;

use super::inputs::{self, Epoch, imu_name, position_cov, velocity_cov};
use super::sampler::ToStart;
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
/// before the epoch it refers to (s, [`inputs::velocity_age`]): the log's
/// velocity, or the position change since the visible epoch before.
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
        return Some((v, s, inputs::velocity_age(earth, epochs, k)));
    }
    let p = epochs.get(k.checked_sub(1)?)?;
    let dt = e.t - p.t;
    if p.outage.is_some() || !(dt > 0.0 && dt <= MOTION_WINDOW_S) {
        return None;
    }
    let s =
        (position_cov(p, earth).diagonal() + position_cov(e, earth).diagonal()).map(f64::sqrt) / dt;
    let age = inputs::velocity_age(earth, epochs, k);
    Some((p.rec.pos.ned_to(&e.rec.pos) / dt, s, age))
}

/// The in-motion window of epochs `(i, j)` on the velocities' own time
/// base ([`velocity_of`]: each refers to a time before its epoch), in
/// relative seconds: the GNSS acceleration is the velocity change over it,
/// and the IMU's specific force is averaged over the same span.
pub(super) fn window(
    earth: &EarthSettings,
    epochs: &[Epoch],
    (i, j): (usize, usize),
) -> (f64, f64) {
    let age = |k: usize| velocity_of(earth, epochs, k).map_or(0.0, |v| v.2);
    (epochs[j].t - age(j), epochs[i].t - age(i))
}

/// The state and covariance of an in-motion start at epoch `i`, levelled
/// over the window since epoch `j` ([`motion_start`], [`window`]) from
/// what the IMU gave over it (`pre`: the mean specific force in the body
/// frame at the start, [`ToStart::turned_mean_f`], the rates and rotations
/// of the window's ends), and what the start found (roll, pitch; no sensor
/// error) with the heading's 1σ (rad).
///
/// The acceleration over the window is the IMU's velocity change
/// `a = ((v_i − u_i) − (v_j − u_j)) / Δt`, with `u = C (ω × l)` the
/// antenna's lever-arm velocity at each end; the accelerometers feel
/// `a + 2 ω_ie × v̄` beyond gravity. The start's velocity is `v_i − u_i`
/// carried by `a` over the time it lags the epoch; the heading is its
/// course; roll and pitch are [`level_in_motion`]'s. The attitude and the
/// lever-arm terms need each other: three rounds from none. The tilt's 1σ:
/// the horizontal accelerometer bias over `g` (tied to it in the
/// covariance, as at rest), and on top `aided.level_sigma_deg`, the
/// acceleration's error `√(σ_i² + σ_j²) / Δt` and the accelerometer noise
/// over the window over `g`, the gyro bias over the time from the window's
/// middle to the start (the gyros turn gravity too), and the heading's
/// error times the horizontal acceleration over `g`. The biases start at
/// zero with their turn-on and in-run σ.
pub(super) fn align_in_motion<const D: usize>(
    earth: &EarthSettings,
    af: &AidedFilter,
    epochs: &[Epoch],
    (i, j): (usize, usize),
    pre: &ToStart,
) -> Result<(InsState, Cov<D>, StaticAlignment, f64), LogRunError> {
    let f = &pre.turned_mean_f();
    let w = &pre.last_w;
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
    let lever = earth.lever_arm;
    let coriolis = 2.0 * site.earth_rate().cross(&(0.5 * (vi + vj)));
    let (att, (roll, pitch), a, v) =
        attitude_and_velocity(f, pre, lever, (vi, vj), (window, age_i), coriolis);
    let a_n = a + coriolis;
    let yaw_sigma = (e.speed_sigma / e.speed).hypot(earth.start_mode.course_sigma);
    let at_rest = f - att.inverse() * a_n;
    if (at_rest.norm() - g).abs() > 0.2 * g {
        return Err(input(format!(
            "{}: moving at t = {:.2} s, the accelerometers' mean specific force less the GNSS \
             acceleration is {:.3} m/s² where gravity is {g:.3} m/s²: check their units (m/s², \
             or g for a raw CSV), which columns hold them, imu.mount_rpy_deg, and the GNSS \
             velocity's time (gnss.velocity_latency_s, imu.time_offset_s)",
            imu_name(earth),
            e.t,
            at_rest.norm()
        )));
    }
    let n = &af.noise;
    let noise = (n.accel.density / window.sqrt()).max() / g;
    let accel = si.zip_map(&sj, f64::hypot).max() / window / g;
    let gm = n.gyro.bias_markov.map_or_else(Vector3::zeros, |(s, _)| s);
    let gyro_h = n.gyro.bias_sigma.zip_map(&gm, f64::hypot);
    let turned = gyro_h.x.max(gyro_h.y) * (age_i + 0.5 * window);
    let heading = a.xy().norm() * yaw_sigma / g;
    let level = earth.start_mode.level_sigma.hypot(noise).hypot(accel);
    let level = level.hypot(turned).hypot(heading);
    let am = n.accel.bias_markov.map_or(0.0, |(s, _)| s.max());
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
        vel: v,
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

/// The attitude at the start (with its roll and pitch), the IMU's
/// acceleration over the window and its velocity at the start, from the
/// window's mean specific force `f` in the body frame at the start and the
/// antenna's velocities `v_i`, `v_j` over the window of length `Δt` whose
/// end lags the start by `age_i` (see [`align_in_motion`]).
fn attitude_and_velocity(
    f: &Vector3<f64>,
    pre: &ToStart,
    lever: Vector3<f64>,
    (vi, vj): (Vector3<f64>, Vector3<f64>),
    (window, age_i): (f64, f64),
    coriolis: Vector3<f64>,
) -> (UnitQuaternion<f64>, (f64, f64), Vector3<f64>, Vector3<f64>) {
    // The antenna's velocity is the IMU's plus the lever arm's, C (ω × l),
    // at the window's ends: taken out of the velocities (and so of the
    // acceleration) with the attitude found, which needs them; three
    // rounds from none, and the attitude of the last.
    let (mut a, mut v) = ((vi - vj) / window, vi + (vi - vj) / window * age_i);
    let (mut att, mut roll, mut pitch) = (UnitQuaternion::identity(), 0.0, 0.0);
    for round in 0..4 {
        let yaw = v.y.atan2(v.x);
        // What the accelerometers feel beyond gravity: the velocity's
        // change and the Coriolis acceleration (2 ω_ie × v: 0.01° of tilt
        // at 10 m/s).
        (roll, pitch) = level_in_motion(f, &(a + coriolis), yaw);
        att = EulerAngles { yaw, pitch, roll }.to_quaternion();
        if round == 3 {
            break;
        }
        let c_w0 = att * pre.rot.inverse();
        let c_w1 = c_w0 * pre.window_rot;
        let (u0, u1) = (
            c_w0 * pre.window_w.0.cross(&lever),
            c_w1 * pre.window_w.1.cross(&lever),
        );
        a = ((vi - u1) - (vj - u0)) / window;
        v = vi - u1 + a * age_i;
    }
    (att, (roll, pitch), a, v)
}
