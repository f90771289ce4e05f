//! Runs in lockstep (docs/model.md §1.4) are the scalar engine's runs, to the last bit: the same
//! status, the same jumps at the same instants, the same final state, whatever the lanes a run
//! shared its batch with.

mod common;

use controllers::{
    run, run_lockstep, HybridController, JumpKind, LockstepRun, Logic, Mode, Motion, Obstacle,
    OutcomeObserver, OutcomeParams, Perturbation, PointMassEsc, PointMassParams, Status, Vec2,
};
use hybrid_core::{Observer, Sample, SimConfig, State};
use std::collections::BTreeSet;
use std::ops::ControlFlow;

/// Every jump (t, j, kind) and every hundredth accepted step (t, x) of a run.
#[derive(Default, Debug, PartialEq)]
struct Trace {
    jumps: Vec<(f64, u64, JumpKind)>,
    steps: Vec<(f64, State<4>)>,
    n: u64,
}

impl Observer<4, Logic, JumpKind> for Trace {
    fn on_step(&mut self, s: Sample<'_, 4, Logic>) -> ControlFlow<()> {
        if self.n.is_multiple_of(100) {
            self.steps.push((s.time.t, *s.x));
        }
        self.n += 1;
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 4, Logic>, _a: Sample<'_, 4, Logic>, e: &JumpKind) {
        self.jumps.push((b.time.t, b.time.j, *e));
    }
}

/// An obstacle crossing the straight path at x = 1 downwards at `speed`, on it at t = 6 s.
fn crossing(speed: f64) -> Obstacle {
    Obstacle {
        center: Vec2::new(1.0, 0.054),
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -speed),
            at: 6.0,
        },
    }
}

/// Known sensing that keeps the first obstacle it stored (a margin larger than the scene), with
/// a standing obstacle nearest at the start and a second one that crosses the path at `speed`:
/// the crossing obstacle is never stored, so no barrier keeps the vehicle out of it.
fn blind_to(speed: f64) -> controllers::Setting {
    let mut setting = common::setting(vec![
        Obstacle::fixed(Vec2::new(-0.5, 0.35), 0.1),
        crossing(speed),
    ]);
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
        out.push(HybridController::new(law(), blind_to(speed), start, Mode::Below).unwrap());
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
fn check_lanes<const L: usize, R: hybrid_core::Real>(
    ctrls: &[HybridController<PointMassEsc>],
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
    run_lockstep::<4, L, R, _, _, _>(runs, |i, r| lockstep[i] = Some(r.unwrap()));
    let mut statuses = BTreeSet::new();
    for (i, (ctrl, sim)) in ctrls.iter().zip(sims).enumerate() {
        let mut trace = Trace::default();
        let (outcome, sol) = run::<4, _, _>(ctrl, sim, &params, &mut trace).unwrap();
        // The single run (the kernel on one f64) is the engine's RK4 through the flow map.
        let (x0, d0) = ctrl.initial::<4>();
        let mut plain = (
            OutcomeObserver::new(ctrl, sim.t_final, params),
            Trace::default(),
        );
        let psol = hybrid_core::simulate(ctrl, x0, d0, sim, &mut plain).unwrap();
        assert_eq!(plain.0.finish(&psol), outcome, "run {i}, plain engine");
        assert_eq!(
            (psol.time, psol.x, psol.steps),
            (sol.time, sol.x, sol.steps)
        );
        assert_eq!(plain.1, trace, "run {i}, plain engine");
        let (lo, lsol, ltrace) = lockstep[i].take().expect("every run ends");
        assert_eq!(lo, outcome, "run {i}, {L} lanes");
        assert_eq!(
            (lsol.time, lsol.x, lsol.steps),
            (sol.time, sol.x, sol.steps)
        );
        assert_eq!(ltrace, trace, "run {i}, {L} lanes");
        statuses.insert(format!("{:?}", outcome.status));
    }
    statuses
}

/// With no observer of their own, runs leave the steps of their quiet stretches unseen where the
/// outcome can do without them ([`hybrid_core::Observer::quiet`]): single runs, and runs in
/// lockstep, give the outcome that the plain engine gives seeing every step.
fn check_unseen<const L: usize, R: hybrid_core::Real>(
    ctrls: &[HybridController<PointMassEsc>],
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
        assert_eq!(
            (sol.time, sol.x, sol.steps),
            (psol.time, psol.x, psol.steps)
        );
        let (lo, lsol, lseen) = lockstep[i].take().expect("every run ends");
        assert_eq!(lo, outcome, "run {i}, {L} lanes");
        assert_eq!((lsol.time, lsol.x), (sol.time, sol.x));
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

#[test]
fn lockstep_runs_are_the_scalar_runs_to_the_bit() {
    let ctrls = controllers();
    // The Zeno guard at one jump per instant ends the runs whose first detection is followed
    // by a switch at the same instant; the others run to t_final.
    let sims: Vec<SimConfig> = (0..ctrls.len())
        .map(|i| {
            let sim = common::rk4(60.0);
            match i % 2 {
                0 => sim.with_max_jumps_per_instant(1),
                _ => sim,
            }
        })
        .collect();
    let statuses = check_lanes::<4, hybrid_core::F64x4>(&ctrls, &sims);
    assert_eq!(check_lanes::<1, f64>(&ctrls, &sims), statuses);
    check_unseen::<4, hybrid_core::F64x4>(&ctrls, &sims);
    // The batch saw runs that converge, that do not, that the Zeno guard stops, that diverge
    // (the crossing obstacle's box closing over the vehicle) and that collide (with the
    // obstacle the sensing does not store).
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
