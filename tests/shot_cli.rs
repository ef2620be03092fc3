//! End-to-end tests of shots: `sunshaft render` over a range of frames with a keyed or `.chan`
//! camera, OBJ sequences, units, pipeline names, resume after a kill, and frames in bands
//! joined by `sunshaft merge`.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// A shot over small procedural waves (they do not move: only the camera does), the camera
/// keyed at frames 1 and 3 and held after.
const SHOT: &str = "[shot]\nframes = \"1-5\"\nasset = \"shafts\"\nversion = 1\n\
    [camera]\nwidth = 32\nheight = 18\nlook_at = [0, -1, -5]\n\
    [[camera.keys]]\nframe = 1\nposition = [0, -3, 0]\n\
    [[camera.keys]]\nframe = 3\nposition = [1, -2.5, -1]\n\
    [surface.waves]\nresolution = 24\nsize = 20\n";

fn frame_path(dir: &Path, version: u32, frame: i64) -> PathBuf {
    dir.join(format!("renders/shafts/v{version:03}/shafts_v{version:03}.{frame:04}.exr"))
}

/// The frames a run's log says it rendered and skipped.
fn logged(run: &Run, what: &str) -> Vec<i64> {
    run.stdout
        .lines()
        .filter(|l| l.contains(&format!(": {what}")))
        .filter_map(|l| l.strip_prefix("sunshaft: frame ")?.split(':').next()?.parse().ok())
        .collect()
}

