//! Errors of the experiment crate.

use std::path::PathBuf;

/// A scenario that cannot be used. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// Not TOML, or a key or type the schema does not know.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Parsed, but values are invalid; every problem, each with its key.
    #[error("{}: {} problem(s):\n  {}", path.display(), problems.len(), problems.join("\n  "))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// `key: what is wrong`, one per problem.
        problems: Vec<String>,
    },
}

/// A failure while running or writing results.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Writing a result file failed.
    #[error("{}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The thread pool could not be built.
    #[error("threads: {0}")]
    Threads(String),
    /// Every realisation diverged: there are no statistics.
    #[error("all {runs} realisations diverged; the first at step {step}: {reason}")]
    AllDiverged {
        /// Realisations.
        runs: u64,
        /// Step of the first divergence.
        step: u64,
        /// Its reason.
        reason: String,
    },
}
