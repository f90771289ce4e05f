//! The `[controller]` table: which law, its initial mode and its gains, checked against the
//! law's own parameter type, so that the keys a law accepts are exactly its parameters' fields.

use super::file::{ControllerKind, ControllerTable, VehicleKind};
use controllers::space::Unicycle3Params;
use controllers::{
    check_richness, grid, Acceleration, DesParams, Localization, Mode, ParamError, PointMassEsc,
    PointMassParams, UnicycleEsc, UnicycleParams, Vec2,
};
use controllers::{PhaseNoise, StochasticPointMassEsc, StochasticUnicycleEsc};
use hybrid_core::param::{finite, positive};
use hybrid_core::Integrator;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The law a scenario runs, built and checked.
#[derive(Debug, Clone, PartialEq)]
pub enum Controller {
    /// The point-mass ESC of docs/model.md §6.1 (hybrid, or smooth with
    /// [`Localization::Smooth`]).
    PointMass(PointMassEsc),
    /// The unicycle ESC of docs/model.md §6.2.
    Unicycle(UnicycleEsc),
    /// The point-mass ESC with a stochastic dither (docs/model.md §6.6).
    StochasticPointMass(StochasticPointMassEsc),
    /// The unicycle ESC with a stochastic dither (docs/model.md §6.6).
    StochasticUnicycle(StochasticUnicycleEsc),
    /// The DES law of docs/model.md §6.3 with its recorded points.
    Des(DesParams, Vec<Vec2>),
}

impl Controller {
    /// The law with the stochastic dither of `[dither]` (docs/model.md §6.6); DES, which has
    /// no dither, refuses it.
    pub fn with_phase_noise(self, noise: Option<PhaseNoise>) -> Result<Self, ParamError> {
        let Some(n) = noise else {
            return Ok(self);
        };
        match self {
            Controller::PointMass(l) => Ok(Controller::StochasticPointMass(l.with_phase_noise(n))),
            Controller::Unicycle(l) => Ok(Controller::StochasticUnicycle(l.with_phase_noise(n))),
            _ => Err(ParamError::new(
                "dither.phase_noise",
                "applies to hybrid_esc and smooth_esc: DES has no dither",
            )),
        }
    }
}

/// The keys of the DES recorded data, beside the law's gains.
#[derive(Debug, Clone, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct DesData {
    grid_size: Option<usize>,
    grid_half_width: Option<f64>,
    #[serde(with = "controllers::point_serde::option_list")]
    #[schemars(with = "Option<Vec<[f64; 2]>>")]
    data_points: Option<Vec<Vec2>>,
}

/// The gains of a law, parsed and with every default filled in.
pub(super) struct Gains {
    pub q0: Mode,
    pub localization: Localization,
    /// The law's parameters: `PointMass`, `Unicycle` or `Des` (built by [`Gains::law`]).
    params: Params,
    /// The resolved table, every key with its value.
    pub resolved: ControllerTable,
}

enum Params {
    PointMass(PointMassParams),
    Unicycle(UnicycleParams),
    Des(DesParams, DesData),
}

/// The keys a law accepts: its parameters' fields (and for DES its data keys).
fn allowed_keys(vehicle: VehicleKind, kind: ControllerKind) -> Result<Vec<String>, ParamError> {
    Ok(match (vehicle, kind) {
        (VehicleKind::Unicycle, ControllerKind::Des) => {
            return Err(ParamError::new(
                "controller.kind",
                "the DES law steers a point mass; use vehicle.kind = \"point_mass\"",
            ))
        }
        (VehicleKind::PointMass, ControllerKind::Des) => {
            let mut f = fields_of(&DesParams::default());
            f.extend(fields_of(&DesData::default()));
            f
        }
        (VehicleKind::PointMass, _) => fields_of(&PointMassParams::default()),
        (VehicleKind::Unicycle, _) => fields_of(&UnicycleParams::default()),
    })
}

