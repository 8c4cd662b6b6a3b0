//! Filter consistency: NEES and its χ² acceptance bounds (Bar-Shalom, Li and
//! Kirubarajan 2001, ch. 5).
//!
//! For a consistent filter the normalised estimation error squared
//! `ε = eᵀ P⁻¹ e` of an `n`-dimensional error is χ²(n); the average over `M`
//! independent realisations, `ε̄`, satisfies `M ε̄ ~ χ²(M n)`, so its
//! two-sided `1 − α` acceptance interval is
//! `[χ²_{α/2}(M n) / M, χ²_{1−α/2}(M n) / M]` ([`nees_bounds`]). The same
//! holds for the normalised innovation squared (NIS) with the measurement
//! dimension.

use nalgebra::{Cholesky, SMatrix, SVector};

/// `eᵀ P⁻¹ e`, or `None` when `P` is not positive definite.
///
/// ```
/// use nalgebra::{Matrix2, Vector2};
/// let p = Matrix2::new(4.0, 0.0, 0.0, 1.0);
/// assert_eq!(sins_ukf::consistency::nees(&Vector2::new(2.0, 1.0), &p), Some(2.0));
/// ```
#[must_use]
pub fn nees<const N: usize>(e: &SVector<f64, N>, p: &SMatrix<f64, N, N>) -> Option<f64> {
    let c = Cholesky::new(*p)?;
    Some(e.dot(&c.solve(e)))
}

/// The NEES of the leading `k` components of `e` and of all `N`, from one
/// Cholesky factor of `P` (the factor of a leading block is the leading
/// block of the factor): `(e₁..ₖᵀ P₁..ₖ⁻¹ e₁..ₖ, eᵀ P⁻¹ e)`. Either is `None`
/// when its block is not positive definite. Reads the lower triangle of
/// `P` only; allocates nothing.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// let p = Matrix3::new(4.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
/// let (lead, all) = sins_ukf::consistency::nees_nested(&Vector3::new(2.0, 1.0, 1.0), &p, 2);
/// assert_eq!((lead, all), (Some(2.0), None));
/// ```
#[must_use]
#[allow(clippy::needless_range_loop)] // the triangular recurrences read plainest with indices
pub fn nees_nested<const N: usize>(
    e: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    k: usize,
) -> (Option<f64>, Option<f64>) {
    let mut l = [[0.0; N]; N];
    let mut y = [0.0; N];
    let mut sum = 0.0;
    let mut lead = None;
    for i in 0..N {
        for j in 0..=i {
            let mut s = p[(i, j)];
            for m in 0..j {
                s -= l[i][m] * l[j][m];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return (lead, None);
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
        let mut s = e[i];
        for m in 0..i {
            s -= l[i][m] * y[m];
        }
        y[i] = s / l[i][i];
        sum += y[i] * y[i];
        if i + 1 == k {
            lead = Some(sum);
        }
    }
    (lead, Some(sum))
}

/// [`nees_nested`] of `L` independent errors and covariances at once, the
/// lanes side by side: the same operations in the same order for each lane,
/// so lane `j` of the answer is bit for bit `nees_nested(&e[j], &p[j], k)`
/// (a lane whose covariance fails stops counting; the others do not notice).
/// What it gains is throughput: the factorisation and the solve are chains
/// of dependent divisions and square roots, and `L` of them run side by side
/// in vector registers instead of one after another.
///
/// ```
/// use nalgebra::{Matrix2, Vector2};
/// use sins_ukf::consistency::{nees_nested, nees_nested_lanes};
/// let e = [Vector2::new(2.0, 1.0), Vector2::new(1.0, 1.0)];
/// let p = [Matrix2::new(4.0, 0.0, 0.0, 1.0), Matrix2::new(1.0, 0.0, 0.0, -1.0)];
/// let both = nees_nested_lanes(&e, &p, 1);
/// assert_eq!(both, [nees_nested(&e[0], &p[0], 1), nees_nested(&e[1], &p[1], 1)]);
/// assert_eq!(both[1], (Some(1.0), None));
/// ```
#[must_use]
#[allow(clippy::needless_range_loop)] // the triangular recurrences read plainest with indices
pub fn nees_nested_lanes<const N: usize, const L: usize>(
    e: &[SVector<f64, N>; L],
    p: &[SMatrix<f64, N, N>; L],
    k: usize,
) -> [(Option<f64>, Option<f64>); L] {
    let mut l = [[[0.0; L]; N]; N];
    let mut y = [[0.0; L]; N];
    let mut sum = [0.0; L];
    let mut lead = [None; L];
    // Per lane, whether every pivot so far was usable.
    let mut ok = [true; L];
    for i in 0..N {
        for j in 0..=i {
            let mut s = [0.0; L];
            for c in 0..L {
                s[c] = p[c][(i, j)];
            }
            for m in 0..j {
                for c in 0..L {
                    s[c] -= l[i][m][c] * l[j][m][c];
                }
            }
            if i == j {
                for c in 0..L {
                    ok[c] &= s[c] > 0.0 && s[c].is_finite();
                    l[i][i][c] = s[c].sqrt();
                }
            } else {
                for c in 0..L {
                    l[i][j][c] = s[c] / l[j][j][c];
                }
            }
        }
        let mut s = [0.0; L];
        for c in 0..L {
            s[c] = e[c][i];
        }
        for m in 0..i {
            for c in 0..L {
                s[c] -= l[i][m][c] * y[m][c];
            }
        }
        for c in 0..L {
            y[i][c] = s[c] / l[i][i][c];
            sum[c] += y[i][c] * y[i][c];
            if i + 1 == k && ok[c] {
                lead[c] = Some(sum[c]);
            }
        }
    }
    std::array::from_fn(|c| (lead[c], ok[c].then_some(sum[c])))
}

/// The standard normal quantile `Φ⁻¹(p)` for `0 < p < 1` (Acklam's rational
/// approximation, relative error below 1.2e-9); `NaN` outside `(0, 1)`.
///
/// ```
/// let z = sins_ukf::consistency::normal_quantile(0.975);
/// assert!((z - 1.959_963_985).abs() < 1e-8);
/// ```
#[must_use]
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const DD: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.024_25;
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((DD[0] * q + DD[1]) * q + DD[2]) * q + DD[3]) * q + 1.0)
    };
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

