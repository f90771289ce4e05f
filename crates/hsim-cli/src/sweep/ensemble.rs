//! A sweep's runs in one view (docs/foxglove.md): the MCAP file that `--mcap-ensemble` (or the
//! sweep file's `mcap_ensemble`) names, with every run of the summary as its own path. Sweeps
//! run without logs (in lockstep batches where they can), so once the summary is complete each
//! of its runs is run again, in parallel, with an observer that keeps its positions: runs are
//! deterministic, so the rerun is the same run (the same outcome, to the last bit). The file is
//! written in the summary's order, whatever the order in which reruns finish, under a temporary
//! name beside its own, and renamed once complete.

use super::plan::{Run, Sweep};
use super::summary::{self, Row};
use super::SweepOptions;
use crate::log::ensemble::{EnsembleHeader, EnsembleSink};
use crate::log::{World, HSIM_VERSION};
use crate::runner::{with_law, WithLaw};
use crate::scenario::space::WithSpaceController;
use crate::scenario::{Scenario, System};
use crate::{progress, Error};
use controllers::space::{SpaceController, SpaceLaw};
use controllers::{run, FlowLaw, HybridController, Judged, JumpKind, Logic, Outcome};
use hybrid_core::ParamError;
use hybrid_core::State;
use hybrid_core::{Observer, Quiet, Sample, Termination};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Most points kept of a run's path: the path is decimated by doubling its stride when full.
pub const PATH_POINTS: usize = 2000;

/// Runs rerun together and then written: enough to keep every thread busy, few enough that
/// their paths take little memory (a chunk's metadata records follow its paths in the file).
const CHUNK_RUNS: usize = 512;

/// The ensemble file of a sweep, open under its temporary name from before the sweep runs (so
/// that a path that cannot be written fails before anything runs) until it is renamed into
/// place; dropped before that (an error, an interrupt), it removes the temporary file.
pub(super) struct Target {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<File>,
    /// Renamed into place.
    kept: bool,
}

