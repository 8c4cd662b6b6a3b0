//! Truth trajectories: the project's CSV and the KF-GINS truth text.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;
use sins_earth::Geodetic;

use crate::error::LogError;
use crate::lines::{Increasing, Lines, csv_delimiter, header_columns, numbers};

/// Header of a truth CSV (`t_gps_s` optional): time (s), GPS time (s since
/// 1980-01-06, continuous), geodetic position (degrees, m), NED velocity
/// (m/s), roll, pitch, yaw (degrees, Z-Y-X).
pub const COLUMNS: [&str; 11] = [
    "t",
    "t_gps_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

/// Seconds in a GPS week.
pub const WEEK_S: f64 = 604_800.0;

/// One truth epoch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthRecord {
    /// Time, s, in the base of the IMU log it goes with.
    pub t: f64,
    /// GPS time, s since 1980-01-06, when the file gives it.
    pub t_gps_s: Option<f64>,
    /// Position.
    pub pos: Geodetic,
    /// NED velocity, m/s.
    pub vel: Vector3<f64>,
    /// Roll, pitch, yaw, rad.
    pub roll_pitch_yaw: Vector3<f64>,
}

/// Which format a truth file was recognised as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TruthFormat {
    /// The project's CSV.
    Csv,
    /// KF-GINS truth text: week, seconds of week, lat, lon, h, vN, vE, vD,
    /// roll, pitch, yaw (degrees); `t` is the seconds of week (the base of
    /// KF-GINS IMU files).
    KfGins,
}

/// A streaming truth reader.
pub struct TruthReader<R> {
    lines: Lines<R>,
    format: TruthFormat,
    /// The CSV's delimiter (`,`, `;` or a tab).
    delim: char,
    cols: Vec<Option<usize>>,
    names: Vec<String>,
    pending: Option<(usize, String)>,
    last_t: Increasing,
}

impl TruthReader<BufReader<File>> {
    /// Opens and recognises a truth file.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let f = File::open(path).map_err(|e| LogError::at(path, None, e.to_string()))?;
        Self::new(BufReader::new(f), path)
    }
}

impl<R: BufRead> TruthReader<R> {
    /// Recognises the format from the first line: a CSV header with the
    /// truth columns, or eleven whitespace-separated numbers (KF-GINS).
    pub fn new(reader: R, path: &Path) -> Result<Self, LogError> {
        let mut lines = Lines::new(reader, path);
        let Some(first) = lines.next_line() else {
            return Err(LogError::at(path, None, "the file is empty"));
        };
        let (n, text) = first?;
        if let Some(delim) = csv_delimiter(&text) {
            let (names, cols) =
                header_columns(&text, delim, &COLUMNS, "t_gps_s", "truth", path, n)?;
            return Ok(Self {
                lines,
                format: TruthFormat::Csv,
                delim,
                cols,
                names,
                pending: None,
                last_t: Increasing::default(),
            });
        }
        if text.split_whitespace().count() == 11 && numbers(&text, None, &[], path, n).is_ok() {
            let names = [
                "week",
                "seconds of week",
                "lat",
                "lon",
                "h",
                "vN",
                "vE",
                "vD",
                "roll",
                "pitch",
                "yaw",
            ]
            .map(str::to_owned)
            .to_vec();
            return Ok(Self {
                lines,
                format: TruthFormat::KfGins,
                delim: ' ',
                cols: Vec::new(),
                names,
                pending: Some((n, text)),
                last_t: Increasing::default(),
            });
        }
        Err(LogError::at(
            path,
            Some(n),
            format!(
                "not a truth file: expected the CSV header {} or eleven numbers per line \
                 (KF-GINS: week, seconds, lat, lon, h, vN, vE, vD, roll, pitch, yaw); found `{text}`",
                COLUMNS.join(",")
            ),
        ))
    }

    /// The format recognised.
    #[must_use]
    pub fn format(&self) -> TruthFormat {
        self.format
    }

    fn record(&mut self, n: usize, text: &str) -> Result<TruthRecord, LogError> {
        let path = self.lines.path();
        let sep = match self.format {
            TruthFormat::Csv => Some(self.delim),
            TruthFormat::KfGins => None,
        };
        let v = numbers(text, sep, &self.names, path, n)?;
        if v.len() < self.names.len() {
            return Err(LogError::at(
                path,
                Some(n),
                format!("{} values, {} expected", v.len(), self.names.len()),
            ));
        }
        let get = |name: &str| -> f64 {
            let i = COLUMNS.iter().position(|c| *c == name).expect("a column");
            self.cols[i].map_or(f64::NAN, |j| v[j])
        };
        let (t, t_gps, rest) = match self.format {
            TruthFormat::Csv => (
                get("t"),
                self.cols[1].map(|j| v[j]),
                [
                    get("lat_deg"),
                    get("lon_deg"),
                    get("h_m"),
                    get("vn_mps"),
                    get("ve_mps"),
                    get("vd_mps"),
                    get("roll_deg"),
                    get("pitch_deg"),
                    get("yaw_deg"),
                ],
            ),
            TruthFormat::KfGins => (
                v[1],
                Some(v[0] * WEEK_S + v[1]),
                [v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10]],
            ),
        };
        if !(-90.0..=90.0).contains(&rest[0]) {
            return Err(LogError::at(
                path,
                Some(n),
                format!(
                    "latitude {} is not in [−90°, 90°] (degrees expected)",
                    rest[0]
                ),
            ));
        }
        let r = TruthRecord {
            t,
            t_gps_s: t_gps,
            pos: Geodetic::from_degrees(rest[0], rest[1], rest[2]),
            vel: Vector3::new(rest[3], rest[4], rest[5]),
            roll_pitch_yaw: Vector3::new(rest[6], rest[7], rest[8]).map(f64::to_radians),
        };
        self.last_t.check(r.t, n, "time stamp", path)?;
        Ok(r)
    }
}

impl<R: BufRead> Iterator for TruthReader<R> {
    type Item = Result<TruthRecord, LogError>;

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

/// Reads a whole truth file.
pub fn read(path: &Path) -> Result<(TruthFormat, Vec<TruthRecord>), LogError> {
    let r = TruthReader::open(path)?;
    let f = r.format();
    let v = r.collect::<Result<Vec<_>, _>>()?;
    if v.is_empty() {
        return Err(LogError::at(path, None, "no truth rows"));
    }
    Ok((f, v))
}
