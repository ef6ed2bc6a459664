//! A minimal ZIP writer (PKWARE APPNOTE 6.3, no ZIP64): an FMU is a ZIP archive. Each entry is
//! deflated (method 8, raw deflate by flate2) unless that does not make it smaller, then it is
//! stored (method 0); every importer reads both. Entries are small (a scene, body files, one
//! shared library), below the 4 GiB limit of the classic format, checked.

use std::io::{self, Write};

use flate2::write::DeflateEncoder;
use flate2::Compression;

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) of `data`, as ZIP stores it.
pub fn crc32(data: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, t) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *t = c;
    }
    let mut crc = !0u32;
    for &b in data {
        crc = table[((crc ^ b as u32) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}

/// `data` deflated (method 8) if that is smaller, else stored (method 0): (method, bytes).
fn packed(data: &[u8]) -> io::Result<(u16, Vec<u8>)> {
    let mut e = DeflateEncoder::new(Vec::with_capacity(data.len() / 2), Compression::default());
    e.write_all(data)?;
    let deflated = e.finish()?;
    Ok(if deflated.len() < data.len() {
        (8, deflated)
    } else {
        (0, data.to_vec())
    })
}

/// Writes `entries` (archive path, bytes) as a ZIP archive into `out`.
pub fn write_zip(out: &mut impl Write, entries: &[(String, Vec<u8>)]) -> io::Result<()> {
    let too_big = || io::Error::other("an FMU entry or the archive exceeds 4 GiB (no ZIP64)");
    let mut central = Vec::new();
    let mut offset: u32 = 0;
    for (name, data) in entries {
        let size = u32::try_from(data.len()).map_err(|_| too_big())?;
        let crc = crc32(data);
        let (method, bytes) = packed(data)?;
        let packed_size = u32::try_from(bytes.len()).map_err(|_| too_big())?;
        let name = name.as_bytes();
        let mut local = Vec::with_capacity(30 + name.len());
        local.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        local.extend_from_slice(&20u16.to_le_bytes()); // version needed (deflate: 2.0)
        local.extend_from_slice(&0u16.to_le_bytes()); // flags
        local.extend_from_slice(&method.to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes()); // time
        local.extend_from_slice(&0x21u16.to_le_bytes()); // date 1980-01-01
        local.extend_from_slice(&crc.to_le_bytes());
        local.extend_from_slice(&packed_size.to_le_bytes());
        local.extend_from_slice(&size.to_le_bytes());
        local.extend_from_slice(&(name.len() as u16).to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes()); // extra
        local.extend_from_slice(name);
        out.write_all(&local)?;
        out.write_all(&bytes)?;
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes()); // made by
        central.extend_from_slice(&local[4..30]);
        central.extend_from_slice(&0u16.to_le_bytes()); // comment
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name);
        offset = offset
            .checked_add(local.len() as u32)
            .and_then(|o| o.checked_add(packed_size))
            .ok_or_else(too_big)?;
    }
    let n = u16::try_from(entries.len()).map_err(|_| too_big())?;
    out.write_all(&central)?;
    let mut end = Vec::with_capacity(22);
    end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    end.extend_from_slice(&0u16.to_le_bytes());
    end.extend_from_slice(&0u16.to_le_bytes());
    end.extend_from_slice(&n.to_le_bytes());
    end.extend_from_slice(&n.to_le_bytes());
    end.extend_from_slice(&(central.len() as u32).to_le_bytes());
    end.extend_from_slice(&offset.to_le_bytes());
    end.extend_from_slice(&0u16.to_le_bytes());
    out.write_all(&end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_the_standard_check_value() {
        // the published check value of CRC-32/ISO-HDLC for "123456789"
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    /// Reads the entries of an archive this writer made back with flate2's inflater (an
    /// independent decoder), checking the sizes, methods and CRCs in the headers.
    #[test]
    fn entries_read_back_deflated_or_stored() {
        let text = "a line of a scene that repeats\n".repeat(200).into_bytes();
        let random: Vec<u8> = (0..64u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        let entries = vec![
            ("resources/scene.toml".to_string(), text.clone()),
            ("tiny".to_string(), random.clone()),
        ];
        let mut zip = Vec::new();
        write_zip(&mut zip, &entries).unwrap();
        let u16_at = |i: usize| u16::from_le_bytes([zip[i], zip[i + 1]]);
        let u32_at = |i: usize| u32::from_le_bytes(zip[i..i + 4].try_into().unwrap());
        let mut at = 0;
        for (k, (name, data)) in entries.iter().enumerate() {
            assert_eq!(u32_at(at), 0x0403_4b50);
            let (method, packed, size) = (u16_at(at + 8), u32_at(at + 18), u32_at(at + 22));
            let name_len = u16_at(at + 26) as usize;
            assert_eq!(&zip[at + 30..at + 30 + name_len], name.as_bytes());
            let body = &zip[at + 30 + name_len..at + 30 + name_len + packed as usize];
            let back = if method == 8 {
                let mut d = flate2::write::DeflateDecoder::new(Vec::new());
                d.write_all(body).unwrap();
                d.finish().unwrap()
            } else {
                body.to_vec()
            };
            assert_eq!(&back, data, "entry {name}");
            assert_eq!(size as usize, data.len());
            assert_eq!(u32_at(at + 14), crc32(data));
            // the text shrinks; 64 bytes without repeats do not, so they are stored
            assert_eq!(method, if k == 0 { 8 } else { 0 }, "entry {name}");
            if k == 0 {
                assert!((packed as usize) < data.len() / 10, "{packed} bytes");
            }
            at += 30 + name_len + packed as usize;
        }
    }
}
