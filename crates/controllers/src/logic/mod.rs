//! The jump logic of docs/model.md §3 to §4: the logic state (q, p, r, c) and its parameters
//! (this file), the detection set (3.1), the sensing jumps D1a, D1b, D3 and their update (3.2)-(3.5)
//! ([`sensing`]), and the flow set C, the jump set D with D2 ((4.4)-(4.6)), the jump map and the
//! quiet radius of (1.2) on the shared [`crate::Setting`] ([`sets`]).

mod sensing;
mod sets;

pub use sensing::Detection;
pub(crate) use sensing::{nearest, sensing_jump, sensing_update};

use crate::environment::Body;
use crate::Held;
use hybrid_core::param::{at_least, non_negative, open_interval, positive, ParamError};

/// How obstacles become known to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum SensorMode {
    /// A sensor disc of radius c around the vehicle (the thesis).
    #[default]
    Range,
    /// Every obstacle is known from t = 0 (the setting of Poveda et al., ACC 2018): the stored
    /// obstacle is always the nearest one by distance to its surface, changed by a D1a jump when
    /// another becomes nearer by more than [`Sensor::margin`]. No D1b or D3 jumps.
    Known,
}

/// The sensor: initial radius c0, shrink factor eta and release factor (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Sensor {
    /// Sensing variant.
    pub mode: SensorMode,
    /// Initial (and restored) sensor radius c0 > 0.
    pub c0: f64,
    /// Shrink factor eta in (0, 1) applied when two obstacles are in range (D1b).
    pub eta: f64,
    /// The stored obstacle is forgotten (D3) once nothing is within `release * c0`; 1 is the
    /// thesis literally (and chatters), the default 2 does not.
    pub release: f64,
    /// With [`SensorMode::Known`]: hysteresis margin (m) of the change of stored obstacle.
    pub margin: f64,
}

impl Default for Sensor {
    fn default() -> Self {
        Self {
            mode: SensorMode::Range,
            c0: 0.1,
            eta: 0.9,
            release: 2.0,
            margin: 0.05,
        }
    }
}

impl Sensor {
    /// c0 > 0, eta in (0, 1), release >= 1, margin >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("c0", self.c0)?;
        open_interval("eta", self.eta, 0.0, 1.0)?;
        at_least("release", self.release, 1.0)?;
        non_negative("margin", self.margin)
    }
}

/// Hysteresis of the mode switch (docs/model.md §4, (4.4)): flow in mode q while
/// J_q <= mu J_{3-q}, jump (D2) when J_q >= (mu - lambda) J_{3-q}.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Hysteresis {
    /// mu > 1.
    pub mu: f64,
    /// lambda > 0 with mu - lambda > 1.
    pub lambda: f64,
    /// Absolute margin beta >= 0 added to both thresholds (docs/model.md §4, (4.6)): a switch
    /// needs J_q >= (mu - lambda) J_{3-q} + beta. 0 (the default) is the thesis's rule.
    pub band: f64,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Self {
            mu: 1.1,
            lambda: 0.09,
            band: 0.0,
        }
    }
}

impl Hysteresis {
    /// mu > 1, lambda > 0, mu - lambda > 1 and beta >= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("band", self.band)?;
        at_least("mu", self.mu, 1.0)?;
        if self.mu == 1.0 {
            return Err(ParamError::new("mu", "must be > 1 (got 1)"));
        }
        positive("lambda", self.lambda)?;
        if self.mu - self.lambda <= 1.0 {
            return Err(ParamError::new(
                "lambda",
                format!(
                    "mu - lambda must be > 1 (got {} - {} = {})",
                    self.mu,
                    self.lambda,
                    self.mu - self.lambda
                ),
            ));
        }
        Ok(())
    }

    /// Whether the flow set's condition of mode q holds at (J_q, J_{3-q}) = `(jq, jo)`:
    /// J_q <= mu J_{3-q} + beta ((4.4)-(4.6)).
    #[inline]
    pub fn keeps(&self, (jq, jo): (f64, f64)) -> bool {
        jq <= self.mu * jo + self.band
    }

    /// D2 at (J_q, J_{3-q}) = `(jq, jo)`: J_q >= (mu - lambda) J_{3-q} + beta ((4.4), (4.6)).
    /// Where J_{3-q} is infinite as well there is nothing to switch to, and no jump.
    #[inline]
    pub fn switch_due(&self, (jq, jo): (f64, f64)) -> bool {
        jo.is_finite() && jq >= (self.mu - self.lambda) * jo + self.band
    }
}

