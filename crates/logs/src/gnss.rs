//! GNSS solution logs, whatever their format: RTKLIB `.pos`, the project's
//! `gnss.csv` (what `sins simulate` writes), or the KF-GINS GNSS text —
//! recognised by content.
//!
//! | format | recognised by | time base | quality |
//! |---|---|---|---|
//! | RTKLIB `.pos` | a `%` header ([`crate::rtklib`]) | GPS seconds since 1980-01-06 | `Q` of each epoch |
//! | `gnss.csv` | the header `t,t_gps_s,lat_deg,…` ([`CSV_COLUMNS`]) | its `t_gps_s` column | unknown |
//! | KF-GINS text | 7 or 13 numbers per line: seconds of week, lat, lon (°), h (m), σ_N, σ_E, σ_D (m) [, vN, vE, vD (m/s), their σ] | GPS seconds of week | unknown |

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use sins_earth::Geodetic;

use crate::error::LogError;
use crate::lines::{Increasing, Lines, csv_delimiter, header_columns, numbers};
pub use crate::rtklib::{GnssRecord, Quality};

/// Header of the project's GNSS CSV (written by `sins simulate`).
pub const CSV_COLUMNS: [&str; 14] = [
    "t", "t_gps_s", "lat_deg", "lon_deg", "h_m", "vn_mps", "ve_mps", "vd_mps", "sn_m", "se_m",
    "sd_m", "svn_mps", "sve_mps", "svd_mps",
];

/// Which format a GNSS log was recognised as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GnssFormat {
    /// RTKLIB `.pos`.
    Rtklib,
    /// The project's `gnss.csv`.
    Csv,
    /// KF-GINS GNSS text.
    KfGins,
}

/// What the time stamps count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TimeBase {
    /// GPS seconds since 1980-01-06 (continuous, no leap seconds).
    Gps,
    /// GPS seconds of the week (KF-GINS texts): the week is not in the file.
    WeekSeconds,
}

/// A whole GNSS log.
#[derive(Clone, Debug, PartialEq)]
pub struct GnssLog {
    /// The format recognised.
    pub format: GnssFormat,
    /// What its times count.
    pub base: TimeBase,
    /// The epochs, time strictly increasing.
    pub records: Vec<GnssRecord>,
}

/// The most epochs a GNSS log may hold (2²², 10 Hz for almost five days;
/// the epochs are kept in memory, about 220 bytes each).
pub const MAX_EPOCHS: usize = 1 << 22;

fn too_many(n: usize, path: &Path) -> Result<(), LogError> {
    if n > MAX_EPOCHS {
        return Err(LogError::at(
            path,
            None,
            format!("more than {MAX_EPOCHS} epochs: split the log"),
        ));
    }
    Ok(())
}

/// Reads a GNSS log of any of the formats above, with every per-line check
/// (numbers finite, time strictly increasing, latitude in range, σ not
/// negative).
pub fn read(path: &Path) -> Result<GnssLog, LogError> {
    let mut f =
        BufReader::new(File::open(path).map_err(|e| LogError::at(path, None, e.to_string()))?);
    let io = |e: std::io::Error| LogError::at(path, None, e.to_string());
    // A byte-order mark is not part of the text: the format is told from
    // what follows it.
    if f.fill_buf().map_err(io)?.starts_with(b"\xef\xbb\xbf") {
        f.consume(3);
    }
    let first = f.fill_buf().map_err(io)?.first().copied();
    let (format, base, records) = if first == Some(b'%') {
        let r = crate::rtklib::PosReader::new(f, path)?;
        let mut records = Vec::new();
        for rec in r {
            records.push(rec?);
            too_many(records.len(), path)?;
        }
        (GnssFormat::Rtklib, TimeBase::Gps, records)
    } else {
        read_text(f, path)?
    };
    if records.is_empty() {
        return Err(LogError::at(path, None, "no solution epochs"));
    }
    Ok(GnssLog {
        format,
        base,
        records,
    })
}

