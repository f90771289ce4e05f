//! The cost of a step in space (docs/model.md §10) against a step in the plane: the point mass,
//! the unicycle and DES past the thesis's two obstacles, in the plane and lifted off it
//! (§10.6), through the library's runs, interleaved in the same repetitions.

use super::{median, BenchOptions};
use crate::{outln, Error};
use controllers::space::des::weights_for_order3;
use controllers::space::{
    Des3Law, Des3Params, PointMass3Esc, Setting3, Signal3, SpaceController, Sphere, Unicycle3Esc,
    Unicycle3Params, Vec3,
};
use controllers::{
    run, weights_for_order, DesLaw, DesParams, HybridController, Judged, Mode, Obstacle,
    OutcomeParams, PointMassEsc,
};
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

/// DES of order 2 with the plane's default gains and data (docs/model.md §6.3: 6 weights, a
/// 3 x 3 grid) and in space (§10.8: 10 weights, a 3 x 3 x 3 grid), as the shipped
/// `des_quadratic_two_obstacles` and `des3_two_spheres` run them.
type DesPair = (HybridController<DesLaw<8>>, SpaceController<Des3Law<13>>);

fn des_pair() -> Result<DesPair, hybrid_core::ParamError> {
    let des = |e: controllers::DesError| hybrid_core::ParamError::new("des", e.to_string());
    let (s2, s3) = settings();
    let p2 = DesParams::default();
    let law = DesLaw::<8>::new(p2, p2.default_grid(), &s2).map_err(des)?;
    let c2 = HybridController::new(law, s2, START, Mode::Below)?;
    let p3 = Des3Params::default();
    let law = Des3Law::<13>::new(p3, p3.default_grid(), &s3).map_err(des)?;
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

/// ns per step of each run, in the plane and in space, and their ratios, for the point mass
/// (600 s runs at its RK4 step) and the unicycles (300 s at the 3-D unicycle's step, the same
/// for all three): the unicycle in space against the plane's and against its own restriction
/// to a plane, the same law in two dimensions; DES (120 s at RK4's h = 1 ms, in place of the
/// shipped files' dopri5, so that both take the same steps) per step and per weight; a tenth of
/// that with `--quick`.
pub(super) fn figures(opts: &BenchOptions, t_scale: f64, out: &mut dyn Write) -> Result<(), Error> {
    let invalid = |e: hybrid_core::ParamError| Error::invalid("bench", 0, &e.field, e.reason);
    let h = std::f64::consts::TAU / 1000.0 / 32.0;
    let sim = SimConfig::new(600.0 * t_scale, Integrator::Rk4 { h });
    let (p2, p3) = point_masses(&sim).map_err(invalid)?;
    let h = std::f64::consts::TAU / 2000.0 / 32.0;
    let sim_u = SimConfig::new(300.0 * t_scale, Integrator::Rk4 { h });
    let u = unicycles(&sim_u).map_err(invalid)?;
    let sim_d = SimConfig::new(120.0 * t_scale, Integrator::Rk4 { h: 1e-3 });
    let (d2, d3) = des_pair().map_err(invalid)?;
    let n2 = weights_for_order(DesParams::default().order);
    let n3 = weights_for_order3(Des3Params::default().order());
    let (des2, des3) = (
        format!("DES (6.4), plane (discs), {n2} weights"),
        format!("DES (10.13), space (spheres), {n3} weights"),
    );
    let mut t: [Vec<f64>; 7] = Default::default();
    for _ in 0..opts.reps() {
        t[0].push(ns_per_step::<4, _>(&p2, &sim).map_err(invalid)?);
        t[1].push(ns_per_step::<6, _>(&p3, &sim).map_err(invalid)?);
        t[2].push(ns_per_step::<4, _>(&u.plane, &sim_u).map_err(invalid)?);
        t[3].push(ns_per_step::<6, _>(&u.restricted, &sim_u).map_err(invalid)?);
        t[4].push(ns_per_step::<6, _>(&u.space, &sim_u).map_err(invalid)?);
        t[5].push(ns_per_step::<8, _>(&d2, &sim_d).map_err(invalid)?);
        t[6].push(ns_per_step::<13, _>(&d3, &sim_d).map_err(invalid)?);
    }
    let [a, b, c, r, d, e, f] = t.map(|mut v| median(&mut v));
    outln!(
        out,
        "space, past two obstacles, one run at a time (point mass {} s, unicycle {} s, DES {} s):",
        sim.t_final,
        sim_u.t_final,
        sim_d.t_final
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
        (des2.as_str(), e, Some(1.0), None),
        (des3.as_str(), f, Some(f / e), None),
    ];
    let ratio = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    for (name, ns, x, y) in rows {
        let (x, y) = (ratio(x), ratio(y));
        outln!(out, "{name:<40} {ns:>9.1} {x:>9} {y:>13}")?;
    }
    let (w2, w3) = (e / n2 as f64, f / n3 as f64);
    outln!(
        out,
        "DES per weight: plane {w2:.1} ns, space {w3:.1} ns, x plane {:.3}",
        w3 / w2
    )?;
    Ok(())
}
