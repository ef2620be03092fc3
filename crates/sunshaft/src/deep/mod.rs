//! Deep pixels: the light a pixel's rays scatter toward the camera, kept where along the
//! view it comes from, for deep compositing (docs/model.md §8; OpenEXR 2.0 deep samples).
//!
//! A pixel's rays cross many beams, and the crossed stretches overlap in depth (beams of
//! neighbouring triangles). They become samples in two steps:
//!
//! 1. **Elementary intervals.** Every stretch's light is spread evenly over its depth range
//!    [z0, z1] (its density value / (z1 − z0)); cut at every stretch's ends, depth splits into
//!    intervals that no end falls inside, and each gets the light of the stretches over it.
//!    The intervals never overlap, and their light sums to the pixel's exactly (to rounding).
//!    A stretch of no depth (a ray grazing a beam) is an interval of no depth.
//! 2. **Bins.** With `max_samples` = N > 0, a depth range is cut into 8·N equal buckets
//!    (16 to 256), each stretch's light spread into the buckets it overlaps (as above,
//!    evenly over its depth), and consecutive buckets merged into at most N bins, each
//!    closed once the light in front of its back reaches the next N-quantile of the pixel's
//!    light (summed over R, G and B): each bin holds about 1/N of the pixel, so a holdout at
//!    any depth, which splits one bin, is off by at most that bin's light. A bin's Z and
//!    ZBack are where light begins and ends in it. No sort: linear in the stretches. The
//!    renderer's range is the part of its rays inside the beams' box (`render::deep`),
//!    known before a pixel is traced, so that each stretch is binned as it comes and never
//!    stored; [`bin`]'s is the stretches' own.
//!    N = 0 keeps every elementary interval (sorted: n log n).
//!
//! Samples have A = 0 (the light is additive): a holdout at depth z keeps the samples in
//! front of z whole and the one that straddles z in proportion of its depth in front
//! ([`holdout`], OpenEXR's rule for a volumetric sample of no opacity).

#[cfg(target_arch = "x86_64")]
pub mod avx512;

/// A crossed stretch of one ray: its depth range (in output units, [`DeepSettings::z`]) and
/// its light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    /// The depth where the ray enters the beam.
    pub z0: f64,
    /// The depth where the ray leaves the beam (≥ `z0`).
    pub z1: f64,
    /// The light the stretch adds to the pixel, linear RGB.
    pub rgb: [f64; 3],
}

/// One deep sample: the light scattered toward the camera between depth `z` and `z_back`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The front depth (EXR `Z`).
    pub z: f32,
    /// The back depth (EXR `ZBack`, ≥ `z`).
    pub z_back: f32,
    /// The light, linear RGB; a pixel's samples sum to its flat value (to rounding).
    pub rgb: [f32; 3],
}

/// Which distance a sample's depth is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depth {
    /// Along the camera's view axis (what most renderers write as Z).
    Planar,
    /// Along the pixel's ray.
    Ray,
}

/// How deep images are made: `[deep]` of a scene file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeepSettings {
    /// Which distance a sample's depth is, in scene units. Default [`Depth::Planar`].
    pub z: Depth,
    /// At most this many samples per pixel; 0 = every elementary interval. Default 8.
    pub max_samples: usize,
    /// Colour (and alpha) as 16-bit half floats (true) or 32-bit floats; depths are always
    /// 32-bit. Default true.
    pub half: bool,
    /// How the deep image's chunks are compressed. Default
    /// [`Zips`](crate::output::deep::Compression::Zips).
    pub compression: crate::output::deep::Compression,
}

impl Default for DeepSettings {
    fn default() -> Self {
        DeepSettings {
            z: Depth::Planar,
            max_samples: 8,
            half: true,
            compression: crate::output::deep::Compression::Zips,
        }
    }
}

/// Reusable buffers of [`bin`] (no allocation per pixel).
#[derive(Debug, Default)]
pub struct Scratch {
    /// (depth as ordered bits, end-or-start flag and stretch index): see [`elementary`].
    events: Vec<(u64, u32)>,
    density: Vec<[f64; 3]>,
    intervals: Vec<Interval>,
    /// The buckets of [`Buckets`].
    buckets: Vec<Bucket>,
}

