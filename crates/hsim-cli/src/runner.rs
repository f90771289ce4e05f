//! Runs a validated scenario: builds the controller, streams the solution to the outcome, the
//! MCAP log and the progress bar, and puts the log in place only once it is complete.

use crate::log::live::LiveView;
use crate::log::{
    with_background_log, Encoder, FieldArea, Header, McapSink, Trajectory, World, HSIM_VERSION,
};
use crate::scenario::space::WithSpaceController;
use crate::scenario::{Controller, Controller3, Scenario, System};
use crate::Error;
use controllers::space::{SpaceController, SpaceLaw, Unicycle3Esc};
use controllers::{
    run, run_lockstep, with_des_law, DesLaw, FlowLaw, HybridController, Judged, JumpKind,
    LockstepRun, Logic, Outcome, PointMassEsc, Snapshotter, SpaceSnapshotter, Status, TakeSnapshot,
    UnicycleEsc, WithDesLaw,
};
use hybrid_core::{Integrator, Observer, Quiet, Sample};
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What one run produced.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// The outcome of docs/model.md §7.
    pub outcome: Outcome,
    /// The log, when one was written.
    pub log: Option<PathBuf>,
    /// Wall time of the run, logging included (s).
    pub wall_seconds: f64,
    /// The sampled trajectory, when [`RunOptions::trajectory`] asked for it: the /state and
    /// /events messages of the log, decoded.
    pub trajectory: Option<Trajectory>,
}

/// How to run: where the log goes, what shows progress, what stops the run.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Folder of the log (`<name>.mcap`); None: no log.
    pub out_dir: Option<&'a Path>,
    /// Advanced in simulated seconds.
    pub bar: Option<&'a ProgressBar>,
    /// Set (by a signal handler) to stop the run within a simulated second.
    pub stop: Option<&'a AtomicBool>,
    /// Serve the run live over the Foxglove WebSocket protocol (docs/foxglove.md); its
    /// control's abandon flag stops the run as the stop flag does.
    pub live: Option<&'a LiveView>,
    /// Keep the sampled trajectory ([`RunReport::trajectory`]), as the log would hold it,
    /// whether a log is written or not.
    pub trajectory: bool,
}

impl<'a> RunOptions<'a> {
    /// No log, no progress bar, no stop flag.
    pub const QUIET: RunOptions<'static> = RunOptions {
        out_dir: None,
        bar: None,
        stop: None,
        live: None,
        trajectory: false,
    };

    /// With the log written into `dir`.
    pub fn logged(dir: &'a Path) -> Self {
        Self {
            out_dir: Some(dir),
            ..RunOptions::QUIET
        }
    }
}

/// Once per simulated second: advances the bar; every 4096 steps it sees and once per simulated
/// second: looks at the stop flags, so that a run stops within a simulated second. Steps in a
/// quiet region it sees in batch form, once a simulated second ([`Observer::quiet`]).
struct Progress<'a> {
    bar: Option<&'a ProgressBar>,
    /// The signal's flag, and the live view's abandon flag.
    stop: [Option<&'a AtomicBool>; 2],
    next: f64,
    steps: u32,
}

impl<'a> Progress<'a> {
    /// Before the run's first step.
    fn new(bar: Option<&'a ProgressBar>, stop: [Option<&'a AtomicBool>; 2]) -> Self {
        Self {
            bar,
            stop,
            next: 0.0,
            steps: 0,
        }
    }

    fn stopped(&self) -> ControlFlow<()> {
        match self
            .stop
            .iter()
            .flatten()
            .any(|s| s.load(Ordering::Relaxed))
        {
            true => ControlFlow::Break(()),
            false => ControlFlow::Continue(()),
        }
    }
}

