//! What an interactive preview needs beyond [`super::render_rows_in`]: a draft of the view
//! at a fraction of its resolution, shown at once, and the full image in bands that stop
//! when the scene changes under them (`sunshaft render --preview`).
//!
//! The exact renderer's cost is set by the beams each ray crosses, not by the surface's
//! size on screen (BENCHMARKS.md, issue 18): on the production surface a 480×270 image
//! takes seconds on two cores, and a draft at a quarter of its width and height a
//! sixteenth of that. The draft is the same renderer through a smaller camera (the same
//! view, one sample a pixel), not an approximation of the physics.

use super::{TILE, render_rows_in};
use crate::Result;
use crate::output::Image;
use crate::scene::Scene;

/// `scene`'s view at 1/`factor` of its width and height (rounded up; one sample a pixel),
/// on the beams and finder `scene` already holds ([`Scene::with_camera`]), each of its
/// pixels filling a block of an image of the full size ([`Image::resized_nearest`]).
/// `None` where `factor` is 1 (nothing to gain) or where the kept beams do not serve the
/// smaller camera ([`Scene::serves`]: preparing them again would cost more than the
/// draft saves).
pub fn draft(pool: &rayon::ThreadPool, scene: &Scene, factor: usize) -> Result<Option<Image>> {
    let camera = &scene.desc.camera;
    if factor <= 1 {
        return Ok(None);
    }
    let small = crate::scene::CameraDesc {
        width: camera.width.div_ceil(factor),
        height: camera.height.div_ceil(factor),
        spp: 1,
        ..camera.clone()
    };
    if !scene.serves(&small) {
        return Ok(None);
    }
    let small = scene.with_camera(small)?;
    let (image, _) = render_rows_in(pool, &small, 0..small.camera.height, &|_, _| {})?;
    Ok(Some(image.resized_nearest(camera.width, camera.height)))
}

/// The rows of one band of [`render_unless`]: four tiles tall (on the production view at
/// 480×270, a fifth of the image: a change waits at most that long).
const BAND_ROWS: usize = 4 * TILE;

/// The whole image, rendered in bands of rows, asking `changed` before each band after the
/// first: `None` as soon as it says yes (the caller starts over with the new scene). The
/// pixels are those of [`super::render`], bit for bit (bands start at whole tiles).
pub fn render_unless(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    changed: &mut dyn FnMut() -> bool,
) -> Result<Option<Image>> {
    let (width, height) = (scene.camera.width, scene.camera.height);
    let mut image = Image { width, height, pixels: Vec::with_capacity(width * height) };
    for top in (0..height).step_by(BAND_ROWS) {
        if top > 0 && changed() {
            return Ok(None);
        }
        let (band, _) = render_rows_in(pool, scene, top..(top + BAND_ROWS).min(height), &|_, _| {})?;
        image.pixels.extend_from_slice(&band.pixels);
    }
    Ok(Some(image))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::file::parse_scene;

    fn scene(extra: &str) -> Scene {
        let text = format!(
            "[camera]\nwidth = 40\nheight = 70\nposition = [0, -3, 0]\nlook_at = [0, -2, -2]\n{extra}\
             [surface.waves]\nresolution = 16\nsize = 20\n"
        );
        let desc = parse_scene(&text, "preview-test.toml", std::path::Path::new("."), &[]).expect("parses");
        Scene::load(desc).expect("prepares")
    }

    fn pool() -> rayon::ThreadPool {
        super::super::thread_pool(2).expect("threads")
    }

    #[test]
    fn the_bands_make_the_whole_image_and_a_change_stops_them() {
        let (scene, pool) = (scene(""), pool());
        let whole = super::super::render_rows_in(&pool, &scene, 0..70, &|_, _| {}).unwrap().0;
        let mut asked = 0;
        let banded = render_unless(&pool, &scene, &mut || {
            asked += 1;
            false
        })
        .unwrap()
        .expect("no change");
        assert!(banded.pixels == whole.pixels && banded.height == 70 && banded.width == 40);
        // 70 rows are two bands of 64 and 6: asked once, between them.
        assert_eq!(asked, 1);
        assert!(render_unless(&pool, &scene, &mut || true).unwrap().is_none());
    }

    #[test]
    fn a_draft_is_the_view_through_a_smaller_camera() {
        let pool = pool();
        // Two samples a pixel in the scene; the draft takes one.
        let scene = scene("spp = 2\n");
        assert!(draft(&pool, &scene, 1).unwrap().is_none());
        let got = draft(&pool, &scene, 3).unwrap().expect("the beams serve a smaller camera");
        assert_eq!((got.width, got.height), (40, 70));
        // The same view through a 14×24 camera (40/3 and 70/3 rounded up), one sample a
        // pixel: on the kept beams bit for bit; prepared afresh for that camera, within
        // what keeping beams cut off deeper may change (`Scene::with_camera`).
        let small = crate::scene::CameraDesc { width: 14, height: 24, spp: 1, ..scene.desc.camera.clone() };
        let kept = scene.with_camera(small.clone()).unwrap();
        let fresh = self::scene("spp = 1\n").with_camera(small).unwrap();
        let render = |s: &Scene| super::super::render_rows_in(&pool, s, 0..24, &|_, _| {}).unwrap().0;
        let (kept, fresh) = (render(&kept), render(&fresh));
        let peak = fresh.pixels.iter().flatten().fold(0f32, |m, &x| m.max(x));
        assert!(peak > 0.0, "a lit view");
        for j in 0..70 {
            for i in 0..40 {
                let at = (j * 24 / 70) * 14 + i * 14 / 40;
                let (a, b) = (got.pixels[j * 40 + i], fresh.pixels[at]);
                assert_eq!(a, kept.pixels[at], "pixel ({i}, {j})");
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() <= 1e-3 * peak, "pixel ({i}, {j}): {a:?} against {b:?}");
                }
            }
        }
    }
}
