//! Scenario files: TOML in, a validated [`Scenario`] out. Every user error names the file, line
//! and key (docs/scenario-format.md lists every key, its unit and default).

use crate::error::HsimError;
use controllers::{
    check_richness, Barrier, BarrierModel, DesParams, DistanceKind, Entry, Hysteresis,
    Localization, Obstacle, OutcomeParams, Perturbation, PointMassEsc, Sensor, SensorMode, Setting,
    Signal, UnicycleEsc, Vec2, Window, MAX_ORDER,
};
use hybrid_core::{Dopri5Options, Integrator, Priority, SimConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    t_final: f64,
    #[serde(default)]
    vehicle: RawVehicle,
    #[serde(default)]
    controller: RawController,
    #[serde(default)]
    signal: RawSignal,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    sensor: RawSensor,
    #[serde(default)]
    hysteresis: RawHysteresis,
    #[serde(default)]
    barrier: RawBarrier,
    #[serde(default)]
    perturbation: RawPerturbation,
    #[serde(default)]
    integrator: RawIntegrator,
    #[serde(default)]
    outcome: RawOutcome,
    #[serde(default)]
    log: RawLog,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum VehicleKind {
    PointMass,
    Unicycle,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawVehicle {
    kind: VehicleKind,
    start: [f64; 2],
    heading: f64,
}

impl Default for RawVehicle {
    fn default() -> Self {
        Self {
            kind: VehicleKind::PointMass,
            start: [-0.5, 0.5],
            heading: UnicycleEsc::default().theta0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ControllerKind {
    HybridEsc,
    SmoothEsc,
    Des,
}

/// Controller keys: which apply depends on the vehicle and the law (docs/scenario-format.md).
/// Every key is optional; a key that does not apply to the chosen law is an error.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawController {
    kind: Option<ControllerKind>,
    q0: Option<u8>,
    // Extremum seeking (point mass and unicycle).
    omega: Option<f64>,
    a: Option<f64>,
    // Point mass.
    omega_bar: Option<f64>,
    k: Option<f64>,
    // Unicycle.
    c_g: Option<f64>,
    h: Option<f64>,
    k1: Option<f64>,
    // DES.
    order: Option<usize>,
    kappa: Option<f64>,
    gamma: Option<f64>,
    alpha1: Option<f64>,
    alpha2: Option<f64>,
    nav_center: Option<[f64; 2]>,
    nav_radius: Option<f64>,
    scale: Option<f64>,
    barrier_model: Option<RawBarrierModel>,
    grid_size: Option<usize>,
    grid_half_width: Option<f64>,
    data_points: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawBarrierModel {
    Known,
    Learned,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SignalKind {
    Quadratic,
    Gaussian,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawSignal {
    kind: SignalKind,
    target: [f64; 2],
    amplitude: f64,
    width: f64,
}

impl Default for RawSignal {
    fn default() -> Self {
        Self {
            kind: SignalKind::Quadratic,
            target: [3.0, 0.0],
            amplitude: 1.0,
            width: 1.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    center: [f64; 2],
    #[serde(default = "default_radius")]
    radius: f64,
}

fn default_radius() -> f64 {
    0.1
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawSensorMode {
    Range,
    Known,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawSensor {
    mode: RawSensorMode,
    c0: f64,
    eta: f64,
    release: f64,
    margin: f64,
}

impl Default for RawSensor {
    fn default() -> Self {
        let d = Sensor::default();
        Self {
            mode: RawSensorMode::Range,
            c0: d.c0,
            eta: d.eta,
            release: d.release,
            margin: 0.05,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawHysteresis {
    mu: f64,
    lambda: f64,
}

impl Default for RawHysteresis {
    fn default() -> Self {
        let d = Hysteresis::default();
        Self {
            mu: d.mu,
            lambda: d.lambda,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawDistance {
    Wedge,
    Thesis,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawBarrier {
    rho: f64,
    distance: RawDistance,
    delta: f64,
    ds: Option<f64>,
}

impl Default for RawBarrier {
    fn default() -> Self {
        let d = Barrier::default();
        Self {
            rho: d.rho,
            distance: RawDistance::Wedge,
            delta: d.delta,
            ds: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawWindow {
    PerAxis,
    Box,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawEntry {
    Velocity,
    Measurement,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawPerturbation {
    epsilon: f64,
    center: [f64; 2],
    half_width: [f64; 2],
    window: RawWindow,
    enters: RawEntry,
}

impl Default for RawPerturbation {
    fn default() -> Self {
        let d = Perturbation::default();
        Self {
            epsilon: d.epsilon,
            center: [d.center[0], d.center[1]],
            half_width: [d.half_width[0], d.half_width[1]],
            window: RawWindow::PerAxis,
            enters: RawEntry::Velocity,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Method {
    Rk4,
    Dopri5,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawPriority {
    Jump,
    Flow,
    Random,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawIntegrator {
    method: Option<Method>,
    steps_per_period: f64,
    step: Option<f64>,
    rtol: f64,
    atol: f64,
    max_step: Option<f64>,
    priority: RawPriority,
    seed: u64,
    j_max: u64,
    max_jumps_per_instant: u64,
    event_tolerance: f64,
}

impl Default for RawIntegrator {
    fn default() -> Self {
        let o = Dopri5Options::default();
        Self {
            method: None,
            steps_per_period: 32.0,
            step: None,
            rtol: o.rtol,
            atol: o.atol,
            max_step: None,
            priority: RawPriority::Jump,
            seed: 0,
            j_max: 1_000_000,
            max_jumps_per_instant: 100,
            event_tolerance: 1e-12,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawOutcome {
    tolerance: f64,
    window: f64,
}

impl Default for RawOutcome {
    fn default() -> Self {
        let d = OutcomeParams::default();
        Self {
            tolerance: d.tolerance,
            window: d.window,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawLog {
    rate: f64,
}

impl Default for RawLog {
    fn default() -> Self {
        Self { rate: 100.0 }
    }
}

/// Which controller a scenario runs.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// The point-mass ESC of MODEL.md 6.1 (hybrid, or smooth with [`Localization::Smooth`]).
    PointMass(PointMassEsc),
    /// The unicycle ESC of MODEL.md 6.2.
    Unicycle(UnicycleEsc),
    /// The DES law of MODEL.md 6.3 with its recorded points.
    Des(DesParams, Vec<Vec2>),
}

/// Logging settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogSpec {
    /// Samples per simulated second (every jump is logged besides).
    pub rate: f64,
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Run name: the output is <name>.mcap.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The file's text, attached to the log as given.
    pub source: String,
    /// The controller and its gains.
    pub controller: ControllerSpec,
    /// Environment, sensing, barrier, hysteresis and perturbation.
    pub setting: Setting,
    /// Start position x0.
    pub start: Vec2,
    /// Initial mode.
    pub q0: u8,
    /// Engine settings.
    pub sim: SimConfig,
    /// Outcome settings.
    pub outcome: OutcomeParams,
    /// Log settings.
    pub log: LogSpec,
    /// Every parameter with defaults filled in, as JSON (for the log's metadata).
    pub resolved: String,
}

/// Where a key sits in the file, for error messages.
struct Locator<'a> {
    path: &'a Path,
    text: &'a str,
    doc: Option<toml::Spanned<toml::de::DeValue<'a>>>,
}

enum Seg<'a> {
    Key(&'a str),
    Idx(usize),
}

impl<'a> Locator<'a> {
    fn line_of(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    /// The line of the deepest existing element along `path` (1 if none).
    fn line(&self, path: &[Seg<'_>]) -> usize {
        let Some(doc) = &self.doc else { return 0 };
        let mut cur = doc;
        let mut span = None;
        for seg in path {
            let next = match seg {
                Seg::Key(k) => cur.get_ref().get(*k),
                Seg::Idx(i) => cur.get_ref().get(*i),
            };
            match next {
                Some(v) => {
                    span = Some(v.span());
                    cur = v;
                }
                None => break,
            }
        }
        span.map_or(1, |s| self.line_of(s.start))
    }

    fn err(&self, path: &[Seg<'_>], message: impl Into<String>) -> HsimError {
        let key = path
            .iter()
            .map(|s| match s {
                Seg::Key(k) => format!(".{k}"),
                Seg::Idx(i) => format!("[{i}]"),
            })
            .collect::<String>();
        let key = key.trim_start_matches('.').to_string();
        HsimError::scenario(self.path, self.line(path), key, message)
    }
}

/// The dotted key on the line of a TOML error: the table header in force plus the key before
/// '=' on that line, when there is one.
fn key_at(text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[line_start..]
        .find('\n')
        .map_or(text.len(), |i| line_start + i);
    let line = &text[line_start..line_end];
    let mut table = String::new();
    for l in text[..line_start].lines() {
        let l = l.trim();
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
    }
    let trimmed = line.trim();
    if trimmed.starts_with('[') {
        return trimmed
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_string();
    }
    match line.split_once('=') {
        Some((k, _)) => {
            let k = k.trim().trim_matches('"');
            if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            }
        }
        None => table,
    }
}

fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> HsimError {
    let (line, key) = match e.span() {
        Some(span) => (
            text[..span.start.min(text.len())].matches('\n').count() + 1,
            key_at(text, span.start),
        ),
        None => (0, String::new()),
    };
    HsimError::scenario(path, line, key, e.message().trim().to_string())
}

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, HsimError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| HsimError::scenario(path, 0, "", format!("cannot read: {e}")))?;
    parse(path, &text)
}

fn positive(loc: &Locator<'_>, path: &[Seg<'_>], v: f64) -> Result<(), HsimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(loc.err(path, format!("must be a finite number > 0 (got {v})")))
    }
}

fn finite(loc: &Locator<'_>, path: &[Seg<'_>], v: &[f64]) -> Result<(), HsimError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(loc.err(path, format!("must be finite (got {v:?})")))
    }
}

/// A size x size grid over the square of half-width `half` centred at `center`.
fn grid(center: Vec2, half: f64, size: usize) -> Vec<Vec2> {
    let f = |i: usize| -half + 2.0 * half * i as f64 / (size - 1) as f64;
    (0..size)
        .flat_map(|a| (0..size).map(move |b| center + Vec2::new(f(a), f(b))))
        .collect()
}

/// Parses and validates scenario text; `path` names it in errors and gives the default name.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, HsimError> {
    let raw: RawScenario = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    let loc = Locator {
        path,
        text,
        doc: toml::de::DeTable::parse(text).ok().map(|t| {
            let span = t.span();
            toml::Spanned::new(span, toml::de::DeValue::Table(t.into_inner()))
        }),
    };
    use Seg::{Idx, Key};

    let name = match &raw.name {
        Some(n) => n.clone(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into()),
    };
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        || name.starts_with('.')
    {
        return Err(loc.err(
            &[Key("name")],
            format!("must be a file name of letters, digits, '_', '-' or '.' (got {name:?})"),
        ));
    }

    positive(&loc, &[Key("t_final")], raw.t_final)?;

    let v = &raw.vehicle;
    finite(&loc, &[Key("vehicle"), Key("start")], &v.start)?;
    finite(&loc, &[Key("vehicle"), Key("heading")], &[v.heading])?;
    let c = &raw.controller;
    let ckey = |k: &'static str| [Key("controller"), Key(k)];
    let kind = c.kind.unwrap_or(ControllerKind::HybridEsc);
    let q0 = c.q0.unwrap_or(1);
    if q0 != 1 && q0 != 2 {
        return Err(loc.err(&ckey("q0"), format!("must be 1 or 2 (got {q0})")));
    }
    // Keys that apply to each (vehicle, law) pair; any other controller key is an error.
    let applies: &[&str] = match (v.kind, kind) {
        (VehicleKind::PointMass, ControllerKind::HybridEsc | ControllerKind::SmoothEsc) => {
            &["omega", "a", "omega_bar", "k"]
        }
        (VehicleKind::Unicycle, ControllerKind::HybridEsc | ControllerKind::SmoothEsc) => {
            &["omega", "a", "c_g", "h", "k1"]
        }
        (VehicleKind::PointMass, ControllerKind::Des) => &[
            "order",
            "kappa",
            "gamma",
            "alpha1",
            "alpha2",
            "nav_center",
            "nav_radius",
            "scale",
            "barrier_model",
            "grid_size",
            "grid_half_width",
            "data_points",
        ],
        (VehicleKind::Unicycle, ControllerKind::Des) => {
            return Err(loc.err(
                &ckey("kind"),
                "the DES law steers a point mass; use vehicle.kind = \"point_mass\"",
            ))
        }
    };
    let given = [
        ("omega", c.omega.is_some()),
        ("a", c.a.is_some()),
        ("omega_bar", c.omega_bar.is_some()),
        ("k", c.k.is_some()),
        ("c_g", c.c_g.is_some()),
        ("h", c.h.is_some()),
        ("k1", c.k1.is_some()),
        ("order", c.order.is_some()),
        ("kappa", c.kappa.is_some()),
        ("gamma", c.gamma.is_some()),
        ("alpha1", c.alpha1.is_some()),
        ("alpha2", c.alpha2.is_some()),
        ("nav_center", c.nav_center.is_some()),
        ("nav_radius", c.nav_radius.is_some()),
        ("scale", c.scale.is_some()),
        ("barrier_model", c.barrier_model.is_some()),
        ("grid_size", c.grid_size.is_some()),
        ("grid_half_width", c.grid_half_width.is_some()),
        ("data_points", c.data_points.is_some()),
    ];
    for (key, present) in given {
        if present && !applies.contains(&key) {
            return Err(loc.err(
                &ckey(key),
                format!(
                    "does not apply to vehicle {:?} with controller {:?}",
                    v.kind, kind
                ),
            ));
        }
    }
    // Dither values per period on the RK4 stage grid (2 per step), when that is a whole number:
    // the laws then read sin and cos from a table instead of computing them at every stage.
    let dither_points = |omega: f64| -> usize {
        let ig = &raw.integrator;
        if ig.method == Some(Method::Dopri5) {
            return 0;
        }
        let per_period = match ig.step {
            Some(h) if h > 0.0 => std::f64::consts::TAU / omega / h,
            Some(_) => return 0,
            None => ig.steps_per_period,
        };
        let points = 2.0 * per_period;
        if (1.0..=1e6).contains(&points) && (points - points.round()).abs() < 1e-9 {
            points.round() as usize
        } else {
            0
        }
    };
    let pos = |key: &'static str, val: Option<f64>, default: f64| -> Result<f64, HsimError> {
        let x = val.unwrap_or(default);
        positive(&loc, &ckey(key), x)?;
        Ok(x)
    };
    let (controller, omega) = match (v.kind, kind) {
        (VehicleKind::PointMass, ControllerKind::Des) => {
            let d = DesParams::default();
            let order = c.order.unwrap_or(d.order);
            if !(1..=MAX_ORDER).contains(&order) {
                return Err(loc.err(
                    &ckey("order"),
                    format!("must be an integer from 1 to {MAX_ORDER} (got {order})"),
                ));
            }
            let nav_center = c.nav_center.unwrap_or([0.0, 0.0]);
            finite(&loc, &ckey("nav_center"), &nav_center)?;
            let nav_radius = pos("nav_radius", c.nav_radius, d.nav_radius)?;
            let params = DesParams {
                order,
                kappa: pos("kappa", c.kappa, d.kappa)?,
                gamma: pos("gamma", c.gamma, d.gamma)?,
                alpha1: c.alpha1.unwrap_or(d.alpha1),
                alpha2: c.alpha2.unwrap_or(d.alpha2),
                nav_center: Vec2::new(nav_center[0], nav_center[1]),
                nav_radius,
                scale: pos("scale", c.scale, nav_radius / std::f64::consts::SQRT_2)?,
                barrier: match c.barrier_model.unwrap_or(RawBarrierModel::Known) {
                    RawBarrierModel::Known => BarrierModel::Known,
                    RawBarrierModel::Learned => BarrierModel::Learned,
                },
            };
            for (key, val) in [("alpha1", params.alpha1), ("alpha2", params.alpha2)] {
                if !(val.is_finite() && val >= 0.0) {
                    return Err(loc.err(&ckey(key), format!("must be >= 0 (got {val})")));
                }
            }
            let (data, data_key) = match &c.data_points {
                Some(points) => {
                    finite(&loc, &ckey("data_points"), points.as_flattened())?;
                    (
                        points.iter().map(|p| Vec2::new(p[0], p[1])).collect(),
                        "data_points",
                    )
                }
                None => {
                    let size = c.grid_size.unwrap_or(order + 1);
                    if size < 2 {
                        return Err(loc.err(&ckey("grid_size"), "must be >= 2"));
                    }
                    let half = pos(
                        "grid_half_width",
                        c.grid_half_width,
                        0.99 * nav_radius / std::f64::consts::SQRT_2,
                    )?;
                    (grid(params.nav_center, half, size), "grid_size")
                }
            };
            if let Err(p) = check_richness(&params, &data) {
                return Err(loc.err(
                    &ckey(data_key),
                    format!(
                        "recorded data are not sufficiently rich: rank(D) = {} with {} points, \
                         but order {} needs rank {} (one per weight)",
                        p.rank, p.points, order, p.needed
                    ),
                ));
            }
            (ControllerSpec::Des(params, data), None)
        }
        (VehicleKind::PointMass, _) => {
            let d = PointMassEsc::default();
            let omega = pos("omega", c.omega, d.omega())?;
            let law = PointMassEsc::new(
                omega,
                dither_points(omega),
                pos("omega_bar", c.omega_bar, d.omega_bar)?,
                pos("a", c.a, d.a)?,
                pos("k", c.k, d.k)?,
            );
            (ControllerSpec::PointMass(law), Some(omega))
        }
        (VehicleKind::Unicycle, _) => {
            let d = UnicycleEsc::default();
            let omega = pos("omega", c.omega, d.omega())?;
            let law = UnicycleEsc::new(
                omega,
                dither_points(omega),
                pos("a", c.a, d.a)?,
                pos("c_g", c.c_g, d.c_g)?,
                pos("h", c.h, d.h)?,
                pos("k1", c.k1, d.k1)?,
                v.heading,
            );
            (ControllerSpec::Unicycle(law), Some(omega))
        }
    };
    let localization = match kind {
        ControllerKind::SmoothEsc => Localization::Smooth,
        _ => Localization::Hybrid,
    };

    let s = &raw.signal;
    finite(&loc, &[Key("signal"), Key("target")], &s.target)?;
    let target = Vec2::new(s.target[0], s.target[1]);
    let signal = match s.kind {
        SignalKind::Quadratic => Signal::Quadratic { target },
        SignalKind::Gaussian => {
            positive(&loc, &[Key("signal"), Key("amplitude")], s.amplitude)?;
            positive(&loc, &[Key("signal"), Key("width")], s.width)?;
            Signal::Gaussian {
                target,
                amplitude: s.amplitude,
                width: s.width,
            }
        }
    };

    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (i, o) in raw.obstacles.iter().enumerate() {
        finite(&loc, &[Key("obstacles"), Idx(i), Key("center")], &o.center)?;
        positive(&loc, &[Key("obstacles"), Idx(i), Key("radius")], o.radius)?;
        obstacles.push(Obstacle {
            center: Vec2::new(o.center[0], o.center[1]),
            radius: o.radius,
        });
    }

    let se = &raw.sensor;
    let sensor_mode = match se.mode {
        RawSensorMode::Range => SensorMode::Range,
        RawSensorMode::Known => {
            if !(se.margin.is_finite() && se.margin >= 0.0) {
                return Err(loc.err(
                    &[Key("sensor"), Key("margin")],
                    format!("must be >= 0 (got {})", se.margin),
                ));
            }
            SensorMode::Known { margin: se.margin }
        }
    };
    positive(&loc, &[Key("sensor"), Key("c0")], se.c0)?;
    if !(se.eta > 0.0 && se.eta < 1.0) {
        return Err(loc.err(
            &[Key("sensor"), Key("eta")],
            format!("must lie in (0, 1) (got {})", se.eta),
        ));
    }
    if !(se.release.is_finite() && se.release >= 1.0) {
        return Err(loc.err(
            &[Key("sensor"), Key("release")],
            format!("must be >= 1 (got {})", se.release),
        ));
    }

    let hy = &raw.hysteresis;
    if !(hy.mu.is_finite() && hy.mu > 1.0) {
        return Err(loc.err(
            &[Key("hysteresis"), Key("mu")],
            format!("must be > 1 (got {})", hy.mu),
        ));
    }
    positive(&loc, &[Key("hysteresis"), Key("lambda")], hy.lambda)?;
    if hy.mu - hy.lambda <= 1.0 {
        return Err(loc.err(
            &[Key("hysteresis"), Key("lambda")],
            format!(
                "mu - lambda must be > 1 (got {} - {} = {})",
                hy.mu,
                hy.lambda,
                hy.mu - hy.lambda
            ),
        ));
    }

    let b = &raw.barrier;
    positive(&loc, &[Key("barrier"), Key("rho")], b.rho)?;
    positive(&loc, &[Key("barrier"), Key("delta")], b.delta)?;
    let b_max = obstacles.iter().map(|o| o.radius).fold(0.0, f64::max);
    if b.delta < std::f64::consts::SQRT_2 * b_max {
        return Err(loc.err(
            &[Key("barrier"), Key("delta")],
            format!(
                "must be >= sqrt(2) times the largest obstacle radius ({}), so that the disc lies \
                 inside both wedges (got {})",
                std::f64::consts::SQRT_2 * b_max,
                b.delta
            ),
        ));
    }
    let distance = match b.distance {
        RawDistance::Wedge => DistanceKind::Wedge,
        RawDistance::Thesis => {
            let ds = b.ds.unwrap_or(b.delta);
            positive(&loc, &[Key("barrier"), Key("ds")], ds)?;
            DistanceKind::Thesis { ds }
        }
    };

    let p = &raw.perturbation;
    if !(p.epsilon.is_finite() && p.epsilon >= 0.0) {
        return Err(loc.err(
            &[Key("perturbation"), Key("epsilon")],
            format!("must be >= 0 (got {})", p.epsilon),
        ));
    }
    finite(&loc, &[Key("perturbation"), Key("center")], &p.center)?;
    if !p.half_width.iter().all(|h| h.is_finite() && *h >= 0.0) {
        return Err(loc.err(
            &[Key("perturbation"), Key("half_width")],
            format!("must be >= 0 (got {:?})", p.half_width),
        ));
    }

    let ig = &raw.integrator;
    // Dithered laws default to RK4 at 32 steps per dither period; DES (no dither) to dopri5.
    let method = ig.method.unwrap_or(if omega.is_some() {
        Method::Rk4
    } else {
        Method::Dopri5
    });
    let period = omega.map(|w| std::f64::consts::TAU / w);
    let integrator = match method {
        Method::Rk4 => {
            let h = match (ig.step, period) {
                (Some(h), _) => {
                    positive(&loc, &[Key("integrator"), Key("step")], h)?;
                    h
                }
                (None, Some(period)) => {
                    positive(
                        &loc,
                        &[Key("integrator"), Key("steps_per_period")],
                        ig.steps_per_period,
                    )?;
                    period / ig.steps_per_period
                }
                (None, None) => {
                    return Err(loc.err(
                        &[Key("integrator"), Key("step")],
                        "rk4 needs a step for a law without dither",
                    ))
                }
            };
            Integrator::Rk4 { h }
        }
        Method::Dopri5 => {
            positive(&loc, &[Key("integrator"), Key("rtol")], ig.rtol)?;
            positive(&loc, &[Key("integrator"), Key("atol")], ig.atol)?;
            // A dithered law must not step over its dither: at most 1/8 period by default;
            // without dither 0.01 s, so that logs at 100 samples per second stay smooth.
            let h_max = ig.max_step.unwrap_or(period.map_or(0.01, |p| p / 8.0));
            positive(&loc, &[Key("integrator"), Key("max_step")], h_max)?;
            Integrator::Dopri5(Dopri5Options {
                rtol: ig.rtol,
                atol: ig.atol,
                h_init: h_max.min(1e-3),
                h_max,
                ..Dopri5Options::default()
            })
        }
    };
    positive(
        &loc,
        &[Key("integrator"), Key("event_tolerance")],
        ig.event_tolerance,
    )?;
    if ig.max_jumps_per_instant == 0 {
        return Err(loc.err(
            &[Key("integrator"), Key("max_jumps_per_instant")],
            "must be >= 1",
        ));
    }
    let priority = match ig.priority {
        RawPriority::Jump => Priority::Jump,
        RawPriority::Flow => Priority::Flow,
        RawPriority::Random => Priority::Random { seed: ig.seed },
    };
    let sim = SimConfig {
        t0: 0.0,
        t_final: raw.t_final,
        j_max: ig.j_max,
        priority,
        integrator,
        max_jumps_per_instant: ig.max_jumps_per_instant,
        event_tol: ig.event_tolerance,
    };

    positive(
        &loc,
        &[Key("outcome"), Key("tolerance")],
        raw.outcome.tolerance,
    )?;
    positive(&loc, &[Key("outcome"), Key("window")], raw.outcome.window)?;
    positive(&loc, &[Key("log"), Key("rate")], raw.log.rate)?;

    let setting = Setting {
        signal,
        obstacles,
        sensor: Sensor {
            mode: sensor_mode,
            c0: se.c0,
            eta: se.eta,
            release: se.release,
        },
        hysteresis: Hysteresis {
            mu: hy.mu,
            lambda: hy.lambda,
        },
        barrier: Barrier {
            rho: b.rho,
            delta: b.delta,
            distance,
        },
        localization,
        perturbation: Perturbation {
            epsilon: p.epsilon,
            center: Vec2::new(p.center[0], p.center[1]),
            half_width: Vec2::new(p.half_width[0], p.half_width[1]),
            window: match p.window {
                RawWindow::PerAxis => Window::PerAxis,
                RawWindow::Box => Window::Box,
            },
            enters: match p.enters {
                RawEntry::Velocity => Entry::Velocity,
                RawEntry::Measurement => Entry::Measurement,
            },
        },
    };

    let mut resolved_raw = raw.clone();
    resolved_raw.name = Some(name.clone());
    let resolved = serde_json::to_string(&resolved_raw)
        .map_err(|e| HsimError::scenario(path, 0, "", format!("cannot record parameters: {e}")))?;

    Ok(Scenario {
        name,
        path: path.to_path_buf(),
        source: text.to_string(),
        controller,
        setting,
        start: Vec2::new(v.start[0], v.start[1]),
        q0,
        sim,
        outcome: OutcomeParams {
            tolerance: raw.outcome.tolerance,
            window: raw.outcome.window,
        },
        log: LogSpec { rate: raw.log.rate },
        resolved,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err_of(text: &str) -> (usize, String, String) {
        match parse(Path::new("s.toml"), text) {
            Err(HsimError::Scenario {
                line, key, message, ..
            }) => (line, key, message),
            Err(e) => panic!("unexpected error {e}"),
            Ok(_) => panic!("accepted:\n{text}"),
        }
    }

    const BASE: &str = "t_final = 10.0\n\n[controller]\nomega = 1000.0\n\n[[obstacles]]\ncenter = [1.0, 0.0]\nradius = 0.1\n";

    #[test]
    fn defaults_fill_a_minimal_file() {
        let s = parse(Path::new("dir/min.toml"), "t_final = 5.0\n").unwrap();
        assert_eq!(s.name, "min");
        assert_eq!(s.start, Vec2::new(-0.5, 0.5));
        assert_eq!(s.setting.obstacles.len(), 0);
        match s.sim.integrator {
            Integrator::Rk4 { h } => {
                assert!((h - std::f64::consts::TAU / 1000.0 / 32.0).abs() < 1e-18)
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(s.log.rate, 100.0);
        assert!(s.resolved.contains("\"mu\":1.1"));
    }

    #[test]
    fn toml_syntax_error_names_the_line() {
        let (line, _, msg) = err_of("t_final = 10.0\n[controller\nomega = 1.0\n");
        assert_eq!(line, 2);
        assert!(!msg.is_empty());
    }

    #[test]
    fn unknown_key_names_line_and_key() {
        let (line, key, msg) = err_of("t_final = 10.0\n\n[controller]\nomgea = 1000.0\n");
        assert_eq!(line, 4);
        assert_eq!(key, "controller.omgea");
        assert!(msg.contains("unknown field"), "{msg}");
    }

    #[test]
    fn wrong_type_names_line_and_key() {
        let (line, key, _) = err_of("t_final = 10.0\n[sensor]\neta = \"big\"\n");
        assert_eq!(line, 3);
        assert_eq!(key, "sensor.eta");
    }

    #[test]
    fn out_of_range_values_name_line_and_key() {
        let cases: &[(&str, &str, usize, &str)] = &[
            ("radius = 0.1", "radius = 0.0", 8, "obstacles[0].radius"),
            ("radius = 0.1", "radius = -1.0", 8, "obstacles[0].radius"),
            ("omega = 1000.0", "omega = 0.0", 4, "controller.omega"),
            ("omega = 1000.0", "omega = -5.0", 4, "controller.omega"),
            ("t_final = 10.0", "t_final = 0.0", 1, "t_final"),
        ];
        for (from, to, line, key) in cases {
            let text = BASE.replace(from, to);
            let (l, k, m) = err_of(&text);
            assert_eq!((l, k.as_str()), (*line, *key), "{to}: {m}");
        }
        let extra: &[(&str, usize, &str)] = &[
            ("[sensor]\neta = 1.0\n", 11, "sensor.eta"),
            ("[sensor]\neta = 0.0\n", 11, "sensor.eta"),
            ("[hysteresis]\nmu = 1.0\n", 11, "hysteresis.mu"),
            (
                "[hysteresis]\nmu = 1.1\nlambda = 0.1\n",
                12,
                "hysteresis.lambda",
            ),
            ("[integrator]\nstep = 0.0\n", 11, "integrator.step"),
            ("[integrator]\nstep = -1e-4\n", 11, "integrator.step"),
            ("[barrier]\ndelta = 0.1\n", 11, "barrier.delta"),
        ];
        for (tail, line, key) in extra {
            let text = format!("{BASE}\n{tail}");
            let (l, k, m) = err_of(&text);
            assert_eq!((l, k.as_str()), (*line, *key), "{tail}: {m}");
        }
    }

    #[test]
    fn unknown_kinds_and_keys_of_another_law_are_scenario_errors() {
        let (_, key, msg) = err_of("t_final = 1.0\n[vehicle]\nkind = \"boat\"\n");
        assert_eq!(key, "vehicle.kind");
        assert!(msg.contains("unknown variant"), "{msg}");
    }

    #[test]
    fn keys_of_another_law_are_rejected() {
        let (line, key, msg) = err_of("t_final = 1.0\n[controller]\nc_g = 0.8\n");
        assert_eq!((line, key.as_str()), (3, "controller.c_g"), "{msg}");
        let (_, key, _) =
            err_of("t_final = 1.0\n[vehicle]\nkind = \"unicycle\"\n[controller]\nk = 0.002\n");
        assert_eq!(key, "controller.k");
        let (_, key, _) =
            err_of("t_final = 1.0\n[vehicle]\nkind = \"unicycle\"\n[controller]\nkind = \"des\"\n");
        assert_eq!(key, "controller.kind");
    }

    #[test]
    fn des_defaults_and_poor_data() {
        let s = parse(
            Path::new("d.toml"),
            "t_final = 1.0\n[controller]\nkind = \"des\"\norder = 4\n",
        )
        .unwrap();
        assert!(matches!(s.sim.integrator, Integrator::Dopri5(_)));
        match &s.controller {
            ControllerSpec::Des(p, data) => {
                assert_eq!((p.order, data.len()), (4, 25));
                assert!((p.scale - 5.0 / 2f64.sqrt()).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
        let (line, key, msg) = err_of(
            "t_final = 1.0\n[controller]\nkind = \"des\"\ndata_points = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]\n",
        );
        assert_eq!((line, key.as_str()), (4, "controller.data_points"));
        assert!(
            msg.contains("rank(D) = 3") && msg.contains("needs rank 6"),
            "{msg}"
        );
        let (_, key, _) = err_of("t_final = 1.0\n[controller]\nkind = \"des\"\norder = 9\n");
        assert_eq!(key, "controller.order");
    }

    #[test]
    fn missing_required_key_is_reported() {
        let (_, _, msg) = err_of("[controller]\nomega = 1.0\n");
        assert!(msg.contains("t_final"), "{msg}");
    }
}
