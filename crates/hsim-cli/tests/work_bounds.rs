//! The work a run may take: counted at load time from its integrator steps and its controller
//! samples against `integrator.max_steps`, and bounded while it runs by the adaptive step's
//! floor (docs/scenario-format.md, "Limits on work"); what is too much is refused with an
//! estimate, and a run that reaches its step limit ends with an honest status.

use crate::common;

use common::hsim;
use controllers::{HybridController, Mode, OutcomeParams, PointMassEsc, PointMassParams};
use controllers::{Sampling, Setting, Signal, Vec2};
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;
use hybrid_core::{Integrator, SimConfig};
use std::path::Path;

/// (line, key, message) of a refused scenario.
fn refused(text: &str) -> (usize, String, String) {
    common::refused_scenario("work.toml", text)
}

/// `text` is refused at `line` and `key` with a message containing `needle`.
fn expect(text: &str, line: usize, key: &str, needle: &str) {
    common::expect_refused("work.toml", text, line, key, needle);
}

#[test]
fn samples_count_in_the_work_of_a_run() {
    // 1 MHz over 20 s (about 80 s of work) and 100 kHz over 2500 s (about 17 minutes).
    for (t_final, rate) in [(20.0, 1e6), (2500.0, 1e5)] {
        let text = format!("t_final = {t_final}\n[sampling]\nrate = {rate}\n");
        let (line, key, m) = refused(&text);
        assert_eq!((line, key.as_str()), (3, "sampling.rate"), "{m}");
        assert!(
            m.contains("controller samples")
                && m.contains("raise integrator.max_steps")
                && m.contains("MB"),
            "{m}"
        );
    }
    // A rate the budget holds, and the same rate with the budget raised.
    scenario::parse(
        Path::new("ok.toml"),
        "t_final = 20.0\n[sampling]\nrate = 1e5\n",
    )
    .unwrap();
    scenario::parse(
        Path::new("ok.toml"),
        "t_final = 20.0\n[sampling]\nrate = 1e6\n[integrator]\nmax_steps = 2000000000\n",
    )
    .unwrap();
}

#[test]
fn the_binary_refuses_unbounded_sampling_with_exit_code_2() {
    let d = common::tmpdir("work", "binary");
    let p = common::write(&d, "fast.toml", "t_final = 20.0\n[sampling]\nrate = 1e6\n");
    let out = hsim(&["run", "--no-log", p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("fast.toml:3: key `sampling.rate`"), "{err}");
}

#[test]
fn the_library_refuses_the_same_work() {
    let params = PointMassParams::default();
    let h = std::f64::consts::TAU / params.omega / 32.0;
    // 1e5 samples of 64 steps each: more than a budget of 10^6 steps.
    let sim = SimConfig::new(1.0, Integrator::Rk4 { h }).with_max_steps(1_000_000);
    let law = PointMassEsc::new(params, &sim.integrator).unwrap();
    let mut setting = Setting::new(Signal::default(), vec![]);
    setting.sampling = Some(Sampling {
        rate: 1e5,
        j_noise: 0.0,
        range_noise: 0.0,
        seed: 0,
    });
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let e =
        controllers::run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap_err();
    assert_eq!(e.field, "sampling.rate", "{e}");
}

/// A DES run under a perturbation of 10^6 rad/s: dopri5 resolves it with steps near 4e-6 s,
/// 2500 times below its largest step (0.01 s).
const FAST: &str = r#"
t_final = 20.0
[controller]
kind = "des"
[perturbation]
epsilon = 1.0
shape = "expression"
s1 = "sin(1e6 * t)"
s2 = "0"
[integrator]
max_steps = 1000000
"#;

#[test]
fn an_adaptive_step_that_collapses_ends_the_run_with_step_collapse() {
    let sc = scenario::parse(Path::new("fast.toml"), FAST).unwrap();
    let o = run_scenario(&sc, RunOptions::QUIET).unwrap().outcome;
    assert_eq!(o.termination.as_str(), "step_collapse", "{o:?}");
    assert_eq!(o.status.as_str(), "error");
    // At the end of the first window of 10^5 steps, long before max_steps.
    assert_eq!(o.steps, 100_000, "{o:?}");
    assert!(o.t_end < 1.0, "{o:?}");
}

#[test]
fn the_step_floor_is_the_users_to_lower_or_switch_off() {
    let off = FAST.replace(
        "max_steps = 1000000",
        "max_steps = 150000\nstep_floor = 0.0",
    );
    let sc = scenario::parse(Path::new("off.toml"), &off).unwrap();
    let o = run_scenario(&sc, RunOptions::QUIET).unwrap().outcome;
    assert_eq!(o.termination.as_str(), "step_limit", "{o:?}");
    let bad = FAST.replace("max_steps = 1000000", "step_floor = 1.5");
    let (line, key, m) = refused(&bad);
    assert_eq!((line, key.as_str()), (11, "integrator.step_floor"), "{m}");
    assert!(m.contains(">= 0 and < 1"), "{m}");
}

#[test]
fn work_without_bounds_is_refused_with_an_estimate() {
    for (text, line, key) in [
        ("t_final = 1e12\n", 1, "t_final"),
        (
            "t_final = 10.0\n[integrator]\nstep = 1e-300\n",
            1,
            "t_final",
        ),
        ("t_final = 10.0\n[controller]\nomega = 1e9\n", 1, "t_final"),
    ] {
        let (l, k, m) = refused(text);
        assert_eq!((l, k.as_str()), (line, key), "{text}");
        assert!(
            m.contains("integrator steps")
                && m.contains("MB")
                && m.contains("raise integrator.max_steps"),
            "{m}"
        );
    }
    expect(
        "t_final = 1.0\n[controller]\nkind = \"des\"\ngrid_size = 194477\n",
        4,
        "controller.grid_size",
        "at most 100000",
    );
    let many: String = (0..10_001)
        .map(|i| format!("[[obstacles]]\ncenter = [{i}.0, 50.0]\n"))
        .collect();
    expect(
        &format!("t_final = 1.0\n{many}"),
        2,
        "obstacles",
        "at most 10000",
    );
    expect(
        "t_final = 25000.0\n[log]\nrate = 1e9\n",
        3,
        "log.rate",
        "GB",
    );
    // Raising the limit is the user's choice.
    scenario::parse(
        Path::new("ok.toml"),
        "t_final = 1e12\n[integrator]\nmax_steps = 10000000000000000000\n[log]\nrate = 1e-6\n",
    )
    .unwrap();
}

#[test]
fn a_run_that_outgrows_its_step_limit_ends_with_an_honest_status() {
    // A stiff DES (gamma = 1e9): the adaptive step collapses; the cap ends the run.
    let text = "t_final = 10.0\n[controller]\nkind = \"des\"\ngamma = 1e9\n[integrator]\nmax_steps = 20000\n";
    let sc = scenario::parse(Path::new("stiff.toml"), text).unwrap();
    let o = run_scenario(&sc, RunOptions::QUIET).unwrap().outcome;
    assert_eq!(o.termination, hybrid_core::Termination::StepLimit, "{o:?}");
    assert_eq!(o.status, controllers::Status::Error);
    assert_eq!(o.steps, 20000);
}
