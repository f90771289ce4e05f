//! The status a run reports (docs/model.md §7): the same words for the same event whatever the
//! law and the integrator, and a collision as the first terminal event.

use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;
use std::path::Path;

fn outcome(text: &str) -> controllers::Outcome {
    let sc = scenario::parse(Path::new("status.toml"), text).unwrap();
    run_scenario(&sc, RunOptions::QUIET).unwrap().outcome
}

#[test]
fn a_perturbation_that_stops_being_finite_diverges_under_every_law() {
    // Finite at the start, not a number after t = 0.3 s.
    for (law, method) in [
        ("des", "dopri5"),
        ("hybrid_esc", "rk4"),
        ("hybrid_esc", "dopri5"),
    ] {
        let o = outcome(&format!(
            "t_final = 2.0\n[controller]\nkind = \"{law}\"\n[perturbation]\nepsilon = 1.0\n\
             shape = \"expression\"\ns1 = \"sqrt(0.3 - t)\"\ns2 = \"0\"\n[integrator]\n\
             method = \"{method}\"\n"
        ));
        assert_eq!(
            (o.status.as_str(), o.termination.as_str()),
            ("diverged", "non_finite"),
            "{law} with {method}: {o:?}"
        );
        assert!((o.t_end - 0.3).abs() < 1e-6, "{law} with {method}: {o:?}");
    }
}

#[test]
fn a_run_that_collides_is_collided_whatever_ends_it_after() {
    // Sampled at 5 Hz, the vehicle runs into the disc between samples; inside it, where J_q is
    // infinite, its state becomes non-finite.
    let o = outcome(
        "t_final = 3.0\n[vehicle]\nstart = [-0.5, 0.0]\n[controller]\nk = 0.05\n\
         [[obstacles]]\ncenter = [0.0, 0.0]\nradius = 0.1\n[sampling]\nrate = 5.0\n",
    );
    assert_eq!(o.termination.as_str(), "non_finite", "{o:?}");
    assert!(
        o.collided && o.min_clearance.is_some_and(|c| c < 0.0),
        "{o:?}"
    );
    assert_eq!(o.status.as_str(), "collided", "{o:?}");
}
