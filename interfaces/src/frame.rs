//! Frame envelope: header, postcard payload, CRC-32 trailer, in a caller-owned fixed buffer.
//!
//! Layout (little endian):
//!
//! | bytes | field |
//! | --- | --- |
//! | 0..2 | magic `0x4454` ("TD") |
//! | 2 | format version of the payload kind |
//! | 3 | frame kind ([`FrameKind`]) |
//! | 4..8 | sequence number (per publisher, increasing) |
//! | 8..16 | sim time, ns since scenario epoch |
//! | 16..18 | payload length in bytes |
//! | 18..18+n | postcard payload |
//! | 18+n..22+n | CRC-32 of all previous bytes |

use serde::{Serialize, de::DeserializeOwned};

use crate::crc32::crc32;
use crate::finite::AllFinite;

/// First two bytes of every frame.
pub const MAGIC: u16 = 0x4454;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 18;
/// Bytes after the payload (CRC-32).
pub const TRAILER_LEN: usize = 4;
/// Capacity of one wire buffer: the largest frame (the parameter table) plus margin.
pub const WIRE_CAPACITY: usize = 2048;

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FrameKind {
    /// Bench to fsw: sensor and equipment status for one minor cycle.
    Sensor = 1,
    /// Fsw to bench: actuator commands for one minor cycle.
    Actuator = 2,
    /// Fsw to bench: telemetry of one minor cycle.
    Telemetry = 3,
    /// Bench to fsw: the mission parameter table.
    ParamUpload = 4,
    /// Fsw to bench: parameter table accepted or refused.
    ParamAck = 5,
    /// Either way: boot, heartbeat, shutdown.
    Control = 6,
}

impl FrameKind {
    /// The kind for a header byte, if known.
    pub fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            1 => Some(Self::Sensor),
            2 => Some(Self::Actuator),
            3 => Some(Self::Telemetry),
            4 => Some(Self::ParamUpload),
            5 => Some(Self::ParamAck),
            6 => Some(Self::Control),
            _ => None,
        }
    }
}

/// A payload type that travels in a frame.
pub trait Frame:
    Serialize + DeserializeOwned + AllFinite + postcard::experimental::max_size::MaxSize
{
    /// Kind byte written in the header.
    const KIND: FrameKind;
    /// Format version of this payload; bumped on any change of its fields.
    const VERSION: u8;
}

/// Header fields of a decoded frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Frame kind.
    pub kind: FrameKind,
    /// Sequence number.
    pub sequence: u32,
    /// Sim time, ns since scenario epoch.
    pub sim_time_ns: u64,
}

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is smaller than the frame.
    BufferTooSmall,
    /// A field is NaN or infinite.
    NonFinite,
}

/// Why a byte string was rejected as a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// Fewer bytes than header and trailer.
    TooShort,
    /// Wrong magic number.
    BadMagic,
    /// Kind byte unknown or not the one expected.
    WrongKind {
        /// Kind byte found.
        found: u8,
    },
    /// Version other than this build's.
    BadVersion {
        /// Version byte found.
        found: u8,
    },
    /// Payload length disagrees with the byte count.
    BadLength,
    /// CRC-32 mismatch.
    BadCrc,
    /// Payload does not decode as the expected type, or has trailing bytes.
    Malformed,
    /// A decoded field is NaN or infinite.
    NonFinite,
}

impl DecodeError {
    /// Short stable name, for counters and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::TooShort => "too_short",
            Self::BadMagic => "bad_magic",
            Self::WrongKind { .. } => "wrong_kind",
            Self::BadVersion { .. } => "bad_version",
            Self::BadLength => "bad_length",
            Self::BadCrc => "bad_crc",
            Self::Malformed => "malformed",
            Self::NonFinite => "non_finite",
        }
    }
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::WrongKind { found } => write!(f, "wrong frame kind {found}"),
            Self::BadVersion { found } => write!(f, "unsupported frame version {found}"),
            other => f.write_str(other.name()),
        }
    }
}

/// Largest encoded size of a frame of payload `T`, header and trailer included.
pub const fn max_frame_len<T: Frame>() -> usize {
    HEADER_LEN + T::POSTCARD_MAX_SIZE + TRAILER_LEN
}

