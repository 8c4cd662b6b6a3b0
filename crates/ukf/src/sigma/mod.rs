//! Sigma-point schemes and the unscented transform.

use nalgebra::{SMatrix, SVector};

use crate::dense::{cholesky, ger, mirror_lower, syr_lower};

use crate::error::SchemeError;
use crate::manifold::Manifold;

mod schemes;

pub use self::schemes::{Cubature, JulierSymmetric, MerweScaled, Scheme, SphericalSimplex};

/// A rule that places sigma points for a Gaussian `N(x̂, P)` in `D`
/// dimensions: points `χᵢ = retract(x̂, L uᵢ)` with `P = L Lᵀ` (lower
/// Cholesky factor) and weights for the mean (`W_m`) and the covariance
/// (`W_c`).
pub trait SigmaScheme {
    /// The scheme's name, for messages.
    fn name(&self) -> &'static str;

    /// The sigma set for dimension `D`, or an error naming the parameter
    /// that makes it invalid.
    fn sigma_set<const D: usize>(&self) -> Result<SigmaSet<D>, SchemeError>;
}

/// The directions `uᵢ` of a sigma set.
#[derive(Clone, Debug, PartialEq)]
enum Shape<const D: usize> {
    /// `[0 (if centre), +γ e₁ … +γ e_D, −γ e₁ … −γ e_D]`.
    Symmetric { gamma: f64, centre: bool },
    /// Explicit directions.
    General(Vec<SVector<f64, D>>),
}

/// The weights of a symmetric sigma set ([`SigmaSet::symmetric_weights`]):
/// points `x̂` (weights `wm0`, `wc0`; both 0 without a centre point) and
/// `x̂ ± γ Lᵢ` (weight `w` each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetricWeights {
    /// `γ = √(n + λ)`.
    pub gamma: f64,
    /// Mean weight of the centre point.
    pub wm0: f64,
    /// Covariance weight of the centre point.
    pub wc0: f64,
    /// Weight of each of the `2n` other points.
    pub w: f64,
}

/// The sigma points of a scheme for dimension `D`: weights and directions,
/// made once and reused every step.
#[derive(Clone, Debug, PartialEq)]
pub struct SigmaSet<const D: usize> {
    wm: Vec<f64>,
    wc: Vec<f64>,
    shape: Shape<D>,
    warnings: Vec<String>,
}

