//! The packet kernel: N camera rays against one beam at once, lane = ray, one text for
//! every width (generic over [`crate::simd::Isa`]): one lane in plain Rust ([`Scalar`], every
//! CPU), four in AVX2 registers, eight in AVX-512 registers. [`Kernel`] compiles the text
//! for each width's CPU features.
//!
//! Neighbouring pixels' rays cross nearly the same beams, and the same way: entering and
//! leaving through the same sides, with one chord each. So the renderer traces pixels in
//! packets ([`super::Tracer::trace_packet`]): the union of the rays' candidate beams, and
//! for each beam this kernel, which does for all the rays what the general scalar path
//! ([`crate::beam::sweep::pieces`], [`crate::integrate::swept_contribution`]) does for one,
//! with the beam's data broadcast to every lane. Its only branches are on whole masks
//! (no lane in the beam: return; no lane with two roots: skip the gaps; ...).
//!
//! The kernel settles the common case: in its s-range each edge function u_k has at most
//! two roots, no two of the roots and range ends lie within the sliver tolerance where the
//! sweep is ill-conditioned, the rays are in the beam on one s-interval, the sweep is well
//! conditioned there, the chord does not turn back in the beam's fold band
//! (`poly::surely_monotone`), where it crosses an end of the ray's range Newton's method
//! finds the crossing (`crossing`), and (physical model) Simpson's rule passes its check.
//! Then each u_k has one sign on an interval of s or on the complement of one, the rays'
//! interval is the intersection of the three (a max, a min and the gaps cut out), and the
//! chord is one piece. A lane where any of this fails is marked `slow` (≈ 0.2% of beam
//! tests on the production frame), and the caller traces that ray and beam with the
//! general path — the one place the rare hard cases (chords that turn back at a fold,
//! near-degenerate sweeps) are handled.
//!
//! Every lane repeats the general path's floating-point operations in its order, except
//! that it fuses each multiply-add (FMA: one rounding instead of two, and a tenth of the
//! render time, the kernel being bound by its floating-point instructions) and keeps the
//! values' last steps in f32 lanes (the physical model's path, exponentials and Simpson's
//! rule, the thesis model's series: the general path has the weight and the exponentials in
//! f32 too), so it agrees with the general path to rounding: stretches to 10⁻⁹, values
//! within 4·10⁻⁶; and since every width does the same operations, all f64 widths give the
//! same bits (test `packets_agree_with_one_ray_at_a_time` in tests/methods.rs). The f32 lanes
//! (`simd::avx2f32`, [`Lanes::COARSE`](crate::simd::Lanes::COARSE)) agree to f32 rounding
//! instead, with extra hand-overs where that rounding could mislead (docs/model.md §7).
//!
//! The helpers inside the kernel are local macros, not closures: a closure is compiled
//! without the target features of the function it sits in when that function is generic,
//! so its lane operations would become calls (5× slower, measured).

use crate::base::{Model, Ray};
use crate::beam::Beam;
use crate::beam::sweep::{MIN_COS, Viewed};
use crate::integrate::Medium;
use crate::integrate::SIMPSON_ACCEPT;
use crate::integrate::sweep::PhaseConsts;
#[cfg(target_arch = "x86_64")]
use crate::simd::{Avx2, Avx2f32, Avx2x2, Avx512};
use crate::simd::{Isa, Lanes, Mask, Narrow, Scalar};

/// The mask type of width `I`.
type MaskOf<const N: usize, I> = <<I as Isa<N>>::F as Lanes<N>>::Mask;

/// What the kernel found, lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct BeamOut<const N: usize> {
    /// Lanes (bits) whose ray crosses the beam in one piece, found here.
    pub pieces: u32,
    /// Lanes (bits) the caller must trace with the general path.
    pub slow: u32,
    /// Where each lane's piece (a lane in `pieces`) starts in s, the beam's parameter
    /// (x = Σ λi (Pi + s ti), docs/model.md §3; scene units).
    pub s0: [f64; N],
    /// Where it ends in s.
    pub s1: [f64; N],
    /// The distance along the ray (m) at s0.
    pub r0: [f64; N],
    /// The distance along the ray at s1.
    pub r1: [f64; N],
    /// Its value (red, green, blue) where `valued` has the lane: every piece in the physical
    /// model; in the thesis model those whose bM is small in every channel (eq. 3.6 by its
    /// series), the others are left to `integrate::sweep::thesis_piece`.
    pub value: [[f64; N]; 3],
    /// Lanes (bits) whose `value` the kernel found.
    pub valued: u32,
}

