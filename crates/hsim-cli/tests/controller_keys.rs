//! The keys a law accepts are its parameters' fields: a key of another law, or of DES under
//! another acceleration, "does not apply" (docs/scenario-format.md, `[controller]`).

use hsim::{scenario, Error};
use std::path::Path;

fn des(keys: &str) -> Result<scenario::Scenario, Error> {
    let text = format!("t_final = 1.0\n[controller]\nkind = \"des\"\n{keys}");
    scenario::parse(Path::new("des.toml"), &text)
}

#[test]
fn a_momentum_key_the_acceleration_does_not_use_does_not_apply() {
    for (keys, line, key, under) in [
        ("stiffness = 3.0\n", 4, "controller.stiffness", "\"none\""),
        (
            "acceleration = \"none\"\ndamping = 3.0\n",
            5,
            "controller.damping",
            "\"none\"",
        ),
        (
            "nesterov_t0 = 0.2\n",
            4,
            "controller.nesterov_t0",
            "\"none\"",
        ),
        (
            "acceleration = \"nesterov\"\ndamping = 3.0\n",
            5,
            "controller.damping",
            "\"nesterov\"",
        ),
        (
            "acceleration = \"heavy_ball\"\nnesterov_t0 = 0.2\n",
            5,
            "controller.nesterov_t0",
            "\"heavy_ball\"",
        ),
    ] {
        match des(keys) {
            Err(Error::Invalid { at, message }) => {
                assert_eq!((at.line, at.key.as_str()), (line, key), "{keys}: {message}");
                assert!(
                    message.contains(&format!(
                        "does not apply to controller kind = \"des\" with acceleration = {under}"
                    )),
                    "{message}"
                );
            }
            other => panic!("{keys}: {other:?}"),
        }
    }
}

#[test]
fn a_momentum_key_the_acceleration_uses_is_accepted() {
    for keys in [
        "acceleration = \"heavy_ball\"\nstiffness = 3.0\ndamping = 2.0\n",
        "acceleration = \"nesterov\"\nstiffness = 3.0\nnesterov_t0 = 0.2\n",
    ] {
        des(keys).unwrap_or_else(|e| panic!("{keys}: {e}"));
    }
}

#[test]
fn des_refuses_sampled_data_at_load_time_naming_its_kind() {
    match des("[sampling]\nrate = 20.0\n") {
        Err(Error::Invalid { at, message }) => {
            assert_eq!(
                (at.line, at.key.as_str()),
                (3, "controller.kind"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}
