//! The reference loop the engine is measured against: the fastest honest loop of the same
//! equations.

use std::hint::black_box;

/// How many steps the dither's rotation runs before one sin/cos anchors it again.
const ANCHOR: u64 = 1024;

/// (sin, cos) rotated by the angle whose (sin, cos) is `by`.
#[inline(always)]
fn rotate((s, c): (f64, f64), by: (f64, f64)) -> (f64, f64) {
    (s * by.1 + c * by.0, c * by.1 - s * by.0)
}

/// The reference: the point-mass ESC without obstacles (docs/model.md §6.1), RK4 at step h in one
/// plain loop over plain floats, with no traits, observers or logic state. The dither's sin and
/// cos at the stages t, t + h/2, t + h are carried from step to step as an exact rotation by the
/// angle w h / 2, anchored again with one sin/cos every 1024 steps (and at a shortened last
/// step). Returns the final state and the step count.
pub fn reference_point_mass(t_final: f64, steps_per_period: usize) -> ([f64; 4], u64) {
    let (w, wbar, a, k) = (1000.0f64, 1.0f64, 0.01f64, 0.002f64);
    let (tx, ty) = (3.0f64, 0.0f64);
    let h = std::f64::consts::TAU / w / steps_per_period as f64;
    let f = |(s, c): (f64, f64), x: &[f64; 4]| -> [f64; 4] {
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
    let half_turn = (0.5 * w * h).sin_cos();
    let mut at_t = (0.0f64, 1.0f64);
    for i in 0..n {
        let t = i as f64 * h;
        let hh = ((i + 1) as f64 * h).min(t_final) - t;
        let half = 0.5 * hh;
        let full_step = hh == h;
        if i % ANCHOR == 0 || !full_step {
            at_t = (w * t).sin_cos();
        }
        let (at_half, at_end) = if full_step {
            let m = rotate(at_t, half_turn);
            (m, rotate(m, half_turn))
        } else {
            ((w * (t + half)).sin_cos(), (w * (t + hh)).sin_cos())
        };
        let k1 = f(at_t, &x);
        let x2 = std::array::from_fn(|m| x[m] + half * k1[m]);
        let k2 = f(at_half, &x2);
        let x3 = std::array::from_fn(|m| x[m] + half * k2[m]);
        let k3 = f(at_half, &x3);
        let x4 = std::array::from_fn(|m| x[m] + hh * k3[m]);
        let k4 = f(at_end, &x4);
        for m in 0..4 {
            x[m] += hh / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
        }
        at_t = at_end;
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
