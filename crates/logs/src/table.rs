//! Numeric CSV tables: one header line, numbers separated by the header's
//! delimiter (`,`, `;` or a tab; fields may be quoted), columns found by
//! header name (extra columns anywhere are allowed).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A problem with an input CSV file, naming the file and the line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(", line {l}")).unwrap_or_default())]
pub struct TableError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when the problem has one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// The most numbers a [`Table`] holds (2²⁷, 1 GiB of `f64`): a larger file
/// is refused with this figure rather than exhausting memory.
pub const MAX_VALUES: usize = 1 << 27;

/// A parsed numeric table.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads a file, a line at a time: a line longer than
    /// [`crate::MAX_LINE`], a last line without an end of line (a file cut
    /// short) or more than [`MAX_VALUES`] numbers in all is an error; lines
    /// starting with `#` or `%` are comments.
    pub fn read(path: &Path) -> Result<Self, TableError> {
        let f = std::fs::File::open(path).map_err(|e| TableError {
            path: path.to_owned(),
            line: None,
            message: e.to_string(),
        })?;
        let mut lines = crate::lines::Lines::new(std::io::BufReader::new(f), path);
        Self::build(
            std::iter::from_fn(move || lines.next_line()).map(|r| {
                r.map_err(|e| TableError {
                    path: e.path,
                    line: e.line,
                    message: e.message,
                })
            }),
            path,
        )
    }

    /// Parses text (`path` is only for messages).
    pub fn parse(text: &str, path: &Path) -> Result<Self, TableError> {
        Self::build(
            text.lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
                .map(|(i, l)| Ok((i + 1, l.to_owned()))),
            path,
        )
    }

    /// The table of numbered non-blank lines (the first is the header).
    fn build(
        mut lines: impl Iterator<Item = Result<(usize, String), TableError>>,
        path: &Path,
    ) -> Result<Self, TableError> {
        let err = |line: Option<usize>, message: String| TableError {
            path: path.to_owned(),
            line,
            message,
        };
        let Some(head) = lines.next() else {
            return Err(err(
                None,
                "the file is empty (a header line is needed)".into(),
            ));
        };
        let (head_line, head) = head?;
        let head = head.trim_start_matches('\u{feff}');
        let delim = crate::lines::csv_delimiter(head).unwrap_or(',');
        let header = crate::lines::csv_names(head, delim);
        if let Some(m) = crate::lines::repeated_name(&header) {
            return Err(err(Some(head_line), m));
        }
        let number = |n: &str| n.parse::<f64>().is_ok();
        if header
            .iter()
            .all(|n| n.split_whitespace().all(number) && !n.trim().is_empty())
        {
            return Err(err(
                Some(head_line),
                format!(
                    "`{}` is numbers, not a header: a CSV whose first line names its columns is \
                     expected (a KF-GINS text or a raw logger CSV has no header)",
                    head.chars().take(60).collect::<String>()
                ),
            ));
        }
        let mut rows = Vec::new();
        let mut values = 0usize;
        for line in lines {
            let (n, l) = line?;
            let i = n - 1;
            values += header.len();
            if values > MAX_VALUES {
                return Err(err(
                    Some(n),
                    format!(
                        "more than {MAX_VALUES} numbers: a table this large is not read into \
                         memory (split the log)"
                    ),
                ));
            }
            let mut row = Vec::with_capacity(header.len());
            let mut cells = 0;
            crate::lines::split_csv(&l, delim, |k, c| {
                cells += 1;
                // Cells beyond the header's columns are not read.
                let Some(name) = header.get(k) else {
                    return Ok(());
                };
                let v: f64 = c.parse().map_err(|_| {
                    err(
                        Some(i + 1),
                        format!("column `{name}`: `{c}` is not a number"),
                    )
                })?;
                if !v.is_finite() {
                    return Err(err(
                        Some(i + 1),
                        format!("column `{name}`: {v} is not finite"),
                    ));
                }
                row.push(v);
                Ok(())
            })?;
            if cells < header.len() {
                return Err(err(
                    Some(i + 1),
                    format!("{cells} values, the header has {} columns", header.len()),
                ));
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(err(None, "no data rows after the header".into()));
        }
        Ok(Self {
            path: path.to_owned(),
            header,
            rows,
        })
    }

    /// Number of data rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no rows (never, for a parsed table).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether a column exists.
    #[must_use]
    pub fn has(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// The values of named columns, row by row; an error names the missing
    /// column.
    pub fn columns(&self, names: &[&str]) -> Result<Vec<Vec<f64>>, TableError> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| {
                self.header
                    .iter()
                    .position(|h| h == n)
                    .ok_or_else(|| TableError {
                        path: self.path.clone(),
                        line: Some(1),
                        message: format!(
                            "missing column `{n}` (the header has: {})",
                            self.header.join(",")
                        ),
                    })
            })
            .collect::<Result<_, _>>()?;
        Ok(self
            .rows
            .iter()
            .map(|r| idx.iter().map(|&i| r[i]).collect())
            .collect())
    }

    /// The sample interval of the `t` column: `(t_last − t_first)/(rows − 1)`,
    /// with every interval within 1e-9 relative of it.
    pub fn uniform_dt(&self) -> Result<f64, TableError> {
        let t: Vec<f64> = self.columns(&["t"])?.into_iter().map(|r| r[0]).collect();
        let err = |line: usize, message: String| TableError {
            path: self.path.clone(),
            line: Some(line),
            message,
        };
        if t.len() < 2 {
            return Err(err(
                2,
                "at least two rows are needed to know the sample interval".into(),
            ));
        }
        for (k, w) in t.windows(2).enumerate() {
            let d = w[1] - w[0];
            if d.is_nan() || d <= 0.0 {
                return Err(err(
                    k + 3,
                    format!("time {} does not increase (previous {})", w[1], w[0]),
                ));
            }
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err(
                2,
                format!(
                    "the time stamps run from {} to {}: no finite, increasing sample interval",
                    t[0],
                    t[t.len() - 1]
                ),
            ));
        }
        // The stamps carry their own rounding: a Unix-epoch time of 1.7e9 s
        // is stored to 2.4e-7 s. Intervals are compared to that resolution
        // (relative to the first stamp), or to 1e-9 of the interval.
        let resolution = 4.0 * f64::EPSILON * t[0].abs().max(t[t.len() - 1].abs());
        let tol = (1e-9 * dt).max(resolution);
        for (k, w) in t.windows(2).enumerate() {
            let d = w[1] - w[0];
            if (d - dt).abs() > tol {
                return Err(err(
                    k + 3,
                    format!(
                        "non-uniform time column: interval {d} differs from the mean interval {dt}"
                    ),
                ));
            }
        }
        Ok(dt)
    }
}

/// Formats rows as CSV with a header; numbers round-trip f64.
#[must_use]
pub fn to_csv(header: &[&str], rows: impl IntoIterator<Item = Vec<f64>>) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        for (i, v) in r.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            if v.is_finite() {
                let _ = write!(s, "{v:e}");
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod csv_tests {
    use super::*;

    #[test]
    fn a_table_reads_quoted_fields_and_other_delimiters() {
        let p = Path::new("t.csv");
        let plain = Table::parse("t,a\n0,1.5\n1,2.5\n", p).unwrap();
        for text in [
            "\u{feff}t;a\n0;1.5\n1;2.5\n",
            "\"t\"\t\"a\"\n0\t\"1.5\"\n1\t2.5\n",
            // Cells beyond the header's columns are not read.
            "t,a\n0,1.5,\"x, y\"\n1,2.5\n",
        ] {
            let t = Table::parse(text, p).unwrap();
            assert_eq!(
                t.columns(&["t", "a"]).unwrap(),
                plain.columns(&["t", "a"]).unwrap(),
                "{text:?}"
            );
        }
        let e = Table::parse("t,a\n0,\"1,5\"\n", p).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("`1,5`"), "{e}");
    }
}
