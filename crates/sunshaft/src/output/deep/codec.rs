//! The byte codings of OpenEXR's lossless compressions, as the OpenEXR library applies them
//! to deep chunks (its sample count table and its sample data, each on its own): the bytes
//! are interleaved (the even-indexed bytes, then the odd ones), then delta-coded
//! (each byte minus the one before, plus 128, modulo 256; the first as is), then
//! run-length coded (RLE) or deflated into a zlib stream (ZIPS). A block whose coding is not
//! smaller than the raw bytes is stored raw: the reader tells by its size.
//!
//! Written here by hand: the `exr` crate has these codings but does not expose them, and
//! they are a few lines each. The zlib streams are written by libdeflate (the `libdeflater`
//! crate) and read by the `flate2` crate.

use std::io::Read;

/// Interleaves and delta-codes `raw` (the first two steps above).
pub fn predict(raw: &[u8]) -> Vec<u8> {
    let half = raw.len().div_ceil(2);
    let mut t = vec![0u8; raw.len()];
    let (evens, odds) = t.split_at_mut(half);
    let pairs = raw.chunks_exact(2);
    if let Some(&last) = pairs.remainder().first() {
        evens[half - 1] = last;
    }
    for ((e, o), pair) in evens.iter_mut().zip(odds.iter_mut()).zip(pairs) {
        (*e, *o) = (pair[0], pair[1]);
    }
    // Each byte minus the one before (a plain map over pairs: it vectorizes).
    let mut out = Vec::with_capacity(t.len());
    out.extend(t.first().copied());
    out.extend(t.windows(2).map(|w| w[1].wrapping_sub(w[0]).wrapping_add(128)));
    out
}

/// Undoes [`predict`].
pub fn unpredict(coded: &[u8]) -> Vec<u8> {
    let mut t = coded.to_vec();
    for i in 1..t.len() {
        t[i] = t[i - 1].wrapping_add(t[i]).wrapping_sub(128);
    }
    let half = t.len().div_ceil(2);
    (0..t.len()).map(|i| if i % 2 == 0 { t[i / 2] } else { t[half + i / 2] }).collect()
}

/// OpenEXR's run-length coding: a run of 3 to 128 equal bytes as (length − 1, byte); other
/// bytes as (−count, count bytes), at most 127 at a time.
pub fn rle(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + data.len() / 64 + 2);
    let mut i = 0;
    while i < data.len() {
        let mut run = 1;
        while i + run < data.len() && data[i + run] == data[i] && run < 128 {
            run += 1;
        }
        if run >= 3 {
            out.push((run - 1) as u8);
            out.push(data[i]);
            i += run;
            continue;
        }
        // Literals up to the next run of three (or 127 of them).
        let start = i;
        while i < data.len() && i - start < 127 {
            if i + 2 < data.len() && data[i] == data[i + 1] && data[i] == data[i + 2] {
                break;
            }
            i += 1;
        }
        out.push((-((i - start) as i32)) as i8 as u8);
        out.extend_from_slice(&data[start..i]);
    }
    out
}

/// Undoes [`rle`]; `None` if the coding is malformed or does not give `expected` bytes.
pub fn unrle(coded: &[u8], expected: usize) -> Option<Vec<u8>> {
    // A run is 2 bytes for at most 128: a corrupt size cannot make a small block allocate more.
    let mut out = Vec::with_capacity(expected.min(coded.len().saturating_mul(64)));
    let mut i = 0;
    while i < coded.len() {
        let count = coded[i] as i8;
        i += 1;
        if count < 0 {
            let n = usize::from(count.unsigned_abs());
            out.extend_from_slice(coded.get(i..i + n)?);
            i += n;
        } else {
            out.extend(std::iter::repeat_n(*coded.get(i)?, count as usize + 1));
            i += 1;
        }
        if out.len() > expected {
            return None;
        }
    }
    (out.len() == expected).then_some(out)
}

/// A zlib stream of `data`, by libdeflate at its level 1 (the `libdeflater` crate; OpenEXR
/// 3.2 and later compress with libdeflate too). On the production frame's deep lines it is
/// as small as zlib's level 3 in half the time (and as fast as zlib's level 1, whose stream
/// is a quarter larger): BENCHMARKS.md, deep output, fourth pass.
pub fn deflate(data: &[u8]) -> Vec<u8> {
    thread_local! {
        // A compressor holds some hundred kilobytes of tables: one a thread, not one a line.
        static COMPRESSOR: std::cell::RefCell<libdeflater::Compressor> =
            std::cell::RefCell::new(libdeflater::Compressor::new(
                libdeflater::CompressionLvl::new(1).expect("level 1 is one of libdeflate's"),
            ));
    }
    COMPRESSOR.with_borrow_mut(|c| {
        let mut out = vec![0; c.zlib_compress_bound(data.len())];
        // The bound holds any input: the compression cannot run out of room.
        let n = c.zlib_compress(data, &mut out).expect("within libdeflate's bound");
        out.truncate(n);
        out
    })
}

/// Inflates a zlib stream that must give exactly `expected` bytes.
pub fn inflate(coded: &[u8], expected: usize) -> Option<Vec<u8>> {
    // deflate expands at most about 1032:1: a corrupt size cannot make a small block
    // allocate more than that (the vector grows as the data comes).
    let mut out = Vec::with_capacity(expected.min(coded.len().saturating_mul(1032)));
    let mut d = flate2::read::ZlibDecoder::new(coded).take(expected as u64 + 1);
    d.read_to_end(&mut out).ok()?;
    (out.len() == expected).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codings_round_trip() {
        let samples: Vec<Vec<u8>> = vec![
            vec![],
            vec![7],
            vec![1, 0, 0, 0, 3, 0, 0, 0],
            (0..1000u32).flat_map(|i| (i / 7).to_le_bytes()).collect(),
            (0..777u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect(),
            vec![9; 300],
        ];
        for raw in samples {
            assert_eq!(unpredict(&predict(&raw)), raw);
            let p = predict(&raw);
            assert_eq!(unrle(&rle(&p), p.len()).as_deref(), Some(&p[..]));
            assert_eq!(inflate(&deflate(&p), p.len()).as_deref(), Some(&p[..]));
        }
    }

    #[test]
    fn the_sample_count_table_codes_as_the_openexr_library_does() {
        // The cumulative counts [1, 3] as the OpenEXR library writes them with RLE.
        let raw = [1, 0, 0, 0, 3, 0, 0, 0];
        assert_eq!(predict(&raw), [0x01, 0x7f, 0x83, 0x7d, 0x80, 0x80, 0x80, 0x80]);
        assert_eq!(rle(&predict(&raw)), [0xfc, 0x01, 0x7f, 0x83, 0x7d, 0x03, 0x80]);
        assert!(unrle(&[0x05], 6).is_none(), "a run without its byte");
        assert!(unrle(&[0x03, 0x80], 3).is_none(), "too many bytes");
        assert!(inflate(b"not zlib", 4).is_none());
    }
}
