//! Process and measurement models, passed to the filter per call.

use nalgebra::{SMatrix, SVector};

/// A process model `x_{k+1} = f(x_k, dt) ⊞ w`, `w ~ N(0, Q)` in the tangent
/// space (additive noise).
pub trait Process<X, const D: usize> {
    /// `f(x, dt)`: the state one step `dt` later, without noise.
    fn propagate(&self, x: &X, dt: f64) -> X;

    /// The process-noise covariance `Q` of one step `dt` (tangent space).
    fn noise(&self, x: &X, dt: f64) -> SMatrix<f64, D, D>;

    /// The Jacobian `F` of `f` in tangent coordinates,
    /// `local(f(x), f(retract(x, δ))) ≈ F δ`, for the EKF. `None` (the
    /// default) when the model does not supply one.
    fn jacobian(&self, _x: &X, _dt: f64) -> Option<SMatrix<f64, D, D>> {
        None
    }
}

/// A measurement model `z = h(x) + v`, `v ~ N(0, R)`, with `M` components.
pub trait Measurement<X, const D: usize, const M: usize> {
    /// `h(x)`: the measurement the state predicts, without noise.
    fn predict(&self, x: &X) -> SVector<f64, M>;

    /// The measurement-noise covariance `R`.
    fn noise(&self, x: &X) -> SMatrix<f64, M, M>;

    /// `Some(H)` when the model is linear in tangent coordinates:
    /// `h(retract(x, δ)) = h(x) + H δ` exactly, for every `x` and `δ`. The
    /// filter then may use the closed-form Kalman update, which equals the
    /// sigma-point update in exact arithmetic. Default `None`.
    fn linear(&self) -> Option<SMatrix<f64, M, D>> {
        None
    }

    /// The Jacobian `H` of `h` at `x` in tangent coordinates, for the EKF.
    /// Defaults to [`linear`](Measurement::linear).
    fn jacobian(&self, _x: &X) -> Option<SMatrix<f64, M, D>> {
        self.linear()
    }
}
