//! The square-root unscented Kalman filter (Van der Merwe and Wan 2001).

use nalgebra::{SMatrix, SVector};

use crate::correction::{
    REPLACEMENT, checked_estimate, finish_state, linearized_transition, sigma_mean,
};
use crate::dense::{check_finite, cholesky};
use crate::error::{FilterError, Stage};
use crate::linalg::{rank_one, sqrt_psd, tria};
use crate::manifold::Manifold;
use crate::model::{Measurement, Process};
use crate::sigma::SigmaSet;
use crate::types::{Cov, Diagnostics, Innovation, Options, Update};

/// `x > 0` (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

/// The gain `K = P_xz (S_z S_zᵀ)⁻¹` and the normalised innovation squared
/// of `nu`, by triangular solves with the innovation covariance's factor
/// `S_z`.
fn gain<const D: usize, const M: usize>(
    sz: &SMatrix<f64, M, M>,
    pxz: &SMatrix<f64, D, M>,
    nu: &SVector<f64, M>,
    step: u64,
) -> Result<(SMatrix<f64, D, M>, f64), FilterError> {
    let not_pd = FilterError::NotPositiveDefinite {
        stage: Stage::Update,
        step,
        what: "innovation covariance",
    };
    if (0..M).any(|i| !positive(sz[(i, i)])) {
        return Err(not_pd);
    }
    let y = sz
        .solve_lower_triangular(&pxz.transpose())
        .ok_or(not_pd.clone())?;
    let kt = sz.tr_solve_lower_triangular(&y).ok_or(not_pd.clone())?;
    let w = sz.solve_lower_triangular(nu).ok_or(not_pd)?;
    Ok((kt.transpose(), w.norm_squared()))
}

/// A square-root UKF: it carries the lower-triangular factor `S` of the
/// covariance (`P = S Sᵀ`) instead of `P`, so `P` stays positive
/// semi-definite by construction and no Cholesky factorisation of `P` is
/// needed per step.
///
/// The same algorithm as [`crate::Ukf`] (same sigma points, redrawn for the
/// update), with the covariance sums replaced by factor operations:
///
/// * predict: `S⁻ = tria([√W_c,i (χ'ᵢ − x⁻) for W_c,i ≥ 0, S_Q])`, then a
///   Cholesky **downdate** by `√|W_c,i| (χ'ᵢ − x⁻)` for each negative weight;
/// * update: `S_z` likewise from the measurement sigma points and `S_R`,
///   `K = P_xz S_z⁻ᵀ S_z⁻¹` (two triangular solves), `x̂ = x⁻ ⊞ K ν`, and
///   `S` downdated by each column of `K S_z`;
///
/// where `tria(A)` is the lower-triangular `L` with `L Lᵀ = A Aᵀ`
/// (Householder LQ) and `S_Q`, `S_R` are square roots of the noise
/// covariances (the diagonal square roots when they are diagonal, else their
/// Cholesky factors). A downdate that would lose positive definiteness is a
/// [`FilterError::NotPositiveDefinite`]. In exact arithmetic it equals the
/// UKF; in floating point it agrees to round-off on well-conditioned
/// problems (tested).
#[derive(Clone, Debug)]
pub struct SquareRootUkf<X, const D: usize> {
    x: X,
    s: Cov<D>,
    set: SigmaSet<D>,
    options: Options,
    post_update: Option<fn(&mut X)>,
    step: u64,
    diag: Diagnostics,
    offsets: Vec<SVector<f64, D>>,
    points: Vec<X>,
    zbuf: Vec<f64>,
    abuf: Vec<f64>,
}

impl<X: Manifold<D>, const D: usize> SquareRootUkf<X, D> {
    /// A filter at `(x0, P0)`; `P0` must be finite and positive definite.
    pub fn new(x0: X, p0: Cov<D>, set: SigmaSet<D>) -> Result<Self, FilterError> {
        check_finite(&p0, Stage::Init, 0, "initial covariance")?;
        let s = nalgebra::Cholesky::new(p0)
            .ok_or(FilterError::NotPositiveDefinite {
                stage: Stage::Init,
                step: 0,
                what: "initial covariance",
            })?
            .l();
        Self::from_factor(x0, s, set)
    }

