//! `hsim run`: every scenario validated before anything runs, then all in parallel, one log
//! each, outcomes printed as they were given.

use super::{fail, stop_flag, Done, Outcome};
use crate::log::live::{LiveOptions, Speed, DEFAULT_PORT, DEFAULT_SPEED};
use crate::runner::{run_ensemble, Ensemble, RunReport};
use crate::scenario::{self, Scenario};
use crate::{outln, progress, session, Error};
use indicatif::{MultiProgress, ProgressBar};
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Loads every file; a repeated run name is an error (each run needs its own output file).
fn load_all(files: &[PathBuf]) -> Result<Vec<Scenario>, Vec<Error>> {
    let mut scenarios = Vec::new();
    let mut errors = Vec::new();
    for f in files {
        match scenario::load(f) {
            Ok(s) => scenarios.push(s),
            Err(e) => errors.push(e),
        }
    }
    for (i, s) in scenarios.iter().enumerate() {
        if let Some(first) = scenarios[..i].iter().find(|o| o.name == s.name) {
            let m = format!(
                "run name {:?} is also the name of {}; each run needs its own output file",
                s.name,
                first.path.display()
            );
            errors.push(Error::invalid(&s.path, 0, "name", m));
        }
    }
    if errors.is_empty() {
        Ok(scenarios)
    } else {
        Err(errors)
    }
}

/// Removes the temporary logs of these runs that an earlier hsim killed outright (SIGKILL,
/// power loss) left in `dir`, and says so.
fn remove_stale(dir: &std::path::Path, scenarios: &[Scenario]) -> Result<(), Error> {
    for s in scenarios {
        let tmp = dir.join(format!(".{}.mcap.tmp", s.name));
        if tmp.exists() {
            std::fs::remove_file(&tmp).map_err(|e| Error::write(&tmp, e))?;
            crate::errln!(
                "removed {}, left by an earlier run of {} that was killed",
                tmp.display(),
                s.name
            );
        }
    }
    Ok(())
}

/// `hsim run`: its scenario files and options.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Folder for the logs (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Do not write logs; only print outcomes.
    #[arg(long)]
    pub no_log: bool,
    /// Worker threads (default: all cores; at most 8 per core, and 64 on any machine).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print each outcome as one JSON line instead of text.
    #[arg(long)]
    pub json: bool,
    /// Serve the run live over the Foxglove WebSocket protocol on localhost (one scenario);
    /// it starts when a client subscribes. The log is still written unless --no-log.
    #[arg(long)]
    pub live: bool,
    /// Port of the live view.
    #[arg(long, default_value_t = DEFAULT_PORT, requires = "live")]
    pub port: u16,
    /// Simulated seconds per wall-clock second in the live view, from 1e-6 to 1e9.
    #[arg(long, default_value_t = DEFAULT_SPEED, requires = "live",
          allow_negative_numbers = true)]
    pub speed: f64,
    /// Keep serving the live view once the run has ended, for seeks and new parameters from
    /// Foxglove, until Ctrl-C.
    #[arg(long, requires = "live")]
    pub stay: bool,
    /// With --no-log, run every point-mass, unicycle or space scenario on its own rather than in
    /// lockstep batches (the results are the same either way).
    #[arg(long)]
    pub scalar: bool,
}

impl RunArgs {
    /// The live view's options (`--speed` checked by [`Speed::new`]), when `--live`.
    fn live(&self, stop: &'static AtomicBool) -> Result<Option<LiveOptions>, Error> {
        let live = |speed| LiveOptions {
            port: self.port,
            speed,
            stop: Some(stop),
            stay: self.stay,
        };
        Ok(self
            .live
            .then(|| Speed::new(self.speed))
            .transpose()?
            .map(live))
    }
}

