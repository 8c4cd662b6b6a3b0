//! Where and how the filter starts: the standing period and its static
//! alignment, in motion ([`super::motion`]), or the truth.

use nalgebra::Vector3;
use sins_aided::InsState;
use sins_aided::init::{
    AlignmentSigma, StaticAlignment, aligned_covariance, gyrocompass, gyrocompass_sigma,
    static_alignment,
};
use sins_attitude::EulerAngles;
use sins_earth::Site;
use sins_strapdown::mechanization::wgs84::EarthNav;
use sins_ukf::Cov;

use super::inputs::{self, Epoch, Inputs, imu_name, position_cov, velocity_cov};
use super::motion::motion_start;
use super::{MIN_STATIC_S, MOTION_WINDOW_S, UNKNOWN_YAW_SIGMA, input};
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings, StartMethod};

/// How the filter starts.
#[derive(Clone, Copy, Debug)]
pub(super) enum Method {
    /// Static alignment over the standing period before the start epoch.
    Align {
        /// Its length, s.
        static_s: f64,
        /// Fine alignment: the vehicle keeps standing until this relative
        /// time, and the filter runs on with zero-velocity updates until
        /// then (`f64::NEG_INFINITY`: none).
        fine_until: f64,
    },
    /// In motion: levelling from the specific force less the GNSS
    /// acceleration over the window since the visible epoch of index
    /// `from`, the heading from the start epoch's course.
    Motion {
        /// The window's first epoch.
        from: usize,
    },
    /// From the truth at the start epoch.
    Truth(InsState),
}

impl Method {
    /// The name in `summary.json`.
    pub(super) fn name(&self) -> &'static str {
        match self {
            Self::Align { .. } => "align",
            Self::Motion { .. } => "motion",
            Self::Truth(..) => "truth",
        }
    }
}

/// Chooses the start epoch: the end of the first standing period (visible
/// epochs below the static speed), the first epoch the truth covers, or
/// the first where an in-motion alignment can be made ([`motion_start`]):
/// with `aided.start = "motion"`, and with `"align"` when the log does not
/// start with a standing period long enough to level (a warning says so).
pub(super) fn choose(
    earth: &EarthSettings,
    inputs: &mut Inputs,
    warnings: &mut Vec<String>,
) -> Result<(usize, Method), LogRunError> {
    let first = inputs
        .epochs
        .iter()
        .position(|e| e.t >= inputs.imu_first)
        .ok_or_else(|| input("no GNSS epoch lies inside the IMU log"))?;
    match earth.start_mode.method {
        StartMethod::Motion => in_motion(earth, &inputs.epochs, first, "aided.start = \"motion\""),
        StartMethod::Truth => truth_start(inputs, first),
        StartMethod::Align => {
            let standing = standing_start(earth, &inputs.epochs, first, inputs.imu_first);
            standing.or_else(|why| {
                let (i, m) = in_motion(earth, &inputs.epochs, first, &why)?;
                warnings.push(format!(
                    "{why}: aligned in motion at t = {:.2} s instead, from the GNSS velocity and \
                     course (aided.start = \"motion\" does so without this warning)",
                    inputs.epochs[i].t
                ));
                Ok((i, m))
            })
        }
    }
}

/// The in-motion start ([`motion_start`]), or an error that says `why` it
/// was tried and why it cannot be made.
fn in_motion(
    earth: &EarthSettings,
    epochs: &[Epoch],
    first: usize,
    why: &str,
) -> Result<(usize, Method), LogRunError> {
    motion_start(earth, epochs, first).ok_or_else(|| {
        input(format!(
            "{why}, and no visible GNSS epoch faster than aided.yaw_speed_mps = {} m/s with a \
             velocity (the log's, or from the position change over at most {MOTION_WINDOW_S} s) \
             has a visible one with a velocity {MOTION_WINDOW_S}–{} s before it inside the IMU \
             log for an in-motion alignment: lower aided.yaw_speed_mps, check the outages \
             ([gnss.outages]), or start from a truth (aided.start = \"truth\")",
            earth.start_mode.yaw_speed_mps,
            2.0 * MOTION_WINDOW_S
        ))
    })
}

/// The first GNSS epoch from `first` on that the truth covers.
fn truth_start(inputs: &mut Inputs, first: usize) -> Result<(usize, Method), LogRunError> {
    let tc = inputs
        .truth
        .as_mut()
        .expect("validated: start = truth needs log.truth");
    for (i, e) in inputs.epochs.iter().enumerate().skip(first) {
        if let Some((pos, vel, att)) = tc.at(e.t)? {
            let x = InsState::new(EarthNav { pos, vel, att });
            return Ok((i, Method::Truth(x)));
        }
    }
    Err(input(
        "aided.start = \"truth\": the truth covers no GNSS epoch inside the IMU log",
    ))
}

