//! The `[integrator]` table: method, step and engine settings, checked by the engine's own
//! [`SimConfig::validate`].

use super::file::{IntegratorTable, Method, PriorityRule};
use controllers::ParamError;
use hybrid_core::param::positive;
use hybrid_core::{Dopri5Options, Integrator, Priority, SimConfig, DEFAULT_STEP_FLOOR};

/// The engine settings for horizon `t_final` and a law with dither frequency `omega` (None for
/// DES). Dithered laws default to RK4 at 32 steps per dither period; DES to dopri5. The work
/// the run plans is checked by the caller, which knows the samples ([`controllers::Work`]).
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
        .with_event_tolerance(ig.event_tolerance)
        .with_max_steps(ig.max_steps)
        .with_step_floor(ig.step_floor.unwrap_or(DEFAULT_STEP_FLOOR));
    sim.validate().map_err(key)?;
    let step_key = match ig.step {
        Some(_) => "integrator.step",
        None => "integrator.steps_per_period",
    };
    check_step(&sim, period, step_key)?;
    Ok(sim)
}

/// Fewest RK4 steps per dither period: below this the dither is not resolved at all.
pub const MIN_STEPS_PER_PERIOD: f64 = 4.0;

/// An RK4 step that makes the integration meaningless is an error: longer than the horizon,
/// or resolving the dither with fewer than [`MIN_STEPS_PER_PERIOD`] steps.
fn check_step(sim: &SimConfig, period: Option<f64>, step_key: &str) -> Result<(), ParamError> {
    let Integrator::Rk4 { h } = sim.integrator else {
        return Ok(());
    };
    if h > sim.t_final {
        let m = format!(
            "{h} s is longer than the horizon t_final = {} s",
            sim.t_final
        );
        return Err(ParamError::new("integrator.step", m));
    }
    if let Some(p) = period {
        if p / h < MIN_STEPS_PER_PERIOD {
            let m = format!(
                "{h} s gives {:.3} steps per dither period (2 pi / omega = {p} s); at least \
                 {MIN_STEPS_PER_PERIOD} are needed (32 is the default)",
                p / h
            );
            return Err(ParamError::new(step_key, m));
        }
    }
    Ok(())
}
