//! The kernel's prediction (algorithm §5 step 1): the nonlinear part of
//! eq. (6) at the 33 sigma points that move it, the rest in closed form.

// Index loops mirror the formulas (and the reference filter's order of
// operations) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use super::{M, NL, NQ, NQ0, U0, cholesky, sym};
use crate::paper::batch::fast::{Batch, Params};
use crate::paper::batch::lanes::Lanes;
use crate::paper::process::increments;

/// The nonlinear part `φ` of the process model for inputs
/// `u = [q(4), a(3), ω(3)]`: `[ΔV ; Δq]` of the paper integrator
/// ([`increments`], the one home of the discretised eq. (6)).
#[inline(always)]
fn phi<const L: usize>(u: &[Lanes<L>; 10], prm: &Params) -> [Lanes<L>; NQ] {
    let q = [u[0], u[1], u[2], u[3]];
    let (dv, dq) = increments(&q, &[u[4], u[5], u[6]], &[u[7], u[8], u[9]], &prm.g, prm.dt);
    [dv[0], dv[1], dv[2], dq[0], dq[1], dq[2], dq[3]]
}

/// Prediction (algorithm §5 step 1) in structured form, exact in exact
/// arithmetic. With `f(x) = F x + φ(x)` (`F`: `r += V dt`, identity
/// elsewhere; `φ` nonzero only in the 7 rows of `V, q`) and the symmetric
/// sigma points `x ± γ Lᵢ`:
///
/// ```text
/// x⁻ = F x + φ̄,                 φ̄ = Σ W_m,i φ(χᵢ)
/// P⁻ = F P Fᵀ + G Eᵀ + E Gᵀ + E C Eᵀ + Q,
///      G = F · W γ Σᵢ Lᵢ (φ(χ⁺ᵢ) − φ(χ⁻ᵢ))ᵀ   (N × 7),
///      C = Σ W_c,i (φ(χᵢ) − φ̄)(φ(χᵢ) − φ̄)ᵀ  (7 × 7)
/// ```
///
/// (`Σ W_c,i δᵢ δᵢᵀ = P` for `δᵢ = ±γ Lᵢ`; `E` puts 7 rows at `V, q`.)
/// Only the columns `i < 16` need evaluations: 33 instead of `2N + 1`.
#[inline(always)]
pub(in crate::paper::batch) fn predict<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
) -> [bool; L] {
    let ok = cholesky(&b.p, &mut b.l, &mut b.inv, N, N);
    let w = prm.sigma.w;
    let mut u0 = [Lanes::ZERO; 10];
    u0.copy_from_slice(&b.x[U0..NL]);
    let phi0 = phi(&u0, prm);
    let mut s1 = [Lanes::ZERO; NQ];
    let mut s2 = [[Lanes::ZERO; NQ]; NQ];
    sigma_deviations(b, prm, (&u0, &phi0), (&mut s1, &mut s2));
    // The mean: φ̄ = φ(x̂) + ē, ē = W s1 (the centre and the columns i ≥ 16
    // have e = 0). C = Σ W_c,i (eᵢ − ē)(eᵢ − ē)ᵀ = W s2 + (ΣW_c − 2) ē ēᵀ.
    let mut ebar = [Lanes::ZERO; NQ];
    let mut mean = [Lanes::ZERO; NQ];
    for k in 0..NQ {
        ebar[k] = s1[k] * w;
        mean[k] = phi0[k] + ebar[k];
    }
    let wc_rest = prm.sigma.wc0 + 2.0 * w * N as f64 - 2.0;
    // C[k][m] (m ≤ k), computed where it is added (no 7 × 7 array).
    let c = |k: usize, m: usize| s2[k][m] * w + ebar[k] * ebar[m] * wc_rest;
    cross_term(b, w * prm.sigma.gamma, prm.dt);
    // x⁻.
    let dt = prm.dt;
    for i in 0..3 {
        b.x[i] += b.x[3 + i] * dt;
    }
    for k in 0..NQ {
        b.x[NQ0 + k] += mean[k];
    }
    propagate_covariance(&mut b.p, &b.m, c, dt);
    for i in 0..N {
        b.p[i][i] += Lanes::splat(prm.qd[i]);
    }
    ok
}

