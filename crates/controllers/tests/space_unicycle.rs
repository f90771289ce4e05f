//! The unicycle in space (docs/model.md §10.7): constant speed, steered yaw and pitch, past two
//! spheres off the plane; its planar restriction; the checks of its gains. Long simulations: run
//! with `cargo test --release`.

use controllers::space::{
    Field3, Motion3, Setting3, Signal3, SpaceController, SpaceLaw, Sphere, Tube, Unicycle3Esc,
    Unicycle3Params, Vec3,
};
use controllers::{
    run, HybridController, JumpKind, Logic, Mode, Outcome, OutcomeParams, Status, UnicycleEsc,
    Vec2, DEFAULT_HEADING,
};
use hybrid_core::{Integrator, Observer, Sample, SimConfig, State};
use std::ops::ControlFlow;

use crate::common;
use crate::common::space::{kernel_and_lockstep_give_the_scalar_run, two_spheres};

/// RK4 at 32 steps per period of the default yaw dither (2000 rad/s), to `t_final`: the pitch
/// dither's period (w_p = 2w/3) is 48 steps, so both are read from tables.
fn rk4(t_final: f64) -> SimConfig {
    let h = std::f64::consts::TAU / Unicycle3Params::default().omega / 32.0;
    SimConfig::new(t_final, Integrator::Rk4 { h })
}

fn controller(
    params: Unicycle3Params,
    obstacles: Vec<Sphere>,
    start: Vec3,
    target: Vec3,
) -> SpaceController<Unicycle3Esc> {
    let law = Unicycle3Esc::new(params, DEFAULT_HEADING, 0.0, &rk4(1.0).integrator).unwrap();
    let setting = Setting3::new(Signal3::quadratic(target), obstacles);
    SpaceController::new(law, setting, start, Mode::Below).unwrap()
}

#[test]
fn the_flow_map_moves_at_the_forward_speed_along_the_attitude() {
    let p = Unicycle3Params::default();
    let ctrl = controller(p, vec![], Vec3::zeros(), Vec3::new(3.0, 0.0, 0.0));
    assert_eq!(
        ctrl.law.state_names(),
        ["x", "y", "z", "heading", "pitch", "nu"]
    );
    let (x0, d0) = ctrl.initial();
    assert_eq!(x0[5], 9.0, "nu(0) = J(x0)");
    for (t, psi, theta) in [(0.0, 0.1, 0.0), (0.37, -2.0, 0.6), (12.5, 3.0, -1.2)] {
        let x = State::<6>::from([0.1, 0.2, 0.3, psi, theta, 8.0]);
        let f = hybrid_core::HybridSystem::flow_map(&ctrl, t, &x, &d0);
        let dir = Vec3::new(
            theta.cos() * psi.cos(),
            theta.cos() * psi.sin(),
            theta.sin(),
        );
        let vel = Vec3::new(f[0], f[1], f[2]);
        assert!((vel - p.speed * dir).norm() < 1e-15, "{vel:?}");
        // (10.10): the washout is driven by xi = J - nu.
        let xi = (Vec3::new(0.1, 0.2, 0.3) - Vec3::new(3.0, 0.0, 0.0)).norm_squared() - 8.0;
        assert!((f[5] - p.h * xi).abs() < 1e-9);
    }
}

/// A run's positions and attitude: the steps, a fold of (t, x1, x2, psi, nu) and the jumps, and
/// whether x3 and the pitch stayed where they started.
struct Trace {
    hash: u64,
    steps: u64,
    jumps: Vec<(u64, JumpKind)>,
    z0: f64,
    left_the_plane: u64,
}

impl Trace {
    fn new(z0: f64) -> Self {
        Self {
            hash: 0,
            steps: 0,
            jumps: vec![],
            z0,
            left_the_plane: 0,
        }
    }
}

