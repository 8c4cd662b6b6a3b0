//! The schemes: scaled (Van der Merwe), Julier's symmetric, cubature,
//! the spherical simplex, and a choice among them.

use nalgebra::SVector;

use super::{Shape, SigmaScheme, SigmaSet, scheme_err};
use crate::error::SchemeError;

/// Scaled sigma points (Julier 2002; Van der Merwe 2004), `2n + 1` points:
///
/// ```text
/// λ = α² (n + κ) − n,   γ = √(n + λ)
/// χ₀ = x̂,  χᵢ = x̂ + γ Lᵢ,  χ_{n+i} = x̂ − γ Lᵢ
/// W_m,0 = λ/(n+λ),  W_c,0 = λ/(n+λ) + (1 − α² + β),  W_m,i = W_c,i = 1/(2(n+λ))
/// ```
///
/// Defaults `α = 1, β = 2, κ = 0` (then `λ = 0`, `W_m,0 = 0`, `W_c,0 = 2`,
/// all covariance weights positive). `n + λ ≤ 0` is invalid; `α < 0.1` gives
/// a warning (weights of order `1/α²` cancel badly in double precision).
///
/// ```
/// use sins_ukf::{MerweScaled, SigmaScheme};
/// let set = MerweScaled::default().sigma_set::<16>().unwrap();
/// assert_eq!(set.len(), 33);
/// assert_eq!(set.cov_weights()[0], 2.0);
/// assert_eq!(set.mean_weights()[1], 1.0 / 32.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MerweScaled {
    /// Spread α (> 0).
    pub alpha: f64,
    /// Prior-knowledge parameter β (2 is optimal for Gaussians).
    pub beta: f64,
    /// Secondary scaling κ.
    pub kappa: f64,
}

impl Default for MerweScaled {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 2.0,
            kappa: 0.0,
        }
    }
}

impl SigmaScheme for MerweScaled {
    fn name(&self) -> &'static str {
        "scaled (Van der Merwe)"
    }

    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError> {
        let name = self.name();
        let Self { alpha, beta, kappa } = *self;
        for (v, key) in [(alpha, "alpha"), (beta, "beta"), (kappa, "kappa")] {
            if !v.is_finite() {
                return Err(scheme_err(name, format!("{key} must be finite, got {v}")));
            }
        }
        if alpha <= 0.0 {
            return Err(scheme_err(name, format!("alpha must be > 0, got {alpha}")));
        }
        let n = D as f64;
        let lambda = alpha * alpha * (n + kappa) - n;
        let s = n + lambda;
        if s <= 0.0 {
            return Err(scheme_err(
                name,
                format!(
                    "n + lambda = alpha²(n + kappa) must be > 0, got {s} (n = {D}, alpha = {alpha}, kappa = {kappa})"
                ),
            ));
        }
        let w = 1.0 / (2.0 * s);
        let mut wm = vec![w; 2 * D + 1];
        let mut wc = wm.clone();
        wm[0] = lambda / s;
        wc[0] = lambda / s + (1.0 - alpha * alpha + beta);
        let mut warnings = Vec::new();
        if alpha < 0.1 {
            warnings.push(format!(
                "alpha = {alpha} < 0.1: weights of order 1/alpha² = {:.3e} cancel badly in double precision",
                1.0 / (alpha * alpha)
            ));
        }
        Ok(SigmaSet {
            wm,
            wc,
            shape: Shape::Symmetric {
                gamma: s.sqrt(),
                centre: true,
            },
            warnings,
        })
    }
}

/// Julier and Uhlmann's symmetric set (1997), `2n + 1` points with
/// `γ = √(n + κ)`, `W₀ = κ/(n + κ)`, `Wᵢ = 1/(2(n + κ))`, the same weights
/// for mean and covariance (the scaled set with `α = 1, β = 0`).
/// `κ = 3 − n` matches the Gaussian's fourth moments along each axis (and
/// makes `W₀` negative for `n > 3`). `n + κ ≤ 0` is invalid.
///
/// ```
/// use sins_ukf::{JulierSymmetric, SigmaScheme};
/// let set = JulierSymmetric { kappa: 1.0 }.sigma_set::<2>().unwrap();
/// assert_eq!(set.mean_weights(), &[1.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JulierSymmetric {
    /// κ.
    pub kappa: f64,
}

impl SigmaScheme for JulierSymmetric {
    fn name(&self) -> &'static str {
        "symmetric (Julier)"
    }

    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError> {
        let kappa = self.kappa;
        let s = D as f64 + kappa;
        if !kappa.is_finite() || s <= 0.0 {
            return Err(scheme_err(
                self.name(),
                format!("n + kappa must be finite and > 0, got {s} (n = {D}, kappa = {kappa})"),
            ));
        }
        let mut wm = vec![1.0 / (2.0 * s); 2 * D + 1];
        wm[0] = kappa / s;
        Ok(SigmaSet {
            wc: wm.clone(),
            wm,
            shape: Shape::Symmetric {
                gamma: s.sqrt(),
                centre: true,
            },
            warnings: Vec::new(),
        })
    }
}

