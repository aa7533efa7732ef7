//! Checkpoint files made by hand, as the format defines them (`src/run/checkpoint.rs`): the magic
//! `SPHFCKPT` (8 bytes), the format version (u32 LE), the payload length (u64 LE) and the CRC-32 of
//! the payload (u32 LE), then the payload. Only this layout is relied on here, not the payload's.

/// Bytes of the header before the payload.
pub const CHECKPOINT_HEADER: usize = 8 + 4 + 8 + 4;

/// A checkpoint file of format `version` holding `payload` behind a header that matches it
/// (length and CRC), so that the reader gets as far as decoding the payload.
pub fn checkpoint_file(version: u32, payload: &[u8]) -> Vec<u8> {
    let mut bytes = b"SPHFCKPT".to_vec();
    bytes.extend_from_slice(&version.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
    bytes.extend_from_slice(payload);
    bytes
}
