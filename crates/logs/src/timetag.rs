//! A raw IMU CSV with its RTKLIB TIMETAG file (the logger of RTKLIB demo5,
//! as in rtklibexplorer's drive logs).
//!
//! The CSV has no header; each line is `ax, ay, az` (g), `gx, gy, gz`
//! (°/s) in the IMU's own axes and `t_ms`, the logger's milliseconds since
//! power-up. Its first and last lines can be partial (the logger was
//! started and stopped mid-line) and are skipped. The TIMETAG file maps the
//! log to GPS time: a 60-byte ASCII header starting `TIMETAG RTKLIB`, then
//! little-endian `u32 tick_f`, `u32 time` (whole seconds of GPS time
//! written as a Unix-style epoch), `f64 sec` (the fraction), then records
//! of (`u32` tick in ms, `u32` byte offset into the CSV). The log starts at
//! `time + sec` and ends the last record's tick later; the IMU times are
//! mapped linearly between the two, as the data's publisher does:
//! `t = start + (t_ms − t_ms[0]) (end − start) / (t_ms[last] − t_ms[0])`
//! (the logger's millisecond clock drifts against GPS time: 292 ppm on the
//! drive of `data/drive_0708`).
//!
//! The result: rates in SI (m/s² with g0 = 9.80665 m/s², rad/s), sensor
//! axes, stamped in seconds since the log's start, whose GPS time the tag
//! gives.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;

use crate::error::LogError;
use crate::imu::ImuRecord;

/// Seconds from 1970-01-01 to 1980-01-06 (the GPS epoch), counted without
/// leap seconds as GPS time is.
pub const GPS_EPOCH_UNIX_S: f64 = 315_964_800.0;
/// Standard gravity, the unit `g` of the accelerometer columns.
pub const G0: f64 = 9.806_65;

/// What the TIMETAG file says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeTag {
    /// The log's start, GPS seconds since 1980-01-06.
    pub start_gps_s: f64,
    /// Its length (the last record's tick), s.
    pub duration_s: f64,
    /// Records in the tag file.
    pub records: usize,
}

/// Reads a TIMETAG file: its header and its last record (the file is not
/// read whole).
pub fn read_tag(path: &Path) -> Result<TimeTag, LogError> {
    use std::io::{Read, Seek, SeekFrom};
    let io = |e: std::io::Error| LogError::at(path, None, e.to_string());
    let err = |m: &str| LogError::at(path, None, m.to_owned());
    let mut f = File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    let mut b = [0u8; 76];
    if len < 84 || f.read_exact(&mut b).is_err() || !b.starts_with(b"TIMETAG RTKLIB") {
        return Err(err(
            "not an RTKLIB TIMETAG file (it must start with `TIMETAG RTKLIB` and hold at least one record)",
        ));
    }
    let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let time = f64::from(u32_at(&b, 64));
    let mut fr = [0u8; 8];
    fr.copy_from_slice(&b[68..76]);
    let sec = f64::from_le_bytes(fr);
    if !(0.0..1.0).contains(&sec) {
        return Err(err("the start's fraction of a second is not in [0, 1)"));
    }
    let body = len - 76;
    if body % 8 != 0 {
        return Err(err(
            "the records after the header are not whole (8 bytes each)",
        ));
    }
    let mut last = [0u8; 8];
    f.seek(SeekFrom::End(-8)).map_err(io)?;
    f.read_exact(&mut last).map_err(io)?;
    if u32_at(&last, 0) == 0 {
        return Err(err(
            "the last record's tick is 0 ms: the TIMETAG covers no time (a log stopped at \
             once, or a damaged file)",
        ));
    }
    Ok(TimeTag {
        start_gps_s: (time - GPS_EPOCH_UNIX_S) + sec,
        duration_s: f64::from(u32_at(&last, 0)) / 1000.0,
        records: usize::try_from(body / 8).unwrap_or(usize::MAX),
    })
}

