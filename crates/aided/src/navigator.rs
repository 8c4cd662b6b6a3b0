//! A filter with its IMU-driven process, GNSS updates and counts: what a
//! program reading a log calls once per IMU interval and once per GNSS
//! epoch.
//!
//! ```text
//! for each IMU interval:      nav.propagate(&raw_increment)       // body axes
//! at a GNSS epoch (inside):   split the interval there, propagate the first part,
//!                             nav.position(fix, cov, gate), nav.velocity(vel, cov, gate)
//! ```
//!
//! The filter is any [`Filter`] of `sins-ukf` on [`InsState`] with 15 or 21
//! error states; the navigator passes it the process ([`InsProcess`]) and
//! the measurement models ([`GnssPosition`], [`GnssVelocity`]), counts what
//! was used and rejected, and keeps the last raw body rate (the velocity
//! update's lever-arm term needs it).

use nalgebra::{Matrix3, SMatrix, Vector3};
use sins_earth::Geodetic;
use sins_strapdown::mechanization::wgs84::{Increment, Mechanization};
use sins_ukf::{Cov, Filter, FilterError, Measurement, Process, Update};

use crate::gnss::{GnssPosition, GnssVelocity, antenna_position};
use crate::process::{GyroMean, ImuNoise, InsProcess};
use crate::state::{InsState, idx};

/// What the GNSS updates did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Position updates applied.
    pub position_used: u64,
    /// Position updates rejected by the χ² gate.
    pub position_rejected: u64,
    /// Velocity updates applied.
    pub velocity_used: u64,
    /// Velocity updates rejected by the χ² gate.
    pub velocity_rejected: u64,
}

/// A filter on the IMU-driven error-state model (see the module docs).
#[derive(Clone, Debug)]
pub struct Navigator<F, const D: usize> {
    filter: F,
    mech: Mechanization,
    noise: ImuNoise,
    gyro_mean: Option<GyroMean>,
    lever: Vector3<f64>,
    prev: Increment,
    last_rate: Vector3<f64>,
    t: f64,
    counts: Counts,
    /// The last [`HISTORY`] times and velocities (a ring), for velocities
    /// that refer to an earlier time.
    history: [(f64, Vector3<f64>); HISTORY],
    head: usize,
}

/// How many past velocities the navigator keeps (at 100 Hz, 1.28 s; at
/// 1 kHz, 0.128 s).
pub const HISTORY: usize = 128;

