//! End-to-end tests of the `sunshaft` binary: each runs the real program in a temporary folder
//! and checks its exit status, its stderr and the files it leaves behind.
//!
//! Every render here is tiny (32×18 px over a small surface), so the whole file runs in a few
//! seconds.

mod common;

use common::*;

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// `sunshaft render` without a scene renders the default scene to sunshaft.exr and
/// sunshaft.png in the current directory.
#[test]
fn render_default_scene() {
    let dir = tempdir();
    let run = sunshaft_in(dir.path(), &args(&[&["render"], TINY, SMALL_WAVES])).success();
    assert_files(dir.path(), &["sunshaft.exr", "sunshaft.png"]);
    check_exr(&dir.path().join("sunshaft.exr"), WIDTH, HEIGHT);
    check_png(&dir.path().join("sunshaft.png"), WIDTH, HEIGHT);
    // The summary names the size and both outputs.
    assert!(run.stderr.contains("32×18 px"), "{}", run.describe());
    assert!(run.stderr.contains("sunshaft.exr") && run.stderr.contains("sunshaft.png"), "{}", run.describe());
    assert!(!run.stderr.contains("warning"), "{}", run.describe());
}

/// A scene over an OBJ mesh; the relative `surface.obj` resolves against the scene file's
/// folder, not the current directory, and the outputs go where -o and --png say.
#[test]
fn render_obj_scene_from_another_folder() {
    let dir = tempdir();
    let scenes = dir.path().join("scenes");
    let work = dir.path().join("work");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    let scene = write_scene(&scenes, &obj_scene("sea.obj"), Some(&grid_obj()));

    // An absolute scene path, run from an unrelated folder.
    let scene_arg = scene.to_str().unwrap();
    let run = sunshaft_in(&work, &["render", scene_arg, "-o", "out.exr", "--png", "out.png"]).success();
    assert!(run.stderr.contains("288 triangles"), "{}", run.describe());
    assert_files(&work, &["out.exr", "out.png"]);
    assert_files(&scenes, &["scene.toml", "sea.obj"]);
    let first = check_exr(&work.join("out.exr"), WIDTH, HEIGHT);
    check_png(&work.join("out.png"), WIDTH, HEIGHT);

    // A relative scene path (`scenes/scene.toml`) from the parent folder: `sea.obj` is
    // `scenes/sea.obj`. Outputs in a subfolder given by relative paths.
    let run =
        sunshaft_in(dir.path(), &["render", "scenes/scene.toml", "-o", "work/again.exr", "--png", "work/again.png"])
            .success();
    assert!(run.stderr.contains("288 triangles"), "{}", run.describe());
    assert_files(&work, &["again.exr", "again.png", "out.exr", "out.png"]);
    let second = check_exr(&work.join("again.exr"), WIDTH, HEIGHT);
    assert!(first.pixels == second.pixels, "the same scene rendered differently");
}

/// `scene --example` prints a complete scene file; it renders, and (as it says) exactly like
/// the default scene.
#[test]
fn example_scene_prints_and_renders() {
    let dir = tempdir();
    let run = sunshaft_in(dir.path(), &["scene", "--example"]).success();
    let text = run.stdout;
    for section in ["[camera]", "[sun]", "[water]", "[surface]", "[surface.ocean]", "[render]"] {
        assert!(text.lines().any(|l| l.trim() == section), "the example lacks {section}:\n{text}");
    }
    // TOML-ish: every line is blank, a comment, a `[section]` or a `key = value`.
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        let ok = l.is_empty()
            || l.starts_with('#')
            || (l.starts_with('[') && l.ends_with(']'))
            || l.split_once('=').is_some_and(|(k, v)| {
                let k = k.trim();
                !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') && !v.trim().is_empty()
            });
        assert!(ok, "line {} of the example is not TOML-like: {line:?}", i + 1);
    }
    // It documents every key of `--help`'s example.
    for key in ["width", "height", "vertical_fov_deg", "elevation_deg", "ior", "model", "resolution", "accel"] {
        assert!(text.contains(&format!("\n{key} = ")), "the example lacks `{key}`");
    }

    std::fs::write(dir.path().join("example.toml"), &text).unwrap();
    let example = args(&[&["render", "example.toml", "-o", "example.exr"], TINY, SMALL_OCEAN]);
    sunshaft_in(dir.path(), &example).success();
    let default = args(&[&["render", "-o", "default.exr", "--no-png"], TINY, SMALL_OCEAN]);
    sunshaft_in(dir.path(), &default).success();
    assert_files(dir.path(), &["default.exr", "example.exr", "example.png", "example.toml"]);
    check_exr(&dir.path().join("example.exr"), WIDTH, HEIGHT);
    check_png(&dir.path().join("example.png"), WIDTH, HEIGHT);
    let a = std::fs::read(dir.path().join("example.exr")).unwrap();
    let b = std::fs::read(dir.path().join("default.exr")).unwrap();
    assert!(a == b, "the example scene renders differently from the default scene");
}