/// The mode q: which way round the stored obstacle the vehicle goes (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Mode {
    /// q = 1: pass the stored obstacle below (the wedge W_1 opens upwards).
    #[default]
    Below,
    /// q = 2: pass it above (the wedge W_2 opens downwards).
    Above,
}

impl Mode {
    /// The other mode (the D2 jump map, q+ = 3 - q).
    #[inline]
    pub fn other(self) -> Self {
        match self {
            Mode::Below => Mode::Above,
            Mode::Above => Mode::Below,
        }
    }

    /// q as the thesis numbers it, 1 or 2 (for logs and scenario files).
    pub fn number(self) -> u8 {
        match self {
            Mode::Below => 1,
            Mode::Above => 2,
        }
    }

    /// The mode numbered `q` (1 or 2).
    pub fn from_number(q: u8) -> Result<Self, ParamError> {
        match q {
            1 => Ok(Mode::Below),
            2 => Ok(Mode::Above),
            _ => Err(ParamError::new("q0", format!("must be 1 or 2 (got {q})"))),
        }
    }
}

/// An obstacle, by its index in the setting's list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObstacleId(pub usize);

/// The discrete state every controller carries (docs/model.md §3): the mode q, the stored
/// obstacle r (p = 1 exactly when one is stored) and the sensor radius c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logic {
    /// Mode q.
    pub q: Mode,
    /// The stored obstacle r (its centre and radius, as the sensor saw them), if any.
    pub stored: Option<ObstacleId>,
    /// Current sensor radius c.
    pub c: f64,
    /// With sampled-data control, what the controller holds since its last sample (docs/model.md
    /// §6.5); None in continuous time.
    pub held: Option<Held>,
}

impl Logic {
    /// The initial logic state: mode `q`, nothing stored, c = c0.
    pub fn initial(q: Mode, sensor: &Sensor) -> Self {
        Self {
            q,
            stored: None,
            c: sensor.c0,
            held: None,
        }
    }

    /// The initial logic state of a vehicle at `x`: as [`Logic::initial`], except that with
    /// known obstacles the nearest one is stored from the start.
    pub fn initial_at<B: Body>(
        t: f64,
        q: Mode,
        sensor: &Sensor,
        x: &B::Point,
        obstacles: &[B],
    ) -> Self {
        let mut l = Self::initial(q, sensor);
        if sensor.mode == SensorMode::Known {
            l.stored = nearest(t, x, obstacles);
        }
        l
    }

    /// p, the number of obstacles being handled: 0 or 1.
    #[inline]
    pub fn p(&self) -> u8 {
        u8::from(self.stored.is_some())
    }
}

/// Which part of the jump set D fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JumpKind {
    /// One obstacle in range that is not the stored one: store it.
    D1a,
    /// Two or more obstacles in range: shrink the sensor.
    D1b,
    /// The other mode's localization function is enough lower: switch q.
    D2,
    /// Nothing in range of the release radius: forget the stored obstacle.
    D3,
    /// Sampled-data control: the controller's next sample is due (docs/model.md §6.5).
    Sample,
}

impl JumpKind {
    /// The name used in logs and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            JumpKind::D1a => "D1a",
            JumpKind::D1b => "D1b",
            JumpKind::D2 => "D2",
            JumpKind::D3 => "D3",
            JumpKind::Sample => "sample",
        }
    }
}
