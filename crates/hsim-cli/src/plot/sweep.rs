//! `hsim plot` of a sweep's output folder: the limit against the outer axis for a limit search,
//! the outcome against the one axis of a 1-D grid, heat maps of status and final distance for a
//! 2-D grid (docs/sweeps.md, "Pictures of a sweep").

use super::{draw_err, XyChart, PALETTE};
use crate::sweep::{read_limits, read_rows, LimitResult, LimitRow, Row};
use crate::Error;
use controllers::Status;
use plotters::prelude::*;
use std::path::Path;

/// A swept value: a number where the TOML text is one, else its text as a category.
fn number(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// The swept keys, in the order of the rows' values (the summary's CSV header).
fn keys(dir: &Path) -> Result<Vec<String>, Error> {
    let path = dir.join("summary.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    let end = header.iter().position(|h| *h == "status");
    match (header.get(..2), end) {
        (Some(["run_id", "point"]), Some(end)) => {
            Ok(header[2..end].iter().map(|s| s.to_string()).collect())
        }
        _ => Err(Error::Plot {
            path: path.clone(),
            reason: "not the summary of an hsim sweep".into(),
        }),
    }
}

/// Draws the sweep in `dir` into the SVG `out`, written whole once drawn.
pub fn plot_sweep(dir: &Path, out: &Path, title: Option<&str>) -> Result<(), Error> {
    let fail = |reason: String| Error::Plot {
        path: out.to_path_buf(),
        reason,
    };
    let keys = keys(dir)?;
    let rows_path = dir.join("summary.jsonl");
    let rows = read_rows(&rows_path)?;
    if let Some((i, r)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.values.len() != keys.len())
    {
        return Err(fail(format!(
            "{}:{}: run {} has {} swept values, the header of summary.csv names {} ({})",
            rows_path.display(),
            i + 1,
            r.run_id,
            r.values.len(),
            keys.len(),
            keys.join(", ")
        )));
    }
    let limits_path = dir.join("limits.jsonl");
    let limits = match limits_path.exists() {
        true => Some(read_limits(&limits_path)?),
        false => None,
    };
    let picture = match limits {
        Some(l) if l.is_empty() => {
            let m = format!(
                "{}: no limit results, nothing to draw",
                limits_path.display()
            );
            return Err(fail(m));
        }
        Some(l) => match l.iter().position(|l| l.values.len() + 1 != keys.len()) {
            Some(i) => {
                return Err(fail(format!(
                    "{}:{}: {} values of the other axes, the header of summary.csv names {}",
                    limits_path.display(),
                    i + 1,
                    l[i].values.len(),
                    keys.len().saturating_sub(1)
                )))
            }
            None => Picture::Limits(l),
        },
        None if rows.is_empty() => {
            return Err(fail(format!(
                "{}: the sweep has no runs yet",
                dir.display()
            )))
        }
        None => match grouped(&keys, &rows) {
            (names, rows) if (1..=2).contains(&names.len()) => Picture::Grid(names, rows),
            (names, _) => {
                return Err(fail(format!(
                    "a grid over {} axes: hsim draws one or two (or the limits of a limit search)",
                    names.len()
                )))
            }
        },
    };
    let name = dir
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let svg = draw(&picture, &keys, title.unwrap_or(&name)).map_err(fail)?;
    let tmp = out.with_extension("svg.tmp");
    std::fs::write(&tmp, svg).map_err(|e| Error::write(&tmp, e))?;
    std::fs::rename(&tmp, out).map_err(|e| Error::write(out, e))
}

/// What a sweep's folder holds to draw.
enum Picture {
    /// A limit search's results.
    Limits(Vec<LimitRow>),
    /// A grid's axes (one or two; a zip's keys are one) and its rows, one value per axis.
    Grid(Vec<String>, Vec<Row>),
}

/// The SVG text of `picture`.
fn draw(picture: &Picture, keys: &[String], title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 560)).into_drawing_area();
        match picture {
            Picture::Limits(limits) => {
                let (outer, key) = keys.split_at(keys.len().saturating_sub(1));
                draw_limits(&root, limits, outer, &key.join(""), title)?;
            }
            Picture::Grid(names, rows) if names.len() == 1 => {
                draw_line(&root, rows, &names[0], title)?
            }
            Picture::Grid(names, rows) => draw_heat_maps(&root, rows, names, title)?,
        }
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// The grid's axes: keys of which one determines the other in every row (a zip) are one axis,
/// named and valued by their keys and values joined. Returns the axis names and the rows with
/// one value per axis.
fn grouped(keys: &[String], rows: &[Row]) -> (Vec<String>, Vec<Row>) {
    let same = |a: usize, b: usize| {
        let pairs: std::collections::BTreeSet<(&str, &str)> = rows
            .iter()
            .map(|r| (r.values[a].as_str(), r.values[b].as_str()))
            .collect();
        let distinct = |i: usize| {
            rows.iter()
                .map(|r| r.values[i].as_str())
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        };
        // One determines the other, as the keys of a zip do (independent axes give the product).
        pairs.len() == distinct(a).max(distinct(b))
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for k in 0..keys.len() {
        match groups.iter_mut().find(|g| same(g[0], k)) {
            Some(g) => g.push(k),
            None => groups.push(vec![k]),
        }
    }
    let join = |g: &[usize], f: &dyn Fn(usize) -> String| {
        g.iter().map(|&i| f(i)).collect::<Vec<_>>().join(", ")
    };
    let names = groups
        .iter()
        .map(|g| join(g, &|i| keys[i].clone()))
        .collect();
    let rows = rows
        .iter()
        .map(|r| Row {
            values: groups
                .iter()
                .map(|g| join(g, &|i| r.values[i].clone()))
                .collect(),
            ..r.clone()
        })
        .collect();
    (names, rows)
}

/// The largest |value| a chart's axis carries: the span of two of them with the margins stays
/// far from overflow (plotters lays out no ticks over an infinite range).
const REACH: f64 = 1e300;

/// The power of ten that brings `values` within +-[`REACH`] (1 for values within it already);
/// the axis is drawn in units of it.
fn scale_of(values: impl Iterator<Item = f64>) -> f64 {
    let m = values.fold(0.0_f64, |m, v| m.max(v.abs()));
    if m <= REACH {
        1.0
    } else {
        10f64.powi((m / REACH).log10().ceil() as i32)
    }
}

/// An axis's description, with the unit its values are drawn in when they are scaled.
fn in_units(desc: &str, scale: f64) -> String {
    if scale == 1.0 {
        desc.to_string()
    } else {
        format!("{desc} (in units of {scale:e})")
    }
}

/// A tick label: the number, in exponent form where the plain one would run to many digits.
fn tick(x: f64) -> String {
    if x.abs() >= 1e15 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Whether the plain numbers of a range's ticks run to many digits (then [`tick`] labels them).
fn long_ticks((lo, hi): (f64, f64)) -> bool {
    lo.abs().max(hi.abs()) >= 1e15
}

/// x positions of `labels`: their numbers where every label is one (divided by the returned
/// scale), else 0, 1, 2, ...
fn positions(labels: &[String]) -> (Vec<f64>, bool, f64) {
    let nums: Option<Vec<f64>> = labels.iter().map(|l| number(l)).collect();
    match nums {
        Some(v) if !v.is_empty() => {
            let scale = scale_of(v.iter().copied());
            (v.iter().map(|x| x / scale).collect(), true, scale)
        }
        _ => ((0..labels.len()).map(|i| i as f64).collect(), false, 1.0),
    }
}

/// The x range of points at `xs`: their span with a margin, or one slot per category.
fn x_range(xs: &[f64], numeric: bool) -> (f64, f64) {
    if numeric {
        span(xs.iter().copied())
    } else {
        (-0.5, xs.len() as f64 - 0.5)
    }
}

/// The range of values within +-[`REACH`], with a margin.
fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if lo > hi {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 {
        (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
    } else {
        let pad = 0.08 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// The limit at every point of the outer axes: the bracket as an error bar, a triangle where the
/// search ran off its range, red where the coarse scan was not monotone.
fn draw_limits(
    root: &Area<'_>,
    limits: &[LimitRow],
    outer: &[String],
    key: &str,
    title: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(draw_err)?;
    let labels: Vec<String> = limits.iter().map(|l| l.values.join(", ")).collect();
    let (xs, numeric, sx) = positions(&labels);
    let ys = || limits.iter().flat_map(|l| [l.lower, l.upper]).flatten();
    let sy = scale_of(ys());
    let (y0, y1) = span(ys().map(|y| y / sy).chain([0.0]));
    let (x0, x1) = x_range(&xs, numeric);
    let root = root.titled(title, ("sans-serif", 20)).map_err(draw_err)?;
    let key_text =
        "bar: the bracket [lower, upper]; triangle: converged up to the top of the range; \
                    cross: failed at its bottom; red: coarse scan not monotone";
    root.draw(&Text::new(key_text, (90, 4), ("sans-serif", 12)))
        .map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .margin(14)
        .margin_top(24)
        .x_label_area_size(60)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    let xlabel = if outer.is_empty() {
        "(one point)".to_string()
    } else {
        in_units(&outer.join(", "), sx)
    };
    let label_of = |x: &f64| {
        if numeric {
            tick(*x)
        } else {
            labels
                .get(x.round() as usize)
                .filter(|_| (x - x.round()).abs() < 1e-9)
                .cloned()
                .unwrap_or_default()
        }
    };
    let y_label = |y: &f64| tick(*y);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(xlabel)
        .y_desc(in_units(&format!("limit of {key}"), sy))
        .x_labels(if numeric { 10 } else { labels.len() + 1 })
        .x_label_formatter(&label_of)
        .light_line_style(RGBColor(235, 235, 235));
    if long_ticks((y0, y1)) {
        mesh.y_label_formatter(&y_label);
    }
    mesh.draw().map_err(draw_err)?;
    for (l, &x) in limits.iter().zip(&xs) {
        let color = if l.monotone == Some(false) {
            RGBColor(214, 39, 40)
        } else {
            PALETTE[0]
        };
        draw_limit_point(&mut chart, l, (x, sy), color)?;
    }
    Ok(())
}

fn draw_limit_point(
    chart: &mut XyChart<'_, '_>,
    l: &LimitRow,
    (x, sy): (f64, f64),
    color: RGBColor,
) -> Result<(), String> {
    let style = color.stroke_width(2);
    let (lower, upper) = (l.lower.map(|y| y / sy), l.upper.map(|y| y / sy));
    match (l.result, lower, upper) {
        (LimitResult::Bracketed, Some(lo), Some(hi)) => {
            chart
                .draw_series([ErrorBar::new_vertical(
                    x,
                    lo,
                    0.5 * (lo + hi),
                    hi,
                    style,
                    12,
                )])
                .map_err(draw_err)?;
        }
        (LimitResult::AboveHigh, Some(lo), _) => {
            chart
                .draw_series([TriangleMarker::new((x, lo), 7, color.filled())])
                .map_err(draw_err)?;
        }
        (_, lo, hi) => {
            let y = hi.or(lo).unwrap_or(0.0);
            chart
                .draw_series([Cross::new((x, y), 7, style)])
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

pub(super) fn status_color(s: Status) -> RGBColor {
    match s {
        Status::Converged => RGBColor(44, 160, 44),
        Status::NotConverged => RGBColor(255, 127, 14),
        Status::Collided => RGBColor(214, 39, 40),
        Status::Diverged => RGBColor(148, 103, 189),
        _ => RGBColor(120, 120, 120),
    }
}

/// The final distance of a row on a log scale (at least 1e-12), none for a run without one.
fn distance(r: &Row) -> Option<f64> {
    r.final_distance.map(|d| d.max(1e-12))
}

/// The least and the largest of `v`, or None for none.
fn extent(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    (lo <= hi).then_some((lo, hi))
}

/// The final distance against the one axis, each run a dot in its status's colour; a run
/// without a final distance (diverged) a cross at the top.
fn draw_line(root: &Area<'_>, rows: &[Row], key: &str, title: &str) -> Result<(), String> {
    root.fill(&WHITE).map_err(draw_err)?;
    let labels: Vec<String> = rows.iter().map(|r| r.values.join(", ")).collect();
    let (xs, numeric, sx) = positions(&labels);
    let (lo, hi) = extent(rows.iter().filter_map(distance)).unwrap_or((1.0, 1.0));
    // In units that keep the top finite, and with a top at most REACH times the bottom (plotters
    // lays out no log ticks over an infinite ratio): a distance below the bottom is drawn on it.
    let sy = scale_of(std::iter::once(hi));
    let y1 = hi / sy * 2.0;
    let y0 = (lo / sy / 2.0).max(y1 / REACH);
    let d = |r: &Row| distance(r).map(|d| (d / sy).max(y0));
    let (x0, x1) = x_range(&xs, numeric);
    let caption = match rows.iter().any(|r| r.final_distance.is_none()) {
        true => format!("{title} (a cross at the top: no final distance, diverged)"),
        false => title.to_string(),
    };
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
        .map_err(draw_err)?;
    let label = |x: &f64| tick(*x);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(in_units(key, sx))
        .y_desc(in_units("final distance to the source (m)", sy));
    if long_ticks((x0, x1)) {
        mesh.x_label_formatter(&label);
    }
    if long_ticks((y0, y1)) {
        mesh.y_label_formatter(&label);
    }
    mesh.draw().map_err(draw_err)?;
    for (r, &x) in rows.iter().zip(&xs) {
        let color = status_color(r.status);
        match d(r) {
            Some(d) => chart.draw_series([Circle::new((x, d), 5, color.filled())]),
            None => chart.draw_series([Cross::new((x, y1), 6, color.stroke_width(2))]),
        }
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Two heat maps over the two axes: the status, and log10 of the final distance (grey for a
/// run without one).
fn draw_heat_maps(
    root: &Area<'_>,
    rows: &[Row],
    keys: &[String],
    title: &str,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(draw_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(draw_err)?;
    let (a, b) = root.split_horizontally(550);
    let axis = |i: usize| {
        let mut v: Vec<String> = Vec::new();
        for r in rows {
            if !v.contains(&r.values[i]) {
                v.push(r.values[i].clone());
            }
        }
        v
    };
    let grid = Grid {
        rows,
        keys,
        x: axis(0),
        y: axis(1),
    };
    let logd = |r: &Row| distance(r).map(f64::log10);
    let (dmin, dmax) = extent(rows.iter().filter_map(logd)).unwrap_or((0.0, 0.0));
    let status = match rows.iter().any(|r| r.status == Status::Diverged) {
        true => "status (green converged, orange not, red collided, purple diverged, grey other)",
        false => "status (green converged, orange not, red collided, grey other)",
    };
    grid.draw(&a, status, &|r| status_color(r.status))?;
    let mut scale = format!("log10 final distance: {dmin:.1} (blue) to {dmax:.1} (yellow)");
    if rows.iter().any(|r| r.final_distance.is_none()) {
        scale.push_str(", grey: none (diverged)");
    }
    grid.draw(&b, &scale, &|r| {
        let Some(d) = logd(r) else {
            return RGBColor(200, 200, 200);
        };
        let f = if dmax > dmin {
            (d - dmin) / (dmax - dmin)
        } else {
            0.0
        };
        let g = (40.0 + 200.0 * f) as u8;
        RGBColor(g, g, 255 - g / 2)
    })
}

/// The cells of a 2-D grid: every run at (its first axis's value, its second's).
struct Grid<'a> {
    rows: &'a [Row],
    keys: &'a [String],
    x: Vec<String>,
    y: Vec<String>,
}

impl Grid<'_> {
    fn draw(
        &self,
        area: &Area<'_>,
        caption: &str,
        color: &dyn Fn(&Row) -> RGBColor,
    ) -> Result<(), String> {
        let (nx, ny) = (self.x.len() as f64, self.y.len() as f64);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 13))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(120)
            .build_cartesian_2d(-0.5..nx - 0.5, -0.5..ny - 0.5)
            .map_err(draw_err)?;
        let pick = |v: &[String], x: f64| {
            v.get(x.round().max(0.0) as usize)
                .cloned()
                .unwrap_or_default()
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.keys[0].as_str())
            .y_desc(self.keys[1].as_str())
            .x_labels(self.x.len() + 1)
            .y_labels(self.y.len() + 1)
            .x_label_formatter(&|x| pick(&self.x, *x))
            .y_label_formatter(&|y| pick(&self.y, *y))
            .draw()
            .map_err(draw_err)?;
        for r in self.rows {
            let at = |v: &[String], s: &String| v.iter().position(|w| w == s).unwrap_or(0) as f64;
            let (i, j) = (at(&self.x, &r.values[0]), at(&self.y, &r.values[1]));
            let cell = Rectangle::new([(i - 0.5, j - 0.5), (i + 0.5, j + 0.5)], color(r).filled());
            chart.draw_series([cell]).map_err(draw_err)?;
        }
        Ok(())
    }
}
