//! Truth trajectories from segments (algorithm §2), in closed form.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use sins_attitude::{exact_step, rotate_dcm};

/// Standard gravity `g^E = [0, 0, 9.80665]` m/s² (NED: down is +z).
pub const GRAVITY_NED: Vector3<f64> = Vector3::new(0.0, 0.0, 9.806_65);

/// A sample time within this of a segment boundary, below it, counts as on
/// the boundary (algorithm §2).
pub const BOUNDARY_TOLERANCE_S: f64 = 1e-9;

/// One piece of a trajectory. Each holds for its duration; segments are
/// half-open `[t_s, t_s + T)` except the last, which is closed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// Constant kinematic acceleration `a^E` (navigation frame) and constant
    /// body rate `ω^b`.
    Constant {
        /// Duration, s.
        duration: f64,
        /// Kinematic acceleration in `E`, m/s².
        accel_nav: Vector3<f64>,
        /// Body rate, rad/s.
        rate_body: Vector3<f64>,
    },
    /// Classic coning motion: a body axis sweeps a cone of half-angle `β`
    /// about a fixed direction at angular frequency `Ω`, while the body
    /// accelerates at a constant `a^E`. In the cone's own frame
    /// `q_c(τ) = [cos(β/2), sin(β/2) cos Ωτ, sin(β/2) sin Ωτ, 0]` and the body
    /// rate is `ω^b = [−Ω sin β sin Ωτ, Ω sin β cos Ωτ, −2 Ω sin²(β/2)]`; the
    /// attitude is `q(τ) = q_s ⊗ q_c(0)⁻¹ ⊗ q_c(τ)`, continuous at the start.
    Coning {
        /// Duration, s.
        duration: f64,
        /// Kinematic acceleration in `E`, m/s².
        accel_nav: Vector3<f64>,
        /// Half-angle `β` of the cone, rad.
        half_angle: f64,
        /// Coning frequency `Ω`, rad/s.
        rate: f64,
    },
}

impl Segment {
    /// Duration, s.
    #[must_use]
    pub fn duration(&self) -> f64 {
        match self {
            Self::Constant { duration, .. } | Self::Coning { duration, .. } => *duration,
        }
    }

    fn accel(&self) -> Vector3<f64> {
        match self {
            Self::Constant { accel_nav, .. } | Self::Coning { accel_nav, .. } => *accel_nav,
        }
    }

    /// Body rate `τ` seconds into the segment.
    fn rate_at(&self, tau: f64) -> Vector3<f64> {
        match *self {
            Self::Constant { rate_body, .. } => rate_body,
            Self::Coning {
                half_angle, rate, ..
            } => {
                let (s, c) = (rate * tau).sin_cos();
                let sb = half_angle.sin();
                let h = (half_angle / 2.0).sin();
                Vector3::new(-rate * sb * s, rate * sb * c, -2.0 * rate * h * h)
            }
        }
    }

    /// Attitude `τ` seconds into the segment, from the attitude at its start.
    fn attitude_at(&self, q_start: &Quaternion<f64>, tau: f64) -> Quaternion<f64> {
        match *self {
            Self::Constant { rate_body, .. } => exact_step(q_start, &rate_body, tau),
            Self::Coning {
                half_angle, rate, ..
            } => {
                let (c, s) = ((half_angle / 2.0).cos(), (half_angle / 2.0).sin());
                let qc0 = Quaternion::new(c, s, 0.0, 0.0);
                let (st, ct) = (rate * tau).sin_cos();
                let qc = Quaternion::new(c, s * ct, s * st, 0.0);
                q_start * qc0.conjugate() * qc
            }
        }
    }
}

/// The true state at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthSample {
    /// Time, s.
    pub t: f64,
    /// Position in `E`, m.
    pub r: Vector3<f64>,
    /// Velocity in `E`, m/s.
    pub v: Vector3<f64>,
    /// Attitude `Q_b^E`.
    pub q: UnitQuaternion<f64>,
    /// True specific force in body axes, `f^b = C(q)ᵀ (a^E − g^E)`, m/s².
    pub f: Vector3<f64>,
    /// True body rate, rad/s.
    pub w: Vector3<f64>,
}

/// Why a trajectory is invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryError {
    /// Index of the segment, or `None` for the trajectory as a whole.
    pub segment: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.segment {
            Some(i) => write!(f, "segment {i}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for TrajectoryError {}

/// The time and state at which a segment starts.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Start {
    t: f64,
    r: Vector3<f64>,
    v: Vector3<f64>,
    q: Quaternion<f64>,
}

/// A trajectory: initial position, velocity and attitude, and segments.
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// use sins_strapdown::{Segment, Trajectory, GRAVITY_NED};
/// // The paper's default: from rest, level, heading north, 20 m/s² north for 60 s.
/// let t = Trajectory::new(
///     Vector3::zeros(), Vector3::zeros(), UnitQuaternion::identity(), GRAVITY_NED,
///     vec![Segment::Constant { duration: 60.0, accel_nav: Vector3::new(20.0, 0.0, 0.0), rate_body: Vector3::zeros() }],
/// ).unwrap();
/// let end = t.sample(60.0);
/// assert_eq!(end.r.x, 36_000.0);
/// assert_eq!(end.f, Vector3::new(20.0, 0.0, -9.80665));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    gravity: Vector3<f64>,
    segments: Vec<Segment>,
    /// Start time and state of each segment.
    starts: Vec<Start>,
    duration: f64,
}

