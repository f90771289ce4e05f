//! Shared fixtures of the behaviour tests.
#![allow(dead_code)]

use controllers::{
    Barrier, Hysteresis, Localization, Obstacle, Perturbation, Sensor, Setting, Signal, Vec2,
};

/// The two obstacles of MODEL.md section 2: (0, 3/7) and (1.75, 5/28).
pub fn two_obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle {
            center: Vec2::new(0.0, 3.0 / 7.0),
            radius: 0.1,
        },
        Obstacle {
            center: Vec2::new(1.75, 5.0 / 28.0),
            radius: 0.1,
        },
    ]
}

/// Quadratic signal with source (3, 0), default sensing, barrier, hysteresis.
pub fn setting(obstacles: Vec<Obstacle>) -> Setting {
    Setting {
        signal: Signal::Quadratic {
            target: Vec2::new(3.0, 0.0),
        },
        obstacles,
        sensor: Sensor::default(),
        hysteresis: Hysteresis::default(),
        barrier: Barrier::default(),
        perturbation: Perturbation::default(),
        localization: Localization::Hybrid,
    }
}
