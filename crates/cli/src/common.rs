//! What every subcommand shares: loading a scenario with its `--set`
//! overrides, staging and committing a result directory, the signal
//! handlers and the exit codes of an interrupted run, the progress bar.

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use indicatif::ProgressBar;
use sins_experiment::table::Table;
use sins_experiment::{Observer, Overrides, Scenario, output, stop};

/// The `--set` assignments as overrides.
pub(crate) fn overrides(set: &[String]) -> Result<Overrides, ExitCode> {
    set.iter()
        .try_fold(Overrides::none(), |o, a| o.parse_assignment(a))
        .map_err(|e| {
            eprintln!("error: --set {e}");
            ExitCode::from(2)
        })
}

pub(crate) fn load(path: &std::path::Path, set: &[String]) -> Result<Scenario, ExitCode> {
    let o = overrides(set)?;
    Scenario::from_file_with(path, &o).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// `scenario.toml` of an output directory: the resolved scenario, headed by
/// the program's version and the command's source file. The files it names
/// (`[log]`, a sensor file as `sensor.preset`) are made absolute, so that it
/// loads from wherever it is copied.
pub(crate) fn resolved(sc: &Scenario, source: &std::path::Path) -> String {
    let body = sc.resolved_toml();
    format!(
        "# The scenario exactly as sins {} resolved it (base chain, defaults and --set\n\
         # applied) from {}, its files named by absolute path; `sins run` of this\n\
         # file gives the same numbers.\n{body}",
        env!("CARGO_PKG_VERSION"),
        source.display(),
    )
}

pub(crate) fn table(path: &std::path::Path) -> Result<Table, ExitCode> {
    Table::read(path).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// The flags set by `SIGINT` and `SIGTERM` (besides [`stop::flag`]).
pub(crate) static SIGNALS: OnceLock<(Arc<AtomicBool>, Arc<AtomicBool>)> = OnceLock::new();

/// On `SIGINT` / `SIGTERM`: ask the loops to stop at their next safe point
/// (nothing is written, the previous result stays), and exit at once on a
/// second signal of the same kind.
pub(crate) fn install_signal_handlers() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let int = Arc::new(AtomicBool::new(false));
    let term = Arc::new(AtomicBool::new(false));
    for (sig, flag, code) in [(SIGINT, &int, 130), (SIGTERM, &term, 143)] {
        // The order matters: the shutdown looks at the flag before the
        // second registration sets it, so only a repeated signal exits.
        let _ = signal_hook::flag::register_conditional_shutdown(sig, code, Arc::clone(flag));
        let _ = signal_hook::flag::register(sig, Arc::clone(flag));
        let _ = signal_hook::flag::register(sig, stop::flag());
    }
    let _ = SIGNALS.set((int, term));
}

/// 143 after `SIGTERM`, else 130 (`SIGINT`).
pub(crate) fn interrupted_code() -> ExitCode {
    match SIGNALS.get() {
        Some((_, term)) if term.load(Ordering::SeqCst) => ExitCode::from(143),
        _ => ExitCode::from(130),
    }
}

pub(crate) fn interrupted(out: &std::path::Path) -> ExitCode {
    eprintln!(
        "interrupted: nothing was written; {} is as it was",
        out.display()
    );
    interrupted_code()
}

pub(crate) fn stage(out: &std::path::Path, kind: &[&str]) -> Result<output::ResultDir, ExitCode> {
    output::ResultDir::new(out, kind).map_err(|e| {
        eprintln!("error: --out: {e}");
        ExitCode::FAILURE
    })
}

pub(crate) fn put(dir: &mut output::ResultDir, name: &str, text: &str) -> Result<(), ExitCode> {
    dir.put(name, text.as_bytes()).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })
}

/// Stages the sidecar `NAME.columns.json` of each paper-mode CSV text (the
/// units and meanings of its columns).
pub(crate) fn put_columns(
    dir: &mut output::ResultDir,
    files: &[(&str, &str)],
) -> Result<(), ExitCode> {
    put_sidecars(dir, files, output::columns_json_of)
}

/// The same for Earth-mode CSV texts ([`output::EARTH_COLUMNS`]).
pub(crate) fn put_earth_columns(
    dir: &mut output::ResultDir,
    files: &[(&str, &str)],
) -> Result<(), ExitCode> {
    put_sidecars(dir, files, output::earth_columns_json_of)
}

pub(crate) fn put_sidecars(
    dir: &mut output::ResultDir,
    files: &[(&str, &str)],
    of: fn(&str, &str) -> Result<String, String>,
) -> Result<(), ExitCode> {
    for (name, text) in files {
        let json = of(name, text).map_err(|e| {
            eprintln!("error: {e} (a bug: please report it)");
            ExitCode::FAILURE
        })?;
        put(dir, &output::columns_file(name), &json)?;
    }
    Ok(())
}

/// Commits the staged result unless a stop was asked for meanwhile.
pub(crate) fn commit(dir: output::ResultDir, out: &std::path::Path) -> Result<(), ExitCode> {
    if stop::requested() {
        drop(dir);
        return Err(interrupted(out));
    }
    dir.commit().map(|_| ()).map_err(|e| {
        eprintln!("error: {e}; the previous result (if any) is untouched");
        ExitCode::FAILURE
    })
}
pub(crate) fn done(r: Result<(), ExitCode>) -> ExitCode {
    r.err().unwrap_or(ExitCode::SUCCESS)
}

pub(crate) struct Bar(pub(crate) ProgressBar);
impl Observer for Bar {
    fn realisation_done(&self, _index: u64, done: u64, _total: u64) {
        self.0.set_position(done);
    }
}
