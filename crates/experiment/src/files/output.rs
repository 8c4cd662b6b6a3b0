//! Result files (`docs/formats.md`): a command's files are staged in a
//! private directory and committed as a whole ([`ResultDir`]).

use std::path::Path;

pub use sins_logs::commit::Commit;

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

/// The files each command may write into its `--out` directory
/// ([`ResultDir::new`]): a directory holding nothing but one command's files
/// is that command's result and is replaced as a whole by its next result;
/// anything else in it (another command's files, the user's own) is kept,
/// and the commit is then file by file ([`sins_logs::commit`]).
pub mod kind {
    /// `sins run` (with the figures of `sins plot`).
    pub const RUN: &[&str] = &[
        "rms.csv",
        "rms.columns.json",
        "summary.json",
        "scenario.toml",
        "rms.png",
        "rms.svg",
        "nees.png",
        "nees.svg",
    ];
    /// `sins simulate`.
    pub const SIMULATE: &[&str] = &[
        "truth.csv",
        "truth.columns.json",
        "imu.csv",
        "imu.columns.json",
        "gnss.csv",
        "scenario.toml",
    ];
    /// `sins navigate`.
    pub const NAVIGATE: &[&str] = &[
        "nav.csv",
        "nav.columns.json",
        "errors.csv",
        "errors.columns.json",
        "forward.csv",
        "outages.csv",
        "updates.csv",
        "states.csv",
        "summary.json",
        "scenario.toml",
    ];
    /// `sins align`.
    pub const ALIGN: &[&str] = &["alignment.json"];
    /// `sins allan`.
    pub const ALLAN: &[&str] = &["adev.csv", "sensor.toml"];
}

/// A result being written: its files are staged in a fresh private
/// directory and [`ResultDir::commit`] puts them in place at once (see
/// [`sins_logs::commit`]); dropped uncommitted, it leaves nothing behind
/// and the previous result untouched.
#[derive(Debug)]
pub struct ResultDir(sins_logs::commit::Staged);

impl ResultDir {
    /// Stages a result for `dir` of a command that writes the files
    /// `kind` (one of [`kind`]).
    pub fn new(dir: &Path, kind: &[&str]) -> Result<Self, RunError> {
        sins_logs::commit::Staged::new(dir, kind)
            .map(Self)
            .map_err(|e| RunError::Write {
                path: dir.to_owned(),
                message: e.to_string(),
            })
    }

    /// Stages one file.
    pub fn put(&mut self, name: &str, bytes: &[u8]) -> Result<(), RunError> {
        self.0.write(name, bytes).map_err(|e| RunError::Write {
            path: self.0.target().join(name),
            message: e.to_string(),
        })
    }

    /// Puts the files in place.
    pub fn commit(self) -> Result<Commit, RunError> {
        let path = self.0.target().to_owned();
        self.0.commit().map_err(|e| RunError::Write {
            path,
            message: e.to_string(),
        })
    }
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
            "rms_position_ci95_m": [num(last.rms_pos_ci95.0), num(last.rms_pos_ci95.1)],
            "sigma_position_m": num(last.sigma_pos),
            "sigma_position_axis_m": last.sigma_pos_axis.map(num),
            "rms_velocity_axis_mps": last.rms_vel_axis.map(num),
            "sigma_velocity_mps": num(last.sigma_vel),
            "rms_roll_pitch_yaw_deg": last.rms_euler_deg.map(num),
            "cep50_m": num(mc.final_percentiles.cep50),
            "cep95_m": num(mc.final_percentiles.cep95),
            "sep50_m": num(mc.final_percentiles.sep50),
            "sep95_m": num(mc.final_percentiles.sep95),
            "nees_position_bounds_95": [num(mc.nees_pos_bounds.0), num(mc.nees_pos_bounds.1)],
        },
        "timing": {
            "filter_wall_s": mc.filter_wall_s,
            "steps": mc.steps,
            "ns_per_step": mc.ns_per_step(),
            "threads": mc.threads,
            "implementation": mc.implementation,
        },
        "consistency": mc.consistency().map(|c| json!({
            "nees_position_band_999": [num(c.band.0), num(c.band.1)],
            "fraction_outside": c.outside(),
            "fraction_above": c.above,
            "fraction_below": c.below,
            "verdict": if c.inconsistent() { "inconsistent" } else { "consistent" },
        })),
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

/// One column of a CSV this crate writes: its name, unit and meaning (for
/// the header and the `columns.json` beside it).
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// The header's name.
    pub name: &'static str,
    /// SI unit (`"1"`: dimensionless).
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
}

const fn col(name: &'static str, unit: &'static str, meaning: &'static str) -> Column {
    Column {
        name,
        unit,
        meaning,
    }
}

