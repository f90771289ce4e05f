//! Behaviour of the hybrid DES controller (docs/model.md §6.3) with its defaults.

use crate::common;

use controllers::{
    run, Acceleration, DesLaw, DesParams, FlowLaw, HybridController, JumpKind, Logic, Mode,
    Obstacle, Outcome, OutcomeParams, Status, Vec2,
};
use hybrid_core::{Dopri5Options, Integrator, Recorder, SimConfig};

struct Run<const N: usize> {
    outcome: Outcome,
    ctrl: HybridController<DesLaw<N>>,
    rec: Recorder<N, Logic, JumpKind>,
}

fn simulate<const N: usize>(order: usize, obstacles: Vec<Obstacle>, t_final: f64) -> Run<N> {
    let params = DesParams {
        order,
        ..Default::default()
    };
    simulate_with(params, obstacles, t_final)
}

fn simulate_with<const N: usize>(
    params: DesParams,
    obstacles: Vec<Obstacle>,
    t_final: f64,
) -> Run<N> {
    let order = params.order;
    let setting = common::setting(obstacles);
    let law = DesLaw::<N>::new(params, params.default_grid(), &setting).unwrap();
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let sim = SimConfig::new(
        t_final,
        Integrator::Dopri5(Dopri5Options {
            h_max: 0.05,
            ..Default::default()
        }),
    );
    let mut rec = Recorder::default();
    let (outcome, _) = run::<N, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut rec).unwrap();
    eprintln!("order {order}: {outcome:?}");
    Run { outcome, ctrl, rec }
}

impl<const N: usize> Run<N> {
    fn path(&self) -> Vec<Vec2> {
        self.rec
            .states
            .iter()
            .zip(&self.rec.times)
            .map(|(x, time)| self.ctrl.law.position(time.t, x))
            .collect()
    }
}

#[test]
fn quadratic_weights_converge_and_the_path_does_not_oscillate() {
    let r = simulate::<8>(2, vec![], 60.0);
    assert_eq!(r.outcome.status, Status::Converged);
    assert!(r.outcome.final_distance < 1e-6);
    let w = r.ctrl.law.unscaled_weights(r.rec.states.last().unwrap());
    let truth = [9.0, -6.0, 0.0, 1.0, 0.0, 1.0];
    for (a, b) in w.iter().zip(truth) {
        assert!((a - b).abs() < 1e-3, "weights {w:?}");
    }
    // No dither: y falls monotonically, x turns back at most once (a small overshoot while the
    // weights are still being learned), and the path is close to the straight segment.
    let p = r.path();
    assert!(
        p.windows(2).all(|s| s[1][1] <= s[0][1] + 1e-12),
        "y not monotone"
    );
    let dx: Vec<f64> = p
        .windows(2)
        .map(|s| s[1][0] - s[0][0])
        .filter(|d| d.abs() > 1e-12)
        .collect();
    let reversals = dx
        .windows(2)
        .filter(|d| d[0].signum() != d[1].signum())
        .count();
    assert!(reversals <= 1, "x reverses {reversals} times");
    let overshoot = p.iter().map(|q| q[0]).fold(f64::MIN, f64::max) - 3.0;
    assert!(overshoot < 0.5, "overshoot {overshoot}");
    let length: f64 = p.windows(2).map(|s| (s[1] - s[0]).norm()).sum();
    let straight = (Vec2::new(3.0, 0.0) - Vec2::new(-0.5, 0.5)).norm();
    assert!(
        length < 1.25 * straight,
        "path {length} vs straight {straight}"
    );
}

#[test]
fn quadratic_passes_two_obstacles() {
    let r = simulate::<8>(2, common::two_obstacles(), 120.0);
    assert_eq!(r.outcome.status, Status::Converged, "{:?}", r.outcome);
    assert!(!r.outcome.collided && r.outcome.min_clearance.unwrap() > 0.0);
    assert!(r.outcome.jumps.d1a >= 1);
}