impl Drop for Target {
    fn drop(&mut self) {
        if !self.kept {
            self.file = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// `path` with the shard's suffix before its extension (`ensemble.mcap` becomes
/// `ensemble-1-of-4.mcap`), as the summary of a shard is named.
fn sharded(path: &Path, shard: Option<(usize, usize)>) -> PathBuf {
    let Some((i, n)) = shard else {
        return path.to_path_buf();
    };
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{i}-of-{n}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{i}-of-{n}"),
    };
    path.with_file_name(name)
}

impl Target {
    /// The ensemble file `opts` asks for (`--mcap-ensemble`, relative to the current folder) or
    /// else the sweep file does (`mcap_ensemble`, relative to `--out`), with a shard's suffix;
    /// its folder made and its temporary file `.<name>.tmp` created beside it. None when
    /// neither asks for one.
    pub(super) fn open(
        sweep: &Sweep,
        opts: &SweepOptions,
        shard: Option<(usize, usize)>,
    ) -> Result<Option<Self>, Error> {
        let path = match (&opts.mcap_ensemble, &sweep.mcap_ensemble) {
            (Some(p), _) => p.clone(),
            (None, Some(p)) => opts.out.join(p),
            (None, None) => return Ok(None),
        };
        let path = sharded(&path, shard);
        let refused = |e: std::io::Error| Error::write(&path, e);
        let Some(name) = path.file_name() else {
            let e = std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name");
            return Err(refused(e));
        };
        if path.is_dir() {
            return Err(refused(std::io::ErrorKind::IsADirectory.into()));
        }
        let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(refused)?;
        }
        let file = File::create(&tmp).map_err(refused)?;
        Ok(Some(Target {
            path,
            tmp,
            file: Some(file),
            kept: false,
        }))
    }

    /// Reruns every run of `rows` (the complete summary, in its order) on `pool` and writes the
    /// file: where it is, once in place; None if `stop` was set first (then nothing is left).
    pub(super) fn write(
        mut self,
        sweep: &Sweep,
        rows: &[Row],
        summary: &Path,
        shard: Option<(usize, usize)>,
        pool: &rayon::ThreadPool,
        stop: &AtomicBool,
    ) -> Result<Option<PathBuf>, Error> {
        let path = self.path.clone();
        let mcap_err = |source| Error::Mcap {
            path: path.clone(),
            source,
        };
        let Some(file) = self.file.take() else {
            return Ok(None);
        };
        // The source and the obstacles of the first run (of point 0 without one).
        let first = match rows.first() {
            Some(r) => run_of(sweep, r, summary)?,
            None => sweep.run(&sweep.point(0), sweep.limit.as_ref().map(|(_, l)| l.low))?,
        };
        let header = EnsembleHeader {
            world: world_of(&first.scenario),
            metadata: sweep_metadata(sweep, rows.len(), shard),
            sweep_text: sweep.text(),
            compression: first.scenario.log.compression,
        };
        let w = BufWriter::with_capacity(1 << 20, file);
        let mut sink = EnsembleSink::new(w, &header).map_err(mcap_err)?;
        let template = "{prefix} [{bar:40}] {pos}/{len} runs  {elapsed_precise} (eta {eta})";
        let bar = progress::bar(rows.len() as u64, template, "ensemble");
        let keys = sweep.keys();
        for chunk in rows.chunks(CHUNK_RUNS) {
            // A row that is not a run of the sweep ends the file; a run that fails is a path
            // of its own (empty, with its error).
            let traced: Vec<Result<Traced, Error>> = pool.install(|| {
                chunk
                    .par_iter()
                    .map(|r| {
                        let run = run_of(sweep, r, summary)?;
                        let t = trace(&run.scenario, stop);
                        bar.inc(1);
                        Ok(t)
                    })
                    .collect::<Result<_, Error>>()
            })?;
            if stop.load(Ordering::SeqCst) {
                bar.finish_and_clear();
                return Ok(None);
            }
            let mut records = Vec::with_capacity(chunk.len());
            for (row, t) in chunk.iter().zip(&traced) {
                let (path, status) = match t {
                    Ok(t) => (t.path.as_slice(), t.outcome.status),
                    Err(_) => (&[][..], controllers::Status::Error),
                };
                sink.path(&row.run_id, path, status).map_err(mcap_err)?;
                records.push((format!("runs/{}", row.run_id), run_metadata(&keys, row, t)));
            }
            for (name, m) in records {
                sink.metadata(name, m).map_err(mcap_err)?;
            }
        }
        bar.finish_and_clear();
        // Flushed and closed before the rename: an interrupt or a crash never leaves a partial
        // file under the final name.
        drop(
            sink.finish()
                .map_err(mcap_err)?
                .into_inner()
                .map_err(|e| Error::write(&self.path, e.into_error()))?,
        );
        let space = matches!(first.scenario.system, System::Space(_));
        write_layout(&self.path, &sweep.name, rows, space)?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::write(&self.path, e))?;
        self.kept = true;
        Ok(Some(path))
    }
}

/// The Foxglove layout of an ensemble file `path`: `<stem>.layout.json` beside it, one 3D
/// panel on `map`, top-down in the plane and in perspective in space, that shows /world and
/// every run's topic by name (a layout names topics one by one). Written under a temporary name
/// and renamed.
fn write_layout(path: &Path, name: &str, rows: &[Row], space: bool) -> Result<(), Error> {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let target = path.with_file_name(format!("{stem}.layout.json"));
    let tmp = path.with_file_name(format!(".{stem}.layout.json.tmp"));
    let text = serde_json::to_string_pretty(&layout(name, rows, space)).unwrap_or_default() + "\n";
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, &target))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::write(&target, e)
        })
}

