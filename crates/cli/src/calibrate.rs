//! `sins calibrate`: one setting scanned by the innovations of the aided
//! filter ([`sins_experiment::realdata::calibrate`]).

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use sins_experiment::files::output;
use sins_experiment::realdata::calibrate::{Judge, Scan, ScanError, parse_values, scan};

use crate::common::{commit, interrupted, overrides, put, stage};

/// The arguments of `sins calibrate`.
pub(crate) struct CalibrateArgs<'a> {
    pub scenario: &'a Path,
    pub key: &'a str,
    pub values: &'a str,
    pub by: &'a str,
    pub out: &'a Path,
    pub set: &'a [String],
    pub threads: usize,
}

pub(crate) fn calibrate_cmd(a: &CalibrateArgs<'_>) -> Result<(), ExitCode> {
    let fail = |m: String| {
        eprintln!("error: {m}");
        ExitCode::from(2)
    };
    let mut values = parse_values(a.values).map_err(|m| fail(format!("--values: {m}")))?;
    values.sort_by(f64::total_cmp);
    values.dedup();
    // clap admits only the two names.
    let judge = Judge::from_name(a.by).unwrap_or(Judge::Position);
    let o = overrides(a.set)?;
    // Staged first: an output directory that cannot be written is said before
    // the runs, not after.
    let mut dir = stage(a.out, output::kind::CALIBRATE)?;
    eprintln!(
        "calibrating {} over {} value(s), every GNSS epoch, judged by the {} NIS",
        a.key,
        values.len(),
        judge.name()
    );
    let s = scan(a.scenario, &o, a.key, &values, judge, a.threads).map_err(|e| match e {
        ScanError::Values(m) => fail(format!("--values: {m}")),
        ScanError::Interrupted { .. } => interrupted(a.out),
        e @ ScanError::Key { .. } => fail(format!("--key {e}")),
        e => fail(e.to_string()),
    })?;
    for p in &s.points {
        if let Err(e) = &p.outcome {
            eprintln!("warning: {} = {}: {e}", s.key, p.value);
        }
    }
    // stdout is the table alone (`> file` keeps a clean CSV); the verdict
    // goes to stderr.
    let csv = table(&s);
    print!("{csv}");
    let Some(best) = s.best else {
        return Err(fail(format!(
            "no value of {} gave a run with a finite {} NIS",
            s.key,
            judge.name()
        )));
    };
    let v = s.points[best].value;
    if let Some(c) = s.current {
        eprintln!("the scenario has {} = {c}", s.key);
    }
    match s.refined {
        Some(r) => eprintln!(
            "best {} = {v} (smallest mean {} NIS); the parabola through its neighbours has its \
             minimum at {r:.6}",
            s.key,
            judge.name()
        ),
        None => eprintln!(
            "best {} = {v} (smallest mean {} NIS{})",
            s.key,
            judge.name(),
            match s.points.len() {
                1 => "; the only value",
                n if best == 0 || best + 1 == n => "; at the end of the values: widen them",
                _ => "",
            }
        ),
    }
    put(&mut dir, "calibration.csv", &csv)?;
    put(&mut dir, "calibration.json", &json(&s, a.scenario))?;
    commit(dir, a.out)
}

/// `calibration.csv`: a row per value; a failed run has empty fields.
fn table(s: &Scan) -> String {
    let mut t = String::from(
        "value,position_nis_mean,position_inside_95,velocity_nis_mean,velocity_inside_95,\
         position_rejected,velocity_rejected\n",
    );
    for p in &s.points {
        match &p.outcome {
            Ok(i) => {
                let _ = writeln!(
                    t,
                    "{},{},{},{},{},{},{}",
                    p.value,
                    i.position_nis_mean,
                    i.position_inside_95,
                    i.velocity_nis_mean,
                    i.velocity_inside_95,
                    i.position_rejected,
                    i.velocity_rejected
                );
            }
            Err(_) => {
                let _ = writeln!(t, "{},,,,,,", p.value);
            }
        }
    }
    t
}

/// `calibration.json`: the scenario's path and [`Scan::to_json`].
fn json(s: &Scan, scenario: &Path) -> String {
    let mut v = s.to_json();
    v["scenario"] = scenario.display().to_string().into();
    serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
}
