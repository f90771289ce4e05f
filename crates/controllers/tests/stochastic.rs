//! The stochastic dither (docs/model.md §6.6): a Brownian phase on the dither, seeded.

use crate::common;

use controllers::{
    run, FlowLaw, HybridController, Mode, Outcome, OutcomeParams, PhaseNoise, PointMassEsc,
    PointMassParams, Status, StochasticPointMassEsc, StochasticUnicycleEsc, UnicycleEsc,
    UnicycleParams, Vec2,
};
use hybrid_core::State;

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

const H: f64 = std::f64::consts::TAU / 1000.0 / 32.0;

/// The unicycle at ten times its default descent rate (c_g = 8), from (-0.5, 0.5), heading 0.1.
fn unicycle(t_final: f64) -> UnicycleEsc {
    let params = UnicycleParams {
        c_g: 8.0,
        ..Default::default()
    };
    UnicycleEsc::new(params, 0.1, &common::rk4(t_final).integrator).unwrap()
}

fn stochastic_unicycle(sigma: f64, seed: u64, t_final: f64) -> StochasticUnicycleEsc {
    let noise = PhaseNoise::new(sigma, seed, t_final, H).unwrap().unwrap();
    unicycle(t_final).with_phase_noise(noise)
}

#[test]
fn the_stochastic_unicycle_moves_along_its_heading_and_its_dither_stays_bounded() {
    let law = stochastic_unicycle(300.0, 3, 50.0);
    let noise = PhaseNoise::new(300.0, 3, 50.0, H).unwrap().unwrap();
    let m = State::<3>::new(0.2, -0.1, 0.0);
    let (alpha, beta) = (1.0 + 1.0 / 8.0, 1.0 - 1.0 / 8.0);
    let bound = 0.01 * (1.0 / alpha + 1.0 / beta);
    let mut largest: f64 = 0.0;
    for k in 0..20_000 {
        // Mid-way between the noise's grid points, where the phase's rate is constant.
        let t = (k as f64 * 7.0 + 0.5) * noise.dt();
        let d = 1e-5 * noise.dt();
        let rate = (noise.phase(1000.0, t + d) - noise.phase(1000.0, t - d)) / (2.0 * d);
        let v = (law.position(t + d, &m) - law.position(t - d, &m)) / (2.0 * d);
        let theta = law.heading(t, &m);
        let phi = noise.phase(1000.0, t);
        // The dither's velocity is a phi' cos(phi) along the heading theta0 + phi / k1 (6.14).
        let expected = 0.01 * rate * phi.cos() * Vec2::new(theta.cos(), theta.sin());
        assert!(
            (v - expected).norm() < 1e-5 * (1.0 + expected.norm()),
            "t = {t}: {v} {expected}"
        );
        assert!((theta - (0.1 + phi / 8.0)).abs() < 1e-12);
        largest = largest.max((law.position(t, &m) - Vec2::new(0.2, -0.1)).norm());
    }
    // The displacement is bounded by a (1 / alpha + 1 / beta) however far the phase wanders,
    // and reaches a good part of it.
    assert!(
        largest <= bound && largest > 0.3 * bound,
        "{largest} {bound}"
    );
    assert_eq!(law.position(0.0, &m), Vec2::new(0.2, -0.1));
}

#[test]
fn the_stochastic_unicycle_without_noise_is_the_unicycle() {
    let sim = common::rk4(20.0);
    let start = Vec2::new(-0.5, 0.5);
    let setting = common::setting(vec![]);
    let plain = HybridController::new(unicycle(20.0), setting.clone(), start, Mode::Below).unwrap();
    let (a, sa) = run::<4, _, _>(&plain, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    // A phase noise far below the integrator's error: the mean-position form (6.14) against
    // (6.3) integrated directly, which differ by their RK4 truncation errors (4e-6 m after the
    // vehicle has moved 2 m).
    let law = stochastic_unicycle(1e-12, 1, 20.0);
    let ctrl = HybridController::new(law, setting, start, Mode::Below).unwrap();
    let (b, sb) = run::<3, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    let (xa, xb) = (sa.x, sb.x);
    let pa = plain.law.position(20.0, &xa);
    let pb = ctrl.law.position(20.0, &xb);
    assert!((pa - pb).norm() < 2e-5, "{pa} {pb}");
    assert!((xa[3] - xb[2]).abs() < 2e-5, "{} {}", xa[3], xb[2]);
    assert!((a.final_distance - b.final_distance).abs() < 2e-5);
    assert!((pa - start).norm() > 1.0, "the vehicle moved: {pa}");
}

#[test]
fn the_stochastic_unicycle_converges_and_is_reproducible_by_seed() {
    let sim = common::rk4(200.0);
    let go = |seed| {
        let law = stochastic_unicycle(300.0, seed, 200.0);
        let ctrl = HybridController::new(
            law,
            common::setting(vec![]),
            Vec2::new(-0.5, 0.5),
            Mode::Below,
        )
        .unwrap();
        run::<3, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ())
            .unwrap()
            .0
    };
    let a = go(7);
    assert_eq!(a.status, Status::Converged, "{a:?}");
    assert_eq!(a, go(7));
    assert_ne!(a.final_distance, go(8).final_distance);
}
