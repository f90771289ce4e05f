//! DES in space (docs/model.md §10.8): the basis, its gradient and the projection on the ball;
//! the exact barrier gradient on the prisms; the richness check; the plane inside space; the
//! learned weights; and a run past the two spheres off the plane of §10.6.

use controllers::space::des::{check_richness3, grid3, Des3Law, Des3Params, MAX_WEIGHTS3};
use controllers::space::{
    with_des3_law, Setting3, Signal3, SpaceController, SpaceLaw, Sphere, Vec3, WithDes3Law,
};
use controllers::{
    Acceleration, BarrierModel, DesError, DesParams, DistanceKind, JumpKind, Localization, Logic,
    Mode, ObstacleId, Outcome, OutcomeParams, PoorData, Status,
};
use hybrid_core::{Dopri5Options, Integrator, Observer, Sample, SimConfig, State};
use std::ops::ControlFlow;

use crate::common;
use crate::common::space::two_spheres;

fn source() -> Vec3 {
    Vec3::new(3.0, 0.0, 0.0)
}

fn params(order: usize) -> Des3Params {
    Des3Params {
        plane: DesParams {
            order,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn setting(obstacles: Vec<Sphere>) -> Setting3 {
    Setting3::new(Signal3::quadratic(source()), obstacles)
}

/// The law of `p` on its default grid.
fn law<const N: usize>(p: Des3Params, s: &Setting3) -> Des3Law<N> {
    Des3Law::<N>::new(p, p.default_grid(), s).unwrap()
}

/// Dormand-Prince with steps of at most 0.05 s, as the plane's DES runs (tests/des.rs).
fn dopri5(t_final: f64) -> SimConfig {
    let opts = Dopri5Options {
        h_max: 0.05,
        ..Default::default()
    };
    SimConfig::new(t_final, Integrator::Dopri5(opts))
}

/// b(z)^T w.
fn model<const N: usize>(law: &Des3Law<N>, z: &Vec3, w: &[f64]) -> f64 {
    let mut b = [0.0; MAX_WEIGHTS3];
    law.basis(z, &mut b);
    b.iter().zip(w).map(|(a, b)| a * b).sum()
}

/// Central differences of `f` at z, step h.
fn fd(f: impl Fn(&Vec3) -> f64, z: &Vec3, h: f64) -> Vec3 {
    Vec3::from_fn(|c, _| {
        let e = Vec3::from_fn(|k, _| if k == c { h } else { 0.0 });
        (f(&(z + e)) - f(&(z - e))) / (2.0 * h)
    })
}

fn check_basis<const N: usize>(order: usize) {
    let p = params(order);
    let law = law::<N>(p, &setting(vec![]));
    let n = law.weights();
    assert_eq!(n, N - 3);
    // b(z_c) = (1, 0, ...); the first-degree monomials are the scaled coordinates.
    let mut b = [0.0; MAX_WEIGHTS3];
    law.basis(&Vec3::zeros(), &mut b);
    assert_eq!(b[0], 1.0);
    assert!(b[1..n].iter().all(|&x| x == 0.0), "{b:?}");
    let z = Vec3::new(0.7, -1.3, 0.4);
    law.basis(&z, &mut b);
    let u = z / p.scale();
    assert_eq!([b[1], b[2], b[3]], [u[0], u[1], u[2]]);
    let w: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37 + 0.2).sin()).collect();
    let g = law.gradient(&z, &w);
    let g_fd = fd(|v| model(&law, v, &w), &z, 1e-6);
    assert!((g - g_fd).norm() < 1e-7, "order {order}: {g:?} vs {g_fd:?}");
}

#[test]
fn the_basis_has_every_monomial_and_its_gradient_is_the_finite_differences() {
    check_basis::<7>(1);
    check_basis::<13>(2);
    check_basis::<23>(3);
}

#[test]
fn the_projection_is_onto_the_navigation_ball() {
    let mut p = params(2);
    p.nav_center = Vec3::new(1.0, -2.0, 0.5);
    p.plane.nav_radius = 4.0;
    let law = law::<13>(p, &setting(vec![]));
    let inside = Vec3::new(2.0, -1.0, 2.0);
    assert_eq!(law.project(&inside), inside);
    let far = Vec3::new(10.0, 5.0, -3.0);
    let q = law.project(&far);
    let (c, r) = (p.nav_center, 4.0);
    assert!(((q - c).norm() - r).abs() < 1e-12, "{q:?}");
    // On the ray from the centre through the point.
    let along = (far - c).normalize();
    assert!(((q - c) - along * r).norm() < 1e-12, "{q:?}");
}

fn stored(q: Mode) -> Logic {
    Logic {
        held: None,
        q,
        stored: Some(ObstacleId(0)),
        c: 0.1,
    }
}

/// The barrier gradient of `s` against central differences of its barrier term at `points`,
/// in both modes (points where B is finite and smooth).
fn check_barrier_gradient(s: &Setting3, points: &[Vec3]) {
    for q in [Mode::Below, Mode::Above] {
        let logic = stored(q);
        for x in points {
            let g = s.barrier_gradient(0.0, x, &logic);
            let g_fd = fd(|v| s.barrier_term(0.0, v, &logic), x, 1e-7);
            let tol = 1e-5 * (1.0 + g.norm());
            assert!((g - g_fd).norm() < tol, "{q:?} at {x:?}: {g:?} vs {g_fd:?}");
        }
    }
}

#[test]
fn the_barrier_gradient_is_that_of_the_barrier_term_on_the_prisms_and_the_ball() {
    let o = Sphere::new(Vec3::new(1.0, 0.0, 0.5), 0.1);
    let mut s = setting(vec![o]);
    // Outside both wedges (|x1 - r1| > |x2 - r2| + delta): within the slab, above and below it.
    let points = [
        Vec3::new(0.4, -0.3, 0.5),
        Vec3::new(1.6, 0.1, 0.55),
        Vec3::new(0.8, 0.0, 0.9),
        Vec3::new(1.8, -0.5, 0.1),
        Vec3::new(0.1, 0.6, 0.3),
        Vec3::new(0.5, 0.2, 0.62),
    ];
    check_barrier_gradient(&s, &points);
    s.barrier.distance = DistanceKind::Thesis;
    check_barrier_gradient(&s, &points);
    s.localization = Localization::Smooth;
    check_barrier_gradient(&s, &points);
    // Nothing stored, or farther than rho: no gradient; somewhere it is not zero.
    let mut free = stored(Mode::Below);
    free.stored = None;
    assert_eq!(s.barrier_gradient(0.0, &points[0], &free), Vec3::zeros());
    let far = Vec3::new(4.0, 0.0, 0.5);
    assert_eq!(
        s.barrier_gradient(0.0, &far, &stored(Mode::Below)),
        Vec3::zeros()
    );
    assert!(
        s.barrier_gradient(0.0, &points[0], &stored(Mode::Below))
            .norm()
            > 0.1
    );
}

#[test]
fn poor_data_is_rejected_with_the_rank_and_the_default_grid_is_rich() {
    let p = params(2);
    // A 5 x 5 grid in the plane z3 = 0: the quadratic's 6 planar monomials only.
    let flat: Vec<Vec3> = controllers::grid(controllers::Vec2::zeros(), 2.0, 5)
        .iter()
        .map(|q| Vec3::new(q[0], q[1], 0.0))
        .collect();
    let poor = PoorData {
        rank: 6,
        needed: 10,
        points: 25,
    };
    assert_eq!(check_richness3(&p, &flat), Err(poor));
    let e = Des3Law::<13>::new(p, flat, &setting(vec![])).unwrap_err();
    assert_eq!(e, DesError::PoorData(poor));
    for m in 1..=3 {
        let p = params(m);
        let grid = p.default_grid();
        assert_eq!(grid.len(), (m + 1).pow(3));
        assert_eq!(check_richness3(&p, &grid), Ok(()));
        // Every point within the navigation ball.
        assert!(grid.iter().all(|z| z.norm() < p.plane.nav_radius));
    }
    // A 2^3 grid is not rich enough for the quadratic: there u_c^2 is the same at every point,
    // so 1, u1^2, u2^2 and u3^2 are one column: rank 7 of 10.
    let small = grid3(Vec3::zeros(), 1.0, 2);
    let e = check_richness3(&p, &small).unwrap_err();
    assert_eq!((e.rank, e.needed), (7, 10));
}

#[test]
fn unsupported_variants_and_dimensions_name_their_key() {
    let s = setting(vec![]);
    let key = |p: Des3Params| match Des3Law::<13>::new(p, params(2).default_grid(), &s) {
        Err(DesError::Param(e)) => e.field,
        other => panic!("{other:?}"),
    };
    let mut p = params(2);
    p.plane.barrier = BarrierModel::Learned;
    assert_eq!(key(p), "barrier_model");
    let mut p = params(2);
    p.plane.acceleration = Acceleration::HeavyBall;
    assert_eq!(key(p), "acceleration");
    assert_eq!(key(params(4)), "order");
    let mut p = params(2);
    p.plane.gamma = 0.0;
    assert_eq!(key(p), "gamma");
    p = params(2);
    p.nav_center[2] = f64::NAN;
    assert_eq!(key(p), "nav_center");
    // The state dimension of another order.
    let e = Des3Law::<23>::new(params(2), params(2).default_grid(), &s).unwrap_err();
    assert!(
        matches!(e, DesError::Param(ref e) if e.field == "order"),
        "{e:?}"
    );
}

#[test]
fn the_order_picks_the_state_dimension_at_run_time() {
    struct Dimension;
    impl WithDes3Law for Dimension {
        type Output = (usize, usize, Vec<&'static str>);
        fn call<const N: usize>(self, law: Des3Law<N>) -> Self::Output {
            (N, law.weights(), law.state_names().to_vec())
        }
    }
    for (m, n) in [(1, 4), (2, 10), (3, 20)] {
        let p = params(m);
        let (dim, w, names) =
            with_des3_law(p, p.default_grid(), &setting(vec![]), Dimension).unwrap();
        assert_eq!((dim, w), (n + 3, n));
        assert_eq!(names[..4], ["x", "y", "z", "w0"]);
        assert_eq!(names.len(), n + 3);
    }
    let e = with_des3_law(params(5), vec![], &setting(vec![]), Dimension);
    assert!(matches!(e, Err(DesError::Param(ref e)) if e.field == "order"));
}

/// Counts the steps at which z3 or a weight of a monomial odd in z3 is not exactly 0.
struct OffThePlane<const N: usize> {
    odd: Vec<usize>,
    steps: u64,
    off: u64,
}

impl<const N: usize> Observer<N, Logic, JumpKind> for OffThePlane<N> {
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        self.steps += 1;
        if s.x[2] != 0.0 || self.odd.iter().any(|&i| s.x[3 + i] != 0.0) {
            self.off += 1;
        }
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, _b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, _e: &JumpKind) {}
}

/// The indices in the basis of the monomials odd in z3, for order m.
fn odd_in_z3(m: usize) -> Vec<usize> {
    let mut out = vec![];
    let mut i = 0;
    for d in 0..=m {
        for a in (0..=d).rev() {
            for b in (0..=d - a).rev() {
                if (d - a - b) % 2 == 1 {
                    out.push(i);
                }
                i += 1;
            }
        }
    }
    out
}

fn planar<const N: usize>(m: usize) -> (Outcome, u64, u64) {
    let spheres = common::two_obstacles()
        .iter()
        .map(|o| Sphere::new(Vec3::new(o.center[0], o.center[1], 0.0), o.radius))
        .collect();
    let s = setting(spheres);
    let law = law::<N>(params(m), &s);
    let ctrl = SpaceController::new(law, s, Vec3::new(-0.5, 0.5, 0.0), Mode::Below).unwrap();
    let mut obs = OffThePlane::<N> {
        odd: odd_in_z3(m),
        steps: 0,
        off: 0,
    };
    let (o, _) =
        controllers::run(&ctrl, &dopri5(60.0), &OutcomeParams::default(), &mut obs).unwrap();
    eprintln!("order {m} in the plane z3 = 0: {o:?}, {} steps", obs.steps);
    (o, obs.steps, obs.off)
}

/// docs/model.md §10.8, the plane inside space: with the source, the start, the spheres and the
/// navigation centre at z3 = 0 and the default grid (mirror pairs in z3), z3 and every weight of
/// a monomial odd in z3 stay exactly 0, at every order; the run passes the thesis's two
/// obstacles.
#[test]
fn restricted_to_the_plane_it_stays_there_and_passes_the_thesis_obstacles() {
    for (o, steps, off) in [planar::<7>(1), planar::<13>(2), planar::<23>(3)] {
        assert!(steps > 100);
        assert_eq!(off, 0, "{o:?}");
        assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
        assert!(o.jumps.d1a >= 1, "{o:?}");
    }
}

/// Without spheres, the quadratic's weights converge to J(z) = |z - x*|^2 and the vehicle to
/// the source.
#[test]
fn quadratic_weights_converge_to_the_signal() {
    let s = setting(vec![]);
    let law = law::<13>(params(2), &s);
    let ctrl = SpaceController::new(law, s, Vec3::new(-0.5, 0.5, 0.5), Mode::Below).unwrap();
    let (o, sol) =
        controllers::run(&ctrl, &dopri5(60.0), &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{o:?}");
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.final_distance < 1e-6, "{o:?}");
    let w = ctrl.law.unscaled_weights(&sol.x);
    // 9 - 6 z1 + z1^2 + z2^2 + z3^2, in the order 1, z1, z2, z3, z1^2, z1 z2, z1 z3, z2^2, z2 z3, z3^2.
    let truth = [9.0, -6.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0];
    for (a, b) in w.iter().zip(truth) {
        assert!((a - b).abs() < 1e-3, "weights {w:?}");
    }
}

/// docs/model.md §10.6 and §10.8: the quadratic DES law with the plane's defaults passes the
/// two spheres off the plane and converges.
#[test]
fn passes_two_spheres_off_the_plane() {
    let s = setting(two_spheres());
    let law = law::<13>(params(2), &s);
    let start = Vec3::new(-0.5, 0.5, 0.5);
    let ctrl = SpaceController::new(law, s, start, Mode::Below).unwrap();
    let (o, sol) =
        controllers::run(&ctrl, &dopri5(120.0), &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{o:?}, final position {:?}", &sol.x.as_slice()[..3]);
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
    assert!(o.jumps.d1a >= 1, "a sphere detected: {:?}", o.jumps);
    let _: State<13> = sol.x;
}
