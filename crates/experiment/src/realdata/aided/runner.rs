//! The filter and everything it accumulates while the logs stream by:
//! one step per IMU sample, the GNSS epochs as they come, the constraints.

use nalgebra::{Matrix2, Vector3};
use sins_aided::constraints::{NonHolonomic, Odometer, ZeroRate, ZeroVelocity};
use sins_aided::init::{horizontal_earth_rate, reset_heading};
use sins_aided::odometer::OdometerScale;
use sins_aided::state::idx;
use sins_aided::{GnssPosition, GnssVelocity, GyroMean, InsProcess, InsState, Navigator};
use sins_logs::csv::CsvText;
use sins_logs::gnss::Quality;
use sins_logs::nav::COLUMNS;
use sins_strapdown::mechanization::wgs84::Increment;
use sins_ukf::consistency::chi2_quantile_exact;
use sins_ukf::{Filter, FilterError, Manifold, Measurement, Process, Update};

use super::constraints::{NhcState, StillState, still_state};
use super::inputs::{self, Clock, Epoch, TruthCursor, position_cov, velocity_cov};
use super::output::{Out, STATE_COLUMNS, UPDATE_COLUMNS, nis_of};
use super::report::EpochResult;
use super::sampler::Sampler;
use super::smooth::Smoothing;
use super::{GATE_RECOVERY_S, input};
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings};

/// How the heading was set from the course: time, heading, σ, speed.
pub(super) type YawInfo = Option<(f64, f64, f64, f64)>;
/// An update's NIS, whether it was applied (1, 0; NaN: not made) and its
/// innovation.
pub(super) type UpdateRow = (f64, f64, Vector3<f64>);

/// Where the smoother's nodes are: the rows of `nav.csv` (time, used,
/// node), of `states.csv` (time, node), and the epochs scored (node).
#[derive(Default)]
pub(super) struct Marks {
    pub(super) nav: Vec<(f64, bool, usize)>,
    pub(super) states: Vec<(f64, usize)>,
    pub(super) results: Vec<usize>,
}

/// The standing period of a static alignment without gyrocompassing, whose
/// horizontal Earth rate the gyro biases hold (less that of heading 0)
/// until the course gives its heading.
#[derive(Clone, Copy, Debug)]
pub(super) struct Standing {
    /// Its roll and pitch (vehicle axes) and latitude, rad.
    pub(super) roll: f64,
    pub(super) pitch: f64,
    pub(super) lat: f64,
    /// The vehicle's yaw since then: the sum of the body z increments, rad.
    pub(super) turned: f64,
}

/// The χ² gate's recovery, for the GNSS fixes and for NHC while the filter
/// coasts: when the updates have been rejected for [`GATE_RECOVERY_S`]
/// without one applied in between (for NHC: nor skipped in a turn, and no
/// fix applied for as long), the next is applied without the gate (and
/// counted). A filter that has drifted beyond its own
/// σ inside a long outage would otherwise refuse the constraint that holds
/// it, and drift on: one 60 s outage of `drive_0708` from 265 s ended 407 m
/// off with 146 NHC updates refused, and ends 153 m off with the recovery
/// (test `a_long_outage_keeps_its_nhc`). With the fixes coming in, the
/// filter is where they say, and rejections mean the constraint does not
/// hold (a wrong mount or lever arm, a skid): the gate keeps its word.
/// ZUPT, ZARU and the odometer (no scale-factor state in the filter: a
/// tyre's scale error is what its gate refuses, unless the scale is
/// estimated beside it, `constraints.odometer_scale_sigma_pct`) keep the
/// plain gate.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Recovery {
    /// When the updates began to be rejected.
    since: Option<f64>,
    /// Updates applied without the gate.
    pub(super) count: u64,
}

impl Recovery {
    /// The gate for an update at `t`: `gate`, or none once the updates
    /// have been rejected long enough.
    pub(super) fn gate(&mut self, t: f64, gate: f64) -> f64 {
        match self.since {
            Some(t0) if t - t0 >= GATE_RECOVERY_S => {
                self.count += 1;
                f64::INFINITY
            }
            _ => gate,
        }
    }

