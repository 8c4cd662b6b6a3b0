//! The Monte Carlo runner (algorithm §7).
//!
//! Realisations are run in fixed **reduction groups** of [`GROUP`]
//! consecutive indices; each group is one [`PaperBatch`](sins_strapdown::paper::PaperBatch) (the batch decides
//! how to run its lanes). Worker threads take groups in index order; a
//! group's statistics are the sums of its realisations' [`Metrics`] in
//! index order, and the groups are summed in group order as they complete,
//! so the numbers are bit-identical for any thread count and memory does
//! not grow with the number of realisations: a worker does not start a
//! group more than `2 × threads` ahead of the next one to be summed, so at
//! most that many groups' sums wait at any time.
//!
//! A realisation whose filter fails is reported (index, step, reason) and
//! left out of every row: when a lane fails, its group is walked again with
//! that lane excluded from the sums (the lanes never mix, so the others
//! repeat their numbers exactly).

pub(crate) mod earth;
mod groups;
pub(crate) mod metrics;
mod result;
pub mod shard;
mod sums;
mod walk;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Instant;

use sins_strapdown::paper::batch::Isa;
use sins_strapdown::paper::initial::InitialError;
use sins_ukf::consistency;

use self::groups::{run_earth_group, run_group};
pub use self::metrics::{Metrics, Observer, Silent, StepRecord, Truth};
pub use self::result::{Consistency, Divergence, FinalPercentiles, MonteCarlo, Row};
use self::sums::Reduction;
pub(crate) use self::sums::{Consumer, FinalHistogram, GroupPlan, GroupSums};
pub use self::walk::realisation_rng;
pub(crate) use self::walk::{Simulated, Sink, Source, walk};
use crate::error::RunError;
use crate::scenario::Scenario;

/// Realisations per reduction group: the statistics are summed in this
/// fixed grouping (in index order within and across groups), so the result
/// is bit-identical for any thread count.
pub const GROUP: u64 = 8;

/// Overrides of the scenario's Monte Carlo settings (command-line flags).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Realisations.
    pub runs: Option<u64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Threads (0: all cores).
    pub threads: Option<u64>,
    /// Instruction set of the structured filter (`None`: the widest this
    /// CPU has). Results do not depend on it.
    pub isa: Option<Isa>,
}

/// The realisations of group `g` of a run of `runs`: `8g … min(8g + 8, runs)`
/// (the last group may be short).
pub(crate) fn group_range(g: u64, runs: u64) -> std::ops::Range<u64> {
    g * GROUP..((g + 1) * GROUP).min(runs)
}

/// Which filter code `run` uses for this scenario on this CPU:
/// `"reference"` or `"fast-<isa>-x<lanes>"` (e.g. `fast-avx512-x8`).
#[must_use]
pub fn implementation(sc: &Scenario, isa: Option<Isa>) -> String {
    match sc.earth() {
        Some(_) => "wgs84-free-inertial".into(),
        None => sc
            .paper_filter(sc.dt(), InitialError::Random, isa)
            .implementation_name(),
    }
}

/// The Monte Carlo settings of a run: realisations, seed and threads
/// after the overrides.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Settings {
    pub(crate) runs: u64,
    pub(crate) seed: u64,
    pub(crate) threads: usize,
}

/// The realisations, seed and threads `sc` runs with under `opts`.
pub(crate) fn settings(sc: &Scenario, opts: RunOptions) -> Result<Settings, RunError> {
    if let Some(f) = sc.earth().and_then(|e| e.filter.as_ref()) {
        return Err(RunError::Filter(format!(
            "the Earth-mode Monte Carlo navigates free inertial only: set filter.kind = \"none\" \
             (got \"{}\"; the aided filters run over logs with `sins navigate`)",
            f.kind.name()
        )));
    }
    let threads = crate::worker_threads(opts.threads.unwrap_or(sc.threads()));
    Ok(Settings {
        runs: opts.runs.unwrap_or(sc.runs()).max(1),
        seed: opts.seed.unwrap_or(sc.seed()),
        threads,
    })
}

/// Rows of the scenario's result table.
pub(crate) fn rows(sc: &Scenario) -> usize {
    (sc.steps() / sc.decimation() + 1) as usize
}

/// Runs the groups of `plan` on up to `set.threads` workers and hands each
/// group's sums to `consume` in plan order; returns the wall time and the
/// threads used. A stop request ends it at the next group with
/// [`RunError::Interrupted`], after every group finished so far was
/// consumed in order.
pub(crate) fn run_groups<'a>(
    sc: &Scenario,
    set: Settings,
    isa: Option<Isa>,
    plan: GroupPlan,
    observer: &dyn Observer,
    consume: &'a mut Consumer<'a>,
) -> Result<(f64, usize), RunError> {
    let Settings {
        runs,
        seed,
        threads,
    } = set;
    let filter = sc.paper_filter(sc.dt(), InitialError::Random, isa);
    let todo = plan.count.saturating_sub(plan.skip);
    let threads = threads.clamp(1, usize::try_from(todo).unwrap_or(usize::MAX).max(1));
    let pool = Pool {
        count: plan.count,
        total_runs: (plan.skip..plan.count)
            .map(|p| group_range(plan.group(p), runs).count() as u64)
            .sum(),
        window: 2 * threads as u64,
        next: AtomicU64::new(plan.skip),
        done: AtomicU64::new(0),
        reduction: Mutex::new(Reduction {
            next: plan.skip,
            pending: BTreeMap::new(),
            plan,
            consume,
        }),
        ready: Condvar::new(),
        first_error: Mutex::new(None),
    };
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                while let Some(p) = pool.claim() {
                    let indices: Vec<u64> = group_range(plan.group(p), runs).collect();
                    let result = match sc.earth() {
                        Some(e) => Ok(run_earth_group(sc, e, seed, &indices, observer)),
                        None => run_group(sc, &filter, seed, &indices, observer),
                    };
                    if let Err(e) = result.and_then(|sums| pool.reduce(p, sums, &indices, observer))
                    {
                        pool.fail(e);
                        break;
                    }
                }
            });
        }
    });
    let wall = start.elapsed().as_secs_f64();
    match pool
        .first_error
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner)
    {
        Some(e) => Err(e),
        None => Ok((wall, threads)),
    }
}