/// `render --help` lists every option.
#[test]
fn render_help_lists_every_option() {
    let dir = tempdir();
    let run = sunshaft_in(dir.path(), &["render", "--help"]).success();
    for option in ["--output", "-o", "--png", "--set", "--exposure", "--threads", "--no-png", "--quiet", "[SCENE]"] {
        assert!(run.stdout.contains(option), "`render --help` lacks {option}\n{}", run.describe());
    }
    assert_files(dir.path(), &[]);
    // The top-level help lists both commands.
    let run = sunshaft_in(dir.path(), &["--help"]).success();
    for command in ["render", "scene"] {
        assert!(run.stdout.contains(command), "`--help` lacks {command}\n{}", run.describe());
    }
}

/// `--quiet` prints nothing on success; `--no-png` writes no PNG; `--exposure` changes the PNG
/// but never the EXR.
#[test]
fn quiet_no_png_and_exposure() {
    let dir = tempdir();
    let run =
        sunshaft_in(dir.path(), &args(&[&["render", "-q", "--no-png", "-o", "a.exr"], TINY, SMALL_WAVES])).success();
    assert_eq!(run.stderr, "", "--quiet printed something");
    assert_eq!(run.stdout, "");
    assert_files(dir.path(), &["a.exr"]);

    let bright = args(&[&["render", "-q", "-o", "b.exr", "--png", "b.png", "--exposure", "3"], TINY, SMALL_WAVES]);
    sunshaft_in(dir.path(), &bright).success();
    let dark = args(&[&["render", "-q", "-o", "c.exr", "--exposure", "-3", "--threads", "1"], TINY, SMALL_WAVES]);
    sunshaft_in(dir.path(), &dark).success();
    assert_files(dir.path(), &["a.exr", "b.exr", "b.png", "c.exr", "c.png"]);
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    assert!(read("a.exr") == read("b.exr") && read("b.exr") == read("c.exr"), "--exposure changed the EXR");
    assert!(read("b.png") != read("c.png"), "--exposure did not change the PNG");
    check_png(&dir.path().join("b.png"), WIDTH, HEIGHT);

    // --no-png and --png contradict each other: a usage error before anything is written.
    let run = sunshaft_in(dir.path(), &args(&[&["render", "--no-png", "--png", "d.png", "-o", "d.exr"], TINY]));
    assert_eq!(run.status.code(), Some(2), "{}", run.describe());
    assert!(run.stderr.contains("--no-png") && run.stderr.contains("--png"), "{}", run.describe());
    assert_files(dir.path(), &["a.exr", "b.exr", "b.png", "c.exr", "c.png"]);
}

