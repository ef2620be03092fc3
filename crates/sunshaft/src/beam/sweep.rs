//! Ray/beam crossings swept in depth (docs/model.md §6): the default, and the fast way.
//!
//! For each s the ray's line X(r) = C + r w meets the plane of the caustic triangle T(s) at
//! r(s) = −H(s)/G(s), with H(s) = (C − P0 − s t0)·(e1×e2)(s) (the beam cubic at C) and
//! G(s) = w·(e1×e2)(s), and it meets the plane at barycentric coordinates λ_k(s) = u_k(s)/G(s),
//! where u_k(s) = w·((P_i + s t_i − C) × (P_j + s t_j − C)) for the edge (i, j) opposite vertex
//! k (the Plücker form of a ray/triangle test). The u_k are quadratics in s and sum to G. So
//! the ray is in the beam at r(s) exactly where the three u_k share one sign: the s between
//! the roots of three quadratics. No cubic is solved, no point is tested, and every point of
//! the chord is met once per preimage: where two preimages merge (a fold), r(s) turns back,
//! since dr/ds = J/G with the Jacobian J = d·(e1×e2) (differentiate X(r(s)) = x(λ(s), s) and
//! dot with e1×e2). The single-scattering integral becomes an integral over s whose integrand
//! φ·|dr/ds| = Φ·2|d|/|G| is smooth through a fold ([`crate::integrate::sweep`]).
//!
//! Where the ray is nearly perpendicular to the beam (|G| ≪ |w||e1×e2|: the line lies almost
//! in one caustic triangle's plane, and a whole chord maps to a sliver of s), the sweep is
//! ill-conditioned; [`pieces`] says so, and the caller uses the events in r ([`super::intersect`]).

use super::{Beam, poly};
use crate::base::Ray;
use glam::DVec3;

/// Below this |cos| between the ray and the caustic triangles' normal the sweep hands over
/// to the events in r. Rounding in λ = u/G grows like 1/|cos|; at 10⁻³ it is still far below
/// 10⁻¹⁰, and rays this close to perpendicular are rare.
pub const MIN_COS: f64 = 1e-3;

/// The ray as the beam's caustic triangles see it: the polynomials in s of the module text.
#[derive(Debug, Clone, Copy)]
pub struct Sweep {
    /// u_k(s) = Σ_m `u[k][m]` s^m, k the vertex opposite the edge.
    pub u: [[f64; 3]; 3],
    /// G(s) = Σ_k u_k(s).
    pub g: [f64; 3],
    /// H(s), the beam cubic at the ray's origin.
    pub h: [f64; 4],
}

/// A piece of a chord through the beam: s runs from s0 to s1 (s0 < s1), and r(s) runs
/// monotonically from r0 to r1 (either way), inside the ray's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Where the piece starts in s (scene units).
    pub s0: f64,
    /// Where it ends in s (> s0).
    pub s1: f64,
    /// The distance along the ray at s0.
    pub r0: f64,
    /// The distance along the ray at s1.
    pub r1: f64,
    /// Whether the piece ends at s0 on the fold surface, where r(s) turns back.
    pub fold0: bool,
    /// Whether it ends at s1 on the fold surface.
    pub fold1: bool,
}

/// A beam seen from a fixed origin C (a pinhole camera's): u_k(s) = w·Σ_m `M[k][m]` s^m with
/// M_k(s) = (P_i + s t_i − C) × (P_j + s t_j − C), and H(s). Computed once per beam and
/// camera, it leaves nine dot products per ray for [`Sweep`].
#[derive(Debug, Clone, Copy)]
pub struct Viewed {
    /// The x, y and z components of `M[k][m]` at index 3k + m (structure of arrays: the nine
    /// dot products run in SIMD lanes).
    m: [[f64; 9]; 3],
    h: [f64; 4],
}

impl Viewed {
    /// `beam` seen from `origin`.
    pub fn new(beam: &Beam, origin: DVec3) -> Self {
        let a = beam.p.map(|p| p - origin);
        let t = &beam.t;
        let edge = |i: usize, j: usize| [a[i].cross(a[j]), a[i].cross(t[j]) + t[i].cross(a[j]), t[i].cross(t[j])];
        let m = [edge(1, 2), edge(2, 0), edge(0, 1)];
        let component = |c: usize| std::array::from_fn(|i| m[i / 3][i % 3][c]);
        Viewed { m: [component(0), component(1), component(2)], h: beam.cubic(origin) }
    }

