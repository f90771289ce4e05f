//! `hsim plot` of a sweep's runs in one file (`hsim sweep --mcap-ensemble`): the plane with the
//! obstacles and the source of /world, one polyline per run of the summary in its outcome's
//! colour, a legend counting each outcome; a file it cannot draw ends with exit code 2, naming
//! it, and leaves no SVG.

use crate::common;

use common::{hsim, hsim_ok, hsim_refused, tmpdir, write};
use controllers::{Obstacle, Status, Vec2};
use foxglove::messages::SceneUpdate;
use hsim::log::ensemble::{EnsembleHeader, EnsembleSink};
use hsim::sweep::read_rows;
use prost::Message;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn shipped(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../sweeps")
        .join(file)
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The obstacles of the file's /world, read with the mcap crate.
fn world_obstacles(ens: &Path) -> usize {
    let bytes = std::fs::read(ens).unwrap();
    let world = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .find(|m| m.channel.topic == "/world")
        .expect("/world");
    let u = SceneUpdate::decode(&world.data[..]).unwrap();
    u.entities.iter().map(|e| e.cylinders.len()).sum()
}

/// The colours of `hsim plot`'s status map, as the SVG writes them.
const STATUS_COLOURS: [(&str, &str); 4] = [
    ("converged", "#2CA02C"),
    ("not_converged", "#FF7F0E"),
    ("collided", "#D62728"),
    ("diverged", "#9467BD"),
];

/// Each element `<tag .../>` of the SVG, its attributes' text.
fn elements<'a>(svg: &'a str, tag: &str) -> Vec<&'a str> {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .map(|e| e.split("/>").next().unwrap())
        .collect()
}

fn attribute<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    element
        .split(&format!(" {name}=\""))
        .nth(1)?
        .split('"')
        .next()
}

/// The text of every `<text>` element.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|t| t.split_once('>'))
        .map(|(_, rest)| rest.split("</text>").next().unwrap().trim().to_string())
        .collect()
}