impl<F, const D: usize> Navigator<F, D>
where
    InsState: sins_ukf::Manifold<D>,
    F: Filter<InsState, D>,
    for<'a> InsProcess<'a>: Process<InsState, D>,
    GnssPosition: Measurement<InsState, D, 3>,
    GnssVelocity: Measurement<InsState, D, 3>,
{
    /// A navigator at time `t` (s, any base) with `filter` holding the
    /// initial state and covariance, the IMU noise model the filter
    /// assumes, and the IMU → antenna lever arm in body axes (m). `dt` is
    /// the nominal IMU interval (the first step's coning and sculling terms
    /// see a zero previous increment of that length).
    pub fn new(
        filter: F,
        mech: Mechanization,
        noise: ImuNoise,
        lever: Vector3<f64>,
        t: f64,
        dt: f64,
    ) -> Self {
        Self {
            filter,
            mech,
            noise,
            gyro_mean: None,
            lever,
            prev: Increment::zero(dt),
            last_rate: Vector3::zeros(),
            t,
            counts: Counts::default(),
            history: [(f64::NEG_INFINITY, Vector3::zeros()); HISTORY],
            head: 0,
        }
    }

    /// Makes the gyro bias a Gauss–Markov process around `mean` (the noise
    /// model's in-run correlation time), or holds it again (`None`, the
    /// default): [`InsProcess::gyro_mean`].
    pub fn set_gyro_bias_mean(&mut self, mean: Option<GyroMean>) {
        self.gyro_mean = mean;
    }

    fn remember(&mut self) {
        self.head = (self.head + 1) % HISTORY;
        self.history[self.head] = (self.t, self.filter.state().nav.vel);
    }

    /// `change` (an update or a reset) with the history kept on the
    /// corrected trajectory: a change that moved the velocity moves every
    /// kept velocity by the same
    /// `δv` (over the history's span of a second the correction is the same
    /// to first order), so that a later velocity's latency shift
    /// `v̂(t) − v̂(t − latency)` is the propagation's alone and not this
    /// update's correction counted again.
    fn following<R>(
        &mut self,
        change: impl FnOnce(&mut F) -> Result<R, FilterError>,
    ) -> Result<R, FilterError> {
        let before = self.filter.state().nav.vel;
        let r = change(&mut self.filter)?;
        let dv = self.filter.state().nav.vel - before;
        if dv != Vector3::zeros() {
            for (t, v) in &mut self.history {
                if t.is_finite() {
                    *v += dv;
                }
            }
        }
        Ok(r)
    }

    /// A measurement with `z = 0` (the models give the residual), gated at
    /// `max_nis`, the kept velocities following its correction.
    fn gated<M: Measurement<InsState, D, K>, const K: usize>(
        &mut self,
        m: &M,
        max_nis: f64,
    ) -> Result<Update<K>, FilterError> {
        self.following(|f| f.update_gated(m, &nalgebra::SVector::zeros(), max_nis))
    }

    /// The estimated velocity at `t` within the kept history (linear
    /// between the kept steps), or `None` when `t` is older than the kept
    /// history. Before the navigator's start it is the velocity it started
    /// with (nothing moved it before).
    #[must_use]
    pub fn velocity_at(&self, t: f64) -> Option<Vector3<f64>> {
        let now = self.filter.state().nav.vel;
        if t >= self.t {
            return Some(now);
        }
        let mut later = (self.t, now);
        for k in 0..HISTORY {
            let (tk, vk) = self.history[(self.head + HISTORY - k) % HISTORY];
            if tk == f64::NEG_INFINITY {
                // Not yet filled: `later` is the start.
                return Some(later.1);
            }
            if tk <= t {
                let (tl, vl) = later;
                let a = if tl > tk { (t - tk) / (tl - tk) } else { 0.0 };
                return Some(vk + (vl - vk) * a);
            }
            later = (tk, vk);
        }
        None
    }

    /// One IMU interval: the raw increments in body axes (mount applied,
    /// biases not). On error the state is as it was.
    pub fn propagate(&mut self, raw: &Increment) -> Result<(), FilterError> {
        if raw.dt <= 0.0 {
            return Ok(());
        }
        if self.history[self.head].0 < self.t {
            self.remember();
        }
        let p = InsProcess {
            mech: &self.mech,
            noise: &self.noise,
            raw: *raw,
            prev: self.prev,
            gyro_mean: self.gyro_mean,
        };
        let comp = p.compensated(self.filter.state());
        self.filter.predict(&p, raw.dt)?;
        self.prev = comp;
        self.last_rate = raw.dtheta / raw.dt;
        self.t += raw.dt;
        Ok(())
    }

    /// A GNSS position of the antenna with its NED covariance (m²), gated
    /// at `max_nis` (`f64::INFINITY`: no gate).
    pub fn position(
        &mut self,
        fix: &Geodetic,
        cov: &Matrix3<f64>,
        max_nis: f64,
    ) -> Result<Update<3>, FilterError> {
        let m = GnssPosition {
            fix: *fix,
            lever: self.lever,
            cov: *cov,
        };
        let u = self.gated(&m, max_nis)?;
        match u {
            Update::Applied(_) => self.counts.position_used += 1,
            Update::Rejected(_) => self.counts.position_rejected += 1,
        }
        Ok(u)
    }

    /// A GNSS velocity of the antenna (NED, m/s) with its covariance,
    /// gated at `max_nis`, that refers to `latency` s before now (a
    /// receiver that reports the mean velocity of its last epoch interval
    /// `T` has `latency = T/2`). The velocity change the filter itself
    /// estimates over the latency is added to the measurement,
    /// `v(t) ≈ v_gnss + v̂(t) − v̂(t − latency)` (its error over a fraction of
    /// a second is left out of the model). Both `v̂` are on the corrected
    /// trajectory: every update and reset moves the kept past velocities by
    /// its own velocity correction, so that a position update just before
    /// (which after an outage may correct the velocity by metres per second)
    /// is not counted a second time through the shift. The lever-arm term uses the body
    /// rate of the last IMU interval.
    pub fn velocity(
        &mut self,
        vel: &Vector3<f64>,
        cov: &Matrix3<f64>,
        max_nis: f64,
        latency: f64,
    ) -> Result<Update<3>, FilterError> {
        let shift = if latency > 0.0 {
            let then = self
                .velocity_at(self.t - latency)
                .ok_or(FilterError::Unsupported {
                    stage: sins_ukf::Stage::Update,
                    step: 0,
                    what: "a velocity latency longer than the kept history",
                })?;
            self.filter.state().nav.vel - then
        } else {
            Vector3::zeros()
        };
        let m = GnssVelocity {
            vel: *vel + shift,
            lever: self.lever,
            raw_rate: self.last_rate,
            cov: *cov,
        };
        let u = self.gated(&m, max_nis)?;
        match u {
            Update::Applied(_) => self.counts.velocity_used += 1,
            Update::Rejected(_) => self.counts.velocity_rejected += 1,
        }
        Ok(u)
    }

    /// Any other measurement of the state (a motion constraint of
    /// [`crate::constraints`], say) with `z = 0`, gated at `max_nis`.
    pub fn constrain<M: Measurement<InsState, D, K>, const K: usize>(
        &mut self,
        m: &M,
        max_nis: f64,
    ) -> Result<Update<K>, FilterError> {
        self.gated(m, max_nis)
    }

    /// The raw body rate of the last IMU interval, rad/s.
    #[must_use]
    pub fn last_rate(&self) -> Vector3<f64> {
        self.last_rate
    }

    /// Replaces the estimate and its covariance (a heading alignment, a
    /// restart); on error nothing changes.
    pub fn reset(&mut self, x: InsState, p: Cov<D>) -> Result<(), FilterError> {
        self.following(|f| f.reset(x, p))
    }

    /// The estimate.
    #[must_use]
    pub fn state(&self) -> &InsState {
        self.filter.state()
    }

    /// Its error-state covariance.
    #[must_use]
    pub fn covariance(&self) -> Cov<D> {
        self.filter.covariance()
    }

    /// The time, s (the start plus the intervals propagated).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The update counts so far.
    #[must_use]
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The lever arm, m.
    #[must_use]
    pub fn lever(&self) -> Vector3<f64> {
        self.lever
    }

    /// The estimated antenna position and its NED covariance (m²): the
    /// position block seen through `H_r = [I | 0 | [(C l)×]]`.
    #[must_use]
    pub fn antenna(&self) -> (Geodetic, Matrix3<f64>) {
        antenna_of(self.filter.state(), &self.filter.covariance(), &self.lever)
    }

    /// The filter itself.
    #[must_use]
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// The filter itself, to change (a smoother's marks, say).
    pub fn filter_mut(&mut self) -> &mut F {
        &mut self.filter
    }
}

