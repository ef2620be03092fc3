//! Rendering deep pixels: the same rays and kernels as the flat render, each crossed
//! stretch handed out with its depth range ([`Tracer::trace_packet`]'s sink) instead of only
//! summed, and binned per pixel ([`crate::deep`]'s buckets, on the depth range of the pixel's
//! rays) into samples. A band of rows at a time, so that a caller can write each band's
//! scanlines and let them go (a deep image is never held whole).

use super::{RayTotals, TILE, Tracer, for_each_packet, ray_path};
use crate::accel::PACKET;
use crate::deep::{self, Bucket, Buckets, DeepSettings, Depth, Grid, GridLanes, Sample, Stretch};
use crate::output::Image;
use crate::scene::{Rgb, Scene};
use crate::{Error, Result};
use rayon::prelude::*;

/// The deep pixels of a band of rows: per row, per pixel its sample count, and the samples
/// of each row one pixel after the other.
#[derive(Debug, Clone, Default)]
pub struct DeepRows {
    /// Per row, each pixel's sample count.
    pub counts: Vec<Vec<u32>>,
    /// Per row, its pixels' samples, front to back within a pixel.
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
                    let tile = deep_tile(tracer, scratch, scene, &offsets, xs, ys, settings, true);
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
    /// Each pixel's depth range: its rays' [r_min, r_max] in depth units.
    ranges: Vec<(f64, f64)>,
    /// One packet's buckets, lane after lane, [`deep::bucket_count`] each (one ray a
    /// pixel: see [`deep_tile`]).
    buckets: Vec<Bucket>,
    /// Each pixel's samples at a stride of `max_samples`, until the tile is assembled.
    slots: Vec<Sample>,
    samples: Vec<Sample>,
}

