//! `hsim merge`: shard summaries of one sweep joined into one, checked to hold every run (or
//! every grid point's limit) exactly once.

use super::plan::Sweep;
use super::summary::{self, LimitRow, Row};
use crate::{outln, Error};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The summary and limit rows of every shard folder in `dirs`.
fn read_shards(dirs: &[PathBuf]) -> Result<(Vec<Row>, Vec<LimitRow>), Error> {
    let (mut rows, mut limits) = (Vec::new(), Vec::new());
    for d in dirs {
        let entries = std::fs::read_dir(d).map_err(|e| Error::read(d, e))?;
        let mut names: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        names.sort();
        for p in names {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !name.ends_with(".jsonl") {
                continue;
            }
            if name.starts_with("summary") {
                rows.extend(summary::read_rows(&p)?);
            } else if name.starts_with("limits") {
                limits.extend(summary::read_limits(&p)?);
            }
        }
    }
    Ok((rows, limits))
}

/// Every run exactly once (a grid), or every grid point's limit exactly once (a search).
fn check_complete(
    sweep: &Sweep,
    rows: &[Row],
    limits: &[LimitRow],
    out: &Path,
) -> Result<(), Error> {
    let fail = |reason: String| {
        Err(Error::Merge {
            out: out.to_path_buf(),
            reason,
        })
    };
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for r in rows {
        *seen.entry(r.run_id.as_str()).or_default() += 1;
    }
    let mut dup: Vec<&&str> = seen
        .iter()
        .filter(|(_, n)| **n > 1)
        .map(|(k, _)| k)
        .collect();
    dup.sort();
    if let Some(first) = dup.first() {
        return fail(format!(
            "{} run ids appear more than once, e.g. {first}",
            dup.len()
        ));
    }
    let total = sweep.point_count();
    if sweep.limit.is_some() {
        let mut per_point: HashMap<usize, usize> = HashMap::new();
        for l in limits.iter().filter(|l| l.point < total) {
            *per_point.entry(l.point).or_default() += 1;
        }
        let count = |p: usize| per_point.get(&p).copied().unwrap_or(0);
        return match (0..total).find(|&p| count(p) != 1) {
            Some(p) => fail(format!(
                "grid point {p} has {} limit results (need exactly 1)",
                count(p)
            )),
            None => Ok(()),
        };
    }
    // Ids come from the assignments alone: no scenario is built, and the points are computed
    // one at a time.
    let mut missing = sweep
        .points()
        .map(|p| sweep.spec(&p, None).id)
        .filter(|id| !seen.contains_key(id.as_str()));
    if let Some(first) = missing.next() {
        return fail(format!(
            "{} of {total} runs are missing, e.g. {first}",
            1 + missing.count(),
        ));
    }
    if rows.len() != total {
        return fail(format!("{} rows for a sweep of {total} runs", rows.len()));
    }
    Ok(())
}

/// `hsim merge`: joins shard summaries of `sweep_path` from `dirs` into `out`.
pub fn merge(
    sweep_path: &Path,
    dirs: &[PathBuf],
    out: &Path,
    stdout: &mut dyn Write,
) -> Result<(), Error> {
    // The merged summary is held whole: refused, as a sweep on one machine is, where it cannot
    // fit.
    let sweep = Sweep::open(sweep_path)?;
    sweep.fits(None)?;
    let (mut rows, mut limits) = read_shards(dirs)?;
    check_complete(&sweep, &rows, &limits, out)?;
    std::fs::create_dir_all(out).map_err(|e| Error::write(out, e))?;
    summary::write_summary(out, "summary", &sweep.keys(), &mut rows)?;
    if sweep.limit.is_some() {
        let axis_keys: Vec<String> = sweep.axes.iter().flat_map(|a| a.keys.clone()).collect();
        summary::write_limits(out, "limits", &axis_keys, &mut limits)?;
    }
    outln!(
        stdout,
        "merged {} runs into {}",
        rows.len(),
        out.join("summary.csv").display()
    )
}
