//! OpenEXR 2.0 deep scanline files, written scanline by scanline as the render goes, and read
//! back (for the tests and tools).
//!
//! Written by hand: no well-kept Rust crate writes deep OpenEXR (the `exr` crate is flat
//! only). The layout follows the OpenEXR File Layout document and what the OpenEXR library
//! itself writes (checked against files of the PyPI `OpenEXR` package):
//!
//! - magic 20000630 (`76 2f 31 01`), version 2 with flag 0x800 (deep, "non-image" data);
//! - the header's attributes (`name\0type\0size value`), ended by a null: `channels` (A, B,
//!   G, R, Z, ZBack, in that order, the alphabetical one; colour half or float, depths float),
//!   `chunkCount` (one chunk per scanline), `compression` (NONE, RLE or ZIPS: the library
//!   accepts no other for deep scanlines), `dataWindow` = `displayWindow`, `lineOrder`
//!   (increasing y), `maxSamplesPerPixel` (written at the end, when it is known),
//!   `pixelAspectRatio`, `screenWindowCenter`, `screenWindowWidth`, `type` =
//!   "deepscanline", `version` = 1;
//! - the offset table: one u64 file position per chunk (filled in at the end);
//! - per scanline a chunk: y (i32), the packed sizes of its sample count table and its sample
//!   data and the unpacked size of the data (u64 each), the table (per pixel, the cumulative
//!   sample count along the line, i32), then the data: per channel, per pixel, its samples.
//!   Each of the two is compressed on its own ([`codec`]) and stored raw where that is not
//!   smaller.

pub mod codec;
mod read;

pub use read::{DeepImage, parse_deep, read_deep};

use super::atomic::AtomicFile;
use crate::deep::Sample;
use crate::{Error, Result};
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// How deep chunks are compressed (all lossless).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// Stored as is.
    None,
    /// Run-length coding of the predicted bytes.
    Rle,
    /// zlib of the predicted bytes, one scanline per chunk.
    Zips,
}

impl Compression {
    /// The value of the `compression` attribute.
    fn code(self) -> u8 {
        match self {
            Compression::None => 0,
            Compression::Rle => 1,
            Compression::Zips => 2,
        }
    }

    fn from_code(code: u8) -> Option<Compression> {
        [Compression::None, Compression::Rle, Compression::Zips].into_iter().find(|c| c.code() == code)
    }

    /// Codes `raw`, or returns it as is where the coding is not smaller.
    fn pack(self, raw: Vec<u8>) -> Vec<u8> {
        let coded = match self {
            Compression::None => return raw,
            Compression::Rle => codec::rle(&codec::predict(&raw)),
            Compression::Zips => codec::deflate(&codec::predict(&raw)),
        };
        if coded.len() < raw.len() { coded } else { raw }
    }

    /// Undoes [`Compression::pack`] for a block of `expected` raw bytes.
    fn unpack(self, packed: &[u8], expected: usize) -> Option<Vec<u8>> {
        if packed.len() == expected {
            return Some(packed.to_vec());
        }
        let predicted = match self {
            Compression::None => return None,
            Compression::Rle => codec::unrle(packed, expected)?,
            Compression::Zips => codec::inflate(packed, expected)?,
        };
        Some(codec::unpredict(&predicted))
    }
}

/// The channels in file order: the colour ones in the colour type, then the depths.
const CHANNELS: [&str; 6] = ["A", "B", "G", "R", "Z", "ZBack"];

/// What a finished file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeepStats {
    /// The file's size, in bytes.
    pub bytes: u64,
    /// The samples of all pixels.
    pub samples: u64,
    /// The fewest samples of a pixel (0 for an image of no pixels).
    pub min_per_pixel: u32,
    /// The most samples of a pixel (the `maxSamplesPerPixel` attribute).
    pub max_per_pixel: u32,
    /// The pixels written (width × height).
    pub pixels: u64,
}

/// Appends each sample's `value` bytes to `data`.
fn put<const B: usize>(data: &mut Vec<u8>, samples: &[Sample], value: impl Fn(&Sample) -> [u8; B]) {
    let at = data.len();
    data.resize(at + B * samples.len(), 0);
    for (bytes, s) in data[at..].chunks_exact_mut(B).zip(samples) {
        bytes.copy_from_slice(&value(s));
    }
}

/// One scanline's chunk, encoded and compressed, with what it holds.
#[derive(Debug, Clone)]
pub struct EncodedLine {
    y: usize,
    bytes: Vec<u8>,
    samples: u64,
    min: u32,
    max: u32,
    pixels: u64,
}

