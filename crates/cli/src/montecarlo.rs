//! `sins run` (whole or as a shard) and `sins merge`; what `sins sweep`
//! (`sweep.rs`) shares with them.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use sins_experiment::{
    MonteCarlo, RunError, RunOptions, Scenario, Shard, ShardOptions, merge_observed, output, run,
    run_shard,
};
use sins_strapdown::paper::batch::Isa;

use crate::common::{Bar, commit, interrupted, interrupted_code, load, put, resolved, stage};

/// `sins run`'s arguments.
pub struct RunArgs {
    pub scenario: PathBuf,
    pub out: PathBuf,
    pub runs: Option<u64>,
    pub seed: Option<u64>,
    pub threads: Option<u64>,
    pub quiet: bool,
    pub isa: Option<Isa>,
    pub fail_inconsistent: bool,
    pub set: Vec<String>,
    pub shard: Option<Shard>,
}

fn bar(quiet: bool, total: u64, name: &str) -> Bar {
    Bar(if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(total);
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} realisations, {elapsed}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(name.to_owned());
        b
    })
}

/// `sins run`.
pub fn run_cmd(a: RunArgs) -> ExitCode {
    let sc = match load(&a.scenario, &a.set) {
        Ok(sc) => sc,
        Err(code) => return code,
    };
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    if let Some(r) = a.runs
        && let Err(msg) = sc.check_runs(r)
    {
        eprintln!("error: --runs {r}: {msg}");
        return ExitCode::from(2);
    }
    let opts = RunOptions {
        runs: a.runs,
        seed: a.seed,
        threads: a.threads,
        isa: a.isa,
    };
    let toml = resolved(&sc, &a.scenario);
    if let Some(shard) = a.shard {
        return shard_cmd(&sc, opts, shard, &toml, &a.out, a.quiet);
    }
    // The result is staged before the run: `finals.csv` is written while
    // it runs (a row per realisation); an unfinished result is never
    // committed.
    let progress = bar(a.quiet, a.runs.unwrap_or(sc.runs()), sc.name());
    let staged = match staged_run(&a.out, Some(progress)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let result = run(&sc, opts, &staged.observer);
    if let Some(b) = &staged.observer.bar {
        b.0.finish_and_clear();
    }
    match result {
        Ok(mc) => report(&sc, &toml, &mc, staged, &a.out, a.fail_inconsistent),
        Err(e @ RunError::Interrupted { .. }) => {
            eprintln!("{e}");
            interrupted(&a.out)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The progress bar (for a run) and `finals.csv` of a run or a merge.
pub(crate) struct Observed {
    bar: Option<Bar>,
    finals: output::FinalsCsv,
}

impl sins_experiment::Observer for Observed {
    fn realisation_done(&self, index: u64, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.realisation_done(index, done, total);
        }
    }
    fn final_error(&self, index: u64, horizontal_m: f64, position_m: f64) {
        self.finals.final_error(index, horizontal_m, position_m);
    }
}

/// A run's result directory, staged, and the observer that writes its
/// `finals.csv` as the realisations finish.
pub(crate) struct StagedRun {
    pub(crate) dir: output::ResultDir,
    pub(crate) observer: Observed,
}

/// Stages the result of a run (or a merge) into `out` and begins its
/// `finals.csv`.
pub(crate) fn staged_run(out: &Path, bar: Option<Bar>) -> Result<StagedRun, ExitCode> {
    let mut dir = stage(out, output::kind::RUN)?;
    let finals = output::FinalsCsv::new(&mut dir).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })?;
    Ok(StagedRun {
        dir,
        observer: Observed { bar, finals },
    })
}

/// `sins run --shard K/N`.
pub(crate) fn shard_cmd(
    sc: &Scenario,
    opts: RunOptions,
    shard: Shard,
    toml: &str,
    out: &Path,
    quiet: bool,
) -> ExitCode {
    let runs = opts.runs.unwrap_or(sc.runs()).max(1);
    let observer = bar(quiet, shard.realisations(runs), sc.name());
    let result = run_shard(
        sc,
        opts,
        shard,
        toml,
        out,
        &observer,
        ShardOptions::default(),
    );
    observer.0.finish_and_clear();
    match result {
        Ok(o) if o.complete() && o.resumed_from == o.groups && o.groups > 0 => {
            println!(
                "{}: shard {shard} in {} was already complete ({} groups): nothing to do",
                sc.name(),
                out.display(),
                o.groups
            );
            ExitCode::SUCCESS
        }
        Ok(o) => {
            println!(
                "{}: shard {shard}: {} of its {} groups ({} realisations){} in {}, {:.3} s; merge \
                 all {} shards with `sins merge DIR… --out OUT`",
                sc.name(),
                o.groups_done,
                o.groups,
                o.realisations,
                if o.resumed_from > 0 {
                    format!(", resumed after {}", o.resumed_from)
                } else {
                    String::new()
                },
                out.display(),
                o.filter_wall_s,
                shard.count
            );
            ExitCode::SUCCESS
        }
        Err(RunError::Interrupted { .. }) => {
            eprintln!(
                "interrupted: the shard's finished groups are kept in {}; the same command \
                 continues it",
                out.display()
            );
            interrupted_code()
        }
        Err(e @ RunError::Shard { .. }) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The end of a Monte Carlo (`run`, or a `merge` of shards): refuses
/// statistics that stop being finite, writes `scenario.toml`, `rms.csv`,
/// `finals.csv`, `summary.json` as one commit, prints the summary and the
/// consistency verdict.
pub(crate) fn write_result(
    sc: &Scenario,
    toml: &str,
    mc: &MonteCarlo,
    staged: StagedRun,
    out: &Path,
) -> Result<(), ExitCode> {
    let StagedRun { mut dir, observer } = staged;
    for d in &mc.diverged {
        eprintln!(
            "realisation {} diverged at step {}: {}",
            d.index, d.step, d.reason
        );
    }
    if let Some((t, col, v)) = mc.first_non_finite() {
        eprintln!(
            "error: the statistics stop being finite at t = {t} s ({col} = {v}; {} diverged \
             realisations): not a result, so nothing was written and {} is as it was — check the \
             scenario's values (an initial state or a sensor figure far out of range?)",
            mc.diverged.len(),
            out.display()
        );
        return Err(ExitCode::FAILURE);
    }
    observer.finals.finish(&mut dir).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })?;
    put(&mut dir, "scenario.toml", toml)?;
    output::write_run(&mut dir, sc, mc).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })?;
    commit(dir, out)
}

