//! Rendering deep pixels: the same rays and kernels as the flat render, each crossed
//! stretch handed out with its depth range ([`Tracer::trace_packet`]'s sink) instead of only
//! summed, and binned per pixel into samples ([`crate::deep::bin`]). A band of rows at a
//! time, so that a caller can write each band's scanlines and let them go (a deep image is
//! never held whole).

use super::{RayTotals, TILE, Tracer, for_each_packet, packet_width};
use crate::accel::PACKET;
use crate::deep::{self, DeepSettings, Depth, Sample, Stretch};
use crate::output::Image;
use crate::scene::{Rgb, Scene};
use crate::{Error, Result};
use rayon::prelude::*;

/// The deep pixels of a band of rows: per row, per pixel its sample count, and the samples
/// of each row one pixel after the other.
#[derive(Debug, Clone, Default)]
pub struct DeepRows {
    pub counts: Vec<Vec<u32>>,
    pub samples: Vec<Vec<Sample>>,
}

/// Renders rows `rows` (starting at a multiple of [`TILE`]) flat and deep: the flat pixels
/// are the sums of the stretches (as [`super::render_rows_in`] gives them, to rounding: the
/// order of the sum differs), the deep ones their samples. Depths are in scene units
/// (`scene.desc.units`), along the view axis or the ray as `settings.z` says.
pub fn render_deep_rows_in(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    rows: std::ops::Range<usize>,
    settings: &DeepSettings,
) -> Result<(Image, DeepRows, RayTotals)> {
    let (w, h) = (scene.camera.width, rows.end.min(scene.camera.height));
    let top = rows.start;
    if !top.is_multiple_of(TILE) || top > h {
        return Err(Error::Invalid(format!("rows {rows:?}: a band must start at a multiple of {TILE} rows")));
    }
    let tiles: Vec<(usize, usize)> = (top / TILE..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let offsets = scene.camera.offsets();
    let results: Vec<(DeepTile, RayTotals)> = pool.install(|| {
        tiles
            .par_iter()
            .map_init(
                || (Tracer::default(), TileScratch::default()),
                |(tracer, scratch), &(x0, y0)| {
                    let (xs, ys) = ((x0, (x0 + TILE).min(w)), (y0, (y0 + TILE).min(h)));
                    let tile = deep_tile(tracer, scratch, scene, &offsets, xs, ys, settings);
                    (tile, std::mem::take(&mut tracer.totals))
                },
            )
            .collect()
    });
    let band = h - top;
    let mut image = Image::new(w, band);
    let mut deep_rows = DeepRows { counts: vec![Vec::with_capacity(w); band], samples: vec![Vec::new(); band] };
    let mut totals = RayTotals::default();
    // Tiles come in reading order: each row's pixels gather from the tiles across it.
    for (&(x0, y0), (tile, t)) in tiles.iter().zip(results) {
        totals.add(&t);
        let tw = (x0 + TILE).min(w) - x0;
        let mut at = 0;
        for (k, (&count, flat)) in tile.counts.iter().zip(&tile.flat).enumerate() {
            let (i, j) = (x0 + k % tw, y0 + k / tw - top);
            image.pixels[j * w + i] = *flat;
            deep_rows.counts[j].push(count);
            deep_rows.samples[j].extend_from_slice(&tile.samples[at..at + count as usize]);
            at += count as usize;
        }
    }
    Ok((image, deep_rows, totals))
}

/// The pixels of a tile, row by row: each one's flat value and sample count, and the
/// samples one pixel after the other (three allocations a tile, none a pixel).
#[derive(Debug, Default)]
struct DeepTile {
    flat: Vec<[f32; 3]>,
    counts: Vec<u32>,
    samples: Vec<Sample>,
}

/// A worker's buffers, kept from tile to tile.
#[derive(Debug, Default)]
struct TileScratch {
    stretches: Vec<Vec<Stretch>>,
    bins: deep::Scratch,
}

/// Traces one tile, collecting each pixel's stretches, then bins them.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn deep_tile(
    tracer: &mut Tracer,
    scratch: &mut TileScratch,
    scene: &Scene,
    offsets: &[(f64, f64)],
    (x0, x1): (usize, usize),
    (y0, y1): (usize, usize),
    settings: &DeepSettings,
) -> DeepTile {
    let tw = x1 - x0;
    let stretches = &mut scratch.stretches;
    stretches.resize_with(tw * (y1 - y0), Vec::new);
    stretches.iter_mut().for_each(Vec::clear);
    let index = |(a, b): (usize, usize)| (b - y0) * tw + a - x0;
    let weight = 1.0 / offsets.len() as f64;
    let forward = scene.camera.forward();
    // Depths in scene units, along the ray or the view axis.
    let scale = |dir: glam::DVec3| match settings.z {
        Depth::Ray => 1.0 / scene.desc.units,
        Depth::Planar => dir.dot(forward) / scene.desc.units,
    };
    let push = |list: &mut Vec<Stretch>, z: f64, (a, b): (f64, f64), value: Rgb| {
        list.push(Stretch { z0: a * z, z1: b * z, rgb: (value * weight).to_array() });
    };
    let width = packet_width(scene);
    if width == 1 {
        for j in y0..y1 {
            for i in x0..x1 {
                for &(a, b) in offsets {
                    let ray = scene.ray(scene.camera.direction(i, j, a, b));
                    let z = scale(ray.dir);
                    let list = &mut stretches[index((i, j))];
                    let stats = tracer.trace(scene, &ray, |_, c| push(list, z, (c.span.a, c.span.b), c.value));
                    tracer.totals.add(&RayTotals::ray(&stats));
                }
            }
        }
    } else {
        for_each_packet(tracer, scene, offsets, (x0, x1), (y0, y1), |tracer, packet, at| {
            let z: [f64; PACKET] = std::array::from_fn(|k| packet.get(k).map_or(0.0, |r| scale(r.dir)));
            let stats = tracer.trace_packet(scene, packet, width, |lane, _, c| {
                push(&mut stretches[index(at[lane])], z[lane], (c.span.a, c.span.b), c.value)
            });
            for s in &stats[..packet.len()] {
                tracer.totals.add(&RayTotals::ray(s));
            }
        });
    }
    let n = tw * (y1 - y0);
    let mut tile = DeepTile {
        flat: Vec::with_capacity(n),
        counts: Vec::with_capacity(n),
        samples: Vec::with_capacity(n * settings.max_samples.clamp(1, 16)),
    };
    let mut samples = Vec::new();
    for list in &stretches[..n] {
        let flat = list.iter().fold([0.0f64; 3], |acc, s| std::array::from_fn(|c| acc[c] + s.rgb[c]));
        deep::bin(list, settings.max_samples, &mut scratch.bins, &mut samples);
        tile.flat.push(flat.map(|c| c as f32));
        tile.counts.push(samples.len() as u32);
        tile.samples.extend_from_slice(&samples);
    }
    tile
}

