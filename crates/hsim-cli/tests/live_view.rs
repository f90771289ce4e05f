//! `hsim run --live` end to end against a WebSocket client of the Foxglove protocol (tungstenite,
//! already under the SDK's server): signals end a run whatever the pacing or the clients do, and
//! the live options are checked before anything runs. (scripts/ci/live.sh drives the same
//! server with a client that is not Rust.)

use crate::common;

use common::{files_in, scenarios, tmpdir, write};
use hsim::log::live::Speed;
use hsim::Error;
use hybrid_core::SplitMix64;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

/// A hang check, not a speed assertion: a run still going this long after a signal ignored it.
const HANG: Duration = Duration::from_secs(20);

/// `hsim run --live --port 0` of `scenario` into `out`, and the port it took (from the line it
/// prints on standard error; the rest of standard error is drained).
fn serve(scenario: &Path, out: &Path, speed: &str) -> (Child, u16) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(["run", "--live", "--port", "0", "--speed", speed, "--out"])
        .arg(out)
        .arg(scenario)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start hsim");
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let port = loop {
        let line = lines.next().expect("hsim printed its port").unwrap();
        if let Some(rest) = line.split("ws://127.0.0.1:").nth(1) {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            break digits.parse().unwrap();
        }
    };
    std::thread::spawn(move || lines.for_each(drop));
    (child, port)
}

/// Connects with the SDK's subprotocol, subscribes to every channel it advertises and reads
/// until the first message of the run arrives; the caller may then stop reading.
fn subscribe(port: u16) -> WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>> {
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    let proto = "foxglove.sdk.v1".parse().unwrap();
    req.headers_mut().insert("Sec-WebSocket-Protocol", proto);
    let (mut ws, _) = tungstenite::connect(req).expect("connect to the live view");
    let channels = loop {
        if let Message::Text(t) = ws.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                break v["channels"].as_array().unwrap().clone();
            }
        }
    };
    let subs: Vec<serde_json::Value> = channels
        .iter()
        .enumerate()
        .map(|(i, c)| serde_json::json!({"id": i, "channelId": c["id"]}))
        .collect();
    let msg = serde_json::json!({"op": "subscribe", "subscriptions": subs});
    ws.send(Message::text(msg.to_string())).unwrap();
    while !matches!(ws.read().unwrap(), Message::Binary(_)) {}
    ws
}

fn signal(child: &Child, sig: &str) {
    let kill = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

/// How `child` ended, or a failure (after killing it) when it is still running after [`HANG`].
fn ended(child: &mut Child, what: &str) -> ExitStatus {
    let since = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if since.elapsed() > HANG {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: hsim still running {HANG:?} later");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// pm_two_obstacles logging `rate` samples per simulated second.
fn scenario(d: &Path, rate: f64) -> PathBuf {
    let text = std::fs::read_to_string(scenarios().join("pm_two_obstacles.toml")).unwrap();
    let text = text.replace("rate = 100.0 ", &format!("rate = {rate:?} "));
    assert!(text.contains(&format!("rate = {rate:?}")));
    write(d, "live.toml", &text)
}

#[test]
fn a_signal_ends_a_slowly_paced_run() {
    let d = tmpdir("live", "slow");
    let out = d.join("out");
    // A simulated hundredth of a second every 100 wall seconds: the view waits between
    // messages when the signal comes.
    let (mut child, port) = serve(&scenario(&d, 100.0), &out, "1e-4");
    let _client = subscribe(port);
    signal(&child, "-INT");
    let status = ended(&mut child, "SIGINT at --speed 1e-4");
    assert_eq!(status.code(), Some(130));
    assert!(files_in(&out).is_empty(), "{:?} left", files_in(&out));
}

#[test]
fn a_signal_ends_a_run_whose_client_stopped_reading() {
    for sig in ["-INT", "-TERM"] {
        let d = tmpdir("live", &format!("stalled{sig}"));
        let out = d.join("out");
        // Megabytes per wall second: the client's socket and the server's fill within a second
        // once the client stops reading, and the run is far from its end.
        let (mut child, port) = serve(&scenario(&d, 1000.0), &out, "50");
        let stalled = subscribe(port);
        std::thread::sleep(Duration::from_secs(3));
        signal(&child, sig);
        let status = ended(&mut child, &format!("{sig} with a stalled client"));
        drop(stalled);
        assert_eq!(status.code(), Some(130), "{sig}");
        assert!(
            files_in(&out).is_empty(),
            "{sig}: {:?} left",
            files_in(&out)
        );
    }
}

#[test]
fn a_run_ends_by_itself_even_if_a_client_stopped_reading() {
    let d = tmpdir("live", "ends");
    let out = d.join("out");
    let text = std::fs::read_to_string(scenario(&d, 1000.0)).unwrap();
    let sc = write(
        &d,
        "short.toml",
        &text.replace("t_final = 2500.0", "t_final = 300.0"),
    );
    let (mut child, port) = serve(&sc, &out, &Speed::MAX.to_string());
    let stalled = subscribe(port);
    let status = ended(&mut child, "the end of a run with a stalled client");
    drop(stalled);
    assert_eq!(status.code(), Some(0));
    assert_eq!(files_in(&out), vec!["pm_two_obstacles.mcap".to_string()]);
}

/// Speeds outside [`Speed::MIN`, `Speed::MAX`] (drawn from a seeded generator over the whole
/// range of doubles, and the special ones) are refused with a typed error naming `--speed`; the
/// bounds and values inside them are taken.
#[test]
fn speeds_the_pacing_cannot_represent_are_refused() {
    let mut rng = SplitMix64::new(32);
    let mut bad = vec![0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    bad.extend([
        1e-300,
        1e-21,
        1e-7,
        1.0000001e9,
        1e300,
        f64::MAX,
        f64::MIN_POSITIVE,
    ]);
    for _ in 0..2000 {
        let v = f64::from_bits(rng.next_u64());
        if !(Speed::MIN..=Speed::MAX).contains(&v) {
            bad.push(v);
        }
    }
    for v in bad {
        match Speed::new(v) {
            Err(Error::Usage { option, reason }) => {
                assert_eq!(option, "--speed", "{v}");
                assert!(reason.contains(&format!("got {v:?}")), "{v}: {reason}");
            }
            other => panic!("--speed {v}: {other:?}"),
        }
    }
    for v in [Speed::MIN, 1e-4, 1.0, 40.0, Speed::MAX] {
        assert_eq!(Speed::new(v).unwrap().get(), v);
    }
}

/// The same at the command line, with bad ports: exit 2, the option named, nothing run (the
/// scenario is not even read) and nothing written.
#[test]
fn bad_live_options_exit_2_naming_the_option() {
    let d = tmpdir("live", "options");
    let out = d.join("out");
    let sc = scenario(&d, 100.0);
    let cases = [
        ("--speed", "1e-300"),
        ("--speed", "1e-21"),
        ("--speed", "0"),
        ("--speed", "-3"),
        ("--speed", "nan"),
        ("--speed", "inf"),
        ("--speed", "-inf"),
        ("--speed", "1e300"),
        ("--speed", "fast"),
        ("--speed", ""),
        ("--port", "65536"),
        ("--port", "-1"),
        ("--port", "1e3"),
        ("--port", "http"),
        ("--port", ""),
    ];
    for (option, value) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_hsim"))
            .args(["run", "--live", &format!("{option}={value}"), "--out"])
            .arg(&out)
            .arg(&sc)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{option} {value}: {err}");
        assert!(err.contains(option), "{option} {value}: {err}");
        assert!(!out.exists(), "{option} {value}: output written");
    }
}
