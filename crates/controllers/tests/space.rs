//! Source seeking in space (docs/model.md §10): the point mass past two spheres, its planar
//! restriction against the plane's run, and the checks of its setting. Long simulations:
//! run with `cargo test --release`.

use controllers::space::Field3;
use controllers::space::{
    PointMass3Esc, PointMass3Params, Setting3, Signal3, SpaceController, Sphere, Vec3,
};
use controllers::{
    run, HybridController, JumpKind, Localization, Logic, Mode, OutcomeParams, PointMassEsc,
    SensorMode, Status, Vec2,
};
use hybrid_core::{Observer, Sample, State};
use std::ops::ControlFlow;

use crate::common;
use crate::common::space::{kernel_and_lockstep_give_the_scalar_run, two_spheres};

/// The point mass in space from `start` to the source `target` past `obstacles`, with the
/// vertical amplitude `a_z`.
fn controller(obstacles: Vec<Sphere>, start: Vec3, target: Vec3, a_z: f64) -> SpaceController {
    let params = PointMass3Params {
        a_z,
        ..Default::default()
    };
    let law = PointMass3Esc::new(params, &common::rk4(1.0).integrator).unwrap();
    let setting = Setting3::new(Signal3::quadratic(target), obstacles);
    SpaceController::new(law, setting, start, Mode::Below).unwrap()
}

#[test]
fn the_straight_path_meets_both_spheres() {
    let (a, b) = (Vec3::new(-0.5, 0.5, 0.5), Vec3::new(3.0, 0.0, 0.0));
    for s in two_spheres() {
        let f = (s.center - a).dot(&(b - a)) / (b - a).norm_squared();
        let nearest = a + (b - a) * f.clamp(0.0, 1.0);
        assert!((nearest - s.center).norm() < 1e-12, "{s:?}");
    }
}

