//! `hsim sweep` and `hsim merge`: parameter grids and perturbation-limit searches over a base
//! scenario, in parallel on one machine or sharded over a cluster (docs/sweeps.md).

use crate::error::HsimError;
use crate::runner::{run_scenario, RunReport};
use crate::scenario::{self, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Which runs of a sweep write an MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum McapMode {
    /// No logs (the default for sweeps).
    None,
    /// Every run.
    All,
    /// Runs that did not converge without collision (rerun with a log: runs are deterministic).
    Failed,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Option<String>,
    base: String,
    #[serde(default)]
    mcap: Option<McapMode>,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
    #[serde(default)]
    axis: Vec<RawAxis>,
    limit: Option<RawLimit>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: Option<String>,
    zip: Option<Vec<String>>,
    values: Option<Vec<toml::Value>>,
    linspace: Option<(f64, f64, usize)>,
    logspace: Option<(f64, f64, usize)>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimit {
    key: String,
    low: f64,
    high: f64,
    tolerance: f64,
    #[serde(default)]
    scan: usize,
}

/// One axis: one or several keys (a zip) and the values they take together.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Dotted keys.
    pub keys: Vec<String>,
    /// Each point gives one value per key.
    pub points: Vec<Vec<toml::Value>>,
}

/// A search for the largest value of `key` whose run converges without collision.
#[derive(Debug, Clone, Copy)]
pub struct LimitSpec {
    /// Index into the sweep's limit key name.
    pub low: f64,
    /// Upper end of the search.
    pub high: f64,
    /// Bisection stops when the bracket is this narrow.
    pub tolerance: f64,
    /// Points of a coarse scan over [low, high] before bisecting (0: none).
    pub scan: usize,
}

/// A validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// Sweep name (prefix of run names).
    pub name: String,
    base_path: PathBuf,
    base: toml::Table,
    /// The axes, first varying slowest.
    pub axes: Vec<Axis>,
    /// The limit key and search, if any.
    pub limit: Option<(String, LimitSpec)>,
    /// Which runs write logs.
    pub mcap: McapMode,
}

/// One point of the product of the axes.
#[derive(Debug, Clone)]
pub struct Point {
    /// Position in the product (first axis slowest).
    pub index: usize,
    /// (key, value) for every axis key.
    pub assignments: Vec<(String, toml::Value)>,
}

/// A run: its point, the limit key's value if searching, its id and scenario.
#[derive(Debug, Clone)]
pub struct Run {
    /// Derived from the parameters only (FNV-1a of the assignments).
    pub id: String,
    /// The grid point.
    pub point: usize,
    /// All assignments, the limit key's last.
    pub assignments: Vec<(String, toml::Value)>,
    /// The validated scenario.
    pub scenario: Scenario,
}

fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn canonical(assignments: &[(String, toml::Value)]) -> String {
    assignments
        .iter()
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(";")
}

/// A value as TOML text (inline), as it appears in summaries.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format_float(*f),
        toml::Value::Array(a) => format!(
            "[{}]",
            a.iter().map(value_text).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

fn format_float(f: f64) -> String {
    let s = format!("{f}");
    if s.contains(['.', 'e', 'E', 'i', 'N']) {
        s
    } else {
        format!("{s}.0")
    }
}

enum Seg {
    Key(String),
    Idx(usize),
}

fn parse_key(key: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return None;
        }
        out.push(Seg::Key(name.to_string()));
        let mut rest = rest;
        while !rest.is_empty() {
            let close = rest.find(']')?;
            if !rest.starts_with('[') {
                return None;
            }
            out.push(Seg::Idx(rest[1..close].parse().ok()?));
            rest = &rest[close + 1..];
        }
    }
    Some(out)
}

/// Sets `key` (dotted, with [i] for array elements, e.g. obstacles[1].center) in `table`,
/// creating tables on the way; array elements must exist.
fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let segs = parse_key(key).ok_or_else(|| format!("`{key}` is not a dotted key"))?;
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set_in(&mut root, &segs, value, key);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set_in(
    cur: &mut toml::Value,
    segs: &[Seg],
    value: toml::Value,
    key: &str,
) -> Result<(), String> {
    let Some((first, rest)) = segs.split_first() else {
        return Err(format!("`{key}` is empty"));
    };
    match first {
        Seg::Key(k) => {
            let t = cur
                .as_table_mut()
                .ok_or_else(|| format!("`{key}`: `{k}` is not inside a table"))?;
            if rest.is_empty() {
                t.insert(k.clone(), value);
                return Ok(());
            }
            let next = t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set_in(next, rest, value, key)
        }
        Seg::Idx(i) => {
            let a = cur
                .as_array_mut()
                .ok_or_else(|| format!("`{key}`: not an array at [{i}]"))?;
            let len = a.len();
            let el = a
                .get_mut(*i)
                .ok_or_else(|| format!("`{key}`: index {i} out of range (length {len})"))?;
            if rest.is_empty() {
                *el = value;
                return Ok(());
            }
            set_in(el, rest, value, key)
        }
    }
}