/// The samples of one pixel from its stretches (any order), into `out` (cleared first),
/// sorted front to back and never overlapping.
pub fn bin(stretches: &[Stretch], max_samples: usize, scratch: &mut Scratch, out: &mut Vec<Sample>) {
    out.clear();
    if max_samples == 0 {
        elementary(stretches, scratch);
        out.extend(scratch.intervals.iter().map(|i| i.sample()));
        return;
    }
    let bounds = stretches.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s.z0), hi.max(s.z1)));
    bin_within(stretches, bounds, max_samples, scratch, out);
}

/// [`bin`] with `max_samples` ≥ 1 on the buckets of the depth range (lo, hi): the
/// stretches' own (the nearest z0 and the farthest z1), or one that holds them (the
/// renderer's, its rays' range; a depth outside counts in the first or last bucket).
pub fn bin_within(
    stretches: &[Stretch],
    (lo, hi): (f64, f64),
    max_samples: usize,
    scratch: &mut Scratch,
    out: &mut Vec<Sample>,
) {
    let mut buckets = Buckets::new(lo, hi, bucket_count(max_samples), &mut scratch.buckets);
    for s in stretches {
        buckets.add(s);
    }
    buckets.samples(max_samples, out);
}

/// Where the buckets of one pixel lie: `n` equal ones from `lo`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    lo: f64,
    width: f64,
    per_depth: f64,
}

impl Grid {
    /// `n` equal buckets over [lo, hi] (one, of no width, if hi ≤ lo).
    pub fn new(lo: f64, hi: f64, n: usize) -> Grid {
        let width = if hi > lo { (hi - lo) / n.max(1) as f64 } else { 0.0 };
        Grid { lo, width, per_depth: if width > 0.0 { 1.0 / width } else { 0.0 } }
    }
}

/// N grids side by side, lane = pixel (structure of arrays: [`GridLanes::split`] runs in
/// SIMD lanes).
#[derive(Debug, Clone, Copy)]
pub struct GridLanes<const N: usize> {
    lo: [f64; N],
    width: [f64; N],
    per_depth: [f64; N],
}

/// Where N stretches (lane = stretch, each on its lane's grid) go among their buckets: the
/// buckets of their ends, and, for a stretch within one bucket or across one edge (nearly
/// all), the light and depth range each of the two gets ([`Buckets::put`]).
#[derive(Debug, Clone, Copy)]
pub struct Split<const N: usize> {
    /// The buckets, as floating-point integers (the split's lanes convert nothing: a
    /// conversion to an integer does not vectorize; [`Buckets::put`] converts its lane's).
    b0: [f64; N],
    b1: [f64; N],
    part0: [[f64; N]; 3],
    part1: [[f64; N]; 3],
    /// Where the light begins (z0), crosses from b0 to b1 (the edge, clamped to the stretch)
    /// and ends (z1).
    depths: [[f32; N]; 3],
}

impl<const P: usize> GridLanes<P> {
    /// The grids, lane by lane.
    pub fn of(grids: &[Grid; P]) -> Self {
        GridLanes {
            lo: std::array::from_fn(|l| grids[l].lo),
            width: std::array::from_fn(|l| grids[l].width),
            per_depth: std::array::from_fn(|l| grids[l].per_depth),
        }
    }

