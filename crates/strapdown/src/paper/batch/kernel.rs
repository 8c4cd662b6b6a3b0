//! The structured paper-mode UKF step, generic over the state size `N`
//! (16 or 28) and the lane count `L`. Everything here is
//! `#[inline(always)]` so that it is compiled inside the dispatching
//! function for the instruction set chosen at run time (see `super::Isa`).
//!
//! Storage: `P` and the Cholesky factor are `N × N` row-major arrays of
//! which only the lower triangle (`i ≥ j`) is read or written.

// Index loops mirror the formulas (and the reference filter's order of
// operations) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use sins_attitude::real::normalised;

use super::fast::{Batch, Params, Status};
use super::lanes::Lanes;
use crate::paper::layout::{
    ACCEL_SCALE_FACTOR, GYRO_BIAS, QUATERNION, RATE, SPECIFIC_FORCE, VELOCITY,
};
use crate::paper::measurement::{rows as meas_rows, sensor_output};
use crate::paper::process::increments;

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
pub(super) fn predict<const N: usize, const L: usize>(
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

/// Update (algorithm §5 step 2) in closed form, exact in exact arithmetic for
/// the redrawn symmetric sigma points of `(x⁻, P⁻)`:
///
/// - 16 states (`h = H x`): `ẑ = H x⁻`, `S = H P⁻ Hᵀ + R`, `P_xz = P⁻ Hᵀ`;
/// - 28 states (`h_c = a_c + s_c a_c + b_c`, bilinear): with `J` the
///   Jacobian of `h` at `x⁻`, `p_c = P⁻(a_c, s_c)` and
///   `w_{i,c} = γ² L(a_c, i) L(s_c, i)` from the Cholesky factor `L` of
///   `P⁻`,
///
///   ```text
///   ẑ    = h(x⁻) + p
///   P_xz = P⁻ Jᵀ
///   S    = J P⁻ Jᵀ + W_c,0 p pᵀ + 2W Σᵢ (wᵢ − p)(wᵢ − p)ᵀ + R
///   ```
///
///   (the sigma points reproduce the quadratic term's mean exactly; the
///   last sum is their fourth moment; `wᵢ = 0` for `i ≥ 16`).
///
/// Then `U = P_xz Lₛ⁻ᵀ` (`S = Lₛ Lₛᵀ`), `x̂ = x⁻ + U Lₛ⁻¹ ν`,
/// `P = P⁻ − U Uᵀ` (= `P⁻ − K S Kᵀ`), one triangle; the quaternion is
/// normalised.
#[inline(always)]
pub(super) fn update<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
) -> Status<L> {
    let mut st = Status::default();
    let mut s = [[Lanes::ZERO; 6]; 6];
    let mut nu = [Lanes::ZERO; 6];
    if N < GYRO_BIAS.end {
        innovation_linear(b, z, &mut s, &mut nu);
    } else {
        // Only rows ≤ 21 (the scale factors) and columns < 16 of the factor
        // enter; the full `P` is checked by the next prediction.
        st.update_cov = cholesky(&b.p, &mut b.l, &mut b.inv, UPDATE_ROWS, NL);
        innovation_bilinear(b, prm, z, &mut s, &mut nu);
    }
    for c in 0..6 {
        s[c][c] += Lanes::splat(prm.rd[c]);
    }
    let mut ls = [[Lanes::ZERO; 6]; 6];
    let mut linv = [Lanes::ZERO; 6];
    st.innovation_cov = factor6(&s, &mut ls, &mut linv);
    // t = Lₛ⁻¹ ν.
    let mut t = [Lanes::ZERO; 6];
    for i in 0..6 {
        let mut v = nu[i];
        for k in 0..i {
            v -= ls[i][k] * t[k];
        }
        t[i] = v * linv[i];
    }
    correct(b, &ls, &linv, &t);
    let mut fin = downdate(b);
    // Hygiene: normalise the quaternion; P is symmetric by construction.
    let q = [b.x[U0], b.x[U0 + 1], b.x[U0 + 2], b.x[U0 + 3]];
    b.x[U0..U0 + 4].copy_from_slice(&normalised(&q));
    for (k, v) in b.x.iter().enumerate() {
        fin[k & 1] += zero_unless_finite(*v);
    }
    st.finite = (fin[0] + fin[1]).finite();
    st
}

/// 16 states (`h = H x`, `H` picking the sensor rows): `P_xz = P⁻ Hᵀ` into
/// `b.pxz`, `S` without `R` (lower triangle) into `s` and `ν = z − H x⁻`
/// into `nu`.
#[inline(always)]
fn innovation_linear<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    z: &[Lanes<L>; 6],
    s: &mut [[Lanes<L>; 6]; 6],
    nu: &mut [Lanes<L>; 6],
) {
    let h0 = SPECIFIC_FORCE.start;
    for r in 0..N {
        for c in 0..6 {
            b.pxz[r][c] = sym(&b.p, r, h0 + c);
        }
    }
    for c in 0..6 {
        for d in 0..=c {
            s[c][d] = b.p[h0 + c][h0 + d];
        }
        nu[c] = z[c] - b.x[h0 + c];
    }
}