/// A deep scanline file being written, one scanline after the other from the top; nothing
/// is at `path` until [`DeepWriter::finish`].
pub struct DeepWriter {
    path: PathBuf,
    file: AtomicFile,
    width: usize,
    height: usize,
    half: bool,
    compression: Compression,
    /// Where the offset table and the `maxSamplesPerPixel` value are.
    table_at: u64,
    max_at: u64,
    offsets: Vec<u64>,
    at: u64,
    stats: DeepStats,
}

impl DeepWriter {
    /// Starts a `width`×`height` file with colour as half (`half`) or float.
    pub fn create(
        path: &Path,
        width: usize,
        height: usize,
        half: bool,
        compression: Compression,
    ) -> Result<DeepWriter> {
        let output_error = |msg: String| Error::Output { path: path.to_path_buf(), msg };
        if width == 0 || height == 0 || width > i32::MAX as usize || height > i32::MAX as usize {
            return Err(output_error(format!("cannot write a {width}×{height} deep image")));
        }
        let mut header = Vec::new();
        header.extend_from_slice(&[0x76, 0x2f, 0x31, 0x01]);
        header.extend_from_slice(&(2u32 | 0x800).to_le_bytes());
        let mut channels = Vec::new();
        for name in CHANNELS {
            channels.extend_from_slice(name.as_bytes());
            channels.push(0);
            let float = !half || name.starts_with('Z');
            channels.extend_from_slice(&(if float { 2i32 } else { 1i32 }).to_le_bytes());
            channels.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
            channels.extend_from_slice(&1i32.to_le_bytes());
            channels.extend_from_slice(&1i32.to_le_bytes());
        }
        channels.push(0);
        let window: Vec<u8> =
            [0i32, 0, width as i32 - 1, height as i32 - 1].iter().flat_map(|v| v.to_le_bytes()).collect();
        attribute(&mut header, "channels", "chlist", &channels);
        attribute(&mut header, "chunkCount", "int", &(height as i32).to_le_bytes());
        attribute(&mut header, "compression", "compression", &[compression.code()]);
        attribute(&mut header, "dataWindow", "box2i", &window);
        attribute(&mut header, "displayWindow", "box2i", &window);
        attribute(&mut header, "lineOrder", "lineOrder", &[0]);
        attribute(&mut header, "maxSamplesPerPixel", "int", &0i32.to_le_bytes());
        let max_at = header.len() as u64 - 4;
        attribute(&mut header, "pixelAspectRatio", "float", &1f32.to_le_bytes());
        attribute(&mut header, "screenWindowCenter", "v2f", &[0; 8]);
        attribute(&mut header, "screenWindowWidth", "float", &1f32.to_le_bytes());
        attribute(&mut header, "type", "string", b"deepscanline");
        attribute(&mut header, "version", "int", &1i32.to_le_bytes());
        header.push(0);
        let table_at = header.len() as u64;
        header.resize(header.len() + 8 * height, 0);
        let mut file = AtomicFile::create(path)?;
        file.writer().write_all(&header).map_err(|e| Error::io(path, e))?;
        let stats = DeepStats { bytes: 0, samples: 0, min_per_pixel: u32::MAX, max_per_pixel: 0, pixels: 0 };
        Ok(DeepWriter {
            path: path.to_path_buf(),
            file,
            width,
            height,
            half,
            compression,
            table_at,
            max_at,
            offsets: Vec::with_capacity(height),
            at: header.len() as u64,
            stats,
        })
    }

    /// Writes the next scanline: `counts[x]` samples for pixel x, their samples one pixel
    /// after the other in `samples`.
    pub fn write_line(&mut self, counts: &[u32], samples: &[Sample]) -> Result<()> {
        let chunk = self.encode_line(self.offsets.len(), counts, samples)?;
        self.write_chunk(chunk)
    }