fn sweep_err(path: &Path, key: &str, msg: impl Into<String>) -> HsimError {
    HsimError::scenario(path, 0, key, msg)
}

impl Sweep {
    /// Reads and validates a sweep file and its base scenario.
    pub fn load(path: &Path) -> Result<Self, HsimError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| HsimError::scenario(path, 0, "", format!("cannot read: {e}")))?;
        let raw: RawSweep = toml::from_str(&text).map_err(|e| {
            let line = e.span().map_or(0, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            });
            HsimError::scenario(path, line, "", e.message().trim().to_string())
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let base_path = dir.join(&raw.base);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            sweep_err(
                path,
                "base",
                format!("cannot read {}: {e}", base_path.display()),
            )
        })?;
        // The base must itself be a valid scenario.
        scenario::parse(&base_path, &base_text)?;
        let mut base: toml::Table = toml::from_str(&base_text)
            .map_err(|e| sweep_err(&base_path, "", e.message().to_string()))?;
        for (k, v) in &raw.set {
            set_key(&mut base, k, v.clone())
                .map_err(|m| sweep_err(path, &format!("set.{k}"), m))?;
        }
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into())
        });
        let mut axes = Vec::new();
        for (i, a) in raw.axis.iter().enumerate() {
            let akey = format!("axis[{i}]");
            let keys = match (&a.key, &a.zip) {
                (Some(k), None) => vec![k.clone()],
                (None, Some(z)) if !z.is_empty() => z.clone(),
                _ => return Err(sweep_err(path, &akey, "give exactly one of `key` or `zip`")),
            };
            let generated = |(a, b, n): (f64, f64, usize),
                             log: bool|
             -> Result<Vec<toml::Value>, HsimError> {
                if n < 1 || !a.is_finite() || !b.is_finite() || (log && (a <= 0.0 || b <= 0.0)) {
                    return Err(sweep_err(
                        path,
                        &akey,
                        "a range needs finite ends (positive for logspace) and a count >= 1",
                    ));
                }
                Ok((0..n)
                    .map(|k| {
                        let f = if n == 1 {
                            0.0
                        } else {
                            k as f64 / (n - 1) as f64
                        };
                        toml::Value::Float(if log {
                            (a.ln() + f * (b.ln() - a.ln())).exp()
                        } else {
                            a + f * (b - a)
                        })
                    })
                    .collect())
            };
            let values: Vec<toml::Value> = match (&a.values, a.linspace, a.logspace) {
                (Some(v), None, None) => v.clone(),
                (None, Some(r), None) => generated(r, false)?,
                (None, None, Some(r)) => generated(r, true)?,
                _ => {
                    return Err(sweep_err(
                        path,
                        &akey,
                        "give exactly one of `values`, `linspace` or `logspace`",
                    ))
                }
            };
            if values.is_empty() {
                return Err(sweep_err(path, &akey, "no values"));
            }
            let points = if keys.len() == 1 {
                values.into_iter().map(|v| vec![v]).collect()
            } else {
                let mut pts = Vec::new();
                for v in values {
                    match v {
                        toml::Value::Array(a) if a.len() == keys.len() => pts.push(a),
                        other => {
                            return Err(sweep_err(
                                path,
                                &akey,
                                format!(
                                    "a zip of {} keys needs each value to be a list of {} (got {})",
                                    keys.len(),
                                    keys.len(),
                                    value_text(&other)
                                ),
                            ))
                        }
                    }
                }
                pts
            };
            axes.push(Axis { keys, points });
        }
        let limit = match raw.limit {
            None => None,
            Some(l) => {
                if !(l.low.is_finite() && l.high.is_finite() && l.low < l.high) {
                    return Err(sweep_err(path, "limit", "needs finite low < high"));
                }
                if !(l.tolerance > 0.0 && l.tolerance.is_finite()) {
                    return Err(sweep_err(path, "limit.tolerance", "must be > 0"));
                }
                if l.scan == 1 {
                    return Err(sweep_err(
                        path,
                        "limit.scan",
                        "a scan needs 0 or at least 2 points",
                    ));
                }
                if axes.iter().any(|a| a.keys.contains(&l.key)) {
                    return Err(sweep_err(
                        path,
                        "limit.key",
                        "the limit key cannot also be an axis",
                    ));
                }
                Some((
                    l.key,
                    LimitSpec {
                        low: l.low,
                        high: l.high,
                        tolerance: l.tolerance,
                        scan: l.scan,
                    },
                ))
            }
        };
        let sweep = Sweep {
            path: path.to_path_buf(),
            name,
            base_path,
            base,
            axes,
            limit,
            mcap: raw.mcap.unwrap_or(McapMode::None),
        };
        // Validate every grid point (and both ends of a limit search) before anything runs.
        for p in sweep.points() {
            match &sweep.limit {
                None => {
                    sweep.run(&p, None)?;
                }
                Some((_, l)) => {
                    sweep.run(&p, Some(l.low))?;
                    sweep.run(&p, Some(l.high))?;
                }
            }
        }
        Ok(sweep)
    }

    /// The product of the axes, first axis slowest.
    pub fn points(&self) -> Vec<Point> {
        let mut out = vec![Vec::new()];
        for axis in &self.axes {
            let mut next = Vec::with_capacity(out.len() * axis.points.len());
            for prefix in &out {
                for vals in &axis.points {
                    let mut a: Vec<(String, toml::Value)> = prefix.clone();
                    a.extend(axis.keys.iter().cloned().zip(vals.iter().cloned()));
                    next.push(a);
                }
            }
            out = next;
        }
        out.into_iter()
            .enumerate()
            .map(|(index, assignments)| Point { index, assignments })
            .collect()
    }

    /// The swept keys, in column order (the limit key last).
    pub fn keys(&self) -> Vec<String> {
        let mut k: Vec<String> = self.axes.iter().flat_map(|a| a.keys.clone()).collect();
        if let Some((key, _)) = &self.limit {
            k.push(key.clone());
        }
        k
    }

    /// The run of point `p` (with the limit key at `limit_value` when searching).
    pub fn run(&self, p: &Point, limit_value: Option<f64>) -> Result<Run, HsimError> {
        let mut assignments = p.assignments.clone();
        if let (Some((key, _)), Some(v)) = (&self.limit, limit_value) {
            assignments.push((key.clone(), toml::Value::Float(v)));
        }
        let id = format!("{:016x}", fnv1a(&canonical(&assignments)));
        let mut table = self.base.clone();
        for (k, v) in &assignments {
            set_key(&mut table, k, v.clone()).map_err(|m| sweep_err(&self.path, k, m))?;
        }
        table.insert(
            "name".into(),
            toml::Value::String(format!("{}-{id}", self.name)),
        );
        // Seeds derive from the parameters, never from thread or shard order.
        if !assignments.iter().any(|(k, _)| k == "integrator.seed") {
            let seed = (fnv1a(&id) >> 1) as i64;
            let ig = table
                .entry("integrator")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let Some(t) = ig.as_table_mut() {
                t.entry("seed").or_insert(toml::Value::Integer(seed));
            }
        }
        let text = toml::to_string(&table).map_err(|e| {
            sweep_err(
                &self.path,
                "",
                format!("cannot write the run's scenario: {e}"),
            )
        })?;
        let scenario = scenario::parse(&self.base_path, &text).map_err(|e| {
            sweep_err(
                &self.path,
                "",
                format!("run {id} ({}): {e}", canonical(&assignments)),
            )
        })?;
        Ok(Run {
            id,
            point: p.index,
            assignments,
            scenario,
        })
    }
}

