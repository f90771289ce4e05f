//! `hsim._hsim`: the `hsim` library as a Python extension module, under the Python package
//! `hsim` (python/hsim/__init__.py, docs/python.md). Thin: loading, validation, dotted keys,
//! runs, sweeps, logs and their reading back are the library's, so Python gets the CLI's exact
//! behaviour. Runs and sweeps go on a worker thread with the GIL released; the calling thread
//! looks for Python's signals every [`POLL`] and, on Ctrl-C, sets the run's stop flag, waits
//! for the library to stop cleanly, and raises KeyboardInterrupt.

use hsim::log::Trajectory;
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario::{self, Scenario as Inner};
use hsim::sweep::{SweepEnd, SweepOptions};
use hsim::{runlog, Error};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

pyo3::create_exception!(
    _hsim,
    ScenarioError,
    PyValueError,
    "A scenario or sweep that cannot be read or is invalid: `file`, `line` (0: none), `key`."
);
pyo3::create_exception!(
    _hsim,
    LogError,
    PyValueError,
    "A file that is not an hsim log, or a damaged one."
);

/// How often a waiting call looks for Python's signals (Ctrl-C).
const POLL: Duration = Duration::from_millis(50);

/// The library's error as a Python exception: [`ScenarioError`] with `file`, `line` and `key`
/// for a scenario or sweep, [`LogError`] for a log, OSError for files, else RuntimeError.
fn py_err(py: Python<'_>, e: Error) -> PyErr {
    let text = e.to_string();
    if let Some(at) = e.location() {
        let err = ScenarioError::new_err(text);
        let v = err.value(py);
        let set = || -> PyResult<()> {
            v.setattr("file", at.file.display().to_string())?;
            v.setattr("line", at.line)?;
            v.setattr("key", at.key.as_str())
        };
        return set().err().unwrap_or(err);
    }
    match e {
        Error::NotALog { .. } | Error::DamagedLog { .. } | Error::Mcap { .. } => {
            LogError::new_err(text)
        }
        Error::Read { .. } | Error::Write { .. } => PyOSError::new_err(text),
        Error::Usage { .. } => PyValueError::new_err(text),
        Error::Interrupted => PyKeyboardInterrupt::new_err(text),
        _ => PyRuntimeError::new_err(text),
    }
}

/// Runs `work` on a worker thread with the GIL released, looking for signals meanwhile; on
/// one (KeyboardInterrupt), sets `stop`, waits for `work` to return and raises it. A panic in
/// `work` is a RuntimeError, never an unwind across the FFI.
fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let (tx, mut rx) = channel();
        s.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            let _ = tx.send(r);
        });
        let mut interrupted: Option<PyErr> = None;
        loop {
            let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
            rx = back;
            match got {
                Ok(Ok(v)) => return interrupted.map_or(Ok(v), Err),
                Ok(Err(_)) => return Err(PyRuntimeError::new_err("hsim: the run panicked")),
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "hsim: the run ended without a result",
                    ))
                }
                Err(RecvTimeoutError::Timeout) if interrupted.is_none() => {
                    if let Err(e) = py.check_signals() {
                        stop.store(true, Ordering::SeqCst);
                        interrupted = Some(e);
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    })
}

/// A Python value as TOML: bool, int, float, str, a dict with str keys (a table), or a
/// sequence of them.
fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            table.insert(k.extract::<String>()?, to_toml(&v)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    let items = v.try_iter().map_err(|_| {
        PyValueError::new_err("a value is a bool, int, float, str, a dict or a list of them")
    })?;
    let values = items.map(|x| to_toml(&x?)).collect::<PyResult<_>>()?;
    Ok(toml::Value::Array(values))
}

/// A validated scenario, ready to run (`hsim.load_scenario`, `Scenario.from_toml`).
#[pyclass(module = "hsim._hsim", frozen)]
#[derive(Clone)]
struct Scenario {
    inner: Inner,
}

#[pymethods]
impl Scenario {
    /// Parses and validates scenario text; `path` names it in errors, gives its default name,
    /// and is where the files it names are looked for.
    #[staticmethod]
    #[pyo3(signature = (text, path = "scenario.toml"))]
    fn from_toml(py: Python<'_>, text: &str, path: &str) -> PyResult<Self> {
        let inner = scenario::parse(Path::new(path), text).map_err(|e| py_err(py, e))?;
        Ok(Self { inner })
    }

    /// A copy with the dotted `key` (`perturbation.epsilon`, `obstacles[1].center`) set to
    /// `value`, validated as a file is.
    fn set(&self, py: Python<'_>, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = self
            .inner
            .with_key(key, to_toml(value)?)
            .map_err(|e| py_err(py, e))?;
        Ok(Self { inner })
    }

    /// The run name: its log is `<name>.mcap`.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The file it came from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// Simulated horizon (s).
    #[getter]
    fn t_final(&self) -> f64 {
        self.inner.sim.t_final
    }

    /// Every parameter with its default filled in, as JSON text (what the log records).
    fn resolved_json(&self) -> PyResult<String> {
        self.inner
            .resolved_json()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The scenario as TOML text (the file's own text, or the table with the keys set).
    fn to_toml(&self) -> String {
        self.inner.source.text()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, path={:?})",
            self.inner.name,
            self.path()
        )
    }
}

/// Reads, parses and validates a scenario file.
#[pyfunction]
fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    let inner = scenario::load(&path).map_err(|e| py_err(py, e))?;
    Ok(Scenario { inner })
}

