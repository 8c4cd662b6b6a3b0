//! The unscented Kalman filter with additive noise (algorithm §5).

use nalgebra::{SMatrix, SVector};

use crate::correction::{
    INITIAL, REPLACEMENT, checked_estimate, correct, linearized_transition, sigma_mean,
};
use crate::dense::{check_finite, factor, mirror_lower, syr_lower};
use crate::error::{FilterError, Stage};
use crate::manifold::Manifold;
use crate::model::{Measurement, Process};
use crate::sigma::SigmaSet;
use crate::types::{Cov, Diagnostics, Innovation, Options, Update};

/// An unscented Kalman filter with additive process and measurement noise.
///
/// It owns only its estimate (`x̂`, `P`), its sigma set and scratch buffers
/// (made once; predict and update allocate nothing); models are passed per
/// call, so one filter takes any number of measurement kinds.
///
/// One step (algorithm §5): [`predict`](Self::predict) draws sigma points from
/// `(x̂, P)`, propagates each and forms `x⁻`, `P⁻ = Σ W_c (χ' − x⁻)(…)ᵀ + Q`;
/// [`update`](Self::update) draws **new** sigma points from `(x⁻, P⁻)`,
/// forms `ẑ`, `S`, `P_xz`, `K = P_xz S⁻¹`, `x̂ = x⁻ ⊞ K ν`,
/// `P = P⁻ − K S Kᵀ`, then `P ← (P + Pᵀ)/2` and calls the post-update hook
/// (if any) on `x̂`.
///
/// ```
/// use nalgebra::{Matrix1, Matrix2, SMatrix, Vector1, Vector2};
/// use sins_ukf::{Measurement, MerweScaled, Process, SigmaScheme, Ukf};
///
/// struct ConstantVelocity;
/// impl Process<Vector2<f64>, 2> for ConstantVelocity {
///     fn propagate(&self, x: &Vector2<f64>, dt: f64) -> Vector2<f64> {
///         Vector2::new(x[0] + x[1] * dt, x[1])
///     }
///     fn noise(&self, _: &Vector2<f64>, dt: f64) -> Matrix2<f64> {
///         Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * 0.01
///     }
/// }
/// struct Position;
/// impl Measurement<Vector2<f64>, 2, 1> for Position {
///     fn predict(&self, x: &Vector2<f64>) -> Vector1<f64> { Vector1::new(x[0]) }
///     fn noise(&self, _: &Vector2<f64>) -> Matrix1<f64> { Matrix1::new(0.25) }
/// }
///
/// let set = MerweScaled::default().sigma_set::<2>().unwrap();
/// let mut f = Ukf::new(Vector2::zeros(), Matrix2::identity(), set).unwrap();
/// f.predict(&ConstantVelocity, 1.0).unwrap();
/// let inn = f.update(&Position, &Vector1::new(1.2)).unwrap();
/// assert!(inn.nis > 0.0);
/// // P⁻ = [[2, 1], [1, 1]] + Q; the gain on position is P⁻₀₀/(P⁻₀₀ + R).
/// let p00 = 2.0 + 0.01 / 3.0;
/// assert!((f.state()[0] - 1.2 * p00 / (p00 + 0.25)).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct Ukf<X, const D: usize> {
    x: X,
    p: Cov<D>,
    set: SigmaSet<D>,
    options: Options,
    post_update: Option<fn(&mut X)>,
    step: u64,
    diag: Diagnostics,
    offsets: Vec<SVector<f64, D>>,
    points: Vec<X>,
    zbuf: Vec<f64>,
}

impl<X: Manifold<D>, const D: usize> Ukf<X, D> {
    /// A filter at the estimate `(x0, P0)` with a sigma set (see
    /// [`crate::SigmaScheme::sigma_set`]). Fails if `P0` is not finite and
    /// positive definite or `x0` is not finite.
    pub fn new(x0: X, p0: Cov<D>, set: SigmaSet<D>) -> Result<Self, FilterError> {
        let mut diag = Diagnostics::default();
        checked_estimate(&x0, &p0, &mut diag, 0, INITIAL)?;
        let n = set.len();
        Ok(Self {
            points: vec![x0.clone(); n],
            x: x0,
            p: p0,
            offsets: vec![SVector::zeros(); n],
            set,
            options: Options::default(),
            post_update: None,
            step: 0,
            diag,
            zbuf: Vec::new(),
        })
    }

    /// The same filter with other [`Options`].
    #[must_use]
    pub fn with_options(mut self, options: Options) -> Self {
        self.options = options;
        self
    }

    /// The same filter with a hook called on the state after every update
    /// (e.g. to normalise a quaternion carried additively). The covariance is
    /// not touched.
    #[must_use]
    pub fn with_post_update(mut self, hook: fn(&mut X)) -> Self {
        self.post_update = Some(hook);
        self
    }