#[test]
fn a_shot_writes_pipeline_named_frames_and_resumes() {
    let dir = tempdir();
    write_scene(dir.path(), SHOT, None);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert_eq!(logged(&run, "rendered"), [1, 2, 3, 4, 5], "{}", run.describe());
    assert_files(
        &dir.path().join("renders/shafts/v001"),
        &(1..=5)
            .map(|f| format!("shafts_v001.{f:04}.exr"))
            .collect::<Vec<_>>()
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let images: Vec<Exr> = (1..=5).map(|f| check_exr(&frame_path(dir.path(), 1, f), WIDTH, HEIGHT)).collect();
    // The camera moves from frame 1 to 3, then holds: the image changes, then stays.
    assert!(images[0].pixels != images[1].pixels && images[1].pixels != images[2].pixels);
    assert!(images[2].pixels == images[3].pixels && images[3].pixels == images[4].pixels);
    // Run again: everything is there, nothing is rendered.
    let again = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert_eq!((logged(&again, "rendered"), logged(&again, "skipped")), (vec![], vec![1, 2, 3, 4, 5]));
    // A frame whose file is broken is rendered again; --force renders all.
    std::fs::write(frame_path(dir.path(), 1, 4), "not an exr").unwrap();
    let again = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert_eq!(logged(&again, "rendered"), [4], "{}", again.describe());
    assert!(check_exr(&frame_path(dir.path(), 1, 4), WIDTH, HEIGHT).pixels == images[3].pixels);
    let forced = sunshaft_in(dir.path(), &["render", "scene.toml", "--force", "--frames", "2-3"]).success();
    assert_eq!(logged(&forced, "rendered"), [2, 3]);
}

/// Where only the camera moves, each frame after the first is served by the last frame's
/// beams and finder (the log says so), and its image is that of a still rendered from
/// scratch with the frame's camera (to rounding: the shared beams may reach deeper).
#[test]
fn a_moving_camera_reuses_the_beams_and_renders_each_frame_as_a_still() {
    let dir = tempdir();
    write_scene(dir.path(), SHOT, None);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    let reused: Vec<i64> = run
        .stdout
        .lines()
        .filter(|l| l.contains("the last frame's beams"))
        .filter_map(|l| l.strip_prefix("sunshaft: frame ")?.split(':').next()?.parse().ok())
        .collect();
    assert_eq!(reused, [2, 3, 4, 5], "{}", run.describe());
    let still = |position: &str, name: &str| {
        let body = SHOT.split("[surface.waves]").nth(1).unwrap();
        let scene = format!(
            "[camera]\nwidth = 32\nheight = 18\nlook_at = [0, -1, -5]\nposition = {position}\n[surface.waves]{body}"
        );
        std::fs::write(dir.path().join(format!("{name}.toml")), scene).unwrap();
        sunshaft_in(dir.path(), &["render", &format!("{name}.toml"), "-o", &format!("{name}.exr"), "--no-png"])
            .success();
        check_exr(&dir.path().join(format!("{name}.exr")), WIDTH, HEIGHT)
    };
    let first = check_exr(&frame_path(dir.path(), 1, 1), WIDTH, HEIGHT);
    assert!(first.pixels == still("[0, -3, 0]", "first").pixels, "frame 1 is prepared from scratch");
    let (third, want) = (check_exr(&frame_path(dir.path(), 1, 3), WIDTH, HEIGHT), still("[1, -2.5, -1]", "third"));
    let peak = want.pixels.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    let worst = third.pixels.iter().flatten().zip(want.pixels.iter().flatten()).map(|(a, b)| (a - b).abs());
    let worst = worst.fold(0.0f32, f32::max);
    assert!(peak > 0.0 && worst <= 1e-6 * peak, "frame 3 differs by {worst} (peak {peak})");
}

#[test]
fn version_next_takes_a_new_folder() {
    let dir = tempdir();
    write_scene(dir.path(), &SHOT.replace("version = 1", "version = \"next\""), None);
    std::fs::create_dir_all(dir.path().join("renders/shafts/v003")).unwrap();
    let run = sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2"]).success();
    assert!(run.stdout.contains("shot shafts v004"), "{}", run.describe());
    check_exr(&frame_path(dir.path(), 4, 2), WIDTH, HEIGHT);
    // The version folder first in the name, the scene run from its own folder.
    let first = SHOT.replace("version = 1", "version = \"next\"\noutput = \"v{version:03}/f.{frame:04}.exr\"");
    write_scene(dir.path(), &first, None);
    std::fs::create_dir_all(dir.path().join("v007")).unwrap();
    let run = sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2"]).success();
    assert!(run.stdout.contains("shot shafts v008"), "{}", run.describe());
    check_exr(&dir.path().join("v008/f.0002.exr"), WIDTH, HEIGHT);
    // Bands of one frame must land in one version.
    sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2", "--tile", "1/2"])
        .failure(&["--tile", "version"]);
}

/// SIGKILL in the middle of a shot, then the same command again: only the missing frames
/// are rendered, every file is a complete EXR, and no temporary is left.
#[test]
fn a_killed_shot_resumes_where_it_stopped() {
    let dir = tempdir();
    // Frames of about 0.1–0.3 s each.
    let slow = SHOT
        .replace("frames = \"1-5\"", "frames = \"1-12\"")
        .replace("width = 32\nheight = 18", "width = 320\nheight = 180");
    write_scene(dir.path(), &slow, None);
    let folder = dir.path().join("renders/shafts/v001");
    let mut child = sunshaft(dir.path()).args(["render", "scene.toml", "-q"]).stdin(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    // Kill it once three frames are there (and before the last).
    loop {
        let done = std::fs::read_dir(&folder)
            .map(|d| d.filter_map(|e| e.ok()).filter(|e| !e.file_name().to_string_lossy().starts_with('.')).count())
            .unwrap_or(0);
        if done >= 3 {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the shot ended before it could be killed");
        assert!(start.elapsed() < Duration::from_secs(60), "no frames after a minute");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let names = names_in(&folder);
    assert!(names.len() < 12, "the shot finished before the kill: {names:?}");
    let written: Vec<String> = names.iter().filter(|n| !n.starts_with('.')).cloned().collect();
    for name in &written {
        check_exr(&folder.join(name), 320, 180);
    }
    let run = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    let (rendered, skipped) = (logged(&run, "rendered"), logged(&run, "skipped"));
    assert_eq!(skipped.len(), written.len(), "{}", run.describe());
    assert_eq!(rendered.len() + skipped.len(), 12, "{}", run.describe());
    // Every frame complete, and no temporary left by the killed run (the rerun's writes
    // never leave any either).
    let names = names_in(&folder);
    assert_eq!(names, (1..=12).map(|f| format!("shafts_v001.{f:04}.exr")).collect::<Vec<_>>());
    for name in names {
        check_exr(&folder.join(name), 320, 180);
    }
}

/// `units = "cm"` with every length ×100 (the scene file's and the OBJ's) renders the
/// metre scene's image.
#[test]
fn a_scene_in_centimetres_renders_as_in_metres() {
    let dir = tempdir();
    let scene_m = "[camera]\nposition = [0, -3, 0]\nlook_at = [0, -1, -5]\nnear = 0.5\nwidth = 32\nheight = 18\n\
                   [water]\nfloor_depth = 9\n[surface]\nobj = \"sea.obj\"\n";
    write_scene(dir.path(), scene_m, Some(&grid_obj()));
    sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "m.exr"]).success();
    let cm_obj = scaled_obj(&grid_obj(), 100.0);
    let scene_cm = "units = \"cm\"\n[camera]\nposition = [0, -300, 0]\nlook_at = [0, -100, -500]\nnear = 50\n\
                    width = 32\nheight = 18\n[water]\nfloor_depth = 900\n[surface]\nobj = \"sea.obj\"\n";
    write_scene(dir.path(), scene_cm, Some(&cm_obj));
    sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "cm.exr"]).success();
    let (m, cm) =
        (check_exr(&dir.path().join("m.exr"), WIDTH, HEIGHT), check_exr(&dir.path().join("cm.exr"), WIDTH, HEIGHT));
    let peak = m.pixels.iter().flat_map(|p| p[..3].iter().copied()).fold(0.0f32, f32::max);
    let diff = m
        .pixels
        .iter()
        .zip(&cm.pixels)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max);
    assert!(diff <= 1e-5 * peak, "the cm scene differs by {diff} (peak {peak})");
    // A unit the renderer does not know.
    write_scene(dir.path(), &scene_cm.replace("\"cm\"", "\"cubit\""), None);
    sunshaft_in(dir.path(), &["render", "scene.toml", "-o", "x.exr"])
        .failure(&["scene.toml:1:1: units: unknown unit \"cubit\""]);
}