impl<const N: usize> Observer<N, Logic, JumpKind> for Progress<'_> {
    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        self.steps = self.steps.wrapping_add(1);
        if s.time.t < self.next {
            return match self.steps % 4096 {
                0 => self.stopped(),
                _ => ControlFlow::Continue(()),
            };
        }
        self.next = s.time.t.floor() + 1.0;
        if let Some(bar) = self.bar {
            bar.set_position(s.time.t as u64);
        }
        self.stopped()
    }
    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, _e: &JumpKind) {}
    /// Quiet steps matter only once a simulated second: the bar and the stop flag.
    #[inline(always)]
    fn quiet(&self) -> Quiet<N> {
        Quiet {
            until: self.next,
            within: None,
        }
    }
    fn on_quiet(&mut self, _last: Sample<'_, N, Logic>, steps: u64) {
        self.steps = self.steps.wrapping_add(steps as u32);
    }
}

fn metadata(sc: &Scenario) -> Result<BTreeMap<String, String>, Error> {
    let revision = option_env!("HSIM_GIT_REVISION").filter(|s| !s.is_empty());
    let parameters = sc.resolved_json().map_err(|e| {
        Error::invalid(
            &sc.path,
            0,
            "",
            format!("cannot record the parameters: {e}"),
        )
    })?;
    Ok(BTreeMap::from([
        ("hsim_version".into(), HSIM_VERSION.into()),
        ("git_revision".into(), revision.unwrap_or("unknown").into()),
        ("name".into(), sc.name.clone()),
        ("scenario_file".into(), file_name(&sc.path)),
        ("parameters".into(), parameters),
    ]))
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// What to do with a scenario's law, at the state dimension its controller takes.
pub trait WithLaw {
    /// What it gives.
    type Output;
    /// Called with the law of the scenario's controller.
    fn call<const N: usize, L: FlowLaw<N> + Sync>(self, law: L) -> Result<Self::Output, Error>;
}

/// Calls `f` with the law of `sc`'s controller, at its state dimension: the one place that
/// maps a controller in the plane to its law. A scenario in space has one law, the
/// [`SpaceController`]'s, and is an error here.
pub fn with_law<F: WithLaw>(sc: &Scenario, f: F) -> Result<F::Output, Error> {
    let Some(plane) = sc.plane() else {
        let m = "this command takes scenarios in the plane; this one is in space";
        return Err(Error::invalid(&sc.path, 0, "", m));
    };
    match &plane.controller {
        Controller::PointMass(law) => f.call::<4, _>(law.clone()),
        Controller::Unicycle(law) => f.call::<4, _>(law.clone()),
        Controller::StochasticPointMass(law) => f.call::<4, _>(law.clone()),
        Controller::StochasticUnicycle(law) => f.call::<3, _>(law.clone()),
        Controller::Des(params, data) => {
            /// The DES law at the const state dimension `with_des_law` picks from its order. A
            /// single path over nalgebra's dynamic dimension would cost 14 to 40 % more
            /// instructions a step (docs/performance.md, "The DES law's state dimension").
            struct Des<F>(F);
            impl<F: WithLaw> WithDesLaw for Des<F> {
                type Output = Result<F::Output, Error>;
                fn call<const N: usize>(self, law: DesLaw<N>) -> Self::Output {
                    self.0.call::<N, _>(law)
                }
            }
            with_des_law(*params, data.clone(), &plane.setting, Des(f))
                .map_err(|e| Error::invalid(&sc.path, 0, "controller", e.to_string()))?
        }
    }
}

/// Runs `sc` as `opts` says; a log is written to a temporary file, renamed into place when
/// complete, and removed on failure.
pub fn run_scenario(sc: &Scenario, opts: RunOptions<'_>) -> Result<RunReport, Error> {
    struct Run<'a>(&'a Scenario, RunOptions<'a>);
    impl WithLaw for Run<'_> {
        type Output = RunReport;
        fn call<const N: usize, L: FlowLaw<N> + Sync>(self, law: L) -> Result<RunReport, Error> {
            let (sc, plane) = (self.0, self.0.plane());
            let plane = plane.ok_or_else(|| Error::invalid(&sc.path, 0, "", "not in the plane"))?;
            let ctrl = HybridController::new(law, plane.setting.clone(), plane.start, plane.q0)
                .map_err(|e| param_error(sc, e))?;
            run_simulation::<N, _>(sc, &ctrl, self.1)
        }
    }
    match &sc.system {
        System::Plane(_) => with_law(sc, Run(sc, opts)),
        System::Space(space) => {
            struct Sim<'a>(&'a Scenario, RunOptions<'a>);
            impl WithSpaceController for Sim<'_> {
                type Output = Result<RunReport, Error>;
                fn call<const N: usize, L>(self, c: &SpaceController<L>) -> Self::Output
                where
                    L: SpaceLaw<N> + Sync,
                    SpaceController<L>: Judged<N>,
                {
                    run_simulation::<N, _>(self.0, c, self.1)
                }
            }
            (space.controller.with_controller(Sim(sc, opts))).map_err(|e| param_error(sc, e))?
        }
    }
}

