//! One frame in horizontal bands (`sunshaft render --tile i/n`) and their merge
//! (`sunshaft merge`).
//!
//! A band is an ordinary OpenEXR file as OpenEXR means a crop: its data window is the band's
//! rows, its display window the whole frame (Nuke shows it in place). Two attributes of its
//! own say which band of which frame it is: `sunshaftBand` ("3/8") and `sunshaftFrame`
//! ("42"). The merge checks that every band of 1..n is there once, all of the same frame and
//! frame size, and that together they cover the frame exactly; it writes nothing otherwise.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use exr::math::Vec2;
use exr::meta::attribute::{AttributeValue, IntegerBounds, Text};
use exr::prelude::{
    Blocks, Compression, Encoding, Image as ExrImage, ImageAttributes, Layer, LayerAttributes, LineOrder, ReadChannels,
    ReadLayers, SpecificChannels, WritableImage,
};

use super::Image;
use super::atomic::write_atomic;
use crate::{Error, Result};

/// Which band of which frame a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Band {
    /// The frame number (`sunshaftFrame`).
    pub frame: i64,
    /// 1-based, of `count`.
    pub index: usize,
    /// How many bands the frame is cut into.
    pub count: usize,
    /// The band's first row in the frame.
    pub top: usize,
    /// The whole frame's width, in pixels (the band's too).
    pub frame_width: usize,
    /// The whole frame's height, in pixels.
    pub frame_height: usize,
}

const BAND_ATTRIBUTE: &str = "sunshaftBand";
const FRAME_ATTRIBUTE: &str = "sunshaftFrame";

/// Writes the pixels of `band` (an image as wide as the frame) as a band file, atomically;
/// float RGBA, A = 0, PIZ, like the whole frame's EXR.
pub fn write_band(path: &Path, image: &Image, band: &Band) -> Result<()> {
    let err = |msg: String| Error::Output { path: path.to_path_buf(), msg };
    if image.width != band.frame_width || band.top + image.height > band.frame_height || image.height == 0 {
        return Err(err(format!("a {}×{} band does not fit its frame at row {}", image.width, image.height, band.top)));
    }
    let pixels = &image.pixels;
    let width = image.width;
    let channels = SpecificChannels::rgba(|pos: Vec2<usize>| {
        let [r, g, b] = pixels.get(pos.y() * width + pos.x()).copied().unwrap_or([0.0; 3]);
        (r, g, b, 0.0_f32)
    });
    let mut attributes = LayerAttributes { layer_position: Vec2(0, band.top as i32), ..LayerAttributes::default() };
    let text = |s: String| AttributeValue::Text(Text::new_or_panic(s));
    attributes.other.insert(Text::new_or_panic(BAND_ATTRIBUTE), text(format!("{}/{}", band.index, band.count)));
    attributes.other.insert(Text::new_or_panic(FRAME_ATTRIBUTE), text(band.frame.to_string()));
    let encoding =
        Encoding { compression: Compression::PIZ, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
    let layer = Layer::new((image.width, image.height), attributes, encoding, channels);
    let display = IntegerBounds::from_dimensions((band.frame_width, band.frame_height));
    let exr_image = ExrImage::new(ImageAttributes::new(display), layer);
    write_atomic(path, |w| exr_image.write().to_buffered(w).map_err(|e| err(format!("OpenEXR: {e}"))))
}

/// Reads a band file: its pixels and which band it is. A file that is not a band of sunshaft
/// (no band attributes, or inconsistent ones) is an error naming it.
pub fn read_band(path: &Path) -> Result<(Image, Band)> {
    let err = |msg: String| Error::Output { path: path.to_path_buf(), msg };
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let read = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _| Image {
                width: size.width(),
                height: size.height(),
                pixels: vec![[0.0; 3]; size.area()],
            },
            |image: &mut Image, pos: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = pos.y() * image.width + pos.x();
                if let Some(p) = image.pixels.get_mut(i) {
                    *p = [r, g, b];
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(BufReader::new(file))
        .map_err(|e| match e {
            exr::error::Error::Io(e) => Error::io(path, e),
            other => err(format!("OpenEXR: {other}")),
        })?;
    let layer = &read.layer_data;
    let text = |name: &str| match layer.attributes.other.get(&Text::new_or_panic(name)) {
        Some(AttributeValue::Text(t)) => Some(t.to_string()),
        _ => None,
    };
    let not_a_band = || err("not a band of a frame (no sunshaftBand/sunshaftFrame attributes)".into());
    let (band_text, frame_text) =
        (text(BAND_ATTRIBUTE).ok_or_else(not_a_band)?, text(FRAME_ATTRIBUTE).ok_or_else(not_a_band)?);
    let (index, count) = band_text
        .split_once('/')
        .and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)))
        .filter(|&(i, n)| i >= 1 && i <= n)
        .ok_or_else(|| err(format!("bad {BAND_ATTRIBUTE} `{band_text}`")))?;
    let frame = frame_text.parse::<i64>().map_err(|_| err(format!("bad {FRAME_ATTRIBUTE} `{frame_text}`")))?;
    let display = read.attributes.display_window;
    let position = layer.attributes.layer_position;
    if display.position != Vec2(0, 0) || position.x() != 0 || position.y() < 0 {
        return Err(err(format!(
            "its windows are not those of a band (display at {:?}, data at {:?})",
            display.position, position
        )));
    }
    let image = layer.channel_data.pixels.clone();
    let band = Band {
        frame,
        index,
        count,
        top: position.y() as usize,
        frame_width: display.size.width(),
        frame_height: display.size.height(),
    };
    if image.width != band.frame_width || band.top + image.height > band.frame_height {
        return Err(err(format!(
            "its {}×{} pixels at row {} leave its {}×{} frame",
            image.width, image.height, band.top, band.frame_width, band.frame_height
        )));
    }
    Ok((image, band))
}