impl Trajectory {
    /// Builds a trajectory; fails on a non-finite value, a non-positive
    /// duration, or no segment at all.
    pub fn new(
        r0: Vector3<f64>,
        v0: Vector3<f64>,
        q0: UnitQuaternion<f64>,
        gravity: Vector3<f64>,
        segments: Vec<Segment>,
    ) -> Result<Self, TrajectoryError> {
        let whole = |m: &str| TrajectoryError {
            segment: None,
            message: m.to_owned(),
        };
        if segments.is_empty() {
            return Err(whole("a trajectory needs at least one segment"));
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(&r0)
            || !finite(&v0)
            || !finite(&gravity)
            || !q0.coords.iter().all(|x| x.is_finite())
        {
            return Err(whole("the initial state and gravity must be finite"));
        }
        let mut starts = Vec::with_capacity(segments.len());
        let (mut t, mut r, mut v, mut q) = (0.0, r0, v0, *q0.quaternion());
        for (i, s) in segments.iter().enumerate() {
            let bad = |m: String| TrajectoryError {
                segment: Some(i),
                message: m,
            };
            let d = s.duration();
            if !(d.is_finite() && d > 0.0) {
                return Err(bad(format!("duration must be finite and > 0, got {d}")));
            }
            if !finite(&s.accel()) {
                return Err(bad("acceleration must be finite".into()));
            }
            match s {
                Segment::Constant { rate_body, .. } if !finite(rate_body) => {
                    return Err(bad("body rate must be finite".into()));
                }
                Segment::Coning {
                    half_angle, rate, ..
                } if !(half_angle.is_finite() && rate.is_finite()) => {
                    return Err(bad("cone half-angle and rate must be finite".into()));
                }
                _ => {}
            }
            starts.push(Start { t, r, v, q });
            let a = s.accel();
            r += v * d + a * (0.5 * d * d);
            v += a * d;
            q = s.attitude_at(&q, d);
            t += d;
        }
        Ok(Self {
            gravity,
            segments,
            starts,
            duration: t,
        })
    }

    /// Total duration, s.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Gravity `g^E`.
    #[must_use]
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The segments.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The index of the segment that applies at `t`: the last one starting at
    /// or before `t + 1e-9 s` (so a time just below a boundary counts as on
    /// it, and the new segment applies there).
    #[must_use]
    pub fn segment_at(&self, t: f64) -> usize {
        self.starts
            .iter()
            .rposition(|s| s.t <= t + BOUNDARY_TOLERANCE_S)
            .unwrap_or(0)
    }

    /// The exact truth at time `t` (times past the end extend the last
    /// segment; times before 0 extend the first).
    ///
    /// ```
    /// use nalgebra::{UnitQuaternion, Vector3};
    /// use sins_strapdown::{Segment, Trajectory, GRAVITY_NED};
    /// let turn = Segment::Constant { duration: 10.0, accel_nav: Vector3::zeros(), rate_body: Vector3::new(0.0, 0.0, 0.1) };
    /// let t = Trajectory::new(Vector3::zeros(), Vector3::zeros(), UnitQuaternion::identity(), GRAVITY_NED, vec![turn]).unwrap();
    /// // After 10 s at 0.1 rad/s about the down axis, heading is 1 rad.
    /// let s = t.sample(10.0);
    /// assert!((s.q.angle() - 1.0).abs() < 1e-15);
    /// assert!((s.f - Vector3::new(0.0, 0.0, -9.80665)).norm() < 1e-14);
    /// ```
    #[must_use]
    pub fn sample(&self, t: f64) -> TruthSample {
        let i = self.segment_at(t);
        let seg = &self.segments[i];
        let st = &self.starts[i];
        let tau = t - st.t;
        let a = seg.accel();
        let r = st.r + st.v * tau + a * (0.5 * tau * tau);
        let v = st.v + a * tau;
        let q = UnitQuaternion::new_normalize(seg.attitude_at(&st.q, tau));
        // f^b = C(q)ᵀ (a − g) = C(q⁻¹)(a − g)
        let f = rotate_dcm(&q.conjugate().into_inner(), &(a - self.gravity));
        TruthSample {
            t,
            r,
            v,
            q,
            f,
            w: seg.rate_at(tau),
        }
    }

    /// The largest magnitude, over samples at `dt`, of any axis of the true
    /// specific force and body rate — to compare with a sensor's range.
    #[must_use]
    pub fn peak_signals(&self, dt: f64) -> (f64, f64) {
        self.peak_signals_until(dt, self.duration)
    }

    /// [`peak_signals`](Self::peak_signals) over `[0, min(t_end, duration)]`
    /// only (a scenario that runs for less than its trajectory lasts).
    #[must_use]
    pub fn peak_signals_until(&self, dt: f64, t_end: f64) -> (f64, f64) {
        let n = (self.duration.min(t_end) / dt + BOUNDARY_TOLERANCE_S).floor() as usize;
        (0..=n).fold((0.0f64, 0.0f64), |(pf, pw), k| {
            let s = self.sample(k as f64 * dt);
            (pf.max(s.f.amax()), pw.max(s.w.amax()))
        })
    }
}
