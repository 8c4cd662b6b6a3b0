//! Result files (`docs/formats.md`), written to a temporary name and renamed.

use std::path::Path;

use serde_json::json;

use crate::error::RunError;
use crate::monte_carlo::MonteCarlo;
use crate::scenario::Scenario;

/// Writes `bytes` to `path` through a temporary file in the same directory,
/// then renames it into place: a reader never sees a half-written file and a
/// failure leaves any previous file untouched
/// ([`sins_logs::csv::write_file`]: the temporary is created exclusively,
/// under a name no one can plant a link at in advance).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let err = |e: std::io::Error| RunError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    };
    sins_logs::csv::write_file(path, bytes).map_err(err)
}

/// A float as JSON (`null` for NaN or infinity, which JSON cannot hold).
fn num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        json!(v)
    } else {
        serde_json::Value::Null
    }
}

/// `summary.json` (keys of `docs/formats.md`, plus extras).
#[must_use]
pub fn summary_json(sc: &Scenario, mc: &MonteCarlo) -> serde_json::Value {
    let last = mc.rows.last().expect("at least the t0 row");
    json!({
        "scenario": sc.name(),
        "runs": mc.runs,
        "diverged": mc.diverged.len(),
        "seed": mc.seed,
        "dt_s": sc.dt(),
        "duration_s": sc.steps() as f64 * sc.dt(),
        "filter": {
            "kind": sc.kind().name(),
            "states": sc.states().dim(),
            "integrator": sc.integrator().name(),
        },
        "earth": { "model": if sc.earth().is_some() { "wgs84" } else { "flat" } },
        "truth": sc.spec().trajectory.truth,
        "sensor": { "preset": sc.spec().sensor.preset, "errors": sc.spec().sensor.errors },
        "final": {
            "t_s": last.t,
            "rms_position_m": num(last.rms_pos),
            "rms_position_axis_m": [num(last.rms_pos_axis[0]), num(last.rms_pos_axis[1]), num(last.rms_pos_axis[2])],
            "rms_velocity_mps": num(last.rms_vel),
            "rms_attitude_deg": num(last.rms_att_deg),
            "nees_position": num(last.nees_pos),
            "nees_position_velocity": num(last.nees_pos_vel),
            "nees_position_bounds_95": [num(mc.nees_pos_bounds.0), num(mc.nees_pos_bounds.1)],
        },
        "timing": {
            "filter_wall_s": mc.filter_wall_s,
            "steps": mc.steps,
            "ns_per_step": mc.ns_per_step(),
            "threads": mc.threads,
            "implementation": mc.implementation,
        },
        "diverged_realisations": mc.diverged.iter().map(|d| json!({
            "index": d.index, "step": d.step, "reason": d.reason,
        })).collect::<Vec<_>>(),
        "warnings": sc.warnings(),
    })
}

fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        String::new()
    }
}

/// `rms.csv`: `t,rms_pos,rms_pos_x,rms_pos_y,rms_pos_z,rms_vel,rms_att_deg,nees_pos`
/// then `nees_pos_vel` (an extra column). Numbers round-trip f64.
#[must_use]
pub fn rms_csv(mc: &MonteCarlo) -> String {
    let mut s = String::from(
        "t,rms_pos,rms_pos_x,rms_pos_y,rms_pos_z,rms_vel,rms_att_deg,nees_pos,nees_pos_vel\n",
    );
    for r in &mc.rows {
        let cols = [
            r.t,
            r.rms_pos,
            r.rms_pos_axis[0],
            r.rms_pos_axis[1],
            r.rms_pos_axis[2],
            r.rms_vel,
            r.rms_att_deg,
            r.nees_pos,
            r.nees_pos_vel,
        ];
        let line: Vec<String> = cols.iter().map(|v| csv_num(*v)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Writes `summary.json` and `rms.csv` into `dir`.
pub fn write_run(dir: &Path, sc: &Scenario, mc: &MonteCarlo) -> Result<(), RunError> {
    let summary = serde_json::to_string_pretty(&summary_json(sc, mc)).expect("JSON serialises");
    write_atomic(&dir.join("rms.csv"), rms_csv(mc).as_bytes())?;
    write_atomic(&dir.join("summary.json"), (summary + "\n").as_bytes())
}
