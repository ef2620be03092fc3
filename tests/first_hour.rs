//! End-to-end tests of what a new user meets in the first hour: a mesh in the wrong units, a
//! typo in a key, a scene-file ocean, output names, options that do not exist yet, the thesis
//! model's colour, the help texts and Ctrl-C. Each runs the real binary in a temporary folder.

mod common;

use common::*;
use std::fmt::Write as _;
use std::process::Stdio;
use std::time::Duration;

/// An OBJ grid of `n`×`n` cells as a DCC tool exports it in centimetres: 20 m of sea (2000
/// units across) with waves ±58 cm (±58 units).
fn centimetre_obj(n: usize) -> String {
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (-1000.0 + 2000.0 * i as f64 / n as f64, -1000.0 + 2000.0 * j as f64 / n as f64);
            writeln!(s, "v {x} {} {z}", 58.0 * (x / 150.0).sin() * (z / 190.0).cos()).unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            writeln!(s, "f {a} {} {}\nf {} {} {}", a + n + 1, a + 1, a + 1, a + n + 1, a + n + 2).unwrap();
        }
    }
    s
}

/// The warnings a run printed.
fn warnings(run: &Run) -> Vec<&str> {
    run.stderr.lines().filter(|l| l.starts_with("sunshaft: warning:")).collect()
}

/// A mesh in centimetres with the camera 5 m (500 units) down renders black: the run says
/// why before rendering, and the summary gives the surface's extent and heights. With the
/// camera within the light's reach but deep, the image is nearly black and the run says so.
#[test]
fn a_centimetre_mesh_warns_why_the_image_is_black() {
    let dir = tempdir();
    let scene = "[camera]\nposition = [0, -500, 0]\nlook_at = [0, -300, -500]\nwidth = 32\nheight = 18\n\
                 [surface]\nobj = \"sea.obj\"\n";
    let obj = centimetre_obj(40);
    write_scene(dir.path(), scene, Some(&obj));
    let lowest = obj.lines().filter_map(|l| l.strip_prefix("v ")?.split(' ').nth(1)?.parse::<f64>().ok());
    let lowest = lowest.fold(f64::INFINITY, f64::min);
    let depth = |camera_y: f64| format!("{:.1} m", lowest - camera_y);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "out.exr"]).success();
    let w = warnings(&run);
    assert_eq!(w.len(), 1, "{}", run.describe());
    let below = format!("the camera is {} below the surface's lowest point", depth(-500.0));
    for part in ["no light can reach the camera", &below, "centimetres"] {
        assert!(w[0].contains(part), "the warning lacks `{part}`\n{}", run.describe());
    }
    assert!(run.stderr.contains("x -1000.00…1000.00 m, z -1000.00…1000.00 m, heights -5"), "{}", run.describe());
    let image = read_exr(&dir.path().join("out.exr"));
    assert!(image.pixels.iter().all(|p| p[..3] == [0.0; 3]), "the image should be black");
    // `scene --check` says it too, without rendering.
    let check = sunshaft_in(dir.path(), &["scene", "--check", "scene.toml"]).success();
    assert!(warnings(&check).iter().any(|w| w.contains("no light can reach the camera")), "{}", check.describe());

    // 150 units down: inside the light's reach, but every path is 92 m of water.
    let near = ["--set", "camera.position=[0, -150, 0]", "--set", "camera.look_at=[0, -100, -100]"];
    let run = sunshaft_in(dir.path(), &args(&[&["render", "scene.toml", "-o", "out.exr"], &near])).success();
    let w = warnings(&run);
    assert_eq!(w.len(), 1, "{}", run.describe());
    let path = format!("at least {} through the water", depth(-150.0));
    for part in ["the image is nearly black", &path, "centimetres"] {
        assert!(w[0].contains(part), "the warning lacks `{part}`\n{}", run.describe());
    }

    // The same sea in metres (scaled by 0.01) renders with light and without a warning.
    let metres = scaled_obj(&centimetre_obj(40), 0.01);
    std::fs::write(dir.path().join("sea.obj"), metres).unwrap();
    let run =
        sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "out.exr", "--set", "camera.position=[0, -5, 0]"]);
    let run = run.success();
    assert!(warnings(&run).is_empty(), "{}", run.describe());
    check_exr(&dir.path().join("out.exr"), WIDTH, HEIGHT);
}

/// A camera that looks away from the lit water renders black, and the warning says where
/// the light is.
#[test]
fn a_camera_looking_away_is_told_where_the_light_is() {
    let dir = tempdir();
    let away = ["--set", "camera.position=[100, -5, 0]", "--set", "camera.look_at=[200, -5, 0]"];
    let run = sunshaft_in(dir.path(), &args(&[&["render", "-o", "out.exr"], TINY, SMALL_OCEAN, &away])).success();
    let w = warnings(&run);
    assert_eq!(w.len(), 1, "{}", run.describe());
    assert!(w[0].contains("the image is black") && w[0].contains("turn the camera toward it"), "{}", run.describe());
    // No light at all: said as such.
    let dark = ["--set", "sun.irradiance=0"];
    let run = sunshaft_in(dir.path(), &args(&[&["render", "-o", "out.exr"], TINY, SMALL_OCEAN, &dark])).success();
    assert!(warnings(&run).iter().any(|w| w.contains("no light to scatter")), "{}", run.describe());
}