/// The antenna position of a state and its NED covariance (m²), for the
/// IMU → antenna lever arm `lever` (body axes, m): the position block seen
/// through `H_r = [I | 0 | [(C l)×]]`.
#[must_use]
pub fn antenna_of<const D: usize>(
    x: &InsState,
    p: &Cov<D>,
    lever: &Vector3<f64>,
) -> (Geodetic, Matrix3<f64>) {
    let mut h = SMatrix::<f64, 3, D>::zeros();
    h.fixed_view_mut::<3, 3>(0, idx::R)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, idx::PSI)
        .copy_from(&(x.nav.att * lever).cross_matrix());
    (antenna_position(x, lever), h * p * h.transpose())
}

/// The covariance of roll, pitch, yaw (rad²) from that of the attitude
/// error `ψ` (nav frame): for small errors `ψ = A δ(roll, pitch, yaw)` with
/// the columns of `A` the roll axis `R_z(yaw) R_y(pitch) e_x`, the pitch
/// axis `R_z(yaw) e_y` and the yaw axis `e_z`, so the Euler covariance is
/// `A⁻¹ P_ψ A⁻ᵀ`. At pitch ±90° (where roll and yaw are one angle) `A` is
/// singular and `None` is returned.
#[must_use]
pub fn euler_covariance(
    att: &nalgebra::UnitQuaternion<f64>,
    p_psi: &Matrix3<f64>,
) -> Option<Matrix3<f64>> {
    let (_, pitch, yaw) = att.euler_angles();
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let a = Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0);
    let ai = a.try_inverse().filter(|_| cp.abs() > 1e-9)?;
    Some(ai * p_psi * ai.transpose())
}
