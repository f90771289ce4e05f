//! `hsim plot`: thesis-style figures from logs (or scenarios, run first) as deterministic SVG.

use crate::log::state::StateSample;
use crate::runlog::{self, RunLog};
use crate::runner::{run_scenario, RunOptions};
use crate::Error;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

mod ensemble;
mod field;
mod panels;
mod space;
mod sweep;
pub use panels::{window as time_window, TimeRange};
pub use sweep::plot_sweep;

/// Colours of successive runs.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// What the figure needs of a run besides its samples, from its resolved parameters.
struct Geometry {
    /// Each obstacle's disc: a moving one where it was when the vehicle came closest to it.
    obstacles: Vec<([f64; 2], f64)>,
    /// The moving obstacles' tracks.
    tracks: Vec<Track>,
    /// The source at t = 0 and at the run's end.
    target: [f64; 2],
    target_end: [f64; 2],
    /// A moving source's track.
    source_track: Option<Track>,
    /// The run's last time: the field is drawn as it is then.
    t_end: f64,
    start: [f64; 2],
    c0: f64,
    release: f64,
    delta: f64,
}

/// A moving obstacle's centre over the run.
struct Track {
    points: Vec<(f64, f64)>,
}

fn geometry(log: &RunLog) -> Option<Geometry> {
    let p = log.parameters.plane()?;
    let t_end = log.states.last().map_or(0.0, |s| s.t);
    let xy = |v: &controllers::Vec2| [v[0], v[1]];
    Some(Geometry {
        obstacles: p
            .obstacles
            .iter()
            .map(|o| {
                let at = |s: &StateSample| o.clearance(s.t, &controllers::Vec2::new(s.x, s.y));
                let t = closest_approach(o.moves(), &log.states, at);
                (xy(&o.position(t)), o.radius)
            })
            .collect(),
        tracks: p
            .obstacles
            .iter()
            .filter(|o| o.moves())
            .map(|o| Track {
                points: along_run(&log.states, |t| o.position(t)),
            })
            .collect(),
        target: xy(&p.signal.target_at(0.0)),
        target_end: xy(&p.signal.target_at(t_end)),
        source_track: p.signal.moves().then(|| Track {
            points: along_run(&log.states, |t| p.signal.target_at(t)),
        }),
        t_end,
        start: xy(&p.vehicle.start),
        c0: p.sensor.c0,
        release: p.sensor.release,
        delta: p.barrier.delta,
    })
}

/// The time of the sample nearest to an obstacle where it was then, by its `clearance` at a
/// sample (0 for an obstacle that does not move, as `moves` says).
fn closest_approach(
    moves: bool,
    states: &[StateSample],
    clearance: impl Fn(&StateSample) -> f64,
) -> f64 {
    if !moves {
        return 0.0;
    }
    let mut best = (f64::INFINITY, 0.0);
    for s in states {
        let cl = clearance(s);
        if cl < best.0 {
            best = (cl, s.t);
        }
    }
    best.1
}