/// `[e(0), e(1), e(2)]` for the expression `e` of `i`, written out (no closure: a closure
/// is compiled without the kernel's CPU features, module text).
macro_rules! each3 {
    (|$i:ident| $e:expr) => {
        [
            {
                let $i = 0;
                $e
            },
            {
                let $i = 1;
                $e
            },
            {
                let $i = 2;
                $e
            },
        ]
    };
}

mod chord;
use chord::{crossing, surely_monotone, thesis};

/// Rays from the camera, lane by lane.
#[derive(Clone, Copy)]
pub struct Rays<const N: usize, I: Isa<N>> {
    w: [I::F; 3],
    /// w in f32, twice (the low and the high half of the f32 lanes).
    w8: [I::H; 3],
    r_min: I::F,
    r_max: I::F,
    /// |w|.
    w_len: I::F,
    /// MIN_COS²·|w|² (the conditioning test's scale).
    scale: I::F,
}

impl<const N: usize, I: Isa<N>> Rays<N, I> {
    /// The rays in lanes (all from the camera).
    #[inline(always)]
    pub fn new(isa: I, rays: &[Ray; N]) -> Self {
        // Plain arrays first: no lane operation in a closure (which would not be compiled
        // with the kernel's CPU features).
        let lanes = |f: &dyn Fn(&Ray) -> f64| std::array::from_fn(|k| f(&rays[k]));
        let [x, y, z, r_min, r_max, scale, w_len] = [
            lanes(&|r| r.dir.x),
            lanes(&|r| r.dir.y),
            lanes(&|r| r.dir.z),
            lanes(&|r| r.r_min),
            lanes(&|r| r.r_max),
            lanes(&|r| MIN_COS * MIN_COS * r.dir.length_squared()),
            lanes(&|r| r.dir.length()),
        ];
        let w = [isa.load(x), isa.load(y), isa.load(z)];
        Rays {
            w,
            w8: [I::H::from_halves(w[0], w[0]), I::H::from_halves(w[1], w[1]), I::H::from_halves(w[2], w[2])],
            r_min: isa.load(r_min),
            r_max: isa.load(r_max),
            scale: isa.load(scale),
            w_len: isa.load(w_len),
        }
    }
}

/// The coarse lanes' ([`Lanes::COARSE`]) unit roundoff, 2⁻²⁴ (f32).
const COARSE_ULP: f64 = f32::EPSILON as f64 / 2.0;
/// The coarse lanes' bound on the relative error of an edge function's coefficient (a dot
/// product of three f32 products with rounded factors) and of its evaluation: 16 roundoffs.
const COARSE_GAMMA: f64 = 16.0 * COARSE_ULP;

/// Cubic c0 + c1 x + c2 x² + c3 x³, in Horner's order.
#[inline(always)]
fn cubic<const N: usize, F: Lanes<N>>(c: &[F; 4], x: F) -> F {
    c[3].fma(x, c[2]).fma(x, c[1]).fma(x, c[0])
}

/// Quadratic c0 + c1 x + c2 x², in Horner's order.
#[inline(always)]
fn quad<const N: usize, F: Lanes<N>>(c: &[F; 3], x: F) -> F {
    c[2].fma(x, c[1]).fma(x, c[0])
}

