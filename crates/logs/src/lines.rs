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
                     remove the partial line, or — if the line is whole — end it with a newline)"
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
            // A byte-order mark (spreadsheets write one) is not part of the
            // first line's text.
            let text = if self.number == 1 {
                text.trim_start_matches('\u{feff}').trim_start()
            } else {
                text
            };
            if text.is_empty() || text.starts_with('#') || text.starts_with('%') {
                continue;
            }
            return Some(Ok((self.number, text.to_owned())));
        }
        None
    }
}

/// The delimiter of a CSV line: `,` or `;` if the line holds one (in that
/// order), a tab if it holds one and is not a line of numbers separated by
/// whitespace (tabs, spaces or both: a KF-GINS record); `None` otherwise.
pub(crate) fn csv_delimiter(text: &str) -> Option<char> {
    if text.contains(',') {
        Some(',')
    } else if text.contains(';') {
        Some(';')
    } else if text.contains('\t') && !text.split_whitespace().all(|f| f.parse::<f64>().is_ok()) {
        Some('\t')
    } else {
        None
    }
}

/// A csv-core reader for one line: a record ends only at the line's end
/// (a `\r` inside a line is data, not a record's end).
fn reader(delim: u8) -> csv_core::Reader {
    csv_core::ReaderBuilder::new()
        .delimiter(delim)
        .terminator(csv_core::Terminator::Any(b'\n'))
        .build()
}

thread_local! {
    /// The csv-core reader of the last delimiter used on this thread and
    /// its field buffer (built once, reset per line).
    static SPLITTER: std::cell::RefCell<(u8, csv_core::Reader, Vec<u8>)> =
        std::cell::RefCell::new((b',', reader(b','), Vec::new()));
}

/// The field `parsed` csv-core read from the raw text `raw` (its bytes in
/// the line, the delimiter excluded), as the readers take it: trimmed; a
/// field quoted after leading spaces (`, "fx"`, which CSV leaves as it is)
/// unquoted; a raw field that opens a quote and does not end with it
/// (`"1.5"e3`, which csv-core would read as `1.5e3`) given raw, so that it
/// is refused as the number or name it is not.
fn field_of<'a>(raw: &'a str, parsed: &'a str) -> std::borrow::Cow<'a, str> {
    let trimmed = raw.trim();
    if trimmed.starts_with('"') && !(trimmed.len() >= 2 && trimmed.ends_with('"')) {
        return trimmed.into();
    }
    let f = parsed.trim();
    // csv-core unquotes a field only when the quote is its first byte.
    match f.strip_prefix('"').and_then(|g| g.strip_suffix('"')) {
        Some(inner) if !raw.starts_with('"') => inner.replace("\"\"", "\"").into(),
        _ => f.into(),
    }
}

/// Calls `each(i, field)` for the fields of one CSV line split at `delim`
/// by csv-core: a field may be quoted (`"1.5"`, `"a,b"`, a doubled `""`
/// inside one is a quote), and each is trimmed of spaces. A quoted field
/// cannot span lines (the readers read a line at a time).
pub(crate) fn split_csv<E>(
    text: &str,
    delim: char,
    mut each: impl FnMut(usize, &str) -> Result<(), E>,
) -> Result<(), E> {
    if !text.contains('"') {
        // No quotes: csv-core would split at every delimiter, and so does
        // this, faster (a million-line rates CSV through the `read_imu`
        // example: 0.94 s against 1.30 s through csv-core).
        for (i, f) in text.split(delim).enumerate() {
            each(i, f.trim())?;
        }
        return Ok(());
    }
    let delim = u8::try_from(delim).unwrap_or(b',');
    SPLITTER.with(|cell| match cell.try_borrow_mut() {
        Ok(mut guard) => {
            let (d, rdr, buf) = &mut *guard;
            if *d != delim {
                *rdr = reader(delim);
                *d = delim;
            }
            split_quoted(text, rdr, buf, &mut each)
        }
        // Called from inside a caller's `each` (no reader does): a reader
        // of its own.
        Err(_) => split_quoted(text, &mut reader(delim), &mut Vec::new(), &mut each),
    })
}

