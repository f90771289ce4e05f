//! Engine behaviour: the bouncing ball of docs/model.md §1, hybrid-time invariants, the three
//! jump priority rules and every termination cause.

use std::ops::ControlFlow;

use hybrid_core::{
    simulate, simulate_with, Dopri5Options, HybridSystem, HybridTime, Integrator, Priority,
    Recorder, Sets, SimConfig, State, Stepper, Termination,
};

/// Bouncing ball: x1 height, x2 velocity; C = {x1 > 0 or (x1 = 0 and x2 >= 0)},
/// F = (x2, -gamma), D = {x1 <= 0 and x2 < 0}, G = (0, -lambda x2).
struct Ball {
    gamma: f64,
    lambda: f64,
}

impl HybridSystem<2> for Ball {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, _t: f64, x: &State<2>, _d: &()) -> State<2> {
        State::<2>::new(x[1], -self.gamma)
    }
    fn sets(&self, _t: f64, x: &State<2>, _d: &()) -> Sets {
        Sets {
            flow: x[0] > 0.0 || (x[0] == 0.0 && x[1] >= 0.0),
            jump: x[0] <= 0.0 && x[1] < 0.0,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<2>, _d: &()) -> (State<2>, (), ()) {
        (State::<2>::new(0.0, -self.lambda * x[1]), (), ())
    }
}

const BALL: Ball = Ball {
    gamma: 9.81,
    lambda: 0.8,
};

fn ball_impacts_closed_form(n: usize) -> Vec<f64> {
    let (x1, x2) = (15.0f64, 0.0f64);
    let g = BALL.gamma;
    let t1 = (x2 + (x2 * x2 + 2.0 * g * x1).sqrt()) / g;
    // Speed at first impact, then each flight lasts 2 v_k / g with v_k = lambda^k v_1.
    let v1 = (x2 * x2 + 2.0 * g * x1).sqrt();
    let mut times = vec![t1];
    let mut v = v1;
    while times.len() < n {
        v *= BALL.lambda;
        let last = *times.last().unwrap();
        times.push(last + 2.0 * v / g);
    }
    times
}

fn check_hybrid_time_invariants(times: &[HybridTime]) {
    for w in times.windows(2) {
        let (a, b) = (w[0], w[1]);
        assert!(
            b.t >= a.t && b.j >= a.j,
            "hybrid time decreased: {a:?} -> {b:?}"
        );
        let t_adv = b.t > a.t;
        let j_adv = b.j > a.j;
        assert!(
            t_adv != j_adv,
            "exactly one of t, j must advance: {a:?} -> {b:?}"
        );
        if j_adv {
            assert_eq!(b.j, a.j + 1, "a jump advances j by one");
        }
    }
}

#[test]
fn bouncing_ball_impact_times_match_closed_form_with_dopri5() {
    let cfg = SimConfig {
        j_max: 10,
        ..SimConfig::new(
            20.0,
            Integrator::Dopri5(Dopri5Options {
                rtol: 1e-10,
                atol: 1e-12,
                ..Default::default()
            }),
        )
    };
    let mut rec = Recorder::<2, (), ()>::default();
    let sol = simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut rec).unwrap();
    assert_eq!(sol.termination, Termination::JMax);
    let expected = ball_impacts_closed_form(10);
    assert_eq!(rec.jumps.len(), 10);
    for (k, ((ht, _), want)) in rec.jumps.iter().zip(&expected).enumerate() {
        let rel = (ht.t - want).abs() / want;
        assert!(rel < 1e-9, "impact {k}: {} vs {want}, rel {rel:e}", ht.t);
        assert_eq!(ht.j, k as u64);
    }
    check_hybrid_time_invariants(&rec.times);
}

#[test]
fn bouncing_ball_with_rk4_locates_impacts_inside_steps() {
    // h = 0.01 does not divide the impact times: without event location the jumps would land on
    // the grid, up to 0.01 s late.
    let cfg = SimConfig {
        j_max: 5,
        ..SimConfig::new(20.0, Integrator::Rk4 { h: 0.01 })
    };
    let mut rec = Recorder::<2, (), ()>::default();
    simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut rec).unwrap();
    let expected = ball_impacts_closed_form(5);
    for ((ht, _), want) in rec.jumps.iter().zip(&expected) {
        // RK4 is exact on this polynomial flow up to rounding; the bracket is 1e-12 s.
        assert!((ht.t - want).abs() < 1e-9, "{} vs {want}", ht.t);
    }
    check_hybrid_time_invariants(&rec.times);
}

