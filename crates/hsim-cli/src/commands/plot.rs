//! `hsim plot`: logs or scenarios drawn into one SVG.

use super::{fail, Done, Outcome};
use hsim::plot::{PlotOptions, TimeRange};
use std::path::{Path, PathBuf};

/// `hsim plot`.
pub fn plot(
    inputs: &[PathBuf],
    output: &Path,
    wedges: bool,
    title: Option<String>,
    t_range: TimeRange,
    scratch: &Path,
) -> Outcome {
    let opts = PlotOptions {
        wedges,
        title,
        t_range,
    };
    hsim::plot::plot(inputs, output, &opts, scratch).map_err(fail)?;
    Ok(Done::Complete)
}
