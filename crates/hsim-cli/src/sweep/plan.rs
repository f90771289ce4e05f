//! The sweep file: a base scenario, fixed settings, axes and an optional limit search, read
//! once and validated before anything runs; every run's scenario is built from the parsed base
//! with its assignments applied (docs/sweeps.md).

use super::McapMode;
use crate::keys::{self, Seg};
use crate::scenario::{self, Scenario};
use crate::Error;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// A sweep file as written (docs/sweeps.md).
#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSweep {
    name: Option<String>,
    base: String,
    #[serde(default)]
    mcap: Option<McapMode>,
    #[serde(default)]
    mcap_ensemble: Option<PathBuf>,
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, serde_json::Value>")]
    set: BTreeMap<String, toml::Value>,
    #[serde(default)]
    axis: Vec<RawAxis>,
    limit: Option<RawLimit>,
    #[serde(default = "default_max_runs")]
    max_runs: usize,
}

/// The default bound on a sweep's grid points (`max_runs` in the sweep file raises it).
pub const DEFAULT_MAX_RUNS: usize = 100_000;

/// What one summary row is reckoned to cost in memory while a sweep runs and writes its summary
/// (the row, its copy for the final summary, and its CSV and JSON lines), in bytes.
pub const ROW_BYTES: usize = 2048;

fn default_max_runs() -> usize {
    DEFAULT_MAX_RUNS
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: Option<String>,
    zip: Option<Vec<String>>,
    #[schemars(with = "Option<Vec<serde_json::Value>>")]
    values: Option<Vec<toml::Value>>,
    linspace: Option<Vec<f64>>,
    logspace: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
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
    /// The values, computed point by point for a range.
    values: Values,
}

/// The values of an axis: a list as written, or a range whose k-th value is computed when it
/// is needed (so that a long range takes no memory).
#[derive(Debug, Clone)]
enum Values {
    /// Each point gives one value per key.
    List(Vec<Vec<toml::Value>>),
    /// `n` values from a to b, evenly or (log) geometrically spaced; one key.
    Range { a: f64, b: f64, n: usize, log: bool },
}

impl Axis {
    /// The number of points on the axis.
    pub fn len(&self) -> usize {
        match &self.values {
            Values::List(v) => v.len(),
            Values::Range { n, .. } => *n,
        }
    }

    /// Never true: an axis has at least one point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `k`-th point's (key, value) pairs, appended to `out`.
    fn assign(&self, k: usize, out: &mut Vec<(String, toml::Value)>) {
        match &self.values {
            Values::List(v) => out.extend(self.keys.iter().cloned().zip(v[k].iter().cloned())),
            &Values::Range { a, b, n, log } => out.push((
                self.keys[0].clone(),
                toml::Value::Float(spaced_value((a, b, n), log, k)),
            )),
        }
    }
}

/// A search for the largest value of the limit key whose run converges without collision.
#[derive(Debug, Clone, Copy)]
pub struct LimitSpec {
    /// Lower end of the search.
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
    text: String,
    /// Sweep name (prefix of run names).
    pub name: String,
    base_path: PathBuf,
    base_text: String,
    base: toml::Table,
    /// The keys `[set]` fixes.
    set: Vec<String>,
    /// The axes, first varying slowest.
    pub axes: Vec<Axis>,
    /// The number of grid points, at most `max_runs`.
    count: usize,
    /// The limit key and search, if any.
    pub limit: Option<(String, LimitSpec)>,
    /// Which runs write logs.
    pub mcap: McapMode,
    /// The file of the sweep's runs in one view (docs/foxglove.md), as the sweep file gives
    /// it: relative to the output folder.
    pub mcap_ensemble: Option<PathBuf>,
}

/// One point of the product of the axes.
#[derive(Debug, Clone)]
pub struct Point {
    /// Position in the product (first axis slowest).
    pub index: usize,
    /// (key, value) for every axis key.
    pub assignments: Vec<(String, toml::Value)>,
}

/// The points of a sweep or of one shard, in index order, each computed when it is reached.
#[derive(Debug, Clone)]
pub struct Points<'a> {
    sweep: &'a Sweep,
    next: usize,
    step: usize,
}

