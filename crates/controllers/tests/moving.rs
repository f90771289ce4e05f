//! Moving obstacles (docs/model.md §2.1): sensing, barrier and event location follow the
//! obstacle's position at the current time.

use crate::common;

use controllers::{
    run, HybridController, JumpKind, Logic, Mode, Motion, Obstacle, ObstacleId, OutcomeParams,
    PointMassEsc, PointMassParams, Sensor, Vec2,
};
use hybrid_core::{Observer, Sample};
use std::ops::ControlFlow;

/// An obstacle moving down the line x = 1 at 0.1 m/s, at (1, 0) at t = 10 s.
fn falling() -> Obstacle {
    Obstacle {
        center: Vec2::new(1.0, 0.0),
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -0.1),
            at: 10.0,
        },
    }
}

#[test]
fn sensing_sees_a_moving_obstacle_exactly_while_it_is_in_range() {
    let s = common::setting(vec![falling()]);
    let x = Vec2::new(1.0, 0.25);
    // r(t) = (1, -0.1 (t - 10)): |x - r(t)| <= c0 + b = 0.2 for t in [5.5, 9.5].
    assert!((s.obstacles[0].position(5.5)[1] - 0.45).abs() < 1e-12);
    let fresh = Logic::initial(Mode::Above, &Sensor::default()); // passing above: no D2
    for (t, want) in [
        (5.45, None),
        (5.55, Some(JumpKind::D1a)),
        (9.45, Some(JumpKind::D1a)),
        (9.55, None),
    ] {
        assert_eq!(s.jump_kind(t, &x, &fresh), want, "t = {t}");
    }
    // Stored at t = 6; forgotten (D3) once |x - r| > release c0 + b = 0.3, after t = 10.5.
    let stored = s.jump(6.0, JumpKind::D1a, &x, &fresh);
    assert_eq!(stored.stored, Some(ObstacleId(0)));
    assert_eq!(s.jump_kind(10.45, &x, &stored), None);
    assert_eq!(s.jump_kind(10.55, &x, &stored), Some(JumpKind::D3));
    // The clearance is to the disc where it is: 0.15 at t = 10, 0.05 at t = 9.
    assert!((s.clearance(10.0, &x) - 0.15).abs() < 1e-12);
    assert!((s.clearance(9.0, &x) - 0.05).abs() < 1e-12);
}

#[test]
fn the_barrier_is_built_round_the_obstacle_where_it_is() {
    let orbit = Obstacle {
        center: Vec2::zeros(),
        radius: 0.1,
        motion: Motion::Orbit {
            center: Vec2::new(1.0, 0.0),
            radius: 0.5,
            rate: 0.2,
            phase: 0.3,
        },
    };
    let moving = common::setting(vec![orbit.clone()]);
    let logic = Logic {
        held: None,
        q: Mode::Above,
        stored: Some(ObstacleId(0)),
        c: 0.1,
    };
    let m = Vec2::new(1.2, 0.3);
    for t in [0.0, 2.0, 7.5] {
        // The same disc standing where the orbit has it at t.
        let still = common::setting(vec![Obstacle::fixed(orbit.position(t), 0.1)]);
        let (a, b) = (
            moving.barrier_term(t, &m, Mode::Above, &logic),
            still.barrier_term(t, &m, Mode::Above, &logic),
        );
        assert_eq!(a, b, "t = {t}");
    }
    // It moves: the term differs between two times.
    assert_ne!(
        moving.barrier_term(0.0, &m, Mode::Above, &logic),
        moving.barrier_term(2.0, &m, Mode::Above, &logic)
    );
}

/// The vehicle's position and the obstacle's at every D1a jump.
#[derive(Default)]
struct Detections(Vec<(f64, Vec2)>);

impl Observer<4, Logic, JumpKind> for Detections {
    fn on_step(&mut self, _end: Sample<'_, 4, Logic>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, 4, Logic>, _a: Sample<'_, 4, Logic>, e: &JumpKind) {
        if *e == JumpKind::D1a {
            self.0.push((b.time.t, Vec2::new(b.x[0], b.x[1])));
        }
    }
}

#[test]
fn a_run_detects_a_moving_obstacle_on_the_moving_edge_of_the_sensor() {
    // The obstacle comes down onto the vehicle's path faster than the vehicle moves: the D1a
    // jump is located where the obstacle's disc meets the sensor disc at that instant.
    let ob = Obstacle {
        center: Vec2::new(-0.2, 0.5),
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -0.05),
            at: 4.0,
        },
    };
    let sim = common::rk4(8.0);
    let law = PointMassEsc::new(PointMassParams::default(), &sim.integrator).unwrap();
    let setting = common::setting(vec![ob.clone()]);
    let ctrl = HybridController::new(law, setting, Vec2::new(-0.3, 0.3), Mode::Below).unwrap();
    let mut seen = Detections::default();
    run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut seen).unwrap();
    assert!(!seen.0.is_empty(), "no D1a");
    let (t, x) = seen.0[0];
    // |x - r(t)| = c0 + b to the event tolerance times the relative speed (under 11 m/s).
    let gap = (x - ob.position(t)).norm() - 0.2;
    assert!(gap.abs() < 1e-7, "t = {t}, gap {gap}");
    // The obstacle started 0.7 above the sensor's reach: seen well after t = 0, while moving.
    assert!(t > 1.0 && t < 8.0, "t = {t}");
}

/// h of `common::rk4`: 32 steps per period of a 1000 rad/s dither.
const H: f64 = std::f64::consts::TAU / 1000.0 / 32.0;