/// The columns of `rms.csv`, in order. The first twelve are those of
/// earlier versions, in their order; later ones are appended.
pub const RMS_COLUMNS: [Column; 25] = [
    col("t", "s", "time"),
    col("rms_pos", "m", "3-D position RMS over the realisations"),
    col("rms_pos_x", "m", "position RMS, x (north)"),
    col("rms_pos_y", "m", "position RMS, y (east)"),
    col("rms_pos_z", "m", "position RMS, z (down)"),
    col("rms_vel", "m/s", "3-D velocity RMS"),
    col(
        "rms_att_deg",
        "deg",
        "RMS of the attitude-error angle (the angle of the relative rotation)",
    ),
    col(
        "nees_pos",
        "1",
        "average position NEES, 3 dof (empty without a filter)",
    ),
    col(
        "nees_pos_vel",
        "1",
        "average position-and-velocity NEES, 6 dof",
    ),
    col(
        "rms_pos_lo95",
        "m",
        "lower end of the 95 % confidence band of rms_pos",
    ),
    col(
        "rms_pos_hi95",
        "m",
        "upper end of the 95 % confidence band of rms_pos",
    ),
    col(
        "sigma_pos",
        "m",
        "the filter's mean 3-D position sigma, sqrt(mean trace P_rr)",
    ),
    col("rms_vel_x", "m/s", "velocity RMS, x (north)"),
    col("rms_vel_y", "m/s", "velocity RMS, y (east)"),
    col("rms_vel_z", "m/s", "velocity RMS, z (down)"),
    col(
        "rms_roll_deg",
        "deg",
        "RMS of the roll error (Z-Y-X Euler angles of Q_b^E, wrapped to ±180°)",
    ),
    col("rms_pitch_deg", "deg", "RMS of the pitch error"),
    col("rms_yaw_deg", "deg", "RMS of the yaw (heading) error"),
    col(
        "sigma_pos_x",
        "m",
        "the filter's mean position sigma, x, sqrt(mean P_xx)",
    ),
    col("sigma_pos_y", "m", "the filter's mean position sigma, y"),
    col("sigma_pos_z", "m", "the filter's mean position sigma, z"),
    col(
        "sigma_vel",
        "m/s",
        "the filter's mean 3-D velocity sigma, sqrt(mean trace P_VV)",
    ),
    col("sigma_vel_x", "m/s", "the filter's mean velocity sigma, x"),
    col("sigma_vel_y", "m/s", "the filter's mean velocity sigma, y"),
    col("sigma_vel_z", "m/s", "the filter's mean velocity sigma, z"),
];

/// A row of `rms.csv`, in the order of [`RMS_COLUMNS`].
fn rms_values(r: &crate::Row) -> [f64; 25] {
    [
        r.t,
        r.rms_pos,
        r.rms_pos_axis[0],
        r.rms_pos_axis[1],
        r.rms_pos_axis[2],
        r.rms_vel,
        r.rms_att_deg,
        r.nees_pos,
        r.nees_pos_vel,
        r.rms_pos_ci95.0,
        r.rms_pos_ci95.1,
        r.sigma_pos,
        r.rms_vel_axis[0],
        r.rms_vel_axis[1],
        r.rms_vel_axis[2],
        r.rms_euler_deg[0],
        r.rms_euler_deg[1],
        r.rms_euler_deg[2],
        r.sigma_pos_axis[0],
        r.sigma_pos_axis[1],
        r.sigma_pos_axis[2],
        r.sigma_vel,
        r.sigma_vel_axis[0],
        r.sigma_vel_axis[1],
        r.sigma_vel_axis[2],
    ]
}

