//! What a log's bytes are checked against before the `mcap` crate sees them (docs/log-format.md,
//! "Reading back"): every length against what holds it, so that a damaged one is an error before
//! anything is allocated, and the records a damaged CRC points to.

use crate::Error;
use mcap::records::op;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Opcode and length in front of every record.
const RECORD_HEADER: u64 = 9;
/// A chunk's header up to its compression name: start and end time, uncompressed size, CRC and
/// the name's length.
const CHUNK_FIXED: u64 = 32;
/// How many times its compressed size a chunk can expand to: zstd's densest block is a 4-byte
/// RLE block of 128 KiB, lz4's a run of match-length bytes of 255 each.
const EXPANSION: [(&str, u64); 2] = [("zstd", 32 * 1024), ("lz4", 256)];
/// Longest record name (metadata, attachment) an error message quotes.
const NAME_SHOWN: u64 = 64;

/// One top-level record of a log, as an error names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogRecord {
    /// The record's opcode.
    pub opcode: u8,
    /// Where it starts in the file (bytes).
    pub offset: u64,
    /// The name of a Metadata or Attachment record.
    pub name: Option<String>,
}

impl std::fmt::Display for LogRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match opcode_name(self.opcode) {
            Some(kind) => write!(f, "the {kind} record")?,
            None => write!(f, "the record of opcode {:#04x}", self.opcode)?,
        }
        if let Some(name) = &self.name {
            write!(f, " `{name}`")?;
        }
        write!(f, " at byte {}", self.offset)
    }
}

fn opcode_name(opcode: u8) -> Option<&'static str> {
    Some(match opcode {
        op::HEADER => "Header",
        op::FOOTER => "Footer",
        op::SCHEMA => "Schema",
        op::CHANNEL => "Channel",
        op::MESSAGE => "Message",
        op::CHUNK => "Chunk",
        op::MESSAGE_INDEX => "Message Index",
        op::CHUNK_INDEX => "Chunk Index",
        op::ATTACHMENT => "Attachment",
        op::ATTACHMENT_INDEX => "Attachment Index",
        op::STATISTICS => "Statistics",
        op::METADATA => "Metadata",
        op::METADATA_INDEX => "Metadata Index",
        op::SUMMARY_OFFSET => "Summary Offset",
        op::DATA_END => "DataEnd",
        _ => return None,
    })
}

/// Which bytes a CRC covers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Covered {
    /// A chunk's records.
    Chunk,
    /// An attachment.
    Attachment,
    /// The data section (in the DataEnd record); `unchecked` names the records it holds that
    /// carry no CRC of their own, one of which was altered when every other CRC holds.
    DataSection {
        /// The records of the data section without a CRC of their own.
        unchecked: Vec<String>,
    },
    /// The summary section (in the Footer).
    SummarySection,
}

/// What is wrong with a record of a damaged log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Damage {
    /// Its length is more than the file holds after its opcode and length.
    Length {
        /// The length it declares.
        declared: u64,
        /// The bytes left in the file.
        left: u64,
    },
    /// A length inside it is more than the record holds.
    Field {
        /// The field.
        field: &'static str,
        /// The length it declares.
        declared: u64,
        /// The bytes left in the record.
        room: u64,
    },
    /// A chunk's uncompressed size is more than its compressed records can expand to.
    Inflated {
        /// The chunk's compression.
        compression: String,
        /// The uncompressed size it declares.
        declared: u64,
        /// Most bytes its compressed records can expand to.
        most: u64,
    },
    /// A CRC the file carries does not match the bytes it covers.
    Crc {
        /// What it covers.
        covered: Covered,
        /// The CRC in the file.
        saved: u32,
        /// The CRC of the bytes.
        calculated: u32,
    },
    /// A chunk's records cannot be decompressed (what the decompressor said).
    Decompression(String),
    /// The file ends after this record without a Footer.
    NoFooter {
        /// The file's size.
        size: u64,
    },
    /// Its bytes cannot be decoded (what the `mcap` crate said).
    Unreadable(String),
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::Length { declared, left } => write!(
                f,
                "its length says {declared} bytes, but the file holds {left} after it: \
                 the file was cut short, or the length is damaged"
            ),
            Damage::Field {
                field,
                declared,
                room,
            } => write!(
                f,
                "its {field} says {declared} bytes, but only {room} are left for it"
            ),
            Damage::Inflated {
                compression,
                declared,
                most,
            } => write!(
                f,
                "its uncompressed size says {declared} bytes, but its {compression:?} records \
                 can hold at most {most}"
            ),
            Damage::Crc {
                covered,
                saved,
                calculated,
            } => {
                let what = match covered {
                    Covered::Chunk => "the CRC of its records",
                    Covered::Attachment => "its CRC",
                    Covered::DataSection { .. } => "the data section's CRC",
                    Covered::SummarySection => "the summary section's CRC",
                };
                write!(
                    f,
                    "{what} is {saved:08X}, but the bytes give {calculated:08X}"
                )?;
                if let Covered::DataSection { unchecked } = covered {
                    write!(
                        f,
                        ": one of the records that carry no CRC of their own was altered ({})",
                        unchecked.join(", ")
                    )?;
                }
                Ok(())
            }
            Damage::NoFooter { size } => write!(
                f,
                "the file ends after it, at byte {size}, without a Footer: it was cut short"
            ),
            Damage::Decompression(e) => write!(f, "its records cannot be decompressed: {e}"),
            Damage::Unreadable(e) => write!(f, "{e}"),
        }
    }
}

