//! Moving spheres in space (docs/model.md §10.9): where each motion puts the centre, the checks
//! of a moving sphere, the point mass past a sphere that crosses its path, a sphere with a
//! motion that does not move against the static one, a crossing between two steps, and the
//! kernel and lockstep against the scalar run with moving spheres.

use controllers::space::{
    Motion3, PointMass3Esc, PointMass3Params, Setting3, Signal3, SpaceController, Sphere, Vec3,
};
use controllers::{run, run_lockstep, JumpKind, LockstepRun, Logic, Mode, OutcomeParams, Status};
use hybrid_core::{F64x4, Observer, Sample, SimConfig};
use std::ops::ControlFlow;

use crate::common;
use crate::common::space::{kernel_and_lockstep_give_the_scalar_run, Fingerprint};

/// h of `common::rk4`: 32 steps per period of a 1000 rad/s dither.
const H: f64 = std::f64::consts::TAU / 1000.0 / 32.0;

/// The point mass (a_z = 0.01) from `start` to the source (3, 0, 0) among `spheres`.
fn controller(spheres: Vec<Sphere>, start: Vec3) -> SpaceController {
    let params = PointMass3Params {
        a_z: 0.01,
        ..Default::default()
    };
    let law = PointMass3Esc::new(params, &common::rk4(1.0).integrator).unwrap();
    let setting = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), spheres);
    SpaceController::new(law, setting, start, Mode::Below).unwrap()
}

/// The straight path's start (-0.5, 0, 0).
fn start() -> Vec3 {
    Vec3::new(-0.5, 0.0, 0.0)
}

/// Where the sphere crosses the straight path, and when.
const CROSSING: (f64, f64) = (1.0, 140.0);

/// A sphere of radius 0.1 crossing the straight path from start to source sideways at
/// 2 mm/s: at (1, 0, 0) at t = 140 s, about when the vehicle gets there.
fn crossing() -> Sphere {
    let (x1, at) = CROSSING;
    let motion = Motion3::Linear {
        velocity: Vec3::new(0.0, 0.002, 0.0),
        at,
    };
    Sphere::moving(Vec3::new(x1, 0.0, 0.0), 0.1, motion)
}

#[test]
fn each_motion_puts_the_centre_where_its_formula_says() {
    let c = Vec3::new(1.0, 2.0, 3.0);
    let still = Sphere::new(c, 0.1);
    assert_eq!(still.motion, Motion3::Static);
    assert!(!still.moves());
    for t in [0.0, 7.5, -2.0] {
        assert_eq!(still.center_at(t), c);
    }
    let v = Vec3::new(0.5, -0.25, 1.0);
    let line = Sphere::moving(
        c,
        0.1,
        Motion3::Linear {
            velocity: v,
            at: 2.0,
        },
    );
    assert!(line.moves());
    assert_eq!(line.center_at(2.0), c);
    assert_eq!(line.center_at(0.0), Vec3::new(0.0, 2.5, 1.0));
    assert_eq!(line.center_at(6.0), Vec3::new(3.0, 1.0, 7.0));
    assert_eq!(line.motion.speed(), v.norm());
    // A quarter turn a second, counter-clockwise seen from above, at the orbit centre's height.
    let o = Vec3::new(1.0, 0.0, 0.5);
    let orbit = Motion3::Orbit {
        center: o,
        radius: 2.0,
        rate: std::f64::consts::FRAC_PI_2,
        phase: 0.0,
    };
    let ring = Sphere::moving(Vec3::new(9.0, 9.0, 9.0), 0.1, orbit);
    // The orbit places the sphere: its `center` is where it is at t = 0.
    assert_eq!(ring.center, ring.center_at(0.0));
    for (t, want) in [
        (0.0, Vec3::new(3.0, 0.0, 0.5)),
        (1.0, Vec3::new(1.0, 2.0, 0.5)),
        (2.0, Vec3::new(-1.0, 0.0, 0.5)),
        (3.0, Vec3::new(1.0, -2.0, 0.5)),
    ] {
        assert!((ring.center_at(t) - want).norm() < 1e-15, "t = {t}");
        assert_eq!(ring.center_at(t)[2], 0.5);
    }
    assert_eq!(ring.motion.speed(), std::f64::consts::PI);
    // Clearances and the Body distance at the centre where it is.
    let x = Vec3::new(1.0, 2.5, 0.5);
    assert!((ring.clearance(1.0, &x) - 0.4).abs() < 1e-15);
    let b = controllers::Body::distance_sq(&ring, 1.0, &x);
    assert!((b - 0.25).abs() < 1e-14, "{b}");
}

