//! Running a sweep: every run of this shard in parallel (a limit search bisects per grid
//! point), rows appended as runs complete, resume from an earlier summary, stop on a signal.

use super::plan::{Point, Run, Sweep};
use super::summary::{self, LimitResult, LimitRow, Row, RowLog};
use super::{canonical, McapMode, SweepOptions};
use crate::runner::{run_scenario, RunOptions};
use crate::{outln, progress, Error};
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// How a sweep ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepEnd {
    /// Every run of this shard is in the summary.
    Complete,
    /// Stopped by a signal; the completed runs are in the summary and `--resume` continues.
    Interrupted,
}

/// Shared state of a running sweep.
struct Ctx<'a> {
    sweep: &'a Sweep,
    out: &'a Path,
    done: HashMap<String, Row>,
    log: Mutex<RowLog>,
    new_rows: Mutex<Vec<Row>>,
    /// The first error that ends the sweep (an output that cannot be written).
    fatal: Mutex<Option<Error>>,
    stop: &'a AtomicBool,
    bar: ProgressBar,
}

impl Ctx<'_> {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn run_once(&self, run: &Run, log: bool) -> Result<crate::runner::RunReport, Error> {
        let logs = self.out.join("runs");
        let opts = RunOptions {
            out_dir: log.then_some(logs.as_path()),
            bar: None,
            stop: Some(self.stop),
            live: None,
        };
        run_scenario(&run.scenario, opts)
    }

    /// Runs `run` (or returns its row from an earlier, resumed, sweep). None once stopped.
    fn execute(&self, run: &Run) -> Option<Row> {
        if let Some(r) = self.done.get(&run.spec.id) {
            self.bar.inc(1);
            return Some(r.clone());
        }
        if self.stopped() {
            return None;
        }
        let result = self.run_once(run, self.sweep.mcap == McapMode::All);
        let mut row = Row::of(&run.spec, &result);
        if self.stopped() && row.status == controllers::Status::Cancelled {
            return None;
        }
        if self.sweep.mcap == McapMode::Failed && !row.success && row.error.is_none() {
            // Deterministic: the rerun with a log is the same run.
            let wall = row.wall_seconds;
            row = Row::of(&run.spec, &self.run_once(run, true));
            row.wall_seconds = wall;
        }
        let appended = self
            .log
            .lock()
            .map_err(|_| ())
            .and_then(|mut l| l.append(&row).map_err(|e| self.fail(e)));
        if appended.is_err() {
            return None;
        }
        if let Ok(mut rows) = self.new_rows.lock() {
            rows.push(row.clone());
        }
        self.bar.inc(1);
        Some(row)
    }

    /// Records the first fatal error and stops the sweep.
    fn fail(&self, e: Error) {
        if let Ok(mut f) = self.fatal.lock() {
            f.get_or_insert(e);
        }
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether the run of `p` at `v` succeeds; None once stopped.
    fn succeeds(&self, p: &Point, v: f64) -> Result<Option<bool>, Error> {
        let run = self.sweep.run(p, Some(v))?;
        Ok(self.execute(&run).map(|r| r.success))
    }

    /// The limit search at one grid point: a coarse scan (in parallel) or the two ends, then
    /// bisection. None once stopped.
    fn limit(&self, p: &Point, spec: &super::LimitSpec) -> Result<Option<LimitRow>, Error> {
        let values = p
            .assignments
            .iter()
            .map(|(_, v)| super::value_text(v))
            .collect();
        let mut row = LimitRow {
            point: p.index,
            values,
            result: LimitResult::Bracketed,
            lower: None,
            upper: None,
            monotone: None,
            runs: 0,
        };
        let Some((mut lo, mut hi)) = self.bracket(p, spec, &mut row)? else {
            return Ok(None);
        };
        if row.result != LimitResult::Bracketed {
            return Ok(Some(row));
        }
        while hi - lo > spec.tolerance {
            let mid = 0.5 * (lo + hi);
            row.runs += 1;
            match self.succeeds(p, mid)? {
                Some(true) => lo = mid,
                Some(false) => hi = mid,
                None => return Ok(None),
            }
        }
        (row.lower, row.upper) = (Some(lo), Some(hi));
        Ok(Some(row))
    }

    /// The first bracket [success, failure]: from a coarse scan over [low, high] (its runs in
    /// parallel) or from the two ends. Where the limit lies outside, `row` says so. None once
    /// stopped.
    fn bracket(
        &self,
        p: &Point,
        spec: &super::LimitSpec,
        row: &mut LimitRow,
    ) -> Result<Option<(f64, f64)>, Error> {
        let vs: Vec<f64> = if spec.scan >= 2 {
            let step = (spec.high - spec.low) / (spec.scan - 1) as f64;
            (0..spec.scan).map(|k| spec.low + step * k as f64).collect()
        } else {
            vec![spec.low, spec.high]
        };
        let found: Vec<Option<bool>> = if spec.scan >= 2 {
            vs.par_iter()
                .map(|&v| self.succeeds(p, v))
                .collect::<Result<_, _>>()?
        } else {
            vs.iter()
                .map(|&v| self.succeeds(p, v))
                .collect::<Result<_, _>>()?
        };
        row.runs = vs.len();
        let Some(ok) = found.into_iter().collect::<Option<Vec<bool>>>() else {
            return Ok(None);
        };
        let first_fail = ok.iter().position(|s| !s);
        if spec.scan >= 2 {
            row.monotone = Some(first_fail.is_none_or(|k| ok[k..].iter().all(|s| !s)));
        }
        Ok(Some(match first_fail {
            None => {
                (row.result, row.lower) = (LimitResult::AboveHigh, Some(spec.high));
                (spec.high, spec.high)
            }
            Some(0) => {
                (row.result, row.upper) = (LimitResult::BelowLow, Some(spec.low));
                (spec.low, spec.low)
            }
            Some(k) => (vs[k - 1], vs[k]),
        }))
    }
}

