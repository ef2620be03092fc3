//! Rendering: tiles of pixels in parallel (rayon), each pixel the average of its samples,
//! each sample the sum over the beams its ray crosses.
//!
//! Camera rays go in packets ([`Tracer::trace_packet_sums`]) on the SIMD path of the CPU
//! ([`ray_path`]): eight rays (two 2×2 blocks of pixels side by side) with AVX-512, eight
//! with AVX2 too (in pairs of four-lane registers, `simd::twice`; four, 2×2, with
//! `SUNSHAFT_SIMD=avx2`), one elsewhere. Each tile first lists the BVH segment boxes its rays may
//! meet (`Accel::begin_tile`), each 8×8 block of it narrows that list
//! (`Accel::begin_block`), each packet finds the union of its rays' candidate beams in its
//! block's list, and the packet kernel ([`packet::beam`], one text for every width) settles
//! each beam for all its rays in lanes, leaving the rare hard cases (chords that turn back
//! at a fold, near-degenerate sweeps) to the general scalar path ([`trace_beam`]), which
//! agrees with it to rounding. Where the kernel does not apply (the thesis's secant side
//! crossings), each ray goes through the general path alone ([`Tracer::trace`]). The whole
//! ray path is compiled for the baseline x86-64 and for AVX2 with FMA, chosen at run time
//! (`render_tile`).

pub mod deep;
pub mod packet;
pub mod preview;

use crate::accel::{PACKET, Query};
use crate::base::Ray;
use crate::beam::intersect::SideMethod;
use crate::beam::sweep::Piece;
use crate::integrate::sweep::thesis_piece;
use crate::integrate::{Contribution, Hint, Workspace, piece_span, trace_beam};
use crate::output::Image;
use crate::scene::{Rgb, Scene};
use crate::simd::Path;
use crate::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Where [`Tracer::trace_packet_into`] puts the stretches it finds: the kernel's valued
/// pieces in lanes ([`Pieces::take`]), every other stretch one by one ([`Pieces::piece`]).
/// Each lane's stretches come in the same order whichever way they come (a lane has at
/// most one kernel piece per beam, and a beam's scalar-path stretches come after them).
trait Pieces {
    /// Takes the valued pieces of `out` that it keeps, counting them in `stats`; returns
    /// their lanes (the others come to [`Pieces::piece`]). By default none.
    #[inline(always)]
    fn take<const N: usize>(&mut self, _out: &packet::BeamOut<N>, _stats: &mut [RayStats; PACKET]) -> u32 {
        0
    }
    /// One stretch of the ray in lane `lane`, in beam `beam`.
    fn piece(&mut self, lane: usize, beam: u32, c: Contribution);
}

/// Every stretch to a sink `(lane, beam, stretch)`, one by one ([`Tracer::trace_packet`]).
struct EveryPiece<F>(F);

impl<F: FnMut(usize, u32, Contribution)> Pieces for EveryPiece<F> {
    #[inline(always)]
    fn piece(&mut self, lane: usize, beam: u32, c: Contribution) {
        (self.0)(lane, beam, c)
    }
}

/// The radiance along each ray: valued pieces added into `sums` (channel, lane),
/// branch-free (vectorized), with no call per stretch, the others into `sample`
/// ([`Tracer::trace_packet_sums`]).
struct InLanes {
    sums: [[f64; PACKET]; 3],
    sample: [Rgb; PACKET],
}

impl Pieces for InLanes {
    #[inline(always)]
    fn take<const N: usize>(&mut self, out: &packet::BeamOut<N>, stats: &mut [RayStats; PACKET]) -> u32 {
        let valued = out.pieces & out.valued;
        for (sum, value) in self.sums.iter_mut().zip(&out.value) {
            for (lane, (s, &v)) in sum.iter_mut().zip(value).enumerate() {
                *s += if valued >> lane & 1 == 1 { v } else { 0.0 };
            }
        }
        for (lane, st) in stats.iter_mut().enumerate().take(N) {
            st.crossings += u64::from(valued >> lane & 1);
        }
        valued
    }

    #[inline(always)]
    fn piece(&mut self, lane: usize, _: u32, c: Contribution) {
        self.sample[lane] += c.value;
    }
}

/// Tile side in pixels.
pub const TILE: usize = 16;

