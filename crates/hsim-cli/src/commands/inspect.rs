//! `hsim inspect`: what a log holds.

use super::{fail, Done, Outcome};
use std::io::Write;
use std::path::Path;

/// `hsim inspect`.
pub fn inspect(log: &Path, json: bool, out: &mut dyn Write) -> Outcome {
    hsim::runlog::inspect(log, json, out).map_err(fail)?;
    Ok(Done::Complete)
}
