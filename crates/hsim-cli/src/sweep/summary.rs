//! A sweep's outputs: one row per run and one limit row per grid point, as CSV and JSON lines,
//! appended as runs complete and rewritten whole, sorted, at the end.

use super::plan::RunSpec;
use crate::runner::RunReport;
use crate::Error;
use controllers::Status;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// One row of a sweep summary.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// Run id.
    pub run_id: String,
    /// Grid point index.
    pub point: usize,
    /// Swept values as TOML text, in the order of the sweep's keys.
    pub values: Vec<String>,
    /// Outcome status (`error` for a run that could not complete).
    pub status: Status,
    /// Converged without collision.
    pub success: bool,
    /// Final distance to the source; none where the run has no finite one (it diverged, or it
    /// could not run): `null` in JSON, an empty CSV field.
    pub final_distance: Option<f64>,
    /// Minimum clearance (none without obstacles).
    pub min_clearance: Option<f64>,
    /// First time within the outcome's tolerance of the source (none if never).
    #[serde(default)]
    pub first_arrival: Option<f64>,
    /// D1a jumps.
    pub d1a: u64,
    /// D1b jumps.
    pub d1b: u64,
    /// D2 jumps.
    pub d2: u64,
    /// D3 jumps.
    pub d3: u64,
    /// Simulated time at the end.
    #[serde(deserialize_with = "number_or_nan")]
    pub t_end: f64,
    /// Integrator steps.
    pub steps: u64,
    /// Wall time of the run (s).
    #[serde(deserialize_with = "number_or_nan")]
    pub wall_seconds: f64,
    /// Error message of a run that could not complete.
    pub error: Option<String>,
}

impl Row {
    /// The row of `run` from its result.
    pub fn of(run: &RunSpec, r: &Result<RunReport, Error>) -> Self {
        let values = run
            .assignments
            .iter()
            .map(|(_, v)| super::value_text(v))
            .collect();
        let mut row = Row {
            run_id: run.id.clone(),
            point: run.point,
            values,
            status: Status::Error,
            success: false,
            final_distance: None,
            min_clearance: None,
            first_arrival: None,
            d1a: 0,
            d1b: 0,
            d2: 0,
            d3: 0,
            t_end: 0.0,
            steps: 0,
            wall_seconds: 0.0,
            error: None,
        };
        match r {
            Ok(rep) => {
                let o = &rep.outcome;
                row.status = o.status;
                row.success = o.converged && !o.collided;
                row.final_distance = Some(o.final_distance).filter(|d| d.is_finite());
                row.min_clearance = o.min_clearance;
                row.first_arrival = o.first_arrival;
                (row.d1a, row.d1b, row.d2, row.d3) =
                    (o.jumps.d1a, o.jumps.d1b, o.jumps.d2, o.jumps.d3);
                row.t_end = o.t_end;
                row.steps = o.steps;
                row.wall_seconds = rep.wall_seconds;
            }
            Err(e) => row.error = Some(e.to_string()),
        }
        row
    }
}

/// A number as JSON writes it: a number, or `null` for one that is not finite (NaN on reading).
fn number_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// What a limit search found at one grid point.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LimitResult {
    /// The limit lies between `lower` and `upper`.
    Bracketed,
    /// Even the low end fails.
    BelowLow,
    /// The high end succeeds.
    AboveHigh,
}

impl LimitResult {
    /// The name in summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            LimitResult::Bracketed => "bracketed",
            LimitResult::BelowLow => "below_low",
            LimitResult::AboveHigh => "above_high",
        }
    }
}

/// The result of a limit search at one grid point.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct LimitRow {
    /// Grid point index.
    pub point: usize,
    /// The other axes' values as TOML text.
    pub values: Vec<String>,
    /// What the search found.
    pub result: LimitResult,
    /// Largest value known to succeed.
    pub lower: Option<f64>,
    /// Smallest value known to fail above it.
    pub upper: Option<f64>,
    /// Whether the coarse scan was monotone (success then failure); None without a scan.
    pub monotone: Option<bool>,
    /// Runs spent on this point.
    pub runs: usize,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn csv_join<S: AsRef<str>>(fields: impl IntoIterator<Item = S>) -> String {
    fields
        .into_iter()
        .map(|s| csv_field(s.as_ref()))
        .collect::<Vec<_>>()
        .join(",")
}

/// A number, or nothing.
pub fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The CSV header of a summary.
pub fn csv_header(keys: &[String]) -> String {
    let tail = [
        "status",
        "success",
        "final_distance",
        "min_clearance",
        "first_arrival",
        "d1a",
        "d1b",
        "d2",
        "d3",
        "jumps",
        "t_end",
        "steps",
        "wall_seconds",
        "error",
    ];
    csv_join(
        ["run_id", "point"]
            .iter()
            .map(|s| s.to_string())
            .chain(keys.iter().cloned())
            .chain(tail.map(String::from)),
    )
}

