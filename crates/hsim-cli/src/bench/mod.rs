//! `hsim bench`: speed and memory figures of the engine, measured and printed, never asserted
//! (the machines are shared and noisy), and no figure to compare them with but the ones it
//! measures beside them. Every case runs `reps` times, interleaved with its reference, and the
//! medians are printed; peak memory is read from a child process per case.

mod fields;
mod reference;
mod space;

pub use reference::{reference_point_mass, Reference};

use crate::runner::{run_scenario, RunOptions, RunReport};
use crate::scenario::{self, Scenario};
use crate::{keys, outln, Error};
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

const PM_NO_OBSTACLE: &str = include_str!("../../../../scenarios/pm_no_obstacle.toml");
const PM_TWO_OBSTACLES: &str = include_str!("../../../../scenarios/pm_two_obstacles.toml");
const NH_TWO_OBSTACLES: &str = include_str!("../../../../scenarios/nh_two_obstacles.toml");
const DES_TWO_OBSTACLES: &str =
    include_str!("../../../../scenarios/des_quadratic_two_obstacles.toml");
/// The sweeps of the lockstep figures, each with its base scenario.
const SWEEPS: [(&str, &str, &str); 2] = [
    (
        "bench16_pm",
        include_str!("../../../../sweeps/bench16_pm.toml"),
        PM_TWO_OBSTACLES,
    ),
    (
        "bench16_nh",
        include_str!("../../../../sweeps/bench16_nh.toml"),
        NH_TWO_OBSTACLES,
    ),
];

/// Settings of a benchmark run (the flags of `hsim bench`, parsed by clap).
#[derive(clap::Args)]
pub struct BenchOptions {
    /// Repetitions per case; medians are printed.
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Horizons divided by 10.
    #[arg(long)]
    pub quick: bool,
    /// Folder for the logs of the logging cases.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Only the figures of the 16-run sweeps: lockstep against single runs.
    #[arg(long = "lockstep")]
    pub lockstep_only: bool,
    /// Only the figures of the signal fields: a step in each against a step in the quadratic.
    #[arg(long = "fields")]
    pub fields_only: bool,
    /// Only the figures of space: a step in space against a step in the plane.
    #[arg(long = "space")]
    pub space_only: bool,
}

impl BenchOptions {
    /// Repetitions per case: `reps`, and at least one.
    fn reps(&self) -> usize {
        self.reps.max(1)
    }
}

/// A shipped scenario named `name` with `edits` (dotted key, value) applied, then its horizon
/// scaled by `t_scale`.
fn scenario(
    name: &str,
    text: &str,
    t_scale: f64,
    edits: &[(&str, toml::Value)],
) -> Result<Scenario, Error> {
    let origin = PathBuf::from(format!("{name}.toml"));
    let invalid = |key: &str, m: String| Error::invalid(&origin, 0, key, m);
    let mut table: toml::Table = toml::from_str(text).map_err(|e| invalid("", e.to_string()))?;
    let mut set = |k: &str, v: toml::Value| keys::set(&mut table, k, v).map_err(|m| invalid(k, m));
    set("name", toml::Value::String(name.into()))?;
    for (k, v) in edits {
        set(k, v.clone())?;
    }
    let t_final = table
        .get("t_final")
        .and_then(toml::Value::as_float)
        .unwrap_or(1.0);
    keys::set(&mut table, "t_final", toml::Value::Float(t_final * t_scale))
        .map_err(|m| invalid("t_final", m))?;
    scenario::from_table(table, &origin).map_err(|e| invalid(&e.field, e.reason))
}

