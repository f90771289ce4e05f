//! The scenario file's tables as typed values (docs/scenario-format.md). Tables whose keys are
//! exactly a library parameter type's fields use that type; defaults come from the library's
//! `Default`s. The same type, with every default filled in, is recorded in the log's metadata
//! and read back by `hsim plot`.

use controllers::{
    Barrier, Hysteresis, Limits, Obstacle, OutcomeParams, Perturbation, Sampling, Sensor, Signal,
    Vec2, DEFAULT_HEADING,
};
use hybrid_core::{Dopri5Options, SimConfig};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Run name (default: the file's stem).
    pub name: Option<String>,
    /// Horizon (s).
    pub t_final: f64,
    /// `[vehicle]`.
    #[serde(default)]
    pub vehicle: VehicleTable,
    /// `[controller]`.
    #[serde(default)]
    pub controller: ControllerTable,
    /// `[signal]`.
    #[serde(default)]
    pub signal: Signal,
    /// `[[obstacles]]`.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// `[sensor]`.
    #[serde(default)]
    pub sensor: Sensor,
    /// `[hysteresis]`.
    #[serde(default)]
    pub hysteresis: Hysteresis,
    /// `[barrier]`.
    #[serde(default)]
    pub barrier: Barrier,
    /// `[perturbation]`.
    #[serde(default)]
    pub perturbation: Perturbation,
    /// `[dither]`: a stochastic phase on the dither (none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dither: Option<DitherTable>,
    /// `[sampling]`: sampled-data control and sensor noise (none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<Sampling>,
    /// `[integrator]`.
    #[serde(default)]
    pub integrator: IntegratorTable,
    /// `[outcome]`.
    #[serde(default)]
    pub outcome: OutcomeParams,
    /// `[log]`.
    #[serde(default)]
    pub log: LogSpec,
}

/// Which vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum VehicleKind {
    /// The point mass of docs/model.md §6.1.
    #[default]
    PointMass,
    /// The unicycle of docs/model.md §6.2.
    Unicycle,
}

impl std::fmt::Display for VehicleKind {
    /// The TOML spelling, `point_mass` or `unicycle`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            VehicleKind::PointMass => "point_mass",
            VehicleKind::Unicycle => "unicycle",
        })
    }
}

/// `[vehicle]`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleTable {
    /// Point mass or unicycle.
    pub kind: VehicleKind,
    /// Start x0 (m).
    #[serde(with = "controllers::point_serde")]
    #[schemars(with = "[f64; 2]")]
    pub start: Vec2,
    /// Initial heading of a unicycle (rad).
    pub heading: f64,
    /// A real robot's published limits, filled in where `max_speed` and `max_turn_rate` are not
    /// given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// Largest speed (m/s): the point mass's |velocity|, the unicycle's |forward speed|.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Largest turn rate of a unicycle (rad/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_turn_rate: Option<f64>,
}

impl Default for VehicleTable {
    fn default() -> Self {
        Self {
            kind: VehicleKind::PointMass,
            start: Vec2::new(-0.5, 0.5),
            heading: DEFAULT_HEADING,
            preset: None,
            max_speed: None,
            max_turn_rate: None,
        }
    }
}

/// A robot whose limits hsim knows (docs/scenario-format.md, `[vehicle]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// TurtleBot3 Burger: 0.22 m/s and 2.84 rad/s (ROBOTIS e-Manual, TurtleBot3 specifications).
    Turtlebot,
}

impl Preset {
    /// The preset's limits.
    pub fn limits(self) -> Limits {
        match self {
            Preset::Turtlebot => Limits {
                max_speed: Some(0.22),
                max_turn_rate: Some(2.84),
            },
        }
    }
}

impl VehicleTable {
    /// The limits: those given, else the preset's; a turn rate only for the unicycle.
    pub fn limits(&self) -> Result<Limits, controllers::ParamError> {
        let preset = self.preset.map(Preset::limits).unwrap_or_default();
        let limits = Limits {
            max_speed: self.max_speed.or(preset.max_speed),
            max_turn_rate: self.max_turn_rate.or(preset.max_turn_rate),
        };
        if self.kind == VehicleKind::PointMass && self.max_turn_rate.is_some() {
            return Err(controllers::ParamError::new(
                "vehicle.max_turn_rate",
                "applies to the unicycle; a point mass has no heading",
            ));
        }
        let turn = match self.kind {
            VehicleKind::PointMass => None,
            VehicleKind::Unicycle => limits.max_turn_rate,
        };
        Ok(Limits {
            max_turn_rate: turn,
            ..limits
        })
    }
}

