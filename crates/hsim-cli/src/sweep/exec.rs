//! Running a sweep: every run of this shard in parallel (a limit search bisects per grid
//! point), rows appended as runs complete, resume from an earlier summary, stop on a signal.

use super::ensemble::Target;
use super::plan::{Point, Points, Run, Sweep};
use super::summary::{self, LimitResult, LimitRow, Row, RowLog};
use super::{canonical, McapMode, SweepOptions};
use crate::runner::{run_ensemble, run_scenario, Ensemble, RunOptions, RunReport};
use crate::scenario::Scenario;
use crate::{outln, progress, Error};
use indicatif::ProgressBar;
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
    /// Every run on its own, no lockstep batches.
    scalar: bool,
}

impl Ctx<'_> {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn run_once(&self, run: &Run, log: bool) -> Result<RunReport, Error> {
        let logs = self.out.join("runs");
        let opts = RunOptions {
            out_dir: log.then_some(logs.as_path()),
            bar: None,
            stop: Some(self.stop),
            live: None,
            trajectory: false,
        };
        run_scenario(&run.scenario, opts)
    }

    /// The row of `run` from an earlier, resumed, sweep.
    fn resumed(&self, run: &Run) -> Option<Row> {
        let r = self.done.get(&run.spec.id)?;
        self.bar.inc(1);
        Some(r.clone())
    }

    /// Runs `runs` (those not resumed) on the worker threads as one ensemble, in lockstep
    /// batches where they can run so (docs/sweeps.md): their rows in the order of `runs`, None
    /// for those not run (stopped).
    fn execute_all(&self, runs: &[Run]) -> Vec<Option<Row>> {
        let mut rows: Vec<Option<Row>> = runs.iter().map(|r| self.resumed(r)).collect();
        if self.stopped() {
            return rows;
        }
        let todo: Vec<usize> = (0..runs.len()).filter(|&i| rows[i].is_none()).collect();
        let scs: Vec<&Scenario> = todo.iter().map(|&i| &runs[i].scenario).collect();
        let logs = self.out.join("runs");
        let opts = Ensemble {
            log_dir: (self.sweep.mcap == McapMode::All).then_some(logs.as_path()),
            stop: Some(self.stop),
            scalar: self.scalar,
            ..Ensemble::QUIET
        };
        let found = run_ensemble(&scs, opts, |k, result| self.record(&runs[todo[k]], result));
        for (&i, row) in todo.iter().zip(found) {
            rows[i] = row;
        }
        rows
    }

    /// The row of `run` from its `result`, rerun with a log if the sweep keeps the logs of
    /// failed runs, appended to the summary. None once stopped.
    fn record(&self, run: &Run, result: Result<RunReport, Error>) -> Option<Row> {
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

    /// The limit search at every point of `points` together: the coarse scans (or the two
    /// ends) of all points as one set of runs, then one bisection step of every point still
    /// open as one set of runs, and so on, so that lockstep batches fill across points. The
    /// rows of the points; None for those left open once stopped.
    fn limits(
        &self,
        points: &[Point],
        spec: &super::LimitSpec,
    ) -> Result<Vec<Option<LimitRow>>, Error> {
        let mut rows: Vec<LimitRow> = points.iter().map(new_row).collect();
        let vs = scan_values(spec);
        let runs: Vec<Run> = points
            .iter()
            .flat_map(|p| vs.iter().map(move |&v| (p, v)))
            .map(|(p, v)| self.sweep.run(p, Some(v)))
            .collect::<Result<_, _>>()?;
        let found = self.execute_all(&runs);
        let mut open: Vec<Option<(f64, f64)>> = Vec::with_capacity(points.len());
        for (k, row) in rows.iter_mut().enumerate() {
            let ok: Option<Vec<bool>> = found[k * vs.len()..(k + 1) * vs.len()]
                .iter()
                .map(|r| r.as_ref().map(|r| r.success))
                .collect();
            let Some(ok) = ok else {
                return Ok(points.iter().map(|_| None).collect());
            };
            row.runs = vs.len();
            open.push(bracket(spec, &vs, &ok, row));
        }
        if !self.bisect(points, spec, &mut rows, &mut open)? {
            return Ok(points.iter().map(|_| None).collect());
        }
        for (row, o) in rows.iter_mut().zip(&open) {
            if let (Some((lo, hi)), LimitResult::Bracketed) = (o, row.result) {
                (row.lower, row.upper) = (Some(*lo), Some(*hi));
            }
        }
        Ok(rows.into_iter().map(Some).collect())
    }

    /// Bisects every bracket of `open` (one per point) down to the tolerance, one step of every
    /// point still open as one set of runs, counting the runs in `rows`. False once stopped.
    fn bisect(
        &self,
        points: &[Point],
        spec: &super::LimitSpec,
        rows: &mut [LimitRow],
        open: &mut [Option<(f64, f64)>],
    ) -> Result<bool, Error> {
        loop {
            let active: Vec<usize> = (0..points.len())
                .filter(|&k| open[k].is_some_and(|(lo, hi)| hi - lo > spec.tolerance))
                .collect();
            if active.is_empty() {
                return Ok(true);
            }
            let mids: Vec<f64> = active
                .iter()
                .map(|&k| open[k].map_or(0.0, |(lo, hi)| 0.5 * (lo + hi)))
                .collect();
            let runs: Vec<Run> = active
                .iter()
                .zip(&mids)
                .map(|(&k, &m)| self.sweep.run(&points[k], Some(m)))
                .collect::<Result<_, _>>()?;
            let found = self.execute_all(&runs);
            if found.iter().any(Option::is_none) {
                return Ok(false);
            }
            for ((&k, &mid), r) in active.iter().zip(&mids).zip(found.into_iter().flatten()) {
                rows[k].runs += 1;
                if let Some((lo, hi)) = open[k].as_mut() {
                    match r.success {
                        true => *lo = mid,
                        false => *hi = mid,
                    }
                }
            }
        }
    }
}