    /// The x, y and z components of the `M[k][m]`, at index 3k + m.
    #[inline]
    pub fn components(&self) -> (&[f64; 9], &[f64; 9], &[f64; 9]) {
        (&self.m[0], &self.m[1], &self.m[2])
    }

    /// H(s), the beam cubic at the origin.
    #[inline]
    pub fn h(&self) -> [f64; 4] {
        self.h
    }
}

impl Sweep {
    /// The polynomials for `ray` and `beam`.
    #[inline]
    pub fn new(beam: &Beam, ray: &Ray) -> Self {
        Sweep::from_view(&Viewed::new(beam, ray.origin), ray.dir)
    }

    /// The polynomials for a ray in direction `w` from the origin `view` was made for.
    #[inline]
    pub fn from_view(view: &Viewed, w: DVec3) -> Self {
        let [mx, my, mz] = &view.m;
        let mut f = [0.0; 9];
        for i in 0..9 {
            f[i] = w.x * mx[i] + w.y * my[i] + w.z * mz[i];
        }
        let u: [[f64; 3]; 3] = std::array::from_fn(|k| [f[3 * k], f[3 * k + 1], f[3 * k + 2]]);
        let g = std::array::from_fn(|m| u[0][m] + u[1][m] + u[2][m]);
        Sweep { u, g, h: view.h }
    }

    /// G(s).
    #[inline]
    pub fn g_at(&self, s: f64) -> f64 {
        (self.g[2] * s + self.g[1]) * s + self.g[0]
    }

    /// H(s), in Horner's order.
    #[inline]
    pub fn h_at(&self, s: f64) -> f64 {
        ((self.h[3] * s + self.h[2]) * s + self.h[1]) * s + self.h[0]
    }

    /// r(s) = −H(s)/G(s), where the ray's line meets the plane of T(s), as −H(s)·(1/G(s))
    /// (the integrand needs 1/G at the same depths: one division for both).
    #[inline]
    pub fn r_at(&self, s: f64) -> f64 {
        -self.h_at(s) * (1.0 / self.g_at(s))
    }

    /// The barycentric coordinates λ(s) of that point, and 1/G(s).
    #[inline]
    pub fn lambda_at(&self, s: f64) -> ([f64; 3], f64) {
        let inv = 1.0 / self.g_at(s);
        (self.u.map(|c| ((c[2] * s + c[1]) * s + c[0]) * inv), inv)
    }
}

/// The pieces of `ray`'s range [r_min, r_max] inside `beam` with s in `s_range` (clamped to
/// [0, s_max]; the finder may know that the ray meets the beam only there), in increasing
/// s, appended to `out`. Returns false, with nothing appended, if the sweep is
/// ill-conditioned (see the module text): then the caller must use the events in r.
#[inline(always)]
pub fn pieces(beam: &Beam, ray: &Ray, sw: &Sweep, s_range: (f64, f64), out: &mut Vec<Piece>) -> bool {
    pieces_on(beam, ray, sw, &edges(beam, sw, s_range), out)
}

/// The three edge functions on a range of s: their roots inside it and their signs at its
/// start (the first, branch-free half of [`pieces`]; see [`edges`]).
#[derive(Debug, Clone, Copy)]
pub struct Edges {
    s_lo: f64,
    s_hi: f64,
    /// Lane k < 3: u_k's sign at s_lo (lane 3 is padding).
    sign: [bool; 4],
    /// Lane k: u_k's roots inside (s_lo, s_hi), NaN where there is none.
    roots: [[f64; 2]; 4],
}