impl Observer<6, Logic, JumpKind> for Trace {
    fn on_step(&mut self, s: Sample<'_, 6, Logic>) -> ControlFlow<()> {
        let x = s.x;
        for v in [s.time.t, x[0], x[1], x[3], x[5]] {
            self.hash = (self.hash ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
        self.steps += 1;
        if x[2] != self.z0 || x[4] != 0.0 {
            self.left_the_plane += 1;
        }
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 6, Logic>, _a: Sample<'_, 6, Logic>, e: &JumpKind) {
        self.jumps.push((b.time.t.to_bits(), *e));
    }
}

/// The thesis's two obstacles and its start and source (docs/model.md §2.2) in the plane
/// x3 = z0, with the pitch channel off: the run, and its trace.
fn planar(z0: f64, t_final: f64) -> (Outcome, Trace) {
    let lift = |p: Vec2| Vec3::new(p[0], p[1], z0);
    let spheres = common::two_obstacles()
        .iter()
        .map(|o| Sphere::new(lift(o.center), o.radius))
        .collect();
    let params = Unicycle3Params {
        a_pitch: 0.0,
        ..Default::default()
    };
    let start = lift(Vec2::new(-0.5, 0.5));
    let ctrl = controller(params, spheres, start, Vec3::new(3.0, 0.0, z0));
    let mut trace = Trace::new(z0);
    let (o, _) =
        controllers::run(&ctrl, &rk4(t_final), &OutcomeParams::default(), &mut trace).unwrap();
    (o, trace)
}

/// docs/model.md §10.7: with the pitch channel off and everything in one horizontal plane, the
/// vehicle never leaves the plane (x3 and theta stay, to the bit), and the run is the same at
/// every height, step for step and bit for bit. It is the planar constant-speed steering law,
/// not the plane's forward-speed law (6.3), so against the plane's unicycle on the same
/// scenario only the outcomes compare: both pass both obstacles and converge.
#[test]
fn restricted_to_a_plane_it_stays_there_and_passes_the_thesis_obstacles() {
    let t_final = 600.0;
    let (o, trace) = planar(0.25, t_final);
    eprintln!("space, planar: {o:?}");
    assert_eq!(trace.left_the_plane, 0);
    let (o0, trace0) = planar(0.0, t_final);
    assert_eq!(
        (trace.steps, trace.hash, &trace.jumps),
        (trace0.steps, trace0.hash, &trace0.jumps)
    );
    assert_eq!(o.final_distance.to_bits(), o0.final_distance.to_bits());

    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
    assert!(o.jumps.d1a >= 2, "both obstacles detected: {:?}", o.jumps);

    let sim = common::rk4(2500.0);
    let law = UnicycleEsc::new(Default::default(), DEFAULT_HEADING, &sim.integrator).unwrap();
    let setting = common::setting(common::two_obstacles());
    let ctrl2 = HybridController::new(law, setting, Vec2::new(-0.5, 0.5), Mode::Below).unwrap();
    let (o2, _) = run::<4, _, _>(&ctrl2, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("plane, forward-speed law (6.3): {o2:?}");
    assert_eq!(o2.status, Status::Converged, "{o2:?}");
    assert!(o2.min_clearance.unwrap() > 0.0, "{o2:?}");
}

/// docs/model.md §10.6 with the unicycle in space and its defaults.
#[test]
fn passes_two_spheres_off_the_plane() {
    let start = Vec3::new(-0.5, 0.5, 0.5);
    let ctrl = controller(
        Default::default(),
        two_spheres(),
        start,
        Vec3::new(3.0, 0.0, 0.0),
    );
    let (o, sol) =
        controllers::run(&ctrl, &rk4(600.0), &OutcomeParams::default(), &mut ()).unwrap();
    eprintln!("{o:?}, final state {:?}", sol.x.as_slice());
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.0, "{o:?}");
    assert!(o.final_distance < 0.05, "{o:?}");
    assert!(o.jumps.d1a >= 2, "both spheres detected: {:?}", o.jumps);
    assert!(o.jumps.d2 >= 1, "no mode switch: {:?}", o.jumps);
}

/// docs/model.md §1.4 for the unicycle in space: its flow kernel, alone and four at a time in
/// lockstep, gives the scalar flow map's run, step for step and bit for bit, for four lanes
/// from different starts (the columns), four planar restrictions (pitch channel off, the
/// columns without it), and four different lanes: a Gaussian field, the tube, a moving sphere
/// and a planar restriction among lanes with the pitch on (lane by lane inside the kernel).
#[test]
fn the_kernel_and_lockstep_give_the_scalar_run() {
    let target = Vec3::new(3.0, 0.0, 0.0);
    let starts = [
        Vec3::new(-0.5, 0.5, 0.5),
        Vec3::new(-0.5, 0.45, 0.5),
        Vec3::new(-0.6, 0.5, 0.4),
        Vec3::new(-0.5, 0.55, 0.55),
    ];
    let d = Unicycle3Params::default;
    let at = |p: Unicycle3Params, s: Vec3| controller(p, two_spheres(), s, target);
    let same: Vec<_> = starts.iter().map(|&s| at(d(), s)).collect();
    let flat = Unicycle3Params {
        a_pitch: 0.0,
        ..d()
    };
    let planar: Vec<_> = starts.iter().map(|&s| at(flat, s)).collect();
    let mut gaussian = same[1].clone();
    gaussian.setting.signal.field = Field3::Gaussian {
        amplitude: 9.0,
        width: 2.0,
    };
    let mut tube = same[2].clone();
    tube.setting.perturbation = Tube {
        epsilon: 0.5,
        center: Vec3::new(0.6, 0.5, 0.5),
        half_width: 0.1,
    };
    let mut moving = same[3].clone();
    let drift = Motion3::Linear {
        velocity: Vec3::new(0.0, -0.002, 0.0),
        at: 0.0,
    };
    moving.setting.obstacles[0] = Sphere::moving(Vec3::new(0.0, 3.0 / 7.0, 3.0 / 7.0), 0.1, drift);
    let mixed = vec![gaussian, tube, moving, planar[0].clone()];
    let sim = rk4(60.0);
    for batch in [same, planar, mixed] {
        let jumps = kernel_and_lockstep_give_the_scalar_run(&batch, &sim);
        assert!(jumps >= 4, "the batch meets its spheres: {jumps} jumps");
    }
}

#[test]
fn bad_gains_name_their_key() {
    let h = rk4(1.0).integrator;
    let fails = |p: Unicycle3Params| Unicycle3Esc::new(p, 0.0, 0.0, &h).unwrap_err().field;
    let d = Unicycle3Params::default;
    let cases: [(Unicycle3Params, &str); 7] = [
        (Unicycle3Params { speed: 0.0, ..d() }, "speed"),
        (Unicycle3Params { omega: -1.0, ..d() }, "omega"),
        (Unicycle3Params { a: f64::NAN, ..d() }, "a"),
        (Unicycle3Params { c_g: 0.0, ..d() }, "c_g"),
        (
            Unicycle3Params {
                h: f64::INFINITY,
                ..d()
            },
            "h",
        ),
        (
            Unicycle3Params {
                a_pitch: -0.1,
                ..d()
            },
            "a_pitch",
        ),
        (
            Unicycle3Params {
                a_pitch: f64::NAN,
                ..d()
            },
            "a_pitch",
        ),
    ];
    for (p, key) in cases {
        assert_eq!(fails(p), key, "{p:?}");
    }
    assert!(Unicycle3Esc::new(
        Unicycle3Params {
            a_pitch: 0.0,
            ..d()
        },
        0.0,
        0.0,
        &h
    )
    .is_ok());
    let e = Unicycle3Esc::new(d(), f64::NAN, 0.0, &h).unwrap_err();
    assert_eq!(e.field, "heading");
    let e = Unicycle3Esc::new(d(), 0.0, f64::INFINITY, &h).unwrap_err();
    assert_eq!(e.field, "pitch");
}
