//! `hsim bench`: speed and memory figures of the engine, printed, never asserted (the machines
//! are shared and noisy). Every case runs `reps` times, interleaved with its reference, and the
//! medians are printed; peak memory is read from a child process per case.

mod reference;

pub use reference::{reference_point_mass, Reference};

use crate::runner::{run_scenario, RunOptions, RunReport};
use crate::scenario::{self, Scenario};
use crate::{keys, outln, Error};
use rayon::prelude::*;
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

const PM_NO_OBSTACLE: &str = include_str!("../../../../scenarios/pm_no_obstacle.toml");
const PM_TWO_OBSTACLES: &str = include_str!("../../../../scenarios/pm_two_obstacles.toml");
const NH_TWO_OBSTACLES: &str = include_str!("../../../../scenarios/nh_two_obstacles.toml");
const DES_TWO_OBSTACLES: &str =
    include_str!("../../../../scenarios/des_quadratic_two_obstacles.toml");

/// The unicycle's target of the performance issue, in ns per step on the machine it was set on.
const UNICYCLE_TARGET_NS: f64 = 60.0;
/// The plain loop of the point mass beside which that target was set, ns per step.
const PLAIN_LOOP_NS: f64 = 26.6;

/// Settings of a benchmark run.
pub struct BenchOptions {
    /// Repetitions per case (the median is reported).
    pub reps: usize,
    /// Horizons divided by 10, for a quick look.
    pub quick: bool,
    /// Only the figures of sweeps in lockstep.
    pub lockstep_only: bool,
    /// Folder for the logs of the logging cases.
    pub out: PathBuf,
}

/// A shipped scenario named `name`, its horizon scaled by `t_scale` and `edits` (dotted key,
/// value) applied.
fn scenario(
    name: &str,
    text: &str,
    t_scale: f64,
    edits: &[(&str, toml::Value)],
) -> Result<Scenario, Error> {
    let origin = PathBuf::from(format!("{name}.toml"));
    let invalid = |key: &str, m: String| Error::invalid(&origin, 0, key, m);
    let mut table: toml::Table = toml::from_str(text).map_err(|e| invalid("", e.to_string()))?;
    let t_final = table
        .get("t_final")
        .and_then(toml::Value::as_float)
        .unwrap_or(1.0);
    let mut set = |k: &str, v: toml::Value| keys::set(&mut table, k, v).map_err(|m| invalid(k, m));
    set("name", toml::Value::String(name.into()))?;
    set("t_final", toml::Value::Float(t_final * t_scale))?;
    for (k, v) in edits {
        set(k, v.clone())?;
    }
    scenario::from_table(table, &origin).map_err(|e| invalid(&e.field, e.reason))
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
    if opts.lockstep_only {
        return lockstep_figures(opts, t_scale, out);
    }
    let cases = cases(t_scale)?;
    outln!(
        out,
        "hsim bench: {} repetitions per case, medians; {} threads available; horizons x{t_scale}",
        opts.reps,
        rayon::current_num_threads()
    )?;
    let medians = engine_cases(&cases, opts, t_scale, out)?;
    logging_figures(&medians, opts, out)?;
    memory_figures(&cases, opts, t_scale, out)?;
    sweep_figures(opts, t_scale, out)?;
    lockstep_figures(opts, t_scale, out)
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
    for _ in 0..opts.reps {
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
        "engine / reference, pm_no_obstacle (ns per step): {:.3} (target <= 1.15, goal 1.0)",
        ns(0) / ns(reference)
    )?;
    outln!(
        out,
        "engine with two obstacles / reference without (cost of the hybrid logic): {:.3} \
         (target <= 1.3)",
        ns(1) / ns(reference)
    )?;
    // On another machine than the issue's, the same target is its ratio to the plain loop,
    // against the reference measured beside the unicycle.
    outln!(
        out,
        "unicycle with two obstacles: {:.1} ns per step (target <= {UNICYCLE_TARGET_NS}), {:.3} \
         of the reference (the target's {UNICYCLE_TARGET_NS} ns against the {PLAIN_LOOP_NS} ns \
         of the plain loop it was set beside: <= {:.2})",
        ns(2),
        ns(2) / ns(reference),
        UNICYCLE_TARGET_NS / PLAIN_LOOP_NS
    )?;
    Ok(t.walls)
}

