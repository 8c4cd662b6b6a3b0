//! The IMU error model of the paper's eq. (7) and its extensions, datasheet
//! presets, and the Allan deviation.
//!
//! # The model (eq. 7; `docs/algorithm.md` §3)
//!
//! Per realisation and per axis, for the true specific force `f` (m/s²) and
//! body rate `ω` (rad/s) at a sample time:
//!
//! ```text
//! ỹ_a = (1 + s_a) f + b_a + n_a
//! ỹ_ω = (1 + s_ω) ω + b_ω + n_ω          (eq. 7; axis non-orthogonality neglected)
//! ```
//!
//! * `s` — scale-factor error: a fixed value plus a turn-on value drawn once
//!   per realisation from `N(0, σ_s²)`;
//! * `b` — bias: a fixed value plus a turn-on value drawn once per
//!   realisation from `N(0, σ_b²)`, plus, optionally, an in-run first-order
//!   Gauss–Markov process (steady-state σ, correlation time τ; started from
//!   its stationary distribution) and a random walk (coefficient `K`,
//!   started at zero);
//! * `n` — white Gaussian noise, independent per sample and axis, with
//!   discrete standard deviation `σ_d = N / √dt` for a noise density `N`
//!   (units/√Hz). With this convention the Allan deviation of the simulated
//!   noise at τ = 1 s equals `N`;
//! * optionally the output saturates at `±range`, then is quantised to the
//!   nearest multiple of the LSB.
//!
//! # Increments
//!
//! Navigation-grade and most MEMS IMUs output **increments** over each
//! interval, `Δθ = ∫ ω dt` and `Δv = ∫ f dt`, not rates
//! ([`DiscreteImu::measure_increments`]). The same model integrated over the
//! interval `dt` gives
//!
//! ```text
//! Δṽ = (1 + s_a) Δv + b_a dt + n_Δv,   Δθ̃ = (1 + s_ω) Δθ + b_ω dt + n_Δθ,   var(n) = N² dt
//! ```
//!
//! (velocity and angle random walk), drawn from the same normals in the
//! same order as the rate output, so that a realisation's increments are its
//! rate samples times `dt`. The increment saturates at `±range · dt`, and
//! its running sum is quantised to `LSB · dt` with the residual carried to
//! the next interval (an integrating sensor does not lose what it has not
//! yet put out).
//!
//! # One noise for every rate
//!
//! [`ResampledImu`] simulates the sensor at its native rate `1/h` and reads
//! it out over intervals of any length `dt`: each output is the mean of the
//! held native samples over its interval, so that runs at different `dt`
//! with the same generator see the same physical noise (the integral of the
//! output over a common time is identical), instead of a fresh draw of
//! variance `N²/dt` per output.
//!
//! The paper's "ideal" sensor is noise only ([`ErrorTerms::NOISE_ONLY`]); its
//! "real" sensor adds bias and scale factor ([`ErrorTerms::PAPER_REAL`]).
//!
//! # Parameters, realisations and randomness
//!
//! * [`TriadModel`] and [`ImuModel`] hold validated, immutable parameters in
//!   SI units; constructors return `Result` and the error names the
//!   parameter and the constraint it breaks.
//! * A realisation's state — drawn scale factors and biases, Gauss–Markov and
//!   random-walk values, saturation counts — is an [`ImuState`], made by
//!   [`ImuModel::realise`] and advanced by [`DiscreteImu::measure`]; the model
//!   itself never changes.
//! * The caller passes the random number generator. Use a seedable generator
//!   with a documented, stable stream (the project uses `rand_chacha`'s
//!   ChaCha12), never an entropy source; the draw order is documented on
//!   each function, so a realisation is reproducible from its seed. Normal
//!   deviates come from `rand_distr`'s `StandardNormal` (pinned version).
//!
//! # Datasheets
//!
//! [`SensorSpec`] is the raw description of a sensor as written in a file:
//! figures keyed `<figure>_<unit>` in datasheet units, converted to SI in one
//! place, [`units`], with `g0 = 9.80665 m/s²`. [`presets`] holds the shipped
//! sensors (`ideal`, `adis16354`, `mpu6050`, `adis16488`), each figure with
//! its source.
//!
//! # Allan deviation
//!
//! [`allan::overlapping_adev`] and [`allan::read_off`] (white noise `N` at
//! τ = 1 s, bias instability `B = min σ/0.664`, random walk `K` at τ = 3 s).
//!
//! ```
//! use nalgebra::Vector3;
//! use rand::SeedableRng;
//! use sins_imu::{DiscreteImu, ErrorTerms, SensorSpec};
//!
//! let spec: SensorSpec = toml::from_str(sins_imu::presets::source("adis16354").unwrap()).unwrap();
//! let model = spec.to_model().unwrap().restricted(ErrorTerms::PAPER_REAL);
//! let imu = DiscreteImu::new(&model, 0.01).unwrap();
//! let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(42);
//! let mut state = model.realise(&mut rng);
//! let sample = imu.measure(&mut state, &Vector3::new(20.0, 0.0, -9.80665), &Vector3::zeros(), &mut rng);
//! // σ_d = 0.26 mg/√Hz / √0.01 s ≈ 0.0255 m/s², on top of a 1 % scale factor.
//! assert!((sample.f.x - 20.0).abs() < 1.0);
//! ```

pub mod allan;
mod model;
pub mod presets;
mod resample;
mod sim;
mod spec;
pub mod units;

pub use model::{ErrorTerms, GaussMarkov, ImuError, ImuModel, TriadModel, TriadModelBuilder};
pub use resample::{Readout, ResampledImu};
pub use sim::{DiscreteImu, DiscreteTriad, ImuIncrement, ImuSample, ImuState, TriadState};
pub use spec::{Figure, SensorSpec, SpecError};

/// The linear-algebra crate this crate's API is written in (its vectors,
/// matrices and quaternions), re-exported so that a user's version matches.
pub use nalgebra;