/// `beam` against the `N` `rays`, lane i in s ∈ `[s_lo[i], s_hi[i]]` (lanes 0–3 in the
/// first vector, 4–7 in the second; an empty range for a lane whose ray does not meet
/// the beam's segments), with the pieces' values by Simpson's rule (`physical`) or by
/// eq. 3.6 (the thesis model).
#[inline(always)]
pub fn beam<const N: usize, I: Isa<N>>(
    isa: I,
    beam: &Beam,
    view: &Viewed,
    rays: &Rays<N, I>,
    s_range: (&[glam::Vec4; 2], &[glam::Vec4; 2]),
    medium: &Medium,
) -> BeamOut<N> {
    let physical = medium.model == Model::Physical;
    macro_rules! v {
        ($x:expr) => {
            isa.splat($x)
        };
    }
    let (zero, nan, inf) = (v!(0.0), v!(f64::NAN), v!(f64::INFINITY));
    // Sweep::from_view: u_k and G.
    let [wx, wy, wz] = rays.w;
    let (mx, my, mz) = view.components();
    // |M_km|₁ (for the coarse lanes' error bounds; unused, and so not computed, otherwise).
    let m_l1: [f64; 9] = std::array::from_fn(|i| mx[i].abs() + my[i].abs() + mz[i].abs());
    macro_rules! f {
        ($i:expr) => {
            wz.fma(v!(mz[$i]), wy.fma(v!(my[$i]), wx * v!(mx[$i])))
        };
    }
    let u = [[f!(0), f!(1), f!(2)], [f!(3), f!(4), f!(5)], [f!(6), f!(7), f!(8)]];
    let g = if I::F::COARSE {
        // Coarse lanes: G = w·(e1 × e2)(s) from the beam's own cross product, not as the sum
        // of the u_k, which are camera-relative and cancel (their sum is smaller by the
        // beam's width over its distance, and by |cos|: f32 would keep few digits of it).
        let c = beam.c();
        each3!(|m| wz.fma(v!(c[m].z), wy.fma(v!(c[m].y), wx * v!(c[m].x))))
    } else {
        [(u[0][0] + u[1][0]) + u[2][0], (u[0][1] + u[1][1]) + u[2][1], (u[0][2] + u[1][2]) + u[2][2]]
    };
    let h = view.h();
    // sweep::edges, lane by lane.
    let s_lo = isa.lanes_f32(s_range.0).max(zero);
    let s_hi = isa.lanes_f32(s_range.1).min(v!(beam.s_max()));
    let active = s_lo.lt(s_hi);
    let mut slow = isa.none();
    // Per edge function: its sign at s_lo, and its roots in range, ra < rb (rb NaN unless
    // there are two, ra NaN if there are none).
    let mut sign = [slow; 3];
    let (mut ra, mut rb) = ([nan; 3], [nan; 3]);
    // Which lanes have no root in range, and which two (ra, rb not NaN).
    let (mut none, mut two) = ([slow; 3], [slow; 3]);
    // Coarse (f32) lanes: how far rounding may have moved each root (`spread`), from the
    // error bounds of u_k's coefficients.
    let (mut spread_a, mut spread_b) = ([nan; 3], [nan; 3]);
    // The sliver tolerance (see the cuts below).
    let eps = v!(1e-6 * (1.0 + beam.s_max()));
    for k in 0..3 {
        let [a, b, c] = u[k];
        let disc = (v!(-4.0) * c).fma(a, b * b);
        // The special cases of `poly::quadratic_pair` come out of the arithmetic, with
        // no selects: disc < 0 (no real root) gives a NaN square root, hence NaN roots;
        // q = 0 (a double root at 0) gives 0·∞ = NaN for both, which counts as the
        // double root would (both at or below s_lo ≥ 0: the same sign, none in range);
        // c = 0 gives x1 = a·0·∞ = NaN, and x0 is replaced by the linear root.
        let q = v!(-0.5) * (b + disc.sqrt().copysign(b));
        let inv_qc = v!(1.0) / (q * c);
        let (x0, x1) = (q * q * inv_qc, a * c * inv_qc);
        let linear = c.eq(zero);
        // Only a beam whose vertex directions are parallel has c2 = 0: skip the division
        // where no lane needs it.
        let p0 = if linear.bits() != 0 { linear.select(-a / b, x0) } else { x0 };
        let p1 = x1;
        let (below0, below1) = (p0.le(s_lo), p1.le(s_lo));
        let mut line_sign = below0.same(b.gt(zero));
        if linear.bits() != 0 {
            // b = 0 too (u_k constant: a ray parallel to the beam's sides, as under flat
            // water): −a/b is an infinity whose sign follows b's zero; u_k has a's sign
            // (u_k ≡ 0 counts as positive, as in the general path).
            line_sign = b.eq(zero).pick(!a.lt(zero), line_sign);
        }
        let by_roots = linear.pick(line_sign, c.gt(zero).same(below0.same(below1)));
        // The sign at s_lo from where the roots lie (the scalar path reads it off u(s_lo)
        // where u cannot vanish in range). The two can differ only where a root lies
        // within rounding of s_lo: one just above it, the cut checks below hand over;
        // one just below it would flip the sign, which needs s_lo (a segment's end in
        // f32, or 0) within ≈ 1e-15 relative of a root — as where u may vanish, in the
        // scalar path too. Handing those over as well cost 4–5% (BENCHMARKS.md).
        sign[k] = by_roots;
        let (in0, in1) = (p0.gt(s_lo) & p0.lt(s_hi), p1.gt(s_lo) & p1.lt(s_hi));
        (none[k], two[k]) = (!(in0 | in1), in0 & in1);
        ra[k] = two[k].select(p0.min(p1), in0.select(p0, in1.select(p1, nan)));
        rb[k] = two[k].select(p0.max(p1), nan);
        if I::F::COARSE {
            // u_k's coefficients are dot products of w with M_k's (docs/model.md §3), each
            // off by at most γ|w||M_km|₁ after the f32 roundings; u_k(s) by e(s) = Σ_m that·|s|^m.
            let [ea, eb, ec] = each3!(|m| rays.w_len * v!(COARSE_GAMMA * m_l1[3 * k + m]));
            // The discriminant within its rounding of 0: the roots may be there or not.
            let e_disc = v!(2.0) * b.abs() * eb + v!(4.0) * (a.abs() * ec + c.abs() * ea);
            let e_disc = v!(COARSE_GAMMA).fma(b * b + v!(4.0) * (a * c).abs(), e_disc);
            slow = slow | active & disc.abs().le(e_disc);
            // A root moves by the error of u_k there over the slope, plus its own rounding.
            macro_rules! spread {
                ($p:expr) => {{
                    let p = $p;
                    let ap = p.abs();
                    ec.fma(ap, eb).fma(ap, ea) / (v!(2.0) * c).fma(p, b).abs() + v!(4.0 * COARSE_ULP) * ap
                }};
            }
            let (sp0, sp1) = (spread!(p0), spread!(p1));
            // A root within its spread of an end, inside the range or out of it, may be on
            // the other side; a root without a spread (0/0) is not trusted either.
            for (p, sp) in [(p0, sp0), (p1, sp1)] {
                let tol = sp.max(eps);
                let near_end = (p - s_lo).abs().le(tol) | (p - s_hi).abs().le(tol);
                slow = slow | active & (near_end | p.eq(p) & !sp.eq(sp));
            }
            // The spreads of ra and rb, picked as they were.
            let first = p0.lt(p1);
            spread_a[k] = two[k].select(first.select(sp0, sp1), in0.select(sp0, in1.select(sp1, nan)));
            spread_b[k] = two[k].select(first.select(sp1, sp0), nan);
        }
    }
    // Cuts within the sliver tolerance of each other: where the sweep is ill-conditioned
    // between them, the scalar path hands the beam over; next to a range end, always.
    let [n0, n1, n2] = beam.c_len();
    // Conditioning::ill at s, with G(s) = gs. (The kernel's helpers are macros, not
    // closures: a closure is compiled without the kernel's CPU features.)
    macro_rules! ill {
        ($s:expr, $gs:expr) => {{
            let (s, gs) = ($s, $gs);
            let bound = v!(n2).fma(s, v!(n1)).fma(s, v!(n0));
            let g2 = gs * gs;
            let maybe = g2.lt(rays.scale * bound * bound);
            if maybe.bits() == 0 {
                // Settled by the bound in every lane (nearly always): no cross product.
                maybe
            } else {
                let c = each3!(|i| [v!(beam.c()[0][i]), v!(beam.c()[1][i]), v!(beam.c()[2][i])]);
                let [x, y, z] = [quad(&c[0], s), quad(&c[1], s), quad(&c[2], s)];
                maybe & g2.lt(rays.scale * z.fma(z, y.fma(y, x * x)))
            }
        }};
    }
    slow = slow | (s_hi - s_lo).le(eps);
    let roots = [ra[0], ra[1], ra[2], rb[0], rb[1], rb[2]];
    // rb is NaN in most lanes: the pairs with it only where some lane has two roots.
    let count = if (two[0] | two[1] | two[2]).bits() != 0 { 6 } else { 3 };
    if I::F::COARSE {
        // Coarse lanes: a cut within its spread (or the sliver tolerance) of another cut
        // hands the lane over, conditioned or not (a chord through a beam near its focus can
        // be 10⁻⁶ long in s, a few f32 ulps, and carry a tenth of a pixel); of an end, above.
        let spreads = [spread_a[0], spread_a[1], spread_a[2], spread_b[0], spread_b[1], spread_b[2]];
        // NaN spreads (no root) give eps (`max` takes its operand).
        let tol: [I::F; 6] = std::array::from_fn(|i| spreads[i].max(eps));
        for i in 0..count {
            let x = roots[i];
            for j in i + 1..count {
                slow = slow | (x - roots[j]).abs().le(tol[i] + tol[j]);
            }
        }
    } else {
        for i in 0..count {
            let x = roots[i];
            slow = slow | (x - s_lo).le(eps) | (s_hi - x).le(eps);
            for &y in &roots[i + 1..count] {
                let narrow = (x - y).abs().le(eps);
                if narrow.bits() != 0 {
                    let m = v!(0.5) * (x + y);
                    slow = slow | narrow & ill!(m, quad(&g, m));
                }
            }
        }
    }
    // The set where all u_k have the sign τ (+ or −): each u_k has it on an interval
    // [lo, hi], or, with two roots and sign τ at s_lo, outside the gap (ra, rb).
    macro_rules! on_sign {
        ($tau:expr) => {{
            let tau = $tau;
            let (mut lo, mut hi) = (s_lo, s_hi);
            let mut gaps = [(inf, inf); 3];
            for k in 0..3 {
                let same = sign[k].same(tau);
                let (none, two) = (none[k], two[k]);
                lo = lo.max(same.select(s_lo, none.select(inf, ra[k])));
                hi = hi.min(same.select((none | two).select(s_hi, ra[k]), two.select(rb[k], s_hi)));
                gaps[k] = ((same & two).select(ra[k], inf), (same & two).select(rb[k], inf));
            }
            // Cut out the gaps; a gap strictly inside leaves two intervals (→ scalar path).
            // Without two roots in any lane all gaps are empty, and cutting them changes nothing.
            let mut split = isa.none();
            for (ga, gb) in gaps.into_iter().take(if count == 6 { 3 } else { 0 }) {
                let (l_hi, r_lo) = (hi.min(ga), lo.max(gb));
                let (left, right) = (lo.lt(l_hi), r_lo.lt(hi));
                split = split | left & right;
                (lo, hi) = (left.select(lo, r_lo), left.select(l_hi, hi));
            }
            (lo, hi, split)
        }};
    }
    // Where G = Σ u_k keeps one sign τ on the range (nearly always), only the set of
    // sign τ can hold points (u_k all of sign −τ would sum to sign −τ): one set to
    // find. Elsewhere both, and a lane with points in both goes to the scalar path.
    let (g_lo, g_hi) = (quad(&g, s_lo), quad(&g, s_hi));
    let g2 = v!(2.0) * g[2];
    let (gd_lo, gd_hi) = (g2.fma(s_lo, g[1]), g2.fma(s_hi, g[1]));
    let turns = gd_lo.lt(zero) & gd_hi.gt(zero) | gd_lo.gt(zero) & gd_hi.lt(zero);
    let definite = (g_lo.gt(zero) & g_hi.gt(zero) | g_lo.lt(zero) & g_hi.lt(zero)) & !turns;
    let (sa, sb, found) = if (active & !definite).bits() == 0 {
        let (a, b, split) = on_sign!(g_lo.gt(zero));
        slow = slow | split;
        (a, b, a.lt(b))
    } else {
        let (a_pos, b_pos, split_pos) = on_sign!(!isa.none());
        let (a_neg, b_neg, split_neg) = on_sign!(isa.none());
        let (pos, neg) = (a_pos.lt(b_pos), a_neg.lt(b_neg));
        slow = slow | pos & neg | split_pos | split_neg;
        (pos.select(a_pos, a_neg), pos.select(b_pos, b_neg), pos | neg)
    };
    // An inside stretch no longer than `tiny` is dropped (as pieces_on does).
    let inside = found & (sb - sa).gt(v!(1e-13 * (1.0 + beam.s_max())));
    if (inside & active).bits() == 0 {
        // No ray is in the beam (a third of the calls): nothing more to find.
        let none = [0.0; N];
        return BeamOut {
            pieces: 0,
            valued: 0,
            slow: (active & slow).bits(),
            s0: none,
            s1: none,
            r0: none,
            r1: none,
            value: [none; 3],
        };
    }
    // add_interval: the conditioning at both ends and the middle; G and 1/G there serve
    // r and the integrand too.
    let mid = v!(0.5) * (sa + sb);
    let nodes = [sa, mid, sb];
    let gn = each3!(|i| quad(&g, nodes[i]));
    slow = slow | inside & (ill!(sa, gn[0]) | ill!(mid, gn[1]) | ill!(sb, gn[2]));
    // interval: the fold band, where the chord may turn back, unless surely not.
    let (fold_lo, fold_hi) = (sa.max(v!(beam.s_fold())), sb.min(v!(beam.s_fold_end())));
    let band = inside & fold_lo.le(fold_hi);
    if band.bits() != 0 {
        slow = slow | band & !surely_monotone(isa, &h, &g, fold_lo, fold_hi);
    }
    // clip: r at the ends (Sweep::r_at), inside the ray's range.
    macro_rules! r_at {
        ($x:expr, $inv:expr) => {
            -(v!(h[3]).fma($x, v!(h[2])).fma($x, v!(h[1])).fma($x, v!(h[0]))) * $inv
        };
    }
    let mut inv = each3!(|i| v!(1.0) / gn[i]);
    let mut r = each3!(|i| r_at!(nodes[i], inv[i]));
    let (mut r0, mut r1) = (r[0], r[2]);
    slow = slow | inside & !(r0.is_finite() & r1.is_finite());
    let overlaps = r0.max(r1).gt(rays.r_min) & r0.min(r1).lt(rays.r_max);
    // Where r crosses a limit of the ray's range, the chord (monotone in r) ends at the
    // one root of H + limit·G in it: Newton's method from the secant's guess, kept in
    // the chord; a lane whose last step is not below 10⁻¹⁰ of the chord goes to the
    // scalar path (`clip` and its root finder).
    let (mut sa, mut sb) = (sa, sb);
    let mut clipped = isa.none();
    for (limit, low) in [(rays.r_min, true), (rays.r_max, false)] {
        let cross = inside & overlaps & !slow & ((r0 - limit) * (r1 - limit)).lt(zero);
        if cross.bits() == 0 {
            continue;
        }
        let (x, converged) = crossing(isa, &h, &g, limit, sa, sb);
        slow = slow | cross & !converged;
        let cut = cross & !slow;
        // Keep the side inside the range (clip's keep_low_s).
        let keep_low = if low { r0.gt(limit) } else { !r0.gt(limit) };
        let (to_hi, to_lo) = (cut & keep_low, cut & !keep_low);
        (sb, r1) = (to_hi.select(x, sb), to_hi.select(limit, r1));
        (sa, r0) = (to_lo.select(x, sa), to_lo.select(limit, r0));
        clipped = clipped | cut;
    }
    let (mut mid, mut nodes) = (mid, nodes);
    if clipped.bits() != 0 {
        // The integrand's nodes on the clipped chords.
        mid = v!(0.5) * (sa + sb);
        nodes = [sa, mid, sb];
        inv = each3!(|i| v!(1.0) / quad(&g, nodes[i]));
        r = each3!(|i| r_at!(nodes[i], inv[i]));
    }
    if I::F::COARSE && !physical {
        // Coarse lanes, thesis model (whose value is proportional to the chord's length in r,
        // r1 − r0): r = −H/G is off by about u(Σ|h_i||s|^i + |r||w|Σ|c_i|s^i)/|G| at each end
        // (u = 2⁻²⁴; the worst case is some 16 times that), which near a focus, where H and
        // G are sums that cancel, can be the chord itself. Such a lane goes to the f64 path
        // where that is 10⁻³ of the chord (BENCHMARKS.md: the production view's pixels then
        // within 2·10⁻⁴, a sixth of the thesis model's beam tests handed over; at 16u, half).
        let ha = h.map(|x| v!(COARSE_ULP * x.abs()));
        macro_rules! r_err {
            ($s:expr, $r:expr, $inv:expr) => {{
                let s = $s.abs();
                let hs = ha[3].fma(s, ha[2]).fma(s, ha[1]).fma(s, ha[0]);
                let bound = v!(COARSE_ULP * n2).fma(s, v!(COARSE_ULP * n1)).fma(s, v!(COARSE_ULP * n0));
                ($r.abs() * rays.w_len).fma(bound, hs) * $inv.abs()
            }};
        }
        let err = r_err!(sa, r0, inv[0]) + r_err!(sb, r1, inv[2]);
        slow = slow | inside & !err.le(v!(1e-3) * (r1 - r0).abs());
    }
    let piece = active & inside & overlaps & !slow & sa.lt(sb);
    let mut value = [[0.0; N]; 3];
    // Lanes whose piece Simpson's rule does not settle (→ the scalar path).
    let mut rejected = 0;
    if physical && piece.bits() != 0 {
        // physical_piece: Simpson's rule on the nodes, checked against the trapezoid rule.
        // weight_and_path, lane = ray: λ in f64, the weight in f32 with nodes a and m
        // in one register of twice the lanes, node b (twice) in another.
        let l = each3!(|i| each3!(|k| quad(&u[k], nodes[i]) * inv[i]));
        let tf = each3!(|i| each3!(|c| isa.splat32(beam.t()[i][c] as f32)));
        let k = PhaseConsts::new(medium.phase_g).k;
        let k = each3!(|i| isa.splat32(k[i]));
        macro_rules! weight_at {
            ($i:expr, $j:expr) => {{
                let (i, j) = ($i, $j);
                let [l0, l1, l2] = each3!(|k| I::H::from_halves(l[i][k], l[j][k]));
                let d = each3!(|c| l2.fma(tf[2][c], l1.fma(tf[1][c], l0 * tf[0][c])));
                let w = &rays.w8;
                let dl = d[2].fma(d[2], d[1].fma(d[1], d[0] * d[0])).sqrt();
                let dw = d[2].fma(w[2], d[1].fma(w[1], d[0] * w[0]));
                let q = dl / (k[0] * dl + k[1] * dw);
                let inv_abs = I::H::from_halves(inv[i].abs(), inv[j].abs());
                ((((k[2] * inv_abs) * dl) * q) * q.sqrt(), dl)
            }};
        }
        let (w_am, dl_am) = weight_at!(0, 1);
        let (w_bb, dl_bb) = weight_at!(2, 2);
        // The light's path r + s|d| in f32 (its relative rounding, as the scalar path's
        // rounding of the exponent to f32: 6·10⁻⁸).
        let path_am = I::H::from_halves(sa, mid).fma(dl_am, I::H::from_halves(r[0], r[1]));
        let path_bb = I::H::from_halves(sb, sb).fma(dl_bb, I::H::from_halves(r[2], r[2]));
        let (amplitude, sigma) = (medium.sigma_s * beam.flux(), medium.sigma_t);
        // Channels 0 and 1 side by side (low and high half) at each node, channel 2
        // at nodes a and m, then b: five exponentials, each half lane = ray.
        let (sig01, sig2) = (I::H::from_halves(v!(-sigma.x), v!(-sigma.y)), isa.splat32(-sigma.z as f32));
        let (amp01, amp2) = (I::H::from_halves(v!(amplitude.x), v!(amplitude.y)), isa.splat32(amplitude.z as f32));
        let (w_aa, w_mm) = (w_am.low_both(), w_am.high_both());
        let fa = (amp01 * w_aa) * (path_am.low_both() * sig01).exp();
        let fm = (amp01 * w_mm) * (path_am.high_both() * sig01).exp();
        let fb = (amp01 * w_bb) * (path_bb * sig01).exp();
        // Channel 2: [a | m] and [b | b].
        let f2 = (amp2 * w_am) * (path_am * sig2).exp();
        let f2b = (amp2 * w_bb) * (path_bb * sig2).exp();
        let len = sb - sa;
        let (sixth, half) =
            (I::H::from_halves(len / v!(6.0), len / v!(6.0)), I::H::from_halves(v!(0.5) * len, v!(0.5) * len));
        let four = isa.splat32(4.0);
        let (ends01, ends2) = (fa + fb, f2 + f2b);
        let simpson01 = four.fma(fm, ends01) * sixth;
        let simpson2 = four.fma(f2.swap_halves(), ends2) * sixth;
        macro_rules! accepted {
            ($simpson:expr, $trapezoid:expr) => {{
                let (simpson, trapezoid) = ($simpson, $trapezoid);
                let s = simpson.abs();
                (simpson - trapezoid).abs().le_bits(isa.splat32(SIMPSON_ACCEPT as f32) * s)
                    & s.le_bits(isa.splat32(f32::MAX))
            }};
        }
        let (ok01, ok2) = (accepted!(simpson01, ends01 * half), accepted!(simpson2, ends2 * half));
        let accept = ok01 & (ok01 >> N) & ok2 & ((1u32 << N) - 1);
        let ((v0, v1), (v2, _)) = (simpson01.halves(), simpson2.halves());
        value = [v0.to_array(), v1.to_array(), v2.to_array()];
        rejected = piece.bits() & !accept;
    }
    let pieces = piece.bits() & !rejected;
    let valued = if physical {
        pieces
    } else if pieces != 0 {
        let (v3, small) = thesis(isa, beam, medium, [sa, sb, r0, r1]);
        value = v3;
        pieces & small.bits()
    } else {
        0
    };
    BeamOut {
        valued,
        pieces,
        slow: (active & slow).bits() | rejected,
        s0: sa.to_array(),
        s1: sb.to_array(),
        r0: r0.to_array(),
        r1: r1.to_array(),
        value,
    }
}

