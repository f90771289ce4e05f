//! `hsim plot`: logs or scenarios drawn into one SVG.

use super::{fail, Done, Outcome};
use hsim::plot::PlotOptions;
use std::path::{Path, PathBuf};

/// `hsim plot`.
pub fn plot(
    inputs: &[PathBuf],
    output: &Path,
    wedges: bool,
    title: Option<String>,
    scratch: &Path,
) -> Outcome {
    hsim::plot::plot(inputs, output, &PlotOptions { wedges, title }, scratch).map_err(fail)?;
    Ok(Done::Complete)
}