/// A moving point (an obstacle's centre, the source) over the run's time, at 4000 instants.
fn along_run(
    states: &[StateSample],
    position: impl Fn(f64) -> controllers::Vec2,
) -> Vec<(f64, f64)> {
    let t_end = states.last().map_or(0.0, |s| s.t);
    (0..=4000)
        .map(|k| {
            let c = position(t_end * k as f64 / 4000.0);
            (c[0], c[1])
        })
        .collect()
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

/// Options of `hsim plot` (its flags, parsed by clap).
#[derive(clap::Args)]
pub struct PlotOptions {
    /// Also draw the two wedges W_1 and W_2 around every obstacle.
    #[arg(long)]
    pub wedges: bool,
    /// Figure title (default: the run names).
    #[arg(long)]
    pub title: Option<String>,
    /// Time shown by the panels: auto (until every run has settled, with a margin), full,
    /// or T0:T1 in seconds.
    #[arg(long, default_value = "auto")]
    pub t_range: TimeRange,
    /// Leave out the heat map of the field J under the path (drawn by default, from the first
    /// run's signal).
    #[arg(long)]
    pub no_field: bool,
}

/// Samples each run's panels draw at most (plus the edges of q, p and c).
const PANEL_SAMPLES: usize = 1500;

/// Reads each input (a log, or a scenario that is run first into `scratch`) and draws them into
/// one SVG at `out`; a sweep's output folder or a sweep's runs in one file (`hsim sweep
/// --mcap-ensemble`), given alone, is drawn as a sweep.
pub fn plot(
    inputs: &[PathBuf],
    out: &Path,
    opts: &PlotOptions,
    scratch: &Path,
) -> Result<(), Error> {
    if let [dir] = inputs {
        if dir.is_dir() {
            return plot_sweep(dir, out, opts.title.as_deref());
        }
    }
    let (mut paths, mut logs) = (Vec::new(), Vec::new());
    for input in inputs {
        let path = if input.extension().is_some_and(|e| e == "toml") {
            let sc = crate::scenario::load(input)?;
            std::fs::create_dir_all(scratch).map_err(|e| Error::write(scratch, e))?;
            let r = run_scenario(&sc, RunOptions::logged(scratch))?;
            r.log
                .unwrap_or_else(|| scratch.join(format!("{}.mcap", sc.name)))
        } else {
            input.clone()
        };
        let mut log = match runlog::read_log(&path, runlog::Samples::Decimated(PANEL_SAMPLES))? {
            runlog::Log::Run(log) => *log,
            runlog::Log::Ensemble(e) if inputs.len() == 1 => {
                return ensemble::plot_ensemble(&e, out, opts.title.as_deref());
            }
            runlog::Log::Ensemble(_) => {
                return Err(Error::Plot {
                    path: out.to_path_buf(),
                    reason: format!(
                        "{}: a sweep's runs in one file, drawn alone (not with other inputs)",
                        path.display()
                    ),
                })
            }
        };
        let dropped = drawable(&mut log.states);
        if dropped > 0 {
            crate::errln!("warning: {}: {dropped} samples beyond +-{MAX_PLOTTED:e} or not finite are not drawn", path.display());
        }
        paths.push(path);
        logs.push(log);
    }
    if logs.is_empty() {
        return Err(Error::Plot {
            path: out.to_path_buf(),
            reason: "nothing to plot".into(),
        });
    }
    let win = panels::window(opts.t_range, &logs);
    // A window shorter than the run is read again, so that its samples are spent on it.
    let mut states = Vec::new();
    for (path, log) in paths.iter().zip(&logs) {
        let end = log.states.last().map_or(0.0, |s| s.t);
        let mut s = if win.1 - win.0 < 0.6 * end {
            runlog::read_window(path, runlog::Samples::Decimated(PANEL_SAMPLES), Some(win))?.states
        } else {
            in_window(&log.states, win)
        };
        drawable(&mut s);
        states.push(s);
    }
    draw(&logs, &states, win, out, opts).map_err(|reason| Error::Plot {
        path: out.to_path_buf(),
        reason,
    })
}

fn in_window(states: &[StateSample], (t0, t1): (f64, f64)) -> Vec<StateSample> {
    states
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t1)
        .copied()
        .collect()
}

/// Draws logs already read (their samples drawable) into one SVG at `out`.
pub fn draw_logs(logs: &[RunLog], out: &Path, opts: &PlotOptions) -> Result<(), Error> {
    let mut logs = logs.to_vec();
    for l in &mut logs {
        drawable(&mut l.states);
    }
    let win = panels::window(opts.t_range, &logs);
    let states: Vec<_> = logs.iter().map(|l| in_window(&l.states, win)).collect();
    draw(&logs, &states, win, out, opts).map_err(|reason| Error::Plot {
        path: out.to_path_buf(),
        reason,
    })
}

/// Largest |coordinate| drawn (m): far beyond any scenario's plane, small enough that the
/// axes stay finite. Samples beyond it (a run on its way to diverging) are left out, and said so.
pub const MAX_PLOTTED: f64 = 1e6;

/// Keeps the samples whose values can be drawn; returns how many were left out.
fn drawable(states: &mut Vec<StateSample>) -> usize {
    let before = states.len();
    states.retain(|s| {
        [s.t, s.x, s.y, s.z, s.c, s.distance]
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_PLOTTED)
    });
    before - states.len()
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;
/// A chart with linear axes of numbers, as every figure here draws.
type XyChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type Plane<'a> = XyChart<'a, 'a>;