/// Prints the number of runs and the first few points; runs nothing.
fn dry_run(
    sweep: &Sweep,
    points: &[Point],
    mine: &[&Point],
    out: &mut dyn Write,
) -> Result<(), Error> {
    match &sweep.limit {
        None => outln!(out, "{}: {} runs ({} in this shard)", sweep.name, points.len(), mine.len())?,
        Some((k, l)) => outln!(
            out,
            "{}: limit search on {k} in [{}, {}] to {} at {} grid points ({} in this shard), about {} runs each",
            sweep.name,
            l.low,
            l.high,
            l.tolerance,
            points.len(),
            mine.len(),
            l.scan.max(2) + ((l.high - l.low) / l.tolerance).log2().ceil().max(0.0) as usize
        )?,
    }
    for p in mine.iter().take(5) {
        let spec = sweep.spec(p, sweep.limit.as_ref().map(|(_, l)| l.low));
        outln!(
            out,
            "  run {} point {}: {}",
            spec.id,
            p.index,
            canonical(&spec.assignments)
        )?;
    }
    if mine.len() > 5 {
        outln!(out, "  ... {} more", mine.len() - 5)?;
    }
    Ok(())
}

/// The output folders of a sweep, and the rows of an earlier run to resume from (complete rows
/// only: a line torn by an interrupt is dropped).
fn prepare(sweep: &Sweep, opts: &SweepOptions, stem: &str) -> Result<Vec<Row>, Error> {
    let dir = &opts.out;
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    if sweep.mcap != McapMode::None {
        let runs = dir.join("runs");
        std::fs::create_dir_all(&runs).map_err(|e| Error::write(&runs, e))?;
    }
    let mut previous = match opts.resume {
        true => summary::read_rows(&dir.join(format!("{stem}.jsonl")))?,
        false => Vec::new(),
    };
    summary::write_summary(dir, stem, &sweep.keys(), &mut previous)?;
    Ok(previous)
}

