//! Rauch–Tung–Striebel smoothing over any filter of this crate: the RTS
//! smoother for the EKF and the unscented RTS smoother (Särkkä 2008) for
//! the sigma-point filters, as one backward pass.
//!
//! [`Rts`] wraps a [`Filter`] and records, while it runs forward, one
//! [`Node`] per instant that matters: every instant with updates (or a
//! reset), and every instant the caller [`mark`](Rts::mark)s (an output
//! row). Between two nodes it multiplies the per-step transitions the
//! filter reports ([`Filter::predict_linearized`]): the EKF's Jacobians,
//! or the sigma-point filters' statistical linearisation `Φ = Cᵀ P⁻¹`
//! (`C` the cross-covariance of the sigma points before and after a step).
//! [`smooth`] then runs backwards, `k = N − 2 … 0`:
//!
//! ```text
//! A_k  = P_k Φ_kᵀ (P⁻_{k+1})⁻¹                         (Φ_k: node k's posterior → node k+1's prior)
//! x^s_k = x_k ⊞ A_k (x^s_{k+1} ⊟ x⁻_{k+1})
//! P^s_k = P_k + A_k (P^s_{k+1} − P⁻_{k+1}) A_kᵀ
//! ```
//!
//! starting from `x^s = x`, `P^s = P` at the last node. Between nodes
//! there are no updates, so the per-step gains multiply into the gain of
//! the product of the transitions: the result equals the smoother run at
//! every step (exactly, for linear models: the test compares it with the
//! textbook RTS smoother to 1e-12), while the memory is one node per
//! update or output instant. With the UKF, `C = P Φᵀ` makes `A_k` the URTS
//! gain `D_k = C_k (P⁻_{k+1})⁻¹`.
//!
//! ```
//! use nalgebra::{Matrix1, Matrix2, Matrix1x2, Vector1, Vector2};
//! use sins_ukf::rts::Rts;
//! use sins_ukf::{Ekf, Filter, Measurement, Process};
//!
//! struct Walk;
//! impl Process<Vector2<f64>, 2> for Walk {
//!     fn propagate(&self, x: &Vector2<f64>, dt: f64) -> Vector2<f64> { Vector2::new(x[0] + x[1] * dt, x[1]) }
//!     fn noise(&self, _: &Vector2<f64>, dt: f64) -> Matrix2<f64> { Matrix2::identity() * (0.01 * dt) }
//!     fn jacobian(&self, _: &Vector2<f64>, dt: f64) -> Option<Matrix2<f64>> { Some(Matrix2::new(1.0, dt, 0.0, 1.0)) }
//! }
//! struct Pos;
//! impl Measurement<Vector2<f64>, 2, 1> for Pos {
//!     fn predict(&self, x: &Vector2<f64>) -> Vector1<f64> { Vector1::new(x[0]) }
//!     fn noise(&self, _: &Vector2<f64>) -> Matrix1<f64> { Matrix1::new(0.1) }
//!     fn linear(&self) -> Option<Matrix1x2<f64>> { Some(Matrix1x2::new(1.0, 0.0)) }
//! }
//! let mut f = Rts::new(Ekf::new(Vector2::zeros(), Matrix2::identity()).unwrap());
//! for z in [0.1, 0.2, 0.35] {
//!     f.predict(&Walk, 0.1).unwrap();
//!     f.update(&Pos, &Vector1::new(z)).unwrap();
//! }
//! let smoothed = f.smooth().unwrap();
//! assert_eq!(smoothed.len(), 4); // the start and the three updates
//! // The last smoothed estimate is the filter's; earlier ones are surer.
//! assert_eq!(smoothed[3].0, *f.state());
//! assert!(smoothed[1].1[(0, 0)] < f.nodes()[1].post_cov[(0, 0)]);
//! ```

use nalgebra::SVector;

use crate::dense::{all_finite, cholesky, symmetrize};
use crate::error::{FilterError, Stage};
use crate::filter::Filter;
use crate::manifold::Manifold;
use crate::model::{Measurement, Process};
use crate::types::{Cov, Update};

/// One instant of the forward pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Node<X, const D: usize> {
    /// The prediction at this instant from the previous node, `x⁻` (for
    /// the first node: the initial estimate).
    pub prior: X,
    /// Its covariance `P⁻`.
    pub prior_cov: Cov<D>,
    /// The transition from the previous node's posterior to this prior
    /// (the product of the steps between; the identity for the first node).
    pub transition: Cov<D>,
    /// The estimate after this instant's updates, `x`.
    pub post: X,
    /// Its covariance `P`.
    pub post_cov: Cov<D>,
}