/// Encodes `payload` with its header and CRC into `out`; returns the frame length in bytes.
pub fn encode<T: Frame>(
    payload: &T,
    sequence: u32,
    sim_time_ns: u64,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if !payload.all_finite() {
        return Err(EncodeError::NonFinite);
    }
    if out.len() < HEADER_LEN + TRAILER_LEN {
        return Err(EncodeError::BufferTooSmall);
    }
    let (head, rest) = out.split_at_mut(HEADER_LEN);
    let payload_room = rest.len() - TRAILER_LEN;
    let body = rest
        .get_mut(..payload_room)
        .ok_or(EncodeError::BufferTooSmall)?;
    let payload_len = postcard::to_slice(payload, body)
        .map_err(|_| EncodeError::BufferTooSmall)?
        .len();
    let payload_len_u16 = u16::try_from(payload_len).map_err(|_| EncodeError::BufferTooSmall)?;
    // `head` is HEADER_LEN long (the split above, after the length check), and every index
    // below is a constant under HEADER_LEN: none can fail. Written on the slice rather than
    // on a `[u8; HEADER_LEN]` (which the lint accepts) because that costs 450 B of the
    // firmware's flash (measured with firmware/compare.sh).
    #[allow(clippy::indexing_slicing)]
    {
        head[0..2].copy_from_slice(&MAGIC.to_le_bytes());
        head[2] = T::VERSION;
        head[3] = T::KIND as u8;
        head[4..8].copy_from_slice(&sequence.to_le_bytes());
        head[8..16].copy_from_slice(&sim_time_ns.to_le_bytes());
        head[16..18].copy_from_slice(&payload_len_u16.to_le_bytes());
    }
    let crc_at = HEADER_LEN + payload_len;
    let crc = crc32(out.get(..crc_at).ok_or(EncodeError::BufferTooSmall)?);
    out.get_mut(crc_at..crc_at + TRAILER_LEN)
        .ok_or(EncodeError::BufferTooSmall)?
        .copy_from_slice(&crc.to_le_bytes());
    Ok(crc_at + TRAILER_LEN)
}

/// Reads the header of `bytes` after checking magic, length and CRC (not kind or version).
pub fn peek_header(bytes: &[u8]) -> Result<(Header, u8, &[u8]), DecodeError> {
    if bytes.len() < HEADER_LEN + TRAILER_LEN {
        return Err(DecodeError::TooShort);
    }
    let (head, rest) = bytes
        .split_first_chunk::<HEADER_LEN>()
        .ok_or(DecodeError::TooShort)?;
    if u16::from_le_bytes([head[0], head[1]]) != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let payload_len = usize::from(u16::from_le_bytes([head[16], head[17]]));
    if rest.len() != payload_len + TRAILER_LEN {
        return Err(DecodeError::BadLength);
    }
    let (payload, trailer) = rest.split_at(payload_len);
    let trailer: &[u8; TRAILER_LEN] = trailer.try_into().map_err(|_| DecodeError::BadLength)?;
    let framed = bytes
        .get(..HEADER_LEN + payload_len)
        .ok_or(DecodeError::BadLength)?;
    let stored_crc = u32::from_le_bytes(*trailer);
    if crc32(framed) != stored_crc {
        return Err(DecodeError::BadCrc);
    }
    let kind = FrameKind::from_byte(head[3]).ok_or(DecodeError::WrongKind { found: head[3] })?;
    let header = Header {
        kind,
        sequence: u32::from_le_bytes([head[4], head[5], head[6], head[7]]),
        sim_time_ns: u64::from_le_bytes([
            head[8], head[9], head[10], head[11], head[12], head[13], head[14], head[15],
        ]),
    };
    Ok((header, head[2], payload))
}

/// The payload of a frame of `T` after every header check (magic, length, CRC, kind, version).
fn payload_of<T: Frame>(bytes: &[u8]) -> Result<(Header, &[u8]), DecodeError> {
    let (header, version, payload) = peek_header(bytes)?;
    if header.kind != T::KIND {
        return Err(DecodeError::WrongKind {
            found: header.kind as u8,
        });
    }
    if version != T::VERSION {
        return Err(DecodeError::BadVersion { found: version });
    }
    Ok((header, payload))
}

/// The checks after a payload decode: nothing left over, every float finite.
fn check_decoded<T: Frame>(remainder: &[u8], value: &T) -> Result<(), DecodeError> {
    if !remainder.is_empty() {
        return Err(DecodeError::Malformed);
    }
    if !value.all_finite() {
        return Err(DecodeError::NonFinite);
    }
    Ok(())
}