/// A controller the runner can simulate and log at state dimension N: in the plane, a
/// [`HybridController`]; in space, a [`SpaceController`]. Its runs are [`Judged`].
pub trait Simulation<const N: usize>: Judged<N> + Sync {
    /// What takes its log's snapshots.
    type Snap<'s>: TakeSnapshot<N>
    where
        Self: 's;
    /// Its snapshotter.
    fn snapshotter(&self) -> Self::Snap<'_>;
    /// What /world and /field draw of a run to `t_final`.
    fn world(&self, t_final: f64) -> (World<'_>, FieldArea);
}

impl<const N: usize, L: FlowLaw<N> + Sync> Simulation<N> for HybridController<L> {
    type Snap<'s>
        = Snapshotter<'s, L>
    where
        L: 's;

    fn snapshotter(&self) -> Snapshotter<'_, L> {
        Snapshotter::new::<N>(self)
    }

    fn world(&self, t_final: f64) -> (World<'_>, FieldArea) {
        let s = &self.setting;
        let world = World::Plane {
            obstacles: &s.obstacles,
            signal: &s.signal,
        };
        (world, FieldArea::around(s, self.start, t_final))
    }
}

impl<const N: usize, L> Simulation<N> for SpaceController<L>
where
    L: SpaceLaw<N> + Sync,
    SpaceController<L>: Judged<N>,
{
    type Snap<'s>
        = SpaceSnapshotter<'s, L>
    where
        L: 's;

    fn snapshotter(&self) -> SpaceSnapshotter<'_, L> {
        SpaceSnapshotter::new::<N>(self)
    }

    fn world(&self, t_final: f64) -> (World<'_>, FieldArea) {
        let s = &self.setting;
        let world = World::Space {
            spheres: &s.obstacles,
            signal: &s.signal,
        };
        (world, FieldArea::around_space(s, self.start, t_final))
    }
}

/// How many runs a lockstep batch advances together (docs/performance.md, "Sweeps in
/// lockstep"): four f64 lanes, the width of an AVX2 register.
pub const LANES: usize = 4;

