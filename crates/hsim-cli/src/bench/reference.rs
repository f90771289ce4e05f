//! The hand-fused reference loop the engine is measured against.

use controllers::Dither;
use std::hint::black_box;

/// The hand-fused reference: the point-mass ESC without obstacles (docs/model.md §6.1), RK4 at step h
/// in one plain loop over plain floats, with no traits, observers or logic state, and the same
/// dither table. Returns the final state and the step count.
pub fn reference_point_mass(t_final: f64, steps_per_period: usize) -> ([f64; 4], u64) {
    let (w, wbar, a, k) = (1000.0f64, 1.0f64, 0.01f64, 0.002f64);
    let (tx, ty) = (3.0f64, 0.0f64);
    let h = std::f64::consts::TAU / w / steps_per_period as f64;
    let dither = Dither::new(w, 2 * steps_per_period);
    let f = |t: f64, x: &[f64; 4]| -> [f64; 4] {
        let (s, c) = dither.sin_cos(t);
        let j = (x[0] - tx) * (x[0] - tx) + (x[1] - ty) * (x[1] - ty);
        let g = 2.0 / a * j;
        [
            a * w * c - k * x[2],
            -a * w * s - k * x[3],
            -wbar * (x[2] - g * s),
            -wbar * (x[3] - g * c),
        ]
    };
    let mut x = black_box([-0.5, 0.5 + a, 0.0, 0.0]);
    let n = (t_final / h).ceil() as u64;
    for i in 0..n {
        let t = i as f64 * h;
        let hh = ((i + 1) as f64 * h).min(t_final) - t;
        let half = 0.5 * hh;
        let k1 = f(t, &x);
        let x2 = std::array::from_fn(|m| x[m] + half * k1[m]);
        let k2 = f(t + half, &x2);
        let x3 = std::array::from_fn(|m| x[m] + half * k2[m]);
        let k3 = f(t + half, &x3);
        let x4 = std::array::from_fn(|m| x[m] + hh * k3[m]);
        let k4 = f(t + hh, &x4);
        for m in 0..4 {
            x[m] += hh / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
        }
    }
    (black_box(x), n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_integrates_the_same_equations_as_the_engine() {
        use crate::scenario::Controller;
        use controllers::HybridController;
        let t_final = 20.0;
        let (x, n) = reference_point_mass(t_final, 32);
        let sc = super::super::scenario("pm", super::super::PM_NO_OBSTACLE, t_final / 1500.0, &[])
            .unwrap();
        let Controller::PointMass(law) = &sc.controller else {
            panic!("not a point mass")
        };
        let ctrl = HybridController::new(law.clone(), sc.setting.clone(), sc.start, sc.q0).unwrap();
        let (_, sol) = controllers::run::<4, _, _>(&ctrl, &sc.sim, &sc.outcome, &mut ()).unwrap();
        assert_eq!(sol.steps, n);
        for (i, (e, r)) in sol.x.iter().zip(&x).enumerate() {
            assert!(
                (e - r).abs() <= 1e-9 * (1.0 + r.abs()),
                "component {i}: engine {e} reference {r}"
            );
        }
        // And the run went somewhere: the vehicle moved towards the source.
        assert!(((x[0] - 3.0).powi(2) + x[1].powi(2)).sqrt() < 3.5);
    }
}
