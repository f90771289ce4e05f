//! `hsim sweep`: a grid or a limit search, stopped cleanly by SIGINT or SIGTERM.

use super::{fail, stop_flag, Done, Outcome};
use crate::sweep::{self, SweepEnd, SweepOptions};
use crate::Error;
use std::io::Write;
use std::path::PathBuf;

/// `hsim sweep`: the sweep file and the options.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML).
    pub sweep: PathBuf,
    #[command(flatten)]
    pub options: SweepOptions,
}

/// `hsim sweep`.
pub fn sweep(args: SweepArgs, out: &mut dyn Write) -> Outcome {
    let end = match sweep::sweep(&args.sweep, &args.options, stop_flag(), out) {
        Err(Error::Interrupted) => return Ok(Done::Interrupted("nothing had run yet".into())),
        other => other.map_err(fail)?,
    };
    match end {
        SweepEnd::Complete => Ok(Done::Complete),
        SweepEnd::Interrupted => Ok(Done::Interrupted(
            "the completed runs are in the summary; rerun with --resume".into(),
        )),
    }
}