/// A frame in 3 bands, merged, is the whole frame bit for bit; a missing band makes the
/// merge fail and write nothing.
#[test]
fn bands_merge_into_the_whole_frame() {
    let dir = tempdir();
    let tall = SHOT.replace("height = 18", "height = 40");
    write_scene(dir.path(), &tall, None);
    sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2", "-o", "whole.{frame:04}.exr"]).success();
    for i in 1..=3 {
        let tile = format!("{i}/3");
        let run = sunshaft_in(
            dir.path(),
            &["render", "scene.toml", "--frames", "2", "--tile", &tile, "-o", "f.{frame:04}.exr"],
        );
        run.success();
    }
    assert!(!dir.path().join("f.0002.exr").exists());
    // Without band 2, nothing is merged.
    std::fs::rename(dir.path().join("f.0002.tile2of3.exr"), dir.path().join("kept")).unwrap();
    sunshaft_in(dir.path(), &["merge", "f.0002.exr"]).failure(&["band 2/3 of frame 2 is missing"]);
    assert!(!dir.path().join("f.0002.exr").exists());
    std::fs::rename(dir.path().join("kept"), dir.path().join("f.0002.tile2of3.exr")).unwrap();
    sunshaft_in(dir.path(), &["merge", "f.0002.exr"]).success();
    let (whole, merged) = (read_exr(&dir.path().join("whole.0002.exr")), read_exr(&dir.path().join("f.0002.exr")));
    assert_eq!((merged.width, merged.height), (32, 40));
    assert!(whole.pixels.iter().zip(&merged.pixels).all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits)));
    // A band already there is skipped on the next run.
    let again =
        sunshaft_in(dir.path(), &["render", "scene.toml", "--frames", "2", "--tile", "2/3", "-o", "f.{frame:04}.exr"]);
    assert_eq!(logged(&again.success(), "skipped"), [2]);
}

/// A `.chan` camera in centimetres over an OBJ sequence in centimetres: one command renders
/// the shot.
#[test]
fn a_chan_camera_over_an_obj_sequence() {
    let dir = tempdir();
    let chan = "1 0 -300 0 10 0 0 50\n2 0 -300 0 10 20 0 50\n3 0 -300 0 10 40 0 50\n";
    std::fs::write(dir.path().join("cam.chan"), chan).unwrap();
    let cm_obj = scaled_obj(&grid_obj(), 100.0);
    for f in 1..=3 {
        std::fs::write(dir.path().join(format!("sea.{f:04}.obj")), &cm_obj).unwrap();
    }
    let scene = "units = \"cm\"\n[shot]\nframes = \"1-3\"\noutput = \"out/cam.{frame:04}.exr\"\npreview = true\n\
                 [camera]\nchan = \"cam.chan\"\nwidth = 32\nheight = 18\n[surface]\nobj = \"sea.####.obj\"\n";
    write_scene(dir.path(), scene, None);
    let run = sunshaft_in(dir.path(), &["render", "scene.toml"]).success();
    assert_eq!(logged(&run, "rendered"), [1, 2, 3], "{}", run.describe());
    assert_files(
        &dir.path().join("out"),
        &["cam.0001.exr", "cam.0001.png", "cam.0002.exr", "cam.0002.png", "cam.0003.exr", "cam.0003.png"],
    );
    let a = check_exr(&dir.path().join("out/cam.0001.exr"), WIDTH, HEIGHT);
    let b = check_exr(&dir.path().join("out/cam.0003.exr"), WIDTH, HEIGHT);
    assert!(a.pixels != b.pixels, "the camera pans");
}

