//! Progress bars (drawn only on a terminal) and worker thread pools, set up in one place.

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

/// A pool of `threads` workers (None: one per core).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, crate::Error> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?)
}
