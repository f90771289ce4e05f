//! Scenarios in space (docs/scenario-format.md, "Scenarios in space"; docs/model.md §10): a
//! file whose points have three coordinates. The tables are the plane's where the plane's
//! types apply (sensor, hysteresis, barrier, integrator, outcome, log); the signal, the
//! spheres and the tube perturbation have their own, built into the library's types, which
//! check them.

use super::controller::{common, fields_of, overlay, Common, Gains};
use super::file::{ControllerKind, ControllerTable, IntegratorTable, LogSpec, VehicleKind};
use controllers::space::{
    with_des3_law, Des3Law, Des3Params, Field3, Motion3, Motion3Table, PointMass3Esc,
    PointMass3Params, Setting3, Signal3, SpaceController, SpaceLaw, Sphere, Tube, Unicycle3Esc,
    Unicycle3Params, Vec3, WithDes3Law,
};
use controllers::{
    Barrier, Hysteresis, Judged, Localization, Mode, OutcomeParams, ParamError, Sensor,
    DEFAULT_HEADING,
};
use hybrid_core::SimConfig;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Whether a scenario is in the plane or in space.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// Points [x, y].
    Plane,
    /// Points [x, y, z].
    Space,
}

/// The keys whose values are points, as (table, dotted key within it): `obstacles` is a list
/// of tables.
const POINT_KEYS: [(&str, &str); 6] = [
    ("vehicle", "start"),
    ("signal", "target"),
    ("perturbation", "center"),
    ("obstacles", "center"),
    ("obstacles", "motion.center"),
    ("obstacles", "motion.velocity"),
];

/// The array at the dotted `key` within `v`, if there is one.
fn array_at<'a>(v: &'a toml::Value, key: &str) -> Option<&'a Vec<toml::Value>> {
    key.split('.').try_fold(v, |v, k| v.get(k))?.as_array()
}

