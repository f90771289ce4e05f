//! JSON Schemas of the scenario and sweep formats (`hsim schema`, docs/scenario-format.md),
//! derived from the very types the loader deserialises, so that an editor's completion and
//! checks (Taplo, through a `#:schema` directive) follow the loader.

use crate::scenario::{ScenarioFile, SpaceFile};
use schemars::{JsonSchema, Schema};

/// A scenario file: in the plane, or in space where its points have three coordinates
/// (docs/scenario-format.md, "Scenarios in space").
#[derive(JsonSchema)]
#[schemars(untagged)]
#[allow(dead_code, clippy::large_enum_variant)] // only its schema is used: the loader reads each kind by its own type
enum AnyScenario {
    /// A scenario in the plane.
    Plane(ScenarioFile),
    /// A scenario in space.
    Space(SpaceFile),
}

/// Which format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A scenario file (`hsim run`).
    Scenario,
    /// A sweep file (`hsim sweep`).
    Sweep,
}

impl Format {
    /// The file the repository ships the schema in, under `docs/schemas/`.
    pub fn file_name(self) -> &'static str {
        match self {
            Format::Scenario => "scenario.schema.json",
            Format::Sweep => "sweep.schema.json",
        }
    }
}

/// The schema of `format`.
pub fn schema(format: Format) -> Schema {
    let mut s = match format {
        Format::Scenario => schemars::schema_for!(AnyScenario),
        Format::Sweep => crate::sweep::file_schema(),
    };
    let (title, doc) = match format {
        Format::Scenario => ("hsim scenario", "docs/scenario-format.md"),
        Format::Sweep => ("hsim sweep", "docs/sweeps.md"),
    };
    s.insert("title".into(), title.into());
    let description = format!("A file for {title}, as {doc} describes it");
    s.insert("description".into(), description.into());
    s
}

/// The schema as the shipped file holds it: pretty JSON and a final newline.
pub fn text(format: Format) -> String {
    // A Schema is a JSON value: it always serialises.
    let mut t = serde_json::to_string_pretty(&schema(format)).unwrap_or_default();
    t.push('\n');
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_schemas_are_what_hsim_schema_prints() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/schemas");
        for f in [Format::Scenario, Format::Sweep] {
            let shipped = std::fs::read_to_string(dir.join(f.file_name())).unwrap();
            assert_eq!(
                shipped,
                text(f),
                "docs/schemas/{} is stale: regenerate it with `hsim schema`",
                f.file_name()
            );
        }
    }

    #[test]
    fn the_schemas_close_every_table_and_know_every_law_key() {
        let s = schema(Format::Scenario).to_value();
        let defs = s["$defs"].as_object().unwrap();
        let controller = &defs["ControllerTable"];
        assert_eq!(controller["additionalProperties"], false);
        for key in [
            "omega",
            "k",
            "k1",
            "kappa",
            "gamma",
            "order",
            "grid_size",
            "q0",
        ] {
            assert!(
                controller["properties"].get(key).is_some(),
                "[controller] schema lacks {key}: {controller}"
            );
        }
        for table in [
            "VehicleTable",
            "IntegratorTable",
            "LogSpec",
            "Perturbation",
            "Vehicle3Table",
            "Signal3Table",
            "SphereTable",
            "TubeTable",
        ] {
            assert_eq!(defs[table]["additionalProperties"], false, "{table}");
        }
        let kinds = s["anyOf"].as_array().unwrap();
        assert_eq!(kinds.len(), 2, "the plane's and space's scenarios");
        let required = |i: usize| {
            let r = &defs[kinds[i]["$ref"]
                .as_str()
                .unwrap()
                .trim_start_matches("#/$defs/")];
            r["required"].clone()
        };
        assert_eq!(required(0), serde_json::json!(["t_final"]));
        assert_eq!(
            required(1),
            serde_json::json!(["t_final", "vehicle", "signal"])
        );
    }
}
