//! Degenerate geometry and limit cases (issue: reliability): zero-area, sliver, duplicate and
//! inverted triangles, coincident vertices, a camera exactly on a beam's side or corner, the
//! sun straight down, `ior = 1`. Each renders a finite, non-negative image, and what was
//! skipped is counted in a warning.

mod common;

use common::*;
use glam::DVec3;
use sunshaft::render::render;
use sunshaft::surface::Mesh;

const SMALL: &[&str] = &["camera.width=48", "camera.height=27", "camera.position=[0.3, -3, 1]"];

fn check_image(scene: &sunshaft::scene::Scene, what: &str) -> f64 {
    let image = render(scene, 2, &|_, _| {}).unwrap();
    let mut sum = 0.0;
    for p in &image.pixels {
        for c in p {
            assert!(c.is_finite() && *c >= 0.0, "{what}: a pixel is {p:?}");
            sum += f64::from(*c);
        }
    }
    sum
}

fn with_overrides(extra: &[&str]) -> sunshaft::scene::SceneDesc {
    let all: Vec<&str> = SMALL.iter().chain(extra).copied().collect();
    desc(&all)
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let clean = flat_mesh(6.0, 12);
    let clean_sum = check_image(&scene(with_overrides(&[]), &clean), "clean");
    let mut mesh = clean.clone();
    let n = mesh.positions.len() as u32;
    let p = |m: &Mesh, i: u32| m.positions[i as usize];
    // Zero area: three points on a line; a triangle through two coincident vertices (a new
    // vertex at the place of vertex 5).
    mesh.positions.extend([DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(2.0, 0.0, 0.0)]);
    mesh.positions.push(p(&mesh, 5));
    mesh.normals.extend([DVec3::Y; 4]);
    mesh.triangles.push([n, n + 1, n + 2]);
    mesh.triangles.push([5, n + 3, 6]);
    // Duplicates: one repeated by index, one by position through the coincident vertex.
    let first = mesh.triangles[0];
    mesh.triangles.push(first);
    let with_5 = *clean.triangles.iter().find(|t| t.contains(&5)).unwrap();
    mesh.triangles.push(with_5.map(|i| if i == 5 { n + 3 } else { i }));
    let skipped = scene(with_overrides(&[]), &mesh);
    assert!(skipped.warnings.iter().any(|w| w.contains("skipped 2 zero-area triangle(s)")), "{:?}", skipped.warnings);
    assert!(skipped.warnings.iter().any(|w| w.contains("skipped 2 duplicate triangle(s)")), "{:?}", skipped.warnings);
    let sum = check_image(&skipped, "with degenerate triangles");
    assert!((sum - clean_sum).abs() <= 1e-9 * clean_sum, "skipped triangles changed the light: {sum} vs {clean_sum}");

    // Inverted: every triangle wound the other way, the normals pointing down: the same
    // surface, the same light.
    let mut inverted = clean.clone();
    inverted.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    inverted.normals.iter_mut().for_each(|n| *n = -*n);
    let sum = check_image(&scene(with_overrides(&[]), &inverted), "inverted");
    assert!((sum - clean_sum).abs() <= 1e-9 * clean_sum, "inverted: {sum} vs {clean_sum}");

    // Slivers: a cell cut into a needle of width 1e-7 and the rest.
    let mut sliver = clean.clone();
    let a = sliver.positions.len() as u32;
    sliver.positions.extend([DVec3::new(-6.0, 0.0, 6.0), DVec3::new(6.0, 0.0, 6.0 - 1e-7), DVec3::new(6.0, 0.0, 6.0)]);
    sliver.normals.extend([DVec3::Y; 3]);
    sliver.triangles.push([a, a + 1, a + 2]);
    check_image(&scene(with_overrides(&[]), &sliver), "sliver");
}

#[test]
fn a_camera_on_a_beam_side_or_corner_sees_finite_light() {
    // Sun straight down: the beams are vertical prisms over the cells, so a camera below a
    // grid vertex is on the corner of six beams, and one below an edge on two beam sides.
    let mesh = flat_mesh(6.0, 12);
    for position in ["[0, -3, 0]", "[0.5, -3, 0]", "[0, -3, 0.25]", "[1, -1e-9, 1]"] {
        let pos = format!("camera.position={position}");
        let d = desc(&["camera.width=48", "camera.height=27", &pos, "sun.direction=[0, -1, 0]"]);
        let sum = check_image(&scene(d, &mesh), position);
        assert!(sum > 0.0, "{position}: no light");
    }
}

#[test]
fn the_sun_straight_down_and_ior_one_render() {
    let mesh = flat_mesh(6.0, 12);
    for extra in [&["sun.direction=[0, -1, 0]"][..], &["water.ior=1"], &["water.ior=1", "sun.direction=[0.3, -1, 0.2]"]]
    {
        let sum = check_image(&scene(with_overrides(extra), &mesh), &format!("{extra:?}"));
        assert!(sum > 0.0, "{extra:?}: no light");
    }
}
