//! Errors of the experiment crate.

use std::fmt;
use std::path::PathBuf;

/// One problem of a scenario: the key (dotted path) and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// The key, e.g. `filter.process_noise.rate_rad2_per_s3`.
    pub key: String,
    /// What is wrong with its value.
    pub message: String,
}

impl Problem {
    /// A problem at `key`.
    #[must_use]
    pub fn new(key: &str, message: &str) -> Self {
        Self {
            key: key.to_owned(),
            message: message.to_owned(),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

fn lines(problems: &[Problem]) -> String {
    problems
        .iter()
        .map(Problem::to_string)
        .collect::<Vec<_>>()
        .join("\n  ")
}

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
    /// A `--set` assignment the schema refuses on its own (an unknown key,
    /// a wrong type or length), laid over the file `path`.
    #[error("--set {assignment}: {message} (laid over {})", path.display())]
    Override {
        /// The scenario file.
        path: PathBuf,
        /// The assignment, `key=value`.
        assignment: String,
        /// The parser's message.
        message: String,
    },
    /// Parsed, but values are invalid; every problem, each with its key.
    #[error("{}: {} problem(s):\n  {}", path.display(), problems.len(), lines(problems))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every problem, each with its key.
        problems: Vec<Problem>,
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
    /// The filter could not be built (e.g. its sigma set).
    #[error("filter: {0}")]
    Filter(String),
    /// A stop was asked for ([`crate::stop`]) before the run finished.
    #[error("interrupted after {done} of {runs} realisations: nothing was written")]
    Interrupted {
        /// Realisations finished.
        done: u64,
        /// Realisations asked for.
        runs: u64,
    },
    /// A shard directory that cannot be used, or shards that do not make
    /// one run ([`crate::monte_carlo::shard`]).
    #[error("{}: {message}", path.display())]
    Shard {
        /// The shard directory (or file in it).
        path: PathBuf,
        /// What is wrong, and what to do.
        message: String,
    },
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
