//! One module per subcommand of the `hsim` binary: each one's arguments (clap's `Args`, with
//! their help texts, defaults and checks), the call into the library, and the report; exit
//! codes and the SIGINT/SIGTERM flag.

mod bench;
mod inspect;
mod merge;
mod plot;
mod run;
mod shell;
mod sweep;

pub use bench::{bench, BenchArgs};
pub use inspect::{inspect, InspectArgs};
pub use merge::{merge, MergeArgs};
pub use plot::{plot, PlotArgs};
pub use run::{run, RunArgs};
pub use shell::{clap_answer, completions, man, schema};
pub use sweep::{sweep, SweepArgs};

use crate::Error;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// How a command ended, when it did not fail.
pub enum Done {
    /// Everything it was asked.
    Complete,
    /// Stopped by SIGINT or SIGTERM; the message says what is left.
    Interrupted(String),
}

/// What a command returns: how it ended, or every error it met.
pub type Outcome = Result<Done, Vec<Error>>;

/// One error as a command's result.
pub fn fail(e: Error) -> Vec<Error> {
    vec![e]
}

/// The flag SIGINT and SIGTERM set (the handler is installed on first use): runs look at it
/// once per simulated second and stop.
pub fn stop_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static HANDLER: OnceLock<()> = OnceLock::new();
    HANDLER.get_or_init(|| {
        if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
            crate::errln!("warning: no interrupt handler: {e}");
        }
    });
    &STOP
}

/// The exit code of a command: 0, 130 when interrupted, 141 (quietly) when standard output was
/// closed, 2 for any other error, each printed with its causes.
pub fn exit(r: Outcome) -> ExitCode {
    match r {
        Ok(Done::Complete) => ExitCode::SUCCESS,
        Ok(Done::Interrupted(what)) => {
            crate::errln!("interrupted: {what}");
            ExitCode::from(130)
        }
        Err(errors) if errors.iter().any(Error::is_broken_pipe) => ExitCode::from(141),
        Err(errors) => {
            for e in errors {
                crate::errln!("error: {e}");
                let mut cause = std::error::Error::source(&e);
                while let Some(c) = cause {
                    // Errors that show their source in their own text are not repeated.
                    if !e.to_string().contains(&c.to_string()) {
                        crate::errln!("  caused by: {c}");
                    }
                    cause = c.source();
                }
            }
            ExitCode::from(2)
        }
    }
}
