//! Reading an hsim log back: the scenario, the outcome, the jumps and the /state samples
//! (for `hsim inspect` and `hsim plot`).

use crate::error::HsimError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One /state sample.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StatePoint {
    /// Ordinary time (s).
    pub t: f64,
    /// Jump counter.
    pub j: u64,
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Mode.
    pub q: u8,
    /// Obstacles handled.
    pub p: u8,
    /// Sensor radius.
    pub c: f64,
    /// Distance to the source.
    pub distance: f64,
}

/// One /events entry.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Simulated time (s).
    pub t: f64,
    /// Which set fired.
    pub kind: String,
    /// The full message.
    pub message: String,
}

/// What a log holds, read back.
#[derive(Debug, Clone, Serialize)]
pub struct RunLog {
    /// The file.
    pub file: String,
    /// Metadata "scenario" (hsim version, revision, parameters as JSON).
    pub scenario: BTreeMap<String, String>,
    /// The attached scenario file as given.
    pub scenario_toml: String,
    /// Metadata "outcome".
    pub outcome: BTreeMap<String, String>,
    /// Every jump.
    pub events: Vec<Event>,
    /// Every /state sample (omitted from JSON output).
    #[serde(skip)]
    pub states: Vec<StatePoint>,
    /// Message counts by topic.
    pub topics: BTreeMap<String, u64>,
}

impl RunLog {
    /// The resolved parameters (metadata "scenario", key "parameters").
    pub fn parameters(&self) -> Option<serde_json::Value> {
        serde_json::from_str(self.scenario.get("parameters")?).ok()
    }
}

/// Reads `path`; errors name the file.
pub fn read(path: &Path) -> Result<RunLog, HsimError> {
    let err = |m: String| HsimError::scenario(path, 0, "", m);
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read: {e}")))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| err(format!("not a readable MCAP file: {e}")))?
        .ok_or_else(|| err("the MCAP file has no summary section".into()))?;
    let mut metadata = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx).map_err(|e| err(format!("metadata: {e}")))?;
        metadata.insert(m.name, m.metadata);
    }
    let mut scenario_toml = String::new();
    for idx in &summary.attachment_indexes {
        if idx.name == "scenario.toml" {
            let a =
                mcap::read::attachment(&bytes, idx).map_err(|e| err(format!("attachment: {e}")))?;
            scenario_toml = String::from_utf8_lossy(&a.data).into_owned();
        }
    }
    let mut events = Vec::new();
    let mut states = Vec::new();
    let mut topics = BTreeMap::new();
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| err(format!("{e}")))?;
    for m in stream {
        let m = m.map_err(|e| err(format!("reading messages: {e}")))?;
        *topics.entry(m.channel.topic.clone()).or_insert(0u64) += 1;
        match m.channel.topic.as_str() {
            "/events" => {
                let v: serde_json::Value =
                    serde_json::from_slice(&m.data).map_err(|e| err(format!("/events: {e}")))?;
                events.push(Event {
                    t: m.log_time as f64 * 1e-9,
                    kind: v["name"].as_str().unwrap_or("").to_string(),
                    message: v["message"].as_str().unwrap_or("").to_string(),
                });
            }
            "/state" => {
                let v: serde_json::Value =
                    serde_json::from_slice(&m.data).map_err(|e| err(format!("/state: {e}")))?;
                let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
                states.push(StatePoint {
                    t: f("t"),
                    j: v["j"].as_u64().unwrap_or(0),
                    x: f("x"),
                    y: f("y"),
                    q: v["q"].as_u64().unwrap_or(1) as u8,
                    p: v["p"].as_u64().unwrap_or(0) as u8,
                    c: f("c"),
                    distance: f("distance"),
                });
            }
            _ => {}
        }
    }
    Ok(RunLog {
        file: path.display().to_string(),
        scenario: metadata.remove("scenario").unwrap_or_default(),
        scenario_toml,
        outcome: metadata.remove("outcome").unwrap_or_default(),
        events,
        states,
        topics,
    })
}

/// `hsim inspect`: the scenario, the outcome and the jumps of a log, as text or JSON.
pub fn inspect(path: &Path, json: bool) -> Result<String, HsimError> {
    let log = read(path)?;
    if json {
        return serde_json::to_string_pretty(&log).map_err(|e| HsimError::output(path, e));
    }
    let mut s = String::new();
    let get = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_default();
    s.push_str(&format!(
        "{}: run {:?}, hsim {} (revision {})\n",
        log.file,
        get(&log.scenario, "name"),
        get(&log.scenario, "hsim_version"),
        get(&log.scenario, "git_revision")
    ));
    s.push_str("\noutcome:\n");
    for (k, v) in &log.outcome {
        s.push_str(&format!("  {k:<16} {v}\n"));
    }
    s.push_str(&format!("\njumps ({}):\n", log.events.len()));
    for e in &log.events {
        s.push_str(&format!("  {}\n", e.message));
    }
    s.push_str("\nmessages:\n");
    for (t, n) in &log.topics {
        s.push_str(&format!("  {t:<12} {n}\n"));
    }
    s.push_str(&format!(
        "\nscenario ({}):\n{}",
        get(&log.scenario, "scenario_file"),
        log.scenario_toml
    ));
    Ok(s)
}
