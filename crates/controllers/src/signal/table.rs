//! The `[signal]` table of a scenario file, as written, and its conversion to a [`Signal`].

use super::{strongest, Field, Peak, Plume, PlumeField, Signal, DEFAULT_TARGET};
use crate::geometry::Vec2;
use crate::motion::MotionTable;
use crate::{Expr, Motion};
use std::sync::Arc;

/// The name of a signal's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum SignalKind {
    /// |x - x*|^2.
    #[default]
    Quadratic,
    /// A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian,
    /// Several Gaussian peaks.
    Mixture,
    /// A steady plume from the source in a uniform wind.
    Plume,
    /// An expression of x1, x2 and t.
    Expression,
}

impl SignalKind {
    fn name(self) -> &'static str {
        match self {
            SignalKind::Quadratic => "quadratic",
            SignalKind::Gaussian => "gaussian",
            SignalKind::Mixture => "mixture",
            SignalKind::Plume => "plume",
            SignalKind::Expression => "expression",
        }
    }

    /// The keys of the table besides `kind`, `target` and `motion` that this kind takes.
    fn keys(self) -> &'static [&'static str] {
        match self {
            SignalKind::Quadratic => &[],
            SignalKind::Gaussian => &["amplitude", "width"],
            SignalKind::Mixture => &["peaks"],
            SignalKind::Plume => &["rate", "wind", "diffusivity", "radius"],
            SignalKind::Expression => &["expression"],
        }
    }
}

/// The `[signal]` table of a scenario file, as written (docs/scenario-format.md).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SignalTable {
    /// The shape.
    pub kind: SignalKind,
    /// The source (default (3, 0); a mixture's: its largest peak). Not given with an orbit or
    /// a path, which place the source themselves.
    #[serde(
        skip_serializing_if = "Option::is_none",
        with = "crate::point_serde::option"
    )]
    #[cfg_attr(feature = "schema", schemars(with = "Option<[f64; 2]>"))]
    pub target: Option<Vec2>,
    /// A, Gaussian only (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// s (m), Gaussian only (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// The peaks of a mixture.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peaks: Option<Vec<PeakTable>>,
    /// Q, a plume's emission rate (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    /// A plume's wind.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindTable>,
    /// K (m^2/s), a plume's diffusivity (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diffusivity: Option<f64>,
    /// r0 (m), a plume source's radius (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// J as an expression of x1, x2 and t.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expression: Option<String>,
    /// How the source moves (default: it does not).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionTable>,
}

/// One `[[signal.peaks]]` entry.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PeakTable {
    /// The peak's centre.
    #[serde(with = "crate::point_serde")]
    #[cfg_attr(feature = "schema", schemars(with = "[f64; 2]"))]
    pub center: Vec2,
    /// A_k (default 1).
    #[serde(default = "one")]
    pub amplitude: f64,
    /// s_k (m, default 1).
    #[serde(default = "one")]
    pub width: f64,
}

fn one() -> f64 {
    1.0
}

/// `[signal.wind]` of a plume.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct WindTable {
    /// u (m/s, default 0.5).
    pub speed: f64,
    /// The direction the wind blows toward (rad from the x1 axis, default 0).
    pub direction: f64,
}

impl Default for WindTable {
    fn default() -> Self {
        let p = Plume::default();
        Self {
            speed: p.speed,
            direction: p.direction,
        }
    }
}