/// `φ` at the sigma points `x̂ ± γ Lᵢ` of the columns `i < 16` (the others
/// leave its inputs at the centre), from the centre's inputs `u0` and value
/// `phi0`: stores `Dᵢ = φ(χ⁺ᵢ) − φ(χ⁻ᵢ)` in `b.d` and adds up the
/// deviations `e = φ(χ) − φ(x̂)` (small: no cancellation) into the zeroed
/// sums `s1 = Σ e` and `s2 = Σ e eᵀ` (lower triangle).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn sigma_deviations<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    (u0, phi0): (&[Lanes<L>; 10], &[Lanes<L>; NQ]),
    (s1, s2): (&mut [Lanes<L>; NQ], &mut [[Lanes<L>; NQ]; NQ]),
) {
    let g = prm.sigma.gamma;
    for i in 0..NL {
        let mut up = *u0;
        let mut um = *u0;
        for r in i.max(U0)..NL {
            let s = b.l[r][i] * g;
            up[r - U0] += s;
            um[r - U0] -= s;
        }
        let fp = phi(&up, prm);
        let fm = phi(&um, prm);
        let mut ep = [Lanes::ZERO; NQ];
        let mut em = [Lanes::ZERO; NQ];
        for k in 0..NQ {
            ep[k] = fp[k] - phi0[k];
            em[k] = fm[k] - phi0[k];
            s1[k] += ep[k] + em[k];
            b.d[i][k] = fp[k] - fm[k];
        }
        for k in 0..NQ {
            for m in 0..=k {
                s2[k][m] += ep[k] * ep[m] + em[k] * em[m];
            }
        }
    }
}

/// `G = F M` into `b.m`, with `M = W γ Σᵢ Lᵢ Dᵢᵀ` (`N × 7`; `wg = W γ`) and
/// `F` adding `dt` times the `V` rows to the `r` rows.
#[inline(always)]
fn cross_term<const N: usize, const L: usize>(b: &mut Batch<N, L>, wg: f64, dt: f64) {
    for r in 0..N {
        let mut acc = [Lanes::ZERO; NQ];
        for i in 0..=r.min(NL - 1) {
            let lri = b.l[r][i];
            for k in 0..NQ {
                acc[k] += lri * b.d[i][k];
            }
        }
        for k in 0..NQ {
            b.m[r][k] = acc[k] * wg;
        }
    }
    for r in 0..3 {
        for k in 0..NQ {
            b.m[r][k] += b.m[r + 3][k] * dt;
        }
    }
}

/// `P ← F P Fᵀ + G Eᵀ + E Gᵀ + E C Eᵀ` in place (lower triangle), `G = m`
/// and `C(k, m)` for `m ≤ k`.
#[inline(always)]
fn propagate_covariance<const N: usize, const L: usize>(
    p: &mut M<N, L>,
    m: &[[Lanes<L>; NQ]; N],
    c: impl Fn(usize, usize) -> Lanes<L>,
    dt: f64,
) {
    // F P Fᵀ: the r–r block first (it reads the r–V entries).
    for i in 0..3 {
        for j in 0..=i {
            p[i][j] = p[i][j] + (p[i + 3][j] + p[j + 3][i]) * dt + p[i + 3][j + 3] * (dt * dt);
        }
    }
    for i in 3..N {
        for j in 0..3 {
            let pv = sym(p, i, j + 3);
            p[i][j] += pv * dt;
        }
    }
    for i in 0..N {
        for j in NQ0..(i + 1).min(NQ0 + NQ) {
            p[i][j] += m[i][j - NQ0];
        }
        if (NQ0..NQ0 + NQ).contains(&i) {
            for j in 0..=i {
                p[i][j] += m[j][i - NQ0];
            }
            for j in NQ0..=i {
                p[i][j] += c(i - NQ0, j - NQ0);
            }
        }
    }
}