/// Traces one tile and bins each pixel's stretches on the grid of its rays' depth range.
///
/// With one ray a pixel, in packets, and merged bins (`max_samples` > 0), that grid is known
/// before the packet is traced: each stretch goes into its lane's buckets as the kernel hands
/// it out, and is never stored (storing some 200 stretches a pixel and binning them after made
/// the deep job 1.7× the flat one on the production frame). The samples are the same either
/// way: the buckets take the same stretches in the same order (`per_packet` = false collects
/// the stretches and bins them after, the general way, for the test that compares the two).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
#[allow(clippy::too_many_arguments)]
fn deep_tile(
    tracer: &mut Tracer,
    scratch: &mut TileScratch,
    scene: &Scene,
    offsets: &[(f64, f64)],
    (x0, x1): (usize, usize),
    (y0, y1): (usize, usize),
    settings: &DeepSettings,
    per_packet: bool,
) -> DeepTile {
    let tw = x1 - x0;
    let n = tw * (y1 - y0);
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
    // A ray's depth range at its depth scale `z`: the part of [r_min, r_max] inside the
    // beams' box (every stretch lies there: where the ray runs past the surface patch or
    // the beams' ends, no bucket is spent on depths without light).
    let range = |ray: &crate::base::Ray, z: f64| {
        let span = scene.beam_bounds.and_then(|b| b.span(ray.origin, ray.dir, ray.r_min, ray.r_max));
        let (a, b) = span.unwrap_or((ray.r_min, ray.r_min));
        (a * z, b * z)
    };
    let path = ray_path(scene);
    let mut tile = DeepTile {
        flat: Vec::with_capacity(n),
        counts: Vec::with_capacity(n),
        samples: Vec::with_capacity(n * settings.max_samples.clamp(1, 16)),
    };
    let max = settings.max_samples;
    if let Some(path) = path.filter(|_| per_packet && offsets.len() == 1 && max > 0) {
        let TileScratch { buckets, slots, samples, .. } = scratch;
        const NONE: Sample = Sample { z: 0.0, z_back: 0.0, rgb: [0.0; 3] };
        let nb = deep::bucket_count(max);
        slots.clear();
        slots.resize(n * max, NONE);
        tile.flat.resize(n, [0.0; 3]);
        tile.counts.resize(n, 0);
        for_each_packet(tracer, scene, path, offsets, (x0, x1), (y0, y1), |tracer, packet, at| {
            let z: [f64; PACKET] = std::array::from_fn(|k| packet.get(k).map_or(0.0, |r| scale(r.dir)));
            let grid = std::array::from_fn(|k| {
                let (lo, hi) = packet.get(k).map_or((0.0, 0.0), |r| range(r, z[k]));
                Grid::new(lo, hi, nb)
            });
            buckets.clear();
            buckets.resize(PACKET * nb, Bucket::EMPTY);
            let mut gather = Gather {
                #[cfg(target_arch = "x86_64")]
                avx512: match path {
                    crate::simd::Path::Avx512(isa) => Some(isa),
                    _ => None,
                },
                z,
                weight,
                grid,
                lanes: GridLanes::of(&grid),
                nb,
                buckets: &mut buckets[..],
                flat: [[0.0; PACKET]; 3],
            };
            let stats = tracer.trace_packet_into(scene, packet, path, &mut gather);
            let flat = gather.flat;
            for s in &stats[..packet.len()] {
                tracer.totals.add(&RayTotals::ray(s));
            }
            for (lane, &pixel) in at.iter().enumerate() {
                let k = index(pixel);
                tile.flat[k] = flat.map(|c| c[lane] as f32);
                Buckets::on(grid[lane], &mut buckets[lane * nb..(lane + 1) * nb]).samples(max, samples);
                tile.counts[k] = samples.len() as u32;
                slots[k * max..k * max + samples.len()].copy_from_slice(samples);
            }
        });
        for (k, &count) in tile.counts.iter().enumerate() {
            tile.samples.extend_from_slice(&slots[k * max..k * max + count as usize]);
        }
        return tile;
    }
    let TileScratch { stretches, ranges, .. } = scratch;
    stretches.resize_with(n, Vec::new);
    stretches.iter_mut().for_each(Vec::clear);
    ranges.clear();
    ranges.resize(n, (f64::INFINITY, f64::NEG_INFINITY));
    let mut cover = |k: usize, (lo, hi): (f64, f64)| ranges[k] = (ranges[k].0.min(lo), ranges[k].1.max(hi));
    match path {
        None => {
            for j in y0..y1 {
                for i in x0..x1 {
                    for &(a, b) in offsets {
                        let ray = scene.ray(scene.camera.direction(i, j, a, b));
                        let z = scale(ray.dir);
                        cover(index((i, j)), range(&ray, z));
                        let list = &mut stretches[index((i, j))];
                        let stats = tracer.trace(scene, &ray, |_, c| push(list, z, (c.span.a, c.span.b), c.value));
                        tracer.totals.add(&RayTotals::ray(&stats));
                    }
                }
            }
        }
        Some(path) => {
            for_each_packet(tracer, scene, path, offsets, (x0, x1), (y0, y1), |tracer, packet, at| {
                let z: [f64; PACKET] = std::array::from_fn(|k| packet.get(k).map_or(0.0, |r| scale(r.dir)));
                for (lane, ray) in packet.iter().enumerate() {
                    cover(index(at[lane]), range(ray, z[lane]));
                }
                let stats = tracer.trace_packet(scene, packet, path, |lane, _, c| {
                    push(&mut stretches[index(at[lane])], z[lane], (c.span.a, c.span.b), c.value)
                });
                for s in &stats[..packet.len()] {
                    tracer.totals.add(&RayTotals::ray(s));
                }
            });
        }
    }
    let samples = &mut scratch.samples;
    for (list, &bounds) in stretches[..n].iter().zip(&scratch.ranges[..n]) {
        if max == 0 {
            deep::bin(list, 0, &mut scratch.bins, samples);
        } else {
            deep::bin_within(list, bounds, max, &mut scratch.bins, samples);
        }
        tile.flat.push(flat_sum(list));
        tile.counts.push(samples.len() as u32);
        tile.samples.extend_from_slice(samples);
    }
    tile
}

/// One packet's stretches binned lane by lane (one ray a pixel) as they come, each lane's
/// flat sum kept too: the kernel's valued pieces straight from its lanes
/// ([`super::Pieces::take`]: no call per stretch), the others one by one. A stretch's depths
/// and light are those `Tracer::trace_packet`'s sink would give.
struct Gather<'a> {
    /// The CPU's AVX-512, where the kernel runs on it: the buckets updated eight lanes at a
    /// time ([`deep::avx512::put8`]).
    #[cfg(target_arch = "x86_64")]
    avx512: Option<crate::simd::Avx512>,
    /// Each lane's depth per unit r (`deep.z`, scene units).
    z: [f64; PACKET],
    /// The light's weight (one over the samples a pixel).
    weight: f64,
    /// Each lane's buckets: where they lie, how many a lane, and their contents, lane
    /// after lane (cleared).
    grid: [Grid; PACKET],
    lanes: GridLanes<PACKET>,
    nb: usize,
    buckets: &'a mut [Bucket],
    /// Each lane's flat sum, channel by channel.
    flat: [[f64; PACKET]; 3],
}