/// The runs of a shipped sweep file (its `[set]` and its `[[axis]]` of `key` and `values`, the
/// first axis varying slowest) over `base`, horizons scaled by `t_scale`.
fn sweep_runs(name: &str, sweep: &str, base: &str, t_scale: f64) -> Result<Vec<Scenario>, Error> {
    let origin = PathBuf::from(format!("sweeps/{name}.toml"));
    let invalid = |key: &str, m: String| Error::invalid(&origin, 0, key, m);
    let table: toml::Table = toml::from_str(sweep).map_err(|e| invalid("", e.to_string()))?;
    let fixed: Vec<(String, toml::Value)> = table
        .get("set")
        .and_then(toml::Value::as_table)
        .map(|t| t.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
        .unwrap_or_default();
    let mut points = vec![fixed];
    let axes = table.get("axis").and_then(toml::Value::as_array);
    for axis in axes.into_iter().flatten() {
        let key = axis.get("key").and_then(toml::Value::as_str);
        let values = axis.get("values").and_then(toml::Value::as_array);
        let (Some(key), Some(values)) = (key, values) else {
            return Err(invalid(
                "axis",
                "the bench reads axes of key and values only".into(),
            ));
        };
        points = points
            .iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut p = p.clone();
                    p.push((key.to_string(), v.clone()));
                    p
                })
            })
            .collect();
    }
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let edits: Vec<(&str, toml::Value)> =
                p.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
            scenario(&format!("{name}_{i}"), base, t_scale, &edits)
        })
        .collect()
}

/// Every engine case: (label, scenario, write a log).
fn cases(t_scale: f64) -> Result<Vec<(&'static str, Scenario, bool)>, Error> {
    use toml::Value::{Float, Integer};
    let rate = |r: f64| [("log.rate", Float(r))];
    let m8 = [
        ("controller.order", Integer(8)),
        ("controller.grid_size", Integer(9)),
    ];
    Ok(vec![
        (
            "pm_no_obstacle",
            scenario("pm_no_obstacle", PM_NO_OBSTACLE, t_scale, &[])?,
            false,
        ),
        (
            "pm_two_obstacles",
            scenario("pm_two_obstacles", PM_TWO_OBSTACLES, t_scale, &[])?,
            false,
        ),
        (
            "nh_two_obstacles",
            scenario("nh_two_obstacles", NH_TWO_OBSTACLES, t_scale, &[])?,
            false,
        ),
        (
            "des_m2_two_obstacles",
            scenario("des_m2_two_obstacles", DES_TWO_OBSTACLES, 1.0, &[])?,
            false,
        ),
        (
            "des_m8_two_obstacles",
            scenario("des_m8_two_obstacles", DES_TWO_OBSTACLES, 1.0, &m8)?,
            false,
        ),
        (
            "pm_two_obstacles_log100",
            scenario(
                "pm_two_obstacles_log100",
                PM_TWO_OBSTACLES,
                t_scale,
                &rate(100.0),
            )?,
            true,
        ),
        (
            "pm_two_obstacles_log1000",
            scenario(
                "pm_two_obstacles_log1000",
                PM_TWO_OBSTACLES,
                t_scale,
                &rate(1000.0),
            )?,
            true,
        ),
    ])
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn run_once(sc: &Scenario, log: bool, out: &Path) -> Result<RunReport, Error> {
    let opts = if log {
        RunOptions::logged(out)
    } else {
        RunOptions::QUIET
    };
    run_scenario(sc, opts)
}

/// Peak resident memory of this process (VmHWM), in KiB.
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// The child side of a memory probe: runs one case once and prints its peak memory.
pub fn probe(case: &str, t_scale: f64, out_dir: &Path, out: &mut dyn Write) -> Result<(), Error> {
    let Some((_, sc, log)) = cases(t_scale)?.into_iter().find(|(l, _, _)| *l == case) else {
        return Err(Error::Usage {
            option: "--probe",
            reason: format!("no benchmark case {case:?}"),
        });
    };
    std::fs::create_dir_all(out_dir).map_err(|e| Error::write(out_dir, e))?;
    run_once(&sc, log, out_dir)?;
    outln!(out, "peak_rss_kib {}", peak_rss_kib().unwrap_or(0))
}

fn probe_child(case: &str, t_scale: f64, out: &Path) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let o = std::process::Command::new(exe)
        .args([
            "bench",
            "--probe",
            case,
            "--t-scale",
            &t_scale.to_string(),
            "--out",
        ])
        .arg(out)
        .output()
        .ok()?;
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("peak_rss_kib ")?.trim().parse().ok())
}