/// The [`Edges`] of `sw` on `s_range` clamped to [0, s_max]. No data-dependent branch: a
/// caller can compute them for many beams in a row and the CPU overlaps their square roots
/// and divisions.
#[inline(always)]
pub fn edges(beam: &Beam, sw: &Sweep, s_range: (f64, f64)) -> Edges {
    let (s_lo, s_hi) = (s_range.0.max(0.0), s_range.1.min(beam.s_max));
    // Each u_k's roots inside (s_lo, s_hi), tagged with k and sorted (at most 6), and its
    // sign at s_lo. A root flips the sign (a double root, reported twice, flips it back).
    // The sign at s_lo follows from the roots themselves, not from an evaluation there
    // (which next to a root could disagree with the root's side of s_lo and spoil every
    // stretch after): a quadratic has the sign of c2 outside its roots and the other one
    // between them, so sign(s_lo) = sign(c2)·(−1)^(roots ≤ s_lo).
    //
    // The three edge functions go side by side in lanes (lane 3 is the constant 1, which
    // never vanishes), branch-free, so that the compiler keeps them in SIMD registers:
    // `poly::quadratic_may_vanish` and `poly::quadratic_pair`, lane by lane.
    let coef = |m: usize| -> [f64; 4] { [sw.u[0][m], sw.u[1][m], sw.u[2][m], if m == 0 { 1.0 } else { 0.0 }] };
    let (c0, c1, c2) = (coef(0), coef(1), coef(2));
    let mut sign = [false; 4];
    let mut roots = [[f64::NAN; 2]; 4];
    for k in 0..4 {
        let (a, b, c) = (c0[k], c1[k], c2[k]);
        let (f_lo, f_hi) = (a + s_lo * (b + s_lo * c), a + s_hi * (b + s_hi * c));
        let (d_lo, d_hi) = (b + 2.0 * c * s_lo, b + 2.0 * c * s_hi);
        let extremum_inside = d_lo < 0.0 && d_hi > 0.0 || d_lo > 0.0 && d_hi < 0.0;
        let may_vanish = !(f_lo > 0.0 && f_hi > 0.0 || f_lo < 0.0 && f_hi < 0.0) || extremum_inside;
        let disc = b * b - 4.0 * c * a;
        let q = -0.5 * (b + disc.max(0.0).sqrt().copysign(b));
        // q/c and a/q by one division (the cases it breaks, c = 0 or q = 0, take others).
        let inv_qc = 1.0 / (q * c);
        let (x0, x1) = (q * q * inv_qc, a * c * inv_qc);
        let pair = if c == 0.0 {
            [-a / b, f64::NAN]
        } else if disc < 0.0 {
            [f64::NAN; 2]
        } else if q == 0.0 {
            // c1 = 0 and c0 = 0: a double root at 0.
            [0.0, 0.0]
        } else {
            [x0, x1]
        };
        let by_roots = if c == 0.0 {
            // Linear: positive beyond the root where c1 > 0.
            (pair[0] <= s_lo) == (b > 0.0)
        } else {
            // NaN roots (no real ones) compare false.
            (c > 0.0) == ((pair[0] <= s_lo) == (pair[1] <= s_lo))
        };
        sign[k] = if may_vanish { by_roots } else { f_lo > 0.0 };
        let keep = |x: f64| if may_vanish && x > s_lo && x < s_hi { x } else { f64::NAN };
        roots[k] = [keep(pair[0]), keep(pair[1])];
    }
    Edges { s_lo, s_hi, sign, roots }
}

/// The second half of [`pieces`]: the chords from the edge functions' roots.
#[inline(always)]
pub fn pieces_on(beam: &Beam, ray: &Ray, sw: &Sweep, e: &Edges, out: &mut Vec<Piece>) -> bool {
    let Edges { s_lo, s_hi, mut sign, roots } = *e;
    if s_lo >= s_hi || s_lo.is_nan() || s_hi.is_nan() {
        return true;
    }
    let s_max = beam.s_max;
    // The cuts, and s_hi as a sentinel after the last (no edge function).
    let mut cuts = [(0.0f64, 0usize); 7];
    let mut n = 0;
    for (k, pair) in roots.iter().take(3).enumerate() {
        for &r in pair {
            if !r.is_nan() {
                let mut j = n;
                while j > 0 && cuts[j - 1].0 > r {
                    cuts[j] = cuts[j - 1];
                    j -= 1;
                }
                cuts[j] = (r, k);
                n += 1;
            }
        }
    }
    cuts[n] = (s_hi, usize::MAX);
    let start = out.len();
    let tiny = 1e-13 * (1.0 + s_max);
    let cond = Conditioning::new(beam, ray, sw);
    let mut a = s_lo;
    let mut inside_from = None;
    // The stretches between the cuts, the last one ending at s_hi.
    for &(b, k) in &cuts[..=n] {
        // Roots of the u_k that (nearly) coincide: where the ray's line lies in a
        // triangle's plane all three vanish together, and a whole chord would map to this
        // sliver of s if G is small there.
        if b - a <= 1e-6 * (1.0 + s_max) && cond.ill(0.5 * (a + b)) {
            out.truncate(start);
            return false;
        }
        let inside = sign[0] == sign[1] && sign[1] == sign[2];
        if inside && b - a > tiny {
            inside_from.get_or_insert(a);
        } else if !inside
            && let Some(from) = inside_from.take()
            && !add_interval(beam, ray, sw, from, a, &cond, out)
        {
            out.truncate(start);
            return false;
        }
        if let Some(sk) = sign.get_mut(k) {
            *sk = !*sk;
        }
        a = b;
    }
    if let Some(from) = inside_from
        && !add_interval(beam, ray, sw, from, s_hi, &cond, out)
    {
        out.truncate(start);
        return false;
    }
    true
}