/// The limit row of point `p` before any run.
fn new_row(p: &Point) -> LimitRow {
    LimitRow {
        point: p.index,
        values: p
            .assignments
            .iter()
            .map(|(_, v)| super::value_text(v))
            .collect(),
        result: LimitResult::Bracketed,
        lower: None,
        upper: None,
        monotone: None,
        runs: 0,
    }
}

/// The values of the coarse scan over [low, high], or the two ends.
fn scan_values(spec: &super::LimitSpec) -> Vec<f64> {
    if spec.scan >= 2 {
        let step = (spec.high - spec.low) / (spec.scan - 1) as f64;
        (0..spec.scan).map(|k| spec.low + step * k as f64).collect()
    } else {
        vec![spec.low, spec.high]
    }
}

/// The first bracket [success, failure] from the scan's successes `ok` at `vs`, or None where
/// the limit lies outside [low, high] (and `row` says so).
fn bracket(
    spec: &super::LimitSpec,
    vs: &[f64],
    ok: &[bool],
    row: &mut LimitRow,
) -> Option<(f64, f64)> {
    let first_fail = ok.iter().position(|s| !s);
    if spec.scan >= 2 {
        row.monotone = Some(first_fail.is_none_or(|k| ok[k..].iter().all(|s| !s)));
    }
    match first_fail {
        None => {
            (row.result, row.lower) = (LimitResult::AboveHigh, Some(spec.high));
            None
        }
        Some(0) => {
            (row.result, row.upper) = (LimitResult::BelowLow, Some(spec.low));
            None
        }
        Some(k) => Some((vs[k - 1], vs[k])),
    }
}

