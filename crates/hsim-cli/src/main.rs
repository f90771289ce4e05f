//! `hsim`: batch simulator of hybrid extremum-seeking controllers. Parsing and dispatch only;
//! each subcommand's arguments and work are in the `hsim` library (`hsim::commands`).

// The binary needs no unsafe code.
#![forbid(unsafe_code)]

use clap::{CommandFactory, Parser, Subcommand};
use hsim::commands::{self, BenchArgs, InspectArgs, MergeArgs, PlotArgs, RunArgs, SweepArgs};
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
    Run(RunArgs),
    /// Run a sweep: a base scenario over a grid of parameters, or a perturbation-limit search.
    Sweep(SweepArgs),
    /// Join shard summaries of a sweep; fails unless every run appears exactly once.
    Merge(MergeArgs),
    /// Draw runs (logs, or scenarios run first) into one SVG figure: the path with obstacles,
    /// sensor ranges, source and start; q, p, c and the distance to the source against time.
    Plot(PlotArgs),
    /// Print the scenario, the outcome and the jumps recorded in a log.
    Inspect(InspectArgs),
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
    Bench(BenchArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return commands::exit(commands::clap_answer(e)),
    };
    let out = &mut std::io::stdout().lock();
    let result = match cli.command {
        Command::Run(args) => commands::run(args, out),
        Command::Sweep(args) => commands::sweep(args, out),
        Command::Merge(args) => commands::merge(args, out),
        Command::Plot(args) => commands::plot(args),
        Command::Inspect(args) => commands::inspect(args, out),
        Command::Completions { shell } => commands::completions(shell, Cli::command(), out),
        Command::Man { command } => commands::man(Cli::command(), command.as_deref(), out),
        Command::Schema { format } => commands::schema(format, out),
        Command::Bench(args) => commands::bench(args, out),
    };
    commands::exit(result)
}
