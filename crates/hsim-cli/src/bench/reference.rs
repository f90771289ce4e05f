//! The reference loop the engine is measured against: the fastest honest loop of the same
//! equations, one path for every step.

use std::hint::black_box;

/// How many steps the dither's rotation runs before one sin/cos anchors it again.
const ANCHOR: u64 = 1024;

/// (sin, cos) rotated by the angle whose (sin, cos) is `by`.
#[inline(always)]
fn rotate((s, c): (f64, f64), by: (f64, f64)) -> (f64, f64) {
    (s * by.1 + c * by.0, c * by.1 - s * by.0)
}

/// What the reference loop computed.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    /// The final state (x1, x2, and the filter's two states).
    pub x: [f64; 4],
    /// RK4 steps taken.
    pub steps: u64,
    /// sin/cos evaluations of the dither: one per 1024 steps and three for the last step.
    pub sin_cos: u64,
}

/// The point mass's parameters of scenarios/pm_no_obstacle.toml: w, wbar, a, k and the source.
const W: f64 = 1000.0;
const WBAR: f64 = 1.0;
const A: f64 = 0.01;
const K: f64 = 0.002;
const SOURCE: (f64, f64) = (3.0, 0.0);

/// The flow (6.1)-(6.2) of docs/model.md with J = |x - x*|^2 and no obstacle, at the dither's
/// (sin wt, cos wt).
#[inline(always)]
fn flow((s, c): (f64, f64), x: &[f64; 4]) -> [f64; 4] {
    let j = (x[0] - SOURCE.0) * (x[0] - SOURCE.0) + (x[1] - SOURCE.1) * (x[1] - SOURCE.1);
    let g = 2.0 / A * j;
    [
        A * W * c - K * x[2],
        -A * W * s - K * x[3],
        -WBAR * (x[2] - g * s),
        -WBAR * (x[3] - g * c),
    ]
}

/// One RK4 step of size `h` from `x`, the dither at the step's start, middle and end given.
#[inline(always)]
fn rk4(x: &mut [f64; 4], h: f64, at_t: (f64, f64), at_half: (f64, f64), at_end: (f64, f64)) {
    let half = 0.5 * h;
    let k1 = flow(at_t, x);
    let x2 = std::array::from_fn(|m| x[m] + half * k1[m]);
    let k2 = flow(at_half, &x2);
    let x3 = std::array::from_fn(|m| x[m] + half * k2[m]);
    let k3 = flow(at_half, &x3);
    let x4 = std::array::from_fn(|m| x[m] + h * k3[m]);
    let k4 = flow(at_end, &x4);
    for m in 0..4 {
        x[m] += h / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
    }
}

/// The reference: the point-mass ESC without obstacles (docs/model.md §6.1), RK4 at step h in one
/// plain loop over plain floats, with no traits, observers or logic state. Every step of the
/// loop takes the same path: the dither's sin and cos at the stages t, t + h/2, t + h are carried
/// from stage to stage by an exact rotation by the angle w h / 2, anchored again with one sin/cos
/// of the grid time i h every 1024 steps (a time summed step by step, t += h, drifts: at 20 s its
/// phase is off by about 1e-7 rad, which moves the filter's states by 1e-8). No float comparison
/// decides the path. The last step, which ends at `t_final` and may be shorter, is taken after
/// the loop with its own sin/cos. The steps are the engine's: a grid point closer to `t_final`
/// than 1e-9 h is not stopped at.
pub fn reference_point_mass(t_final: f64, steps_per_period: usize) -> Reference {
    let h = std::f64::consts::TAU / W / steps_per_period as f64;
    let mut x = black_box([-0.5, 0.5 + A, 0.0, 0.0]);
    let n = ((t_final - 1e-9 * h) / h).ceil().max(1.0) as u64;
    let half_turn = (0.5 * W * h).sin_cos();
    let (mut at_t, mut anchors) = ((0.0f64, 1.0f64), 0u64);
    for i in 0..n - 1 {
        if i % ANCHOR == 0 {
            at_t = (W * (i as f64 * h)).sin_cos();
            anchors += 1;
        }
        let at_half = rotate(at_t, half_turn);
        let at_end = rotate(at_half, half_turn);
        rk4(&mut x, h, at_t, at_half, at_end);
        at_t = at_end;
    }
    let t = (n - 1) as f64 * h;
    let last = t_final - t;
    let at = |t: f64| (W * t).sin_cos();
    rk4(&mut x, last, at(t), at(t + 0.5 * last), at(t_final));
    Reference {
        x: black_box(x),
        steps: n,
        sin_cos: anchors + 3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_integrates_the_same_equations_as_the_engine() {
        use crate::scenario::Controller;
        use controllers::HybridController;
        let t_final = 20.0;
        let Reference { x, steps: n, .. } = reference_point_mass(t_final, 32);
        let sc = super::super::scenario("pm", super::super::PM_NO_OBSTACLE, t_final / 1500.0, &[])
            .unwrap();
        let Controller::PointMass(law) = &sc.plane().unwrap().controller else {
            panic!("not a point mass")
        };
        let ctrl = HybridController::new(
            law.clone(),
            sc.plane().unwrap().setting.clone(),
            sc.plane().unwrap().start,
            sc.plane().unwrap().q0,
        )
        .unwrap();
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
