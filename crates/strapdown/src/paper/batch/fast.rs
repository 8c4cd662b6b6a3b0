//! The structured batch filter: the paper-mode sigma-point filter of algorithm §5 for the 16-
//! and 28-state models, restructured (exactly) and run on several Monte
//! Carlo realisations at once in SIMD lanes.
//!
//! [`FastUkf`] holds `L` independent filters (one per lane). One
//! [`FastUkf::step`] is algorithm §5's predict + update + hygiene for every
//! lane, for the paper integrator ([`Integrator::Paper`](crate::Integrator))
//! and any symmetric sigma set (scaled, Julier, cubature:
//! [`SigmaSet::symmetric_weights`](sins_ukf::SigmaSet::symmetric_weights)). It computes the same thing as
//! [`sins_ukf::Ukf`] with [`StrapdownProcess`] and [`ImuMeasurement`], in a
//! different order; the tests hold it to the reference to 1e-9 relative
//! over 60 s.
//!
//! # What is exploited (all exact in exact arithmetic)
//!
//! - **Structured prediction.** The process model is `f(x) = F x + φ(x)`:
//!   `F` is linear (`r += V dt`), `φ` moves only `V` and `q` (7 rows) and
//!   reads only `q, a, ω` (rows 6..16). So `P⁻ = F P Fᵀ` plus a rank-7
//!   correction built from `φ` at the sigma points, and the sigma columns
//!   `i ≥ 16` of the lower-triangular factor (which do not touch rows
//!   < 16) all give `φ(x̂)`: 33 evaluations for 28 states instead of 57.
//! - **The closed-form RK4 step** of the quaternion (`Ω² = −|ω|² I`).
//! - **Closed-form update.** 16 states: the measurement is linear, the
//!   update is the Kalman update (algorithm §5 allows it). 28 states: the
//!   measurement is bilinear, so its unscented transform has a closed form
//!   in `P⁻`, the Jacobian and a fourth-moment term from the Cholesky
//!   factor's leading 16 columns (see `kernel::update`).
//! - **One triangle** of every symmetric matrix.
//! - **SIMD lanes**: each [`Lanes`] value is `L` realisations' copies of one
//!   number, and the code is compiled three times — plain x86-64 (SSE2),
//!   AVX2 and AVX-512 — with the variant picked at run time
//!   ([`Isa::best`], or the one asked for with [`FastUkf::with_isa`]). No
//!   `target-cpu` flag is needed. `P`, the factor
//!   and the scratch space live in one 64-byte-aligned block, so that no
//!   vector access straddles a cache line. Lanes never mix
//!   and no multiply–add is fused, so every lane computes bit for bit what
//!   `L = 1` computes, on any of the three instruction sets.
//!
//! A lane whose covariance stops being positive definite or whose values
//! stop being finite is flagged in the [`Status`] of that step; the other
//! lanes are not affected (their arithmetic never reads it).

use nalgebra::{Matrix4, Quaternion, SMatrix, SVector, Vector3, Vector4};
use sins_ukf::{FilterError, Process, Stage, SymmetricWeights};

use super::isa::Isa;

use super::kernel;
use super::lanes::Lanes;
use crate::mechanization::NavState;
use crate::paper::layout::{POSITION, QUATERNION, StateSize, VELOCITY};
use crate::paper::measurement::ImuMeasurement;
use crate::paper::process::StrapdownProcess;

/// What went wrong in one step, per lane (`true` = fine).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status<const L: usize> {
    /// `P` was positive definite (predict).
    pub predict_cov: [bool; L],
    /// `P⁻` was positive definite (update, 28 states).
    pub update_cov: [bool; L],
    /// The innovation covariance was positive definite.
    pub innovation_cov: [bool; L],
    /// The updated state and covariance are finite.
    pub finite: [bool; L],
}

impl<const L: usize> Default for Status<L> {
    fn default() -> Self {
        Self {
            predict_cov: [true; L],
            update_cov: [true; L],
            innovation_cov: [true; L],
            finite: [true; L],
        }
    }
}