/// The conditioning test of the module text: |G(s)| < [`MIN_COS`]·|e1×e2(s)|·|w|.
struct Conditioning<'a> {
    beam: &'a Beam,
    g: [f64; 3],
    /// MIN_COS²·|w|².
    scale: f64,
}

impl<'a> Conditioning<'a> {
    fn new(beam: &'a Beam, ray: &Ray, sw: &Sweep) -> Self {
        Conditioning { beam, g: sw.g, scale: MIN_COS * MIN_COS * ray.dir.length_squared() }
    }

    /// Whether the sweep is ill-conditioned at s. Most calls are settled by the bound
    /// |e1×e2(s)| ≤ |c0| + s|c1| + s²|c2| (s ≥ 0), without the cross product; no square roots.
    #[inline]
    fn ill(&self, s: f64) -> bool {
        let g = (self.g[2] * s + self.g[1]) * s + self.g[0];
        let [n0, n1, n2] = self.beam.c_len;
        let bound = (n2 * s + n1) * s + n0;
        let g2 = g * g;
        g2 < self.scale * bound * bound && g2 < self.scale * self.beam.cross_at(s).length_squared()
    }
}

/// An s-interval on which the ray's line is inside the triangles, if well conditioned
/// (false: the ray lies nearly in a triangle's plane there).
#[inline(always)]
fn add_interval(beam: &Beam, ray: &Ray, sw: &Sweep, a: f64, b: f64, cond: &Conditioning, out: &mut Vec<Piece>) -> bool {
    if cond.ill(a) || cond.ill(0.5 * (a + b)) || cond.ill(b) {
        return false;
    }
    interval(beam, ray, sw, a, b, out);
    true
}

/// One s-interval on which the ray's line is inside the triangles: split where r(s) turns
/// back (the fold, roots of H'G − HG' = −G² dr/ds) and clip each monotone piece to the
/// ray's range.
#[inline(always)]
fn interval(beam: &Beam, ray: &Ray, sw: &Sweep, a: f64, b: f64, out: &mut Vec<Piece>) {
    let (lo, hi) = (a.max(beam.s_fold), b.min(beam.s_fold_end));
    let mut turns = poly::Roots::default();
    if lo <= hi && !poly::surely_monotone(&sw.h, &sw.g, lo, hi) {
        turns = poly::roots_in(&poly::turning_quartic(&sw.h, &sw.g), lo, hi);
    }
    let mut s0 = a;
    let mut fold0 = false;
    for &s1 in turns.as_slice().iter().filter(|&&s| s > a && s < b).chain(std::iter::once(&b)) {
        let fold1 = s1 < b;
        clip(ray, sw, s0, s1, fold0, fold1, out);
        s0 = s1;
        fold0 = fold1;
    }
}

