//! Reading an hsim log back: the scenario, the outcome, the jumps and the /state samples (for
//! `hsim inspect` and `hsim plot`).

use crate::log::foxglove;
use crate::log::state::StateSample;
use crate::scenario::ScenarioFile;
use crate::{outln, Error};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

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
    /// The scenario the run used, every default filled in (metadata "scenario", "parameters").
    #[serde(skip)]
    pub parameters: ScenarioFile,
    /// The attached scenario file as given.
    pub scenario_toml: String,
    /// Metadata "outcome".
    pub outcome: BTreeMap<String, String>,
    /// Every jump.
    pub events: Vec<Event>,
    /// Every /state sample (omitted from JSON output).
    #[serde(skip)]
    pub states: Vec<StateSample>,
    /// Message counts by topic.
    pub topics: BTreeMap<String, u64>,
}

impl RunLog {
    /// The run's name.
    pub fn name(&self) -> &str {
        self.scenario
            .get("name")
            .map_or(self.file.as_str(), String::as_str)
    }
}

/// Reads `path`; a file that is not a complete hsim log is [`Error::NotALog`].
pub fn read(path: &Path) -> Result<RunLog, Error> {
    let not = |reason: String| Error::NotALog {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| not(format!("not a readable MCAP file: {e}")))?
        .ok_or_else(|| not("the MCAP file has no summary section".into()))?;
    let mut metadata = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, idx).map_err(|e| not(format!("metadata: {e}")))?;
        metadata.insert(m.name, m.metadata);
    }
    let scenario = metadata
        .remove("scenario")
        .ok_or_else(|| not("no `scenario` metadata".into()))?;
    let parameters = scenario
        .get("parameters")
        .and_then(|p| serde_json::from_str(p).ok())
        .ok_or_else(|| not("the `scenario` metadata has no readable `parameters`".into()))?;
    let mut scenario_toml = String::new();
    for idx in summary
        .attachment_indexes
        .iter()
        .filter(|i| i.name == "scenario.toml")
    {
        let a = mcap::read::attachment(&bytes, idx).map_err(|e| not(format!("attachment: {e}")))?;
        scenario_toml = String::from_utf8_lossy(&a.data).into_owned();
    }
    let mut log = RunLog {
        file: path.display().to_string(),
        scenario,
        parameters,
        scenario_toml,
        outcome: metadata.remove("outcome").unwrap_or_default(),
        events: Vec::new(),
        states: Vec::new(),
        topics: BTreeMap::new(),
    };
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| not(e.to_string()))?;
    for m in stream {
        let m = m.map_err(|e| not(format!("reading messages: {e}")))?;
        *log.topics.entry(m.channel.topic.clone()).or_insert(0) += 1;
        match m.channel.topic.as_str() {
            "/events" => {
                let e: foxglove::Log =
                    serde_json::from_slice(&m.data).map_err(|e| not(format!("/events: {e}")))?;
                log.events.push(Event {
                    t: m.log_time as f64 * 1e-9,
                    kind: e.name,
                    message: e.message,
                });
            }
            "/state" => log
                .states
                .push(serde_json::from_slice(&m.data).map_err(|e| not(format!("/state: {e}")))?),
            _ => {}
        }
    }
    Ok(log)
}

/// `hsim inspect`: the scenario, the outcome and the jumps of a log, as text or JSON.
pub fn inspect(path: &Path, json: bool, out: &mut dyn Write) -> Result<(), Error> {
    let log = read(path)?;
    if json {
        let text = serde_json::to_string_pretty(&log).map_err(|e| Error::Stdout(e.into()))?;
        return outln!(out, "{text}");
    }
    let get = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_default();
    outln!(
        out,
        "{}: run {:?}, hsim {} (revision {})",
        log.file,
        log.name(),
        get(&log.scenario, "hsim_version"),
        get(&log.scenario, "git_revision")
    )?;
    outln!(out, "\noutcome:")?;
    for (k, v) in &log.outcome {
        outln!(out, "  {k:<16} {v}")?;
    }
    outln!(out, "\njumps ({}):", log.events.len())?;
    for e in &log.events {
        outln!(out, "  {}", e.message)?;
    }
    outln!(out, "\nmessages:")?;
    for (t, n) in &log.topics {
        outln!(out, "  {t:<12} {n}")?;
    }
    outln!(
        out,
        "\nscenario ({}):\n{}",
        get(&log.scenario, "scenario_file"),
        log.scenario_toml.trim_end()
    )
}
