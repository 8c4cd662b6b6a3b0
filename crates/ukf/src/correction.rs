//! What the filters share around their steps: the check of a new
//! estimate, the end of an update (gain, correction, the post-update hook)
//! of the UKF and the EKF, the weighted mean of sigma points on a
//! manifold, and the sigma-point filters' statistically linearised
//! transition.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::dense::{check_finite, factor, symmetrize};
use crate::error::{FilterError, Stage};
use crate::manifold::Manifold;
use crate::sigma::SigmaSet;
use crate::types::{Cov, Diagnostics, Innovation};

/// The names [`checked_estimate`]'s errors give the covariance and the
/// state of a filter's first estimate.
pub(crate) const INITIAL: (&str, &str) = ("initial covariance", "initial state");
/// … and of an estimate that replaces the current one (`reset`).
pub(crate) const REPLACEMENT: (&str, &str) = ("covariance", "state");

/// The check a filter makes of a new estimate `(x, P)` before taking it
/// (`new`, `reset`): `P` finite and positive definite (no jitter), `x`
/// finite; the errors name them by `names` (covariance, state). Returns
/// the lower Cholesky factor of `P`.
pub(crate) fn checked_estimate<X: Manifold<D>, const D: usize>(
    x: &X,
    p: &Cov<D>,
    diag: &mut Diagnostics,
    step: u64,
    (cov, state): (&'static str, &'static str),
) -> Result<Cov<D>, FilterError> {
    let l = factor(p, None, diag, Stage::Init, step, cov)?;
    if !x.is_finite() {
        return Err(FilterError::NonFinite {
            stage: Stage::Init,
            step,
            what: state,
        });
    }
    Ok(l)
}

/// `K = P_xz S⁻¹`, `NIS = νᵀ S⁻¹ ν`.
pub(crate) fn gain<const D: usize, const M: usize>(
    pxz: &SMatrix<f64, D, M>,
    s: &SMatrix<f64, M, M>,
    nu: &SVector<f64, M>,
    step: u64,
) -> Result<(SMatrix<f64, D, M>, f64), FilterError> {
    check_finite(s, Stage::Update, step, "innovation covariance")?;
    let chol = Cholesky::new(*s).ok_or(FilterError::NotPositiveDefinite {
        stage: Stage::Update,
        step,
        what: "innovation covariance",
    })?;
    let k = chol.solve(&pxz.transpose()).transpose();
    let nis = nu.dot(&chol.solve(nu));
    Ok((k, nis))
}

/// The Kalman correction shared by the UKF and the EKF: `K = P_xz S⁻¹`,
/// `x̂ = x⁻ ⊞ K ν`, `P = P⁻ − K S Kᵀ` symmetrised, then the hook on `x̂`;
/// every result checked for finiteness. Returns the new estimate (`None`
/// when the normalised innovation squared exceeds `max_nis`: the
/// measurement is rejected and nothing changes) and the innovation.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn correct<X: Manifold<D>, const D: usize, const M: usize>(
    x: &X,
    p: &Cov<D>,
    pxz: &SMatrix<f64, D, M>,
    s: SMatrix<f64, M, M>,
    z: &SVector<f64, M>,
    zhat: &SVector<f64, M>,
    hook: Option<fn(&mut X)>,
    step: u64,
    max_nis: f64,
) -> Result<(Option<(X, Cov<D>)>, Innovation<M>), FilterError> {
    let stage = Stage::Update;
    check_finite(zhat, stage, step, "predicted measurement")?;
    let nu = z - zhat;
    let (k, nis) = gain(pxz, &s, &nu, step)?;
    let innovation = Innovation {
        residual: nu,
        covariance: s,
        nis,
    };
    if nis > max_nis {
        return Ok((None, innovation));
    }
    let mut x = x.retract(&(k * nu));
    let mut p = p - k * s * k.transpose();
    symmetrize(&mut p);
    check_finite(&p, stage, step, "updated covariance")?;
    finish_state(&mut x, hook, step)?;
    Ok((Some((x, p)), innovation))
}

/// The end of every update: the post-update hook on the new state, then
/// its finiteness check.
pub(crate) fn finish_state<X: Manifold<D>, const D: usize>(
    x: &mut X,
    hook: Option<fn(&mut X)>,
    step: u64,
) -> Result<(), FilterError> {
    if let Some(hook) = hook {
        hook(x);
    }
    if x.is_finite() {
        Ok(())
    } else {
        Err(FilterError::NonFinite {
            stage: Stage::Update,
            step,
            what: "updated state",
        })
    }
}

