//! One physical noise for every output rate: the sensor simulated at its own
//! (native) rate and read out over intervals of another length.

use nalgebra::Vector3;
use rand::Rng;

use crate::model::{ImuError, ImuModel};
use crate::sim::{DiscreteImu, ImuSample, ImuState};

/// An IMU simulated at its native rate `1/h` and read out over intervals
/// of any other length `dt` (longer or shorter than `h`).
///
/// The native samples are held over their own intervals `[j·h, (j+1)·h)`
/// (sample and hold; sample `j` is the model of [`DiscreteImu`] at `h`,
/// for the truth at the interval's midpoint `(j + ½)·h`). The output of
/// readout interval `k` (`k = 0, 1, …`, covering `[k·dt, (k+1)·dt]`) is the
/// mean of that held signal over the interval:
///
/// ```text
/// z_k = (1/dt) ∫_{k·dt}^{(k+1)·dt} ỹ(t) dt
/// ```
///
/// So `dt` only decides how one native stream is cut: for a given
/// generator the integral of the output over any time both cuttings share,
/// `Σ z_k dt`, is the same for every `dt`. Where `dt` is a multiple `m` of
/// `h`, each output is the mean of `m` native samples and its white noise
/// has the variance `N²/dt` of a sample drawn at `dt` directly; elsewhere
/// a native sample split between two outputs correlates them a little, as
/// a real sensor read out at a rate that is not its own does.
///
/// The generator is drawn from only when a native sample is made, in the
/// order of [`DiscreteImu::measure`]; the number of draws up to time `t`
/// depends on `h`, never on `dt`.
///
/// ```
/// use nalgebra::Vector3;
/// use rand::SeedableRng;
/// use sins_imu::{ImuModel, ResampledImu};
/// let model = ImuModel::ideal();
/// let imu = ResampledImu::new(&model, 819.2, 0.0075).unwrap();
/// let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(1);
/// let mut state = model.realise(&mut rng);
/// let mut readout = imu.start();
/// let f = Vector3::new(20.0, 0.0, -9.80665);
/// let z = imu.measure(&mut readout, &mut state, |_t| (f, Vector3::zeros()), &mut rng);
/// assert!((z.f - f).norm() < 1e-12); // a perfect sensor on constant motion reads it
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ResampledImu {
    native: DiscreteImu,
    h: f64,
    dt: f64,
    /// Two boundaries closer than this are one (round-off of `j·h` against
    /// `k·dt`).
    tol: f64,
}

/// Where one realisation's readout is: the next interval and the native
/// sample held now. The default is the start, `t = 0`
/// ([`ResampledImu::start`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Readout {
    /// The next readout interval.
    k: u64,
    /// The native interval the readout has reached.
    j: u64,
    /// Native sample `j`, once drawn.
    held: Option<ImuSample>,
}

