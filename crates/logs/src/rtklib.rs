//! RTKLIB solution files (`.pos`), as `rnx2rtkp` and RTKNAVI write them.
//!
//! A `%` header (the last `%` line before the data names the columns), then
//! one epoch per line: the time (`yyyy/mm/dd hh:mm:ss.sss` in GPST, or GPS
//! week and seconds of week), the position — latitude, longitude in decimal
//! degrees and ellipsoidal height, or ECEF `x y z` — the quality `Q`
//! (1 fix, 2 float, 3 SBAS, 4 DGPS, 5 single, 6 PPP), the number of
//! satellites, the standard deviations and covariances (`sdn sde sdu sdne
//! sdeu sdun`, or `sdx sdy sdz sdxy sdyz sdzx`; RTKLIB writes a covariance
//! `c` as `sign(c) √|c|`), the age and ratio, and — in RTKLIB demo5 — the
//! velocity (`vn ve vu`, north-east-**up**, or `vx vy vz` ECEF) with its own
//! six deviations. Everything is returned in NED: the up components change
//! sign, ECEF ones are rotated into the local frame.
//!
//! Times in UTC or JST and latitudes in degrees-minutes-seconds are refused
//! with a message saying how to re-export.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use sins_earth::Geodetic;

use crate::error::LogError;
use crate::lines::{Increasing, Lines};

/// GPS seconds since 1980-01-06T00:00:00 of a GPST calendar date and time.
///
/// ```
/// // The GPS epoch, and one week later.
/// assert_eq!(sins_logs::rtklib::gps_seconds(1980, 1, 6, 0, 0, 0.0), 0.0);
/// assert_eq!(sins_logs::rtklib::gps_seconds(1980, 1, 13, 0, 0, 0.0), 604_800.0);
/// ```
#[must_use]
pub fn gps_seconds(year: i64, month: i64, day: i64, hour: i64, minute: i64, second: f64) -> f64 {
    // Days from the civil date (proleptic Gregorian; H. Hinnant's algorithm).
    let days = |y: i64, m: i64, d: i64| -> i64 {
        let y = if m <= 2 { y - 1 } else { y };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let doy = (153 * (m + if m > 2 { -3 } else { 9 }) + 2) / 5 + d - 1;
        let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
        era * 146_097 + doe
    };
    let d = days(year, month, day) - days(1980, 1, 6);
    (d * 86_400 + hour * 3600 + minute * 60) as f64 + second
}

/// The days of month `m` (1–12) of year `y` (Gregorian).
fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        4 | 6 | 9 | 11 => 30,
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        _ => 31,
    }
}

/// The solution quality `Q`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quality {
    /// 1: RTK fixed.
    Fix,
    /// 2: RTK float.
    Float,
    /// 3: SBAS.
    Sbas,
    /// 4: DGPS.
    Dgps,
    /// 5: single point.
    Single,
    /// 6: PPP.
    Ppp,
    /// The file does not say (KF-GINS text, the project's CSV).
    Unknown,
}

impl Quality {
    fn from_code(q: f64) -> Option<Self> {
        Some(match q.round() as i64 {
            1 => Self::Fix,
            2 => Self::Float,
            3 => Self::Sbas,
            4 => Self::Dgps,
            5 => Self::Single,
            6 => Self::Ppp,
            _ => return None,
        })
    }
}

/// One GNSS solution epoch, in NED.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssRecord {
    /// Time stamp in the file's base ([`crate::gnss::TimeBase`]): for
    /// `.pos` files GPS seconds since 1980-01-06 (continuous).
    pub t: f64,
    /// The antenna's position.
    pub pos: Geodetic,
    /// Its covariance in the local NED frame, m².
    pub pos_cov: Matrix3<f64>,
    /// The solution's quality.
    pub quality: Quality,
    /// Satellites used.
    pub satellites: u32,
    /// NED velocity and its covariance, when the file has them.
    pub vel: Option<(Vector3<f64>, Matrix3<f64>)>,
}

/// The covariance of RTKLIB's `sd1 sd2 sd3 sd12 sd23 sd31` (each `sign(c)√|c|`).
fn covariance(s: &[f64]) -> Matrix3<f64> {
    let c = |v: f64| v.signum() * v * v;
    let (xx, yy, zz) = (s[0] * s[0], s[1] * s[1], s[2] * s[2]);
    let (xy, yz, zx) = (c(s[3]), c(s[4]), c(s[5]));
    Matrix3::new(xx, xy, zx, xy, yy, yz, zx, yz, zz)
}

