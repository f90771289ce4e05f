//! Runs in lockstep (docs/model.md §1.4) are the scalar engine's runs, to the last bit: the same
//! status, the same jumps at the same instants, the same final state, whatever the lanes a run
//! shared its batch with; for the point mass and for the unicycle.

use crate::common;

use controllers::signal::{Field, Grid, GridField, Peak, Plume, PlumeField};
use controllers::Expr;
use controllers::{
    run, run_lockstep, FlowLaw, HybridController, JumpKind, Limits, LockstepRun, Logic, Mode,
    Motion, Obstacle, OutcomeObserver, OutcomeParams, Perturbation, PhaseNoise, PointMassEsc,
    PointMassParams, Sampling, Setting, Shape, Signal, Status, UnicycleEsc, UnicycleParams, Vec2,
};
use hybrid_core::{Observer, Sample, SimConfig, State};
use std::collections::BTreeSet;
use std::ops::ControlFlow;

/// Every jump (t, j, kind) and every hundredth accepted step (t, x) of a run.
#[derive(Default, Debug, PartialEq)]
struct Trace<const N: usize> {
    jumps: Vec<(f64, u64, JumpKind)>,
    steps: Vec<(f64, State<N>)>,
    n: u64,
}

impl<const N: usize> Observer<N, Logic, JumpKind> for Trace<N> {
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        if self.n.is_multiple_of(100) {
            self.steps.push((s.time.t, *s.x));
        }
        self.n += 1;
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.jumps.push((b.time.t, b.time.j, *e));
    }
}

/// An obstacle crossing the straight path at x = 1 downwards at `speed`, on it at t = 6 s.
fn crossing(speed: f64) -> Obstacle {
    crossing_at(Vec2::new(1.0, 0.054), 6.0, speed)
}

/// An obstacle moving downwards at `speed`, at `center` at time `at`.
fn crossing_at(center: Vec2, at: f64, speed: f64) -> Obstacle {
    Obstacle {
        center,
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -speed),
            at,
        },
    }
}

/// Known sensing that keeps the first obstacle it stored (a margin larger than the scene), with
/// a standing obstacle nearest at the start and a second one, `crossing`, that crosses the
/// path: the crossing obstacle is never stored, so no barrier keeps the vehicle out of it.
fn blind_to(crossing: Obstacle) -> controllers::Setting {
    let mut setting = common::setting(vec![Obstacle::fixed(Vec2::new(-0.5, 0.35), 0.1), crossing]);
    setting.sensor.mode = controllers::SensorMode::Known;
    setting.sensor.margin = 100.0;
    setting
}

/// The controllers of the test: ten times Table A.1's descent past the thesis's two obstacles,
/// with and without the per-axis perturbation at several sizes and starts, past an obstacle
/// that crosses the path at several speeds, and into one that the sensing never stores.
fn controllers() -> Vec<HybridController<PointMassEsc>> {
    let sim = common::rk4(60.0);
    let law = || {
        let p = PointMassParams {
            k: 0.05,
            ..Default::default()
        };
        PointMassEsc::new(p, &sim.integrator).unwrap()
    };
    let mut out = Vec::new();
    for eps in [0.0, 0.3, 4.0] {
        for start in [[-0.4, 0.45], [-0.45, 0.5], [0.5, 0.9]] {
            let mut setting = common::setting(common::two_obstacles());
            setting.perturbation = Perturbation {
                epsilon: eps,
                ..Default::default()
            };
            let start = Vec2::new(start[0], start[1]);
            out.push(HybridController::new(law(), setting, start, Mode::Below).unwrap());
        }
    }
    for speed in [0.02, 0.5, 2.0] {
        let setting = common::setting(vec![crossing(speed)]);
        let start = Vec2::new(-0.5, 0.1);
        out.push(HybridController::new(law(), setting, start, Mode::Below).unwrap());
    }
    for speed in [0.5, 2.0] {
        let start = Vec2::new(-0.5, 0.1);
        let setting = blind_to(crossing(speed));
        out.push(HybridController::new(law(), setting, start, Mode::Below).unwrap());
    }
    // Sampled data: the held velocity and J_q between samples, noisy samples, perturbed.
    for (rate, eps, noise) in [(200.0, 0.0, 0.0), (500.0, 0.0, 0.01), (1000.0, 0.1, 0.001)] {
        let mut setting = common::setting(common::two_obstacles());
        setting.perturbation.epsilon = eps;
        setting.sampling = Some(Sampling {
            rate,
            j_noise: noise,
            range_noise: noise,
            seed: 7,
        });
        let start = Vec2::new(-0.45, 0.5);
        out.push(HybridController::new(law(), setting, start, Mode::Below).unwrap());
    }
    // No obstacle: the outcome watches only the arrival.
    for start in [[2.5, 0.2], [-0.5, 0.5]] {
        let setting = common::setting(vec![]);
        let start = Vec2::new(start[0], start[1]);
        out.push(HybridController::new(law(), setting, start, Mode::Below).unwrap());
    }
    out
}