/// One CSV line of a row.
pub fn csv_line(r: &Row) -> String {
    let mut f = vec![r.run_id.clone(), r.point.to_string()];
    f.extend(r.values.iter().cloned());
    f.extend([
        r.status.as_str().to_string(),
        r.success.to_string(),
        opt(r.final_distance),
        opt(r.min_clearance),
        opt(r.first_arrival),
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
    csv_join(f)
}

fn limit_line(l: &LimitRow) -> String {
    let mut f = vec![l.point.to_string()];
    f.extend(l.values.iter().cloned());
    f.extend([
        l.result.as_str().to_string(),
        opt(l.lower),
        opt(l.upper),
        l.monotone.map_or(String::new(), |m| m.to_string()),
        l.runs.to_string(),
    ]);
    csv_join(f)
}

/// Where a sweep writes: `<out>/summary[-i-of-N].csv|jsonl` and `limits...`.
pub fn file_names(shard: Option<(usize, usize)>) -> (String, String) {
    let suffix = shard.map_or(String::new(), |(i, n)| format!("-{i}-of-{n}"));
    (format!("summary{suffix}"), format!("limits{suffix}"))
}

/// Appends rows as runs complete; each line is written whole and flushed.
pub struct RowLog {
    csv: (PathBuf, File),
    jsonl: (PathBuf, File),
}

impl RowLog {
    /// Opens `<dir>/<stem>.csv` and `.jsonl` for appending.
    pub fn open(dir: &Path, stem: &str) -> Result<Self, Error> {
        let open = |p: PathBuf| match OpenOptions::new().append(true).open(&p) {
            Ok(f) => Ok((p, f)),
            Err(e) => Err(Error::write(p, e)),
        };
        Ok(Self {
            csv: open(dir.join(format!("{stem}.csv")))?,
            jsonl: open(dir.join(format!("{stem}.jsonl")))?,
        })
    }

    /// Appends `r` to both files.
    pub fn append(&mut self, r: &Row) -> Result<(), Error> {
        let json = serde_json::to_string(r).map_err(|e| Error::write(&self.jsonl.0, e.into()))?;
        for ((path, f), line) in [(&mut self.csv, csv_line(r)), (&mut self.jsonl, json)] {
            f.write_all(format!("{line}\n").as_bytes())
                .and_then(|()| f.flush())
                .map_err(|e| Error::write(path.clone(), e))?;
        }
        Ok(())
    }
}

/// Reads the rows of a JSON-lines summary. Only the last line can be torn (by a hard kill while
/// it was appended; it then has no line end) and it is dropped; any other line that is not a
/// row is an error naming the file and the line.
pub fn read_rows(path: &Path) -> Result<Vec<Row>, Error> {
    let f = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::read(path, e)),
    };
    let mut reader = BufReader::new(f);
    let (mut rows, mut line, mut number) = (Vec::new(), String::new(), 0);
    loop {
        line.clear();
        if reader
            .read_line(&mut line)
            .map_err(|e| Error::read(path, e))?
            == 0
        {
            return Ok(rows);
        }
        number += 1;
        let whole = line.ends_with('\n');
        match serde_json::from_str::<Row>(line.trim_end()) {
            Ok(r) => rows.push(r),
            Err(_) if !whole => return Ok(rows),
            Err(e) => return Err(not_a_row(path, number, "summary row", &e)),
        }
    }
}

fn not_a_row(path: &Path, line: usize, what: &str, e: &serde_json::Error) -> Error {
    Error::invalid(path, line, "", format!("not a {what}: {e}"))
}

/// Reads a JSON-lines file of limit rows (every line one; the file is written whole).
pub fn read_limits(path: &Path) -> Result<Vec<LimitRow>, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|e| not_a_row(path, i + 1, "limit row", &e))
        })
        .collect()
}

fn write_atomically(path: &Path, text: &str) -> Result<(), Error> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::write(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::write(path, e))
}

/// Writes `lines` under `header` as `<stem>.csv` and `items` as `<stem>.jsonl`, each whole.
fn write_pair<T: Serialize>(
    dir: &Path,
    stem: &str,
    header: String,
    items: &[T],
    line: impl Fn(&T) -> String,
) -> Result<(), Error> {
    let mut csv = header;
    csv.push('\n');
    let mut jsonl = String::new();
    for it in items {
        csv.push_str(&line(it));
        csv.push('\n');
        let j = serde_json::to_string(it).map_err(|e| Error::write(dir, e.into()))?;
        jsonl.push_str(&j);
        jsonl.push('\n');
    }
    write_atomically(&dir.join(format!("{stem}.csv")), &csv)?;
    write_atomically(&dir.join(format!("{stem}.jsonl")), &jsonl)
}

/// Writes a complete summary (sorted by point, then run id) as CSV and JSON lines.
pub fn write_summary(
    dir: &Path,
    stem: &str,
    keys: &[String],
    rows: &mut [Row],
) -> Result<(), Error> {
    rows.sort_by(|a, b| (a.point, &a.run_id).cmp(&(b.point, &b.run_id)));
    write_pair(dir, stem, csv_header(keys), rows, csv_line)
}

/// Writes the limit rows (sorted by point) as CSV and JSON lines.
pub fn write_limits(
    dir: &Path,
    stem: &str,
    axis_keys: &[String],
    limits: &mut [LimitRow],
) -> Result<(), Error> {
    limits.sort_by_key(|l| l.point);
    let tail = ["result", "lower", "upper", "monotone", "runs"].map(String::from);
    let header = csv_join(
        std::iter::once("point".to_string())
            .chain(axis_keys.iter().cloned())
            .chain(tail),
    );
    write_pair(dir, stem, header, limits, limit_line)
}
