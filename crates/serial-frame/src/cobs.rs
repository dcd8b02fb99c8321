//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999): removes every `0x00` from a
//! block so `0x00` can delimit blocks on a byte stream. The block is split at its zeros;
//! each piece is sent as one code byte `1 + its length` followed by its bytes, and a piece
//! of 254 non-zero bytes (code `0xFF`) is not followed by an implied zero. Overhead: one
//! byte, plus one per 254 bytes.

/// Longest encoding of `n` bytes: `n + n / 254 + 1`.
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Why a block is not valid COBS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CobsError {
    /// A `0x00` byte inside the block (a code byte of 0).
    ZeroByte,
    /// A code byte announces more bytes than the block has left.
    Truncated,
    /// The output buffer is too small.
    Overflow,
}

/// Encodes `src` into `dst` (no delimiter); returns the encoded length, or `None` if `dst`
/// is shorter than [`max_encoded_len`]`(src.len())` bytes.
pub fn encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    if dst.len() < max_encoded_len(src.len()) {
        return None;
    }
    let mut code_at = 0;
    let mut out = 1;
    let mut code = 1u8;
    for &b in src {
        if b == 0 {
            dst[code_at] = code;
            code_at = out;
            out += 1;
            code = 1;
        } else {
            dst[out] = b;
            out += 1;
            code += 1;
            if code == 0xFF {
                dst[code_at] = code;
                code_at = out;
                out += 1;
                code = 1;
            }
        }
    }
    dst[code_at] = code;
    Some(out)
}

/// Decodes the block `buf[..len]` in place (the output is never longer than the input);
/// returns the decoded length.
pub fn decode_in_place(buf: &mut [u8], len: usize) -> Result<usize, CobsError> {
    if len > buf.len() {
        return Err(CobsError::Overflow);
    }
    let mut read = 0;
    let mut write = 0;
    while read < len {
        let code = buf[read];
        if code == 0 {
            return Err(CobsError::ZeroByte);
        }
        read += 1;
        let run = usize::from(code) - 1;
        if read + run > len {
            return Err(CobsError::Truncated);
        }
        for i in 0..run {
            let b = buf[read + i];
            if b == 0 {
                return Err(CobsError::ZeroByte);
            }
            buf[write + i] = b;
        }
        read += run;
        write += run;
        if code != 0xFF && read < len {
            buf[write] = 0;
            write += 1;
        }
    }
    Ok(write)
}