/// The spherical-radial cubature rule (Arasaratnam and Haykin 2009): `2n`
/// points `x̂ ± √n Lᵢ`, all weights `1/(2n)` (the scaled set with
/// `α = 1, β = 0, κ = 0` without its zero-weight centre). All weights are
/// positive in any dimension.
///
/// ```
/// use sins_ukf::{Cubature, SigmaScheme};
/// let set = Cubature.sigma_set::<3>().unwrap();
/// assert_eq!(set.len(), 6);
/// assert!(!set.has_centre());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cubature;

impl SigmaScheme for Cubature {
    fn name(&self) -> &'static str {
        "spherical cubature"
    }

    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError> {
        if D == 0 {
            return Err(scheme_err(self.name(), "the dimension must be ≥ 1".into()));
        }
        let w = vec![1.0 / (2.0 * D as f64); 2 * D];
        Ok(SigmaSet {
            wm: w.clone(),
            wc: w,
            shape: Shape::Symmetric {
                gamma: (D as f64).sqrt(),
                centre: false,
            },
            warnings: Vec::new(),
        })
    }
}

/// Julier's spherical simplex set (2003): `n + 2` points, a centre of weight
/// `W₀ ∈ [0, 1)` and `n + 1` points of weight `(1 − W₀)/(n + 1)` on a
/// sphere, built by the usual recursion over the dimension. Mean and
/// covariance weights are equal.
///
/// ```
/// use sins_ukf::{SigmaScheme, SphericalSimplex};
/// let set = SphericalSimplex { w0: 0.5 }.sigma_set::<4>().unwrap();
/// assert_eq!(set.len(), 6);
/// assert_eq!(set.mean_weights()[1], 0.1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalSimplex {
    /// Centre weight `W₀`, in `[0, 1)`.
    pub w0: f64,
}

impl SigmaScheme for SphericalSimplex {
    fn name(&self) -> &'static str {
        "spherical simplex"
    }

    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError> {
        let w0 = self.w0;
        if !(0.0..1.0).contains(&w0) {
            return Err(scheme_err(
                self.name(),
                format!("w0 must be in [0, 1), got {w0}"),
            ));
        }
        if D == 0 {
            return Err(scheme_err(self.name(), "the dimension must be ≥ 1".into()));
        }
        let w1 = (1.0 - w0) / (D as f64 + 1.0);
        // Points 0 … n+1 in dimension n, built coordinate by coordinate.
        let mut u = vec![SVector::<f64, D>::zeros(); D + 2];
        let a = 1.0 / (2.0 * w1).sqrt();
        u[1][0] = -a;
        u[2][0] = a;
        for j in 2..=D {
            let c = 1.0 / ((j * (j + 1)) as f64 * w1).sqrt();
            for ui in u.iter_mut().take(j + 1).skip(1) {
                ui[j - 1] = -c;
            }
            u[j + 1][j - 1] = j as f64 * c;
        }
        let mut wm = vec![w1; D + 2];
        wm[0] = w0;
        Ok(SigmaSet {
            wc: wm.clone(),
            wm,
            shape: Shape::General(u),
            warnings: Vec::new(),
        })
    }
}

/// Any of the schemes above, chosen at run time (e.g. from a configuration
/// file).
///
/// ```
/// use sins_ukf::{Cubature, Scheme, SigmaScheme};
/// let s = Scheme::Cubature(Cubature);
/// assert_eq!(s.sigma_set::<3>().unwrap().len(), 6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scheme {
    /// [`MerweScaled`].
    Merwe(MerweScaled),
    /// [`JulierSymmetric`].
    Julier(JulierSymmetric),
    /// [`Cubature`].
    Cubature(Cubature),
    /// [`SphericalSimplex`].
    Simplex(SphericalSimplex),
}

impl SigmaScheme for Scheme {
    fn name(&self) -> &'static str {
        match self {
            Self::Merwe(s) => s.name(),
            Self::Julier(s) => s.name(),
            Self::Cubature(s) => s.name(),
            Self::Simplex(s) => s.name(),
        }
    }

    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError> {
        match self {
            Self::Merwe(s) => s.sigma_set(),
            Self::Julier(s) => s.sigma_set(),
            Self::Cubature(s) => s.sigma_set(),
            Self::Simplex(s) => s.sigma_set(),
        }
    }
}