impl SignalTable {
    /// The keys given, besides `kind`, `target` and `motion`.
    fn given(&self) -> Vec<&'static str> {
        let keys = [
            ("amplitude", self.amplitude.is_some()),
            ("width", self.width.is_some()),
            ("peaks", self.peaks.is_some()),
            ("rate", self.rate.is_some()),
            ("wind", self.wind.is_some()),
            ("diffusivity", self.diffusivity.is_some()),
            ("radius", self.radius.is_some()),
            ("expression", self.expression.is_some()),
        ];
        keys.iter().filter(|k| k.1).map(|k| k.0).collect()
    }

    /// The field of the table's kind.
    fn field(&self) -> Result<Field, String> {
        let d = Plume::default();
        Ok(match self.kind {
            SignalKind::Quadratic => Field::Quadratic,
            SignalKind::Gaussian => Field::Gaussian {
                amplitude: self.amplitude.unwrap_or(1.0),
                width: self.width.unwrap_or(1.0),
            },
            SignalKind::Mixture => {
                let Some(peaks) = &self.peaks else {
                    return Err("kind = \"mixture\" needs `[[signal.peaks]]`".into());
                };
                let peak = |p: &PeakTable| Peak {
                    center: p.center,
                    amplitude: p.amplitude,
                    width: p.width,
                };
                Field::Mixture(peaks.iter().map(peak).collect())
            }
            SignalKind::Plume => {
                let wind = self.wind.unwrap_or_default();
                Field::Plume(PlumeField::new(Plume {
                    rate: self.rate.unwrap_or(d.rate),
                    speed: wind.speed,
                    direction: wind.direction,
                    diffusivity: self.diffusivity.unwrap_or(d.diffusivity),
                    radius: self.radius.unwrap_or(d.radius),
                }))
            }
            SignalKind::Expression => {
                let Some(text) = &self.expression else {
                    return Err("kind = \"expression\" needs `expression`".into());
                };
                let e = Expr::parse(text).map_err(|e| format!("`expression`: {e}"))?;
                Field::Expression(Arc::new(e))
            }
        })
    }
}

impl TryFrom<SignalTable> for Signal {
    type Error = String;
    fn try_from(t: SignalTable) -> Result<Self, String> {
        let allowed = t.kind.keys();
        if let Some(k) = t.given().into_iter().find(|k| !allowed.contains(k)) {
            let kind = t.kind.name();
            return Err(format!("`{k}` does not apply to kind = \"{kind}\""));
        }
        let field = t.field()?;
        let motion = t.motion.clone().map_or(Motion::Static, Motion::from);
        let default = match &field {
            Field::Mixture(p) => strongest(p).unwrap_or(DEFAULT_TARGET),
            _ => DEFAULT_TARGET,
        };
        let target = match (t.target, motion.start()) {
            (Some(c), None) => c,
            (None, Some(c)) => c,
            (None, None) => default,
            (Some(_), Some(_)) => {
                return Err(
                    "a source with an orbit or a path takes no `target`: its motion places it"
                        .into(),
                )
            }
        };
        Ok(Signal {
            field,
            target,
            motion,
        })
    }
}

impl From<Signal> for SignalTable {
    fn from(s: Signal) -> Self {
        let mut t = SignalTable {
            target: s.motion.start().is_none().then_some(s.target),
            motion: (s.motion != Motion::Static).then(|| (&s.motion).into()),
            ..Default::default()
        };
        match s.field {
            Field::Quadratic => {}
            Field::Gaussian { amplitude, width } => {
                t.kind = SignalKind::Gaussian;
                (t.amplitude, t.width) = (Some(amplitude), Some(width));
            }
            Field::Mixture(peaks) => {
                t.kind = SignalKind::Mixture;
                let peak = |p: &Peak| PeakTable {
                    center: p.center,
                    amplitude: p.amplitude,
                    width: p.width,
                };
                t.peaks = Some(peaks.iter().map(peak).collect());
            }
            Field::Plume(p) => {
                let p = p.plume;
                t.kind = SignalKind::Plume;
                t.rate = Some(p.rate);
                t.wind = Some(WindTable {
                    speed: p.speed,
                    direction: p.direction,
                });
                (t.diffusivity, t.radius) = (Some(p.diffusivity), Some(p.radius));
            }
            Field::Expression(e) => {
                t.kind = SignalKind::Expression;
                t.expression = Some(e.source().to_string());
            }
        }
        t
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