/// Runs every case and prints its figures.
pub fn bench(opts: &BenchOptions, out: &mut dyn Write) -> Result<(), Error> {
    let t_scale = if opts.quick { 0.1 } else { 1.0 };
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::write(&opts.out, e))?;
    outln!(
        out,
        "hsim bench: {} repetitions per case, medians; {} threads available; horizons x{t_scale}",
        opts.reps(),
        rayon::current_num_threads()
    )?;
    if opts.lockstep_only {
        return sweep_figures(opts, t_scale, out);
    }
    if opts.fields_only {
        return fields::figures(opts, t_scale, out);
    }
    if opts.space_only {
        return space::figures(opts, t_scale, out);
    }
    let cases = cases(t_scale)?;
    let medians = engine_cases(&cases, opts, t_scale, out)?;
    logging_figures(&medians, opts, out)?;
    memory_figures(&cases, opts, t_scale, out)?;
    sweep_figures(opts, t_scale, out)?;
    fields::figures(opts, t_scale, out)?;
    space::figures(opts, t_scale, out)
}

/// Median wall times and step counts of every case, the reference's last.
struct Timings {
    walls: Vec<f64>,
    steps: Vec<u64>,
}

/// Every case `reps` times, the reference interleaved in the same repetitions.
fn time_cases(
    cases: &[(&'static str, Scenario, bool)],
    opts: &BenchOptions,
) -> Result<Timings, Error> {
    let n = cases.len() + 1;
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); n];
    let mut steps = vec![0u64; n];
    for _ in 0..opts.reps() {
        let t0 = Instant::now();
        steps[n - 1] = reference_point_mass(black_box(cases[0].1.sim.t_final), 32).steps;
        walls[n - 1].push(t0.elapsed().as_secs_f64());
        for (i, (_, sc, log)) in cases.iter().enumerate() {
            let r = run_once(sc, *log, &opts.out)?;
            walls[i].push(r.wall_seconds);
            steps[i] = r.outcome.steps;
        }
    }
    let walls = walls.iter_mut().map(|w| median(w)).collect();
    Ok(Timings { walls, steps })
}

