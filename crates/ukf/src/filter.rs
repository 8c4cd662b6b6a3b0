//! One interface over the filters of this crate.

use nalgebra::SVector;

use crate::ekf::Ekf;
use crate::error::FilterError;
use crate::manifold::Manifold;
use crate::model::{Measurement, Process};
use crate::srukf::SquareRootUkf;
use crate::types::{Cov, Innovation, Update};
use crate::ukf::Ukf;

/// What every filter here does: a time update with a process model, a
/// measurement update with a measurement model, and its estimate. Models
/// are passed per call; the filter owns only its estimate (and scratch
/// space), so code written against this trait runs the UKF, the
/// square-root UKF and the EKF alike.
///
/// ```
/// use nalgebra::{Matrix1, Matrix2, Vector1, Vector2};
/// use sins_ukf::{Ekf, Filter, Measurement, MerweScaled, Process, SigmaScheme, Ukf};
///
/// struct Walk;
/// impl Process<Vector2<f64>, 2> for Walk {
///     fn propagate(&self, x: &Vector2<f64>, dt: f64) -> Vector2<f64> { Vector2::new(x[0] + x[1] * dt, x[1]) }
///     fn noise(&self, _: &Vector2<f64>, dt: f64) -> Matrix2<f64> { Matrix2::identity() * (0.01 * dt) }
///     fn jacobian(&self, _: &Vector2<f64>, dt: f64) -> Option<Matrix2<f64>> { Some(Matrix2::new(1.0, dt, 0.0, 1.0)) }
/// }
/// struct Pos;
/// impl Measurement<Vector2<f64>, 2, 1> for Pos {
///     fn predict(&self, x: &Vector2<f64>) -> Vector1<f64> { Vector1::new(x[0]) }
///     fn noise(&self, _: &Vector2<f64>) -> Matrix1<f64> { Matrix1::new(0.1) }
///     fn linear(&self) -> Option<nalgebra::Matrix1x2<f64>> { Some(nalgebra::Matrix1x2::new(1.0, 0.0)) }
/// }
///
/// fn track<F: Filter<Vector2<f64>, 2>>(f: &mut F) -> f64 {
///     for z in [0.1, 0.2, 0.35] {
///         f.predict(&Walk, 0.1).unwrap();
///         f.update(&Pos, &Vector1::new(z)).unwrap();
///     }
///     f.state()[0]
/// }
/// let set = MerweScaled::default().sigma_set::<2>().unwrap();
/// let mut ukf = Ukf::new(Vector2::zeros(), Matrix2::identity(), set).unwrap();
/// let mut ekf = Ekf::new(Vector2::zeros(), Matrix2::identity()).unwrap();
/// // Linear models: the UKF is the Kalman filter, and so is the EKF.
/// assert!((track(&mut ukf) - track(&mut ekf)).abs() < 1e-12);
/// ```
pub trait Filter<X: Manifold<D>, const D: usize> {
    /// The time update over `dt`. On error the estimate is unchanged.
    fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError>;

    /// The time update over `dt`, returning the transition `Φ` of the
    /// filter's own linearisation, such that `cov(x_k, x_{k+1}) ≈ P_k Φᵀ`
    /// in tangent coordinates: the EKF's Jacobian, the sigma-point filters'
    /// statistical linearisation `Φ = Cᵀ P⁻¹` (`C` the cross-covariance of
    /// the sigma points before and after). What a Rauch–Tung–Striebel
    /// smoother needs ([`crate::rts`]). On error the estimate is unchanged.
    fn predict_linearized<P: Process<X, D>>(
        &mut self,
        model: &P,
        dt: f64,
    ) -> Result<Cov<D>, FilterError>;

    /// The measurement update with `z`. On error the estimate is unchanged.
    fn update<M: Measurement<X, D, K>, const K: usize>(
        &mut self,
        model: &M,
        z: &SVector<f64, K>,
    ) -> Result<Innovation<K>, FilterError>;

    /// The measurement update with `z`, applied only when its normalised
    /// innovation squared is at most `max_nis` (χ² gating: e.g.
    /// [`crate::consistency::chi2_quantile`]`(0.999, M)`); a rejected
    /// measurement changes nothing.
    fn update_gated<M: Measurement<X, D, K>, const K: usize>(
        &mut self,
        model: &M,
        z: &SVector<f64, K>,
        max_nis: f64,
    ) -> Result<Update<K>, FilterError>;

    /// The current estimate `x̂`.
    fn state(&self) -> &X;

    /// Replaces the estimate (initialisation, resets); fails, leaving the
    /// estimate as it was, when `P` is not finite and positive definite or
    /// `x` is not finite.
    fn reset(&mut self, x: X, p: Cov<D>) -> Result<(), FilterError>;

    /// The current covariance `P`.
    fn covariance(&self) -> Cov<D>;
}

macro_rules! impl_filter {
    ($t:ident) => {
        impl<X: Manifold<D>, const D: usize> Filter<X, D> for $t<X, D> {
            fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError> {
                $t::predict(self, model, dt)
            }
            fn predict_linearized<P: Process<X, D>>(
                &mut self,
                model: &P,
                dt: f64,
            ) -> Result<Cov<D>, FilterError> {
                $t::predict_linearized(self, model, dt)
            }
            fn update<M: Measurement<X, D, K>, const K: usize>(
                &mut self,
                model: &M,
                z: &SVector<f64, K>,
            ) -> Result<Innovation<K>, FilterError> {
                $t::update(self, model, z)
            }
            fn update_gated<M: Measurement<X, D, K>, const K: usize>(
                &mut self,
                model: &M,
                z: &SVector<f64, K>,
                max_nis: f64,
            ) -> Result<Update<K>, FilterError> {
                $t::update_gated(self, model, z, max_nis)
            }
            fn state(&self) -> &X {
                $t::state(self)
            }
            fn reset(&mut self, x: X, p: Cov<D>) -> Result<(), FilterError> {
                $t::reset(self, x, p)
            }
            fn covariance(&self) -> Cov<D> {
                $t::covariance(self).clone()
            }
        }
    };
}
impl_filter!(Ukf);
impl_filter!(SquareRootUkf);
impl_filter!(Ekf);
