//! The obstruction measured in space (docs/model.md §10.2, (10.7)): the smooth and the hybrid
//! point mass on the single sphere at (1, 0, 0) between the start (-0.5, 0, 0) and the source
//! (3, 0, 0), under the line-holding tube of size epsilon, each law's largest epsilon at which it
//! still converges bracketed by bisection, and the outcome at a few sizes:
//! `cargo run --release -p controllers --example space_limits`.

use controllers::space::{PointMass3Esc, Setting3, Signal3, SpaceController, Sphere, Vec3};
use controllers::{Localization, Mode, Outcome, OutcomeParams, ParamError, SensorMode};
use hybrid_core::{Integrator, SimConfig};

/// The pair's controller: known obstacles for the smooth law (as in the plane's pair), range
/// sensing for the hybrid law.
fn controller(
    localization: Localization,
    epsilon: f64,
    sim: &SimConfig,
) -> Result<SpaceController, ParamError> {
    let sphere = Sphere::new(Vec3::new(1.0, 0.0, 0.0), 0.1);
    let mut setting = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), vec![sphere]);
    setting.localization = localization;
    setting.perturbation.epsilon = epsilon;
    if localization == Localization::Smooth {
        setting.sensor.mode = SensorMode::Known;
    }
    let law = PointMass3Esc::new(Default::default(), &sim.integrator)?;
    SpaceController::new(law, setting, Vec3::new(-0.5, 0.0, 0.0), Mode::Below)
}

fn outcome(
    localization: Localization,
    epsilon: f64,
    sim: &SimConfig,
) -> Result<Outcome, ParamError> {
    let ctrl = controller(localization, epsilon, sim)?;
    Ok(controllers::run(&ctrl, sim, &OutcomeParams::default(), &mut ())?.0)
}

/// The largest epsilon in [lo, hi] at which the run converges, bracketed to `tol` (lo must
/// converge, hi must not).
fn limit(localization: Localization, sim: &SimConfig, tol: f64) -> Result<(f64, f64), ParamError> {
    let (mut lo, mut hi) = (0.0, 1.0);
    if outcome(localization, hi, sim)?.converged {
        return Ok((hi, f64::INFINITY));
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        match outcome(localization, mid, sim)?.converged {
            true => lo = mid,
            false => hi = mid,
        }
    }
    Ok((lo, hi))
}

fn main() -> Result<(), ParamError> {
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let sim = SimConfig::new(2500.0, Integrator::Rk4 { h });
    println!(
        "{:<8} {:>8} {:<14} {:>14} {:>8}",
        "law", "epsilon", "status", "final distance", "D2"
    );
    for (name, loc) in [
        ("smooth", Localization::Smooth),
        ("hybrid", Localization::Hybrid),
    ] {
        for epsilon in [0.0, 0.02, 0.1, 0.3] {
            let o = outcome(loc, epsilon, &sim)?;
            let status = o.status.as_str();
            let (d, d2) = (o.final_distance, o.jumps.d2);
            println!("{name:<8} {epsilon:>8} {status:<14} {d:>14.6} {d2:>8}");
        }
    }
    for (name, loc) in [
        ("smooth", Localization::Smooth),
        ("hybrid", Localization::Hybrid),
    ] {
        let (lo, hi) = limit(loc, &sim, 1e-3)?;
        println!("{name}: converges at epsilon = {lo:.4}, not at {hi:.4}");
    }
    Ok(())
}
