//! Eight stretches into their buckets at once with AVX-512: [`GridLanes::split`] and
//! [`Buckets::put`] for the eight lanes of a kernel call (lane = pixel, each with its own
//! buckets), the bucket records read and written with gathers and scatters instead of one
//! lane after the other. The same arithmetic, operation for operation (no fused multiply-add,
//! the same comparisons), so the buckets get the same bits as the lane-by-lane update
//! (test `eight_lanes_at_once_are_lane_by_lane` below).
//!
//! Written by hand: no crate gathers and scatters records, and the compiler does not turn
//! the lane loop's indexed updates into scatters.
//!
//! Soundness: a function here runs only with an [`Avx512`] token, which exists only where
//! the CPU has AVX-512F, AVX2 and FMA (`simd::avx512`); every index a gather or scatter uses
//! is clamped to the lanes' own buckets inside `cells` (see [`put8_in`]).

use super::{Bucket, GridLanes};
use crate::simd::Avx512;
use std::arch::x86_64::*;

/// Adds the stretches [z0, z1] of light `rgb` of the lanes in `lanes` (bits), lane l into
/// `cells[l·nb..(l + 1)·nb]` on grid l of `grids`, as [`GridLanes::split`] then
/// [`Buckets::put`](super::Buckets::put) would, for every lane whose stretch lies within one
/// bucket or across one edge; returns the lanes of the others (over more than two buckets,
/// rare), which the caller adds one by one.
///
/// # Panics
/// If `cells` holds fewer than 8·`nb` buckets, or `nb` is 0 or above 2¹⁶.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn put8(
    _isa: Avx512,
    grids: &GridLanes<8>,
    nb: usize,
    cells: &mut [Bucket],
    z0: &[f64; 8],
    z1: &[f64; 8],
    rgb: [&[f64; 8]; 3],
    lanes: u8,
) -> u8 {
    assert!((1..=1 << 16).contains(&nb) && cells.len() >= 8 * nb, "{} buckets for 8 × {nb}", cells.len());
    // SAFETY: the token proves the CPU has the features `put8_in` is compiled for (module
    // text); its memory accesses are checked there.
    unsafe { put8_in(grids, nb, cells, z0, z1, rgb, lanes) }
}

