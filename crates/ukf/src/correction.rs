//! The end of an update shared by the UKF and the EKF (gain, correction,
//! the post-update hook), the weighted mean of sigma points on a
//! manifold, and the sigma-point filters' statistically linearised
//! transition.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::dense::{check_finite, symmetrize};
use crate::error::{FilterError, Stage};
use crate::manifold::Manifold;
use crate::types::{Cov, Innovation};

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
pub(crate) fn linearized_transition<X: Manifold<D>, const D: usize>(
    l: &Cov<D>,
    offsets: &[SVector<f64, D>],
    points: &[X],
    weights: &[f64],
    xm: &X,
    step: u64,
) -> Result<Cov<D>, FilterError> {
    let mut c = Cov::<D>::zeros();
    for ((pt, d), w) in points.iter().zip(offsets).zip(weights) {
        c += (d * xm.local(pt).transpose()) * *w;
    }
    crate::dense::transition_from_cross(l, &c).ok_or(FilterError::NonFinite {
        stage: Stage::Predict,
        step,
        what: "statistically linearised transition",
    })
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
