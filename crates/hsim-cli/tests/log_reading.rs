//! Reading logs back (`hsim inspect`, `hsim plot`, `hsim::runlog`): an intact log reads in every
//! chunk compression, and a damaged one (a flipped byte, a changed digit, a length no file can
//! hold) is refused with exit code 2 and a message naming the damaged record, never a panic or
//! an abort. Logs of earlier versions in JSON still read; a foreign or truncated file is not
//! read as an empty log.

use hsim::runlog::{self, Damage};
use hsim::runner::{run_scenario, RunOptions};
use hsim::{scenario, Error};
use std::path::{Path, PathBuf};

use crate::common;

use common::{hsim, tmpdir, write, SHORT};

const COMPRESSIONS: [&str; 3] = ["zstd", "lz4", "none"];

/// A log of a few simulated seconds with chunks compressed as `compression`, and its bytes, in
/// a folder of the test `test`.
fn log(test: &str, compression: &str) -> (PathBuf, Vec<u8>) {
    let d = tmpdir("log_reading", &format!("{test}-{compression}"));
    let text = SHORT.replace("t_final = 30.0", "t_final = 3.0")
        + &format!("[log]\ncompression = \"{compression}\"\n");
    let sc = write(&d, "short.toml", &text);
    let out = d.join("out");
    let o = hsim(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let path = out.join("short.mcap");
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

/// A top-level record of an MCAP file.
#[derive(Debug, Clone, Copy)]
struct Rec {
    offset: usize,
    opcode: u8,
    len: usize,
}

impl Rec {
    /// Where its body starts.
    fn body(&self) -> usize {
        self.offset + 9
    }
}

/// The top-level records of an intact file, up to the Footer.
fn records(bytes: &[u8]) -> Vec<Rec> {
    let mut v = Vec::new();
    let mut at = 8;
    loop {
        let opcode = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        v.push(Rec {
            offset: at,
            opcode,
            len,
        });
        at += 9 + len;
        if opcode == 0x02 {
            return v;
        }
    }
}

/// The first record with `opcode` whose body contains `needle` (any, for an empty needle).
fn find(bytes: &[u8], opcode: u8, needle: &[u8]) -> Rec {
    records(bytes)
        .into_iter()
        .filter(|r| r.opcode == opcode)
        .find(|r| {
            needle.is_empty()
                || bytes[r.body()..r.body() + r.len]
                    .windows(needle.len())
                    .any(|w| w == needle)
        })
        .unwrap_or_else(|| panic!("no record {opcode:#x} holding {needle:?}"))
}

/// The Metadata record named `name`.
fn metadata(bytes: &[u8], name: &str) -> Rec {
    records(bytes)
        .into_iter()
        .find(|r| {
            let n = &bytes[r.body()..];
            r.opcode == 0x0c
                && n[..4] == (name.len() as u32).to_le_bytes()
                && n[4..].starts_with(name.as_bytes())
        })
        .unwrap_or_else(|| panic!("no metadata `{name}`"))
}

/// The largest chunk and where its compressed records start.
fn chunk(bytes: &[u8]) -> (Rec, usize) {
    let c = records(bytes)
        .into_iter()
        .filter(|r| r.opcode == 0x06)
        .max_by_key(|r| r.len)
        .unwrap();
    let compression_len =
        u32::from_le_bytes(bytes[c.body() + 28..c.body() + 32].try_into().unwrap()) as usize;
    (c, c.body() + 32 + compression_len + 8)
}

/// `bytes` with `change` applied, written next to `path` as `name`.
fn damaged(path: &Path, bytes: &[u8], name: &str, change: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut b = bytes.to_vec();
    change(&mut b);
    assert_ne!(b, bytes, "{name}: nothing changed");
    let p = path.with_file_name(name);
    std::fs::write(&p, b).unwrap();
    p
}

/// `hsim inspect` and `hsim plot` both refuse `file` with exit code 2, a message that names one
/// of `records`, and no SVG.
fn refused(file: &Path, records: &[&str]) {
    let svg = file.with_extension("svg");
    let inspect = hsim(&["inspect", file.to_str().unwrap()]);
    let plot = hsim(&["plot", file.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
    for (what, o) in [("inspect", inspect), ("plot", plot)] {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what} {}: {err}", file.display());
        assert!(
            err.contains("damaged log") && records.iter().any(|r| err.contains(r)),
            "{what} {}: wanted {records:?} in {err}",
            file.display()
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(o.stdout.is_empty(), "{what} printed a result");
    }
    assert!(!svg.exists(), "{} drawn", svg.display());
}

#[test]
fn intact_logs_read_back_in_every_compression() {
    for c in COMPRESSIONS {
        let (path, _) = log("intact", c);
        let o = hsim(&["inspect", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{c}");
        assert!(String::from_utf8_lossy(&o.stdout).contains("final_distance"));
        let svg = path.with_extension("svg");
        let o = hsim(&["plot", path.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{c}");
        assert!(svg.exists());
    }
}

#[test]
fn a_flipped_byte_in_a_chunk_names_the_chunk() {
    for c in COMPRESSIONS {
        let (path, bytes) = log("flip", c);
        let (rec, data) = chunk(&bytes);
        let end = rec.body() + rec.len;
        let chunk_named = format!("Chunk record at byte {}", rec.offset);
        for (name, at) in [
            ("first.mcap", data + 1),
            ("quarter.mcap", (3 * data + end) / 4),
            ("middle.mcap", (data + end) / 2),
            ("three-quarters.mcap", (data + 3 * end) / 4),
        ] {
            let f = damaged(&path, &bytes, name, |b| b[at] ^= 0x04);
            refused(&f, &[&chunk_named]);
        }
        // The last byte of a compressed frame (lz4's end mark) is not part of the records that
        // the chunk's CRC covers: the data section's CRC finds it.
        let f = damaged(&path, &bytes, "last.mcap", |b| b[end - 1] ^= 0x04);
        let data_end = format!("DataEnd record at byte {}", find(&bytes, 0x0f, b"").offset);
        refused(&f, &[&chunk_named, &data_end]);
        // Through the library: a typed error, naming the chunk.
        let f = damaged(&path, &bytes, "typed.mcap", |b| b[(data + end) / 2] ^= 0x04);
        match runlog::read(&f).unwrap_err() {
            Error::DamagedLog { record, damage, .. } => {
                assert_eq!((record.opcode, record.offset), (0x06, rec.offset as u64));
                // A compressed chunk may fail to decompress before its CRC is reached.
                let crc = matches!(damage, Damage::Crc { .. });
                let codec = matches!(damage, Damage::Decompression(_)) && c != "none";
                assert!(crc || codec, "{c}: {damage}");
            }
            e => panic!("{c}: {e}"),
        }
    }
}

#[test]
fn a_changed_digit_in_the_outcome_is_found_by_the_data_section_crc() {
    for c in COMPRESSIONS {
        let (path, bytes) = log("digit", c);
        let rec = metadata(&bytes, "outcome");
        let f = damaged(&path, &bytes, "digit.mcap", |b| {
            let body = &b[rec.body()..rec.body() + rec.len];
            let key = body
                .windows(14)
                .position(|w| w == b"final_distance")
                .unwrap();
            // The value follows its 4-byte length; change its first nonzero digit.
            let at = rec.body()
                + key
                + 18
                + body[key + 18..]
                    .iter()
                    .position(|d| (b'1'..=b'9').contains(d))
                    .unwrap();
            b[at] = if b[at] == b'9' { b'8' } else { b[at] + 1 };
        });
        let end = find(&bytes, 0x0f, b"");
        refused(&f, &[&format!("DataEnd record at byte {}", end.offset)]);
        refused(&f, &["the Metadata `outcome`"]);
    }
}

#[test]
fn a_length_no_file_can_hold_is_refused_before_anything_is_allocated() {
    const HUGE: u64 = 545_460_849_673;
    for c in COMPRESSIONS {
        let (path, bytes) = log("length", c);
        let outcome = metadata(&bytes, "outcome");
        let (rec, _) = chunk(&bytes);
        let put = |at: usize, v: u64| {
            move |b: &mut Vec<u8>| b[at..at + 8].copy_from_slice(&v.to_le_bytes())
        };
        let f = damaged(
            &path,
            &bytes,
            "metadata.mcap",
            put(outcome.offset + 1, HUGE),
        );
        refused(
            &f,
            &[&format!(
                "Metadata record `outcome` at byte {}",
                outcome.offset
            )],
        );
        let f = damaged(
            &path,
            &bytes,
            "chunk.mcap",
            put(rec.offset + 1, 7e17 as u64),
        );
        refused(&f, &[&format!("Chunk record at byte {}", rec.offset)]);
        // The chunk's uncompressed size, and a string length inside the metadata record.
        let f = damaged(&path, &bytes, "size.mcap", put(rec.body() + 16, HUGE));
        refused(&f, &[&format!("Chunk record at byte {}", rec.offset)]);
        let f = damaged(&path, &bytes, "string.mcap", |b| {
            let at = outcome.body() + 4 + "outcome".len() + 4;
            b[at..at + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        });
        refused(
            &f,
            &[&format!(
                "Metadata record `outcome` at byte {}",
                outcome.offset
            )],
        );
    }
}

#[test]
fn the_attachment_and_summary_crcs_are_checked() {
    for c in COMPRESSIONS {
        let (path, bytes) = log("crc", c);
        let att = find(&bytes, 0x09, b"scenario.toml");
        let f = damaged(&path, &bytes, "attachment.mcap", |b| {
            b[att.body() + att.len - 10] ^= 0x01
        });
        refused(
            &f,
            &[&format!(
                "Attachment record `scenario.toml` at byte {}",
                att.offset
            )],
        );
        // A byte of the summary's statistics: only the Footer's summary CRC covers it.
        let stats = find(&bytes, 0x0b, b"");
        let footer = find(&bytes, 0x02, b"");
        let f = damaged(&path, &bytes, "summary.mcap", |b| b[stats.body()] ^= 0x01);
        refused(&f, &[&format!("Footer record at byte {}", footer.offset)]);
    }
}

#[test]
fn a_change_of_any_byte_is_refused() {
    // Every CRC together covers the whole file: a changed byte anywhere, here one in every 251,
    // is an error, never a log read as intact.
    for c in COMPRESSIONS {
        let (path, bytes) = log("any", c);
        let f = path.with_file_name("changed.mcap");
        for at in (0..bytes.len()).step_by(251) {
            let mut b = bytes.clone();
            b[at] ^= 0x10;
            std::fs::write(&f, &b).unwrap();
            assert!(runlog::read(&f).is_err(), "{c}: byte {at} changed unseen");
        }
    }
}

/// A log as hsim wrote it before the Foxglove SDK (JSON schemas and messages), built with the
/// mcap crate from a new log's metadata.
fn json_log(path: &Path, from: &runlog::RunLog) {
    use std::collections::BTreeMap;
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(path).unwrap(),
    ))
    .unwrap();
    let schema = w.add_schema("hsim.State", "jsonschema", b"{}").unwrap();
    let state = w
        .add_channel(schema, "/state", "json", &BTreeMap::new())
        .unwrap();
    let schema = w.add_schema("foxglove.Log", "jsonschema", b"{}").unwrap();
    let events = w
        .add_channel(schema, "/events", "json", &BTreeMap::new())
        .unwrap();
    let meta = |name: &str, m: &BTreeMap<String, String>| mcap::records::Metadata {
        name: name.into(),
        metadata: m.clone(),
    };
    w.write_metadata(&meta("scenario", &from.scenario)).unwrap();
    let mut seq = 0;
    let mut put = |w: &mut mcap::Writer<_>, channel_id, ns: u64, text: String| {
        seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, text.as_bytes()).unwrap();
    };
    for (i, t) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let ns = (t * 1e9) as u64;
        let text = format!(
            r#"{{"timestamp":{{"sec":0,"nsec":{ns}}},"t":{t},"j":{i},"x":{t},"y":0.5,"heading":0.0,"q":1,"p":0,"r":-1,"c":0.1,"J":1.0,"J_q":1.0,"distance":2.5}}"#
        );
        put(&mut w, state, ns, text);
    }
    let text = r#"{"timestamp":{"sec":0,"nsec":500000000},"level":2,"message":"D1a at t = 0.5 s","name":"D1a","file":"short.toml","line":0}"#;
    put(&mut w, events, 500_000_000, text.to_string());
    w.write_metadata(&meta("outcome", &from.outcome)).unwrap();
    w.finish().unwrap();
}

#[test]
fn logs_of_earlier_versions_in_json_still_read_back() {
    let d = tmpdir("log_reading", "jsonlog");
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let rep = run_scenario(&sc, RunOptions::logged(&d)).unwrap();
    let new = runlog::read(rep.log.as_ref().unwrap()).unwrap();
    let old_path = d.join("old.mcap");
    json_log(&old_path, &new);
    let old = runlog::read(&old_path).unwrap();
    assert_eq!(old.name(), "short");
    assert_eq!(
        old.parameters.plane().unwrap().obstacles,
        sc.plane().unwrap().setting.obstacles
    );
    let got: Vec<(f64, u64, f64)> = old.states.iter().map(|s| (s.t, s.j, s.x)).collect();
    assert_eq!(got, [(0.0, 0, 0.0), (0.5, 1, 0.5), (1.0, 2, 1.0)]);
    assert_eq!(old.events.len(), 1);
    assert_eq!((old.events[0].kind.as_str(), old.events[0].t), ("D1a", 0.5));
}

#[test]
fn foreign_and_truncated_logs_are_not_read_as_empty_ones() {
    let d = tmpdir("log_reading", "foreign");
    // An MCAP file written by another program: no hsim metadata.
    let foreign = d.join("foreign.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&foreign).unwrap(),
    ))
    .unwrap();
    w.finish().unwrap();
    drop(w);
    let e = runlog::read(&foreign).unwrap_err();
    assert!(
        matches!(&e, Error::NotALog { reason, .. } if reason == "no `scenario` metadata"),
        "{e}"
    );
    // A log cut short: the record it cuts is named.
    let sc = scenario::parse(&d.join("short.toml"), SHORT).unwrap();
    let log = run_scenario(&sc, RunOptions::logged(&d))
        .unwrap()
        .log
        .unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let cut = write(&d, "cut.mcap", "");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = runlog::read(&cut).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("cut.mcap: damaged log: the Chunk record at byte")
            && text.contains("cut short"),
        "{text}"
    );
}