/// Every point of `table` with its dotted key and its number of coordinates (arrays only; a
/// value of another type is the loader's error).
fn points(table: &toml::Table) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (t, k) in POINT_KEYS {
        match table.get(t) {
            Some(sub @ toml::Value::Table(_)) => {
                if let Some(a) = array_at(sub, k) {
                    out.push((format!("{t}.{k}"), a.len()));
                }
            }
            Some(toml::Value::Array(list)) => {
                for (i, o) in list.iter().enumerate() {
                    if let Some(a) = array_at(o, k) {
                        out.push((format!("{t}[{i}].{k}"), a.len()));
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// The dimension of the scenario `table`: space when its points have three coordinates, the
/// plane otherwise (no points: the plane's defaults). Points of two coordinates beside points of
/// three are an error naming the first point of the fewer kind (of the later kind on a tie),
/// and a point of the other.
pub fn dimension(table: &toml::Table) -> Result<Dimension, ParamError> {
    let pts: Vec<(String, usize)> = points(table)
        .into_iter()
        .filter(|(_, n)| matches!(n, 2 | 3))
        .collect();
    let count = |n: usize| pts.iter().filter(|(_, m)| *m == n).count();
    let Some((_, first)) = pts.first() else {
        return Ok(Dimension::Plane);
    };
    let most = match count(3).cmp(&count(2)) {
        std::cmp::Ordering::Greater => 3,
        std::cmp::Ordering::Less => 2,
        std::cmp::Ordering::Equal => *first,
    };
    if let Some((at, m)) = pts.iter().find(|(_, m)| *m != most) {
        let (other, _) = pts.iter().find(|(_, m)| *m == most).unwrap_or(&pts[0]);
        let msg = format!(
            "has {m} coordinates but {other} has {most}: every point of a scenario is in the \
             plane ([x, y]) or every one in space ([x, y, z])"
        );
        return Err(ParamError::new(at.clone(), msg));
    }
    Ok(match most {
        3 => Dimension::Space,
        _ => Dimension::Plane,
    })
}

/// A scenario file in space: the plane's tables where they apply.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpaceFile {
    /// Run name (default: the file's stem).
    pub name: Option<String>,
    /// Horizon (s).
    pub t_final: f64,
    /// `[vehicle]`.
    pub vehicle: Vehicle3Table,
    /// `[controller]`: the plane's point-mass gains and `a_z`.
    #[serde(default)]
    pub controller: ControllerTable,
    /// `[signal]`.
    pub signal: Signal3Table,
    /// `[[obstacles]]`: spheres.
    #[serde(default)]
    pub obstacles: Vec<SphereTable>,
    /// `[sensor]`.
    #[serde(default)]
    pub sensor: Sensor,
    /// `[hysteresis]`.
    #[serde(default)]
    pub hysteresis: Hysteresis,
    /// `[barrier]`.
    #[serde(default)]
    pub barrier: Barrier,
    /// `[perturbation]`: the tube signal (10.7).
    #[serde(default)]
    pub perturbation: TubeTable,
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

/// `[vehicle]` in space.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Vehicle3Table {
    /// The vehicle: the point mass of docs/model.md §10.3 or the unicycle of §10.7.
    #[serde(default)]
    pub kind: VehicleKind,
    /// Start x0 (m).
    pub start: [f64; 3],
    /// The unicycle's initial heading (yaw) psi(0) (rad, default 0.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    /// The unicycle's initial pitch theta(0) (rad, default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch: Option<f64>,
}

/// The fields of J in space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum Field3Kind {
    /// J(x) = |x - x*|^2.
    #[default]
    Quadratic,
    /// J(x) = A (1 - exp(-|x - x*|^2 / (2 s^2))).
    Gaussian,
}

/// `[signal]` in space (docs/model.md (10.1)).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Signal3Table {
    /// The field.
    #[serde(default)]
    pub kind: Field3Kind,
    /// The source x* (m).
    pub target: [f64; 3],
    /// A of the Gaussian (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    /// s of the Gaussian (m, default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
}

impl Signal3Table {
    /// The library's signal; a Gaussian's key on a quadratic is an error.
    fn signal(&self) -> Result<Signal3, ParamError> {
        let field = match self.kind {
            Field3Kind::Quadratic => {
                let key = [("amplitude", self.amplitude), ("width", self.width)]
                    .into_iter()
                    .find(|(_, v)| v.is_some());
                if let Some((k, _)) = key {
                    let m = "applies to kind = \"gaussian\"";
                    return Err(ParamError::new(format!("signal.{k}"), m));
                }
                Field3::Quadratic
            }
            Field3Kind::Gaussian => Field3::Gaussian {
                amplitude: self.amplitude.unwrap_or(1.0),
                width: self.width.unwrap_or(1.0),
            },
        };
        Ok(Signal3 {
            field,
            target: Vec3::from(self.target),
        })
    }
}

/// `[[obstacles]]` in space: a sphere, standing still or moving (docs/model.md §10.9).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(transform = sphere_schema)]
pub struct SphereTable {
    /// Centre (m): at t = 0, or at t = `motion.at` of a linear motion; not given with an
    /// orbit, which places the sphere itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Radius b > 0 (m).
    pub radius: f64,
    /// How the sphere moves (default: it does not), (10.20)-(10.21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion3Table>,
}

impl SphereTable {
    /// The library's sphere: `center` given unless the motion is an orbit, and refused with
    /// one (the plane's rule, docs/scenario-format.md, `[[obstacles]]`). Its ranges are the
    /// setting's to check.
    pub fn sphere(&self) -> Result<Sphere, ParamError> {
        let motion = self.motion.as_ref().map_or(Motion3::Static, Motion3::from);
        let center = match (self.center, motion.start()) {
            (Some(c), None) => Vec3::from(c),
            (None, Some(c)) => c,
            (None, None) => return Err(ParamError::new("center", "is missing")),
            (Some(_), Some(_)) => {
                let m = "is not given with an orbit: the orbit places the sphere";
                return Err(ParamError::new("center", m));
            }
        };
        Ok(Sphere::moving(center, self.radius, motion))
    }
}

/// The schema of a sphere: `center` required unless the motion is an orbit, and refused with
/// one.
fn sphere_schema(s: &mut schemars::Schema) {
    let orbit = serde_json::json!({ "required": ["motion"], "properties": { "motion": {
        "required": ["kind"], "properties": { "kind": { "const": "orbit" } } } } });
    s.insert(
        "oneOf".into(),
        serde_json::json!([
            { "required": ["center"], "not": orbit },
            { "not": { "required": ["center"] }, "allOf": [orbit] }
        ]),
    );
}

/// The kinds of motion of the plane only, refused in space with their key: a polyline
/// (`kind = "path"`) moves an obstacle in the plane.
pub fn plane_only_motion(table: &toml::Table) -> Result<(), ParamError> {
    let Some(toml::Value::Array(list)) = table.get("obstacles") else {
        return Ok(());
    };
    for (i, o) in list.iter().enumerate() {
        let kind = o.get("motion").and_then(|m| m.get("kind"));
        if kind.and_then(toml::Value::as_str) == Some("path") {
            let m = "\"path\" moves an obstacle in the plane only: a sphere in space moves by \
                     kind = \"static\", \"linear\" or \"orbit\"";
            return Err(ParamError::new(format!("obstacles[{i}].motion.kind"), m));
        }
    }
    Ok(())
}

/// The reading of the adversarial signal in space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum TubeShape {
    /// The line-holding signal of docs/model.md (10.7).
    #[default]
    Tube,
}

/// `[perturbation]` in space: the tube signal (10.7), subtracted from the velocity.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TubeTable {
    /// epsilon >= 0 (0: none).
    pub epsilon: f64,
    /// A point of the tube's axis, which runs along x1 (m).
    pub center: [f64; 3],
    /// The tube's radius h > 0 (m).
    pub half_width: f64,
    /// The reading: `tube`.
    pub shape: TubeShape,
}

