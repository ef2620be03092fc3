use super::*;
use crate::scene::file::parse_scene;
use glam::DVec3;

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-9
}

/// A shot of `text` (a scene file in `dir`), with `--frames`.
fn shot_in(dir: &Path, text: &str, frames: Option<&str>) -> Result<Shot> {
    let desc = parse_scene(text, "shot.toml", dir, &[])?;
    Shot::new(desc, ShotOptions { frames: frames.map(|f| Frames::parse(f).unwrap()), ..Default::default() })
}

const WAVES: &str = "[surface.waves]\nresolution = 8\n";

#[test]
fn camera_keys_are_interpolated_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[shot]\nframes = \"1-9\"\n[camera]\nlook_at = [0, 0, -10]\n\
         [[camera.keys]]\nframe = 9\nposition = [8, -4, 0]\nvertical_fov_deg = 30\n\
         [[camera.keys]]\nframe = 1\nposition = [0, -4, 0]\nvertical_fov_deg = 60\n{WAVES}"
    );
    let shot = shot_in(dir.path(), &text, None).unwrap();
    // Two keys: the smoothstep between them. Frame 3: t = 1/4, 3t² − 2t³ = 0.15625.
    let c = shot.frame(3).unwrap().camera;
    assert!(close(c.position, DVec3::new(8.0 * 0.15625, -4.0, 0.0)), "{}", c.position);
    assert!((c.vertical_fov_deg - (60.0 - 30.0 * 0.15625)).abs() < 1e-9);
    assert_eq!(c.look_at, DVec3::new(0.0, 0.0, -10.0), "not keyed: as in [camera]");
    // Held outside the keys.
    assert!(close(shot.frame(20).unwrap().camera.position, DVec3::new(8.0, -4.0, 0.0)));
}

#[test]
fn a_chan_camera_gives_each_frame_its_line_in_units() {
    let dir = tempfile::tempdir().unwrap();
    // Frame 2: 30° up, 90° to the left (ZXY): the view (−cos 30, sin 30, 0); in cm.
    std::fs::write(dir.path().join("cam.chan"), "1 0 -400 0 0 0 0 45\n2 100 -500 200 30 90 0 40\n").unwrap();
    let text = format!("units = \"cm\"\n[shot]\nframes = \"1-2\"\n[camera]\nchan = \"cam.chan\"\n{WAVES}");
    let shot = shot_in(dir.path(), &text, None).unwrap();
    let c = shot.frame(2).unwrap().camera;
    assert!(close(c.position, DVec3::new(1.0, -5.0, 2.0)), "{}", c.position);
    let view = (c.look_at - c.position).normalize();
    assert!(close(view, DVec3::new(-(30f64.to_radians().cos()), 0.5, 0.0)), "{view}");
    assert_eq!(c.vertical_fov_deg, 40.0);
    assert!(close(shot.frame(1).unwrap().camera.position, DVec3::new(0.0, -4.0, 0.0)));
    // Another rotation order turns the same line into another view.
    let yxz = text.replace("chan = ", "rotation_order = \"YXZ\"\nchan = ");
    let c = shot_in(dir.path(), &yxz, None).unwrap().frame(2).unwrap().camera;
    assert!(close((c.look_at - c.position).normalize(), DVec3::NEG_X));
    // A bad line names the file and line, when the shot is prepared.
    std::fs::write(dir.path().join("cam.chan"), "1 0 -400 0 0 0 0\n2 0 -400 0 0 0\n").unwrap();
    let e = shot_in(dir.path(), &text, None).unwrap_err().to_string();
    assert!(e.contains("cam.chan:2: expected 7 or 8 columns"), "{e}");
}

#[test]
fn an_obj_sequence_is_checked_for_every_frame_first() {
    let dir = tempfile::tempdir().unwrap();
    let grid = "v -1 0 -1\nv 1 0 -1\nv 0 0 1\nf 1 3 2\n";
    for f in [1, 2, 4] {
        std::fs::write(dir.path().join(format!("sea.{f:04}.obj")), grid).unwrap();
    }
    for pattern in ["sea.####.obj", "sea.%04d.obj", "sea.{frame:04}.obj"] {
        let text = format!("[shot]\nframes = \"1-4\"\n[surface]\nobj = \"{pattern}\"\n");
        let e = shot_in(dir.path(), &text, None).unwrap_err().to_string();
        assert!(e.starts_with("frame 3: ") && e.contains("sea.0003.obj"), "{pattern}: {e}");
        let shot = shot_in(dir.path(), &text, Some("1-2,4")).unwrap();
        assert_eq!(shot.frame(4).unwrap().surface, SurfaceDesc::Obj(dir.path().join("sea.0004.obj")));
    }
    // A `#` or braces in a folder's name are no field.
    let odd = dir.path().join("shot#3 {a}");
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::write(odd.join("sea.obj"), grid).unwrap();
    let still = shot_in(&odd, "[surface]\nobj = \"sea.obj\"\n", None).unwrap();
    assert_eq!(still.frame(1).unwrap().surface, SurfaceDesc::Obj(odd.join("sea.obj")));
}