/// Prints the number of runs and the first few points of this shard, `mine`; runs nothing.
fn dry_run(sweep: &Sweep, mine: Points<'_>, out: &mut dyn Write) -> Result<(), Error> {
    let (total, n) = (sweep.point_count(), mine.len());
    match &sweep.limit {
        None => outln!(out, "{}: {total} runs ({n} in this shard)", sweep.name)?,
        Some((k, l)) => outln!(
            out,
            "{}: limit search on {k} in [{}, {}] to {} at {total} grid points ({n} in this shard), about {} runs each",
            sweep.name,
            l.low,
            l.high,
            l.tolerance,
            sweep.runs_per_point()
        )?,
    }
    for p in mine.take(5) {
        let spec = sweep.spec(&p, sweep.limit.as_ref().map(|(_, l)| l.low));
        outln!(
            out,
            "  run {} point {}: {}",
            spec.id,
            p.index,
            canonical(&spec.assignments)
        )?;
    }
    if n > 5 {
        outln!(out, "  ... {} more", n - 5)?;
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

/// The runs a shard starts together, a chunk of its points at a time: enough to fill the
/// lockstep batches of every thread, few enough that their scenarios take little memory (a
/// shard's points are never all expanded at once).
const CHUNK_RUNS: usize = 4096;

/// Runs this shard's points, `mine`, on the worker threads, a chunk of points at a time:
/// whether every one is done, and the limit rows of a limit search.
fn run_points(
    ctx: &Ctx<'_>,
    mut mine: Points<'_>,
    pool: &rayon::ThreadPool,
) -> Result<(bool, Vec<LimitRow>), Error> {
    let sweep = ctx.sweep;
    let scan = sweep
        .limit
        .as_ref()
        .map_or(1, |(_, l)| scan_values(l).len());
    let per_chunk = (CHUNK_RUNS / scan).max(1);
    pool.install(|| {
        let mut limits = Vec::new();
        loop {
            let chunk: Vec<Point> = mine.by_ref().take(per_chunk).collect();
            if chunk.is_empty() {
                return Ok((true, limits));
            }
            let done = match &sweep.limit {
                None => {
                    let runs: Vec<Run> = chunk
                        .iter()
                        .map(|p| sweep.run(p, None))
                        .collect::<Result<_, _>>()?;
                    ctx.execute_all(&runs).iter().all(Option::is_some)
                }
                Some((_, spec)) => {
                    let found = ctx.limits(&chunk, spec)?;
                    let done = found.iter().all(Option::is_some) && !ctx.stopped();
                    limits.extend(found.into_iter().flatten());
                    done
                }
            };
            if !done {
                return Ok((false, limits));
            }
        }
    })
}

/// Writes the limits file and prints one line per grid point.
fn report_limits(
    sweep: &Sweep,
    opts: &SweepOptions,
    shard: Option<(usize, usize)>,
    limits: &mut [LimitRow],
    out: &mut dyn Write,
) -> Result<(), Error> {
    let axis_keys: Vec<String> = sweep.axes.iter().flat_map(|a| a.keys.clone()).collect();
    let (_, stem) = summary::file_names(shard);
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
    let shard = opts.shard()?;
    let sweep = Sweep::load_shard(path, shard, stop)?;
    // Before anything is written: a thread count far beyond the machine's is refused.
    let pool = progress::pool(opts.threads)?;
    let mine = sweep.shard_points(shard);
    if opts.dry_run {
        dry_run(&sweep, mine, out)?;
        return Ok(SweepEnd::Complete);
    }
    let (stem, _) = summary::file_names(shard);
    // Before anything is written: an ensemble file that cannot be written is refused.
    let ensemble = Target::open(&sweep, opts, shard)?;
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
        scalar: opts.scalar,
    };
    let (complete, mut limits) = run_points(&ctx, mine, &pool)?;
    ctx.bar.finish_and_clear();
    if let Some(e) = ctx.fatal.into_inner().ok().flatten() {
        return Err(e);
    }
    if complete && sweep.limit.is_some() {
        report_limits(&sweep, opts, shard, &mut limits, out)?;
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
    if !complete {
        return Ok(SweepEnd::Interrupted);
    }
    if let Some(target) = ensemble {
        let jsonl = opts.out.join(format!("{stem}.jsonl"));
        match target.write(&sweep, &rows, &jsonl, shard, &pool, stop)? {
            Some(p) => outln!(
                out,
                "{}: {n} runs in one view -> {}",
                sweep.name,
                p.display()
            )?,
            None => return Ok(SweepEnd::Interrupted),
        }
    }
    Ok(SweepEnd::Complete)
}
