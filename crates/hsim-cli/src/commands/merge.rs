//! `hsim merge`: shard summaries joined into one.

use super::{fail, Done, Outcome};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `hsim merge`.
pub fn merge(sweep: &Path, dirs: &[PathBuf], dir: &Path, out: &mut dyn Write) -> Outcome {
    hsim::sweep::merge(sweep, dirs, dir, out).map_err(fail)?;
    Ok(Done::Complete)
}