#[test]
fn bad_motions_name_their_field() {
    let nan = f64::NAN;
    let orbit = |radius: f64, rate: f64| Motion3::Orbit {
        center: Vec3::new(1.0, 0.0, 0.0),
        radius,
        rate,
        phase: 0.0,
    };
    let line = |velocity: Vec3, at: f64| Motion3::Linear { velocity, at };
    let c = Vec3::new(1.0, 1.0, 0.0);
    for (motion, field) in [
        (orbit(nan, 1.0), "motion.radius"),
        (orbit(0.0, 1.0), "motion.radius"),
        (orbit(-1.0, 1.0), "motion.radius"),
        (orbit(0.5, nan), "motion.rate"),
        (orbit(0.5, f64::INFINITY), "motion.rate"),
        (orbit(2e9, 1.0), "motion.radius"),
        (line(Vec3::new(0.0, nan, 0.0), 0.0), "motion.velocity"),
        (line(Vec3::zeros(), f64::INFINITY), "motion.at"),
    ] {
        let e = Sphere::moving(c, 0.1, motion).validate().unwrap_err();
        assert_eq!(e.field, field, "{motion:?}: {e}");
    }
    // In a setting, under the sphere's key.
    let bad = Sphere::moving(c, 0.1, orbit(nan, 1.0));
    let s = Setting3::new(Signal3::quadratic(Vec3::new(3.0, 0.0, 0.0)), vec![bad]);
    assert_eq!(
        s.validate().unwrap_err().field,
        "obstacles[0].motion.radius"
    );
}

#[test]
fn a_run_refuses_a_sphere_that_leaves_the_computable_cube() {
    // At (1, 1, 1) at t = 0, rising 2e9 m by t = 10: refused before the run.
    let up = Motion3::Linear {
        velocity: Vec3::new(0.0, 0.0, 2e8),
        at: 0.0,
    };
    let ctrl = controller(
        vec![Sphere::moving(Vec3::new(1.0, 1.0, 1.0), 0.1, up)],
        start(),
    );
    assert!(ctrl.setting.spheres_move());
    assert!(ctrl.setting.validate_until(1.0).is_ok());
    let e = run(
        &ctrl,
        &common::rk4(10.0),
        &OutcomeParams::default(),
        &mut (),
    )
    .unwrap_err();
    assert_eq!(e.field, "obstacles[0].motion", "{e}");
    assert!(e.reason.contains("1e9"), "{e}");
}

/// The first D1a jump and the stored sphere's centre then, by the vehicle's position.
#[derive(Default)]
struct FirstDetection(Option<(f64, Vec3)>);

impl Observer<6, Logic, JumpKind> for FirstDetection {
    fn on_step(&mut self, _s: Sample<'_, 6, Logic>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 6, Logic>, _a: Sample<'_, 6, Logic>, e: &JumpKind) {
        if *e == JumpKind::D1a && self.0.is_none() {
            self.0 = Some((b.time.t, Vec3::new(b.x[0], b.x[1], b.x[2])));
        }
    }
}