/// What the workers of [`run_groups`] share: the next plan position to
/// take, the reduction in plan order, and the first error.
struct Pool<'a> {
    /// Plan positions: `0..count`.
    count: u64,
    /// Realisations in the positions to run (for progress).
    total_runs: u64,
    /// A worker takes position `p` only while `p` is less than the next
    /// position to reduce plus `window`: at most that many groups' sums
    /// wait at any time, whatever the number of realisations and however
    /// uneven the groups' run times.
    window: u64,
    next: AtomicU64,
    /// Realisations finished.
    done: AtomicU64,
    reduction: Mutex<Reduction<'a>>,
    /// Signalled when a group is reduced or the run fails.
    ready: Condvar,
    first_error: Mutex<Option<RunError>>,
}

impl Pool<'_> {
    /// The next plan position for a worker, waiting while it would run too
    /// far ahead of the reduction; `None` when every position is taken, the
    /// run failed or a stop was requested (which fails it).
    fn claim(&self) -> Option<u64> {
        if crate::stop::requested() {
            self.fail(RunError::Interrupted {
                done: self.done.load(Ordering::Relaxed),
                runs: self.total_runs,
            });
            return None;
        }
        let mut red = self
            .reduction
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        loop {
            let p = self.next.load(Ordering::Relaxed);
            if p >= self.count || p < red.next + self.window {
                self.next.store((p + 1).min(self.count), Ordering::Relaxed);
                return (p < self.count).then_some(p);
            }
            red = self.ready.wait(red).unwrap_or_else(PoisonError::into_inner);
        }
    }

    /// Hands position `p`'s sums to the reduction and reports its
    /// realisations done.
    fn reduce(
        &self,
        p: u64,
        sums: GroupSums,
        indices: &[u64],
        observer: &dyn Observer,
    ) -> Result<(), RunError> {
        self.reduction
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(p, sums)?;
        self.ready.notify_all();
        for &i in indices {
            let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            observer.realisation_done(i, n, self.total_runs);
        }
        Ok(())
    }

    /// Keeps the first error and stops every worker at its next claim.
    fn fail(&self, e: RunError) {
        self.first_error
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get_or_insert(e);
        self.next.store(self.count, Ordering::Relaxed);
        self.ready.notify_all();
    }
}

/// The timing of a finished Monte Carlo (what [`finish`] copies into it).
#[derive(Clone, Debug)]
pub(crate) struct Timing {
    pub(crate) wall_s: f64,
    pub(crate) threads: usize,
    pub(crate) implementation: String,
}

/// The statistics of the summed groups.
pub(crate) fn finish(
    sc: &Scenario,
    set: Settings,
    total: GroupSums,
    timing: Timing,
) -> Result<MonteCarlo, RunError> {
    if total.kept == 0 {
        let (step, reason) = total
            .diverged
            .first()
            .map_or((0, "no realisation was kept".to_owned()), |d| {
                (d.step, d.reason.clone())
            });
        return Err(RunError::AllDiverged {
            runs: set.runs,
            step,
            reason,
        });
    }
    let m = total.kept as f64;
    let rows = total
        .sums
        .iter()
        .enumerate()
        .map(|(i, s)| Row::from_sums((i as u64 * sc.decimation()) as f64 * sc.dt(), s, m))
        .collect();
    Ok(MonteCarlo {
        runs: set.runs,
        seed: set.seed,
        threads: timing.threads,
        steps: sc.steps(),
        rows,
        diverged: total.diverged,
        filter_wall_s: timing.wall_s,
        nees_pos_bounds: consistency::nees_bounds(3, total.kept as usize, 0.95),
        implementation: timing.implementation,
        final_percentiles: FinalPercentiles::of(&total.hist),
    })
}

/// Runs the scenario's Monte Carlo.
pub fn run(
    sc: &Scenario,
    opts: RunOptions,
    observer: &dyn Observer,
) -> Result<MonteCarlo, RunError> {
    let set = settings(sc, opts)?;
    let plan = GroupPlan {
        first: 0,
        stride: 1,
        skip: 0,
        count: set.runs.div_ceil(GROUP),
    };
    let mut total = GroupSums::zero(rows(sc));
    let mut fold = |g: u64, s: GroupSums| {
        s.show_finals(g, set.runs, observer);
        total.absorb(s);
        Ok(())
    };
    let (wall_s, threads) = run_groups(sc, set, opts.isa, plan, observer, &mut fold)?;
    let timing = Timing {
        wall_s,
        threads,
        implementation: implementation(sc, opts.isa),
    };
    finish(sc, set, total, timing)
}
