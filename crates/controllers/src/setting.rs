//! The shared setting of every controller: the environment (signal, obstacles) and the
//! parameters of sensing, hysteresis, barrier, perturbation, saturation and sampled data, with
//! their validation in one place (docs/model.md §2 to §6.5).
//!
//! [`Setting`] is the data; what it decides lives beside it: the jump logic (flow set, jump
//! sets, jump map and quiet radius of §3-§4) in [`crate::logic`], and what the controller
//! measures (§5, §6.5) in [`crate::measurement`].

use crate::geometry::Vec2;
use crate::{
    Barrier, Hysteresis, Limits, Obstacle, Perturbation, Sampling, Sensor, SensorMode, Signal,
};
use hybrid_core::param::ParamError;

/// How the barrier enters the localization function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Localization {
    /// J_q = J + B(d_q): the wedge distance of mode q, with hysteresis switching (the hybrid
    /// controllers, docs/model.md §4).
    Hybrid,
    /// J_s = J + B(|x - r| - b): a radial barrier around the stored obstacle and no switching
    /// (the smooth baseline of docs/model.md §6.4).
    Smooth,
}

/// Everything the controllers share: the environment and the parameters of sensing, barrier,
/// hysteresis and perturbation. It decides the jumps: its flow and jump sets, jump kind and jump
/// map are in [`crate::logic`] (docs/model.md §3-§4), its measurements in [`crate::measurement`]
/// (§5).
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The signal J and its source.
    pub signal: Signal,
    /// The obstacles (unknown to the controller except through the sensor).
    pub obstacles: Vec<Obstacle>,
    /// Sensor parameters.
    pub sensor: Sensor,
    /// Hysteresis of the mode switch.
    pub hysteresis: Hysteresis,
    /// Barrier and wedge distance.
    pub barrier: Barrier,
    /// Adversarial signal.
    pub perturbation: Perturbation,
    /// Hybrid (wedges and switching) or smooth (radial barrier, no switching).
    pub localization: Localization,
    /// Saturation of the vehicle's commands (none by default; docs/model.md §6.5).
    pub limits: Limits,
    /// Sampled-data control, None (the default) for continuous time (docs/model.md §6.5).
    pub sampling: Option<Sampling>,
}

impl Setting {
    /// The default setting around `signal` and `obstacles`: Table A.1 sensing, barrier and
    /// hysteresis, no perturbation, the hybrid localization.
    pub fn new(signal: Signal, obstacles: Vec<Obstacle>) -> Self {
        Self {
            signal,
            obstacles,
            sensor: Sensor::default(),
            hysteresis: Hysteresis::default(),
            barrier: Barrier::default(),
            perturbation: Perturbation::default(),
            localization: Localization::Hybrid,
            limits: Limits::default(),
            sampling: None,
        }
    }