impl Gather<'_> {
    /// The buckets of lane `lane`.
    #[inline(always)]
    fn buckets(&mut self, lane: usize) -> Buckets<'_> {
        Buckets::on(self.grid[lane], &mut self.buckets[lane * self.nb..(lane + 1) * self.nb])
    }
}

impl super::Pieces for Gather<'_> {
    /// The valued pieces of all lanes at once: their depths, light and split among the
    /// buckets in lanes (vectorized), then each lane's buckets updated.
    #[inline(always)]
    fn take<const N: usize>(&mut self, out: &super::packet::BeamOut<N>, stats: &mut [super::RayStats; PACKET]) -> u32 {
        let valued = out.pieces & out.valued;
        if valued == 0 {
            return 0;
        }
        let (mut z0, mut z1, mut rgb) = ([0.0; N], [0.0; N], [[0.0; N]; 3]);
        for l in 0..N {
            // In increasing r, as `integrate::piece_span` orders a piece's ends.
            let (r0, r1) = (out.r0[l], out.r1[l]);
            let (a, b) = if r0 <= r1 { (r0, r1) } else { (r1, r0) };
            (z0[l], z1[l]) = (a * self.z[l], b * self.z[l]);
            let on = valued >> l & 1 == 1;
            for ((light, flat), value) in rgb.iter_mut().zip(&mut self.flat).zip(&out.value) {
                light[l] = value[l] * self.weight;
                flat[l] += if on { light[l] } else { 0.0 };
            }
            stats[l].crossings += u64::from(valued >> l & 1);
        }
        #[cfg(target_arch = "x86_64")]
        if let Some(isa) = self.avx512 {
            // Eight lanes (the AVX-512 kernel's) at once; those over more than two buckets
            // after, one by one.
            fn eight<const N: usize>(a: &[f64; N]) -> Option<&[f64; 8]> {
                a[..].try_into().ok()
            }
            if let (Some(a), Some(b), [Some(r), Some(g), Some(bl)]) =
                (eight(&z0), eight(&z1), rgb.each_ref().map(eight))
            {
                let mut bits =
                    deep::avx512::put8(isa, &self.lanes, self.nb, self.buckets, a, b, [r, g, bl], valued as u8);
                while bits != 0 {
                    let lane = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let s = Stretch { z0: a[lane], z1: b[lane], rgb: [r[lane], g[lane], bl[lane]] };
                    self.buckets(lane).add(&s);
                }
                return valued;
            }
        }
        let split = self.lanes.split(self.nb, &z0, &z1, &rgb);
        let mut bits = valued;
        while bits != 0 {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            self.buckets(lane).put(&split, lane, &z0, &z1, &rgb);
        }
        valued
    }

    #[inline(always)]
    fn piece(&mut self, lane: usize, _: u32, c: crate::integrate::Contribution) {
        let z = self.z[lane];
        let rgb = c.value * self.weight;
        for (f, v) in self.flat.iter_mut().zip(rgb.to_array()) {
            f[lane] += v;
        }
        self.buckets(lane).add(&Stretch { z0: c.span.a * z, z1: c.span.b * z, rgb: rgb.to_array() });
    }
}

/// The flat pixel: the sum of its stretches.
fn flat_sum(stretches: &[Stretch]) -> [f32; 3] {
    stretches.iter().fold([0.0f64; 3], |acc, s| std::array::from_fn(|c| acc[c] + s.rgb[c])).map(|c| c as f32)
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
    render_deep_file_then(pool, scene, path, progress, || {})
}

