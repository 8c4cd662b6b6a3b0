//! Runs over recorded logs on the rotating Earth.
//!
//! [`navigate`]: free-inertial navigation over an IMU log (rates or
//! increments, or a KF-GINS text), started from the first row of a truth
//! (CSV or KF-GINS text), with one output row per truth row: the IMU
//! interval that holds a truth epoch is split there (its increments
//! divided in proportion), so the solution is compared at the truth's own
//! times.

use std::path::Path;

pub mod aided;
pub mod align;
pub mod calibrate;

use nalgebra::Vector3;
use sins_attitude::{EulerAngles, error_angle};
use sins_logs::LogError;
use sins_logs::csv::CsvText;
use sins_logs::imu::{self, ImuReader, ImuRecord};
use sins_logs::nav::{COLUMNS, ERROR_COLUMNS};
use sins_logs::truth::{TruthReader, TruthRecord};
use sins_strapdown::mechanization::wgs84::{EarthNav, Increment, Mechanization};

use crate::monte_carlo::earth::increment_of;
use crate::scenario::EarthSettings;
use sins_attitude::wrap_deg;

/// Why a log run could not run.
#[derive(Debug, thiserror::Error)]
pub enum LogRunError {
    /// A file is malformed.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The inputs do not fit together or with the scenario.
    #[error("{0}")]
    Input(String),
    /// A stop was asked for ([`crate::stop`]) before the log's end.
    #[error("interrupted at {t_s:.3} s of the log: nothing was written")]
    Interrupted {
        /// The log time reached, s.
        t_s: f64,
    },
}

/// What a log run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRun {
    /// `nav.csv`.
    pub nav: String,
    /// `errors.csv` against the truth.
    pub errors: String,
    /// Things worth saying (gaps in the IMU log, truth rows outside it).
    pub warnings: Vec<String>,
    /// IMU samples used.
    pub imu_samples: u64,
}

/// How many IMU records are read ahead to learn the nominal interval and
/// check the units before navigating (the rest streams).
const LOOKAHEAD: usize = 400;

fn nav_state(t: &TruthRecord) -> EarthNav {
    let e = t.roll_pitch_yaw;
    EarthNav {
        pos: t.pos,
        vel: t.vel,
        att: EulerAngles {
            yaw: e.z,
            pitch: e.y,
            roll: e.x,
        }
        .to_quaternion(),
    }
}

struct Output {
    nav: CsvText,
    errors: CsvText,
    lever: Vector3<f64>,
}

impl Output {
    fn row(&mut self, s: &EarthNav, truth: &TruthRecord) {
        let e = s.euler();
        let ant = s.pos.offset_ned(&(s.att * self.lever));
        let nan = f64::NAN;
        self.nav.row(&[
            truth.t_gps_s.unwrap_or(truth.t),
            s.pos.lat_deg(),
            s.pos.lon_deg(),
            s.pos.h,
            s.vel.x,
            s.vel.y,
            s.vel.z,
            e.roll.to_degrees(),
            e.pitch.to_degrees(),
            wrap_deg(e.yaw.to_degrees()),
            ant.lat_deg(),
            ant.lon_deg(),
            ant.h,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            0.0,
            truth.t,
        ]);
        let tn = nav_state(truth);
        let er = tn.pos.ned_to(&s.pos);
        let ev = s.vel - tn.vel;
        self.errors.row(&[
            truth.t,
            er.x,
            er.y,
            er.z,
            ev.x,
            ev.y,
            ev.z,
            error_angle(&s.att.into_inner(), &tn.att.into_inner()).to_degrees(),
        ]);
    }
}

/// Truth rows one at a time, errors surfaced.
struct Rows<R: std::io::BufRead> {
    reader: TruthReader<R>,
    next: Option<TruthRecord>,
}

impl<R: std::io::BufRead> Rows<R> {
    fn peek(&mut self) -> Result<Option<&TruthRecord>, LogError> {
        if self.next.is_none() {
            self.next = self.reader.next().transpose()?;
        }
        Ok(self.next.as_ref())
    }

    fn take(&mut self) -> Result<Option<TruthRecord>, LogError> {
        self.peek()?;
        Ok(self.next.take())
    }
}

/// The free-inertial navigator between the truth's epochs.
struct Free {
    mech: Mechanization,
    s: EarthNav,
    /// The last increment (the next step's coning and sculling terms).
    prev: Increment,
    t_now: f64,
}

impl Free {
    /// Integrates `inc`, which ends at `t_k`, split at every truth epoch
    /// inside `(t_now, t_k]`, where a row is written.
    fn advance<R: std::io::BufRead>(
        &mut self,
        mut inc: Increment,
        t_k: f64,
        truth: &mut Rows<R>,
        out: &mut Output,
    ) -> Result<(), LogError> {
        while let Some(tr) = truth.peek()? {
            if tr.t > t_k {
                break;
            }
            let tr = truth.take()?.expect("peeked");
            if tr.t <= self.t_now {
                continue;
            }
            let (part, rest) = inc.split((tr.t - self.t_now) / (t_k - self.t_now));
            self.s = self.mech.step(&self.s, &self.prev, &part);
            self.prev = part;
            out.row(&self.s, &tr);
            self.t_now = tr.t;
            inc = rest;
        }
        if inc.dt > 0.0 {
            self.s = self.mech.step(&self.s, &self.prev, &inc);
            self.prev = inc;
            self.t_now = t_k;
        }
        Ok(())
    }
}

