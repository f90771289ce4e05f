//! `hsim bench`: speed and memory figures, or (internal) one memory probe.

use super::{fail, Done, Outcome};
use crate::bench::{self, BenchOptions};
use std::io::Write;

/// `hsim bench`: the figures' options, and the internal memory probe.
#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub options: BenchOptions,
    /// Internal: run one case in this process and print its peak memory.
    #[arg(long, hide = true)]
    pub probe: Option<String>,
    /// Internal: horizon scale of a probe.
    #[arg(long, hide = true, default_value_t = 1.0)]
    pub t_scale: f64,
}

/// `hsim bench`.
pub fn bench(args: BenchArgs, out: &mut dyn Write) -> Outcome {
    match args.probe {
        Some(case) => bench::probe(&case, args.t_scale, &args.options.out, out),
        None => bench::bench(&args.options, out),
    }
    .map_err(fail)?;
    Ok(Done::Complete)
}