    /// The chunk of scanline `y` (compressed; what [`DeepWriter::write_chunk`] takes): several
    /// lines can be encoded at once, on several threads, and written in order.
    pub fn encode_line(&self, y: usize, counts: &[u32], samples: &[Sample]) -> Result<EncodedLine> {
        let err = |msg: String| Error::Output { path: self.path.clone(), msg };
        let total: u64 = counts.iter().map(|&c| u64::from(c)).sum();
        if counts.len() != self.width || total != samples.len() as u64 || y >= self.height {
            return Err(err(format!(
                "scanline {y}: {} counts for {} samples in a {}×{} image",
                counts.len(),
                samples.len(),
                self.width,
                self.height
            )));
        }
        let mut table = Vec::with_capacity(4 * self.width);
        let mut sum: u64 = 0;
        for &c in counts {
            sum += u64::from(c);
            let cumulative = i32::try_from(sum).map_err(|_| err(format!("scanline {y}: over 2³¹ samples")))?;
            table.extend_from_slice(&cumulative.to_le_bytes());
        }
        // Channel after channel (A, B, G, R, Z, ZBack), each sample's value in turn.
        let colour_bytes = if self.half { 2 } else { 4 };
        let mut data = Vec::with_capacity(samples.len() * (4 * colour_bytes + 8));
        data.resize(colour_bytes * samples.len(), 0); // A = 0 (+0 in half and in float)
        for c in [2, 1, 0] {
            if self.half {
                put(&mut data, samples, |s| half::f16::from_f32(s.rgb[c]).to_le_bytes());
            } else {
                put(&mut data, samples, |s| s.rgb[c].to_le_bytes());
            }
        }
        put(&mut data, samples, |s| s.z.to_le_bytes());
        put(&mut data, samples, |s| s.z_back.to_le_bytes());
        let unpacked = data.len() as u64;
        let (table, data) = (self.compression.pack(table), self.compression.pack(data));
        let mut chunk = Vec::with_capacity(28 + table.len() + data.len());
        chunk.extend_from_slice(&(y as i32).to_le_bytes());
        chunk.extend_from_slice(&(table.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&(data.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&unpacked.to_le_bytes());
        chunk.extend_from_slice(&table);
        chunk.extend_from_slice(&data);
        let (min, max) = counts.iter().fold((u32::MAX, 0), |(lo, hi), &c| (lo.min(c), hi.max(c)));
        Ok(EncodedLine { y, bytes: chunk, samples: total, min, max, pixels: counts.len() as u64 })
    }

    /// Writes the next scanline's chunk ([`DeepWriter::encode_line`]); lines must come in
    /// order from the top.
    pub fn write_chunk(&mut self, line: EncodedLine) -> Result<()> {
        if line.y != self.offsets.len() {
            let msg = format!("scanline {} written where {} comes next", line.y, self.offsets.len());
            return Err(Error::Output { path: self.path.clone(), msg });
        }
        self.file.writer().write_all(&line.bytes).map_err(|e| Error::io(&self.path, e))?;
        self.offsets.push(self.at);
        self.at += line.bytes.len() as u64;
        self.stats.samples += line.samples;
        self.stats.pixels += line.pixels;
        self.stats.min_per_pixel = self.stats.min_per_pixel.min(line.min);
        self.stats.max_per_pixel = self.stats.max_per_pixel.max(line.max);
        Ok(())
    }

    /// Fills in the offset table and `maxSamplesPerPixel` and puts the file in place. Every
    /// scanline must have been written.
    pub fn finish(mut self) -> Result<DeepStats> {
        if self.offsets.len() != self.height {
            let msg = format!("only {} of {} scanlines were written", self.offsets.len(), self.height);
            return Err(Error::Output { path: self.path.clone(), msg });
        }
        let path = self.path.clone();
        let io = |e| Error::io(&path, e);
        let table: Vec<u8> = self.offsets.iter().flat_map(|o| o.to_le_bytes()).collect();
        let max = i32::try_from(self.stats.max_per_pixel).unwrap_or(i32::MAX);
        let w = self.file.writer();
        w.seek(SeekFrom::Start(self.table_at)).map_err(io)?;
        w.write_all(&table).map_err(io)?;
        w.seek(SeekFrom::Start(self.max_at)).map_err(io)?;
        w.write_all(&max.to_le_bytes()).map_err(io)?;
        w.seek(SeekFrom::Start(self.at)).map_err(io)?;
        self.file.commit()?;
        let mut stats = self.stats;
        stats.bytes = self.at;
        if stats.pixels == 0 {
            stats.min_per_pixel = 0;
        }
        Ok(stats)
    }
}

/// Appends the attribute `name` of type `kind` with `value`.
fn attribute(out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]) {
    out.extend_from_slice(name.as_bytes());
    out.push(0);
    out.extend_from_slice(kind.as_bytes());
    out.push(0);
    out.extend_from_slice(&(value.len() as i32).to_le_bytes());
    out.extend_from_slice(value);
}

#[cfg(test)]
mod tests;
