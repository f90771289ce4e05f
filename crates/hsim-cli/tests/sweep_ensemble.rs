//! A sweep's runs in one view (docs/foxglove.md): `hsim sweep --mcap-ensemble` writes one MCAP
//! file with /world and every run of the summary as its own path, whose outcome and assignments
//! are the summary's, the same bytes whatever the thread count; a path that cannot be written
//! and an interrupt leave no file.

use crate::common;

use common::{files_in, grid, hsim_ok, hsim_refused, spawn, tmpdir, write};
use foxglove::messages::SceneUpdate;
use hsim::sweep::{read_rows, Row};
use prost::Message;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn shipped(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../sweeps")
        .join(file)
}

/// What an ensemble file holds, read back with the mcap crate.
struct Ensemble {
    /// Every channel's topic, in channel order.
    topics: Vec<String>,
    /// The one message of each topic, decoded.
    messages: BTreeMap<String, SceneUpdate>,
    /// The metadata records by name.
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

fn read(path: &Path) -> Ensemble {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    let topics = channels.iter().map(|c| c.topic.clone()).collect();
    let mut messages = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let u = SceneUpdate::decode(&m.data[..]).unwrap();
        assert_eq!((m.log_time, m.publish_time), (0, 0), "{}", m.channel.topic);
        let before = messages.insert(m.channel.topic.clone(), u);
        assert!(before.is_none(), "two messages on {}", m.channel.topic);
    }
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    Ensemble {
        topics,
        messages,
        metadata,
    }
}

/// The swept keys, from the CSV summary's header (after run_id and point, before status).
fn keys(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let status = header.iter().position(|h| *h == "status").unwrap();
    header[2..status].iter().map(|s| s.to_string()).collect()
}

/// The run ids of the CSV summary, in its order (an id is never quoted).
fn csv_ids(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect()
}

