use exr::prelude::*;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let (img, _) = sunshaft::output::exr::read_exr(std::path::Path::new(&path)).unwrap();
    for (name, comp) in [
        ("zip16", Compression::ZIP16),
        ("zip1", Compression::ZIP1),
        ("piz", Compression::PIZ),
        ("rle", Compression::RLE),
        ("none", Compression::Uncompressed),
    ] {
        let px = &img.pixels;
        let w = img.width;
        let ch = SpecificChannels::rgba(|p: Vec2<usize>| {
            let [r, g, b] = px[p.y() * w + p.x()];
            (r, g, b, 0.0f32)
        });
        let enc = Encoding { compression: comp, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };
        let im = Image::from_encoded_channels((img.width, img.height), enc, ch);
        let t = std::time::Instant::now();
        let out = format!("/tmp/s6/t_{name}.exr");
        im.write().to_file(&out).unwrap();
        let sz = std::fs::metadata(&out).unwrap().len();
        println!("{name}: {:.3} s, {:.1} MB", t.elapsed().as_secs_f64(), sz as f64 / 1e6);
    }
}
