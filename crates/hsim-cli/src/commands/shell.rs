//! `hsim completions`, `hsim man` and `hsim schema`: shell completion scripts and the man page,
//! generated from the same clap definition that parses the command line, and the JSON Schemas
//! of the file formats, generated from the types the loader uses.

use super::{Done, Outcome};
use crate::Error;
use std::io::Write;

/// Writes `bytes` to standard output, or [`Error::Stdout`] (a closed pipe exits 141).
fn emit(bytes: &[u8], out: &mut dyn Write) -> Outcome {
    out.write_all(bytes)
        .and_then(|()| out.flush())
        .map_err(|e| vec![Error::Stdout(e)])?;
    Ok(Done::Complete)
}

/// `hsim completions SHELL`.
pub fn completions(
    shell: clap_complete::Shell,
    mut cmd: clap::Command,
    out: &mut dyn Write,
) -> Outcome {
    let mut buf = Vec::new();
    clap_complete::generate(shell, &mut cmd, "hsim", &mut buf);
    emit(&buf, out)
}

/// `hsim man [COMMAND]`: hsim's man page, or that of one of the commands it lists (hsim-run(1)
/// is `hsim man run`), in roff.
pub fn man(cmd: clap::Command, command: Option<&str>, out: &mut dyn Write) -> Outcome {
    // clap's `help` command has no page of its own: the list names only pages printed here.
    let mut cmd = cmd.disable_help_subcommand(true);
    cmd.build();
    let page = match command {
        None => cmd,
        Some(name) => match cmd.find_subcommand(name) {
            Some(sub) => sub.clone(),
            None => {
                let names: Vec<&str> = cmd.get_subcommands().map(|c| c.get_name()).collect();
                return Err(vec![Error::Usage {
                    option: "hsim man COMMAND",
                    reason: format!("no page for {name:?}; one of {}", names.join(", ")),
                }]);
            }
        },
    };
    let mut buf = Vec::new();
    clap_mangen::Man::new(page)
        .render(&mut buf)
        .map_err(|e| vec![Error::Stdout(e)])?;
    emit(&buf, out)
}

/// A command line that clap answered itself: help and version are output like any other (a
/// closed pipe exits 141, an unwritable standard output 2), usage errors are clap's, on standard
/// error with code 2.
pub fn clap_answer(e: clap::Error) -> Outcome {
    if e.use_stderr() {
        e.exit()
    }
    e.print()
        .and_then(|()| std::io::stdout().flush())
        .map_err(|io| vec![Error::Stdout(io)])?;
    Ok(Done::Complete)
}

/// `hsim schema FORMAT`: the JSON Schema of the scenario or the sweep format.
pub fn schema(format: crate::schema::Format, out: &mut dyn Write) -> Outcome {
    emit(crate::schema::text(format).as_bytes(), out)
}
