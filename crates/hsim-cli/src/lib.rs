//! `hsim`: the library under the `hsim` binary (docs/architecture.md).
//!
//! - [`scenario`]: TOML scenario files in, validated [`scenario::Scenario`]s out; every error
//!   names file, line and key.
//! - [`runner`]: one scenario run, with its MCAP log written through [`log`].
//! - [`sweep`]: parameter grids and perturbation-limit searches, sharded and resumable.
//! - [`runlog`]: logs read back, for [`plot`] and `hsim inspect`.
//! - [`bench`](mod@bench): speed and memory figures.
//! - [`commands`]: the subcommands of the `hsim` binary, each with its arguments as clap's
//!   `Args`, so that the binary only parses and dispatches.
//!
//! The numerics live in the `hybrid-core` (engine) and `controllers` (laws and obstacle logic)
//! crates; this crate adds files, logs, sweeps and figures.

// Files, logs and sweeps need no unsafe code, and a change that adds some does not build.
#![forbid(unsafe_code)]

pub mod bench;
pub mod commands;
mod error;
pub mod keys;
pub mod log;
pub mod plot;
pub mod progress;
pub mod runlog;
pub mod runner;
pub mod scenario;
pub mod schema;
pub mod session;
pub mod sweep;

pub use error::{Error, Location};
