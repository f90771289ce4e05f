//! `hsim`: batch simulator of hybrid extremum-seeking controllers.
//!
//! A thin binary over the `hybrid-core` and `controllers` crates: it reads TOML scenarios, runs
//! them in parallel, writes MCAP logs and prints each run's outcome.

/// println! that ends the process quietly (exit 141, as after SIGPIPE) when stdout is a closed
/// pipe, e.g. under `hsim sweep ... | head`, and with exit 2 on any other write error: never a
/// panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            eprintln!("error: cannot write to stdout: {e}");
            std::process::exit(2);
        }
    }};
}

mod bench;
mod error;
mod mcap_log;
mod plot;
mod runlog;
mod runner;
mod scenario;
mod sweep;

use clap::{Parser, Subcommand};
use error::HsimError;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "hsim",
    version,
    about = "Batch simulator of hybrid extremum-seeking controllers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run scenarios and write one MCAP log per scenario.
    Run {
        /// Scenario files (TOML).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Folder for the logs (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Do not write logs; only print outcomes.
        #[arg(long)]
        no_log: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Print each outcome as one JSON line instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a sweep: a base scenario over a grid of parameters, or a perturbation-limit search.
    Sweep {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Folder for the summary, limits and logs.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Print the number of runs and a few expanded points; run nothing.
        #[arg(long)]
        dry_run: bool,
        /// Skip runs already in the summary of an earlier, interrupted, sweep.
        #[arg(long)]
        resume: bool,
        /// Run a deterministic share of the runs: i/N, or `auto` for a Slurm job array.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Join shard summaries of a sweep; fails unless every run appears exactly once.
    Merge {
        /// The sweep file the shards ran.
        sweep: PathBuf,
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Folder for the merged summary.
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Draw runs (logs, or scenarios run first) into one SVG figure: the path with obstacles,
    /// sensor ranges, source and start; q, p, c and the distance to the source against time.
    Plot {
        /// Logs (.mcap) or scenarios (.toml); several runs share one figure.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The SVG to write.
        #[arg(long, short)]
        output: PathBuf,
        /// Also draw the two wedges W_1 and W_2 around every obstacle.
        #[arg(long)]
        wedges: bool,
        /// Figure title (default: the run names).
        #[arg(long)]
        title: Option<String>,
        /// Folder for the logs of scenarios given as input.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Print the scenario, the outcome and the jumps recorded in a log.
    Inspect {
        /// The log (.mcap).
        log: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print speed and memory figures of the engine against a hand-fused reference.
    Bench {
        /// Repetitions per case; medians are printed.
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Horizons divided by 10.
        #[arg(long)]
        quick: bool,
        /// Folder for the logs of the logging cases.
        #[arg(long, default_value = "out/bench")]
        out: PathBuf,
        /// Internal: run one case in this process and print its peak memory.
        #[arg(long, hide = true)]
        probe: Option<String>,
        /// Internal: horizon scale of a probe.
        #[arg(long, hide = true, default_value_t = 1.0)]
        t_scale: f64,
    },
}

fn report(r: Result<(), HsimError>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Sweep {
            sweep,
            out,
            dry_run,
            resume,
            shard,
            threads,
        } => {
            let shard = match shard.as_deref().map(sweep::parse_shard).transpose() {
                Ok(s) => s,
                Err(m) => {
                    eprintln!("error: --shard: {m}");
                    return ExitCode::from(2);
                }
            };
            // Ctrl-C (or SIGTERM from a batch system) stops starting new runs; the rows of the
            // runs already done stay on disk and --resume continues.
            static STOP: AtomicBool = AtomicBool::new(false);
            if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
                eprintln!("warning: no interrupt handler: {e}");
            }
            let pool = match rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
            {
                Ok(p) => p,
                Err(e) => return report(Err(HsimError::output("thread pool", e))),
            };
            let opts = sweep::SweepOptions {
                out,
                dry_run,
                resume,
                shard,
            };
            match pool.install(|| sweep::sweep(&sweep, &opts, &STOP)) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => {
                    eprintln!(
                        "interrupted: the completed runs are in the summary; rerun with --resume"
                    );
                    ExitCode::from(130)
                }
                Err(e) => report(Err(e)),
            }
        }
        Command::Merge { sweep, dirs, out } => report(sweep::merge(&sweep, &dirs, &out)),
        Command::Plot {
            inputs,
            output,
            wedges,
            title,
            out,
        } => report(plot::plot(
            &inputs,
            &output,
            &plot::PlotOptions { wedges, title },
            &out,
        )),
        Command::Inspect { log, json } => report(runlog::inspect(&log, json).map(|text| {
            outln!("{}", text.trim_end());
        })),
        Command::Bench {
            reps,
            quick,
            out,
            probe,
            t_scale,
        } => {
            let r = match probe {
                Some(case) => bench::probe(&case, t_scale, &out),
                None => bench::bench(&bench::BenchOptions {
                    reps: reps.max(1),
                    quick,
                    out,
                }),
            };
            match r {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Run {
            scenarios,
            out,
            no_log,
            threads,
            json,
        } => match run(&scenarios, (!no_log).then_some(out), threads, json) {
            Ok(()) => ExitCode::SUCCESS,
            Err(errors) => {
                for e in errors {
                    eprintln!("error: {e}");
                }
                ExitCode::from(2)
            }
        },
    }
}

fn run(
    files: &[PathBuf],
    out: Option<PathBuf>,
    threads: Option<usize>,
    json: bool,
) -> Result<(), Vec<HsimError>> {
    // Every scenario is validated before anything runs or is written.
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
            errors.push(HsimError::scenario(
                &s.path,
                0,
                "name",
                format!(
                    "run name {:?} is also the name of {}; each run needs its own output file",
                    s.name,
                    first.path.display()
                ),
            ));
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).map_err(|e| vec![HsimError::output(dir, e)])?;
    }

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| vec![HsimError::output("thread pool", e)])?;

    let multi = MultiProgress::with_draw_target(if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let style = ProgressStyle::with_template(
        "{prefix:>24} [{bar:40}] {pos}/{len} s simulated  {elapsed_precise} (eta {eta})",
    )
    .expect("static template")
    .progress_chars("=> ");
    let bars: Vec<ProgressBar> = scenarios
        .iter()
        .map(|s| {
            let b = multi.add(ProgressBar::new(s.sim.t_final.ceil() as u64));
            b.set_style(style.clone());
            b.set_prefix(s.name.clone());
            b
        })
        .collect();

    let results: Vec<Result<runner::RunReport, HsimError>> = pool.install(|| {
        scenarios
            .par_iter()
            .zip(bars.into_par_iter())
            .map(|(s, bar)| runner::run_scenario(s, out.as_deref(), bar))
            .collect()
    });

    let mut errors = Vec::new();
    for r in results {
        match r {
            Ok(report) => print_report(&report, json),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

fn print_report(r: &runner::RunReport, json: bool) {
    let o = &r.outcome;
    if json {
        let v = serde_json::json!({
            "name": r.name,
            "outcome": o,
            "log": r.log.as_ref().map(|p| p.display().to_string()),
            "wall_seconds": r.wall_seconds,
        });
        outln!("{v}");
        return;
    }
    let clearance = o
        .min_clearance
        .map_or("none".to_string(), |c| format!("{c:.4}"));
    let arrival = o
        .first_arrival
        .map_or("never".to_string(), |t| format!("{t:.1} s"));
    outln!(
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
        o.termination,
        o.steps,
        r.wall_seconds,
        r.log
            .as_ref()
            .map_or(String::new(), |p| format!("  log={}", p.display())),
    );
}
