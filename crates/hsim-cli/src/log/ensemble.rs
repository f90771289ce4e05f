//! The MCAP file of a sweep's runs in one view (docs/foxglove.md, "A sweep's runs in one
//! view"): the source and the obstacles (discs, or spheres in space) on /world, each run's path
//! (in three coordinates, z = 0 in the plane) as a line strip on its own
//! topic `/runs/<run id>/trajectory`, a metadata record per run and one for the sweep, and the
//! sweep file attached. Every message is at log time 0, so that one instant shows every run.
//! It knows the runs only by what it is handed, and writes them in that order.

use super::foxglove as fg;
use super::writer::{write_options, Topic, World, ENCODING};
use crate::scenario::LogCompression;
use controllers::Status;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, McapError, Writer};
use prost::Message;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The width of a run's path, in screen pixels (the same at every zoom).
const PATH_PX: f64 = 2.0;

/// The colour of a run's path: the green and red of `hsim plot`'s status map for a run that
/// converged and one that collided, its orange for every other outcome (not converged,
/// diverged, zeno, error, cancelled). Slightly translucent, so that paths on top of each other
/// show.
pub fn path_color(status: Status) -> [f64; 4] {
    let rgb = |r: u8, g: u8, b: u8| [r as f64 / 255.0, g as f64 / 255.0, b as f64 / 255.0, 0.8];
    match status {
        Status::Converged => rgb(44, 160, 44),
        Status::Collided => rgb(214, 39, 40),
        _ => rgb(255, 127, 14),
    }
}

/// What the file needs before its first run.
pub struct EnsembleHeader<'a> {
    /// What /world draws: the obstacles and the source at t = 0.
    pub world: World<'a>,
    /// The metadata record `sweep`.
    pub metadata: BTreeMap<String, String>,
    /// The sweep file's text, attached as `sweep.toml`.
    pub sweep_text: &'a str,
    /// Chunk compression of the file.
    pub compression: LogCompression,
}

/// An ensemble file being written: /world and the sweep's metadata at the start, then the runs'
/// paths and their metadata records as they are given.
pub struct EnsembleSink<W: Write + Seek> {
    writer: Writer<W>,
    /// The schema of every channel, foxglove.SceneUpdate.
    schema: u16,
    seq: u32,
    buf: Vec<u8>,
}

impl<W: Write + Seek> EnsembleSink<W> {
    /// Opens the file on `w` and writes /world, the metadata record `sweep` and the attachment.
    pub fn new(w: W, header: &EnsembleHeader<'_>) -> Result<Self, McapError> {
        let mut writer = write_options(header.compression).create(w)?;
        let (name, data) = Topic::World.schema(&[], false);
        let schema = writer.add_schema(&name, ENCODING, &data)?;
        let world = writer.add_channel(schema, Topic::World.name(), ENCODING, &BTreeMap::new())?;
        writer.write_metadata(&Metadata {
            name: "sweep".into(),
            metadata: header.metadata.clone(),
        })?;
        writer.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "sweep.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(header.sweep_text.as_bytes()),
        })?;
        let mut sink = Self {
            writer,
            schema,
            seq: 0,
            buf: Vec::with_capacity(1 << 16),
        };
        sink.send(world, &header.world.scene())?;
        Ok(sink)
    }

    fn send<M: Message>(&mut self, channel: u16, msg: &M) -> Result<(), McapError> {
        self.buf.clear();
        // A Vec grows as needed: encoding into it cannot fail.
        let _ = Message::encode(msg, &mut self.buf);
        self.seq = self.seq.wrapping_add(1);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: 0,
            publish_time: 0,
        };
        self.writer.write_to_known_channel(&header, &self.buf)
    }

    /// The topic `/runs/<id>/trajectory` with its one message: `path` as a line strip in the
    /// colour of `status` ([`path_color`]).
    pub fn path(&mut self, id: &str, path: &[[f64; 3]], status: Status) -> Result<(), McapError> {
        let topic = format!("/runs/{id}/trajectory");
        let channel = self
            .writer
            .add_channel(self.schema, &topic, ENCODING, &BTreeMap::new())?;
        self.send(
            channel,
            &fg::path_line(0, id, path, PATH_PX, path_color(status)),
        )
    }

    /// A metadata record. (Each one closes the chunk of messages before it: a caller writes
    /// the records of many runs together.)
    pub fn metadata(
        &mut self,
        name: String,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), McapError> {
        self.writer.write_metadata(&Metadata { name, metadata })
    }

    /// Finishes the file (summary, indexes, CRCs) and returns the writer's sink.
    pub fn finish(mut self) -> Result<W, McapError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}