/// Side in pixels of the blocks within a tile whose packets scan a narrower list
/// ([`crate::accel::Accel::begin_block`]): a multiple of the packets' 4×2.
pub const BLOCK: usize = 8;

/// Per-thread state: no allocation per ray.
#[derive(Debug, Default)]
pub struct Tracer {
    query: Query,
    ws: Workspace,
    /// The rays of the current tile, and of the current block in it.
    tile_rays: Vec<Ray>,
    block_rays: Vec<Ray>,
    /// What the rays traced so far cost (for the benchmarks).
    pub totals: RayTotals,
}

/// Sums of [`RayStats`] over many rays.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct RayTotals {
    /// Rays traced.
    pub rays: u64,
    /// Beams tested (candidates from the finder).
    pub beam_tests: u64,
    /// Crossed stretches found.
    pub crossings: u64,
    /// Beam tests that the packet kernel left to the scalar path.
    pub handed_over: u64,
    /// The packet kernel's lanes over all its calls (used or not: lane use is
    /// `beam_tests / lane_slots` where every ray goes in packets).
    pub lane_slots: u64,
}

impl RayTotals {
    fn add(&mut self, o: &RayTotals) {
        self.rays += o.rays;
        self.beam_tests += o.beam_tests;
        self.crossings += o.crossings;
        self.handed_over += o.handed_over;
        self.lane_slots += o.lane_slots;
    }

    /// One ray's counts.
    fn ray(s: &RayStats) -> RayTotals {
        RayTotals {
            rays: 1,
            beam_tests: s.beam_tests,
            crossings: s.crossings,
            handed_over: s.handed_over,
            lane_slots: s.lane_slots,
        }
    }
}

/// Counters of one ray (for the benchmarks).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct RayStats {
    /// Beams tested (candidates from the finder).
    pub beam_tests: u64,
    /// Crossed stretches found.
    pub crossings: u64,
    /// Beams that [`Tracer::trace_packet`]'s kernel left to the scalar path.
    pub handed_over: u64,
    /// The kernel's lanes over its calls for the ray's packet (counted on its first ray).
    pub lane_slots: u64,
}

impl Tracer {
    /// Every crossed beam stretch along `ray`, beam by beam in the finder's order (a beam's
    /// stretches together), by the general scalar path ([`trace_beam`]): any ray, any side
    /// method. Camera rays render through the kernel ([`Tracer::trace_packet`]) where it
    /// applies; this is the reference the kernel is tested against.
    #[inline(always)]
    pub fn trace(&mut self, scene: &Scene, ray: &Ray, mut sink: impl FnMut(u32, Contribution)) -> RayStats {
        let mut stats = RayStats::default();
        let cands = scene.accel.candidates(ray, &mut self.query);
        stats.beam_tests = cands.len() as u64;
        // The per-beam precomputation holds for rays from the camera.
        let from_camera = ray.origin == scene.camera.position;
        let start_inside = |b: usize| scene.camera_inside.as_ref().map(|v| v[b]).filter(|_| from_camera);
        for c in cands {
            let b = c.beam as usize;
            let hint = Hint {
                view: scene.views.get(b).filter(|_| from_camera),
                start_inside: start_inside(b),
                s_range: (c.s_lo, c.s_hi),
            };
            trace_beam(&scene.beams[b], ray, &scene.medium, scene.method, &hint, &mut self.ws, |contribution| {
                stats.crossings += 1;
                sink(c.beam, contribution)
            });
        }
        stats
    }

    /// [`Tracer::trace`] for up to `path.lanes()` camera rays at once (`path` from
    /// [`ray_path`], or a narrower one), with `sink(lane, beam, stretch)`: the union of their
    /// candidate beams ([`crate::accel::Accel::candidates_packet`]: each four of them should
    /// be a 2×2 block of pixels), each against all the rays in the kernel
    /// ([`packet::beam`], lane = ray); the lanes it leaves to the scalar path go through
    /// [`trace_beam`]. Stretches and values are those of [`Tracer::trace`] to rounding (the
    /// kernel fuses multiply-adds and keeps its values' last steps in f32), in another order;
    /// every f64 width gives the same bits (the f32 lanes, `avx2f32`, agree to f32 rounding).
    #[inline(always)]
    pub fn trace_packet(
        &mut self,
        scene: &Scene,
        rays: &[Ray],
        path: Path,
        sink: impl FnMut(usize, u32, Contribution),
    ) -> [RayStats; PACKET] {
        self.trace_packet_into(scene, rays, path, &mut EveryPiece(sink))
    }