/// The static start at the end of the standing period that begins at
/// epoch `first` (with a fine alignment, earlier), or why there is none:
/// the first epoch is withheld or moving, or the standing is too short.
fn standing_start(
    earth: &EarthSettings,
    epochs: &[Epoch],
    first: usize,
    imu_first: f64,
) -> Result<(usize, Method), String> {
    let still = earth.start_mode.static_speed_mps;
    let e0 = &epochs[first];
    if e0.outage.is_some() {
        return Err(format!(
            "aided.start = \"align\": the first GNSS epoch inside the IMU log (t = {:.2} s) is \
             withheld (an outage), so the vehicle cannot be seen standing",
            e0.t
        ));
    }
    if e0.speed >= still {
        return Err(format!(
            "aided.start = \"align\": the vehicle moves at the start (GNSS speed {:.2} m/s at \
             t = {:.2} s, the first epoch inside the IMU log; aided.static_speed_mps = {still})",
            e0.speed, e0.t
        ));
    }
    let mut end = first;
    while end + 1 < epochs.len()
        && epochs[end + 1].outage.is_none()
        && epochs[end + 1].speed < still
    {
        end += 1;
    }
    // An epoch's velocity refers to a time before it (gnss.velocity_latency_s
    // for a logged velocity, half the interval for one from the positions):
    // the last still one says the vehicle stood until then, and it may have
    // moved off after. The standing ends at the last epoch by then (a
    // millisecond's tolerance for the times' rounding).
    let known = epochs[end].t - inputs::velocity_age(earth, epochs, end) + 1e-3;
    while end > first && epochs[end].t > known {
        end -= 1;
    }
    let static_s = epochs[end].t.min(known) - imu_first.max(0.0);
    if static_s < MIN_STATIC_S {
        return Err(format!(
            "aided.start = \"align\": the vehicle stands for {static_s:.2} s only at the start \
             (GNSS speed below {still} m/s); levelling needs at least {MIN_STATIC_S} s"
        ));
    }
    // Fine alignment: the coarse one over the first part, the filter with
    // zero-velocity updates over the last `fine_align_s` of the standing.
    let fine = earth.start_mode.fine_align_s;
    if fine > 0.0 && static_s - fine >= MIN_STATIC_S {
        let t_coarse = epochs[end].t - fine;
        let start = (first..=end)
            .find(|&i| epochs[i].t >= t_coarse)
            .unwrap_or(end);
        let static_s = epochs[start].t - imu_first.max(0.0);
        return Ok((
            start,
            Method::Align {
                static_s,
                fine_until: epochs[end].t,
            },
        ));
    }
    Ok((
        end,
        Method::Align {
            static_s,
            fine_until: f64::NEG_INFINITY,
        },
    ))
}

/// The aligned state and its covariance from the standing period's mean
/// specific force `f` and rate `w` (body axes), at the start epoch `e`.
pub(super) fn align<const D: usize>(
    earth: &EarthSettings,
    af: &AidedFilter,
    e: &Epoch,
    f: &Vector3<f64>,
    w: &Vector3<f64>,
    static_s: f64,
) -> Result<(InsState, Cov<D>, StaticAlignment, Heading), LogRunError> {
    let pos = e.rec.pos;
    let g = Site::new(pos.lat, pos.h).gravity;
    if (f.norm() - g).abs() > 0.2 * g {
        return Err(input(format!(
            "{}: standing, the accelerometers read a mean specific force of {:.3} m/s² where \
             gravity is {g:.3} m/s²: check their units (m/s², or g for a raw CSV) and which \
             columns hold them",
            imu_name(earth),
            f.norm()
        )));
    }
    let mut a = static_alignment(f, w, pos.lat, pos.h);
    let n = &af.noise;
    // Gyrocompassing, where the gyro's bias and noise allow.
    let avg = |d: &Vector3<f64>| d / static_s.sqrt();
    let level = earth
        .start_mode
        .level_sigma
        .hypot(avg(&n.accel.density).max() / g);
    let horiz = |v: Vector3<f64>| v.x.max(v.y);
    let gm = n.gyro.bias_markov.map_or_else(Vector3::zeros, |(s, _)| s);
    let rate_sigma = horiz(n.gyro.bias_sigma)
        .hypot(horiz(gm))
        .hypot(horiz(avg(&n.gyro.density)));
    let compass_sigma = gyrocompass_sigma(rate_sigma, level, pos.lat);
    let compass = compass_sigma <= earth.start_mode.gyrocompass_max_sigma;
    let yaw = if compass {
        gyrocompass(w, a.roll, a.pitch)
    } else {
        0.0
    };
    let att = EulerAngles {
        yaw,
        pitch: a.pitch,
        roll: a.roll,
    }
    .to_quaternion();
    // The whole Earth rate at the start's attitude comes out of the mean
    // rate. With a gyrocompass heading the rest is the gyros' bias. Without,
    // the heading is taken as 0, as the mechanization takes it, so that a
    // standing filter sees no rate and no update while the heading is
    // unknown (ZUPT, ZARU, a fine alignment) reads the Earth rate's
    // misplaced horizontal part as a tilt or a bias; the estimate then holds
    // h(ψ) − h(0) of that part (`horizontal_earth_rate`) besides the bias,
    // and the runner removes it once the course gives the heading ψ.
    let bg0 = w - att.inverse() * Site::new(pos.lat, pos.h).earth_rate();
    if compass {
        a.gyro_bias = bg0;
    }
    let heading = Heading {
        compass,
        sigma: compass_sigma,
    };
    let yaw_sigma = if compass {
        compass_sigma
    } else {
        UNKNOWN_YAW_SIGMA
    };
    let sigma = standing_sigma(earth, af, e, static_s, (level, yaw_sigma));
    let lever = earth.lever_arm;
    let mut x = InsState::new(EarthNav {
        pos: pos.offset_ned(&-(att * lever)),
        vel: e.rec.vel.map_or(Vector3::zeros(), |(v, _)| v),
        att,
    });
    x.bg = bg0;
    x.ba = a.accel_bias;
    Ok((x, aligned_covariance::<D>(&att, g, &sigma), a, heading))
}

