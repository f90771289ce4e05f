//! `hsim plot`: logs or scenarios drawn into one SVG.

use super::{fail, Done, Outcome};
use crate::plot::PlotOptions;
use std::path::PathBuf;

/// `hsim plot`: the inputs, the figure and how it is drawn.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// Logs (.mcap) or scenarios (.toml); several runs share one figure. A sweep's output
    /// folder, or its runs in one file (`hsim sweep --mcap-ensemble`), is drawn alone.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The SVG to write.
    #[arg(long, short)]
    pub output: PathBuf,
    #[command(flatten)]
    pub options: PlotOptions,
    /// Folder for the logs of scenarios given as input.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// `hsim plot`.
pub fn plot(args: PlotArgs) -> Outcome {
    crate::plot::plot(&args.inputs, &args.output, &args.options, &args.out).map_err(fail)?;
    Ok(Done::Complete)
}