/// `[surface.ocean]` in a scene file is one patch: `resolution = 16` is 2·16² = 512
/// triangles, in `sunshaft render` and in `sunshaft ocean`.
#[test]
fn a_scene_file_ocean_is_one_patch() {
    let dir = tempdir();
    write_scene(dir.path(), "[camera]\nwidth = 32\nheight = 18\n[surface.ocean]\nresolution = 16\n", None);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "out.exr"]).success();
    assert!(run.stderr.contains("surface 512 triangles"), "{}", run.describe());
    sunshaft_in(dir.path(), &["ocean", "--scene", "scene.toml", "-o", "sea.####.obj", "-q"]).success();
    let obj = std::fs::read_to_string(dir.path().join("sea.0001.obj")).unwrap();
    assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 512);
    // The default scene keeps its 2×2 tiles.
    let run =
        sunshaft_in(dir.path(), &args(&[&["render", "-o", "d.exr"], TINY, &["--set", "surface.ocean.resolution=16"]]));
    assert!(run.success().stderr.contains("surface 2048 triangles"));
}

/// An output named without `.exr` (or a preview without `.png`) is refused before rendering.
#[test]
fn outputs_must_be_named_exr_and_png() {
    let dir = tempdir();
    let cases: &[(&[&str], &[&str])] = &[
        (&["-o", "shexr"], &["-o shexr", "must end in .exr", "no extension"]),
        (&["-o", "x.tif"], &["-o x.tif", "must end in .exr", "`.tif`"]),
        (&["-o", "x.exr", "--png", "x.jpg"], &["--png x.jpg", "must end in .png", "`.jpg`"]),
        (&["-o", "x.exr", "--png", "preview"], &["--png preview", "must end in .png"]),
    ];
    for (extra, parts) in cases {
        run_with_deadline(sunshaft(dir.path()), &args(&[&["render"], extra, HUGE]), BEFORE_RENDERING).failure(parts);
        assert_files(dir.path(), &[]);
    }
    // Any case of the extension is fine.
    sunshaft_in(dir.path(), &args(&[&["render", "-o", "a.EXR", "--png", "a.Png"], TINY, SMALL_OCEAN])).success();
    assert_files(dir.path(), &["a.EXR", "a.Png"]);
}

/// `render --frames` is a frame range (once a clap error, "to pass '--frames' as a value"):
/// a bad range or a range into one file name is a clear error, before rendering.
#[test]
fn frames_are_a_range() {
    let dir = tempdir();
    let cases: &[(&[&str], &[&str])] = &[
        (&["--frames", "10-1"], &["--frames 10-1", "before the first"]),
        (&["--frames", "1-3", "-o", "one.exr"], &["-o `one.exr` names one file", "3 frames"]),
        (&["--frames"], &["--frames"]),
    ];
    for (extra, parts) in cases {
        let run = run_with_deadline(sunshaft(dir.path()), &args(&[&["render"], extra, HUGE]), BEFORE_RENDERING);
        if extra.len() == 1 {
            // A missing value is clap's usage error (exit 2), naming the option.
            assert_eq!(run.status.code(), Some(2), "{}", run.describe());
            assert!(run.stderr.contains("--frames"), "{}", run.describe());
        } else {
            run.failure(parts);
        }
        assert_files(dir.path(), &[]);
    }
}

/// The thesis model's orange is explained where the model is chosen: in the example scene,
/// and by a note in the render summary; the physical model has no note.
#[test]
fn the_thesis_models_colour_is_explained() {
    let dir = tempdir();
    let example = sunshaft_in(dir.path(), &["scene", "--example"]).success().stdout;
    let at_model = example.lines().skip_while(|l| !l.contains("radiometric model")).take(6).collect::<Vec<_>>();
    assert!(at_model.join("\n").contains("orange"), "{example}");
    let base = args(&[&["render", "-o", "out.exr"], TINY, SMALL_OCEAN]);
    let run = sunshaft_in(dir.path(), &args(&[&base, &["--set", "water.model=thesis"]])).success();
    let notes: Vec<&str> = run.stderr.lines().filter(|l| l.starts_with("sunshaft: note:")).collect();
    assert_eq!(notes.len(), 1, "{}", run.describe());
    assert!(notes[0].contains("orange") && notes[0].contains("eq. 3.6"), "{}", run.describe());
    let run = sunshaft_in(dir.path(), &base).success();
    assert!(!run.stderr.contains("note:"), "{}", run.describe());
    // The thesis image is orange indeed (red > green > blue on average), the physical one not.
    let mean = |run_args: &[&str]| {
        sunshaft_in(dir.path(), run_args).success();
        let image = read_exr(&dir.path().join("out.exr"));
        let n = image.pixels.len() as f64;
        [0, 1, 2].map(|c| image.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / n)
    };
    let thesis = mean(&args(&[&base, &["--set", "water.model=thesis"]]));
    assert!(thesis[0] > thesis[1] && thesis[1] > thesis[2], "{thesis:?}");
    let physical = mean(&base);
    assert!(physical[2] > physical[0], "{physical:?}");
}

