//! A run's sampled trajectory as columns: every /state sample and every /events entry of its
//! log, decoded from the very messages the log holds. A run collects it as one more sink of
//! its encoder ([`crate::runner::RunOptions::trajectory`]); a log read back collects it from
//! the file ([`crate::runlog::read_trajectory`]): both ways give the same numbers, to the bit.

use super::state::{StateWire, FIRST_EXTRA, Z_FIELD};
use super::{MessageSink, Topic};
use mcap::McapError;
use prost::encoding::{decode_key, skip_field, DecodeContext, WireType};
use prost::Message;
use prost_types::FileDescriptorSet;

/// The jumps of a run, one entry per /events message.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Jumps {
    /// Simulated time of the jump (s), from the message's log time as `hsim inspect` reads it.
    pub t: Vec<f64>,
    /// Which part of the jump set fired (`D1a`, `D1b`, `D2`, `D3`).
    pub kind: Vec<String>,
    /// The message: hybrid time and the logic state before and after.
    pub message: Vec<String>,
}

/// The /state samples of a run as columns (docs/log-format.md names each field), and its jumps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Ordinary time t (s).
    pub t: Vec<f64>,
    /// Jump counter j.
    pub j: Vec<u64>,
    /// Position x (m).
    pub x: Vec<f64>,
    /// Position y (m).
    pub y: Vec<f64>,
    /// Height z (m; 0 in the plane).
    pub z: Vec<f64>,
    /// Heading (rad).
    pub heading: Vec<f64>,
    /// Mode q (1 below, 2 above).
    pub q: Vec<u32>,
    /// Obstacles handled p.
    pub p: Vec<u32>,
    /// Index of the stored obstacle r (-1: none).
    pub r: Vec<i32>,
    /// Sensor radius c (m).
    pub c: Vec<f64>,
    /// Signal J at the vehicle.
    pub signal: Vec<f64>,
    /// Localization function J_q at the vehicle.
    pub localization: Vec<f64>,
    /// Distance to the source (m).
    pub distance: Vec<f64>,
    /// The law's own states: name and column, in the order of the schema.
    pub extra: Vec<(String, Vec<f64>)>,
    /// Every jump.
    pub jumps: Jumps,
}

impl Trajectory {
    /// Empty, for a law whose extra states are `names`.
    pub fn new(names: impl IntoIterator<Item = impl Into<String>>) -> Self {
        Self {
            extra: names.into_iter().map(|n| (n.into(), Vec::new())).collect(),
            ..Self::default()
        }
    }

    /// Appends one protobuf /state message.
    pub fn push_state(&mut self, data: &[u8]) -> Result<(), prost::DecodeError> {
        let w = StateWire::decode(data)?;
        let extra = extra_values(data, self.extra.len())?;
        self.t.push(w.t);
        self.j.push(w.j);
        self.x.push(w.x);
        self.y.push(w.y);
        self.z.push(w.z);
        self.heading.push(w.heading);
        self.q.push(w.q);
        self.p.push(w.p);
        self.r.push(w.r);
        self.c.push(w.c);
        self.signal.push(w.signal);
        self.localization.push(w.localization);
        self.distance.push(w.distance);
        for ((_, col), v) in self.extra.iter_mut().zip(extra) {
            col.push(v);
        }
        Ok(())
    }

    /// Appends one protobuf /events message logged at `ns`.
    pub fn push_event(&mut self, ns: u64, data: &[u8]) -> Result<(), prost::DecodeError> {
        let log = foxglove::messages::Log::decode(data)?;
        self.jumps.t.push(ns as f64 * 1e-9);
        self.jumps.kind.push(log.name);
        self.jumps.message.push(log.message);
        Ok(())
    }
}

/// The extra states of a /state message, fields [`FIRST_EXTRA`].. as doubles (zero where
/// proto3 left a zero out).
fn extra_values(mut data: &[u8], n: usize) -> Result<Vec<f64>, prost::DecodeError> {
    let mut out = vec![0.0; n];
    while !data.is_empty() {
        let (tag, wire) = decode_key(&mut data)?;
        let k = tag.wrapping_sub(FIRST_EXTRA) as usize;
        let extra = tag >= FIRST_EXTRA && tag != Z_FIELD;
        if extra && wire == WireType::SixtyFourBit && data.len() >= 8 {
            let (v, rest) = data.split_at(8);
            if let Some(slot) = out.get_mut(k) {
                *slot = f64::from_le_bytes(v.try_into().unwrap_or_default());
            }
            data = rest;
        } else {
            skip_field(wire, tag, &mut data, DecodeContext::default())?;
        }
    }
    Ok(out)
}

/// The names of the extra states in a serialised hsim.State schema, by field number.
pub fn extra_names(schema: &[u8]) -> Result<Vec<String>, prost::DecodeError> {
    let set = FileDescriptorSet::decode(schema)?;
    let mut fields: Vec<(i32, String)> = set
        .file
        .iter()
        .filter(|f| f.package() == "hsim")
        .flat_map(|f| &f.message_type)
        .flat_map(|m| &m.field)
        .filter(|f| f.number() >= FIRST_EXTRA as i32 && f.number() != Z_FIELD as i32)
        .map(|f| (f.number(), f.name().to_string()))
        .collect();
    fields.sort();
    Ok(fields.into_iter().map(|(_, n)| n).collect())
}

impl MessageSink for Trajectory {
    fn message(&mut self, topic: Topic, ns: u64, data: &[u8]) -> Result<(), McapError> {
        let decoded = match topic {
            Topic::State => self.push_state(data),
            Topic::Events => self.push_event(ns, data),
            _ => Ok(()),
        };
        decoded.map_err(|e| McapError::Io(std::io::Error::other(e)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::state::schema;

    #[test]
    fn extra_states_are_read_by_the_names_of_the_schema() {
        let names = extra_names(&schema(&["xi_x", "xi_y"], true)).unwrap();
        assert_eq!(names, ["xi_x", "xi_y"]);
        let mut traj = Trajectory::new(names);
        let wire = StateWire {
            t: 1.5,
            j: 2,
            q: 2,
            c: 0.1,
            ..Default::default()
        };
        let mut bytes = wire.encode_to_vec();
        // xi_y alone: xi_x is zero, which proto3 leaves out.
        prost::encoding::encode_key(FIRST_EXTRA + 1, WireType::SixtyFourBit, &mut bytes);
        bytes.extend_from_slice(&(-0.25f64).to_le_bytes());
        traj.message(Topic::State, 1_500_000_000, &bytes).unwrap();
        assert_eq!(
            (traj.t[0], traj.j[0], traj.q[0], traj.c[0]),
            (1.5, 2, 2, 0.1)
        );
        assert_eq!(traj.extra[0].1, [0.0]);
        assert_eq!(traj.extra[1].1, [-0.25]);
        assert!(traj.jumps.t.is_empty());
    }
}
