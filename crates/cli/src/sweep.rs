//! `sins sweep plan | run | collect`: a sweep file's tasks, one task run,
//! and the collected table and figure.

use std::path::Path;
use std::process::ExitCode;

use sins_experiment::sweep::{Sweep, value_text};
use sins_experiment::{RunError, RunOptions, output};
use sins_strapdown::paper::batch::Isa;

use crate::common::resolved;
use crate::montecarlo::{shard_cmd, staged_run, write_result};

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

/// A swept value as a number, where it is one.
fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The points' `(x, final RMS position)` grouped by the values of the keys
/// other than the `axis` key (labelled `k = v, …`), in the points' order;
/// without an axis, one group against the point's number.
fn point_groups(
    sw: &Sweep,
    merged: &[Result<sins_experiment::Merged, RunError>],
    axis: Option<usize>,
) -> Vec<(String, Vec<(f64, f64)>)> {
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
    groups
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
    let axis = sw.keys().iter().position(|k| {
        sw.points().iter().all(|p| {
            p.values
                .iter()
                .any(|(pk, v)| pk == k && number(v).is_some())
        })
    });
    let groups = point_groups(sw, merged, axis);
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
