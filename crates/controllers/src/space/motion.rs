//! How a sphere moves (docs/model.md §10.9, (10.20)-(10.21)): not at all (§10.1), at a constant
//! velocity, or on a horizontal circle. Every motion is a known function of time, so the sets and
//! the flow map in space stay functions of (t, x, d), as in the plane (§2.1).

use super::Vec3;
use crate::motion::{linear_until, overflow, validate_linear, validate_orbit};
use hybrid_core::param::ParamError;

/// The motion of a sphere's centre r_i(t).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Motion3 {
    /// r_i(t) = r_i(0) (§10.1).
    #[default]
    Static,
    /// r_i(t) = c + v (t - t_c) (10.20): through the sphere's `center` c at t = t_c.
    Linear {
        /// v (m/s).
        velocity: Vec3,
        /// t_c (s), when the sphere is at its `center`.
        at: f64,
    },
    /// r_i(t) = o + R (cos(phi + w t), sin(phi + w t), 0) (10.21): a circle in the horizontal
    /// plane through o.
    Orbit {
        /// The orbit's centre o.
        center: Vec3,
        /// R > 0 (m).
        radius: f64,
        /// w (rad/s), positive counter-clockwise seen from above.
        rate: f64,
        /// phi (rad), the angle at t = 0.
        phase: f64,
    },
}

impl Motion3 {
    /// Every parameter finite, each named by its own field; R > 0 for an orbit, and the whole
    /// circle within [`MAX_POSITION`] of the origin along each axis. Where a linear motion takes
    /// the centre depends on the horizon: [`Motion3::validate_until`].
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Motion3::Static => Ok(()),
            Motion3::Linear { velocity, at } => validate_linear(velocity.as_slice(), *at),
            Motion3::Orbit {
                center,
                radius,
                rate,
                phase,
            } => validate_orbit(center, *radius, *rate, *phase),
        }
    }

    /// The centre stays finite and within [`MAX_POSITION`] of the origin along each axis over a
    /// run from 0 to `t_final` (a valid motion starting at `c0`): a linear motion at both ends of
    /// the run (a segment is farthest out at an end), an orbit's angle phi + w t finite at its
    /// end (it is monotone in t).
    pub fn validate_until(&self, c0: Vec3, t_final: f64) -> Result<(), ParamError> {
        match self {
            Motion3::Static => Ok(()),
            Motion3::Linear { .. } => linear_until(|t| self.position(c0, t), t_final),
            Motion3::Orbit { rate, phase, .. } if !(phase + rate * t_final).is_finite() => {
                Err(overflow("rate", "the angle phase + rate t", t_final))
            }
            Motion3::Orbit { .. } => Ok(()),
        }
    }

    /// Whether the centre moves at all.
    pub fn moves(&self) -> bool {
        match self {
            Motion3::Static => false,
            Motion3::Linear { velocity, .. } => velocity.norm_squared() > 0.0,
            Motion3::Orbit { rate, .. } => *rate != 0.0,
        }
    }

    /// The centre at t = 0 of an orbit, which places the sphere itself, or None (static and
    /// linear: the sphere's `center` is given).
    pub fn start(&self) -> Option<Vec3> {
        match self {
            Motion3::Static | Motion3::Linear { .. } => None,
            Motion3::Orbit { .. } => Some(self.position(Vec3::zeros(), 0.0)),
        }
    }

    /// r_i(t) for a sphere whose `center` is `c0` ((10.20), (10.21)).
    #[inline(always)]
    pub fn position(&self, c0: Vec3, t: f64) -> Vec3 {
        match self {
            Motion3::Static => c0,
            Motion3::Linear { velocity, at } => c0 + velocity * (t - at),
            Motion3::Orbit {
                center,
                radius,
                rate,
                phase,
            } => {
                let (s, c) = crate::elementary::sin_cos(phase + rate * t);
                center + Vec3::new(c, s, 0.0) * *radius
            }
        }
    }

    /// The speed of the centre (m/s), constant for every motion.
    pub fn speed(&self) -> f64 {
        match self {
            Motion3::Static => 0.0,
            Motion3::Linear { velocity, .. } => velocity.norm(),
            Motion3::Orbit { radius, rate, .. } => radius * rate.abs(),
        }
    }
}

/// The `motion` table of a sphere in a scenario file in space, as written: the plane's table
/// with points of three coordinates, and no `path` (a polyline moves an obstacle in the plane
/// only).
#[cfg(feature = "serde")]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Motion3Table {
    /// Does not move (the default).
    // A struct variant: serde checks its keys (it has none) as it does the other kinds'.
    Static {},
    /// At a constant velocity, through the sphere's `center` at t = `at` (10.20).
    Linear {
        /// Velocity (m/s).
        velocity: [f64; 3],
        /// When the sphere is at its `center` (s), default 0.
        #[serde(default)]
        at: f64,
    },
    /// On a horizontal circle (10.21); the sphere's `center` is not given (it is where the orbit
    /// puts it at 0).
    Orbit {
        /// The orbit's centre.
        center: [f64; 3],
        /// The orbit's radius (m).
        radius: f64,
        /// Angular rate (rad/s), positive counter-clockwise seen from above.
        rate: f64,
        /// Angle at t = 0 (rad), default 0.
        #[serde(default)]
        phase: f64,
    },
}

/// The motion as written; its ranges are checked by [`Motion3::validate`], with the setting.
#[cfg(feature = "serde")]
impl From<&Motion3Table> for Motion3 {
    fn from(t: &Motion3Table) -> Self {
        match *t {
            Motion3Table::Static {} => Motion3::Static,
            Motion3Table::Linear { velocity, at } => Motion3::Linear {
                velocity: Vec3::from(velocity),
                at,
            },
            Motion3Table::Orbit {
                center,
                radius,
                rate,
                phase,
            } => Motion3::Orbit {
                center: Vec3::from(center),
                radius,
                rate,
                phase,
            },
        }
    }
}
