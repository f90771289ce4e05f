//! `hsim merge`: shard summaries joined into one.

use super::{fail, Done, Outcome};
use std::io::Write;
use std::path::PathBuf;

/// `hsim merge`: the sweep file, the shards' folders and the output folder.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The sweep file the shards ran.
    pub sweep: PathBuf,
    /// Shard output folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Folder for the merged summary.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// `hsim merge`.
pub fn merge(args: MergeArgs, out: &mut dyn Write) -> Outcome {
    crate::sweep::merge(&args.sweep, &args.dirs, &args.out, out).map_err(fail)?;
    Ok(Done::Complete)
}
