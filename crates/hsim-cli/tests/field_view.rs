//! The field J under the path: `hsim plot`'s heat map (and `--no-field`), and the log's /field
//! grid and moving source (docs/log-format.md, docs/foxglove.md).

mod common;

use common::{plot_options, tmpdir};
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn dir(tag: &str) -> PathBuf {
    tmpdir("field-view", tag)
}

/// A short point-mass run past one obstacle, with `signal` as its `[signal]` table.
fn scenario_text(name: &str, signal: &str) -> String {
    format!(
        "name = \"{name}\"\nt_final = 5.0\n[vehicle]\nstart = [-0.5, 0.5]\n\
         [[obstacles]]\ncenter = [1.0, 0.3]\n{signal}"
    )
}

const PLUME: &str = "[signal]\nkind = \"plume\"\ntarget = [3.0, 0.0]\nrate = 1.0\n\
    diffusivity = 0.05\nradius = 0.05\n[signal.wind]\nspeed = 0.5\ndirection = 3.14159\n";

const MIXTURE: &str = "[signal]\nkind = \"mixture\"\ntarget = [3.0, 0.0]\n\
    [[signal.peaks]]\ncenter = [3.0, 0.0]\namplitude = 2.0\nwidth = 1.0\n\
    [[signal.peaks]]\ncenter = [1.0, 1.5]\namplitude = 1.0\nwidth = 0.4\n";

const MOVING: &str = "[signal]\nkind = \"gaussian\"\ntarget = [3.0, 0.0]\namplitude = 1.0\n\
    width = 1.0\nmotion = { kind = \"linear\", velocity = [0.0, 0.1], at = 0.0 }\n";

fn write_scenario(d: &Path, name: &str, signal: &str) -> PathBuf {
    let p = d.join(format!("{name}.toml"));
    std::fs::write(&p, scenario_text(name, signal)).unwrap();
    p
}

/// The fill colours of every `<rect>` of an SVG, in order.
fn rect_fills(svg: &str) -> Vec<String> {
    svg.split("<rect ")
        .skip(1)
        .filter_map(|r| Some(r.split("fill=\"").nth(1)?.split('"').next()?.to_string()))
        .collect()
}

#[test]
fn a_plot_draws_the_field_under_the_path_and_no_field_leaves_it_out() {
    let d = dir("plot");
    let input = write_scenario(&d, "plume", PLUME);
    let mut opts = plot_options();
    let svg = |name: &str, opts: &hsim::plot::PlotOptions| {
        let out = d.join(name);
        hsim::plot::plot(std::slice::from_ref(&input), &out, opts, &d).unwrap();
        std::fs::read(&out).unwrap()
    };
    let with = svg("with.svg", &opts);
    let again = svg("again.svg", &opts);
    assert_eq!(with, again, "same scenario, same bytes");
    assert!(with.len() < 3 << 20, "{} bytes", with.len());
    let text = String::from_utf8(with).unwrap();
    let fills = rect_fills(&text);
    let distinct: BTreeSet<&String> = fills.iter().collect();
    // Each row of the 160-cell raster is at least one rect; the map's 24 colour steps show.
    assert!(fills.len() > 300, "{} rects", fills.len());
    assert!(distinct.len() >= 20, "{} colours", distinct.len());
    opts.no_field = true;
    let without = String::from_utf8(svg("without.svg", &opts)).unwrap();
    let bare = rect_fills(&without);
    assert!(bare.len() < 20, "{} rects without the field", bare.len());
    assert!(text.contains("path in the plane") && without.contains("path in the plane"));
}

#[test]
fn a_mixture_s_map_runs_from_bright_to_dark() {
    let d = dir("mixture");
    let input = write_scenario(&d, "mixture", MIXTURE);
    let out = d.join("mixture.svg");
    hsim::plot::plot(&[input], &out, &plot_options(), &d).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    // The brightest colour (lowest J: reversed viridis, yellow) and the darkest both appear.
    let fills = rect_fills(&text);
    let rgb: Vec<(u32, u32, u32)> = fills
        .iter()
        .filter_map(|f| u32::from_str_radix(f.strip_prefix('#')?, 16).ok())
        .map(|v| ((v >> 16) & 255, (v >> 8) & 255, v & 255))
        .collect();
    let yellowish = rgb.iter().filter(|(r, g, b)| r > g && g > b && *b < 160);
    assert!(yellowish.count() > 10);
    let purplish = rgb.iter().filter(|(r, g, b)| b > g && r > g);
    assert!(purplish.count() > 10);
}

#[test]
fn a_moving_source_s_track_is_drawn() {
    let d = dir("moving");
    let input = write_scenario(&d, "moving", MOVING);
    let sc = scenario::load(&input).unwrap();
    let log = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let out = d.join("moving.svg");
    hsim::plot::plot(&[log], &out, &plot_options(), &d).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    // The track: a polyline of the track's dark colour from x* (3, 0) to (3, 0.5), 4001 points
    // (those inside the plane).
    let track = text
        .split("<polyline")
        .skip(1)
        .find(|p| p.contains("stroke=\"#282828\""))
        .expect("the source's track");
    let pts = track.split("points=\"").nth(1).unwrap().split('"').next();
    let xs: BTreeSet<&str> = pts
        .unwrap()
        .split_whitespace()
        .filter_map(|p| p.split(',').next())
        .collect();
    assert_eq!(xs.len(), 1, "a vertical track: {xs:?}");
}
