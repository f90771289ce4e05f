//! `hsim bench`: speed and memory figures of the engine, printed, never asserted (the machines
//! are shared and noisy). Every case runs `reps` times, interleaved with its reference, and the
//! medians are printed; peak memory is read from a child process per case.

use crate::error::HsimError;
use crate::runner::{run_scenario, RunReport};
use crate::scenario::{self, Scenario};
use controllers::Dither;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

const PM_NO_OBSTACLE: &str = include_str!("../../../scenarios/pm_no_obstacle.toml");
const PM_TWO_OBSTACLES: &str = include_str!("../../../scenarios/pm_two_obstacles.toml");
const NH_TWO_OBSTACLES: &str = include_str!("../../../scenarios/nh_two_obstacles.toml");
const DES_TWO_OBSTACLES: &str = include_str!("../../../scenarios/des_quadratic_two_obstacles.toml");

/// Settings of a benchmark run.
pub struct BenchOptions {
    /// Repetitions per case (the median is reported).
    pub reps: usize,
    /// Horizons divided by 10, for a quick look.
    pub quick: bool,
    /// Folder for the logs of the logging cases.
    pub out: PathBuf,
}

/// A scenario from shipped text, with its horizon scaled and keys replaced.
fn scenario(
    name: &str,
    text: &str,
    t_scale: f64,
    edits: &[(&str, &str)],
) -> Result<Scenario, HsimError> {
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "bench edit {from:?} not found");
        text = text.replacen(from, to, 1);
    }
    let mut sc = scenario::parse(Path::new(&format!("{name}.toml")), &text)?;
    sc.name = name.to_string();
    sc.sim.t_final *= t_scale;
    Ok(sc)
}

fn des_order8(t_scale: f64) -> Result<Scenario, HsimError> {
    scenario(
        "des_m8_two_obstacles",
        DES_TWO_OBSTACLES,
        t_scale,
        &[
            ("order = 2 ", "order = 8 "),
            ("grid_size = 3 ", "grid_size = 9 "),
        ],
    )
}

/// Every engine case: (label, scenario, write a log).
fn cases(t_scale: f64) -> Result<Vec<(&'static str, Scenario, bool)>, HsimError> {
    fn log_rate(r: &str) -> [(&'static str, &str); 1] {
        [("rate = 100.0", r)]
    }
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
        ("des_m8_two_obstacles", des_order8(1.0)?, false),
        (
            "pm_two_obstacles_log100",
            scenario(
                "pm_two_obstacles_log100",
                PM_TWO_OBSTACLES,
                t_scale,
                &log_rate("rate = 100.0"),
            )?,
            true,
        ),
        (
            "pm_two_obstacles_log1000",
            scenario(
                "pm_two_obstacles_log1000",
                PM_TWO_OBSTACLES,
                t_scale,
                &log_rate("rate = 1000.0"),
            )?,
            true,
        ),
    ])
}