/// Rendering the same scene twice gives byte-identical files, whatever the thread count.
#[test]
fn rendering_is_deterministic() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), &obj_scene("sea.obj"), Some(&grid_obj()));
    let scene = scene.to_str().unwrap();
    for (out, threads) in [("a.exr", "0"), ("b.exr", "0"), ("c.exr", "1"), ("d.exr", "3")] {
        sunshaft_in(dir.path(), &["render", scene, "-q", "-o", out, "--threads", threads]).success();
    }
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    let a = read("a.exr");
    check_exr(&dir.path().join("a.exr"), WIDTH, HEIGHT);
    assert!(a == read("b.exr"), "two identical runs gave different EXR files");
    assert!(a == read("c.exr") && a == read("d.exr"), "the thread count changed the EXR");
    assert!(read("a.png") == read("b.png"), "two identical runs gave different PNG files");
    // The same bytes for 1, 2 and 7 threads on each ray path, and on every path: the packets
    // as wide as the CPU allows, eight rays in pairs of AVX2 registers, four lanes, and one
    // lane (one kernel text, the same operations in every lane; a path the CPU lacks falls
    // back to the widest).
    let mut each_path = Vec::new();
    for simd in ["", "avx2x2", "avx2", "scalar"] {
        let mut files = Vec::new();
        for threads in ["1", "2", "7"] {
            let out = format!("t{threads}{simd}.exr");
            let mut cmd = sunshaft(dir.path());
            cmd.env("SUNSHAFT_SIMD", simd);
            run(cmd, &["render", scene, "-q", "--no-png", "-o", &out, "--threads", threads]).success();
            files.push(read(&out));
        }
        assert!(files.iter().all(|f| *f == files[0]), "SUNSHAFT_SIMD={simd:?}: the thread count changed the EXR");
        each_path.push(files.swap_remove(0));
    }
    assert!(each_path.iter().all(|f| *f == a), "the SIMD paths gave different EXR files");
}

/// A zero-area triangle among good ones is skipped with exactly one warning counting it.
#[test]
fn zero_area_triangle_warns_once() {
    let dir = tempdir();
    let mut lines = grid_obj_lines(12);
    // A repeated vertex, in the middle of the file.
    let at = lines.len() - 100;
    lines.insert(at, "f 5//5 6//6 5//5".to_string());
    let scene = write_scene(dir.path(), &obj_scene("sea.obj"), Some(&join_lines(&lines)));
    let run = sunshaft_in(dir.path(), &["render", scene.to_str().unwrap(), "-o", "out.exr"]).success();
    let warnings: Vec<&str> = run.stderr.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warnings.len(), 1, "expected one warning\n{}", run.describe());
    assert!(warnings[0].starts_with("sunshaft: warning:"), "{}", run.describe());
    assert!(warnings[0].contains("1 zero-area"), "{}", run.describe());
    // 288 good triangles make 288 beams.
    assert!(run.stderr.contains("288 beams"), "{}", run.describe());
    assert_files(dir.path(), &["out.exr", "out.png", "scene.toml", "sea.obj"]);
    check_exr(&dir.path().join("out.exr"), WIDTH, HEIGHT);

    // `scene --check` reports the same warning and the counts.
    let run = sunshaft_in(dir.path(), &["scene", "--check", "scene.toml"]).success();
    assert_eq!(run.stderr.lines().filter(|l| l.contains("1 zero-area")).count(), 1, "{}", run.describe());
    assert!(run.stdout.contains("scene.toml: ok") && run.stdout.contains("288 beams"), "{}", run.describe());
}

// ---------------------------------------------------------------------------------------------
// Bad input: a non-zero exit, an error naming the problem, and no output file
// ---------------------------------------------------------------------------------------------

/// Renders `scene` (with `sea.obj` = `obj`, if given) in a fresh folder with `-o out.exr` and
/// `extra` arguments; asserts a failure whose error contains `parts`, and that the folder still
/// holds only the inputs (no out.exr, no out.png, no leftover temporary).
fn assert_render_fails(scene: &str, obj: Option<&str>, extra: &[&str], parts: &[&str]) -> Run {
    let dir = tempdir();
    write_scene(dir.path(), scene, obj);
    let inputs: &[&str] = if obj.is_some() { &["scene.toml", "sea.obj"] } else { &["scene.toml"] };
    let run = sunshaft_in(dir.path(), &args(&[&["render", "scene.toml", "-o", "out.exr"], extra])).failure(parts);
    assert_files(dir.path(), inputs);
    // `scene --check` fails the same way.
    sunshaft_in(dir.path(), &["scene", "--check", "scene.toml"]).failure(parts);
    assert_files(dir.path(), inputs);
    run
}