/// One row of a sweep summary.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// Run id.
    pub run_id: String,
    /// Grid point index.
    pub point: usize,
    /// Swept values as TOML text, in the order of [`Sweep::keys`].
    pub values: Vec<String>,
    /// Outcome status.
    pub status: String,
    /// Converged without collision.
    pub success: bool,
    /// Final distance to the source.
    pub final_distance: f64,
    /// Minimum clearance (none without obstacles).
    pub min_clearance: Option<f64>,
    /// Jumps by kind.
    pub d1a: u64,
    /// D1b jumps.
    pub d1b: u64,
    /// D2 jumps.
    pub d2: u64,
    /// D3 jumps.
    pub d3: u64,
    /// Simulated time at the end.
    pub t_end: f64,
    /// Integrator steps.
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Error message of a run that could not complete.
    pub error: Option<String>,
}

impl Row {
    fn of(run: &Run, r: &Result<RunReport, HsimError>) -> Self {
        let values = run.assignments.iter().map(|(_, v)| value_text(v)).collect();
        match r {
            Ok(rep) => {
                let o = &rep.outcome;
                Row {
                    run_id: run.id.clone(),
                    point: run.point,
                    values,
                    status: o.status.as_str().into(),
                    success: o.converged && !o.collided,
                    final_distance: o.final_distance,
                    min_clearance: o.min_clearance,
                    d1a: o.jumps.d1a,
                    d1b: o.jumps.d1b,
                    d2: o.jumps.d2,
                    d3: o.jumps.d3,
                    t_end: o.t_end,
                    steps: o.steps,
                    wall_seconds: rep.wall_seconds,
                    error: None,
                }
            }
            Err(e) => Row {
                run_id: run.id.clone(),
                point: run.point,
                values,
                status: "error".into(),
                success: false,
                final_distance: f64::NAN,
                min_clearance: None,
                d1a: 0,
                d1b: 0,
                d2: 0,
                d3: 0,
                t_end: 0.0,
                steps: 0,
                wall_seconds: 0.0,
                error: Some(e.to_string()),
            },
        }
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The CSV header of a summary.
pub fn csv_header(keys: &[String]) -> String {
    let mut h = vec!["run_id".to_string(), "point".into()];
    h.extend(keys.iter().cloned());
    h.extend(
        [
            "status",
            "success",
            "final_distance",
            "min_clearance",
            "d1a",
            "d1b",
            "d2",
            "d3",
            "jumps",
            "t_end",
            "steps",
            "wall_seconds",
            "error",
        ]
        .map(String::from),
    );
    h.iter().map(|s| csv_field(s)).collect::<Vec<_>>().join(",")
}

/// One CSV line of a row.
pub fn csv_line(r: &Row) -> String {
    let mut f = vec![r.run_id.clone(), r.point.to_string()];
    f.extend(r.values.iter().cloned());
    f.extend([
        r.status.clone(),
        r.success.to_string(),
        format!("{}", r.final_distance),
        opt(r.min_clearance),
        r.d1a.to_string(),
        r.d1b.to_string(),
        r.d2.to_string(),
        r.d3.to_string(),
        (r.d1a + r.d1b + r.d2 + r.d3).to_string(),
        format!("{}", r.t_end),
        r.steps.to_string(),
        format!("{:.6}", r.wall_seconds),
        r.error.clone().unwrap_or_default(),
    ]);
    f.iter().map(|s| csv_field(s)).collect::<Vec<_>>().join(",")
}

/// The result of a limit search at one grid point.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct LimitRow {
    /// Grid point index.
    pub point: usize,
    /// The other axes' values as TOML text.
    pub values: Vec<String>,
    /// `bracketed`, `below_low` (even the low end fails) or `above_high` (the high end succeeds).
    pub result: String,
    /// Largest value known to succeed.
    pub lower: Option<f64>,
    /// Smallest value known to fail above it.
    pub upper: Option<f64>,
    /// Whether the coarse scan was monotone (success then failure); None without a scan.
    pub monotone: Option<bool>,
    /// Runs spent on this point.
    pub runs: usize,
}

/// Where a sweep writes: `<out>/summary[-i-of-N].csv|jsonl` and `limits...`.
fn file_names(shard: Option<(usize, usize)>) -> (String, String) {
    let suffix = shard.map_or(String::new(), |(i, n)| format!("-{i}-of-{n}"));
    (format!("summary{suffix}"), format!("limits{suffix}"))
}

/// Appends rows as runs complete; each line is written whole and flushed.
struct RowLog {
    csv: File,
    jsonl: File,
}

impl RowLog {
    fn append(&mut self, r: &Row) -> std::io::Result<()> {
        self.csv
            .write_all(format!("{}\n", csv_line(r)).as_bytes())?;
        self.csv.flush()?;
        self.jsonl.write_all(
            format!(
                "{}\n",
                serde_json::to_string(r).map_err(std::io::Error::other)?
            )
            .as_bytes(),
        )?;
        self.jsonl.flush()
    }
}

/// Reads the complete rows of a JSON-lines summary (a torn last line is skipped).
pub fn read_rows(path: &Path) -> Result<Vec<Row>, HsimError> {
    let f = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(HsimError::output(path, e)),
    };
    let mut rows = Vec::new();
    for line in BufReader::new(f).lines() {
        let line = line.map_err(|e| HsimError::output(path, e))?;
        if let Ok(r) = serde_json::from_str::<Row>(&line) {
            rows.push(r);
        }
    }
    Ok(rows)
}

