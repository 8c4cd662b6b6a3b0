//! IMU logs: the project's CSVs (rates or increments) and the KF-GINS text.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;

use crate::error::LogError;
use crate::lines::{Increasing, Lines, csv_delimiter, csv_names, numbers};

/// Header of a rates CSV: `t` (s), specific force (m/s²), rate (rad/s),
/// sensor or body axes FRD.
pub const RATE_COLUMNS: [&str; 7] = ["t", "fx", "fy", "fz", "wx", "wy", "wz"];
/// Header of an increments CSV: `t` (s, the end of the interval), angle
/// increments (rad), velocity increments (m/s).
pub const INCREMENT_COLUMNS: [&str; 7] = ["t", "dthx", "dthy", "dthz", "dvx", "dvy", "dvz"];

/// What the numbers of a record are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImuKind {
    /// Specific force (m/s²) and rate (rad/s) at the sample time.
    Rates,
    /// Velocity (m/s) and angle (rad) increments over the interval ending
    /// at the sample time.
    Increments,
}

/// Which file format a log was recognised as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImuFormat {
    /// The project's CSV with a header line.
    Csv(ImuKind),
    /// KF-GINS / awesome-gins-datasets text: seven whitespace-separated
    /// numbers per line (GPS seconds of week, Δθ x y z, Δv x y z), no header.
    KfGins,
}

impl ImuFormat {
    /// The kind of numbers it holds.
    #[must_use]
    pub fn kind(self) -> ImuKind {
        match self {
            Self::Csv(k) => k,
            Self::KfGins => ImuKind::Increments,
        }
    }
}

/// The optional column of the project's IMU CSV (rates or increments) with
/// an odometer's forward speed at the sample, m/s.
pub const ODOMETER_COLUMN: &str = "odo_mps";

/// One IMU sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuRecord {
    /// Time stamp, s (the end of the interval for increments).
    pub t: f64,
    /// Accelerometers: specific force (m/s²) or velocity increment (m/s).
    pub accel: Vector3<f64>,
    /// Gyros: rate (rad/s) or angle increment (rad).
    pub gyro: Vector3<f64>,
    /// An odometer's forward speed at the sample, m/s (the optional
    /// [`ODOMETER_COLUMN`]).
    pub odo: Option<f64>,
}

/// A streaming IMU reader: one [`ImuRecord`] per data line.
pub struct ImuReader<R> {
    lines: Lines<R>,
    format: ImuFormat,
    /// The CSV's delimiter (`,`, `;` or a tab).
    delim: char,
    /// Column indices of t, accel xyz, gyro xyz (CSV), and the header names.
    cols: [usize; 7],
    /// The odometer column, if any.
    odo: Option<usize>,
    names: Vec<String>,
    pending: Option<(usize, String)>,
    last_t: Increasing,
}

impl ImuReader<BufReader<File>> {
    /// Opens and recognises an IMU log.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let f = File::open(path).map_err(|e| LogError::at(path, None, e.to_string()))?;
        Self::new(BufReader::new(f), path)
    }
}

/// The kind of a CSV IMU log and its columns of t, accel xyz, gyro xyz in
/// the header `names` (line `n` of `path`, `text`).
fn csv_columns(
    names: &[String],
    text: &str,
    path: &Path,
    n: usize,
) -> Result<(ImuKind, [usize; 7]), LogError> {
    let find = |cols: &[&str]| -> Option<[usize; 7]> {
        let mut out = [0; 7];
        for (o, c) in out.iter_mut().zip(cols) {
            *o = names.iter().position(|n| n == c)?;
        }
        Some(out)
    };
    if let Some(m) = crate::lines::repeated_name(names) {
        return Err(LogError::at(path, Some(n), m));
    }
    let (kind, cols) = match (find(&RATE_COLUMNS), find(&INCREMENT_COLUMNS)) {
        (Some(_), Some(_)) => {
            return Err(LogError::at(
                path,
                Some(n),
                format!(
                    "the header names both the rate columns ({}) and the increment columns ({}): \
                     keep one set",
                    RATE_COLUMNS[1..].join(","),
                    INCREMENT_COLUMNS[1..].join(",")
                ),
            ));
        }
        (Some(c), None) => (ImuKind::Rates, c),
        (None, Some(c)) => (ImuKind::Increments, c),
        (None, None) => {
            return Err(LogError::at(
                path,
                Some(n),
                format!(
                    "not an IMU header: expected the columns {} (rates) or {} (increments), found `{text}`",
                    RATE_COLUMNS.join(","),
                    INCREMENT_COLUMNS.join(",")
                ),
            ));
        }
    };
    // Records are t, accel, gyro: the increment header lists the
    // gyros first.
    let cols = match kind {
        ImuKind::Rates => cols,
        ImuKind::Increments => [
            cols[0], cols[4], cols[5], cols[6], cols[1], cols[2], cols[3],
        ],
    };
    Ok((kind, cols))
}

