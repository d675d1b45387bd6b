//! A small PNG writer (RGB8) so that the figures need no image-codec dependency:
//! rows filtered with "Up" (plots are mostly flat colour, so rows become zero runs), then
//! zlib/deflate with the fixed Huffman code and run-length matches (distance 1 and one
//! pixel back, distance 3). RFC 1950/1951, PNG spec §11.
use std::io::Write;
use std::path::Path;

fn crc32(data: &[&[u8]]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| {
        let mut t = [0u32; 256];
        for (i, e) in t.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
            *e = c;
        }
        t
    });
    let mut c = 0xFFFF_FFFFu32;
    for d in data {
        for &b in *d {
            c = t[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
    }
    c ^ 0xFFFF_FFFF
}

fn adler32(d: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in d.chunks(5552) {
        for &x in chunk {
            a += x as u32;
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn put(&mut self, v: u32, n: u32) {
        self.acc |= (v as u64) << self.n;
        self.n += n;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }
    /// Huffman codes are sent most-significant bit first.
    fn put_rev(&mut self, code: u32, n: u32) {
        let mut r = 0;
        for i in 0..n {
            r |= ((code >> i) & 1) << (n - 1 - i);
        }
        self.put(r, n);
    }
    fn lit(&mut self, v: u32) {
        match v {
            0..=143 => self.put_rev(0x30 + v, 8),
            144..=255 => self.put_rev(0x190 + v - 144, 9),
            256..=279 => self.put_rev(v - 256, 7),
            _ => self.put_rev(0xC0 + v - 280, 8),
        }
    }
    fn length(&mut self, len: u32) {
        const BASE: [u32; 29] = [3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258];
        const EXTRA: [u32; 29] = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];
        let i = (0..29).rev().find(|&i| BASE[i] <= len).unwrap_or(0);
        self.lit(257 + i as u32);
        if EXTRA[i] > 0 {
            self.put(len - BASE[i], EXTRA[i]);
        }
    }
    fn dist(&mut self, d: u32) {
        // only distances 1 (code 0) and 3 (code 2) are used
        match d {
            1 => self.put_rev(0, 5),
            3 => self.put_rev(2, 5),
            _ => unreachable!(),
        }
    }
}

fn deflate_fixed(data: &[u8]) -> Vec<u8> {
    let mut b = Bits { out: Vec::with_capacity(data.len() / 8 + 64), acc: 0, n: 0 };
    b.put(1, 1); // BFINAL
    b.put(1, 2); // BTYPE = 01 fixed Huffman
    let mut i = 0;
    while i < data.len() {
        let mut best = (0usize, 0u32);
        for d in [1usize, 3] {
            if i >= d {
                let mut l = 0;
                while l < 258 && i + l < data.len() && data[i + l] == data[i + l - d] {
                    l += 1;
                }
                if l > best.0 {
                    best = (l, d as u32);
                }
            }
        }
        if best.0 >= 3 {
            b.length(best.0 as u32);
            b.dist(best.1);
            i += best.0;
        } else {
            b.lit(data[i] as u32);
            i += 1;
        }
    }
    b.lit(256);
    if b.n > 0 {
        b.out.push(b.acc as u8);
    }
    b.out
}

/// zlib stream of `data`.
pub fn zlib(data: &[u8]) -> Vec<u8> {
    let mut z = vec![0x78, 0x01];
    z.extend(deflate_fixed(data));
    z.extend(adler32(data).to_be_bytes());
    z
}

fn chunk(w: &mut impl Write, kind: &[u8; 4], data: &[u8]) -> std::io::Result<()> {
    w.write_all(&(data.len() as u32).to_be_bytes())?;
    w.write_all(kind)?;
    w.write_all(data)?;
    w.write_all(&crc32(&[kind, data]).to_be_bytes())
}

/// Write an RGB8 image (row-major, 3 bytes per pixel) as PNG.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> std::io::Result<()> {
    let stride = width as usize * 3;
    let mut raw = Vec::with_capacity((stride + 1) * height as usize);
    for y in 0..height as usize {
        raw.push(2u8); // filter: Up
        let row = &rgb[y * stride..(y + 1) * stride];
        if y == 0 {
            raw.extend_from_slice(row);
        } else {
            let prev = &rgb[(y - 1) * stride..y * stride];
            raw.extend(row.iter().zip(prev).map(|(a, b)| a.wrapping_sub(*b)));
        }
    }
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(b"\x89PNG\r\n\x1a\n")?;
    let mut ihdr = Vec::new();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]); // 8-bit, RGB, deflate, no filter method variants, no interlace
    chunk(&mut f, b"IHDR", &ihdr)?;
    chunk(&mut f, b"IDAT", &zlib(&raw))?;
    chunk(&mut f, b"IEND", &[])?;
    f.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_known_values() {
        assert_eq!(crc32(&[b"123456789"]), 0xCBF4_3926);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }

    #[test]
    fn fixed_huffman_stream_of_known_input() {
        // "a" → fixed block: 1, 01, code(0x61)=0x91 (8 bits), EOB 0000000
        assert_eq!(deflate_fixed(b"a"), vec![0x4B, 0x04, 0x00]);
        // compresses long runs
        let z = zlib(&vec![0u8; 100_000]);
        assert!(z.len() < 1000, "{}", z.len());
    }
}
