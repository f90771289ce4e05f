//! The stochastic dither (docs/model.md §6.6): a Brownian phase on the dither, seeded.

mod common;

use controllers::{
    run, FlowLaw, HybridController, Mode, Outcome, OutcomeParams, PhaseNoise, PointMassEsc,
    PointMassParams, Status, StochasticPointMassEsc, Vec2,
};

/// The point mass at ten times Table A.1's rate, no obstacle, 200 s, with phase noise sigma.
fn simulate(sigma: f64, seed: u64) -> (Outcome, HybridController<StochasticPointMassEsc>) {
    let sim = common::rk4(200.0);
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let noise = PhaseNoise::new(sigma, seed, 200.0, h).unwrap().unwrap();
    let params = PointMassParams {
        k: 0.02,
        ..Default::default()
    };
    let law = PointMassEsc::new(params, &sim.integrator)
        .unwrap()
        .with_phase_noise(noise);
    let start = Vec2::new(-0.5, 0.5);
    let ctrl = HybridController::new(law, common::setting(vec![]), start, Mode::Below).unwrap();
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    (o, ctrl)
}

#[test]
fn a_stochastic_dither_converges_and_is_reproducible_by_seed() {
    let (a, ctrl) = simulate(300.0, 7);
    assert_eq!(a.status, Status::Converged, "{a:?}");
    let (again, _) = simulate(300.0, 7);
    assert_eq!(a, again);
    let (other, _) = simulate(300.0, 8);
    assert_ne!(a.final_distance, other.final_distance);
    // The vehicle is the state's mean position plus a (sin phi, cos phi): at t = 0 the start
    // plus a (0, 1), as for the sinusoid, and always a from the mean.
    let (x0, _) = ctrl.initial::<4>();
    assert_eq!(ctrl.law.position(0.0, &x0), Vec2::new(-0.5, 0.51));
    let p = ctrl.law.position(1.234, &x0);
    assert!(
        ((p - Vec2::new(-0.5, 0.5)).norm() - 0.01).abs() < 1e-12,
        "{p}"
    );
}

#[test]
fn sigma_zero_is_no_noise_at_all() {
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    assert!(PhaseNoise::new(0.0, 7, 200.0, h).unwrap().is_none());
}
