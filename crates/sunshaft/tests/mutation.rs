//! Mutation tests of every parser: thousands of damaged versions of valid inputs (bits
//! flipped, cut short, lines spliced or repeated, numbers made huge, NaN or negative, tables
//! nested deep) must each give `Ok` or a typed error — never a panic. Deterministic (a fixed
//! LCG), a few seconds in all. The fuzz targets (`fuzz/`) search the same way, longer.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use sunshaft::output::deep::{Compression, DeepWriter, parse_deep};
use sunshaft::scene::file::{EXAMPLE_SCENE, parse_scene};
use sunshaft::shot::chan::{RotationOrder, parse_chan};
use sunshaft::surface::obj::parse_obj;

/// A small deterministic generator.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that break parsers.
const NASTY: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "99999999999999999999",
    "-0",
    "0",
    "-1",
    "4294967297",
    "9223372036854775808",
    "\"\"",
    "[]",
    "{}",
    "[[[[[[[[[[1]]]]]]]]]]",
    "#",
    "\u{feff}",
    "é",
    "\0",
];

/// One damaged version of `input`.
fn mutate(input: &[u8], rng: &mut Lcg) -> Vec<u8> {
    let mut bytes = input.to_vec();
    for _ in 0..1 + rng.below(3) {
        match rng.below(6) {
            0 if !bytes.is_empty() => {
                let i = rng.below(bytes.len());
                bytes[i] ^= 1 << rng.below(8);
            }
            1 => bytes.truncate(rng.below(bytes.len() + 1)),
            2 => {
                // Splice a line of the text somewhere else.
                let lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
                let line = lines[rng.below(lines.len())].to_vec();
                let at = rng.below(bytes.len() + 1);
                bytes.splice(at..at, line.into_iter().chain([b'\n']));
            }
            3 => {
                // Replace a number with a nasty value.
                let starts: Vec<usize> = (0..bytes.len()).filter(|&i| bytes[i].is_ascii_digit()).collect();
                if let Some(&i) = starts.get(rng.below(starts.len())) {
                    let end = (i..bytes.len())
                        .find(|&k| !(bytes[k].is_ascii_digit() || bytes[k] == b'.'))
                        .unwrap_or(bytes.len());
                    bytes.splice(i..end, NASTY[rng.below(NASTY.len())].bytes());
                }
            }
            4 => {
                let at = rng.below(bytes.len() + 1);
                bytes.splice(at..at, NASTY[rng.below(NASTY.len())].bytes());
            }
            _ => {
                // Repeat a stretch many times.
                let (a, n) = (rng.below(bytes.len() + 1), rng.below(40));
                let piece = bytes[a..(a + n).min(bytes.len())].to_vec();
                for _ in 0..rng.below(50) {
                    bytes.splice(a..a, piece.iter().copied());
                }
            }
        }
    }
    bytes
}

/// Runs `parse` on `count` mutations of `seed_text`; a panic fails the test with the input.
fn never_panics(name: &str, seed_text: &str, count: usize, parse: impl Fn(&[u8])) {
    let mut rng = Lcg(0x5eed ^ name.len() as u64);
    for k in 0..count {
        let input = mutate(seed_text.as_bytes(), &mut rng);
        if catch_unwind(AssertUnwindSafe(|| parse(&input))).is_err() {
            panic!("{name}: mutation {k} panicked; input: {:?}", String::from_utf8_lossy(&input));
        }
    }
}

#[test]
fn scene_files_never_panic() {
    let shot = "units = \"cm\"\n[shot]\nframes = \"1-20x2,30\"\noutput = \"r/{asset}/v{version:03}/{frame:04}.exr\"\n\
                [[camera.keys]]\nframe = 1\nposition = [0, -300, 0]\n[[sun.keys]]\nframe = 2\nelevation_deg = 40\n\
                [surface]\nobj = \"sea.####.obj\"\n[deep]\nmax_samples = 4\n";
    for (name, text) in [("example scene", EXAMPLE_SCENE), ("shot scene", shot)] {
        never_panics(name, text, 1500, |b| {
            let text = String::from_utf8_lossy(b);
            let _ = parse_scene(&text, "scene.toml", Path::new("/scenes"), &[]);
        });
    }
    // `--set` overrides.
    never_panics("--set", "camera.width=320", 1500, |b| {
        let _ =
            parse_scene("[surface.waves]\n", "scene.toml", Path::new(""), &[String::from_utf8_lossy(b).into_owned()]);
    });
}

#[test]
fn obj_files_never_panic() {
    let mut obj = String::from("# sea\nv 0 0 0\nv 1 0.1 0\nv 0 -0.1 1\nv 1 0 1\nvn 0 1 0\nvt 0.5 0.5\n");
    obj.push_str("f 1/1/1 2/1/1 3/1/1\nf 2//1 4//1 3//1\nf -1 -2 -3\ng x\ns off\nf 1 2 3 4\n");
    never_panics("obj", &obj, 3000, |b| {
        let _ = parse_obj(&String::from_utf8_lossy(b), Path::new("sea.obj"));
    });
}

#[test]
fn chan_files_never_panic() {
    let chan = "# cam\n1 0 -5 0 10 0 0 45\n2 0.1 -5 0 10 1.5 0 45\n3 0.2 -5.1 0 10 3 0.1\n";
    never_panics("chan", chan, 3000, |b| {
        let _ = parse_chan(&String::from_utf8_lossy(b), Path::new("s.chan"), RotationOrder::ZXY, 0.01);
    });
}

#[test]
fn deep_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [Compression::None, Compression::Rle, Compression::Zips] {
        let path = dir.path().join("d.exr");
        let mut w = DeepWriter::create(&path, 6, 4, true, compression).unwrap();
        for y in 0..4u32 {
            let counts: Vec<u32> = (0..6).map(|x| (x + y) % 3).collect();
            let n = counts.iter().sum::<u32>() as usize;
            let samples: Vec<_> = (0..n)
                .map(|k| sunshaft::deep::Sample { z: k as f32, z_back: k as f32 + 0.5, rgb: [0.5, 0.25, k as f32] })
                .collect();
            w.write_line(&counts, &samples).unwrap();
        }
        w.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let mut rng = Lcg(7);
        for k in 0..1500 {
            let mutated = mutate(&bytes, &mut rng);
            if catch_unwind(AssertUnwindSafe(|| parse_deep(&mutated))).is_err() {
                panic!("deep {compression:?}: mutation {k} panicked");
            }
        }
        assert!(parse_deep(&bytes).is_ok());
    }
}
