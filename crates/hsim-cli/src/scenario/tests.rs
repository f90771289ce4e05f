use super::*;
use hybrid_core::Integrator;

fn err_of(text: &str) -> (usize, String, String) {
    match parse(Path::new("s.toml"), text) {
        Err(Error::Invalid { at, message }) => (at.line, at.key, message),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

const BASE: &str = "t_final = 10.0\n\n[controller]\nomega = 1000.0\n\n[[obstacles]]\ncenter = [1.0, 0.0]\nradius = 0.1\n";

#[test]
fn defaults_fill_a_minimal_file() {
    let s = parse(Path::new("dir/min.toml"), "t_final = 5.0\n").unwrap();
    assert_eq!(s.name, "min");
    assert_eq!(s.plane().unwrap().start, Vec2::new(-0.5, 0.5));
    assert_eq!(s.plane().unwrap().setting.obstacles.len(), 0);
    match s.sim.integrator {
        Integrator::Rk4 { h } => {
            assert!((h - std::f64::consts::TAU / 1000.0 / 32.0).abs() < 1e-18)
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.log.rate, 100.0);
    assert_eq!(s.plane().unwrap().resolved.hysteresis.mu, 1.1);
    assert_eq!(
        s.plane().unwrap().resolved.controller.gains["k"].as_float(),
        Some(0.002)
    );
}

#[test]
fn toml_syntax_error_names_the_line() {
    let (line, key, msg) = err_of("t_final = 10.0\n[controller\nomega = 1.0\n");
    assert_eq!((line, key.as_str()), (2, "controller"));
    assert!(msg.contains("unclosed table"), "{msg}");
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
    match &s.plane().unwrap().controller {
        Controller::Des(p, data) => {
            assert_eq!((p.order, data.len()), (4, 25));
            assert!((p.scale() - 5.0 / 2f64.sqrt()).abs() < 1e-12);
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