/// An error naming the `[log]` key of the first of `files` (key, path) that
/// is not a file one can open: the reader's own message would name the
/// path only.
pub(crate) fn missing_file<'a>(
    files: impl IntoIterator<Item = (&'a str, Option<&'a Path>)>,
) -> Result<(), LogRunError> {
    for (key, path) in files {
        let Some(p) = path else { continue };
        if let Err(e) = std::fs::File::open(p) {
            return Err(LogRunError::Input(format!("{key} = {}: {e}", p.display())));
        }
        if p.is_dir() {
            return Err(LogRunError::Input(format!(
                "{key} = {}: a directory, not a log file",
                p.display()
            )));
        }
    }
    Ok(())
}

/// The truth log and its first row, which must lie inside the IMU log
/// (whose first sample is at `t_first_imu`, with its time offset; `dt` its
/// interval).
fn open_truth(
    truth_path: &Path,
    t_first_imu: f64,
    dt: f64,
) -> Result<(Rows<std::io::BufReader<std::fs::File>>, TruthRecord), LogRunError> {
    let mut truth = Rows {
        reader: TruthReader::open(truth_path)?,
        next: None,
    };
    let Some(first) = truth.take()? else {
        return Err(LogRunError::Input(format!(
            "{}: no truth rows",
            truth_path.display()
        )));
    };
    if first.t < t_first_imu - dt {
        return Err(LogRunError::Input(format!(
            "the truth starts at t = {} s, before the IMU log ({} s with its time offset): \
             the first truth row must lie inside the IMU log (same time base, see imu.time_offset_s)",
            first.t, t_first_imu
        )));
    }
    Ok((truth, first))
}

/// Free-inertial navigation over `imu` started from the first row of
/// `truth` (see the module docs). The Earth settings give the
/// mechanization's vertical channel, the IMU's mount rotation and time
/// offset, and the antenna lever arm for the `ant_*` columns.
pub fn navigate(
    earth: &EarthSettings,
    imu_path: &Path,
    truth_path: &Path,
) -> Result<LogRun, LogRunError> {
    missing_file([("log.imu", Some(imu_path)), ("log.truth", Some(truth_path))])?;
    let mut reader = ImuReader::open(imu_path)?;
    let kind = reader.format().kind();
    let mut head: Vec<ImuRecord> = Vec::with_capacity(LOOKAHEAD);
    for r in reader.by_ref().take(LOOKAHEAD) {
        head.push(r?);
    }
    let check = imu::check(&head, kind, imu_path)?;
    let dt = check.dt;
    let off = earth.time_offset_s;
    let (mut truth, first) = open_truth(truth_path, head[0].t + off, dt)?;
    let mut out = Output {
        nav: CsvText::new(&COLUMNS),
        errors: CsvText::new(&ERROR_COLUMNS),
        lever: earth.lever_arm,
    };
    let mut free = Free {
        mech: earth.mechanization,
        s: nav_state(&first),
        prev: Increment::zero(dt),
        t_now: first.t,
    };
    out.row(&free.s, &first);
    let mut t_prev: Option<f64> = None;
    let (mut used, mut gaps, mut gap_s) = (0u64, 0usize, 0.0);
    for r in head.into_iter().map(Ok).chain(reader) {
        let r = r?;
        let t_k = r.t + off;
        let t_start = t_prev.unwrap_or(t_k - dt);
        t_prev = Some(t_k);
        if t_k - t_start > 2.0 * dt {
            gaps += 1;
            gap_s += t_k - t_start;
        }
        if t_k <= free.t_now {
            continue;
        }
        let z = [
            r.accel.x, r.accel.y, r.accel.z, r.gyro.x, r.gyro.y, r.gyro.z,
        ];
        let mut inc = increment_of(&z, kind, t_k - t_start).mounted(&earth.mount);
        if t_start < free.t_now {
            // Only the part after the current time.
            inc = inc.split((free.t_now - t_start) / (t_k - t_start)).1;
        }
        used += 1;
        free.advance(inc, t_k, &mut truth, &mut out)?;
        if truth.peek()?.is_none() {
            break;
        }
    }
    let mut left = 0;
    while truth.take()?.is_some() {
        left += 1;
    }
    let mut warnings = Vec::new();
    if left > 0 {
        warnings.push(format!(
            "{left} truth row(s) after the end of the IMU log were not navigated"
        ));
    }
    if gaps > 0 {
        warnings.push(format!(
            "{gaps} gap(s) longer than two sample intervals ({dt} s) in the IMU log, {gap_s:.3} s \
             in all; the navigator integrated across them"
        ));
    }
    Ok(LogRun {
        nav: out.nav.into_string(),
        errors: out.errors.into_string(),
        warnings,
        imu_samples: used,
    })
}
