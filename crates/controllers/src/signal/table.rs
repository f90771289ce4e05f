//! The `[signal]` table of a scenario file, as written, and its conversion to a [`Signal`].

use super::{strongest, Field, Grid, GridField, Peak, Plume, PlumeField, Signal, DEFAULT_TARGET};
use crate::geometry::Vec2;
use crate::motion::MotionTable;
use crate::{Expr, Motion};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::Arc;

thread_local! {
    /// Where a grid's relative `file` is read from while a scenario is read on this thread.
    static FILES_FROM: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
}

/// Runs `read` (the reading of a scenario whose `[signal]` may name a grid file) with a
/// relative `file` taken from the directory `dir`, the scenario's own; outside it a relative
/// file is taken from the current directory.
pub fn reading_files_from<T>(dir: &Path, read: impl FnOnce() -> T) -> T {
    let before = FILES_FROM.with(|f| f.replace(Some(dir.to_path_buf())));
    let out = read();
    FILES_FROM.with(|f| *f.borrow_mut() = before);
    out
}

/// `file` as read: relative to the directory of [`reading_files_from`], if any.
fn resolve(file: &Path) -> PathBuf {
    match FILES_FROM.with(|f| f.borrow().clone()) {
        Some(dir) if file.is_relative() => dir.join(file),
        _ => file.to_path_buf(),
    }
}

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
    /// Values on a regular grid, from a file or inline.
    Grid,
    /// An expression of x1, x2 and t.
    Expression,
}

/// What a grid's values are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Holds {
    /// A concentration c: J = max c - c (the default).
    #[default]
    Concentration,
    /// J itself.
    Signal,
}

impl SignalKind {
    fn name(self) -> &'static str {
        match self {
            SignalKind::Quadratic => "quadratic",
            SignalKind::Gaussian => "gaussian",
            SignalKind::Mixture => "mixture",
            SignalKind::Plume => "plume",
            SignalKind::Grid => "grid",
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
            SignalKind::Grid => &["file", "values", "origin", "spacing", "holds"],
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
    /// K (m^2/s), a plume's diffusivity (default 0.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diffusivity: Option<f64>,
    /// r0 (m), a plume source's radius (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// A grid's file (.csv or .npy), relative to the scenario's directory; or `values`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// A grid's values inline, one array a row from the lowest x2; or `file`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<Vec<f64>>>,
    /// A grid's node (0, 0), at the lowest x1 and x2 (default (0, 0)).
    #[serde(
        skip_serializing_if = "Option::is_none",
        with = "crate::point_serde::option"
    )]
    #[cfg_attr(feature = "schema", schemars(with = "Option<[f64; 2]>"))]
    pub origin: Option<Vec2>,
    /// A grid's spacing (dx, dy) between nodes (m).
    #[serde(
        skip_serializing_if = "Option::is_none",
        with = "crate::point_serde::option"
    )]
    #[cfg_attr(feature = "schema", schemars(with = "Option<[f64; 2]>"))]
    pub spacing: Option<Vec2>,
    /// What a grid's values are (default a concentration).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds: Option<Holds>,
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
            ("file", self.file.is_some()),
            ("values", self.values.is_some()),
            ("origin", self.origin.is_some()),
            ("spacing", self.spacing.is_some()),
            ("holds", self.holds.is_some()),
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
            SignalKind::Grid => Field::Grid(self.grid()?),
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

impl SignalTable {
    /// A grid from `file` or `values`, at `origin` with `spacing` (docs/model.md (2.8)).
    fn grid(&self) -> Result<GridField, String> {
        let (nx, ny, values) = match (&self.file, &self.values) {
            (Some(f), None) => Grid::read(&resolve(f)).map_err(|e| format!("`file`: {e}"))?,
            (None, Some(rows)) => inline(rows)?,
            _ => return Err("kind = \"grid\" takes either `file` or `values`".into()),
        };
        let Some(spacing) = self.spacing else {
            return Err(
                "kind = \"grid\" needs `spacing`, the distance [dx, dy] between nodes".into(),
            );
        };
        let origin = self.origin.unwrap_or_else(Vec2::zeros);
        let grid = Grid::new(origin, spacing, nx, ny, values)
            .map_err(|e| format!("`{}`: {}", e.field, e.reason))?;
        Ok(GridField {
            grid,
            concentration: self.holds.unwrap_or_default() == Holds::Concentration,
        })
    }
}

/// Inline rows as (nx, ny, row-major values): every row as long as the first.
fn inline(rows: &[Vec<f64>]) -> Result<(usize, usize, Vec<f64>), String> {
    let nx = rows.first().map_or(0, Vec::len);
    if let Some(k) = rows.iter().position(|r| r.len() != nx) {
        let m = format!(
            "`values`: row {k} has {} numbers, row 0 has {nx}",
            rows[k].len()
        );
        return Err(m);
    }
    Ok((nx, rows.len(), rows.concat()))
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
            Field::Grid(g) => g.least(),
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
            Field::Grid(g) => {
                t.kind = SignalKind::Grid;
                let nx = g.grid.nx();
                t.values = Some(g.grid.values().chunks(nx).map(<[f64]>::to_vec).collect());
                (t.origin, t.spacing) = (Some(g.grid.origin()), Some(g.grid.spacing()));
                t.holds = Some(if g.concentration {
                    Holds::Concentration
                } else {
                    Holds::Signal
                });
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
