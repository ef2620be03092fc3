//! `cargo bench -p sunshaft`: the pieces of a frame on their own (divan). The whole
//! production frame, the thesis-method ratio and the scaling are `sunshaft bench`
//! (BENCHMARKS.md).

use divan::{Bencher, black_box};
use sunshaft::render::render;
use sunshaft::scene::{Scene, file};
use sunshaft::surface::ocean::{self, OceanDesc};

fn main() {
    divan::main();
}

/// The production frame's settings (issue 4) at `width`×`height`, as default-scene overrides.
fn production(width: usize, height: usize, resolution: usize) -> Vec<String> {
    [
        format!("surface.ocean.resolution={resolution}"),
        "surface.ocean.size=64".into(),
        "surface.ocean.tiles=[1, 1]".into(),
        "camera.position=[0, -12, 0]".into(),
        "camera.look_at=[0, -11.5, -0.8660254037844386]".into(),
        format!("camera.width={width}"),
        format!("camera.height={height}"),
    ]
    .into()
}

/// One frame of the FFT ocean at 256² (131,072 triangles): spectrum, FFTs, mesh.
#[divan::bench(sample_count = 10)]
fn ocean_256(bencher: Bencher) {
    let desc = OceanDesc { resolution: 256, ..OceanDesc::default() };
    bencher.bench(|| {
        let spectrum = ocean::OceanSpectrum::new(&desc);
        ocean::ocean_mesh(&ocean::evaluate(&spectrum, &desc, 0.0), [1, 1])
    });
}

/// Preparing the production scene: beams and BVH over 131,072 triangles.
#[divan::bench(sample_count = 5)]
fn prepare_131k(bencher: Bencher) {
    let desc = file::default_scene(&production(16, 9, 256)).unwrap();
    let mut warnings = Vec::new();
    let mesh = sunshaft::scene::load_mesh(&desc.surface, desc.units, &mut warnings).unwrap();
    bencher.bench(|| Scene::prepare(desc.clone(), &mesh).unwrap());
}

/// 1,000 view rays of the production frame (physical model), one thread, through the
/// renderer's tile loop (so on the SIMD version of the ray path that the CPU runs).
#[divan::bench(sample_count = 5)]
fn rays_131k(bencher: Bencher) {
    let scene = Scene::load(file::default_scene(&production(40, 25, 256)).unwrap()).unwrap();
    bencher.bench_local(|| black_box(render(&scene, 1, &|_, _| {}).unwrap()));
}

/// A reduced frame (8,192 triangles, 160×90), all threads.
#[divan::bench(sample_count = 5)]
fn frame_8k_160x90(bencher: Bencher) {
    let scene = Scene::load(file::default_scene(&production(160, 90, 64)).unwrap()).unwrap();
    bencher.bench(|| render(&scene, 0, &|_, _| {}).unwrap());
}
