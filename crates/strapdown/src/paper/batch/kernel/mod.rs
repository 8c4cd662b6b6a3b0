//! The structured paper-mode UKF step, generic over the state size `N`
//! (16 or 28) and the lane count `L`. Everything here is
//! `#[inline(always)]` so that it is compiled inside the dispatching
//! function for the instruction set chosen at run time (see `super::Isa`).
//!
//! Storage: `P` and the Cholesky factor are `N × N` row-major arrays of
//! which only the lower triangle (`i ≥ j`) is read or written.
//!
//! - [`predict`] (`predict.rs`): the process model's step, eq. (6) through
//!   [`crate::paper::process::increments`];
//! - [`update`] (`update.rs`): the measurement update, eqs. (6)/(8)
//!   through [`crate::paper::measurement`];
//! - here: what both use — the lane-wise Cholesky factor and the
//!   finiteness sum.

// Index loops mirror the formulas (and the reference filter's order of
// operations) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

mod predict;
mod update;

pub(super) use predict::predict;
pub(super) use update::update;

use super::lanes::Lanes;
use crate::paper::layout::{ACCEL_SCALE_FACTOR, QUATERNION, RATE, SPECIFIC_FORCE, VELOCITY};

/// Inputs of the nonlinear part of the process model: `q, a, ω` live in
/// rows `6..16`, so sigma columns `i ≥ 16` of the lower-triangular factor
/// leave them at the centre value.
pub(super) const NL: usize = RATE.end;
/// First input row of the nonlinear part (`q`).
const U0: usize = QUATERNION.start;
/// Rows moved nonlinearly by the process model: `V` (3..6) and `q` (6..10).
const NQ: usize = QUATERNION.end - VELOCITY.start;
const NQ0: usize = VELOCITY.start;
/// Rows of the factor the 28-state update needs: up to the scale factors.
const UPDATE_ROWS: usize = ACCEL_SCALE_FACTOR.start + 6;

const _: () = assert!(QUATERNION.end == SPECIFIC_FORCE.start && SPECIFIC_FORCE.end == RATE.start);
const _: () = assert!(VELOCITY.end == QUATERNION.start && NL - U0 == 10);

type M<const N: usize, const L: usize> = [[Lanes<L>; N]; N];

/// `P(i, j)` from lower-triangular storage.
#[inline(always)]
fn sym<const N: usize, const L: usize>(p: &M<N, L>, i: usize, j: usize) -> Lanes<L> {
    if i >= j { p[i][j] } else { p[j][i] }
}

#[inline(always)]
fn and<const L: usize>(ok: &mut [bool; L], b: [bool; L]) {
    for (o, b) in ok.iter_mut().zip(b) {
        *o &= b;
    }
}

/// Lower Cholesky factor of the leading `rows × rows` block of `a`, columns
/// `< cols` only (the leading columns of a Cholesky factor depend on nothing
/// to their right). Pivots are checked for `> 0` and finite per lane;
/// `inv[j] = 1 / L[j][j]`.
///
/// Every entry is the textbook `L[i][j] = (A[i][j] − Σ_{k<j} L[i][k] L[j][k])
/// · inv[j]`, the sum taken in increasing `k` from `A[i][j]`: per entry the
/// same operations, in the same order, as the plain row-by-row
/// (Cholesky–Banachiewicz) loop and as the reference filter's column-wise
/// factorisation (`sins_ukf`'s), so the factor is bit for bit the same. The
/// entries are computed column by column, four rows at a time: the four sums
/// are independent, so the processor overlaps them instead of waiting on one
/// chain of subtractions (this loop was a third of a 28-state run).
#[inline(always)]
fn cholesky<const N: usize, const L: usize>(
    a: &M<N, L>,
    l: &mut M<N, L>,
    inv: &mut [Lanes<L>; N],
    rows: usize,
    cols: usize,
) -> [bool; L] {
    let mut ok = [true; L];
    for j in 0..cols.min(rows) {
        let mut s = a[j][j];
        for k in 0..j {
            s -= l[j][k] * l[j][k];
        }
        and(&mut ok, s.positive_finite());
        let d = s.sqrt();
        l[j][j] = d;
        let ij = Lanes::splat(1.0) / d;
        inv[j] = ij;
        let mut i = j + 1;
        while i + 4 <= rows {
            let mut s = [a[i][j], a[i + 1][j], a[i + 2][j], a[i + 3][j]];
            for k in 0..j {
                let ljk = l[j][k];
                for (r, sr) in s.iter_mut().enumerate() {
                    *sr -= l[i + r][k] * ljk;
                }
            }
            for (r, sr) in s.into_iter().enumerate() {
                l[i + r][j] = sr * ij;
            }
            i += 4;
        }
        if i + 2 <= rows {
            let mut s = [a[i][j], a[i + 1][j]];
            for k in 0..j {
                let ljk = l[j][k];
                s[0] -= l[i][k] * ljk;
                s[1] -= l[i + 1][k] * ljk;
            }
            l[i][j] = s[0] * ij;
            l[i + 1][j] = s[1] * ij;
            i += 2;
        }
        for i in i..rows {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * ij;
        }
    }
    ok
}