/// `Φ = Cᵀ P⁻¹` of a propagated sigma set, `C = Σ W_c,i dᵢ local(x⁻, χ'ᵢ)ᵀ`
/// (`dᵢ` the offsets the points were drawn with, `χ'ᵢ` the propagated
/// points, `x⁻` their mean), from the lower Cholesky factor `L` of `P`.
///
/// For a symmetric set (`dᵢ = ±γ Lᵢ`, one weight `w` off the centre) the
/// cross-covariance is `C = w γ L Δᵀ` with `Δⱼ = yⱼ⁺ − yⱼ⁻` (the local
/// coordinates of the `+` and `−` points of direction `j`), so
/// `Φᵀ = L⁻ᵀ L⁻¹ C = w γ L⁻ᵀ Δᵀ`: one triangular solve, and `C` is never
/// formed. Otherwise `C` is summed and `Φᵀ = L⁻ᵀ (L⁻¹ C)`.
pub(crate) fn linearized_transition<X: Manifold<D>, const D: usize>(
    l: &Cov<D>,
    offsets: &[SVector<f64, D>],
    points: &[X],
    set: &SigmaSet<D>,
    xm: &X,
    step: u64,
) -> Result<Cov<D>, FilterError> {
    let failed = FilterError::NonFinite {
        stage: Stage::Predict,
        step,
        what: "statistically linearised transition",
    };
    if let Some(sym) = set.symmetric_weights() {
        let c = usize::from(set.has_centre());
        let mut dt = Cov::<D>::zeros();
        for j in 0..D {
            let d = xm.local(&points[c + j]) - xm.local(&points[c + D + j]);
            dt.set_row(j, &d.transpose());
        }
        let phit = l
            .transpose()
            .solve_upper_triangular(&dt)
            .ok_or(failed.clone())?
            * (sym.w * sym.gamma);
        let phi = phit.transpose();
        return crate::dense::all_finite(phi.as_slice())
            .then_some(phi)
            .ok_or(failed);
    }
    let mut c = Cov::<D>::zeros();
    for ((pt, d), w) in points.iter().zip(offsets).zip(set.cov_weights()) {
        c += (d * xm.local(pt).transpose()) * *w;
    }
    crate::dense::transition_from_cross(l, &c).ok_or(failed)
}

/// The weighted mean of sigma points about the first one:
/// `χ₀ ⊞ Σ Wᵢ local(χ₀, χᵢ)` (for vectors exactly `Σ Wᵢ χᵢ`).
pub(crate) fn sigma_mean<X: Manifold<D>, const D: usize>(points: &[X], weights: &[f64]) -> X {
    let reference = &points[0];
    let mut acc = SVector::<f64, D>::zeros();
    for (pt, w) in points.iter().zip(weights) {
        acc += reference.local(pt) * *w;
    }
    reference.retract(&acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sigma::{Cubature, MerweScaled, SigmaScheme};

    /// The symmetric shortcut `Φᵀ = w γ L⁻ᵀ Δᵀ` against `Φᵀ = P⁻¹ C` with
    /// `C` summed point by point, on a nonlinear map.
    #[test]
    fn symmetric_transition_equals_the_summed_cross_covariance() {
        let f = |x: &SVector<f64, 4>| {
            SVector::<f64, 4>::new(
                x[0] + 0.3 * x[1] * x[1],
                x[1].sin() + x[2],
                x[2] * x[3] + 0.1,
                (0.5 * x[0]).exp() - x[3],
            )
        };
        let a = SMatrix::<f64, 4, 4>::from_fn(|i, j| ((i * 4 + j) as f64 * 0.71).cos() * 0.2);
        let p = a * a.transpose() + Cov::<4>::identity() * 0.05;
        let l = crate::dense::cholesky(&p).unwrap();
        let x = SVector::<f64, 4>::new(0.2, -0.4, 1.1, 0.3);
        let sets = [
            MerweScaled::default().sigma_set::<4>().unwrap(),
            MerweScaled {
                alpha: 0.5,
                beta: 2.0,
                kappa: 1.0,
            }
            .sigma_set::<4>()
            .unwrap(),
            Cubature.sigma_set::<4>().unwrap(),
        ];
        for set in sets {
            assert!(set.symmetric_weights().is_some());
            let mut offsets = vec![SVector::<f64, 4>::zeros(); set.len()];
            set.offsets(&l, &mut offsets);
            let points: Vec<_> = offsets.iter().map(|d| f(&(x + d))).collect();
            let xm = sigma_mean(&points, set.mean_weights());
            let fast = linearized_transition(&l, &offsets, &points, &set, &xm, 1).unwrap();
            let mut c = Cov::<4>::zeros();
            for ((pt, d), w) in points.iter().zip(&offsets).zip(set.cov_weights()) {
                c += (d * (pt - xm).transpose()) * *w;
            }
            let slow = p.try_inverse().unwrap() * c;
            let err = (fast.transpose() - slow).abs().max() / slow.abs().max();
            assert!(err < 1e-12, "relative difference {err:e}");
        }
    }
}
