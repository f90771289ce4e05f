//! The bouncing ball of docs/model.md §1 written against hybrid-core's public API: flows under
//! gravity, jumps at the floor. Prints the first impacts against the closed form.
//!
//! `cargo run --release -p hybrid-core --example bouncing_ball`

use hybrid_core::{simulate, HybridSystem, Integrator, Recorder, Sets, SimConfig, State};

/// Height x1 and velocity x2; C = {x1 >= 0}, D = {x1 <= 0, x2 < 0}, G(x) = (0, -lambda x2).
struct Ball {
    gravity: f64,
    restitution: f64,
}

impl HybridSystem<2> for Ball {
    type Discrete = ();
    type Event = ();
    fn flow_map(&self, _t: f64, x: &State<2>, _d: &()) -> State<2> {
        State::<2>::new(x[1], -self.gravity)
    }
    fn sets(&self, _t: f64, x: &State<2>, _d: &()) -> Sets {
        Sets {
            flow: x[0] >= 0.0,
            jump: x[0] <= 0.0 && x[1] < 0.0,
        }
    }
    fn jump_map(&self, _t: f64, x: &State<2>, _d: &()) -> (State<2>, (), ()) {
        (State::<2>::new(0.0, -self.restitution * x[1]), (), ())
    }
}

fn main() -> Result<(), hybrid_core::ParamError> {
    let ball = Ball {
        gravity: 9.81,
        restitution: 0.8,
    };
    let cfg = SimConfig::new(10.0, Integrator::Rk4 { h: 1e-3 }).with_j_max(6);
    let mut rec = Recorder::default();
    let sol = simulate(&ball, State::<2>::new(15.0, 0.0), (), &cfg, &mut rec)?;
    let v1 = (2.0 * ball.gravity * 15.0f64).sqrt();
    let mut exact = v1 / ball.gravity;
    let mut v = v1;
    for (k, (time, _)) in rec.jumps.iter().enumerate() {
        println!("impact {k}: t = {:.9} s (closed form {exact:.9} s)", time.t);
        v *= ball.restitution;
        exact += 2.0 * v / ball.gravity;
    }
    println!(
        "ended by {} at t = {:.3} s after {} steps",
        sol.termination.as_str(),
        sol.time.t,
        sol.steps
    );
    Ok(())
}
