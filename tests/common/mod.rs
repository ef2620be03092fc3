//! Helpers of the end-to-end tests: running the real `sunshaft` binary in a temporary folder
//! with a deadline, checking its exit status and stderr, the files it leaves, and its images.
#![allow(dead_code)] // each test file uses some of them

pub mod slurm;

use std::fmt::Write as _;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The image size every test renders at.
pub const WIDTH: usize = 32;
pub const HEIGHT: usize = 18;

/// `--set` overrides for a tiny image.
pub const TINY: &[&str] = &["--set", "camera.width=32", "--set", "camera.height=18"];

/// `--set` overrides for a small procedural surface (only for scenes with `[surface.waves]`).
pub const SMALL_WAVES: &[&str] = &["--set", "surface.waves.resolution=24", "--set", "surface.waves.size=20"];

/// A small FFT ocean (the default scene's surface, and the example's).
pub const SMALL_OCEAN: &[&str] = &["--set", "surface.ocean.resolution=16", "--set", "surface.ocean.tiles=[1, 1]"];

/// A huge image: rendering it takes minutes, so a run that must fail before rendering gets
/// [`BEFORE_RENDERING`] before it is killed.
pub const HUGE: &[&str] = &["--set", "camera.width=4000", "--set", "camera.height=3000"];
pub const BEFORE_RENDERING: Duration = Duration::from_secs(5);

/// The first bytes of every PNG file.
pub const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// The first bytes of every OpenEXR file.
pub const EXR_MAGIC: &[u8] = &[0x76, 0x2f, 0x31, 0x01];

/// A command running the `sunshaft` binary in `dir`.
pub fn sunshaft(dir: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sunshaft"));
    cmd.current_dir(dir);
    cmd
}

/// What a run printed, with its status.
pub struct Run {
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    pub fn describe(&self) -> String {
        format!("status: {}\n--- stdout ---\n{}\n--- stderr ---\n{}", self.status, self.stdout, self.stderr)
    }

    /// Asserts a successful run (exit code 0, no panic).
    pub fn success(self) -> Self {
        assert!(self.status.success(), "expected success\n{}", self.describe());
        assert!(!self.stderr.contains("panicked"), "{}", self.describe());
        self
    }

    /// Asserts a failed run: exit code 1 (not 0, not clap's 2, not a panic's 101), one
    /// `sunshaft: error:` line on stderr containing each of `parts`.
    pub fn failure(self, parts: &[&str]) -> Self {
        assert_eq!(self.status.code(), Some(1), "expected exit code 1\n{}", self.describe());
        assert!(!self.stderr.contains("panicked"), "{}", self.describe());
        let errors: Vec<&str> = self.stderr.lines().filter(|l| l.starts_with("sunshaft: error:")).collect();
        assert_eq!(errors.len(), 1, "expected one `sunshaft: error:` line\n{}", self.describe());
        for part in parts {
            assert!(errors[0].contains(part), "the error lacks `{part}`\n{}", self.describe());
        }
        self
    }
}

/// How long any run may take before it is killed and the test fails.
pub const DEADLINE: Duration = Duration::from_secs(60);

/// Runs `cmd` with `args` and collects what it printed, killing it after `deadline`.
/// stdout and stderr go to files in a separate temporary folder (never in the folder under
/// test, and no pipe can fill up while we wait).
pub fn run_with_deadline(mut cmd: Command, args: &[&str], deadline: Duration) -> Run {
    let logs = tempdir();
    let (out_path, err_path) = (logs.path().join("stdout"), logs.path().join("stderr"));
    let start = Instant::now();
    let mut child = cmd
        .args(args)
        .stdin(Stdio::null())
        .stdout(File::create(&out_path).unwrap())
        .stderr(File::create(&err_path).unwrap())
        .spawn()
        .expect("the sunshaft binary runs");
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > deadline {
            child.kill().unwrap();
            child.wait().unwrap();
            let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
            panic!("`sunshaft {}` still ran after {deadline:?}; killed it\nstderr: {stderr}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = String::from_utf8_lossy(&std::fs::read(&out_path).unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_path).unwrap()).into_owned();
    Run { status, stdout, stderr }
}

/// Sends `signal` (as `kill` names it, e.g. `-INT`) to `child` and waits for it to end,
/// failing the test (and killing it) if it still runs after 10 s.
pub fn signal_and_wait(child: &mut std::process::Child, signal: &str) -> ExitStatus {
    let sent = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > Duration::from_secs(10) {
            child.kill().unwrap();
            panic!("sunshaft went on after {signal}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub fn run(cmd: Command, args: &[&str]) -> Run {
    run_with_deadline(cmd, args, DEADLINE)
}

/// Runs `sunshaft ARGS...` in `dir`.
pub fn sunshaft_in(dir: &Path, args: &[&str]) -> Run {
    run(sunshaft(dir), args)
}

/// `parts...` concatenated into one argument list.
pub fn args<'a>(parts: &[&[&'a str]]) -> Vec<&'a str> {
    parts.iter().flat_map(|p| p.iter().copied()).collect()
}

