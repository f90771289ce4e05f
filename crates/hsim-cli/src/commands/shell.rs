//! `hsim completions`, `hsim man` and `hsim schema`: shell completion scripts and the man page,
//! generated from the same clap definition that parses the command line, and the JSON Schemas
//! of the file formats, generated from the types the loader uses.

use super::{Done, Outcome};
use hsim::Error;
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

/// `hsim man`: the man page, in roff.
pub fn man(cmd: clap::Command, out: &mut dyn Write) -> Outcome {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut buf)
        .map_err(|e| vec![Error::Stdout(e)])?;
    emit(&buf, out)
}

/// `hsim schema FORMAT`: the JSON Schema of the scenario or the sweep format.
pub fn schema(format: hsim::schema::Format, out: &mut dyn Write) -> Outcome {
    emit(hsim::schema::text(format).as_bytes(), out)
}