/// The table of engine cases and the reference, and the ratios; returns the median walls.
fn engine_cases(
    cases: &[(&'static str, Scenario, bool)],
    opts: &BenchOptions,
    t_scale: f64,
    out: &mut dyn Write,
) -> Result<Vec<f64>, Error> {
    let h = [
        "case",
        "t_final s",
        "steps",
        "ns/step",
        "Msteps/s",
        "wall s",
        "peak MiB",
    ];
    outln!(
        out,
        "{:<28} {:>10} {:>12} {:>14} {:>10} {:>12} {:>10}",
        h[0],
        h[1],
        h[2],
        h[3],
        h[4],
        h[5],
        h[6]
    )?;
    let t = time_cases(cases, opts)?;
    let ns = |i: usize| t.walls[i] / t.steps[i] as f64 * 1e9;
    let reference = cases.len();
    for i in 0..=reference {
        let (label, t_final, mem) = match cases.get(i) {
            Some((label, sc, _)) => {
                let mem = probe_child(label, t_scale, &opts.out)
                    .map_or("?".to_string(), |k| format!("{:.1}", k as f64 / 1024.0));
                (*label, sc.sim.t_final, mem)
            }
            None => (
                "reference (plain loop)",
                cases[0].1.sim.t_final,
                "-".to_string(),
            ),
        };
        let msteps = t.steps[i] as f64 / t.walls[i] / 1e6;
        outln!(
            out,
            "{:<28} {:>10} {:>12} {:>14.1} {:>10.2} {:>12.3} {:>10}",
            label,
            t_final,
            t.steps[i],
            ns(i),
            msteps,
            t.walls[i],
            mem
        )?;
    }
    outln!(out)?;
    outln!(
        out,
        "ns per step against the reference loop (the point mass without obstacles): \
         pm_no_obstacle {:.3}, pm_two_obstacles {:.3}, nh_two_obstacles {:.3}",
        ns(0) / ns(reference),
        ns(1) / ns(reference),
        ns(2) / ns(reference)
    )?;
    Ok(t.walls)
}

/// What logging adds, and the log sizes.
fn logging_figures(medians: &[f64], opts: &BenchOptions, out: &mut dyn Write) -> Result<(), Error> {
    outln!(
        out,
        "logging at 100 /s adds {:+.1} %, at 1000 /s {:+.1} % (wall time against \
         pm_two_obstacles unlogged)",
        (medians[5] / medians[1] - 1.0) * 100.0,
        (medians[6] / medians[1] - 1.0) * 100.0
    )?;
    for label in ["pm_two_obstacles_log100", "pm_two_obstacles_log1000"] {
        if let Ok(m) = std::fs::metadata(opts.out.join(format!("{label}.mcap"))) {
            outln!(
                out,
                "log size {label}: {:.1} MiB",
                m.len() as f64 / (1024.0 * 1024.0)
            )?;
        }
    }
    Ok(())
}

/// Memory against the horizon: the logged two-obstacle run at 1/10 and at the full horizon.
fn memory_figures(
    cases: &[(&'static str, Scenario, bool)],
    opts: &BenchOptions,
    t_scale: f64,
    out: &mut dyn Write,
) -> Result<(), Error> {
    let case = "pm_two_obstacles_log100";
    let short = probe_child(case, t_scale * 0.1, &opts.out);
    let long = probe_child(case, t_scale, &opts.out);
    // The probe's horizon is the case's own (already scaled by t_scale).
    let t_long = cases
        .iter()
        .find(|(l, _, _)| *l == case)
        .map_or(f64::NAN, |(_, sc, _)| sc.sim.t_final);
    if let (Some(s), Some(l)) = (short, long) {
        let mib = |k: u64| k as f64 / 1024.0;
        outln!(out, "peak memory, {case} at t_final {} s: {:.1} MiB; at {t_long} s: {:.1} MiB (ratio {:.3})", t_long * 0.1, mib(s), mib(l), l as f64 / s as f64)?;
    }
    Ok(())
}

/// Median wall times of one sweep: its runs one by one and in lockstep on one thread, in
/// lockstep on every thread.
struct SweepTimes {
    single: f64,
    lockstep: f64,
    lockstep_all: f64,
    /// Runs whose outcome is the same in all three, field for field.
    same: usize,
}

/// One sweep's runs `reps` times in the three ways, interleaved.
fn time_sweep(runs: &[Scenario], reps: usize) -> Result<SweepTimes, Error> {
    use crate::runner::{run_ensemble, Ensemble};
    let run_all = |scs: &[&Scenario], scalar| {
        let opts = Ensemble {
            scalar,
            ..Ensemble::QUIET
        };
        run_ensemble(scs, opts, |_, r| r)
    };
    let scs: Vec<&Scenario> = runs.iter().collect();
    let pool1 = crate::progress::pool(Some(1))?;
    let outcomes = |r: Vec<Result<RunReport, Error>>| {
        r.into_iter()
            .map(|r| r.map(|r| r.outcome))
            .collect::<Result<Vec<_>, _>>()
    };
    let mut walls: [Vec<f64>; 3] = Default::default();
    let mut same = 0;
    for _ in 0..reps {
        let t0 = Instant::now();
        let a = outcomes(pool1.install(|| run_all(&scs, true)))?;
        walls[0].push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let b = outcomes(pool1.install(|| run_all(&scs, false)))?;
        walls[1].push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let c = outcomes(run_all(&scs, false))?;
        walls[2].push(t0.elapsed().as_secs_f64());
        same = (0..a.len())
            .filter(|&i| a[i] == b[i] && a[i] == c[i])
            .count();
    }
    let [single, lockstep, lockstep_all] = walls.map(|mut w| median(&mut w));
    Ok(SweepTimes {
        single,
        lockstep,
        lockstep_all,
        same,
    })
}

/// The 16-run sweeps of the point mass and the unicycle past two obstacles
/// (sweeps/bench16_pm.toml, sweeps/bench16_nh.toml): as 16 single runs and in lockstep on one
/// thread, in lockstep on every thread; the ratios, and whether every lockstep outcome is the
/// single run's.
fn sweep_figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let threads = rayon::current_num_threads();
    for (name, sweep, base) in SWEEPS {
        let runs = sweep_runs(name, sweep, base, t_scale)?;
        let t = time_sweep(&runs, opts.reps())?;
        let n = runs.len();
        let t_final = runs.first().map_or(0.0, |r| r.sim.t_final);
        outln!(
            out,
            "{name}, {n} runs of {t_final} s: single runs 1 thread {:.3} s, lockstep 1 thread \
             {:.3} s ({:.3} of the single runs), lockstep {threads} threads {:.3} s ({:.2}x \
             1 thread); outcomes identical to the single runs: {} of {n}",
            t.single,
            t.lockstep,
            t.lockstep / t.single,
            t.lockstep_all,
            t.lockstep / t.lockstep_all,
            t.same
        )?;
    }
    Ok(())
}