/// A law whose runs can go through lockstep batches, one law type to a batch.
#[derive(Clone, Copy)]
enum LockstepLaw<'s> {
    PointMass(&'s PointMassEsc),
    Unicycle(&'s UnicycleEsc),
    Space(&'s SpaceController),
    Unicycle3(&'s SpaceController<Unicycle3Esc>),
}

/// The law of `sc` when it can run in a lockstep batch: a point-mass or unicycle law with the
/// sinusoidal dither, or the point mass or the unicycle in space, under RK4.
fn lockstep_law(sc: &Scenario) -> Option<LockstepLaw<'_>> {
    let Integrator::Rk4 { .. } = sc.sim.integrator else {
        return None;
    };
    match &sc.system {
        System::Space(s) => match &s.controller {
            Controller3::PointMass(c) => Some(LockstepLaw::Space(c)),
            Controller3::Unicycle(c) => Some(LockstepLaw::Unicycle3(c)),
            Controller3::Des(_) => None,
        },
        System::Plane(p) => match &p.controller {
            Controller::PointMass(law) => Some(LockstepLaw::PointMass(law)),
            Controller::Unicycle(law) => Some(LockstepLaw::Unicycle(law)),
            _ => None,
        },
    }
}

/// How the runs of an ensemble run: where their logs go, what shows their progress, what stops
/// them, and whether lockstep batches are allowed.
#[derive(Clone, Copy)]
pub struct Ensemble<'a> {
    /// Folder of the logs (`<name>.mcap`); None: no logs.
    pub log_dir: Option<&'a Path>,
    /// One bar per run, in the order of the runs, advanced in simulated seconds (empty: none).
    pub bars: &'a [ProgressBar],
    /// Set (by a signal handler) to stop every run within a simulated second.
    pub stop: Option<&'a AtomicBool>,
    /// Every run on its own, never in lockstep batches (the results are the same either way).
    pub scalar: bool,
}

impl Ensemble<'_> {
    /// No logs, no bars, no stop flag, lockstep batches where they apply.
    pub const QUIET: Ensemble<'static> = Ensemble {
        log_dir: None,
        bars: &[],
        stop: None,
        scalar: false,
    };

    /// The options of run `i` on its own.
    fn single(&self, i: usize) -> RunOptions<'_> {
        RunOptions {
            out_dir: self.log_dir,
            bar: self.bars.get(i),
            stop: self.stop,
            live: None,
            trajectory: false,
        }
    }
}

