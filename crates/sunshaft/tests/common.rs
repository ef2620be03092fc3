//! Shared helpers of the library's integration tests.
#![allow(dead_code)]

use glam::DVec3;
use sunshaft::scene::{Model, Scene, SceneDesc, file};
use sunshaft::surface::Mesh;

/// A flat square surface at y = 0, `half` metres each way, `n`×`n` cells.
pub fn flat_mesh(half: f64, n: usize) -> Mesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let x = -half + 2.0 * half * i as f64 / n as f64;
            let z = -half + 2.0 * half * j as f64 / n as f64;
            positions.push(DVec3::new(x, 0.0, z));
        }
    }
    let mut triangles = Vec::new();
    let v = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            triangles.push([v(i, j), v(i, j + 1), v(i + 1, j)]);
            triangles.push([v(i + 1, j), v(i, j + 1), v(i + 1, j + 1)]);
        }
    }
    Mesh { normals: vec![DVec3::Y; positions.len()], positions, triangles }
}

/// The default scene with `overrides`.
pub fn desc(overrides: &[&str]) -> SceneDesc {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    file::default_scene(&o).expect("valid overrides")
}

/// A prepared scene over `mesh`.
pub fn scene(d: SceneDesc, mesh: &Mesh) -> Scene {
    Scene::prepare(d, mesh).expect("a valid scene")
}

/// Relative difference, per channel, with a floor.
pub fn rel(a: DVec3, b: DVec3) -> f64 {
    ((a - b).abs() / b.abs().max(DVec3::splat(1e-300))).max_element()
}

pub fn model_name(m: Model) -> &'static str {
    match m {
        Model::Physical => "physical",
        Model::Thesis => "thesis",
    }
}

/// Says on stderr, past the test harness's capture (which takes only `eprintln!`), that a
/// test skipped something this machine lacks.
pub fn skipped(what: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "SKIPPED: {what}");
}