/// The top-level records of a log whose every length fits what holds it ([`walk`]).
pub(super) struct Layout {
    records: Vec<LogRecord>,
    /// The longest record or uncompressed chunk: no length the reader meets can be longer.
    pub(super) longest: usize,
}

impl Layout {
    /// The record that holds the byte before `offset`.
    pub(super) fn at(&self, offset: u64) -> LogRecord {
        let i = self.records.partition_point(|r| r.offset < offset);
        self.records[i.saturating_sub(1)].clone()
    }

    /// The first record with `opcode` (the last record if there is none).
    pub(super) fn first(&self, opcode: u8) -> LogRecord {
        self.records
            .iter()
            .find(|r| r.opcode == opcode)
            .or(self.records.last())
            .cloned()
            .expect("a walked log has a record")
    }

    /// The data section's records that carry no CRC of their own, as an error lists them.
    pub(super) fn unchecked(&self) -> Vec<String> {
        let mut v = vec!["the Header".to_string()];
        let data = self.records.iter().take_while(|r| r.opcode != op::DATA_END);
        for r in data.filter(|r| r.opcode == op::METADATA) {
            v.push(format!(
                "the Metadata `{}`",
                r.name.as_deref().unwrap_or("?")
            ));
        }
        v.push("a chunk's header or the end of its compressed frame".into());
        v.push("a message index".into());
        v
    }
}

/// The damaged-log error of `record`.
pub(super) fn damaged(path: &Path, record: LogRecord, damage: Damage) -> Error {
    Error::DamagedLog {
        path: path.to_path_buf(),
        record,
        damage,
    }
}

/// Reads the magic and every top-level record's opcode and length up to the Footer, each length
/// checked against the bytes after it, and each chunk's header against the chunk; reads no
/// record's body but the few bytes of a name or a chunk's header.
pub(super) fn walk(path: &Path, file: &mut File, size: u64) -> Result<Layout, Error> {
    let io = |e| Error::read(path, e);
    let mut magic = [0u8; 8];
    if size < 8 || file.read_exact(&mut magic).is_err() || magic != mcap::MAGIC {
        return Err(Error::NotALog {
            path: path.to_path_buf(),
            reason: "not an MCAP file (it does not start with the MCAP magic)".into(),
        });
    }
    let mut layout = Layout {
        records: Vec::new(),
        longest: 0,
    };
    let mut at = 8u64;
    loop {
        if size - at < RECORD_HEADER {
            return Err(match layout.records.pop() {
                Some(r) => damaged(path, r, Damage::NoFooter { size }),
                None => Error::NotALog {
                    path: path.to_path_buf(),
                    reason: "the file ends after the MCAP magic".into(),
                },
            });
        }
        let left = size - at - RECORD_HEADER;
        let (record, len) = record_head(file, at, left).map_err(io)?;
        if len > left {
            let damage = Damage::Length {
                declared: len,
                left,
            };
            return Err(damaged(path, record, damage));
        }
        let uncompressed = match record.opcode {
            op::CHUNK => chunk_header(file, len)
                .map_err(io)?
                .map_err(|d| damaged(path, record.clone(), d))?,
            _ => 0,
        };
        let longest = usize::try_from(len.max(uncompressed)).unwrap_or(usize::MAX);
        layout.longest = layout.longest.max(longest);
        let footer = record.opcode == op::FOOTER;
        layout.records.push(record);
        at += RECORD_HEADER + len;
        if footer {
            return Ok(layout);
        }
    }
}

/// The record at `at`, with `left` bytes after its opcode and length, and the length it
/// declares; leaves the file at its body, or, for a named record, past its name.
fn record_head(file: &mut File, at: u64, left: u64) -> std::io::Result<(LogRecord, u64)> {
    let mut head = [0u8; RECORD_HEADER as usize];
    file.seek(SeekFrom::Start(at))?;
    file.read_exact(&mut head)?;
    let opcode = head[0];
    let len = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
    let room = len.min(left);
    let name = match opcode {
        op::METADATA => read_name(file, 0, room)?,
        op::ATTACHMENT => read_name(file, 16, room)?,
        _ => None,
    };
    let record = LogRecord {
        opcode,
        offset: at,
        name,
    };
    Ok((record, len))
}

