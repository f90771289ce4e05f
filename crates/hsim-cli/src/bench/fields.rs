//! The cost of a step in each signal field (docs/model.md §2.3) against the quadratic's: the
//! point mass past the thesis's two obstacles with its `[signal]` replaced by each shipped
//! field's, every case run in the same repetitions, interleaved.

use super::{median, run_once, scenario, BenchOptions};
use crate::{outln, Error};
use std::io::Write;

const PM_TWO_OBSTACLES: &str = include_str!("../../../../scenarios/pm_two_obstacles.toml");
const PM_PLUME: &str = include_str!("../../../../scenarios/pm_plume.toml");
const PM_TWO_PEAKS: &str = include_str!("../../../../scenarios/pm_two_peaks.toml");
const PM_MOVING_SOURCE: &str = include_str!("../../../../scenarios/pm_moving_source.toml");
const PM_GRID_FIELD: &str = include_str!("../../../../scenarios/pm_grid_field.toml");
const PLUME_GRID: &str = include_str!("../../../../scenarios/fields/plume.csv");

/// The `[signal]` table of a shipped scenario.
fn signal_of(text: &str) -> Result<toml::Value, Error> {
    let invalid = |m: String| Error::invalid("scenarios", 0, "signal", m);
    let table: toml::Table = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
    table
        .get("signal")
        .cloned()
        .ok_or_else(|| invalid("a shipped scenario without [signal]".into()))
}

/// pm_grid_field's `[signal]` with its grid inline (the binary need not run beside the repo),
/// read by the grid's own CSV reader.
fn grid_signal() -> Result<toml::Value, Error> {
    let mut signal = signal_of(PM_GRID_FIELD)?;
    let (nx, _, values) =
        controllers::signal::Grid::parse_csv(PLUME_GRID.as_bytes()).map_err(|e| {
            Error::invalid(
                "scenarios/fields/plume.csv",
                0,
                "signal.file",
                e.to_string(),
            )
        })?;
    let row = |r: &[f64]| toml::Value::Array(r.iter().map(|&v| toml::Value::Float(v)).collect());
    let rows = values.chunks(nx).map(row).collect();
    if let Some(t) = signal.as_table_mut() {
        t.remove("file");
        t.insert("values".into(), toml::Value::Array(rows));
    }
    Ok(signal)
}

/// Each field's case: (label, `[signal]`).
fn fields() -> Result<Vec<(&'static str, toml::Value)>, Error> {
    let expression = toml::toml! {
        kind = "expression"
        expression = "(x1 - 3)^2 + x2^2"
    };
    let gaussian = toml::toml! {
        kind = "gaussian"
        amplitude = 9.0
        width = 2.0
    };
    Ok(vec![
        ("quadratic", signal_of(PM_TWO_OBSTACLES)?),
        ("gaussian", toml::Value::Table(gaussian)),
        ("mixture (pm_two_peaks)", signal_of(PM_TWO_PEAKS)?),
        ("plume (pm_plume)", signal_of(PM_PLUME)?),
        ("grid (pm_grid_field)", grid_signal()?),
        ("moving source (orbit)", signal_of(PM_MOVING_SOURCE)?),
        ("expression (quadratic)", toml::Value::Table(expression)),
    ])
}

/// The table of each field's ns per step and its ratio to the quadratic's, 600 s runs (60 s
/// with `--quick`).
pub(super) fn figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let mut cases = Vec::new();
    for (label, signal) in fields()? {
        let edits = [("signal", signal), ("t_final", toml::Value::Float(600.0))];
        cases.push((label, scenario("field", PM_TWO_OBSTACLES, t_scale, &edits)?));
    }
    let mut ns = vec![Vec::new(); cases.len()];
    for _ in 0..opts.reps() {
        for (i, (_, sc)) in cases.iter().enumerate() {
            let r = run_once(sc, false, &opts.out)?;
            ns[i].push(r.wall_seconds / r.outcome.steps as f64 * 1e9);
        }
    }
    let ns: Vec<f64> = ns.iter_mut().map(|v| median(v)).collect();
    outln!(
        out,
        "signal fields, point mass past two obstacles, {} s, one run at a time:",
        cases[0].1.sim.t_final
    )?;
    outln!(
        out,
        "{:<28} {:>10} {:>14}",
        "field",
        "ns/step",
        "x quadratic"
    )?;
    for (i, (label, _)) in cases.iter().enumerate() {
        outln!(out, "{:<28} {:>10.1} {:>14.3}", label, ns[i], ns[i] / ns[0])?;
    }
    Ok(())
}
