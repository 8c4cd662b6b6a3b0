//! The run itself: the filter over the IMU stream, the GNSS epochs and the
//! constraints, then the summary.

use std::time::Instant;

use sins_aided::constraints::{NonHolonomic, Odometer, ZeroRate, ZeroVelocity};
use sins_aided::init::StaticAlignment;
use sins_aided::{GnssPosition, GnssVelocity, InsProcess, InsState, Navigator};
use sins_ukf::{Cov, Filter, Manifold, Measurement, Process};

use super::constraints::StillState;
use super::input;
use super::inputs::{self, Clock, Epoch};
use super::motion;
use super::report::{
    AidedRun, AidedSummary, CountSummary, EpochError, EpochResult, GyroMeanSummary,
    OdometerScaleSummary, StartSummary, StillSummary, score,
};
use super::runner::{Runner, Standing};
use super::sampler::{self, Sampler};
use super::smooth::{Forward, Smoothing, smooth_outputs};
use super::start::{self, Heading, Method};
use super::tally::{counts, nis_summary, nis_warning, start_summary};
use crate::realdata::LogRunError;
use crate::scenario::{AidedFilter, EarthSettings, Scenario};

/// The per-epoch errors for plots.
fn epoch_errors(results: &[EpochResult], epochs: &[Epoch]) -> Vec<EpochError> {
    let origin = epochs[0].rec.pos;
    results
        .iter()
        .map(|r| {
            let sym = nalgebra::SymmetricEigen::new(r.p_h);
            EpochError {
                t: r.t,
                outage: r.outage,
                error_ned: r.truth.map(|(tp, _)| tp.ned_to(&r.ant).into()),
                sigma_h: sym.eigenvalues.max().max(0.0).sqrt(),
                truth_ne: r.truth.map(|(tp, _)| {
                    let d = origin.ned_to(&tp);
                    [d.x, d.y]
                }),
            }
        })
        .collect()
}

/// Runs one filter type over the logs (see the module docs).
pub(super) fn run<F, const D: usize>(
    sc: &Scenario,
    earth: &EarthSettings,
    af: &AidedFilter,
    rate_imu: bool,
    make: impl FnOnce(InsState, Cov<D>) -> Result<F, String>,
) -> Result<AidedRun, LogRunError>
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
    let wall = Instant::now();
    let mut warnings = Vec::new();
    let mut inp = inputs::read(earth, &mut warnings)?;
    let (start_idx, method) = start::choose(earth, &mut inp, &mut warnings)?;
    let t_start = inp.epochs[start_idx].t;
    let clock = inp.clock;
    let truth = inp.truth.take();
    let mut sampler = Sampler::new(inp.imu, earth);
    let dt = sampler.dt();
    let span = (inp.imu_first, inp.last_gnss);
    let (pre, (first_inc, first_t, first_odo)) = imu_to_start(
        earth,
        &mut sampler,
        &inp.epochs,
        (start_idx, method),
        (&clock, span),
    )?;
    let (x0, p0, found, static_s, heading) =
        start_state::<D>(earth, af, &inp.epochs, start_idx, &pre, method)?;
    let yaw0 = x0.nav.euler().yaw;
    let filter = make(x0, p0).map_err(|e| input(format!("the filter could not start: {e}")))?;
    let nav = Navigator::<F, D>::new(
        filter,
        earth.mechanization,
        af.noise,
        earth.lever_arm,
        t_start,
        dt,
    );
    let mut r = Runner::new(earth, af, &inp.epochs, nav, clock, truth, dt);
    if earth.start_mode.gyro_bias_markov {
        match method {
            // The turn-on gyro bias the standing period measures.
            Method::Align { .. } => r.gyro_mean_pending = true,
            _ => warnings.push(format!(
                "aided.gyro_bias = \"markov\" needs the turn-on gyro bias of a standing \
                 alignment; the {} start has none, so the bias is held",
                method.name()
            )),
        }
    }
    r.rate_imu = rate_imu;
    configure(&mut r, method, heading, &found, (start_idx, yaw0));
    r.epoch(start_idx, true)?;
    r.interval(first_inc, first_t, first_odo)?;
    r.drive(&mut sampler)?;
    sampler.check_rest()?;
    end_warnings(&r, &sampler, earth, &mut warnings);
    let still = r.still.take().map(|mut st| {
        if let Some(t0) = st.since {
            st.periods.push((t0, r.nav.time()));
        }
        st
    });
    let smoothed = smooth_outputs(&mut r, earth)?;
    let mut start = start_summary(&method, &clock, t_start, static_s, &found, heading, r.yaw);
    start.gyro_bias_mean = r.gyro_mean.map(|(t_s, b)| GyroMeanSummary {
        t_s,
        dps: b.map(f64::to_degrees).into(),
    });
    let done = Done {
        counts: counts(r.nav.counts(), &r, still.as_ref(), start_idx),
        smoother_nodes: r.nav.filter().nodes(),
        still,
        smoothed,
        wall,
        warnings,
    };
    Ok(assemble(sc, af, r, &inp.windows, start, done))
}

