//! Reading the deep scanline files that [`super::DeepWriter`] writes (channels A, B, G, R,
//! Z, ZBack; half or float colour), for the tests and tools. Every size and position in the
//! file is checked before it is used: a truncated file, a corrupt offset table or chunk, or
//! another kind of OpenEXR file is an error naming the file and what is wrong.

use super::{CHANNELS, Compression};
use crate::deep::Sample;
use crate::{Error, Result};
use std::path::Path;

/// A deep image: per pixel (row-major) its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct DeepImage {
    /// Columns, in pixels.
    pub width: usize,
    /// Rows, in pixels.
    pub height: usize,
    /// Whether the colour channels (and A) are 16-bit half floats rather than 32-bit floats.
    pub half: bool,
    /// How the file's chunks are compressed.
    pub compression: Compression,
    /// The `maxSamplesPerPixel` attribute.
    pub max_samples_per_pixel: i32,
    /// Where each pixel's samples start in `samples` (width·height + 1 entries).
    starts: Vec<usize>,
    /// Every pixel's samples, one pixel after the other (see [`DeepImage::pixel`]).
    pub samples: Vec<Sample>,
}

impl DeepImage {
    /// The samples of pixel (x, y).
    pub fn pixel(&self, x: usize, y: usize) -> &[Sample] {
        let i = y * self.width + x;
        &self.samples[self.starts[i]..self.starts[i + 1]]
    }
}

/// A cursor over the file's bytes.
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.data.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn i32(&mut self) -> Option<i32> {
        Some(i32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn name(&mut self) -> Option<&'a str> {
        let len = self.data.get(self.at..)?.iter().position(|&b| b == 0)?;
        let s = std::str::from_utf8(self.take(len)?).ok()?;
        self.at += 1;
        Some(s)
    }
}

/// Reads a deep scanline file.
pub fn read_deep(path: &Path) -> Result<DeepImage> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_deep(&data).map_err(|msg| Error::Output { path: path.to_path_buf(), msg: format!("deep OpenEXR: {msg}") })
}

