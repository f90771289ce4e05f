//! `hsim bench`: speed and memory figures, or (internal) one memory probe.

use super::{fail, Done, Outcome};
use hsim::bench::{self, BenchOptions};
use std::io::Write;
use std::path::PathBuf;

/// `hsim bench`.
pub fn bench(
    reps: usize,
    quick: bool,
    lockstep: bool,
    dir: PathBuf,
    probe: Option<String>,
    t_scale: f64,
    out: &mut dyn Write,
) -> Outcome {
    match probe {
        Some(case) => bench::probe(&case, t_scale, &dir, out),
        None => bench::bench(
            &BenchOptions {
                reps: reps.max(1),
                quick,
                lockstep_only: lockstep,
                out: dir,
            },
            out,
        ),
    }
    .map_err(fail)?;
    Ok(Done::Complete)
}
