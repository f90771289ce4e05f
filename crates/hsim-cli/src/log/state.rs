//! hsim's own /state message in protobuf: its schema (a file descriptor set built for the
//! controller's extra states), its encoding and its reading back (docs/log-format.md).

use super::foxglove::timestamp;
use controllers::Snapshot;
use foxglove::messages::Timestamp;
use foxglove::Encode;
use prost::bytes::BufMut;
use prost::encoding::{encode_key, WireType};
use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::source_code_info::Location;
use prost_types::{
    DescriptorProto, EnumDescriptorProto, EnumValueDescriptorProto, FieldDescriptorProto,
    FileDescriptorProto, FileDescriptorSet, SourceCodeInfo,
};
use serde::Serialize;

/// The schema name of /state.
pub const SCHEMA_NAME: &str = "hsim.State";

/// The fixed fields of hsim.State: name, field number, type, description. The controller's
/// extra states follow from [`FIRST_EXTRA`], as doubles, in the order the controller names them.
const FIELDS: [(&str, i32, Type, &str); 13] = [
    (
        "timestamp",
        1,
        Type::Message,
        "Simulated time (same instant as the log time)",
    ),
    ("t", 2, Type::Double, "Ordinary time t (s)"),
    ("j", 3, Type::Uint64, "Jump counter j"),
    ("x", 4, Type::Double, "Vehicle position x (m)"),
    ("y", 5, Type::Double, "Vehicle position y (m)"),
    ("heading", 6, Type::Double, "Vehicle heading (rad)"),
    (
        "q",
        7,
        Type::Enum,
        "Mode q: 1 (BELOW) passes the stored obstacle below, 2 (ABOVE) above",
    ),
    ("p", 8, Type::Uint32, "Obstacles handled p"),
    (
        "r",
        9,
        Type::Sint32,
        "Index of the stored obstacle (-1: none)",
    ),
    ("c", 10, Type::Double, "Sensor radius c (m)"),
    ("J", 11, Type::Double, "Signal J at the vehicle"),
    (
        "J_q",
        12,
        Type::Double,
        "Localization function J_q at the vehicle",
    ),
    ("distance", 13, Type::Double, "Distance to the source (m)"),
];

/// The field number of the first extra state.
pub const FIRST_EXTRA: u32 = 14;

/// The field number of the height z, beyond every extra state's (14 to 14 + 47): in the
/// schema of a run in space only, and on the wire only where z is not zero.
pub const Z_FIELD: u32 = 64;

/// The description of z.
const Z_TEXT: &str = "Vehicle position z (m), in space";

/// The fixed part of hsim.State on the wire (field numbers as in [`FIELDS`]); proto3, so zero
/// values are not written and read back as zero.
#[derive(Clone, PartialEq, Message)]
pub struct StateWire {
    /// Field 1.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// Field 2.
    #[prost(double, tag = "2")]
    pub t: f64,
    /// Field 3.
    #[prost(uint64, tag = "3")]
    pub j: u64,
    /// Field 4.
    #[prost(double, tag = "4")]
    pub x: f64,
    /// Field 5.
    #[prost(double, tag = "5")]
    pub y: f64,
    /// Field 6.
    #[prost(double, tag = "6")]
    pub heading: f64,
    /// Field 7 (the enum hsim.State.Mode, a varint on the wire).
    #[prost(uint32, tag = "7")]
    pub q: u32,
    /// Field 8.
    #[prost(uint32, tag = "8")]
    pub p: u32,
    /// Field 9.
    #[prost(sint32, tag = "9")]
    pub r: i32,
    /// Field 10.
    #[prost(double, tag = "10")]
    pub c: f64,
    /// Field 11 (J).
    #[prost(double, tag = "11")]
    pub signal: f64,
    /// Field 12 (J_q).
    #[prost(double, tag = "12")]
    pub localization: f64,
    /// Field 13.
    #[prost(double, tag = "13")]
    pub distance: f64,
    /// Field 64 ([`Z_FIELD`]): z in space.
    #[prost(double, tag = "64")]
    pub z: f64,
}

fn field(name: &str, number: i32, ty: Type) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(Label::Optional as i32),
        r#type: Some(ty as i32),
        type_name: match ty {
            Type::Message => Some(".google.protobuf.Timestamp".into()),
            Type::Enum => Some(".hsim.State.Mode".into()),
            _ => None,
        },
        json_name: Some(name.into()),
        ..Default::default()
    }
}

/// The description of field `i` of the first message, as the comment a .proto file would carry.
fn comment(i: usize, text: &str) -> Location {
    Location {
        path: vec![4, 0, 2, i as i32],
        leading_comments: Some(format!(" {text}\n")),
        ..Default::default()
    }
}

/// The schema of hsim.State for a controller whose extra states are `names`, with the field z
/// for a run in `space`: a serialised FileDescriptorSet holding hsim/State.proto and the
/// google/protobuf/timestamp.proto it imports (taken from the SDK's own descriptors).
pub fn schema(names: &[&str], space: bool) -> Vec<u8> {
    let mut fields: Vec<FieldDescriptorProto> = FIELDS
        .iter()
        .map(|&(n, k, ty, _)| field(n, k, ty))
        .collect();
    let mut comments: Vec<Location> = FIELDS
        .iter()
        .enumerate()
        .map(|(i, f)| comment(i, f.3))
        .collect();
    if space {
        fields.push(field("z", Z_FIELD as i32, Type::Double));
        comments.push(comment(FIELDS.len(), Z_TEXT));
    }
    let first = fields.len();
    for (i, n) in names.iter().enumerate() {
        fields.push(field(n, FIRST_EXTRA as i32 + i as i32, Type::Double));
        comments.push(comment(first + i, "Controller state"));
    }
    let state = FileDescriptorProto {
        name: Some("hsim/State.proto".into()),
        package: Some("hsim".into()),
        dependency: vec!["google/protobuf/timestamp.proto".into()],
        message_type: vec![DescriptorProto {
            name: Some("State".into()),
            field: fields,
            enum_type: vec![mode_enum()],
            ..Default::default()
        }],
        syntax: Some("proto3".into()),
        source_code_info: Some(SourceCodeInfo { location: comments }),
        ..Default::default()
    };
    let mut set = FileDescriptorSet { file: Vec::new() };
    set.file.extend(timestamp_proto());
    set.file.push(state);
    set.encode_to_vec()
}

