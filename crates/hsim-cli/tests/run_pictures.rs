//! `hsim plot` of runs: one scale on both axes of the map, time panels that show the action and
//! every jump, constants drawn as constants, and values too large to draw that do not hang it.

use crate::common;

use common::{plot_options, scenarios, tmpdir, SHORT};
use hsim::runner::{run_scenario, RunOptions};
use hsim::{runlog, scenario};
use std::path::PathBuf;

fn dir(tag: &str) -> PathBuf {
    tmpdir("run-pictures", tag)
}

#[test]
fn the_map_has_one_scale_on_both_axes() {
    let d = dir("scale");
    // A large disc, so that a pixel is well under 1 % of its size.
    let text = "name = \"disc\"\nt_final = 1.0\n[vehicle]\nstart = [-1.5, 0.0]\n[[obstacles]]\ncenter = [1.5, 0.0]\nradius = 1.0\n[sensor]\nc0 = 0.5\n[barrier]\ndelta = 1.45\n";
    let sc = scenario::parse(&d.join("disc.toml"), text).unwrap();
    let log = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let svg = d.join("disc.svg");
    let opts = plot_options();
    hsim::plot::plot(&[log], &svg, &opts, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    // The obstacle is the filled polygon of 97 points (a circle); its width and height in pixels
    // are the pixels per metre on x and on y times its diameter.
    let disc = text
        .split("<polygon")
        .skip(1)
        .filter_map(|p| {
            let pts = p.split("points=\"").nth(1)?.split('"').next()?;
            let xy: Vec<(f64, f64)> = pts
                .split_whitespace()
                .filter_map(|q| q.split_once(','))
                .map(|(x, y)| (x.parse().unwrap(), y.parse().unwrap()))
                .collect();
            (xy.len() == 97).then_some(xy)
        })
        .next()
        .expect("the obstacle's disc");
    let span = |f: fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = disc.iter().map(f).collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let (w, h) = (span(|p| p.0), span(|p| p.1));
    assert!(w > 100.0, "disc only {w} px wide");
    assert!(
        (w / h - 1.0).abs() <= 0.01,
        "pixels per metre: x {w} / 2 m, y {h} / 2 m"
    );
}

#[test]
fn time_panels_show_the_action_every_jump_and_constants_as_constants() {
    let d = dir("panels");
    // DES past two obstacles settles within a second or two of a 120 s horizon.
    let sc = scenario::load(&scenarios().join("des_quadratic_two_obstacles.toml")).unwrap();
    let path = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let log = hsim::runlog::read(&path).unwrap();
    let last_jump = log.events.iter().map(|e| e.t).fold(0.0, f64::max);
    let (t0, t1) = hsim::plot::time_window(hsim::plot::TimeRange::Auto, std::slice::from_ref(&log));
    assert_eq!(t0, 0.0);
    assert!(
        t1 > last_jump && t1 < 0.1 * sc.sim.t_final,
        "window ends at {t1}"
    );
    let full = hsim::plot::time_window(hsim::plot::TimeRange::Full, std::slice::from_ref(&log));
    assert_eq!(full.1, log.states.last().unwrap().t);
    let svg = d.join("panels.svg");
    let opts = plot_options();
    hsim::plot::plot(&[path], &svg, &opts, &d).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    // One legend entry per kind of jump, counting every jump of that kind.
    for kind in ["D1a", "D3"] {
        let n = log.events.iter().filter(|e| e.kind == kind).count();
        assert!(n > 0);
        assert!(text.contains(&format!("{kind} jump ({n})")), "{kind}: {n}");
    }
    // c never shrinks here: a constant panel, labelled as such, without decimal noise.
    assert!(text.contains("sensor radius c (constant: 0.1)"));
    assert!(!text.contains("0.0999") && !text.contains("0.1000"));
}

#[test]
fn huge_values_do_not_hang_a_plot() {
    let d = dir("plot");
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let path = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let mut log = runlog::read(&path).unwrap();
    let n = log.states.len();
    for s in log.states.iter_mut().skip(n / 2) {
        s.x = 1e306;
        s.distance = f64::INFINITY;
    }
    let svg = d.join("huge.svg");
    hsim::plot::draw_logs(&[log], &svg, &plot_options()).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("path in the plane") && !text.contains("1e306"));
}
