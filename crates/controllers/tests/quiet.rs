//! The sets' quiet region (docs/model.md (1.2)): inside it the sets are those at its centre, and
//! runs that use it are the runs that evaluate the sets at every step, to the last bit.

use crate::common;

use controllers::{
    FlowLaw, HybridController, JumpKind, Logic, Mode, Motion, Obstacle, PointMassEsc,
    PointMassParams, SensorMode, UnicycleEsc, UnicycleParams, Vec2,
};
use hybrid_core::{simulate, HybridSystem, Observer, QuietRegion, Sample, Sets, SimConfig, State};
use std::ops::ControlFlow;

fn point_mass(obstacles: Vec<Obstacle>, start: Vec2) -> HybridController<PointMassEsc> {
    let sim = common::rk4(1.0);
    let law = PointMassEsc::new(PointMassParams::default(), &sim.integrator).unwrap();
    HybridController::new(law, common::setting(obstacles), start, Mode::Below).unwrap()
}

/// A deterministic cloud of points in the disc of radius r around c (and on its rim).
fn cloud(c: Vec2, r: f64) -> impl Iterator<Item = Vec2> {
    (0..2000).map(move |k| {
        let angle = k as f64 * 2.399963;
        let rho = r * (((k % 97) as f64 + 0.5) / 97.0).sqrt().min(1.0 - 1e-12);
        c + rho * Vec2::new(angle.cos(), angle.sin())
    })
}

#[test]
fn inside_the_region_the_sets_are_those_at_its_centre() {
    let ctrl = point_mass(common::two_obstacles(), Vec2::new(-0.5, 0.5));
    let logic = Logic::initial(Mode::Below, &ctrl.setting.sensor);
    let mut checked = 0;
    for centre in [
        Vec2::new(-0.5, 0.5),
        Vec2::new(-0.21, 0.43),
        Vec2::new(0.9, 0.3),
        Vec2::new(3.0, 0.0),
    ] {
        let x = State::<4>::new(centre[0], centre[1], 0.3, -0.2);
        let (sets, region) = ctrl.sets_with_region(0.0, &x, &logic);
        let region: QuietRegion<4> = region.expect("no obstacle in range: a region");
        assert_eq!(
            sets,
            Sets {
                flow: true,
                jump: false
            }
        );
        let r = region.radius_sq.sqrt();
        // The region reaches 0.999 of the way to the nearest detection circle.
        let gap = ctrl
            .setting
            .obstacles
            .iter()
            .map(|o| (centre - o.center).norm() - (logic.c + o.radius))
            .fold(f64::INFINITY, f64::min);
        assert!((r - (0.999 * gap - 1e-9)).abs() < 1e-12, "{r} {gap}");
        for p in cloud(centre, r) {
            let y = State::<4>::new(p[0], p[1], -4.0, 7.0);
            assert!(region.contains(&y));
            assert_eq!(ctrl.sets(0.0, &y, &logic), sets, "{p:?} from {centre:?}");
            checked += 1;
        }
        // Just past the nearest circle, the vehicle detects an obstacle: the region stopped short.
        let o = ctrl
            .setting
            .obstacles
            .iter()
            .min_by(|a, b| {
                let ga = (centre - a.center).norm() - a.radius;
                let gb = (centre - b.center).norm() - b.radius;
                ga.total_cmp(&gb)
            })
            .unwrap();
        let towards = (o.center - centre).normalize();
        let past = centre + (gap + 1e-6) * towards;
        let y = State::<4>::new(past[0], past[1], 0.0, 0.0);
        assert!(!region.contains(&y));
        assert!(ctrl.sets(0.0, &y, &logic).jump);
    }
    assert_eq!(checked, 8000);
}