    /// Every parameter in range, with fields named as in the scenario format (`sensor.eta`,
    /// `obstacles[1].radius`), and delta >= sqrt(2) b for every obstacle, so that each disc lies
    /// inside both wedges (docs/model.md §4).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.signal.validate().map_err(|e| e.within("signal"))?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate()
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        validate_logic(&self.sensor, &self.hysteresis, &self.barrier)?;
        self.perturbation
            .validate()
            .map_err(|e| e.within("perturbation"))?;
        self.limits.validate().map_err(|e| e.within("vehicle"))?;
        if let Some(s) = &self.sampling {
            s.validate().map_err(|e| e.within("sampling"))?;
        }
        self.validate_delta()?;
        self.validate_obstacles()
    }

    /// Every obstacle's centre finite and in the plane of [`crate::MAX_POSITION`] over a run
    /// from 0 to `t_final` ([`Obstacle::validate_until`]), for a valid setting.
    pub fn validate_until(&self, t_final: f64) -> Result<(), ParamError> {
        self.signal
            .validate_until(t_final)
            .map_err(|e| e.within("signal"))?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate_until(t_final)
                .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
        }
        Ok(())
    }

    /// sqrt(2) b_max <= delta < c0 + b_min ([`validate_delta`]).
    fn validate_delta(&self) -> Result<(), ParamError> {
        let radii = self.obstacles.iter().map(|o| o.radius);
        validate_delta(&self.barrier, &self.sensor, radii, Dimension::Plane)
    }

    /// No two obstacles are the same disc (overlapping discs are allowed: docs/scenario-format.md).
    fn validate_obstacles(&self) -> Result<(), ParamError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            if let Some(j) = self.obstacles[..i].iter().position(|p| p == o) {
                return Err(ParamError::new(
                    format!("obstacles[{i}]"),
                    format!("is the same disc as obstacles[{j}]"),
                ));
            }
        }
        Ok(())
    }

    /// Where a run may start: outside every obstacle and farther than c0 from its surface (the
    /// sensor first sees an obstacle from outside, docs/model.md §3); a source outside every
    /// obstacle; and a perturbation expression finite there at t = 0.
    pub fn validate_start(&self, start: &Vec2) -> Result<(), ParamError> {
        hybrid_core::param::finite("vehicle.start", start.as_slice())?;
        self.perturbation
            .validate_at(0.0, start, "vehicle.start")
            .map_err(|e| e.within("perturbation"))?;
        self.signal
            .validate_at(start, "vehicle.start")
            .map_err(|e| e.within("signal"))?;
        let target = self.signal.target_at(0.0);
        for (i, o) in self.obstacles.iter().enumerate() {
            let at = |what: &str, p: &Vec2, margin: f64, key: &str| {
                let cl = o.clearance(0.0, p);
                let c = o.position(0.0);
                let when = if o.moves() { " at t = 0" } else { "" };
                (cl <= margin).then(|| {
                    ParamError::new(
                        key,
                        format!(
                            "{what} obstacles[{i}] (centre [{}, {}]{when}, radius {}): distance \
                             to its surface {cl:.6}",
                            c[0], c[1], o.radius
                        ),
                    )
                })
            };
            let sensed = self.sensor.mode == SensorMode::Range;
            let start_margin = if sensed { self.sensor.c0 } else { 0.0 };
            let inside = "lies inside or on";
            if let Some(e) = at(inside, start, 0.0, "vehicle.start") {
                return Err(e);
            }
            if let Some(e) = at(
                "is within the sensor radius c0 of",
                start,
                start_margin,
                "vehicle.start",
            ) {
                return Err(e);
            }
            if let Some(e) = at(inside, &target, 0.0, "signal.target") {
                return Err(e);
            }
        }
        Ok(())
    }

    /// Whether any obstacle moves (docs/model.md §2.1).
    pub fn obstacles_move(&self) -> bool {
        self.obstacles.iter().any(Obstacle::moves)
    }

    /// Smallest clearance at time t from `x` to any obstacle's surface (infinity without
    /// obstacles).
    #[inline]
    pub fn clearance(&self, t: f64, x: &Vec2) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.clearance(t, x))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The parameters of the jump logic and the barrier, in the plane or in space, each error named
/// under its table (`sensor.eta`).
pub(crate) fn validate_logic(
    sensor: &Sensor,
    hysteresis: &Hysteresis,
    barrier: &Barrier,
) -> Result<(), ParamError> {
    sensor.validate().map_err(|e| e.within("sensor"))?;
    hysteresis.validate().map_err(|e| e.within("hysteresis"))?;
    barrier.validate().map_err(|e| e.within("barrier"))
}

/// Where the obstacles are: the box of §4 around each has a different reach in each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dimension {
    /// Discs: the box's corners are delta from the centre.
    Plane,
    /// Spheres: the box of §10.2, the square times [-delta / sqrt(2), delta / sqrt(2)], has its
    /// corners sqrt(3/2) delta from the centre.
    Space,
}

impl Dimension {
    fn shape(self) -> &'static str {
        match self {
            Dimension::Plane => "disc",
            Dimension::Space => "sphere",
        }
    }

    /// The box's farthest point from the centre, over delta, and its name.
    fn reach(self) -> (f64, &'static str) {
        match self {
            Dimension::Plane => (1.0, ""),
            Dimension::Space => (1.5f64.sqrt(), " over sqrt(3/2)"),
        }
    }
}

/// sqrt(2) b_max <= delta < (c0 + b_min) / reach over the obstacles' `radii` (docs/model.md §4,
/// §10.2): each obstacle lies inside both wedges (or prisms), and the box around it inside its
/// detection circle (or ball), so that the obstacle is stored before the vehicle can enter the
/// box, where both J_q are infinite.
pub(crate) fn validate_delta(
    barrier: &Barrier,
    sensor: &Sensor,
    radii: impl Iterator<Item = f64> + Clone,
    dimension: Dimension,
) -> Result<(), ParamError> {
    let delta = barrier.delta;
    let b_max = radii.clone().fold(0.0, f64::max);
    let b_min = radii.fold(f64::INFINITY, f64::min);
    let low = std::f64::consts::SQRT_2 * b_max;
    let (reach, over) = dimension.reach();
    let high = (sensor.c0 + b_min) / reach;
    let shape = dimension.shape();
    let reason = if delta < low {
        format!(
            "must be >= sqrt(2) times the largest obstacle radius ({low}), so that the {shape} \
             lies inside both wedges (got {delta})"
        )
    } else if sensor.mode == SensorMode::Range && delta >= high {
        format!(
            "must be < c0 + the smallest obstacle radius{over} ({high}), so that an obstacle is \
             detected before the vehicle reaches the box where both J_q are infinite (got \
             {delta})"
        )
    } else {
        return Ok(());
    };
    Err(ParamError::new("barrier.delta", reason))
}