/// One data line: the six readings and `t_ms`, or a message.
fn parse(line: &str) -> Result<([f64; 6], f64), String> {
    let mut v = [0.0; 7];
    let mut n = 0;
    for f in line.split(',') {
        if n == 7 {
            n += 1;
            break;
        }
        v[n] = f
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("`{line}` is not seven numbers"))?;
        n += 1;
    }
    if n != 7 || !v.iter().all(|x| x.is_finite()) {
        return Err(format!(
            "`{line}`: expected ax, ay, az (g), gx, gy, gz (°/s), t_ms"
        ));
    }
    Ok(([v[0], v[1], v[2], v[3], v[4], v[5]], v[6]))
}

/// The lines of a file, numbered, each at most [`crate::MAX_LINE`] bytes
/// (read a line at a time, never more than that limit: a file without line
/// ends is refused after [`crate::MAX_LINE`] bytes). The last line may lack
/// its end of line: the logger's last line is skipped anyway.
fn lines(
    path: &Path,
) -> Result<impl Iterator<Item = Result<(usize, String), LogError>> + use<>, LogError> {
    use std::io::Read;
    let f = File::open(path).map_err(|e| LogError::at(path, None, e.to_string()))?;
    let path = path.to_owned();
    let mut reader = BufReader::new(f);
    let mut number = 0;
    let mut done = false;
    Ok(std::iter::from_fn(move || {
        if done {
            return None;
        }
        number += 1;
        let mut buf = Vec::new();
        let n = match (&mut reader)
            .take(crate::MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut buf)
        {
            Ok(n) => n,
            Err(e) => {
                done = true;
                return Some(Err(LogError::at(&path, Some(number), e.to_string())));
            }
        };
        if n == 0 {
            return None;
        }
        if buf.len() > crate::MAX_LINE {
            done = true;
            return Some(Err(LogError::at(
                &path,
                Some(number),
                format!(
                    "the line is longer than {} bytes: not an IMU log of this kind",
                    crate::MAX_LINE
                ),
            )));
        }
        while matches!(buf.last(), Some(b'\n' | b'\r')) {
            buf.pop();
        }
        match String::from_utf8(buf) {
            Ok(l) => Some(Ok((number, l))),
            Err(_) => {
                done = true;
                Some(Err(LogError::at(
                    &path,
                    Some(number),
                    "not text (invalid UTF-8)",
                )))
            }
        }
    }))
}

/// What a first pass over the CSV finds.
#[derive(Clone, Copy, Debug)]
struct Survey {
    /// Line numbers of the first and last kept data lines.
    first_line: usize,
    last_line: usize,
    /// Their `t_ms`.
    m0: f64,
    m1: f64,
    /// Kept lines, and those that repeat the previous one.
    rows: usize,
    repeats: usize,
}

fn survey(csv: &Path) -> Result<Survey, LogError> {
    // The number of lines first: the last one is skipped.
    let mut total = 0;
    for l in lines(csv)? {
        l?;
        total += 1;
    }
    if total < 4 {
        return Err(LogError::at(
            csv,
            None,
            "fewer than four lines: no IMU data",
        ));
    }
    let (mut m0, mut m1) = (f64::NAN, f64::NAN);
    let (mut rows, mut repeats) = (0, 0);
    let mut prev: Option<([f64; 6], f64)> = None;
    for l in lines(csv)? {
        let (n, text) = l?;
        if n == 1 || n == total {
            continue;
        }
        let (v, ms) = parse(&text).map_err(|m| LogError::at(csv, Some(n), m))?;
        if let Some((pv, pm)) = prev {
            if ms <= pm {
                return Err(LogError::at(
                    csv,
                    Some(n),
                    format!("t_ms {ms} does not increase (previous {pm})"),
                ));
            }
            if pv == v {
                repeats += 1;
            }
        } else {
            m0 = ms;
        }
        m1 = ms;
        rows += 1;
        prev = Some((v, ms));
    }
    Ok(Survey {
        first_line: 2,
        last_line: total - 1,
        m0,
        m1,
        rows,
        repeats,
    })
}