/// `rms.csv`: a header of [`RMS_COLUMNS`]' names, then a row per recorded
/// step; an empty cell is a value that does not exist (a NEES or σ without
/// a filter). Numbers round-trip f64.
#[must_use]
pub fn rms_csv(mc: &MonteCarlo) -> String {
    let names: Vec<&str> = RMS_COLUMNS.iter().map(|c| c.name).collect();
    let mut s = names.join(",");
    s.push('\n');
    for r in &mc.rows {
        let line: Vec<String> = rms_values(r).iter().map(|v| csv_num(*v)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// The columns of paper mode's `simulate` and `navigate` files
/// (`truth.csv`, `imu.csv`, `nav.csv`, `errors.csv`), by name; frame `E`
/// is the flat NED navigation frame, `b` the body.
pub const LOG_COLUMNS: [Column; 48] = [
    col("t", "s", "time"),
    col("x", "m", "position in E, north"),
    col("y", "m", "position in E, east"),
    col("z", "m", "position in E, down"),
    col("vx", "m/s", "velocity in E, north"),
    col("vy", "m/s", "velocity in E, east"),
    col("vz", "m/s", "velocity in E, down"),
    col("q0", "1", "attitude quaternion Q_b^E, scalar part"),
    col("q1", "1", "attitude quaternion Q_b^E, x"),
    col("q2", "1", "attitude quaternion Q_b^E, y"),
    col("q3", "1", "attitude quaternion Q_b^E, z"),
    col(
        "fx",
        "m/s^2",
        "specific force in b, x (true in truth.csv, measured in imu.csv)",
    ),
    col("fy", "m/s^2", "specific force in b, y"),
    col("fz", "m/s^2", "specific force in b, z"),
    col(
        "wx",
        "rad/s",
        "body rate in b, x (true in truth.csv, measured in imu.csv)",
    ),
    col("wy", "rad/s", "body rate in b, y"),
    col("wz", "rad/s", "body rate in b, z"),
    col(
        "sax",
        "1",
        "accelerometer scale-factor error, x (the realisation's in truth.csv, the filter's estimate in nav.csv)",
    ),
    col("say", "1", "accelerometer scale-factor error, y"),
    col("saz", "1", "accelerometer scale-factor error, z"),
    col("swx", "1", "gyro scale-factor error, x"),
    col("swy", "1", "gyro scale-factor error, y"),
    col("swz", "1", "gyro scale-factor error, z"),
    col("bax", "m/s^2", "accelerometer bias, x"),
    col("bay", "m/s^2", "accelerometer bias, y"),
    col("baz", "m/s^2", "accelerometer bias, z"),
    col("bwx", "rad/s", "gyro bias, x"),
    col("bwy", "rad/s", "gyro bias, y"),
    col("bwz", "rad/s", "gyro bias, z"),
    col("sx", "m", "the filter's position sigma, north"),
    col("sy", "m", "the filter's position sigma, east"),
    col("sz", "m", "the filter's position sigma, down"),
    col("svx", "m/s", "the filter's velocity sigma, north"),
    col("svy", "m/s", "the filter's velocity sigma, east"),
    col("svz", "m/s", "the filter's velocity sigma, down"),
    col("roll_deg", "deg", "roll of Q_b^E (Z-Y-X Euler angles)"),
    col("pitch_deg", "deg", "pitch of Q_b^E"),
    col("yaw_deg", "deg", "yaw (heading) of Q_b^E"),
    col("ex", "m", "position error (estimate − truth), north"),
    col("ey", "m", "position error, east"),
    col("ez", "m", "position error, down"),
    col("evx", "m/s", "velocity error, north"),
    col("evy", "m/s", "velocity error, east"),
    col("evz", "m/s", "velocity error, down"),
    col(
        "eatt_deg",
        "deg",
        "attitude-error angle (the angle of the relative rotation)",
    ),
    col("eroll_deg", "deg", "roll error, wrapped to ±180°"),
    col("epitch_deg", "deg", "pitch error"),
    col("eyaw_deg", "deg", "yaw error, wrapped to ±180°"),
];

/// The sidecar of a CSV (`rms.csv` → `rms.columns.json`).
#[must_use]
pub fn columns_file(csv: &str) -> String {
    format!("{}.columns.json", csv.strip_suffix(".csv").unwrap_or(csv))
}

/// The sidecar of a CSV text: its header's columns with the unit and
/// meaning [`LOG_COLUMNS`] gives them; an error names a column it does not
/// know.
pub fn columns_json_of(file: &str, text: &str) -> Result<String, String> {
    let header = text.lines().next().unwrap_or("");
    let cols = header
        .split(',')
        .map(|name| {
            LOG_COLUMNS
                .iter()
                .find(|c| c.name == name)
                .copied()
                .ok_or_else(|| format!("{file}: column `{name}` has no unit on record"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(columns_json(&cols))
}

/// A CSV's sidecar `NAME.columns.json`: its columns in order, each with
/// `name`, `unit` (SI; `1` dimensionless) and `meaning`.
#[must_use]
pub fn columns_json(cols: &[Column]) -> String {
    let list: Vec<serde_json::Value> = cols
        .iter()
        .map(|c| json!({ "name": c.name, "unit": c.unit, "meaning": c.meaning }))
        .collect();
    serde_json::to_string_pretty(&list).expect("JSON serialises") + "\n"
}

/// Stages `rms.csv`, then `summary.json` (last: in a file-by-file commit
/// it marks a complete result).
pub fn write_run(dir: &mut ResultDir, sc: &Scenario, mc: &MonteCarlo) -> Result<(), RunError> {
    let summary = serde_json::to_string_pretty(&summary_json(sc, mc)).expect("JSON serialises");
    dir.put("rms.csv", rms_csv(mc).as_bytes())?;
    dir.put(
        &columns_file("rms.csv"),
        columns_json(&RMS_COLUMNS).as_bytes(),
    )?;
    dir.put("summary.json", (summary + "\n").as_bytes())
}
