//! Deep images against two other ways of computing the same light:
//!
//! - **Flattening**: a pixel's samples sum to the flat render's pixel.
//! - **Holdout**: the light a deep pixel keeps in front of an opaque card at depth z (the
//!   samples in front whole, the straddling one split linearly) equals a render whose view
//!   rays end at z (`camera.far`), up to what the deep image cannot know: how the light of
//!   the stretches that straddle z is spread inside them (each stretch's light is taken as
//!   even over its depth). That bound is computed from the ray's own stretches (the scalar
//!   tracer), so the test fails if a sample is misplaced in depth, mis-weighted or lost.

mod common;

use sunshaft::deep::{DeepSettings, Depth, Sample, flatten, holdout};
use sunshaft::render::deep::render_deep_rows_in;
use sunshaft::render::{Tracer, render_rows_in, thread_pool};
use sunshaft::scene::Scene;

const SIZE: [&str; 2] = ["camera.width=24", "camera.height=16"];

fn scene(extra: &[&str]) -> Scene {
    let mut o: Vec<&str> = vec!["surface.ocean.resolution=32", "surface.ocean.tiles=[1, 1]", "surface.ocean.size=16"];
    o.extend_from_slice(&SIZE);
    o.extend_from_slice(extra);
    Scene::load(common::desc(&o)).expect("a valid scene")
}

/// The deep pixels of the whole image, row-major.
fn deep_pixels(scene: &Scene, max_samples: usize, z: Depth) -> (Vec<[f32; 3]>, Vec<Vec<Sample>>) {
    let pool = thread_pool(2).unwrap();
    let settings = DeepSettings { z, max_samples, ..DeepSettings::default() };
    let (image, rows, _) = render_deep_rows_in(&pool, scene, 0..scene.camera.height, &settings).unwrap();
    let mut pixels = Vec::new();
    for (counts, samples) in rows.counts.iter().zip(&rows.samples) {
        let mut at = 0;
        for &n in counts {
            pixels.push(samples[at..at + n as usize].to_vec());
            at += n as usize;
        }
    }
    (image.pixels, pixels)
}

#[test]
fn deep_pixels_flatten_to_the_flat_render() {
    let scene = scene(&[]);
    let pool = thread_pool(2).unwrap();
    let (flat, _) = render_rows_in(&pool, &scene, 0..scene.camera.height, &|_, _| {}).unwrap();
    let peak = flat.pixels.iter().flat_map(|p| p.iter().copied()).fold(0.0f32, f32::max);
    assert!(peak > 0.0);
    for max in [0, 8, 1] {
        let (deep_flat, pixels) = deep_pixels(&scene, max, Depth::Planar);
        for (k, (samples, want)) in pixels.iter().zip(&flat.pixels).enumerate() {
            assert!(max == 0 || samples.len() <= max, "pixel {k}: {} samples", samples.len());
            let sum = flatten(samples);
            for c in 0..3 {
                // Samples are f32: the sum holds to f32 rounding of the pixel's light.
                assert!(
                    (sum[c] - f64::from(want[c])).abs() <= 1e-5 * f64::from(peak),
                    "max {max}, pixel {k}: {sum:?} vs {want:?}"
                );
                assert!((deep_flat[k][c] - want[c]).abs() <= 1e-6 * peak, "the deep pass's flat pixel {k}");
            }
        }
    }
}

#[test]
fn a_holdout_equals_a_render_that_ends_at_the_card() {
    let scene = scene(&[]);
    let pool = thread_pool(2).unwrap();
    let all = deep_pixels(&scene, 0, Depth::Planar).1;
    let merged = deep_pixels(&scene, 8, Depth::Planar).1;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let forward = scene.camera.forward();
    let mut tracer = Tracer::default();
    let mut checked = 0;
    for z in [0.5, 2.0, 4.0, 7.0, 12.0] {
        let far = self::scene(&[&format!("camera.far={z}")]);
        let (cut, _) = render_rows_in(&pool, &far, 0..h, &|_, _| {}).unwrap();
        for j in 0..h {
            for i in 0..w {
                let k = j * w + i;
                let want = cut.pixels[k];
                // What the deep image cannot know: the light of the ray's stretches across z.
                let ray = scene.ray(scene.camera.direction(i, j, 0.5, 0.5));
                let r = z / ray.dir.dot(forward);
                let mut straddling = [0.0f64; 3];
                tracer.trace(&scene, &ray, |_, c| {
                    if c.span.a < r && r < c.span.b {
                        for (total, v) in straddling.iter_mut().zip(c.value.to_array()) {
                            *total += v;
                        }
                    }
                });
                let pixel: f64 = flatten(&all[k]).iter().sum();
                let kept = holdout(&all[k], z);
                let share = merged[k]
                    .iter()
                    .filter(|s| f64::from(s.z) < z && z < f64::from(s.z_back))
                    .map(|s| s.rgb.iter().map(|&c| f64::from(c)).sum::<f64>())
                    .sum::<f64>();
                let kept_merged = holdout(&merged[k], z);
                for c in 0..3 {
                    let slack = 1e-5 * pixel.max(1e-9);
                    let off = (kept[c] - f64::from(want[c])).abs();
                    assert!(
                        off <= straddling[c] + slack,
                        "z {z}, pixel ({i}, {j}), channel {c}: off by {off} > {}",
                        straddling[c]
                    );
                    let off = (kept_merged[c] - f64::from(want[c])).abs();
                    assert!(off <= straddling[c] + share + slack, "merged, z {z}, pixel ({i}, {j}): off by {off}");
                }
                checked += usize::from(want.iter().any(|&v| v > 0.0) && kept.iter().any(|&v| v > 0.0));
            }
        }
    }
    assert!(checked > w * h, "too few lit pixels checked ({checked})");
}

#[test]
fn ray_depth_is_planar_depth_over_the_cosine() {
    let scene = scene(&[]);
    let planar = deep_pixels(&scene, 0, Depth::Planar).1;
    let along = deep_pixels(&scene, 0, Depth::Ray).1;
    let w = scene.camera.width;
    for (k, (p, r)) in planar.iter().zip(&along).enumerate() {
        let dir = scene.camera.direction(k % w, k / w, 0.5, 0.5);
        let cos = dir.dot(scene.camera.forward());
        assert!(cos < 1.0);
        // The same light in front of every card: at planar depth z, ray depth z / cos.
        let total: f64 = flatten(p).iter().sum();
        for z in [0.3, 1.0, 2.5, 5.0, 9.0, 15.0] {
            let (a, b) = (holdout(p, z), holdout(r, z / cos));
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() <= 1e-5 * total.max(1e-9), "pixel {k}, z {z}: {a:?} vs {b:?}");
            }
        }
    }
}
