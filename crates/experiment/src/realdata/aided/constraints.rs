//! The motion constraints while the logs stream by: the stationarity
//! detector with its zero-velocity and zero-rate updates, the fine
//! alignment's zero-velocity updates, the odometer and the non-holonomic
//! constraint, each at its rate.

use nalgebra::Vector3;
use sins_aided::constraints::{NonHolonomic, Odometer, ZeroRate, ZeroVelocity};
use sins_aided::detect::StillDetector;
use sins_aided::{GnssPosition, GnssVelocity, InsProcess, InsState};
use sins_strapdown::mechanization::wgs84::Increment;
use sins_ukf::{Filter, Manifold, Measurement, Process, Update};

use super::GATE_RECOVERY_S;
use super::runner::{ODOMETER_COAST_S, Recovery, Runner, fail};
use super::smooth::Smoothing;
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings};

/// The stationarity detector and the zero-velocity and zero-rate updates.
pub(super) struct StillState {
    pub(super) detector: StillDetector,
    /// The last visible GNSS epoch faster than the detector allows.
    pub(super) last_fast: f64,
    /// Samples since the last zero-rate update.
    pub(super) since_zaru: usize,
    /// The zero-rate update's σ, rad/s.
    pub(super) zaru_sigma: f64,
    /// Whether the detector fired at the last sample, and since when.
    pub(super) since: Option<f64>,
    pub(super) periods: Vec<(f64, f64)>,
    pub(super) still_s: f64,
    pub(super) vetoed_s: f64,
    pub(super) zupt: (u64, u64),
    pub(super) zaru: (u64, u64),
}
/// NHC's bookkeeping.
#[derive(Default)]
pub(super) struct NhcState {
    /// Yaw angle and time since the last update.
    pub(super) yaw: (f64, f64),
    pub(super) used: u64,
    pub(super) rejected: u64,
    pub(super) skipped: u64,
    pub(super) recovery: Recovery,
}