    /// The split of the stretches [z0, z1] of light `rgb`, lane l on grid l (N ≤ P) of `n`
    /// buckets. Plain loops over the lanes, with no branch: the compiler vectorizes them.
    ///
    /// A stretch within one bucket or across one edge (2 : 1 on the production frame) is
    /// taken without a branch, which would be mispredicted a third of the time: the light in
    /// front of the edge after b0 goes to b0, the rest to b1 (b0 itself, with no light, when
    /// the stretch ends in front of the edge). No light is lost: the two parts sum to the
    /// stretch's light. Plain comparisons, not `f64::min`: depths are never NaN, and its NaN
    /// rule costs four instructions.
    #[inline(always)]
    pub fn split<const N: usize>(&self, n: usize, z0: &[f64; N], z1: &[f64; N], rgb: &[[f64; N]; 3]) -> Split<N> {
        // Clamped, so that the conversion in `put` cannot overflow (a depth a rounding below
        // `lo` is bucket 0).
        let top = (n - 1) as f64;
        let mut out =
            Split { b0: [0.0; N], b1: [0.0; N], part0: [[0.0; N]; 3], part1: [[0.0; N]; 3], depths: [[0.0; N]; 3] };
        for l in 0..N {
            // Clamped by plain comparisons, which make a NaN 0 (as `deep::avx512`'s max_pd
            // does; `clamp` would keep it and `floor` with it).
            let bucket = |z: f64| {
                let t = (z - self.lo[l]) * self.per_depth[l];
                let t = if t > 0.0 { t } else { 0.0 };
                (if t > top { top } else { t }).floor()
            };
            let (b0, b1) = (bucket(z0[l]), bucket(z1[l]));
            // The edge after b0, clamped to the stretch: the floor above and this product can
            // disagree by a rounding, and an edge outside [z0, z1] would give b0 a negative
            // share (and, for a stretch of no depth, an enormous one).
            let edge = self.lo[l] + (b0 + 1.0) * self.width[l];
            let edge = if edge < z0[l] {
                z0[l]
            } else if edge > z1[l] {
                z1[l]
            } else {
                edge
            };
            // Within one bucket the edge is z1, so f0 = 1; a stretch of no depth has
            // edge − z0 = 0: all its light goes to b1 = b0.
            let f0 = (edge - z0[l]) / (z1[l] - z0[l]).max(f64::MIN_POSITIVE);
            for ((p0, p1), light) in out.part0.iter_mut().zip(&mut out.part1).zip(rgb) {
                p0[l] = f0 * light[l];
                p1[l] = light[l] - p0[l];
            }
            (out.b0[l], out.b1[l]) = (b0, b1);
            let depths = [z0[l], edge, z1[l]];
            for (d, &v) in out.depths.iter_mut().zip(&depths) {
                d[l] = v as f32;
            }
        }
        out
    }
}

/// How many depth buckets [`Buckets`] uses for `max_samples` bins.
pub fn bucket_count(max_samples: usize) -> usize {
    (8 * max_samples).clamp(16, 256)
}

/// One depth bucket of [`Buckets`]: its light, and where light begins and ends in it (in
/// f32, as the samples have them: the rounding is monotone, so the nearest f32 of the
/// nearest depth is the nearest of the f32 depths). 32 bytes, two to a cache line: a
/// stretch updates one or two neighbouring buckets, a cache line or two; three arrays made
/// it three to six, and the deep job was 5% slower.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct Bucket {
    light: [f64; 3],
    begin: f32,
    end: f32,
}

impl Bucket {
    /// A bucket with no light (begins at +∞, ends at −∞).
    pub const EMPTY: Bucket = Bucket { light: [0.0; 3], begin: f32::INFINITY, end: f32::NEG_INFINITY };
}

/// Light binned by depth (step 2 above): `n` equal buckets over [lo, hi] in a slice of `n`
/// entries, which the caller owns, so that many pixels' buckets can live in one buffer.
pub struct Buckets<'a> {
    grid: Grid,
    cells: &'a mut [Bucket],
}