#[test]
fn truncated_obj_names_file_and_line() {
    let mut lines = grid_obj_lines(12);
    lines.push("f 1//1 2/".to_string());
    let line = lines.len();
    let mut text = join_lines(&lines);
    text.pop(); // cut in the middle of the last face: no final newline
    assert_render_fails(&obj_scene("sea.obj"), Some(&text), &[], &[&format!("sea.obj:{line}:"), "`2/`"]);
}

#[test]
fn face_index_out_of_range_names_file_and_line() {
    let mut lines = grid_obj_lines(12);
    let at = lines.len() - 10;
    lines.insert(at, "f 1//1 2//2 170//1".to_string());
    let line = at + 1;
    let text = join_lines(&lines);
    let parts = [&format!("sea.obj:{line}:") as &str, "170", "out of range"];
    assert_render_fails(&obj_scene("sea.obj"), Some(&text), &[], &parts);
}

#[test]
fn nan_vertex_names_line() {
    let mut lines = grid_obj_lines(12);
    let at = lines.iter().position(|l| l.starts_with("v ")).unwrap() + 20;
    assert!(lines[at].starts_with("v "));
    lines[at] = "v 0.5 NaN -1".to_string();
    let line = at + 1;
    let text = join_lines(&lines);
    assert_render_fails(&obj_scene("sea.obj"), Some(&text), &[], &[&format!("sea.obj:{line}:"), "NaN"]);
}

#[test]
fn missing_obj_names_path() {
    assert_render_fails(&obj_scene("missing-sea.obj"), None, &[], &["missing-sea.obj"]);
}

#[test]
fn wrong_type_names_key() {
    let scene = "[camera]\nwidth = \"wide\"\nheight = 18\n\n[surface.waves]\nresolution = 24\nsize = 20\n";
    assert_render_fails(scene, None, &[], &["scene.toml:2:1: camera.width:", "\"wide\""]);
}

#[test]
fn unknown_key_names_key_and_suggests() {
    let scene = waves_scene("fovv = 40");
    assert_render_fails(&scene, None, &[], &["scene.toml:4:1: camera.fovv: unknown key", "vertical_fov_deg"]);
    // A key in a table further down, indented: its own line and column.
    let scene = format!("{}  amplitud = 0.2\n", waves_scene(""));
    assert_render_fails(&scene, None, &[], &["scene.toml:9:3: surface.waves.amplitud", "`amplitude`"]);
}

#[test]
fn toml_syntax_error_names_file_and_line() {
    let scene = "[camera]\nwidth = 32\nheight = = 18\n[surface.waves]\n";
    assert_render_fails(scene, None, &[], &["scene.toml:3:10: <syntax>:"]);
}

#[test]
fn camera_above_the_surface() {
    let scene = waves_scene("position = [0, 2, 0]");
    let run = assert_render_fails(&scene, None, &[], &["camera.position", "above the water surface"]);
    assert!(run.stderr.contains("under water"), "{}", run.describe());
}

/// An output that cannot be written fails before rendering, even for a huge image.
#[test]
fn unwritable_output_fails_before_rendering() {
    let dir = tempdir();
    let quick =
        |extra: &[&str]| run_with_deadline(sunshaft(dir.path()), &args(&[&["render"], extra, HUGE]), BEFORE_RENDERING);

    quick(&["-o", "/nonexistent-dir/x.exr"]).failure(&["/nonexistent-dir/x.exr"]);
    assert_files(dir.path(), &[]);

    // The same for the PNG preview: the good EXR path is not written either.
    quick(&["-o", "x.exr", "--png", "/nonexistent-dir/x.png"]).failure(&["/nonexistent-dir/x.png"]);
    assert_files(dir.path(), &[]);

    // An output that is a folder.
    std::fs::create_dir(dir.path().join("taken.exr")).unwrap();
    quick(&["-o", "taken.exr"]).failure(&["taken.exr"]);
    assert_files(dir.path(), &["taken.exr"]);
    assert_files(&dir.path().join("taken.exr"), &[]);
}