/// The `p` quantile of χ²(k) by the Wilson–Hilferty transformation,
/// `k (1 − 2/(9k) + z_p √(2/(9k)))³`: accurate to about 0.1 % for `k ≥ 30`
/// (the Monte Carlo sizes used here), less for few degrees of freedom.
///
/// ```
/// // χ²_{0.975}(150) = 185.80
/// let q = sins_ukf::consistency::chi2_quantile(0.975, 150.0);
/// assert!((q - 185.80).abs() < 0.05);
/// ```
#[must_use]
pub fn chi2_quantile(p: f64, k: f64) -> f64 {
    let z = normal_quantile(p);
    let h = 2.0 / (9.0 * k);
    k * (1.0 - h + z * h.sqrt()).powi(3)
}

/// The two-sided `confidence` acceptance interval of the average NEES (or
/// NIS) of `dof`-dimensional errors over `runs` independent realisations:
/// `[χ²_{α/2}(runs·dof), χ²_{1−α/2}(runs·dof)] / runs`, `α = 1 − confidence`.
///
/// ```
/// // 50 runs, 3-D position: [2.360, 3.716] (Bar-Shalom et al.'s table).
/// let (lo, hi) = sins_ukf::consistency::nees_bounds(3, 50, 0.95);
/// assert!((lo - 2.360).abs() < 2e-3 && (hi - 3.716).abs() < 2e-3);
/// ```
#[must_use]
pub fn nees_bounds(dof: usize, runs: usize, confidence: f64) -> (f64, f64) {
    let k = (dof * runs) as f64;
    let a = 1.0 - confidence;
    let m = runs as f64;
    (
        chi2_quantile(a / 2.0, k) / m,
        chi2_quantile(1.0 - a / 2.0, k) / m,
    )
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, nine terms: about 1e-15
/// relative).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised lower incomplete gamma function `P(a, x)`: the series
/// for `x < a + 1`, Lentz's continued fraction for the complement
/// otherwise (Numerical Recipes §6.2).
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let lead = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() + lead).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -f64::from(i) * (f64::from(i) - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (lead.exp() * h)
    }
}

/// The χ²(k) cumulative distribution at `x`: `P(k/2, x/2)`.
///
/// ```
/// // χ²(2) is exponential: F(x) = 1 − e^{−x/2}.
/// let f = sins_ukf::consistency::chi2_cdf(3.0, 2.0);
/// assert!((f - (1.0 - (-1.5f64).exp())).abs() < 1e-14);
/// ```
#[must_use]
pub fn chi2_cdf(x: f64, k: f64) -> f64 {
    gamma_p(0.5 * k, 0.5 * x)
}

/// The `p` quantile of χ²(k), to about 1e-12 relative, by bisection on
/// [`chi2_cdf`] (for the few degrees of freedom of an innovation gate,
/// where [`chi2_quantile`]'s approximation is a few per cent off).
///
/// ```
/// // χ²_{0.9999}(3) = 21.1075 (tables).
/// let q = sins_ukf::consistency::chi2_quantile_exact(0.9999, 3.0);
/// assert!((q - 21.1075).abs() < 1e-3);
/// ```
#[must_use]
pub fn chi2_quantile_exact(p: f64, k: f64) -> f64 {
    if p <= 0.0 {
        return 0.0;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let (mut lo, mut hi) = (0.0, k.max(1.0));
    while chi2_cdf(hi, k) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(mid, k) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}