#[test]
fn an_obstacle_that_crosses_the_vehicle_between_two_steps_is_a_collision() {
    // Down through the vehicle's start at 1e4 m/s, 1.96 m a step: on the vehicle at t = 100.5 h,
    // midway between two steps, so that at every step it is at least 0.98 m away.
    let start = Vec2::new(-0.5, 0.5);
    let fast = Obstacle {
        center: start,
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -1e4),
            at: 100.5 * H,
        },
    };
    let sim = common::rk4(0.05);
    let law = PointMassEsc::new(PointMassParams::default(), &sim.integrator).unwrap();
    let ctrl = HybridController::new(law, common::setting(vec![fast]), start, Mode::Below).unwrap();
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    assert!(o.collided, "{o:?}");
    assert_eq!(o.status, controllers::Status::Collided);
    // The vehicle stays within its dither's 0.01 m of the start: the centre passed that close.
    let depth = o.min_clearance.unwrap();
    assert!((-0.1..-0.08).contains(&depth), "{depth}");
    // The sensor did not see it (it was in range between steps only): no jump.
    assert_eq!(o.jumps.total(), 0);
}

#[test]
fn a_fast_obstacle_that_passes_clear_of_the_vehicle_is_no_collision() {
    // The same crossing 0.15 m to the side of the start, and an orbit and a path sweeping
    // fast round it at 0.15 m from its surface: no collision, the clearance is the steps'.
    let start = Vec2::new(-0.5, 0.5);
    let beside = Obstacle {
        center: start + Vec2::new(0.25, 0.0),
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(0.0, -1e4),
            at: 100.5 * H,
        },
    };
    let orbit = Obstacle {
        center: Vec2::zeros(),
        radius: 0.1,
        motion: Motion::Orbit {
            center: start,
            radius: 0.5,
            rate: 4e3,
            phase: 0.0,
        },
    };
    let square = [(-1.0, 0.0), (0.0, 0.0), (0.0, 1.0), (-1.0, 1.0)];
    let waypoints = square.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    let path = Obstacle {
        center: Vec2::zeros(),
        radius: 0.1,
        motion: Motion::Path(controllers::Polyline::new(waypoints, 3e3, 0.0).unwrap()),
    };
    let sim = common::rk4(0.05);
    let setting = common::setting(vec![beside, orbit, path]);
    let law = PointMassEsc::new(PointMassParams::default(), &sim.integrator).unwrap();
    let ctrl = HybridController::new(law, setting, start, Mode::Below).unwrap();
    let (o, _) = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap();
    assert!(!o.collided, "{o:?}");
    assert!(o.min_clearance.unwrap() > 0.1, "{o:?}");
}

#[test]
fn a_run_refuses_an_obstacle_that_leaves_the_computable_plane() {
    // At (1, 1) at t = 0 and 2e9 m away at t = 10: refused by the library's run, as by a
    // scenario file.
    let far = Obstacle {
        center: Vec2::new(1.0, 1.0),
        radius: 0.1,
        motion: Motion::Linear {
            velocity: Vec2::new(2e8, 0.0),
            at: 0.0,
        },
    };
    let sim = common::rk4(10.0);
    let law = PointMassEsc::new(PointMassParams::default(), &sim.integrator).unwrap();
    let ctrl = HybridController::new(
        law,
        common::setting(vec![far]),
        Vec2::new(-0.5, 0.5),
        Mode::Below,
    )
    .unwrap();
    let e = run::<4, _, _>(&ctrl, &sim, &OutcomeParams::default(), &mut ()).unwrap_err();
    assert_eq!(e.field, "obstacles[0].motion", "{e}");
    assert!(e.reason.contains("1e9"), "{e}");
}

#[test]
fn a_bad_orbit_names_its_own_field() {
    // The orbit places the obstacle itself: its bad rate is the rate's error, not the centre's.
    for (rate, radius, field) in [
        (f64::NAN, 0.5, "motion.rate"),
        (f64::INFINITY, 0.5, "motion.rate"),
        (1.0, f64::NAN, "motion.radius"),
    ] {
        let motion = Motion::Orbit {
            center: Vec2::new(1.0, 0.0),
            radius,
            rate,
            phase: 0.0,
        };
        let o = Obstacle {
            center: motion.position(Vec2::zeros(), 0.0),
            radius: 0.1,
            motion,
        };
        assert_eq!(o.validate().unwrap_err().field, field);
    }
}

#[test]
fn a_long_path_is_where_a_scan_of_its_segments_says() {
    // 60,000 waypoints round a circle of radius 1, unevenly spaced, with repeated points.
    let n = 60_000;
    let mut w: Vec<Vec2> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * (k as f64 / n as f64).powi(2);
            Vec2::new(a.cos(), a.sin())
        })
        .collect();
    w[7] = w[6];
    w[n - 1] = w[n - 2];
    let p = controllers::Polyline::new(w.clone(), 1.0, 0.0).unwrap();
    // The segment containing s by a scan over the cumulative lengths.
    let mut cum = vec![0.0];
    for k in 0..n {
        cum.push(cum[k] + (w[(k + 1) % n] - w[k]).norm());
    }
    let len = cum[n];
    let scan = |s: f64| {
        let s = s.rem_euclid(len);
        let mut k = 0;
        while k + 1 < n && cum[k + 1] <= s {
            k += 1;
        }
        let seg = cum[k + 1] - cum[k];
        if seg <= 0.0 {
            return w[k];
        }
        w[k] + (w[(k + 1) % n] - w[k]) * ((s - cum[k]) / seg)
    };
    let mut probes: Vec<f64> = (0..2000)
        .map(|i| len * (i as f64 / 1999.0) * 3.0 - len)
        .collect();
    probes.extend([
        0.0,
        cum[7],
        cum[8],
        cum[n - 1],
        len,
        -len,
        1e-300,
        len - 1e-12,
    ]);
    for s in probes {
        assert_eq!(p.at(s), scan(s), "s = {s}");
    }
}