impl Iterator for Points<'_> {
    type Item = Point;

    fn next(&mut self) -> Option<Point> {
        if self.next >= self.sweep.count {
            return None;
        }
        let p = self.sweep.point(self.next);
        self.next = self.next.saturating_add(self.step);
        Some(p)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self
            .sweep
            .count
            .saturating_sub(self.next)
            .div_ceil(self.step);
        (n, Some(n))
    }
}

impl ExactSizeIterator for Points<'_> {}

/// A run: its point, its assignments and its id.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Derived from the parameters only (FNV-1a of the assignments).
    pub id: String,
    /// The grid point.
    pub point: usize,
    /// All assignments, the limit key's last.
    pub assignments: Vec<(String, toml::Value)>,
}

/// A run with its validated scenario.
#[derive(Debug, Clone)]
pub struct Run {
    /// Which run.
    pub spec: RunSpec,
    /// Its scenario.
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

/// `key=value;...`, the text the run id is the hash of.
pub fn canonical(assignments: &[(String, toml::Value)]) -> String {
    assignments
        .iter()
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(";")
}

/// A value as TOML text (inline), as it appears in summaries.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => {
            let s = format!("{f}");
            if s.contains(['.', 'e', 'E', 'i', 'N']) {
                s
            } else {
                format!("{s}.0")
            }
        }
        toml::Value::Array(a) => format!(
            "[{}]",
            a.iter().map(value_text).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

/// The `k`-th of `n` values from a to b, evenly or (log) geometrically spaced.
fn spaced_value((a, b, n): (f64, f64, usize), log: bool, k: usize) -> f64 {
    let f = if n == 1 {
        0.0
    } else {
        k as f64 / (n - 1) as f64
    };
    if log {
        (a.ln() + f * (b.ln() - a.ln())).exp()
    } else {
        a + f * (b - a)
    }
}

/// A range of `n` values from a to b, checked: at most `max` of them.
fn spaced(
    path: &Path,
    akey: &str,
    (a, b, n): (f64, f64, usize),
    log: bool,
    max: usize,
) -> Result<Values, Error> {
    if n > max {
        let m = format!("{n} values; a sweep has at most max_runs = {max} points");
        return Err(Error::invalid(path, 0, akey, m));
    }
    if n < 1 || !a.is_finite() || !b.is_finite() || (log && (a <= 0.0 || b <= 0.0)) {
        return Err(Error::invalid(
            path,
            0,
            akey,
            "a range needs finite ends (positive for logspace) and a count >= 1",
        ));
    }
    Ok(Values::Range { a, b, n, log })
}

/// `[start, stop, count]`: exactly three numbers, the count a whole number.
fn range(path: &Path, akey: &str, r: &[f64]) -> Result<(f64, f64, usize), Error> {
    match *r {
        [a, b, n] if n >= 0.0 && n.fract() == 0.0 && n <= usize::MAX as f64 => {
            Ok((a, b, n as usize))
        }
        _ => Err(Error::invalid(
            path,
            0,
            akey,
            format!("a range is [start, stop, count] with a whole count (got {r:?})"),
        )),
    }
}

/// One `[[axis]]` table, checked.
fn axis(path: &Path, i: usize, a: &RawAxis, max: usize) -> Result<Axis, Error> {
    let akey = format!("axis[{i}]");
    let keys = match (&a.key, &a.zip) {
        (Some(k), None) => vec![k.clone()],
        (None, Some(z)) if !z.is_empty() => z.clone(),
        _ => {
            return Err(Error::invalid(
                path,
                0,
                &akey,
                "give exactly one of `key` or `zip`",
            ))
        }
    };
    let values = match (&a.values, &a.linspace, &a.logspace) {
        (Some(v), None, None) => list(path, &akey, keys.len(), v)?,
        (None, Some(r), None) => spaced(path, &akey, range(path, &akey, r)?, false, max)?,
        (None, None, Some(r)) => spaced(path, &akey, range(path, &akey, r)?, true, max)?,
        _ => {
            let m = "give exactly one of `values`, `linspace` or `logspace`";
            return Err(Error::invalid(path, 0, &akey, m));
        }
    };
    if let (Values::Range { a, b, n, log }, true) = (&values, keys.len() > 1) {
        let first = toml::Value::Float(spaced_value((*a, *b, *n), *log, 0));
        return Err(zip_error(path, &akey, keys.len(), &first));
    }
    Ok(Axis { keys, values })
}

/// The values of a `values` list, each a list of one value per key for a zip.
fn list(path: &Path, akey: &str, keys: usize, values: &[toml::Value]) -> Result<Values, Error> {
    if values.is_empty() {
        return Err(Error::invalid(path, 0, akey, "no values"));
    }
    let points = values
        .iter()
        .map(|v| match v {
            v if keys == 1 => Ok(vec![v.clone()]),
            toml::Value::Array(a) if a.len() == keys => Ok(a.clone()),
            other => Err(zip_error(path, akey, keys, other)),
        })
        .collect::<Result<_, _>>()?;
    Ok(Values::List(points))
}

fn zip_error(path: &Path, akey: &str, keys: usize, got: &toml::Value) -> Error {
    Error::invalid(
        path,
        0,
        akey,
        format!(
            "a zip of {keys} keys needs each value to be a list of {keys} (got {})",
            value_text(got)
        ),
    )
}

/// The largest magnitude of a limit search's ends: the sum of two values of the bracket stays
/// finite.
const LIMIT_REACH: f64 = f64::MAX / 4.0;

/// The `[limit]` table, checked against the axes.
fn limit(path: &Path, l: RawLimit, axes: &[Axis]) -> Result<(String, LimitSpec), Error> {
    let err = |key: &str, m: &str| Error::invalid(path, 0, key, m);
    if !(l.low.is_finite() && l.high.is_finite() && l.low < l.high) {
        return Err(err("limit", "needs finite low < high"));
    }
    if !(l.tolerance > 0.0 && l.tolerance.is_finite()) {
        return Err(err("limit.tolerance", "must be > 0"));
    }
    // The bisection adds the ends of its bracket, and halves it only while doubles lie
    // between them: bounded ends and a tolerance above the doubles' spacing end it.
    let reach = l.low.abs().max(l.high.abs());
    if reach > LIMIT_REACH {
        let m = format!("low and high must lie within +-{LIMIT_REACH:e}");
        return Err(err("limit", &m));
    }
    let spacing = 2.0 * f64::EPSILON * reach;
    if l.tolerance < spacing {
        let m = format!(
            "{} is finer than doubles can split [{}, {}] (at least {spacing:e})",
            l.tolerance, l.low, l.high
        );
        return Err(err("limit.tolerance", &m));
    }
    if l.scan == 1 {
        return Err(err("limit.scan", "a scan needs 0 or at least 2 points"));
    }
    if axes.iter().any(|a| a.keys.contains(&l.key)) {
        return Err(err("limit.key", "the limit key cannot also be an axis"));
    }
    let spec = LimitSpec {
        low: l.low,
        high: l.high,
        tolerance: l.tolerance,
        scan: l.scan,
    };
    Ok((l.key, spec))
}

impl Sweep {
    /// Reads and validates a sweep file and its base scenario, and checks every grid point
    /// (both ends of a limit search) before anything runs.
    pub fn load(path: &Path) -> Result<Self, Error> {
        Self::load_until(path, &AtomicBool::new(false))
    }

    /// As [`Sweep::load`], stopping with [`Error::Interrupted`] once `stop` is set.
    pub fn load_until(path: &Path, stop: &AtomicBool) -> Result<Self, Error> {
        Self::load_shard(path, None, stop)
    }

    /// As [`Sweep::load_until`] for the points of `shard` (i, N) alone: refuses a shard whose
    /// rows cannot fit in memory ([`Sweep::fits`]), then checks the shard's points.
    pub fn load_shard(
        path: &Path,
        shard: Option<(usize, usize)>,
        stop: &AtomicBool,
    ) -> Result<Self, Error> {
        let sweep = Self::open(path)?;
        sweep.fits(shard)?;
        sweep.check_points(shard, stop)?;
        Ok(sweep)
    }

    /// Reads and validates a sweep file and its base scenario and counts the grid points, but
    /// builds no run's scenario (what `hsim merge` needs: the run ids).
    pub fn open(path: &Path) -> Result<Self, Error> {
        let text = scenario::read_text(path)?;
        // Errors of the sweep file's own keys get the key's line.
        let loc = scenario::Locator::new(path, &text);
        let located = |e: Error| match e {
            Error::Invalid { at, message } if at.line == 0 && at.file == path => {
                loc.error(&at.key, message)
            }
            e => e,
        };
        Self::parse(path, text.clone()).map_err(located)
    }

    fn parse(path: &Path, text: String) -> Result<Self, Error> {
        let raw: RawSweep =
            toml::from_str(&text).map_err(|e| scenario::toml_error(path, &text, &e))?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&raw.base);
        let base_text = scenario::read_text(&base_path)?;
        // The base must itself be a valid scenario.
        scenario::parse(&base_path, &base_text)?;
        let mut base: toml::Table = toml::from_str(&base_text)
            .map_err(|e| scenario::toml_error(&base_path, &base_text, &e))?;
        for (k, v) in &raw.set {
            keys::set(&mut base, k, v.clone())
                .map_err(|m| Error::invalid(path, 0, format!("set.{k}"), m))?;
        }
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned())
        });
        let axes = raw
            .axis
            .iter()
            .enumerate()
            .map(|(i, a)| axis(path, i, a, raw.max_runs))
            .collect::<Result<Vec<_>, _>>()?;
        // The product is counted; points are computed one at a time when they are needed.
        let count = axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.len()));
        let Some(count) = count.filter(|&n| n <= raw.max_runs) else {
            let n = axes.iter().map(|a| a.len() as f64).product::<f64>();
            let m = format!(
                "{n:.0} grid points, more than max_runs = {}; raise max_runs if that is intended",
                raw.max_runs
            );
            return Err(Error::invalid(path, 0, "axis", m));
        };
        let limit = raw.limit.map(|l| limit(path, l, &axes)).transpose()?;
        if raw
            .mcap_ensemble
            .as_ref()
            .is_some_and(|p| p.as_os_str().is_empty())
        {
            return Err(Error::invalid(path, 0, "mcap_ensemble", "an empty path"));
        }
        Ok(Sweep {
            path: path.to_path_buf(),
            text,
            name,
            base_path,
            base_text,
            base,
            set: raw.set.keys().cloned().collect(),
            axes,
            count,
            limit,
            mcap: raw.mcap.unwrap_or(McapMode::None),
            mcap_ensemble: raw.mcap_ensemble,
        })
    }

    /// Builds and checks the scenario of every point of `shard` (every point without one; both
    /// ends of a limit search), stopping with [`Error::Interrupted`] once `stop` is set.
    pub fn check_points(
        &self,
        shard: Option<(usize, usize)>,
        stop: &AtomicBool,
    ) -> Result<(), Error> {
        for p in self.shard_points(shard) {
            if stop.load(Ordering::Relaxed) {
                return Err(Error::Interrupted);
            }
            match &self.limit {
                None => drop(self.run(&p, None)?),
                Some((_, l)) => {
                    self.run(&p, Some(l.low))?;
                    self.run(&p, Some(l.high))?;
                }
            }
        }
        Ok(())
    }

    /// Refuses a shard (the whole sweep without one) whose summary rows would not fit in the
    /// memory this process may still use (docs/sweeps.md, "Sharding"): an error at `max_runs`
    /// that says how many shards would fit.
    pub fn fits(&self, shard: Option<(usize, usize)>) -> Result<(), Error> {
        let Some(free) = super::memory::available() else {
            return Ok(());
        };
        let mine = self.shard_points(shard).len();
        let rows = mine as f64 * self.runs_per_point() as f64;
        let need = rows * ROW_BYTES as f64;
        if need <= free as f64 {
            return Ok(());
        }
        let (which, n) = match shard {
            Some((i, n)) => (format!(", {mine} in shard {i}/{n}"), n),
            None => (String::new(), 1),
        };
        let shards = (need / free as f64 * n as f64).ceil();
        let m = format!(
            "{} grid points{which}: their {rows:.0} summary rows need about {:.1} GB, more than \
             the {:.1} GB of memory available; run them in at least {shards:.0} shards \
             (--shard i/N)",
            self.count,
            need / 1e9,
            free as f64 / 1e9
        );
        Err(scenario::Locator::new(&self.path, &self.text).error("max_runs", m))
    }

    /// The most runs a grid point takes: one, or a limit search's scan (or its two ends) and
    /// its bisection down to the tolerance.
    pub fn runs_per_point(&self) -> usize {
        match &self.limit {
            None => 1,
            Some((_, l)) => {
                let halvings = ((l.high - l.low) / l.tolerance).log2().ceil().max(0.0);
                l.scan.max(2) + halvings as usize
            }
        }
    }

    /// The sweep file's text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The number of grid points (the product of the axes' lengths).
    pub fn point_count(&self) -> usize {
        self.count
    }

    /// Every point of the product of the axes, first axis slowest, each computed as it is
    /// reached.
    pub fn points(&self) -> Points<'_> {
        self.shard_points(None)
    }

    /// The points of shard (i, N), those whose index is i modulo N (all points without one).
    pub fn shard_points(&self, shard: Option<(usize, usize)>) -> Points<'_> {
        let (i, n) = shard.unwrap_or((0, 1));
        Points {
            sweep: self,
            next: i,
            step: n.max(1),
        }
    }

    /// Point `index` of the product of the axes (first axis slowest): its digits in the mixed
    /// radix of the axes' lengths pick each axis's value.
    pub fn point(&self, index: usize) -> Point {
        let mut digits = vec![0; self.axes.len()];
        let mut rest = index;
        for (d, axis) in digits.iter_mut().zip(&self.axes).rev() {
            (*d, rest) = (rest % axis.len(), rest / axis.len());
        }
        let mut assignments = Vec::new();
        for (axis, &k) in self.axes.iter().zip(&digits) {
            axis.assign(k, &mut assignments);
        }
        Point { index, assignments }
    }

    /// The swept keys, in column order (the limit key last).
    pub fn keys(&self) -> Vec<String> {
        let mut k: Vec<String> = self.axes.iter().flat_map(|a| a.keys.clone()).collect();
        if let Some((key, _)) = &self.limit {
            k.push(key.clone());
        }
        k
    }

    /// The id and assignments of point `p`'s run (with the limit key at `limit_value` when
    /// searching), without building its scenario.
    pub fn spec(&self, p: &Point, limit_value: Option<f64>) -> RunSpec {
        let mut assignments = p.assignments.clone();
        if let (Some((key, _)), Some(v)) = (&self.limit, limit_value) {
            assignments.push((key.clone(), toml::Value::Float(v)));
        }
        RunSpec {
            id: format!("{:016x}", fnv1a(&canonical(&assignments))),
            point: p.index,
            assignments,
        }
    }

    /// The run of point `p`, its scenario built from the base table and validated.
    pub fn run(&self, p: &Point, limit_value: Option<f64>) -> Result<Run, Error> {
        let spec = self.spec(p, limit_value);
        let wrap = |source: Error| Error::SweepRun {
            sweep: self.path.clone(),
            run_id: spec.id.clone(),
            assignments: canonical(&spec.assignments),
            source: Box::new(source),
        };
        let mut table = self.base.clone();
        for (k, v) in &spec.assignments {
            keys::set(&mut table, k, v.clone()).map_err(|m| wrap(self.at_key(k, m)))?;
        }
        table.insert(
            "name".into(),
            toml::Value::String(format!("{}-{}", self.name, spec.id)),
        );
        // Seeds derive from the parameters, never from thread or shard order.
        if !spec.assignments.iter().any(|(k, _)| k == "integrator.seed") {
            let seed = (fnv1a(&spec.id) >> 1) as i64;
            let ig = table
                .entry("integrator")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let Some(t) = ig.as_table_mut() {
                t.entry("seed").or_insert(toml::Value::Integer(seed));
            }
        }
        let scenario = scenario::from_table(table, &self.base_path).map_err(|e| {
            // A key the sweep sets (an axis, the limit, [set]) is the sweep's; any other is the
            // base scenario's.
            let covers = |k: &str| {
                e.field == k
                    || e.field.starts_with(&format!("{k}."))
                    || e.field.starts_with(&format!("{k}["))
            };
            let mut swept = spec.assignments.iter().map(|(k, _)| k).chain(&self.set);
            wrap(match swept.find(|k| covers(k)) {
                Some(k) => self.at_key(k, e.reason),
                None => scenario::Locator::new(&self.base_path, &self.base_text)
                    .error(&e.field, e.reason),
            })
        })?;
        Ok(Run { spec, scenario })
    }

    /// An error at swept key `key`: the line of the axis, the limit or the `set` entry that
    /// gives it in the sweep file.
    fn at_key(&self, key: &str, message: impl Into<String>) -> Error {
        let loc = scenario::Locator::new(&self.path, &self.text);
        let path: Vec<Seg> = match self
            .axes
            .iter()
            .position(|a| a.keys.iter().any(|k| k == key))
        {
            Some(i) => vec![Seg::Key("axis".into()), Seg::Idx(i)],
            None if self.limit.as_ref().is_some_and(|(k, _)| k == key) => {
                vec![Seg::Key("limit".into()), Seg::Key("key".into())]
            }
            None => vec![Seg::Key("set".into()), Seg::Key(key.into())],
        };
        Error::invalid(&self.path, loc.line_at(&path), key, message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_depend_on_the_parameters_only() {
        let a = vec![("k".to_string(), toml::Value::Float(0.1))];
        let b = vec![("k".to_string(), toml::Value::Float(0.2))];
        assert_eq!(fnv1a(&canonical(&a)), fnv1a(&canonical(&a.clone())));
        assert_ne!(fnv1a(&canonical(&a)), fnv1a(&canonical(&b)));
        assert_eq!(value_text(&toml::Value::Float(1.0)), "1.0");
    }

    /// The product of the axes as it was built before points were computed one at a time.
    fn expanded(sweep: &Sweep) -> Vec<Vec<(String, toml::Value)>> {
        let mut out = vec![Vec::new()];
        for axis in &sweep.axes {
            out = out
                .iter()
                .flat_map(|prefix: &Vec<(String, toml::Value)>| {
                    (0..axis.len()).map(move |k| {
                        let mut a = prefix.clone();
                        axis.assign(k, &mut a);
                        a
                    })
                })
                .collect();
        }
        out
    }

    #[test]
    fn points_computed_one_at_a_time_are_the_product_in_order() {
        let dir = std::env::temp_dir().join(format!("hsim-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/pm_two_obstacles.toml");
        let text = format!(
            "base = \"{}\"\n[[axis]]\nkey = \"perturbation.epsilon\"\nlinspace = [0.0, 0.1, 7]\n[[axis]]\nzip = [\"vehicle.start\", \"controller.q0\"]\nvalues = [[[-0.4, 0.45], 1], [[-0.4, 0.47], 2]]\n[[axis]]\nkey = \"controller.k\"\nlogspace = [0.001, 0.01, 5]\n",
            base.display()
        );
        let path = dir.join("grid.toml");
        std::fs::write(&path, text).unwrap();
        let sweep = Sweep::open(&path).unwrap();
        let all = expanded(&sweep);
        assert_eq!((sweep.point_count(), sweep.points().len()), (70, 70));
        for (p, a) in sweep.points().zip(&all) {
            assert_eq!(canonical(&p.assignments), canonical(a), "point {}", p.index);
        }
        let shard: Vec<usize> = sweep.shard_points(Some((3, 4))).map(|p| p.index).collect();
        assert_eq!(shard, (3..70).step_by(4).collect::<Vec<_>>());
        assert_eq!(sweep.shard_points(Some((3, 4))).len(), shard.len());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
