use super::*;

/// A 5×3 image with 0 to 4 samples a pixel and varied values.
fn lines() -> Vec<(Vec<u32>, Vec<Sample>)> {
    (0..3)
        .map(|y| {
            let counts: Vec<u32> = (0..5).map(|x| ((x + 2 * y) % 5) as u32).collect();
            let mut samples = Vec::new();
            for (x, &n) in counts.iter().enumerate() {
                for k in 0..n {
                    let z = (x * 10 + k as usize) as f32 * 0.25;
                    samples.push(Sample {
                        z,
                        z_back: z + 0.125,
                        rgb: [k as f32 + 0.5, y as f32 * 1e-3, 1.0e4 + x as f32],
                    });
                }
            }
            (counts, samples)
        })
        .collect()
}

fn write(path: &Path, half: bool, compression: Compression) -> DeepStats {
    let mut w = DeepWriter::create(path, 5, 3, half, compression).unwrap();
    for (counts, samples) in lines() {
        w.write_line(&counts, &samples).unwrap();
    }
    w.finish().unwrap()
}

#[test]
fn round_trip_every_compression_and_precision() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [Compression::None, Compression::Rle, Compression::Zips] {
        for half in [false, true] {
            let path = dir.path().join(format!("d-{compression:?}-{half}.exr"));
            let stats = write(&path, half, compression);
            assert_eq!(stats.bytes, std::fs::metadata(&path).unwrap().len());
            assert_eq!((stats.min_per_pixel, stats.max_per_pixel, stats.pixels), (0, 4, 15));
            let image = read_deep(&path).unwrap();
            assert_eq!((image.width, image.height, image.half, image.compression), (5, 3, half, compression));
            assert_eq!(image.max_samples_per_pixel, 4);
            assert_eq!(image.samples.len() as u64, stats.samples);
            let round = |v: f32| if half { half::f16::from_f32(v).to_f32() } else { v };
            for (y, (counts, samples)) in lines().into_iter().enumerate() {
                let mut at = 0;
                for (x, &n) in counts.iter().enumerate() {
                    let got = image.pixel(x, y);
                    assert_eq!(got.len(), n as usize);
                    for (g, w) in got.iter().zip(&samples[at..at + n as usize]) {
                        assert_eq!((g.z, g.z_back), (w.z, w.z_back), "depths are always float");
                        assert_eq!(g.rgb, w.rgb.map(round));
                    }
                    at += n as usize;
                }
            }
        }
    }
}

#[test]
fn an_unfinished_writer_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("deep.exr");
    let mut w = DeepWriter::create(&path, 5, 3, true, Compression::Zips).unwrap();
    let (counts, samples) = &lines()[0];
    w.write_line(counts, samples).unwrap();
    assert!(w.write_line(&counts[..3], samples).is_err(), "a line of the wrong width");
    drop(w);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    let mut w = DeepWriter::create(&path, 5, 3, true, Compression::Zips).unwrap();
    w.write_line(counts, samples).unwrap();
    assert!(w.finish().unwrap_err().to_string().contains("only 1 of 3 scanlines"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn truncated_and_corrupt_files_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("deep.exr");
    write(&path, true, Compression::Zips);
    let bytes = std::fs::read(&path).unwrap();
    let bad = dir.path().join("bad.exr");
    // Cut anywhere: never a panic, always an error naming the file.
    for cut in (0..bytes.len()).step_by(7) {
        std::fs::write(&bad, &bytes[..cut]).unwrap();
        let e = read_deep(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.exr") && e.contains("deep OpenEXR"), "cut at {cut}: {e}");
    }
    // The offset table: its first entry pointing past the end, then into the header.
    let table = bytes.windows(8).position(|w| w == b"version\0").unwrap() + 8 + 4 + 4 + 4 + 1;
    for offset in [bytes.len() as u64 + 10, 8] {
        let mut b = bytes.clone();
        b[table..table + 8].copy_from_slice(&offset.to_le_bytes());
        std::fs::write(&bad, &b).unwrap();
        let e = read_deep(&bad).unwrap_err().to_string();
        assert!(e.contains("scanline 0"), "{e}");
    }
    // A flipped byte in the compressed data of the last chunk.
    let mut b = bytes.clone();
    let last = b.len() - 3;
    b[last] ^= 0x55;
    std::fs::write(&bad, &b).unwrap();
    assert!(read_deep(&bad).is_err());
    // A flat EXR is not a deep one.
    let flat = dir.path().join("flat.exr");
    crate::output::exr::write_exr(&flat, &crate::output::Image::new(2, 2)).unwrap();
    assert!(read_deep(&flat).unwrap_err().to_string().contains("not a single-part deep file"));
}

#[test]
fn a_black_image_reads_back() {
    // No sample anywhere: each line's table compresses to a few bytes, far fewer than one
    // byte for eight pixels.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("black.exr");
    let mut w = DeepWriter::create(&path, 2000, 50, true, Compression::Zips).unwrap();
    for _ in 0..50 {
        w.write_line(&[0; 2000], &[]).unwrap();
    }
    let stats = w.finish().unwrap();
    assert!(stats.bytes < 2000 * 50 / 8, "{} bytes", stats.bytes);
    let image = read_deep(&path).unwrap();
    assert_eq!((image.width, image.height, image.samples.len()), (2000, 50, 0));
}