/// The names in `dir`, sorted (hidden files included: leftover temporaries start with `.`).
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Asserts that `dir` holds exactly the files `expected` (in any order).
pub fn assert_files(dir: &Path, expected: &[&str]) {
    let mut expected: Vec<String> = expected.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(names_in(dir), expected, "the files in {}", dir.display());
}

pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}

/// A decoded EXR: size and RGBA pixels, row-major.
pub struct Exr {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 4]>,
}

pub fn read_exr(path: &Path) -> Exr {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |size, _| Exr { width: size.width(), height: size.height(), pixels: vec![[f32::NAN; 4]; size.area()] },
        |image: &mut Exr, pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let w = image.width;
            image.pixels[pos.y() * w + pos.x()] = [r, g, b, a];
        },
    )
    .unwrap_or_else(|e| panic!("{} does not read back as an RGBA EXR: {e}", path.display()));
    image.layer_data.channel_data.pixels
}

/// Checks an EXR render: `width`×`height`, linear RGB finite and ≥ 0, A = 0 (additive light),
/// and some light in it.
pub fn check_exr(path: &Path, width: usize, height: usize) -> Exr {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(EXR_MAGIC), "{} is not an OpenEXR file", path.display());
    let image = read_exr(path);
    assert_eq!((image.width, image.height), (width, height), "{}", path.display());
    assert_eq!(image.pixels.len(), width * height);
    for (i, p) in image.pixels.iter().enumerate() {
        assert!(p.iter().all(|c| c.is_finite()), "pixel {i} is not finite: {p:?}");
        assert!(p[..3].iter().all(|&c| c >= 0.0), "pixel {i} is negative: {p:?}");
        assert_eq!(p[3], 0.0, "pixel {i}: alpha must be 0 (additive light): {p:?}");
    }
    let max = image.pixels.iter().flat_map(|p| p[..3].iter().copied()).fold(0.0f32, f32::max);
    assert!(max > 0.0, "{} is black: no god rays", path.display());
    image
}

/// Checks a PNG file: the signature and the size in its IHDR chunk.
pub fn check_png(path: &Path, width: usize, height: usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(PNG_SIGNATURE), "{} is not a PNG file", path.display());
    assert!(bytes.len() > 33, "{} is too short", path.display());
    assert_eq!(&bytes[12..16], b"IHDR", "{}", path.display());
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap()) as usize;
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap()) as usize;
    assert_eq!((w, h), (width, height), "{}", path.display());
}

/// The lines of an OBJ surface: an `n`×`n`-cell wavy grid over x, z ∈ [−6, 6] at y ≈ 0
/// (y = 0.05·sin x·cos z), with `v` and `vn` per grid point and 2n² faces `f a//a b//b c//c`.
pub fn grid_obj_lines(n: usize) -> Vec<String> {
    let mut lines = vec!["# a wavy test sea".to_string(), "o sea".to_string()];
    for j in 0..=n {
        for i in 0..=n {
            let x = -6.0 + 12.0 * i as f64 / n as f64;
            let z = -6.0 + 12.0 * j as f64 / n as f64;
            let y = 0.05 * x.sin() * z.cos();
            // The normal of y = f(x, z) is (−∂f/∂x, 1, −∂f/∂z).
            let (nx, nz) = (-0.05 * x.cos() * z.cos(), 0.05 * x.sin() * z.sin());
            lines.push(format!("v {x:.6} {y:.6} {z:.6}"));
            lines.push(format!("vn {nx:.6} 1 {nz:.6}"));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            lines.push(format!("f {a}//{a} {c}//{c} {b}//{b}"));
            lines.push(format!("f {b}//{b} {c}//{c} {d}//{d}"));
        }
    }
    lines
}

