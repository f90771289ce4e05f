//! DES in space from a scenario file (docs/scenario-format.md, "Scenarios in space";
//! docs/model.md §10.8): the plane's DES keys that apply, the centre of the navigation ball in
//! space, and the recorded data, each checked by the library's own types.

use super::controller::{common, fields_of, overlay, MAX_DATA_POINTS};
use super::file::{ControllerTable, IntegratorTable};
use super::space::{no_attitude, setting, Controller3, Des3, SpaceFile, WithSpaceController};
use controllers::space::des::{check_richness3, grid3};
use controllers::space::{Des3Params, SpaceController, SpaceLaw, Vec3};
use controllers::{DesParams, Judged, ParamError};
use hybrid_core::param::{finite, positive};
use hybrid_core::SimConfig;

/// The keys of the recorded data, beside the gains.
const DATA_KEYS: [&str; 3] = ["grid_size", "grid_half_width", "data_points"];

/// The plane's DES keys that do not apply in space: the accelerated flows' gains (the flow in
/// space is first-order, (10.13)).
const IDLE_KEYS: [&str; 3] = ["stiffness", "damping", "nesterov_t0"];

/// Whether `k` is one of `keys`.
fn listed(keys: &[&str], k: &str) -> bool {
    keys.contains(&k)
}

fn within(e: ParamError) -> ParamError {
    e.within("controller")
}

/// `v` as a point [x, y, z] at `key`.
fn point3(v: &toml::Value, key: &str) -> Result<[f64; 3], ParamError> {
    let p: [f64; 3] =
        (v.clone().try_into()).map_err(|_| ParamError::new(key, "must be [x, y, z]"))?;
    finite(key, &p)?;
    Ok(p)
}

/// The gains: the plane's DES keys over their defaults, and `nav_center` in space (default the
/// origin); a key of the accelerated flows, or of no DES, is named.
fn gains(table: &toml::Table) -> Result<Des3Params, ParamError> {
    let mut plane = table.clone();
    plane.retain(|k, _| !listed(&DATA_KEYS, k));
    let nav = plane.remove("nav_center");
    let allowed = fields_of(&DesParams::default());
    if let Some(k) = plane
        .keys()
        .find(|k| !allowed.contains(k) || listed(&IDLE_KEYS, k))
    {
        let m = match listed(&IDLE_KEYS, k) {
            true => {
                "does not apply to DES in space, whose flow is first-order (docs/model.md (10.13))"
                    .to_string()
            }
            false => format!("unknown field `{k}` of controller kind = \"des\""),
        };
        return Err(ParamError::new(format!("controller.{k}"), m));
    }
    let plane: DesParams = overlay(&DesParams::default(), &plane).map_err(within)?;
    let nav_center = match &nav {
        Some(v) => Vec3::from(point3(v, "controller.nav_center")?),
        None => Vec3::zeros(),
    };
    let params = Des3Params { plane, nav_center };
    params.validate().map_err(within)?;
    Ok(params)
}

/// A whole number >= 2 at `key`.
fn size(v: &toml::Value, key: &str) -> Result<usize, ParamError> {
    (v.as_integer().filter(|n| *n >= 2).map(|n| n as usize))
        .ok_or_else(|| ParamError::new(key, "must be a whole number >= 2"))
}

/// Where the recorded points came from.
#[derive(Debug, Clone, Copy)]
enum Source {
    /// The list `data_points`.
    Points,
    /// The grid of this many points a side.
    Grid(usize),
}

impl Source {
    /// The key of `[controller]` that gave the points.
    fn key(self) -> &'static str {
        match self {
            Source::Points => "data_points",
            Source::Grid(_) => "grid_size",
        }
    }
}

