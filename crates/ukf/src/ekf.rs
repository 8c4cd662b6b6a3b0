//! The extended Kalman filter over the same models, for comparison.

use nalgebra::SVector;

use crate::correction::{INITIAL, REPLACEMENT, checked_estimate, correct};
use crate::dense::{check_finite, symmetrize};
use crate::error::{FilterError, Stage};
use crate::manifold::Manifold;
use crate::model::{Measurement, Process};
use crate::types::{Cov, Diagnostics, Innovation, Update};

/// An extended Kalman filter over the same [`Process`] and [`Measurement`]
/// models as the UKF, using the Jacobians the models supply
/// ([`Process::jacobian`], [`Measurement::jacobian`]; a missing one is a
/// [`FilterError::Unsupported`]). It never differentiates numerically.
///
/// ```text
/// predict:  x⁻ = f(x̂),  P⁻ = F P Fᵀ + Q
/// update:   ẑ = h(x⁻),  S = H P⁻ Hᵀ + R,  K = P⁻ Hᵀ S⁻¹,
///           x̂ = x⁻ ⊞ K ν,  P = P⁻ − K S Kᵀ,  P ← (P + Pᵀ)/2
/// ```
#[derive(Clone, Debug)]
pub struct Ekf<X, const D: usize> {
    x: X,
    p: Cov<D>,
    post_update: Option<fn(&mut X)>,
    step: u64,
    diag: Diagnostics,
}

impl<X: Manifold<D>, const D: usize> Ekf<X, D> {
    /// A filter at `(x0, P0)`; `P0` must be finite and positive definite.
    ///
    /// ```
    /// use nalgebra::{Matrix2, Vector2};
    /// let f = sins_ukf::Ekf::new(Vector2::new(1.0, 2.0), Matrix2::identity()).unwrap();
    /// assert_eq!(f.state()[1], 2.0);
    /// assert!(sins_ukf::Ekf::new(Vector2::zeros(), -Matrix2::<f64>::identity()).is_err());
    /// ```
    pub fn new(x0: X, p0: Cov<D>) -> Result<Self, FilterError> {
        let mut diag = Diagnostics::default();
        checked_estimate(&x0, &p0, &mut diag, 0, INITIAL)?;
        Ok(Self {
            x: x0,
            p: p0,
            post_update: None,
            step: 0,
            diag,
        })
    }

    /// A hook called on the state after every update.
    #[must_use]
    pub fn with_post_update(mut self, hook: fn(&mut X)) -> Self {
        self.post_update = Some(hook);
        self
    }

    /// The current estimate.
    #[must_use]
    pub fn state(&self) -> &X {
        &self.x
    }
    /// The current covariance.
    #[must_use]
    pub fn covariance(&self) -> &Cov<D> {
        &self.p
    }
    /// The number of completed predictions.
    #[must_use]
    pub fn step(&self) -> u64 {
        self.step
    }
    /// The counters.
    #[must_use]
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// Replaces the estimate (initialisation, resets), after checking that
    /// `P` is finite and positive definite and `x` finite; on error nothing
    /// changes. The step count is kept.
    pub fn reset(&mut self, x: X, p: Cov<D>) -> Result<(), FilterError> {
        checked_estimate(&x, &p, &mut self.diag, self.step, REPLACEMENT)?;
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// The time update over `dt`. On error the estimate is unchanged.
    pub fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError> {
        self.predict_linearized(model, dt).map(|_| ())
    }

    /// The time update, also returning the transition it used (the model's
    /// Jacobian `F`; `cov(x_k, x_{k+1}) = P_k Fᵀ`), for the
    /// Rauch–Tung–Striebel smoother ([`crate::rts`]). On error the estimate
    /// is unchanged.
    pub fn predict_linearized<P: Process<X, D>>(
        &mut self,
        model: &P,
        dt: f64,
    ) -> Result<Cov<D>, FilterError> {
        let step = self.step + 1;
        let stage = Stage::Predict;
        let f = model
            .jacobian(&self.x, dt)
            .ok_or(FilterError::Unsupported {
                stage,
                step,
                what: "the process model supplies no Jacobian",
            })?;
        let q = model.noise(&self.x, dt);
        check_finite(&q, stage, step, "process noise")?;
        let x = model.propagate(&self.x, dt);
        let mut p = f * self.p * f.transpose() + q;
        symmetrize(&mut p);
        check_finite(&p, stage, step, "predicted covariance")?;
        if !x.is_finite() {
            return Err(FilterError::NonFinite {
                stage,
                step,
                what: "predicted state",
            });
        }
        self.x = x;
        self.p = p;
        self.step = step;
        self.diag.predicts += 1;
        Ok(f)
    }

    /// The measurement update. On error the estimate is unchanged.
    pub fn update<Mm, const M: usize>(
        &mut self,
        model: &Mm,
        z: &SVector<f64, M>,
    ) -> Result<Innovation<M>, FilterError>
    where
        Mm: Measurement<X, D, M>,
    {
        self.update_gated(model, z, f64::INFINITY)
            .map(Update::into_innovation)
    }

    /// The measurement update, applied only when the normalised innovation
    /// squared is at most `max_nis` (χ² gating); a rejected measurement
    /// changes nothing. On error the estimate is unchanged.
    pub fn update_gated<Mm, const M: usize>(
        &mut self,
        model: &Mm,
        z: &SVector<f64, M>,
        max_nis: f64,
    ) -> Result<Update<M>, FilterError>
    where
        Mm: Measurement<X, D, M>,
    {
        let step = self.step;
        let stage = Stage::Update;
        check_finite(z, stage, step, "measurement")?;
        let h = model.jacobian(&self.x).ok_or(FilterError::Unsupported {
            stage,
            step,
            what: "the measurement model supplies no Jacobian",
        })?;
        let r = model.noise(&self.x);
        check_finite(&r, stage, step, "measurement noise")?;
        let zhat = model.predict(&self.x);
        let pht = self.p * h.transpose();
        let s = h * pht + r;
        let (done, innovation) = correct(
            &self.x,
            &self.p,
            &pht,
            s,
            z,
            &zhat,
            self.post_update,
            step,
            max_nis,
        )?;
        let Some((x, p)) = done else {
            self.diag.rejected += 1;
            return Ok(Update::Rejected(innovation));
        };
        self.x = x;
        self.p = p;
        self.diag.updates += 1;
        Ok(Update::Applied(innovation))
    }
}