impl ResampledImu {
    /// The model simulated at `native_rate_hz` and read out every `dt`
    /// seconds (both finite and `> 0`).
    pub fn new(model: &ImuModel, native_rate_hz: f64, dt: f64) -> Result<Self, ImuError> {
        if !(native_rate_hz.is_finite() && native_rate_hz > 0.0) {
            return Err(ImuError::Invalid {
                parameter: "native_rate_hz".to_owned(),
                constraint: "must be finite and > 0",
                value: native_rate_hz,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ImuError::Invalid {
                parameter: "dt".to_owned(),
                constraint: "must be finite and > 0",
                value: dt,
            });
        }
        let h = 1.0 / native_rate_hz;
        Ok(Self {
            native: DiscreteImu::new(model, h)?,
            h,
            dt,
            tol: 1e-9 * h.min(dt),
        })
    }

    /// The native sample interval `h`, s.
    #[must_use]
    pub fn native_dt(&self) -> f64 {
        self.h
    }

    /// The readout interval `dt`, s.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// A realisation's readout at `t = 0`.
    #[must_use]
    pub fn start(&self) -> Readout {
        Readout {
            k: 0,
            j: 0,
            held: None,
        }
    }

    /// The mean output over the next readout interval, drawing the native
    /// samples it needs. `truth(t)` gives the true specific force and body
    /// rate at time `t` (it is asked at the midpoint of every native
    /// interval, once, when its sample is drawn).
    pub fn measure<R, T>(
        &self,
        readout: &mut Readout,
        state: &mut ImuState,
        mut truth: T,
        rng: &mut R,
    ) -> ImuSample
    where
        R: Rng + ?Sized,
        T: FnMut(f64) -> (Vector3<f64>, Vector3<f64>),
    {
        let mut cur = readout.k as f64 * self.dt;
        let end = (readout.k + 1) as f64 * self.dt;
        readout.k += 1;
        let (mut sf, mut sw) = (Vector3::zeros(), Vector3::zeros());
        loop {
            let held = *readout.held.get_or_insert_with(|| {
                let (f, w) = truth((readout.j as f64 + 0.5) * self.h);
                self.native.measure(state, &f, &w, rng)
            });
            let native_end = (readout.j + 1) as f64 * self.h;
            let stop = native_end > end - self.tol;
            let to = if stop { end } else { native_end };
            sf += held.f * (to - cur);
            sw += held.w * (to - cur);
            cur = to;
            if native_end <= end + self.tol {
                // This native interval is used up.
                readout.j += 1;
                readout.held = None;
            }
            if stop {
                break;
            }
        }
        ImuSample {
            f: sf / self.dt,
            w: sw / self.dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TriadModel;
    use crate::units::Triad;
    use rand::SeedableRng;
    use rand_chacha::ChaCha12Rng;

    fn noisy() -> ImuModel {
        ImuModel::new(
            TriadModel::builder(Triad::Accel)
                .noise_density(Vector3::new(1e-3, 2e-3, 3e-3))
                .build()
                .unwrap(),
            TriadModel::builder(Triad::Gyro)
                .noise_density(Vector3::repeat(1e-4))
                .build()
                .unwrap(),
        )
        .unwrap()
    }

    fn stream(model: &ImuModel, rate: f64, dt: f64, n: usize, seed: u64) -> Vec<ImuSample> {
        let imu = ResampledImu::new(model, rate, dt).unwrap();
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let mut state = model.realise(&mut rng);
        let mut r = imu.start();
        let f = Vector3::new(20.0, 0.0, -9.80665);
        let w = Vector3::new(0.01, 0.0, 0.0);
        (0..n)
            .map(|_| imu.measure(&mut r, &mut state, |_| (f, w), &mut rng))
            .collect()
    }

    /// Where dt = m·h, an output is the mean of m native samples drawn in
    /// order from the same generator.
    #[test]
    fn aligned_readout_is_the_mean_of_native_samples() {
        let model = noisy();
        let (rate, m) = (1000.0, 5);
        let out = stream(&model, rate, m as f64 / rate, 40, 3);
        let native = DiscreteImu::new(&model, 1.0 / rate).unwrap();
        let mut rng = ChaCha12Rng::seed_from_u64(3);
        let mut state = model.realise(&mut rng);
        let f = Vector3::new(20.0, 0.0, -9.80665);
        let w = Vector3::new(0.01, 0.0, 0.0);
        for z in &out {
            let mut mean = Vector3::zeros();
            for _ in 0..m {
                mean += native.measure(&mut state, &f, &w, &mut rng).f;
            }
            mean /= m as f64;
            assert!((z.f - mean).norm() < 1e-12, "{} vs {}", z.f, mean);
        }
    }

    /// One physical noise: the integral of the output over a common time is
    /// the same whatever the readout interval (finer or coarser than h, a
    /// multiple of it or not).
    #[test]
    fn the_integral_does_not_depend_on_the_readout_interval() {
        let model = noisy();
        let rate = 819.2;
        // 0.3 s is a whole number of every interval below.
        let total = |dt: f64| {
            let n = (0.3 / dt).round() as usize;
            let z = stream(&model, rate, dt, n, 11);
            z.iter()
                .fold((Vector3::zeros(), Vector3::zeros()), |(a, b), s| {
                    (a + s.f * dt, b + s.w * dt)
                })
        };
        let (f0, w0) = total(0.001);
        for dt in [0.0005, 0.005, 0.0075, 0.01, 0.025, 0.05, 0.1] {
            let (f, w) = total(dt);
            assert!((f - f0).norm() < 1e-12 * f0.norm(), "dt {dt}: {f} vs {f0}");
            assert!((w - w0).norm() < 1e-12 * w0.norm(), "dt {dt}: {w} vs {w0}");
        }
    }

    /// Aligned outputs carry white noise of variance N²/dt: the sample
    /// variance of n = 20 000 outputs per axis, whose relative standard
    /// error is √(2/n) = 1 %, within 5 % (five standard errors).
    #[test]
    fn aligned_noise_has_the_per_step_variance() {
        let model = noisy();
        let dt = 0.004;
        let n = 20_000;
        let out = stream(&model, 1000.0, dt, n, 5);
        let f = Vector3::new(20.0, 0.0, -9.80665);
        for axis in 0..3 {
            let var = out
                .iter()
                .map(|s| (s.f[axis] - f[axis]).powi(2))
                .sum::<f64>()
                / n as f64;
            let want = model.accel().noise_density()[axis].powi(2) / dt;
            assert!(
                (var / want - 1.0).abs() < 0.05,
                "axis {axis}: {var} vs {want}"
            );
        }
    }

    /// The truth is asked once per native interval, at its midpoint.
    #[test]
    fn truth_is_sampled_at_native_midpoints() {
        let model = ImuModel::ideal();
        let imu = ResampledImu::new(&model, 100.0, 0.025).unwrap();
        let mut rng = ChaCha12Rng::seed_from_u64(1);
        let mut state = model.realise(&mut rng);
        let mut r = imu.start();
        let mut asked = Vec::new();
        // f(t) = t: the mean over [0, 0.025] of the held midpoints 0.005,
        // 0.015 and half of 0.025 = (0.005 + 0.015 + 0.5 * 0.025) * 0.01 / 0.025.
        let z = imu.measure(
            &mut r,
            &mut state,
            |t| {
                asked.push(t);
                (Vector3::repeat(t), Vector3::zeros())
            },
            &mut rng,
        );
        assert_eq!(asked.len(), 3);
        for (a, b) in asked.iter().zip([0.005, 0.015, 0.025]) {
            assert!((a - b).abs() < 1e-15);
        }
        let want = (0.005 + 0.015 + 0.5 * 0.025) * 0.01 / 0.025;
        assert!((z.f.x - want).abs() < 1e-15, "{} vs {want}", z.f.x);
    }

    #[test]
    fn bad_rates_are_refused() {
        let m = ImuModel::ideal();
        assert!(ResampledImu::new(&m, 0.0, 0.01).is_err());
        assert!(ResampledImu::new(&m, f64::NAN, 0.01).is_err());
        assert!(ResampledImu::new(&m, 100.0, -1.0).is_err());
    }
}