/// The point mass past the crossing sphere, and past the same sphere standing at the crossing
/// point: both detected, jumped round and passed, both converged.
#[test]
fn passes_a_sphere_that_crosses_its_path() {
    let sim = common::rk4(1200.0);
    let params = OutcomeParams::default();
    let ctrl = controller(vec![crossing()], start());
    let mut seen = FirstDetection::default();
    let (o, _) = run(&ctrl, &sim, &params, &mut seen).unwrap();
    eprintln!("moving {o:?}");
    let (t, x) = seen.0.expect("the sphere is detected");
    let r = crossing().center_at(t);
    eprintln!("detected at t = {t}, vehicle {x:?}, sphere {r:?}");
    // Detected on the sensor's edge where the sphere is then, while it moves, well after t = 0.
    let gap = (x - r).norm() - 0.2;
    assert!(gap.abs() < 1e-6, "t = {t}, gap {gap}");
    assert!(t > 50.0, "t = {t}");
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
    assert!(o.jumps.d1a >= 1 && o.jumps.d3 >= 1, "{:?}", o.jumps);

    let still = controller(
        vec![Sphere::new(Vec3::new(CROSSING.0, 0.0, 0.0), 0.1)],
        start(),
    );
    let (s, _) = run(&still, &sim, &params, &mut ()).unwrap();
    eprintln!("static {s:?}");
    assert_eq!(s.status, Status::Converged, "{s:?}");
    assert!(s.min_clearance.unwrap() > 0.0, "{s:?}");
    assert!(s.jumps.d1a >= 1, "{:?}", s.jumps);
}

/// A linear motion of zero velocity is the static sphere: c + 0 (t - t_c) is c to the bit for
/// every finite t, so every step, jump and number of the outcome is the static run's, to the
/// bit. (It is not `moves()`: the outcome checks it as a static sphere; only the sets' quiet
/// region is off, which skips work, not steps.)
#[test]
fn a_linear_motion_at_rest_is_the_static_sphere_to_the_bit() {
    let c = Vec3::new(CROSSING.0, 0.0, 0.0);
    let rest = Motion3::Linear {
        velocity: Vec3::zeros(),
        at: 3.7,
    };
    let sim = common::rk4(300.0);
    let params = OutcomeParams::default();
    let mut outcomes = Vec::new();
    for sphere in [Sphere::new(c, 0.1), Sphere::moving(c, 0.1, rest)] {
        let ctrl = controller(vec![sphere], start());
        let mut f = Fingerprint::default();
        let (o, sol) = run(&ctrl, &sim, &params, &mut f).unwrap();
        outcomes.push((o, sol.x.map(f64::to_bits), f));
    }
    let (a, b) = (&outcomes[0], &outcomes[1]);
    eprintln!("static {:?}", a.0);
    assert!(
        a.2.jumps.len() >= 2,
        "the run meets the sphere: {:?}",
        a.2.jumps
    );
    assert_eq!(a.0, b.0);
    assert_eq!(
        a.0.min_clearance.map(f64::to_bits),
        b.0.min_clearance.map(f64::to_bits)
    );
    assert_eq!(a.0.final_distance.to_bits(), b.0.final_distance.to_bits());
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}

#[test]
fn a_sphere_that_passes_over_the_vehicle_between_two_steps_is_a_collision() {
    // Down through the vehicle's start at 1e4 m/s, 1.96 m a step: on the vehicle at t = 100.5 h,
    // midway between two steps, so that at every step it is at least 0.98 m away.
    let s = Vec3::new(-0.5, 0.5, 0.5);
    let down = Motion3::Linear {
        velocity: Vec3::new(0.0, 0.0, -1e4),
        at: 100.5 * H,
    };
    let ctrl = controller(vec![Sphere::moving(s, 0.1, down)], s);
    let (o, _) = run(
        &ctrl,
        &common::rk4(0.05),
        &OutcomeParams::default(),
        &mut (),
    )
    .unwrap();
    assert!(o.collided, "{o:?}");
    assert_eq!(o.status, Status::Collided);
    // The vehicle stays within its dithers' 0.01 m of the start: the centre passed that close.
    let depth = o.min_clearance.unwrap();
    assert!((-0.1..-0.08).contains(&depth), "{depth}");
    // The sensor did not see it (it was in range between steps only): no jump.
    assert_eq!(o.jumps.total(), 0);
}

