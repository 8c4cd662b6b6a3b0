//! The kernel's measurement update (algorithm §5 step 2): eq. (6)'s linear
//! sensor rows (16 states) or eq. (8)'s bilinear ones (28 states) in
//! closed form, the 6 × 6 innovation factor, the correction and the
//! downdate.

// Index loops mirror the formulas (and the reference filter's order of
// operations) more plainly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use sins_attitude::real::normalised;

use super::{NL, U0, UPDATE_ROWS, and, cholesky, sym, zero_unless_finite};
use crate::paper::batch::fast::{Batch, Params, Status};
use crate::paper::batch::lanes::Lanes;
use crate::paper::layout::{GYRO_BIAS, SPECIFIC_FORCE};
use crate::paper::measurement::{rows as meas_rows, sensor_output};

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
pub(in crate::paper::batch) fn update<const N: usize, const L: usize>(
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
