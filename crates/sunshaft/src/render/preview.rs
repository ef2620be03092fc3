//! What an interactive preview needs beyond [`super::render_rows_in`]: a draft of the view
//! at a fraction of its resolution, shown at once, and the full image in bands that stop
//! when the scene changes under them (`sunshaft render --preview`).
//!
//! The exact renderer's cost is set by the beams each ray crosses, not by the surface's
//! size on screen (BENCHMARKS.md, issue 18): on the production surface a 480×270 image
//! takes seconds on two cores, and a draft at a quarter of its width and height about a
//! sixth of that (its packets' rays lie further apart, so fewer of them cross each beam a
//! packet tests). The draft is the same renderer through a smaller camera (the same view,
//! one sample a pixel), not an approximation of the physics.

use super::{TILE, render_rows_in};
use crate::Result;
use crate::output::Image;
use crate::scene::Scene;

/// `scene`'s view at 1/`factor` of its width and height (rounded down, at least one pixel;
/// one sample a pixel), on the beams and finder `scene` already holds
/// ([`Scene::with_camera`]), each of its pixels filling the block of full pixels it was
/// rendered for ([`draft_camera`]; the full pixels in the margin it leaves take the nearest
/// draft pixel). `None` where `factor` is 1 (nothing to gain) or where the kept beams do not
/// serve the smaller camera ([`Scene::serves`]: only an image smaller than `factor` can make
/// the draft see more than the image; preparing the beams again would cost more than the
/// draft saves).
pub fn draft(pool: &rayon::ThreadPool, scene: &Scene, factor: usize) -> Result<Option<Image>> {
    let camera = &scene.desc.camera;
    if factor <= 1 {
        return Ok(None);
    }
    let small = draft_camera(camera, factor);
    if !scene.serves(&small) {
        return Ok(None);
    }
    let small = scene.with_camera(small)?;
    let (image, _) = render_rows_in(pool, &small, 0..small.camera.height, &|_, _| {})?;
    // Full pixel x lies in draft column ⌊(x + ½ + o)/N⌋, o = (W'N − W)/2 the draft's
    // overhang on each side (negative: the margin it leaves), clamped to [0, W'), and so for
    // rows. (Sizes are at most 65,536: no overflow in i64.)
    let at = |x: usize, full: usize, draft: usize| {
        let k = (2 * x as i64 + 1 + (draft * factor) as i64 - full as i64).div_euclid(2 * factor as i64);
        k.clamp(0, draft as i64 - 1) as usize
    };
    let (width, height) = (camera.width, camera.height);
    let mut pixels = Vec::with_capacity(width * height);
    for y in 0..height {
        let row = at(y, height, image.height) * image.width;
        pixels.extend((0..width).map(|x| image.pixels[row + at(x, width, image.width)]));
    }
    Ok(Some(Image { width, height, pixels }))
}

/// The draft's camera: W' = ⌊W/N⌋ by H' = ⌊H/N⌋ pixels (at least one), one sample each,
/// whose pixels are N of `camera`'s wide: its field of view covers H'N of the full image's
/// rows and (at its aspect W'/H') W'N of its columns, centred as the full image is (the
/// image plane's pixel pitch is 2·tan(fov/2)/H, [`crate::scene::Camera::direction`]). So
/// each draft pixel's centre is its block's centre, and the draft sees no more than the
/// image (where N divides neither side, it leaves a margin of less than half a draft pixel
/// on each side), so the beams kept for the image serve it.
pub fn draft_camera(camera: &crate::scene::CameraDesc, factor: usize) -> crate::scene::CameraDesc {
    let (width, height) = ((camera.width / factor).max(1), (camera.height / factor).max(1));
    let tan_half = (camera.vertical_fov_deg.to_radians() / 2.0).tan() * (height * factor) as f64 / camera.height as f64;
    crate::scene::CameraDesc {
        width,
        height,
        spp: 1,
        vertical_fov_deg: 2.0 * tan_half.atan().to_degrees(),
        ..camera.clone()
    }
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
    fn a_draft_pixel_looks_through_the_centre_of_its_block() {
        // 40×70 at N = 3: 13×23 draft pixels, half a full pixel of margin on each side
        // (39 of 40 columns, 69 of 70 rows); at N = 4 10×17 (all columns, 68 rows); at
        // N = 64, 1×1, overhanging the 40 columns.
        let full = scene("").desc.camera;
        for n in [3usize, 4, 64] {
            let small = draft_camera(&full, n);
            assert_eq!((small.width, small.height, small.spp), ((40 / n).max(1), 70 / n, 1));
            let (a, b) = (crate::scene::Camera::new(&full), crate::scene::Camera::new(&small));
            let (ox, oy) = ((small.width * n) as f64 - 40.0, (small.height * n) as f64 - 70.0);
            let (ox, oy) = (ox / 2.0, oy / 2.0);
            for (k, l) in [(0, 0), (small.width - 1, small.height - 1), (small.width / 2, 0)] {
                // The block's centre, in the full image's pixel coordinates.
                let (x, y) = (((k * n) as f64 - ox) + n as f64 / 2.0, ((l * n) as f64 - oy) + n as f64 / 2.0);
                let (got, want) = (b.direction(k, l, 0.5, 0.5), a.direction(0, 0, x, y));
                assert!((got - want).length() < 1e-12, "N = {n}, draft pixel ({k}, {l}): {got} against {want}");
            }
        }
    }

    #[test]
    fn a_draft_is_the_view_through_a_smaller_camera() {
        let pool = pool();
        // Two samples a pixel in the scene; the draft takes one.
        let scene = scene("spp = 2\n");
        assert!(draft(&pool, &scene, 1).unwrap().is_none());
        let got = draft(&pool, &scene, 3).unwrap().expect("the beams serve a smaller camera");
        assert_eq!((got.width, got.height), (40, 70));
        // The draft camera's image (13×23) on the kept beams, bit for bit, its pixel (k, l)
        // filling full pixels x in [3k, 3k + 3) (the margin is half a pixel: ⌊(x + ½ − ½)/3⌋),
        // the last column and row the margin's too; prepared afresh for that camera, within
        // what keeping beams cut off deeper may change (`Scene::with_camera`).
        let small = draft_camera(&scene.desc.camera, 3);
        let kept = scene.with_camera(small.clone()).unwrap();
        let fresh = self::scene("spp = 1\n").with_camera(small).unwrap();
        let render = |s: &Scene| super::super::render_rows_in(&pool, s, 0..23, &|_, _| {}).unwrap().0;
        let (kept, fresh) = (render(&kept), render(&fresh));
        let peak = fresh.pixels.iter().flatten().fold(0f32, |m, &x| m.max(x));
        assert!(peak > 0.0, "a lit view");
        for j in 0..70 {
            for i in 0..40 {
                let at = (j / 3).min(22) * 13 + (i / 3).min(12);
                let (a, b) = (got.pixels[j * 40 + i], fresh.pixels[at]);
                assert_eq!(a, kept.pixels[at], "pixel ({i}, {j})");
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() <= 1e-3 * peak, "pixel ({i}, {j}): {a:?} against {b:?}");
                }
            }
        }
    }
}
