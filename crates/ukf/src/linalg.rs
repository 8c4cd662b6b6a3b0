//! Square-root building blocks: triangularisation and rank-one updates.

use nalgebra::{Cholesky, SMatrix, SVector};

/// Given `A` (`r × c`, column-major in `a`, `c ≥ r`), overwrites its first
/// `r` columns with the lower-triangular `L` (positive diagonal) such that
/// `L Lᵀ = A Aᵀ`, by Householder reflections from the right (an LQ
/// factorisation; the orthogonal factor is discarded).
pub(crate) fn tria_in_place(a: &mut [f64], r: usize, c: usize) {
    debug_assert_eq!(a.len(), r * c);
    debug_assert!(c >= r);
    let at = |i: usize, j: usize| j * r + i;
    for k in 0..r {
        // Householder vector v on columns k..c of row k.
        let norm = (k..c)
            .map(|j| a[at(k, j)] * a[at(k, j)])
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = a[at(k, k)];
        let alpha = if x0 > 0.0 { -norm } else { norm };
        // v = x − α e₀, stored in row k itself; vᵀv = 2 σ (σ − |x₀|) … computed directly.
        a[at(k, k)] = x0 - alpha;
        let vtv: f64 = (k..c).map(|j| a[at(k, j)] * a[at(k, j)]).sum();
        if vtv == 0.0 {
            a[at(k, k)] = alpha;
            continue;
        }
        // Apply I − 2 v vᵀ / vᵀv to rows k+1..r from the right.
        for i in k + 1..r {
            let dot: f64 = (k..c).map(|j| a[at(i, j)] * a[at(k, j)]).sum();
            let f = 2.0 * dot / vtv;
            for j in k..c {
                let vj = a[at(k, j)];
                a[at(i, j)] -= f * vj;
            }
        }
        // Row k becomes (α, 0, …, 0).
        a[at(k, k)] = alpha;
        for j in k + 1..c {
            a[at(k, j)] = 0.0;
        }
    }
    // Positive diagonal: negate columns with a negative pivot (L D Dᵀ Lᵀ = L Lᵀ).
    for k in 0..r {
        if a[at(k, k)] < 0.0 {
            for i in k..r {
                a[at(i, k)] = -a[at(i, k)];
            }
        }
    }
}

/// Copies the lower triangle of the first `D` columns of a column-major
/// `D × c` buffer into a matrix.
pub(crate) fn lower_from_buffer<const D: usize>(a: &[f64]) -> SMatrix<f64, D, D> {
    let mut l = SMatrix::<f64, D, D>::zeros();
    for j in 0..D {
        for i in j..D {
            l[(i, j)] = a[j * D + i];
        }
    }
    l
}

/// Rank-one modification of a lower Cholesky factor in place:
/// `L Lᵀ ← L Lᵀ + x xᵀ` (`downdate = false`) or `− x xᵀ` (`true`).
/// Returns `false` (leaving `l` partly modified) when a downdate would lose
/// positive definiteness.
pub(crate) fn rank_one<const D: usize>(
    l: &mut SMatrix<f64, D, D>,
    x: &SVector<f64, D>,
    downdate: bool,
) -> bool {
    let mut x = *x;
    let sign = if downdate { -1.0 } else { 1.0 };
    for k in 0..D {
        let lkk = l[(k, k)];
        let xk = x[k];
        let r2 = lkk * lkk + sign * xk * xk;
        if !(r2 > 0.0 && r2.is_finite() && lkk > 0.0) {
            return false;
        }
        let r = r2.sqrt();
        let c = r / lkk;
        let s = xk / lkk;
        l[(k, k)] = r;
        for i in k + 1..D {
            let lik = (l[(i, k)] + sign * s * x[i]) / c;
            l[(i, k)] = lik;
            x[i] = c * x[i] - s * lik;
        }
    }
    true
}

/// A square-root factor `S` (`S Sᵀ = Q`) of a positive semi-definite noise
/// covariance: the square roots of the diagonal when `Q` is diagonal (zeros
/// allowed), else its Cholesky factor. `None` if neither applies.
pub(crate) fn sqrt_psd<const D: usize>(q: &SMatrix<f64, D, D>) -> Option<SMatrix<f64, D, D>> {
    let diagonal = (0..D).all(|i| (0..D).all(|j| i == j || q[(i, j)] == 0.0));
    if diagonal {
        if (0..D).any(|i| q[(i, i)].is_nan() || q[(i, i)] < 0.0) {
            return None;
        }
        return Some(SMatrix::from_diagonal(&q.diagonal().map(f64::sqrt)));
    }
    Cholesky::new(*q).map(|c| c.l())
}