/// The DES keys that do not apply under the table's `acceleration`: the accelerated flows'
/// gains without one, Nesterov's t0 to the heavy ball, the heavy ball's damping to Nesterov
/// (docs/model.md (6.7)). None where `acceleration` is not one of the names (its own error).
fn idle_des_keys(gains: &toml::Table) -> Option<(&'static [&'static str], String)> {
    let acceleration = match gains.get("acceleration") {
        None => Acceleration::default(),
        Some(v) => v.clone().try_into().ok()?,
    };
    let keys: &[&str] = match acceleration {
        Acceleration::None => &["stiffness", "damping", "nesterov_t0"],
        Acceleration::HeavyBall => &["nesterov_t0"],
        Acceleration::Nesterov => &["damping"],
    };
    let name = serde_json::to_value(acceleration).ok()?;
    Some((keys, format!("acceleration = {name}")))
}

/// Every key of `gains` is one the law accepts: a key of another law, or of DES under another
/// acceleration, "does not apply", any other key is unknown.
fn check_keys(
    vehicle: VehicleKind,
    kind: ControllerKind,
    gains: &toml::Table,
) -> Result<(), ParamError> {
    let allowed = allowed_keys(vehicle, kind)?;
    if kind == ControllerKind::Des {
        if let Some((idle, under)) = idle_des_keys(gains) {
            if let Some(k) = gains.keys().find(|k| idle.contains(&k.as_str())) {
                let m = format!("does not apply to controller kind = \"des\" with {under}");
                return Err(ParamError::new(format!("controller.{k}"), m));
            }
        }
    }
    let Some(k) = gains.keys().find(|k| !allowed.contains(k)) else {
        return Ok(());
    };
    let space_only = fields_of(&Unicycle3Params::default());
    if k == "a_z" || (space_only.contains(k) && !fields_of(&UnicycleParams::default()).contains(k))
    {
        let m = "applies to a scenario in space, whose points have three coordinates";
        return Err(ParamError::new(format!("controller.{k}"), m));
    }
    let of_some_law = [
        fields_of(&PointMassParams::default()),
        fields_of(&UnicycleParams::default()),
        fields_of(&DesParams::default()),
        fields_of(&DesData::default()),
    ]
    .iter()
    .any(|f| f.contains(k));
    let reason = if of_some_law {
        format!("does not apply to vehicle kind = \"{vehicle}\" with controller kind = \"{kind}\"")
    } else {
        format!(
            "unknown field `{k}`, expected one of `{}`",
            allowed.join("`, `")
        )
    };
    Err(ParamError::new(format!("controller.{k}"), reason))
}

impl Params {
    /// The law's parameters: its defaults with the given keys replaced.
    fn parse(
        vehicle: VehicleKind,
        kind: ControllerKind,
        gains: &toml::Table,
    ) -> Result<Self, ParamError> {
        Ok(match (vehicle, kind) {
            (_, ControllerKind::Des) => {
                let (data, gains): (toml::Table, toml::Table) = gains
                    .clone()
                    .into_iter()
                    .partition(|(k, _)| k.starts_with("grid_") || k == "data_points");
                let params = overlay(&DesParams::default(), &gains).map_err(within)?;
                Params::Des(params, overlay(&DesData::default(), &data).map_err(within)?)
            }
            (VehicleKind::PointMass, _) => {
                Params::PointMass(overlay(&PointMassParams::default(), gains).map_err(within)?)
            }
            (VehicleKind::Unicycle, _) => {
                Params::Unicycle(overlay(&UnicycleParams::default(), gains).map_err(within)?)
            }
        })
    }

    fn validate(&self) -> Result<(), ParamError> {
        match self {
            Params::PointMass(p) => p.validate(),
            Params::Unicycle(p) => p.validate(),
            Params::Des(p, _) => p.validate(),
        }
    }

    /// Every key with its value, for the log's record of the parameters.
    fn table(&self) -> toml::Table {
        let t = match self {
            Params::PointMass(p) => toml::Table::try_from(p),
            Params::Unicycle(p) => toml::Table::try_from(p),
            Params::Des(p, data) => toml::Table::try_from(p).map(|mut t| {
                t.extend(toml::Table::try_from(data).unwrap_or_default());
                t
            }),
        };
        t.unwrap_or_default()
    }
}