fn write_atomically(path: &Path, text: &str) -> Result<(), HsimError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| HsimError::output(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| HsimError::output(path, e))
}

/// Writes a complete summary (sorted by point, then run id) as CSV and JSON lines.
pub fn write_summary(
    dir: &Path,
    stem: &str,
    keys: &[String],
    rows: &mut [Row],
) -> Result<(), HsimError> {
    rows.sort_by(|a, b| (a.point, &a.run_id).cmp(&(b.point, &b.run_id)));
    let mut csv = csv_header(keys);
    csv.push('\n');
    let mut jsonl = String::new();
    for r in rows.iter() {
        csv.push_str(&csv_line(r));
        csv.push('\n');
        jsonl.push_str(&serde_json::to_string(r).map_err(|e| HsimError::output(dir, e))?);
        jsonl.push('\n');
    }
    write_atomically(&dir.join(format!("{stem}.csv")), &csv)?;
    write_atomically(&dir.join(format!("{stem}.jsonl")), &jsonl)
}

/// Options of `hsim sweep`.
pub struct SweepOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Print the number of runs and a few points, run nothing.
    pub dry_run: bool,
    /// Skip runs already in the summary.
    pub resume: bool,
    /// This shard (i, N) of the runs.
    pub shard: Option<(usize, usize)>,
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
        let min = if std::env::var_os("SLURM_ARRAY_TASK_MIN").is_some() {
            get("SLURM_ARRAY_TASK_MIN")?
        } else {
            0
        };
        let id = get("SLURM_ARRAY_TASK_ID")?;
        let i = id.checked_sub(min).ok_or_else(|| {
            format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
        })?;
        (i, get("SLURM_ARRAY_TASK_COUNT")?)
    } else {
        let (a, b) = s.split_once('/').ok_or("expected i/N or auto")?;
        (
            a.trim().parse::<usize>().map_err(|e| e.to_string())?,
            b.trim().parse::<usize>().map_err(|e| e.to_string())?,
        )
    };
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 <= i < N"));
    }
    Ok((i, n))
}