    /// The radiance along each of `rays` (the sums of [`Tracer::trace_packet`]'s stretches,
    /// in another order): the kernel's values are added in lanes, with no call per stretch.
    #[inline(always)]
    pub fn trace_packet_sums(
        &mut self,
        scene: &Scene,
        rays: &[Ray],
        path: Path,
    ) -> ([Rgb; PACKET], [RayStats; PACKET]) {
        let mut lanes = InLanes { sums: [[0.0; PACKET]; 3], sample: [Rgb::ZERO; PACKET] };
        let stats = self.trace_packet_into(scene, rays, path, &mut lanes);
        let InLanes { sums, mut sample } = lanes;
        for (lane, s) in sample.iter_mut().enumerate() {
            *s += Rgb::new(sums[0][lane], sums[1][lane], sums[2][lane]);
        }
        (sample, stats)
    }

    /// [`Tracer::trace_packet`], the stretches put into `pieces` (the kernel's valued ones
    /// in lanes where it takes them, the others one by one).
    #[inline(always)]
    fn trace_packet_into(
        &mut self,
        scene: &Scene,
        rays: &[Ray],
        path: Path,
        pieces: &mut impl Pieces,
    ) -> [RayStats; PACKET] {
        let n = rays.len().min(path.lanes());
        if n == 0 {
            return [RayStats::default(); PACKET];
        }
        match path {
            Path::Scalar(isa) => self.trace_packets(isa, scene, &rays[..n], pieces),
            #[cfg(target_arch = "x86_64")]
            Path::Avx2(isa) => self.trace_packets(isa, scene, &rays[..n], pieces),
            #[cfg(target_arch = "x86_64")]
            Path::Avx2x2(isa) => self.trace_packets(isa, scene, &rays[..n], pieces),
            #[cfg(target_arch = "x86_64")]
            Path::Avx2f32(isa) => self.trace_packets(isa, scene, &rays[..n], pieces),
            #[cfg(target_arch = "x86_64")]
            Path::Avx512(isa) => self.trace_packets(isa, scene, &rays[..n], pieces),
        }
    }

    /// [`Tracer::trace_packet`] with the kernel of one width.
    #[inline(always)]
    fn trace_packets<const N: usize, K: packet::Kernel<N>>(
        &mut self,
        isa: K,
        scene: &Scene,
        rays: &[Ray],
        pieces: &mut impl Pieces,
    ) -> [RayStats; PACKET] {
        let mut stats = [RayStats::default(); PACKET];
        let start_inside = |b: usize| scene.camera_inside.as_ref().map(|v| v[b]);
        let lanes = isa.rays(&std::array::from_fn(|k| rays[k.min(rays.len() - 1)]));
        let cands = scene.accel.candidates_packet(rays, &mut self.query);
        stats[0].lane_slots = (N * cands.len()) as u64;
        for (i, c) in cands.iter().enumerate() {
            // The beam data of the candidate four ahead, into the cache while this one runs
            // (the beams of a tile overflow L2).
            if let Some(ahead) = cands.get(i + 4) {
                if let Some(view) = scene.views.get(ahead.beam as usize) {
                    prefetch(view);
                }
                prefetch(&scene.beams[ahead.beam as usize]);
            }
            let b = c.beam as usize;
            let beam = &scene.beams[b];
            // A beam the camera may not see has no stored view (`scene::views`): then one is
            // computed here, the same bits.
            let view = scene.views.of(b, beam);
            let out = isa.beam(beam, &view, &lanes, (&c.s_lo, &c.s_hi), &scene.medium);
            for (lane, st) in stats.iter_mut().enumerate().take(N) {
                st.beam_tests += u64::from(c.lanes >> lane & 1);
            }
            let mut bits = out.pieces;
            bits &= !pieces.take(&out, &mut stats);
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let (s0, s1, r0, r1) = (out.s0[lane], out.s1[lane], out.r0[lane], out.r1[lane]);
                let p = Piece { s0, s1, r0, r1, fold0: false, fold1: false };
                let value = if out.valued >> lane & 1 == 1 {
                    Rgb::new(out.value[0][lane], out.value[1][lane], out.value[2][lane])
                } else {
                    thesis_piece(beam, &scene.medium, &p)
                };
                stats[lane].crossings += 1;
                pieces.piece(lane, c.beam, Contribution { span: piece_span(&p), value });
            }
            let mut bits = out.slow;
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                stats[lane].handed_over += 1;
                let hint = Hint { view: Some(&view), start_inside: start_inside(b), s_range: c.s_range(lane) };
                let crossings = &mut stats[lane].crossings;
                trace_beam(beam, &rays[lane], &scene.medium, SideMethod::Exact, &hint, &mut self.ws, |contribution| {
                    *crossings += 1;
                    pieces.piece(lane, c.beam, contribution)
                });
            }
        }
        stats
    }

    /// The radiance along `ray`: the sum over all crossed stretches.
    #[inline(always)]
    pub fn radiance(&mut self, scene: &Scene, ray: &Ray) -> Rgb {
        let mut sum = Rgb::ZERO;
        let s = self.trace(scene, ray, |_, c| sum += c.value);
        self.totals.add(&RayTotals::ray(&s));
        sum
    }

    /// Pixel (i, j): the average over its samples.
    #[inline(always)]
    pub fn pixel(&mut self, scene: &Scene, offsets: &[(f64, f64)], i: usize, j: usize) -> Rgb {
        // A plain loop, not an iterator adaptor: everything here must inline into
        // `render_tile` to be compiled with its CPU features.
        let mut sum = Rgb::ZERO;
        for &(a, b) in offsets {
            let ray = scene.ray(scene.camera.direction(i, j, a, b));
            sum += self.radiance(scene, &ray);
        }
        sum / offsets.len() as f64
    }
}

