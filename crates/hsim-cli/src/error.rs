//! Errors a user can cause, typed, each naming the file (and for scenarios the line and key).

use std::fmt;
use std::path::PathBuf;

/// Everything that ends `hsim` with exit code 2.
#[derive(Debug)]
pub enum HsimError {
    /// A scenario file that cannot be read, parsed or validated.
    Scenario {
        /// The scenario file.
        file: PathBuf,
        /// 1-based line of the offending key (0 when it has none, such as a missing file).
        line: usize,
        /// Dotted path of the offending key ("" for the whole file).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Output that cannot be written.
    Output {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl HsimError {
    /// A scenario error.
    pub fn scenario(
        file: impl Into<PathBuf>,
        line: usize,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        HsimError::Scenario {
            file: file.into(),
            line,
            key: key.into(),
            message: message.into(),
        }
    }

    /// An output error.
    pub fn output(path: impl Into<PathBuf>, message: impl fmt::Display) -> Self {
        HsimError::Output {
            path: path.into(),
            message: message.to_string(),
        }
    }
}

impl fmt::Display for HsimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HsimError::Scenario {
                file,
                line,
                key,
                message,
            } => {
                write!(f, "{}", file.display())?;
                if *line > 0 {
                    write!(f, ":{line}")?;
                }
                if !key.is_empty() {
                    write!(f, ": key `{key}`")?;
                }
                write!(f, ": {message}")
            }
            HsimError::Output { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for HsimError {}