/// Checks `e` against the summary in `out`: /world first, then one path per row in the
/// summary's order, each with at least two points and its colour, and each run's metadata
/// record with the row's assignments and outcome. The rows, with the colour of each one's path.
fn check(e: &Ensemble, out: &Path, sweep_file: &str) -> Vec<(Row, [u32; 4])> {
    let rows = read_rows(&out.join("summary.jsonl")).unwrap();
    let ids = csv_ids(out);
    assert_eq!(
        rows.iter().map(|r| r.run_id.clone()).collect::<Vec<_>>(),
        ids
    );
    let mut expected = vec!["/world".to_string()];
    expected.extend(ids.iter().map(|id| format!("/runs/{id}/trajectory")));
    assert_eq!(e.topics, expected);
    let world = &e.messages["/world"].entities[0];
    assert_eq!(world.frame_id, "map");
    assert_eq!(world.spheres.len(), 1, "the source");
    let sweep = &e.metadata["sweep"];
    assert_eq!(sweep["sweep_file"], sweep_file);
    assert_eq!(sweep["runs"], rows.len().to_string());
    assert_eq!(sweep["hsim_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(e.metadata.len(), rows.len() + 1);
    let keys = keys(out);
    let mut colours = Vec::new();
    for row in rows {
        let u = &e.messages[&format!("/runs/{}/trajectory", row.run_id)];
        assert_eq!(u.entities.len(), 1);
        let entity = &u.entities[0];
        assert_eq!(
            (entity.frame_id.as_str(), entity.id.as_str()),
            ("map", row.run_id.as_str())
        );
        let line = &entity.lines[0];
        assert!(
            line.points.len() >= 2,
            "{}: {} points",
            row.run_id,
            line.points.len()
        );
        assert!(line.points.len() <= 2000);
        assert!(line
            .points
            .iter()
            .all(|p| p.x.is_finite() && p.y.is_finite()));
        let m = &e.metadata[&format!("runs/{}", row.run_id)];
        for (k, v) in keys.iter().zip(&row.values) {
            assert_eq!(&m[k], v, "{}: {k}", row.run_id);
        }
        assert_eq!(m["run_id"], row.run_id);
        assert_eq!(m["point"], row.point.to_string());
        // The rerun's outcome is the sweep's.
        assert_eq!(m["status"], row.status.as_str(), "{}", row.run_id);
        assert_eq!(m["success"], row.success.to_string());
        let distance = row.final_distance.map_or(String::new(), |d| format!("{d}"));
        assert_eq!(m["final_distance"], distance, "{}", row.run_id);
        assert_eq!(m["path_points"], line.points.len().to_string());
        let c = line.color.unwrap();
        let rgba = [c.r, c.g, c.b, c.a].map(|v| (v * 255.0).round() as u32);
        colours.push((row, rgba));
    }
    colours
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The shipped limit search: every run it executed, the bisection's included, is a path; the
/// converged ones green, the others not; one thread or two, the same bytes.
#[test]
fn a_limit_search_in_one_view_whatever_the_thread_count() {
    let d = tmpdir("ensemble", "limit");
    let sweep = shipped("ci_limit.toml");
    let mut files = Vec::new();
    for t in ["1", "2"] {
        let out = d.join(format!("out{t}"));
        let ens = d.join(format!("ens{t}.mcap"));
        let printed = hsim_ok(&[
            "sweep",
            path_str(&sweep),
            "--out",
            path_str(&out),
            "--threads",
            t,
            "--mcap-ensemble",
            path_str(&ens),
        ]);
        assert!(
            printed.contains(&format!("16 runs in one view -> {}", ens.display())),
            "{printed}"
        );
        files.push(std::fs::read(&ens).unwrap());
        // The layout beside it names /world and every run's topic in its one 3D panel.
        let layout = d.join(format!("ens{t}.layout.json"));
        let layout: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&layout).unwrap()).unwrap();
        let topics = &layout["configById"]["3D!hsimensemble"]["topics"];
        let mut named: Vec<String> = topics.as_object().unwrap().keys().cloned().collect();
        let mut expected: Vec<String> = csv_ids(&out)
            .iter()
            .map(|id| format!("/runs/{id}/trajectory"))
            .chain(["/world".to_string()])
            .collect();
        named.sort();
        expected.sort();
        assert_eq!(named, expected);
        assert_eq!(layout["layout"], "3D!hsimensemble");
        let colours = check(&read(&ens), &out, "ci_limit.toml");
        assert_eq!(colours.len(), 16, "two points, eight runs each");
        let green = [44, 160, 44, 204];
        let (ok, held): (Vec<_>, Vec<_>) = colours.iter().partition(|(r, _)| r.success);
        assert!(!ok.is_empty() && !held.is_empty());
        assert!(ok.iter().all(|(_, c)| *c == green), "{ok:?}");
        assert!(held.iter().all(|(_, c)| *c != green), "{held:?}");
        assert!(held
            .iter()
            .all(|(r, _)| r.status.as_str() == "not_converged"));
    }
    assert!(
        files[0] == files[1],
        "the ensemble depends on the thread count"
    );
    assert_eq!(
        files_in(&d),
        [
            "ens1.layout.json",
            "ens1.mcap",
            "ens2.layout.json",
            "ens2.mcap",
            "out1",
            "out2"
        ]
    );
}

/// A grid with collided, converged and held runs (sampled slowly, the vehicle runs into the
/// disc), the file named by the sweep file's key, relative to --out; the flag wins over the key.
#[test]
fn each_outcome_has_its_colour_and_the_sweep_file_can_name_the_file() {
    let d = tmpdir("ensemble", "colours");
    write(
        &d,
        "disc.toml",
        "name = \"disc\"\nt_final = 60.0\n[vehicle]\nstart = [-0.5, 0.0]\n[controller]\n\
         k = 0.05\nomega = 50.0\na = 0.05\n[[obstacles]]\ncenter = [0.0, 0.0]\nradius = 0.1\n\
         [sampling]\nrate = 5.0\n",
    );
    let sweep = write(
        &d,
        "mixed.toml",
        "base = \"disc.toml\"\nmcap_ensemble = \"views/all.mcap\"\n[[axis]]\n\
         zip = [\"vehicle.start\", \"sampling.rate\"]\n\
         values = [[[-0.5, 0.0], 5.0], [[-0.5, 0.5], 200.0]]\n[[axis]]\n\
         key = \"perturbation.epsilon\"\nvalues = [0.0, 3.0]\n",
    );
    let out = d.join("out");
    hsim_ok(&["sweep", path_str(&sweep), "--out", path_str(&out)]);
    let ens = out.join("views/all.mcap");
    let colours = check(&read(&ens), &out, "mixed.toml");
    let by_status: BTreeMap<&str, Vec<[u32; 4]>> =
        colours.iter().fold(BTreeMap::new(), |mut m, (r, c)| {
            m.entry(r.status.as_str()).or_default().push(*c);
            m
        });
    assert_eq!(
        by_status.keys().copied().collect::<Vec<_>>(),
        ["collided", "converged", "not_converged"],
        "{colours:?}"
    );
    let one = |s: &str| {
        let cs = &by_status[s];
        assert!(cs.windows(2).all(|w| w[0] == w[1]), "{s}: {cs:?}");
        cs[0]
    };
    assert_eq!(one("converged"), [44, 160, 44, 204]);
    assert_eq!(one("collided"), [214, 39, 40, 204]);
    assert_eq!(one("not_converged"), [255, 127, 14, 204]);
    // The flag wins over the file's key.
    let out2 = d.join("out2");
    let flag = d.join("flag.mcap");
    let args = [
        "sweep",
        path_str(&sweep),
        "--out",
        path_str(&out2),
        "--mcap-ensemble",
    ];
    hsim_ok(&[&args[..], &[path_str(&flag)]].concat());
    assert!(flag.exists() && !out2.join("views").exists());
    assert!(std::fs::read(&flag).unwrap() == std::fs::read(&ens).unwrap());
}

#[test]
fn an_ensemble_that_cannot_be_written_exits_2_and_leaves_nothing() {
    let d = tmpdir("ensemble", "unwritable");
    write(&d, "a-file", "not a folder");
    let sweep = shipped("ci_grid.toml");
    let out = d.join("out");
    for bad in [d.join("a-file/sub/ens.mcap"), d.clone()] {
        let err = hsim_refused(&[
            "sweep",
            path_str(&sweep),
            "--out",
            path_str(&out),
            "--mcap-ensemble",
            path_str(&bad),
        ]);
        assert!(
            err.contains(&format!("cannot write {}", bad.display())),
            "{err}"
        );
        // Refused before anything ran or was written.
        assert_eq!(files_in(&d), ["a-file"], "{err}");
    }
}

/// Sends SIGINT to `child` once `ready` holds (or after two minutes).
fn interrupt_when(child: &std::process::Child, ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

/// Ctrl-C while the runs run, and while they are run again for the file: exit 130, no file and
/// nothing temporary; --resume then writes it.
#[test]
fn an_interrupted_sweep_leaves_no_ensemble() {
    let d = tmpdir("ensemble", "interrupt");
    // Four runs of about a second each.
    let g = grid(&d, 2500.0, 0.004, 1);
    let out = d.join("out");
    let ens = d.join("ens.mcap");
    let args = [
        "sweep",
        path_str(&g),
        "--out",
        path_str(&out),
        "--threads",
        "1",
        "--mcap-ensemble",
        path_str(&ens),
    ];
    let rows = || {
        std::fs::read_to_string(out.join("summary.jsonl"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let stops: [(&str, &dyn Fn() -> bool); 2] = [
        ("running", &|| {
            d.join(".ens.mcap.tmp").exists() && out.exists()
        }),
        ("rerunning", &|| rows() == 4),
    ];
    for (when, ready) in stops {
        let _ = std::fs::remove_dir_all(&out);
        let child = spawn(&args);
        interrupt_when(&child, ready);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{when}: {err}");
        assert_eq!(files_in(&d), ["grid.toml", "out"], "{when}");
    }
    assert_eq!(rows(), 4, "the interrupt came after the runs");
    hsim_ok(&[&args[..], &["--resume"]].concat());
    assert_eq!(check(&read(&ens), &out, "grid.toml").len(), 4);
}
