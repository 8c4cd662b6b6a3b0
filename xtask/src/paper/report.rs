//! The report: `xtask/templates/paper-report.md` with its `{{slots}}`
//! filled from the runs. Every slot of the template must be filled and
//! every value must have a slot, so text and numbers cannot drift apart.

use std::collections::BTreeMap;

use anyhow::{Result, bail};
use serde_json::Value;

use super::GENERATED;
use super::plan::{Exp, Manifest, Runs};
use super::tables::{
    band, choices, consistency, finals, fit_text, paper_fit_rows, paper_row, paper_small,
    rate_rows, sensitivity, side_by_side, small_rows, spread_pct,
};

const TEMPLATE: &str = include_str!("../../templates/paper-report.md");

/// The machine that ran the report, as the report states it: the CPU's
/// model name (Linux `/proc/cpuinfo`), its logical CPUs and whether it has
/// AVX-512 (the batch kernel's widest path); "an unknown CPU" elsewhere.
pub(crate) fn machine() -> String {
    let cpus = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == key))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_owned())
    };
    let model = field("model name").unwrap_or_else(|| "an unknown CPU".to_owned());
    let isa = match field("flags") {
        Some(f) if f.split_whitespace().any(|x| x == "avx512f") => ", AVX-512",
        Some(f) if f.split_whitespace().any(|x| x == "avx2") => ", AVX2, no AVX-512",
        _ => "",
    };
    format!("{cpus} logical CPUs, {model}{isa}")
}

/// Fills `template`'s `{{name}}` slots from `values`.
pub fn fill(template: &str, values: &BTreeMap<&str, String>) -> Result<String> {
    let mut out = String::with_capacity(template.len() * 2);
    let mut rest = template;
    let mut used = std::collections::BTreeSet::new();
    while let Some(i) = rest.find("{{") {
        out.push_str(&rest[..i]);
        let Some(j) = rest[i..].find("}}") else {
            bail!("the report template has an unclosed `{{{{`");
        };
        let name = &rest[i + 2..i + j];
        let Some(v) = values.get(name) else {
            bail!("the report template's slot `{name}` has no value");
        };
        out.push_str(v);
        used.insert(name);
        rest = &rest[i + j + 2..];
    }
    out.push_str(rest);
    if let Some(k) = values.keys().find(|k| !used.contains(*k)) {
        bail!("the value `{k}` has no slot in the report template");
    }
    Ok(out)
}

