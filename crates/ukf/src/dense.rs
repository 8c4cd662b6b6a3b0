//! Dense kernels shared by the filters: finiteness checks, the Cholesky
//! factor, symmetrisation and rank-one updates of one triangle. Plain
//! numerics (no state spaces, no models).

use nalgebra::{SMatrix, SVector};

use crate::error::{FilterError, Stage};
use crate::types::{Cov, Diagnostics};

pub(crate) fn finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    all_finite(m.as_slice())
}

/// Whether every value is finite, without a branch per element: `v · 0` is
/// `0` for finite `v` and NaN for an infinity or a NaN, and NaN survives the
/// sums (four independent accumulators, so the loop vectorises).
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * 0.0;
        }
    }
    let tail: f64 = rest.iter().map(|x| x * 0.0).sum();
    acc[0] + acc[1] + acc[2] + acc[3] + tail == 0.0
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

/// The lower Cholesky factor `L` (`P = L Lᵀ`) of the lower triangle of `p`,
/// or `None` when a pivot is not positive (or not finite). Left-looking
/// column algorithm: each column is updated by contiguous `axpy`s of the
/// columns before it, which vectorises well at these sizes (nalgebra's
/// generic `Cholesky` measured about twice as slow here).
pub(crate) fn cholesky<const D: usize>(p: &Cov<D>) -> Option<Cov<D>> {
    let mut l = *p;
    for j in 0..D {
        let (done, rest) = l.as_mut_slice().split_at_mut(j * D);
        let col = &mut rest[..D];
        let col_j = &mut col[j..];
        for k in 0..j {
            let ck = &done[k * D + j..(k + 1) * D];
            let ljk = ck[0];
            for (c, v) in col_j.iter_mut().zip(ck) {
                *c -= ljk * v;
            }
        }
        let d = col[j];
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        col[j] = d;
        let inv = 1.0 / d;
        for v in &mut col[j + 1..] {
            *v *= inv;
        }
        for v in &mut col[..j] {
            *v = 0.0;
        }
    }
    Some(l)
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
    if let Some(l) = cholesky(p) {
        return Ok(l);
    }
    if let Some(j) = jitter
        && let Some(l) = cholesky(&(p + Cov::<D>::identity() * j))
    {
        diag.jitter_applied += 1;
        return Ok(l);
    }
    Err(FilterError::NotPositiveDefinite { stage, step, what })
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

/// `P ← P + w e eᵀ` on the lower triangle only (columns are contiguous, so
/// each is one `axpy`). Pair with [`mirror_lower`].
#[inline]
pub(crate) fn syr_lower<const D: usize>(p: &mut Cov<D>, w: f64, e: &SVector<f64, D>) {
    let e = e.as_slice();
    for (j, col) in p.as_mut_slice().chunks_exact_mut(D).enumerate() {
        let a = w * e[j];
        for (c, v) in col[j..].iter_mut().zip(&e[j..]) {
            *c += a * v;
        }
    }
}

/// `A ← A + w x yᵀ` for an `R × C` matrix, one contiguous `axpy` per column.
#[inline]
pub(crate) fn ger<const R: usize, const C: usize>(
    a: &mut SMatrix<f64, R, C>,
    w: f64,
    x: &SVector<f64, R>,
    y: &SVector<f64, C>,
) {
    let x = x.as_slice();
    for (col, yj) in a.as_mut_slice().chunks_exact_mut(R).zip(y.iter()) {
        let b = w * yj;
        for (c, v) in col.iter_mut().zip(x) {
            *c += b * v;
        }
    }
}

/// After rank-one updates of the lower triangle of `base + Σ wᵢ eᵢ eᵢᵀ`, sets
/// the strict upper triangle to `base_upper + (lower − base_lower)`: the
/// upper triangle receives exactly the sums the lower one received, so a
/// symmetric `base` gives an exactly symmetric result and a non-symmetric one
/// keeps its asymmetry, as a full update would.
pub(crate) fn mirror_lower<const D: usize>(p: &mut Cov<D>, base: &Cov<D>) {
    for j in 0..D {
        for i in 0..j {
            p[(i, j)] = base[(i, j)] + (p[(j, i)] - base[(j, i)]);
        }
    }
}

/// `Φ = Cᵀ P⁻¹` from the lower Cholesky factor `L` of `P` (`P = L Lᵀ`) and
/// a cross-covariance `C = cov(x_k, x_{k+1})`; `None` when the result is
/// not finite.
pub(crate) fn transition_from_cross<const D: usize>(l: &Cov<D>, c: &Cov<D>) -> Option<Cov<D>> {
    // P is symmetric: Φᵀ = P⁻¹ C = L⁻ᵀ (L⁻¹ C).
    let y = l.solve_lower_triangular(c)?;
    let phit = l.transpose().solve_upper_triangular(&y)?;
    let phi = phit.transpose();
    all_finite(phi.as_slice()).then_some(phi)
}

#[cfg(test)]
mod tests {
    use nalgebra::Cholesky;

    use super::*;

    #[test]
    fn cholesky_matches_nalgebra() {
        let a = SMatrix::<f64, 7, 7>::from_fn(|i, j| ((i * 7 + j) as f64 * 0.37).sin());
        let p = a * a.transpose() + Cov::<7>::identity() * 0.5;
        let mine = cholesky(&p).unwrap();
        let theirs = Cholesky::new(p).unwrap().l();
        assert!((mine - theirs).abs().max() < 1e-14);
        assert!((mine * mine.transpose() - p).abs().max() < 1e-13);
        let mut bad = p;
        bad[(3, 3)] = -1.0;
        assert!(cholesky(&bad).is_none());
        let mut nan = p;
        nan[(5, 2)] = f64::NAN;
        assert!(cholesky(&nan).is_none());
    }

    #[test]
    fn all_finite_finds_every_kind_of_non_finite_value_anywhere() {
        for n in 0..11 {
            let v: Vec<f64> = (0..n).map(|i| i as f64 * 1e300 - 3.0).collect();
            assert!(all_finite(&v));
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for k in 0..n {
                    let mut w = v.clone();
                    w[k] = bad;
                    assert!(!all_finite(&w), "n {n}, position {k}, {bad}");
                }
            }
        }
        assert!(all_finite(&[f64::MAX, f64::MAX, -f64::MIN_POSITIVE]));
    }
}