/// Counts the steps it sees, and needs none.
#[derive(Default)]
struct Seen(u64);

impl Observer<4, Logic, JumpKind> for Seen {
    fn on_step(&mut self, _s: Sample<'_, 4, Logic>) -> ControlFlow<()> {
        self.0 += 1;
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, _b: Sample<'_, 4, Logic>, _a: Sample<'_, 4, Logic>, _e: &JumpKind) {}
    fn quiet(&self) -> hybrid_core::Quiet<4> {
        hybrid_core::Quiet::ALL
    }
}

/// Every run of `ctrls` in lockstep batches of L lanes of `R` (four: the kernel in AVX2 where the
/// processor has it; one: the kernel on one f64), against the single run and against the
/// engine's own RK4 step through the scalar flow map ([`hybrid_core::simulate`]); the statuses
/// seen.
fn check_lanes<const N: usize, const L: usize, R: hybrid_core::Real, F: FlowLaw<N>>(
    ctrls: &[HybridController<F>],
    sims: &[SimConfig],
) -> BTreeSet<String> {
    let params = OutcomeParams::default();
    let mut lockstep: Vec<Option<_>> = (0..ctrls.len()).map(|_| None).collect();
    let runs = ctrls.iter().zip(sims).map(|(ctrl, sim)| LockstepRun {
        ctrl,
        sim,
        params,
        obs: Trace::default(),
    });
    run_lockstep::<N, L, R, _, _, _>(runs, |i, r| lockstep[i] = Some(r.unwrap()));
    let mut statuses = BTreeSet::new();
    for (i, (ctrl, sim)) in ctrls.iter().zip(sims).enumerate() {
        let mut trace = Trace::default();
        let (outcome, sol) = run::<N, _, _>(ctrl, sim, &params, &mut trace).unwrap();
        // The single run (the kernel on one f64) is the engine's RK4 through the flow map.
        let (x0, d0) = ctrl.initial::<N>();
        let mut plain = (
            OutcomeObserver::new(ctrl, sim.t_final, params),
            Trace::default(),
        );
        let psol = hybrid_core::simulate(ctrl, x0, d0, sim, &mut plain).unwrap();
        assert_eq!(plain.0.finish(&psol), outcome, "run {i}, plain engine");
        let end = (sol.time, sol.x, sol.steps);
        assert_bits(&(psol.time, psol.x, psol.steps), &end, "plain engine");
        assert_bits(&plain.1, &trace, "plain engine's trace");
        let (lo, lsol, ltrace) = lockstep[i].take().expect("every run ends");
        assert_eq!(lo, outcome, "run {i}, {L} lanes");
        assert_bits(&(lsol.time, lsol.x, lsol.steps), &end, "lanes");
        assert_bits(&ltrace, &trace, "lanes' trace");
        statuses.insert(format!("{:?}", outcome.status));
    }
    statuses
}

/// `a` and `b` are the same to the bit, NaN included (a diverging run's state): Debug prints
/// every f64 so that it reads back to its bits, and NaN as NaN.
fn assert_bits<T: std::fmt::Debug>(a: &T, b: &T, what: &str) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

