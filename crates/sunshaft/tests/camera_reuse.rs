//! `Scene::with_camera`: a new camera on the beams and finder already built. Each test
//! compares it with a scene prepared from scratch for the same camera (two ways to one
//! image), and checks whether the beams were shared or built again.

mod common;

use common::desc;
use glam::DVec3;
use std::sync::Arc;
use sunshaft::render::render;
use sunshaft::scene::{CameraDesc, Scene};

/// The production frame's view (looking up toward the sun), small: every view ray rises,
/// so the beams end at the camera's height.
fn looking_up() -> Vec<&'static str> {
    vec![
        "surface.ocean.resolution=32",
        "surface.ocean.size=24",
        "camera.position=[0, -6, 0]",
        "camera.look_at=[0, -5.5, -0.866]",
        "camera.width=48",
        "camera.height=27",
    ]
}

fn pixels(scene: &Scene) -> Vec<[f32; 3]> {
    render(scene, 1, &|_, _| {}).expect("renders").pixels
}

fn camera(base: &Scene, position: DVec3, look_at: DVec3) -> CameraDesc {
    CameraDesc { position, look_at, ..base.desc.camera.clone() }
}

/// A scene prepared from scratch with `cam`.
fn fresh(base: &Scene, cam: &CameraDesc) -> Scene {
    let mut d = base.desc.clone();
    d.camera = cam.clone();
    Scene::load(d).expect("a valid scene")
}

#[test]
fn turning_the_camera_shares_the_beams_and_gives_the_same_bits() {
    let base = Scene::load(desc(&looking_up())).expect("a valid scene");
    let cam = camera(&base, DVec3::new(0.0, -6.0, 0.0), DVec3::new(0.4, -5.4, -0.8));
    let turned = base.with_camera(cam.clone()).expect("a valid camera");
    assert!(Arc::ptr_eq(&turned.beams, &base.beams) && Arc::ptr_eq(&turned.accel, &base.accel));
    let (got, want) = (pixels(&turned), pixels(&fresh(&base, &cam)));
    assert_ne!(got, pixels(&base), "the view did change");
    assert_eq!(got, want, "same floor: the same image bit for bit");
    assert!(got.iter().flatten().any(|&v| v > 0.0), "light in view");
}

#[test]
fn a_camera_moved_up_shares_the_beams_and_agrees_to_rounding() {
    let base = Scene::load(desc(&looking_up())).expect("a valid scene");
    let cam = camera(&base, DVec3::new(0.5, -4.0, 0.3), DVec3::new(0.5, -3.5, -0.566));
    let moved = base.with_camera(cam.clone()).expect("a valid camera");
    assert!(Arc::ptr_eq(&moved.beams, &base.beams), "the old beams reach deep enough");
    let (got, want) = (pixels(&moved), pixels(&fresh(&base, &cam)));
    let peak = want.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    assert!(peak > 0.0);
    let worst = got.iter().flatten().zip(want.iter().flatten()).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(worst <= 1e-6 * peak, "largest difference {worst} of peak {peak}");
}

#[test]
fn a_camera_moved_down_gets_new_beams_and_the_fresh_image() {
    let base = Scene::load(desc(&looking_up())).expect("a valid scene");
    let cam = camera(&base, DVec3::new(0.0, -9.0, 0.0), DVec3::new(0.0, -8.5, -0.866));
    let moved = base.with_camera(cam.clone()).expect("a valid camera");
    assert!(!Arc::ptr_eq(&moved.beams, &base.beams), "the old beams end above what it sees");
    assert!(moved.view_floor < base.view_floor);
    assert_eq!(pixels(&moved), pixels(&fresh(&base, &cam)));
}

#[test]
fn a_camera_above_the_water_is_refused() {
    let base = Scene::load(desc(&looking_up())).expect("a valid scene");
    let cam = camera(&base, DVec3::new(0.0, 3.0, 0.0), DVec3::new(0.0, 2.0, -1.0));
    let err = base.with_camera(cam).expect_err("above the surface").to_string();
    assert!(err.contains("camera.position"), "{err}");
}

/// A rebuilt scene (the camera moved down) says what a fresh one says, once: the mesh's
/// remarks are not repeated by each rebuild.
#[test]
fn a_rebuilt_scene_warns_as_a_fresh_one() {
    let mut mesh = common::flat_mesh(10.0, 8);
    mesh.triangles.push([0, 0, 1]);
    let d = desc(&["camera.position=[0, -3, 0]", "camera.look_at=[0, -2, -2]", "camera.width=24", "camera.height=14"]);
    let base = Scene::prepare(d.clone(), &mesh).expect("a valid scene");
    let mut cam = d.camera.clone();
    cam.position.y = -5.0;
    cam.look_at.y = -4.0;
    let mut moved = base.with_camera(cam.clone()).expect("a valid camera");
    moved = moved
        .with_camera(CameraDesc { position: DVec3::new(0.0, -6.0, 0.0), look_at: DVec3::new(0.0, -5.0, -2.0), ..cam })
        .expect("a valid camera");
    assert!(!Arc::ptr_eq(&moved.beams, &base.beams));
    let mut fresh_desc = d;
    fresh_desc.camera = moved.desc.camera.clone();
    let fresh = Scene::prepare(fresh_desc, &mesh).expect("a valid scene");
    assert_eq!(moved.warnings, fresh.warnings);
    assert_eq!(moved.warnings.iter().filter(|w| w.contains("zero-area")).count(), 1, "{:?}", moved.warnings);
}