/// The IMU log read up to the filter's start (summing the standing period
/// or the in-motion window, see [`sampler::read_to_start`]), and the
/// interval that carries over the start; an error when the log ends first.
/// `span` is the IMU log's first time and the last GNSS epoch's.
fn imu_to_start(
    earth: &EarthSettings,
    sampler: &mut Sampler,
    epochs: &[Epoch],
    (start_idx, method): (usize, Method),
    (clock, (imu_first, last_gnss)): (&Clock, (f64, f64)),
) -> Result<(sampler::ToStart, sampler::Carry), LogRunError> {
    let t_start = epochs[start_idx].t;
    let (from, window) = match method {
        Method::Motion { from } => {
            let w = motion::window(earth, epochs, (start_idx, from));
            (w.0, Some(w))
        }
        _ => (imu_first.max(0.0), None),
    };
    let pre = sampler::read_to_start(sampler, from, window, t_start)?;
    match pre.carry {
        Some(carry) => Ok((pre, carry)),
        None => {
            // Why the start came where it did, when it is not the first epoch's.
            let why = match method {
                Method::Motion { .. } => format!(
                    " (aligned in motion: the first visible GNSS epoch faster than \
                     aided.yaw_speed_mps = {} m/s with another {}–{} s before it)",
                    earth.start_mode.yaw_speed_mps,
                    super::MOTION_WINDOW_S,
                    2.0 * super::MOTION_WINDOW_S
                ),
                Method::Align { static_s, .. } => format!(" (after {static_s:.1} s standing)"),
                Method::Truth(_) => String::new(),
            };
            Err(input(format!(
                "the IMU log ({}) ends at {:.3} s GPS, before the filter could start at {:.3} s \
             GPS{why}: if it does not overlap the GNSS log ({:.3} … {:.3} s GPS) in time, check \
             imu.time_offset_s, log.imu_start_gps_s, log.gps_week",
                inputs::imu_name(earth),
                clock.gps(sampler.prev_t.unwrap_or(imu_first)),
                clock.gps(t_start),
                clock.gps(0.0),
                clock.gps(last_gnss)
            )))
        }
    }
}

/// What a finished run hands to [`assemble`] besides the runner.
struct Done {
    counts: CountSummary,
    smoother_nodes: Option<usize>,
    still: Option<StillState>,
    smoothed: Option<Forward>,
    /// When the run began (`summary.json`'s `wall_s` runs to the scores).
    wall: Instant,
    warnings: Vec<String>,
}

/// The run's outputs: the scores of the forward (and smoothed) solution
/// over the outages `windows`, `summary.json` and the CSV texts.
fn assemble<F, const D: usize>(
    sc: &Scenario,
    af: &AidedFilter,
    r: Runner<'_, F, D>,
    windows: &[(f64, f64)],
    start: StartSummary,
    done: Done,
) -> AidedRun {
    let trajectory = r.truth.is_some();
    let (outages_csv, scores) = score(&r.results, windows, &r.out.clock, trajectory);
    let forward_scores = done
        .smoothed
        .as_ref()
        .and_then(|(_, fw, _)| score(fw, windows, &r.out.clock, trajectory).1);
    let summary = AidedSummary {
        scenario: sc.name().to_owned(),
        filter: af.kind.name().to_owned(),
        states: D,
        imu_samples: r.samples,
        gnss_epochs: r.epochs.len(),
        start,
        counts: done.counts,
        still: done.still.map(|s| StillSummary {
            still_s: s.still_s,
            vetoed_s: s.vetoed_s,
            zaru_sigma_dps: s.zaru_sigma.to_degrees(),
            periods_s: s.periods.iter().map(|(a, b)| [*a, *b]).collect(),
        }),
        odometer_scale: r.odo_scale.map(|s| OdometerScaleSummary {
            scale_pct: 100.0 * s.scale(),
            sigma_pct: 100.0 * s.sigma(),
            calibrations: s.counts().0,
            refused: s.counts().1,
            waited: s.waited(),
        }),
        nis: nis_summary(&r.pos_nis, &r.vel_nis),
        smoothed: done.smoothed.is_some(),
        backward_s: done.smoothed.as_ref().map(|s| s.2),
        smoother_nodes: done.smoother_nodes,
        scores,
        forward_scores,
        wall_s: done.wall.elapsed().as_secs_f64(),
    };
    AidedRun {
        epochs: epoch_errors(&r.results, r.epochs),
        nav: r.out.nav.into_string(),
        forward: done.smoothed.map(|(forward_nav, _, _)| forward_nav),
        outages: outages_csv,
        updates: r.out.updates.into_string(),
        states: r.out.states.into_string(),
        summary,
        gnss_speed: r.epochs.iter().map(|e| (e.t, e.speed)).collect(),
        warnings: done
            .warnings
            .into_iter()
            .chain(nis_warning(&r.pos_nis))
            .collect(),
    }
}