fn within(e: ParamError) -> ParamError {
    e.within("controller")
}

/// The field names of a parameter type, from its serialised defaults (optional fields
/// included).
pub(super) fn fields_of<P: Serialize>(defaults: &P) -> Vec<String> {
    match serde_json::to_value(defaults) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// `defaults` with every key of `given` replaced; a key whose value has the wrong type is
/// named.
pub(super) fn overlay<P: Serialize + DeserializeOwned>(
    defaults: &P,
    given: &toml::Table,
) -> Result<P, ParamError> {
    let base = toml::Table::try_from(defaults)
        .map_err(|e| ParamError::new("", format!("cannot record the defaults: {e}")))?;
    let with = |keys: &mut dyn Iterator<Item = (&String, &toml::Value)>| {
        let mut t = base.clone();
        for (k, v) in keys {
            t.insert(k.clone(), v.clone());
        }
        toml::Value::Table(t).try_into::<P>()
    };
    with(&mut given.iter()).map_err(|_| {
        // Find the key that does not fit, one at a time.
        let bad = given
            .iter()
            .find_map(|(k, v)| with(&mut std::iter::once((k, v))).err().map(|e| (k, e)));
        match bad {
            Some((k, e)) => ParamError::new(k.clone(), e.message().trim().to_string()),
            None => ParamError::new("", "the gains do not fit together"),
        }
    })
}

/// What `[controller]` gives beside the gains, in the plane and in space: the initial mode, the
/// localization of its kind, and the table resolved.
pub(super) struct Common {
    pub q0: Mode,
    pub localization: Localization,
    pub resolved: ControllerTable,
}

/// The initial mode and the localization of `[controller]`'s kind (smooth for `smooth_esc`,
/// hybrid otherwise), and the table resolved with `gains`, the law's every key.
pub(super) fn common(table: &ControllerTable, gains: toml::Table) -> Result<Common, ParamError> {
    let kind = table.kind.unwrap_or_default();
    let q0 = Mode::from_number(table.q0.unwrap_or(1)).map_err(within)?;
    let localization = match kind {
        ControllerKind::SmoothEsc => Localization::Smooth,
        _ => Localization::Hybrid,
    };
    let resolved = ControllerTable {
        kind: Some(kind),
        q0: Some(q0.number()),
        gains,
    };
    Ok(Common {
        q0,
        localization,
        resolved,
    })
}

impl Gains {
    /// Reads the table for `vehicle`; keys of another law are errors.
    pub fn parse(vehicle: VehicleKind, table: &ControllerTable) -> Result<Self, ParamError> {
        let kind = table.kind.unwrap_or_default();
        check_keys(vehicle, kind, &table.gains)?;
        let params = Params::parse(vehicle, kind, &table.gains)?;
        params.validate().map_err(within)?;
        let Common {
            q0,
            localization,
            resolved,
        } = common(table, params.table())?;
        Ok(Self {
            q0,
            localization,
            params,
            resolved,
        })
    }

    /// The point-mass law's gains (None for another law).
    pub fn point_mass(&self) -> Option<&PointMassParams> {
        match &self.params {
            Params::PointMass(p) => Some(p),
            _ => None,
        }
    }

    /// The dither frequency of a dithered law (None for DES).
    pub fn omega(&self) -> Option<f64> {
        match &self.params {
            Params::PointMass(p) => Some(p.omega),
            Params::Unicycle(p) => Some(p.omega),
            Params::Des(..) => None,
        }
    }

    /// The law, its dither tabulated for `integrator`; a unicycle starts with `heading`.
    pub fn law(&self, integrator: &Integrator, heading: f64) -> Result<Controller, ParamError> {
        match &self.params {
            Params::PointMass(p) => Ok(Controller::PointMass(
                PointMassEsc::new(*p, integrator).map_err(within)?,
            )),
            Params::Unicycle(p) => UnicycleEsc::new(*p, heading, integrator)
                .map(Controller::Unicycle)
                .map_err(|e| match e.field.as_str() {
                    "heading" => e.within("vehicle"),
                    _ => within(e),
                }),
            Params::Des(p, data) => {
                p.validate().map_err(within)?;
                let (points, key) = des_data(p, data)?;
                check_richness(p, &points)
                    .map_err(|e| ParamError::new(format!("controller.{key}"), e.to_string()))?;
                Ok(Controller::Des(*p, points))
            }
        }
    }
}

/// Most recorded DES points (the recorded-data term costs O(points n^2) to build).
pub const MAX_DATA_POINTS: usize = 100_000;

/// The recorded points and the key they came from.
fn des_data(p: &DesParams, d: &DesData) -> Result<(Vec<Vec2>, &'static str), ParamError> {
    let too_many = |key: &str, n: f64| {
        ParamError::new(
            format!("controller.{key}"),
            format!("gives {n} recorded points; at most {MAX_DATA_POINTS}"),
        )
    };
    if let Some(points) = &d.data_points {
        if points.len() > MAX_DATA_POINTS {
            return Err(too_many("data_points", points.len() as f64));
        }
        for z in points {
            finite("controller.data_points", z.as_slice())?;
        }
        return Ok((points.clone(), "data_points"));
    }
    let size = d.grid_size.unwrap_or(p.order + 1);
    if size < 2 {
        return Err(ParamError::new("controller.grid_size", "must be >= 2"));
    }
    if (size as f64).powi(2) > MAX_DATA_POINTS as f64 {
        return Err(too_many("grid_size", (size as f64).powi(2)));
    }
    let half = d.grid_half_width.unwrap_or(p.default_grid_half_width());
    positive("controller.grid_half_width", half)?;
    Ok((grid(p.nav_center, half, size), "grid_size"))
}

/// The schema of `[controller]`: `kind`, `q0` and the keys of every law's parameter type, so
/// that an editor completes them all; which of them apply to the file's vehicle and law is the
/// loader's check ("does not apply").
impl schemars::JsonSchema for ControllerTable {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ControllerTable".into()
    }

    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut props = serde_json::Map::new();
        let kind = g.subschema_for::<ControllerKind>();
        props.insert("kind".into(), kind.to_value());
        let q0 = serde_json::json!({
            "description": "Initial mode q(0): 1 passes obstacles below, 2 above (default 1)",
            "type": "integer",
            "enum": [1, 2]
        });
        props.insert("q0".into(), q0);
        let a_z = serde_json::json!({
            "description": "In space: amplitude of the vertical dither (m, default a; docs/model.md (10.4))",
            "type": "number"
        });
        props.insert("a_z".into(), a_z);
        let laws = [
            properties_of::<PointMassParams>(g),
            properties_of::<UnicycleParams>(g),
            properties_of::<Unicycle3Params>(g),
            properties_of::<DesParams>(g),
            properties_of::<DesData>(g),
        ];
        for (k, v) in laws.into_iter().flatten() {
            props.entry(k).or_insert(v);
        }
        // DES's points have two coordinates in the plane and three in space.
        let point = serde_json::json!({
            "type": "array", "items": { "type": "number" }, "minItems": 2, "maxItems": 3
        });
        let nav = "Centre z_c of the navigation disc, or in space ball (m, default the origin)";
        let mut nav_center = point.clone();
        nav_center["description"] = nav.into();
        props.insert("nav_center".into(), nav_center);
        let data_points = serde_json::json!({
            "description": "DES's recorded points z_k (default: the grid of grid_size)",
            "type": "array", "items": point
        });
        props.insert("data_points".into(), data_points);
        schemars::json_schema!({
            "description": "The law, its initial mode and its gains (docs/scenario-format.md)",
            "type": "object",
            "properties": props,
            "additionalProperties": false
        })
    }
}

/// The properties of a parameter type's schema.
fn properties_of<T: schemars::JsonSchema>(
    g: &mut schemars::SchemaGenerator,
) -> serde_json::Map<String, serde_json::Value> {
    T::json_schema(g)
        .get("properties")
        .and_then(|p| p.as_object())
        .cloned()
        .unwrap_or_default()
}
