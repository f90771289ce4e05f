//! The path of runs in space (docs/model.md §10): two projections at one scale on both axes,
//! from above (x-y) and from the side (x-z), with each sphere's outline and the outline of its
//! sensing range, the source and every run's path and start.

use super::{
    circle, closest_approach, draw_err, draw_legend, draw_run_path, square_bounds, Area, Plane,
    PALETTE,
};
use crate::log::state::StateSample;
use crate::runlog::{Parameters, RunLog};
use controllers::space::Vec3;
use plotters::prelude::*;

/// What the projections draw of one run, from its resolved parameters.
struct Scene {
    /// Centre and radius of each sphere: a moving one where it was when the vehicle came
    /// closest to it, as in the plane.
    spheres: Vec<([f64; 3], f64)>,
    target: [f64; 3],
    start: [f64; 3],
    c0: f64,
}

fn scene(log: &RunLog) -> Option<Scene> {
    let Parameters::Space(p) = &log.parameters else {
        return None;
    };
    Some(Scene {
        spheres: (p.obstacles.iter().filter_map(|o| o.sphere().ok()))
            .map(|o| {
                let at = |s: &StateSample| o.clearance(s.t, &Vec3::new(s.x, s.y, s.z));
                let t = closest_approach(o.moves(), &log.states, at);
                (o.center_at(t).into(), o.radius)
            })
            .collect(),
        target: p.signal.target,
        start: p.vehicle.start,
        c0: p.sensor.c0,
    })
}

/// A projection: the two coordinates of a point it shows, and their names.
#[derive(Clone, Copy)]
struct View {
    axes: [usize; 2],
    names: [&'static str; 2],
    title: &'static str,
}

const VIEWS: [View; 2] = [
    View {
        axes: [0, 1],
        names: ["x", "y"],
        title: "path from above (x-y)",
    },
    View {
        axes: [0, 2],
        names: ["x", "z"],
        title: "path from the side (x-z)",
    },
];

impl View {
    fn of(&self, p: [f64; 3]) -> (f64, f64) {
        (p[self.axes[0]], p[self.axes[1]])
    }
}

/// Draws the two projections of `logs` (every one a run in space) into `area`, one above the
/// other.
pub(super) fn draw_space(area: &Area<'_>, logs: &[RunLog]) -> Result<(), String> {
    let scenes: Vec<Scene> = logs.iter().filter_map(scene).collect();
    if scenes.len() != logs.len() {
        return Err("runs in the plane and runs in space are drawn apart".into());
    }
    let h = area.dim_in_pixel().1;
    let (top, bottom) = area.split_vertically(h / 2);
    for (part, view) in [(&top, VIEWS[0]), (&bottom, VIEWS[1])] {
        draw_view(part, logs, &scenes, view)?;
    }
    Ok(())
}

/// The bounds of a view over every path, sphere (with its sensing range), source and start.
fn bounds(logs: &[RunLog], scenes: &[Scene], v: View) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    let mut grow = |(a, b): (f64, f64), r: f64| {
        if a.is_finite() && b.is_finite() {
            lo = [lo[0].min(a - r), lo[1].min(b - r)];
            hi = [hi[0].max(a + r), hi[1].max(b + r)];
        }
    };
    for (log, s) in logs.iter().zip(scenes) {
        for p in &log.states {
            grow(v.of([p.x, p.y, p.z]), 0.0);
        }
        for &(c, b) in &s.spheres {
            grow(v.of(c), b + s.c0);
        }
        grow(v.of(s.target), 0.0);
        grow(v.of(s.start), 0.0);
    }
    ([lo[0], hi[0]], [lo[1], hi[1]])
}

fn draw_view(area: &Area<'_>, logs: &[RunLog], scenes: &[Scene], v: View) -> Result<(), String> {
    let area = area.titled(v.title, ("sans-serif", 16)).map_err(draw_err)?;
    let chart = || {
        let mut b = ChartBuilder::on(&area);
        b.margin(10).x_label_area_size(30).y_label_area_size(44);
        b
    };
    // As in the plane: the plotting area's pixels give the aspect of one scale on both axes.
    let probe = chart()
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(draw_err)?;
    let (w, h) = probe.plotting_area().dim_in_pixel();
    let (a, b) = bounds(logs, scenes, v);
    let (xr, yr, _) = square_bounds(a, b, w as f64 / h.max(1) as f64);
    let mut plane = chart().build_cartesian_2d(xr, yr).map_err(draw_err)?;
    plane
        .configure_mesh()
        .x_desc(v.names[0])
        .y_desc(v.names[1])
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    let mut drawn: Vec<([f64; 3], f64)> = Vec::new();
    for s in scenes {
        for &(c, r) in &s.spheres {
            if !drawn.contains(&(c, r)) {
                drawn.push((c, r));
                draw_sphere(&mut plane, v.of(c), r, s.c0)?;
            }
        }
    }
    draw_paths(&mut plane, logs, scenes, v)
}

/// A sphere's outline in projection (a disc of its radius) and its sensing range's.
fn draw_sphere(plane: &mut Plane<'_>, (x, y): (f64, f64), r: f64, c0: f64) -> Result<(), String> {
    let disc = Polygon::new(circle([x, y], r), RGBColor(200, 60, 60).mix(0.7).filled());
    plane.draw_series(std::iter::once(disc)).map_err(draw_err)?;
    let style = RGBColor(120, 120, 120).stroke_width(1);
    let range = LineSeries::new(circle([x, y], r + c0), style);
    plane.draw_series(range).map_err(draw_err)?;
    Ok(())
}

fn draw_paths(
    plane: &mut Plane<'_>,
    logs: &[RunLog],
    scenes: &[Scene],
    v: View,
) -> Result<(), String> {
    let source = Cross::new(v.of(scenes[0].target), 8, BLACK.stroke_width(2));
    plane
        .draw_series(std::iter::once(source))
        .map_err(draw_err)?
        .label("source")
        .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
    for (i, (log, s)) in logs.iter().zip(scenes).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let path = log.states.iter().map(|p| v.of([p.x, p.y, p.z]));
        draw_run_path(plane, path, color, log.name(), v.of(s.start))?;
    }
    draw_legend(plane)
}
