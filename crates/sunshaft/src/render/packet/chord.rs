//! The packet kernel's per-lane steps beyond the sweep itself, in the kernel's one text
//! (generic over the width, local macros rather than closures: see the parent module): where
//! a chord crosses an end of the ray's range, whether it surely does not turn back in a fold
//! band, and the thesis model's value of a piece.

use super::{MaskOf, cubic, quad};
use crate::beam::Beam;
use crate::integrate::Medium;
use crate::simd::{Isa, Lanes, Mask, Narrow};

/// Where r(s) = −H(s)/G(s) crosses `limit` on [sa, sb] (once: r is monotone there):
/// the root of H + limit·G by Newton's method from the secant's guess, kept in the
/// chord, and whether it converged (its last step below 10⁻¹⁰ of the chord).
#[inline(always)]
pub(super) fn crossing<const N: usize, I: Isa<N>>(
    isa: I,
    h: &[f64; 4],
    g: &[I::F; 3],
    limit: I::F,
    sa: I::F,
    sb: I::F,
) -> (I::F, MaskOf<N, I>) {
    macro_rules! v {
        ($x:expr) => {
            isa.splat($x)
        };
    }
    let k = [limit.fma(g[0], v!(h[0])), limit.fma(g[1], v!(h[1])), limit.fma(g[2], v!(h[2])), v!(h[3])];
    let kd = [k[1], v!(2.0) * k[2], v!(3.0) * k[3]];
    let (ka, kb) = (cubic(&k, sa), cubic(&k, sb));
    let mut x = (sb - sa).fma(ka / (ka - kb), sa);
    let mut step = v!(f64::INFINITY);
    for _ in 0..4 {
        step = cubic(&k, x) / quad(&kd, x);
        x = (x - step).max(sa).min(sb);
    }
    (x, step.abs().le(v!(I::F::NEWTON_TOL) * (sb - sa)))
}

/// The thesis model on each lane's piece [s0, s1] (r from r0 to r1): `thesis_piece` and
/// eq. 3.6 (`integrate::thesis::eq_3_6`) lane = ray, the same operations (but the series
/// in f32, to fewer terms), for the lanes where every channel's bM is below 0.5 (its
/// series; the mask says which).
#[inline(always)]
pub(super) fn thesis<const N: usize, I: Isa<N>>(
    isa: I,
    beam: &Beam,
    medium: &Medium,
    [s0, s1, r0, r1]: [I::F; 4],
) -> ([[f64; N]; 3], MaskOf<N, I>) {
    use crate::integrate::thesis::{F32_SERIES_TERMS, SERIES_G1, SERIES_G2, SERIES_TERMS};
    macro_rules! v {
        ($x:expr) => {
            isa.splat($x)
        };
    }
    // In increasing r.
    let forward = r0.le(r1);
    let (ra, sa, rb, sb) =
        (forward.select(r0, r1), forward.select(s0, s1), forward.select(r1, r0), forward.select(s1, s0));
    // |A_s| / |A_c(s)| = area / (0.5 |e1 × e2(s)|).
    macro_rules! ratio {
        ($s:expr) => {{
            let s = $s;
            let c = each3!(|i| [v!(beam.c()[0][i]), v!(beam.c()[1][i]), v!(beam.c()[2][i])]);
            let [x, y, z] = [quad(&c[0], s), quad(&c[1], s), quad(&c[2], s)];
            v!(beam.area()) / (v!(0.5) * z.fma(z, y.fma(y, x * x)).sqrt())
        }};
    }
    let (qa, qb) = (ratio!(sa), ratio!(sb));
    let m = ((rb - ra) + sb) - sa;
    let (e, b) = (medium.irradiance, medium.sigma_t);
    let (e, b) = ([e.x, e.y, e.z], [b.x, b.y, b.z]);
    let k = each3!(|c| v!(b[c]) * m);
    let small = k[0].abs().lt(v!(0.5)) & k[1].abs().lt(v!(0.5)) & k[2].abs().lt(v!(0.5));
    // g1 and g2 by their series in f32 lanes (rounding 2·10⁻⁷ relative, as the
    // attenuation's exp; `F32_SERIES_TERMS` terms): channels 0 and 1 side by side,
    // then channel 2's g1 and g2.
    macro_rules! horner {
        ($k:expr, $lo:expr, $hi:expr) => {{
            let (minus_k, lo, hi): (I::H, &[f64; SERIES_TERMS], &[f64; SERIES_TERMS]) =
                (isa.splat32(0.0) - $k, $lo, $hi);
            let mut acc = isa.splat32(0.0);
            for t in (0..F32_SERIES_TERMS).rev() {
                acc = acc.fma(minus_k, isa.pair32(lo[t] as f32, hi[t] as f32));
            }
            acc
        }};
    }
    let (k01, k22) = (I::H::from_halves(k[0], k[1]), I::H::from_halves(k[2], k[2]));
    let ((g1_0, g1_1), (g2_0, g2_1), (g1_2, g2_2)) = (
        horner!(k01, &SERIES_G1, &SERIES_G1).halves(),
        horner!(k01, &SERIES_G2, &SERIES_G2).halves(),
        horner!(k22, &SERIES_G1, &SERIES_G2).halves(),
    );
    let (g1, g2) = ([g1_0, g1_1, g1_2], [g2_0, g2_1, g2_2]);
    // The attenuation to the entry, e^{−b(r1+s1)}, in f32 lanes (exp_rgb).
    let arg = each3!(|c| -v!(b[c]) * (ra + sa));
    let (a01, a22) =
        (I::H::from_halves(arg[0], arg[1]).exp().halves(), I::H::from_halves(arg[2], arg[2]).exp().halves());
    let att = [a01.0, a01.1, a22.0];
    let mut out = [[0.0; N]; 3];
    for c in 0..3 {
        let (l1, l2) = (v!(e[c]) * qa, v!(e[c]) * qb);
        out[c] = ((((rb - ra) * v!(b[c])) * att[c]) * (l2 - l1).fma(g2[c], l1 * g1[c])).to_array();
    }
    (out, small)
}

/// `poly::surely_monotone`, lane = ray (the same operations).
#[inline(always)]
pub(super) fn surely_monotone<const N: usize, I: Isa<N>>(
    isa: I,
    h: &[f64; 4],
    g: &[I::F; 3],
    lo: I::F,
    hi: I::F,
) -> MaskOf<N, I> {
    macro_rules! v {
        ($x:expr) => {
            isa.splat($x)
        };
    }
    let t = [
        v!(h[1]) * g[0] - v!(h[0]) * g[1],
        v!(2.0) * (v!(h[2]) * g[0] - v!(h[0]) * g[2]),
        (v!(h[2]) * g[1] + v!(3.0) * (v!(h[3]) * g[0])) - v!(h[1]) * g[2],
        v!(2.0) * (v!(h[3]) * g[1]),
        v!(h[3]) * g[2],
    ];
    let (m, w) = (v!(0.5) * (lo + hi), v!(0.5) * (hi - lo));
    let mut d = t;
    for i in 0..4 {
        for j in (i..4).rev() {
            d[j] = m.fma(d[j + 1], d[j]);
        }
    }
    let x = lo.abs().max(hi.abs());
    let size = t[4].abs().fma(x, t[3].abs()).fma(x, t[2].abs()).fma(x, t[1].abs()).fma(x, t[0].abs());
    let bound = d[4].abs().fma(w, d[3].abs()).fma(w, d[2].abs()).fma(w, d[1].abs()) * w;
    d[0].abs().gt(bound + v!(I::F::MONOTONE_TOL) * size)
}