/// Help texts speak to users: no talk of issues, nor of the machine they were written on.
#[test]
fn help_texts_have_no_internal_wording() {
    let dir = tempdir();
    for command in
        [&["--help"][..], &["render", "--help"], &["ocean", "--help"], &["scene", "--help"], &["bench", "--help"]]
    {
        let help = sunshaft_in(dir.path(), command).success().stdout;
        let words: Vec<String> =
            help.split(|c: char| !c.is_alphanumeric()).map(str::to_lowercase).filter(|w| !w.is_empty()).collect();
        for banned in ["issue", "issues", "here"] {
            assert!(!words.iter().any(|w| w == banned), "`sunshaft {}` says `{banned}`:\n{help}", command.join(" "));
        }
        assert!(!help.to_lowercase().contains("this machine"), "{help}");
    }
}

/// Sends `signal` to a render of a huge image once it is rendering, and checks that it stops
/// at once, says that nothing was written, exits with `code` (128 + the signal) and leaves no
/// file behind.
fn interrupt_render(signal: &str, code: i32) {
    let dir = tempdir();
    let logs = tempdir();
    let err_path = logs.path().join("stderr");
    let mut child = sunshaft(dir.path())
        .args(args(&[&["render", "-o", "out.exr"], HUGE]))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    // The default scene prepares in well under a second; its 12-megapixel render takes far
    // longer than the wait.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the render ended before the signal");
    let status = signal_and_wait(&mut child, signal);
    let stderr = std::fs::read_to_string(&err_path).unwrap();
    assert_eq!(status.code(), Some(code), "{stderr}");
    assert!(stderr.contains("sunshaft: interrupted: nothing written"), "{stderr}");
    assert_files(dir.path(), &[]);
}

#[test]
fn ctrl_c_says_nothing_was_written() {
    interrupt_render("-INT", 130);
}

#[test]
fn a_farms_sigterm_says_nothing_was_written() {
    interrupt_render("-TERM", 143);
}

/// A scene that asks for more memory than the machine has is refused at validation, naming
/// the key and the estimate, before anything big is allocated (within seconds).
#[test]
fn huge_scenes_are_refused_before_allocation() {
    let dir = tempdir();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--set", "camera.width=65536", "--set", "camera.height=65536"],
            &["camera.width and camera.height", "65536×65536", "GB", "render.max_memory"],
        ),
        (&["--set", "surface.ocean.tiles=[200, 200]"], &["surface.ocean.resolution and surface.ocean.tiles", "TB"]),
        (&["--set", "render.max_memory=1M"], &["render.max_memory (1 MB"]),
        (&["--set", "surface.ocean.resolution=65536"], &["surface.ocean.resolution", "4096"]),
        (&["--set", "render.max_memory=lots"], &["render.max_memory", "8G"]),
    ];
    for (extra, parts) in cases {
        let run =
            run_with_deadline(sunshaft(dir.path()), &args(&[&["render", "-o", "x.exr"], extra]), BEFORE_RENDERING);
        run.failure(parts);
        assert_files(dir.path(), &[]);
    }
}

/// SIGKILL at many moments of a render (preparing, rendering, writing the EXR and the PNG):
/// each output path holds nothing, the previous complete file, or a complete new one; the
/// next run of the same command leaves no temporary behind.
#[test]
fn a_kill_at_any_moment_leaves_no_corrupt_file() {
    let dir = tempdir();
    let size = ["--set", "camera.width=480", "--set", "camera.height=270"];
    let render = args(&[&["render", "-o", "k.exr", "--png", "k.png", "-q"], SMALL_OCEAN, &size]);
    // How long a whole run takes here, to spread the kills over it.
    let start = std::time::Instant::now();
    sunshaft_in(dir.path(), &render).success();
    let whole = start.elapsed();
    let first = read_exr(&dir.path().join("k.exr"));
    for k in 0..16 {
        let mut child = sunshaft(dir.path()).args(&render).stdin(std::process::Stdio::null()).spawn().unwrap();
        std::thread::sleep(whole.mul_f64(k as f64 / 14.0));
        let _ = child.kill(); // SIGKILL
        child.wait().unwrap();
        // The EXR is the same scene's: complete, and equal to the first run's.
        let exr = read_exr(&dir.path().join("k.exr"));
        assert!(exr.pixels == first.pixels, "kill {k}: the EXR changed");
        check_png(&dir.path().join("k.png"), 480, 270);
    }
    sunshaft_in(dir.path(), &render).success();
    let left: Vec<String> = names_in(dir.path()).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(left.is_empty(), "temporaries left after the next run: {left:?}");
    assert_files(dir.path(), &["k.exr", "k.png"]);
}

#[test]
fn a_hangup_says_nothing_was_written() {
    interrupt_render("-HUP", 129);
}
