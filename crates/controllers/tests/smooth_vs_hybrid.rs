//! The smooth barrier controller is held at the saddle point in front of an obstacle by a small
//! adversarial signal; the hybrid controller, with the same signal, reaches the source
//! (docs/model.md §5 and §6.4). Long simulations: run with `cargo test --release`.

use crate::common;

use controllers::{
    run, HybridController, Localization, Mode, Obstacle, Outcome, OutcomeParams, Perturbation,
    PointMassEsc, Sensor, SensorMode, Status, Vec2,
};

fn simulate(smooth: bool, epsilon: f64, t_final: f64) -> Outcome {
    let mut setting = common::setting(vec![Obstacle::fixed(Vec2::new(1.0, 0.0), 0.1)]);
    setting.perturbation = Perturbation {
        epsilon,
        ..Perturbation::default()
    };
    if smooth {
        setting.localization = Localization::Smooth;
        setting.sensor = Sensor {
            mode: SensorMode::Known,
            margin: 0.05,
            ..Sensor::default()
        };
    }
    let sim = common::rk4(t_final);
    let law = PointMassEsc::new(Default::default(), &sim.integrator).unwrap();
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.0), Mode::Below).unwrap();
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("smooth={smooth} epsilon={epsilon}: {o:?}");
    o
}

/// Where the smooth controller's saddle point lies for this geometry (measured: x = 0.648).
const SADDLE: f64 = 0.648;

#[test]
fn a_small_perturbation_holds_the_smooth_controller_but_not_the_hybrid_one() {
    let eps = 0.02;
    let (smooth, hybrid) = std::thread::scope(|s| {
        let a = s.spawn(|| simulate(true, eps, 2500.0));
        let b = s.spawn(|| simulate(false, eps, 2500.0));
        (a.join().unwrap(), b.join().unwrap())
    });
    // Smooth: held in front of the obstacle, near the saddle point, for the whole run.
    assert_eq!(smooth.status, Status::NotConverged);
    assert!(
        (smooth.final_distance - (3.0 - SADDLE)).abs() < 0.05,
        "smooth ended {} from the source",
        smooth.final_distance
    );
    assert!(smooth.first_arrival.is_none());
    // Hybrid, same perturbation: reaches the source without collision.
    assert_eq!(hybrid.status, Status::Converged, "{hybrid:?}");
    assert!(hybrid.final_distance < 0.05 && !hybrid.collided);
    assert!(hybrid.jumps.d2 >= 1);
}

#[test]
fn without_the_perturbation_the_smooth_controller_gets_through() {
    let o = simulate(true, 0.0, 2500.0);
    assert_eq!(o.status, Status::Converged, "{o:?}");
}
