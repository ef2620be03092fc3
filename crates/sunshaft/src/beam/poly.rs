//! Real roots of low-degree polynomials on an interval.
//!
//! The beam cubic of docs/model.md §3 has tiny leading coefficients (they scale with the
//! spread of the refracted directions), so dividing by the leading coefficient, as the
//! textbook closed forms do, loses everything. Instead, roots are bracketed between the
//! critical points (the roots of the derivative, found recursively) and polished by a
//! safeguarded Newton–bisection iteration: no division by the leading coefficient, and every
//! root in the interval is found as long as it is simple. Written by hand: no crate solves
//! polynomials on an interval this way without allocation.

/// Most roots a polynomial handled here can have (degree ≤ 4).
pub const MAX_DEGREE: usize = 4;

/// A small fixed-capacity list of roots, in increasing order.
#[derive(Debug, Clone, Copy, Default)]
pub struct Roots {
    len: usize,
    r: [f64; MAX_DEGREE],
}

impl Roots {
    /// The roots as a slice, increasing.
    pub fn as_slice(&self) -> &[f64] {
        &self.r[..self.len]
    }

    /// Roots from a list (NaN entries are skipped), which must be increasing.
    pub fn from_sorted(xs: &[f64]) -> Self {
        let mut r = Roots::default();
        for &x in xs {
            if !x.is_nan() {
                r.push(x);
            }
        }
        r
    }

    fn push(&mut self, x: f64) {
        // Roots arrive in increasing order; drop a repeat of the last one (a root sitting
        // exactly on a bracket end is found from both sides).
        if self.len > 0 && x <= self.r[self.len - 1] {
            return;
        }
        if self.len < MAX_DEGREE {
            self.r[self.len] = x;
            self.len += 1;
        }
    }
}

/// Evaluates Σ c_k x^k (Horner).
#[inline]
pub fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * x + ck)
}

/// Value and derivative of Σ c_k x^k.
#[inline]
fn eval_d(c: &[f64], x: f64) -> (f64, f64) {
    let mut p = 0.0;
    let mut dp = 0.0;
    for &ck in c.iter().rev() {
        dp = dp * x + p;
        p = p * x + ck;
    }
    (p, dp)
}

/// All real roots of Σ c_k x^k (c.len() ≤ 5) in the closed interval [lo, hi], increasing.
/// Double roots that touch zero without a sign change are not reported (they are the
/// measure-zero tangencies of the caller's geometry).
pub fn roots_in(c: &[f64], lo: f64, hi: f64) -> Roots {
    let mut out = Roots::default();
    if lo.partial_cmp(&hi).is_none_or(|o| o == std::cmp::Ordering::Greater) {
        return out;
    }
    // Trim exactly-zero leading coefficients: they change nothing but the degree.
    let mut n = c.len();
    while n > 0 && c[n - 1] == 0.0 {
        n -= 1;
    }
    let c = &c[..n];
    match n {
        0 | 1 => {}
        2 => {
            let x = -c[0] / c[1];
            if x >= lo && x <= hi {
                out.push(x);
            }
        }
        3 => quadratic(c[0], c[1], c[2], lo, hi, &mut out),
        _ => {
            let mut d = [0.0; MAX_DEGREE];
            for k in 1..n {
                d[k - 1] = c[k] * k as f64;
            }
            let crit = roots_in(&d[..n - 1], lo, hi);
            let mut a = lo;
            let mut fa = eval(c, a);
            for &b in crit.as_slice().iter().chain(std::iter::once(&hi)) {
                let fb = eval(c, b);
                bracketed(c, a, fa, b, fb, &mut out);
                a = b;
                fa = fb;
            }
        }
    }
    out
}

/// False if c0 + c1 x + c2 x² surely has no root in [lo, hi] (finite): the ends share a
/// sign and the extremum is not between them (the derivative keeps its sign), which needs no
/// division and no square root.
#[inline]
pub fn quadratic_may_vanish(c0: f64, c1: f64, c2: f64, lo: f64, hi: f64) -> bool {
    let (f_lo, f_hi) = (c0 + lo * (c1 + lo * c2), c0 + hi * (c1 + hi * c2));
    let (d_lo, d_hi) = (c1 + 2.0 * c2 * lo, c1 + 2.0 * c2 * hi);
    let extremum_inside = d_lo < 0.0 && d_hi > 0.0 || d_lo > 0.0 && d_hi < 0.0;
    !(f_lo > 0.0 && f_hi > 0.0 || f_lo < 0.0 && f_hi < 0.0) || extremum_inside
}