impl<const L: usize> Status<L> {
    /// The error of lane `j` at filter step `step`, in the words the
    /// reference filter uses, or `None` when the lane is fine.
    #[must_use]
    pub fn error(&self, j: usize, step: u64) -> Option<FilterError> {
        let npd = |stage, what| FilterError::NotPositiveDefinite { stage, step, what };
        if !self.predict_cov[j] {
            Some(npd(Stage::Predict, "state covariance"))
        } else if !self.update_cov[j] {
            Some(npd(Stage::Update, "state covariance"))
        } else if !self.innovation_cov[j] {
            Some(npd(Stage::Update, "innovation covariance"))
        } else if !self.finite[j] {
            Some(FilterError::NonFinite {
                stage: Stage::Update,
                step,
                what: "updated state",
            })
        } else {
            None
        }
    }
}

/// The constants of one step, the same for every lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Params {
    pub(super) dt: f64,
    pub(super) g: [f64; 3],
    /// `Q` diagonal (already times `dt`).
    pub(super) qd: [f64; 28],
    /// `R` diagonal.
    pub(super) rd: [f64; 6],
    pub(super) sigma: SymmetricWeights,
}

/// `L` paper-mode filters of `N` states (16 or 28), one per lane.
#[derive(Clone, Debug)]
pub struct FastUkf<const N: usize, const L: usize> {
    prm: Params,
    isa: Isa,
    steps: u64,
    b: Box<Batch<N, L>>,
}

/// The lanes' estimates and the step's scratch space (allocated once).
///
/// Aligned to 64 bytes with every field an array of `Lanes<L>`, so that with
/// 8 (4) lanes every element sits on a 64- (32-) byte boundary: whole-register
/// loads and stores never straddle cache lines (measured: 20–25 % of the
/// step).
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub(super) struct Batch<const N: usize, const L: usize> {
    pub(super) x: [Lanes<L>; N],
    /// `P`, lower triangle.
    pub(super) p: [[Lanes<L>; N]; N],
    /// Cholesky factor, lower triangle.
    pub(super) l: [[Lanes<L>; N]; N],
    pub(super) inv: [Lanes<L>; N],
    /// `φ(χ⁺ᵢ) − φ(χ⁻ᵢ)`.
    pub(super) d: [[Lanes<L>; 7]; kernel::NL],
    /// `W γ L Dᵀ`, then `F` times it.
    pub(super) m: [[Lanes<L>; 7]; N],
    /// `P_xz`, then `U`.
    pub(super) pxz: [[Lanes<L>; 6]; N],
}

impl<const N: usize, const L: usize> FastUkf<N, L> {
    /// `L` filters for `process` (paper integrator), `meas` and the sigma
    /// set's weights, every lane at `(x0, P0)` (set each lane with
    /// [`FastUkf::set_lane`]), on the widest instruction set of this CPU.
    /// `None` when `N` is not 16 or 28, the integrator is not the paper's, or
    /// the sigma set is not symmetric.
    #[must_use]
    pub fn new(
        process: &StrapdownProcess,
        meas: &ImuMeasurement,
        sigma: Option<SymmetricWeights>,
        dt: f64,
        x0: &SVector<f64, N>,
        p0: &SMatrix<f64, N, N>,
    ) -> Option<Self> {
        if StateSize::from_dim(N).is_none() || process.integrator != crate::Integrator::Paper {
            return None;
        }
        let sigma = sigma?;
        let q = <StrapdownProcess as Process<SVector<f64, N>, N>>::noise(process, x0, dt);
        let mut qd = [0.0; 28];
        for (i, v) in qd.iter_mut().enumerate().take(N) {
            *v = q[(i, i)];
        }
        let mut rd = [0.0; 6];
        for i in 0..3 {
            rd[i] = meas.accel_variance[i];
            rd[3 + i] = meas.gyro_variance[i];
        }
        let z = Lanes::ZERO;
        let b = Box::new(Batch {
            x: [z; N],
            p: [[z; N]; N],
            l: [[z; N]; N],
            inv: [z; N],
            d: [[z; 7]; kernel::NL],
            m: [[z; 7]; N],
            pxz: [[z; 6]; N],
        });
        let mut f = Self {
            prm: Params {
                dt,
                g: [process.gravity.x, process.gravity.y, process.gravity.z],
                qd,
                rd,
                sigma,
            },
            isa: Isa::best(),
            steps: 0,
            b,
        };
        for j in 0..L {
            f.set_lane(j, x0, p0);
        }
        Some(f)
    }

