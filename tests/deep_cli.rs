//! End-to-end tests of deep output: `sunshaft render --deep` read back by the real OpenEXR
//! library (the PyPI `OpenEXR` package, and Debian's `exrheader`), sample by sample against
//! the renderer's own reader, flattening to the flat EXR, and in shots.
//!
//! `.ci/run` installs both tools. Where one is missing outside CI, the test says so loudly
//! (`SKIPPED: ...` on stderr) and checks only what it can; under CI (`CI` set) a missing
//! tool fails the test.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;
use sunshaft::output::deep::read_deep;

/// Reads `path` with the OpenEXR Python package: per pixel (row-major) a line
/// `count r g b z zback r g b z zback ...`, values as Python's repr of the float.
const READ_DEEP_PY: &str = r#"
import sys, OpenEXR
f = OpenEXR.File(sys.argv[1])
part = f.parts[0]
h = part.header
assert h["type"] == OpenEXR.deepscanline, h["type"]
names = sorted(part.channels.keys())
assert names == ["RGBA", "Z", "ZBack"], names
rgba, z, zb = (part.channels[k].pixels for k in ("RGBA", "Z", "ZBack"))
out = []
for y in range(rgba.shape[0]):
    for x in range(rgba.shape[1]):
        p = rgba[y, x]
        if p is None:
            out.append("0")
            continue
        vals = [str(len(p))]
        for k in range(len(p)):
            assert float(p[k][3]) == 0.0, "alpha must be 0"
            vals += [repr(float(p[k][0])), repr(float(p[k][1])), repr(float(p[k][2])), repr(float(z[y, x][k])), repr(float(zb[y, x][k]))]
        out.append(" ".join(vals))
print("\n".join(out))
"#;

/// Checks `deep` with the real library against our reader; returns the pixel count checked.
fn check_with_openexr(deep: &Path) -> usize {
    let ours = read_deep(deep).unwrap();
    if have("exrheader", &[deep.to_str().unwrap()], "Debian's exrheader (package openexr)") {
        let out = Command::new("exrheader").arg(deep).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("deepscanline") && text.contains("ZBack"), "{text}");
    }
    if !have("python3", &["-c", "import OpenEXR"], "the OpenEXR Python package (pip install OpenEXR)") {
        return 0;
    }
    let out = Command::new("python3").args(["-c", READ_DEEP_PY, deep.to_str().unwrap()]).output().unwrap();
    assert!(
        out.status.success(),
        "the OpenEXR library cannot read {}: {}",
        deep.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), ours.width * ours.height);
    for (k, line) in lines.iter().enumerate() {
        let v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        let samples = ours.pixel(k % ours.width, k / ours.width);
        assert_eq!(v[0] as usize, samples.len(), "pixel {k}: the library's sample count");
        for (s, got) in samples.iter().zip(v[1..].chunks(5)) {
            let want = [s.rgb[0], s.rgb[1], s.rgb[2], s.z, s.z_back].map(f64::from);
            assert_eq!(got, want, "pixel {k}");
        }
    }
    lines.len()
}

#[test]
fn deep_output_reads_back_in_openexr_and_flattens() {
    let dir = tempdir();
    for (max, precision, compression) in [(8, "half", "zips"), (0, "float", "rle"), (1, "half", "none")] {
        let set = [
            "--set".to_string(),
            format!("deep.max_samples={max}"),
            "--set".into(),
            format!("deep.precision={precision}"),
            "--set".into(),
            format!("deep.compression={compression}"),
        ];
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let run = sunshaft_in(
            dir.path(),
            &args(&[&["render", "-o", "flat.exr", "--deep", "deep.exr", "--no-png"], TINY, SMALL_OCEAN, &set]),
        );
        let run = run.success();
        assert!(
            run.stderr.contains("deep deep.exr:") && run.stderr.contains("samples, per pixel"),
            "{}",
            run.describe()
        );
        check_with_openexr(&dir.path().join("deep.exr"));
        let deep = read_deep(&dir.path().join("deep.exr")).unwrap();
        let flat = check_exr(&dir.path().join("flat.exr"), WIDTH, HEIGHT);
        let peak = flat.pixels.iter().flat_map(|p| p[..3].iter().copied()).fold(0.0f32, f32::max);
        // Half colour: each sample to half's rounding (2⁻¹¹ relative).
        let tolerance = if precision == "half" { 1e-3 } else { 1e-6 };
        for (k, want) in flat.pixels.iter().enumerate() {
            let samples = deep.pixel(k % WIDTH, k / WIDTH);
            assert!(max == 0 || samples.len() <= max);
            let sum = sunshaft::deep::flatten(samples);
            for c in 0..3 {
                assert!(
                    (sum[c] - f64::from(want[c])).abs() <= tolerance * f64::from(peak),
                    "pixel {k}: {sum:?} vs {want:?}"
                );
            }
        }
        assert_files(dir.path(), &["deep.exr", "flat.exr"]);
    }
    // "zip" is refused: the OpenEXR library reads no ZIP deep image.
    let run = sunshaft_in(
        dir.path(),
        &args(&[&["render", "-o", "x.exr", "--deep", "y.exr", "--set", "deep.compression=zip"], TINY]),
    );
    run.failure(&["deep.compression", "zips"]);
}

#[test]
fn a_shot_writes_a_deep_image_per_frame_and_resumes_it() {
    let dir = tempdir();
    let scene = "[shot]\nframes = \"1-2\"\noutput = \"out/f.{frame:04}.exr\"\ndeep_output = \"out/f_deep.{frame:04}.exr\"\n\
                 [camera]\nwidth = 32\nheight = 18\n[surface.ocean]\nresolution = 16\n[deep]\nmax_samples = 4\n";
    write_scene(dir.path(), scene, None);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert!(run.stdout.contains("frame 2: deep out/f_deep.0002.exr"), "{}", run.describe());
    assert_files(&dir.path().join("out"), &["f.0001.exr", "f.0002.exr", "f_deep.0001.exr", "f_deep.0002.exr"]);
    let deep = read_deep(&dir.path().join("out/f_deep.0002.exr")).unwrap();
    assert!(deep.samples.iter().all(|s| s.z <= s.z_back) && deep.max_samples_per_pixel <= 4);
    check_with_openexr(&dir.path().join("out/f_deep.0001.exr"));
    // A lost deep image is rendered again; the rest is skipped.
    std::fs::remove_file(dir.path().join("out/f_deep.0001.exr")).unwrap();
    let again = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert!(
        again.stdout.contains("frame 1: rendered") && again.stdout.contains("frame 2: skipped"),
        "{}",
        again.describe()
    );
}