#[test]
fn the_ocean_moves_with_the_frame_and_a_still_stays_at_its_time() {
    let dir = tempfile::tempdir().unwrap();
    let ocean = "[surface.ocean]\nresolution = 16\ntime = 2.0\n";
    let shot = shot_in(dir.path(), &format!("[shot]\nframes = \"1-48\"\nfps = 24\n{ocean}"), None).unwrap();
    let SurfaceDesc::Ocean(o) = shot.frame(12).unwrap().surface else { panic!() };
    assert_eq!(o.time, 2.5);
    let still = shot_in(dir.path(), ocean, None).unwrap();
    assert!(still.still);
    let SurfaceDesc::Ocean(o) = still.frame(1).unwrap().surface else { panic!() };
    assert_eq!(o.time, 2.0);
    assert_eq!(still.output(1), PathBuf::from(STILL_OUTPUT));
}

#[test]
fn outputs_follow_the_pattern_and_the_version() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("[shot]\nframes = \"1-3\"\nasset = \"shafts\"\nversion = 2\n{WAVES}");
    let shot = shot_in(dir.path(), &text, None).unwrap();
    assert_eq!(shot.output(3), dir.path().join("renders/shafts/v002/shafts_v002.0003.exr"));
    assert_eq!(shot.preview(3), None);
    let next = text.replace("version = 2", "version = \"next\"\npreview = true");
    std::fs::create_dir_all(dir.path().join("renders/shafts/v004")).unwrap();
    let shot = shot_in(dir.path(), &next, None).unwrap();
    assert_eq!(shot.version, 5);
    assert_eq!(shot.preview(1), Some(dir.path().join("renders/shafts/v005/shafts_v005.0001.png")));
    // A range needs the frame in the name.
    let one = text.replace("version = 2", "output = \"all.exr\"");
    let e = shot_in(dir.path(), &one, None).unwrap_err().to_string();
    assert!(e.contains("shot.output `all.exr` names one file") && e.contains("3 frames"), "{e}");
    assert!(shot_in(dir.path(), &one, Some("2")).is_ok(), "one frame may have one name");
    assert_eq!(tile_path(Path::new("a/x.0042.exr"), 3, 8), PathBuf::from("a/x.0042.tile3of8.exr"));
    // The deep image may not be the EXR.
    let same = text.replace("version = 2", "output = \"f.{frame}.exr\"\ndeep_output = \"f.{frame}.exr\"");
    assert!(shot_in(dir.path(), &same, None).unwrap_err().to_string().contains("is the EXR output too"));
}

#[test]
fn bad_shot_keys_name_the_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let err = |text: &str| shot_in(dir.path(), text, None).unwrap_err().to_string();
    let e = err(&format!("[shot]\nframes = \"10-1\"\n{WAVES}"));
    assert!(e.starts_with("shot.toml:2:1: shot.frames: `10-1`: the last frame comes before the first"), "{e}");
    let e = err(&format!("units = \"furlong\"\n{WAVES}"));
    assert!(e.starts_with("shot.toml:1:1: units: unknown unit \"furlong\""), "{e}");
    let e = err(&format!("[camera]\n[[camera.keys]]\nframe = 3\n[[camera.keys]]\nframe = 3\n{WAVES}"));
    assert!(e.starts_with("shot.toml:5:1: camera.keys[1].frame: camera.keys: frame 3 is keyed twice"), "{e}");
    let e = err(&format!("[[camera.keys]]\nposition = [0, -1, 0]\n{WAVES}"));
    assert!(e.contains("camera.keys[0].frame: every key needs its frame"), "{e}");
    let e = err(&format!("[[sun.keys]]\nframe = 1\nelevation = 3\n{WAVES}"));
    assert!(e.starts_with("shot.toml:3:1: sun.keys[0].elevation: unknown key (did you mean `elevation_deg`?)"), "{e}");
    let e = err(&format!("[shot]\noutput = \"r/{{asset}}.{{fram}}.exr\"\n{WAVES}"));
    assert!(e.contains("shot.output") && e.contains("unknown field `{fram}`"), "{e}");
    let e = err(&format!("[camera]\nrotation_order = \"XXZ\"\n{WAVES}"));
    assert!(e.contains("camera.rotation_order: expected one of XYZ"), "{e}");
}

#[test]
fn sun_keys_turn_the_sun() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[shot]\nframes = \"1-3\"\n[[sun.keys]]\nframe = 1\nelevation_deg = 90\nirradiance = 2\n\
         [[sun.keys]]\nframe = 3\ndirection = [1, -1, 0]\n{WAVES}"
    );
    let shot = shot_in(dir.path(), &text, None).unwrap();
    let s1 = shot.frame(1).unwrap().sun;
    assert!(close(s1.direction, DVec3::NEG_Y) && s1.irradiance == DVec3::splat(2.0));
    // Halfway: the mean of the two unit directions, renormalised.
    let half = (DVec3::NEG_Y + DVec3::new(1.0, -1.0, 0.0).normalize()).normalize();
    assert!(close(shot.frame(2).unwrap().sun.direction, half));
    assert!(close(shot.frame(3).unwrap().sun.direction, DVec3::new(1.0, -1.0, 0.0).normalize()));
}