    /// Runs on `isa` from now on (if this CPU has it; else unchanged).
    #[must_use]
    pub fn with_isa(mut self, isa: Isa) -> Self {
        if isa.available() {
            self.isa = isa;
        }
        self
    }

    /// The instruction set in use.
    #[must_use]
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Sets lane `j`'s estimate (the lower triangle of `p` is used).
    pub fn set_lane(&mut self, j: usize, x: &SVector<f64, N>, p: &SMatrix<f64, N, N>) {
        for i in 0..N {
            self.b.x[i].0[j] = x[i];
            for k in 0..=i {
                self.b.p[i][k].0[j] = p[(i, k)];
            }
        }
    }

    /// Lane `j`'s state.
    #[must_use]
    pub fn state(&self, j: usize) -> SVector<f64, N> {
        SVector::from_fn(|i, _| self.b.x[i].0[j])
    }

    /// Lane `j`'s position, velocity and attitude.
    #[must_use]
    pub fn nav_state(&self, j: usize) -> NavState {
        let x = |i: usize| self.b.x[i].0[j];
        let (r, v, q) = (POSITION.start, VELOCITY.start, QUATERNION.start);
        NavState {
            r: Vector3::new(x(r), x(r + 1), x(r + 2)),
            v: Vector3::new(x(v), x(v + 1), x(v + 2)),
            q: Quaternion::new(x(q), x(q + 1), x(q + 2), x(q + 3)),
        }
    }

    /// Lane `j`'s attitude-error variance, rad²
    /// ([`crate::paper::layout::attitude_variance`]).
    #[must_use]
    pub fn attitude_variance(&self, j: usize) -> f64 {
        let q0 = QUATERNION.start;
        let q = Vector4::from_fn(|i, _| self.b.x[q0 + i].0[j]);
        let p = Matrix4::from_fn(|r, c| self.cov(j, q0 + r, q0 + c));
        crate::paper::layout::attitude_variance(&q, &p)
    }

    /// Lane `j`'s covariance (both triangles).
    #[must_use]
    pub fn covariance(&self, j: usize) -> SMatrix<f64, N, N> {
        SMatrix::from_fn(|r, c| self.cov(j, r, c))
    }

    /// Lane `j`'s covariance of its first `K` components (e.g. position
    /// and velocity: `K = 6`), without building the whole matrix.
    #[must_use]
    pub fn leading_covariance<const K: usize>(&self, j: usize) -> SMatrix<f64, K, K> {
        SMatrix::from_fn(|r, c| self.cov(j, r, c))
    }

    fn cov(&self, j: usize, r: usize, c: usize) -> f64 {
        if r >= c {
            self.b.p[r][c].0[j]
        } else {
            self.b.p[c][r].0[j]
        }
    }

    /// Completed steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// One filter step for every lane with its measurement `z[j] = [ỹ_a; ỹ_ω]`.
    pub fn step(&mut self, z: &[[f64; 6]; L]) -> Status<L> {
        let mut zl = [Lanes::ZERO; 6];
        for (j, zj) in z.iter().enumerate() {
            for c in 0..6 {
                zl[c].0[j] = zj[c];
            }
        }
        self.steps += 1;
        let (b, prm) = (&mut *self.b, &self.prm);
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                // SAFETY: `Isa::Avx512` is only ever selected after
                // `is_x86_feature_detected!("avx512f")` said yes
                // (`Isa::best`, `with_isa`).
                #[allow(unsafe_code)]
                unsafe {
                    step_avx512(b, prm, &zl)
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                // SAFETY: as above, for "avx2".
                #[allow(unsafe_code)]
                unsafe {
                    step_avx2(b, prm, &zl)
                }
            }
            _ => step_generic(b, prm, &zl),
        }
    }
}

#[inline(always)]
fn step_inline<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
) -> Status<L> {
    let predict_cov = kernel::predict(b, prm);
    let mut st = kernel::update(b, prm, z);
    st.predict_cov = predict_cov;
    st
}

fn step_generic<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
) -> Status<L> {
    step_inline(b, prm, z)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_avx2<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
) -> Status<L> {
    step_inline(b, prm, z)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn step_avx512<const N: usize, const L: usize>(
    b: &mut Batch<N, L>,
    prm: &Params,
    z: &[Lanes<L>; 6],
) -> Status<L> {
    step_inline(b, prm, z)
}