/// NEU → NED for a vector and a covariance.
fn neu_to_ned(v: Vector3<f64>, c: Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    (t * v, t * c * t)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Time {
    Calendar,
    WeekSeconds,
}

/// A streaming `.pos` reader.
pub struct PosReader<R> {
    lines: Lines<R>,
    /// Fields per epoch line by the column header (its names, the time's
    /// one name counting twice: date and time, or week and seconds).
    fields: usize,
    /// The header's line number.
    header_line: usize,
    ecef: bool,
    time: Option<Time>,
    velocity: bool,
    last_t: Increasing,
}

impl PosReader<BufReader<File>> {
    /// Opens a `.pos` file.
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let f = File::open(path).map_err(|e| LogError::at(path, None, e.to_string()))?;
        Self::new(BufReader::new(f), path)
    }
}

impl<R: BufRead> PosReader<R> {
    /// Reads the header (the `%` lines): the position kind (geodetic or
    /// ECEF), the time system, whether velocities follow.
    pub fn new(mut reader: R, path: &Path) -> Result<Self, LogError> {
        // The header is read here directly: `Lines` skips `%` lines.
        let mut header = String::new();
        let mut header_line = 0;
        let mut line = String::new();
        let mut n = 0;
        loop {
            let buf = reader
                .fill_buf()
                .map_err(|e| LogError::at(path, None, e.to_string()))?;
            if buf.first() != Some(&b'%') {
                break;
            }
            line.clear();
            let got = std::io::Read::take(&mut reader, crate::MAX_LINE as u64)
                .read_line(&mut line)
                .map_err(|e| LogError::at(path, Some(n + 1), e.to_string()))?;
            if got == 0 {
                break;
            }
            n += 1;
            if line.contains("GPST") || line.contains("UTC") || line.contains("JST") {
                header = line.trim().to_owned();
                header_line = n;
            }
        }
        if header.is_empty() {
            return Err(LogError::at(
                path,
                None,
                "no RTKLIB column header (a `%` line naming GPST and the position columns): not a .pos file",
            ));
        }
        if header.contains("UTC") || header.contains("JST") {
            return Err(LogError::at(
                path,
                None,
                "the solution times are in UTC or JST: re-export the solution with GPST times (RTKLIB: time format GPST)",
            ));
        }
        if header.contains("latitude(d'\")") || header.contains("(dms)") {
            return Err(LogError::at(
                path,
                None,
                "latitudes and longitudes in degrees-minutes-seconds: re-export in decimal degrees",
            ));
        }
        let ecef = header.contains("x-ecef");
        if !ecef && !header.contains("latitude(deg)") {
            return Err(LogError::at(
                path,
                None,
                format!("the column header `{header}` names neither latitude(deg) nor x-ecef(m)"),
            ));
        }
        let velocity = header.contains("vn(m/s)") || header.contains("vx-ecef");
        let fields = header.trim_start_matches('%').split_whitespace().count() + 1;
        let mut lines = Lines::new(reader, path);
        lines.skip_numbers(n);
        Ok(Self {
            lines,
            fields,
            header_line,
            ecef,
            time: None,
            velocity,
            last_t: Increasing::default(),
        })
    }

    /// Whether the epochs carry velocities.
    #[must_use]
    pub fn has_velocity(&self) -> bool {
        self.velocity
    }

    fn record(&mut self, n: usize, text: &str) -> Result<GnssRecord, LogError> {
        let path = self.lines.path().to_owned();
        let err = |m: String| LogError::at(&path, Some(n), m);
        let tok: Vec<&str> = text.split_whitespace().collect();
        let time = *self
            .time
            .get_or_insert(if tok.first().is_some_and(|t| t.contains('/')) {
                Time::Calendar
            } else {
                Time::WeekSeconds
            });
        let t = epoch_time(time, &tok, &err)?;
        let rest = &tok[2..];
        let need = if self.velocity { 22 } else { 13 };
        if rest.len() < need {
            return Err(err(format!(
                "{} fields after the time, {need} expected",
                rest.len()
            )));
        }
        if tok.len() != self.fields {
            return Err(err(format!(
                "{} fields, but the column header (line {}) names {} (the time counting as two): \
                 the header does not describe the data; re-export the solution",
                tok.len(),
                self.header_line,
                self.fields
            )));
        }
        let v = numbers(rest, &err)?;
        let names = if self.ecef {
            ["sdx", "sdy", "sdz"]
        } else {
            ["sdn", "sde", "sdu"]
        };
        let sigmas = names.iter().zip(5..8);
        let vel_sigmas = self
            .velocity
            .then(|| ["sdvn", "sdve", "sdvu"].iter().zip(16..19));
        for (name, i) in sigmas.chain(vel_sigmas.into_iter().flatten()) {
            if v[i] < 0.0 {
                return Err(err(format!(
                    "field {} ({name}): a standard deviation is negative ({})",
                    i + 3,
                    v[i]
                )));
            }
        }
        let quality = Quality::from_code(v[3])
            .ok_or_else(|| err(format!("Q = {} is not a solution quality (1–6)", v[3])))?;
        let (pos, pos_cov, c_en) = if self.ecef {
            let p = Vector3::new(v[0], v[1], v[2]);
            let g = Geodetic::from_ecef(&p);
            let c = g.ned_from_ecef();
            (g, c * covariance(&v[5..11]) * c.transpose(), Some(c))
        } else {
            if !(-90.0..=90.0).contains(&v[0]) {
                return Err(err(format!("latitude {} is not in [−90°, 90°]", v[0])));
            }
            let (_, c) = neu_to_ned(Vector3::zeros(), covariance(&v[5..11]));
            (Geodetic::from_degrees(v[0], v[1], v[2]), c, None)
        };
        let vel = self.velocity.then(|| {
            let vv = Vector3::new(v[13], v[14], v[15]);
            let vc = covariance(&v[16..22]);
            match c_en {
                Some(c) => (c * vv, c * vc * c.transpose()),
                None => neu_to_ned(vv, vc),
            }
        });
        self.last_t.check(t, n, "epoch", &path)?;
        Ok(GnssRecord {
            t,
            pos,
            pos_cov,
            quality,
            satellites: v[4].max(0.0) as u32,
            vel,
        })
    }
}

