//! The panels against time: q and p, c, and the distance to the source, over a time range that
//! shows the action, with a tick for every jump.

use super::{draw_err, Area, XyChart, PALETTE};
use crate::log::state::StateSample;
use crate::runlog::{Event, RunLog};
use plotters::prelude::*;

/// Which stretch of time the panels show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeRange {
    /// From 0 until every run has settled (its last jump, and the last time it was farther
    /// from the source than the outcome's tolerance), with a margin; the whole run for a run
    /// that does not settle.
    Auto,
    /// The whole run.
    Full,
    /// From t0 to t1 (s).
    Between(f64, f64),
}

impl std::str::FromStr for TimeRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "full" => Ok(Self::Full),
            _ => {
                let bad = || format!("expected auto, full or T0:T1 in seconds (got {s:?})");
                let (a, b) = s.split_once(':').ok_or_else(bad)?;
                let (a, b): (f64, f64) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if a.is_finite() && b.is_finite() && 0.0 <= a && a < b {
                    Ok(Self::Between(a, b))
                } else {
                    Err(format!("T0:T1 needs 0 <= T0 < T1 (got {s:?})"))
                }
            }
        }
    }
}

/// Margin after the settling time, as a fraction of it.
const SETTLE_MARGIN: f64 = 0.3;

/// The time window (t0, t1) the panels show for `logs` (read whole).
pub fn window(range: TimeRange, logs: &[RunLog]) -> (f64, f64) {
    let end = logs
        .iter()
        .filter_map(|l| l.states.last().map(|s| s.t))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    match range {
        TimeRange::Full => (0.0, end),
        TimeRange::Between(a, b) => (a, b),
        TimeRange::Auto => {
            let settled = logs
                .iter()
                .map(settling_time)
                .try_fold(0.0f64, |m, t| t.map(|t| m.max(t)));
            match settled {
                Some(t) => (0.0, (t * (1.0 + SETTLE_MARGIN)).max(0.005 * end).min(end)),
                None => (0.0, end),
            }
        }
    }
}

/// When a run has settled: after its last jump and the last sample farther from the source
/// than the outcome's tolerance; None if it ends far from the source.
fn settling_time(log: &RunLog) -> Option<f64> {
    let tol = log.parameters.outcome().tolerance;
    let last = log.states.last()?;
    if last.distance > tol {
        return None;
    }
    let far = log
        .states
        .iter()
        .rev()
        .find(|s| s.distance > tol)
        .map_or(0.0, |s| s.t);
    let jump = log.events.iter().map(|e| e.t).fold(0.0, f64::max);
    Some(far.max(jump))
}

/// Colour of a jump's tick, by the set that fired.
fn jump_color(kind: &str) -> RGBColor {
    match kind {
        "D1a" => RGBColor(44, 160, 44),
        "D1b" => RGBColor(255, 127, 14),
        "D2" => RGBColor(148, 103, 189),
        "D3" => RGBColor(214, 39, 40),
        _ => RGBColor(90, 90, 90),
    }
}

const JUMP_KINDS: [&str; 4] = ["D1a", "D1b", "D2", "D3"];

type Get = fn(&StateSample) -> f64;

/// One panel: its caption and the value (and an optional second, dashed value) it draws.
struct Spec {
    caption: &'static str,
    a: Get,
    b: Option<Get>,
    /// Whole-number values (q and p): labelled at whole numbers only.
    integer: bool,
}

/// The three panels for `states[i]` (the samples of `logs[i]` inside `win`).
pub fn draw_panels(
    area: &Area<'_>,
    logs: &[RunLog],
    states: &[Vec<StateSample>],
    win: (f64, f64),
) -> Result<(), String> {
    let specs = [
        Spec {
            caption: "mode q (solid) and memory p (dashed)",
            a: |s| s.q as f64,
            b: Some(|s| s.p as f64),
            integer: true,
        },
        Spec {
            caption: "sensor radius c",
            a: |s| s.c,
            b: None,
            integer: false,
        },
        Spec {
            caption: "distance to the source",
            a: |s| s.distance,
            b: None,
            integer: false,
        },
    ];
    let events: Vec<&Event> = logs
        .iter()
        .flat_map(|l| &l.events)
        .filter(|e| e.t >= win.0 && e.t <= win.1)
        .collect();
    for (k, (panel, spec)) in area.split_evenly((3, 1)).iter().zip(specs).enumerate() {
        draw_panel(panel, states, &spec, win, &events, k == 0)?;
    }
    Ok(())
}