    /// Forgets the rejections so far (the run of them is broken).
    pub(super) fn reset(&mut self) {
        self.since = None;
    }

    /// Notes whether the update at `t` was applied.
    pub(super) fn record<const K: usize>(&mut self, t: f64, u: &Update<K>) {
        match u {
            Update::Applied(_) => self.since = None,
            Update::Rejected(_) => {
                self.since.get_or_insert(t);
            }
        }
    }
}
/// The filter and everything it accumulates while the logs stream by.
pub(super) struct Runner<'a, F, const D: usize> {
    pub(super) earth: &'a EarthSettings,
    pub(super) epochs: &'a [Epoch],
    pub(super) nav: Navigator<F, D>,
    pub(super) out: Out,
    pub(super) results: Vec<EpochResult>,
    pub(super) truth: Option<TruthCursor>,
    pub(super) rate_imu: bool,
    pub(super) align_start: bool,
    pub(super) gate: f64,
    pub(super) gate2: f64,
    pub(super) yaw: YawInfo,
    pub(super) yaw_known: bool,
    /// A static alignment without gyrocompassing, until the heading is set.
    pub(super) standing: Option<Standing>,
    pub(super) withheld: u64,
    /// The fixes' gate recovery (its count: epochs applied without the gate).
    pub(super) fix_recovery: Recovery,
    /// When a GNSS position or velocity update was last applied (relative
    /// time; −∞ before the first).
    pub(super) last_fix: f64,
    pub(super) pos_nis: Vec<f64>,
    pub(super) vel_nis: Vec<f64>,
    pub(super) nhc: NhcState,
    pub(super) next: usize,
    pub(super) samples: u64,
    pub(super) used_since_row: bool,
    pub(super) marks: Marks,
    pub(super) still: Option<StillState>,
    /// Fine alignment: zero-velocity updates until this time.
    pub(super) fine_until: f64,
    pub(super) fine: (u64, u64),
    /// Odometer updates (applied, rejected) and their gate (1 dof).
    pub(super) odo: (u64, u64),
    /// The odometer's scale factor, when estimated.
    pub(super) odo_scale: Option<OdometerScale>,
    /// The fix (its time) the scale was last calibrated after.
    pub(super) odo_calibrated_fix: f64,
    /// Odometer readings seen at the odometer's rate.
    pub(super) odo_readings: u64,
    pub(super) gate1: f64,
    /// `aided.gyro_bias = "markov"` after a standing alignment: the gyro
    /// bias's mean is still to be taken ([`Self::settle_gyro_mean`]).
    pub(super) gyro_mean_pending: bool,
    /// When it was taken (relative s) and the mean, rad/s.
    pub(super) gyro_mean: Option<(f64, Vector3<f64>)>,
}

/// The random walk of the odometer's scale factor, per second (its σ grows
/// by 0.6 % in an hour without calibration: tyres warming, pressure).
pub(super) const ODOMETER_SCALE_WALK: f64 = 1e-8;

/// With the odometer's scale estimated, the filter coasts — and the
/// readings are updates rather than calibrations — once no GNSS update has
/// been applied for this long, s (as for NHC's gate recovery). With GNSS
/// at 1 Hz or slower the odometer then only calibrates between the fixes.
pub(super) const ODOMETER_COAST_S: f64 = 1.0;

