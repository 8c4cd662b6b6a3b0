//! Where and how the filter starts: the standing period and its static
//! alignment, or the truth; and the IMU's increments up to that point.

use nalgebra::Vector3;
use sins_aided::InsState;
use sins_aided::init::{
    AlignmentSigma, StaticAlignment, aligned_covariance, gyrocompass, gyrocompass_sigma,
    static_alignment,
};
use sins_attitude::EulerAngles;
use sins_earth::Site;
use sins_logs::imu::{ImuKind, ImuRecord};
use sins_strapdown::mechanization::wgs84::{EarthNav, Increment};
use sins_ukf::Cov;

use super::inputs::{Epoch, ImuStream, Inputs, imu_name, position_cov, velocity_cov};
use super::{MIN_STATIC_S, UNKNOWN_YAW_SIGMA, input};
use crate::monte_carlo::earth::increment_of;
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings};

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
    /// From the truth at the start epoch.
    Truth(InsState),
}

impl Method {
    /// The name in `summary.json`.
    pub(super) fn name(&self) -> &'static str {
        match self {
            Self::Align { .. } => "align",
            Self::Truth(..) => "truth",
        }
    }
}

/// Chooses the start epoch: the end of the first standing period (visible
/// epochs below the static speed) or the first epoch the truth covers.
pub(super) fn choose(
    earth: &EarthSettings,
    inputs: &mut Inputs,
) -> Result<(usize, Method), LogRunError> {
    let epochs = &inputs.epochs;
    let first = epochs
        .iter()
        .position(|e| e.t >= inputs.imu_first)
        .ok_or_else(|| input("no GNSS epoch lies inside the IMU log"))?;
    if earth.start_mode.from_truth {
        let tc = inputs
            .truth
            .as_mut()
            .expect("validated: start = truth needs log.truth");
        for (i, e) in epochs.iter().enumerate().skip(first) {
            if let Some((pos, vel, att)) = tc.at(e.t)? {
                let x = InsState::new(EarthNav { pos, vel, att });
                return Ok((i, Method::Truth(x)));
            }
        }
        return Err(input(
            "aided.start = \"truth\": the truth covers no GNSS epoch inside the IMU log",
        ));
    }
    let still = earth.start_mode.static_speed_mps;
    let e0 = &epochs[first];
    if e0.outage.is_some() || e0.speed >= still {
        return Err(input(format!(
            "aided.start = \"align\" needs the vehicle standing at the start, but the GNSS speed \
             is {:.2} m/s at the first epoch inside the IMU log (t = {:.2} s): start from a \
             truth (aided.start = \"truth\") or raise aided.static_speed_mps",
            e0.speed, e0.t
        )));
    }
    let mut end = first;
    while end + 1 < epochs.len()
        && epochs[end + 1].outage.is_none()
        && epochs[end + 1].speed < still
    {
        end += 1;
    }
    let static_s = epochs[end].t - inputs.imu_first.max(0.0);
    if static_s < MIN_STATIC_S {
        return Err(input(format!(
            "aided.start = \"align\": the vehicle stands for {static_s:.2} s only at the start \
             (GNSS speed below {still} m/s); levelling needs at least {MIN_STATIC_S} s"
        )));
    }
    // Fine alignment: the coarse one over the first part, the filter with
    // zero-velocity updates over the last `fine_align_s` of the standing.
    let fine = earth.start_mode.fine_align_s;
    if fine > 0.0 && static_s - fine >= MIN_STATIC_S {
        let t_coarse = epochs[end].t - fine;
        let start = (first..=end)
            .find(|&i| epochs[i].t >= t_coarse)
            .unwrap_or(end);
        let static_s = epochs[start].t - inputs.imu_first.max(0.0);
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

/// A sample's interval `(t_start, t_end)`, body-axis increments and
/// odometer speed (m/s), if the log has one.
pub(super) type Sample = (f64, f64, Increment, Option<f64>);

/// The IMU log as body-axis increments, with the gaps counted.
pub(super) struct Sampler {
    pub(super) stream: ImuStream,
    /// The previous sample's time.
    pub(super) prev_t: Option<f64>,
    /// Gaps longer than two nominal intervals: how many, how long in all.
    pub(super) gaps: (usize, f64),
    mount: nalgebra::Matrix3<f64>,
}

impl Sampler {
    pub(super) fn new(stream: ImuStream, earth: &EarthSettings) -> Self {
        Self {
            stream,
            prev_t: None,
            gaps: (0, 0.0),
            mount: earth.mount,
        }
    }

    /// The nominal interval, s.
    pub(super) fn dt(&self) -> f64 {
        self.stream.dt
    }

    /// The increments of a record over the `len` s since the previous one.
    /// After a gap (`len` beyond 1.5 nominal intervals) an increments record
    /// still covers one nominal interval: the lost ones are taken at its mean
    /// rate (a rates record is held over the gap the same way).
    fn body(&self, r: &ImuRecord, len: f64) -> Increment {
        let (kind, dt) = (self.stream.kind, self.stream.dt);
        let z = [
            r.accel.x, r.accel.y, r.accel.z, r.gyro.x, r.gyro.y, r.gyro.z,
        ];
        let inc = increment_of(&z, kind, len).mounted(&self.mount);
        if kind == ImuKind::Increments && len > 1.5 * dt {
            let k = len / dt;
            Increment {
                dtheta: inc.dtheta * k,
                dv: inc.dv * k,
                dt: len,
            }
        } else {
            inc
        }
    }

    /// The next sample's interval `(t_start, t_end)`, increments and
    /// odometer speed; samples that do not advance the time are skipped.
    pub(super) fn next(&mut self) -> Option<Result<Sample, LogRunError>> {
        loop {
            let r = match self.stream.next()? {
                Ok(r) => r,
                Err(e) => return Some(Err(e.into())),
            };
            let ts = self.prev_t.unwrap_or(r.t - self.stream.dt);
            self.prev_t = Some(r.t);
            if r.t <= ts {
                continue;
            }
            if r.t - ts > 2.0 * self.stream.dt {
                self.gaps.0 += 1;
                self.gaps.1 += r.t - ts;
            }
            return Some(Ok((ts, r.t, self.body(&r, r.t - ts), r.odo)));
        }
    }
}

/// What the IMU gave up to the start: the standing period's sums of
/// specific force and rate (body axes) and their count, and the part after
/// the start of the interval that holds it (with that interval's end).
pub(super) struct ToStart {
    pub(super) sum_f: Vector3<f64>,
    pub(super) sum_w: Vector3<f64>,
    pub(super) n: u64,
    pub(super) carry: Option<(Increment, f64, Option<f64>)>,
}

/// Reads the IMU up to `t_start`, summing from `from` on.
pub(super) fn read_to_start(
    s: &mut Sampler,
    from: f64,
    t_start: f64,
) -> Result<ToStart, LogRunError> {
    let mut r = ToStart {
        sum_f: Vector3::zeros(),
        sum_w: Vector3::zeros(),
        n: 0,
        carry: None,
    };
    while let Some(next) = s.next() {
        let (ts, t, inc, odo) = next?;
        if t <= t_start {
            if ts >= from - s.dt() {
                r.sum_f += inc.dv / inc.dt;
                r.sum_w += inc.dtheta / inc.dt;
                r.n += 1;
            }
            continue;
        }
        let part = if ts < t_start {
            inc.split((t_start - ts) / (t - ts)).1
        } else {
            inc
        };
        r.carry = Some((part, t, odo));
        break;
    }
    Ok(r)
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
    let lever = earth.lever_arm;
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
    let sigma = AlignmentSigma {
        position: pc.diagonal().map(|v| v.sqrt() + lever.norm()),
        velocity: vel_sigma.map(|v| v.max(0.01)),
        level,
        yaw: if compass {
            compass_sigma
        } else {
            UNKNOWN_YAW_SIGMA
        },
        gyro_bias: bg_sigma,
        accel_bias: n.accel.bias_sigma.map(|v| v.max(1e-3)),
        accel_bias_vertical: (avg(&n.accel.density).max())
            .hypot(n.accel.bias_markov.map_or(0.0, |(s, _)| s.max()))
            .max(1e-4),
        gyro_scale: n.gyro.scale_sigma.map(|v| v.max(1e-4)),
        accel_scale: n.accel.scale_sigma.map(|v| v.max(1e-4)),
    };
    let mut x = InsState::new(EarthNav {
        pos: pos.offset_ned(&-(att * lever)),
        vel: e.rec.vel.map_or(Vector3::zeros(), |(v, _)| v),
        att,
    });
    x.bg = bg0;
    x.ba = a.accel_bias;
    Ok((x, aligned_covariance::<D>(&att, g, &sigma), a, heading))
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
