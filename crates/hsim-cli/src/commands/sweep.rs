//! `hsim sweep`: a grid or a limit search, stopped cleanly by SIGINT or SIGTERM.

use super::{fail, stop_flag, Done, Outcome};
use hsim::sweep::{self, SweepEnd, SweepOptions};
use hsim::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The command's options.
pub struct SweepArgs {
    /// Output folder.
    pub dir: PathBuf,
    /// Print the plan only.
    pub dry_run: bool,
    /// Skip runs already in the summary.
    pub resume: bool,
    /// `i/N` or `auto`.
    pub shard: Option<String>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// No lockstep batches.
    pub scalar: bool,
}

/// `hsim sweep`.
pub fn sweep(path: &Path, a: SweepArgs, out: &mut dyn Write) -> Outcome {
    let shard = a
        .shard
        .as_deref()
        .map(sweep::parse_shard)
        .transpose()
        .map_err(|reason| {
            fail(Error::Usage {
                option: "--shard",
                reason,
            })
        })?;
    let opts = SweepOptions {
        out: a.dir,
        dry_run: a.dry_run,
        resume: a.resume,
        shard,
        threads: a.threads,
        scalar: a.scalar,
    };
    let end = match sweep::sweep(path, &opts, stop_flag(), out) {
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
