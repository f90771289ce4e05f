//! hsim's own /state message: its JSON schema and payload (docs/log-format.md).

use super::foxglove::Timestamp;
use controllers::Snapshot;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use serde_json::json;

/// The JSON schema of hsim.State for a controller whose extra states are `names` (every
/// property typed, no nullable types, no arrays of arrays, q a oneOf of consts).
pub fn schema(names: &[&str]) -> serde_json::Value {
    let num = |d: &str| json!({"type": "number", "description": d});
    let mut props = serde_json::Map::new();
    props.insert(
        "timestamp".into(),
        json!({
            "type": "object",
            "title": "time",
            "description": "Simulated time (same instant as the log time)",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
            },
            "required": ["sec", "nsec"]
        }),
    );
    props.insert("t".into(), num("Ordinary time t (s)"));
    props.insert(
        "j".into(),
        json!({"type": "integer", "minimum": 0, "description": "Jump counter j"}),
    );
    props.insert("x".into(), num("Vehicle position x (m)"));
    props.insert("y".into(), num("Vehicle position y (m)"));
    props.insert("heading".into(), num("Vehicle heading (rad)"));
    props.insert(
        "q".into(),
        json!({
            "description": "Mode q: 1 passes the stored obstacle below, 2 above",
            "oneOf": [
                {"title": "below", "const": 1},
                {"title": "above", "const": 2}
            ]
        }),
    );
    props.insert(
        "p".into(),
        json!({"type": "integer", "minimum": 0, "description": "Obstacles handled p"}),
    );
    props.insert(
        "r".into(),
        json!({"type": "integer", "minimum": -1, "description": "Index of the stored obstacle (-1: none)"}),
    );
    props.insert("c".into(), num("Sensor radius c (m)"));
    props.insert("J".into(), num("Signal J at the vehicle"));
    props.insert(
        "J_q".into(),
        num("Localization function J_q at the vehicle"),
    );
    props.insert("distance".into(), num("Distance to the source (m)"));
    for n in names {
        props.insert((*n).into(), num("Controller state"));
    }
    let required: Vec<String> = props.keys().cloned().collect();
    json!({
        "title": "hsim.State",
        "description": "State of an hsim run on hybrid time (t, j)",
        "type": "object",
        "properties": props,
        "required": required
    })
}

/// One /state payload, serialised without intermediate allocation.
pub struct StateMsg<'a> {
    /// Log time (ns).
    pub ns: u64,
    /// The sample.
    pub s: &'a Snapshot,
    /// Names of the extra states.
    pub names: &'a [&'static str],
}

impl Serialize for StateMsg<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let s = self.s;
        let mut m = ser.serialize_map(None)?;
        m.serialize_entry("timestamp", &Timestamp::of(self.ns))?;
        m.serialize_entry("t", &s.time.t)?;
        m.serialize_entry("j", &s.time.j)?;
        m.serialize_entry("x", &s.position[0])?;
        m.serialize_entry("y", &s.position[1])?;
        m.serialize_entry("heading", &s.heading)?;
        m.serialize_entry("q", &s.q.number())?;
        m.serialize_entry("p", &u8::from(s.stored.is_some()))?;
        m.serialize_entry("r", &s.stored.map_or(-1, |r| r.0 as i64))?;
        m.serialize_entry("c", &s.c)?;
        m.serialize_entry("J", &s.signal)?;
        m.serialize_entry("J_q", &s.localization)?;
        m.serialize_entry("distance", &s.distance)?;
        for (n, v) in self.names.iter().zip(s.extra()) {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

/// The /state sample as `hsim inspect` and `hsim plot` read it back.
#[derive(Debug, Clone, Copy, serde::Deserialize, Serialize)]
pub struct StateSample {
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