/// [`put8`]'s body, compiled for AVX-512F.
///
/// # Safety
/// The CPU must have AVX-512F, AVX2 and FMA; `cells.len() ≥ 8·nb`, 1 ≤ nb ≤ 2¹⁶ (asserted by
/// [`put8`]). Then every access is inside `cells`: a lane's bucket index is clamped to
/// [0, nb − 1] as an integer (whatever the floating-point values), so its record starts at
/// byte 32·(l·nb + b) < 32·8·nb, and a gather or scatter touches one of its four 8-byte words
/// (light R, G, B; begin and end). `Bucket` is `repr(C)`, 32 bytes: light at 0, 8, 16, begin
/// at 24 and end at 28 (the low and high halves of the fourth word), and any bits are a valid
/// f32 or f64.
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn put8_in(
    grids: &GridLanes<8>,
    nb: usize,
    cells: &mut [Bucket],
    z0: &[f64; 8],
    z1: &[f64; 8],
    rgb: [&[f64; 8]; 3],
    lanes: u8,
) -> u8 {
    const _: () = assert!(std::mem::size_of::<Bucket>() == 32 && std::mem::offset_of!(Bucket, begin) == 24);
    const _: () = assert!(std::mem::offset_of!(Bucket, end) == 28);
    // SAFETY (the loads): each reads the eight f64 of an [f64; 8].
    let load = |a: &[f64; 8]| unsafe { _mm512_loadu_pd(a.as_ptr()) };
    let (lo, width, per) = (load(&grids.lo), load(&grids.width), load(&grids.per_depth));
    let (front, back) = (load(z0), load(z1));
    let light = rgb.map(load);

    // The buckets of the ends, as `GridLanes::split`: clamped in floating point (max_pd and
    // min_pd pick as its comparisons `t > 0`, `t > top` do, a NaN becoming 0), then as
    // integers, which keeps every index inside `cells` whatever the values.
    let top = _mm512_set1_pd((nb - 1) as f64);
    let bucket = |z: __m512d| {
        let t = _mm512_min_pd(_mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(z, lo), per), _mm512_setzero_pd()), top);
        _mm256_max_epi32(
            _mm256_min_epi32(_mm512_cvttpd_epi32(t), _mm256_set1_epi32(nb as i32 - 1)),
            _mm256_setzero_si256(),
        )
    };
    let (b0, b1) = (bucket(front), bucket(back));
    let after = _mm256_add_epi32(b0, _mm256_set1_epi32(1));
    // The edge after b0, clamped to the stretch (`edge < z0` first, then `edge > z1`).
    let raw = _mm512_add_pd(lo, _mm512_mul_pd(_mm512_cvtepi32_pd(after), width));
    let edge = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(raw, back), raw, back);
    let edge = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(raw, front), edge, front);
    let len = _mm512_max_pd(_mm512_sub_pd(back, front), _mm512_set1_pd(f64::MIN_POSITIVE));
    let f0 = _mm512_div_pd(_mm512_sub_pd(edge, front), len);
    let part0 = light.map(|l| _mm512_mul_pd(f0, l));
    let part1 = [0, 1, 2].map(|c| _mm512_sub_pd(light[c], part0[c]));

    // Which lanes take which update: over more than two buckets, to the caller; within one
    // bucket, both parts into b0 in turn (the same roundings as two updates of one record);
    // across one edge, b0 and b1, two records.
    let mask = |v: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(v)) as u8;
    let across = lanes & mask(_mm256_cmpgt_epi32(b1, after));
    let same = mask(_mm256_cmpeq_epi32(b1, b0));
    let first = lanes & !across;
    let second = first & !same;

    // Indices in 8-byte words from `cells`' start: lane l's buckets begin at word 4·l·nb.
    let lane0 = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(4 * nb as i32));
    let (at0, at1) =
        (_mm256_add_epi32(lane0, _mm256_slli_epi32::<2>(b0)), _mm256_add_epi32(lane0, _mm256_slli_epi32::<2>(b1)));
    let word = |at: __m256i, k: i32| _mm256_add_epi32(at, _mm256_set1_epi32(k));
    let words = cells.as_mut_ptr().cast::<f64>();

    // Where light begins and ends, as the fourth word's f32 halves: (begin, end) pairs of
    // the depths in f32, `min` on the begin halves and `max` on the end halves (minps and
    // maxps pick as `Buckets::put`'s comparisons do).
    let (front32, edge32, back32) = (_mm512_cvtpd_ps(front), _mm512_cvtpd_ps(edge), _mm512_cvtpd_ps(back));
    let pair = |b: __m256, e: __m256| {
        let (b, e) = (_mm512_cvtepu32_epi64(_mm256_castps_si256(b)), _mm512_cvtepu32_epi64(_mm256_castps_si256(e)));
        _mm512_castsi512_ps(_mm512_or_si512(b, _mm512_slli_epi64::<32>(e)))
    };
    let (span0, span1) = (pair(front32, edge32), pair(edge32, back32));
    let widen =
        |new: __m512, old: __m512| _mm512_mask_blend_ps(0xAAAA, _mm512_min_ps(new, old), _mm512_max_ps(new, old));

    // SAFETY (gathers and scatters): indices inside `cells` (function text); masked-off
    // lanes touch no memory. A lane's b0 and b1 records are distinct where both are written
    // (`second` excludes b1 = b0), and lanes never share records, so no scatter overlaps
    // another's lanes and the order of the two updates does not matter.
    unsafe {
        for c in 0..3 {
            let w = word(at0, c as i32);
            let old = _mm512_mask_i32gather_pd::<8>(_mm512_setzero_pd(), first, w, words);
            let new = _mm512_add_pd(old, part0[c]);
            let new = _mm512_mask_add_pd(new, same, new, part1[c]);
            _mm512_mask_i32scatter_pd::<8>(words, first, w, new);
        }
        let w = word(at0, 3);
        let old = _mm512_castpd_ps(_mm512_mask_i32gather_pd::<8>(_mm512_setzero_pd(), first, w, words));
        let new = widen(span0, old);
        // (A record's pair is one 64-bit lane.)
        let new = _mm512_mask_blend_pd(same, _mm512_castps_pd(new), _mm512_castps_pd(widen(span1, new)));
        _mm512_mask_i32scatter_pd::<8>(words, first, w, new);
        if second != 0 {
            for (c, part) in (0..).zip(part1) {
                let w = word(at1, c);
                let old = _mm512_mask_i32gather_pd::<8>(_mm512_setzero_pd(), second, w, words);
                _mm512_mask_i32scatter_pd::<8>(words, second, w, _mm512_add_pd(old, part));
            }
            let w = word(at1, 3);
            let old = _mm512_castpd_ps(_mm512_mask_i32gather_pd::<8>(_mm512_setzero_pd(), second, w, words));
            _mm512_mask_i32scatter_pd::<8>(words, second, w, _mm512_castps_pd(widen(span1, old)));
        }
    }
    across
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deep::{Buckets, Grid};

    /// A small xorshift generator in [0, 1) (the tests need no crate for it).
    fn rand_from(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Feeds `rounds` calls of stretches from `stretch` (round, lane → z0, z1) on `grids` of
    /// `nb` buckets to both updates; asserts every bucket's bits agree and returns how many
    /// stretches were within one bucket, across one edge and over more.
    fn compare(
        isa: Avx512,
        nb: usize,
        grids: [Grid; 8],
        rounds: usize,
        rand: &mut impl FnMut() -> f64,
        mut stretch: impl FnMut(usize, usize, &mut dyn FnMut() -> f64) -> (f64, f64),
    ) -> [usize; 3] {
        let lanes = GridLanes::of(&grids);
        let (mut a, mut b) = (vec![Bucket::EMPTY; 8 * nb], vec![Bucket::EMPTY; 8 * nb]);
        let mut kinds = [0usize; 3];
        for round in 0..rounds {
            let ends: [(f64, f64); 8] = std::array::from_fn(|l| stretch(round, l, &mut *rand));
            let (z0, z1) = (ends.map(|e| e.0), ends.map(|e| e.1));
            let rgb: [[f64; 8]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| rand()));
            let valued = (rand() * 256.0) as u8;
            let left = put8(isa, &lanes, nb, &mut a, &z0, &z1, [&rgb[0], &rgb[1], &rgb[2]], valued);
            for l in (0..8).filter(|l| left >> l & 1 == 1) {
                let s = crate::deep::Stretch { z0: z0[l], z1: z1[l], rgb: rgb.map(|c| c[l]) };
                Buckets::on(grids[l], &mut a[l * nb..(l + 1) * nb]).add(&s);
            }
            let split = lanes.split(nb, &z0, &z1, &rgb);
            for l in (0..8).filter(|l| valued >> l & 1 == 1) {
                Buckets::on(grids[l], &mut b[l * nb..(l + 1) * nb]).put(&split, l, &z0, &z1, &rgb);
                let k = (split.b1[l] - split.b0[l]).clamp(0.0, 2.0) as usize;
                kinds[k] += 1;
            }
            assert_eq!(left & !valued, 0, "round {round}: a lane left that was not given");
        }
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let bits = |c: &Bucket| (c.light.map(f64::to_bits), c.begin.to_bits(), c.end.to_bits());
            assert_eq!(bits(x), bits(y), "{nb} buckets: bucket {} of lane {}", k % nb, k / nb);
        }
        kinds
    }

    /// The eight-lane update gives every bucket the bits that the lane-by-lane one gives
    /// (split, then put, or the spread over more than two buckets), over many random
    /// stretches: within one bucket, across one edge, over many, of no depth, outside the
    /// grid, and on grids of no width.
    #[test]
    fn eight_lanes_at_once_are_lane_by_lane() {
        let Some(isa) = Avx512::detect() else {
            eprintln!("SKIPPED: this CPU has no AVX-512F; the eight-lane bucket update is not tested here");
            return;
        };
        let nb = 16;
        let mut rand = rand_from(0x9e3779b97f4a7c15);
        let bounds: [(f64, f64); 8] = std::array::from_fn(|l| {
            let lo = 1.0 + 10.0 * rand();
            (lo, if l == 5 { lo } else { lo + 0.5 + 5.0 * rand() })
        });
        let grids = bounds.map(|(lo, hi)| Grid::new(lo, hi, nb));
        let kinds = compare(isa, nb, grids, 4000, &mut rand, |round, l, rand| {
            // Mostly on the grid, some a little outside.
            let (lo, hi) = bounds[l];
            let z0 = lo - 0.2 + (hi - lo + 0.4) * rand();
            let len = [0.0, 0.1, 0.3, 2.0][round % 4] * rand();
            (z0, z0 + if l == 3 { 0.0 } else { len })
        });
        assert!(kinds.iter().all(|&k| k > 1000), "each kind of stretch often enough: {kinds:?}");
    }

    /// The same on the odd cases: ends exactly on a bucket edge and one ulp either side, ±0,
    /// negative and huge depths, stretches whose ends come reversed, grids of one to 256
    /// buckets, of no width, of a tiny width and at negative depths (a review found the
    /// lane-by-lane split disagreeing where a product is 0 × ∞; these hold it to put8's
    /// rule).
    #[test]
    fn eight_lanes_agree_on_edges_and_odd_values() {
        let Some(isa) = Avx512::detect() else {
            eprintln!("SKIPPED: this CPU has no AVX-512F; the eight-lane bucket update is not tested here");
            return;
        };
        let mut rand = rand_from(0x2545f4914f6cdd1d);
        for nb in [1, 2, 3, 16, 256] {
            let bounds: [(f64, f64); 8] = [
                (0.0, 1.0),
                (2.0, 2.0),
                (-3.0, -1.0),
                (5.0, 5.0 + 1e-300),
                (1.0, 1e300),
                (0.5, 7.25),
                (-0.0, 0.0),
                (0.0, 1e-310), // one over the width overflows to ∞
            ];
            let grids = bounds.map(|(lo, hi)| Grid::new(lo, hi, nb));
            let kinds = compare(isa, nb, grids, 600, &mut rand, |round, l, rand| {
                let (lo, hi) = bounds[l];
                let edge = lo + ((rand() * (nb + 1) as f64) as usize) as f64 * (hi - lo) / nb as f64;
                let z0 = match round % 7 {
                    0 => edge,
                    1 => edge.next_up(),
                    2 => edge.next_down(),
                    3 => [0.0, -0.0, -1.0, 1e300][(rand() * 4.0) as usize],
                    _ => lo - 1.0 + (hi - lo + 2.0).min(1e6) * rand(),
                };
                let len = [0.0, (hi - lo) / nb as f64, 3.0 * (hi - lo).min(1e6)][(rand() * 3.0) as usize] * rand();
                // Some reversed (z1 < z0), as a negative depth scale would give.
                (z0, if round % 5 == 4 { z0 - len } else { z0 + len })
            });
            assert!(nb < 3 || (kinds[1] > 0 && kinds[2] > 0), "{nb} buckets: {kinds:?}");
        }
    }
}