/// The epoch's time, GPS seconds, from the record's first two fields
/// (`yyyy/mm/dd hh:mm:ss.sss` or GPS week and seconds of week).
fn epoch_time(time: Time, tok: &[&str], err: &dyn Fn(String) -> LogError) -> Result<f64, LogError> {
    match time {
        Time::Calendar => {
            let (Some(d), Some(c)) = (tok.first(), tok.get(1)) else {
                return Err(err("no date and time".into()));
            };
            let ymd: Vec<i64> = d.split('/').filter_map(|v| v.parse().ok()).collect();
            let hms: Vec<&str> = c.split(':').collect();
            if ymd.len() != 3 || hms.len() != 3 {
                return Err(err(format!(
                    "`{d} {c}` is not a time yyyy/mm/dd hh:mm:ss.sss"
                )));
            }
            let (h, m) = (hms[0].parse::<i64>(), hms[1].parse::<i64>());
            let s = hms[2].parse::<f64>();
            let (y, mo, day) = (ymd[0], ymd[1], ymd[2]);
            if !(1980..=9999).contains(&y)
                || !(1..=12).contains(&mo)
                || !(1..=days_in_month(y, mo)).contains(&day)
            {
                return Err(err(format!(
                    "`{d}` is not a GPS-era date yyyy/mm/dd (year from 1980, month 1–12, a day of that month)"
                )));
            }
            match (h, m, s) {
                (Ok(h), Ok(m), Ok(s))
                    if (0..24).contains(&h) && (0..60).contains(&m) && (0.0..60.0).contains(&s) =>
                {
                    Ok(gps_seconds(y, mo, day, h, m, s))
                }
                _ => Err(err(format!(
                    "`{c}` is not a time hh:mm:ss.sss (hours 0–23, minutes 0–59, seconds below 60)"
                ))),
            }
        }
        Time::WeekSeconds => {
            let w = tok.first().and_then(|v| v.parse::<f64>().ok());
            let s = tok.get(1).and_then(|v| v.parse::<f64>().ok());
            match (w, s) {
                (Some(w), Some(s))
                    if w >= 0.0 && w.fract() == 0.0 && (0.0..604_800.0).contains(&s) =>
                {
                    Ok(w * 604_800.0 + s)
                }
                _ => Err(err(format!(
                    "`{}` is not a GPS week and seconds of week (a whole week from 0, seconds in [0, 604 800))",
                    tok.iter().take(2).copied().collect::<Vec<_>>().join(" ")
                ))),
            }
        }
    }
}

/// The fields after the time as numbers, each finite (field numbers from 1,
/// the time's two included).
fn numbers(rest: &[&str], err: &dyn Fn(String) -> LogError) -> Result<Vec<f64>, LogError> {
    let mut v = Vec::with_capacity(rest.len());
    for (i, f) in rest.iter().enumerate() {
        let x: f64 = f
            .parse()
            .map_err(|_| err(format!("field {}: `{f}` is not a number", i + 3)))?;
        if !x.is_finite() {
            return Err(err(format!("field {}: {x} is not finite", i + 3)));
        }
        v.push(x);
    }
    Ok(v)
}

impl<R: BufRead> Iterator for PosReader<R> {
    type Item = Result<GnssRecord, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        let (n, text) = match self.lines.next_line()? {
            Ok(p) => p,
            Err(e) => return Some(Err(e)),
        };
        Some(self.record(n, &text))
    }
}

/// Reads a whole `.pos` file.
pub fn read(path: &Path) -> Result<Vec<GnssRecord>, LogError> {
    let v = PosReader::open(path)?.collect::<Result<Vec<_>, _>>()?;
    if v.is_empty() {
        return Err(LogError::at(path, None, "no solution epochs"));
    }
    Ok(v)
}
