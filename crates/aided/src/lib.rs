//! Aided inertial navigation on the rotating Earth.
//!
//! | item | what |
//! |---|---|
//! | [`state`] | the navigation state with the IMU's estimated errors, and the error state (15 or 21 components) as a `sins_ukf::Manifold` whose retraction is the closed-loop feedback |
//! | [`process`] | the IMU as the control input: the mechanization of compensated increments, its linearisation `Φ`, the process noise from the IMU's noise and bias processes |
//! | [`constraints`] | a land vehicle's non-holonomic constraint, an odometer's forward speed, zero velocity, zero angular rate |
//! | [`detect`] | a stationarity detector on the IMU (the specific force's spread and the rate's rms over a window) |
//! | [`gnss`] | GNSS position and velocity at the antenna through the lever arm |
//! | [`init`] | levelling, gyro biases at rest, heading from the GNSS course |
//! | [`navigator`] | a filter with its process, GNSS updates and counts: one call per IMU interval, one per GNSS epoch |
//! | [`odometer`] | an odometer's scale factor, a one-state Kalman filter beside the navigation filter (calibrated against its forward speed while GNSS fixes come in) |
//! | [`outage`] | outage schedules |
//!
//! The filters are those of `sins-ukf` on these models, through its
//! `Filter` trait: the error-state EKF (`Ekf`: `Φ P Φᵀ + Q`, the
//! Jacobians above) and the sigma-point filters (`Ukf`, `SquareRootUkf`:
//! sigma points of the error state retracted onto the full state and
//! propagated through the full nonlinear mechanization — a multiplicative
//! attitude, manifold UKF). After every update the estimated error is fed
//! back into the state (the retraction) and the error mean is zero again.
//!
//! # Conventions
//!
//! Those of KF-GINS (Shin 2001), so that its F, G, Q and H carry over:
//! `δr` (NED, m) and `δv` (m/s) are estimate − truth; the attitude error
//! `ψ` is in the nav frame with `C_b^n(true) = exp([ψ×]) C_b^n(est)`; the
//! IMU error states are truth − estimate (`δb_g`, `δb_a`, and for 21 states
//! `δs_g`, `δs_a`). The raw increments are compensated as
//! `Δθ = (Δθ̃ − b_g Δt) ⊘ (1 + s_g)`, `Δv = (Δṽ − b_a Δt) ⊘ (1 + s_a)`.

pub mod constraints;
pub mod detect;
pub mod gnss;
pub mod init;
pub mod navigator;
pub mod odometer;
pub mod outage;
pub mod process;
pub mod state;

pub use gnss::{GnssPosition, GnssVelocity};
pub use navigator::{Counts, Navigator};
pub use process::{GyroMean, ImuNoise, InsProcess, TriadNoise, initial_covariance};
pub use state::InsState;

/// The linear-algebra crate this crate's API is written in (its vectors,
/// matrices and quaternions), re-exported so that a user's version matches.
pub use nalgebra;
