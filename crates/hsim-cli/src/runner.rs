//! Runs a validated scenario: builds the controller, streams the solution to the outcome, the
//! MCAP log and the progress bar, and puts the log in place only once it is complete.

use crate::error::HsimError;
use crate::mcap_log::{with_background_log, Decimator, McapLogger, HSIM_VERSION};
use crate::scenario::{ControllerSpec, Scenario};
use controllers::{run, DesLaw, FlowLaw, HybridController, JumpKind, Logic, Outcome};
use hybrid_core::{Observer, Sample};
use indicatif::ProgressBar;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What one run produced.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// The outcome of MODEL.md section 7.
    pub outcome: Outcome,
    /// The log, when one was written.
    pub log: Option<PathBuf>,
    /// Wall time of the run, logging included (s).
    pub wall_seconds: f64,
}

/// Advances a progress bar in simulated seconds, once per simulated second.
struct Progress {
    bar: ProgressBar,
    next: f64,
}

impl<const N: usize> Observer<N, Logic, JumpKind> for Progress {
    #[inline]
    fn on_step(&mut self, s: Sample<'_, N, Logic>) {
        if s.time.t >= self.next {
            self.bar.set_position(s.time.t as u64);
            self.next = s.time.t.floor() + 1.0;
        }
    }
    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, _e: &JumpKind) {}
}

fn git_revision() -> Option<&'static str> {
    option_env!("HSIM_GIT_REVISION").filter(|s| !s.is_empty())
}

fn metadata(sc: &Scenario) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("hsim_version".into(), HSIM_VERSION.into());
    m.insert(
        "git_revision".into(),
        git_revision().unwrap_or("unknown").into(),
    );
    m.insert("name".into(), sc.name.clone());
    m.insert(
        "scenario_file".into(),
        sc.path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    m.insert("parameters".into(), sc.resolved.clone());
    m
}

/// Runs `sc`; with `out_dir`, writes `<out_dir>/<name>.mcap` (through a temporary file renamed
/// into place when complete, removed on failure).
pub fn run_scenario(
    sc: &Scenario,
    out_dir: Option<&Path>,
    bar: ProgressBar,
) -> Result<RunReport, HsimError> {
    match &sc.controller {
        ControllerSpec::PointMass(law) => run_law::<4, _>(sc, law.clone(), out_dir, bar),
        ControllerSpec::Unicycle(law) => run_law::<4, _>(sc, law.clone(), out_dir, bar),
        ControllerSpec::Des(params, data) => {
            // One monomorphised engine per polynomial order: N = 2 + (m + 1)(m + 2) / 2.
            macro_rules! des {
                ($($m:literal => $n:literal),*) => {
                    match params.order {
                        $($m => run_law::<$n, _>(
                            sc,
                            DesLaw::<$n>::new(*params, data.clone(), &sc.setting)
                                .map_err(|e| HsimError::scenario(&sc.path, 0, "controller", format!("{e:?}")))?,
                            out_dir,
                            bar,
                        ),)*
                        m => Err(HsimError::scenario(&sc.path, 0, "controller.order", format!("unsupported order {m}"))),
                    }
                };
            }
            des!(1 => 5, 2 => 8, 3 => 12, 4 => 17, 5 => 23, 6 => 30, 7 => 38, 8 => 47)
        }
    }
}

fn run_law<const N: usize, L: FlowLaw<N> + Sync>(
    sc: &Scenario,
    law: L,
    out_dir: Option<&Path>,
    bar: ProgressBar,
) -> Result<RunReport, HsimError> {
    let ctrl = HybridController {
        law,
        setting: sc.setting.clone(),
        start: sc.start,
        q0: sc.q0,
    };
    let started = Instant::now();
    let mut progress = Progress {
        bar: bar.clone(),
        next: 0.0,
    };
    let (outcome, log) = match out_dir {
        None => {
            let (o, _) = run::<N, _, _>(&ctrl, &sc.sim, &sc.outcome, &mut progress);
            (o, None)
        }
        Some(dir) => {
            let final_path = dir.join(format!("{}.mcap", sc.name));
            let tmp_path = dir.join(format!(".{}.mcap.tmp", sc.name));
            let result = write_log(sc, &ctrl, &tmp_path, &mut progress);
            match result {
                Ok(o) => {
                    std::fs::rename(&tmp_path, &final_path).map_err(|e| {
                        let _ = std::fs::remove_file(&tmp_path);
                        HsimError::output(&final_path, e)
                    })?;
                    (o, Some(final_path))
                }
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp_path);
                    return Err(e);
                }
            }
        }
    };
    bar.finish_and_clear();
    Ok(RunReport {
        name: sc.name.clone(),
        outcome,
        log,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

fn write_log<const N: usize, L: FlowLaw<N> + Sync>(
    sc: &Scenario,
    ctrl: &HybridController<L>,
    tmp_path: &Path,
    progress: &mut Progress,
) -> Result<Outcome, HsimError> {
    let file = File::create(tmp_path).map_err(|e| HsimError::output(tmp_path, e))?;
    let source_file = sc
        .path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let logger = McapLogger::<_, L, N>::new(
        BufWriter::with_capacity(1 << 20, file),
        ctrl,
        &source_file,
        &sc.source,
        metadata(sc),
    )
    .map_err(|e| HsimError::output(tmp_path, e))?;
    // Serialising and compressing the log runs on its own thread, fed in batches.
    let (outcome, sink) = with_background_log(logger, |channel| {
        let mut front = Decimator::new(channel, sc.log.rate);
        let (outcome, _) = run::<N, _, _>(ctrl, &sc.sim, &sc.outcome, &mut (&mut front, progress));
        front.into_inner().close(&outcome);
        outcome
    });
    let sink = sink.map_err(|e| HsimError::output(tmp_path, e))?;
    // Flushed and closed before the rename: a crash or an interrupt never leaves a partial file
    // under the final name. (No fsync: it would cost more than the whole log at 100 samples/s.)
    let file = sink
        .into_inner()
        .map_err(|e| HsimError::output(tmp_path, e.error().to_string()))?;
    drop(file);
    Ok(outcome)
}