/// How the runner starts: whether the start epoch's fix is the
/// alignment's, the fine alignment's end, whether the heading is known
/// (and, in motion, the start's heading `yaw`), and a standing period's
/// attitude for the heading reset to come.
fn configure<F, const D: usize>(
    r: &mut Runner<'_, F, D>,
    method: Method,
    heading: Option<Heading>,
    found: &StaticAlignment,
    (start_idx, yaw): (usize, f64),
) {
    let e = r.epochs[start_idx];
    r.align_start = matches!(method, Method::Align { .. } | Method::Motion { .. });
    if let Method::Align { fine_until, .. } = method {
        r.fine_until = fine_until;
    }
    r.yaw_known = matches!(method, Method::Truth(_) | Method::Motion { .. })
        || heading.is_some_and(|h| h.compass);
    if let (Method::Motion { .. }, Some(h)) = (method, heading) {
        r.yaw = Some((e.t, yaw, h.sigma, e.speed));
    }
    if matches!(method, Method::Align { .. }) && !r.yaw_known {
        r.standing = Some(Standing {
            roll: found.roll,
            pitch: found.pitch,
            lat: e.rec.pos.lat,
            turned: 0.0,
        });
    }
    r.next = start_idx + 1;
}

/// The filter's first estimate and covariance, what the start found, the
/// standing time and (aligned) how the heading was found.
fn start_state<const D: usize>(
    earth: &EarthSettings,
    af: &AidedFilter,
    epochs: &[Epoch],
    start_idx: usize,
    pre: &sampler::ToStart,
    method: Method,
) -> Result<(InsState, Cov<D>, StaticAlignment, f64, Option<Heading>), LogRunError>
where
    InsState: Manifold<D>,
{
    let e_start = &epochs[start_idx];
    Ok(match method {
        Method::Align { static_s, .. } => {
            if pre.n == 0 {
                return Err(input("no IMU sample inside the standing period"));
            }
            let k = pre.n as f64;
            let (f, w) = (pre.sum_f / k, pre.sum_w / k);
            let (x, p, a, h) = start::align::<D>(earth, af, e_start, &f, &w, static_s)?;
            (x, p, a, static_s, Some(h))
        }
        Method::Motion { from } => {
            if pre.n == 0 || pre.time <= 0.0 {
                let (w0, w1) = motion::window(earth, epochs, (start_idx, from));
                return Err(input(format!(
                    "{}: no IMU sample inside the in-motion alignment's window ({w0:.3} … \
                     {w1:.3} s after the first GNSS epoch): check that the IMU log covers it \
                     (imu.time_offset_s, log.imu_start_gps_s)",
                    inputs::imu_name(earth)
                )));
            }
            let (x, p, a, sigma) =
                motion::align_in_motion::<D>(earth, af, epochs, (start_idx, from), pre)?;
            let heading = Heading {
                compass: false,
                sigma,
            };
            (x, p, a, 0.0, Some(heading))
        }
        Method::Truth(x) => (
            x,
            start::truth_covariance::<D>(af, &x),
            start::reported(&x),
            0.0,
            None,
        ),
    })
}

/// What the run did not do that the user should hear of: epochs after the
/// IMU log, gaps in it, an odometer without its column, a heading never
/// aligned.
fn end_warnings<F, const D: usize>(
    r: &Runner<'_, F, D>,
    sampler: &Sampler,
    earth: &EarthSettings,
    warnings: &mut Vec<String>,
) {
    let dt = sampler.dt();
    if r.next < r.epochs.len() {
        warnings.push(format!(
            "{} GNSS epoch(s) after the end of the IMU log were not navigated",
            r.epochs.len() - r.next
        ));
    }
    if sampler.gaps.0 > 0 {
        warnings.push(format!(
            "{} gap(s) longer than two sample intervals ({dt} s) in the IMU log, {:.3} s in all; \
             the filter predicted across them",
            sampler.gaps.0, sampler.gaps.1
        ));
    }
    if earth.constraints.odometer.is_some() && r.odo_readings == 0 {
        warnings.push(format!(
            "constraints.odometer is on but the IMU log ({}) has no {} column: no odometer update \
             was made",
            inputs::imu_name(earth),
            sins_logs::imu::ODOMETER_COLUMN
        ));
    }
    if !r.yaw_known {
        warnings.push(format!(
            "the heading was never aligned: no visible GNSS epoch faster than aided.yaw_speed_mps \
             = {} m/s",
            earth.start_mode.yaw_speed_mps
        ));
    }
}