/// `hsim run`.
pub fn run(args: RunArgs, out: &mut dyn Write) -> Outcome {
    let stop = stop_flag();
    let live = args.live(stop).map_err(fail)?;
    let dir = (!args.no_log).then_some(args.out.as_path());
    let scenarios = load_all(&args.scenarios)?;
    if live.is_some() && scenarios.len() > 1 {
        let m = "--live serves one run: give one scenario file".to_string();
        return Err(vec![Error::invalid(&scenarios[1].path, 0, "", m)]);
    }
    let pool = progress::pool(args.threads).map_err(fail)?;
    if let Some(d) = dir {
        std::fs::create_dir_all(d).map_err(|e| fail(Error::write(d, e)))?;
        remove_stale(d, &scenarios).map_err(fail)?;
    }
    if let Some(live) = live {
        return run_live_view(&scenarios[0], live, dir, &args, out);
    }
    let multi = MultiProgress::with_draw_target(progress::target());
    let style = progress::style(
        "{prefix:>24} [{bar:40}] {pos}/{len} s simulated  {elapsed_precise} (eta {eta})",
    );
    let bars: Vec<ProgressBar> = scenarios
        .iter()
        .map(|s| {
            let b = multi.add(ProgressBar::new(s.sim.t_final.ceil() as u64));
            b.set_style(style.clone());
            b.set_prefix(s.name.clone());
            b
        })
        .collect();
    let opts = Ensemble {
        log_dir: dir,
        bars: &bars,
        stop: Some(stop),
        scalar: args.scalar,
    };
    let scs: Vec<&Scenario> = scenarios.iter().collect();
    let results = pool.install(|| run_ensemble(&scs, opts, |_, r| r));
    let mut errors = Vec::new();
    let mut interrupted = Vec::new();
    for r in results {
        match r {
            Ok(rep) if rep.outcome.status == controllers::Status::Cancelled => {
                interrupted.push(rep.name)
            }
            Ok(rep) => print_report(&rep, args.json, out).map_err(fail)?,
            Err(e) => errors.push(e),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    if interrupted.is_empty() {
        Ok(Done::Complete)
    } else {
        Ok(Done::Interrupted(format!(
            "runs {} stopped; no log was written for them",
            interrupted.join(", ")
        )))
    }
}

/// `hsim run --live`: each run that plays to its end printed as it ends.
fn run_live_view(
    sc: &Scenario,
    live: LiveOptions,
    dir: Option<&std::path::Path>,
    args: &RunArgs,
    out: &mut dyn Write,
) -> Outcome {
    let bar = ProgressBar::with_draw_target(Some(sc.sim.t_final.ceil() as u64), progress::target());
    let print = |r: &RunReport| print_report(r, args.json, out);
    match session::run_live(sc, live, dir, Some(&bar), print) {
        Ok(true) => Ok(Done::Complete),
        Ok(false) => Ok(Done::Interrupted(format!(
            "run {} stopped; no log was written for it",
            sc.name
        ))),
        Err(e) => Err(vec![e]),
    }
}

fn print_report(r: &RunReport, json: bool, out: &mut dyn Write) -> Result<(), Error> {
    let o = &r.outcome;
    if json {
        let v = serde_json::json!({
            "name": r.name,
            "outcome": o,
            "log": r.log.as_ref().map(|p| p.display().to_string()),
            "wall_seconds": r.wall_seconds,
        });
        return outln!(out, "{v}");
    }
    let clearance = o
        .min_clearance
        .map_or("none".to_string(), |c| format!("{c:.4}"));
    let arrival = o
        .first_arrival
        .map_or("never".to_string(), |t| format!("{t:.1} s"));
    let log = r
        .log
        .as_ref()
        .map_or(String::new(), |p| format!("  log={}", p.display()));
    outln!(
        out,
        "{}: {}  final_distance={:.6}  min_clearance={}  collided={}  jumps: D1a={} D1b={} D2={} D3={}  first_arrival={}  t_end={} ({})  steps={}  wall={:.2} s{}",
        r.name,
        o.status.as_str(),
        o.final_distance,
        clearance,
        o.collided,
        o.jumps.d1a,
        o.jumps.d1b,
        o.jumps.d2,
        o.jumps.d3,
        arrival,
        o.t_end,
        o.termination.as_str(),
        o.steps,
        r.wall_seconds,
        log,
    )
}