#[test]
fn higher_orders_converge() {
    let o4 = simulate::<17>(4, vec![], 200.0).outcome;
    let o6 = simulate::<30>(6, vec![], 200.0).outcome;
    let o8 = simulate::<47>(8, vec![], 200.0).outcome;
    for o in [o4, o6, o8] {
        assert_eq!(o.status, Status::Converged, "{o:?}");
    }
}

#[test]
fn the_order_picks_the_state_dimension_at_run_time() {
    struct Dimension;
    impl controllers::WithDesLaw for Dimension {
        type Output = (usize, usize);
        fn call<const N: usize>(self, law: DesLaw<N>) -> (usize, usize) {
            (N, law.weights())
        }
    }
    for (order, n) in [(1, 3), (2, 6), (5, 21), (8, 45)] {
        let p = DesParams {
            order,
            ..Default::default()
        };
        let setting = common::setting(vec![]);
        let got = controllers::with_des_law(p, p.default_grid(), &setting, Dimension).unwrap();
        assert_eq!(got, (n + 2, n));
    }
    let p = DesParams {
        order: 9,
        ..Default::default()
    };
    let e = controllers::with_des_law(p, vec![], &common::setting(vec![]), Dimension);
    assert!(e.is_err());
}

#[test]
fn nesterov_momentum_speeds_up_the_flat_order_eight_map() {
    // docs/model.md (6.7), docs/open-questions.md: first arrival 0.64 s against 11.8 s.
    let params = |acceleration| DesParams {
        order: 8,
        acceleration,
        ..DesParams::default()
    };
    let arrival = |o: Outcome| {
        assert_eq!(o.status, Status::Converged, "{o:?}");
        o.first_arrival.expect("arrives")
    };
    let first = arrival(simulate_with::<47>(params(Acceleration::None), vec![], 20.0).outcome);
    let nesterov =
        arrival(simulate_with::<49>(params(Acceleration::Nesterov), vec![], 20.0).outcome);
    assert!(
        nesterov < 2.0 && first > 5.0 * nesterov,
        "{first} vs {nesterov}"
    );
}

#[test]
fn momentum_adds_a_velocity_to_the_state_and_checks_its_gains() {
    let p = DesParams {
        acceleration: Acceleration::HeavyBall,
        ..DesParams::default()
    };
    assert_eq!(p.velocity_states(), 2);
    let bad = DesParams {
        stiffness: 0.0,
        ..p
    };
    assert_eq!(bad.validate().unwrap_err().field, "stiffness");
    let bad = DesParams {
        damping: Some(-1.0),
        ..p
    };
    assert_eq!(bad.validate().unwrap_err().field, "damping");
}

/// The heavy ball (6.7) reduces to the first-order flow (6.4) when it is stiff and damped at
/// c = k_m^2 / kappa: v then relaxes to kappa times the force in kappa / k_m^2 seconds. Quadratic
/// basis, no obstacle, 3 s, against the plain flow.
#[test]
fn a_stiff_heavy_ball_damped_at_k_squared_over_kappa_is_the_first_order_flow() {
    let end = |r: &Run<8>| r.ctrl.law.position(3.0, r.rec.states.last().unwrap());
    let plain = simulate::<8>(2, vec![], 3.0);
    let gap = |stiffness: f64| {
        let p = DesParams {
            order: 2,
            acceleration: Acceleration::HeavyBall,
            stiffness,
            damping: Some(stiffness * stiffness / DesParams::default().kappa),
            ..DesParams::default()
        };
        let r: Run<10> = simulate_with(p, vec![], 3.0);
        (r.ctrl.law.position(3.0, r.rec.states.last().unwrap()) - end(&plain)).norm()
    };
    let (soft, stiff, stiffer) = (gap(5.0), gap(50.0), gap(500.0));
    // The lag kappa / k_m^2 shrinks a hundredfold from one to the next; so does the gap.
    assert!(
        stiffer < 1e-3 && stiffer < stiff && stiff < soft,
        "{soft} {stiff} {stiffer}"
    );
    assert!(soft > 10.0 * stiffer, "{soft} {stiffer}");
}
