//! What one recorded step of one realisation contributes to the
//! statistics, and the observer hooks that see it.

use nalgebra::{SVector, UnitQuaternion, Vector3};
use sins_attitude::{EulerAngles, error_angle_to_inverse, wrap_deg};
use sins_strapdown::NavState;
use sins_strapdown::paper::Estimate;
use sins_ukf::consistency::nees_nested;

/// The truth at one sample: navigation state and the exact IMU signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// Position, velocity, attitude.
    pub nav: NavState,
    /// True specific force, m/s².
    pub f: Vector3<f64>,
    /// True body rate, rad/s.
    pub w: Vector3<f64>,
    /// The attitude's roll, pitch, yaw (computed once per sample, shared by
    /// every realisation's metrics).
    pub euler: EulerAngles,
    /// The attitude's inverse `q⁻¹` (`None` for a zero quaternion), for the
    /// attitude-error angle of every realisation.
    pub q_inv: Option<nalgebra::Quaternion<f64>>,
}

impl Truth {
    /// The truth with its Euler angles.
    #[must_use]
    pub fn new(nav: NavState, f: Vector3<f64>, w: Vector3<f64>) -> Self {
        Self {
            euler: euler(&nav.q),
            q_inv: nav.q.try_inverse(),
            nav,
            f,
            w,
        }
    }
}

/// The squared errors and NEES of one estimate against the truth; summed
/// over realisations they make a row of statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metrics {
    /// Squared position error per axis, m².
    pub pos_err_sq: [f64; 3],
    /// Squared velocity error, (m/s)².
    pub vel_err_sq: f64,
    /// Squared attitude-error angle, deg².
    pub att_err_deg_sq: f64,
    /// Position NEES (NaN without a filter or with a singular block).
    pub nees_pos: f64,
    /// Position-and-velocity NEES (NaN likewise).
    pub nees_pos_vel: f64,
    /// The squared position error squared, ‖Δr‖⁴, m⁴: summed, it gives the
    /// sample variance of ‖Δr‖² and so the confidence band of the RMS.
    pub pos_err_sq_sq: f64,
    /// The filter's position variance, trace of the position block of `P`,
    /// m² (NaN without a filter): summed, the filter's mean σ beside the RMS.
    pub pos_var: f64,
    /// Squared velocity error per axis, (m/s)².
    pub vel_err_sq_axis: [f64; 3],
    /// Squared errors of roll, pitch and yaw (Z-Y-X Euler angles of `Q_b^E`,
    /// each difference wrapped to ±180°), deg².
    pub euler_err_deg_sq: [f64; 3],
    /// The filter's position variance per axis (the diagonal of `P_rr`), m².
    pub pos_var_axis: [f64; 3],
    /// The filter's velocity variance per axis (the diagonal of `P_VV`),
    /// (m/s)².
    pub vel_var_axis: [f64; 3],
    /// The variance of the attitude-error angle the filter claims, deg²
    /// (from its quaternion block, [`sins_strapdown::paper::layout::attitude_variance`];
    /// NaN without a filter).
    pub att_var_deg_sq: f64,
}

/// The squared roll, pitch and yaw errors of `est` against `truth`, each
/// difference wrapped to ±180°, deg².
#[must_use]
pub fn euler_err_deg_sq(est: &EulerAngles, truth: &EulerAngles) -> [f64; 3] {
    euler_err_deg(est, truth).map(|x| x * x)
}

/// The roll, pitch and yaw errors of `est` against `truth`, each wrapped
/// to ±180°, degrees.
#[must_use]
pub fn euler_err_deg(est: &EulerAngles, truth: &EulerAngles) -> [f64; 3] {
    [
        est.roll - truth.roll,
        est.pitch - truth.pitch,
        est.yaw - truth.yaw,
    ]
    .map(|x| wrap_deg(x.to_degrees()))
}

