//! The benchmark's reference loop: one path for every step, so that it measures what the
//! equations cost and not a branch the engine never takes.

use hsim::bench::{reference_point_mass, Reference};

/// RK4 steps per dither period of the shipped point-mass scenarios.
const STEPS_PER_PERIOD: usize = 32;

#[test]
fn the_reference_takes_one_sin_cos_per_1024_steps_and_three_for_the_last() {
    // 20 s: the last step is short; 1024 steps exactly: it is a whole one.
    let h = std::f64::consts::TAU / 1000.0 / STEPS_PER_PERIOD as f64;
    for t_final in [20.0, 1024.0 * h, 3.0] {
        let r: Reference = reference_point_mass(t_final, STEPS_PER_PERIOD);
        let anchored = (r.steps - 1).div_ceil(1024);
        assert_eq!(r.sin_cos, anchored + 3, "t_final {t_final}: {r:?}");
        assert!(r.x.iter().all(|v| v.is_finite()), "{r:?}");
    }
}

/// The engine's step count on scenarios/pm_no_obstacle.toml cut to `t_final`.
fn engine_steps(t_final: f64) -> u64 {
    let text = std::fs::read_to_string("../../scenarios/pm_no_obstacle.toml").unwrap();
    let text = text.replacen("t_final = 1500.0", &format!("t_final = {t_final:e}"), 1);
    let sc = hsim::scenario::parse(std::path::Path::new("pm.toml"), &text).unwrap();
    assert_eq!(sc.sim.t_final, t_final);
    let r = hsim::runner::run_scenario(&sc, hsim::runner::RunOptions::QUIET).unwrap();
    r.outcome.steps
}

#[test]
fn the_reference_stops_where_the_engine_does() {
    let h = std::f64::consts::TAU / 1000.0 / STEPS_PER_PERIOD as f64;
    // A horizon a hair past a grid point ends there; half a step past it takes a short step.
    for t_final in [100.0 * h * (1.0 + 1e-12), 100.5 * h, 20.0] {
        let r = reference_point_mass(t_final, STEPS_PER_PERIOD);
        assert_eq!(r.steps, engine_steps(t_final), "t_final {t_final}");
    }
    assert_eq!(reference_point_mass(100.5 * h, STEPS_PER_PERIOD).steps, 101);
}

#[test]
fn the_space_bench_times_every_law_in_the_plane_and_in_space() {
    let out_dir = std::env::temp_dir().join(format!("hsim-bench-space-{}", std::process::id()));
    let opts = hsim::bench::BenchOptions {
        reps: 1,
        quick: true,
        out: out_dir.clone(),
        lockstep_only: false,
        fields_only: false,
        space_only: true,
    };
    let mut text = Vec::new();
    hsim::bench::bench(&opts, &mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    let _ = std::fs::remove_dir_all(&out_dir);
    let rows = [
        "point mass, plane (discs)",
        "point mass, space (spheres)",
        "unicycle, plane (6.3)",
        "unicycle (10.8), restricted to a plane",
        "unicycle (10.8), space (spheres)",
        "DES (6.4), plane (discs), 6 weights",
        "DES (10.13), space (spheres), 10 weights",
    ];
    for name in rows {
        let line = (text.lines().find(|l| l.starts_with(name)))
            .unwrap_or_else(|| panic!("no row {name:?} in\n{text}"));
        let ns: f64 = line[name.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(ns.is_finite() && ns > 0.0, "{line}");
    }
    assert!(text.contains("DES per weight: plane "), "{text}");
}