impl Default for TubeTable {
    fn default() -> Self {
        let t = Tube::default();
        Self {
            epsilon: t.epsilon,
            center: t.center.into(),
            half_width: t.half_width,
            shape: TubeShape::Tube,
        }
    }
}

/// The controller of a scenario in space: its law joined to the setting.
#[derive(Debug, Clone)]
pub enum Controller3 {
    /// The point mass (docs/model.md §10.3).
    PointMass(SpaceController),
    /// The unicycle at constant speed (docs/model.md §10.7).
    Unicycle(SpaceController<Unicycle3Esc>),
    /// DES in space (docs/model.md §10.8), checked; its law, whose state dimension depends on
    /// its order, is built when it runs ([`with_des3_law`]).
    Des(Box<Des3>),
}

/// DES in space as a scenario gives it: the gains, the recorded points, the setting, the start
/// and the initial mode, every one checked by building the law and its controller once.
#[derive(Debug, Clone)]
pub struct Des3 {
    /// The gains.
    pub params: Des3Params,
    /// The recorded points z_k.
    pub data: Vec<Vec3>,
    /// The setting.
    pub setting: Setting3,
    /// The start.
    pub start: Vec3,
    /// The initial mode.
    pub q0: Mode,
}

impl Des3 {
    /// Calls `f` with the controller of this law, at the state dimension of its order.
    pub fn with_controller<F: WithSpaceController>(&self, f: F) -> Result<F::Output, ParamError> {
        struct Build<'a, F>(&'a Des3, F);
        impl<F: WithSpaceController> WithDes3Law for Build<'_, F> {
            type Output = Result<F::Output, ParamError>;
            fn call<const N: usize>(self, law: Des3Law<N>) -> Self::Output {
                let d = self.0;
                let ctrl = SpaceController::new(law, d.setting.clone(), d.start, d.q0)?;
                Ok(self.1.call(&ctrl))
            }
        }
        let des = |e: controllers::DesError| ParamError::new("controller", e.to_string());
        with_des3_law(
            self.params,
            self.data.clone(),
            &self.setting,
            Build(self, f),
        )
        .map_err(des)?
    }
}

/// Something to do with a controller in space, whatever its law and its state dimension: the
/// runner's run, the sweep's rerun, the check that DES's controller builds.
pub trait WithSpaceController {
    /// What it gives.
    type Output;
    /// Does it with `ctrl`.
    fn call<const N: usize, L>(self, ctrl: &SpaceController<L>) -> Self::Output
    where
        L: SpaceLaw<N> + Sync,
        SpaceController<L>: Judged<N>;
}