/// 28 states (bilinear `h`, see [`update`]), with the factor `b.l` of `P⁻`
/// computed: `P_xz = P⁻ Jᵀ` into `b.pxz`, `S` without `R` (lower triangle)
/// into `s` and `ν = z − (h(x⁻) + p)` into `nu`.
#[inline(always)]
fn innovation_bilinear<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
    s: &mut [[Lanes<L>; 6]; 6],
    nu: &mut [Lanes<L>; 6],
) {
    let g2 = prm.sigma.gamma * prm.sigma.gamma;
    let mut jc = [(Lanes::ZERO, Lanes::ZERO); 6];
    let mut pc = [Lanes::ZERO; 6];
    for c in 0..6 {
        let (ai, si, bi) = meas_rows(c);
        let (a, sf, bias) = (b.x[ai], b.x[si], b.x[bi]);
        jc[c] = (Lanes::splat(1.0) + sf, a);
        pc[c] = b.p[si][ai];
        nu[c] = z[c] - (sensor_output(a, sf, bias) + pc[c]);
        for r in 0..N {
            b.pxz[r][c] =
                jc[c].0 * sym(&b.p, r, ai) + jc[c].1 * sym(&b.p, r, si) + sym(&b.p, r, bi);
        }
    }
    // w_{i,c} (zero for i > a_c); every entry written once, no zeroing pass
    // first.
    let wv: [[Lanes<L>; 6]; NL] = std::array::from_fn(|i| {
        std::array::from_fn(|c| {
            let (ai, si, _) = meas_rows(c);
            if i <= ai {
                b.l[ai][i] * b.l[si][i] * g2
            } else {
                Lanes::ZERO
            }
        })
    });
    let w = prm.sigma.w;
    let far = prm.sigma.wc0 + 2.0 * w * (N - NL) as f64;
    for c in 0..6 {
        let (ai, si, bi) = meas_rows(c);
        for d in 0..=c {
            let jpj = jc[c].0 * b.pxz[ai][d] + jc[c].1 * b.pxz[si][d] + b.pxz[bi][d];
            let mut q = Lanes::ZERO;
            for wi in &wv {
                q += (wi[c] - pc[c]) * (wi[d] - pc[d]);
            }
            s[c][d] = jpj + pc[c] * pc[d] * far + q * (2.0 * w);
        }
    }
}

/// `S = Lₛ Lₛᵀ` (6 × 6, lower triangle of `s`): the factor into `ls`, the
/// inverses of its diagonal into `linv`; per lane whether every pivot was
/// positive and finite.
#[inline(always)]
fn factor6<const L: usize>(
    s: &[[Lanes<L>; 6]; 6],
    ls: &mut [[Lanes<L>; 6]; 6],
    linv: &mut [Lanes<L>; 6],
) -> [bool; L] {
    let mut ok = [true; L];
    for i in 0..6 {
        for j in 0..=i {
            let mut v = s[i][j];
            for k in 0..j {
                v -= ls[i][k] * ls[j][k];
            }
            if i == j {
                and(&mut ok, v.positive_finite());
                let d = v.sqrt();
                ls[i][i] = d;
                linv[i] = Lanes::splat(1.0) / d;
            } else {
                ls[i][j] = v * linv[j];
            }
        }
    }
    ok
}

/// `U = P_xz Lₛ⁻ᵀ` (row by row, in place in `b.pxz`) and `x̂ = x⁻ + U t`.
#[inline(always)]
fn correct<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    ls: &[[Lanes<L>; 6]; 6],
    linv: &[Lanes<L>; 6],
    t: &[Lanes<L>; 6],
) {
    for r in 0..N {
        let row = &mut b.pxz[r];
        for c in 0..6 {
            let mut v = row[c];
            for k in 0..c {
                v -= row[k] * ls[c][k];
            }
            row[c] = v * linv[c];
        }
        let mut dx = Lanes::ZERO;
        for c in 0..6 {
            dx += row[c] * t[c];
        }
        b.x[r] += dx;
    }
}

/// `P = P⁻ − U Uᵀ` (lower triangle), returning two partial sums of
/// [`zero_unless_finite`] of the new entries (two, so no long chain of
/// additions): finite exactly when every entry is.
#[inline(always)]
fn downdate<const N: usize, const L: usize>(b: &mut Batch<N, L>) -> [Lanes<L>; 2] {
    let mut fin = [Lanes::ZERO; 2];
    for i in 0..N {
        let ui = b.pxz[i];
        for j in 0..=i {
            let uj = &b.pxz[j];
            let mut v = Lanes::ZERO;
            for c in 0..6 {
                v += ui[c] * uj[c];
            }
            let pij = b.p[i][j] - v;
            b.p[i][j] = pij;
            fin[j & 1] += zero_unless_finite(pij);
        }
    }
    fin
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
