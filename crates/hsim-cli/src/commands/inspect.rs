//! `hsim inspect`: what a log holds.

use super::{fail, Done, Outcome};
use std::io::Write;
use std::path::PathBuf;

/// `hsim inspect`: the log and the output form.
#[derive(clap::Args)]
pub struct InspectArgs {
    /// The log (.mcap).
    pub log: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `hsim inspect`.
pub fn inspect(args: InspectArgs, out: &mut dyn Write) -> Outcome {
    crate::runlog::inspect(&args.log, args.json, out).map_err(fail)?;
    Ok(Done::Complete)
}
