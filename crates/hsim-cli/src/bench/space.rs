//! The cost of a step in space (docs/model.md §10) against a step in the plane: the point mass
//! and the unicycle past the thesis's two obstacles, in the plane and lifted off it (§10.6),
//! through the library's runs, interleaved in the same repetitions.

use super::{median, BenchOptions};
use crate::{outln, Error};
use controllers::space::{
    PointMass3Esc, Setting3, Signal3, SpaceController, Sphere, Unicycle3Esc, Vec3,
};
use controllers::{run, HybridController, Judged, Mode, Obstacle, OutcomeParams, PointMassEsc};
use controllers::{Setting, Signal, Vec2};
use controllers::{UnicycleEsc, DEFAULT_HEADING};
use hybrid_core::{Integrator, SimConfig};
use std::io::Write;
use std::time::Instant;

/// The thesis's two obstacles (docs/model.md §2.2), and lifted off the plane (§10.6).
fn obstacles() -> (Vec<Obstacle>, Vec<Sphere>) {
    let plane = vec![
        Obstacle::fixed(Vec2::new(0.0, 3.0 / 7.0), 0.1),
        Obstacle::fixed(Vec2::new(1.75, 5.0 / 28.0), 0.1),
    ];
    let spheres = vec![
        Sphere::new(Vec3::new(0.0, 3.0 / 7.0, 3.0 / 7.0), 0.1),
        Sphere::new(Vec3::new(1.75, 5.0 / 28.0, 5.0 / 28.0), 0.1),
    ];
    (plane, spheres)
}

/// The settings of the two courses, from the start in the plane and in space.
fn settings() -> (Setting, Setting3) {
    let (plane, spheres) = obstacles();
    let s2 = Setting::new(Signal::default(), plane);
    let s3 = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), spheres);
    (s2, s3)
}

const START: Vec2 = Vec2::new(-0.5, 0.5);
const START3: Vec3 = Vec3::new(-0.5, 0.5, 0.5);

/// The point mass in the plane and in space.
fn point_masses(
    sim: &SimConfig,
) -> Result<(HybridController<PointMassEsc>, SpaceController), hybrid_core::ParamError> {
    let (s2, s3) = settings();
    let law = PointMassEsc::new(Default::default(), &sim.integrator)?;
    let c2 = HybridController::new(law, s2, START, Mode::Below)?;
    let law = PointMass3Esc::new(Default::default(), &sim.integrator)?;
    let c3 = SpaceController::new(law, s3, START3, Mode::Below)?;
    Ok((c2, c3))
}

/// The unicycle in the plane (docs/model.md §6.2) and in space (§10.7), with their defaults.
#[allow(clippy::type_complexity)]
fn unicycles(
    sim: &SimConfig,
) -> Result<(HybridController<UnicycleEsc>, SpaceController<Unicycle3Esc>), hybrid_core::ParamError>
{
    let (s2, s3) = settings();
    let law = UnicycleEsc::new(Default::default(), DEFAULT_HEADING, &sim.integrator)?;
    let c2 = HybridController::new(law, s2, START, Mode::Below)?;
    let law = Unicycle3Esc::new(Default::default(), DEFAULT_HEADING, 0.0, &sim.integrator)?;
    let c3 = SpaceController::new(law, s3, START3, Mode::Below)?;
    Ok((c2, c3))
}

/// ns per step of one run of `ctrl` under `sim`.
fn ns_per_step<const N: usize, S: Judged<N>>(
    ctrl: &S,
    sim: &SimConfig,
) -> Result<f64, hybrid_core::ParamError> {
    let t0 = Instant::now();
    let (o, _) = run::<N, _, _>(ctrl, sim, &OutcomeParams::default(), &mut ())?;
    Ok(t0.elapsed().as_secs_f64() / o.steps as f64 * 1e9)
}

/// ns per step of each run, in the plane and in space, and their ratio, for the point mass
/// (600 s runs at its RK4 step) and the unicycle (300 s at the 3-D unicycle's step, the same
/// for both); a tenth of that with `--quick`.
pub(super) fn figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let invalid = |e: hybrid_core::ParamError| Error::invalid("bench", 0, &e.field, e.reason);
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let sim = SimConfig::new(600.0 * t_scale, Integrator::Rk4 { h });
    let (p2, p3) = point_masses(&sim).map_err(invalid)?;
    let h = std::f64::consts::TAU / 2000.0 / 32.0;
    let sim_u = SimConfig::new(300.0 * t_scale, Integrator::Rk4 { h });
    let (u2, u3) = unicycles(&sim_u).map_err(invalid)?;
    let mut t: [Vec<f64>; 4] = Default::default();
    for _ in 0..opts.reps() {
        t[0].push(ns_per_step::<4, _>(&p2, &sim).map_err(invalid)?);
        t[1].push(ns_per_step::<6, _>(&p3, &sim).map_err(invalid)?);
        t[2].push(ns_per_step::<4, _>(&u2, &sim_u).map_err(invalid)?);
        t[3].push(ns_per_step::<6, _>(&u3, &sim_u).map_err(invalid)?);
    }
    let [a, b, c, d] = t.map(|mut v| median(&mut v));
    outln!(
        out,
        "space, past two obstacles, one run at a time (point mass {} s, unicycle {} s):",
        sim.t_final,
        sim_u.t_final
    )?;
    outln!(out, "{:<36} {:>10} {:>14}", "run", "ns/step", "x plane")?;
    let rows = [
        ("point mass, plane (discs)", a, 1.0),
        ("point mass, space (spheres)", b, b / a),
        ("unicycle, plane (6.2)", c, 1.0),
        ("unicycle, space (10.8)", d, d / c),
    ];
    for (name, ns, x) in rows {
        outln!(out, "{name:<36} {ns:>10.1} {x:>14.3}")?;
    }
    Ok(())
}
