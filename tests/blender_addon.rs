//! The Blender add-on (`integrations/blender/`) in Debian's real Blender, headless: its own
//! checks run inside Blender (tests/blender/addon_test.py: install from the zip, export 3
//! frames of an Ocean-modifier mesh under an animated camera and sun and compare the scene
//! file with Blender's matrices, Preview and Render through this binary, bad setups reported);
//! then the exported scene, rendered here from the command line, gives the frames Blender's
//! Render gave; and where a real Slurm can run (root, Debian's packages), Submit sends the
//! shot to a one-node cluster of the test's own and the frames it renders are those too.
//! `.ci/run` installs Blender and Slurm; SKIPPED loudly where missing, a failure under CI.

mod common;

use common::slurm::Cluster;
use common::*;
use std::process::Command;

#[test]
fn the_blender_add_on_exports_previews_and_renders_the_shot() {
    if !have("blender", &["--version"], "Blender (Debian's blender)") {
        return;
    }
    let dir = tempdir();
    let repo = env!("CARGO_MANIFEST_DIR");
    let cluster = Cluster::up();
    let mut blender = Command::new("blender");
    if let Some(c) = &cluster {
        blender.env("SLURM_CONF", c.dir.path().join("slurm.conf"));
    }
    let out = blender
        .args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"])
        .arg(format!("{repo}/tests/blender/addon_test.py"))
        .arg("--")
        .args([repo, &dir.path().to_string_lossy(), env!("CARGO_BIN_EXE_sunshaft")])
        // The add-on installs into a user folder of the test's own.
        .env("BLENDER_USER_SCRIPTS", dir.path().join("scripts"))
        .env("BLENDER_USER_CONFIG", dir.path().join("config"))
        .output()
        .unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "Blender's run failed:\n{log}");
    let result = std::fs::read_to_string(dir.path().join("result.json")).expect("the script's result");
    assert!(result.contains("\"ok\": true") && result.contains("camera view at frame 3"), "{result}\n{log}");
    // The exported shot from the command line: the same frames, bit for bit, with light in them.
    let shot = dir.path().join("shot");
    sunshaft_in(&shot, &["render", "reef.toml", "-o", "cli/f.{frame:04}.exr", "-q"]).success();
    for frame in 1..=3 {
        let blender = read_exr(&shot.join(format!("renders/reef/v001/reef_v001.{frame:04}.exr")));
        let cli = read_exr(&shot.join(format!("cli/f.{frame:04}.exr")));
        assert_eq!((cli.width, cli.height), (96, 54));
        assert!(blender.pixels == cli.pixels, "frame {frame}: Blender's render differs from the command line's");
        let light: f64 = cli.pixels.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
        assert!(light > 0.0, "frame {frame} is black");
    }
    // Submitted from Blender: the farm's frames (version 2) once the queue is empty.
    if let Some(c) = &cluster {
        assert!(result.contains("\"submitted\": true"), "{result}");
        let start = std::time::Instant::now();
        while !c.output("squeue", &["-h", "-o", "%i"]).trim().is_empty() {
            assert!(start.elapsed().as_secs() < 120, "the submitted jobs still run after 2 minutes");
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
        for frame in 1..=3 {
            let farm = read_exr(&shot.join(format!("renders/reef/v002/reef_v002.{frame:04}.exr")));
            let cli = read_exr(&shot.join(format!("cli/f.{frame:04}.exr")));
            assert!(farm.pixels == cli.pixels, "frame {frame}: the farm's render differs");
        }
    }
}
