//! The IMU log as body-axis increments up to the filter's start and after:
//! the samples, their gaps, and the sums an alignment needs.

use nalgebra::{UnitQuaternion, Vector3};
use sins_logs::imu::{ImuKind, ImuRecord};
use sins_strapdown::mechanization::wgs84::Increment;

use super::inputs::ImuStream;
use crate::monte_carlo::earth::increment_of;
use crate::realdata::LogRunError;
use crate::scenario::EarthSettings;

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

    /// Reads the rest of the log without navigating it (the run ends at the
    /// last GNSS epoch), so that a bad line after it — a cut last line, a
    /// field that is not a number, time going back — is refused as
    /// anywhere else in the file.
    pub(super) fn check_rest(&mut self) -> Result<(), LogRunError> {
        while let Some(r) = self.stream.next() {
            r?;
        }
        Ok(())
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

/// The IMU interval that spans the filter's start: its increment, its end
/// time and its odometer reading.
pub(super) type Carry = (Increment, f64, Option<f64>);

/// What the IMU gave up to the start: the standing period's sums of
/// specific force and rate (body axes) and their count, and the part after
/// the start of the interval that holds it (with that interval's end).
pub(super) struct ToStart {
    pub(super) sum_f: Vector3<f64>,
    pub(super) sum_w: Vector3<f64>,
    pub(super) n: u64,
    pub(super) carry: Option<Carry>,
    /// The velocity increments of the samples inside the in-motion
    /// window, in the body frame at the window's start (each turned by the
    /// gyros' rotation since), that rotation on to the start (`t_start`),
    /// and the increments' total time: the mean specific force over the
    /// window in the body frame at the start is `rot⁻¹ dv / time` (a
    /// vehicle that turns while the window's acceleration is summed).
    pub(super) dv: Vector3<f64>,
    pub(super) rot: UnitQuaternion<f64>,
    pub(super) time: f64,
    /// The rate of the last sample before the start (body axes, rad/s).
    pub(super) last_w: Vector3<f64>,
    /// The rates of the window's first and last samples (rad/s), and the
    /// rotation from the body frame at the window's end to that at its
    /// start (from the gyros): the antenna's lever-arm velocity at both
    /// ends, which the GNSS acceleration holds.
    pub(super) window_w: (Vector3<f64>, Vector3<f64>),
    pub(super) window_rot: UnitQuaternion<f64>,
}

impl ToStart {
    /// The mean specific force over the window in the body frame at the
    /// start (m/s²).
    pub(super) fn turned_mean_f(&self) -> Vector3<f64> {
        self.rot.inverse() * self.dv / self.time
    }
}

/// Reads the IMU up to `t_start`: the plain sums from `from` on, the
/// turned one over the samples inside `window` (`(from, until)` of an
/// in-motion alignment; `None`: not kept).
pub(super) fn read_to_start(
    s: &mut Sampler,
    from: f64,
    window: Option<(f64, f64)>,
    t_start: f64,
) -> Result<ToStart, LogRunError> {
    // A sample whose ends are within this of the window's are inside.
    const SLACK_S: f64 = 1e-6;
    let mut r = ToStart {
        sum_f: Vector3::zeros(),
        sum_w: Vector3::zeros(),
        n: 0,
        carry: None,
        dv: Vector3::zeros(),
        rot: UnitQuaternion::identity(),
        time: 0.0,
        last_w: Vector3::zeros(),
        window_w: (Vector3::zeros(), Vector3::zeros()),
        window_rot: UnitQuaternion::identity(),
    };
    while let Some(next) = s.next() {
        let (ts, t, inc, odo) = next?;
        if t <= t_start {
            r.last_w = inc.dtheta / inc.dt;
            if ts >= from - s.dt() {
                r.sum_f += inc.dv / inc.dt;
                r.sum_w += inc.dtheta / inc.dt;
                r.n += 1;
            }
            if let Some((w0, w1)) = window
                && ts >= w0 - SLACK_S
            {
                let inside = t <= w1 + SLACK_S;
                if inside {
                    // The increment at the sample's middle attitude.
                    let half = UnitQuaternion::from_scaled_axis(inc.dtheta * 0.5);
                    r.dv += r.rot * (half * inc.dv);
                    if r.time == 0.0 {
                        r.window_w.0 = inc.dtheta / inc.dt;
                    }
                    r.time += inc.dt;
                    r.window_w.1 = inc.dtheta / inc.dt;
                }
                r.rot *= UnitQuaternion::from_scaled_axis(inc.dtheta);
                if inside {
                    r.window_rot = r.rot;
                }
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