/// The hand-fused reference: the point-mass ESC without obstacles (MODEL.md 6.1), RK4 at step h
/// in one plain loop over plain floats, with no traits, observers or logic state, and the same
/// dither table. Returns the final state and the step count.
pub fn reference_point_mass(t_final: f64, steps_per_period: usize) -> ([f64; 4], u64) {
    let (w, wbar, a, k) = (1000.0f64, 1.0f64, 0.01f64, 0.002f64);
    let (tx, ty) = (3.0f64, 0.0f64);
    let h = std::f64::consts::TAU / w / steps_per_period as f64;
    let dither = Dither::new(w, 2 * steps_per_period);
    let f = |t: f64, x: &[f64; 4]| -> [f64; 4] {
        let (s, c) = dither.sin_cos(t);
        let j = (x[0] - tx) * (x[0] - tx) + (x[1] - ty) * (x[1] - ty);
        let g = 2.0 / a * j;
        [
            a * w * c - k * x[2],
            -a * w * s - k * x[3],
            -wbar * (x[2] - g * s),
            -wbar * (x[3] - g * c),
        ]
    };
    let mut x = black_box([-0.5, 0.5 + a, 0.0, 0.0]);
    let n = (t_final / h).ceil() as u64;
    for i in 0..n {
        let t = i as f64 * h;
        let hh = ((i + 1) as f64 * h).min(t_final) - t;
        let half = 0.5 * hh;
        let k1 = f(t, &x);
        let x2 = std::array::from_fn(|m| x[m] + half * k1[m]);
        let k2 = f(t + half, &x2);
        let x3 = std::array::from_fn(|m| x[m] + half * k2[m]);
        let k3 = f(t + half, &x3);
        let x4 = std::array::from_fn(|m| x[m] + hh * k3[m]);
        let k4 = f(t + hh, &x4);
        for m in 0..4 {
            x[m] += hh / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
        }
    }
    (black_box(x), n)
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

fn run_once(sc: &Scenario, log: bool, out: &Path) -> Result<RunReport, HsimError> {
    run_scenario(sc, log.then_some(out), ProgressBar::hidden())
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
pub fn probe(case: &str, t_scale: f64, out: &Path) -> Result<(), HsimError> {
    let all = cases(t_scale)?;
    let Some((_, sc, log)) = all.into_iter().find(|(l, _, _)| *l == case) else {
        return Err(HsimError::output(case, "no such benchmark case"));
    };
    std::fs::create_dir_all(out).map_err(|e| HsimError::output(out, e))?;
    run_once(&sc, log, out)?;
    outln!("peak_rss_kib {}", peak_rss_kib().unwrap_or(0));
    Ok(())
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
pub fn bench(opts: &BenchOptions) -> Result<(), HsimError> {
    let t_scale = if opts.quick { 0.1 } else { 1.0 };
    std::fs::create_dir_all(&opts.out).map_err(|e| HsimError::output(&opts.out, e))?;
    let cases = cases(t_scale)?;
    let threads = rayon::current_num_threads();
    outln!(
        "hsim bench: {} repetitions per case, medians; {} threads available; horizons x{}",
        opts.reps,
        threads,
        t_scale
    );
    outln!(
        "{:<28} {:>10} {:>12} {:>14} {:>10} {:>12} {:>10}",
        "case",
        "t_final s",
        "steps",
        "ns/step",
        "Msteps/s",
        "wall s",
        "peak MiB"
    );

    // Engine cases with the reference interleaved in the same repetitions.
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
    let mut steps = vec![0u64; cases.len()];
    let mut ref_walls = Vec::new();
    let mut ref_steps = 0;
    for _ in 0..opts.reps {
        let t0 = Instant::now();
        let (_, n) = reference_point_mass(black_box(cases[0].1.sim.t_final), 32);
        ref_walls.push(t0.elapsed().as_secs_f64());
        ref_steps = n;
        for (i, (_, sc, log)) in cases.iter().enumerate() {
            let r = run_once(sc, *log, &opts.out)?;
            walls[i].push(r.wall_seconds);
            steps[i] = r.outcome.steps;
        }
    }
    let ref_wall = median(&mut ref_walls);
    let ref_ns = ref_wall / ref_steps as f64 * 1e9;
    let mut medians = Vec::new();
    for (i, (label, sc, _)) in cases.iter().enumerate() {
        let w = median(&mut walls[i]);
        medians.push(w);
        let ns = w / steps[i] as f64 * 1e9;
        let mem = probe_child(label, t_scale, &opts.out)
            .map_or("?".to_string(), |k| format!("{:.1}", k as f64 / 1024.0));
        outln!(
            "{:<28} {:>10} {:>12} {:>14.1} {:>10.2} {:>12.3} {:>10}",
            label,
            sc.sim.t_final,
            steps[i],
            ns,
            steps[i] as f64 / w / 1e6,
            w,
            mem
        );
    }
    outln!(
        "{:<28} {:>10} {:>12} {:>14.1} {:>10.2} {:>12.3} {:>10}",
        "reference (hand-fused)",
        cases[0].1.sim.t_final,
        ref_steps,
        ref_ns,
        ref_steps as f64 / ref_wall / 1e6,
        ref_wall,
        "-"
    );
    let ns = |i: usize| medians[i] / steps[i] as f64 * 1e9;
    outln!();
    outln!(
        "engine / reference, pm_no_obstacle (ns per step): {:.3}",
        ns(0) / ref_ns
    );
    outln!(
        "engine with two obstacles / reference without (cost of the hybrid logic): {:.3}",
        ns(1) / ref_ns
    );
    outln!(
        "logging at 100 /s adds {:+.1} %, at 1000 /s {:+.1} % (against pm_two_obstacles unlogged)",
        (medians[5] / medians[1] - 1.0) * 100.0,
        (medians[6] / medians[1] - 1.0) * 100.0
    );
    for (label, file) in [
        ("pm_two_obstacles_log100", "pm_two_obstacles_log100.mcap"),
        ("pm_two_obstacles_log1000", "pm_two_obstacles_log1000.mcap"),
    ] {
        if let Ok(m) = std::fs::metadata(opts.out.join(file)) {
            outln!(
                "log size {label}: {:.1} MiB",
                m.len() as f64 / (1024.0 * 1024.0)
            );
        }
    }

    // Memory against the horizon: the logged two-obstacle run at 1/10 and at the full horizon.
    let short = probe_child("pm_two_obstacles_log100", t_scale * 0.1, &opts.out);
    let long = probe_child("pm_two_obstacles_log100", t_scale, &opts.out);
    // The probe's horizon is the case's own (already scaled by t_scale).
    let t_long = cases
        .iter()
        .find(|(l, _, _)| *l == "pm_two_obstacles_log100")
        .map_or(f64::NAN, |(_, sc, _)| sc.sim.t_final);
    if let (Some(s), Some(l)) = (short, long) {
        outln!(
            "peak memory, pm_two_obstacles_log100 at t_final {} s: {:.1} MiB; at {} s: {:.1} MiB (ratio {:.3})",
            t_long * 0.1,
            s as f64 / 1024.0,
            t_long,
            l as f64 / 1024.0,
            l as f64 / s as f64
        );
    }

    // A sweep of 16 point-mass runs (starts moved along y), on 1 thread and on all threads.
    let sweep: Vec<Scenario> = (0..16)
        .map(|i| {
            let y = 0.3 + 0.025 * i as f64;
            scenario(
                &format!("sweep_{i}"),
                PM_TWO_OBSTACLES,
                t_scale,
                &[("start = [-0.5, 0.5]", &format!("start = [-0.5, {y}]"))],
            )
        })
        .collect::<Result<_, _>>()?;
    let mut one = Vec::new();
    let mut all = Vec::new();
    let pool1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| HsimError::output("thread pool", e))?;
    for _ in 0..opts.reps {
        let t0 = Instant::now();
        pool1.install(|| {
            sweep
                .par_iter()
                .map(|s| run_once(s, false, &opts.out).map(|_| ()))
                .collect::<Result<Vec<_>, _>>()
        })?;
        one.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        sweep
            .par_iter()
            .map(|s| run_once(s, false, &opts.out).map(|_| ()))
            .collect::<Result<Vec<_>, _>>()?;
        all.push(t0.elapsed().as_secs_f64());
    }
    let (m1, ma) = (median(&mut one), median(&mut all));
    outln!(
        "sweep of 16 point-mass runs: 1 thread {m1:.3} s, {threads} threads {ma:.3} s, speed-up {:.2}",
        m1 / ma
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_integrates_the_same_equations_as_the_engine() {
        use crate::scenario::ControllerSpec;
        use controllers::HybridController;
        let t_final = 20.0;
        let (x, n) = reference_point_mass(t_final, 32);
        let sc = scenario("pm", PM_NO_OBSTACLE, t_final / 1500.0, &[]).unwrap();
        let ControllerSpec::PointMass(law) = &sc.controller else {
            panic!("not a point mass")
        };
        let ctrl = HybridController {
            law: law.clone(),
            setting: sc.setting.clone(),
            start: sc.start,
            q0: sc.q0,
        };
        let (_, sol) = controllers::run::<4, _, _>(&ctrl, &sc.sim, &sc.outcome, &mut ());
        assert_eq!(sol.steps, n);
        for (i, (e, r)) in sol.x.iter().zip(&x).enumerate() {
            assert!(
                (e - r).abs() <= 1e-9 * (1.0 + r.abs()),
                "component {i}: engine {e} reference {r}"
            );
        }
        // And the run went somewhere: the vehicle moved towards the source.
        assert!(((x[0] - 3.0).powi(2) + x[1].powi(2)).sqrt() < 3.5);
    }
}