/// The layout's JSON: the 3D panel of docs/foxglove-layout.json (of docs/foxglove-layout-3d.json
/// in space) with the run topics.
fn layout(name: &str, rows: &[Row], space: bool) -> serde_json::Value {
    let mut topics = serde_json::Map::new();
    topics.insert("/world".into(), serde_json::json!({ "visible": true }));
    for r in rows {
        let topic = format!("/runs/{}/trajectory", r.run_id);
        topics.insert(topic, serde_json::json!({ "visible": true }));
    }
    let (camera, view) = match space {
        false => (
            serde_json::json!({
                "perspective": false, "distance": 6, "phi": 0, "thetaOffset": 0,
                "target": [0, 0, 0], "targetOffset": [1.25, 0.2, 0],
                "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01, "far": 5000
            }),
            "top-down",
        ),
        true => (
            serde_json::json!({
                "perspective": true, "distance": 5.5, "phi": 60, "thetaOffset": 35,
                "target": [0, 0, 0], "targetOffset": [1.25, 0.2, 0.1],
                "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01, "far": 5000
            }),
            "in perspective",
        ),
    };
    let panel = serde_json::json!({
        "followTf": "map",
        "followMode": "follow-none",
        "cameraState": camera,
        "scene": { "enableStats": false },
        "transforms": {},
        "topics": topics,
        "layers": {
            "grid": {
                "visible": true, "layerId": "foxglove.Grid", "frameId": "map", "size": 10,
                "divisions": 20, "position": [1.5, 0, 0]
            }
        },
        "publish": { "type": "point" },
        "foxglovePanelTitle": format!("{name}: {} runs ({view}, frame map)", rows.len()),
    });
    serde_json::json!({
        "configById": { "3D!hsimensemble": panel },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": "3D!hsimensemble",
    })
}

/// The run of summary row `row`: its point, with the limit key at the row's value in a limit
/// search. A row that is not a run of this sweep (a summary resumed after the sweep file
/// changed) is an error naming the summary.
fn run_of(sweep: &Sweep, row: &Row, summary: &Path) -> Result<Run, Error> {
    let not_ours = || {
        let m = format!(
            "run {} is not a run of {}",
            row.run_id,
            sweep.path.display()
        );
        Error::invalid(summary, 0, "", m)
    };
    if row.point >= sweep.point_count() {
        return Err(not_ours());
    }
    let limit = match &sweep.limit {
        None => None,
        Some(_) => {
            let v = row.values.last().and_then(|v| v.parse::<f64>().ok());
            Some(v.ok_or_else(not_ours)?)
        }
    };
    let run = sweep.run(&sweep.point(row.point), limit)?;
    if run.spec.id != row.run_id {
        return Err(not_ours());
    }
    Ok(run)
}

/// The metadata record `sweep`: what made the file and how many runs it holds.
fn sweep_metadata(
    sweep: &Sweep,
    runs: usize,
    shard: Option<(usize, usize)>,
) -> BTreeMap<String, String> {
    let file = |p: &Path| {
        p.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let revision = option_env!("HSIM_GIT_REVISION").filter(|s| !s.is_empty());
    let mut m = BTreeMap::from([
        ("hsim_version".into(), HSIM_VERSION.into()),
        ("git_revision".into(), revision.unwrap_or("unknown").into()),
        ("name".into(), sweep.name.clone()),
        ("sweep_file".into(), file(&sweep.path)),
        ("runs".into(), runs.to_string()),
        (
            "keys".into(),
            serde_json::to_string(&sweep.keys()).unwrap_or_default(),
        ),
    ]);
    if let Some((i, n)) = shard {
        m.insert("shard".into(), format!("{i}/{n}"));
    }
    m
}

/// The metadata record of one run: its id and point, its assignments as in the summary (each
/// dotted key with its value as TOML text), and the rerun's outcome.
fn run_metadata(
    keys: &[String],
    row: &Row,
    traced: &Result<Traced, Error>,
) -> BTreeMap<String, String> {
    let mut m: BTreeMap<String, String> = keys.iter().cloned().zip(row.values.clone()).collect();
    m.insert("run_id".into(), row.run_id.clone());
    m.insert("point".into(), row.point.to_string());
    match traced {
        Ok(t) => {
            let o = &t.outcome;
            let finite = Some(o.final_distance).filter(|d| d.is_finite());
            m.insert("status".into(), o.status.as_str().into());
            m.insert("success".into(), (o.converged && !o.collided).to_string());
            m.insert("final_distance".into(), summary::opt(finite));
            m.insert("t_end".into(), format!("{}", o.t_end));
            m.insert("jumps".into(), o.jumps.total().to_string());
            m.insert("path_points".into(), t.path.len().to_string());
        }
        Err(e) => {
            m.insert("status".into(), controllers::Status::Error.as_str().into());
            m.insert("success".into(), false.to_string());
            m.insert("final_distance".into(), String::new());
            m.insert("error".into(), e.to_string());
            m.insert("path_points".into(), "0".into());
        }
    }
    m
}

/// What /world of the ensemble draws: the obstacles and the source of `sc`.
fn world_of(sc: &Scenario) -> World<'_> {
    match &sc.system {
        System::Plane(p) => World::Plane {
            obstacles: &p.setting.obstacles,
            signal: &p.setting.signal,
        },
        System::Space(s) => World::Space {
            spheres: &s.controller.setting().obstacles,
            signal: &s.controller.setting().signal,
        },
    }
}