/// With no observer of their own, runs leave the steps of their quiet stretches unseen where the
/// outcome can do without them ([`hybrid_core::Observer::quiet`]): single runs, and runs in
/// lockstep, give the outcome that the plain engine gives seeing every step.
fn check_unseen<const L: usize, R: hybrid_core::Real, F: FlowLaw<4>>(
    ctrls: &[HybridController<F>],
    sims: &[SimConfig],
) {
    let params = OutcomeParams::default();
    let mut lockstep: Vec<Option<_>> = (0..ctrls.len()).map(|_| None).collect();
    let runs = ctrls.iter().zip(sims).map(|(ctrl, sim)| LockstepRun {
        ctrl,
        sim,
        params,
        obs: Seen::default(),
    });
    run_lockstep::<4, L, R, _, _, _>(runs, |i, r| lockstep[i] = Some(r.unwrap()));
    let (mut unseen, mut lane_unseen) = (0, 0);
    for (i, (ctrl, sim)) in ctrls.iter().zip(sims).enumerate() {
        let mut seen = Seen::default();
        let (outcome, sol) = run::<4, _, _>(ctrl, sim, &params, &mut seen).unwrap();
        unseen += (seen.0 * 2 < sol.steps) as usize;
        let (x0, d0) = ctrl.initial::<4>();
        let mut plain = (
            OutcomeObserver::new(ctrl, sim.t_final, params),
            Trace::default(),
        );
        let psol = hybrid_core::simulate(ctrl, x0, d0, sim, &mut plain).unwrap();
        assert_eq!(outcome, plain.0.finish(&psol), "run {i}, single");
        let end = (sol.time, sol.x, sol.steps);
        assert_bits(&(psol.time, psol.x, psol.steps), &end, "single");
        let (lo, lsol, lseen) = lockstep[i].take().expect("every run ends");
        assert_eq!(lo, outcome, "run {i}, {L} lanes");
        assert_bits(&(lsol.time, lsol.x), &(sol.time, sol.x), "lanes");
        // Which steps are seen may differ (a lane takes the step after a jump in scalar code,
        // seen); the outcome does not.
        lane_unseen += (lseen.0 * 2 < lsol.steps) as usize;
    }
    // Most steps of most runs went unseen: the quiet stretches were taken.
    assert!(unseen * 2 > ctrls.len(), "{unseen} of {}", ctrls.len());
    assert!(
        lane_unseen * 2 > ctrls.len(),
        "{lane_unseen} of {}",
        ctrls.len()
    );
}

/// `n` runs to `t_final`, the Zeno guard at one jump per instant on every other one.
fn sims(n: usize, t_final: f64) -> Vec<SimConfig> {
    (0..n)
        .map(|i| {
            let sim = common::rk4(t_final);
            match i % 2 {
                0 => sim.with_max_jumps_per_instant(1),
                _ => sim,
            }
        })
        .collect()
}

/// Every run of `ctrls` (to `t_final`; the Zeno guard at one jump per instant on every other
/// run, so that it ends the runs whose first detection is followed by a switch at the same
/// instant) in lockstep batches of four lanes and of one, against the single run and the plain
/// engine: the statuses seen.
fn check<F: FlowLaw<4>>(ctrls: &[HybridController<F>], t_final: f64) -> BTreeSet<String> {
    let sims = sims(ctrls.len(), t_final);
    let statuses = check_flows(ctrls, &sims);
    check_unseen::<4, hybrid_core::F64x4, F>(ctrls, &sims);
    statuses
}

/// Every run of `ctrls` in lockstep batches of four lanes and of one, against the single run and
/// the plain engine: the statuses seen.
fn check_flows<const N: usize, F: FlowLaw<N>>(
    ctrls: &[HybridController<F>],
    sims: &[SimConfig],
) -> BTreeSet<String> {
    let statuses = check_lanes::<N, 4, hybrid_core::F64x4, F>(ctrls, sims);
    assert_eq!(check_lanes::<N, 1, f64, F>(ctrls, sims), statuses);
    statuses
}

/// The batch saw runs that converge, that do not, that the Zeno guard stops, that diverge
/// (the crossing obstacle's box closing over the vehicle) and that collide (with the obstacle
/// the sensing does not store).
fn assert_every_status(statuses: &BTreeSet<String>) {
    for s in [
        Status::Converged,
        Status::NotConverged,
        Status::Zeno,
        Status::Diverged,
        Status::Collided,
    ] {
        assert!(
            statuses.contains(&format!("{s:?}")),
            "{s:?} not in {statuses:?}"
        );
    }
}

#[test]
fn lockstep_runs_are_the_scalar_runs_to_the_bit() {
    assert_every_status(&check(&controllers(), 60.0));
}

/// A unicycle law with gradient gain `c_g`, initial heading `theta0` and turn reduction `k1`.
fn unicycle(c_g: f64, theta0: f64, k1: f64) -> UnicycleEsc {
    let p = UnicycleParams {
        c_g,
        k1,
        ..Default::default()
    };
    UnicycleEsc::new(p, theta0, &common::rk4(1.0).integrator).unwrap()
}

