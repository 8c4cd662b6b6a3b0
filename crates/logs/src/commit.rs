//! A result directory committed as a whole.
//!
//! [`Staged`] collects a command's output files in a fresh private
//! directory — created exclusively (`mkdir` fails on anything already at the
//! name, a link included) under a name no one can guess in advance — and
//! [`Staged::commit`] puts them in place:
//!
//! - **whole** (the target does not exist, or holds nothing but files a
//!   `sins` command writes): the staging directory, a sibling of the
//!   target, *becomes* the target by one rename — an atomic exchange with
//!   the previous result on Linux (`renameat2(RENAME_EXCHANGE)`; elsewhere,
//!   or where the file system cannot exchange, the previous result is
//!   renamed aside first and put back if the second rename fails). A reader
//!   sees the old result or the new one, never a mixture; the old one is
//!   then removed.
//! - **file by file** (the target holds other files, or is the current
//!   directory or one of its ancestors, which cannot be swapped under the
//!   shell): every file is staged first, every destination is checked (a
//!   directory or a link where a file goes is refused before anything is
//!   moved), then each file is renamed into place, in the order written —
//!   write the summary last and it marks a complete result. A kill between
//!   two of those renames can leave a mixture: [`Commit::FileByFile`] says
//!   so, for the caller to warn.
//!
//! A failure before the commit (a full disk, a signal) leaves the previous
//! result untouched and removes the staging directory ([`Drop`]); staging
//! directories and temporaries left by a process that was killed are
//! removed by the next [`Staged::new`] on the same target, and a previous
//! result renamed aside by a killed fallback commit is put back.

use std::ffi::OsString;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const STAGE: &str = "sins-stage";
const ASIDE: &str = "sins-old";

/// How [`Staged::commit`] put the files in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Commit {
    /// The directory as a whole, by one rename.
    Whole,
    /// File by file (the target holds files of its own).
    FileByFile,
}

/// Output files staged for one commit.
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    stage: PathBuf,
    whole: bool,
    /// The names a result of this kind may hold ([`Staged::new`]'s `known`),
    /// to check again at the commit.
    known: Vec<String>,
    files: Vec<OsString>,
    done: bool,
}

fn unique() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    // Mix the clock, the counter and an address of this process's stack so
    // that the name cannot be predicted from the process id alone.
    let local = 0u8;
    let addr = std::ptr::addr_of!(local) as usize as u128;
    let mixed = nanos ^ (addr << 17) ^ u128::from(n).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    format!(
        "{}-{n}-{:x}",
        std::process::id(),
        mixed & 0xffff_ffff_ffff_ffff
    )
}

fn io_err(msg: String) -> std::io::Error {
    std::io::Error::other(msg)
}

