//! Errors a user can cause, typed, each naming its file (and for scenarios and sweeps the line
//! and key). Every one ends `hsim` with exit code 2.

use std::path::PathBuf;

/// Where in a scenario or sweep file something is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub file: PathBuf,
    /// 1-based line of the offending key (0 when it has none, such as an unreadable file).
    pub line: usize,
    /// Dotted path of the offending key ("" for the whole file).
    pub key: String,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        Ok(())
    }
}

/// Everything that ends `hsim` with exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario or sweep file that cannot be parsed or validated.
    #[error("{at}: {message}")]
    Invalid {
        /// File, line and key.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// A file that cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's words.
        source: std::io::Error,
    },
    /// Output that cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's words.
        source: std::io::Error,
    },
    /// The MCAP writer or reader failed.
    #[error("{}: {source}", path.display())]
    Mcap {
        /// The log.
        path: PathBuf,
        /// What the mcap crate said.
        source: mcap::McapError,
    },
    /// The live view's server could not start (for example, its port is taken).
    #[error("cannot serve the live view on port {port}: {source}")]
    Live {
        /// The port asked for.
        port: u16,
        /// What the Foxglove SDK said.
        source: foxglove::FoxgloveError,
    },
    /// A file that is not a log hsim can read back.
    #[error("{}: not an hsim log: {reason}", path.display())]
    NotALog {
        /// The file.
        path: PathBuf,
        /// What is missing or unreadable.
        reason: String,
    },
    /// A log whose bytes contradict a length or a CRC it carries: names the damaged record.
    #[error("{}: damaged log: {record}: {damage}", path.display())]
    DamagedLog {
        /// The file.
        path: PathBuf,
        /// The record that is damaged, or that carries the CRC which does not match.
        record: crate::runlog::LogRecord,
        /// What is wrong with it.
        damage: crate::runlog::Damage,
    },
    /// One run of a sweep is invalid: names the sweep file, the swept values and the cause.
    #[error("{}: run {run_id} ({assignments}): {source}", sweep.display())]
    SweepRun {
        /// The sweep file.
        sweep: PathBuf,
        /// The run's id.
        run_id: String,
        /// The swept keys and values of the run, `key=value;...`.
        assignments: String,
        /// Why the run's scenario is invalid.
        source: Box<Error>,
    },
    /// `hsim merge`: shards that do not hold every run exactly once.
    #[error("cannot merge into {}: {reason}", out.display())]
    Merge {
        /// The merged output folder.
        out: PathBuf,
        /// Which runs are missing or repeated.
        reason: String,
    },
    /// `hsim plot` was given nothing it can draw, or drawing failed.
    #[error("cannot draw {}: {reason}", path.display())]
    Plot {
        /// The SVG.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// A command-line value that is not valid.
    #[error("{option}: {reason}")]
    Usage {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Stopped by SIGINT or SIGTERM before anything ran.
    #[error("interrupted")]
    Interrupted,
    /// The worker threads could not be started.
    #[error("cannot start worker threads: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// Standard output could not be written (a closed pipe is handled by `main`).
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
}

impl Error {
    /// A scenario or sweep error at `file`, `line`, `key`.
    pub fn invalid(
        file: impl Into<PathBuf>,
        line: usize,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            at: Location {
                file: file.into(),
                line,
                key: key.into(),
            },
            message: message.into(),
        }
    }

    /// A write error of `path`.
    pub fn write(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Write {
            path: path.into(),
            source,
        }
    }

    /// A read error of `path`.
    pub fn read(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Read {
            path: path.into(),
            source,
        }
    }

    /// Where it is, for a scenario or sweep error.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Error::Invalid { at, .. } => Some(at),
            Error::SweepRun { source, .. } => source.location(),
            _ => None,
        }
    }

    /// A closed standard output (`hsim ... | head`): not an error to report.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Stdout(e) if e.kind() == std::io::ErrorKind::BrokenPipe)
    }
}

/// A line of output on standard output, or [`Error::Stdout`].
#[macro_export]
macro_rules! outln {
    ($out:expr) => {
        writeln!($out).map_err($crate::Error::Stdout)
    };
    ($out:expr, $($arg:tt)*) => {
        writeln!($out, $($arg)*).map_err($crate::Error::Stdout)
    };
}

/// A line on standard error that never panics (eprintln! does when standard error cannot be
/// written, for example on a full disk).
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
