//! A point-mass hybrid ESC run past the two obstacles of docs/model.md §2, through the library
//! API: `cargo run --release -p controllers --example point_mass`.

use controllers::{run, HybridController, Mode, Obstacle, OutcomeParams, PointMassEsc, Setting};
use controllers::{Signal, Vec2};
use hybrid_core::{Integrator, SimConfig};

fn main() -> Result<(), controllers::ParamError> {
    let obstacles =
        [(0.0, 3.0 / 7.0), (1.75, 5.0 / 28.0)].map(|(x, y)| Obstacle::fixed(Vec2::new(x, y), 0.1));
    let h = std::f64::consts::TAU / 1000.0 / 32.0; // 32 RK4 steps per dither period
    let sim = SimConfig::new(2500.0, Integrator::Rk4 { h });
    let law = PointMassEsc::new(Default::default(), &sim.integrator)?; // Table A.1 gains
    let setting = Setting::new(Signal::default(), obstacles.to_vec());
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below)?;
    let (outcome, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ())?;
    println!(
        "{:?}: {:.6} m from the source, {} jumps",
        outcome.status,
        outcome.final_distance,
        outcome.jumps.total()
    );
    Ok(())
}
