//! OpenEXR output: the linear radiance as 32-bit float RGBA, the format for compositing.
//!
//! Alpha is 0 everywhere: the god rays are additive light, not a cover over what lies behind
//! them (docs/model.md §8: deep samples have A = 0, so that flattening the deep image gives the flat one).

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use exr::prelude::{
    Blocks, Compression, Encoding, Image as ExrImage, LineOrder, ReadChannels, ReadLayers, SpecificChannels, Vec2,
    WritableImage,
};

use super::Image;
use super::atomic::write_atomic;
use crate::{Error, Result};

/// Writes `image` as an OpenEXR scanline file with channels R, G, B, A as 32-bit float, linear,
/// A = 0 everywhere (the god rays are additive light; docs/model.md §8: deep samples have
/// A = 0 too, so that flattening the deep image gives the flat one). Lossless PIZ
/// compression (scanlines, 32 per block): smaller and faster to write than ZIP on these
/// images (BENCHMARKS.md); every OpenEXR reader (Nuke, oiiotool, exrheader) reads it. Written with [`write_atomic`], so a failure never
/// leaves a partial file.
pub fn write_exr(path: &Path, image: &Image) -> Result<()> {
    check_size(path, image)?;
    let pixels = &image.pixels;
    let width = image.width;
    let channels = SpecificChannels::rgba(|pos: Vec2<usize>| {
        let [r, g, b] = pixels.get(pos.y() * width + pos.x()).copied().unwrap_or([0.0; 3]);
        (r, g, b, 0.0_f32)
    });
    let encoding =
        Encoding { compression: Compression::PIZ, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
    let exr_image = ExrImage::from_encoded_channels((image.width, image.height), encoding, channels);
    write_atomic(path, |w| exr_image.write().to_buffered(w).map_err(|e| exr_error(path, e)))
}

/// Reads an RGBA float EXR back (any compression; half or float samples are converted to
/// `f32`) into an [`Image`] plus the alpha channel, row-major like the pixels. A missing alpha
/// channel reads as 1. Reads the first layer with R, G and B at its largest resolution level.
/// Used by tests and tools.
pub fn read_exr(path: &Path) -> Result<(Image, Vec<f32>)> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let read = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _| {
                let n = size.width() * size.height();
                (Image { width: size.width(), height: size.height(), pixels: vec![[0.0; 3]; n] }, vec![0.0; n])
            },
            |(image, alpha): &mut (Image, Vec<f32>), pos: Vec2<usize>, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = pos.y() * image.width + pos.x();
                if let (Some(p), Some(q)) = (image.pixels.get_mut(i), alpha.get_mut(i)) {
                    *p = [r, g, b];
                    *q = a;
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(BufReader::new(file))
        .map_err(|e| exr_error(path, e))?;
    Ok(read.layer_data.channel_data.pixels)
}

/// Rejects an image whose pixel count does not match its size, or that is empty.
fn check_size(path: &Path, image: &Image) -> Result<()> {
    let expected = image.width.checked_mul(image.height);
    if expected != Some(image.pixels.len()) {
        return Err(Error::Output {
            path: path.to_path_buf(),
            msg: format!("image of {}x{} pixels holds {} pixels", image.width, image.height, image.pixels.len()),
        });
    }
    if image.width == 0 || image.height == 0 {
        return Err(Error::Output {
            path: path.to_path_buf(),
            msg: format!("cannot write an empty {}x{} image", image.width, image.height),
        });
    }
    Ok(())
}

/// Converts an error of the `exr` crate: I/O failures stay I/O errors, the rest name the format.
fn exr_error(path: &Path, err: exr::error::Error) -> Error {
    match err {
        exr::error::Error::Io(e) => Error::io(path, e),
        other => Error::Output { path: path.to_path_buf(), msg: format!("OpenEXR: {other}") },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small image with varied values: zero, tiny, subnormal, large, negative.
    fn test_image() -> Image {
        let values = [
            0.0,
            1.0e-30,
            f32::MIN_POSITIVE,
            1.0e-40,
            0.5,
            1.0,
            std::f32::consts::PI,
            1.0e6,
            3.4e38,
            -2.0,
            0.1,
            123.456,
        ];
        let (width, height) = (5, 3);
        let pixels = (0..width * height)
            .map(|i| [values[i % values.len()], values[(i * 7 + 1) % values.len()], values[(i * 5 + 3) % values.len()]])
            .collect();
        Image { width, height, pixels }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.exr");
        let image = test_image();
        write_exr(&path, &image).unwrap();
        let (back, alpha) = read_exr(&path).unwrap();
        assert_eq!((back.width, back.height), (image.width, image.height));
        for (a, b) in image.pixels.iter().zip(&back.pixels) {
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        }
        assert_eq!(alpha.len(), image.pixels.len());
        assert!(alpha.iter().all(|&a| a.to_bits() == 0));
        // Only the output itself is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn header_is_float_rgba_piz_scanlines() {
        use exr::meta::attribute::SampleType;
        use exr::meta::{BlockDescription, MetaData};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("meta.exr");
        write_exr(&path, &test_image()).unwrap();
        let meta = MetaData::read_from_file(&path, true).unwrap();
        let header = &meta.headers[0];
        assert_eq!(header.compression, Compression::PIZ);
        assert!(matches!(header.blocks, BlockDescription::ScanLines));
        assert!(!header.deep);
        let mut names: Vec<String> = header.channels.list.iter().map(|c| c.name.to_string()).collect();
        names.sort();
        assert_eq!(names, ["A", "B", "G", "R"]);
        assert!(header.channels.list.iter().all(|c| c.sample_type == SampleType::F32));
    }

    #[test]
    fn pixel_order_is_top_left_row_major() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("order.exr");
        let mut image = Image::new(3, 2);
        for (i, p) in image.pixels.iter_mut().enumerate() {
            *p = [i as f32, 0.0, 0.0];
        }
        write_exr(&path, &image).unwrap();
        let (back, _) = read_exr(&path).unwrap();
        assert_eq!(back.get(2, 0)[0], 2.0);
        assert_eq!(back.get(0, 1)[0], 3.0);
    }

    #[test]
    fn reading_a_non_exr_file_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("not.exr");
        std::fs::write(&path, b"this is not an OpenEXR file at all").unwrap();
        let msg = read_exr(&path).unwrap_err().to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        let missing = dir.path().join("missing.exr");
        let msg = read_exr(&missing).unwrap_err().to_string();
        assert!(msg.contains(&missing.display().to_string()), "{msg}");
    }

    #[test]
    fn inconsistent_image_is_an_error_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.exr");
        let image = Image { width: 4, height: 4, pixels: vec![[0.0; 3]; 3] };
        assert!(matches!(write_exr(&path, &image), Err(Error::Output { .. })));
        assert!(matches!(write_exr(&path, &Image::new(0, 0)), Err(Error::Output { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
