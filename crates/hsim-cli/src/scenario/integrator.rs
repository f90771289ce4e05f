//! The `[integrator]` table: method, step and engine settings, checked by the engine's own
//! [`SimConfig::validate`].

use super::file::{IntegratorTable, Method, PriorityRule};
use controllers::ParamError;
use hybrid_core::param::positive;
use hybrid_core::{Dopri5Options, Integrator, Priority, SimConfig};

/// The engine settings for horizon `t_final` and a law with dither frequency `omega` (None for
/// DES). Dithered laws default to RK4 at 32 steps per dither period; DES to dopri5.
pub fn build(
    ig: &IntegratorTable,
    t_final: f64,
    omega: Option<f64>,
) -> Result<SimConfig, ParamError> {
    let key = |e: ParamError| match e.field.as_str() {
        "t_final" => e,
        _ => e.within("integrator"),
    };
    let method = ig.method.unwrap_or(if omega.is_some() {
        Method::Rk4
    } else {
        Method::Dopri5
    });
    let period = omega.map(|w| std::f64::consts::TAU / w);
    let integrator = match method {
        Method::Rk4 => Integrator::Rk4 {
            h: match (ig.step, period) {
                (Some(h), _) => h,
                (None, Some(period)) => {
                    positive("integrator.steps_per_period", ig.steps_per_period)?;
                    period / ig.steps_per_period
                }
                (None, None) => {
                    return Err(ParamError::new(
                        "integrator.step",
                        "rk4 needs a step for a law without dither",
                    ))
                }
            },
        },
        Method::Dopri5 => {
            // A dithered law must not step over its dither: at most 1/8 period by default;
            // without dither 0.01 s, so that logs at 100 samples per second stay smooth.
            let h_max = ig.max_step.unwrap_or(period.map_or(0.01, |p| p / 8.0));
            Integrator::Dopri5(Dopri5Options {
                rtol: ig.rtol,
                atol: ig.atol,
                h_init: h_max.min(1e-3),
                h_max,
                ..Dopri5Options::default()
            })
        }
    };
    let priority = match ig.priority {
        PriorityRule::Jump => Priority::Jump,
        PriorityRule::Flow => Priority::Flow,
        PriorityRule::Random => Priority::Random { seed: ig.seed },
    };
    let sim = SimConfig::new(t_final, integrator)
        .with_priority(priority)
        .with_j_max(ig.j_max)
        .with_max_jumps_per_instant(ig.max_jumps_per_instant)
        .with_event_tolerance(ig.event_tolerance);
    sim.validate().map_err(key)?;
    Ok(sim)
}