/// The name (a length-prefixed string `skip` bytes into a record of `room` bytes, the file at
/// the record's body) when it is short enough to show.
fn read_name(file: &mut File, skip: u64, room: u64) -> std::io::Result<Option<String>> {
    if room < skip + 4 {
        return Ok(None);
    }
    file.seek(SeekFrom::Current(skip as i64))?;
    let mut n = [0u8; 4];
    file.read_exact(&mut n)?;
    let n = u64::from(u32::from_le_bytes(n));
    if n > NAME_SHOWN || n > room - skip - 4 {
        return Ok(None);
    }
    let mut name = vec![0u8; n as usize];
    file.read_exact(&mut name)?;
    Ok(Some(String::from_utf8_lossy(&name).into_owned()))
}

/// Checks the header of a chunk of `len` bytes (the file at the record's body): its compression
/// name and compressed size fit the record and its uncompressed size fits what the compressed
/// records can expand to; returns the uncompressed size.
fn chunk_header(file: &mut File, len: u64) -> std::io::Result<Result<u64, Damage>> {
    let field = |field, declared, room| Damage::Field {
        field,
        declared,
        room,
    };
    if len < CHUNK_FIXED + 8 {
        return Ok(Err(field("header", CHUNK_FIXED + 8, len)));
    }
    let mut fixed = [0u8; CHUNK_FIXED as usize];
    file.read_exact(&mut fixed)?;
    let u64_at = |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8"));
    let uncompressed = u64_at(&fixed, 16);
    let name_len = u64::from(u32::from_le_bytes(fixed[28..].try_into().expect("4")));
    let room = len - CHUNK_FIXED - 8;
    if name_len > room {
        return Ok(Err(field("compression name", name_len, room)));
    }
    // The name is read only when it can be a known one.
    let mut name = vec![0u8; name_len.min(8) as usize];
    file.read_exact(&mut name)?;
    file.seek(SeekFrom::Current((name_len - name.len() as u64) as i64))?;
    let mut size = [0u8; 8];
    file.read_exact(&mut size)?;
    let compressed = u64::from_le_bytes(size);
    let room = room - name_len;
    if compressed > room {
        return Ok(Err(field("compressed size", compressed, room)));
    }
    let compression = String::from_utf8_lossy(&name).into_owned();
    let most = match EXPANSION.iter().find(|(c, _)| *c == compression) {
        Some((_, ratio)) => compressed.saturating_mul(*ratio),
        None if name_len == 0 => compressed,
        // An unknown compression: the reader refuses it before it allocates.
        None => return Ok(Ok(0)),
    };
    if uncompressed > most || (name_len == 0 && uncompressed != compressed) {
        return Ok(Err(Damage::Inflated {
            compression,
            declared: uncompressed,
            most,
        }));
    }
    Ok(Ok(uncompressed))
}

/// Checks that every length inside a record the reader parses (`opcode`, `body`) fits the
/// record, so that parsing allocates nothing a damaged length asks for.
pub(super) fn fields(opcode: u8, body: &[u8]) -> Result<(), Damage> {
    let mut f = Fields { body, at: 0 };
    match opcode {
        op::CHANNEL => {
            f.skip(4, "ids")?;
            f.string("topic")?;
            f.string("message encoding")?;
            f.map("metadata")
        }
        op::METADATA => {
            f.string("name")?;
            f.map("metadata")
        }
        op::ATTACHMENT => {
            f.skip(16, "times")?;
            f.string("name")?;
            f.string("media type")?;
            let n = f.u64("data length")?;
            f.skip(n, "data")?;
            f.skip(4, "CRC").map(drop)
        }
        op::MESSAGE => f.skip(22, "message header").map(drop),
        op::SCHEMA => {
            f.skip(2, "id")?;
            f.string("name")?;
            f.string("encoding")?;
            let n = f.u32("data length")?;
            f.skip(n.into(), "data").map(drop)
        }
        _ => Ok(()),
    }
}

/// A cursor over a record's body that refuses any length past its end.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn skip(&mut self, n: u64, field: &'static str) -> Result<&[u8], Damage> {
        let room = self.body.len() - self.at;
        match usize::try_from(n) {
            Ok(n) if n <= room => {
                self.at += n;
                Ok(&self.body[self.at - n..self.at])
            }
            _ => Err(Damage::Field {
                field,
                declared: n,
                room: room as u64,
            }),
        }
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, Damage> {
        let b = self.skip(4, field)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, field: &'static str) -> Result<u64, Damage> {
        let b = self.skip(8, field)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    fn string(&mut self, field: &'static str) -> Result<(), Damage> {
        let n = self.u32(field)?;
        self.skip(u64::from(n), field).map(drop)
    }

    /// A map of strings: its length in bytes, then keys and values, every one inside it.
    fn map(&mut self, field: &'static str) -> Result<(), Damage> {
        let n = self.u32(field)?;
        let mut inner = Fields {
            body: self.skip(u64::from(n), field)?,
            at: 0,
        };
        while inner.at < inner.body.len() {
            inner.string(field)?;
            inner.string(field)?;
        }
        Ok(())
    }
}
