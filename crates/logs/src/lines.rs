//! Lines of a text file, one at a time, with their numbers.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use crate::error::LogError;

/// The longest line a reader accepts, bytes (a log line is a few hundred).
pub const MAX_LINE: usize = 1 << 16;

/// Numbered lines of a reader, blank lines and comments (`#` or `%` first)
/// skipped; a line longer than [`MAX_LINE`] or a last line without an end
/// of line is an error.
pub(crate) struct Lines<R> {
    reader: R,
    path: PathBuf,
    number: usize,
    buf: Vec<u8>,
    done: bool,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(reader: R, path: &Path) -> Self {
        Self {
            reader,
            path: path.to_owned(),
            number: 0,
            buf: Vec::new(),
            done: false,
        }
    }

    /// Counts `n` lines already read from the reader by someone else.
    pub(crate) fn skip_numbers(&mut self, n: usize) {
        self.number += n;
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The next line that is not blank or a comment: `(number, text)`.
    pub(crate) fn next_line(&mut self) -> Option<Result<(usize, String), LogError>> {
        while !self.done {
            self.buf.clear();
            self.number += 1;
            let n = match std::io::Read::take(&mut self.reader, MAX_LINE as u64 + 1)
                .read_until(b'\n', &mut self.buf)
            {
                Ok(n) => n,
                Err(e) => {
                    self.done = true;
                    return Some(Err(LogError::at(
                        &self.path,
                        Some(self.number),
                        e.to_string(),
                    )));
                }
            };
            if n == 0 {
                self.done = true;
                return None;
            }
            if self.buf.last() != Some(&b'\n') {
                self.done = true;
                let message = if self.buf.len() > MAX_LINE {
                    format!("the line is longer than {MAX_LINE} bytes: not a log of this kind")
                } else {
                    "the last line has no end of line: the file looks cut short (re-export it, \
                     or remove the partial line)"
                        .into()
                };
                return Some(Err(LogError::at(&self.path, Some(self.number), message)));
            }
            let text = match std::str::from_utf8(&self.buf) {
                Ok(t) => t.trim(),
                Err(_) => {
                    self.done = true;
                    return Some(Err(LogError::at(
                        &self.path,
                        Some(self.number),
                        "not text (invalid UTF-8)",
                    )));
                }
            };
            if text.is_empty() || text.starts_with('#') || text.starts_with('%') {
                continue;
            }
            return Some(Ok((self.number, text.to_owned())));
        }
        None
    }
}

/// Parses the fields of a line split by `sep` (commas, or whitespace when
/// `None`) as finite numbers, naming the column on failure.
pub(crate) fn numbers(
    text: &str,
    sep: Option<char>,
    names: &[String],
    path: &Path,
    line: usize,
) -> Result<Vec<f64>, LogError> {
    let fields: Vec<&str> = match sep {
        Some(c) => text.split(c).map(str::trim).collect(),
        None => text.split_whitespace().collect(),
    };
    let mut out = Vec::with_capacity(fields.len());
    for (i, f) in fields.iter().enumerate() {
        let name = names
            .get(i)
            .map_or_else(|| format!("column {}", i + 1), |n| format!("column `{n}`"));
        let v: f64 = f.parse().map_err(|_| {
            LogError::at(path, Some(line), format!("{name}: `{f}` is not a number"))
        })?;
        if !v.is_finite() {
            return Err(LogError::at(
                path,
                Some(line),
                format!("{name}: {v} is not finite"),
            ));
        }
        out.push(v);
    }
    Ok(out)
}

/// The header `text` (comma-separated names) against the columns a format
/// expects: each expected column's index, or `None` for an `optional` one
/// that is absent; an error at `line` naming the missing ones (`what`:
/// "GNSS", "truth", …).
pub(crate) fn header_columns(
    text: &str,
    expected: &[&str],
    optional: &str,
    what: &str,
    path: &Path,
    line: usize,
) -> Result<(Vec<String>, Vec<Option<usize>>), LogError> {
    let names: Vec<String> = text.split(',').map(|s| s.trim().to_owned()).collect();
    let cols: Vec<Option<usize>> = expected
        .iter()
        .map(|c| names.iter().position(|n| n == c))
        .collect();
    let missing: Vec<&str> = expected
        .iter()
        .zip(&cols)
        .filter(|(c, i)| i.is_none() && **c != optional)
        .map(|(c, _)| *c)
        .collect();
    if !missing.is_empty() {
        return Err(LogError::at(
            path,
            Some(line),
            format!(
                "not a {what} header: the column(s) {} are missing (expected {})",
                missing.join(", "),
                expected.join(",")
            ),
        ));
    }
    Ok((names, cols))
}

/// Time stamps that must increase strictly, with the line of the last one.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Increasing(Option<(usize, f64)>);

impl Increasing {
    /// Accepts `t` at `line`, or an error naming both lines (`noun`: "time
    /// stamp", "epoch").
    pub(crate) fn check(
        &mut self,
        t: f64,
        line: usize,
        noun: &str,
        path: &Path,
    ) -> Result<(), LogError> {
        if let Some((ln, t0)) = self.0
            && t <= t0
        {
            let what = if t == t0 { "repeats" } else { "goes back from" };
            return Err(LogError::at(
                path,
                Some(line),
                format!("the {noun} {t} {what} {t0} (line {ln}): time must increase strictly"),
            ));
        }
        self.0 = Some((line, t));
        Ok(())
    }
}