/// What logging adds, and the log sizes.
fn logging_figures(medians: &[f64], opts: &BenchOptions, out: &mut dyn Write) -> Result<(), Error> {
    outln!(
        out,
        "logging at 100 /s adds {:+.1} % (target <= 15 %, goal 5 %), at 1000 /s {:+.1} % \
         (target <= 100 %) (wall time against pm_two_obstacles unlogged)",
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

/// A sweep of 16 point-mass runs (starts moved along y), on 1 thread and on all threads.
fn sweep_figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let sweep: Vec<Scenario> = (0..16)
        .map(|i| {
            let start = toml::Value::try_from([-0.5, 0.3 + 0.025 * i as f64])
                .unwrap_or(toml::Value::Float(0.0));
            scenario(
                &format!("sweep_{i}"),
                PM_TWO_OBSTACLES,
                t_scale,
                &[("vehicle.start", start)],
            )
        })
        .collect::<Result<_, _>>()?;
    let all_runs = || {
        sweep
            .par_iter()
            .map(|s| run_once(s, false, &opts.out).map(|_| ()))
            .collect::<Result<Vec<_>, _>>()
    };
    let pool1 = crate::progress::pool(Some(1))?;
    let (mut one, mut all) = (Vec::new(), Vec::new());
    for _ in 0..opts.reps {
        let t0 = Instant::now();
        pool1.install(all_runs)?;
        one.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        all_runs()?;
        all.push(t0.elapsed().as_secs_f64());
    }
    let (m1, ma) = (median(&mut one), median(&mut all));
    outln!(
        out,
        "sweep of 16 point-mass runs: 1 thread {m1:.3} s, {} threads {ma:.3} s, speed-up {:.2}",
        rayon::current_num_threads(),
        m1 / ma
    )
}

/// The 64 runs of the lockstep figures: pm_two_obstacles cut to 250 s (times `t_scale`), eight
/// perturbation sizes by eight starts (sweeps/lockstep_pm.toml).
fn lockstep_runs(t_scale: f64) -> Result<Vec<Scenario>, Error> {
    let eps = [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8];
    let starts = [
        [-0.5, 0.5],
        [-0.5, 0.45],
        [-0.5, 0.4],
        [-0.45, 0.55],
        [-0.55, 0.5],
        [-0.5, 0.6],
        [-0.4, 0.5],
        [-0.6, 0.4],
    ];
    let mut runs = Vec::new();
    for (i, e) in eps.iter().enumerate() {
        for (j, st) in starts.iter().enumerate() {
            let start = toml::Value::try_from(*st).unwrap_or(toml::Value::Float(0.0));
            runs.push(scenario(
                &format!("lockstep_{i}_{j}"),
                PM_TWO_OBSTACLES,
                t_scale * 0.1,
                &[
                    ("perturbation.epsilon", toml::Value::Float(*e)),
                    ("vehicle.start", start),
                ],
            )?);
        }
    }
    Ok(runs)
}

/// Sweeps in lockstep: 64 point-mass runs with two obstacles, scalar and in lockstep on one
/// thread and in lockstep on all threads, interleaved; the runs per second, the ratios beside
/// the targets, and whether every lockstep outcome is the scalar one.
fn lockstep_figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    use crate::runner::run_all;
    let runs = lockstep_runs(t_scale)?;
    let scs: Vec<&Scenario> = runs.iter().collect();
    let pool1 = crate::progress::pool(Some(1))?;
    let outcomes = |r: Vec<Result<RunReport, Error>>| {
        r.into_iter()
            .map(|r| r.map(|r| r.outcome))
            .collect::<Result<Vec<_>, _>>()
    };
    let (mut scalar, mut lock1, mut lock_all) = (Vec::new(), Vec::new(), Vec::new());
    let mut same = 0;
    for _ in 0..opts.reps {
        let t0 = Instant::now();
        let a = outcomes(pool1.install(|| run_all(&scs, &[], None, true)))?;
        scalar.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let b = outcomes(pool1.install(|| run_all(&scs, &[], None, false)))?;
        lock1.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let c = outcomes(run_all(&scs, &[], None, false))?;
        lock_all.push(t0.elapsed().as_secs_f64());
        same = (0..a.len())
            .filter(|&i| a[i] == b[i] && a[i] == c[i])
            .count();
    }
    let (s, l1, la) = (
        median(&mut scalar),
        median(&mut lock1),
        median(&mut lock_all),
    );
    let n = runs.len() as f64;
    let t_final = runs.first().map_or(0.0, |r| r.sim.t_final);
    outln!(
        out,
        "lockstep sweep of {n} point-mass runs, two obstacles, {t_final} s each ({} lanes): \
         scalar 1 thread {s:.3} s ({:.2} runs/s), lockstep 1 thread {l1:.3} s ({:.2} runs/s), \
         lockstep {} threads {la:.3} s ({:.2} runs/s)",
        crate::runner::LANES,
        n / s,
        n / l1,
        rayon::current_num_threads(),
        n / la
    )?;
    outln!(
        out,
        "lockstep / scalar on 1 thread: {:.2}x (target >= 3, goal 6); lockstep on {} threads / \
         on 1: {:.2}x (target >= 1.8); outcomes identical to the scalar runs: {same} of {}",
        s / l1,
        rayon::current_num_threads(),
        l1 / la,
        runs.len()
    )
}
