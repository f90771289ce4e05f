//! Behaviour of the point-mass hybrid ESC with the Table A.1 gains (docs/model.md §6.1).
//! Long simulations (10^7 RK4 steps): run with `cargo test --release`.

use controllers::{
    run, HybridController, Mode, Obstacle, Outcome, OutcomeParams, PointMassEsc, Sensor, Status,
    Vec2,
};

use crate::common;
use common::two_obstacles;

fn controller(obstacles: Vec<Obstacle>, sensor: Sensor) -> HybridController<PointMassEsc> {
    let setting = controllers::Setting {
        sensor,
        ..common::setting(obstacles)
    };
    let law = PointMassEsc::new(Default::default(), &common::rk4(1.0).integrator).unwrap();
    HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap()
}

fn simulate(ctrl: &HybridController<PointMassEsc>, t_final: f64) -> Outcome {
    let sim = common::rk4(t_final);
    let (outcome, _) = run::<4, _, _>(ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{outcome:?}");
    outcome
}

#[test]
fn without_obstacles_reaches_the_source() {
    let o = simulate(&controller(vec![], Sensor::default()), 1500.0);
    assert_eq!(o.status, Status::Converged);
    assert!(
        o.final_distance < 0.02,
        "final distance {}",
        o.final_distance
    );
    assert_eq!(o.jumps.total(), 0);
    assert_eq!(o.min_clearance, None);
}

#[test]
fn passes_two_obstacles_switching_mode() {
    let o = simulate(&controller(two_obstacles(), Sensor::default()), 2500.0);
    assert_eq!(o.status, Status::Converged);
    assert!(!o.collided);
    assert!(o.min_clearance.unwrap() > 0.0);
    assert!(
        o.final_distance < 0.05,
        "final distance {}",
        o.final_distance
    );
    assert!(o.jumps.d2 >= 1, "no mode switch: {:?}", o.jumps);
    assert!(o.jumps.d1a >= 2, "both obstacles detected: {:?}", o.jumps);
    assert!(o.jumps.total() < 50, "jumps {:?}", o.jumps);
}

#[test]
fn release_radius_one_chatters() {
    let o = simulate(
        &controller(
            two_obstacles(),
            Sensor {
                release: 1.0,
                ..Sensor::default()
            },
        ),
        2500.0,
    );
    assert!(!o.collided);
    assert!(o.jumps.d1a > 500 && o.jumps.d3 > 500, "jumps {:?}", o.jumps);
}

#[test]
fn the_library_checks_what_the_command_line_checks() {
    let sensor = Sensor {
        eta: 1.0,
        ..Sensor::default()
    };
    let setting = controllers::Setting {
        sensor,
        ..common::setting(two_obstacles())
    };
    let law = PointMassEsc::new(Default::default(), &common::rk4(1.0).integrator).unwrap();
    let e =
        HybridController::new(law.clone(), setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap_err();
    assert_eq!(e.field, "sensor.eta");
    assert!(e.reason.contains("(0, 1)"), "{e}");
    let mut setting = common::setting(two_obstacles());
    setting.barrier.delta = 0.1;
    let e = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap_err();
    assert_eq!(e.field, "barrier.delta");
}