/// [`read_deep`] on the file's bytes; the error says what is wrong (without the path).
pub fn parse_deep(data: &[u8]) -> std::result::Result<DeepImage, String> {
    let truncated = |what: &str| format!("truncated in {what}");
    let mut b = Bytes { data, at: 0 };
    if b.take(4) != Some(&[0x76, 0x2f, 0x31, 0x01][..]) {
        return Err("not an OpenEXR file (bad magic number)".into());
    }
    let version = b.i32().ok_or_else(|| truncated("the version"))?;
    if version & 0xff != 2 || version & 0x800 == 0 || version & 0x1200 != 0 {
        return Err(format!("not a single-part deep file (version field {version:#x})"));
    }
    let (mut window, mut compression, mut kind, mut max, mut channels) = (None, None, None, 0, Vec::new());
    loop {
        let name = b.name().ok_or_else(|| truncated("the header"))?;
        if name.is_empty() {
            break;
        }
        let ty = b.name().ok_or_else(|| truncated("the header"))?;
        let size = b.i32().filter(|&s| s >= 0).ok_or_else(|| truncated("the header"))? as usize;
        let value = b.take(size).ok_or_else(|| truncated(&format!("attribute {name}")))?;
        let int = |i: usize| value.get(4 * i..4 * i + 4).and_then(|v| v.try_into().ok()).map(i32::from_le_bytes);
        match (name, ty) {
            ("dataWindow", "box2i") => window = Some([int(0), int(1), int(2), int(3)]),
            ("compression", "compression") => compression = value.first().copied(),
            ("type", "string") => kind = Some(String::from_utf8_lossy(value).into_owned()),
            ("maxSamplesPerPixel", "int") => max = int(0).unwrap_or(0),
            ("channels", "chlist") => {
                let mut c = Bytes { data: value, at: 0 };
                while let Some(n) = c.name().filter(|n| !n.is_empty()) {
                    let pixel_type = c.i32().ok_or("a truncated channel list")?;
                    c.take(12).ok_or("a truncated channel list")?;
                    channels.push((n.to_string(), pixel_type));
                }
            }
            _ => {}
        }
    }
    if kind.as_deref() != Some("deepscanline") {
        return Err(format!("type is {kind:?}, not \"deepscanline\""));
    }
    let names: Vec<&str> = channels.iter().map(|c| c.0.as_str()).collect();
    if names != CHANNELS {
        return Err(format!("channels {names:?}, expected {CHANNELS:?}"));
    }
    let half = channels[0].1 == 1;
    let colour_ok = channels[..4].iter().all(|c| c.1 == channels[0].1) && (channels[0].1 == 1 || channels[0].1 == 2);
    if !colour_ok || channels[4..].iter().any(|c| c.1 != 2) {
        return Err(format!("channel types {channels:?}: expected half or float colour and float depths"));
    }
    let compression = compression.and_then(Compression::from_code).ok_or("a compression other than NONE, RLE, ZIPS")?;
    let [Some(x0), Some(y0), Some(x1), Some(y1)] = window.ok_or("no dataWindow")? else {
        return Err("a malformed dataWindow".into());
    };
    let (width, height) = (i64::from(x1) - i64::from(x0) + 1, i64::from(y1) - i64::from(y0) + 1);
    // Every scanline takes at least its offset (8 bytes) and its chunk's header (28).
    if width < 1 || height < 1 || width > i64::from(i32::MAX) || height.saturating_mul(36) > data.len() as i64 {
        return Err(format!("a dataWindow of {width}×{height} pixels that this file cannot hold"));
    }
    let (width, height) = (width as usize, height as usize);
    let offsets: Vec<u64> =
        (0..height).map(|_| b.u64()).collect::<Option<_>>().ok_or_else(|| truncated("the offset table"))?;
    let colour_bytes = if half { 2 } else { 4 };
    let per_sample = 4 * colour_bytes + 8;
    // Nothing is allocated by what the header claims, only by what the file holds.
    let mut starts = Vec::new();
    starts.push(0);
    let mut samples = Vec::new();
    for (line, &offset) in offsets.iter().enumerate() {
        let mut c = Bytes { data, at: usize::try_from(offset).map_err(|_| "a bad offset")? };
        let bad = |what: &str| format!("scanline {line} (offset {offset}): {what}");
        if c.at >= data.len() || c.at < b.at {
            return Err(bad("the offset table points outside the file's chunks"));
        }
        let y = c.i32().ok_or_else(|| bad("truncated"))?;
        if i64::from(y) != i64::from(y0) + line as i64 {
            return Err(bad(&format!("the chunk is of scanline y = {y}")));
        }
        let (table_size, packed_size, unpacked_size) = (
            c.u64().ok_or_else(|| bad("truncated"))?,
            c.u64().ok_or_else(|| bad("truncated"))?,
            c.u64().ok_or_else(|| bad("truncated"))?,
        );
        let table = c.take(table_size as usize).ok_or_else(|| bad("truncated sample count table"))?;
        let table = compression.unpack(table, 4 * width).ok_or_else(|| bad("a corrupt sample count table"))?;
        let packed = c.take(packed_size as usize).ok_or_else(|| bad("truncated sample data"))?;
        let mut cumulative = Vec::with_capacity(table.len() / 4);
        let mut last = 0;
        for v in table.chunks_exact(4) {
            let n = i32::from_le_bytes(v.try_into().expect("4 bytes"));
            if n < last {
                return Err(bad("the sample counts decrease"));
            }
            last = n;
            cumulative.push(n as usize);
        }
        let count = last as usize;
        if unpacked_size != (count * per_sample) as u64 {
            return Err(bad(&format!("{unpacked_size} bytes of samples for {count} samples")));
        }
        let raw = compression.unpack(packed, unpacked_size as usize).ok_or_else(|| bad("corrupt sample data"))?;
        let value = |channel: usize, k: usize| -> f32 {
            if channel < 4 && half {
                let at = channel * count * 2 + 2 * k;
                half::f16::from_le_bytes([raw[at], raw[at + 1]]).to_f32()
            } else {
                let at = 4.min(channel) * count * colour_bytes + (channel - 4.min(channel)) * count * 4 + 4 * k;
                f32::from_le_bytes(raw[at..at + 4].try_into().expect("4 bytes"))
            }
        };
        let base = samples.len();
        for k in 0..count {
            samples.push(Sample { z: value(4, k), z_back: value(5, k), rgb: [value(3, k), value(2, k), value(1, k)] });
        }
        starts.extend(cumulative.iter().map(|&n| base + n));
    }
    Ok(DeepImage { width, height, half, compression, max_samples_per_pixel: max, starts, samples })
}