/// `v · 0`: `0` for a finite `v`, NaN for `±∞` or NaN. A sum of these is
/// finite exactly when every term's `v` is, in any order and whatever the
/// values' size (a sum of the values themselves could overflow).
#[inline(always)]
fn zero_unless_finite<const L: usize>(v: Lanes<L>) -> Lanes<L> {
    v * 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row-by-row (Cholesky–Banachiewicz) factor the blocked loop must
    /// reproduce bit for bit.
    fn row_wise<const N: usize>(a: &[[f64; N]; N], rows: usize, cols: usize) -> [[f64; N]; N] {
        let mut l = [[0.0; N]; N];
        let mut inv = [0.0; N];
        for i in 0..rows {
            for j in 0..=i.min(cols - 1) {
                let mut s = a[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if i == j {
                    l[i][i] = s.sqrt();
                    inv[i] = 1.0 / l[i][i];
                } else {
                    l[i][j] = s * inv[j];
                }
            }
        }
        l
    }

    /// A well-conditioned but irregular SPD matrix, different per lane: `B Bᵀ
    /// + N I` with `B` from a fixed integer hash.
    fn spd<const N: usize>(lane: usize) -> [[f64; N]; N] {
        let h = |i: usize, j: usize| {
            let v = (i * 7919 + j * 104_729 + lane * 1_299_709) % 1000;
            v as f64 / 1000.0 - 0.5
        };
        let mut a = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                a[i][j] = (0..N).map(|k| h(i, k) * h(j, k)).sum::<f64>();
            }
            a[i][i] += N as f64;
        }
        a
    }

    fn check<const L: usize>(rows: usize, cols: usize) {
        const N: usize = 28;
        let mats: Vec<[[f64; N]; N]> = (0..L).map(spd::<N>).collect();
        let mut a = [[Lanes::<L>::ZERO; N]; N];
        for (j, m) in mats.iter().enumerate() {
            for r in 0..N {
                for c in 0..N {
                    a[r][c].0[j] = m[r][c];
                }
            }
        }
        let mut l = [[Lanes::<L>::ZERO; N]; N];
        let mut inv = [Lanes::<L>::ZERO; N];
        assert_eq!(cholesky(&a, &mut l, &mut inv, rows, cols), [true; L]);
        for (j, m) in mats.iter().enumerate() {
            let want = row_wise(m, rows, cols);
            for r in 0..rows {
                for c in 0..=r.min(cols - 1) {
                    assert_eq!(
                        l[r][c].0[j].to_bits(),
                        want[r][c].to_bits(),
                        "lane {j}, L[{r}][{c}] ({rows} rows, {cols} columns)"
                    );
                }
            }
        }
    }

    #[test]
    fn the_blocked_cholesky_is_the_row_wise_one_bit_for_bit() {
        // Every remainder of the four-row blocks (rows − j − 1 mod 4) occurs.
        check::<1>(28, 28);
        check::<4>(28, 28);
        check::<8>(28, 28);
        check::<8>(UPDATE_ROWS, NL);
        check::<4>(16, 16);
        check::<1>(5, 3);
    }

    #[test]
    fn a_pivot_that_is_not_positive_fails_its_lane_only() {
        const N: usize = 16;
        let mut a = [[Lanes::<4>::ZERO; N]; N];
        for (i, row) in a.iter_mut().enumerate() {
            row[i] = Lanes::splat(1.0);
        }
        a[9][9].0[2] = -1.0;
        a[3][3].0[1] = f64::NAN;
        let mut l = [[Lanes::<4>::ZERO; N]; N];
        let mut inv = [Lanes::<4>::ZERO; N];
        assert_eq!(
            cholesky(&a, &mut l, &mut inv, N, N),
            [true, false, false, true]
        );
    }

    #[test]
    fn a_sum_of_zero_unless_finite_is_finite_exactly_when_every_term_is() {
        let sum = |vs: &[Lanes<4>]| {
            let mut acc = Lanes::ZERO;
            for v in vs {
                acc += zero_unless_finite(*v);
            }
            acc.finite()
        };
        // Finite values whose own sum overflows (136 × f64::MAX) are finite…
        let mut vs = vec![Lanes::<4>::splat(f64::MAX); 136];
        assert_eq!(sum(&vs), [true; 4]);
        // …one infinite or NaN value anywhere is not.
        vs[0].0[1] = f64::NAN;
        vs[70].0[2] = f64::INFINITY;
        vs[135].0[3] = f64::NEG_INFINITY;
        assert_eq!(sum(&vs), [true, false, false, false]);
    }
}