/// Real roots of c0 + c1 x + c2 x² in [lo, hi], increasing (c2 may be 0).
pub fn quadratic_roots(c0: f64, c1: f64, c2: f64, lo: f64, hi: f64) -> Roots {
    let mut out = Roots::default();
    // No root in [lo, hi] if the ends share a sign and the extremum is not between them
    // (the common case for a ray that misses a side: no square root needed).
    if lo.is_finite() && hi.is_finite() && !quadratic_may_vanish(c0, c1, c2, lo, hi) {
        return out;
    }
    if c2 == 0.0 {
        if c1 != 0.0 {
            let x = -c0 / c1;
            if x >= lo && x <= hi {
                out.push(x);
            }
        }
    } else {
        quadratic(c0, c1, c2, lo, hi, &mut out);
    }
    out
}

/// Roots of c0 + c1 x + c2 x² (c2 ≠ 0) in [lo, hi] by the cancellation-free formula.
fn quadratic(c0: f64, c1: f64, c2: f64, lo: f64, hi: f64, out: &mut Roots) {
    let [mut x0, mut x1] = quadratic_pair(&[c0, c1, c2]);
    if x0 > x1 {
        std::mem::swap(&mut x0, &mut x1);
    }
    for x in [x0, x1] {
        if x.is_finite() && x >= lo && x <= hi {
            out.push(x);
        }
    }
}

/// The two roots of c0 + c1 x + c2 x² in the form without cancellation, unsorted (NaN where
/// there is none; both for a double root; c2 = 0 gives the linear root and NaN).
#[inline]
pub fn quadratic_pair(c: &[f64; 3]) -> [f64; 2] {
    let [c0, c1, c2] = *c;
    if c2 == 0.0 {
        return [-c0 / c1, f64::NAN];
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return [f64::NAN; 2];
    }
    let q = -0.5 * (c1 + disc.sqrt().copysign(c1));
    if q == 0.0 {
        // c1 = 0 and c0 = 0: a double root at 0.
        return [0.0, 0.0];
    }
    [q / c2, c0 / q]
}

/// The numerator H'G − HG' of (H/G)' for a cubic H and a quadratic G: a quartic whose roots
/// are where H/G turns (for the beams, where r(s) = −H/G turns back at a fold).
pub fn turning_quartic(h: &[f64; 4], g: &[f64; 3]) -> [f64; 5] {
    let dh = [h[1], 2.0 * h[2], 3.0 * h[3]];
    let dg = [g[1], 2.0 * g[2]];
    let a = mul(&dh, g);
    let b = mul(h, &dg);
    std::array::from_fn(|k| a[k] - b[k])
}

/// Whether H/G surely does not turn on [lo, hi]: a cheap test before the roots of
/// [`turning_quartic`]. With T = H'G − HG' = t0 + … + t4 s⁴ (t0 = h1g0 − h0g1,
/// t1 = 2(h2g0 − h0g2), t2 = h2g1 + 3h3g0 − h1g2, t3 = 2h3g1, t4 = h3g2) expanded about the
/// middle m, T(m + x) = Σ d_j x^j, T has no root where |x| ≤ w = (hi − lo)/2 if
/// |d0| > Σ_{j≥1} |d_j| w^j; a margin of 10⁻¹³ of the terms' size keeps rounding (here and
/// in the quartic the root finder is given) from mattering. Most beams' fold bands are far
/// wider than where a ray's chord actually turns (≈ 2% of the chords that meet a band turn),
/// so this settles most of them; the packet kernel (`render::packet`) repeats it, lane = ray.
#[inline]
pub fn surely_monotone(h: &[f64; 4], g: &[f64; 3], lo: f64, hi: f64) -> bool {
    let t = [
        h[1] * g[0] - h[0] * g[1],
        2.0 * (h[2] * g[0] - h[0] * g[2]),
        (h[2] * g[1] + 3.0 * (h[3] * g[0])) - h[1] * g[2],
        2.0 * (h[3] * g[1]),
        h[3] * g[2],
    ];
    let (m, w) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let mut d = t;
    for i in 0..4 {
        for j in (i..4).rev() {
            d[j] += m * d[j + 1];
        }
    }
    let x = lo.abs().max(hi.abs());
    let size = (((t[4].abs() * x + t[3].abs()) * x + t[2].abs()) * x + t[1].abs()) * x + t[0].abs();
    let bound = (((d[4].abs() * w + d[3].abs()) * w + d[2].abs()) * w + d[1].abs()) * w;
    d[0].abs() > bound + 1e-13 * size
}