fn progress(total: u64) -> ProgressBar {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} runs  {elapsed_precise} (eta {eta})",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_prefix("sweep");
    bar
}

/// Shared state of a running sweep.
struct Ctx<'a> {
    sweep: &'a Sweep,
    out: &'a Path,
    done: HashMap<String, Row>,
    log: Mutex<RowLog>,
    new_rows: Mutex<Vec<Row>>,
    stop: &'a AtomicBool,
    bar: ProgressBar,
}

impl Ctx<'_> {
    /// Runs `run` (or returns its row from an earlier, resumed, sweep). None once interrupted.
    fn execute(&self, run: &Run) -> Option<Row> {
        if let Some(r) = self.done.get(&run.id) {
            self.bar.inc(1);
            return Some(r.clone());
        }
        if self.stop.load(Ordering::SeqCst) {
            return None;
        }
        let logs = self.out.join("runs");
        let with_log = self.sweep.mcap == McapMode::All;
        let mut result = run_scenario(
            &run.scenario,
            with_log.then_some(logs.as_path()),
            ProgressBar::hidden(),
        );
        let mut row = Row::of(run, &result);
        if self.sweep.mcap == McapMode::Failed && !row.success && row.error.is_none() {
            // Deterministic: the rerun with a log is the same run.
            let wall = row.wall_seconds;
            result = run_scenario(&run.scenario, Some(logs.as_path()), ProgressBar::hidden());
            row = Row::of(run, &result);
            row.wall_seconds = wall;
        }
        if let Err(e) = self.log.lock().expect("row log").append(&row) {
            eprintln!("error: cannot append to the summary: {e}");
            self.stop.store(true, Ordering::SeqCst);
        }
        self.new_rows.lock().expect("rows").push(row.clone());
        self.bar.inc(1);
        Some(row)
    }

    /// The limit search at one grid point.
    fn limit(&self, p: &Point, spec: &LimitSpec) -> Result<Option<LimitRow>, HsimError> {
        let runs = std::cell::Cell::new(0usize);
        let eval = |v: f64| -> Result<Option<bool>, HsimError> {
            runs.set(runs.get() + 1);
            let run = self.sweep.run(p, Some(v))?;
            Ok(self.execute(&run).map(|r| r.success))
        };
        let values: Vec<String> = p.assignments.iter().map(|(_, v)| value_text(v)).collect();
        let (mut lo, mut hi, monotone);
        if spec.scan >= 2 {
            let vs: Vec<f64> = (0..spec.scan)
                .map(|k| spec.low + (spec.high - spec.low) * k as f64 / (spec.scan - 1) as f64)
                .collect();
            // The scan's runs are independent: run them in parallel.
            let scanned: Vec<Option<bool>> = vs
                .par_iter()
                .map(|&v| -> Result<Option<bool>, HsimError> {
                    let run = self.sweep.run(p, Some(v))?;
                    Ok(self.execute(&run).map(|r| r.success))
                })
                .collect::<Result<_, _>>()?;
            runs.set(runs.get() + vs.len());
            let Some(ok) = scanned.into_iter().collect::<Option<Vec<bool>>>() else {
                return Ok(None);
            };
            let first_fail = ok.iter().position(|s| !s);
            monotone = Some(first_fail.is_none_or(|k| ok[k..].iter().all(|s| !s)));
            match first_fail {
                None => {
                    return Ok(Some(LimitRow {
                        point: p.index,
                        values,
                        result: "above_high".into(),
                        lower: Some(spec.high),
                        upper: None,
                        monotone,
                        runs: runs.get(),
                    }))
                }
                Some(0) => {
                    return Ok(Some(LimitRow {
                        point: p.index,
                        values,
                        result: "below_low".into(),
                        lower: None,
                        upper: Some(spec.low),
                        monotone,
                        runs: runs.get(),
                    }))
                }
                Some(k) => {
                    lo = vs[k - 1];
                    hi = vs[k];
                }
            }
        } else {
            monotone = None;
            let (Some(low_ok), Some(high_ok)) = (eval(spec.low)?, eval(spec.high)?) else {
                return Ok(None);
            };
            let result = if !low_ok {
                Some(("below_low", None, Some(spec.low)))
            } else if high_ok {
                Some(("above_high", Some(spec.high), None))
            } else {
                None
            };
            if let Some((res, lower, upper)) = result {
                return Ok(Some(LimitRow {
                    point: p.index,
                    values,
                    result: res.into(),
                    lower,
                    upper,
                    monotone,
                    runs: runs.get(),
                }));
            }
            lo = spec.low;
            hi = spec.high;
        }
        while hi - lo > spec.tolerance {
            let mid = 0.5 * (lo + hi);
            match eval(mid)? {
                Some(true) => lo = mid,
                Some(false) => hi = mid,
                None => return Ok(None),
            }
        }
        Ok(Some(LimitRow {
            point: p.index,
            values,
            result: "bracketed".into(),
            lower: Some(lo),
            upper: Some(hi),
            monotone,
            runs: runs.get(),
        }))
    }
}

