//! Quaternion attitude for strapdown inertial navigation.
//!
//! This crate adds what a navigation filter needs on top of nalgebra's
//! [`Quaternion`] and [`UnitQuaternion`] (whose algebra — products, inverse,
//! norm, normalisation — is used as it is, not re-implemented):
//!
//! | item | what | paper |
//! |---|---|---|
//! | [`dcm`] | direction cosine matrix `C(q)` evaluated on the components as they are | eq. (4) |
//! | [`rotate`], [`rotate_dcm`] | `x^E = Vect[q ∘ x^b ∘ q⁻¹]` and `x^E = C(q) x^b` | eqs. (2), (3) |
//! | [`omega`], [`kinematics`] | `Ω(ω)` and `dq/dt = ½ q ∘ [0, ω] = ½ Ω(ω) q` | eq. (5), (6) |
//! | [`rk4_step`], [`rk4_step_staged`] | the paper's Runge–Kutta step for constant `ω` | algorithm §4 |
//! | [`exact_step`] | the exact step `q ⊗ exp(ω dt / 2)` for constant `ω` | — |
//! | [`exp_rotation_vector`], [`log_rotation_vector`] | rotation vector ↔ unit quaternion | — |
//! | [`EulerAngles`] | Euler–Krylov angles (yaw, pitch, roll) ↔ quaternion ↔ matrix | — |
//! | [`error_angle`] | attitude error angle `2·atan2(‖vec δ‖, |δ₀|)`, `δ = q̂ ⊗ q⁻¹` | algorithm §1 |
//!
//! # Conventions
//!
//! These are the conventions of the project's algorithm specification (§1);
//! every function here follows them and none can be switched at run time.
//!
//! * **Frames.** The navigation frame `E` is non-rotating and flat, with axes
//!   north–east–down (**NED**). The body frame `b` is forward–right–down
//!   (**FRD**). Units are SI: radians, rad/s, seconds.
//! * **Hamilton algebra, scalar first.** A quaternion is written
//!   `q = [q0, q1, q2, q3]` with `q0` the scalar part and
//!   `i² = j² = k² = ijk = −1`. nalgebra's [`Quaternion::new`] takes its
//!   arguments in the same order (`w, i, j, k`), but **stores** them as
//!   `coords = [i, j, k, w]` (scalar last); use [`from_scalar_first`] and
//!   [`to_scalar_first`] to move between a filter's state vector and a
//!   [`Quaternion`], never `coords` directly.
//! * **`q = Q_b^E` maps body to navigation:** `x^E = C(q) x^b`. A level body
//!   heading north has `q = [1, 0, 0, 0]`.
//! * **Kinematics.** `ω^b` is the rate of `b` relative to `E` in body axes;
//!   `dq/dt = ½ q ∘ [0, ω^b] = ½ Ω(ω) q`, with (acting on scalar-first
//!   4-vectors)
//!
//!   ```text
//!          | 0   −ωx  −ωy  −ωz |
//!   Ω(ω) = | ωx   0    ωz  −ωy |
//!          | ωy  −ωz   0    ωx |
//!          | ωz   ωy  −ωx   0  |
//!   ```
//! * **`C(q)` of a non-unit quaternion.** [`dcm`] evaluates eq. (4) on the
//!   components as they are, so for a quaternion of norm `‖q‖` it returns
//!   `‖q‖²` times the rotation matrix of `q/‖q‖`. This is deliberate: the
//!   paper's filter carries the quaternion as four additive state components
//!   and applies eq. (4) to sigma points that are not exactly unit.
//!   [`rotate`] (eq. 2, with the true inverse) is a pure rotation for any
//!   non-zero `q`.
//! * **Euler–Krylov angles** are yaw `ψ`, pitch `θ`, roll `φ`: starting from
//!   the navigation axes, turn by yaw about the down axis, then by pitch about
//!   the new right axis, then by roll about the new forward axis. In matrix
//!   form `C(q) = R_z(ψ) R_y(θ) R_x(φ)`. Yaw and roll lie in `(−π, π]`,
//!   pitch in `[−π/2, π/2]`.
//! * **Attitude error.** Between an estimate `q̂` and the truth `q`:
//!   `δ = q̂ ⊗ q⁻¹`, angle `2·atan2(‖vec δ‖, |δ₀|)` in `[0, π]`, which keeps
//!   full precision near zero where `2·acos(δ₀)` loses about 1e-8 rad.
//!
//! # Integrating the kinematics over one step
//!
//! With `ω` held constant over a step `dt`, `dq/dt = ½ Ω(ω) q` is linear with
//! constant coefficients. Write `A = ½ Ω(ω) dt` and `θ = ‖ω‖ dt / 2`.
//! Because `Ω(ω)² = −‖ω‖² I`, `A² = −θ² I`, and
//!
//! * the classic four-stage Runge–Kutta step the paper uses collapses to the
//!   polynomial `(I + A + A²/2 + A³/6 + A⁴/24) q = (1 − θ²/2 + θ⁴/24) q +
//!   (1 − θ²/6) A q` ([`rk4_step`]; [`rk4_step_staged`] performs the four
//!   stages literally and agrees to round-off);
//! * the exact solution is `exp(A) q = cos θ · q + (sin θ / θ) A q =
//!   q ⊗ [cos θ, sin θ · ω/‖ω‖]` ([`exact_step`]).
//!
//! The two agree up to a local error of order `θ⁵` (the first omitted Taylor
//! term, `A⁵/120`). Neither normalises its result; the RK4 step changes the
//! norm by a factor `1 + O(θ⁶)`.
//!
//! ```
//! use nalgebra::{Quaternion, Vector3};
//! use sins_attitude::{dcm, exact_step, rk4_step};
//!
//! // A quarter turn about the down axis at 1 rad/s, in 1000 steps.
//! let w = Vector3::new(0.0, 0.0, 1.0);
//! let dt = std::f64::consts::FRAC_PI_2 / 1000.0;
//! let (mut q_rk4, mut q_exact) = (Quaternion::identity(), Quaternion::identity());
//! for _ in 0..1000 {
//!     q_rk4 = rk4_step(&q_rk4, &w, dt);
//!     q_exact = exact_step(&q_exact, &w, dt);
//! }
//! // Body forward now points east.
//! let forward = dcm(&q_exact) * Vector3::x();
//! assert!((forward - Vector3::y()).norm() < 1e-12);
//! assert!((q_rk4 - q_exact).norm() < 1e-12);
//! ```
//!
//! # One kernel for `f64` and for SIMD lanes
//!
//! Eq. (4), `Ω(ω) q` and the closed-form RK4 increment are written once, in
//! [`real`], over the small arithmetic trait [`Real`] on scalar-first arrays.
//! [`dcm`], [`kinematics`] and [`rk4_step`] are thin nalgebra wrappers over
//! them (generic over `Real`), and the SIMD batch filter of `sins-strapdown`,
//! whose lanes implement [`Real`], calls the same kernels: one home per
//! equation. The rest of this crate is `f64`-oriented (`RealField`).

mod angles;
mod kinematics;
pub mod real;
mod step;

pub use angles::{
    EulerAngles, error_angle, error_angle_to_inverse, exp_rotation_vector, log_rotation_vector,
    wrap_deg,
};
pub use kinematics::{
    dcm, from_scalar_first, kinematics, omega, rotate, rotate_dcm, to_scalar_first,
};
pub use real::Real;
pub use step::{exact_step, rk4_step, rk4_step_staged};

pub use nalgebra::{Quaternion, UnitQuaternion};

/// The linear-algebra crate this crate's API is written in (its vectors,
/// matrices and quaternions), re-exported so that a user's version matches.
pub use nalgebra;