/// A monotone piece [s0, s1], clipped to r ∈ [r_min, r_max].
#[inline(always)]
fn clip(ray: &Ray, sw: &Sweep, s0: f64, s1: f64, fold0: bool, fold1: bool, out: &mut Vec<Piece>) {
    let mut p = Piece { s0, s1, r0: sw.r_at(s0), r1: sw.r_at(s1), fold0, fold1 };
    if !(p.r0.max(p.r1) > ray.r_min && p.r0.min(p.r1) < ray.r_max) {
        return;
    }
    for limit in [ray.r_min, ray.r_max] {
        // r − limit changes sign on the piece: the crossing is the one root of
        // H + limit·G (= −G (r − limit)) in it.
        if (p.r0 - limit) * (p.r1 - limit) < 0.0 {
            let k = [sw.h[0] + limit * sw.g[0], sw.h[1] + limit * sw.g[1], sw.h[2] + limit * sw.g[2], sw.h[3]];
            let Some(&s) = poly::roots_in(&k, p.s0, p.s1).as_slice().first() else {
                continue;
            };
            // Keep the side inside the range.
            let keep_low_s = (limit == ray.r_min) == (p.r0 > limit);
            if keep_low_s {
                (p.s1, p.r1, p.fold1) = (s, limit, false);
            } else {
                (p.s0, p.r0, p.fold0) = (s, limit, false);
            }
        }
    }
    if p.s1 > p.s0 {
        out.push(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beam::build::tests::{ray_through, tilted_beam};
    use glam::DVec3;

    #[test]
    fn pieces_are_in_the_beam_and_their_ends_on_its_boundary() {
        for spread in [0.0, 0.1, 0.3] {
            let beam = tilted_beam(spread);
            let (mut found, mut handed) = (0, 0);
            for k in 0..200 {
                let l = [0.1 + 0.004 * k as f64, 0.5 - 0.002 * k as f64, 0.4 - 0.002 * k as f64];
                let at = beam.point(l, beam.s_max * (k % 17) as f64 / 17.0);
                let from = at + DVec3::new(-4.0 + 0.03 * k as f64, 0.5 * ((k % 5) as f64 - 2.0), 3.0);
                let ray = ray_through(from, at);
                let sw = Sweep::new(&beam, &ray);
                let mut out = Vec::new();
                if !pieces(&beam, &ray, &sw, (0.0, f64::INFINITY), &mut out) {
                    handed += 1;
                    continue;
                }
                for p in &out {
                    found += 1;
                    for (s, r) in [(p.s0, p.r0), (0.5 * (p.s0 + p.s1), sw.r_at(0.5 * (p.s0 + p.s1))), (p.s1, p.r1)] {
                        let x = ray.at(r);
                        let pre = beam.preimage_at(x, s).or_else(|| {
                            // At an end λ is on the boundary: allow rounding.
                            beam.lambda_at(x, s)
                                .filter(|l| l.iter().all(|&v| v > -1e-7))
                                .map(|_| beam.preimage_from([1.0 / 3.0; 3], s))
                        });
                        assert!(pre.is_some(), "spread {spread}, ray {k}: ({s}, {r}) not in the beam: {p:?}");
                    }
                    let (lam, _) = sw.lambda_at(p.s0);
                    let clipped = p.r0 == ray.r_min || p.r0 == ray.r_max;
                    let on_edge = lam.iter().any(|l| l.abs() < 1e-9) || p.s0 < 1e-12 || p.fold0 || clipped;
                    assert!(on_edge, "spread {spread}, ray {k}: start {lam:?} at s {}", p.s0);
                }
            }
            assert!(found > 100 && handed < 10, "spread {spread}: {found} pieces, {handed} rays handed over");
        }
    }

    #[test]
    fn a_ray_in_a_triangles_plane_is_handed_over() {
        // Parallel directions: every caustic triangle is a translate of the top, and a ray
        // along the top's edge lies in the plane of the one at s = 2.
        let beam = tilted_beam(0.0);
        let side = (beam.p[1] - beam.p[0]).normalize();
        let at = beam.point([1.0 / 3.0; 3], 2.0);
        let ray = ray_through(at - 3.0 * side, at);
        let sw = Sweep::new(&beam, &ray);
        assert!(!pieces(&beam, &ray, &sw, (0.0, f64::INFINITY), &mut Vec::new()));
        // Tilted out of that plane by more than the threshold, it is swept.
        let ray = ray_through(at - 3.0 * side + 0.01 * beam.t[0], at);
        let sw = Sweep::new(&beam, &ray);
        let mut out = Vec::new();
        assert!(pieces(&beam, &ray, &sw, (0.0, f64::INFINITY), &mut out));
        assert_eq!(out.len(), 1);
    }
}
