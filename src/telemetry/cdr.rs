//! CDR (XCDR1, "plain" CDR) of the recorded messages, as DDS and rosbag2 carry them: a 4-byte
//! encapsulation header (`00 01 00 00` little-endian, `00 00 00 00` big-endian), then the message's
//! fields in `.msg` order, each aligned to its size from the start of the payload (after the header).
//!
//! The codec is the `cdr-encoding` crate, the one RustDDS puts on the wire, driven by the serde
//! structs of [`crate::msgs`]; only the encapsulation header is ours.

use byteorder::{BigEndian, LittleEndian};
use serde::{de::DeserializeOwned, Serialize};

use crate::msgs::Float64;

/// Encapsulation identifiers (first two bytes of the header, big-endian).
const CDR_BE: [u8; 2] = [0x00, 0x00];
const CDR_LE: [u8; 2] = [0x00, 0x01];

/// Length of the encapsulation header; its last two bytes (options) are written as zero and
/// ignored on reading [bytes].
const HEADER_LEN: usize = 4;

/// Why a payload is not the CDR of the expected message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CdrError {
    #[error("{len} bytes, a CDR Float64 needs 12")]
    Short { len: usize },
    #[error("{len} bytes, shorter than the 4-byte CDR encapsulation header")]
    NoHeader { len: usize },
    #[error("encapsulation {id:02x?} is neither CDR_BE (00 00) nor CDR_LE (00 01)")]
    Encapsulation { id: [u8; 2] },
    #[error("the {len}-byte CDR payload is not a {message}: {reason}")]
    Payload {
        /// The message type expected (its Rust name).
        message: &'static str,
        /// Bytes after the encapsulation header [bytes].
        len: usize,
        /// What `cdr-encoding` found wrong.
        reason: String,
    },
}

/// The little-endian CDR (header `00 01 00 00`, then the payload) of `msg`.
///
/// # Panics
///
/// If `msg` has no CDR form (a sequence of unknown length, a map): never for [`crate::msgs`].
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + 2 * std::mem::size_of_val(msg));
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&[0, 0]);
    if let Err(e) = cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, msg) {
        panic!("{} has no CDR form: {e}", message_name::<T>());
    }
    out
}

/// The message in a CDR payload of either byte order. Bytes after the message (padding some
/// writers add) are ignored.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    let Some((header, payload)) = bytes.split_first_chunk::<HEADER_LEN>() else {
        return Err(CdrError::NoHeader { len: bytes.len() });
    };
    let id = [header[0], header[1]];
    let decoded = match id {
        CDR_LE => cdr_encoding::from_bytes::<T, LittleEndian>(payload),
        CDR_BE => cdr_encoding::from_bytes::<T, BigEndian>(payload),
        _ => return Err(CdrError::Encapsulation { id }),
    };
    decoded
        .map(|(msg, _consumed)| msg)
        .map_err(|e| CdrError::Payload {
            message: message_name::<T>(),
            len: payload.len(),
            reason: e.to_string(),
        })
}

/// The last path segment of `T`'s name (`Prediction`, not `gearbox_monitor::msgs::Prediction`).
fn message_name<T>() -> &'static str {
    let full = std::any::type_name::<T>();
    full.rsplit("::").next().unwrap_or(full)
}

/// The little-endian CDR of a `std_msgs/msg/Float64` holding `data`, 12 bytes.
pub fn encode_float64(data: f64) -> Vec<u8> {
    encode(&Float64 { data })
}