impl<R: BufRead> ImuReader<R> {
    /// Recognises the format from the first line that is not blank or a
    /// comment: a CSV header naming the rate or increment columns, or seven
    /// whitespace-separated numbers (KF-GINS).
    pub fn new(reader: R, path: &Path) -> Result<Self, LogError> {
        let mut lines = Lines::new(reader, path);
        let Some(first) = lines.next_line() else {
            return Err(LogError::at(path, None, "the file is empty"));
        };
        let (n, text) = first?;
        if let Some(delim) = csv_delimiter(&text) {
            let names = csv_names(&text, delim);
            let (kind, cols) = csv_columns(&names, &text, path, n)?;
            let odo = names.iter().position(|n| n == ODOMETER_COLUMN);
            return Ok(Self {
                lines,
                format: ImuFormat::Csv(kind),
                delim,
                cols,
                odo,
                names,
                pending: None,
                last_t: Increasing::default(),
            });
        }
        let fields = text.split_whitespace().count();
        if fields == 7 && numbers(&text, None, &[], path, n).is_ok() {
            let names = [
                "seconds of week",
                "dthx",
                "dthy",
                "dthz",
                "dvx",
                "dvy",
                "dvz",
            ]
            .map(str::to_owned)
            .to_vec();
            // KF-GINS order: t, Δθ, Δv → t, accel (Δv), gyro (Δθ).
            return Ok(Self {
                lines,
                format: ImuFormat::KfGins,
                delim: ' ',
                cols: [0, 4, 5, 6, 1, 2, 3],
                odo: None,
                names,
                pending: Some((n, text)),
                last_t: Increasing::default(),
            });
        }
        Err(LogError::at(
            path,
            Some(n),
            format!(
                "not an IMU log: expected a CSV header ({} or {}) or seven numbers per line \
                 (KF-GINS: seconds of week, Δθ x y z, Δv x y z); found `{text}`",
                RATE_COLUMNS.join(","),
                INCREMENT_COLUMNS.join(",")
            ),
        ))
    }

    /// The format recognised.
    #[must_use]
    pub fn format(&self) -> ImuFormat {
        self.format
    }

    fn record(&mut self, n: usize, text: &str) -> Result<ImuRecord, LogError> {
        let path = self.lines.path();
        let sep = match self.format {
            ImuFormat::Csv(_) => Some(self.delim),
            ImuFormat::KfGins => None,
        };
        let v = numbers(text, sep, &self.names, path, n)?;
        if v.len() < self.names.len() {
            return Err(LogError::at(
                path,
                Some(n),
                format!("{} values, {} expected", v.len(), self.names.len()),
            ));
        }
        let c = &self.cols;
        let r = ImuRecord {
            t: v[c[0]],
            accel: Vector3::new(v[c[1]], v[c[2]], v[c[3]]),
            gyro: Vector3::new(v[c[4]], v[c[5]], v[c[6]]),
            odo: self.odo.map(|k| v[k]),
        };
        self.last_t.check(r.t, n, "time stamp", path)?;
        Ok(r)
    }
}

impl<R: BufRead> Iterator for ImuReader<R> {
    type Item = Result<ImuRecord, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        let (n, text) = match self.pending.take() {
            Some(p) => p,
            None => match self.lines.next_line()? {
                Ok(p) => p,
                Err(e) => return Some(Err(e)),
            },
        };
        Some(self.record(n, &text))
    }
}

/// What [`check`] found in a whole log.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuCheck {
    /// The nominal sample interval: the median interval, s.
    pub dt: f64,
    /// Intervals longer than twice the nominal one: `(index of the sample
    /// after the gap, gap length s)`.
    pub gaps: Vec<(usize, f64)>,
    /// Things worth saying that are not errors.
    pub warnings: Vec<String>,
}

/// Checks a whole log that the per-line checks cannot: the nominal
/// interval, gaps (reported; the navigator integrates across them with the
/// interval the time stamps give), and accelerometers in g instead of SI (a
/// mean specific-force norm near 1 over the first second is an error).
pub fn check(records: &[ImuRecord], kind: ImuKind, path: &Path) -> Result<ImuCheck, LogError> {
    if records.len() < 2 {
        return Err(LogError::at(
            path,
            None,
            format!("{} sample(s): at least two are needed", records.len()),
        ));
    }
    let mut dts: Vec<f64> = records.windows(2).map(|w| w[1].t - w[0].t).collect();
    let gaps_raw = dts.clone();
    dts.sort_by(f64::total_cmp);
    let dt = dts[dts.len() / 2];
    let gaps: Vec<(usize, f64)> = gaps_raw
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > 2.0 * dt)
        .map(|(i, d)| (i + 1, *d))
        .collect();
    let mut warnings = Vec::new();
    if !gaps.is_empty() {
        let total: f64 = gaps.iter().map(|g| g.1).sum();
        warnings.push(format!(
            "{} gap(s) longer than two sample intervals ({dt} s), {total:.3} s in all; the first \
             after sample {} ({:.3} s); the navigator integrates across them",
            gaps.len(),
            gaps[0].0,
            gaps[0].1
        ));
    }
    // Mean specific-force norm over the first second.
    let n = records
        .iter()
        .take_while(|r| r.t - records[0].t <= 1.0)
        .count()
        .max(2);
    let mean: f64 = records[..n.min(records.len())]
        .iter()
        .map(|r| match kind {
            ImuKind::Rates => r.accel.norm(),
            ImuKind::Increments => r.accel.norm() / dt,
        })
        .sum::<f64>()
        / n.min(records.len()) as f64;
    if (0.5..1.5).contains(&mean) {
        return Err(LogError::at(
            path,
            None,
            format!(
                "the accelerometers look like g, not m/s²: their mean norm over the first second is \
                 {mean:.3} (9.8 expected at rest); multiply them by 9.80665 first"
            ),
        ));
    }
    if !(2.0..40.0).contains(&mean) {
        warnings.push(format!(
            "the mean specific-force norm over the first second is {mean:.3} m/s² (9.8 at rest): \
             check the accelerometer units and columns"
        ));
    }
    Ok(ImuCheck { dt, gaps, warnings })
}

/// Reads a whole IMU log with every check: the records, their format and
/// what [`check`] found.
pub fn read(path: &Path) -> Result<(ImuFormat, Vec<ImuRecord>, ImuCheck), LogError> {
    let reader = ImuReader::open(path)?;
    let format = reader.format();
    let records = reader.collect::<Result<Vec<_>, _>>()?;
    let c = check(&records, format.kind(), path)?;
    Ok((format, records, c))
}
