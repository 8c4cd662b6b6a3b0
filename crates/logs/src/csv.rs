//! Writing CSV: numbers as shortest round-trip decimal text (Rust's `{}`
//! for `f64`: `0.1` is written `0.1` and reads back as the same double), a
//! non-finite number as an empty field, a file written whole through a
//! temporary name in its directory.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// A CSV table being built in memory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsvText {
    text: String,
    columns: usize,
}

impl CsvText {
    /// A table with this header.
    #[must_use]
    pub fn new(header: &[&str]) -> Self {
        let mut text = header.join(",");
        text.push('\n');
        Self {
            text,
            columns: header.len(),
        }
    }

    /// Appends a row (as many values as the header has columns).
    pub fn row(&mut self, values: &[f64]) {
        debug_assert_eq!(values.len(), self.columns, "row width");
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.text.push(',');
            }
            if v.is_finite() {
                let _ = write!(self.text, "{v}");
            }
        }
        self.text.push('\n');
    }

    /// The text.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The text, owned.
    #[must_use]
    pub fn into_string(self) -> String {
        self.text
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory,
/// then renames it into place: a reader never sees a half-written file and a
/// failure leaves any previous file untouched (and no temporary behind).
///
/// The temporary's name is not predictable (process id, a counter and the
/// clock) and it is created exclusively (`O_CREAT | O_EXCL`): a file or a
/// link already at that name — planted to redirect the write — makes the
/// attempt fail and another name is tried, so nothing is ever written
/// through a link.
pub fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut attempt = 0;
    let (tmp, mut f) = loop {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}-{n}-{nanos:09}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 16 => {
                attempt += 1;
            }
            Err(e) => return Err(e),
        }
    };
    let result = (|| {
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