/// The unicycle's controllers of the test, with gains and headings that differ from run to
/// run: past the thesis's two obstacles with and without the per-axis and the box
/// perturbation, past an obstacle that crosses the path, and into one that the sensing never
/// stores (the unicycle's columns, lanes sharing the dither and the heading or not); then
/// those of [`unicycles_aside`].
fn unicycles() -> Vec<HybridController<UnicycleEsc>> {
    let mut out = Vec::new();
    let mut push = |law, setting, start| {
        out.push(HybridController::new(law, setting, start, Mode::Below).unwrap());
    };
    for (eps, shape) in [
        (0.0, Shape::PerAxis),
        (0.3, Shape::PerAxis),
        (4.0, Shape::Box),
    ] {
        for (c_g, theta0, start) in [
            (16.0, 0.1, [-0.5, 0.5]),
            (24.0, 0.1, [0.5, 0.9]),
            (16.0, 1.2, [-0.4, 0.45]),
        ] {
            let start = Vec2::new(start[0], start[1]);
            let mut setting = common::setting(common::two_obstacles());
            setting.perturbation = Perturbation {
                epsilon: eps,
                shape,
                ..Default::default()
            };
            push(unicycle(c_g, theta0, 8.0), setting, start);
        }
    }
    // The unicycle from (-0.5, 0.1) passes x = 1.1 at about t = 4.7 s, near y = -0.45.
    let across = |speed| crossing_at(Vec2::new(1.1, -0.45), 4.7, speed);
    for speed in [0.02, 0.5, 2.0] {
        let setting = common::setting(vec![across(speed)]);
        push(unicycle(24.0, 0.1, 8.0), setting, Vec2::new(-0.5, 0.1));
    }
    for speed in [0.5, 2.0] {
        push(
            unicycle(24.0, 0.1, 8.0),
            blind_to(across(speed)),
            Vec2::new(-0.5, 0.1),
        );
    }
    out.extend(unicycles_aside());
    out
}

/// Unicycles past the two obstacles with k1 off the dither's grid (the heading computed), and
/// with a turn rate limit, a speed limit (lane by lane) and sampled data.
fn unicycles_aside() -> Vec<HybridController<UnicycleEsc>> {
    let mut out = Vec::new();
    let start = Vec2::new(-0.5, 0.5);
    let mut push = |law, setting| {
        out.push(HybridController::new(law, setting, start, Mode::Below).unwrap());
    };
    let setting = common::setting(common::two_obstacles());
    push(unicycle(16.0, 0.1, 7.3), setting.clone());
    for limits in [
        Limits {
            max_turn_rate: Some(100.0),
            ..Default::default()
        },
        Limits {
            max_speed: Some(0.2),
            ..Default::default()
        },
    ] {
        let limited = controllers::Setting {
            limits,
            ..setting.clone()
        };
        push(unicycle(16.0, 0.1, 8.0), limited);
    }
    for (rate, noise) in [(200.0, 0.0), (500.0, 0.01)] {
        let sampled = controllers::Setting {
            sampling: Some(Sampling {
                rate,
                j_noise: noise,
                range_noise: noise,
                seed: 0,
            }),
            ..setting.clone()
        };
        push(unicycle(16.0, 0.1, 8.0), sampled);
    }
    out
}

#[test]
fn lockstep_unicycle_runs_are_the_scalar_runs_to_the_bit() {
    assert_every_status(&check(&unicycles(), 60.0));
}

/// The signals of the field tests (docs/model.md §2.3): a Gaussian, two peaks, a plume toward
/// the start, a grid of the quadratic's values, the quadratic as an expression, and a source
/// that moves (linear, and a plume on an orbit).
fn fields() -> Vec<Signal> {
    let target = Vec2::new(3.0, 0.0);
    let peaks = vec![
        Peak {
            center: target,
            amplitude: 4.0,
            width: 1.5,
        },
        Peak {
            center: Vec2::new(1.0, 1.0),
            amplitude: 1.0,
            width: 0.4,
        },
    ];
    let plume = PlumeField::new(Plume {
        rate: 30.0,
        direction: std::f64::consts::PI,
        ..Default::default()
    });
    let (nx, ny) = (41, 21);
    let node = |k: usize| {
        Vec2::new(
            -1.0 + 0.125 * (k % nx) as f64,
            -1.25 + 0.125 * (k / nx) as f64,
        )
    };
    let values = (0..nx * ny)
        .map(|k| (node(k) - target).norm_squared())
        .collect();
    let grid = Grid::new(
        Vec2::new(-1.0, -1.25),
        Vec2::new(0.125, 0.125),
        nx,
        ny,
        values,
    )
    .unwrap();
    let quadratic = Expr::parse("(x1 - 3)^2 + x2^2").unwrap();
    let linear = Motion::Linear {
        velocity: Vec2::new(0.0, 0.01),
        at: 0.0,
    };
    let orbit = Motion::Orbit {
        center: Vec2::new(2.8, 0.0),
        radius: 0.2,
        rate: 0.05,
        phase: 0.0,
    };
    let gaussian = Field::Gaussian {
        amplitude: 5.0,
        width: 2.0,
    };
    let moving = |field, motion: Motion| Signal {
        field,
        target: motion.start().unwrap_or(target),
        motion,
    };
    vec![
        Signal::fixed(gaussian, target),
        Signal::fixed(Field::Mixture(peaks.into()), target),
        Signal::fixed(Field::Plume(plume), target),
        Signal::fixed(
            Field::Grid(GridField {
                grid,
                concentration: false,
            }),
            target,
        ),
        Signal::fixed(Field::Expression(quadratic.into()), target),
        moving(Field::Quadratic, linear),
        moving(Field::Plume(plume), orbit),
    ]
}

