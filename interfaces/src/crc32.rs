//! CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as used by zlib and Ethernet.
//!
//! Two computations of the same function: a 1 KiB byte-wise table for the flight target (its
//! flash budget is 64 KiB), and on the host (feature `ipc`) `crc32fast`, whose carry-less-multiply
//! kernel is several times faster but whose portable fallback needs 16 KiB of tables. The tests
//! hold the two to the same values.

const POLY_REFLECTED: u32 = 0xEDB8_8320;

const TABLE: [u32; 256] = build_table();

// Evaluated by the compiler only (`TABLE` is a constant): an index out of bounds would fail
// the build, never the flight; `get_mut` is not usable in a `const fn` on this toolchain.
#[allow(clippy::indexing_slicing)]
const fn build_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ POLY_REFLECTED
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

/// CRC-32 of `bytes` by the byte-wise table.
pub fn crc32_table(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        let index = ((crc ^ u32::from(b)) & 0xFF) as usize;
        // `index` is masked to 0..=255, the table's length.
        crc = (crc >> 8) ^ TABLE.get(index).copied().unwrap_or(0);
    }
    crc ^ 0xFFFF_FFFF
}

/// CRC-32 of `bytes` (initial value and final xor 0xFFFF_FFFF).
#[cfg(feature = "ipc")]
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// CRC-32 of `bytes` (initial value and final xor 0xFFFF_FFFF).
#[cfg(not(feature = "ipc"))]
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32_table(bytes)
}

#[cfg(test)]
mod tests {
    use super::{crc32, crc32_table};

    #[test]
    fn matches_the_standard_check_value() {
        // The catalogue check value of CRC-32/ISO-HDLC for "123456789".
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32_table(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn table_and_crc32fast_agree_on_every_length() {
        let bytes: [u8; 600] = core::array::from_fn(|i| (i * 131 + 7) as u8);
        for n in 0..bytes.len() {
            assert_eq!(
                crc32_table(&bytes[..n]),
                crc32fast::hash(&bytes[..n]),
                "length {n}"
            );
        }
    }
}