pub(super) fn fail(e: &FilterError, t: f64) -> LogRunError {
    input(format!("the filter failed at t = {t:.3} s: {e}"))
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
    /// The runner at the start epoch with `nav` holding the filter: no
    /// update made yet, the heading not known, no fine alignment (the
    /// caller sets what its start decided: `rate_imu`, `align_start`,
    /// `fine_until`, `yaw_known`, `next`).
    pub(super) fn new(
        earth: &'a EarthSettings,
        af: &AidedFilter,
        epochs: &'a [Epoch],
        nav: Navigator<F, D>,
        clock: Clock,
        truth: Option<TruthCursor>,
        dt: f64,
    ) -> Self {
        let gate = |dof: f64| chi2_quantile_exact(earth.aiding.gate_probability, dof);
        let odo_scale = earth
            .constraints
            .odometer_scale
            .map(|sigma| OdometerScale::new(sigma, ODOMETER_SCALE_WALK, nav.time()));
        Self {
            earth,
            epochs,
            nav,
            out: Out {
                nav: CsvText::new(&COLUMNS),
                updates: CsvText::new(&UPDATE_COLUMNS),
                states: CsvText::new(&STATE_COLUMNS),
                clock,
            },
            results: Vec::with_capacity(epochs.len()),
            truth,
            rate_imu: false,
            align_start: false,
            fine_until: f64::NEG_INFINITY,
            gate: gate(3.0),
            gate2: gate(2.0),
            yaw: None,
            yaw_known: false,
            standing: None,
            withheld: 0,
            fix_recovery: Recovery::default(),
            last_fix: f64::NEG_INFINITY,
            pos_nis: Vec::new(),
            vel_nis: Vec::new(),
            nhc: NhcState::default(),
            next: 0,
            samples: 0,
            used_since_row: false,
            marks: Marks::default(),
            still: still_state(earth, af, dt),
            fine: (0, 0),
            odo: (0, 0),
            odo_scale,
            odo_calibrated_fix: f64::NEG_INFINITY,
            odo_readings: 0,
            gate1: gate(1.0),
            gyro_mean_pending: false,
            gyro_mean: None,
        }
    }

    /// Takes the Gauss–Markov gyro bias's mean, once: the bias estimate as
    /// the alignment left it — after the heading is known (its reset
    /// takes the heading's Earth rate out of the bias) and the fine
    /// alignment is over — with the filter's variance of it then.
    fn settle_gyro_mean(&mut self, t: f64) {
        if !self.gyro_mean_pending || !self.yaw_known || t <= self.fine_until {
            return;
        }
        let bias = self.nav.state().bg;
        let p = self.nav.covariance();
        let variance = Vector3::from_fn(|k, _| p[(idx::BG + k, idx::BG + k)]);
        self.nav
            .set_gyro_bias_mean(Some(GyroMean { bias, variance }));
        self.gyro_mean = Some((t, bias));
        self.gyro_mean_pending = false;
    }

    /// Epoch `k` with the filter at its time; `first`: the start epoch.
    pub(super) fn epoch(&mut self, k: usize, first: bool) -> Result<bool, LogRunError> {
        let e = self.epochs[k];
        let nan = Vector3::repeat(f64::NAN);
        let (mut pos, mut vel) = ((f64::NAN, f64::NAN, nan), (f64::NAN, f64::NAN, nan));
        let mut used = false;
        if e.outage.is_some() {
            self.withheld += 1;
        } else if first && self.align_start {
            used = true; // the alignment put the filter here
            self.last_fix = e.t;
        } else if e.t <= self.fine_until && !self.yaw_known {
            // Fine alignment with the heading unknown: zero velocity only
            // (the antenna's lever arm would turn the fixes into a heading
            // measurement the linearisation cannot take).
        } else {
            if let Some(st) = &mut self.still
                && e.speed > self.earth.constraints.still.gnss_speed
            {
                st.last_fast = e.t;
            }
            self.heading(k)?;
            (pos, vel, used) = self.gnss(&e)?;
        }
        let clock = self.out.clock;
        self.out.updates.row(&[
            clock.gps(e.t),
            e.t,
            pos.0,
            pos.1,
            vel.0,
            vel.1,
            pos.2.x,
            pos.2.y,
            pos.2.z,
            vel.2.x,
            vel.2.y,
            vel.2.z,
        ]);
        self.record(&e, used)?;
        Ok(used)
    }

    /// The heading from the GNSS course, once the speed allows. The course
    /// is that of the velocity, which refers to a time before the epoch
    /// ([`inputs::velocity_age`]): the vehicle's turn since, at the last
    /// IMU interval's yaw rate, is added.
    pub(super) fn heading(&mut self, k: usize) -> Result<(), LogRunError> {
        let e = self.epochs[k];
        let s = &self.earth.start_mode;
        if self.yaw_known || e.speed < s.yaw_speed_mps {
            return Ok(());
        }
        let sigma = (e.speed_sigma / e.speed).hypot(s.course_sigma);
        let age = inputs::velocity_age(self.earth, self.epochs, k);
        let yaw = e.course + self.nav.last_rate().z * age;
        let (mut x, p, _) =
            reset_heading::<D>(self.nav.state(), &self.nav.covariance(), yaw, sigma);
        if let Some(s) = self.standing.take() {
            // The standing period's heading, taken as 0: the course less the
            // vehicle's yaw since (not `turn`: the GNSS updates of the first
            // metres may have turned the estimate already). The gyro biases
            // started with the Earth rate of heading 0 taken out where that
            // of heading ψ was in the mean rate: the difference of their
            // horizontal parts is bias no longer.
            let psi = yaw - s.turned;
            let h = |yaw: f64| horizontal_earth_rate(s.roll, s.pitch, yaw, s.lat);
            x.bg -= h(psi) - h(0.0);
        }
        self.nav.reset(x, p).map_err(|er| fail(&er, e.t))?;
        self.yaw_known = true;
        self.yaw = Some((e.t, yaw, sigma, e.speed));
        Ok(())
    }

    /// The GNSS updates of an epoch: (NIS, used, innovation) of the position
    /// and of the velocity, and whether either was applied.
    pub(super) fn gnss(&mut self, e: &Epoch) -> Result<(UpdateRow, UpdateRow, bool), LogRunError> {
        let gate = self.fix_recovery.gate(e.t, self.gate);
        let u = self
            .nav
            .position(&e.rec.pos, &position_cov(e, self.earth), gate)
            .map_err(|er| fail(&er, e.t))?;
        self.fix_recovery.record(e.t, &u);
        let mut used = matches!(u, Update::Applied(_));
        let pos = nis_of(&u);
        self.pos_nis.push(pos.0);
        let nan = (f64::NAN, f64::NAN, Vector3::repeat(f64::NAN));
        let vel = match e.rec.vel {
            Some((v, c)) if self.earth.aiding.use_velocity => {
                let cov = velocity_cov(&c, e.rec.quality, self.earth);
                let u = self
                    .nav
                    .velocity(&v, &cov, gate, self.earth.aiding.velocity_latency_s)
                    .map_err(|er| fail(&er, e.t))?;
                used |= matches!(u, Update::Applied(_));
                let r = nis_of(&u);
                self.vel_nis.push(r.0);
                r
            }
            _ => nan,
        };
        if used {
            self.last_fix = e.t;
        }
        Ok((pos, vel, used))
    }

    /// The epoch's rows and its result for the scores.
    pub(super) fn record(&mut self, e: &Epoch, used: bool) -> Result<(), LogRunError> {
        let (ant, pa) = self.nav.antenna();
        let x = *self.nav.state();
        let p = self.nav.covariance();
        let node = self.nav.filter_mut().mark();
        if !self.rate_imu {
            self.out.row(e.t, &x, &p, &ant, used);
        }
        self.out.state(e.t, &x, &p);
        if let Some(n) = node {
            if !self.rate_imu {
                self.marks.nav.push((e.t, used, n));
            }
            self.marks.states.push((e.t, n));
            self.marks.results.push(n);
        }
        let lever = self.earth.lever_arm;
        let truth = match &mut self.truth {
            Some(tc) => tc
                .at(e.t)?
                .map(|(pos, _, att)| (pos.offset_ned(&(att * lever)), Matrix2::zeros())),
            None => (e.rec.quality == Quality::Fix).then(|| {
                (
                    e.rec.pos,
                    e.rec.pos_cov.fixed_view::<2, 2>(0, 0).into_owned(),
                )
            }),
        };
        self.results.push(EpochResult {
            t: e.t,
            outage: e.outage,
            ant,
            p_h: pa.fixed_view::<2, 2>(0, 0).into_owned(),
            truth,
        });
        Ok(())
    }

    /// The filter over the rest of the IMU log, until the last GNSS epoch; a
    /// stop request (Ctrl-C) is honoured every 4096 samples.
    pub(super) fn drive(&mut self, sampler: &mut Sampler) -> Result<(), LogRunError> {
        let mut since_check = 0u32;
        while self.next < self.epochs.len() {
            let Some(next) = sampler.next() else { break };
            let (_, t, inc, odo) = next?;
            self.interval(inc, t, odo)?;
            since_check += 1;
            if since_check == 4096 {
                since_check = 0;
                if crate::stop::requested() {
                    return Err(LogRunError::Interrupted { t_s: t });
                }
            }
        }
        Ok(())
    }

    /// One IMU interval ending at `t_k`: split at the GNSS epochs inside
    /// it, then the constraints and (`--rate imu`) the row.
    pub(super) fn interval(
        &mut self,
        mut inc: Increment,
        t_k: f64,
        odo: Option<f64>,
    ) -> Result<(), LogRunError> {
        self.samples += 1;
        self.settle_gyro_mean(t_k - inc.dt);
        if let Some(s) = self.standing.as_mut() {
            s.turned += inc.dtheta.z;
        }
        let whole = inc;
        let mut t_now = t_k - inc.dt;
        while self.next < self.epochs.len() && self.epochs[self.next].t <= t_k {
            let te = self.epochs[self.next].t;
            if te > t_now {
                let (a, b) = inc.split((te - t_now) / (t_k - t_now));
                self.nav.propagate(&a).map_err(|e| fail(&e, te))?;
                inc = b;
                t_now = te;
            }
            self.used_since_row |= self.epoch(self.next, false)?;
            self.next += 1;
        }
        if inc.dt > 0.0 {
            self.nav.propagate(&inc).map_err(|e| fail(&e, t_k))?;
        }
        // The whole interval (not the part after a split at an epoch), so that
        // the rates and the yaw rate see all of it.
        self.constraints(&whole, t_k)?;
        if let Some(speed) = odo {
            self.odometer(&whole, t_k, speed)?;
        }
        // After the epochs inside the interval, so that their speed vetoes.
        let still = self.detect(&whole, t_k);
        if t_k <= self.fine_until {
            self.fine_align(&whole, t_k)?;
        } else if let Some(mean_rate) = still {
            self.stand(&whole, t_k, &mean_rate)?;
        }
        if self.rate_imu {
            let (ant, _) = self.nav.antenna();
            let x = *self.nav.state();
            let used = std::mem::take(&mut self.used_since_row);
            self.out.row(t_k, &x, &self.nav.covariance(), &ant, used);
            if let Some(n) = self.nav.filter_mut().mark() {
                self.marks.nav.push((t_k, used, n));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{SMatrix, SVector};
    use sins_ukf::{Innovation, Update};

    use super::super::GATE_RECOVERY_S;
    use super::Recovery;

    fn innovation() -> Innovation<2> {
        Innovation {
            residual: SVector::zeros(),
            covariance: SMatrix::identity(),
            nis: 0.0,
        }
    }

    #[test]
    fn the_gate_lifts_after_a_second_of_rejections_and_only_then() {
        let gate = 18.4;
        let mut r = Recovery::default();
        // Rejections at 10 Hz from t = 0: the gate holds until a second has
        // passed.
        for k in 0..10 {
            let t = f64::from(k) * GATE_RECOVERY_S / 10.0;
            assert_eq!(r.gate(t, gate), gate, "t = {t}");
            r.record(t, &Update::Rejected(innovation()));
        }
        let t = GATE_RECOVERY_S;
        assert_eq!(r.gate(t, gate), f64::INFINITY);
        assert_eq!(r.count, 1);
        // An update applied ends the run of rejections…
        r.record(t, &Update::Applied(innovation()));
        assert_eq!(r.gate(t + 5.0, gate), gate);
        // …and so does a reset (a turn), however long they went on.
        r.record(10.0, &Update::Rejected(innovation()));
        r.reset();
        r.record(12.0, &Update::Rejected(innovation()));
        assert_eq!(r.gate(12.5, gate), gate);
        assert_eq!(r.gate(13.0, gate), f64::INFINITY);
        assert_eq!(r.count, 2);
    }
}