/// [`render_deep_file`], calling `before_commit` once the last band is written and before the
/// file is completed and renamed onto `path` (a command line marks there that it is writing,
/// so that an interrupt waits for the rename).
pub fn render_deep_file_then(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    path: &std::path::Path,
    progress: &(dyn Fn(usize, usize) + Sync),
    before_commit: impl FnOnce(),
) -> Result<(Image, crate::output::deep::DeepStats, RayTotals)> {
    let settings = &scene.desc.deep;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut writer = crate::output::deep::DeepWriter::create(path, w, h, settings.half, settings.compression)?;
    let mut image = Image::new(w, h);
    let mut totals = RayTotals::default();
    // Band by band, pipelined: while band k's lines are compressed and written (its own
    // parallel loop, then the sequential writes), band k + 1 renders on the same workers,
    // which fill each other's idle stretches (the writes, the band's assembly, the last
    // tiles of a band). Two bands' samples are held at most.
    let tops: Vec<usize> = (0..h).step_by(TILE).collect();
    let band = |top: usize| render_deep_rows_in(pool, scene, top..(top + TILE).min(h), settings);
    let mut pending = match tops.first() {
        Some(&top) => Some((top, band(top)?)),
        None => None,
    };
    let mut next = 1;
    while let Some((top, (flat, deep_rows, t))) = pending.take() {
        totals.add(&t);
        let rows = top..(top + TILE).min(h);
        image.pixels[top * w..rows.end * w].copy_from_slice(&flat.pixels);
        let following = tops.get(next).copied();
        next += 1;
        let write = |writer: &mut crate::output::deep::DeepWriter| -> Result<()> {
            // The band's lines compressed on the workers, written in order.
            let lines: Vec<Result<_>> = {
                let w = &*writer;
                (0..deep_rows.counts.len())
                    .into_par_iter()
                    .map(|j| w.encode_line(top + j, &deep_rows.counts[j], &deep_rows.samples[j]))
                    .collect()
            };
            for line in lines {
                writer.write_chunk(line?)?;
            }
            Ok(())
        };
        let (written, rendered) =
            pool.install(|| rayon::join(|| write(&mut writer), || following.map(|top| band(top).map(|b| (top, b)))));
        written?;
        pending = rendered.transpose()?;
        progress(rows.end * w, w * h);
    }
    before_commit();
    Ok((image, writer.finish()?, totals))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::file::default_scene;

    /// Binning each packet's pixels as soon as it is traced gives the samples (and flat
    /// pixels) that binning the whole tile's stretches at the end gives, bit for bit: in
    /// both models (the thesis model leaves the kernel's pieces whose series would not do to
    /// `Pieces::piece`, one by one), and with the stretches the kernel hands over.
    #[test]
    fn binning_per_packet_is_binning_per_tile() {
        for model in ["physical", "thesis"] {
            let set: Vec<String> = [
                "camera.width=40",
                "camera.height=24",
                "surface.ocean.resolution=32",
                "deep.max_samples=3",
                &format!("water.model=\"{model}\""),
            ]
            .map(String::from)
            .to_vec();
            let scene = Scene::load(default_scene(&set).unwrap()).unwrap();
            assert!(ray_path(&scene).is_some(), "the default scene takes the packet kernel");
            let offsets = scene.camera.offsets();
            let settings = &scene.desc.deep;
            let (mut tracer, mut scratch) = (Tracer::default(), TileScratch::default());
            let mut samples = 0;
            for (x0, y0) in [(0, 0), (16, 0), (32, 16)] {
                let (xs, ys) = ((x0, (x0 + TILE).min(40)), (y0, (y0 + TILE).min(24)));
                let a = deep_tile(&mut tracer, &mut scratch, &scene, &offsets, xs, ys, settings, true);
                let b = deep_tile(&mut tracer, &mut scratch, &scene, &offsets, xs, ys, settings, false);
                assert_eq!((a.counts.clone(), a.flat.clone()), (b.counts, b.flat), "{model}: tile at {x0}, {y0}");
                assert_eq!(a.samples, b.samples, "{model}: tile at {x0}, {y0}");
                samples += a.samples.len();
            }
            assert!(samples > 100, "{model}: too few samples to compare: {samples}");
            // Stretches the kernel handed to the general path come through `Pieces::piece`.
            assert!(model == "thesis" || tracer.totals.handed_over > 0, "{model}: nothing handed over");
        }
    }

    /// Where the rays run on past the beams (a 16 m patch seen across), the buckets span
    /// only the part of each ray inside the beams' box, so the bins keep their shares of
    /// the light: nearly every pixel gets its `max_samples` (buckets over each ray's whole
    /// range gave 7.45 a lit pixel on average at 160×90).
    #[test]
    fn buckets_span_the_beams_not_the_whole_ray() {
        let set: Vec<String> = [
            "camera.width=80",
            "camera.height=45",
            "surface.ocean.size=16",
            "surface.ocean.resolution=32",
            "camera.look_at=[0.0, -5.0, -10.0]",
        ]
        .map(String::from)
        .to_vec();
        let scene = Scene::load(default_scene(&set).unwrap()).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let (_, rows, _) = render_deep_rows_in(&pool, &scene, 0..45, &scene.desc.deep).unwrap();
        let counts: Vec<u32> = rows.counts.concat();
        let lit = counts.iter().filter(|&&c| c > 0).count();
        assert!(lit > 1000, "{lit} lit pixels");
        let mean = f64::from(counts.iter().sum::<u32>()) / lit as f64;
        assert!(mean > 7.8, "{mean} samples a lit pixel (max_samples 8)");
    }
}