#[test]
fn passes_two_spheres_off_the_plane() {
    let start = Vec3::new(-0.5, 0.5, 0.5);
    let ctrl = controller(two_spheres(), start, Vec3::new(3.0, 0.0, 0.0), 0.01);
    let sim = common::rk4(2500.0);
    let (o, _) = controllers::run(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{o:?}");
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
    // Within 1 mm: a vertical dither at w / 2 would leave a bias of a / 2 in the x2 gradient
    // and the vehicle 2.5 mm off the source (docs/model.md §10.3).
    assert!(o.final_distance < 1e-3, "{o:?}");
    assert!(o.jumps.d1a >= 2, "both spheres detected: {:?}", o.jumps);
    assert!(o.jumps.d2 >= 1, "no mode switch: {:?}", o.jumps);
}

/// Every step's time and state folded into one number, with the steps counted: two runs
/// agree to the bit where their fingerprints do.
#[derive(Default)]
struct Fingerprint {
    hash: u64,
    steps: u64,
    jumps: Vec<(u64, JumpKind)>,
    /// Steps at which the vertical components were not where they started.
    moved_vertically: u64,
}

impl Fingerprint {
    fn fold<const K: usize>(&mut self, t: f64, xs: [f64; K]) {
        for v in std::iter::once(t).chain(xs) {
            self.hash = (self.hash ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
        self.steps += 1;
    }
}

/// The plane's run: (x1, x2, xi1, xi2).
struct Plane(Fingerprint);

impl Observer<4, Logic, JumpKind> for Plane {
    fn on_step(&mut self, s: Sample<'_, 4, Logic>) -> ControlFlow<()> {
        let x = s.x;
        self.0.fold(s.time.t, [x[0], x[1], x[2], x[3]]);
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 4, Logic>, _a: Sample<'_, 4, Logic>, e: &JumpKind) {
        self.0.jumps.push((b.time.t.to_bits(), *e));
    }
}

/// The run in space: (x1, x2, xi1, xi2), and whether x3 and xi3 stay at (z0, 0).
struct Space(Fingerprint, f64);

impl Observer<6, Logic, JumpKind> for Space {
    fn on_step(&mut self, s: Sample<'_, 6, Logic>) -> ControlFlow<()> {
        let x: &State<6> = s.x;
        self.0.fold(s.time.t, [x[0], x[1], x[3], x[4]]);
        if x[2] != self.1 || x[5] != 0.0 {
            self.0.moved_vertically += 1;
        }
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 6, Logic>, _a: Sample<'_, 6, Logic>, e: &JumpKind) {
        self.0.jumps.push((b.time.t.to_bits(), *e));
    }
}

/// docs/model.md §10.4: with a_z = 0 and the start, the source and every centre in the plane
/// x3 = z0, the run in space is the plane's run, step for step and bit for bit, jumps included.
#[test]
fn restricted_to_a_plane_it_is_the_plane_run() {
    let z0 = 0.25;
    let lift = |p: Vec2| Vec3::new(p[0], p[1], z0);
    let plane = common::two_obstacles();
    let spheres = plane.iter().map(|o| Sphere::new(lift(o.center), o.radius));
    let start = Vec2::new(-0.5, 0.5);
    let ctrl3 = controller(spheres.collect(), lift(start), Vec3::new(3.0, 0.0, z0), 0.0);
    let law = PointMassEsc::new(Default::default(), &common::rk4(1.0).integrator).unwrap();
    let ctrl2 = HybridController::new(law, common::setting(plane), start, Mode::Below).unwrap();

    let sim = common::rk4(2500.0);
    let params = OutcomeParams::default();
    let mut p = Plane(Fingerprint::default());
    let (o2, _) = run::<4, _, _>(&ctrl2, &sim, &params, &mut p).unwrap();
    let mut s = Space(Fingerprint::default(), z0);
    let (o3, _) = controllers::run(&ctrl3, &sim, &params, &mut s).unwrap();

    assert_eq!(o2.status, Status::Converged, "{o2:?}");
    assert!(
        p.0.jumps.len() >= 3,
        "the plane's run jumps: {:?}",
        p.0.jumps
    );
    assert_eq!(s.0.moved_vertically, 0);
    assert_eq!((s.0.steps, s.0.hash), (p.0.steps, p.0.hash));
    assert_eq!(s.0.jumps, p.0.jumps);
    assert_eq!(o3.jumps, o2.jumps);
    assert_eq!(o3.final_distance.to_bits(), o2.final_distance.to_bits());
    assert_eq!(o3.first_arrival, o2.first_arrival);
}

#[test]
fn bad_settings_name_their_key() {
    let (start, target) = (Vec3::new(-0.5, 0.5, 0.5), Vec3::new(3.0, 0.0, 0.0));
    let law = || PointMass3Esc::new(Default::default(), &common::rk4(1.0).integrator).unwrap();
    let fails = |setting: Setting3, start: Vec3| {
        SpaceController::new(law(), setting, start, Mode::Below).unwrap_err()
    };
    let setting = || Setting3::new(Signal3::quadratic(target), two_spheres());

    let e = fails(setting(), two_spheres()[0].center);
    assert_eq!(e.field, "vehicle.start");
    assert!(e.reason.contains("inside or on obstacles[0]"), "{e}");
    let near = two_spheres()[1].center + Vec3::new(0.0, 0.0, 0.15);
    let e = fails(setting(), near);
    assert!(e.reason.contains("within the sensor radius c0"), "{e}");
    let mut s = setting();
    s.signal.target = two_spheres()[1].center;
    assert_eq!(fails(s, start).field, "signal.target");
    let mut s = setting();
    s.barrier.delta = 0.1;
    let e = fails(s, start);
    assert_eq!(e.field, "barrier.delta");
    assert!(
        e.reason.contains("the sphere lies inside both wedges"),
        "{e}"
    );
    let mut s = setting();
    s.obstacles[1].radius = -0.1;
    assert_eq!(fails(s, start).field, "obstacles[1].radius");
    let mut s = setting();
    s.obstacles.push(s.obstacles[0]);
    assert_eq!(fails(s, start).field, "obstacles[2]");

    let bad = PointMass3Params {
        a_z: -0.01,
        ..Default::default()
    };
    let e = PointMass3Esc::new(bad, &common::rk4(1.0).integrator).unwrap_err();
    assert_eq!(e.field, "a_z");
}

/// The pair of docs/model.md §10.2: the single sphere at (1, 0, 0) in the straight path from
/// (-0.5, 0, 0) to the source (3, 0, 0), under the line-holding signal of (10.7) at
/// epsilon = 0.1. The smooth law (known obstacles) is held in front of the sphere; the hybrid
/// law (range sensing) passes it.
fn pair(localization: Localization, epsilon: f64) -> SpaceController {
    let sphere = Sphere::new(Vec3::new(1.0, 0.0, 0.0), 0.1);
    let mut ctrl = controller(
        vec![sphere],
        Vec3::new(-0.5, 0.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
        0.01,
    );
    let s = &mut ctrl.setting;
    s.localization = localization;
    s.perturbation.epsilon = epsilon;
    if localization == Localization::Smooth {
        s.sensor.mode = SensorMode::Known;
    }
    ctrl
}

#[test]
fn the_smooth_law_is_held_in_front_of_a_sphere_and_the_hybrid_law_passes() {
    let sim = common::rk4(2500.0);
    let params = OutcomeParams::default();
    let run = |ctrl: &SpaceController| controllers::run(ctrl, &sim, &params, &mut ()).unwrap().0;
    let smooth = run(&pair(Localization::Smooth, 0.1));
    eprintln!("smooth {smooth:?}");
    assert_eq!(smooth.status, Status::NotConverged, "{smooth:?}");
    // Held near x1 = 0.65, in front of the sphere: 2.35 from the source.
    assert!(
        smooth.final_distance > 2.2 && smooth.final_distance < 2.5,
        "{smooth:?}"
    );
    assert_eq!(smooth.first_arrival, None);
    let hybrid = run(&pair(Localization::Hybrid, 0.1));
    eprintln!("hybrid {hybrid:?}");
    assert_eq!(hybrid.status, Status::Converged, "{hybrid:?}");
    assert!(hybrid.min_clearance.unwrap() > 0.0, "{hybrid:?}");
    // Without the signal the smooth law gets past as well: the signal holds it.
    let free = run(&pair(Localization::Smooth, 0.0));
    assert_eq!(free.status, Status::Converged, "{free:?}");
}

/// docs/model.md §1.4 in space: each run's flow kernel, alone (`simulate_fused`) and four at a
/// time in lockstep, gives the run of the scalar flow map (`simulate`), step for step and bit
/// for bit: four lanes of the quadratic from different starts (the kernel's lanes in vector
/// code), and four different lanes (a Gaussian, the tube, the smooth law: lane by lane inside
/// the kernel).
#[test]
fn the_kernel_and_lockstep_give_the_scalar_run() {
    let target = Vec3::new(3.0, 0.0, 0.0);
    let starts = [
        (-0.5, 0.5, 0.5),
        (-0.5, 0.45, 0.5),
        (-0.6, 0.5, 0.4),
        (-0.5, 0.55, 0.55),
    ];
    let same: Vec<SpaceController> = starts
        .iter()
        .map(|&(x, y, z)| controller(two_spheres(), Vec3::new(x, y, z), target, 0.01))
        .collect();
    let mut mixed = vec![same[0].clone()];
    let mut gaussian = same[1].clone();
    gaussian.setting.signal.field = Field3::Gaussian {
        amplitude: 9.0,
        width: 2.0,
    };
    mixed.push(gaussian);
    mixed.push(pair(Localization::Smooth, 0.1));
    mixed.push(pair(Localization::Hybrid, 0.1));

    let sim = common::rk4(400.0);
    for batch in [same, mixed] {
        let jumps = kernel_and_lockstep_give_the_scalar_run(&batch, &sim);
        assert!(jumps >= 4, "the batch meets its spheres: {jumps} jumps");
    }
}