/// Three significant-ish digits, as the report prints RMS values.
pub fn f3(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else if v.abs() >= 10.0 {
        format!("{v:.2}")
    } else if v.abs() >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// The report's text.
pub fn report(
    m: &Manifest,
    runs: &Runs,
    results: &Value,
    quick: bool,
    total: f64,
) -> Result<String> {
    let fig1 = runs.get("fig1");
    let threads = fig1.mc.threads;
    let num = |k: &str| results[k].as_f64().unwrap_or(f64::NAN);
    let mut v: BTreeMap<&str, String> = BTreeMap::new();
    insert_run(&mut v, m, quick, threads, total);
    v.insert("side_by_side_rows", side_by_side(m, runs, results, threads));
    v.insert("finals_rows", finals(runs));
    insert_error_growth(&mut v, fig1);
    v.insert("fig1_rms", f3(fig1.final_rms()));
    v.insert("mismatch_ratio", format!("{:.2}", num("mismatch_ratio")));
    v.insert("paper_mismatch_ratio", m.paper.mismatch_ratio.to_string());
    insert_sensor_effect(&mut v, m, runs, fig1);
    v.insert("fig2_rms", f3(runs.get("fig2").final_rms()));
    v.insert("mismatch_rms", f3(runs.get("mismatch").final_rms()));
    v.insert("fig2cal_rms", f3(runs.get("fig2-calibrated").final_rms()));
    v.insert("slowdown", format!("{:.2}", num("slowdown_28_vs_16")));
    v.insert("paper_slowdown", m.paper.slowdown_28_vs_16.to_string());
    insert_speed(&mut v, m, runs, results);
    v.insert("consistency", consistency(m, runs));
    v.insert("choices_rows", choices(runs));
    insert_rate_table(&mut v, m, runs, fig1);
    insert_paper_fit(&mut v, m, runs);
    v.insert("sensitivity_rows", sensitivity(m, runs));
    v.insert(
        "log",
        runs.log
            .iter()
            .map(|l| format!("{l}\n"))
            .collect::<String>(),
    );
    fill(TEMPLATE, &v)
}

/// The slots that say how the report was made: the command, whether it is
/// the quick run, the machine, the threads and the total time.
fn insert_run(
    v: &mut BTreeMap<&str, String>,
    m: &Manifest,
    quick: bool,
    threads: usize,
    total: f64,
) {
    v.insert("generated", GENERATED.into());
    v.insert(
        "quick_note",
        if quick {
            format!(
                "**This is the quick run** (`--quick`): {} realisations instead of 50 and {} of the {} data rates. \
                 Its numbers are noisier than the full run's (`docs/reproduction/README.md`).\n\n",
                m.quick.runs,
                m.quick.table_rates.len(),
                m.table.rates.len()
            )
        } else {
            String::new()
        },
    );
    v.insert(
        "command",
        format!(
            "cargo xtask reproduce-paper{}",
            if quick { " --quick" } else { "" }
        ),
    );
    v.insert("threads", threads.to_string());
    v.insert("machine", machine());
    v.insert("total_wall_s", format!("{total:.1}"));
}

/// The closed-form error growth of Fig. 1's run: the tilt from the gyro's
/// white noise under the manoeuvre's specific force, and the velocity
/// random walk.
fn insert_error_growth(v: &mut BTreeMap<&str, String>, fig1: &Exp) {
    let sc = &fig1.sc;
    let ng = sc.sensor().gyro().noise_density().x;
    let na = sc.sensor().accel().noise_density().x;
    let t = sc.steps() as f64 * sc.dt();
    let f = (20.0f64 * 20.0 + 9.80665 * 9.80665).sqrt();
    let tilt = 2f64.sqrt() * f * ng * t.powf(2.5) / 20f64.sqrt();
    let vrw = 3f64.sqrt() * na * t.powf(1.5) / 3f64.sqrt();
    v.insert("gyro_density", format!("{ng:.3e}"));
    v.insert("specific_force", format!("{f:.2}"));
    v.insert("tilt_error", format!("{tilt:.1}"));
    v.insert("t_end", format!("{t}"));
    v.insert("vrw_error", format!("{vrw:.2}"));
}

/// The sensor errors' own contribution, ours and the paper's (its Fig. 1
/// level: the table's 10 ms row).
fn insert_sensor_effect(v: &mut BTreeMap<&str, String>, m: &Manifest, runs: &Runs, fig1: &Exp) {
    let ours = {
        let (mm, f1) = (runs.get("mismatch").final_rms(), fig1.final_rms());
        (mm * mm - f1 * f1).max(0.0).sqrt()
    };
    let paper_fig1 = paper_row(m, 0.01).map_or(f64::NAN, |r| r[1]);
    let r = m.paper.mismatch_ratio;
    let theirs = paper_fig1 * (r * r - 1.0).max(0.0).sqrt();
    v.insert("sensor_effect", format!("{ours:.0}"));
    v.insert("paper_sensor_effect", format!("{theirs:.1}"));
    v.insert("paper_fig1_rms", format!("{paper_fig1}"));
    v.insert("effect_ratio", format!("{:.0}", ours / theirs));
}

/// The filter code used and the speed-up over the paper's times, smallest
/// and largest over the table's rows.
fn insert_speed(v: &mut BTreeMap<&str, String>, m: &Manifest, runs: &Runs, results: &Value) {
    let speedups: Vec<f64> = runs
        .table
        .iter()
        .map(|r| {
            // The paper's time is for 50 realisations; ours for this run's.
            let a = r.get("analytic");
            m.paper.table[r.index][2] / (a.mc.filter_wall_s * 50.0 / a.mc.runs as f64)
        })
        .collect();
    v.insert(
        "implementation",
        results["implementation"].as_str().unwrap_or("?").to_owned(),
    );
    v.insert(
        "speedup_min",
        format!(
            "{:.0}",
            speedups.iter().copied().fold(f64::INFINITY, f64::min)
        ),
    );
    v.insert(
        "speedup_max",
        format!("{:.0}", speedups.iter().copied().fold(0.0, f64::max)),
    );
}

/// The slots of "The data-rate table, every way".
fn insert_rate_table(v: &mut BTreeMap<&str, String>, m: &Manifest, runs: &Runs, fig1: &Exp) {
    let first = runs.table.first().expect("the table ran");
    let rate = match first.get("common").sc.noise_path() {
        sins_experiment::NoisePath::Common { rate_hz } => rate_hz,
        sins_experiment::NoisePath::PerStep => f64::NAN,
    };
    v.insert("common_rate", format!("{rate}"));
    v.insert("runs_50", first.get("analytic").mc.runs.to_string());
    v.insert("runs_500", first.get("analytic_500").mc.runs.to_string());
    v.insert("rate_rows", rate_rows(m, runs));
    v.insert("fig1_band", {
        let (lo, hi) = band(fig1);
        format!("{}–{}", f3(lo), f3(hi))
    });
    let paper = paper_small(m, runs);
    let (n50, n500) = (
        first.get("analytic").mc.runs,
        first.get("analytic_500").mc.runs,
    );
    let cols: Vec<(String, &str)> = vec![
        (format!("per step, {n50} runs"), "analytic"),
        (format!("per step, {n500} runs"), "analytic_500"),
        (format!("common path, {n50} runs"), "common"),
        (format!("common path, {n500} runs"), "common_500"),
    ];
    let small: Vec<(String, Vec<(f64, f64)>)> = cols
        .iter()
        .map(|(label, id)| {
            (
                label.clone(),
                small_rows(m, runs, |r| r.get(id).final_rms()),
            )
        })
        .collect();
    v.insert("spread_50", format!("{:.2}", spread_pct(&small[0].1)));
    v.insert("spread_500", format!("{:.2}", spread_pct(&small[1].1)));
    let mut spreads = vec![format!("paper {:.2} %", spread_pct(&paper))];
    spreads.extend(
        small
            .iter()
            .map(|(l, p)| format!("{l} {:.2} %", spread_pct(p))),
    );
    v.insert("row_spreads", spreads.join(", "));
    let every: Vec<(f64, f64)> = runs
        .table
        .iter()
        .map(|r| (m.paper.table[r.index][0], r.get("common_500").final_rms()))
        .collect();
    let paper_all: Vec<(f64, f64)> = runs
        .table
        .iter()
        .map(|r| (m.paper.table[r.index][0], m.paper.table[r.index][1]))
        .collect();
    let fits = [
        fit_text("over dt ≤ 10 ms, the paper", &paper),
        fit_text(&format!("ours, common path, {n500} runs,"), &small[3].1),
        fit_text("over every row, the paper", &paper_all),
        fit_text(&format!("ours, common path, {n500} runs,"), &every),
    ];
    v.insert("fits", fits.join("; "));
    // ½·a·t per ms of dt, a = 20 m/s² for t = 60 s.
    let t = fig1.sc.steps() as f64 * fig1.sc.dt();
    let slope = 0.5 * 20.0 * t * 1e-3;
    v.insert("integrator_slope", format!("{slope:.3}"));
    // The noise level A at which that slope gives the paper's rise from
    // its first to its last row: RMS(last)/RMS(first) = √(1 + (B·dt/A)²)
    // (the first row's own rise neglected).
    let (p0, p1) = (m.paper.table[0], m.paper.table[m.paper.table.len() - 1]);
    let rise = p1[1] / p0[1];
    v.insert("paper_rise", format!("{rise:.2}"));
    v.insert(
        "shape_level",
        format!("{:.0}", slope * p1[0] * 1e3 / (rise * rise - 1.0).sqrt()),
    );
}

/// The slots of "An inferred reading".
fn insert_paper_fit(v: &mut BTreeMap<&str, String>, m: &Manifest, runs: &Runs) {
    let sc = &runs.get("paper-fit-mismatch").sc;
    let (g, a) = (sc.sensor().gyro(), sc.sensor().accel());
    v.insert(
        "pf_gyro",
        format!("{}", round6(g.noise_density().x.to_degrees())),
    );
    v.insert(
        "pf_accel",
        format!("{}", round6(a.noise_density().x / 9.80665e-3)),
    );
    v.insert(
        "pf_scale",
        format!("{}", round6(100.0 * a.scale_factor_sigma().x)),
    );
    v.insert(
        "pf_abias",
        format!("{}", round6(a.bias_sigma().x / 9.80665e-3)),
    );
    v.insert("pf_rows", paper_fit_rows(m, runs));
    let at_100 = runs
        .table
        .iter()
        .find(|r| paper_row(m, 0.1) == Some(m.paper.table[r.index]))
        .map_or("—".to_owned(), |r| f3(r.get("paper_fit").final_rms()));
    v.insert("pf_100", at_100);
}

/// A datasheet figure back from SI, without the round-off's tail.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}