/// `hsim sweep`. Returns Ok(true) when complete, Ok(false) when interrupted.
pub fn sweep(path: &Path, opts: &SweepOptions, stop: &AtomicBool) -> Result<bool, HsimError> {
    let sweep = Sweep::load(path)?;
    let points = sweep.points();
    let mine: Vec<&Point> = points
        .iter()
        .filter(|p| opts.shard.is_none_or(|(i, n)| p.index % n == i))
        .collect();
    let keys = sweep.keys();
    if opts.dry_run {
        match &sweep.limit {
            None => outln!("{}: {} runs ({} in this shard)", sweep.name, points.len(), mine.len()),
            Some((k, l)) => outln!(
                "{}: limit search on {k} in [{}, {}] to {} at {} grid points ({} in this shard), about {} runs each",
                sweep.name,
                l.low,
                l.high,
                l.tolerance,
                points.len(),
                mine.len(),
                l.scan.max(2) + ((l.high - l.low) / l.tolerance).log2().ceil().max(0.0) as usize
            ),
        }
        for p in mine.iter().take(5) {
            let run = sweep.run(p, sweep.limit.as_ref().map(|(_, l)| l.low))?;
            outln!(
                "  run {} point {}: {}",
                run.id,
                p.index,
                canonical(&run.assignments)
            );
        }
        if mine.len() > 5 {
            outln!("  ... {} more", mine.len() - 5);
        }
        return Ok(true);
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| HsimError::output(&opts.out, e))?;
    if sweep.mcap != McapMode::None {
        let runs = opts.out.join("runs");
        std::fs::create_dir_all(&runs).map_err(|e| HsimError::output(&runs, e))?;
    }
    let (stem, limits_stem) = file_names(opts.shard);
    let jsonl_path = opts.out.join(format!("{stem}.jsonl"));
    let mut previous = if opts.resume {
        read_rows(&jsonl_path)?
    } else {
        Vec::new()
    };
    // Start from the complete rows only (drops a line torn by an interrupt).
    write_summary(&opts.out, &stem, &keys, &mut previous)?;
    let open = |p: PathBuf| {
        OpenOptions::new()
            .append(true)
            .open(&p)
            .map_err(|e| HsimError::output(&p, e))
    };
    let log = RowLog {
        csv: open(opts.out.join(format!("{stem}.csv")))?,
        jsonl: open(jsonl_path)?,
    };
    let total = match &sweep.limit {
        None => mine.len() as u64,
        Some(_) => 0,
    };
    let ctx = Ctx {
        sweep: &sweep,
        out: &opts.out,
        done: previous
            .iter()
            .map(|r| (r.run_id.clone(), r.clone()))
            .collect(),
        log: Mutex::new(log),
        new_rows: Mutex::new(Vec::new()),
        stop,
        bar: progress(total),
    };
    let complete = match &sweep.limit {
        None => {
            let runs: Vec<Run> = mine
                .iter()
                .map(|p| sweep.run(p, None))
                .collect::<Result<_, _>>()?;
            let rows: Vec<Option<Row>> = runs.par_iter().map(|r| ctx.execute(r)).collect();
            rows.iter().all(Option::is_some)
        }
        Some((_, spec)) => {
            let results: Vec<Result<Option<LimitRow>, HsimError>> =
                mine.par_iter().map(|p| ctx.limit(p, spec)).collect();
            let mut limits = Vec::new();
            for r in results {
                if let Some(l) = r? {
                    limits.push(l);
                }
            }
            let complete = limits.len() == mine.len();
            if complete {
                write_limits(&opts.out, &limits_stem, &sweep, &mut limits)?;
                for l in &limits {
                    outln!(
                        "limit at point {} ({}): {} lower={} upper={} monotone={} runs={}",
                        l.point,
                        l.values.join(", "),
                        l.result,
                        opt(l.lower),
                        opt(l.upper),
                        l.monotone.map_or("-".to_string(), |m| m.to_string()),
                        l.runs
                    );
                }
            }
            complete
        }
    };
    ctx.bar.finish_and_clear();
    let mut rows = previous;
    rows.extend(ctx.new_rows.into_inner().expect("rows"));
    if complete {
        write_summary(&opts.out, &stem, &keys, &mut rows)?;
    }
    let ok = rows.iter().filter(|r| r.success).count();
    outln!(
        "{}: {} runs in the summary, {} converged without collision -> {}",
        sweep.name,
        rows.len(),
        ok,
        opts.out.join(format!("{stem}.csv")).display()
    );
    Ok(complete)
}