/// Runs this shard's points on the worker threads: whether every one is done, and the limit
/// rows of a limit search.
fn run_points(
    ctx: &Ctx<'_>,
    mine: &[&Point],
    threads: Option<usize>,
) -> Result<(bool, Vec<LimitRow>), Error> {
    let sweep = ctx.sweep;
    progress::pool(threads)?.install(|| match &sweep.limit {
        None => {
            let runs: Vec<Run> = mine
                .iter()
                .map(|p| sweep.run(p, None))
                .collect::<Result<_, _>>()?;
            let rows: Vec<Option<Row>> = runs.par_iter().map(|r| ctx.execute(r)).collect();
            Ok((rows.iter().all(Option::is_some), Vec::new()))
        }
        Some((_, spec)) => {
            let found: Vec<Option<LimitRow>> = mine
                .par_iter()
                .map(|p| ctx.limit(p, spec))
                .collect::<Result<_, _>>()?;
            let limits: Vec<LimitRow> = found.into_iter().flatten().collect();
            Ok((limits.len() == mine.len() && !ctx.stopped(), limits))
        }
    })
}

/// Writes the limits file and prints one line per grid point.
fn report_limits(
    sweep: &Sweep,
    opts: &SweepOptions,
    limits: &mut [LimitRow],
    out: &mut dyn Write,
) -> Result<(), Error> {
    let axis_keys: Vec<String> = sweep.axes.iter().flat_map(|a| a.keys.clone()).collect();
    let (_, stem) = summary::file_names(opts.shard);
    summary::write_limits(&opts.out, &stem, &axis_keys, limits)?;
    for l in limits.iter() {
        let monotone = l.monotone.map_or("-".to_string(), |m| m.to_string());
        outln!(
            out,
            "limit at point {} ({}): {} lower={} upper={} monotone={monotone} runs={}",
            l.point,
            l.values.join(", "),
            l.result.as_str(),
            summary::opt(l.lower),
            summary::opt(l.upper),
            l.runs
        )?;
    }
    Ok(())
}

/// `hsim sweep`: runs the sweep at `path` as `opts` says, printing a summary line (and the
/// limits) to `out`.
pub fn sweep(
    path: &Path,
    opts: &SweepOptions,
    stop: &AtomicBool,
    out: &mut dyn Write,
) -> Result<SweepEnd, Error> {
    let sweep = Sweep::load_until(path, stop)?;
    let points = sweep.points();
    let mine: Vec<&Point> = points
        .iter()
        .filter(|p| opts.shard.is_none_or(|(i, n)| p.index % n == i))
        .collect();
    if opts.dry_run {
        dry_run(&sweep, &points, &mine, out)?;
        return Ok(SweepEnd::Complete);
    }
    let (stem, _) = summary::file_names(opts.shard);
    let previous = prepare(&sweep, opts, &stem)?;
    let total = if sweep.limit.is_none() {
        mine.len() as u64
    } else {
        0
    };
    let template = "{prefix} [{bar:40}] {pos}/{len} runs  {elapsed_precise} (eta {eta})";
    let ctx = Ctx {
        sweep: &sweep,
        out: &opts.out,
        done: previous
            .iter()
            .map(|r| (r.run_id.clone(), r.clone()))
            .collect(),
        log: Mutex::new(RowLog::open(&opts.out, &stem)?),
        new_rows: Mutex::new(Vec::new()),
        fatal: Mutex::new(None),
        stop,
        bar: progress::bar(total, template, "sweep"),
    };
    let (complete, mut limits) = run_points(&ctx, &mine, opts.threads)?;
    ctx.bar.finish_and_clear();
    if let Some(e) = ctx.fatal.into_inner().ok().flatten() {
        return Err(e);
    }
    if complete && sweep.limit.is_some() {
        report_limits(&sweep, opts, &mut limits, out)?;
    }
    let mut rows = previous;
    rows.extend(ctx.new_rows.into_inner().unwrap_or_default());
    if complete {
        summary::write_summary(&opts.out, &stem, &sweep.keys(), &mut rows)?;
    }
    let ok = rows.iter().filter(|r| r.success).count();
    let csv = opts.out.join(format!("{stem}.csv"));
    let n = rows.len();
    outln!(
        out,
        "{}: {n} runs in the summary, {ok} converged without collision -> {}",
        sweep.name,
        csv.display()
    )?;
    Ok(if complete {
        SweepEnd::Complete
    } else {
        SweepEnd::Interrupted
    })
}