/// Decodes a frame of payload `T` from exactly `bytes`, checking every header field.
pub fn decode<T: Frame>(bytes: &[u8]) -> Result<(Header, T), DecodeError> {
    let (header, payload) = payload_of::<T>(bytes)?;
    let (value, remainder) =
        postcard::take_from_bytes::<T>(payload).map_err(|_| DecodeError::Malformed)?;
    check_decoded(remainder, &value)?;
    Ok((header, value))
}

/// [`decode`] into `place`, field by field where it lies (serde's in-place deserialization:
/// no temporary copies of a large payload on the stack). On an error `place` holds a partly
/// decoded, unchecked value.
pub fn decode_into<T: Frame>(bytes: &[u8], place: &mut T) -> Result<Header, DecodeError> {
    let (header, payload) = payload_of::<T>(bytes)?;
    let mut de = postcard::Deserializer::from_bytes(payload);
    T::deserialize_in_place(&mut de, place).map_err(|_| DecodeError::Malformed)?;
    let remainder = de.finalize().map_err(|_| DecodeError::Malformed)?;
    check_decoded(remainder, place)?;
    Ok(header)
}

/// Rejects repeated or stale sequence numbers from one publisher.
#[derive(Debug, Clone, Copy, Default)]
pub struct SequenceGate {
    last: Option<u32>,
}

impl SequenceGate {
    /// A gate that has accepted nothing yet.
    pub const fn new() -> Self {
        Self { last: None }
    }