fn write_limits(
    dir: &Path,
    stem: &str,
    sweep: &Sweep,
    limits: &mut [LimitRow],
) -> Result<(), HsimError> {
    limits.sort_by_key(|l| l.point);
    let axis_keys: Vec<String> = sweep.axes.iter().flat_map(|a| a.keys.clone()).collect();
    let mut csv = ["point".to_string()]
        .into_iter()
        .chain(axis_keys.iter().cloned())
        .chain(["result", "lower", "upper", "monotone", "runs"].map(String::from))
        .map(|s| csv_field(&s))
        .collect::<Vec<_>>()
        .join(",");
    csv.push('\n');
    let mut jsonl = String::new();
    for l in limits.iter() {
        let mut f = vec![l.point.to_string()];
        f.extend(l.values.iter().cloned());
        f.extend([
            l.result.clone(),
            opt(l.lower),
            opt(l.upper),
            l.monotone.map_or(String::new(), |m| m.to_string()),
            l.runs.to_string(),
        ]);
        csv.push_str(&f.iter().map(|s| csv_field(s)).collect::<Vec<_>>().join(","));
        csv.push('\n');
        jsonl.push_str(&serde_json::to_string(l).map_err(|e| HsimError::output(dir, e))?);
        jsonl.push('\n');
    }
    write_atomically(&dir.join(format!("{stem}.csv")), &csv)?;
    write_atomically(&dir.join(format!("{stem}.jsonl")), &jsonl)
}