impl Staged {
    /// Stages a result for `target`. `known` are the names of the files a
    /// result of this kind may hold (every `sins` result file): a target
    /// holding only those is replaced as a whole.
    pub fn new(target: &Path, known: &[&str]) -> std::io::Result<Self> {
        let mut target = if target.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            target.to_owned()
        };
        if std::fs::symlink_metadata(&target).is_ok_and(|m| m.file_type().is_symlink()) {
            // The user named a link to their result directory: write there.
            target = std::fs::canonicalize(&target)?;
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| n != "." && n != "..");
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_owned);
        let exists = match std::fs::symlink_metadata(&target) {
            Ok(m) if m.is_dir() => true,
            Ok(_) => {
                return Err(io_err(format!(
                    "{} exists and is not a directory",
                    target.display()
                )));
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(e),
        };
        if let Some(name) = &name {
            std::fs::create_dir_all(&parent)?;
            clean_stale(&parent, Some(name), exists.then_some(&target))?;
        }
        let exists = exists || target.is_dir();
        if exists {
            clean_stale(&target, None, None)?;
        }
        let whole = match &name {
            None => false,
            Some(_) if !exists => true,
            Some(_) => own_result(&target, known)? && !holds_cwd(&target),
        };
        let stage = if whole {
            parent.join(format!(
                ".{}.{STAGE}-{}",
                name.as_deref().unwrap_or(""),
                unique()
            ))
        } else {
            std::fs::create_dir_all(&target)?;
            target.join(format!(".{STAGE}-{}", unique()))
        };
        std::fs::create_dir(&stage)?;
        Ok(Self {
            target,
            stage,
            whole,
            known: known.iter().map(|k| (*k).to_owned()).collect(),
            files: Vec::new(),
            done: false,
        })
    }

    /// Where the files go.
    #[must_use]
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes one file of the result (created exclusively in the staging
    /// directory, flushed to disk).
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> std::io::Result<()> {
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(io_err(format!("`{name}` is not a plain file name")));
        }
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(self.stage.join(name))?;
        f.write_all(bytes)?;
        f.sync_all()?;
        self.files.push(name.into());
        Ok(())
    }

    /// Creates one file of the result to be written a piece at a time (a
    /// file too large to hold in memory): created exclusively in the
    /// staging directory, like [`Staged::write`]'s; the caller flushes and
    /// syncs it before [`Staged::commit`].
    pub fn create(&mut self, name: &str) -> std::io::Result<std::fs::File> {
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(io_err(format!("`{name}` is not a plain file name")));
        }
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(self.stage.join(name))?;
        self.files.push(name.into());
        Ok(f)
    }

    /// Puts the staged files in place (see the module's documentation).
    pub fn commit(mut self) -> std::io::Result<Commit> {
        if let Ok(d) = std::fs::File::open(&self.stage) {
            let _ = d.sync_all();
        }
        // The choice is made again now: a command may run for hours between
        // `new` and here, and someone may have put files of their own into
        // the target meanwhile — those must not be swapped away.
        if self.whole && std::fs::symlink_metadata(&self.target).is_ok_and(|m| m.is_dir()) {
            let known: Vec<&str> = self.known.iter().map(String::as_str).collect();
            if !own_result(&self.target, &known)? || holds_cwd(&self.target) {
                self.whole = false;
            }
        }
        let how = if self.whole {
            self.commit_whole()?;
            Commit::Whole
        } else {
            self.commit_files()?;
            Commit::FileByFile
        };
        self.done = true;
        Ok(how)
    }

    fn commit_whole(&mut self) -> std::io::Result<()> {
        if std::fs::symlink_metadata(&self.target).is_err() {
            std::fs::rename(&self.stage, &self.target)?;
            self.done = true;
            return Ok(());
        }
        if exchange(&self.stage, &self.target).is_ok() {
            // The stage now holds the previous result.
            let _ = std::fs::remove_dir_all(&self.stage);
            self.done = true;
            return Ok(());
        }
        let aside = self.stage.with_file_name(
            self.stage
                .file_name()
                .map(|n| n.to_string_lossy().replace(STAGE, ASIDE))
                .unwrap_or_default(),
        );
        std::fs::rename(&self.target, &aside)?;
        if let Err(e) = std::fs::rename(&self.stage, &self.target) {
            let _ = std::fs::rename(&aside, &self.target);
            return Err(e);
        }
        self.done = true;
        let _ = std::fs::remove_dir_all(&aside);
        Ok(())
    }

    fn commit_files(&mut self) -> std::io::Result<()> {
        for f in &self.files {
            let dest = self.target.join(f);
            match std::fs::symlink_metadata(&dest) {
                Ok(m) if m.is_file() => {}
                Ok(_) => {
                    return Err(io_err(format!(
                        "cannot replace {}: it is not a regular file (a directory or a link); \
                         nothing was changed",
                        dest.display()
                    )));
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        for f in &self.files {
            std::fs::rename(self.stage.join(f), self.target.join(f))?;
        }
        let _ = std::fs::remove_dir_all(&self.stage);
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

/// Whether every entry of `dir` is one of the `known` files (or a staging
/// leftover).
fn own_result(dir: &Path, known: &[&str]) -> std::io::Result<bool> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let name = e.file_name();
        let name = name.to_string_lossy();
        let is_file = e.file_type()?.is_file();
        if !(is_file && known.contains(&name.as_ref())) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Whether `dir` is the current directory or one of its ancestors.
fn holds_cwd(dir: &Path) -> bool {
    match (std::fs::canonicalize(dir), std::env::current_dir()) {
        (Ok(d), Ok(c)) => c.starts_with(d),
        _ => true,
    }
}

/// The process id in a leftover's name `…sins-stage-PID-…`, `…sins-old-PID-…`
/// or a temporary of [`crate::csv::write_file`] (`.NAME.PID-N-NANOS.tmp`).
fn leftover_pid(name: &str) -> Option<(u32, bool)> {
    for (tag, aside) in [(STAGE, false), (ASIDE, true)] {
        if let Some(i) = name.find(&format!(".{tag}-")) {
            let rest = &name[i + tag.len() + 2..];
            return rest.split('-').next()?.parse().ok().map(|p| (p, aside));
        }
    }
    let stem = name.strip_suffix(".tmp")?;
    let last = stem.rsplit('.').next()?;
    let pid = last.split('-').next()?.parse().ok()?;
    Some((pid, false))
}

/// Whether the process that left `path` is gone (Linux: no `/proc/PID`;
/// elsewhere: neither it nor anything directly in it has changed for a
/// day — a live run's stage holds a file it keeps writing, `finals.csv`).
fn abandoned(pid: u32, path: &Path) -> bool {
    if pid == std::process::id() {
        return false;
    }
    let proc = Path::new("/proc");
    if proc.join("self").exists() {
        return !proc.join(pid.to_string()).exists();
    }
    let age = |p: &Path| {
        std::fs::symlink_metadata(p)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
    };
    let mut youngest = age(path);
    if let Ok(entries) = std::fs::read_dir(path) {
        for e in entries.flatten() {
            youngest = match (youngest, age(&e.path())) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
    }
    youngest.is_some_and(|age| age.as_secs() > 86_400)
}

/// Removes the leftovers of killed processes in `dir`: staging directories
/// for `name` (or, with `name = None`, those inside a file-by-file target)
/// and temporaries; a previous result renamed aside for `name` is put back
/// at `target` when `target` is missing.
fn clean_stale(dir: &Path, name: Option<&str>, target: Option<&PathBuf>) -> std::io::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    let prefix = name.map_or_else(|| ".".to_owned(), |n| format!(".{n}."));
    for e in entries.flatten() {
        let file = e.file_name();
        let file = file.to_string_lossy();
        if !file.starts_with(&prefix) {
            continue;
        }
        let Some((pid, aside)) = leftover_pid(&file) else {
            continue;
        };
        let path = e.path();
        if !abandoned(pid, &path) {
            continue;
        }
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            if aside && target.is_none() && name.is_some() {
                let back = dir.join(name.unwrap_or_default());
                if std::fs::rename(&path, &back).is_ok() {
                    continue;
                }
            }
            std::fs::remove_dir_all(&path)?;
        } else if kind.is_file() && file.ends_with(".tmp") {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}

/// Swaps two directories atomically (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let a = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let b = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both arguments are NUL-terminated strings that outlive the
    // call; the system call reads them and nothing else of this process.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// No atomic exchange here: the caller falls back to two renames.
#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftover_names_parse() {
        assert_eq!(
            leftover_pid(".out.sins-stage-123-4-abc"),
            Some((123, false))
        );
        assert_eq!(leftover_pid(".out.sins-old-77-0-ff"), Some((77, true)));
        assert_eq!(
            leftover_pid(".rms.csv.99-3-000000012.tmp"),
            Some((99, false))
        );
        assert_eq!(leftover_pid("rms.csv"), None);
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sins-commit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[test]
    fn an_uncommitted_result_leaves_nothing_and_the_old_one_stays() {
        let d = dir("drop");
        let t = d.join("out");
        let mut s = Staged::new(&t, &["a.csv"]).unwrap();
        s.write("a.csv", b"1\n").unwrap();
        assert_eq!(s.commit().unwrap(), Commit::Whole);
        let mut s = Staged::new(&t, &["a.csv"]).unwrap();
        s.write("a.csv", b"2\n").unwrap();
        drop(s);
        assert_eq!(std::fs::read(t.join("a.csv")).unwrap(), b"1\n");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let mut s = Staged::new(&t, &["a.csv"]).unwrap();
        assert!(s.write("../escape", b"x").is_err());
        assert!(s.write(".hidden", b"x").is_err());
    }

    /// A target that someone filled with files of their own while the
    /// command ran is committed file by file: their files stay.
    #[test]
    fn files_added_to_the_target_during_a_run_are_kept() {
        for existed in [false, true] {
            let d = dir(&format!("during-{existed}"));
            let t = d.join("out");
            if existed {
                let mut s = Staged::new(&t, &["a.csv"]).unwrap();
                s.write("a.csv", b"0\n").unwrap();
                s.commit().unwrap();
            }
            let mut s = Staged::new(&t, &["a.csv", "b.csv"]).unwrap();
            let mut f = s.create("b.csv").unwrap();
            f.write_all(b"streamed\n").unwrap();
            drop(f);
            s.write("a.csv", b"1\n").unwrap();
            std::fs::create_dir_all(&t).unwrap();
            std::fs::write(t.join("notes.txt"), b"mine").unwrap();
            assert_eq!(s.commit().unwrap(), Commit::FileByFile);
            assert_eq!(std::fs::read(t.join("notes.txt")).unwrap(), b"mine");
            assert_eq!(std::fs::read(t.join("a.csv")).unwrap(), b"1\n");
            assert_eq!(std::fs::read(t.join("b.csv")).unwrap(), b"streamed\n");
            // Nothing left beside or inside the target.
            assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
            assert_eq!(std::fs::read_dir(&t).unwrap().count(), 3);
        }
    }

    #[test]
    fn a_result_renamed_aside_by_a_killed_commit_is_put_back() {
        let d = dir("aside");
        let aside = d.join(format!(".out.{ASIDE}-{}-0-0", dead_pid()));
        std::fs::create_dir(&aside).unwrap();
        std::fs::write(aside.join("a.csv"), b"old\n").unwrap();
        let s = Staged::new(&d.join("out"), &["a.csv"]).unwrap();
        drop(s);
        assert_eq!(std::fs::read(d.join("out/a.csv")).unwrap(), b"old\n");
        assert!(!aside.exists());
    }

    #[test]
    fn a_live_process_leftover_is_not_touched() {
        let d = dir("live");
        let mine = d.join(format!(".out.{STAGE}-{}-9-9", std::process::id()));
        std::fs::create_dir(&mine).unwrap();
        drop(Staged::new(&d.join("out"), &[]).unwrap());
        assert!(mine.exists());
    }
}