/// Euler angles of a (not necessarily unit) quaternion.
pub(crate) fn euler(q: &nalgebra::Quaternion<f64>) -> EulerAngles {
    EulerAngles::from_quaternion(&UnitQuaternion::new_normalize(*q))
}

/// The error of position and velocity, `(r̂ − r, V̂ − V)`, whose NEES the
/// metrics give.
#[must_use]
pub(crate) fn pos_vel_error(est: &Estimate, truth: &NavState) -> SVector<f64, 6> {
    let (er, ev) = (est.nav.r - truth.r, est.nav.v - truth.v);
    SVector::<f64, 6>::new(er.x, er.y, er.z, ev.x, ev.y, ev.z)
}

impl Metrics {
    /// The metrics of `est` against `truth`: the NEES of position (3 dof)
    /// and of position with velocity (6 dof) from one Cholesky factor of
    /// the 6 × 6 covariance.
    #[must_use]
    pub fn of(est: &Estimate, truth_state: &Truth) -> Self {
        let nees = match &est.cov {
            Some(p) => nees_nested(&pos_vel_error(est, &truth_state.nav), p, 3),
            None => (None, None),
        };
        Self::with_nees(est, truth_state, nees)
    }

    /// [`Metrics::of`] with the NEES of position and of position with
    /// velocity already computed: `nees_nested` of the error
    /// `(r̂ − r, V̂ − V)` and the estimate's 6 × 6 covariance, leading block
    /// 3 (`None` is NaN).
    #[must_use]
    pub fn with_nees(
        est: &Estimate,
        truth_state: &Truth,
        (nees_pos, nees_pos_vel): (Option<f64>, Option<f64>),
    ) -> Self {
        let truth = &truth_state.nav;
        let er = est.nav.r - truth.r;
        let ev = est.nav.v - truth.v;
        let pos_var = est
            .cov
            .as_ref()
            .map_or(f64::NAN, |p| p[(0, 0)] + p[(1, 1)] + p[(2, 2)]);
        let diag = |k: usize| {
            est.cov.as_ref().map_or([f64::NAN; 3], |p| {
                [p[(k, k)], p[(k + 1, k + 1)], p[(k + 2, k + 2)]]
            })
        };
        let euler_err_deg_sq = euler_err_deg_sq(&euler(&est.nav.q), &truth_state.euler);
        let (nees_pos, nees_pos_vel) = match &est.cov {
            Some(_) => (
                nees_pos.unwrap_or(f64::NAN),
                nees_pos_vel.unwrap_or(f64::NAN),
            ),
            None => (f64::NAN, f64::NAN),
        };
        Self {
            pos_err_sq: [er.x * er.x, er.y * er.y, er.z * er.z],
            vel_err_sq: ev.norm_squared(),
            att_err_deg_sq: truth_state
                .q_inv
                .map_or(f64::NAN, |inv| error_angle_to_inverse(&est.nav.q, &inv))
                .to_degrees()
                .powi(2),
            nees_pos,
            nees_pos_vel,
            pos_err_sq_sq: er.norm_squared().powi(2),
            pos_var,
            vel_err_sq_axis: [ev.x * ev.x, ev.y * ev.y, ev.z * ev.z],
            euler_err_deg_sq,
            pos_var_axis: diag(0),
            vel_var_axis: diag(3),
            att_var_deg_sq: est.att_var * (180.0 / std::f64::consts::PI).powi(2),
        }
    }

    /// The number of fields.
    pub const FIELDS: usize = 22;

    /// The fields in declaration order (what a shard record stores).
    #[must_use]
    pub fn to_array(&self) -> [f64; Self::FIELDS] {
        let [x, y, z] = self.pos_err_sq;
        [
            x,
            y,
            z,
            self.vel_err_sq,
            self.att_err_deg_sq,
            self.nees_pos,
            self.nees_pos_vel,
            self.pos_err_sq_sq,
            self.pos_var,
            self.vel_err_sq_axis[0],
            self.vel_err_sq_axis[1],
            self.vel_err_sq_axis[2],
            self.euler_err_deg_sq[0],
            self.euler_err_deg_sq[1],
            self.euler_err_deg_sq[2],
            self.pos_var_axis[0],
            self.pos_var_axis[1],
            self.pos_var_axis[2],
            self.vel_var_axis[0],
            self.vel_var_axis[1],
            self.vel_var_axis[2],
            self.att_var_deg_sq,
        ]
    }