/// The value range of a panel, and Some(value) when every sample has the same one.
fn value_range(states: &[Vec<StateSample>], spec: &Spec) -> (f64, f64, Option<f64>) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for s in states.iter().flatten() {
        for v in [Some((spec.a)(s)), spec.b.map(|b| b(s))]
            .into_iter()
            .flatten()
            .filter(|v| v.is_finite())
        {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return (0.0, 1.0, None);
    }
    if hi - lo <= 1e-9 * hi.abs().max(1.0) {
        // A constant: a range around it of its own size, so that labels read cleanly.
        let half = if hi == 0.0 { 1.0 } else { 0.5 * hi.abs() };
        return (hi - half, hi + half, Some(hi));
    }
    // Room at the foot for the jump ticks.
    let pad = (hi - lo) * 0.08;
    (lo - 2.0 * pad, hi + pad, None)
}

fn draw_panel(
    area: &Area<'_>,
    states: &[Vec<StateSample>],
    spec: &Spec,
    win: (f64, f64),
    events: &[&Event],
    legend: bool,
) -> Result<(), String> {
    let (lo, hi, constant) = value_range(states, spec);
    let caption = match constant {
        Some(v) => format!("{} (constant: {})", spec.caption, short(v)),
        None => spec.caption.to_string(),
    };
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(caption, ("sans-serif", 14))
        .x_label_area_size(34)
        .y_label_area_size(50)
        .build_cartesian_2d(win.0..win.1, lo..hi)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_label_formatter(&|v| {
            if !spec.integer {
                short(*v)
            } else if (v - v.round()).abs() < 1e-9 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .x_label_formatter(&|v| short(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    draw_jump_ticks(&mut chart, events, lo, hi, legend)?;
    for (i, run) in states.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let series = LineSeries::new(
            run.iter().map(|s| (s.t, (spec.a)(s))),
            color.stroke_width(1),
        );
        chart.draw_series(series).map_err(draw_err)?;
        if let Some(b) = spec.b {
            let dashed = DashedLineSeries::new(
                run.iter().map(|s| (s.t, b(s))),
                4,
                3,
                color.mix(0.6).stroke_width(1),
            );
            chart.draw_series(dashed).map_err(draw_err)?;
        }
    }
    if legend && !events.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

/// A tick at the foot of the panel for every jump, coloured by its kind, each kind on its own
/// row so that none hides another; with `legend`, one legend entry per kind present.
fn draw_jump_ticks(
    chart: &mut XyChart<'_, '_>,
    events: &[&Event],
    lo: f64,
    hi: f64,
    legend: bool,
) -> Result<(), String> {
    let row = 0.035 * (hi - lo);
    for (k, kind) in JUMP_KINDS.into_iter().enumerate() {
        let (bottom, top) = (lo + row * k as f64, lo + row * (k + 1) as f64);
        let color = jump_color(kind);
        let ticks: Vec<_> = events
            .iter()
            .filter(|e| e.kind == kind)
            .map(|e| PathElement::new(vec![(e.t, bottom), (e.t, top)], color.stroke_width(2)))
            .collect();
        if ticks.is_empty() {
            continue;
        }
        let n = ticks.len();
        let drawn = chart.draw_series(ticks).map_err(draw_err)?;
        if legend {
            drawn
                .label(format!("{kind} jump ({n})"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x + 5, y - 5), (x + 5, y + 5)], color.stroke_width(2))
                });
        }
    }
    Ok(())
}

/// A number with at most four significant digits and no trailing zeros.
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_ranges_parse() {
        assert_eq!("auto".parse::<TimeRange>(), Ok(TimeRange::Auto));
        assert_eq!("full".parse::<TimeRange>(), Ok(TimeRange::Full));
        assert_eq!(
            "0:2.5".parse::<TimeRange>(),
            Ok(TimeRange::Between(0.0, 2.5))
        );
        for bad in ["2:1", "x:1", "1", "-1:2", "0:inf"] {
            assert!(bad.parse::<TimeRange>().is_err(), "{bad}");
        }
    }

    #[test]
    fn short_numbers_have_no_noise() {
        assert_eq!(short(0.1), "0.1");
        assert_eq!(short(0.0999999999), "0.1");
        assert_eq!(short(1500.0), "1500");
        assert_eq!(short(2.3456789), "2.346");
        assert_eq!(short(-0.00012346), "-0.0001235");
    }
}