/// [`split_csv`] of a line with quotes, through csv-core.
fn split_quoted<E>(
    text: &str,
    rdr: &mut csv_core::Reader,
    buf: &mut Vec<u8>,
    each: &mut impl FnMut(usize, &str) -> Result<(), E>,
) -> Result<(), E> {
    rdr.reset();
    // An unquoted field is never longer than its line.
    if buf.len() < text.len() + 1 {
        buf.resize(text.len() + 1, 0);
    }
    let mut input = text.as_bytes();
    let (mut at, mut i, mut start) = (0, 0, 0);
    loop {
        let (res, nin, nout) = rdr.read_field(input, &mut buf[at..]);
        input = &input[nin..];
        at += nout;
        match res {
            csv_core::ReadFieldResult::InputEmpty => {}
            csv_core::ReadFieldResult::OutputFull => {
                let n = buf.len();
                buf.resize(2 * n, 0);
            }
            csv_core::ReadFieldResult::Field { record_end } => {
                let end = text.len() - input.len();
                let raw_end = if record_end { end } else { end - 1 };
                let raw = text.get(start..raw_end.max(start)).unwrap_or("");
                start = end;
                let parsed = String::from_utf8_lossy(&buf[..at]);
                each(i, &field_of(raw, &parsed))?;
                i += 1;
                at = 0;
                if record_end {
                    return Ok(());
                }
            }
            csv_core::ReadFieldResult::End => return Ok(()),
        }
    }
}

/// The fields of a CSV line as owned, trimmed strings.
pub(crate) fn csv_names(text: &str, delim: char) -> Vec<String> {
    let mut names = Vec::new();
    let _ = split_csv(text, delim, |_, f| {
        names.push(f.to_owned());
        Ok::<(), ()>(())
    });
    names
}

/// The first column name a header repeats, as a message (`None` when every
/// name is different): which copy holds the data is not for a reader to
/// guess.
pub(crate) fn repeated_name(names: &[String]) -> Option<String> {
    names.iter().enumerate().find_map(|(j, n)| {
        let i = names[..j].iter().position(|m| m == n)?;
        Some(format!(
            "the header names column `{n}` twice (columns {} and {}): keep one",
            i + 1,
            j + 1
        ))
    })
}

/// Parses the fields of a line as finite numbers — a CSV line split at
/// `sep` ([`split_csv`]), or whitespace-separated fields when `None` —
/// naming the column on failure.
pub(crate) fn numbers(
    text: &str,
    sep: Option<char>,
    names: &[String],
    path: &Path,
    line: usize,
) -> Result<Vec<f64>, LogError> {
    let mut out = Vec::with_capacity(names.len().max(8));
    let mut one = |i: usize, f: &str| -> Result<(), LogError> {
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
        Ok(())
    };
    match sep {
        Some(c) => split_csv(text, c, &mut one)?,
        None => {
            for (i, f) in text.split_whitespace().enumerate() {
                one(i, f)?;
            }
        }
    }
    Ok(out)
}

/// The header `text` (names separated by `delim`) against the columns a
/// format expects: each expected column's index, or `None` for an
/// `optional` one that is absent; an error at `line` naming the missing
/// ones (`what`: "GNSS", "truth", …).
pub(crate) fn header_columns(
    text: &str,
    delim: char,
    expected: &[&str],
    optional: &str,
    what: &str,
    path: &Path,
    line: usize,
) -> Result<(Vec<String>, Vec<Option<usize>>), LogError> {
    let names = csv_names(text, delim);
    if let Some(m) = repeated_name(&names) {
        return Err(LogError::at(path, Some(line), m));
    }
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