    /// The current estimate `x̂`.
    #[must_use]
    pub fn state(&self) -> &X {
        &self.x
    }
    /// The current covariance `P`.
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
    /// The sigma set.
    #[must_use]
    pub fn sigma_set(&self) -> &SigmaSet<D> {
        &self.set
    }
    /// The options.
    #[must_use]
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Replaces the estimate (e.g. for a reset); the step count is kept.
    pub fn set_estimate(&mut self, x: X, p: Cov<D>) {
        self.x = x;
        self.p = p;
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

    /// The time update over `dt` with a process model. On error the estimate
    /// is unchanged.
    pub fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError> {
        self.predict_with(model, dt, false).map(|_| ())
    }

    /// The time update, also returning the transition `Φ` of the unscented
    /// transform's statistical linearisation: `Φ = Cᵀ P⁻¹` with
    /// `C = Σ W_c,i (χᵢ − x̂)(χ'ᵢ − x⁻)ᵀ` the cross-covariance of the state
    /// before and after the step, so that `cov(x_k, x_{k+1}) = P_k Φᵀ` (for
    /// a linear `f(x) = F x`, `Φ = F`). This is what the unscented
    /// Rauch–Tung–Striebel smoother ([`crate::rts`]) needs. On error the
    /// estimate is unchanged.
    pub fn predict_linearized<P: Process<X, D>>(
        &mut self,
        model: &P,
        dt: f64,
    ) -> Result<Cov<D>, FilterError> {
        self.predict_with(model, dt, true)
            .map(|phi| phi.unwrap_or_else(Cov::<D>::identity))
    }

    fn predict_with<P: Process<X, D>>(
        &mut self,
        model: &P,
        dt: f64,
        linearize: bool,
    ) -> Result<Option<Cov<D>>, FilterError> {
        let step = self.step + 1;
        let stage = Stage::Predict;
        let l = factor(
            &self.p,
            self.options.jitter,
            &mut self.diag,
            stage,
            step,
            "state covariance",
        )?;
        self.set.offsets(&l, &mut self.offsets);
        for (pt, d) in self.points.iter_mut().zip(&self.offsets) {
            *pt = model.propagate(&self.x.retract(d), dt);
            if !pt.is_finite() {
                return Err(FilterError::NonFinite {
                    stage,
                    step,
                    what: "propagated sigma point",
                });
            }
        }
        // Mean about the first propagated point: x⁻ = χ'₀ ⊞ Σ W_m local(χ'₀, χ'ᵢ).
        let xm = sigma_mean(&self.points, self.set.mean_weights());
        let mut pm = model.noise(&self.x, dt);
        check_finite(&pm, stage, step, "process noise")?;
        let q_upper = pm;
        // Σ W_c e eᵀ on the lower triangle, then mirrored: P⁻ is symmetric
        // by construction (Q is taken as given).
        for (pt, w) in self.points.iter().zip(self.set.cov_weights()) {
            let e = xm.local(pt);
            syr_lower(&mut pm, *w, &e);
        }
        mirror_lower(&mut pm, &q_upper);
        check_finite(&pm, stage, step, "predicted covariance")?;
        if !xm.is_finite() {
            return Err(FilterError::NonFinite {
                stage,
                step,
                what: "predicted state",
            });
        }
        let phi = if linearize {
            Some(linearized_transition(
                &l,
                &self.offsets,
                &self.points,
                &self.set,
                &xm,
                step,
            )?)
        } else {
            None
        };
        self.x = xm;
        self.p = pm;
        self.step = step;
        self.diag.predicts += 1;
        Ok(phi)
    }

    /// The measurement update with a model and a measurement `z`. Returns the
    /// innovation; on error the estimate is unchanged.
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
        let r = model.noise(&self.x);
        check_finite(&r, stage, step, "measurement noise")?;
        let linear = if self.options.linear_shortcut {
            model.linear()
        } else {
            None
        };
        let (zhat, s, pxz) = match linear {
            Some(h) => {
                let zhat = model.predict(&self.x);
                let pht = self.p * h.transpose();
                (zhat, h * pht + r, pht)
            }
            None => self.sigma_moments(model, r, step)?,
        };
        let (done, innovation) = correct(
            &self.x,
            &self.p,
            &pxz,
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
        self.diag.linear_updates += u64::from(linear.is_some());
        Ok(Update::Applied(innovation))
    }

    /// `ẑ`, `S` and `P_xz` from sigma points redrawn at `(x⁻, P⁻)`: the
    /// unscented transform of the measurement ([`SigmaSet::moments`]) with
    /// `R` as the base of `S`.
    #[allow(clippy::type_complexity)]
    fn sigma_moments<Mm, const M: usize>(
        &mut self,
        model: &Mm,
        r: SMatrix<f64, M, M>,
        step: u64,
    ) -> Result<(SVector<f64, M>, SMatrix<f64, M, M>, SMatrix<f64, D, M>), FilterError>
    where
        Mm: Measurement<X, D, M>,
    {
        let l = factor(
            &self.p,
            self.options.jitter,
            &mut self.diag,
            Stage::Update,
            step,
            "state covariance",
        )?;
        Ok(self.set.moments(
            &self.x,
            &l,
            |x| model.predict(x),
            r,
            &mut self.offsets,
            &mut self.zbuf,
        ))
    }
}