fn report(
    sc: &Scenario,
    toml: &str,
    mc: &MonteCarlo,
    staged: StagedRun,
    out: &Path,
    fail_inconsistent: bool,
) -> ExitCode {
    if let Err(code) = write_result(sc, toml, mc, staged, out) {
        return code;
    }
    let last = mc.rows.last().expect("rows");
    println!(
        "{}: {} runs ({} diverged), final t = {} s: RMS position {:.4} m [95 %: {:.4}, {:.4}; \
         the filter's σ {:.4}], velocity {:.4} m/s, attitude {:.4} deg [σ {:.4}], NEES(pos) {:.3} \
         [95 %: {:.3}, {:.3}]; filter wall {:.3} s on {} threads ({:.0} ns per realisation-step)",
        sc.name(),
        mc.runs,
        mc.diverged.len(),
        last.t,
        last.rms_pos,
        last.rms_pos_ci95.0,
        last.rms_pos_ci95.1,
        last.sigma_pos,
        last.rms_vel,
        last.rms_att_deg,
        last.sigma_att_deg,
        last.nees_pos,
        mc.nees_pos_bounds.0,
        mc.nees_pos_bounds.1,
        mc.filter_wall_s,
        mc.threads,
        mc.ns_per_step()
    );
    // A short table: the statistics at a quarter, half, three quarters and
    // the end of the run.
    let n = mc.rows.len() - 1;
    println!(
        "{:>10} {:>14} {:>14} {:>14} {:>10}",
        "t, s", "RMS pos, m", "RMS vel, m/s", "RMS att, deg", "NEES pos"
    );
    let mut shown = Vec::new();
    for k in [n / 4, n / 2, 3 * n / 4, n] {
        if shown.contains(&k) {
            continue;
        }
        shown.push(k);
        let r = &mc.rows[k];
        println!(
            "{:>10.4} {:>14.6} {:>14.6} {:>14.6} {:>10.3}",
            r.t, r.rms_pos, r.rms_vel, r.rms_att_deg, r.nees_pos
        );
    }
    if let Some(c) = mc.consistency()
        && c.inconsistent()
    {
        let level = if fail_inconsistent {
            "error"
        } else {
            "warning"
        };
        eprintln!("{level}: inconsistent filter: {}", c.verdict());
        if fail_inconsistent {
            return ExitCode::from(3);
        }
    }
    ExitCode::SUCCESS
}

/// `sins merge DIR… --out OUT`.
pub fn merge_cmd(dirs: &[PathBuf], out: &Path, fail_inconsistent: bool) -> ExitCode {
    let staged = match staged_run(out, None) {
        Ok(s) => s,
        Err(code) => return code,
    };
    match merge_observed(dirs, &staged.observer) {
        Ok(m) => {
            eprintln!("merged {} shards of `{}`", m.shards, m.scenario.name());
            report(
                &m.scenario,
                &m.scenario_toml,
                &m.mc,
                staged,
                out,
                fail_inconsistent,
            )
        }
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                RunError::Shard { .. } => ExitCode::from(2),
                _ => ExitCode::FAILURE,
            }
        }
    }
}