/// The EXR and its PNG preview must not be the same file: `-o shot.png` (whose default
/// preview is shot.png too) or `--png` naming the output, however spelled. Otherwise the PNG
/// silently replaces the EXR and the run reports success. Like any unusable output, this must
/// fail before rendering.
#[test]
fn output_and_preview_must_differ() {
    let dir = tempdir();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let cases: &[&[&str]] = &[
        &["-o", "shot.png"],
        &["-o", "shot.exr", "--png", "shot.exr"],
        &["-o", "shot.exr", "--png", "./shot.exr"],
        &["-o", "sub/../shot.exr", "--png", "shot.exr"],
    ];
    for extra in cases {
        let run =
            run_with_deadline(sunshaft(dir.path()), &args(&[&["render"], extra, TINY, SMALL_WAVES]), BEFORE_RENDERING);
        let run = run.failure(&["shot."]);
        assert!(!run.stderr.contains("wrote"), "{}", run.describe());
        assert_files(dir.path(), &["sub"]);
    }
}

/// A failed render leaves an existing output as it was.
#[test]
fn failure_keeps_existing_outputs() {
    let dir = tempdir();
    let mut lines = grid_obj_lines(12);
    lines.push("f 1 2 0".to_string());
    write_scene(dir.path(), &obj_scene("sea.obj"), Some(&join_lines(&lines)));
    std::fs::write(dir.path().join("out.exr"), "old exr").unwrap();
    std::fs::write(dir.path().join("out.png"), "old png").unwrap();
    sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "out.exr"]).failure(&["sea.obj", "index 0"]);
    assert_files(dir.path(), &["out.exr", "out.png", "scene.toml", "sea.obj"]);
    assert_eq!(std::fs::read_to_string(dir.path().join("out.exr")).unwrap(), "old exr");
    assert_eq!(std::fs::read_to_string(dir.path().join("out.png")).unwrap(), "old png");
}

#[test]
fn missing_scene_names_path() {
    let dir = tempdir();
    let missing = dir.path().join("no-such-scene.toml");
    let missing = missing.to_str().unwrap();
    sunshaft_in(dir.path(), &["render", missing, "-o", "out.exr"]).failure(&[missing]);
    sunshaft_in(dir.path(), &["scene", "--check", missing]).failure(&[missing]);
    assert_files(dir.path(), &[]);
}

#[test]
fn malformed_set_names_the_override() {
    let dir = tempdir();
    let cases: &[(&[&str], &[&str])] = &[
        (&["--set", "camera.width"], &["--set", "camera.width", "="]),
        (&["--set", "=3"], &["--set", "=3"]),
        (&["--set", "camera.width=0"], &["--set camera.width=0: camera.width: must be in [1, 65536]"]),
        (&["--set", "camera.width=wide"], &["--set camera.width=wide: camera.width:", "wide"]),
        (&["--set", "camera.fovv=40"], &["--set camera.fovv=40: camera.fovv:", "vertical_fov_deg"]),
        (&["--set", "water.model=nonsense"], &["--set water.model=nonsense: water.model:", "nonsense"]),
    ];
    for (set, parts) in cases {
        sunshaft_in(dir.path(), &args(&[&["render", "-o", "out.exr"], TINY, set])).failure(parts);
        assert_files(dir.path(), &[]);
    }
}

#[test]
fn scene_without_a_flag_fails() {
    let dir = tempdir();
    sunshaft_in(dir.path(), &["scene"]).failure(&["--example", "--check"]);
}