/// A rerun: its outcome and its decimated path (z = 0 in the plane).
struct Traced {
    outcome: Outcome,
    path: Vec<[f64; 3]>,
}

/// Runs `sc` again with a [`PathRecorder`], at the state dimension its controller takes.
fn trace(sc: &Scenario, stop: &AtomicBool) -> Result<Traced, Error> {
    struct Trace<'a>(&'a Scenario, &'a AtomicBool);
    impl WithLaw for Trace<'_> {
        type Output = Traced;
        fn call<const N: usize, L: FlowLaw<N> + Sync>(self, law: L) -> Result<Traced, Error> {
            let (sc, param_error) = (self.0, |e: ParamError| param_error(self.0, e));
            let p =
                (sc.plane()).ok_or_else(|| param_error(ParamError::new("", "not in the plane")))?;
            let ctrl = HybridController::new(law, p.setting.clone(), p.start, p.q0);
            let ctrl = ctrl.map_err(param_error)?;
            let at = |t: f64, x: &State<N>| {
                let p = ctrl.law.position(t, x);
                [p[0], p[1], 0.0]
            };
            trace_run::<N, _, _>(sc, &ctrl, at, self.1)
        }
    }
    match &sc.system {
        System::Plane(_) => with_law(sc, Trace(sc, stop)),
        System::Space(s) => {
            struct Rerun<'a>(&'a Scenario, &'a AtomicBool);
            impl WithSpaceController for Rerun<'_> {
                type Output = Result<Traced, Error>;
                fn call<const N: usize, L>(self, c: &SpaceController<L>) -> Self::Output
                where
                    L: SpaceLaw<N> + Sync,
                    SpaceController<L>: Judged<N>,
                {
                    let at = |_: f64, x: &State<N>| controllers::space::position(x).into();
                    trace_run::<N, _, _>(self.0, c, at, self.1)
                }
            }
            (s.controller.with_controller(Rerun(sc, stop))).map_err(|e| param_error(sc, e))?
        }
    }
}

/// A parameter `sc`'s controller or outcome refused, as the user's error in its file.
fn param_error(sc: &Scenario, e: ParamError) -> Error {
    Error::invalid(&sc.path, 0, e.field, e.reason)
}

/// Runs `ctrl` under `sc`'s settings with a [`PathRecorder`] of the positions `at` gives.
fn trace_run<const N: usize, S, F>(
    sc: &Scenario,
    ctrl: &S,
    at: F,
    stop: &AtomicBool,
) -> Result<Traced, Error>
where
    S: Judged<N>,
    F: Fn(f64, &State<N>) -> [f64; 3],
{
    let mut rec = PathRecorder::new(at, sc.log.rate, stop);
    let (outcome, _) =
        run::<N, _, _>(ctrl, &sc.sim, &sc.outcome, &mut rec).map_err(|e| param_error(sc, e))?;
    Ok(Traced {
        outcome,
        path: rec.path,
    })
}