/// The backward pass over the nodes of a forward pass: the smoothed
/// estimate and covariance at every node (see the module docs). Fails,
/// naming the node, when a predicted covariance is not positive definite
/// or a result is not finite.
pub fn smooth<X: Manifold<D>, const D: usize>(
    nodes: &[Node<X, D>],
) -> Result<Vec<(X, Cov<D>)>, FilterError> {
    let Some(last) = nodes.last() else {
        return Ok(Vec::new());
    };
    let mut out = vec![(last.post.clone(), last.post_cov); nodes.len()];
    for k in (0..nodes.len() - 1).rev() {
        let (node, next) = (&nodes[k], &nodes[k + 1]);
        let step = k as u64;
        let l = cholesky(&next.prior_cov).ok_or(FilterError::NotPositiveDefinite {
            stage: Stage::Smooth,
            step,
            what: "predicted covariance of the next node",
        })?;
        // Aᵀ = (P⁻)⁻¹ Φ P (P⁻ and P symmetric).
        let b = next.transition * node.post_cov;
        let at = l
            .solve_lower_triangular(&b)
            .and_then(|y| l.transpose().solve_upper_triangular(&y))
            .ok_or(FilterError::NotPositiveDefinite {
                stage: Stage::Smooth,
                step,
                what: "predicted covariance of the next node",
            })?;
        let a = at.transpose();
        let (xs_next, ps_next) = &out[k + 1];
        let d: SVector<f64, D> = next.prior.local(xs_next);
        let xs = node.post.retract(&(a * d));
        let mut ps = node.post_cov + a * (ps_next - next.prior_cov) * at;
        symmetrize(&mut ps);
        if !xs.is_finite() || !all_finite(ps.as_slice()) {
            return Err(FilterError::NonFinite {
                stage: Stage::Smooth,
                step,
                what: "smoothed estimate",
            });
        }
        out[k] = (xs, ps);
    }
    Ok(out)
}

/// A filter that records its forward pass for [`smooth`] (see the module
/// docs). It is itself a [`Filter`]: code written against the trait runs
/// it unchanged.
#[derive(Clone, Debug)]
pub struct Rts<F, X, const D: usize> {
    filter: F,
    nodes: Vec<Node<X, D>>,
    /// The product of the transitions since the last node's posterior.
    phi: Cov<D>,
    /// Whether the last node is still at the filter's time (no prediction
    /// since), so that updates belong to it.
    open: bool,
}

impl<F: Filter<X, D>, X: Manifold<D>, const D: usize> Rts<F, X, D> {
    /// Starts recording at the filter's current estimate (the first node).
    pub fn new(filter: F) -> Self {
        let (x, p) = (filter.state().clone(), filter.covariance());
        Self {
            nodes: vec![Node {
                prior: x.clone(),
                prior_cov: p,
                transition: Cov::<D>::identity(),
                post: x,
                post_cov: p,
            }],
            filter,
            phi: Cov::<D>::identity(),
            open: true,
        }
    }

    /// A node at the filter's current time (an output instant), or the one
    /// already there; returns its index in [`nodes`](Self::nodes) and in
    /// the result of [`smooth`](Self::smooth).
    pub fn mark(&mut self) -> usize {
        if !self.open {
            let (x, p) = (self.filter.state().clone(), self.filter.covariance());
            self.nodes.push(Node {
                prior: x.clone(),
                prior_cov: p,
                transition: self.phi,
                post: x,
                post_cov: p,
            });
            self.phi = Cov::<D>::identity();
            self.open = true;
        }
        self.nodes.len() - 1
    }

    fn refresh(&mut self) {
        let (x, p) = (self.filter.state().clone(), self.filter.covariance());
        let last = self.nodes.last_mut().expect("there is always a first node");
        last.post = x;
        last.post_cov = p;
    }

    /// The nodes recorded so far.
    #[must_use]
    pub fn nodes(&self) -> &[Node<X, D>] {
        &self.nodes
    }

    /// The smoothed estimate and covariance at every node.
    pub fn smooth(&self) -> Result<Vec<(X, Cov<D>)>, FilterError> {
        smooth(&self.nodes)
    }

    /// The filter inside.
    #[must_use]
    pub fn inner(&self) -> &F {
        &self.filter
    }
}

impl<F: Filter<X, D>, X: Manifold<D>, const D: usize> Filter<X, D> for Rts<F, X, D> {
    fn predict<P: Process<X, D>>(&mut self, model: &P, dt: f64) -> Result<(), FilterError> {
        self.predict_linearized(model, dt).map(|_| ())
    }

    fn predict_linearized<P: Process<X, D>>(
        &mut self,
        model: &P,
        dt: f64,
    ) -> Result<Cov<D>, FilterError> {
        let phi = self.filter.predict_linearized(model, dt)?;
        self.phi = phi * self.phi;
        self.open = false;
        Ok(phi)
    }

    fn update<M: Measurement<X, D, K>, const K: usize>(
        &mut self,
        model: &M,
        z: &SVector<f64, K>,
    ) -> Result<crate::Innovation<K>, FilterError> {
        self.update_gated(model, z, f64::INFINITY)
            .map(Update::into_innovation)
    }

    fn update_gated<M: Measurement<X, D, K>, const K: usize>(
        &mut self,
        model: &M,
        z: &SVector<f64, K>,
        max_nis: f64,
    ) -> Result<Update<K>, FilterError> {
        self.mark();
        let u = self.filter.update_gated(model, z, max_nis)?;
        if matches!(u, Update::Applied(_)) {
            self.refresh();
        }
        Ok(u)
    }

    fn state(&self) -> &X {
        self.filter.state()
    }

    fn reset(&mut self, x: X, p: Cov<D>) -> Result<(), FilterError> {
        self.mark();
        self.filter.reset(x, p)?;
        self.refresh();
        Ok(())
    }

    fn covariance(&self) -> Cov<D> {
        self.filter.covariance()
    }
}
