//! Behaviour of the unicycle hybrid ESC (docs/model.md §6.2) with its defaults.
//! Long simulations: run with `cargo test --release`.

mod common;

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