/// The shipped limit search: one polyline per row of the summary, in the colour of its status,
/// the obstacle discs of /world, the legend counting the summary's statuses.
#[test]
fn a_sweeps_runs_in_one_file_are_one_picture() {
    let d = tmpdir("ensemble-pictures", "limit");
    let out = d.join("out");
    let ens = d.join("runs.mcap");
    let sweep = shipped("ci_limit.toml");
    hsim_ok(&[
        "sweep",
        path_str(&sweep),
        "--out",
        path_str(&out),
        "--mcap-ensemble",
        path_str(&ens),
    ]);
    let svg = d.join("runs.svg");
    hsim_ok(&["plot", path_str(&ens), "-o", path_str(&svg)]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(!d.join("runs.svg.tmp").exists());

    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let runs = csv.lines().count() - 1;
    let rows = read_rows(&out.join("summary.jsonl")).unwrap();
    assert_eq!(rows.len(), runs);
    let mut statuses: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &rows {
        *statuses.entry(r.status.as_str()).or_default() += 1;
    }
    assert!(statuses.len() >= 2, "converged and held runs: {statuses:?}");

    // One path per run, each in its status's colour (the axes' lines are black and opaque).
    let paths: Vec<&str> = elements(&text, "polyline")
        .into_iter()
        .filter(|p| attribute(p, "stroke") != Some("#000000"))
        .collect();
    assert_eq!(paths.len(), runs, "one polyline per row of summary.csv");
    for (status, colour) in STATUS_COLOURS {
        let n = paths
            .iter()
            .filter(|p| attribute(p, "stroke") == Some(colour))
            .count();
        assert_eq!(n, statuses.get(status).copied().unwrap_or(0), "{status}");
    }
    for p in &paths {
        let points = attribute(p, "points").unwrap().split_whitespace().count();
        assert!(points >= 2, "a path of {points} points");
    }

    // The obstacles of /world as discs (a circle is a polygon of 97 points).
    let discs = elements(&text, "polygon")
        .into_iter()
        .filter(|p| attribute(p, "points").unwrap().split_whitespace().count() == 97)
        .count();
    assert_eq!(discs, world_obstacles(&ens));
    assert!(discs >= 1);

    // Title and legend: the sweep's name and run count, each outcome with its count.
    let labels = texts(&text);
    assert!(
        labels.contains(&format!("ci_limit: {runs} runs")),
        "{labels:?}"
    );
    assert!(labels.contains(&"source".to_string()));
    for (status, n) in &statuses {
        let entry = format!("{} {n}", status.replace('_', " "));
        assert!(labels.contains(&entry), "{entry:?} not in {labels:?}");
    }
    let entries = labels
        .iter()
        .filter(|t| {
            STATUS_COLOURS
                .iter()
                .any(|(s, _)| t.starts_with(&format!("{} ", s.replace('_', " "))))
        })
        .count();
    assert_eq!(entries, statuses.len(), "{labels:?}");

    // --title replaces the title.
    hsim_ok(&[
        "plot",
        path_str(&ens),
        "-o",
        path_str(&svg),
        "--title",
        "every run",
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(texts(&text).contains(&"every run".to_string()));
}

/// An ensemble file written with the library's writer: `runs` paths, with their metadata
/// records unless `records` is false.
fn handmade(d: &Path, name: &str, runs: &[(&str, Status)], records: bool) -> PathBuf {
    let path = d.join(name);
    let obstacles = [Obstacle::fixed(Vec2::new(1.0, 0.0), 0.2)];
    let signal = controllers::Signal::quadratic(Vec2::new(3.0, 0.0));
    let header = EnsembleHeader {
        world: hsim::log::World::Plane {
            obstacles: &obstacles,
            signal: &signal,
        },
        metadata: BTreeMap::from([("name".to_string(), "handmade".to_string())]),
        sweep_text: "",
        compression: hsim::scenario::LogCompression::Zstd,
    };
    let file = std::fs::File::create(&path).unwrap();
    let mut sink = EnsembleSink::new(std::io::BufWriter::new(file), &header).unwrap();
    let line = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [3.0, 0.0, 0.0]];
    for (id, status) in runs {
        sink.path(id, &line, *status).unwrap();
    }
    if records {
        for (id, status) in runs {
            let m = BTreeMap::from([("status".to_string(), status.as_str().to_string())]);
            sink.metadata(format!("runs/{id}"), m).unwrap();
        }
    }
    sink.finish().unwrap();
    path
}

/// A refused plot: exit code 2, the message naming `file` and containing `needle`, no SVG.
fn refused(args: &[&str], file: &Path, svg: &Path, needle: &str) {
    let err = hsim_refused(args);
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(!svg.exists(), "{err}");
}

#[test]
fn a_file_it_cannot_draw_exits_2_and_names_it() {
    let d = tmpdir("ensemble-pictures", "refused");
    let svg = d.join("out.svg");
    let s = path_str(&svg);
    // Not an MCAP file.
    let text = write(&d, "text.mcap", "not an MCAP file\n");
    let args = ["plot", path_str(&text), "-o", s];
    refused(&args, &text, &svg, "not an hsim log");
    // An ensemble without a run.
    let empty = handmade(&d, "empty.mcap", &[], true);
    let args = ["plot", path_str(&empty), "-o", s];
    refused(&args, &empty, &svg, "without a run");
    // A run without its metadata record.
    let runs = [("00000000000000aa", Status::Converged)];
    let bare = handmade(&d, "bare.mcap", &runs, false);
    let args = ["plot", path_str(&bare), "-o", s];
    refused(
        &args,
        &bare,
        &svg,
        "no metadata record `runs/00000000000000aa`",
    );
    // An ensemble among other inputs.
    let one = handmade(&d, "one.mcap", &runs, true);
    let args = ["plot", path_str(&one), path_str(&one), "-o", s];
    refused(&args, &one, &svg, "drawn alone");
    // `hsim inspect` says what the file is.
    let o = hsim(&["inspect", path_str(&one)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("a sweep's runs in one file"), "{err}");
    // Alone, it draws: one path, the disc, the legend.
    hsim_ok(&["plot", path_str(&one), "-o", s]);
    let text = std::fs::read_to_string(&svg).unwrap();
    let t = texts(&text);
    assert!(t.contains(&"handmade: 1 run".to_string()), "{t:?}");
    assert!(t.contains(&"converged 1".to_string()), "{t:?}");
    let green = elements(&text, "polyline")
        .into_iter()
        .filter(|p| attribute(p, "stroke") == Some("#2CA02C"))
        .count();
    assert_eq!(green, 1);
}
