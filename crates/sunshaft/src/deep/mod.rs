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
//! 2. **Bins.** With `max_samples` = N > 0, the pixel's depth range is cut into 8·N equal
//!    buckets (16 to 256), each stretch's light spread into the buckets it overlaps (as
//!    above, evenly over its depth), and consecutive buckets merged into at most N bins,
//!    each closed once the light in front of its back reaches the next N-quantile of the
//!    pixel's light (summed over R, G and B): each bin holds about 1/N of the pixel, so a
//!    holdout at any depth, which splits one bin, is off by at most that bin's light. A bin's
//!    Z and ZBack are where light begins and ends in it. No sort: linear in the stretches.
//!    N = 0 keeps every elementary interval (sorted: n log n).
//!
//! Samples have A = 0 (the light is additive): a holdout at depth z keeps the samples in
//! front of z whole and the one that straddles z in proportion of its depth in front
//! ([`holdout`], OpenEXR's rule for a volumetric sample of no opacity).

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
    /// The buckets of [`buckets`]: their light and where light begins and ends in them.
    light: Vec<[f64; 3]>,
    begins: Vec<f64>,
    ends: Vec<f64>,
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

/// [`bin`] with `max_samples` ≥ 1 and the stretches' depth range (lo, hi) already known
/// (the nearest z0 and the farthest z1; a caller that gathers the stretches tracks it).
pub fn bin_within(
    stretches: &[Stretch],
    (lo, hi): (f64, f64),
    max_samples: usize,
    scratch: &mut Scratch,
    out: &mut Vec<Sample>,
) {
    let Scratch { light, begins, ends, intervals, .. } = scratch;
    let mut buckets = Buckets::new(lo, hi, bucket_count(max_samples), light, begins, ends);
    for s in stretches {
        buckets.add(s);
    }
    buckets.samples(max_samples, intervals, out);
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

/// How many depth buckets [`Buckets`] uses for `max_samples` bins.
pub fn bucket_count(max_samples: usize) -> usize {
    (8 * max_samples).clamp(16, 256)
}

/// Light binned by depth (step 2 above): `n` equal buckets over [lo, hi] in three slices
/// of `n` entries (their light, and where light begins and ends in each), which the caller
/// owns, so that many pixels' buckets can live in one buffer.
pub struct Buckets<'a> {
    grid: Grid,
    light: &'a mut [[f64; 3]],
    begins: &'a mut [f64],
    ends: &'a mut [f64],
}

impl<'a> Buckets<'a> {
    /// Empty buckets over [lo, hi] in the given vectors (resized to `n` and cleared).
    pub fn new(
        lo: f64,
        hi: f64,
        n: usize,
        light: &'a mut Vec<[f64; 3]>,
        begins: &'a mut Vec<f64>,
        ends: &'a mut Vec<f64>,
    ) -> Buckets<'a> {
        light.clear();
        light.resize(n, [0.0; 3]);
        begins.clear();
        begins.resize(n, f64::INFINITY);
        ends.clear();
        ends.resize(n, f64::NEG_INFINITY);
        Buckets::over(lo, hi, light, begins, ends)
    }

    /// Buckets over [lo, hi] in slices that are already cleared (light 0, begins +∞, ends
    /// −∞), one bucket an entry.
    pub fn over(
        lo: f64,
        hi: f64,
        light: &'a mut [[f64; 3]],
        begins: &'a mut [f64],
        ends: &'a mut [f64],
    ) -> Buckets<'a> {
        Buckets::on(Grid::new(lo, hi, light.len()), light, begins, ends)
    }

    /// Buckets of `grid` in slices that are already cleared.
    #[inline(always)]
    pub fn on(grid: Grid, light: &'a mut [[f64; 3]], begins: &'a mut [f64], ends: &'a mut [f64]) -> Buckets<'a> {
        Buckets { grid, light, begins, ends }
    }

    /// Adds a stretch's light, spread evenly over its depth into the buckets it overlaps
    /// (a depth outside [lo, hi] counts in the first or last bucket).
    #[inline(always)]
    pub fn add(&mut self, s: &Stretch) {
        let n = self.light.len();
        let Grid { lo, width, per_depth } = self.grid;
        // `as usize` saturates: a depth a rounding below `lo` is bucket 0.
        let bucket = |z: f64| (((z - lo) * per_depth) as usize).min(n - 1);
        let (b0, b1) = (bucket(s.z0), bucket(s.z1));
        if b0 == b1 {
            // Most stretches: within one bucket.
            self.light[b0] = std::array::from_fn(|c| self.light[b0][c] + s.rgb[c]);
            self.begins[b0] = self.begins[b0].min(s.z0);
            self.ends[b0] = self.ends[b0].max(s.z1);
            return;
        }
        // Across buckets: the first takes from z0 and the last to z1 (even past [lo, hi], so
        // that no light is lost to rounding), the ones between their width.
        let len = s.z1 - s.z0;
        for b in b0..=b1 {
            let from = if b == b0 { s.z0 } else { lo + b as f64 * width };
            let to = if b == b1 { s.z1 } else { lo + (b + 1) as f64 * width };
            let fraction = (to - from).max(0.0) / len;
            self.light[b] = std::array::from_fn(|c| self.light[b][c] + fraction * s.rgb[c]);
            self.begins[b] = self.begins[b].min(from);
            self.ends[b] = self.ends[b].max(to);
        }
    }

    /// The light of all buckets (the flat pixel).
    pub fn total(&self) -> [f64; 3] {
        self.light.iter().fold([0.0; 3], |a, l| std::array::from_fn(|c| a[c] + l[c]))
    }

    /// At most `max_samples` (≥ 1) samples: the buckets with light merged at the light's
    /// quantiles, into `out` (cleared first); `intervals` is scratch.
    pub fn samples(&self, max_samples: usize, intervals: &mut Vec<Interval>, out: &mut Vec<Sample>) {
        out.clear();
        intervals.clear();
        for b in 0..self.light.len() {
            push(intervals, Interval { z0: self.begins[b], z1: self.ends[b], rgb: self.light[b] });
        }
        let total: f64 = intervals.iter().map(Interval::weight).sum();
        let mut bin: Option<Interval> = None;
        let mut before = 0.0;
        let mut quantile = 1;
        for &interval in intervals.iter() {
            before += interval.weight();
            let merged = match bin {
                Some(b) => {
                    Interval { z0: b.z0, z1: interval.z1, rgb: std::array::from_fn(|c| b.rgb[c] + interval.rgb[c]) }
                }
                None => interval,
            };
            // Close the bin once the light up to its back reaches the next quantile (the last
            // bin takes whatever remains).
            if quantile < max_samples && before >= total * quantile as f64 / max_samples as f64 {
                out.push(merged.sample());
                bin = None;
                while quantile < max_samples && before >= total * quantile as f64 / max_samples as f64 {
                    quantile += 1;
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