/// Renders `scene` flat and deep, streaming the deep image to `path` band by band (one row
/// of tiles at a time, so that only a band's samples are ever held): the flat image and
/// what the deep file holds. `progress` gets (pixels done, pixels in all).
pub fn render_deep_file(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    path: &std::path::Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, crate::output::deep::DeepStats, RayTotals)> {
    let settings = &scene.desc.deep;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut writer = crate::output::deep::DeepWriter::create(path, w, h, settings.half, settings.compression)?;
    let mut image = Image::new(w, h);
    let mut totals = RayTotals::default();
    for top in (0..h).step_by(TILE) {
        let rows = top..(top + TILE).min(h);
        let (band, deep_rows, t) = render_deep_rows_in(pool, scene, rows.clone(), settings)?;
        totals.add(&t);
        image.pixels[top * w..rows.end * w].copy_from_slice(&band.pixels);
        // The band's lines compressed on the workers, written in order.
        let lines: Vec<Result<_>> = pool.install(|| {
            let w = &writer;
            (0..deep_rows.counts.len())
                .into_par_iter()
                .map(|j| w.encode_line(top + j, &deep_rows.counts[j], &deep_rows.samples[j]))
                .collect()
        });
        for line in lines {
            writer.write_chunk(line?)?;
        }
        progress(rows.end * w, w * h);
    }
    Ok((image, writer.finish()?, totals))
}