/// `hsim merge`: joins shard summaries of `sweep` from `dirs` into `out`; fails unless every run
/// of the sweep appears exactly once (for a limit search: every grid point's result).
pub fn merge(sweep_path: &Path, dirs: &[PathBuf], out: &Path) -> Result<(), HsimError> {
    let sweep = Sweep::load(sweep_path)?;
    let points = sweep.points();
    let mut rows: Vec<Row> = Vec::new();
    let mut limits: Vec<LimitRow> = Vec::new();
    for d in dirs {
        let entries = std::fs::read_dir(d).map_err(|e| HsimError::output(d, e))?;
        let mut names: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        names.sort();
        for p in names {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if name.starts_with("summary") && name.ends_with(".jsonl") {
                rows.extend(read_rows(&p)?);
            } else if name.starts_with("limits") && name.ends_with(".jsonl") {
                let text = std::fs::read_to_string(&p).map_err(|e| HsimError::output(&p, e))?;
                for line in text.lines() {
                    let l: LimitRow =
                        serde_json::from_str(line).map_err(|e| HsimError::output(&p, e))?;
                    limits.push(l);
                }
            }
        }
    }
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for r in &rows {
        *seen.entry(r.run_id.as_str()).or_default() += 1;
    }
    let dup: Vec<&&str> = seen
        .iter()
        .filter(|(_, n)| **n > 1)
        .map(|(k, _)| k)
        .collect();
    if !dup.is_empty() {
        return Err(HsimError::output(
            out,
            format!(
                "{} run ids appear more than once, e.g. {}",
                dup.len(),
                dup[0]
            ),
        ));
    }
    match &sweep.limit {
        None => {
            let expected: Vec<String> = points
                .iter()
                .map(|p| sweep.run(p, None).map(|r| r.id))
                .collect::<Result<_, _>>()?;
            let missing: Vec<&String> = expected
                .iter()
                .filter(|id| !seen.contains_key(id.as_str()))
                .collect();
            if !missing.is_empty() {
                return Err(HsimError::output(
                    out,
                    format!(
                        "{} of {} runs are missing, e.g. {}",
                        missing.len(),
                        expected.len(),
                        missing[0]
                    ),
                ));
            }
            if rows.len() != expected.len() {
                return Err(HsimError::output(
                    out,
                    format!("{} rows for a sweep of {} runs", rows.len(), expected.len()),
                ));
            }
        }
        Some(_) => {
            let mut per_point = vec![0usize; points.len()];
            for l in &limits {
                if let Some(c) = per_point.get_mut(l.point) {
                    *c += 1;
                }
            }
            if let Some((p, c)) = per_point.iter().enumerate().find(|(_, c)| **c != 1) {
                return Err(HsimError::output(
                    out,
                    format!("grid point {p} has {c} limit results (need exactly 1)"),
                ));
            }
        }
    }
    std::fs::create_dir_all(out).map_err(|e| HsimError::output(out, e))?;
    write_summary(out, "summary", &sweep.keys(), &mut rows)?;
    if sweep.limit.is_some() {
        write_limits(out, "limits", &sweep, &mut limits)?;
    }
    outln!(
        "merged {} runs into {}",
        rows.len(),
        out.join("summary.csv").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_keys_set_nested_tables_and_array_elements() {
        let mut t: toml::Table =
            toml::from_str("[a]\nb = 1\n[[obs]]\nc = [0.0, 0.0]\n[[obs]]\nc = [1.0, 1.0]\n")
                .unwrap();
        set_key(&mut t, "a.b", toml::Value::Integer(2)).unwrap();
        set_key(&mut t, "x.y", toml::Value::Float(0.5)).unwrap();
        set_key(
            &mut t,
            "obs[1].c",
            toml::Value::Array(vec![toml::Value::Float(2.0), toml::Value::Float(3.0)]),
        )
        .unwrap();
        assert_eq!(t["a"]["b"].as_integer(), Some(2));
        assert_eq!(t["x"]["y"].as_float(), Some(0.5));
        assert_eq!(t["obs"][1]["c"][1].as_float(), Some(3.0));
        assert!(set_key(&mut t, "obs[5].c", toml::Value::Integer(0)).is_err());
        assert!(set_key(&mut t, "a.b.c", toml::Value::Integer(0)).is_err());
    }

    #[test]
    fn run_ids_depend_on_the_parameters_only() {
        let a = vec![("k".to_string(), toml::Value::Float(0.1))];
        let b = vec![("k".to_string(), toml::Value::Float(0.2))];
        assert_eq!(fnv1a(&canonical(&a)), fnv1a(&canonical(&a.clone())));
        assert_ne!(fnv1a(&canonical(&a)), fnv1a(&canonical(&b)));
        assert_eq!(value_text(&toml::Value::Float(1.0)), "1.0");
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
    }
}