/// Point masses past the two obstacles in every field, each at two starts, unperturbed and
/// perturbed: lanes of one batch with different fields.
fn field_controllers() -> Vec<HybridController<PointMassEsc>> {
    let sim = common::rk4(60.0);
    let p = PointMassParams {
        k: 0.05,
        ..Default::default()
    };
    let mut out = Vec::new();
    for signal in fields() {
        for (start, eps) in [([-0.4, 0.45], 0.0), ([-0.45, 0.5], 0.3)] {
            let mut setting = Setting::new(signal.clone(), common::two_obstacles());
            setting.perturbation.epsilon = eps;
            let law = PointMassEsc::new(p, &sim.integrator).unwrap();
            let start = Vec2::new(start[0], start[1]);
            out.push(HybridController::new(law, setting, start, Mode::Below).unwrap());
        }
    }
    out
}

#[test]
fn lockstep_runs_in_every_field_are_the_scalar_runs_to_the_bit() {
    let statuses = check(&field_controllers(), 60.0);
    assert!(!statuses.is_empty());
    let unicycles: Vec<_> = fields()
        .into_iter()
        .map(|signal| {
            let setting = Setting::new(signal, common::two_obstacles());
            let law = unicycle(16.0, 0.1, 8.0);
            HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap()
        })
        .collect();
    check(&unicycles, 60.0);
}

/// The settings of the stochastic dither's runs: past the thesis's two obstacles unperturbed and
/// perturbed at two starts, past an obstacle that crosses the path, into one that the sensing
/// never stores, and with sampled data (lane by lane).
fn stochastic_settings() -> Vec<(Setting, Vec2)> {
    let mut out = Vec::new();
    for (eps, start) in [(0.0, [-0.4, 0.45]), (0.3, [-0.45, 0.5]), (4.0, [-0.5, 0.5])] {
        let mut setting = common::setting(common::two_obstacles());
        setting.perturbation.epsilon = eps;
        out.push((setting, Vec2::new(start[0], start[1])));
    }
    out.push((common::setting(vec![crossing(0.5)]), Vec2::new(-0.5, 0.1)));
    out.push((blind_to(crossing(2.0)), Vec2::new(-0.5, 0.1)));
    let mut sampled = common::setting(common::two_obstacles());
    sampled.sampling = Some(Sampling {
        rate: 200.0,
        j_noise: 0.0,
        range_noise: 0.0,
        seed: 0,
    });
    out.push((sampled, Vec2::new(-0.5, 0.5)));
    out
}

/// Phase noise of size `sigma` drawn from `seed` over 60 s.
fn noise(sigma: f64, seed: u64) -> PhaseNoise {
    PhaseNoise::new(sigma, seed, 60.0, 1e-3).unwrap().unwrap()
}

#[test]
fn lockstep_stochastic_runs_are_the_scalar_runs_to_the_bit() {
    let sim = common::rk4(60.0);
    let p = PointMassParams {
        k: 0.05,
        ..Default::default()
    };
    let mut point_masses = Vec::new();
    let mut unicycles = Vec::new();
    for (k, (setting, start)) in stochastic_settings().into_iter().enumerate() {
        let sigma = [0.5, 2.0][k % 2];
        let law = PointMassEsc::new(p, &sim.integrator).unwrap();
        let law = law.with_phase_noise(noise(sigma, k as u64));
        let c = HybridController::new(law, setting.clone(), start, Mode::Below).unwrap();
        point_masses.push(c);
        let law = unicycle(16.0, 0.1, 8.0).with_phase_noise(noise(sigma, 10 + k as u64));
        unicycles.push(HybridController::new(law, setting, start, Mode::Below).unwrap());
    }
    let sims = sims(point_masses.len(), 60.0);
    let statuses = check_flows(&point_masses, &sims);
    assert!(statuses.len() >= 2, "{statuses:?}");
    let statuses = check_flows(&unicycles, &sims);
    assert!(statuses.len() >= 2, "{statuses:?}");
}
