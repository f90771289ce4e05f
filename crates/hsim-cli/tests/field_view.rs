//! The field J under the path: `hsim plot`'s heat map (and `--no-field`), and the log's /field
//! grid and moving source (docs/log-format.md, docs/foxglove.md).

use crate::common;

use common::{plot_options, tmpdir};
use hsim::runner::{run_scenario, RunOptions};
use hsim::scenario;
use prost::Message;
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

/// Every message on `topic` of the log at `path`: (log time, schema name, data).
fn messages(path: &Path, topic: &str) -> Vec<(u64, String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            let schema = m.channel.schema.as_ref().map(|s| s.name.clone());
            (m.log_time, schema.unwrap_or_default(), m.data.to_vec())
        })
        .collect()
}

#[test]
fn the_log_holds_the_field_on_a_grid_of_j_at_t_0() {
    let d = dir("log-field");
    for (name, signal) in [("mixture", MIXTURE), ("plume", PLUME)] {
        let sc = scenario::load(&write_scenario(&d, name, signal)).unwrap();
        let path = run_scenario(&sc, RunOptions::logged(&d))
            .unwrap()
            .log
            .unwrap();
        let field = messages(&path, "/field");
        assert_eq!(field.len(), 1, "{name}: one /field message");
        let (ns, schema, data) = &field[0];
        assert_eq!((*ns, schema.as_str()), (0, "foxglove.Grid"));
        let g = foxglove::messages::Grid::decode(&data[..]).unwrap();
        let area = hsim::log::FieldArea::around(
            &sc.plane().unwrap().setting,
            sc.plane().unwrap().start,
            sc.sim.t_final,
        );
        assert_eq!(g.frame_id, "map");
        assert_eq!(g.column_count, area.columns);
        assert_eq!((g.cell_stride, g.row_stride), (4, 4 * area.columns));
        assert_eq!(g.data.len() as u32, 4 * area.columns * area.rows);
        assert_eq!(area.columns.max(area.rows), hsim::log::field::CELLS);
        assert_eq!(g.fields.len(), 1);
        assert_eq!((g.fields[0].name.as_str(), g.fields[0].offset), ("J", 0));
        let cell = g.cell_size.unwrap();
        assert_eq!((cell.x, cell.y), (area.cell, area.cell));
        let corner = g.pose.unwrap().position.unwrap();
        assert_eq!((corner.x, corner.y), (area.origin[0], area.origin[1]));
        // The grid covers the start and the source.
        for p in [
            sc.plane().unwrap().start,
            sc.plane().unwrap().setting.signal.target_at(0.0),
        ] {
            let ik = (p - area.origin) / area.cell;
            let (i, k) = (ik[0], ik[1]);
            assert!(i > 0.0 && k > 0.0 && i < area.columns as f64 && k < area.rows as f64);
        }
        let at = |i: u32, k: u32| {
            let b = (k * g.row_stride + i * g.cell_stride) as usize;
            f32::from_le_bytes(g.data[b..b + 4].try_into().unwrap())
        };
        let mut seen = BTreeSet::new();
        for (i, k) in [
            (0, 0),
            (7, area.rows / 3),
            (area.columns / 2, area.rows / 2),
            (area.columns - 1, area.rows - 1),
        ] {
            let x =
                area.origin + controllers::Vec2::new(i as f64 + 0.5, k as f64 + 0.5) * area.cell;
            let want = sc.plane().unwrap().setting.signal.value(0.0, &x) as f32;
            assert_eq!(at(i, k), want, "{name}: cell ({i}, {k})");
            seen.insert(at(i, k).to_bits());
        }
        assert!(seen.len() >= 3, "{name}: J varies over the grid");
        // A source and obstacles that stand still: /world only at t = 0.
        assert_eq!(messages(&path, "/world").len(), 1);
    }
}

#[test]
fn a_moving_source_moves_on_world() {
    let d = dir("log-moving");
    let sc = scenario::load(&write_scenario(&d, "moving", MOVING)).unwrap();
    let path = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let worlds = messages(&path, "/world");
    // One at t = 0 and one per later sample time: 100 per second for 5 s.
    assert_eq!(worlds.len(), 501);
    let source = |data: &[u8]| {
        let u = foxglove::messages::SceneUpdate::decode(data).unwrap();
        let p = u.entities[0].spheres[0].pose.unwrap().position.unwrap();
        controllers::Vec2::new(p.x, p.y)
    };
    for (ns, _, data) in &worlds {
        let want = sc
            .plane()
            .unwrap()
            .setting
            .signal
            .target_at(*ns as f64 * 1e-9);
        assert!((source(data) - want).norm() < 1e-12, "at {ns} ns");
    }
    assert_eq!(source(&worlds[0].2), controllers::Vec2::new(3.0, 0.0));
    let last = source(&worlds[500].2);
    assert!(
        (last - controllers::Vec2::new(3.0, 0.5)).norm() < 1e-9,
        "{last:?}"
    );
}

#[test]
fn the_same_scenario_gives_the_same_log() {
    let d = dir("log-bytes");
    let input = write_scenario(&d, "mixture", MIXTURE);
    let sc = scenario::load(&input).unwrap();
    let mut logs = Vec::new();
    for sub in ["a", "b"] {
        let out = d.join(sub);
        std::fs::create_dir_all(&out).unwrap();
        let path = run_scenario(&sc, RunOptions::logged(&out))
            .unwrap()
            .log
            .unwrap();
        logs.push(std::fs::read(path).unwrap());
    }
    assert_eq!(logs[0], logs[1]);
}