/// Bad shots fail before anything is rendered: an error naming the key, file or frame, and
/// no output.
#[test]
fn bad_shots_write_nothing() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "frames = \"1-5\"",
            "frames = \"10-1\"",
            &["scene.toml:2:1: shot.frames:", "the last frame comes before the first"],
        ),
        ("version = 1", "version = 1\noutput = \"one.exr\"", &["shot.output `one.exr` names one file", "5 frames"]),
        ("frame = 3", "frame = 1", &["camera.keys[1].frame", "frame 1 is keyed twice"]),
        (
            "[surface.waves]\nresolution = 24\nsize = 20\n",
            "[surface]\nobj = \"sea.####.obj\"\n",
            &["frame 1:", "sea.0001.obj"],
        ),
    ];
    for (from, to, parts) in cases {
        let dir = tempdir();
        write_scene(dir.path(), &SHOT.replace(from, to), None);
        sunshaft_in(dir.path(), &["render", "scene.toml"]).failure(parts);
        assert_files(dir.path(), &["scene.toml"]);
    }
    // An OBJ sequence missing one frame in the middle: checked before frame 1 is rendered.
    let dir = tempdir();
    write_scene(
        dir.path(),
        &SHOT.replace("[surface.waves]\nresolution = 24\nsize = 20\n", "[surface]\nobj = \"sea.{frame:04}.obj\"\n"),
        None,
    );
    for f in [1, 2, 4, 5] {
        std::fs::write(dir.path().join(format!("sea.{f:04}.obj")), grid_obj()).unwrap();
    }
    sunshaft_in(dir.path(), &["render", "scene.toml"]).failure(&["frame 3:", "sea.0003.obj"]);
    assert!(!dir.path().join("renders").exists());
    // A keyed camera that rises out of the water: the error names the frame.
    let dir = tempdir();
    write_scene(dir.path(), &SHOT.replace("position = [1, -2.5, -1]", "position = [1, 5, -1]"), None);
    sunshaft_in(dir.path(), &["render", "scene.toml"]).failure(&["frame 2:", "above the water surface"]);
}

/// SIGKILL at many moments of a shot (preparing, rendering, writing a frame's EXR and PNG,
/// between frames): every frame's EXR is absent or complete and equal to a whole run's, every
/// preview absent or a whole PNG, and the next run finishes the shot and leaves no temporary.
#[test]
fn a_kill_at_any_moment_of_a_shot_leaves_only_whole_frames() {
    let dir = tempdir();
    let shot = SHOT
        .replace("version = 1", "version = 1\npreview = true")
        .replace("width = 32\nheight = 18", "width = 160\nheight = 90");
    write_scene(dir.path(), &shot, None);
    let render = ["render", "scene.toml", "-q"];
    let start = Instant::now();
    sunshaft_in(dir.path(), &render).success();
    let whole = start.elapsed();
    let want: Vec<Exr> = (1..=5).map(|f| read_exr(&frame_path(dir.path(), 1, f))).collect();
    for k in 0..16 {
        // Every other kill starts from nothing; the rest resume what the last one left.
        if k % 2 == 0 {
            let _ = std::fs::remove_dir_all(dir.path().join("renders"));
        }
        let mut child = sunshaft(dir.path()).args(render).stdin(Stdio::null()).spawn().unwrap();
        std::thread::sleep(whole.mul_f64((k / 2) as f64 / 7.0));
        let _ = child.kill(); // SIGKILL
        child.wait().unwrap();
        for f in 1..=5 {
            let exr = frame_path(dir.path(), 1, f);
            if exr.exists() {
                let got = read_exr(&exr);
                assert!(got.pixels == want[f as usize - 1].pixels, "kill {k}: frame {f} is not the whole frame");
            }
            let png = exr.with_extension("png");
            if png.exists() {
                check_png(&png, 160, 90);
            }
        }
    }
    sunshaft_in(dir.path(), &render).success();
    let folder = dir.path().join("renders/shafts/v001");
    let left: Vec<String> = names_in(&folder).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(left.is_empty(), "temporaries left after the next run: {left:?}");
    let mut names: Vec<String> =
        (1..=5).flat_map(|f| ["exr", "png"].map(|e| format!("shafts_v001.{f:04}.{e}"))).collect();
    names.sort();
    assert_files(&folder, &names.iter().map(String::as_str).collect::<Vec<_>>());
}