fn read_text<R: Read>(
    f: BufReader<R>,
    path: &Path,
) -> Result<(GnssFormat, TimeBase, Vec<GnssRecord>), LogError> {
    let mut lines = Lines::new(f, path);
    let Some(head) = lines.next_line() else {
        return Err(LogError::at(path, None, "the file is empty"));
    };
    let (n0, text) = head?;
    let delim = csv_delimiter(&text);
    let (format, names, cols, mut pending) = if let Some(d) = delim {
        let (names, cols) = header_columns(&text, d, &CSV_COLUMNS, "t", "GNSS", path, n0)?;
        let cols: Vec<usize> = cols.iter().skip(1).map(|c| c.unwrap_or(0)).collect();
        (GnssFormat::Csv, names, cols, None)
    } else {
        let count = text.split_whitespace().count();
        if !(count == 7 || count == 13) || numbers(&text, None, &[], path, n0).is_err() {
            return Err(LogError::at(
                path,
                Some(n0),
                format!(
                    "not a GNSS log: expected an RTKLIB .pos (a `%` header), the CSV header {}, or \
                     7 or 13 numbers per line (KF-GINS: seconds of week, lat, lon, h, σN, σE, σD \
                     [, vN, vE, vD, σvN, σvE, σvD]); found `{text}`",
                    CSV_COLUMNS.join(",")
                ),
            ));
        }
        let mut names: Vec<String> = ["seconds of week", "lat", "lon", "h", "σN", "σE", "σD"]
            .map(str::to_owned)
            .to_vec();
        if count == 13 {
            names.extend(["vN", "vE", "vD", "σvN", "σvE", "σvD"].map(str::to_owned));
        }
        let cols = (0..count).collect();
        (GnssFormat::KfGins, names, cols, Some((n0, text)))
    };
    let sep = delim.filter(|_| format == GnssFormat::Csv);
    let mut out: Vec<GnssRecord> = Vec::new();
    let mut last = Increasing::default();
    loop {
        let (n, text) = match pending.take() {
            Some(p) => p,
            None => match lines.next_line() {
                Some(r) => r?,
                None => break,
            },
        };
        let v = numbers(&text, sep, &names, path, n)?;
        let need = names.len();
        if v.len() != need {
            return Err(LogError::at(
                path,
                Some(n),
                format!("{} fields, {need} expected ({})", v.len(), names.join(", ")),
            ));
        }
        let at = |i: usize| v[cols[i]];
        let rec = gnss_record(format, names.len() == 13, &at, path, n)?;
        last.check(rec.t, n, "epoch", path)?;
        out.push(rec);
        too_many(out.len(), path)?;
    }
    let base = match format {
        GnssFormat::KfGins => TimeBase::WeekSeconds,
        _ => TimeBase::Gps,
    };
    Ok((format, base, out))
}

/// One record from the columns (in the order of [`CSV_COLUMNS`] without
/// `t` for the CSV; the file's order for KF-GINS, with the velocity columns
/// when `velocity`).
fn gnss_record(
    format: GnssFormat,
    velocity: bool,
    at: &dyn Fn(usize) -> f64,
    path: &Path,
    n: usize,
) -> Result<GnssRecord, LogError> {
    let err = |m: String| LogError::at(path, Some(n), m);
    let (lat, lon, h) = (at(1), at(2), at(3));
    if !(-90.0..=90.0).contains(&lat) {
        return Err(err(format!("latitude {lat} is not in [−90°, 90°]")));
    }
    let sig = |i: usize| -> Result<f64, LogError> {
        let s = at(i);
        if s < 0.0 {
            Err(err(format!("a standard deviation is negative ({s})")))
        } else {
            Ok(s)
        }
    };
    let cov3 = |i: usize| -> Result<Matrix3<f64>, LogError> {
        let s = Vector3::new(sig(i)?, sig(i + 1)?, sig(i + 2)?);
        Ok(Matrix3::from_diagonal(&s.component_mul(&s)))
    };
    let (pos_cov, vel) = match format {
        GnssFormat::Csv => (
            cov3(7)?,
            Some((Vector3::new(at(4), at(5), at(6)), cov3(10)?)),
        ),
        _ => {
            let vel = if velocity {
                Some((Vector3::new(at(7), at(8), at(9)), cov3(10)?))
            } else {
                None
            };
            (cov3(4)?, vel)
        }
    };
    Ok(GnssRecord {
        t: at(0),
        pos: Geodetic::from_degrees(lat, lon, h),
        pos_cov,
        quality: Quality::Unknown,
        satellites: 0,
        vel,
    })
}