    /// Accepts `sequence` only if it is newer than the last one accepted.
    pub fn accept(&mut self, sequence: u32) -> bool {
        match self.last {
            Some(last) if sequence <= last => false,
            _ => {
                self.last = Some(sequence);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActuatorFrame, ControlMessage, FswTelemetry, GnssFix, ParamTable, SensorFrame};

    fn sensor() -> SensorFrame {
        let fix = GnssFix {
            t_fix_s: 1.5,
            pos_eci_m: [7.0e6, 1.0, 2.0],
            vel_eci_mps: [3.0, 7.4e3, 0.5],
        };
        let mut s = SensorFrame {
            cycle: 42,
            t_s: 0.84,
            gnss: Some(fix),
            probe: Some(fix),
            ..Default::default()
        };
        s.irs.q_eci_from_body = [1.0, 0.0, 0.0, 0.0];
        s
    }

    fn encoded(s: &SensorFrame) -> ([u8; WIRE_CAPACITY], usize) {
        let mut buf = [0u8; WIRE_CAPACITY];
        let n = encode(s, 7, 840_000_000, &mut buf).expect("fits");
        (buf, n)
    }

    /// Rewrites the CRC after a deliberate header edit, so the check under test is reached.
    fn reseal(buf: &mut [u8], n: usize) {
        let crc = crc32(&buf[..n - TRAILER_LEN]);
        buf[n - TRAILER_LEN..n].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn round_trip_keeps_header_and_payload() {
        let s = sensor();
        let (buf, n) = encoded(&s);
        let (h, back) = decode::<SensorFrame>(&buf[..n]).expect("decodes");
        assert_eq!(
            h,
            Header {
                kind: FrameKind::Sensor,
                sequence: 7,
                sim_time_ns: 840_000_000
            }
        );
        assert_eq!(back, s);
    }

    #[test]
    fn each_corruption_has_its_own_rejection() {
        let (buf, n) = encoded(&sensor());
        assert_eq!(
            decode::<SensorFrame>(&buf[..10]),
            Err(DecodeError::TooShort)
        );
        let mut b = buf;
        b[0] ^= 0xFF;
        assert_eq!(decode::<SensorFrame>(&b[..n]), Err(DecodeError::BadMagic));
        assert_eq!(
            decode::<SensorFrame>(&buf[..n - 1]),
            Err(DecodeError::BadLength)
        );
        let mut b = buf;
        b[HEADER_LEN + 3] ^= 0x01;
        assert_eq!(decode::<SensorFrame>(&b[..n]), Err(DecodeError::BadCrc));
        let mut b = buf;
        b[2] = 99;
        reseal(&mut b, n);
        assert_eq!(
            decode::<SensorFrame>(&b[..n]),
            Err(DecodeError::BadVersion { found: 99 })
        );
        let mut b = buf;
        b[3] = 200;
        reseal(&mut b, n);
        assert_eq!(
            decode::<SensorFrame>(&b[..n]),
            Err(DecodeError::WrongKind { found: 200 })
        );
        assert_eq!(
            decode::<ActuatorFrame>(&buf[..n]).map(|_| ()),
            Err(DecodeError::WrongKind {
                found: FrameKind::Sensor as u8
            })
        );
    }

    #[test]
    fn non_finite_values_are_refused_both_ways() {
        let mut s = sensor();
        s.irs.rate_body_rad_s[1] = f64::NAN;
        let mut buf = [0u8; WIRE_CAPACITY];
        assert_eq!(encode(&s, 1, 0, &mut buf), Err(EncodeError::NonFinite));
        // Forge a frame with an infinity in it, correctly sealed.
        let (mut b, n) = encoded(&sensor());
        let t_s_at = HEADER_LEN + 1; // cycle 42 is a 1-byte varint, then t_s as 8 bytes
        b[t_s_at..t_s_at + 8].copy_from_slice(&f64::INFINITY.to_le_bytes());
        reseal(&mut b, n);
        assert_eq!(decode::<SensorFrame>(&b[..n]), Err(DecodeError::NonFinite));
    }

    #[test]
    fn payload_with_trailing_bytes_is_malformed() {
        let (mut b, n) = encoded(&sensor());
        // Declare one more payload byte than postcard consumes.
        let payload_len = u16::from_le_bytes([b[16], b[17]]) + 1;
        b[16..18].copy_from_slice(&payload_len.to_le_bytes());
        b[n - TRAILER_LEN] = 0; // the extra payload byte
        let m = n + 1;
        reseal(&mut b, m);
        assert_eq!(decode::<SensorFrame>(&b[..m]), Err(DecodeError::Malformed));
    }

    #[test]
    fn small_buffer_is_an_error_not_a_panic() {
        let mut buf = [0u8; 40];
        assert_eq!(
            encode(&sensor(), 1, 0, &mut buf),
            Err(EncodeError::BufferTooSmall)
        );
        let mut tiny = [0u8; 3];
        assert_eq!(
            encode(&sensor(), 1, 0, &mut tiny),
            Err(EncodeError::BufferTooSmall)
        );
    }

    #[test]
    fn sequence_gate_rejects_repeats_and_stale() {
        let mut gate = SequenceGate::default();
        assert!(gate.accept(5));
        assert!(!gate.accept(5));
        assert!(!gate.accept(4));
        assert!(gate.accept(6));
    }

    /// xorshift64*: a small deterministic generator, enough to spray bytes.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
    }

    fn decode_all(bytes: &[u8]) -> usize {
        // Every outcome is fine as long as none panics; count the accepted ones.
        [
            decode::<SensorFrame>(bytes).is_ok(),
            decode::<ActuatorFrame>(bytes).is_ok(),
            decode::<FswTelemetry>(bytes).is_ok(),
            decode::<ParamTable>(bytes).is_ok(),
            decode::<ControlMessage>(bytes).is_ok(),
        ]
        .iter()
        .filter(|ok| **ok)
        .count()
    }

    #[test]
    fn random_and_mutated_bytes_never_panic() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut accepted_random = 0;
        let mut buf = [0u8; WIRE_CAPACITY];
        for _ in 0..100_000 {
            let len = (rng.next() % 200) as usize;
            for b in buf.iter_mut().take(len) {
                *b = rng.next() as u8;
            }
            accepted_random += decode_all(&buf[..len]);
        }
        // A random string passing magic, length and CRC-32 is a 2^-48 event or rarer.
        assert_eq!(accepted_random, 0);

        let (good, n) = encoded(&sensor());
        let mut unsealed_ok = 0;
        for i in 0..100_000 {
            let mut b = good;
            let flips = 1 + rng.next() % 4;
            for _ in 0..flips {
                let at = (rng.next() as usize) % n;
                b[at] ^= 1 << (rng.next() % 8);
            }
            // Half the mutants are resealed, so the payload decoder itself meets the damage.
            if i % 2 == 0 {
                reseal(&mut b, n);
                decode_all(&b[..n]);
            } else if b != good {
                unsealed_ok += decode_all(&b[..n]);
            }
        }
        // CRC-32 has Hamming distance 5 up to 2974 bits (Koopman), so every 1-4 bit error in
        // a frame of this size is detected: no unsealed mutant (that differs) may pass. Resealed
        // ones may decode (a flipped mantissa bit is still a valid f64): they only must not panic.
        assert_eq!(unsealed_ok, 0);
    }
}