/// The value of a CDR `std_msgs/msg/Float64` payload (either byte order).
pub fn decode_float64(bytes: &[u8]) -> Result<f64, CdrError> {
    if bytes.len() < HEADER_LEN + 8 {
        return Err(CdrError::Short { len: bytes.len() });
    }
    decode::<Float64>(bytes).map(|m| m.data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Header, Prediction, Time};

    #[test]
    fn layout_by_hand() {
        // 1.0 = 0x3FF0_0000_0000_0000.
        let b = encode_float64(1.0);
        assert_eq!(b, [0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0xF0, 0x3F]);
        assert_eq!(decode_float64(&b), Ok(1.0));
        let be = [0, 0, 0, 0, 0x3F, 0xF0, 0, 0, 0, 0, 0, 0];
        assert_eq!(decode_float64(&be), Ok(1.0));
        assert_eq!(decode_float64(&b[..8]), Err(CdrError::Short { len: 8 }));
        let mut x = b;
        x[1] = 3;
        assert!(decode_float64(&x).is_err());
    }

    #[test]
    fn float64_bytes_are_those_written_by_hand_before() {
        // What the recordings held before the codec: header, then the value's 8 LE bytes.
        for v in [
            0.0,
            -0.0,
            1.2e-6,
            -1.0e300,
            f64::MIN_POSITIVE / 4.0, // subnormal
            f64::INFINITY,
            f64::NAN,
        ] {
            let mut by_hand = vec![0, 1, 0, 0];
            by_hand.extend(v.to_le_bytes());
            assert_eq!(encode_float64(v), by_hand, "{v}");
            let back = decode_float64(&by_hand).unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v}");
        }
        // Trailing bytes (writer padding) are ignored, as before.
        let mut padded = encode_float64(2.5);
        padded.extend([0; 4]);
        assert_eq!(decode_float64(&padded), Ok(2.5));
    }

    fn prediction() -> Prediction {
        Prediction {
            header: Header {
                stamp: Time {
                    sec: 1_700_000_123,
                    nanosec: 456_789_012,
                },
                frame_id: "gearbox".into(),
            },
            shaft_speed: 620.5,
            monitored_node: 11,
            direction: Prediction::DIRECTION_Y,
            mean: 1.25e-6,
            std: 3.5e-8,
            lower: 1.1e-6,
            upper: 1.4e-6,
            alarm_threshold: f64::NAN,
            bounds_kind: Prediction::BOUNDS_QUANTILE,
            in_range: true,
            surrogate_id: 0x0102_0304_0506_0708,
            band_source: Prediction::BAND_CALIBRATED,
            calibration_id: 3,
            alarm_armed: true,
            channel: "mesh".into(),
            order: 46.0,
            quantity: 2,
            measurement_lower: 1.05e-6,
            measurement_upper: 1.45e-6,
            measurement_coverage: 0.95,
        }
    }

    /// Equality with NaN read as equal to NaN (the threshold out of range).
    fn same(a: &Prediction, b: &Prediction) -> bool {
        a.alarm_threshold.to_bits() == b.alarm_threshold.to_bits()
            && Prediction {
                alarm_threshold: 0.0,
                ..a.clone()
            } == Prediction {
                alarm_threshold: 0.0,
                ..b.clone()
            }
    }

    #[test]
    fn prediction_round_trips_in_both_byte_orders() {
        let p = prediction();
        let le = encode(&p);
        assert_eq!(&le[..4], &[0, 1, 0, 0]);
        // Aligned from the payload's start: sec, nanosec, frame_id (4 + "gearbox\0") = 20 bytes,
        // padding to 24, shaft_speed at 24..32, …, alarm_armed the 113th byte; then channel
        // (padding to 116, length 5, "mesh\0" to 125), order (padding to 128, 128..136),
        // quantity the 137th byte, then the measurement's band (padding to 144, 144..168).
        assert_eq!(le.len(), 4 + 168);
        assert_eq!(&le[4 + 144..4 + 152], &1.05e-6f64.to_le_bytes());
        assert_eq!(&le[4 + 160..4 + 168], &0.95f64.to_le_bytes());
        assert_eq!(&le[4 + 24..4 + 32], &620.5f64.to_le_bytes());
        assert_eq!(le[4 + 112], 1);
        assert_eq!(&le[4 + 116..4 + 125], b"\x05\0\0\0mesh\0");
        assert_eq!(&le[4 + 128..4 + 136], &46.0f64.to_le_bytes());
        assert_eq!(le[4 + 136], 2);
        let back: Prediction = decode(&le).unwrap();
        assert!(same(&back, &p), "{back:?}");
        // A big-endian writer's bytes read the same.
        let mut be = vec![0, 0, 0, 0];
        be.extend(cdr_encoding::to_vec::<Prediction, BigEndian>(&p).unwrap());
        assert_eq!(&be[4 + 24..4 + 32], &620.5f64.to_be_bytes());
        let back: Prediction = decode(&be).unwrap();
        assert!(same(&back, &p), "{back:?}");
    }

    #[test]
    fn bad_payloads_say_what_is_wrong() {
        let b = encode(&prediction());
        assert_eq!(
            decode::<Prediction>(&b[..3]),
            Err(CdrError::NoHeader { len: 3 })
        );
        let e = decode::<Prediction>(&[0x00, 0x03, 0, 0, 1, 2, 3]).unwrap_err();
        assert_eq!(e, CdrError::Encapsulation { id: [0x00, 0x03] });
        assert!(e.to_string().contains("[00, 03]"), "{e}");
        let e = decode::<Prediction>(&b[..40]).unwrap_err();
        assert!(
            matches!(
                &e,
                CdrError::Payload {
                    message: "Prediction",
                    len: 36,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "the 36-byte CDR payload is not a Prediction: unexpected end of input"
        );
        // A boolean that is neither 0 nor 1 is named with its value.
        let mut bad = b.clone();
        bad[4 + 81] = 7; // in_range
        let e = decode::<Prediction>(&bad).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("Expected 0 or 1 as Boolean, got: 7"),
            "{e}"
        );
    }
}