#[test]
fn a_fast_sphere_that_passes_clear_of_the_vehicle_is_no_collision() {
    // The same crossing 0.25 m to the side of the start, and an orbit sweeping fast round it
    // 0.15 m clear of its surface: no collision, the clearance above 0.1.
    let s = Vec3::new(-0.5, 0.5, 0.5);
    let beside = Motion3::Linear {
        velocity: Vec3::new(0.0, 0.0, -1e4),
        at: 100.5 * H,
    };
    let orbit = Motion3::Orbit {
        center: s,
        radius: 0.5,
        rate: 4e3,
        phase: 0.0,
    };
    let spheres = vec![
        Sphere::moving(s + Vec3::new(0.25, 0.0, 0.0), 0.1, beside),
        Sphere::moving(Vec3::zeros(), 0.1, orbit),
    ];
    let ctrl = controller(spheres, s);
    let (o, _) = run(
        &ctrl,
        &common::rk4(0.05),
        &OutcomeParams::default(),
        &mut (),
    )
    .unwrap();
    assert!(!o.collided, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.1, "{o:?}");
}

/// Four runs with moving spheres: the crossing sphere from two starts, an orbit round the
/// crossing point, and the crossing sphere beside a static one.
fn moving_batch() -> Vec<SpaceController> {
    let orbit = Motion3::Orbit {
        center: Vec3::new(CROSSING.0, 0.0, 0.0),
        radius: 0.2,
        rate: 0.02,
        phase: 0.34,
    };
    vec![
        controller(vec![crossing()], start()),
        controller(vec![crossing()], Vec3::new(-0.5, 0.05, 0.05)),
        controller(vec![Sphere::moving(Vec3::zeros(), 0.1, orbit)], start()),
        controller(
            vec![crossing(), Sphere::new(Vec3::new(2.0, 0.3, 0.0), 0.1)],
            Vec3::new(-0.4, -0.05, 0.0),
        ),
    ]
}

/// docs/model.md §1.4 with moving spheres: each run's flow kernel, alone (`simulate_fused`)
/// and four at a time in lockstep (the lanes of the kernel's columns, each stored sphere where
/// it is at its lane's time), gives the run of the scalar flow map (`simulate`), step for step
/// and bit for bit; and `run_lockstep` gives `run`'s outcomes.
#[test]
fn the_kernel_and_lockstep_give_the_scalar_run_with_moving_spheres() {
    let batch = moving_batch();
    let sim = common::rk4(200.0);
    let jumps = kernel_and_lockstep_give_the_scalar_run(&batch, &sim);
    assert!(jumps >= 4, "the batch meets its spheres: {jumps} jumps");
    outcomes_in_lockstep(&batch, &sim);
}

/// `run_lockstep`'s outcomes are `run`'s, moving spheres and all.
fn outcomes_in_lockstep(batch: &[SpaceController], sim: &SimConfig) {
    let params = OutcomeParams::default();
    let runs = batch.iter().map(|c| LockstepRun {
        ctrl: c,
        sim,
        params,
        obs: (),
    });
    let mut lockstep = vec![None; batch.len()];
    run_lockstep::<6, 4, F64x4, _, _, _>(runs, |i, r| lockstep[i] = Some(r.unwrap().0));
    for (c, l) in batch.iter().zip(lockstep) {
        let (o, _) = run(c, sim, &params, &mut ()).unwrap();
        eprintln!("{o:?}");
        assert_eq!(l.as_ref(), Some(&o));
        assert_eq!(
            l.unwrap().min_clearance.map(f64::to_bits),
            o.min_clearance.map(f64::to_bits)
        );
    }
}