#[test]
fn jump_records_state_before_and_after_at_the_same_time() {
    struct Probe(Vec<(HybridTime, HybridTime, f64, f64)>);
    impl hybrid_core::Observer<2, (), ()> for Probe {
        fn on_step(&mut self, _s: hybrid_core::Sample<'_, 2, ()>) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn on_jump(
            &mut self,
            b: hybrid_core::Sample<'_, 2, ()>,
            a: hybrid_core::Sample<'_, 2, ()>,
            _e: &(),
        ) {
            self.0.push((b.time, a.time, b.x[1], a.x[1]));
        }
    }
    let cfg = SimConfig {
        j_max: 3,
        ..SimConfig::new(20.0, Integrator::Rk4 { h: 0.01 })
    };
    let mut p = Probe(Vec::new());
    simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut p).unwrap();
    assert_eq!(p.0.len(), 3);
    for (k, (b, a, vb, va)) in p.0.iter().enumerate() {
        assert_eq!(b.t, a.t);
        assert_eq!(b.j, k as u64);
        assert_eq!(a.j, k as u64 + 1);
        assert!(*vb < 0.0 && (*va + 0.8 * vb).abs() < 1e-12);
    }
}

/// dx/dt = 1 on C = {x <= 2}; D = {x >= 1}; G(x) = x - 0.5. C and D overlap on [1, 2].
struct Overlap;
impl HybridSystem<1> for Overlap {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, _t: f64, _x: &State<1>, _d: &()) -> State<1> {
        State::<1>::new(1.0)
    }
    fn sets(&self, _t: f64, x: &State<1>, _d: &()) -> Sets {
        Sets {
            flow: x[0] <= 2.0,
            jump: x[0] >= 1.0,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<1>, _d: &()) -> (State<1>, (), ()) {
        (State::<1>::new(x[0] - 0.5), (), ())
    }
}

fn overlap_jump_points(priority: Priority) -> (Vec<f64>, Vec<HybridTime>) {
    struct JumpAt(Vec<f64>);
    impl hybrid_core::Observer<1, (), ()> for JumpAt {
        fn on_step(&mut self, _s: hybrid_core::Sample<'_, 1, ()>) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn on_jump(
            &mut self,
            b: hybrid_core::Sample<'_, 1, ()>,
            _a: hybrid_core::Sample<'_, 1, ()>,
            _e: &(),
        ) {
            self.0.push(b.x[0]);
        }
    }
    let cfg = SimConfig {
        priority,
        ..SimConfig::new(10.0, Integrator::Rk4 { h: 0.01 })
    };
    let mut rec = (JumpAt(Vec::new()), Recorder::<1, (), ()>::default());
    let sol = simulate(&Overlap, State::<1>::new(0.0), (), &cfg, &mut rec).unwrap();
    assert_eq!(sol.termination, Termination::TFinal);
    check_hybrid_time_invariants(&rec.1.times);
    (rec.0 .0, rec.1.times)
}

#[test]
fn jump_priority_jumps_on_entering_d() {
    let (xs, _) = overlap_jump_points(Priority::Jump);
    assert!(xs.len() > 10);
    for x in xs {
        assert!(
            (x - 1.0).abs() < 1e-9,
            "jumped at {x}, expected at the edge of D"
        );
    }
}

#[test]
fn flow_priority_flows_through_the_overlap_and_jumps_when_leaving_c() {
    let (xs, _) = overlap_jump_points(Priority::Flow);
    assert!(xs.len() > 10);
    for x in xs {
        assert!(
            x > 2.0 && x < 2.0 + 1e-9,
            "jumped at {x}, expected just past the edge of C"
        );
    }
}

#[test]
fn random_priority_is_reproducible_and_mixes_both_rules() {
    let (a, ta) = overlap_jump_points(Priority::Random { seed: 42 });
    let (b, tb) = overlap_jump_points(Priority::Random { seed: 42 });
    let (c, _) = overlap_jump_points(Priority::Random { seed: 43 });
    assert_eq!(a, b, "same seed, same jumps");
    assert_eq!(ta, tb, "same seed, same hybrid times");
    assert_ne!(a, c, "another seed, another solution");
    // Some jumps happen at the edge of D, some later inside C ∩ D.
    assert!(a.iter().any(|x| (x - 1.0).abs() < 1e-9));
    assert!(a.iter().any(|x| *x > 1.0 + 1e-3));
}