/// The runs of one lockstep batch, all of one law type: their indices in the ensemble, with
/// their laws.
enum Batch<'s> {
    PointMass(Vec<(usize, &'s PointMassEsc)>),
    Unicycle(Vec<(usize, &'s UnicycleEsc)>),
    Space(Vec<(usize, &'s SpaceController)>),
    Unicycle3(Vec<(usize, &'s SpaceController<Unicycle3Esc>)>),
}

/// Which runs of `scs` go through lockstep batches, and in which batches; the others run one
/// by one. The one place that decides: batches when `opts` asks for no logs and no `scalar`, of the runs [`lockstep_law`] accepts, each batch of one law, [`batch_size`]
/// runs to a task and never one alone (its lanes' copies would be computed for nothing).
/// Batches write no logs: a log streams from its run's own thread.
fn plan<'s>(scs: &[&'s Scenario], opts: &Ensemble<'_>) -> (Vec<Batch<'s>>, Vec<usize>) {
    let may_batch = !opts.scalar && opts.log_dir.is_none();
    let (mut point_mass, mut unicycle, mut single) = (Vec::new(), Vec::new(), Vec::new());
    let (mut space, mut unicycle3) = (Vec::new(), Vec::new());
    for (i, sc) in scs.iter().enumerate() {
        match lockstep_law(sc).filter(|_| may_batch) {
            Some(LockstepLaw::PointMass(law)) => point_mass.push((i, law)),
            Some(LockstepLaw::Unicycle(law)) => unicycle.push((i, law)),
            Some(LockstepLaw::Space(ctrl)) => space.push((i, ctrl)),
            Some(LockstepLaw::Unicycle3(ctrl)) => unicycle3.push((i, ctrl)),
            None => single.push(i),
        }
    }
    let mut batches = Vec::new();
    let point_mass = chunks(&point_mass, &mut single);
    batches.extend(point_mass.into_iter().map(Batch::PointMass));
    let unicycle = chunks(&unicycle, &mut single);
    batches.extend(unicycle.into_iter().map(Batch::Unicycle));
    let space = chunks(&space, &mut single);
    batches.extend(space.into_iter().map(Batch::Space));
    let unicycle3 = chunks(&unicycle3, &mut single);
    batches.extend(unicycle3.into_iter().map(Batch::Unicycle3));
    (batches, single)
}

/// `eligible` (runs of one law) in batches of [`batch_size`]; a batch that would hold one run
/// goes to `single` instead.
fn chunks<'s, L>(eligible: &[(usize, &'s L)], single: &mut Vec<usize>) -> Vec<Vec<(usize, &'s L)>> {
    let mut batches = Vec::new();
    for batch in eligible.chunks(batch_size(eligible.len())) {
        match batch {
            [(i, _)] => single.push(*i),
            _ => batches.push(batch.to_vec()),
        }
    }
    batches
}

/// How many runs one task of the thread pool takes through lockstep batches: enough tasks to
/// keep every thread busy, each at least one batch of lanes and at most eight.
fn batch_size(runs: usize) -> usize {
    runs.div_ceil(2 * rayon::current_num_threads())
        .clamp(LANES, 8 * LANES)
}

/// Runs `scs` on the current thread pool as `opts` says, in lockstep batches where they apply
/// (docs/sweeps.md), and gives each report to `on_done` (with the run's index) on the thread
/// that ran it, as soon as its run, or its batch, is complete. Each report is the one
/// [`run_scenario`] gives, to the last bit, except the wall time of a batched run, which is the
/// batch's shared out evenly. Returns what `on_done` gave, in the order of `scs`.
pub fn run_ensemble<T: Send>(
    scs: &[&Scenario],
    opts: Ensemble<'_>,
    on_done: impl Fn(usize, Result<RunReport, Error>) -> T + Sync,
) -> Vec<T> {
    let (batches, single) = plan(scs, &opts);
    type Done<T> = Vec<(usize, T)>;
    let (mut done, batched): (Done<T>, Done<T>) = rayon::join(
        || {
            single
                .par_iter()
                .map(|&i| (i, on_done(i, run_scenario(scs[i], opts.single(i)))))
                .collect()
        },
        || {
            batches
                .par_iter()
                .flat_map_iter(|batch| {
                    let reports = run_batch(scs, batch, &opts);
                    let done: Vec<(usize, T)> = reports
                        .into_iter()
                        .map(|(i, r)| (i, on_done(i, r)))
                        .collect();
                    done
                })
                .collect()
        },
    );
    done.extend(batched);
    done.sort_by_key(|&(i, _)| i);
    done.into_iter().map(|(_, t)| t).collect()
}

/// Runs `batch` in lockstep batches of [`LANES`] on this thread, without logs: the reports with
/// their indices.
fn run_batch(
    scs: &[&Scenario],
    batch: &Batch<'_>,
    opts: &Ensemble<'_>,
) -> Vec<(usize, Result<RunReport, Error>)> {
    match batch {
        Batch::PointMass(b) => run_lanes(scs, b, opts),
        Batch::Unicycle(b) => run_lanes(scs, b, opts),
        Batch::Space(b) => run_controllers(scs, b, Instant::now(), opts),
        Batch::Unicycle3(b) => run_controllers(scs, b, Instant::now(), opts),
    }
}

/// Runs `batch` (indices into `scs` with their controllers, all of one type) in lockstep
/// batches of [`LANES`] on this thread, without logs: the reports with their indices, each
/// with its share of the wall time since `started`.
fn run_controllers<const N: usize, S: Judged<N>>(
    scs: &[&Scenario],
    batch: &[(usize, &S)],
    started: Instant,
    opts: &Ensemble<'_>,
) -> Vec<(usize, Result<RunReport, Error>)> {
    let runs = batch.iter().map(|&(i, ctrl)| LockstepRun {
        ctrl,
        sim: &scs[i].sim,
        params: scs[i].outcome,
        obs: Progress::new(opts.bars.get(i), [opts.stop, None]),
    });
    let mut outcomes = Vec::new();
    run_lockstep::<N, LANES, hybrid_core::F64x4, _, _, _>(runs, |k, r| {
        outcomes.push((batch[k].0, r.map(|(o, _, _)| o)))
    });
    let share = started.elapsed().as_secs_f64() / batch.len().max(1) as f64;
    batch_reports(scs, outcomes, share, opts)
}

/// The reports of a lockstep batch's `outcomes` (by index into `scs`), each with its `share`
/// of the batch's wall time.
fn batch_reports(
    scs: &[&Scenario],
    outcomes: Vec<(usize, Result<Outcome, hybrid_core::ParamError>)>,
    share: f64,
    opts: &Ensemble<'_>,
) -> Vec<(usize, Result<RunReport, Error>)> {
    let mut reports = Vec::with_capacity(outcomes.len());
    for (i, r) in outcomes {
        let sc = scs[i];
        if let Some(bar) = opts.bars.get(i) {
            bar.finish_and_clear();
        }
        let report = r
            .map(|outcome| RunReport {
                name: sc.name.clone(),
                outcome,
                log: None,
                wall_seconds: share,
                trajectory: None,
            })
            .map_err(|e| param_error(sc, e));
        reports.push((i, report));
    }
    reports
}

/// Runs `batch` (indices into `scs` with their laws, all of one law type) in lockstep batches
/// of [`LANES`] on this thread, without logs: the reports with their indices.
fn run_lanes<L: FlowLaw<4> + Clone>(
    scs: &[&Scenario],
    batch: &[(usize, &L)],
    opts: &Ensemble<'_>,
) -> Vec<(usize, Result<RunReport, Error>)> {
    let started = Instant::now();
    let mut reports = Vec::with_capacity(batch.len());
    let mut ctrls = Vec::new();
    let mut index = Vec::new();
    for &(i, law) in batch {
        let sc = scs[i];
        // A law of the plane is the law of a scenario in the plane.
        let Some(p) = sc.plane() else { continue };
        match HybridController::new(law.clone(), p.setting.clone(), p.start, p.q0) {
            Ok(c) => {
                ctrls.push(c);
                index.push(i);
            }
            Err(e) => reports.push((i, Err(param_error(sc, e)))),
        }
    }
    let ctrls: Vec<(usize, &HybridController<L>)> = index.into_iter().zip(&ctrls).collect();
    reports.extend(run_controllers(scs, &ctrls, started, opts));
    reports
}

/// A parameter `sc`'s controller or outcome refused, as the user's error in its file.
fn param_error(sc: &Scenario, e: hybrid_core::ParamError) -> Error {
    Error::invalid(&sc.path, 0, e.field, e.reason)
}

fn run_simulation<const N: usize, S: Simulation<N>>(
    sc: &Scenario,
    ctrl: &S,
    opts: RunOptions<'_>,
) -> Result<RunReport, Error> {
    let started = Instant::now();
    let abandon = opts.live.map(|v| v.control().abandoned());
    let mut progress = Progress::new(opts.bar, [opts.stop, abandon]);
    let quiet = opts.live.is_none() && !opts.trajectory;
    let traced = opts
        .trajectory
        .then(|| Trajectory::new(ctrl.snapshotter().extra_names().iter().copied()));
    let (outcome, log, trajectory) = match opts.out_dir {
        None if quiet => (simulate(sc, ctrl, &mut progress)?, None, None),
        None => {
            let (o, t) = write_log(sc, ctrl, None, opts.live, traced, &mut progress)?;
            (o, None, t)
        }
        Some(dir) => {
            let final_path = dir.join(format!("{}.mcap", sc.name));
            let tmp_path = dir.join(format!(".{}.mcap.tmp", sc.name));
            let result = write_log(sc, ctrl, Some(&tmp_path), opts.live, traced, &mut progress);
            match result {
                // A run stopped by a signal is not a result: its log is not kept.
                Ok((o, t)) if o.status != Status::Cancelled => {
                    let kept = std::fs::rename(&tmp_path, &final_path);
                    if let Err(e) = kept {
                        let _ = std::fs::remove_file(&tmp_path);
                        return Err(Error::write(&final_path, e));
                    }
                    (o, Some(final_path), t)
                }
                other => {
                    let _ = std::fs::remove_file(&tmp_path);
                    let (o, t) = other?;
                    (o, None, t)
                }
            }
        }
    };
    if let Some(bar) = opts.bar {
        bar.finish_and_clear();
    }
    Ok(RunReport {
        name: sc.name.clone(),
        outcome,
        log,
        wall_seconds: started.elapsed().as_secs_f64(),
        trajectory,
    })
}

fn simulate<const N: usize, S: Simulation<N>, O: Observer<N, Logic, JumpKind>>(
    sc: &Scenario,
    ctrl: &S,
    obs: &mut O,
) -> Result<Outcome, Error> {
    run::<N, _, _>(ctrl, &sc.sim, &sc.outcome, obs)
        .map(|(o, _)| o)
        .map_err(|e| param_error(sc, e))
}

/// Runs `sc` with its messages written to `tmp_path` (when given), served live (when asked)
/// and decoded into `trajectory` (when given), all from one encoder on the writer thread.
fn write_log<const N: usize, S: Simulation<N>>(
    sc: &Scenario,
    ctrl: &S,
    tmp_path: Option<&Path>,
    live: Option<&LiveView>,
    trajectory: Option<Trajectory>,
    progress: &mut Progress<'_>,
) -> Result<(Outcome, Option<Trajectory>), Error> {
    let mcap_err = |source| Error::Mcap {
        path: tmp_path.unwrap_or(&sc.path).to_path_buf(),
        source,
    };
    let snap = ctrl.snapshotter();
    let (world, field) = ctrl.world(sc.sim.t_final);
    let header = Header {
        extra_names: snap.extra_names().to_vec(),
        world,
        field,
        source_file: file_name(&sc.path),
        scenario_text: sc.source.text(),
        metadata: metadata(sc)?,
        compression: sc.log.compression,
    };
    let file = match tmp_path {
        Some(p) => {
            let f = File::create(p).map_err(|e| Error::write(p, e))?;
            let w = BufWriter::with_capacity(1 << 20, f);
            Some(McapSink::new(w, &header).map_err(mcap_err)?)
        }
        None => None,
    };
    let sink = live
        .map(|v| {
            v.sink(&header.extra_names, header.in_space())
                .map_err(|source| Error::Live {
                    port: v.port(),
                    source,
                })
        })
        .transpose()?;
    std::thread::scope(|s| {
        // The live view's player sends what the run computes, paced, while it computes.
        let player = live.map(|v| s.spawn(move || v.play()));
        let logged = (|| {
            let encoder = Encoder::new(((file, sink), trajectory), &header).map_err(mcap_err)?;
            let (outcome, finished) =
                with_background_log(encoder, snap, sc.log.rate, |mut front| {
                    let outcome = simulate(sc, ctrl, &mut (&mut front, &mut *progress))?;
                    front.close(&outcome);
                    Ok::<_, Error>(outcome)
                });
            let outcome = outcome?;
            let (((file, sink), trajectory), recorded) = finished.map_err(mcap_err)?;
            drop(sink); // the run is complete: the player plays to its end
            if let (Some(file), Some(p)) = (file, tmp_path) {
                // Flushed and closed before the rename: a crash or an interrupt never leaves
                // a partial file under the final name. (No fsync: it would cost more than the
                // whole log at 100 samples/s.)
                file.finish(recorded.as_ref())
                    .map_err(mcap_err)?
                    .into_inner()
                    .map_err(|e| Error::write(p, e.into_error()))?;
            }
            Ok((outcome, trajectory))
        })();
        if let (Err(_), Some(v)) = (&logged, live) {
            v.control().abandoned().store(true, Ordering::SeqCst);
        }
        let played = player.is_none_or(|p| p.join().unwrap_or(false));
        // A live run is a result once it has played to its end: stopped before (a signal, a
        // seek past memory, a new parameter), it is not, and its log is not kept.
        logged.map(|(mut o, t)| {
            if !played {
                o.status = Status::Cancelled;
            }
            (o, t)
        })
    })
}
