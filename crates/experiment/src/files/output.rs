//! Result files (`docs/formats.md`): a command's files are staged in a
//! private directory and committed as a whole ([`ResultDir`]).

use std::path::Path;

pub use sins_logs::commit::Commit;

use super::columns::col;
pub use super::columns::{
    Column, EARTH_COLUMNS, LOG_COLUMNS, columns_file, columns_json, columns_json_of,
    earth_columns_json_of,
};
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
        "finals.csv",
        "finals.columns.json",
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
        "gnss.columns.json",
        "scenario.toml",
    ];
    /// `sins navigate`.
    pub const NAVIGATE: &[&str] = &[
        "nav.csv",
        "nav.columns.json",
        "errors.csv",
        "errors.columns.json",
        "forward.csv",
        "forward.columns.json",
        "outages.csv",
        "outages.columns.json",
        "updates.csv",
        "updates.columns.json",
        "states.csv",
        "states.columns.json",
        "summary.json",
        "scenario.toml",
    ];
    /// `sins align`.
    pub const ALIGN: &[&str] = &["alignment.json"];
    /// `sins allan`.
    pub const ALLAN: &[&str] = &["adev.csv", "sensor.toml"];
    /// `sins calibrate`.
    pub const CALIBRATE: &[&str] = &["calibration.csv", "calibration.json"];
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

    /// Creates one file to be written a piece at a time ([`FinalsCsv`]).
    pub fn create(&mut self, name: &str) -> Result<std::fs::File, RunError> {
        self.0.create(name).map_err(|e| RunError::Write {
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

fn csv_num(v: f64) -> String {
    let mut s = String::new();
    push_num(&mut s, v);
    s
}

/// [`csv_num`] appended to `s` (no allocation of its own).
fn push_num(s: &mut String, v: f64) {
    use std::fmt::Write as _;
    if v.is_finite() {
        // Writing into a String cannot fail.
        let _ = write!(s, "{v:e}");
    }
}

/// The columns of `rms.csv`, in order. The first twelve are those of
/// earlier versions, in their order; later ones are appended.
pub const RMS_COLUMNS: [Column; 26] = [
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
    col(
        "sigma_att_deg",
        "deg",
        "the filter's mean attitude sigma beside rms_att_deg, sqrt(mean E|dtheta|^2) of its quaternion block",
    ),
];

/// A row of `rms.csv`, in the order of [`RMS_COLUMNS`].
fn rms_values(r: &crate::Row) -> [f64; 26] {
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
        r.sigma_att_deg,
    ]
}

/// `rms.csv`: a header of [`RMS_COLUMNS`]' names, then a row per recorded
/// step; an empty cell is a value that does not exist (a NEES or σ without
/// a filter). Numbers round-trip f64.
///
/// A long table (the paper's 1 ms job has 60 001 rows, 31 MB) is formatted
/// in contiguous blocks of rows on the run's threads and joined in order:
/// the text is the same whatever the thread count.
#[must_use]
pub fn rms_csv(mc: &MonteCarlo) -> String {
    let names: Vec<&str> = RMS_COLUMNS.iter().map(|c| c.name).collect();
    let mut s = names.join(",");
    s.push('\n');
    let threads = mc.threads.min(mc.rows.len() / MIN_ROWS_PER_THREAD).max(1);
    if threads == 1 {
        push_rms_rows(&mut s, &mc.rows);
        return s;
    }
    let block = mc.rows.len().div_ceil(threads);
    let parts: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = mc
            .rows
            .chunks(block)
            .map(|rows| {
                scope.spawn(move || {
                    let mut t = String::new();
                    push_rms_rows(&mut t, rows);
                    t
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    s.reserve(parts.iter().map(String::len).sum());
    for t in &parts {
        s.push_str(t);
    }
    s
}

/// Fewer rows than this per thread are formatted on one thread.
const MIN_ROWS_PER_THREAD: usize = 4096;

/// The lines of `rms.csv` for `rows`, appended to `s`.
fn push_rms_rows(s: &mut String, rows: &[crate::Row]) {
    for r in rows {
        for (i, v) in rms_values(r).into_iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            push_num(s, v);
        }
        s.push('\n');
    }
}

/// The columns of `finals.csv`, in order.
pub const FINALS_COLUMNS: [Column; 3] = [
    col(
        "realisation",
        "1",
        "the realisation's index (its noise is drawn from the seed and this index)",
    ),
    col(
        "horizontal_m",
        "m",
        "its final horizontal (north, east) position error, the quantity of cep50_m and cep95_m",
    ),
    col(
        "position_m",
        "m",
        "its final 3-D position error, the quantity of sep50_m and sep95_m",
    ),
];

/// `finals.csv` of a run, written while it runs: one row per kept
/// realisation, in index order ([`crate::Observer::final_error`]), so that
/// memory does not grow with the realisations. Use it as (part of) the
/// run's observer, then [`FinalsCsv::finish`] it before the commit.
#[derive(Debug)]
pub struct FinalsCsv {
    out: std::sync::Mutex<(std::io::BufWriter<std::fs::File>, Option<std::io::Error>)>,
}

impl FinalsCsv {
    /// Creates `finals.csv` in the staged result and writes its header.
    pub fn new(dir: &mut ResultDir) -> Result<Self, RunError> {
        use std::io::Write as _;
        let mut w = std::io::BufWriter::new(dir.create("finals.csv")?);
        let names: Vec<&str> = FINALS_COLUMNS.iter().map(|c| c.name).collect();
        let err = writeln!(w, "{}", names.join(",")).err();
        Ok(Self {
            out: std::sync::Mutex::new((w, err)),
        })
    }

    /// Flushes the file to disk and stages its sidecar; the first write
    /// error, if any, is returned here.
    pub fn finish(self, dir: &mut ResultDir) -> Result<(), RunError> {
        use std::io::Write as _;
        let (mut w, err) = self
            .out
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let path = dir.0.target().join("finals.csv");
        let fail = |e: std::io::Error| RunError::Write {
            path: path.clone(),
            message: e.to_string(),
        };
        if let Some(e) = err {
            return Err(fail(e));
        }
        w.flush().map_err(&fail)?;
        w.get_ref().sync_all().map_err(&fail)?;
        dir.put(
            &columns_file("finals.csv"),
            columns_json(&FINALS_COLUMNS).as_bytes(),
        )
    }
}

impl crate::Observer for FinalsCsv {
    fn final_error(&self, index: u64, horizontal_m: f64, position_m: f64) {
        use std::io::Write as _;
        let mut g = self
            .out
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if g.1.is_none() {
            let (h, p) = (csv_num(horizontal_m), csv_num(position_m));
            if let Err(e) = writeln!(g.0, "{index},{h},{p}") {
                g.1 = Some(e);
            }
        }
    }
}

/// Stages `rms.csv`, then `summary.json` (last: in a file-by-file commit
/// it marks a complete result).
pub fn write_run(dir: &mut ResultDir, sc: &Scenario, mc: &MonteCarlo) -> Result<(), RunError> {
    let summary = super::summary::RunSummary::of(sc, mc).to_json();
    dir.put("rms.csv", rms_csv(mc).as_bytes())?;
    dir.put(
        &columns_file("rms.csv"),
        columns_json(&RMS_COLUMNS).as_bytes(),
    )?;
    dir.put("summary.json", summary.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column Earth mode writes has a unit on record (the CLI's
    /// sidecars would otherwise fail), and no name is listed twice.
    #[test]
    fn every_earth_mode_column_has_a_unit() {
        use crate::realdata::aided::{OUTAGE_COLUMNS, STATE_COLUMNS, UPDATE_COLUMNS};
        let files: [&[&str]; 9] = [
            &sins_logs::truth::COLUMNS,
            &super::super::logs::SENSOR_ERROR_COLUMNS,
            &sins_logs::imu::RATE_COLUMNS,
            &sins_logs::imu::INCREMENT_COLUMNS,
            &super::super::earth::GNSS_COLUMNS,
            &sins_logs::nav::COLUMNS,
            &sins_logs::nav::ERROR_COLUMNS,
            &OUTAGE_COLUMNS,
            &UPDATE_COLUMNS,
        ];
        for name in files.iter().copied().flatten().chain(&STATE_COLUMNS) {
            assert!(
                EARTH_COLUMNS.iter().any(|c| c.name == *name),
                "`{name}` has no unit on record"
            );
        }
        for (i, c) in EARTH_COLUMNS.iter().enumerate() {
            assert!(
                !EARTH_COLUMNS[..i].iter().any(|d| d.name == c.name),
                "`{}` twice",
                c.name
            );
        }
        let text = format!("{}\n1,2\n", OUTAGE_COLUMNS.join(","));
        assert!(earth_columns_json_of("outages.csv", &text).is_ok());
        assert!(earth_columns_json_of("x.csv", "t,nonsense\n").is_err());
    }
}