    /// A filter at `x0` with a given lower-triangular factor `S0` of `P0`
    /// (positive diagonal).
    pub fn from_factor(x0: X, s0: Cov<D>, set: SigmaSet<D>) -> Result<Self, FilterError> {
        check_finite(&s0, Stage::Init, 0, "initial covariance factor")?;
        let upper_zero = (0..D).all(|j| (0..j).all(|i| s0[(i, j)] == 0.0));
        if (0..D).any(|i| !positive(s0[(i, i)])) || !upper_zero {
            return Err(FilterError::NotPositiveDefinite {
                stage: Stage::Init,
                step: 0,
                what: "initial covariance factor (it must be lower triangular with a positive diagonal)",
            });
        }
        if !x0.is_finite() {
            return Err(FilterError::NonFinite {
                stage: Stage::Init,
                step: 0,
                what: "initial state",
            });
        }
        let n = set.len();
        Ok(Self {
            points: vec![x0.clone(); n],
            x: x0,
            s: s0,
            offsets: vec![SVector::zeros(); n],
            abuf: vec![0.0; D * (n + D)],
            set,
            options: Options::default(),
            post_update: None,
            step: 0,
            diag: Diagnostics::default(),
            zbuf: Vec::new(),
        })
    }

    /// The same filter with other [`Options`] (the jitter option does not
    /// apply: there is no factorisation of `P` to retry).
    #[must_use]
    pub fn with_options(mut self, options: Options) -> Self {
        self.options = options;
        self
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
    /// The lower-triangular factor `S`, `P = S Sᵀ`.
    #[must_use]
    pub fn sqrt_covariance(&self) -> &Cov<D> {
        &self.s
    }
    /// The covariance `P = S Sᵀ`.
    #[must_use]
    pub fn covariance(&self) -> Cov<D> {
        self.s * self.s.transpose()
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
        let l = checked_estimate(&x, &p, &mut self.diag, self.step, REPLACEMENT)?;
        self.x = x;
        self.s = l;
        Ok(())
    }

    /// The time update over `dt`. On error the estimate is unchanged.
    pub fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError> {
        self.predict_with(model, dt, false).map(|_| ())
    }

    /// The time update, also returning the statistically linearised
    /// transition `Φ = Cᵀ P⁻¹` (as [`crate::Ukf::predict_linearized`]). On
    /// error the estimate is unchanged.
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
        self.set.offsets(&self.s, &mut self.offsets);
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
        let xm = sigma_mean(&self.points, self.set.mean_weights());
        let q = model.noise(&self.x, dt);
        check_finite(&q, stage, step, "process noise")?;
        let sq = sqrt_psd(&q).ok_or(FilterError::NotPositiveDefinite {
            stage,
            step,
            what: "process noise (it must be positive semi-definite)",
        })?;
        let s = self.predicted_factor(&xm, &sq, step)?;
        check_finite(&s, stage, step, "predicted covariance factor")?;
        if !xm.is_finite() {
            return Err(FilterError::NonFinite {
                stage,
                step,
                what: "predicted state",
            });
        }
        let phi = if linearize {
            let l = cholesky(&(self.s * self.s.transpose())).ok_or(FilterError::NonFinite {
                stage,
                step,
                what: "statistically linearised transition",
            })?;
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
        self.s = s;
        self.step = step;
        self.diag.predicts += 1;
        Ok(phi)
    }

    /// The predicted covariance's factor: the triangular factor of the
    /// compound matrix of the weighted deviations of the propagated sigma
    /// points about `xm` and the process noise's factor `sq`, downdated for
    /// each negative weight.
    fn predicted_factor(&mut self, xm: &X, sq: &Cov<D>, step: u64) -> Result<Cov<D>, FilterError> {
        let stage = Stage::Predict;
        // The compound matrix A = [√W_c,i eᵢ (W_c,i ≥ 0) | S_Q] (D rows),
        // stored transposed: one row of Aᵀ per column of A.
        let cols = self.set.cov_weights().iter().filter(|w| **w >= 0.0).count() + D;
        let bt = &mut self.abuf[..cols * D];
        let mut row = 0;
        for (pt, w) in self.points.iter().zip(self.set.cov_weights()) {
            if *w >= 0.0 {
                let e = xm.local(pt) * w.sqrt();
                for (j, v) in e.iter().enumerate() {
                    bt[j * cols + row] = *v;
                }
                row += 1;
            }
        }
        for k in 0..D {
            for j in 0..D {
                bt[j * cols + row] = sq[(j, k)];
            }
            row += 1;
        }
        let mut s = tria::<D>(bt, cols);
        for (pt, w) in self.points.iter().zip(self.set.cov_weights()) {
            if *w < 0.0 && !rank_one(&mut s, &(xm.local(pt) * (-w).sqrt()), true) {
                return Err(FilterError::NotPositiveDefinite {
                    stage,
                    step,
                    what: "predicted covariance (downdate for a negative weight)",
                });
            }
        }
        Ok(s)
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
    /// squared is at most `max_nis`; a rejected measurement changes nothing.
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
        let sr = sqrt_psd(&r).ok_or(FilterError::NotPositiveDefinite {
            stage,
            step,
            what: "measurement noise",
        })?;
        let n = self.set.len();
        let need = M * (n.max(D) + M);
        if self.zbuf.len() < need + n * M {
            self.zbuf.resize(need + n * M, 0.0);
        }
        let linear = if self.options.linear_shortcut {
            model.linear()
        } else {
            None
        };
        let (zhat, sz, pxz) = match linear {
            Some(h) => {
                let (sz, pxz) = self.linear_factor(&h, &sr);
                (model.predict(&self.x), sz, pxz)
            }
            None => self.sigma_factor(model, &sr, step)?,
        };
        check_finite(&zhat, stage, step, "predicted measurement")?;
        check_finite(&sz, stage, step, "innovation covariance factor")?;
        let nu = z - zhat;
        let (k, nis) = gain(&sz, &pxz, &nu, step)?;
        let innovation = Innovation {
            residual: nu,
            covariance: sz * sz.transpose(),
            nis,
        };
        if nis > max_nis {
            self.diag.rejected += 1;
            return Ok(Update::Rejected(innovation));
        }
        let mut x = self.x.retract(&(k * nu));
        let u = k * sz;
        let mut s = self.s;
        for j in 0..M {
            if !rank_one(&mut s, &u.column(j).into_owned(), true) {
                return Err(FilterError::NotPositiveDefinite {
                    stage,
                    step,
                    what: "updated covariance (downdate by K S_z)",
                });
            }
        }
        finish_state(&mut x, self.post_update, step)?;
        self.x = x;
        self.s = s;
        self.diag.updates += 1;
        self.diag.linear_updates += u64::from(linear.is_some());
        Ok(Update::Applied(innovation))
    }

    /// For a linear measurement `z = H x`: the innovation covariance's
    /// factor `S_z`, the triangularisation of the compound `[H S⁻ | S_R]`,
    /// and the cross covariance `P_xz = S⁻ (H S⁻)ᵀ`.
    fn linear_factor<const M: usize>(
        &mut self,
        h: &SMatrix<f64, M, D>,
        sr: &SMatrix<f64, M, M>,
    ) -> (SMatrix<f64, M, M>, SMatrix<f64, D, M>) {
        let a = h * self.s; // M × D
        // Aᵀ of the compound [H S⁻ | S_R]: (D + M) × M.
        let cols = D + M;
        let bt = &mut self.zbuf[..M * cols];
        for j in 0..M {
            for k in 0..D {
                bt[j * cols + k] = a[(j, k)];
            }
            for k in 0..M {
                bt[j * cols + D + k] = sr[(j, k)];
            }
        }
        (tria::<M>(bt, cols), self.s * a.transpose())
    }

    #[allow(clippy::type_complexity)]
    fn sigma_factor<Mm, const M: usize>(
        &mut self,
        model: &Mm,
        sr: &SMatrix<f64, M, M>,
        step: u64,
    ) -> Result<(SVector<f64, M>, SMatrix<f64, M, M>, SMatrix<f64, D, M>), FilterError>
    where
        Mm: Measurement<X, D, M>,
    {
        self.set.offsets(&self.s, &mut self.offsets);
        let n = self.set.len();
        // zbuf layout: [compound M × (n + M) | n measurement vectors].
        let (compound, zs) = self.zbuf.split_at_mut(M * (n.max(D) + M));
        let mut zhat = SVector::<f64, M>::zeros();
        for (i, (d, w)) in self.offsets.iter().zip(self.set.mean_weights()).enumerate() {
            let zi = model.predict(&self.x.retract(d));
            zs[i * M..(i + 1) * M].copy_from_slice(zi.as_slice());
            zhat += zi * *w;
        }
        let cols = self.set.cov_weights().iter().filter(|w| **w >= 0.0).count() + M;
        let bt = &mut compound[..cols * M];
        let mut row = 0;
        let mut pxz = SMatrix::<f64, D, M>::zeros();
        for (i, (d, w)) in self.offsets.iter().zip(self.set.cov_weights()).enumerate() {
            let e = SVector::<f64, M>::from_column_slice(&zs[i * M..(i + 1) * M]) - zhat;
            pxz.ger(*w, d, &e, 1.0);
            if *w >= 0.0 {
                for (j, v) in (e * w.sqrt()).iter().enumerate() {
                    bt[j * cols + row] = *v;
                }
                row += 1;
            }
        }
        for k in 0..M {
            for j in 0..M {
                bt[j * cols + row] = sr[(j, k)];
            }
            row += 1;
        }
        let mut sz = tria::<M>(bt, cols);
        for (i, w) in self.set.cov_weights().iter().enumerate() {
            if *w < 0.0 {
                let e = SVector::<f64, M>::from_column_slice(&zs[i * M..(i + 1) * M]) - zhat;
                if !rank_one(&mut sz, &(e * (-w).sqrt()), true) {
                    return Err(FilterError::NotPositiveDefinite {
                        stage: Stage::Update,
                        step,
                        what: "innovation covariance (downdate for a negative weight)",
                    });
                }
            }
        }
        Ok((zhat, sz, pxz))
    }
}