#[test]
fn no_region_where_the_sets_can_change_without_moving() {
    let start = Vec2::new(-0.5, 0.5);
    let x = State::<4>::new(-0.5, 0.5, 0.0, 0.0);
    // An obstacle stored: the hysteresis reads J_q at every point.
    let ctrl = point_mass(common::two_obstacles(), start);
    let mut logic = Logic::initial(Mode::Below, &ctrl.setting.sensor);
    logic.stored = Some(controllers::ObstacleId(0));
    assert_eq!(ctrl.sets_with_region(0.0, &x, &logic).1, None);
    // An obstacle in range: a jump is due.
    let near = point_mass(
        vec![Obstacle::fixed(Vec2::new(-0.5, 0.62), 0.1)],
        Vec2::new(-0.5, 0.0),
    );
    let logic = Logic::initial(Mode::Below, &near.setting.sensor);
    let (sets, region) = near.sets_with_region(0.0, &x, &logic);
    assert!(sets.jump && region.is_none());
    // A moving obstacle, and known sensing.
    let mut moving = Obstacle::fixed(Vec2::new(1.0, 0.5), 0.1);
    moving.motion = Motion::Linear {
        velocity: Vec2::new(-0.1, 0.0),
        at: 0.0,
    };
    let ctrl = point_mass(vec![moving], start);
    let logic = Logic::initial(Mode::Below, &ctrl.setting.sensor);
    assert_eq!(ctrl.sets_with_region(0.0, &x, &logic).1, None);
    let mut known = point_mass(common::two_obstacles(), start);
    known.setting.sensor.mode = SensorMode::Known;
    let logic = Logic::initial(Mode::Below, &known.setting.sensor);
    assert_eq!(known.sets_with_region(0.0, &x, &logic).1, None);
}

/// A system that hides its region: the engine evaluates its sets at every step.
struct EverySet<'a, S>(&'a S);

impl<const N: usize, S: HybridSystem<N>> HybridSystem<N> for EverySet<'_, S> {
    type Discrete = S::Discrete;
    type Event = S::Event;
    fn flow_map(&self, t: f64, x: &State<N>, d: &S::Discrete) -> State<N> {
        self.0.flow_map(t, x, d)
    }
    fn sets(&self, t: f64, x: &State<N>, d: &S::Discrete) -> Sets {
        self.0.sets(t, x, d)
    }
    fn jump_map(&self, t: f64, x: &State<N>, d: &S::Discrete) -> (State<N>, S::Discrete, S::Event) {
        self.0.jump_map(t, x, d)
    }
}

/// Every jump and every 50th step.
#[derive(Default, PartialEq, Debug)]
struct Trace {
    jumps: Vec<(f64, u64, JumpKind)>,
    steps: Vec<(f64, Vec<f64>)>,
    n: u64,
}

impl<const N: usize> Observer<N, Logic, JumpKind> for Trace {
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        if self.n.is_multiple_of(50) {
            self.steps.push((s.time.t, s.x.iter().copied().collect()));
        }
        self.n += 1;
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.jumps.push((b.time.t, b.time.j, *e));
    }
}

/// The run of `law` from (-0.5, 0.5) past the two obstacles of the thesis, with quiet regions
/// and with them hidden from the engine: the same, jump for jump and state for state.
fn same_with_and_without<const N: usize, L: FlowLaw<N>>(law: L, sim: &SimConfig) {
    let setting = common::setting(common::two_obstacles());
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let (x0, d0) = ctrl.initial::<N>();
    let (mut a, mut b) = (Trace::default(), Trace::default());
    let with = simulate(&ctrl, x0, d0, sim, &mut a).unwrap();
    let without = simulate(&EverySet(&ctrl), x0, d0, sim, &mut b).unwrap();
    assert_eq!(
        (with.time, with.x, with.steps),
        (without.time, without.x, without.steps)
    );
    assert_eq!(with.termination, without.termination);
    assert!(a.jumps.len() >= 3, "the runs pass obstacles: {:?}", a.jumps);
    assert_eq!(a, b);
}

#[test]
fn runs_with_the_region_are_the_runs_without_it_to_the_bit() {
    let sim = common::rk4(40.0);
    // Ten times Table A.1's descent (k) and the unicycle's gradient gain (c_g).
    let p = PointMassParams {
        k: 0.02,
        ..Default::default()
    };
    same_with_and_without(PointMassEsc::new(p, &sim.integrator).unwrap(), &sim);
    let u = UnicycleParams {
        c_g: 8.0,
        ..Default::default()
    };
    same_with_and_without(UnicycleEsc::new(u, 0.1, &sim.integrator).unwrap(), &sim);
}
