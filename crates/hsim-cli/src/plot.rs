//! `hsim plot`: thesis-style figures from logs (or scenarios, run first) as deterministic SVG.

use crate::error::HsimError;
use crate::runlog::{self, RunLog};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Colours of successive runs.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// What the figure needs of a run besides its samples: obstacles, target, start, sensor radius,
/// wedge size, from the resolved parameters.
struct Geometry {
    obstacles: Vec<([f64; 2], f64)>,
    target: [f64; 2],
    start: [f64; 2],
    c0: f64,
    release: f64,
    delta: f64,
}

fn geometry(log: &RunLog) -> Geometry {
    let p = log.parameters().unwrap_or(serde_json::Value::Null);
    let pair = |v: &serde_json::Value, d: [f64; 2]| {
        [v[0].as_f64().unwrap_or(d[0]), v[1].as_f64().unwrap_or(d[1])]
    };
    let obstacles = p["obstacles"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|o| {
                    (
                        pair(&o["center"], [0.0, 0.0]),
                        o["radius"].as_f64().unwrap_or(0.1),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    Geometry {
        obstacles,
        target: pair(&p["signal"]["target"], [3.0, 0.0]),
        start: pair(&p["vehicle"]["start"], [-0.5, 0.5]),
        c0: p["sensor"]["c0"].as_f64().unwrap_or(0.1),
        release: p["sensor"]["release"].as_f64().unwrap_or(2.0),
        delta: p["barrier"]["delta"].as_f64().unwrap_or(0.15),
    }
}

fn circle(c: [f64; 2], r: f64) -> Vec<(f64, f64)> {
    (0..=96)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 96.0;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

fn draw_err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Options of `hsim plot`.
pub struct PlotOptions {
    /// Draw the two wedges W_1 and W_2 around every obstacle.
    pub wedges: bool,
    /// Figure title.
    pub title: Option<String>,
}

/// Reads each input (a log, or a scenario that is run first into `scratch`) and draws them into
/// one SVG at `out`.
pub fn plot(
    inputs: &[PathBuf],
    out: &Path,
    opts: &PlotOptions,
    scratch: &Path,
) -> Result<(), HsimError> {
    let mut logs = Vec::new();
    for input in inputs {
        let path = if input.extension().is_some_and(|e| e == "toml") {
            let sc = crate::scenario::load(input)?;
            std::fs::create_dir_all(scratch).map_err(|e| HsimError::output(scratch, e))?;
            let r =
                crate::runner::run_scenario(&sc, Some(scratch), indicatif::ProgressBar::hidden())?;
            r.log
                .ok_or_else(|| HsimError::output(scratch, "no log written"))?
        } else {
            input.clone()
        };
        let mut log = runlog::read(&path)?;
        log.states = decimate(&log.states, 1500);
        logs.push(log);
    }
    if logs.is_empty() {
        return Err(HsimError::output(out, "nothing to plot"));
    }
    draw(&logs, out, opts).map_err(|m| HsimError::output(out, m))
}

/// At most about `max` samples: every k-th, plus every sample where q, p or c changes (so that the
/// step plots keep their edges) and the last one.
fn decimate(states: &[runlog::StatePoint], max: usize) -> Vec<runlog::StatePoint> {
    let stride = states.len().div_ceil(max.max(1)).max(1);
    let mut out = Vec::with_capacity(max + 64);
    for (i, s) in states.iter().enumerate() {
        let changed = i > 0 && {
            let p = &states[i - 1];
            p.q != s.q || p.p != s.p || p.c != s.c
        };
        if i % stride == 0 || changed || i + 1 == states.len() {
            if changed && i > 0 && (i - 1) % stride != 0 {
                out.push(states[i - 1]);
            }
            out.push(*s);
        }
    }
    out
}

fn name_of(log: &RunLog) -> String {
    log.scenario
        .get("name")
        .cloned()
        .unwrap_or_else(|| log.file.clone())
}

fn draw(logs: &[RunLog], out: &Path, opts: &PlotOptions) -> Result<(), String> {
    let root = SVGBackend::new(out, (1280, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let title = opts
        .title
        .clone()
        .unwrap_or_else(|| logs.iter().map(name_of).collect::<Vec<_>>().join(", "));
    let root = root.titled(&title, ("sans-serif", 22)).map_err(draw_err)?;
    let (left, right) = root.split_horizontally(700);
    let panels = right.split_evenly((3, 1));

    // The plane: bounds over every path, obstacle and target, with a margin, equal scales.
    let geos: Vec<Geometry> = logs.iter().map(geometry).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut grow = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    for (log, g) in logs.iter().zip(&geos) {
        for s in &log.states {
            grow(s.x, s.y);
        }
        for (c, b) in &g.obstacles {
            grow(c[0] - b - g.c0, c[1] - b - g.c0);
            grow(c[0] + b + g.c0, c[1] + b + g.c0);
        }
        grow(g.target[0], g.target[1]);
        grow(g.start[0], g.start[1]);
    }
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half = (0.5 * (x1 - x0))
        .max(0.5 * (y1 - y0) * 640.0 / 600.0)
        .max(0.1)
        * 1.08;
    let (xr, yr) = (
        (cx - half)..(cx + half),
        (cy - half * 600.0 / 640.0)..(cy + half * 600.0 / 640.0),
    );
    let mut plane = ChartBuilder::on(&left)
        .margin(12)
        .caption("path in the plane", ("sans-serif", 16))
        .x_label_area_size(32)
        .y_label_area_size(44)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(draw_err)?;
    plane
        .configure_mesh()
        .x_desc("x")
        .y_desc("y")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    // Every run's obstacles (runs may differ, as in the thesis's figures with 0 to 6 obstacles),
    // each distinct one drawn once, with the sensing radii of the first run that has it.
    let g0 = &geos[0];
    let mut drawn: Vec<([f64; 2], f64, f64, f64)> = Vec::new();
    for g in &geos {
        for (c, b) in &g.obstacles {
            if !drawn.iter().any(|(dc, db, _, _)| dc == c && db == b) {
                drawn.push((*c, *b, g.c0, g.release));
            }
        }
    }
    for (c, b, c0, release) in &drawn {
        let (c, b, c0, release) = (c, b, *c0, *release);
        plane
            .draw_series(std::iter::once(Polygon::new(
                circle(*c, *b),
                RGBColor(200, 60, 60).mix(0.7).filled(),
            )))
            .map_err(draw_err)?;
        // Where the sensor first sees it, and where it is forgotten.
        plane
            .draw_series(LineSeries::new(
                circle(*c, b + c0),
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(draw_err)?;
        plane
            .draw_series(LineSeries::new(
                circle(*c, b + release * c0),
                RGBColor(190, 190, 190).stroke_width(1),
            ))
            .map_err(draw_err)?;
        if opts.wedges {
            let far = 4.0 * half;
            for (vy, dir) in [(c[1] - g0.delta, 1.0), (c[1] + g0.delta, -1.0)] {
                let color = if dir > 0.0 {
                    RGBColor(230, 160, 40)
                } else {
                    RGBColor(60, 160, 200)
                };
                let pts = vec![
                    (c[0] - far, vy + dir * far),
                    (c[0], vy),
                    (c[0] + far, vy + dir * far),
                ];
                plane
                    .draw_series(std::iter::once(Polygon::new(
                        pts.clone(),
                        color.mix(0.12).filled(),
                    )))
                    .map_err(draw_err)?;
                plane
                    .draw_series(LineSeries::new(pts, color.stroke_width(1)))
                    .map_err(draw_err)?;
            }
        }
    }
    plane
        .draw_series(std::iter::once(Cross::new(
            (g0.target[0], g0.target[1]),
            8,
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?
        .label("source")
        .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
    for (i, (log, g)) in logs.iter().zip(&geos).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        plane
            .draw_series(LineSeries::new(
                log.states.iter().map(|s| (s.x, s.y)),
                color.stroke_width(1),
            ))
            .map_err(draw_err)?
            .label(name_of(log))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        plane
            .draw_series(std::iter::once(Circle::new(
                (g.start[0], g.start[1]),
                4,
                color.filled(),
            )))
            .map_err(draw_err)?;
    }
    plane
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)?;

    // Panels against time: q and p, c, distance.
    let t_max = logs
        .iter()
        .filter_map(|l| l.states.last().map(|s| s.t))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    type Get = fn(&runlog::StatePoint) -> f64;
    let specs: [(&str, Get, Get, bool); 3] = [
        (
            "mode q (solid) and memory p (dashed)",
            |s| s.q as f64,
            |s| s.p as f64,
            true,
        ),
        ("sensor radius c", |s| s.c, |s| s.c, false),
        (
            "distance to the source",
            |s| s.distance,
            |s| s.distance,
            false,
        ),
    ];
    for (area, (caption, a, b, two)) in panels.iter().zip(specs) {
        let mut lo = f64::MAX;
        let mut hi = f64::MIN;
        for log in logs {
            for s in &log.states {
                for v in [a(s), b(s)] {
                    if v.is_finite() {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
        }
        if lo > hi {
            lo = 0.0;
            hi = 1.0;
        }
        let pad = ((hi - lo) * 0.08).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .caption(caption, ("sans-serif", 14))
            .x_label_area_size(26)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(draw_err)?;
        for (i, log) in logs.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    log.states.iter().map(|s| (s.t, a(s))),
                    color.stroke_width(1),
                ))
                .map_err(draw_err)?;
            if two {
                chart
                    .draw_series(DashedLineSeries::new(
                        log.states.iter().map(|s| (s.t, b(s))),
                        4,
                        3,
                        color.mix(0.6).stroke_width(1),
                    ))
                    .map_err(draw_err)?;
            }
        }
    }
    root.present().map_err(draw_err)?;
    Ok(())
}
