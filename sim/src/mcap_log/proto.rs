//! The protobuf messages of the scalar topics: their schema, built from the column list at
//! start (a `FileDescriptorSet`, as MCAP's `protobuf` schema encoding wants), and the encoding
//! of a row's values, by hand: field `k` (1 = `t`, a double; then the columns in order, floats
//! or doubles) as its tag and little-endian bytes. Zero (+0.0) is left out, as proto3 does for
//! default values (faults, health and references are mostly zero); -0.0 and NaN are written.

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};
use quadsim_core::log::ColumnInfo;
use quadsim_core::scenario::McapPrecision;

/// The protobuf package of quadsim's messages.
pub const PACKAGE: &str = "quadsim";

/// A field name protobuf accepts: the CSV name (letters, digits, `_`), with `_` in front when
/// it starts with a digit.
fn field_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' })
        .collect();
    match clean.chars().next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => clean,
        _ => format!("_{clean}"),
    }
}

/// The serialized `FileDescriptorSet` of message `quadsim.<message>` with `fields` (`t` first,
/// always a double; the others of `precision`). Field comments are not kept by the descriptor:
/// the units and meanings are in the channel's metadata.
pub fn descriptor(message: &str, fields: &[ColumnInfo], precision: McapPrecision) -> Vec<u8> {
    let scalar = match precision {
        McapPrecision::F32 => Type::Float,
        McapPrecision::F64 => Type::Double,
    };
    let field = fields
        .iter()
        .enumerate()
        .map(|(i, f)| FieldDescriptorProto {
            name: Some(field_name(&f.name)),
            number: Some(i as i32 + 1),
            label: Some(Label::Optional as i32),
            r#type: Some(if i == 0 { Type::Double } else { scalar } as i32),
            ..Default::default()
        })
        .collect();
    let file = FileDescriptorProto {
        name: Some(format!("{PACKAGE}/{}.proto", message.to_ascii_lowercase())),
        package: Some(PACKAGE.into()),
        message_type: vec![DescriptorProto {
            name: Some(message.into()),
            field,
            ..Default::default()
        }],
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// Appends field `number`'s tag of wire type `wire` (1: 64-bit, 5: 32-bit) as a varint.
fn tag(buf: &mut Vec<u8>, number: u32, wire: u32) {
    let mut v = (number << 3) | wire;
    while v >= 0x80 {
        buf.push((v as u8) | 0x80);
        v >>= 7;
    }
    buf.push(v as u8);
}

/// Encodes `t` (field 1) and `values` (fields 2, 3, ...) into `buf` (cleared first).
pub fn encode(t: f64, values: impl Iterator<Item = f64>, precision: McapPrecision, buf: &mut Vec<u8>) {
    buf.clear();
    if t.to_bits() != 0 {
        tag(buf, 1, 1);
        buf.extend_from_slice(&t.to_le_bytes());
    }
    for (i, v) in values.enumerate() {
        if v.to_bits() == 0 {
            continue;
        }
        let number = i as u32 + 2;
        match precision {
            McapPrecision::F32 => {
                tag(buf, number, 5);
                buf.extend_from_slice(&(v as f32).to_le_bytes());
            }
            McapPrecision::F64 => {
                tag(buf, number, 1);
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
}

/// Why a message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("malformed message at byte {at}: {what}")]
pub struct DecodeError {
    /// Offset in the message.
    pub at: usize,
    /// What was wrong.
    pub what: &'static str,
}

/// Decodes a message of [`encode`] with `fields` fields (`t` included) into `out` (one value
/// per field, missing ones 0): 32-bit fields as f32 widened, 64-bit as f64. Fields of other
/// wire types or beyond `fields` are errors (this reads quadsim's own messages only).
pub fn decode(bytes: &[u8], fields: usize, out: &mut Vec<f64>) -> Result<(), DecodeError> {
    out.clear();
    out.resize(fields, 0.0);
    let mut at = 0;
    while at < bytes.len() {
        let start = at;
        let mut key: u64 = 0;
        let mut shift = 0;
        loop {
            let b = *bytes.get(at).ok_or(DecodeError {
                at,
                what: "truncated tag",
            })?;
            at += 1;
            key |= u64::from(b & 0x7f) << shift;
            if b < 0x80 {
                break;
            }
            shift += 7;
            if shift > 28 {
                return Err(DecodeError {
                    at: start,
                    what: "tag too long",
                });
            }
        }
        let number = (key >> 3) as usize;
        if number == 0 || number > fields {
            return Err(DecodeError {
                at: start,
                what: "unknown field number",
            });
        }
        let value = match key & 7 {
            5 => {
                let b: [u8; 4] = bytes
                    .get(at..at + 4)
                    .and_then(|s| s.try_into().ok())
                    .ok_or(DecodeError {
                        at,
                        what: "truncated 32-bit value",
                    })?;
                at += 4;
                f64::from(f32::from_le_bytes(b))
            }
            1 => {
                let b: [u8; 8] = bytes
                    .get(at..at + 8)
                    .and_then(|s| s.try_into().ok())
                    .ok_or(DecodeError {
                        at,
                        what: "truncated 64-bit value",
                    })?;
                at += 8;
                f64::from_le_bytes(b)
            }
            _ => {
                return Err(DecodeError {
                    at: start,
                    what: "not a float or double field",
                });
            }
        };
        out[number - 1] = value;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(name: &str) -> ColumnInfo {
        quadsim_core::log::describe(name)
    }

    #[test]
    fn values_round_trip_exactly_in_f64_and_to_f32_rounding_in_f32() {
        let values = [0.0, -0.0, 1.5, f64::NAN, -1e-300, 123456.789, f64::INFINITY];
        let mut buf = Vec::new();
        let mut out = Vec::new();
        encode(0.0025, values.iter().copied(), McapPrecision::F64, &mut buf);
        decode(&buf, values.len() + 1, &mut out).unwrap();
        assert_eq!(out[0], 0.0025);
        for (a, b) in values.iter().zip(&out[1..]) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} {b}");
        }
        encode(0.0025, values.iter().copied(), McapPrecision::F32, &mut buf);
        decode(&buf, values.len() + 1, &mut out).unwrap();
        assert_eq!(out[0], 0.0025, "t stays a double");
        for (a, b) in values.iter().zip(&out[1..]) {
            assert_eq!(((*a as f32) as f64).to_bits(), b.to_bits(), "{a} {b}");
        }
        // Zeros are left out: a row of zeros is just its time.
        encode(1.0, [0.0; 40].into_iter(), McapPrecision::F32, &mut buf);
        assert_eq!(buf.len(), 9);
    }

    #[test]
    fn the_descriptor_is_a_valid_file_descriptor_set_naming_every_field() {
        let fields = [info("t"), info("x"), info("meas_p"), info("2nd")];
        let bytes = descriptor("State", &fields, McapPrecision::F32);
        let set = FileDescriptorSet::decode(bytes.as_slice()).unwrap();
        let msg = &set.file[0].message_type[0];
        assert_eq!(set.file[0].package.as_deref(), Some("quadsim"));
        assert_eq!(msg.name.as_deref(), Some("State"));
        let names: Vec<_> = msg.field.iter().map(|f| f.name.clone().unwrap()).collect();
        assert_eq!(names, ["t", "x", "meas_p", "_2nd"]);
        assert_eq!(msg.field[0].r#type, Some(Type::Double as i32));
        assert_eq!(msg.field[1].r#type, Some(Type::Float as i32));
        assert_eq!(msg.field[3].number, Some(4));
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        let mut out = Vec::new();
        for bad in [&[0x0d][..], &[0x09, 1, 2], &[0x10, 1], &[0xff; 8], &[0x7d, 0, 0, 0, 0]] {
            assert!(decode(bad, 3, &mut out).is_err(), "{bad:?}");
        }
    }
}
