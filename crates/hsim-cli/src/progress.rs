//! Progress bars (drawn only on a terminal) and worker thread pools, set up in one place.

use crate::Error;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Where bars draw: standard error when it is a terminal, nowhere otherwise.
pub fn target() -> ProgressDrawTarget {
    if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// The style of an indicatif `template`.
pub fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

/// A bar of `total` steps with `template`, labelled `prefix`.
pub fn bar(total: u64, template: &str, prefix: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), target());
    bar.set_style(style(template));
    bar.set_prefix(prefix.to_string());
    bar
}

/// Worker threads a pool may have per core, and in all whatever the cores: more threads only
/// share the same cores, and a count far beyond them (a typing error) takes minutes to start.
const THREADS_PER_CORE: usize = 8;
const THREADS_AT_LEAST: usize = 64;

/// The most worker threads a pool may have on this machine: 8 per core
/// (`std::thread::available_parallelism`), and never fewer than 64.
pub fn max_threads() -> usize {
    (THREADS_PER_CORE * cores()).max(THREADS_AT_LEAST)
}

/// The cores the standard library sees (1 when it cannot tell).
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A pool of `threads` workers (None or 0: one per core); more than [`max_threads`] is a usage
/// error naming `--threads`, before any thread starts.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Error> {
    let n = threads.unwrap_or(0);
    let max = max_threads();
    if n > max {
        return Err(Error::Usage {
            option: "--threads",
            reason: format!(
                "{n} is far beyond this machine's {} cores: at most {max} worker threads \
                 ({THREADS_PER_CORE} per core, and never fewer than {THREADS_AT_LEAST})",
                cores()
            ),
        });
    }
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?)
}