impl<'a> Buckets<'a> {
    /// Empty buckets over [lo, hi] in the given vector (resized to `n` and cleared).
    pub fn new(lo: f64, hi: f64, n: usize, cells: &'a mut Vec<Bucket>) -> Buckets<'a> {
        cells.clear();
        cells.resize(n, Bucket::EMPTY);
        Buckets::on(Grid::new(lo, hi, n), cells)
    }

    /// Buckets of `grid` in a slice of [`Bucket::EMPTY`] entries, one bucket an entry.
    #[inline(always)]
    pub fn on(grid: Grid, cells: &'a mut [Bucket]) -> Buckets<'a> {
        Buckets { grid, cells }
    }

    /// Adds a stretch's light, spread evenly over its depth into the buckets it overlaps
    /// (a depth outside [lo, hi] counts in the first or last bucket).
    #[inline(always)]
    pub fn add(&mut self, s: &Stretch) {
        let rgb = s.rgb.map(|c| [c]);
        let split = GridLanes::of(&[self.grid]).split(self.cells.len(), &[s.z0], &[s.z1], &rgb);
        self.put(&split, 0, &[s.z0], &[s.z1], &rgb);
    }

    /// Adds lane `l` of `split`, the split of the stretches `z0`, `z1`, `rgb` (lane = stretch),
    /// made on this grid.
    #[inline(always)]
    pub fn put<const N: usize>(
        &mut self,
        split: &Split<N>,
        l: usize,
        z0: &[f64; N],
        z1: &[f64; N],
        rgb: &[[f64; N]; 3],
    ) {
        let (b0, b1) = (split.b0[l] as usize, split.b1[l] as usize);
        if b1 > b0 + 1 {
            self.add_across(&Stretch { z0: z0[l], z1: z1[l], rgb: rgb.map(|c| c[l]) }, b0, b1);
            return;
        }
        let (front, edge, back) = (split.depths[0][l], split.depths[1][l], split.depths[2][l]);
        let c0 = &mut self.cells[b0];
        c0.light = std::array::from_fn(|c| c0.light[c] + split.part0[c][l]);
        c0.begin = if front < c0.begin { front } else { c0.begin };
        c0.end = if edge > c0.end { edge } else { c0.end };
        let c1 = &mut self.cells[b1];
        c1.light = std::array::from_fn(|c| c1.light[c] + split.part1[c][l]);
        c1.begin = if edge < c1.begin { edge } else { c1.begin };
        c1.end = if back > c1.end { back } else { c1.end };
    }

    /// [`Buckets::add`] for a stretch over more than two buckets, `b0` to `b1`: the first
    /// takes from z0 and the last to z1 (even past [lo, hi], so that no light is lost to
    /// rounding), the ones between their width.
    #[inline(never)]
    fn add_across(&mut self, s: &Stretch, b0: usize, b1: usize) {
        let Grid { lo, width, .. } = self.grid;
        // One division a stretch, not one a bucket (b1 > b0 + 1: the stretch has depth).
        let per_len = 1.0 / (s.z1 - s.z0).max(f64::MIN_POSITIVE);
        let edge = |b: usize| lo + b as f64 * width;
        let add = |cell: &mut Bucket, light: [f64; 3], from: f64, to: f64| {
            cell.light = std::array::from_fn(|c| cell.light[c] + light[c]);
            cell.begin = cell.begin.min(from as f32);
            cell.end = cell.end.max(to as f32);
        };
        let share = |from: f64, to: f64| s.rgb.map(|c| (to - from).max(0.0) * per_len * c);
        let (first, last) = (edge(b0 + 1), edge(b1));
        add(&mut self.cells[b0], share(s.z0, first), s.z0, first);
        // The buckets between take one share each, of their width.
        let inner = s.rgb.map(|c| width * per_len * c);
        for b in b0 + 1..b1 {
            add(&mut self.cells[b], inner, edge(b), edge(b + 1));
        }
        add(&mut self.cells[b1], share(last, s.z1), last, s.z1);
    }

    /// The light of all buckets (the flat pixel).
    pub fn total(&self) -> [f64; 3] {
        self.cells.iter().fold([0.0; 3], |a, b| std::array::from_fn(|c| a[c] + b.light[c]))
    }

    /// At most `max_samples` (≥ 1) samples: the buckets with light merged at the light's
    /// quantiles, into `out` (cleared first). Straight from the buckets, two passes (the
    /// total, then the bins): buckets overlap at most at a shared edge, so they need no
    /// merging first as [`elementary`]'s intervals do (two buckets whose light has no depth,
    /// at one f32 depth on each side of an edge, stay two intervals: valid samples either way).
    pub fn samples(&self, max_samples: usize, out: &mut Vec<Sample>) {
        out.clear();
        let interval = |b: &Bucket| Interval { z0: f64::from(b.begin), z1: f64::from(b.end), rgb: b.light };
        // A bucket without light weighs 0 (and adds nothing: every weight is ≥ 0).
        let total: f64 = self.cells.iter().map(|b| interval(b).weight()).sum();
        // The light in front of the back of the bin that closes at quantile q (computed
        // when q changes, not per interval: a division each was a tenth of this function).
        let share = |q: usize| total * q as f64 / max_samples as f64;
        let mut bin: Option<Interval> = None;
        let mut before = 0.0;
        let mut quantile = 1;
        let mut next = share(quantile);
        for interval in self.cells.iter().filter(|b| b.light != [0.0; 3]).map(interval) {
            before += interval.weight();
            let merged = match bin {
                Some(b) => {
                    Interval { z0: b.z0, z1: interval.z1, rgb: std::array::from_fn(|c| b.rgb[c] + interval.rgb[c]) }
                }
                None => interval,
            };
            // Close the bin once the light up to its back reaches the next quantile (the last
            // bin takes whatever remains).
            if quantile < max_samples && before >= next {
                out.push(merged.sample());
                bin = None;
                while quantile < max_samples && before >= next {
                    quantile += 1;
                    next = share(quantile);
                }
            } else {
                bin = Some(merged);
            }
        }
        out.extend(bin.map(|b| b.sample()));
    }
}

/// A depth interval and its light, in f64 until it becomes a sample.
#[derive(Debug, Clone, Copy)]
pub struct Interval {
    z0: f64,
    z1: f64,
    rgb: [f64; 3],
}

impl Interval {
    fn weight(&self) -> f64 {
        self.rgb.iter().map(|c| c.max(0.0)).sum()
    }

    fn sample(&self) -> Sample {
        Sample { z: self.z0 as f32, z_back: self.z1 as f32, rgb: self.rgb.map(|c| c as f32) }
    }
}

/// Orders depths as unsigned integers: the bits of a non-negative f64 (a negative depth, in
/// front of the camera's plane, cannot occur, and is clamped to 0).
fn depth_key(z: f64) -> u64 {
    z.max(0.0).to_bits()
}

/// The elementary intervals of `stretches` with light (step 1 above), front to back, into
/// `scratch.intervals`.
fn elementary(stretches: &[Stretch], scratch: &mut Scratch) {
    // Events as (depth, flag << 31 | stretch): the flag is 1 for a start, so that at equal
    // depths ends come first; sorted as plain integers.
    const START: u32 = 1 << 31;
    let Scratch { events, density: densities, intervals: out, .. } = scratch;
    events.clear();
    densities.clear();
    out.clear();
    for (k, s) in stretches.iter().enumerate() {
        let len = s.z1 - s.z0;
        densities.push(if len > 0.0 { s.rgb.map(|c| c / len) } else { [0.0; 3] });
        events.push((depth_key(s.z0), START | k as u32));
        events.push((depth_key(s.z1.max(s.z0)), k as u32));
    }
    events.sort_unstable();
    let mut density = [0.0f64; 3];
    let mut open = 0usize;
    let mut at = f64::NEG_INFINITY;
    for &(key, tagged) in events.iter() {
        let (z, k, start) = (f64::from_bits(key), (tagged & !START) as usize, tagged & START != 0);
        let s = &stretches[k];
        if z > at && open > 0 {
            push(out, Interval { z0: at, z1: z, rgb: density.map(|d| d * (z - at)) });
        }
        at = at.max(z);
        if s.z1 > s.z0 {
            let d = densities[k];
            if start {
                open += 1;
                density = std::array::from_fn(|c| density[c] + d[c]);
            } else {
                open -= 1;
                density = std::array::from_fn(|c| density[c] - d[c]);
                if open == 0 {
                    density = [0.0; 3]; // no drift carried past an empty stretch of depth
                }
            }
        } else if start {
            // A stretch of no depth: light at one depth.
            push(out, Interval { z0: z, z1: z, rgb: s.rgb });
        }
    }
}

/// Appends `i` if it has light, merging it into the last interval when that one has no
/// depth at the same place (several zero-depth stretches at one depth).
fn push(out: &mut Vec<Interval>, i: Interval) {
    if i.rgb.iter().all(|&c| c == 0.0) {
        return;
    }
    if let Some(last) = out.last_mut()
        && last.z0 == last.z1
        && i.z0 == i.z1
        && last.z0 == i.z0
    {
        last.rgb = std::array::from_fn(|c| last.rgb[c] + i.rgb[c]);
        return;
    }
    out.push(i);
}

/// The sum of a pixel's samples (flattening an image with A = 0 samples).
pub fn flatten(samples: &[Sample]) -> [f64; 3] {
    samples.iter().fold([0.0; 3], |acc, s| std::array::from_fn(|c| acc[c] + f64::from(s.rgb[c])))
}

/// The light in front of an opaque card at depth `z`: the samples whose back is at or in
/// front of it, plus the straddling one's colour × (z − Z)/(ZBack − Z).
pub fn holdout(samples: &[Sample], z: f64) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for s in samples {
        let (front, back) = (f64::from(s.z), f64::from(s.z_back));
        let fraction = if back <= z {
            1.0
        } else if front >= z {
            0.0
        } else {
            (z - front) / (back - front)
        };
        for (total, &c) in sum.iter_mut().zip(&s.rgb) {
            *total += fraction * f64::from(c);
        }
    }
    sum
}

#[cfg(test)]
mod tests;
