//! The cost of a step in space (docs/model.md §10) against a step in the plane: the point mass
//! and the unicycle past the thesis's two obstacles, in the plane and lifted off it (§10.6),
//! through the library's runs, interleaved in the same repetitions.

use super::{median, BenchOptions};
use crate::{outln, Error};
use controllers::space::{
    PointMass3Esc, Setting3, Signal3, SpaceController, Sphere, Unicycle3Esc, Unicycle3Params, Vec3,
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

/// The unicycle in the plane (docs/model.md §6.2), and the unicycle in space (§10.7) in space
/// and restricted to the plane x3 = 0 (a_p = 0, the discs as spheres in that plane), with their
/// defaults.
struct Unicycles {
    plane: HybridController<UnicycleEsc>,
    space: SpaceController<Unicycle3Esc>,
    restricted: SpaceController<Unicycle3Esc>,
}

fn unicycles(sim: &SimConfig) -> Result<Unicycles, hybrid_core::ParamError> {
    let (s2, s3) = settings();
    let law = UnicycleEsc::new(Default::default(), DEFAULT_HEADING, &sim.integrator)?;
    let lift = |p: Vec2| Vec3::new(p[0], p[1], 0.0);
    let discs = s2
        .obstacles
        .iter()
        .map(|o| Sphere::new(lift(o.center), o.radius));
    let flat = Setting3::new(Signal3::quadratic(lift(s2.signal.target)), discs.collect());
    let plane = HybridController::new(law, s2, START, Mode::Below)?;
    let law = Unicycle3Esc::new(Default::default(), DEFAULT_HEADING, 0.0, &sim.integrator)?;
    let space = SpaceController::new(law, s3, START3, Mode::Below)?;
    let params = Unicycle3Params {
        a_pitch: 0.0,
        ..Default::default()
    };
    let law = Unicycle3Esc::new(params, DEFAULT_HEADING, 0.0, &sim.integrator)?;
    let restricted = SpaceController::new(law, flat, lift(START), Mode::Below)?;
    Ok(Unicycles {
        plane,
        space,
        restricted,
    })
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

/// ns per step of each run, in the plane and in space, and their ratios, for the point mass
/// (600 s runs at its RK4 step) and the unicycles (300 s at the 3-D unicycle's step, the same
/// for all three): the unicycle in space against the plane's and against its own restriction
/// to a plane, the same law in two dimensions; a tenth of that with `--quick`.
pub(super) fn figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let invalid = |e: hybrid_core::ParamError| Error::invalid("bench", 0, &e.field, e.reason);
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let sim = SimConfig::new(600.0 * t_scale, Integrator::Rk4 { h });
    let (p2, p3) = point_masses(&sim).map_err(invalid)?;
    let h = std::f64::consts::TAU / 2000.0 / 32.0;
    let sim_u = SimConfig::new(300.0 * t_scale, Integrator::Rk4 { h });
    let u = unicycles(&sim_u).map_err(invalid)?;
    let mut t: [Vec<f64>; 5] = Default::default();
    for _ in 0..opts.reps() {
        t[0].push(ns_per_step::<4, _>(&p2, &sim).map_err(invalid)?);
        t[1].push(ns_per_step::<6, _>(&p3, &sim).map_err(invalid)?);
        t[2].push(ns_per_step::<4, _>(&u.plane, &sim_u).map_err(invalid)?);
        t[3].push(ns_per_step::<6, _>(&u.restricted, &sim_u).map_err(invalid)?);
        t[4].push(ns_per_step::<6, _>(&u.space, &sim_u).map_err(invalid)?);
    }
    let [a, b, c, r, d] = t.map(|mut v| median(&mut v));
    outln!(
        out,
        "space, past two obstacles, one run at a time (point mass {} s, unicycle {} s):",
        sim.t_final,
        sim_u.t_final
    )?;
    let head = ("run", "ns/step", "x plane", "x restricted");
    outln!(
        out,
        "{:<40} {:>9} {:>9} {:>13}",
        head.0,
        head.1,
        head.2,
        head.3
    )?;
    let rows = [
        ("point mass, plane (discs)", a, Some(1.0), None),
        ("point mass, space (spheres)", b, Some(b / a), None),
        ("unicycle, plane (6.3)", c, Some(1.0), None),
        (
            "unicycle (10.8), restricted to a plane",
            r,
            Some(r / c),
            Some(1.0),
        ),
        (
            "unicycle (10.8), space (spheres)",
            d,
            Some(d / c),
            Some(d / r),
        ),
    ];
    let ratio = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    for (name, ns, x, y) in rows {
        let (x, y) = (ratio(x), ratio(y));
        outln!(out, "{name:<40} {ns:>9.1} {x:>9} {y:>13}")?;
    }
    Ok(())
}