impl<const D: usize> SigmaSet<D> {
    /// The number of sigma points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.wm.len()
    }

    /// Always `false`: a sigma set has at least two points.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.wm.is_empty()
    }

    /// Mean weights `W_m,i` (they sum to one).
    #[must_use]
    pub fn mean_weights(&self) -> &[f64] {
        &self.wm
    }

    /// Covariance weights `W_c,i`.
    #[must_use]
    pub fn cov_weights(&self) -> &[f64] {
        &self.wc
    }

    /// Diagnostics about the parameters (e.g. `α < 0.1`), empty when fine.
    #[must_use]
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Whether point 0 is the centre (`u₀ = 0`).
    #[must_use]
    pub fn has_centre(&self) -> bool {
        match &self.shape {
            Shape::Symmetric { centre, .. } => *centre,
            Shape::General(u) => u[0] == SVector::<f64, D>::zeros(),
        }
    }

    /// For a symmetric set (points `x̂` and `x̂ ± γ Lᵢ`, `i = 1..D`, all
    /// off-centre points with one weight), its four numbers; `None` for a
    /// set of general directions (the spherical simplex). Structured
    /// filters that exploit the `±` symmetry use them.
    ///
    /// ```
    /// use sins_ukf::{MerweScaled, SigmaScheme};
    /// let w = MerweScaled::default().sigma_set::<4>().unwrap().symmetric_weights().unwrap();
    /// assert_eq!((w.gamma, w.wm0, w.wc0, w.w), (2.0, 0.0, 2.0, 0.125));
    /// ```
    #[must_use]
    pub fn symmetric_weights(&self) -> Option<SymmetricWeights> {
        match &self.shape {
            Shape::Symmetric { gamma, centre } => {
                let c = usize::from(*centre);
                let w = self.wm[c];
                let uniform = self.wm[c..].iter().chain(&self.wc[c..]).all(|&v| v == w);
                uniform.then(|| SymmetricWeights {
                    gamma: *gamma,
                    wm0: if *centre { self.wm[0] } else { 0.0 },
                    wc0: if *centre { self.wc[0] } else { 0.0 },
                    w,
                })
            }
            Shape::General(_) => None,
        }
    }

    /// The tangent offsets `δᵢ = L uᵢ` for a lower-triangular factor `L`,
    /// written into `out` (length [`len`](Self::len)).
    ///
    /// # Panics
    /// If `out` has the wrong length (a programming error, not a data error).
    pub fn offsets(&self, l: &SMatrix<f64, D, D>, out: &mut [SVector<f64, D>]) {
        assert_eq!(out.len(), self.len(), "offset buffer of the wrong length");
        match &self.shape {
            Shape::Symmetric { gamma, centre } => {
                let c = usize::from(*centre);
                if *centre {
                    out[0] = SVector::zeros();
                }
                for i in 0..D {
                    let col = l.column(i) * *gamma;
                    out[c + i] = col;
                    out[c + D + i] = -col;
                }
            }
            Shape::General(u) => {
                for (o, ui) in out.iter_mut().zip(u) {
                    *o = l * ui;
                }
            }
        }
    }

    /// The unscented transform of `g` at `N(x̂, P)`: the weighted mean
    /// `ȳ = Σ W_m,i g(χᵢ)`, covariance `Σ W_c,i (g(χᵢ) − ȳ)(…)ᵀ` and
    /// cross-covariance `Σ W_c,i δᵢ (g(χᵢ) − ȳ)ᵀ`. Returns `None` when `P`
    /// is not positive definite. It allocates its buffers; the UKF's update
    /// runs the same transform ([`SigmaSet::moments`]) in buffers it keeps.
    ///
    /// ```
    /// use nalgebra::{Matrix2, Vector1, Vector2};
    /// use sins_ukf::{MerweScaled, SigmaScheme};
    /// let set = MerweScaled::default().sigma_set::<2>().unwrap();
    /// let p = Matrix2::new(4.0, 1.0, 1.0, 2.0);
    /// // y = x₀² + x₁: mean μ₀² + P₀₀ + μ₁, exact for any symmetric set.
    /// let (mean, _, _) = set
    ///     .transform(&Vector2::new(1.0, 3.0), &p, |x| Vector1::new(x[0] * x[0] + x[1]))
    ///     .unwrap();
    /// assert!((mean[0] - 8.0).abs() < 1e-12);
    /// ```
    #[allow(clippy::type_complexity)]
    pub fn transform<X, const M: usize>(
        &self,
        x: &X,
        p: &SMatrix<f64, D, D>,
        g: impl FnMut(&X) -> SVector<f64, M>,
    ) -> Option<(SVector<f64, M>, SMatrix<f64, M, M>, SMatrix<f64, D, M>)>
    where
        X: Manifold<D>,
    {
        let l = cholesky(p)?;
        let mut offsets = vec![SVector::<f64, D>::zeros(); self.len()];
        let mut values = Vec::new();
        Some(self.moments(x, &l, g, SMatrix::zeros(), &mut offsets, &mut values))
    }

    /// The unscented transform in caller-owned buffers (no allocation once
    /// `values` has grown to `len() · M`), from the lower factor `L` of `P`:
    /// returns `ȳ`, `base + Σ W_c,i eᵢ eᵢᵀ` (`eᵢ = g(χᵢ) − ȳ`; the sums run on
    /// the lower triangle and are mirrored, so a symmetric `base` gives an
    /// exactly symmetric result) and `Σ W_c,i δᵢ eᵢᵀ`.
    ///
    /// # Panics
    /// If `offsets` has the wrong length (a programming error).
    #[allow(clippy::type_complexity)]
    pub fn moments<X, const M: usize>(
        &self,
        x: &X,
        l: &SMatrix<f64, D, D>,
        mut g: impl FnMut(&X) -> SVector<f64, M>,
        base: SMatrix<f64, M, M>,
        offsets: &mut [SVector<f64, D>],
        values: &mut Vec<f64>,
    ) -> (SVector<f64, M>, SMatrix<f64, M, M>, SMatrix<f64, D, M>)
    where
        X: Manifold<D>,
    {
        self.offsets(l, offsets);
        let n = self.len();
        if values.len() < n * M {
            values.resize(n * M, 0.0);
        }
        let mut mean = SVector::<f64, M>::zeros();
        for (i, (d, w)) in offsets.iter().zip(&self.wm).enumerate() {
            let yi = g(&x.retract(d));
            values[i * M..(i + 1) * M].copy_from_slice(yi.as_slice());
            mean += yi * *w;
        }
        let mut cov = base;
        let mut cross = SMatrix::<f64, D, M>::zeros();
        for (i, (d, w)) in offsets.iter().zip(&self.wc).enumerate() {
            let e = SVector::<f64, M>::from_column_slice(&values[i * M..(i + 1) * M]) - mean;
            syr_lower(&mut cov, *w, &e);
            ger(&mut cross, *w, d, &e);
        }
        mirror_lower(&mut cov, &base);
        (mean, cov, cross)
    }
}

fn scheme_err(scheme: &'static str, message: String) -> SchemeError {
    SchemeError { scheme, message }
}
