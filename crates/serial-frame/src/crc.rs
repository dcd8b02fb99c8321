//! CRC-16/CCITT-FALSE: width 16, polynomial 0x1021, initial value 0xFFFF, input and output
//! not reflected, final XOR 0x0000; check value (CRC of the ASCII bytes `"123456789"`)
//! 0x29B1. Table-driven (a 512-byte table built at compile time).

/// The generator polynomial (x¹⁶ + x¹² + x⁵ + 1, MSB first).
pub const POLY: u16 = 0x1021;
/// The register's initial value.
pub const INIT: u16 = 0xFFFF;
/// CRC of `b"123456789"` (the catalogue's check value).
pub const CHECK: u16 = 0x29B1;

const TABLE: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut b = 0;
        while b < 8 {
            c = if c & 0x8000 != 0 { (c << 1) ^ POLY } else { c << 1 };
            b += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// Continues a CRC over `data` from register value `crc` (start with [`INIT`]).
pub fn update(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        crc = (crc << 8) ^ TABLE[usize::from((crc >> 8) as u8 ^ b)];
    }
    crc
}

/// CRC-16/CCITT-FALSE of `data`.
pub fn crc16(data: &[u8]) -> u16 {
    update(INIT, data)
}