/// The aligned state's σ after a standing period of `static_s` seconds at
/// the start epoch `e`, with the levelling's and the heading's σ (rad).
fn standing_sigma(
    earth: &EarthSettings,
    af: &AidedFilter,
    e: &Epoch,
    static_s: f64,
    (level, yaw): (f64, f64),
) -> AlignmentSigma {
    let n = &af.noise;
    let avg = |d: &Vector3<f64>| d / static_s.sqrt();
    let gm = n.gyro.bias_markov.map_or_else(Vector3::zeros, |(s, _)| s);
    // The gyro bias after averaging: the white noise over the period, and
    // the in-run instability on top.
    let bg_sigma = avg(&n.gyro.density)
        .zip_map(&gm, f64::hypot)
        .map(|v| v.max(1e-6));
    let pc = position_cov(e, earth);
    let vel_sigma = e.rec.vel.map_or(Vector3::repeat(0.1), |(_, c)| {
        velocity_cov(&c, e.rec.quality, earth)
            .diagonal()
            .map(f64::sqrt)
    });
    AlignmentSigma {
        position: pc.diagonal().map(|v| v.sqrt() + earth.lever_arm.norm()),
        velocity: vel_sigma.map(|v| v.max(0.01)),
        level,
        yaw,
        gyro_bias: bg_sigma,
        accel_bias: n.accel.bias_sigma.map(|v| v.max(1e-3)),
        accel_bias_vertical: (avg(&n.accel.density).max())
            .hypot(n.accel.bias_markov.map_or(0.0, |(s, _)| s.max()))
            .max(1e-4),
        gyro_scale: n.gyro.scale_sigma.map(|v| v.max(1e-4)),
        accel_scale: n.accel.scale_sigma.map(|v| v.max(1e-4)),
    }
}

/// Whether the standing period's gyrocompass set the heading, and its
/// predicted 1σ (rad).
#[derive(Clone, Copy, Debug)]
pub(super) struct Heading {
    pub(super) compass: bool,
    pub(super) sigma: f64,
}

/// The covariance of a start from the truth: small navigation errors, the
/// sensor's spreads for its errors.
pub(super) fn truth_covariance<const D: usize>(af: &AidedFilter, x: &InsState) -> Cov<D> {
    let n = &af.noise;
    let sigma = AlignmentSigma {
        position: Vector3::repeat(0.05),
        velocity: Vector3::repeat(0.05),
        level: 0.1f64.to_radians(),
        yaw: 0.5f64.to_radians(),
        gyro_bias: n.gyro.bias_sigma.map(|v| v.max(1e-5)),
        accel_bias: n.accel.bias_sigma.map(|v| v.max(1e-3)),
        accel_bias_vertical: n.accel.bias_sigma.max().max(1e-3),
        gyro_scale: n.gyro.scale_sigma.map(|v| v.max(1e-4)),
        accel_scale: n.accel.scale_sigma.map(|v| v.max(1e-4)),
    };
    let g = Site::new(x.nav.pos.lat, x.nav.pos.h).gravity;
    aligned_covariance::<D>(&x.nav.att, g, &sigma)
}

/// The alignment a truth start reports (roll, pitch; no biases found).
pub(super) fn reported(x: &InsState) -> StaticAlignment {
    let e = x.nav.euler();
    StaticAlignment {
        roll: e.roll,
        pitch: e.pitch,
        gyro_bias: Vector3::zeros(),
        accel_bias: Vector3::zeros(),
    }
}
