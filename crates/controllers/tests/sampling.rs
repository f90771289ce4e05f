//! A real robot's limits and sampled-data control (docs/model.md §6.5): saturation, the
//! zero-order hold at the controller's rate, and seeded sensor noise.

use crate::common;

use controllers::{
    run, HybridController, JumpKind, Limits, Logic, Mode, OutcomeParams, PointMassEsc,
    PointMassParams, Sampling, UnicycleEsc, UnicycleParams, Vec2,
};
use hybrid_core::{HybridSystem, Observer, Sample, SimConfig, State};
use std::ops::ControlFlow;

/// Every step's end and every jump of a run, with the flow map there.
struct Trace<'a, L> {
    ctrl: &'a HybridController<L>,
    /// (t, j, position rate, heading rate) at every step's end.
    rates: Vec<(f64, u64, Vec2, f64)>,
    /// Times of the sample jumps.
    samples: Vec<f64>,
    logic_jumps: u64,
}

impl<L: controllers::FlowLaw<4>> Observer<4, Logic, JumpKind> for Trace<'_, L> {
    fn on_step(&mut self, s: Sample<'_, 4, Logic>) -> ControlFlow<()> {
        let f: State<4> = self.ctrl.flow_map(s.time.t, s.x, s.d);
        self.rates
            .push((s.time.t, s.time.j, Vec2::new(f[0], f[1]), f[2]));
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 4, Logic>, _a: Sample<'_, 4, Logic>, e: &JumpKind) {
        match e {
            JumpKind::Sample => self.samples.push(b.time.t),
            _ => self.logic_jumps += 1,
        }
    }
}

fn trace<'a, L: controllers::FlowLaw<4>>(
    ctrl: &'a HybridController<L>,
    sim: &SimConfig,
) -> Trace<'a, L> {
    let mut t = Trace {
        ctrl,
        rates: vec![],
        samples: vec![],
        logic_jumps: 0,
    };
    run::<4, _, _>(ctrl, sim, &OutcomeParams::default(), &mut t).unwrap();
    t
}

/// A TurtleBot-like unicycle: dither 20 rad/s, turning at 2.5 rad/s, 0.22 m/s at most.
fn turtlebot(
    sampling: Option<Sampling>,
    t_final: f64,
) -> (HybridController<UnicycleEsc>, SimConfig) {
    let sim = SimConfig::new(
        t_final,
        hybrid_core::Integrator::Rk4 {
            h: std::f64::consts::TAU / 20.0 / 32.0,
        },
    );
    let params = UnicycleParams {
        omega: 20.0,
        c_g: 2.4,
        ..Default::default()
    };
    let law = UnicycleEsc::new(params, 0.1, &sim.integrator).unwrap();
    let mut setting = common::setting(common::two_obstacles());
    setting.limits = Limits {
        max_speed: Some(0.22),
        max_turn_rate: Some(2.0),
    };
    setting.sampling = sampling;
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    (ctrl, sim)
}

#[test]
fn saturation_is_never_exceeded() {
    let (ctrl, sim) = turtlebot(None, 60.0);
    let t = trace(&ctrl, &sim);
    let fastest = t.rates.iter().map(|r| r.2.norm()).fold(0.0, f64::max);
    // The unsaturated forward speed reaches a w + c_g |J - nu| > 0.22: the limit binds.
    assert!(
        fastest <= 0.22 + 1e-12 && fastest > 0.219,
        "fastest {fastest}"
    );
    assert!(
        t.rates.iter().all(|r| r.3 == 2.0),
        "turn rate not held at its limit"
    );
}

#[test]
fn a_sampled_controller_holds_its_command_between_samples() {
    let s = Sampling {
        rate: 20.0,
        j_noise: 0.0,
        range_noise: 0.0,
        seed: 0,
    };
    let sim = common::rk4(5.0);
    let law = PointMassEsc::new(
        PointMassParams {
            omega: 20.0,
            ..Default::default()
        },
        &sim.integrator,
    )
    .unwrap();
    let mut setting = common::setting(vec![]);
    setting.sampling = Some(s);
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let t = trace(&ctrl, &sim);
    // One sample every 1 / 20 s after t = 0, located to the event tolerance; the run ends at
    // t_final = 5 s before the sample due then.
    assert_eq!(t.samples.len(), 99, "{}", t.samples.len());
    for (k, ts) in t.samples.iter().enumerate() {
        assert!(
            (ts - (k + 1) as f64 / 20.0).abs() < 1e-9,
            "sample {k} at {ts}"
        );
    }
    assert_eq!(t.logic_jumps, 0);
    // Between two samples (the same j) the vehicle's velocity does not change.
    for w in t.rates.windows(2) {
        if w[0].1 == w[1].1 {
            assert_eq!(
                w[0].2, w[1].2,
                "velocity changed within a sample at t = {}",
                w[1].0
            );
        }
    }
    // ... and it does change from one sample to the next (the dither turns it).
    let distinct = t.rates.windows(2).filter(|w| w[0].2 != w[1].2).count();
    assert!(distinct >= 98, "{distinct}");
}

#[test]
fn noise_is_reproducible_by_seed_and_has_its_level() {
    let s = Sampling {
        rate: 10.0,
        j_noise: 0.05,
        range_noise: 0.01,
        seed: 42,
    };
    let setting = common::setting(vec![]);
    let x = Vec2::new(1.0, 0.5);
    let j = setting.signal.value(0.0, &x);
    let n = 20_000;
    let held: Vec<_> = (0..n).map(|k| setting.sample(&s, k, &x)).collect();
    let noise: Vec<f64> = held.iter().map(|h| h.j - j).collect();
    let mean = noise.iter().sum::<f64>() / n as f64;
    let sd = (noise.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    assert!(
        mean.abs() < 0.002 && (sd - 0.05).abs() < 0.002,
        "mean {mean}, sd {sd}"
    );
    let off: Vec<f64> = held.iter().map(|h| h.sensed[0] - x[0]).collect();
    let sd_r = (off.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
    assert!((sd_r - 0.01).abs() < 0.0005, "range sd {sd_r}");
    // Same seed, same noise; another seed, other noise.
    assert_eq!(setting.sample(&s, 7, &x), held[7]);
    let other = Sampling { seed: 43, ..s };
    assert_ne!(setting.sample(&other, 7, &x).j, held[7].j);
}

#[test]
fn a_turtlebot_passes_two_obstacles_under_sampled_control() {
    // Long: run with --release.
    let s = Sampling {
        rate: 20.0,
        j_noise: 0.0,
        range_noise: 0.0,
        seed: 0,
    };
    let (ctrl, sim) = turtlebot(Some(s), 800.0);
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    assert_eq!(o.status, controllers::Status::Converged, "{o:?}");
    assert!(o.jumps.d1a >= 1 && !o.collided, "{o:?}");
}