/// `[dither]`: the stochastic dither of docs/model.md §6.6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DitherTable {
    /// sigma (rad per square-root second): the phase is w t + sigma B(t); 0 is the sinusoid.
    pub phase_noise: f64,
    /// Seed of the Brownian path (default 0).
    #[serde(default)]
    pub seed: u64,
}

/// Which law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Hybrid extremum seeking (point mass or unicycle).
    #[default]
    HybridEsc,
    /// The smooth baseline (docs/model.md §6.4).
    SmoothEsc,
    /// Data-enabled extremum seeking (docs/model.md §6.3).
    Des,
}

impl std::fmt::Display for ControllerKind {
    /// The TOML spelling, `hybrid_esc`, `smooth_esc` or `des`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ControllerKind::HybridEsc => "hybrid_esc",
            ControllerKind::SmoothEsc => "smooth_esc",
            ControllerKind::Des => "des",
        })
    }
}

/// `[controller]`: the law, the initial mode and the law's gains. Which gains apply depends on
/// the vehicle and the law; they are checked against the law's own parameter type
/// (`super::controller`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ControllerTable {
    /// The law (default hybrid_esc).
    pub kind: Option<ControllerKind>,
    /// Initial mode q(0), 1 or 2 (default 1).
    pub q0: Option<u8>,
    /// Every other key: the gains.
    #[serde(flatten)]
    pub gains: toml::Table,
}

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
}

/// The jump priority rule by name (`random` takes `seed` beside it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum PriorityRule {
    /// Jump wherever D holds.
    #[default]
    Jump,
    /// Flow wherever C holds.
    Flow,
    /// A seeded coin in C ∩ D.
    Random,
}

/// `[integrator]`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorTable {
    /// Default: RK4 for dithered laws, dopri5 for DES.
    pub method: Option<Method>,
    /// RK4 steps per dither period, when `step` is not given.
    pub steps_per_period: f64,
    /// RK4 step (s).
    pub step: Option<f64>,
    /// dopri5 relative tolerance.
    pub rtol: f64,
    /// dopri5 absolute tolerance.
    pub atol: f64,
    /// dopri5 largest step (s).
    pub max_step: Option<f64>,
    /// Jump priority.
    pub priority: PriorityRule,
    /// Seed of the `random` priority.
    pub seed: u64,
    /// Most jumps.
    pub j_max: u64,
    /// Zeno guard.
    pub max_jumps_per_instant: u64,
    /// Event location tolerance (s).
    pub event_tolerance: f64,
    /// Most integrator steps (default 10^9): a run whose work is estimated above it (its steps,
    /// controller samples and log samples, docs/scenario-format.md) is refused at load time,
    /// and a run that takes more steps ends with `step_limit`.
    pub max_steps: u64,
    /// dopri5's step floor, a fraction of `max_step` (default 1e-3; 0 switches it off): a run
    /// whose mean step over 10^5 steps falls below it ends with `step_collapse`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_floor: Option<f64>,
}

impl Default for IntegratorTable {
    fn default() -> Self {
        let o = Dopri5Options::default();
        let s = SimConfig::new(1.0, hybrid_core::Integrator::Rk4 { h: 1.0 });
        Self {
            method: None,
            steps_per_period: 32.0,
            step: None,
            rtol: o.rtol,
            atol: o.atol,
            max_step: None,
            priority: PriorityRule::Jump,
            seed: 0,
            j_max: s.j_max,
            max_jumps_per_instant: s.max_jumps_per_instant,
            event_tolerance: s.event_tol,
            max_steps: s.max_steps,
            step_floor: None,
        }
    }
}

/// `[log]`: logging settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LogSpec {
    /// Samples per simulated second (every jump is logged besides).
    pub rate: f64,
    /// How the log's chunks are compressed.
    pub compression: LogCompression,
}

impl Default for LogSpec {
    fn default() -> Self {
        Self {
            rate: 100.0,
            compression: LogCompression::Zstd,
        }
    }
}

/// The chunk compression of a log (docs/log-format.md, docs/performance.md for what each costs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LogCompression {
    /// zstd at level 1: the smallest file.
    Zstd,
    /// LZ4: less CPU, a larger file.
    Lz4,
    /// None: the least CPU, the largest file.
    None,
}