impl Controller3 {
    /// Calls `f` with the controller: the point mass's and the unicycle's as they are built,
    /// DES's built at the state dimension of its order (an error if it cannot be).
    pub fn with_controller<F: WithSpaceController>(&self, f: F) -> Result<F::Output, ParamError> {
        match self {
            Controller3::PointMass(c) => Ok(f.call(c)),
            Controller3::Unicycle(c) => Ok(f.call(c)),
            Controller3::Des(d) => d.with_controller(f),
        }
    }

    /// The setting.
    pub fn setting(&self) -> &Setting3 {
        match self {
            Controller3::PointMass(c) => &c.setting,
            Controller3::Unicycle(c) => &c.setting,
            Controller3::Des(d) => &d.setting,
        }
    }

    /// The point mass's controller (None for another vehicle).
    pub fn point_mass(&self) -> Option<&SpaceController> {
        match self {
            Controller3::PointMass(c) => Some(c),
            _ => None,
        }
    }

    /// The unicycle's controller (None for another vehicle).
    pub fn unicycle(&self) -> Option<&SpaceController<Unicycle3Esc>> {
        match self {
            Controller3::Unicycle(c) => Some(c),
            _ => None,
        }
    }

    /// The start position.
    pub fn start(&self) -> Vec3 {
        match self {
            Controller3::PointMass(c) => c.start,
            Controller3::Unicycle(c) => c.start,
            Controller3::Des(d) => d.start,
        }
    }
}

/// A scenario in space, validated: the controller and what the run needs.
#[derive(Debug, Clone)]
pub struct Space {
    /// The law joined to its setting, start and initial mode.
    pub controller: Controller3,
    /// Every parameter with its default filled in: recorded in the log's metadata.
    pub resolved: SpaceFile,
}

/// The refusal of DES on the unicycle.
fn no_des(table: &ControllerTable) -> Result<(), ParamError> {
    if table.kind == Some(ControllerKind::Des) {
        let m = "the DES law steers a point mass; use vehicle.kind = \"point_mass\"";
        return Err(ParamError::new("controller.kind", m));
    }
    Ok(())
}

/// The point mass's gains: the plane's point-mass keys, and `a_z` (default a).
fn point_mass_gains(table: &ControllerTable) -> Result<(Gains, f64), ParamError> {
    no_des(table)?;
    let mut plane = table.clone();
    let a_z = plane.gains.remove("a_z");
    let gains = Gains::parse(VehicleKind::PointMass, &plane)?;
    let a_z = match a_z {
        None => gains.point_mass().map_or(0.0, |p| p.a),
        Some(v) => v
            .as_float()
            .or(v.as_integer().map(|i| i as f64))
            .ok_or_else(|| ParamError::new("controller.a_z", "must be a number"))?,
    };
    Ok((gains, a_z))
}

/// The unicycle's gains (docs/model.md §10.7): the keys of [`Unicycle3Params`].
fn unicycle_gains(table: &ControllerTable) -> Result<(Unicycle3Params, Common), ParamError> {
    no_des(table)?;
    let within = |e: ParamError| e.within("controller");
    let defaults = Unicycle3Params::default();
    let allowed = fields_of(&defaults);
    if let Some(k) = table.gains.keys().find(|k| !allowed.contains(k)) {
        let m = format!(
            "does not apply to vehicle kind = \"unicycle\" in space, whose gains are `{}`",
            allowed.join("`, `")
        );
        return Err(ParamError::new(format!("controller.{k}"), m));
    }
    let params: Unicycle3Params = overlay(&defaults, &table.gains).map_err(within)?;
    params.validate().map_err(within)?;
    let gains = toml::Table::try_from(params).unwrap_or_default();
    Ok((params, common(table, gains)?))
}

/// The setting of `file` with the law's `localization`, validated over the run from 0 to
/// `t_final` (docs/model.md §10.9: a moving sphere stays within the computable cube).
pub(super) fn setting(
    file: &SpaceFile,
    localization: Localization,
) -> Result<Setting3, ParamError> {
    let p = &file.perturbation;
    let obstacles = (file.obstacles.iter().enumerate())
        .map(|(i, o)| o.sphere().map_err(|e| e.within(&format!("obstacles[{i}]"))))
        .collect::<Result<_, _>>()?;
    let setting = Setting3 {
        signal: file.signal.signal()?,
        obstacles,
        sensor: file.sensor,
        hysteresis: file.hysteresis,
        barrier: file.barrier,
        localization,
        perturbation: Tube {
            epsilon: p.epsilon,
            center: Vec3::from(p.center),
            half_width: p.half_width,
        },
    };
    setting.validate()?;
    setting.validate_until(file.t_final)?;
    Ok(setting)
}

