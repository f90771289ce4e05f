//! `hsim sweep` and `hsim merge`: parameter grids and perturbation-limit searches over a base
//! scenario, in parallel on one machine or sharded over a cluster (docs/sweeps.md). The plan
//! (what runs) is apart from the execution (running them) and the summary (what they gave).

mod ensemble;
mod exec;
mod memory;
mod merge;
mod plan;
mod summary;

pub use exec::{sweep, SweepEnd};
pub use merge::merge;
pub use plan::{
    canonical, value_text, Axis, LimitSpec, Point, Points, Run, RunSpec, Sweep, ROW_BYTES,
};
pub use summary::{csv_header, csv_line, read_limits, read_rows, LimitResult, LimitRow, Row};

use crate::Error;
use serde::Deserialize;
use std::path::PathBuf;

/// The JSON Schema of a sweep file (`hsim schema sweep`).
pub fn file_schema() -> schemars::Schema {
    schemars::schema_for!(plan::RawSweep)
}

/// Which runs of a sweep write an MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum McapMode {
    /// No logs (the default for sweeps).
    None,
    /// Every run.
    All,
    /// Runs that did not converge without collision (rerun with a log: runs are deterministic).
    Failed,
}

/// Options of `hsim sweep` (its flags, parsed by clap).
#[derive(Debug, Clone, clap::Args)]
pub struct SweepOptions {
    /// Folder for the summary, limits and logs.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Print the number of runs and a few expanded points; run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Skip runs already in the summary of an earlier, interrupted, sweep.
    #[arg(long)]
    pub resume: bool,
    /// Run a deterministic share of the runs: i/N, or `auto` for a Slurm job array.
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (default: all cores; at most 8 per core, and 64 on any machine).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run every run on its own: no lockstep batches of point-mass or unicycle runs (the
    /// results are the same either way).
    #[arg(long)]
    pub scalar: bool,
    /// Write every run's path into one MCAP file, for one view in Foxglove (relative to the
    /// current folder; overrides the sweep file's `mcap_ensemble`, which is relative to
    /// --out).
    #[arg(long, value_name = "FILE")]
    pub mcap_ensemble: Option<PathBuf>,
}

impl SweepOptions {
    /// This shard (i, N) of the runs, as [`parse_shard`] reads `--shard`; a usage error naming
    /// `--shard` when it cannot.
    pub fn shard(&self) -> Result<Option<(usize, usize)>, Error> {
        self.shard
            .as_deref()
            .map(parse_shard)
            .transpose()
            .map_err(|reason| Error::Usage {
                option: "--shard",
                reason,
            })
    }
}

/// Parses `i/N` or `auto`: SLURM_ARRAY_TASK_ID less SLURM_ARRAY_TASK_MIN (when set) of
/// SLURM_ARRAY_TASK_COUNT, so that `--array=0-3` and `--array=1-4` both give shards 0 to 3.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = if s == "auto" {
        let get = |k: &str| {
            std::env::var(k)
                .map_err(|_| format!("--shard auto needs {k} in the environment"))?
                .parse::<usize>()
                .map_err(|e| format!("{k}: {e}"))
        };
        let min = match std::env::var_os("SLURM_ARRAY_TASK_MIN") {
            Some(_) => get("SLURM_ARRAY_TASK_MIN")?,
            None => 0,
        };
        let id = get("SLURM_ARRAY_TASK_ID")?;
        let i = id.checked_sub(min).ok_or_else(|| {
            format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
        })?;
        (i, get("SLURM_ARRAY_TASK_COUNT")?)
    } else {
        let (a, b) = s.split_once('/').ok_or("expected i/N or auto")?;
        let num = |x: &str| x.trim().parse::<usize>().map_err(|e| e.to_string());
        (num(a)?, num(b)?)
    };
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 <= i < N"));
    }
    Ok((i, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("x").is_err());
    }
}