    /// The inverse of [`Metrics::to_array`].
    #[must_use]
    pub fn from_array(v: [f64; Self::FIELDS]) -> Self {
        Self {
            pos_err_sq: [v[0], v[1], v[2]],
            vel_err_sq: v[3],
            att_err_deg_sq: v[4],
            nees_pos: v[5],
            nees_pos_vel: v[6],
            pos_err_sq_sq: v[7],
            pos_var: v[8],
            vel_err_sq_axis: [v[9], v[10], v[11]],
            euler_err_deg_sq: [v[12], v[13], v[14]],
            pos_var_axis: [v[15], v[16], v[17]],
            vel_var_axis: [v[18], v[19], v[20]],
            att_var_deg_sq: v[21],
        }
    }

    /// `self += o`, field by field.
    #[inline]
    pub fn add(&mut self, o: &Self) {
        for (a, b) in self.pos_err_sq.iter_mut().zip(o.pos_err_sq) {
            *a += b;
        }
        self.vel_err_sq += o.vel_err_sq;
        self.att_err_deg_sq += o.att_err_deg_sq;
        self.nees_pos += o.nees_pos;
        self.nees_pos_vel += o.nees_pos_vel;
        self.pos_err_sq_sq += o.pos_err_sq_sq;
        self.pos_var += o.pos_var;
        self.att_var_deg_sq += o.att_var_deg_sq;
        for (a, b) in [
            (&mut self.vel_err_sq_axis, o.vel_err_sq_axis),
            (&mut self.euler_err_deg_sq, o.euler_err_deg_sq),
            (&mut self.pos_var_axis, o.pos_var_axis),
            (&mut self.vel_var_axis, o.vel_var_axis),
        ] {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
    }
}

/// One recorded step of one realisation, as it enters the statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Realisation index.
    pub index: u64,
    /// Time, s.
    pub t: f64,
    /// What it contributes.
    pub metrics: Metrics,
}

/// Hooks called while a Monte Carlo runs (progress bars, per-step records,
/// metrics). They may be called from several threads at once, in any order
/// of realisations; within one realisation, steps come in order.
pub trait Observer: Sync {
    /// A realisation finished (`done` of `total` so far, in any order).
    fn realisation_done(&self, _index: u64, _done: u64, _total: u64) {}
    /// Whether [`Observer::step`] should be called (default `false`, which
    /// keeps the per-step loop free of calls).
    fn wants_steps(&self) -> bool {
        false
    }
    /// One recorded step of one realisation (a realisation that diverges
    /// is seen up to its last good step).
    fn step(&self, _record: &StepRecord) {}
    /// The final position errors of a kept realisation, m (horizontal —
    /// north, east — and 3-D): called once per kept realisation, in index
    /// order, as its group enters the statistics (by `run` and by a merge
    /// of shards, not by a shard's run).
    fn final_error(&self, _index: u64, _horizontal_m: f64, _position_m: f64) {}
}

/// An observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;
impl Observer for Silent {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_errors_wrap_across_north() {
        assert_eq!(wrap_deg(350.0), -10.0);
        assert_eq!(wrap_deg(-190.0), 170.0);
        assert_eq!(wrap_deg(180.0), 180.0);
        let deg = f64::to_radians;
        let e = euler_err_deg_sq(
            &EulerAngles::new(deg(179.0), deg(1.0), deg(-2.0)),
            &EulerAngles::new(deg(-179.0), deg(0.5), deg(-2.0)),
        );
        for (got, want) in e.iter().zip([0.0, 0.25, 4.0]) {
            assert!((got - want).abs() < 1e-9, "{e:?}");
        }
    }
}
