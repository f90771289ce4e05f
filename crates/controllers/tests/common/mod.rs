//! Shared fixtures of the behaviour tests.
#![allow(dead_code)]

use controllers::{Obstacle, Setting, Signal, Vec2};
use hybrid_core::{Integrator, SimConfig};

/// The two obstacles of docs/model.md §2: (0, 3/7) and (1.75, 5/28).
pub fn two_obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle::fixed(Vec2::new(0.0, 3.0 / 7.0), 0.1),
        Obstacle::fixed(Vec2::new(1.75, 5.0 / 28.0), 0.1),
    ]
}

/// Quadratic signal with source (3, 0), default sensing, barrier, hysteresis.
pub fn setting(obstacles: Vec<Obstacle>) -> Setting {
    Setting::new(Signal::default(), obstacles)
}

/// RK4 at 32 steps per period of a 1000 rad/s dither, to `t_final`.
pub fn rk4(t_final: f64) -> SimConfig {
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    SimConfig::new(t_final, Integrator::Rk4 { h })
}

pub mod space;