/// The kernel compiled for one width's CPU features: the generic text ([`beam`],
/// [`Rays::new`]) inlined into a function compiled with them.
pub trait Kernel<const N: usize>: Isa<N> {
    /// The rays in lanes.
    fn rays(self, rays: &[Ray; N]) -> Rays<N, Self>;
    /// [`beam`] at this width.
    fn beam(
        self,
        beam: &Beam,
        view: &Viewed,
        rays: &Rays<N, Self>,
        s_range: (&[glam::Vec4; 2], &[glam::Vec4; 2]),
        medium: &Medium,
    ) -> BeamOut<N>;
}

/// One lane: plain Rust, inlined into the caller (and compiled with its features).
impl Kernel<1> for Scalar {
    #[inline(always)]
    fn rays(self, rays: &[Ray; 1]) -> Rays<1, Scalar> {
        Rays::new(self, rays)
    }
    #[inline(always)]
    fn beam(
        self,
        b: &Beam,
        view: &Viewed,
        rays: &Rays<1, Scalar>,
        s_range: (&[glam::Vec4; 2], &[glam::Vec4; 2]),
        medium: &Medium,
    ) -> BeamOut<1> {
        beam(self, b, view, rays, s_range, medium)
    }
}

/// `impl Kernel<$n> for $isa`, the generic text compiled with `$features`.
#[cfg(target_arch = "x86_64")]
macro_rules! compiled_for {
    ($isa:ident, $n:literal, $features:literal) => {
        impl Kernel<$n> for $isa {
            #[inline(always)]
            fn rays(self, rays: &[Ray; $n]) -> Rays<$n, $isa> {
                #[target_feature(enable = $features)]
                fn rays_compiled(isa: $isa, rays: &[Ray; $n]) -> Rays<$n, $isa> {
                    Rays::new(isa, rays)
                }
                // SAFETY: `self` exists only where the CPU has the features (simd module text).
                unsafe { rays_compiled(self, rays) }
            }
            #[inline(always)]
            fn beam(
                self,
                b: &Beam,
                view: &Viewed,
                rays: &Rays<$n, $isa>,
                s_range: (&[glam::Vec4; 2], &[glam::Vec4; 2]),
                medium: &Medium,
            ) -> BeamOut<$n> {
                #[inline]
                #[target_feature(enable = $features)]
                fn beam_compiled(
                    isa: $isa,
                    b: &Beam,
                    view: &Viewed,
                    rays: &Rays<$n, $isa>,
                    s_range: (&[glam::Vec4; 2], &[glam::Vec4; 2]),
                    medium: &Medium,
                ) -> BeamOut<$n> {
                    beam(isa, b, view, rays, s_range, medium)
                }
                // SAFETY: `self` exists only where the CPU has the features (simd module text).
                unsafe { beam_compiled(self, b, view, rays, s_range, medium) }
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
compiled_for!(Avx2, 4, "avx2,fma");
#[cfg(target_arch = "x86_64")]
compiled_for!(Avx2x2, 8, "avx2,fma");
#[cfg(target_arch = "x86_64")]
compiled_for!(Avx2f32, 8, "avx2,fma");
#[cfg(target_arch = "x86_64")]
compiled_for!(Avx512, 8, "avx512f,fma");
