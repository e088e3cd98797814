//! Recordings: frames stored back to back as `[u16 LE length][frame bytes]`, exactly as carried
//! over the link (the bench's `plant run --record`, the fsw replay outputs, the firmware's).
//!
//! The one place that knows this format: [`Records`] reads it from a byte slice, [`prefix`]
//! and [`encode_record`] write it, [`frame_len`] lets a streaming reader (the firmware, which
//! cannot hold a whole recording) parse the length prefix itself.

use crate::frame::{self, EncodeError, Frame, WIRE_CAPACITY};

/// Bytes of the length prefix before each frame.
pub const LEN_BYTES: usize = 2;
/// Largest frame a record may hold: one wire buffer.
pub const MAX_FRAME_LEN: usize = WIRE_CAPACITY;
/// Largest record: prefix and the largest frame.
pub const RECORD_CAPACITY: usize = LEN_BYTES + MAX_FRAME_LEN;

/// Why a recording could not be read or written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordError {
    /// The bytes end inside a length prefix or a frame.
    Truncated {
        /// Offset of the record that is cut short, bytes from the start.
        offset: usize,
    },
    /// A record declares a frame longer than a wire buffer (or empty).
    BadLength {
        /// Offset of the record, bytes from the start.
        offset: usize,
        /// Declared frame length, bytes.
        len: usize,
    },
}

impl core::fmt::Display for RecordError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Truncated { offset } => write!(f, "recording cut short at byte {offset}"),
            Self::BadLength { offset, len } => {
                write!(f, "record at byte {offset} declares a frame of {len} bytes")
            }
        }
    }
}

/// Frame length declared by a length prefix, if it is one a record may hold (1..=WIRE_CAPACITY).
pub fn frame_len(prefix: [u8; LEN_BYTES]) -> Option<usize> {
    let len = usize::from(u16::from_le_bytes(prefix));
    (1..=MAX_FRAME_LEN).contains(&len).then_some(len)
}

/// The length prefix of a frame of `len` bytes, if a record may hold it.
pub fn prefix(len: usize) -> Option<[u8; LEN_BYTES]> {
    if !(1..=MAX_FRAME_LEN).contains(&len) {
        return None;
    }
    u16::try_from(len).ok().map(u16::to_le_bytes)
}

/// Encodes `payload` as a frame ([`frame::encode`]) behind its length prefix into `out`;
/// returns the record length in bytes.
pub fn encode_record<T: Frame>(
    payload: &T,
    sequence: u32,
    sim_time_ns: u64,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    let (head, body) = out
        .split_at_mut_checked(LEN_BYTES)
        .ok_or(EncodeError::BufferTooSmall)?;
    let room = body.len().min(MAX_FRAME_LEN);
    let body = body.get_mut(..room).ok_or(EncodeError::BufferTooSmall)?;
    let len = frame::encode(payload, sequence, sim_time_ns, body)?;
    head.copy_from_slice(&prefix(len).ok_or(EncodeError::BufferTooSmall)?);
    Ok(LEN_BYTES + len)
}

/// The frames of a recording held in memory, in order. After the first error it yields nothing.
#[derive(Debug, Clone)]
pub struct Records<'a> {
    bytes: &'a [u8],
    offset: usize,
    failed: bool,
}

/// Reads the records of `bytes`.
pub fn records(bytes: &[u8]) -> Records<'_> {
    Records {
        bytes,
        offset: 0,
        failed: false,
    }
}

impl<'a> Iterator for Records<'a> {
    type Item = Result<&'a [u8], RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.offset >= self.bytes.len() {
            return None;
        }
        let offset = self.offset;
        let result = self.read_at(offset);
        match result {
            Ok(frame) => self.offset = offset + LEN_BYTES + frame.len(),
            Err(_) => self.failed = true,
        }
        Some(result)
    }
}

impl<'a> Records<'a> {
    fn read_at(&self, offset: usize) -> Result<&'a [u8], RecordError> {
        let bytes: &'a [u8] = self.bytes;
        let head = bytes
            .get(offset..)
            .and_then(<[u8]>::first_chunk::<LEN_BYTES>)
            .ok_or(RecordError::Truncated { offset })?;
        let declared = usize::from(u16::from_le_bytes(*head));
        let len = frame_len(*head).ok_or(RecordError::BadLength {
            offset,
            len: declared,
        })?;
        let start = offset + LEN_BYTES;
        bytes
            .get(start..start + len)
            .ok_or(RecordError::Truncated { offset })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActuatorFrame, frame::decode};

    #[test]
    fn written_records_read_back_in_order() {
        let mut file = std::vec::Vec::new();
        let mut buf = [0u8; RECORD_CAPACITY];
        for k in 0..3u32 {
            let cmd = ActuatorFrame {
                cycle: k,
                ..ActuatorFrame::default()
            };
            let n = encode_record(&cmd, k + 1, u64::from(k) * 20, &mut buf).expect("fits");
            file.extend_from_slice(&buf[..n]);
        }
        let frames: std::vec::Vec<_> = records(&file).collect();
        assert_eq!(frames.len(), 3);
        for (k, f) in frames.into_iter().enumerate() {
            let (h, cmd) = decode::<ActuatorFrame>(f.expect("record")).expect("frame");
            assert_eq!(h.sequence, k as u32 + 1);
            assert_eq!(cmd.cycle, k as u32);
        }
    }

    #[test]
    fn truncation_and_bad_lengths_are_named() {
        let mut buf = [0u8; RECORD_CAPACITY];
        let n = encode_record(&ActuatorFrame::default(), 1, 0, &mut buf).expect("fits");
        let mut it = records(&buf[..n - 1]);
        assert_eq!(it.next(), Some(Err(RecordError::Truncated { offset: 0 })));
        assert_eq!(it.next(), None);
        assert_eq!(
            records(&[0x01]).next(),
            Some(Err(RecordError::Truncated { offset: 0 }))
        );
        assert_eq!(
            records(&[0x00, 0x00, 0xAA]).next(),
            Some(Err(RecordError::BadLength { offset: 0, len: 0 }))
        );
        assert_eq!(
            records(&[0xFF, 0xFF]).next(),
            Some(Err(RecordError::BadLength {
                offset: 0,
                len: 0xFFFF
            }))
        );
        assert_eq!(prefix(0), None);
        assert_eq!(prefix(WIRE_CAPACITY + 1), None);
        assert_eq!(prefix(300), Some([0x2C, 0x01]));
    }

    #[test]
    fn small_buffer_is_an_error() {
        let mut tiny = [0u8; 10];
        assert_eq!(
            encode_record(&ActuatorFrame::default(), 1, 0, &mut tiny),
            Err(EncodeError::BufferTooSmall)
        );
        assert_eq!(
            encode_record(&ActuatorFrame::default(), 1, 0, &mut tiny[..1]),
            Err(EncodeError::BufferTooSmall)
        );
    }
}
