//! End-to-end tests of `sunshaft ocean` (OBJ sequences of the FFT ocean).

use std::path::Path;
use std::process::{Command, Output};

fn sunshaft(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sunshaft")).args(args).current_dir(dir).output().expect("the binary runs")
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

const SMALL: &[&str] = &["--set", "surface.ocean.resolution=16", "--set", "surface.ocean.tiles=[1, 1]", "-q"];

#[test]
fn writes_a_padded_sequence_atomically_and_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["ocean", "--frames", "1-3", "--fps", "24", "-o", "sea.####.obj"];
    args.extend_from_slice(SMALL);
    let out = sunshaft(dir.path(), &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(files(dir.path()), ["sea.0001.obj", "sea.0002.obj", "sea.0003.obj"]);
    let one = std::fs::read_to_string(dir.path().join("sea.0001.obj")).unwrap();
    assert_eq!(one.lines().filter(|l| l.starts_with("v ")).count(), 17 * 17);
    assert_eq!(one.lines().filter(|l| l.starts_with("vn ")).count(), 17 * 17);
    assert_eq!(one.lines().filter(|l| l.starts_with("f ")).count(), 2 * 16 * 16);
    assert!(one.lines().filter(|l| l.starts_with("f ")).all(|l| l.contains("//")), "faces are f v//vn");
    // Frames differ (the waves move); the same command writes the same bytes again.
    let two = std::fs::read(dir.path().join("sea.0002.obj")).unwrap();
    assert_ne!(one.as_bytes(), two.as_slice());
    let again = tempfile::tempdir().unwrap();
    assert!(sunshaft(again.path(), &args).status.success());
    for f in files(dir.path()) {
        assert_eq!(std::fs::read(dir.path().join(&f)).unwrap(), std::fs::read(again.path().join(&f)).unwrap(), "{f}");
    }
}

#[test]
fn loop_repeats_exactly() {
    // --loop 2 at 4 fps: frame 8 (t = 2 s) equals frame 0.
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["ocean", "--frames", "0-8", "--fps", "4", "--loop", "2", "-o", "l.#.obj"];
    args.extend_from_slice(SMALL);
    let out = sunshaft(dir.path(), &args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    let nums = |s: &str| -> Vec<f64> {
        s.lines()
            .filter(|l| l.starts_with("v "))
            .flat_map(|l| l[2..].split_whitespace().map(|x| x.parse().unwrap()).collect::<Vec<f64>>())
            .collect()
    };
    let (a, b, mid) = (nums(&read("l.0.obj")), nums(&read("l.8.obj")), nums(&read("l.4.obj")));
    let diff = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-9, "frame 8 differs from frame 0 by {diff}");
    assert!(a.iter().zip(&mid).any(|(x, y)| (x - y).abs() > 1e-3), "the surface moves within the loop");
}

#[test]
fn the_written_ocean_renders_as_an_obj_surface() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["ocean", "--frames", "5", "-o", "f.###.obj"];
    args.extend_from_slice(SMALL);
    assert!(sunshaft(dir.path(), &args).status.success());
    let out = sunshaft(
        dir.path(),
        &[
            "render",
            "-q",
            "--set",
            "surface.obj=f.005.obj",
            "--set",
            "camera.width=24",
            "--set",
            "camera.height=14",
            "-o",
            "r.exr",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("r.exr").exists());
}

#[test]
fn bad_input_names_the_problem_and_writes_nothing() {
    let cases: &[(&[&str], &str)] = &[
        (&["-o", "sea.obj"], "no frame number"),
        (&["-o", "sea.{fram}.obj"], "unknown field `{fram}`"),
        (&["--frames", "9-2"], "before the first"),
        (&["--frames", "x"], "`x` is not a frame"),
        (&["--fps", "0"], "--fps"),
        (&["--set", "surface.ocean.resolution=100"], "surface.ocean.resolution"),
        (&["--set", "surface.ocean.wind_speed=-3"], "surface.ocean.wind_speed"),
        (&["--set", "surface.ocean.size=0"], "surface.ocean.size"),
        (&["--set", "surface.obj=x.obj"], "not an ocean"),
        (&["-o", "missing-dir/s.#.obj"], "missing-dir"),
    ];
    for (extra, words) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec!["ocean", "-q"];
        args.extend_from_slice(extra);
        let out = sunshaft(dir.path(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(words), "{extra:?}: {err}");
        assert!(files(dir.path()).is_empty(), "{extra:?} left {:?}", files(dir.path()));
    }
}

#[test]
fn folding_is_reported_with_its_fraction() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["ocean", "-q", "--frames", "1", "-o", "c.#.obj", "--set", "surface.ocean.choppiness=8"];
    let mut args = args.to_vec();
    args.extend_from_slice(&["--set", "surface.ocean.resolution=64", "--set", "surface.ocean.tiles=[1, 1]"]);
    let out = sunshaft(dir.path(), &args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("warning") && l.contains("folds the surface over"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains('%'), "{line}");
    // No choppiness, no folding, no warning.
    let mut calm = vec!["ocean", "--frames", "1", "-o", "d.#.obj", "--set", "surface.ocean.choppiness=0"];
    calm.extend_from_slice(SMALL);
    let out = sunshaft(dir.path(), &calm);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
}