#[test]
fn terminates_at_t_final() {
    let cfg = SimConfig::new(1.0, Integrator::Rk4 { h: 0.003 });
    let sol = simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::TFinal);
    assert_eq!(sol.time.t, 1.0);
    assert_eq!(sol.time.j, 0);
}

#[test]
fn terminates_at_j_max() {
    let cfg = SimConfig {
        j_max: 2,
        ..SimConfig::new(100.0, Integrator::Rk4 { h: 0.01 })
    };
    let sol = simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::JMax);
    assert_eq!(sol.time.j, 2);
}

/// Flows right at unit speed on C = {x <= 1}, with D empty.
struct Leaves;
impl HybridSystem<1> for Leaves {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, _t: f64, _x: &State<1>, _d: &()) -> State<1> {
        State::<1>::new(1.0)
    }
    fn sets(&self, _t: f64, x: &State<1>, _d: &()) -> Sets {
        Sets {
            flow: x[0] <= 1.0,
            jump: false,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<1>, _d: &()) -> (State<1>, (), ()) {
        (*x, (), ())
    }
}

#[test]
fn terminates_outside_c_and_d_at_the_located_exit() {
    let cfg = SimConfig::new(10.0, Integrator::Rk4 { h: 0.3 });
    let sol = simulate(&Leaves, State::<1>::new(0.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::OutsideSets);
    assert!((sol.time.t - 1.0).abs() < 1e-9, "left C at {}", sol.time.t);
}

/// dx/dt = x^2 from x = 1 blows up at t = 1.
struct BlowUp;
impl HybridSystem<1> for BlowUp {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, _t: f64, x: &State<1>, _d: &()) -> State<1> {
        State::<1>::new(x[0] * x[0])
    }
    fn sets(&self, _t: f64, _x: &State<1>, _d: &()) -> Sets {
        Sets {
            flow: true,
            jump: false,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<1>, _d: &()) -> (State<1>, (), ()) {
        (*x, (), ())
    }
}

#[test]
fn terminates_on_a_non_finite_state() {
    let cfg = SimConfig::new(10.0, Integrator::Rk4 { h: 0.05 });
    let sol = simulate(&BlowUp, State::<1>::new(1.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::NonFinite);
    assert!(sol.time.t > 0.9 && sol.time.t < 2.0, "t = {}", sol.time.t);
}

#[test]
fn adaptive_integrator_reports_step_size_underflow_at_a_blow_up() {
    let cfg = SimConfig::new(10.0, Integrator::Dopri5(Dopri5Options::default()));
    let sol = simulate(&BlowUp, State::<1>::new(1.0), (), &cfg, &mut ()).unwrap();
    assert!(
        matches!(
            sol.termination,
            Termination::StepSizeUnderflow | Termination::NonFinite
        ),
        "{:?}",
        sol.termination
    );
    assert!(sol.time.t < 1.0 + 1e-6);
}

/// D = everything, G = identity: jumps forever at one instant.
struct AlwaysJump;
impl HybridSystem<1> for AlwaysJump {
    type Discrete = u32;
    type Event = ();
    fn flow_map(&self, _t: f64, _x: &State<1>, _d: &u32) -> State<1> {
        State::<1>::new(0.0)
    }
    fn sets(&self, _t: f64, _x: &State<1>, _d: &u32) -> Sets {
        Sets {
            flow: true,
            jump: true,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<1>, d: &u32) -> (State<1>, u32, ()) {
        (*x, d + 1, ())
    }
}

#[test]
fn zeno_guard_ends_endless_jumping_at_one_instant() {
    let cfg = SimConfig {
        max_jumps_per_instant: 50,
        ..SimConfig::new(10.0, Integrator::Rk4 { h: 0.1 })
    };
    let sol = simulate(&AlwaysJump, State::<1>::new(0.0), 0, &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::Zeno);
    assert_eq!(sol.time.j, 50);
    assert_eq!(sol.d, 50);
    assert_eq!(sol.time.t, 0.0);
}

#[test]
fn rk4_returns_to_its_grid_after_a_located_event() {
    // Jumps at t = 1, 1.5, 2, ... fall on the grid of h = 0.03 only sometimes; every step that
    // does not end at a jump must end on the grid t = n h.
    let h = 0.03;
    let cfg = SimConfig::new(5.0, Integrator::Rk4 { h });
    let mut rec = Recorder::<1, (), ()>::default();
    simulate(&Overlap, State::<1>::new(0.0), (), &cfg, &mut rec).unwrap();
    let jump_times: Vec<f64> = rec.jumps.iter().map(|(t, _)| t.t).collect();
    let mut off_grid = 0;
    for w in rec.times.windows(2) {
        let t = w[1].t;
        if w[1].j != w[0].j || jump_times.iter().any(|tj| (tj - t).abs() < 1e-9) || t == 5.0 {
            continue;
        }
        let n = (t / h).round();
        if (t - n * h).abs() > 1e-9 {
            off_grid += 1;
        }
    }
    assert!(jump_times.len() > 5);
    assert_eq!(off_grid, 0, "steps off the grid");
}

#[test]
fn an_observer_can_cancel_a_run() {
    struct StopAt(f64);
    impl hybrid_core::Observer<2, (), ()> for StopAt {
        fn on_step(&mut self, s: hybrid_core::Sample<'_, 2, ()>) -> ControlFlow<()> {
            if s.time.t >= self.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
        fn on_jump(
            &mut self,
            _: hybrid_core::Sample<'_, 2, ()>,
            _: hybrid_core::Sample<'_, 2, ()>,
            _: &(),
        ) {
        }
    }
    let cfg = SimConfig::new(20.0, Integrator::Rk4 { h: 0.01 });
    let sol = simulate(
        &BALL,
        State::<2>::new(15.0, 0.0),
        (),
        &cfg,
        &mut StopAt(0.5),
    )
    .unwrap();
    assert_eq!(sol.termination, Termination::Cancelled);
    assert!(
        (sol.time.t - 0.5).abs() < 0.011,
        "stopped at {}",
        sol.time.t
    );
}

#[test]
fn an_invalid_configuration_is_an_error_not_an_endless_loop() {
    for (cfg, field) in [
        (SimConfig::new(1.0, Integrator::Rk4 { h: 0.0 }), "step"),
        (SimConfig::new(1.0, Integrator::Rk4 { h: f64::NAN }), "step"),
        (
            SimConfig::new(f64::INFINITY, Integrator::Rk4 { h: 0.1 }),
            "t_final",
        ),
        (
            SimConfig::new(1.0, Integrator::Rk4 { h: 0.1 }).with_max_jumps_per_instant(0),
            "max_jumps_per_instant",
        ),
        (
            SimConfig::new(
                1.0,
                Integrator::Dopri5(Dopri5Options {
                    rtol: -1.0,
                    ..Default::default()
                }),
            ),
            "rtol",
        ),
    ] {
        let e = simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut ()).unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
}

#[test]
fn a_user_integrator_drives_the_engine() {
    /// Explicit Euler with a fixed step: a method the crate does not ship.
    struct Euler(f64);
    impl Stepper<2> for Euler {
        fn reset(&mut self, _t: f64) {}
        fn step<S: HybridSystem<2>>(
            &mut self,
            sys: &S,
            t: f64,
            x: &State<2>,
            d: &S::Discrete,
            t_end: f64,
        ) -> Result<(f64, State<2>), hybrid_core::StepError> {
            let h = self.0.min(t_end - t);
            Ok((t + h, x + sys.flow_map(t, x, d) * h))
        }
        fn interpolate<S: HybridSystem<2>>(
            &self,
            sys: &S,
            t: f64,
            x: &State<2>,
            d: &S::Discrete,
            tau: f64,
        ) -> State<2> {
            x + sys.flow_map(t, x, d) * tau
        }
    }
    let cfg = SimConfig::new(1.5, Integrator::Rk4 { h: 1e-4 });
    let mut rec = Recorder::default();
    let sol = simulate_with(
        &BALL,
        Euler(1e-4),
        State::<2>::new(15.0, 0.0),
        (),
        &cfg,
        &mut rec,
    )
    .unwrap();
    assert_eq!(sol.termination, Termination::TFinal);
    // Euler is first order: after 1.5 s of free fall (before the first impact at 1.75 s) the
    // height is within h g t / 2 of the exact one.
    let exact = 15.0 - 0.5 * 9.81 * 1.5f64.powi(2);
    assert!(
        rec.jumps.is_empty() && (sol.x[0] - exact).abs() < 2e-3,
        "{}",
        sol.x[0]
    );
}

#[test]
fn a_run_that_needs_more_steps_than_allowed_ends_with_step_limit() {
    let cfg = SimConfig::new(20.0, Integrator::Rk4 { h: 0.01 }).with_max_steps(50);
    let sol = simulate(&BALL, State::<2>::new(15.0, 0.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::StepLimit);
    assert_eq!(sol.steps, 50);
    assert!((sol.time.t - 0.5).abs() < 1e-9, "{}", sol.time.t);
}

/// dx/dt = cos(omega t): a forcing the adaptive step must resolve, at about 1 / omega seconds.
struct Forced {
    omega: f64,
}

impl HybridSystem<1> for Forced {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, t: f64, _x: &State<1>, _d: &()) -> State<1> {
        State::<1>::new((self.omega * t).cos())
    }
    fn sets(&self, _t: f64, _x: &State<1>, _d: &()) -> Sets {
        Sets::FLOW
    }
    fn jump_map(&self, _t: f64, x: &State<1>, _d: &()) -> (State<1>, (), ()) {
        (*x, (), ())
    }
}

fn adaptive(t_final: f64) -> SimConfig {
    SimConfig::new(
        t_final,
        Integrator::Dopri5(Dopri5Options {
            h_max: 0.01,
            ..Default::default()
        }),
    )
}

#[test]
fn an_adaptive_step_far_below_its_largest_ends_the_run_with_step_collapse() {
    // Steps near 1e-7 s against a largest step of 0.01 s and a floor of 1e-5 s.
    let sys = Forced { omega: 1e7 };
    let cfg = adaptive(10.0).with_max_steps(1_000_000);
    let sol = simulate(&sys, State::<1>::new(0.0), (), &cfg, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::StepCollapse);
    assert_eq!(sol.steps, hybrid_core::STEP_FLOOR_WINDOW);
    // Switched off, the same run goes on to the step limit.
    let off = cfg.with_step_floor(0.0).with_max_steps(150_000);
    let sol = simulate(&sys, State::<1>::new(0.0), (), &off, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::StepLimit);
    // A forcing the largest step resolves ends at t_final, and so does a fixed step.
    let slow = Forced { omega: 1.0 };
    let sol = simulate(&slow, State::<1>::new(0.0), (), &adaptive(2000.0), &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::TFinal);
    assert!(sol.steps > hybrid_core::STEP_FLOOR_WINDOW, "{}", sol.steps);
    let rk4 = SimConfig::new(0.05, Integrator::Rk4 { h: 1e-7 });
    let sol = simulate(&sys, State::<1>::new(0.0), (), &rk4, &mut ()).unwrap();
    assert_eq!(sol.termination, Termination::TFinal);
}

#[test]
fn a_step_floor_out_of_range_is_refused() {
    for floor in [-1.0, 1.0, f64::NAN] {
        let cfg = adaptive(1.0).with_step_floor(floor);
        assert_eq!(cfg.validate().unwrap_err().field, "step_floor", "{floor}");
    }
}

/// dx/dt = sqrt(0.3 - t): finite up to t = 0.3, not a number after.
struct EndsAtAThird;

impl HybridSystem<1> for EndsAtAThird {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, t: f64, _x: &State<1>, _d: &()) -> State<1> {
        State::<1>::new((0.3 - t).sqrt())
    }
    fn sets(&self, _t: f64, _x: &State<1>, _d: &()) -> Sets {
        Sets::FLOW
    }
    fn jump_map(&self, _t: f64, x: &State<1>, _d: &()) -> (State<1>, (), ()) {
        (*x, (), ())
    }
}

#[test]
fn a_flow_map_that_stops_being_finite_ends_both_integrators_with_non_finite() {
    for integrator in [
        Integrator::Rk4 { h: 1e-3 },
        Integrator::Dopri5(Dopri5Options::default()),
    ] {
        let cfg = SimConfig::new(1.0, integrator);
        let sol = simulate(&EndsAtAThird, State::<1>::new(0.0), (), &cfg, &mut ()).unwrap();
        assert_eq!(sol.termination, Termination::NonFinite, "{integrator:?}");
        assert!(
            (sol.time.t - 0.3).abs() < 1e-6,
            "{integrator:?}: {}",
            sol.time.t
        );
    }
}
