//! `hsim plot` of a sweep's runs in one file (`hsim sweep --mcap-ensemble`, docs/sweeps.md,
//! "Pictures of a sweep"): the plane at one scale on both axes, with the obstacles and the source
//! of /world and every run's path in the colour of its outcome, the legend counting the runs of
//! each outcome.

use super::sweep::status_color;
use super::{draw_disc, draw_err, draw_mesh, draw_source, square_bounds, XyChart, MAX_PLOTTED};
use crate::runlog::{Ensemble, Point};
use crate::{errln, Error};
use controllers::Status;
use plotters::prelude::*;
use std::path::Path;

/// The picture's width in pixels.
const WIDTH: u32 = 1000;
/// Its least and largest height: in between, the plotting area is as high as the plane at one
/// scale on both axes needs.
const HEIGHT: (u32, u32) = (440, 900);

/// Draws the ensemble `e` into the SVG `out`, written whole once drawn. An ensemble without a
/// run is an error naming its file, and leaves no SVG.
pub fn plot_ensemble(e: &Ensemble, out: &Path, title: Option<&str>) -> Result<(), Error> {
    let fail = |reason: String| Error::Plot {
        path: out.to_path_buf(),
        reason,
    };
    if e.runs.is_empty() {
        return Err(fail(format!(
            "{}: a sweep's runs in one file, without a run: nothing to draw",
            e.file
        )));
    }
    let mut dropped = 0;
    let paths: Vec<Vec<(f64, f64)>> = e
        .runs
        .iter()
        .map(|r| {
            let kept: Vec<(f64, f64)> = r
                .path
                .iter()
                .filter(|p| drawable(p))
                .map(|p| (p[0], p[1]))
                .collect();
            dropped += r.path.len() - kept.len();
            kept
        })
        .collect();
    if dropped > 0 {
        errln!(
            "warning: {}: {dropped} points beyond +-{MAX_PLOTTED:e} or not finite are not drawn",
            e.file
        );
    }
    let title = title.map_or_else(|| default_title(e), str::to_string);
    let svg = draw(e, &paths, &title).map_err(fail)?;
    let tmp = out.with_extension("svg.tmp");
    std::fs::write(&tmp, svg).map_err(|e| Error::write(&tmp, e))?;
    std::fs::rename(&tmp, out).map_err(|e| Error::write(out, e))
}

fn drawable(p: &Point) -> bool {
    p.iter().all(|v| v.is_finite() && v.abs() <= MAX_PLOTTED)
}

/// "NAME: N runs", with the shard of a shard's file.
fn default_title(e: &Ensemble) -> String {
    let n = e.runs.len();
    let runs = if n == 1 { "run" } else { "runs" };
    match e.sweep.get("shard") {
        Some(shard) => format!("{} (shard {shard}): {n} {runs}", e.name()),
        None => format!("{}: {n} {runs}", e.name()),
    }
}

/// Where an outcome comes in the legend.
fn rank(s: Status) -> u8 {
    match s {
        Status::Converged => 0,
        Status::NotConverged => 1,
        Status::Collided => 2,
        Status::Diverged => 3,
        Status::Zeno => 4,
        Status::Error => 5,
        Status::Cancelled => 6,
    }
}

/// Each outcome of the runs with how many runs had it, in the legend's order.
fn counts(e: &Ensemble) -> Vec<(Status, usize)> {
    let mut c: Vec<(Status, usize)> = Vec::new();
    for r in &e.runs {
        match c.iter_mut().find(|(s, _)| *s == r.status) {
            Some((_, n)) => *n += 1,
            None => c.push((r.status, 1)),
        }
    }
    c.sort_by_key(|(s, _)| rank(*s));
    c
}

/// The legend's entry of an outcome: "not converged 7".
fn entry(s: Status, n: usize) -> String {
    format!("{} {n}", s.as_str().replace('_', " "))
}

/// The swept keys of the `sweep` record (a JSON list), joined.
fn keys(e: &Ensemble) -> Option<String> {
    let keys: Vec<String> = serde_json::from_str(e.sweep.get("keys")?).ok()?;
    (!keys.is_empty()).then(|| keys.join(", "))
}

/// The points of `path` that fall on another pixel of `plane` than the point before (and the
/// last): the same line, in fewer bytes.
fn thin(plane: &XyChart<'_, '_>, path: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut kept = Vec::with_capacity(path.len());
    let mut last = None;
    for (i, p) in path.iter().enumerate() {
        let px = plane.backend_coord(p);
        if last != Some(px) || i + 1 == path.len() {
            kept.push(*p);
            last = Some(px);
        }
    }
    kept
}

/// The caption under the title.
fn caption(e: &Ensemble) -> String {
    match keys(e) {
        Some(k) => format!("every run's path, in the colour of its outcome (swept: {k})"),
        None => "every run's path, in the colour of its outcome".to_string(),
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// The area under the title and the caption, filled white.
fn frame<'a>(root: Area<'a>, title: &str, caption: &str) -> Result<Area<'a>, String> {
    root.fill(&WHITE).map_err(draw_err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(draw_err)?;
    root.titled(caption, ("sans-serif", 15)).map_err(draw_err)
}

fn chart<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.margin(12).x_label_area_size(32).y_label_area_size(44);
    b
}