/// The root of a polynomial that is monotone on [a, b], if f(a) and f(b) bracket zero.
fn bracketed(c: &[f64], mut a: f64, fa: f64, mut b: f64, fb: f64, out: &mut Roots) {
    if fa == 0.0 {
        out.push(a);
        return;
    }
    if fb == 0.0 {
        out.push(b);
        return;
    }
    if (fa < 0.0) == (fb < 0.0) {
        return;
    }
    let rising = fb > 0.0;
    // Start from the chord's root: exact for the nearly linear cubics of thin beams.
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    let tiny = 1e-15 * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    for _ in 0..100 {
        let (f, df) = eval_d(c, x);
        if f == 0.0 {
            break;
        }
        // Shrink the bracket, then try Newton; fall back to bisection when Newton leaves it.
        if (f > 0.0) == rising {
            b = x;
        } else {
            a = x;
        }
        let newton = x - f / df;
        let next = if newton > a && newton < b { newton } else { 0.5 * (a + b) };
        let step = (next - x).abs();
        x = next;
        if step <= tiny || b - a <= tiny {
            break;
        }
    }
    out.push(x);
}

/// All real roots of the cubic c0 + c1 x + c2 x² + c3 x³ in [lo, hi] by the method docs/model.md
/// recommends for the beam cubic: Newton's iteration from `guess` (for the beam, the root of
/// the cubic's linear part), then deflation to a quadratic, whose roots are polished on the
/// cubic. `None` if Newton does not converge; the caller then uses [`roots_in`].
pub fn cubic_roots(c: &[f64; 4], lo: f64, hi: f64, guess: f64) -> Option<Roots> {
    let newton = |mut x: f64, iterations: usize| -> Option<f64> {
        for _ in 0..iterations {
            let (f, df) = eval_d(c, x);
            if df == 0.0 || !f.is_finite() {
                return None;
            }
            let step = f / df;
            x -= step;
            if step.abs() <= 1e-13 * (1.0 + x.abs()) {
                return Some(x);
            }
        }
        None
    };
    let x1 = newton(guess, 16)?;
    // c(x) = (x − x1)(c3 x² + b1 x + b0), by synthetic division.
    let b1 = c[2] + c[3] * x1;
    let b0 = c[1] + b1 * x1;
    let mut out = Roots::default();
    let mut all = [x1, f64::NAN, f64::NAN];
    // The other two roots; only those near [lo, hi] need polishing (for a thin beam they are
    // usually far away, where the cubic's tiny leading coefficients put them).
    let margin = 0.1 * (hi - lo);
    let q = quadratic_roots(b0, b1, c[3], lo - margin, hi + margin);
    for (k, &x) in q.as_slice().iter().enumerate() {
        all[k + 1] = newton(x, 4).unwrap_or(x);
    }
    all.sort_by(|a, b| a.total_cmp(b));
    for x in all {
        if x >= lo && x <= hi {
            out.push(x);
        }
    }
    Some(out)
}