/// Renders the whole image with `threads` workers (0 = one per core), calling `progress`
/// with (pixels done, pixels in all) as tiles finish.
pub fn render(scene: &Scene, threads: usize, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<Image> {
    Ok(render_with_totals(scene, threads, progress)?.0)
}

/// [`render`], also returning what the rays cost (rays, beam tests, crossings).
pub fn render_with_totals(
    scene: &Scene,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RayTotals)> {
    render_rows(scene, threads, 0..scene.camera.height, progress)
}

/// The rows of band `index` (0-based) of `count` horizontal bands of an image `height` rows
/// tall: the bands split the image at whole [`TILE`]s, as evenly as they can, so that each
/// band renders exactly the tiles (and so the pixels, bit for bit) of the whole image.
pub fn band_rows(height: usize, index: usize, count: usize) -> std::ops::Range<usize> {
    let tiles = height.div_ceil(TILE);
    let edge = |k: usize| (k * tiles / count * TILE).min(height);
    edge(index)..edge(index + 1)
}

/// Renders the image rows `rows` (which start at a multiple of [`TILE`], as [`band_rows`]
/// gives them): an image `rows.len()` tall whose pixels are exactly those rows of the whole
/// image; `progress` counts the band's pixels.
pub fn render_rows(
    scene: &Scene,
    threads: usize,
    rows: std::ops::Range<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RayTotals)> {
    render_rows_in(&thread_pool(threads)?, scene, rows, progress)
}

/// The worker threads (0 = one per core), started once per run and used for every frame.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("render.threads: cannot start the worker threads: {e}")))
}