/// Assembles the frame from its band files (in any order): every band 1..n of one frame,
/// each once, all of one frame size, together covering every row once. The error names the
/// missing band or the file that does not fit.
pub fn merge(paths: &[PathBuf]) -> Result<(Image, Band)> {
    let first = paths.first().ok_or_else(|| Error::Invalid("merge: no band files".into()))?;
    let mut bands: HashMap<usize, (PathBuf, Image, Band)> = HashMap::new();
    let mut reference: Option<(PathBuf, Band)> = None;
    for path in paths {
        let (image, band) = read_band(path)?;
        if let Some((ref_path, r)) = &reference {
            let same = (band.frame, band.count, band.frame_width, band.frame_height)
                == (r.frame, r.count, r.frame_width, r.frame_height);
            if !same {
                return Err(Error::Output {
                    path: path.clone(),
                    msg: format!(
                        "band {}/{} of frame {} ({}×{}) does not belong with {} (band {}/{} of frame {}, {}×{})",
                        band.index,
                        band.count,
                        band.frame,
                        band.frame_width,
                        band.frame_height,
                        ref_path.display(),
                        r.index,
                        r.count,
                        r.frame,
                        r.frame_width,
                        r.frame_height
                    ),
                });
            }
        } else {
            reference = Some((path.clone(), band));
        }
        if let Some((other, ..)) = bands.get(&band.index) {
            return Err(Error::Output {
                path: path.clone(),
                msg: format!("band {}/{} is also in {}", band.index, band.count, other.display()),
            });
        }
        bands.insert(band.index, (path.clone(), image, band));
    }
    let (_, r) = reference.expect("at least one band was read");
    if let Some(missing) = (1..=r.count).find(|i| !bands.contains_key(i)) {
        return Err(Error::Output {
            path: first.clone(),
            msg: format!(
                "band {missing}/{} of frame {} is missing (found {} of {})",
                r.count,
                r.frame,
                bands.len(),
                r.count
            ),
        });
    }
    let mut frame = Image::new(r.frame_width, r.frame_height);
    let mut next_row = 0;
    for index in 1..=r.count {
        let (path, image, band) = &bands[&index];
        if band.top != next_row {
            return Err(Error::Output {
                path: path.clone(),
                msg: format!(
                    "band {index}/{} starts at row {}, but the bands before it end at row {next_row}",
                    r.count, band.top
                ),
            });
        }
        frame.pixels[band.top * r.frame_width..(band.top + image.height) * r.frame_width]
            .copy_from_slice(&image.pixels);
        next_row += image.height;
    }
    if next_row != r.frame_height {
        return Err(Error::Output {
            path: first.clone(),
            msg: format!("the bands cover rows 0..{next_row} of {}", r.frame_height),
        });
    }
    Ok((frame, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient(w: usize, h: usize) -> Image {
        Image { width: w, height: h, pixels: (0..w * h).map(|i| [i as f32, 0.5, -(i as f32)]).collect() }
    }

    fn crop(image: &Image, rows: std::ops::Range<usize>) -> Image {
        let w = image.width;
        Image { width: w, height: rows.len(), pixels: image.pixels[rows.start * w..rows.end * w].to_vec() }
    }

    #[test]
    fn bands_round_trip_and_merge_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let whole = gradient(7, 10);
        let rows = [0..4, 4..8, 8..10];
        let mut paths = Vec::new();
        for (k, r) in rows.iter().enumerate() {
            let band = Band { frame: 42, index: k + 1, count: 3, top: r.start, frame_width: 7, frame_height: 10 };
            let path = dir.path().join(format!("f.tile{}of3.exr", k + 1));
            write_band(&path, &crop(&whole, r.clone()), &band).unwrap();
            let (back, info) = read_band(&path).unwrap();
            assert_eq!((info, back.height), (band, r.len()));
            paths.push(path);
        }
        paths.reverse();
        let (merged, info) = merge(&paths).unwrap();
        assert_eq!(merged, whole);
        assert_eq!((info.frame, info.count), (42, 3));

        // A missing band, a band given twice, a band of another frame: each refused.
        let e = merge(&paths[..2]).unwrap_err().to_string();
        assert!(e.contains("band 1/3 of frame 42 is missing"), "{e}");
        let e = merge(&[paths[0].clone(), paths[0].clone(), paths[1].clone()]).unwrap_err().to_string();
        assert!(e.contains("is also in"), "{e}");
        let other = dir.path().join("other.exr");
        let band = Band { frame: 43, index: 1, count: 3, top: 0, frame_width: 7, frame_height: 10 };
        write_band(&other, &crop(&whole, 0..4), &band).unwrap();
        let e = merge(&[paths[0].clone(), paths[1].clone(), other]).unwrap_err().to_string();
        assert!(e.contains("does not belong"), "{e}");
        // A whole-frame EXR is no band.
        let plain = dir.path().join("plain.exr");
        super::super::exr::write_exr(&plain, &whole).unwrap();
        assert!(read_band(&plain).unwrap_err().to_string().contains("not a band"));
    }
}