impl<'a, F, const D: usize> Runner<'a, F, D>
where
    InsState: Manifold<D>,
    F: Filter<InsState, D> + Smoothing<D>,
    for<'b> InsProcess<'b>: Process<InsState, D>,
    GnssPosition: Measurement<InsState, D, 3>,
    GnssVelocity: Measurement<InsState, D, 3>,
    NonHolonomic: Measurement<InsState, D, 2>,
    ZeroVelocity: Measurement<InsState, D, 3>,
    ZeroRate: Measurement<InsState, D, 3>,
    Odometer: Measurement<InsState, D, 1>,
{
    /// The detector on the interval ending at `t_k`: the window's mean rate
    /// when it says the vehicle stands and no GNSS epoch vetoes it.
    pub(super) fn detect(&mut self, inc: &Increment, t_k: f64) -> Option<Vector3<f64>> {
        let window = self.earth.constraints.still.window_s;
        let st = self.still.as_mut()?;
        if inc.dt <= 0.0 {
            return None;
        }
        let s = st.detector.push(&(inc.dv / inc.dt), &(inc.dtheta / inc.dt));
        let vetoed = s.still && t_k - st.last_fast <= window;
        let fired = s.still && !vetoed;
        if vetoed {
            st.vetoed_s += inc.dt;
        }
        match (fired, st.since) {
            (true, None) => st.since = Some(t_k - inc.dt),
            (false, Some(t0)) => {
                st.periods.push((t0, t_k - inc.dt));
                st.since = None;
            }
            _ => {}
        }
        if fired {
            st.still_s += inc.dt;
            Some(s.mean_rate)
        } else {
            st.since_zaru = st.detector.window();
            None
        }
    }

    /// Fine alignment: zero velocity at the ZUPT rate (its σ) while the
    /// GNSS said the vehicle stands, whatever the detector says.
    pub(super) fn fine_align(&mut self, inc: &Increment, t_k: f64) -> Result<(), LogRunError> {
        let c = &self.earth.constraints;
        let (rate, sigma) = c.fine_zupt;
        if (t_k * rate).floor() <= ((t_k - inc.dt) * rate).floor() {
            return Ok(());
        }
        let u = self
            .nav
            .constrain(&ZeroVelocity { sigma }, self.gate)
            .map_err(|e| fail(&e, t_k))?;
        count(&mut self.fine, &u);
        Ok(())
    }

    /// ZUPT at its rate and ZARU once per window while the vehicle stands.
    pub(super) fn stand(
        &mut self,
        inc: &Increment,
        t_k: f64,
        mean_rate: &Vector3<f64>,
    ) -> Result<(), LogRunError> {
        let c = &self.earth.constraints;
        let Some(st) = self.still.as_mut() else {
            return Ok(());
        };
        let zupt = c
            .zupt
            .filter(|(rate, _)| (t_k * rate).floor() > ((t_k - inc.dt) * rate).floor());
        st.since_zaru += 1;
        let zaru = c.zaru.is_some() && st.since_zaru >= st.detector.window();
        if zaru {
            st.since_zaru = 0;
        }
        let zaru_sigma = st.zaru_sigma;
        if let Some((_, sigma)) = zupt {
            let u = self
                .nav
                .constrain(&ZeroVelocity { sigma }, self.gate)
                .map_err(|e| fail(&e, t_k))?;
            let st = self.still.as_mut().expect("checked above");
            count(&mut st.zupt, &u);
        }
        if zaru {
            let m = ZeroRate {
                raw_rate: *mean_rate,
                sigma: zaru_sigma,
            };
            let u = self
                .nav
                .constrain(&m, self.gate)
                .map_err(|e| fail(&e, t_k))?;
            let st = self.still.as_mut().expect("checked above");
            count(&mut st.zaru, &u);
        }
        Ok(())
    }

    /// The odometer's forward speed at its rate.
    pub(super) fn odometer(
        &mut self,
        inc: &Increment,
        t_k: f64,
        speed: f64,
    ) -> Result<(), LogRunError> {
        let Some((rate, sigma)) = self.earth.constraints.odometer else {
            return Ok(());
        };
        if !self.yaw_known {
            // With the heading unknown, a speed along the body axis is a
            // heading measurement the linearisation cannot take.
            return Ok(());
        }
        if (t_k * rate).floor() <= ((t_k - inc.dt) * rate).floor() {
            return Ok(());
        }
        let mut m = Odometer {
            lever: self.earth.constraints.odometer_lever,
            raw_rate: self.nav.last_rate(),
            speed,
            sigma,
        };
        self.odo_readings += 1;
        if let Some(scale) = &mut self.odo_scale {
            if t_k - self.last_fix < ODOMETER_COAST_S {
                // Fixes coming in: the first reading after each GNSS update
                // calibrates the scale against the filter's forward speed
                // of the point; no reading is also an update (used once).
                if self.last_fix > self.odo_calibrated_fix {
                    self.odo_calibrated_fix = self.last_fix;
                    let x = self.nav.state();
                    let probe = Odometer { speed: 0.0, ..m };
                    let u = Measurement::<InsState, D, 1>::predict(&probe, x)[0];
                    let var_u = Measurement::<InsState, D, 1>::jacobian(&probe, x)
                        .map_or(0.0, |h| (h * self.nav.covariance() * h.transpose())[(0, 0)]);
                    scale.observe(t_k, speed, sigma, u, var_u, self.gate1);
                }
                return Ok(());
            }
            match scale.corrected(t_k, speed, sigma) {
                Some(c) => (m.speed, m.sigma) = c,
                None => return Ok(()),
            }
        }
        let u = self
            .nav
            .constrain(&m, self.gate1)
            .map_err(|e| fail(&e, t_k))?;
        count(&mut self.odo, &u);
        Ok(())
    }

    /// NHC at its rate, not while turning.
    pub(super) fn constraints(&mut self, inc: &Increment, t_k: f64) -> Result<(), LogRunError> {
        let Some(c) = &self.earth.constraints.nhc else {
            return Ok(());
        };
        if !self.yaw_known {
            // As for the odometer: not before the heading is known.
            return Ok(());
        }
        self.nhc.yaw.0 += inc.dtheta.z;
        self.nhc.yaw.1 += inc.dt;
        if (t_k * c.rate_hz).floor() <= ((t_k - inc.dt) * c.rate_hz).floor() {
            return Ok(());
        }
        let yaw_rate = self.nhc.yaw.0 / self.nhc.yaw.1.max(1e-9);
        self.nhc.yaw = (0.0, 0.0);
        if yaw_rate.abs() > c.max_yaw_rate {
            self.nhc.skipped += 1;
            self.nhc.recovery.reset();
            return Ok(());
        }
        let m = NonHolonomic {
            lever: c.lever,
            raw_rate: self.nav.last_rate(),
            sigma: c.sigma,
        };
        let gate = if t_k - self.last_fix >= GATE_RECOVERY_S {
            self.nhc.recovery.gate(t_k, self.gate2)
        } else {
            self.gate2
        };
        let u = self.nav.constrain(&m, gate).map_err(|e| fail(&e, t_k))?;
        self.nhc.recovery.record(t_k, &u);
        match u {
            Update::Applied(_) => self.nhc.used += 1,
            Update::Rejected(_) => self.nhc.rejected += 1,
        }
        Ok(())
    }
}

/// The detector's state when ZUPT or ZARU is on.
pub(super) fn still_state(earth: &EarthSettings, af: &AidedFilter, dt: f64) -> Option<StillState> {
    let c = &earth.constraints;
    if c.zupt.is_none() && c.zaru.is_none() {
        return None;
    }
    let n = ((c.still.window_s / dt).round() as usize).max(2);
    let zaru_sigma = match c.zaru {
        Some(s) if s > 0.0 => s,
        _ => af.noise.gyro.density.max() / (n as f64 * dt).sqrt(),
    };
    Some(StillState {
        detector: StillDetector::new(n, c.still.accel_sigma, c.still.gyro_rms),
        last_fast: f64::NEG_INFINITY,
        since_zaru: n,
        zaru_sigma,
        since: None,
        periods: Vec::new(),
        still_s: 0.0,
        vetoed_s: 0.0,
        zupt: (0, 0),
        zaru: (0, 0),
    })
}
/// Counts an update as (applied, rejected).
pub(super) fn count<const K: usize>(c: &mut (u64, u64), u: &Update<K>) {
    match u {
        Update::Applied(_) => c.0 += 1,
        Update::Rejected(_) => c.1 += 1,
    }
}