/// [`render_rows`] on the threads of `pool`.
pub fn render_rows_in(
    pool: &rayon::ThreadPool,
    scene: &Scene,
    rows: std::ops::Range<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RayTotals)> {
    let (w, h) = (scene.camera.width, rows.end.min(scene.camera.height));
    let top = rows.start;
    if !top.is_multiple_of(TILE) || top > h {
        return Err(Error::Invalid(format!("rows {rows:?}: a band must start at a multiple of {TILE} rows")));
    }
    let band = h - top;
    let totals = std::sync::Mutex::new(RayTotals::default());
    let tiles: Vec<(usize, usize)> = (top / TILE..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let offsets = scene.camera.offsets();
    let done = AtomicUsize::new(0);
    let results: Vec<((usize, usize), Vec<Rgb>)> = pool.install(|| {
        tiles
            .par_iter()
            .map_init(Tracer::default, |tracer, &(x0, y0)| {
                let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
                let mut px = Vec::with_capacity((x1 - x0) * (y1 - y0));
                render_tile(tracer, scene, &offsets, (x0, x1), (y0, y1), &mut px);
                let n = done.fetch_add(px.len(), Ordering::Relaxed) + px.len();
                progress(n, w * band);
                if let Ok(mut t) = totals.lock() {
                    t.add(&tracer.totals);
                }
                tracer.totals = RayTotals::default();
                ((x0, y0), px)
            })
            .collect()
    });
    let mut image = Image::new(w, band);
    for ((x0, y0), px) in results {
        let tw = (x0 + TILE).min(w) - x0;
        for (k, v) in px.into_iter().enumerate() {
            let (i, j) = (x0 + k % tw, y0 + k / tw - top);
            image.pixels[j * w + i] = [v.x as f32, v.y as f32, v.z as f32];
        }
    }
    let totals = totals.into_inner().unwrap_or_default();
    Ok((image, totals))
}

/// The pixels of one tile, row by row. The whole ray path (finder, sweep, integrals) is
/// inlined here (`#[inline(always)]` down the call tree) and compiled twice: for the
/// baseline x86-64 (SSE2, 2-wide f64) and for AVX2 (4-wide f64 lanes, three-operand
/// forms), chosen at run time by the CPU's features (the `multiversion` crate does the
/// detection and the dispatch), so one binary runs everywhere and uses the wide lanes where
/// they exist. Rust never fuses a·b + c on its own, so the general path gives the same bits
/// in both; an AVX-512 clone measured no faster (±1%). The packet kernel is compiled for
/// each width's own features (`packet::Kernel`); at one lane it inlines here, where FMA
/// makes its fused multiply-adds single instructions (without FMA, the C library's `fma`).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn render_tile(
    tracer: &mut Tracer,
    scene: &Scene,
    offsets: &[(f64, f64)],
    (x0, x1): (usize, usize),
    (y0, y1): (usize, usize),
    px: &mut Vec<Rgb>,
) {
    let Some(path) = ray_path(scene) else {
        for j in y0..y1 {
            for i in x0..x1 {
                px.push(tracer.pixel(scene, offsets, i, j));
            }
        }
        return;
    };
    let tw = x1 - x0;
    px.clear();
    px.resize(tw * (y1 - y0), Rgb::ZERO);
    let index = |(a, b): (usize, usize)| (b - y0) * tw + a - x0;
    for_each_packet(tracer, scene, path, offsets, (x0, x1), (y0, y1), |tracer, packet, at| {
        let (sample, stats) = tracer.trace_packet_sums(scene, packet, path);
        for k in 0..packet.len() {
            px[index(at[k])] += sample[k];
            tracer.totals.add(&RayTotals::ray(&stats[k]));
        }
    });
    let n = offsets.len() as f64;
    for p in px.iter_mut() {
        *p /= n;
    }
}