/// Product of two coefficient lists (a.len() + b.len() − 1 ≤ 5).
pub fn mul(a: &[f64], b: &[f64]) -> [f64; MAX_DEGREE + 1] {
    let mut p = [0.0; MAX_DEGREE + 1];
    for (i, &ai) in a.iter().enumerate() {
        for (j, &bj) in b.iter().enumerate() {
            p[i + j] += ai * bj;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where `surely_monotone` says so, the turning quartic has no root in the interval
    /// (by the root finder and by dense sampling), and it says so for most intervals that
    /// stay clear of the roots.
    #[test]
    fn surely_monotone_never_hides_a_turn() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rand = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut said, mut clear) = (0, 0);
        for _ in 0..20_000 {
            let h = [rand() * 50.0, rand() * 10.0, rand(), rand() * 0.01];
            let g = [rand() * 5.0, rand(), rand() * 0.05];
            let lo = 5.0 + 20.0 * rand();
            let hi = lo + 4.0 * (rand() + 1.0);
            let t = turning_quartic(&h, &g);
            let roots = roots_in(&t, lo, hi);
            let sampled = (0..=400).map(|k| eval(&t, lo + (hi - lo) * k as f64 / 400.0)).collect::<Vec<_>>();
            let sign_change = sampled.windows(2).any(|p| (p[0] < 0.0) != (p[1] < 0.0));
            if surely_monotone(&h, &g, lo, hi) {
                said += 1;
                assert!(roots.as_slice().is_empty() && !sign_change, "h {h:?} g {g:?} on [{lo}, {hi}]: {roots:?}");
            }
            clear += roots.as_slice().is_empty() as usize;
        }
        assert!(said * 2 > clear, "said monotone {said} times of {clear} root-free intervals");
    }

    fn from_roots(rs: &[f64], scale: f64) -> Vec<f64> {
        let mut c = vec![scale];
        for &r in rs {
            let mut n = vec![0.0; c.len() + 1];
            for (k, &ck) in c.iter().enumerate() {
                n[k] -= r * ck;
                n[k + 1] += ck;
            }
            c = n;
        }
        c
    }

    #[test]
    fn finds_every_root_of_cubics_and_quartics() {
        for rs in [vec![0.5, 2.0, 7.0], vec![-1.0, 0.25, 0.3, 9.0], vec![3.0], vec![1.0, 1.001]] {
            for scale in [1.0, 1e-9, -1e-14] {
                let c = from_roots(&rs, scale);
                let got = roots_in(&c, 0.0, 10.0);
                let want: Vec<f64> = rs.iter().copied().filter(|&r| (0.0..=10.0).contains(&r)).collect();
                assert_eq!(got.as_slice().len(), want.len(), "{rs:?} scale {scale}: {:?}", got.as_slice());
                for (g, w) in got.as_slice().iter().zip(&want) {
                    assert!((g - w).abs() < 1e-9, "{rs:?}: {g} vs {w}");
                }
            }
        }
    }

    #[test]
    fn newton_and_deflation_agree_with_bracketing() {
        let mut failures = 0;
        for rs in [vec![0.5, 2.0, 7.0], vec![-1.0, 0.25, 9.0], vec![3.0, 3.5, 40.0], vec![1.0, 1.001, 5.0]] {
            for scale in [1.0, 1e-9, -1e-14] {
                let c = from_roots(&rs, scale);
                let c4 = [c[0], c[1], c[2], c[3]];
                for guess in [0.0, 1.2, 6.0] {
                    // Newton may fail to converge (then the caller falls back): check the
                    // answers it does give.
                    let Some(a) = cubic_roots(&c4, 0.0, 10.0, guess) else {
                        failures += 1;
                        continue;
                    };
                    let b = roots_in(&c, 0.0, 10.0);
                    assert_eq!(a.as_slice().len(), b.as_slice().len(), "{rs:?} {scale} {guess}: {a:?} {b:?}");
                    for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
                        assert!((x - y).abs() < 1e-8, "{rs:?}: {x} vs {y}");
                    }
                }
            }
        }
        assert!(failures <= 4, "{failures} of 36 did not converge");
        // Only one real root: the quadratic factor has none.
        let one = cubic_roots(&[-2.0, 1.0, 0.0, 1.0], -5.0, 5.0, 0.0).unwrap();
        assert_eq!(one.as_slice().len(), 1);
        assert!((poly_at(&[-2.0, 1.0, 0.0, 1.0], one.as_slice()[0])).abs() < 1e-12);
    }

    fn poly_at(c: &[f64], x: f64) -> f64 {
        eval(c, x)
    }

    #[test]
    fn tiny_leading_coefficient_keeps_the_near_linear_root() {
        // 1e-18 s³ + 1e-12 s² − s + 3: the root near 3 is what matters.
        let c = [3.0, -1.0, 1e-12, 1e-18];
        let r = roots_in(&c, 0.0, 100.0);
        assert_eq!(r.as_slice().len(), 1);
        assert!((r.as_slice()[0] - 3.0).abs() < 1e-9);
    }

    #[test]
    fn quadratic_edge_cases() {
        assert_eq!(roots_in(&[1.0, 0.0, 1.0], -5.0, 5.0).as_slice().len(), 0);
        assert_eq!(roots_in(&[-4.0, 0.0, 1.0], -5.0, 5.0).as_slice(), &[-2.0, 2.0]);
        assert_eq!(roots_in(&[0.0, 0.0, 0.0], -5.0, 5.0).as_slice().len(), 0);
        assert_eq!(roots_in(&[-1.0, 2.0], 0.0, 1.0).as_slice(), &[0.5]);
    }

    #[test]
    fn product_matches_evaluation() {
        let a = [1.0, -2.0, 0.5];
        let b = [3.0, 0.25, -1.0];
        let p = mul(&a, &b);
        for x in [-1.5, 0.0, 0.7, 2.0] {
            assert!((eval(&p, x) - eval(&a, x) * eval(&b, x)).abs() < 1e-12);
        }
    }
}