/// The plotting area's pixels in a picture `height` high, measured on a chart that draws
/// nothing.
fn plot_pixels(title: &str, caption: &str, height: u32) -> Result<(u32, u32), String> {
    let mut scratch = String::new();
    let root = SVGBackend::with_string(&mut scratch, (WIDTH, height)).into_drawing_area();
    let area = frame(root, title, caption)?;
    let probe = chart(&area)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(draw_err)?;
    Ok(probe.plotting_area().dim_in_pixel())
}

/// The SVG text of the picture: obstacles, paths (converged first, so that the others show on
/// top of them), starts, source, legend.
fn draw(e: &Ensemble, paths: &[Vec<(f64, f64)>], title: &str) -> Result<String, String> {
    let caption = caption(e);
    let ([x0, x1], [y0, y1]) = extent(e, paths);
    // As high as one scale on both axes needs (the plane's margins are the same on both).
    let (w, h) = plot_pixels(title, &caption, HEIGHT.1)?;
    let wanted = w as f64 * (y1 - y0) / (x1 - x0).max(1e-9);
    let height = (HEIGHT.1 as f64 - h as f64 + wanted).round();
    let height = height.clamp(HEIGHT.0 as f64, HEIGHT.1 as f64) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        let area = frame(root.clone(), title, &caption)?;
        // As for a run's plane: the plotting area's pixels give the aspect that makes a metre
        // as long on x as on y.
        let (w, h) = plot_pixels(title, &caption, height)?;
        let (xr, yr, _) = square_bounds([x0, x1], [y0, y1], w as f64 / h.max(1) as f64);
        let mut plane = chart(&area).build_cartesian_2d(xr, yr).map_err(draw_err)?;
        draw_mesh(&mut plane)?;
        for &(c, r) in &e.obstacles {
            draw_disc(&mut plane, c, r)?;
        }
        let mut order: Vec<usize> = (0..e.runs.len()).collect();
        order.sort_by_key(|&i| rank(e.runs[i].status));
        for i in order {
            let style = status_color(e.runs[i].status).mix(0.8).stroke_width(1);
            plane
                .draw_series(LineSeries::new(thin(&plane, &paths[i]), style))
                .map_err(draw_err)?;
        }
        // Where the runs start (each distinct start once), and the source.
        let mut starts: Vec<(f64, f64)> = Vec::new();
        for p in paths.iter().filter_map(|p| p.first()) {
            if !starts.contains(p) {
                starts.push(*p);
            }
        }
        plane
            .draw_series(starts.iter().map(|&p| Circle::new(p, 3, BLACK.filled())))
            .map_err(draw_err)?;
        if let Some(s) = e.source {
            draw_source(&mut plane, [s[0], s[1]])?;
        }
        // One entry per outcome, with its count (a square of its colour: every polyline of
        // the plane is a run's path).
        for (s, n) in counts(e) {
            let color = status_color(s);
            plane
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(draw_err)?
                .label(entry(s, n))
                .legend(move |(x, y)| {
                    Rectangle::new([(x + 4, y - 5), (x + 16, y + 5)], color.filled())
                });
        }
        super::draw_legend(&mut plane)?;
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// The box [x0, x1] x [y0, y1] around every path, obstacle and the source.
fn extent(e: &Ensemble, paths: &[Vec<(f64, f64)>]) -> ([f64; 2], [f64; 2]) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut grow = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    };
    for &(x, y) in paths.iter().flatten() {
        grow(x, y);
    }
    for &(c, r) in &e.obstacles {
        grow(c[0] - r, c[1] - r);
        grow(c[0] + r, c[1] + r);
    }
    if let Some(s) = e.source {
        grow(s[0], s[1]);
    }
    if x0 > x1 {
        // Nothing to draw but the legend: the unit square.
        return ([0.0, 1.0], [0.0, 1.0]);
    }
    ([x0, x1], [y0, y1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runlog::EnsembleRun;

    fn ensemble(statuses: &[Status]) -> Ensemble {
        Ensemble {
            file: "e.mcap".into(),
            sweep: [("name".to_string(), "s".to_string())].into(),
            source: Some([3.0, 0.0]),
            obstacles: vec![([1.0, 0.0], 0.2)],
            runs: statuses
                .iter()
                .enumerate()
                .map(|(i, &status)| EnsembleRun {
                    id: format!("{i:016x}"),
                    status,
                    metadata: Default::default(),
                    path: vec![[0.0, 0.0], [1.0, 1.0]],
                })
                .collect(),
        }
    }

    #[test]
    fn the_legend_counts_each_outcome_in_order() {
        use Status::*;
        let e = ensemble(&[NotConverged, Converged, Collided, NotConverged, Converged]);
        let c: Vec<String> = counts(&e).into_iter().map(|(s, n)| entry(s, n)).collect();
        assert_eq!(c, ["converged 2", "not converged 2", "collided 1"]);
        assert_eq!(default_title(&e), "s: 5 runs");
        assert_eq!(default_title(&ensemble(&[Converged])), "s: 1 run");
    }
}