/// `obj` with every vertex position multiplied by `factor` (the same mesh in other units).
pub fn scaled_obj(obj: &str, factor: f64) -> String {
    obj.lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(v) => {
                let c: Vec<f64> = v.split(' ').map(|x| x.parse::<f64>().unwrap() * factor).collect();
                format!("v {} {} {}\n", c[0], c[1], c[2])
            }
            None => format!("{l}\n"),
        })
        .collect()
}

/// The grid OBJ's text (12×12 cells), each line ended by `\n`.
pub fn grid_obj() -> String {
    join_lines(&grid_obj_lines(12))
}

pub fn join_lines(lines: &[String]) -> String {
    lines.iter().fold(String::new(), |mut s, l| {
        writeln!(s, "{l}").unwrap();
        s
    })
}

/// A scene over the OBJ `obj` (a path as written in the file), the camera 3 m down looking
/// forward and up into the shafts, at the tiny size.
pub fn obj_scene(obj: &str) -> String {
    format!(
        "# a test scene\n\
         [camera]\n\
         position = [0, -3, 0]\n\
         look_at = [0, -1, -5]\n\
         width = {WIDTH}\n\
         height = {HEIGHT}\n\
         \n\
         [surface]\n\
         obj = \"{obj}\"\n"
    )
}

/// A scene over small procedural waves at the tiny size, with `camera` lines added to
/// `[camera]`.
pub fn waves_scene(camera: &str) -> String {
    format!(
        "[camera]\nwidth = {WIDTH}\nheight = {HEIGHT}\n{camera}\n\n\
         [surface.waves]\nresolution = 24\nsize = 20\n"
    )
}

/// Writes `scene.toml` (and `sea.obj`, if given) into `dir`; returns the scene's path.
pub fn write_scene(dir: &Path, scene: &str, obj: Option<&str>) -> PathBuf {
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    if let Some(obj) = obj {
        std::fs::write(dir.join("sea.obj"), obj).unwrap();
    }
    path
}

/// Whether `program args...` runs; if not, fails under CI and says SKIPPED otherwise.
pub fn have(program: &str, args: &[&str], what: &str) -> bool {
    let ok = std::process::Command::new(program).args(args).output().is_ok_and(|o| o.status.success());
    if !ok {
        assert!(std::env::var_os("CI").is_none(), "{what} is missing, and CI must have it (.ci/run installs it)");
        eprintln!("SKIPPED: {what} is not installed here; this part of the test did not run");
    }
    ok
}

/// The farm tests' shot: 3 frames at 32×40 (three 16-row bands), the camera moving, a PNG
/// preview beside each frame.
pub const BANDED_SHOT: &str = "[shot]\nframes = \"1-3\"\nasset = \"shafts\"\nversion = 1\npreview = true\n\
    [camera]\nwidth = 32\nheight = 40\nlook_at = [0, -1, -5]\n\
    [[camera.keys]]\nframe = 1\nposition = [0, -3, 0]\n\
    [[camera.keys]]\nframe = 3\nposition = [1, -2.5, -1]\n\
    [surface.waves]\nresolution = 24\nsize = 20\n";

/// Frame `frame` of [`BANDED_SHOT`] in `dir`.
pub fn banded_frame(dir: &Path, frame: i64) -> PathBuf {
    dir.join(format!("renders/shafts/v001/shafts_v001.{frame:04}.exr"))
}

/// Frames 1.. of [`BANDED_SHOT`] in `dir` are `want`, bit for bit, each with its preview.
pub fn assert_banded_frames(dir: &Path, want: &[Exr], what: &str) {
    for (i, w) in want.iter().enumerate() {
        let got = check_exr(&banded_frame(dir, i as i64 + 1), 32, 40);
        let same = got.pixels.iter().zip(&w.pixels).all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
        assert!(same, "{what}: frame {} differs from the local render", i + 1);
        check_png(&banded_frame(dir, i as i64 + 1).with_extension("png"), 32, 40);
    }
}