/// The columns of a trajectory as NumPy arrays that own the library's buffers (no copy):
/// `states` (t, j, x, y, z, heading, q, p, r, c, J, J_q, distance), `law` (the law's own states
/// by name) and `jumps` (t, kind, message).
fn trajectory_dict(py: Python<'_>, t: Trajectory) -> PyResult<Bound<'_, PyDict>> {
    let states = PyDict::new(py);
    states.set_item("t", t.t.into_pyarray(py))?;
    states.set_item("j", t.j.into_pyarray(py))?;
    states.set_item("x", t.x.into_pyarray(py))?;
    states.set_item("y", t.y.into_pyarray(py))?;
    states.set_item("z", t.z.into_pyarray(py))?;
    states.set_item("heading", t.heading.into_pyarray(py))?;
    states.set_item("q", t.q.into_pyarray(py))?;
    states.set_item("p", t.p.into_pyarray(py))?;
    states.set_item("r", t.r.into_pyarray(py))?;
    states.set_item("c", t.c.into_pyarray(py))?;
    states.set_item("J", t.signal.into_pyarray(py))?;
    states.set_item("J_q", t.localization.into_pyarray(py))?;
    states.set_item("distance", t.distance.into_pyarray(py))?;
    let law = PyDict::new(py);
    for (name, col) in t.extra {
        law.set_item(name, col.into_pyarray(py))?;
    }
    let jumps = PyDict::new(py);
    jumps.set_item("t", t.jumps.t.into_pyarray(py))?;
    jumps.set_item("kind", PyList::new(py, t.jumps.kind)?)?;
    jumps.set_item("message", PyList::new(py, t.jumps.message)?)?;
    let d = PyDict::new(py);
    d.set_item("states", states)?;
    d.set_item("law", law)?;
    d.set_item("jumps", jumps)?;
    Ok(d)
}

/// Runs `scenario` as `hsim run` does: its log `<name>.mcap` in the folder `log` when given,
/// and its sampled trajectory when asked. Returns a dict: `name`, `outcome` (the JSON text of
/// `hsim run --json`'s outcome), `log`, `wall_seconds`, `trajectory` (or None).
#[pyfunction]
#[pyo3(signature = (scenario, log = None, trajectory = false))]
fn run<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    log: Option<PathBuf>,
    trajectory: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(d) = &log {
        std::fs::create_dir_all(d).map_err(|e| py_err(py, Error::write(d, e)))?;
    }
    let sc = scenario.inner.clone();
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        out_dir: log.as_deref(),
        stop: Some(&stop),
        trajectory,
        ..RunOptions::QUIET
    };
    let report = interruptible(py, &stop, || run_scenario(&sc, opts))?;
    let report = report.map_err(|e| py_err(py, e))?;
    if report.outcome.status == controllers::Status::Cancelled {
        return Err(PyKeyboardInterrupt::new_err(
            "the run was stopped; no log was kept",
        ));
    }
    let outcome = serde_json::to_string(&report.outcome)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("name", &report.name)?;
    d.set_item("outcome", outcome)?;
    d.set_item("log", report.log.map(|p| p.display().to_string()))?;
    d.set_item("wall_seconds", report.wall_seconds)?;
    match report.trajectory {
        Some(t) => d.set_item("trajectory", trajectory_dict(py, t)?)?,
        None => d.set_item("trajectory", py.None())?,
    }
    Ok(d)
}

/// Runs the sweep file `path` as `hsim sweep --out OUT` does; returns what it prints (the
/// summary line, and the limits of a limit search). The rows are in OUT/summary.csv.
#[pyfunction]
#[pyo3(signature = (path, out, threads = None, scalar = false, resume = false))]
fn sweep(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    scalar: bool,
    resume: bool,
) -> PyResult<String> {
    let opts = SweepOptions {
        out,
        dry_run: false,
        resume,
        shard: None,
        threads,
        scalar,
        mcap_ensemble: None,
    };
    let stop = AtomicBool::new(false);
    let (end, printed) = interruptible(py, &stop, || {
        let mut printed = Vec::new();
        (
            hsim::sweep::sweep(&path, &opts, &stop, &mut printed),
            printed,
        )
    })?;
    match end.map_err(|e| py_err(py, e))? {
        SweepEnd::Complete => Ok(String::from_utf8_lossy(&printed).into_owned()),
        SweepEnd::Interrupted => Err(PyKeyboardInterrupt::new_err(
            "the sweep was stopped; the completed runs are kept for resume=True",
        )),
    }
}

/// Reads an hsim log with the library's reader: a dict of `scenario` (metadata), `outcome`
/// (metadata), `scenario_toml` and `trajectory` (as `run` gives it).
#[pyfunction]
fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let stop = AtomicBool::new(false);
    let log = interruptible(py, &stop, || runlog::read_trajectory(&path))?;
    let mut log = log.map_err(|e| py_err(py, e))?;
    let d = PyDict::new(py);
    d.set_item("scenario", &log.scenario)?;
    d.set_item("outcome", &log.outcome)?;
    d.set_item("scenario_toml", &log.scenario_toml)?;
    let t = log.trajectory.take().unwrap_or_default();
    d.set_item("trajectory", trajectory_dict(py, t)?)?;
    Ok(d)
}

/// A dict with str keys (a sweep's grid, for example) as TOML text.
#[pyfunction]
fn toml_text(table: &Bound<'_, PyDict>) -> PyResult<String> {
    match to_toml(table.as_any())? {
        toml::Value::Table(t) => {
            toml::to_string(&t).map_err(|e| PyValueError::new_err(e.to_string()))
        }
        _ => unreachable!("a dict is a table"),
    }
}

/// The extension module.
#[pymodule]
fn _hsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(toml_text, m)?)?;
    Ok(())
}