/// A raw IMU CSV with its TIMETAG as a stream of records (see the module
/// docs): one pass over the file finds its span and its repeated rows, a
/// second streams the records, so a log of any size needs the memory of a
/// line.
pub struct TimetagReader {
    lines: Box<dyn Iterator<Item = Result<(usize, String), LogError>>>,
    csv: std::path::PathBuf,
    survey: Survey,
    repeats: Repeats,
    /// Seconds per logger millisecond.
    k: f64,
    /// Respaced: the step between kept samples, ms.
    step: f64,
    kept: usize,
    prev: Option<[f64; 6]>,
}

impl TimetagReader {
    /// Opens the pair; returns the reader, the tag and how many rows repeat
    /// the previous one.
    pub fn open(
        csv: &Path,
        tag: &Path,
        repeats: Repeats,
    ) -> Result<(Self, TimeTag, usize), LogError> {
        let tt = read_tag(tag)?;
        let survey = survey(csv)?;
        let k = tt.duration_s / (survey.m1 - survey.m0);
        let unique = survey.rows - survey.repeats;
        let step = (survey.m1 - survey.m0) / (unique.max(2) - 1) as f64;
        let r = Self {
            lines: Box::new(lines(csv)?),
            csv: csv.to_owned(),
            survey,
            repeats,
            k,
            step,
            kept: 0,
            prev: None,
        };
        Ok((r, tt, survey.repeats))
    }
}

impl Iterator for TimetagReader {
    type Item = Result<ImuRecord, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let (n, text) = match self.lines.next()? {
                Ok(l) => l,
                Err(e) => return Some(Err(e)),
            };
            if n < self.survey.first_line {
                continue;
            }
            if n > self.survey.last_line {
                return None;
            }
            let (v, ms) = match parse(&text) {
                Ok(x) => x,
                Err(m) => return Some(Err(LogError::at(&self.csv, Some(n), m))),
            };
            let repeat = self.prev == Some(v);
            self.prev = Some(v);
            let t = match self.repeats {
                Repeats::Keep => (ms - self.survey.m0) * self.k,
                Repeats::Respace if repeat => continue,
                Repeats::Respace => {
                    let unique = self.survey.rows - self.survey.repeats;
                    let m = if self.kept + 1 == unique {
                        self.survey.m1
                    } else {
                        self.survey.m0 + self.kept as f64 * self.step
                    };
                    (m - self.survey.m0) * self.k
                }
            };
            self.kept += 1;
            return Some(Ok(ImuRecord {
                t,
                accel: Vector3::new(v[0], v[1], v[2]) * G0,
                gyro: Vector3::new(v[3], v[4], v[5]).map(f64::to_radians),
                odo: None,
            }));
        }
    }
}

/// What to do with a row that repeats the previous one exactly (all six
/// readings): a logger that polls an IMU whose own sample clock is a
/// little slower than the polling reads some samples twice.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Repeats {
    /// Keep every row at its logger time stamp (each rate held over the
    /// interval since the previous row).
    #[default]
    Keep,
    /// Drop the repeated rows and space the remaining samples evenly over
    /// the log's span: the IMU's own samples are evenly spaced, and the
    /// logger's stamps say when a sample was read, not when it was made.
    Respace,
}

/// Reads the raw CSV with its TIMETAG whole: rate records in SI, stamped in
/// seconds since the log's start (`TimeTag::start_gps_s`; kept apart, so
/// the stamps keep their precision: a GPS time of 1.4e9 s has a unit in the
/// last place of 0.24 µs). Returns the records, the tag, and how many rows
/// repeated the previous one (dropped with [`Repeats::Respace`]).
pub fn read(
    csv: &Path,
    tag: &Path,
    repeats: Repeats,
) -> Result<(Vec<ImuRecord>, TimeTag, usize), LogError> {
    let (r, tt, n) = TimetagReader::open(csv, tag, repeats)?;
    Ok((r.collect::<Result<Vec<_>, _>>()?, tt, n))
}