/// hsim.State.Mode, so that a State Transitions panel labels q by name.
fn mode_enum() -> EnumDescriptorProto {
    let value = |name: &str, number: i32| EnumValueDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        options: None,
    };
    EnumDescriptorProto {
        name: Some("Mode".into()),
        value: vec![
            value("MODE_UNSPECIFIED", 0),
            value("BELOW", 1),
            value("ABOVE", 2),
        ],
        ..Default::default()
    }
}

/// google/protobuf/timestamp.proto as the SDK ships it inside foxglove.FrameTransform's schema.
fn timestamp_proto() -> Option<FileDescriptorProto> {
    let sdk = foxglove::messages::FrameTransform::get_schema()?;
    let set = FileDescriptorSet::decode(&sdk.data[..]).ok()?;
    set.file
        .into_iter()
        .find(|f| f.name.as_deref() == Some("google/protobuf/timestamp.proto"))
}

/// Appends the /state message of sample `s` at log time `ns` to `buf`.
#[inline]
pub fn encode(ns: u64, s: &Snapshot, buf: &mut Vec<u8>) {
    let wire = StateWire {
        timestamp: Some(timestamp(ns)),
        t: s.time.t,
        j: s.time.j,
        x: s.position[0],
        y: s.position[1],
        heading: s.heading,
        q: u32::from(s.q.number()),
        p: u32::from(s.stored.is_some()),
        r: s.stored.map_or(-1, |r| r.0 as i32),
        c: s.c,
        signal: s.signal,
        localization: s.localization,
        distance: s.distance,
        z: s.z,
    };
    // A Vec grows as needed: encoding into it cannot fail.
    let _ = wire.encode(buf);
    for (i, v) in s.extra().iter().enumerate() {
        if v.to_bits() != 0 {
            encode_key(FIRST_EXTRA + i as u32, WireType::SixtyFourBit, buf);
            buf.put_f64_le(*v);
        }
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
    /// Height (0 in the plane).
    #[serde(default)]
    pub z: f64,
    /// Mode.
    pub q: u8,
    /// Obstacles handled.
    pub p: u8,
    /// Sensor radius.
    pub c: f64,
    /// Distance to the source.
    pub distance: f64,
}

impl StateSample {
    /// Reads a protobuf /state message (extra states are skipped).
    pub fn decode(data: &[u8]) -> Result<Self, prost::DecodeError> {
        let w = StateWire::decode(data)?;
        Ok(Self {
            t: w.t,
            j: w.j,
            x: w.x,
            y: w.y,
            z: w.z,
            q: w.q.min(255) as u8,
            p: w.p.min(255) as u8,
            c: w.c,
            distance: w.distance,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (name, number, type) of every field of hsim.State in `schema(extra)`.
    fn fields(extra: &[&str]) -> Vec<(String, i32, i32)> {
        let set = FileDescriptorSet::decode(&schema(extra, false)[..]).unwrap();
        let file = set.file.iter().find(|f| f.package() == "hsim").unwrap();
        assert_eq!(file.dependency, ["google/protobuf/timestamp.proto"]);
        assert!(set
            .file
            .iter()
            .any(|f| f.name() == "google/protobuf/timestamp.proto"));
        let msg = &file.message_type[0];
        assert_eq!(format!("{}.{}", file.package(), msg.name()), SCHEMA_NAME);
        msg.field
            .iter()
            .map(|f| (f.name().to_string(), f.number(), f.r#type() as i32))
            .collect()
    }

    #[test]
    fn the_schema_names_every_field_the_encoder_writes() {
        let got = fields(&["xi_x", "xi_y"]);
        assert_eq!(got.len(), FIELDS.len() + 2);
        assert_eq!(got[13], ("xi_x".into(), 14, Type::Double as i32));
        assert_eq!(got[14], ("xi_y".into(), 15, Type::Double as i32));
        // Every fixed field set to a non-zero value: the numbers on the wire are the schema's.
        let wire = StateWire {
            timestamp: Some(timestamp(1_500_000_001)),
            t: 1.5,
            j: 3,
            x: 0.25,
            y: -0.5,
            heading: 0.1,
            q: 2,
            p: 1,
            r: -1,
            c: 0.1,
            signal: 2.0,
            localization: 3.0,
            distance: 4.0,
            z: 0.0,
        };
        let bytes = wire.encode_to_vec();
        let mut buf = &bytes[..];
        let mut numbers = Vec::new();
        while !buf.is_empty() {
            let (tag, wt) = prost::encoding::decode_key(&mut buf).unwrap();
            numbers.push(tag as i32);
            let ctx = prost::encoding::DecodeContext::default();
            prost::encoding::skip_field(wt, tag, &mut buf, ctx).unwrap();
        }
        let schema: Vec<i32> = got[..FIELDS.len()].iter().map(|f| f.1).collect();
        assert_eq!(numbers, schema);
        let back = StateSample::decode(&bytes).unwrap();
        assert_eq!((back.t, back.j, back.x, back.y), (1.5, 3, 0.25, -0.5));
        assert_eq!((back.q, back.p, back.c, back.distance), (2, 1, 0.1, 4.0));
    }
}
