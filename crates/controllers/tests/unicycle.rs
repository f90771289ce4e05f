//! Behaviour of the unicycle hybrid ESC (docs/model.md §6.2) with its defaults.
//! Long simulations: run with `cargo test --release`.

use crate::common;

use controllers::{
    run, HybridController, Mode, Outcome, OutcomeParams, Status, UnicycleEsc, Vec2, DEFAULT_HEADING,
};

fn simulate(obstacles: Vec<controllers::Obstacle>, t_final: f64) -> Outcome {
    let sim = common::rk4(t_final);
    let law = UnicycleEsc::new(Default::default(), DEFAULT_HEADING, &sim.integrator).unwrap();
    let setting = common::setting(obstacles);
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{o:?}");
    o
}

#[test]
fn without_obstacles_reaches_the_source() {
    let o = simulate(vec![], 1500.0);
    assert_eq!(o.status, Status::Converged);
    assert!(
        o.final_distance < 0.05,
        "final distance {}",
        o.final_distance
    );
    assert_eq!(o.jumps.total(), 0);
}

#[test]
fn passes_two_obstacles_without_collision() {
    let o = simulate(common::two_obstacles(), 2500.0);
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(!o.collided && o.min_clearance.unwrap() > 0.0);
    assert!(
        o.final_distance < 0.05,
        "final distance {}",
        o.final_distance
    );
    assert!(o.jumps.d1a >= 1, "{:?}", o.jumps);
}

#[test]
fn the_flow_map_turns_the_heading_the_integrated_state_would_give() {
    use controllers::{FlowLaw, Logic};
    use hybrid_core::State;
    let sim = common::rk4(10.0);
    let law = UnicycleEsc::new(Default::default(), DEFAULT_HEADING, &sim.integrator).unwrap();
    let setting = common::setting(vec![]);
    let logic = Logic::initial(Mode::Below, &setting.sensor);
    let w0 = law.params().omega / law.params().k1;
    let hybrid_core::Integrator::Rk4 { h } = sim.integrator else {
        panic!("rk4")
    };
    // On the RK4 grid (from the table) and off it (computed), at early and late times: the
    // velocity the flow map gives is the one of heading theta0 + w0 t, as x[2] carries it.
    for t in [
        0.0,
        0.5 * h,
        3.0 * h,
        1e5 * h + 0.5 * h,
        1e7 * h,
        0.123456789,
        2499.9,
    ] {
        let theta = DEFAULT_HEADING + w0 * t;
        let x = State::<4>::new(-0.5, 0.5, theta, 1.0);
        let f = law.flow_map(t, &x, &logic, &setting);
        let speed = (f[0] * f[0] + f[1] * f[1]).sqrt();
        let (sh, ch) = theta.sin_cos();
        // Without a perturbation dx/dt = u (cos theta, sin theta): parallel to the heading.
        let cross = f[0] * sh - f[1] * ch;
        assert!(speed > 1e-3, "t = {t}: no speed");
        assert!(
            cross.abs() <= 1e-9 * speed,
            "t = {t}: velocity ({}, {}) not along heading {theta}",
            f[0],
            f[1]
        );
        assert_eq!(f[2], w0);
    }
}
