//! End-to-end test of `sunshaft render --preview`: the preview loop renders the still, then
//! renders it again each time the scene file changes (keeping the beams where only the
//! camera moved), reports a file that does not parse and goes on, and ends on Ctrl-C.

mod common;

use common::*;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Replaces the scene file as an editor saving it would: written beside, then renamed over
/// it (the loop never reads a half-written file).
fn save(path: &std::path::Path, text: &str) {
    let new = path.with_extension("toml.new");
    std::fs::write(&new, text).unwrap();
    std::fs::rename(&new, path).unwrap();
}

/// Small procedural waves, the camera looking up (every view ray rises).
const SCENE: &str = "[camera]\nwidth = 32\nheight = 18\nposition = [0, -3, 0]\nlook_at = [0, -2, -2]\n\
    [surface.waves]\nresolution = 24\nsize = 20\n";

/// Waits until `stderr` has `n` lines starting with "sunshaft: preview:", and returns them.
fn preview_lines(stderr: &std::path::Path, n: usize) -> Vec<String> {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(stderr).unwrap_or_default();
        let lines: Vec<String> =
            text.lines().filter(|l| l.starts_with("sunshaft: preview:")).map(str::to_string).collect();
        if lines.len() >= n {
            return lines;
        }
        assert!(start.elapsed() < Duration::from_secs(180), "waited for {n} preview lines; stderr:\n{text}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts `sunshaft render scene.toml --preview` in `dir` with `extra` arguments (writing
/// out.exr, no PNG), its stderr to `err_path`, and waits until the loop watches the file.
fn start_preview(dir: &std::path::Path, extra: &[&str], err_path: &std::path::Path) -> std::process::Child {
    let child = sunshaft(dir)
        .args(["render", "scene.toml", "--preview"])
        .args(extra)
        .args(["-o", "out.exr", "--no-png"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(err_path).unwrap())
        .spawn()
        .unwrap();
    assert!(preview_lines(err_path, 1)[0].contains("watching scene.toml"));
    child
}

#[test]
fn the_preview_loop_renders_each_change_until_interrupted() {
    let dir = tempdir();
    let logs = tempdir();
    let err_path = logs.path().join("stderr");
    let scene = write_scene(dir.path(), SCENE, None);
    // 1: the first render is written, then the loop watches.
    let mut child = start_preview(dir.path(), &[], &err_path);
    let first = check_exr(&dir.path().join("out.exr"), WIDTH, HEIGHT);
    // 2: the camera turns (its lowest ray still rising): the beams are kept, a draft at a
    // quarter of the size is written first, then the image, a fresh still's.
    let turned = SCENE.replace("look_at = [0, -2, -2]", "look_at = [0.8, -2, -1.8]");
    save(&scene, &turned);
    let lines = preview_lines(&err_path, 3);
    assert!(
        lines[1].contains("draft (1/4 of the width and height)") && lines[1].contains("the beams kept"),
        "{lines:?}"
    );
    assert!(lines[2].contains("rendered in") && lines[2].contains("the beams kept"), "{lines:?}");
    let second = check_exr(&dir.path().join("out.exr"), WIDTH, HEIGHT);
    assert!(second.pixels != first.pixels, "the view changed");
    std::fs::write(dir.path().join("turned.toml"), &turned).unwrap();
    sunshaft_in(dir.path(), &["render", "turned.toml", "-o", "still.exr", "--no-png", "-q"]).success();
    assert!(check_exr(&dir.path().join("still.exr"), WIDTH, HEIGHT).pixels == second.pixels);
    // 3: a broken file is reported; the loop goes on and the last image stays.
    save(&scene, &format!("{turned}\n[camera\n"));
    let lines = preview_lines(&err_path, 4);
    assert!(lines[3].contains("scene.toml") && lines[3].contains("waiting for the next change"), "{lines:?}");
    // 4: the sun moves: everything is prepared again.
    let sun = format!("{turned}[sun]\nelevation_deg = 40.0\n");
    save(&scene, &sun);
    let lines = preview_lines(&err_path, 6);
    assert!(lines[4].contains("draft") && lines[5].contains("rendered in"), "{lines:?}");
    assert!(!lines[5].contains("the beams kept"), "{lines:?}");
    assert!(check_exr(&dir.path().join("out.exr"), WIDTH, HEIGHT).pixels != second.pixels);
    // Ctrl-C ends it: exit code 130, the last image complete, no temporary left.
    let status = signal_and_wait(&mut child, "-INT");
    let stderr = std::fs::read_to_string(&err_path).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("sunshaft: interrupted: wrote out.exr (complete)"), "{stderr}");
    assert_files(dir.path(), &["out.exr", "scene.toml", "still.exr", "turned.toml"]);
}

#[test]
fn preview_needs_the_file_of_a_still() {
    let dir = tempdir();
    sunshaft_in(dir.path(), &["render", "--preview"]).failure(&["--preview", "scene file"]);
    write_scene(dir.path(), &format!("[shot]\nframes = \"1-2\"\n{SCENE}"), None);
    sunshaft_in(dir.path(), &["render", "scene.toml", "--preview"]).failure(&["--preview", "[shot]"]);
}

/// A change while the full image renders stops it, and the loop starts over from the new
/// file (its draft first, then its image, a fresh still's). The production surface at
/// 320×180, two samples a pixel, on one thread: its full image takes about a second even on
/// a fast CPU, one of its three bands a third of that, so the second change (saved within a
/// few hundredths of a second of the draft) lands while the first's full image renders. Without a draft (`--draft 1`) the loop writes only full images.
#[test]
fn a_change_while_rendering_starts_over_and_draft_1_writes_no_draft() {
    let dir = tempdir();
    let logs = tempdir();
    let err_path = logs.path().join("stderr");
    let bench = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/bench/frame-131k.toml")).unwrap();
    let text = bench
        .replace("width = 1920", "width = 320")
        .replace("height = 1080", "height = 180")
        .replace("spp = 1", "spp = 2");
    assert!(text.contains("width = 320") && text.contains("spp = 2"));
    let scene = write_scene(dir.path(), &text, None);
    let mut child = start_preview(dir.path(), &["--threads", "1"], &err_path);
    // The camera turns; once its draft is written (the files' full size), it turns again.
    let once = text.replace("look_at = [0.0, -11.5, -0.8660254037844386]", "look_at = [0.1, -11.5, -0.87]");
    save(&scene, &once);
    assert!(preview_lines(&err_path, 2)[1].contains("draft (1/4"));
    check_exr(&dir.path().join("out.exr"), 320, 180);
    let twice = once.replace("[0.1, -11.5, -0.87]", "[0.2, -11.5, -0.87]");
    save(&scene, &twice);
    let lines = preview_lines(&err_path, 3);
    assert!(lines[2].contains("scene.toml changed while rendering; starting over"), "{lines:?}");
    // The new file's draft, then its image (the old view's full image was never written).
    let lines = preview_lines(&err_path, 5);
    assert!(lines[3].contains("draft (1/4") && lines[4].contains("rendered in"), "{lines:?}");
    let last = check_exr(&dir.path().join("out.exr"), 320, 180);
    let status = signal_and_wait(&mut child, "-INT");
    assert_eq!(status.code(), Some(130));
    assert_files(dir.path(), &["out.exr", "scene.toml"]);
    std::fs::write(dir.path().join("twice.toml"), &twice).unwrap();
    sunshaft_in(dir.path(), &["render", "twice.toml", "-o", "still.exr", "--no-png", "-q"]).success();
    assert!(check_exr(&dir.path().join("still.exr"), 320, 180).pixels == last.pixels);

    // --draft 1: the first image, then each change's full image only.
    let small = SCENE;
    let dir = tempdir();
    let scene = write_scene(dir.path(), small, None);
    let mut child = start_preview(dir.path(), &["--draft", "1"], &err_path);
    save(&scene, &small.replace("look_at = [0, -2, -2]", "look_at = [0.8, -2, -1.8]"));
    let lines = preview_lines(&err_path, 2);
    assert!(lines[1].contains("rendered in") && lines[1].contains("the beams kept"), "{lines:?}");
    assert_eq!(signal_and_wait(&mut child, "-INT").code(), Some(130));
    // A draft factor of 0, or --draft without --preview, is a usage error.
    for bad in [&["render", "--preview", "--draft", "0"][..], &["render", "--draft", "2"]] {
        let run = sunshaft_in(dir.path(), bad);
        assert_eq!(run.status.code(), Some(2), "{}", run.describe());
        assert!(run.stderr.contains("--draft") || run.stderr.contains("--preview"), "{}", run.describe());
    }
}
