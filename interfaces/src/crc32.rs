//! CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as used by zlib and Ethernet.
//!
//! Computed by `crc32fast` (carry-less multiply where the CPU has it, table otherwise): the same
//! value everywhere, as the check value test pins down.

/// CRC-32 of `bytes` (initial value and final xor 0xFFFF_FFFF).
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

#[cfg(test)]
mod tests {
    use super::crc32;

    #[test]
    fn matches_the_standard_check_value() {
        // The catalogue check value of CRC-32/ISO-HDLC for "123456789".
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
