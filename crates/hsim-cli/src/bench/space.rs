//! The cost of a step in space (docs/model.md §10) against a step in the plane: the point mass
//! past the thesis's two obstacles, in the plane and lifted off it (§10.6), through the
//! library's runs, interleaved in the same repetitions.

use super::{median, BenchOptions};
use crate::{outln, Error};
use controllers::space::{PointMass3Esc, Setting3, Signal3, SpaceController, Sphere, Vec3};
use controllers::{run, HybridController, Mode, Obstacle, OutcomeParams, PointMassEsc};
use controllers::{Setting, Signal, Vec2};
use hybrid_core::{Integrator, SimConfig};
use std::io::Write;
use std::time::Instant;

/// The two controllers: in the plane (docs/model.md §2.2) and in space (§10.6).
fn controllers(
    sim: &SimConfig,
) -> Result<(HybridController<PointMassEsc>, SpaceController), hybrid_core::ParamError> {
    let plane = vec![
        Obstacle::fixed(Vec2::new(0.0, 3.0 / 7.0), 0.1),
        Obstacle::fixed(Vec2::new(1.75, 5.0 / 28.0), 0.1),
    ];
    let law = PointMassEsc::new(Default::default(), &sim.integrator)?;
    let setting = Setting::new(Signal::default(), plane);
    let c2 = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below)?;
    let spheres = vec![
        Sphere::new(Vec3::new(0.0, 3.0 / 7.0, 3.0 / 7.0), 0.1),
        Sphere::new(Vec3::new(1.75, 5.0 / 28.0, 5.0 / 28.0), 0.1),
    ];
    let law = PointMass3Esc::new(Default::default(), &sim.integrator)?;
    let setting = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), spheres);
    let c3 = SpaceController::new(law, setting, Vec3::new(-0.5, 0.5, 0.5), Mode::Below)?;
    Ok((c2, c3))
}

/// ns per step of each run, in the plane and in space, and their ratio; 600 s runs (60 s with
/// `--quick`).
pub(super) fn figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let sim = SimConfig::new(600.0 * t_scale, Integrator::Rk4 { h });
    let invalid = |e: hybrid_core::ParamError| Error::invalid("bench", 0, &e.field, e.reason);
    let (c2, c3) = controllers(&sim).map_err(invalid)?;
    let params = OutcomeParams::default();
    let (mut plane, mut space) = (Vec::new(), Vec::new());
    for _ in 0..opts.reps() {
        let t0 = Instant::now();
        let (o, _) = run::<4, _, _>(&c2, &sim, &params, &mut ()).map_err(invalid)?;
        plane.push(t0.elapsed().as_secs_f64() / o.steps as f64 * 1e9);
        let t0 = Instant::now();
        let (o, _) = controllers::run(&c3, &sim, &params, &mut ()).map_err(invalid)?;
        space.push(t0.elapsed().as_secs_f64() / o.steps as f64 * 1e9);
    }
    let (plane, space) = (median(&mut plane), median(&mut space));
    outln!(
        out,
        "space, point mass past two obstacles, {} s, one run at a time:",
        sim.t_final
    )?;
    outln!(out, "{:<28} {:>10} {:>14}", "run", "ns/step", "x plane")?;
    outln!(out, "{:<28} {:>10.1} {:>14.3}", "plane (discs)", plane, 1.0)?;
    outln!(
        out,
        "{:<28} {:>10.1} {:>14.3}",
        "space (spheres)",
        space,
        space / plane
    )?;
    Ok(())
}