/// The observer of a rerun: the position at the start, at the first step at or after each
/// sample time (one per 1 / rate simulated seconds, as a log samples), and at the end, at most
/// [`PATH_POINTS`] of them (every other one is dropped and the stride doubles when the path is
/// full); the stop flag at each sample time and every 4096 steps. It allocates nothing once
/// started: the path has its full capacity from the start.
struct PathRecorder<'a, F> {
    /// The position at (t, x).
    at: F,
    stop: &'a AtomicBool,
    period: f64,
    next_t: f64,
    path: Vec<[f64; 3]>,
    stride: u64,
    samples: u64,
    steps: u32,
}

impl<'a, F> PathRecorder<'a, F> {
    fn new(at: F, rate: f64, stop: &'a AtomicBool) -> Self {
        Self {
            at,
            stop,
            period: 1.0 / rate,
            next_t: 0.0,
            path: Vec::with_capacity(PATH_POINTS),
            stride: 1,
            samples: 0,
            steps: 0,
        }
    }

    fn stopped(&self) -> ControlFlow<()> {
        match self.stop.load(Ordering::Relaxed) {
            true => ControlFlow::Break(()),
            false => ControlFlow::Continue(()),
        }
    }

    /// Every `stride`-th sample goes into the path; a point that is not finite (a diverging
    /// run's) is not drawn.
    fn keep(&mut self, p: [f64; 3]) {
        if !p.iter().all(|c| c.is_finite()) {
            return;
        }
        if self.samples.is_multiple_of(self.stride) {
            if self.path.len() == PATH_POINTS {
                let mut k = 0;
                self.path.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
            if self.samples.is_multiple_of(self.stride) {
                self.path.push(p);
            }
        }
        self.samples += 1;
    }
}

impl<const N: usize, F> Observer<N, Logic, JumpKind> for PathRecorder<'_, F>
where
    F: Fn(f64, &State<N>) -> [f64; 3],
{
    fn on_start(&mut self, s: Sample<'_, N, Logic>) {
        self.keep((self.at)(s.time.t, s.x));
        self.next_t = self.period;
    }

    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        self.steps = self.steps.wrapping_add(1);
        if s.time.t < self.next_t {
            return match self.steps % 4096 {
                0 => self.stopped(),
                _ => ControlFlow::Continue(()),
            };
        }
        self.keep((self.at)(s.time.t, s.x));
        self.next_t = ((s.time.t / self.period).floor() + 1.0) * self.period;
        self.stopped()
    }

    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, _e: &JumpKind) {}

    /// The end, the last of the path even where it falls between sample times (in place of
    /// the last sample when the path is full).
    fn on_end(&mut self, s: Sample<'_, N, Logic>, _t: Termination) {
        let p = (self.at)(s.time.t, s.x);
        if !p.iter().all(|c| c.is_finite()) || self.path.last() == Some(&p) {
            return;
        }
        if self.path.len() == PATH_POINTS {
            self.path.pop();
        }
        self.path.push(p);
    }

    /// Steps before the next sample time matter only for the stop flag.
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        Quiet {
            until: self.next_t,
            within: None,
        }
    }

    fn on_quiet(&mut self, _last: Sample<'_, N, Logic>, steps: u64) {
        self.steps = self.steps.wrapping_add(steps as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_names_its_ensemble_as_its_summary() {
        let p = Path::new("out/ens.mcap");
        assert_eq!(sharded(p, None), p);
        assert_eq!(sharded(p, Some((1, 4))), Path::new("out/ens-1-of-4.mcap"));
        assert_eq!(
            sharded(Path::new("ens"), Some((0, 2))),
            Path::new("ens-0-of-2")
        );
    }
}