/// The point mass's controller, the resolved `[controller]` and the engine settings.
/// A point mass has no attitude: `vehicle.heading` and `vehicle.pitch` are the unicycle's.
pub(super) fn no_attitude(file: &SpaceFile) -> Result<(), ParamError> {
    let given = [
        ("heading", file.vehicle.heading),
        ("pitch", file.vehicle.pitch),
    ];
    match given.into_iter().find_map(|(k, v)| v.map(|_| k)) {
        Some(k) => {
            let m = "applies to vehicle kind = \"unicycle\"";
            Err(ParamError::new(format!("vehicle.{k}"), m))
        }
        None => Ok(()),
    }
}

fn point_mass(
    file: &SpaceFile,
    sim_of: impl FnOnce(&IntegratorTable, f64, Option<f64>) -> Result<SimConfig, ParamError>,
) -> Result<(Controller3, ControllerTable, SimConfig), ParamError> {
    no_attitude(file)?;
    let (gains, a_z) = point_mass_gains(&file.controller)?;
    let plane = *gains
        .point_mass()
        .ok_or_else(|| ParamError::new("controller.kind", "a point-mass law"))?;
    let sim = sim_of(&file.integrator, file.t_final, gains.omega())?;
    let params = PointMass3Params { plane, a_z };
    let law = PointMass3Esc::new(params, &sim.integrator).map_err(|e| e.within("controller"))?;
    let setting = setting(file, gains.localization)?;
    let start = Vec3::from(file.vehicle.start);
    let controller = SpaceController::new(law, setting, start, gains.q0)?;
    let mut resolved = gains.resolved.clone();
    resolved.gains.insert("a_z".into(), toml::Value::Float(a_z));
    Ok((Controller3::PointMass(controller), resolved, sim))
}

/// The unicycle's controller, the resolved `[controller]` and the engine settings; the file's
/// heading and pitch filled in.
fn unicycle(
    file: &mut SpaceFile,
    sim_of: impl FnOnce(&IntegratorTable, f64, Option<f64>) -> Result<SimConfig, ParamError>,
) -> Result<(Controller3, ControllerTable, SimConfig), ParamError> {
    let (params, common) = unicycle_gains(&file.controller)?;
    let sim = sim_of(&file.integrator, file.t_final, Some(params.omega))?;
    let v = &mut file.vehicle;
    let (heading, pitch) = (v.heading.unwrap_or(DEFAULT_HEADING), v.pitch.unwrap_or(0.0));
    (v.heading, v.pitch) = (Some(heading), Some(pitch));
    let law = Unicycle3Esc::new(params, heading, pitch, &sim.integrator).map_err(|e| {
        match e.field.as_str() {
            "heading" | "pitch" => e.within("vehicle"),
            _ => e.within("controller"),
        }
    })?;
    let setting = setting(file, common.localization)?;
    let start = Vec3::from(file.vehicle.start);
    let controller = SpaceController::new(law, setting, start, common.q0)?;
    Ok((Controller3::Unicycle(controller), common.resolved, sim))
}

/// Checks `file` and builds the scenario in space with engine settings `sim` (built by the
/// caller from `[integrator]` and the gains' dither).
pub(super) fn build(
    mut file: SpaceFile,
    sim_of: impl FnOnce(&IntegratorTable, f64, Option<f64>) -> Result<SimConfig, ParamError>,
) -> Result<(Space, SimConfig), ParamError> {
    let des = file.controller.kind == Some(ControllerKind::Des);
    let (controller, resolved, sim) = match file.vehicle.kind {
        VehicleKind::PointMass if des => super::space_des::build(&file, sim_of)?,
        VehicleKind::PointMass => point_mass(&file, sim_of)?,
        VehicleKind::Unicycle => unicycle(&mut file, sim_of)?,
    };
    file.outcome.validate().map_err(|e| e.within("outcome"))?;
    file.controller = resolved;
    Ok((
        Space {
            controller,
            resolved: file,
        },
        sim,
    ))
}