fn draw(
    logs: &[RunLog],
    states: &[Vec<StateSample>],
    win: (f64, f64),
    out: &Path,
    opts: &PlotOptions,
) -> Result<(), String> {
    let root = SVGBackend::new(out, (1280, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let title = opts
        .title
        .clone()
        .unwrap_or_else(|| logs.iter().map(RunLog::name).collect::<Vec<_>>().join(", "));
    let root = root.titled(&title, ("sans-serif", 22)).map_err(draw_err)?;
    let (left, right) = root.split_horizontally(700);
    match logs.iter().any(|l| l.parameters.plane().is_none()) {
        true => space::draw_space(&left, logs)?,
        false => {
            let geos: Vec<Geometry> = logs.iter().filter_map(geometry).collect();
            draw_plane(&left, logs, &geos, opts)?;
        }
    }
    panels::draw_panels(&right, logs, states, win)?;
    root.present().map_err(draw_err)
}

/// The plane's bounds over every path, obstacle (with its sensor range), target and start, with
/// a margin, for a plotting area `aspect` = width / height pixels: one scale on both axes.
/// Returns (x range, y range, half-width).
fn plane_bounds(
    logs: &[RunLog],
    geos: &[Geometry],
    aspect: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut grow = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    for (log, g) in logs.iter().zip(geos) {
        for s in &log.states {
            grow(s.x, s.y);
        }
        for (c, b) in &g.obstacles {
            grow(c[0] - b - g.c0, c[1] - b - g.c0);
            grow(c[0] + b + g.c0, c[1] + b + g.c0);
        }
        grow(g.target[0], g.target[1]);
        grow(g.target_end[0], g.target_end[1]);
        grow(g.start[0], g.start[1]);
    }
    square_bounds([x0, x1], [y0, y1], aspect)
}

/// The plane around the box [x0, x1] x [y0, y1] with a margin, at one scale on both axes for a
/// plotting area `aspect` = width / height pixels. Returns (x range, y range, half-width).
fn square_bounds(
    [x0, x1]: [f64; 2],
    [y0, y1]: [f64; 2],
    aspect: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>, f64) {
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half = (0.5 * (x1 - x0)).max(0.5 * (y1 - y0) * aspect).max(0.1) * 1.08;
    let hy = half / aspect;
    ((cx - half)..(cx + half), (cy - hy)..(cy + hy), half)
}

/// The path panel: the field J of the first run (unless `--no-field`), obstacles with their
/// sensing and release circles, wedges if asked, the source (with its track if it moves), and
/// every run's path and start.
fn draw_plane(
    area: &Area<'_>,
    logs: &[RunLog],
    geos: &[Geometry],
    opts: &PlotOptions,
) -> Result<(), String> {
    let area = area
        .titled("path in the plane", ("sans-serif", 16))
        .map_err(draw_err)?;
    let chart = || {
        let mut b = ChartBuilder::on(&area);
        b.margin(12).x_label_area_size(32).y_label_area_size(44);
        b
    };
    // The plotting area's pixels, measured on a chart that draws nothing, give the aspect that
    // makes a metre as long on x as on y.
    let probe = chart()
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(draw_err)?;
    let (w, h) = probe.plotting_area().dim_in_pixel();
    let (xr, yr, half) = plane_bounds(logs, geos, w as f64 / h.max(1) as f64);
    let inside = |&(x, y): &(f64, f64)| xr.contains(&x) && yr.contains(&y);
    let tracks: Vec<Vec<(f64, f64)>> = geos
        .iter()
        .flat_map(|g| &g.tracks)
        .map(|tr| tr.points.iter().copied().filter(inside).collect())
        .collect();
    let source_track: Option<Vec<(f64, f64)>> = geos[0]
        .source_track
        .as_ref()
        .map(|tr| tr.points.iter().copied().filter(inside).collect());
    let mut plane = chart()
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(draw_err)?;
    if !opts.no_field {
        let Some(p) = logs[0].parameters.plane() else {
            return Err("the field is drawn for runs in the plane".into());
        };
        let signal = &p.signal;
        field::draw_field(&mut plane, signal, geos[0].t_end, &xr, &yr)?;
    }
    draw_mesh(&mut plane)?;
    // Every run's obstacles (runs may differ, as in the thesis's figures with 0 to 7 obstacles),
    // each distinct one drawn once, with the sensing radii of the first run that has it.
    let mut drawn: Vec<([f64; 2], f64, f64, f64)> = Vec::new();
    for g in geos {
        for &(c, b) in &g.obstacles {
            if !drawn.iter().any(|(dc, db, _, _)| *dc == c && *db == b) {
                drawn.push((c, b, g.c0, g.release));
            }
        }
    }
    draw_tracks(&mut plane, &tracks)?;
    if let Some(tr) = &source_track {
        draw_source_track(&mut plane, tr, geos[0].target)?;
    }
    for &(c, b, c0, release) in &drawn {
        draw_obstacle(&mut plane, c, b, c0, release)?;
        if opts.wedges {
            draw_wedges(&mut plane, c, geos[0].delta, 4.0 * half)?;
        }
    }
    draw_paths(&mut plane, logs, geos)
}

/// The moving obstacles' tracks within the plane, thin and red; their discs are drawn where
/// the vehicle came closest to them.
fn draw_tracks(plane: &mut Plane<'_>, tracks: &[Vec<(f64, f64)>]) -> Result<(), String> {
    let red = RGBColor(200, 60, 60);
    for tr in tracks {
        let line = LineSeries::new(tr.iter().copied(), red.mix(0.6).stroke_width(1));
        plane.draw_series(line).map_err(draw_err)?;
    }
    Ok(())
}

/// A moving source's track, thin and dark, with a ring where it started; its cross is drawn
/// where it ends.
fn draw_source_track(
    plane: &mut Plane<'_>,
    tr: &[(f64, f64)],
    start: [f64; 2],
) -> Result<(), String> {
    let dark = RGBColor(40, 40, 40);
    let line = LineSeries::new(tr.iter().copied(), dark.mix(0.7).stroke_width(1));
    plane.draw_series(line).map_err(draw_err)?;
    let ring = Circle::new((start[0], start[1]), 4, dark.stroke_width(1));
    plane.draw_series(std::iter::once(ring)).map_err(draw_err)?;
    Ok(())
}

fn draw_obstacle(
    plane: &mut Plane<'_>,
    c: [f64; 2],
    b: f64,
    c0: f64,
    release: f64,
) -> Result<(), String> {
    draw_disc(plane, c, b)?;
    // Where the sensor first sees it, and where it is forgotten.
    for (r, grey) in [(b + c0, 120), (b + release * c0, 190)] {
        let style = RGBColor(grey, grey, grey).stroke_width(1);
        plane
            .draw_series(LineSeries::new(circle(c, r), style))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The x-y plane's grid and axis labels.
fn draw_mesh(plane: &mut Plane<'_>) -> Result<(), String> {
    plane
        .configure_mesh()
        .x_desc("x")
        .y_desc("y")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)
}

/// An obstacle of radius `b` at `c`, as a filled disc.
fn draw_disc(plane: &mut Plane<'_>, c: [f64; 2], b: f64) -> Result<(), String> {
    let disc = Polygon::new(circle(c, b), RGBColor(200, 60, 60).mix(0.7).filled());
    plane.draw_series(std::iter::once(disc)).map_err(draw_err)?;
    Ok(())
}

/// The source at `s`, as a cross, with its legend entry.
fn draw_source(plane: &mut Plane<'_>, s: [f64; 2]) -> Result<(), String> {
    plane
        .draw_series(std::iter::once(Cross::new(
            (s[0], s[1]),
            8,
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?
        .label("source")
        .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
    Ok(())
}

/// W_1 (upward, vertex below the centre) and W_2 (downward, vertex above), reaching `far`.
fn draw_wedges(plane: &mut Plane<'_>, c: [f64; 2], delta: f64, far: f64) -> Result<(), String> {
    for (vy, dir, color) in [
        (c[1] - delta, 1.0, RGBColor(230, 160, 40)),
        (c[1] + delta, -1.0, RGBColor(60, 160, 200)),
    ] {
        let pts = vec![
            (c[0] - far, vy + dir * far),
            (c[0], vy),
            (c[0] + far, vy + dir * far),
        ];
        let fill = Polygon::new(pts.clone(), color.mix(0.12).filled());
        plane.draw_series(std::iter::once(fill)).map_err(draw_err)?;
        plane
            .draw_series(LineSeries::new(pts, color.stroke_width(1)))
            .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_paths(plane: &mut Plane<'_>, logs: &[RunLog], geos: &[Geometry]) -> Result<(), String> {
    // Where the source is at the end (for a source that does not move, where it always is).
    let target = geos[0].target_end;
    draw_source(plane, [target[0], target[1]])?;
    for (i, (log, g)) in logs.iter().zip(geos).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let path = log.states.iter().map(|s| (s.x, s.y));
        draw_run_path(plane, path, color, log.name(), (g.start[0], g.start[1]))?;
    }
    draw_legend(plane)
}

/// One run's path in `color` with its legend entry `name`, and its start as a dot.
fn draw_run_path(
    plane: &mut Plane<'_>,
    path: impl IntoIterator<Item = (f64, f64)>,
    color: RGBColor,
    name: &str,
    start: (f64, f64),
) -> Result<(), String> {
    plane
        .draw_series(LineSeries::new(path, color.stroke_width(1)))
        .map_err(draw_err)?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    let start = Circle::new(start, 4, color.filled());
    plane
        .draw_series(std::iter::once(start))
        .map_err(draw_err)?;
    Ok(())
}

/// The legend of a chart, in its upper right corner.
fn draw_legend<'a, 'b: 'a>(plane: &mut XyChart<'a, 'b>) -> Result<(), String> {
    plane
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)
}
