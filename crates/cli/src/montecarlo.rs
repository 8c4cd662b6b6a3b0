//! `sins run` (whole or as a shard), `sins merge` and `sins sweep`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use sins_experiment::sweep::{Sweep, value_text};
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
struct Observed {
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
struct StagedRun {
    dir: output::ResultDir,
    observer: Observed,
}

/// Stages the result of a run (or a merge) into `out` and begins its
/// `finals.csv`.
fn staged_run(out: &Path, bar: Option<Bar>) -> Result<StagedRun, ExitCode> {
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
fn shard_cmd(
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
fn write_result(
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

fn load_sweep(path: &Path) -> Result<Sweep, ExitCode> {
    Sweep::load(path).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// `sins sweep plan FILE`: a line per task.
pub fn sweep_plan(path: &Path) -> ExitCode {
    let sw = match load_sweep(path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut largest: Option<(usize, f64, f64)> = None;
    for p in 0..sw.points().len() {
        if let Ok(sc) = sw.scenario(p) {
            let threads = sc.threads().max(1);
            let (work, mem) = (sc.work(), sc.run_memory(threads));
            if largest.is_none_or(|(_, w, _)| work > w) {
                largest = Some((p, work, mem));
            }
        }
    }
    for t in sw.tasks() {
        let p = &sw.points()[t.point];
        let values: Vec<String> = p
            .values
            .iter()
            .map(|(k, v)| format!("{k}={}", value_text(v)))
            .collect();
        println!("{}\t{}\t{}\t{}", t.index, p.name, t.shard, values.join(" "));
    }
    eprintln!(
        "{} tasks: {} points × {} shards; run task I with `sins sweep run {} --task I --out \
         DIR`, then `sins sweep collect {} --out DIR`",
        sw.points().len() as u64 * sw.shards(),
        sw.points().len(),
        sw.shards(),
        path.display(),
        path.display()
    );
    if let Some((p, work, mem)) = largest {
        eprintln!(
            "the largest point, {}: {work:.3e} realisation-steps (a shard of it about {:.3e}), at \
             most about {:.0} MiB",
            sw.points()[p].name,
            work / sw.shards() as f64,
            mem / 1_048_576.0
        );
    }
    ExitCode::SUCCESS
}

/// `sins sweep run FILE --task I --out DIR`.
pub fn sweep_run(
    path: &Path,
    task: u64,
    out: &Path,
    threads: Option<u64>,
    quiet: bool,
    isa: Option<Isa>,
) -> ExitCode {
    // Only this task's point is validated (below), not every point.
    let sw = match Sweep::read(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let t = match sw.task(task) {
        Ok(t) => t,
        Err(msg) => {
            eprintln!("error: --task: {msg}");
            return ExitCode::from(2);
        }
    };
    let sc = match sw.scenario(t.point) {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let opts = RunOptions {
        runs: None,
        seed: None,
        threads,
        isa,
    };
    let toml = resolved(&sc, path);
    let dir = sw.shard_dir(out, &t);
    shard_cmd(&sc, opts, t.shard, &toml, &dir, quiet)
}

/// `sins sweep collect FILE --out DIR`.
pub fn sweep_collect(path: &Path, out: &Path) -> ExitCode {
    let sw = match load_sweep(path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    // Each point's result is staged before its merge, which streams its
    // finals.csv; none is committed unless every point merged.
    let mut staged = Vec::with_capacity(sw.points().len());
    for p in 0..sw.points().len() {
        match staged_run(&sw.result_dir(out, p), None) {
            Ok(s) => staged.push(s),
            Err(code) => return code,
        }
    }
    let observers: Vec<&dyn sins_experiment::Observer> = staged
        .iter()
        .map(|s| &s.observer as &dyn sins_experiment::Observer)
        .collect();
    let merged = match sw.merge_all_observed(out, &observers) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    drop(observers);
    for (p, (m, point)) in merged.iter().zip(staged).enumerate() {
        let name = &sw.points()[p].name;
        match m {
            Ok(m) if m.mc.first_non_finite().is_some() => eprintln!(
                "warning: point {name}: the statistics stop being finite; its row leaves them \
                 empty and no result is written for it"
            ),
            Ok(m) => {
                let at = sw.result_dir(out, p);
                if let Err(code) = write_result(&m.scenario, &m.scenario_toml, &m.mc, point, &at) {
                    return code;
                }
            }
            Err(e) => eprintln!("warning: point {name}: {e}; its row has no statistics"),
        }
    }
    let table = sw.table_csv(&merged);
    if let Err(e) = output::write_atomic(&out.join("sweep.csv"), table.as_bytes()) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if let Err(e) = figure(&sw, &merged, &out.join("sweep")) {
        eprintln!("error: the figure: {e}");
        return ExitCode::FAILURE;
    }
    print!("{table}");
    eprintln!(
        "{} points collected: {} (and each point's result in {}/<point>/result), the figure \
         sweep.png/.svg",
        merged.len(),
        out.join("sweep.csv").display(),
        out.display()
    );
    ExitCode::SUCCESS
}

/// `sweep.png`/`.svg`: the final RMS position of every point against the
/// first numeric swept key, a line per combination of the others (against
/// the point's number when no key is numeric).
fn figure(
    sw: &Sweep,
    merged: &[Result<sins_experiment::Merged, RunError>],
    stem: &Path,
) -> Result<(), String> {
    use sins_plot::{COLORS, Chart, Series};
    let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let axis = sw.keys().iter().position(|k| {
        sw.points().iter().all(|p| {
            p.values
                .iter()
                .any(|(pk, v)| pk == k && number(v).is_some())
        })
    });
    let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (i, (p, m)) in sw.points().iter().zip(merged).enumerate() {
        let y = m
            .as_ref()
            .ok()
            .and_then(|m| m.mc.rows.last())
            .map_or(f64::NAN, |r| r.rms_pos);
        let (x, label) = match axis {
            Some(a) => {
                let key = &sw.keys()[a];
                let x = p
                    .values
                    .iter()
                    .find(|(k, _)| k == key)
                    .and_then(|(_, v)| number(v))
                    .unwrap_or(f64::NAN);
                let rest: Vec<String> = p
                    .values
                    .iter()
                    .filter(|(k, _)| k != key)
                    .map(|(k, v)| format!("{k} = {}", value_text(v)))
                    .collect();
                (x, rest.join(", "))
            }
            None => (i as f64, String::new()),
        };
        match groups.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push((x, y)),
            None => groups.push((label, vec![(x, y)])),
        }
    }
    let positive = |f: &dyn Fn(&(f64, f64)) -> f64| {
        groups
            .iter()
            .flat_map(|(_, p)| p.iter())
            .all(|q| f(q) > 0.0)
    };
    // Log axes where the values are positive and span more than a decade.
    let decades = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let vals = groups.iter().flat_map(|(_, p)| p.iter()).map(f);
        let (lo, hi) = vals.fold((f64::INFINITY, 0.0_f64), |(l, h), v| (l.min(v), h.max(v)));
        hi > 10.0 * lo
    };
    let log_x = axis.is_some() && positive(&|q| q.0) && decades(&|q| q.0);
    let log_y = positive(&|q| q.1) && decades(&|q| q.1);
    let series = groups
        .into_iter()
        .enumerate()
        .map(|(i, (label, mut pts))| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = if label.is_empty() {
                "final RMS position".to_owned()
            } else {
                label
            };
            Series::line(label, pts, COLORS[i % COLORS.len()])
        })
        .collect();
    let title = format!(
        "sweep {}",
        sw.path().file_name().map_or_else(
            || sw.path().display().to_string(),
            |n| n.to_string_lossy().into_owned()
        )
    );
    let x_label = axis.map_or("point".to_owned(), |a| sw.keys()[a].clone());
    let mut chart = Chart::new(title, x_label, "final RMS position, m", series);
    chart.log_x = log_x;
    chart.log_y = log_y;
    sins_plot::register_font().map_err(|e| e.to_string())?;
    sins_plot::save(stem, &[chart]).map_err(|e| e.to_string())
}
