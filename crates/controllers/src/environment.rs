//! The signal J and the obstacles (docs/model.md §2).

use crate::Vec2;
use hybrid_core::param::{finite, positive, ParamError};

/// The default source x* = (3, 0) of the thesis's studies.
pub const DEFAULT_TARGET: Vec2 = Vec2::new(3.0, 0.0);

/// The signal J to be minimised (docs/model.md §2, (2.1), (2.2)), measured only at the vehicle's
/// position. In a scenario file: `kind = "quadratic"` (the default) or `"gaussian"` with
/// `target` and, for the Gaussian, `amplitude` and `width` (both 1 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "SignalTable", into = "SignalTable")
)]
pub enum Signal {
    /// J(x) = |x - x*|^2.
    Quadratic {
        /// The source x*.
        target: Vec2,
    },
    /// J(x) = A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian {
        /// The source x*.
        target: Vec2,
        /// A > 0.
        amplitude: f64,
        /// s > 0.
        width: f64,
    },
}

/// The name of a signal's shape.
#[cfg(feature = "serde")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum SignalKind {
    /// |x - x*|^2.
    #[default]
    Quadratic,
    /// A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian,
}

/// The `[signal]` table of a scenario file, as written.
#[cfg(feature = "serde")]
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SignalTable {
    /// The shape.
    pub kind: SignalKind,
    /// The source (default (3, 0)).
    #[serde(
        skip_serializing_if = "Option::is_none",
        with = "crate::point_serde::option"
    )]
    #[cfg_attr(feature = "schema", schemars(with = "Option<[f64; 2]>"))]
    pub target: Option<Vec2>,
    /// A, Gaussian only (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// s, Gaussian only (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
}

#[cfg(feature = "serde")]
impl TryFrom<SignalTable> for Signal {
    type Error = String;
    fn try_from(t: SignalTable) -> Result<Self, String> {
        let target = t.target.unwrap_or(DEFAULT_TARGET);
        match t.kind {
            SignalKind::Quadratic if t.amplitude.is_some() || t.width.is_some() => {
                Err("`amplitude` and `width` apply only to kind = \"gaussian\"".into())
            }
            SignalKind::Quadratic => Ok(Signal::Quadratic { target }),
            SignalKind::Gaussian => Ok(Signal::Gaussian {
                target,
                amplitude: t.amplitude.unwrap_or(1.0),
                width: t.width.unwrap_or(1.0),
            }),
        }
    }
}

#[cfg(feature = "serde")]
impl From<Signal> for SignalTable {
    fn from(s: Signal) -> Self {
        match s {
            Signal::Quadratic { target } => SignalTable {
                kind: SignalKind::Quadratic,
                target: Some(target),
                ..Default::default()
            },
            Signal::Gaussian {
                target,
                amplitude,
                width,
            } => SignalTable {
                kind: SignalKind::Gaussian,
                target: Some(target),
                amplitude: Some(amplitude),
                width: Some(width),
            },
        }
    }
}

impl Default for Signal {
    /// The quadratic signal with its source at (3, 0).
    fn default() -> Self {
        Signal::Quadratic {
            target: DEFAULT_TARGET,
        }
    }
}

impl Signal {
    /// A finite source; A > 0 and s > 0 for the Gaussian.
    pub fn validate(&self) -> Result<(), ParamError> {
        finite("target", self.target().as_slice())?;
        if let Signal::Gaussian {
            amplitude, width, ..
        } = self
        {
            positive("amplitude", *amplitude)?;
            positive("width", *width)?;
        }
        Ok(())
    }

    /// The source x*.
    pub fn target(&self) -> Vec2 {
        match *self {
            Signal::Quadratic { target } | Signal::Gaussian { target, .. } => target,
        }
    }

    /// J(x) >= 0.
    #[inline]
    pub fn value(&self, x: &Vec2) -> f64 {
        match *self {
            Signal::Quadratic { target } => (x - target).norm_squared(),
            Signal::Gaussian {
                target,
                amplitude,
                width,
            } => amplitude * (1.0 - (-(x - target).norm_squared() / (2.0 * width * width)).exp()),
        }
    }
}

/// The default obstacle radius b = 0.1 of Table A.1.
pub const DEFAULT_RADIUS: f64 = 0.1;

#[cfg(feature = "serde")]
fn default_radius() -> f64 {
    DEFAULT_RADIUS
}

/// A disc the vehicle must not enter: centre r_i and radius b_i (docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Obstacle {
    /// Centre r_i.
    #[cfg_attr(feature = "serde", serde(with = "crate::point_serde"))]
    #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
    pub center: Vec2,
    /// Radius b_i > 0.
    #[cfg_attr(feature = "serde", serde(default = "default_radius"))]
    pub radius: f64,
}

impl Obstacle {
    /// A finite centre and a radius > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        finite("center", self.center.as_slice())?;
        positive("radius", self.radius)
    }

    /// Signed distance from `x` to the obstacle's surface (negative inside).
    #[inline]
    pub fn clearance(&self, x: &Vec2) -> f64 {
        (x - self.center).norm() - self.radius
    }
}

/// The schema of `[signal]` is the schema of the table as written.
#[cfg(feature = "schema")]
impl schemars::JsonSchema for Signal {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Signal".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        SignalTable::json_schema(generator)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_vanish_at_the_target_and_are_positive_elsewhere() {
        let t = Vec2::new(3.0, 0.0);
        let q = Signal::Quadratic { target: t };
        let g = Signal::Gaussian {
            target: t,
            amplitude: 2.0,
            width: 0.5,
        };
        assert_eq!(q.value(&t), 0.0);
        assert_eq!(g.value(&t), 0.0);
        let x = Vec2::new(1.0, 1.0);
        assert!((q.value(&x) - 5.0).abs() < 1e-15);
        let want = 2.0 * (1.0 - (-5.0f64 / 0.5).exp());
        assert!((g.value(&x) - want).abs() < 1e-15);
    }
}
