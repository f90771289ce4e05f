//! `hsim`: batch simulator of hybrid extremum-seeking controllers. Argument parsing and
//! dispatch only; the work is in the `hsim` library (one module per subcommand under
//! `commands/`).

// The binary needs no unsafe code.
#![forbid(unsafe_code)]

mod commands;

use clap::{CommandFactory, Parser, Subcommand};
use hsim::log::live::{LiveOptions, Speed};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hsim",
    version = env!("HSIM_LONG_VERSION"),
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
        /// Worker threads (default: all cores; at most 8 per core, and 64 on any machine).
        #[arg(long)]
        threads: Option<usize>,
        /// Print each outcome as one JSON line instead of text.
        #[arg(long)]
        json: bool,
        /// Serve the run live over the Foxglove WebSocket protocol on localhost (one scenario);
        /// it starts when a client subscribes. The log is still written unless --no-log.
        #[arg(long)]
        live: bool,
        /// Port of the live view.
        #[arg(long, default_value_t = hsim::log::live::DEFAULT_PORT, requires = "live")]
        port: u16,
        /// Simulated seconds per wall-clock second in the live view, from 1e-6 to 1e9.
        #[arg(long, default_value_t = hsim::log::live::DEFAULT_SPEED, requires = "live",
              allow_negative_numbers = true)]
        speed: f64,
        /// With --no-log, run every point-mass scenario on its own rather than in lockstep
        /// batches (the results are the same either way).
        #[arg(long)]
        scalar: bool,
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
        /// Worker threads (default: all cores; at most 8 per core, and 64 on any machine).
        #[arg(long)]
        threads: Option<usize>,
        /// Run every run on its own: no lockstep batches of point-mass runs (the results are
        /// the same either way).
        #[arg(long)]
        scalar: bool,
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
        /// Time shown by the panels: auto (until every run has settled, with a margin), full,
        /// or T0:T1 in seconds.
        #[arg(long, default_value = "auto")]
        t_range: hsim::plot::TimeRange,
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
    /// Print a completion script for a shell (README.md says where to put it).
    Completions {
        /// bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
    /// Print hsim's man page (roff): `hsim man > hsim.1; man ./hsim.1`; or a command's page
    /// (hsim-run(1): `hsim man run`).
    Man {
        /// The command whose page to print (default: hsim's own).
        command: Option<String>,
    },
    /// Print the JSON Schema of the scenario or the sweep format (shipped in docs/schemas/; a
    /// `#:schema` directive in a file lets Taplo-based editors complete and check its keys).
    Schema {
        /// Which format.
        #[arg(value_enum)]
        format: hsim::schema::Format,
    },
    /// Print speed and memory figures of the engine, measured beside a plain reference loop.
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
        /// Only the figures of the 16-run sweeps: lockstep against single runs.
        #[arg(long)]
        lockstep: bool,
        /// Internal: run one case in this process and print its peak memory.
        #[arg(long, hide = true)]
        probe: Option<String>,
        /// Internal: horizon scale of a probe.
        #[arg(long, hide = true, default_value_t = 1.0)]
        t_scale: f64,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return commands::exit(commands::clap_answer(e)),
    };
    let out = &mut std::io::stdout().lock();
    let result = match cli.command {
        Command::Run {
            scenarios,
            out: dir,
            no_log,
            threads,
            json,
            live,
            port,
            speed,
            scalar,
        } => match live.then(|| Speed::new(speed)).transpose() {
            Ok(speed) => {
                let live = speed.map(|speed| LiveOptions {
                    port,
                    speed,
                    stop: None,
                });
                let opts = commands::RunArgs {
                    dir: (!no_log).then_some(dir),
                    threads,
                    json,
                    live,
                    scalar,
                };
                commands::run(&scenarios, opts, out)
            }
            Err(e) => Err(commands::fail(e)),
        },
        Command::Sweep {
            sweep,
            out: dir,
            dry_run,
            resume,
            shard,
            threads,
            scalar,
        } => {
            let opts = commands::SweepArgs {
                dir,
                dry_run,
                resume,
                shard,
                threads,
                scalar,
            };
            commands::sweep(&sweep, opts, out)
        }
        Command::Merge {
            sweep,
            dirs,
            out: dir,
        } => commands::merge(&sweep, &dirs, &dir, out),
        Command::Plot {
            inputs,
            output,
            wedges,
            title,
            t_range,
            out: dir,
        } => commands::plot(&inputs, &output, wedges, title, t_range, &dir),
        Command::Inspect { log, json } => commands::inspect(&log, json, out),
        Command::Completions { shell } => commands::completions(shell, Cli::command(), out),
        Command::Man { command } => commands::man(Cli::command(), command.as_deref(), out),
        Command::Schema { format } => commands::schema(format, out),
        Command::Bench {
            reps,
            quick,
            out: dir,
            lockstep,
            probe,
            t_scale,
        } => commands::bench(reps, quick, lockstep, dir, probe, t_scale, out),
    };
    commands::exit(result)
}
