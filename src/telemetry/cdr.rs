//! CDR (XCDR1) bytes of `std_msgs/msg/Float64`, as DDS and rosbag2 carry them: a 4-byte
//! encapsulation header (`00 01 00 00` little-endian, `00 00 00 00` big-endian) and the 8-byte
//! IEEE 754 value, aligned at offset 0 of the payload. Written by hand: this is the whole format.

/// Encapsulation identifiers (first two bytes of the header, big-endian).
const CDR_BE: [u8; 2] = [0x00, 0x00];
const CDR_LE: [u8; 2] = [0x00, 0x01];

/// Why a payload is not a CDR `Float64`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CdrError {
    #[error("{len} bytes, a CDR Float64 needs 12")]
    Short { len: usize },
    #[error("encapsulation {id:02x?} is neither CDR_BE (00 00) nor CDR_LE (00 01)")]
    Encapsulation { id: [u8; 2] },
}

/// The little-endian CDR payload of a `Float64` with `data`.
pub fn encode_float64(data: f64) -> [u8; 12] {
    let mut b = [0u8; 12];
    b[..2].copy_from_slice(&CDR_LE);
    b[4..].copy_from_slice(&data.to_le_bytes());
    b
}

/// The value of a CDR `Float64` payload (either byte order).
pub fn decode_float64(bytes: &[u8]) -> Result<f64, CdrError> {
    if bytes.len() < 12 {
        return Err(CdrError::Short { len: bytes.len() });
    }
    let id = [bytes[0], bytes[1]];
    let v: [u8; 8] = bytes[4..12].try_into().expect("length checked");
    match id {
        CDR_LE => Ok(f64::from_le_bytes(v)),
        CDR_BE => Ok(f64::from_be_bytes(v)),
        _ => Err(CdrError::Encapsulation { id }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