/// Walks a tile's camera rays in packets, as the packet kernels want them: per sub-pixel
/// sample, the tile's segment list (`Accel::begin_tile`), then per 8×8 block a narrower one
/// (`Accel::begin_block`), then packets of 2×2 pixels (four lanes) or two of them side by
/// side (eight), one ray each (fewer at the tile's edges); `visit(tracer, rays, pixels)`
/// gets each packet's rays and their pixels. Inlined into each caller, with its features.
#[inline(always)]
pub(crate) fn for_each_packet(
    tracer: &mut Tracer,
    scene: &Scene,
    path: Path,
    offsets: &[(f64, f64)],
    (x0, x1): (usize, usize),
    (y0, y1): (usize, usize),
    mut visit: impl FnMut(&mut Tracer, &[Ray], &[(usize, usize)]),
) {
    let (bw, bh) = match path.lanes() {
        8 => (4, 2),
        4 => (2, 2),
        _ => (1, 1),
    };
    let tw = x1 - x0;
    let index = |(a, b): (usize, usize)| (b - y0) * tw + a - x0;
    for &(da, db) in offsets {
        let mut rays = std::mem::take(&mut tracer.tile_rays);
        rays.clear();
        for j in y0..y1 {
            for i in x0..x1 {
                rays.push(scene.ray(scene.camera.direction(i, j, da, db)));
            }
        }
        scene.accel.begin_tile(&rays, &mut tracer.query);
        let mut block_rays = std::mem::take(&mut tracer.block_rays);
        for by in (y0..y1).step_by(BLOCK) {
            for bx in (x0..x1).step_by(BLOCK) {
                // The block's own list, then its packets.
                let (bx1, by1) = ((bx + BLOCK).min(x1), (by + BLOCK).min(y1));
                block_rays.clear();
                for j in by..by1 {
                    block_rays.extend_from_slice(&rays[index((bx, j))..index((bx, j)) + (bx1 - bx)]);
                }
                scene.accel.begin_block(&block_rays, &mut tracer.query);
                for j in (by..by1).step_by(bh) {
                    for i in (bx..bx1).step_by(bw) {
                        // Lanes in fours: each 2×2 block (left, then right) in reading order.
                        let mut at = [(i, j); PACKET];
                        let mut n = 0;
                        for (a, b) in
                            [(0, 0), (1, 0), (0, 1), (1, 1), (2, 0), (3, 0), (2, 1), (3, 1)].into_iter().take(bw * bh)
                        {
                            if i + a < bx1 && j + b < by1 {
                                at[n] = (i + a, j + b);
                                n += 1;
                            }
                        }
                        let mut packet = [rays[index(at[0])]; PACKET];
                        for k in 1..n {
                            packet[k] = rays[index(at[k])];
                        }
                        visit(tracer, &packet[..n], &at[..n]);
                    }
                }
                scene.accel.end_block(&mut tracer.query);
            }
        }
        tracer.block_rays = block_rays;
        scene.accel.end_tile(&mut tracer.query);
        tracer.tile_rays = rays;
    }
}

/// Asks the CPU to bring the cache lines of `x` closer (a hint: no effect on results).
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn prefetch<T>(_: &T) {}

/// Asks the CPU to bring the cache lines of `x` closer (a hint: no effect on results).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch<T>(x: &T) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    let p = (x as *const T).cast::<i8>();
    for line in 0..std::mem::size_of::<T>().div_ceil(64) {
        // SAFETY: a prefetch never faults and reads nothing into the program; the address
        // stays within (or one line past the start of the last line of) `x`, computed
        // with wrapping arithmetic.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line)) };
    }
}

/// The SIMD path of camera rays in this scene on this CPU ([`crate::simd::path`]: the
/// widest it has, or the one `SUNSHAFT_SIMD` names), or `None` where the kernel does not
/// apply (side crossings other than exact, or no per-beam views from the camera): then
/// each ray is traced alone ([`Tracer::trace`]).
#[inline(always)]
pub fn ray_path(scene: &Scene) -> Option<Path> {
    (scene.method == SideMethod::Exact && scene.views.beams() == scene.beams.len()).then(crate::simd::path)
}

/// Which ray path this CPU runs (for the benchmarks' records).
pub fn simd_path() -> &'static str {
    match crate::simd::path().name() {
        "avx512" => "AVX-512F, eight rays per packet (detected at run time)",
        "avx2x2" => "AVX2, eight rays per packet in pairs of registers (detected at run time)",
        "avx2" => "AVX2, four rays per packet (SUNSHAFT_SIMD=avx2)",
        "avx2f32" => "AVX2, eight rays per packet in f32 lanes (SUNSHAFT_SIMD=avx2f32)",
        _ => "scalar, one ray per packet (no AVX2 detected, or SUNSHAFT_SIMD=scalar)",
    }
}

/// Average finder and crossing counts over every `stride`-th pixel centre (for benchmarks
/// and diagnostics): (rays, beam tests per ray, crossed stretches per ray).
pub fn sample_stats(scene: &Scene, stride: usize) -> (usize, f64, f64) {
    let mut tracer = Tracer::default();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let stride = stride.max(1);
    let (mut n, mut tests, mut cross) = (0usize, 0u64, 0u64);
    for j in (0..h).step_by(stride) {
        for i in (0..w).step_by(stride) {
            let ray = scene.ray(scene.camera.direction(i, j, 0.5, 0.5));
            let s = tracer.trace(scene, &ray, |_, _| {});
            n += 1;
            tests += s.beam_tests;
            cross += s.crossings;
        }
    }
    (n, tests as f64 / n.max(1) as f64, cross as f64 / n.max(1) as f64)
}
