//! Pieces shared by the filters: options, diagnostics, the innovation, the
//! gain and the finiteness checks.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::error::{FilterError, Stage};

/// Covariance matrix in the `D`-dimensional tangent space.
pub type Cov<const D: usize> = SMatrix<f64, D, D>;

/// Filter settings. The defaults are the paper's algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Use the closed-form Kalman update for measurement models that declare
    /// themselves linear ([`crate::Measurement::linear`]). It equals the
    /// sigma-point update in exact arithmetic. Default `true`.
    pub linear_shortcut: bool,
    /// When a covariance factorisation fails, add this value to the diagonal
    /// and try once more, counting it in [`Diagnostics::jitter_applied`].
    /// Default `None`: a failed factorisation is an error.
    pub jitter: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            linear_shortcut: true,
            jitter: None,
        }
    }
}

/// Counters kept by a filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Diagnostics {
    /// Completed predictions.
    pub predicts: u64,
    /// Completed updates.
    pub updates: u64,
    /// Updates done by the closed-form linear shortcut.
    pub linear_updates: u64,
    /// Factorisations that needed the jitter of [`Options::jitter`].
    pub jitter_applied: u64,
}

/// What an update saw: the innovation `ν = z − ẑ`, its covariance `S` and the
/// normalised innovation squared `NIS = νᵀ S⁻¹ ν` (χ² with `M` degrees of
/// freedom for a consistent filter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovation<const M: usize> {
    /// `ν = z − ẑ`.
    pub residual: SVector<f64, M>,
    /// `S`.
    pub covariance: SMatrix<f64, M, M>,
    /// `νᵀ S⁻¹ ν`.
    pub nis: f64,
}

pub(crate) fn finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

pub(crate) fn check_finite<const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
    stage: Stage,
    step: u64,
    what: &'static str,
) -> Result<(), FilterError> {
    if finite(m) {
        Ok(())
    } else {
        Err(FilterError::NonFinite { stage, step, what })
    }
}

/// The lower Cholesky factor of `p`, with the optional jitter retry.
pub(crate) fn factor<const D: usize>(
    p: &Cov<D>,
    jitter: Option<f64>,
    diag: &mut Diagnostics,
    stage: Stage,
    step: u64,
    what: &'static str,
) -> Result<Cov<D>, FilterError> {
    check_finite(p, stage, step, what)?;
    if let Some(c) = Cholesky::new(*p) {
        return Ok(c.l());
    }
    if let Some(j) = jitter
        && let Some(c) = Cholesky::new(p + Cov::<D>::identity() * j)
    {
        diag.jitter_applied += 1;
        return Ok(c.l());
    }
    Err(FilterError::NotPositiveDefinite { stage, step, what })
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

/// `(P + Pᵀ)/2` in place.
pub(crate) fn symmetrize<const D: usize>(p: &mut Cov<D>) {
    for i in 0..D {
        for j in 0..i {
            let v = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
}