/// The recorded points and where they came from: `data_points`, or else the grid of
/// `grid_size` (default m + 1) points a side over the cube of half-width `grid_half_width`
/// (default that of the cube inscribed in the ball) around its centre (10.17).
fn data(p: &Des3Params, table: &toml::Table) -> Result<(Vec<Vec3>, Source), ParamError> {
    let too_many = |key: &str, n: f64| {
        let m = format!("gives {n} recorded points; at most {MAX_DATA_POINTS}");
        ParamError::new(format!("controller.{key}"), m)
    };
    if let Some(v) = table.get("data_points") {
        let key = "controller.data_points";
        let list = v
            .as_array()
            .ok_or_else(|| ParamError::new(key, "must be a list of [x, y, z]"))?;
        if list.len() > MAX_DATA_POINTS {
            return Err(too_many("data_points", list.len() as f64));
        }
        let points: Result<Vec<Vec3>, _> = list
            .iter()
            .map(|z| point3(z, key).map(Vec3::from))
            .collect();
        return Ok((points?, Source::Points));
    }
    let n = match table.get("grid_size") {
        Some(v) => size(v, "controller.grid_size")?,
        None => p.order() + 1,
    };
    if (n as f64).powi(3) > MAX_DATA_POINTS as f64 {
        return Err(too_many("grid_size", (n as f64).powi(3)));
    }
    let half = match table.get("grid_half_width") {
        Some(v) => (v.as_float().or(v.as_integer().map(|i| i as f64)))
            .ok_or_else(|| ParamError::new("controller.grid_half_width", "must be a number"))?,
        None => p.default_grid_half_width(),
    };
    positive("controller.grid_half_width", half)?;
    Ok((grid3(p.nav_center, half, n), Source::Grid(n)))
}

/// The resolved gains: every key of the law with its value, the centre in space, and the data
/// as given (the points) or as resolved (the grid's size and half-width).
fn resolved(p: &Des3Params, table: &toml::Table, data: &[Vec3], source: Source) -> toml::Table {
    let mut t = toml::Table::try_from(p.plane).unwrap_or_default();
    t.retain(|k, _| k != "nav_center" && !listed(&IDLE_KEYS, k));
    let point = |v: &Vec3| toml::Value::Array(v.iter().map(|c| toml::Value::Float(*c)).collect());
    t.insert("nav_center".into(), point(&p.nav_center));
    match source {
        Source::Points => {
            let points = data.iter().map(point).collect();
            t.insert("data_points".into(), toml::Value::Array(points));
        }
        Source::Grid(n) => {
            let half = table.get("grid_half_width").cloned();
            let half = half.unwrap_or(toml::Value::Float(p.default_grid_half_width()));
            t.insert("grid_size".into(), toml::Value::Integer(n as i64));
            t.insert("grid_half_width".into(), half);
        }
    }
    t
}

/// Builds nothing: building the controller is the check.
struct Check;

impl WithSpaceController for Check {
    type Output = ();
    fn call<const N: usize, L>(self, _ctrl: &SpaceController<L>)
    where
        L: SpaceLaw<N> + Sync,
        SpaceController<L>: Judged<N>,
    {
    }
}

/// DES in space's controller, the resolved `[controller]` and the engine settings (dopri5 by
/// default, as in the plane). The law and its controller are built once here, so that every
/// check of theirs (the gains, the richness of the data (10.16), the start and the source
/// against the spheres) is made when the file is read.
pub(super) fn build(
    file: &SpaceFile,
    sim_of: impl FnOnce(&IntegratorTable, f64, Option<f64>) -> Result<SimConfig, ParamError>,
) -> Result<(Controller3, ControllerTable, SimConfig), ParamError> {
    no_attitude(file)?;
    let table = &file.controller.gains;
    let params = gains(table)?;
    let (data, source) = data(&params, table)?;
    check_richness3(&params, &data)
        .map_err(|e| ParamError::new(format!("controller.{}", source.key()), e.to_string()))?;
    let sim = sim_of(&file.integrator, file.t_final, None)?;
    let c = common(&file.controller, resolved(&params, table, &data, source))?;
    let des = Des3 {
        params,
        data,
        setting: setting(file, c.localization)?,
        start: Vec3::from(file.vehicle.start),
        q0: c.q0,
    };
    des.with_controller(Check)?;
    Ok((Controller3::Des(Box::new(des)), c.resolved, sim))
}
