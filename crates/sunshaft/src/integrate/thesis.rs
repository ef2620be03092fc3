//! The thesis's radiometry, kept literally as a reference mode (docs/model.md §5): no
//! Fresnel, p ≡ 1, σs = σt = b, the intensity L = E·|A_s|/|A_c| from plain triangle areas
//! (eq. 3.4), and the closed-form segment integral of eq. 3.6 with L and s linear between the
//! stretch's entry r1 and exit r2.

use super::Medium;
use crate::base::{Ray, Rgb, Span};
use crate::beam::{Beam, Preimage};

/// Eq. 3.6: Color = ((r2−r1)/M) e^{−b(r1+s1)} [L1(1−e^{−bM}) − (L2−L1)e^{−bM} + (L2−L1)(1−e^{−bM})/(bM)],
/// M = r2 − r1 + s2 − s1, evaluated per channel in the algebraically equal form
/// (r2 − r1) b e^{−b(r1+s1)} [L1 g1(bM) + (L2 − L1) g2(bM)], with g1(k) = (1 − e^{−k})/k and
/// g2(k) = (1 − e^{−k}(1 + k))/k², which has no division by M: M = 0 whenever the view ray
/// runs along the beam (looking toward the sun), and there g1 → 1, g2 → 1/2 (by series).
#[inline(always)]
pub fn eq_3_6(r1: f64, r2: f64, s1: f64, s2: f64, l1: Rgb, l2: Rgb, b: Rgb) -> Rgb {
    let m = r2 - r1 + s2 - s1;
    let k = [b.x * m, b.y * m, b.z * m, 0.0];
    // Usually every channel takes the series: then all of them at once, in lanes.
    let (g1k, g2k) = if k.iter().all(|k| k.abs() < 0.5) {
        (series_lanes(k, &SERIES_G1), series_lanes(k, &SERIES_G2))
    } else {
        // By hand, not `map`: an outlined `map` would leave the SIMD clone of the ray path.
        ([g1(k[0]), g1(k[1]), g1(k[2]), 0.0], [g2(k[0]), g2(k[1]), g2(k[2]), 0.0])
    };
    // The attenuation to the entry, e^{−b(r1+s1)}, in f32 lanes (see `fastexp`: 3·10⁻⁷).
    let att = super::fastexp::exp_rgb(-b * (r1 + s1));
    let ch = |i: usize, l1: f64, l2: f64, b: f64| (r2 - r1) * b * att[i] * (l1 * g1k[i] + (l2 - l1) * g2k[i]);
    Rgb::new(ch(0, l1.x, l2.x, b.x), ch(1, l1.y, l2.y, b.y), ch(2, l1.z, l2.z, b.z))
}

/// [`series`] for four arguments at once (the same operations, lane by lane).
#[inline(always)]
fn series_lanes(k: [f64; 4], c: &[f64; SERIES_TERMS]) -> [f64; 4] {
    c.iter().rev().fold([0.0; 4], |acc, &cn| std::array::from_fn(|i| acc[i] * -k[i] + cn))
}

/// g1(k) = ∫_0^1 e^{−ku} du = (1 − e^{−k})/k; its series Σ (−k)^n / (n! (n+1)) near 0.
#[inline(always)]
pub fn g1(k: f64) -> f64 {
    if k.abs() < 0.5 { series(k, 1.0) } else { -(-k).exp_m1() / k }
}

/// g2(k) = ∫_0^1 u e^{−ku} du = (1 − e^{−k}(1 + k))/k²; its series Σ (−k)^n / (n! (n+2)).
#[inline(always)]
pub fn g2(k: f64) -> f64 {
    if k.abs() < 0.5 { series(k, 2.0) } else { (-(-k).exp_m1() - k * (-k).exp()) / (k * k) }
}

/// Σ_{n<10} (−k)^n / (n! (n + shift)) by Horner's rule on precomputed coefficients (no
/// division per term): |k| < 0.5 makes the tail < 0.5¹⁰/(10!·11) < 3·10⁻¹¹ of the value
/// (≥ 0.3), far below the f32 image's 6·10⁻⁸ and the attenuation's 3·10⁻⁷. (Sixteen terms,
/// to 10⁻¹⁷, cost the packet kernel a tenth more time on the thesis model.)
#[inline(always)]
fn series(k: f64, shift: f64) -> f64 {
    let c = if shift == 1.0 { &SERIES_G1 } else { &SERIES_G2 };
    c.iter().rev().fold(0.0, |acc, &cn| acc * -k + cn)
}

/// Terms of the series of [`g1`] and [`g2`].
pub(crate) const SERIES_TERMS: usize = 10;

/// 1/(n! (n + shift)) for n < [`SERIES_TERMS`].
const fn series_coefficients(shift: f64) -> [f64; SERIES_TERMS] {
    let mut c = [0.0; SERIES_TERMS];
    let mut factorial = 1.0;
    let mut n = 0;
    while n < SERIES_TERMS {
        c[n] = 1.0 / (factorial * (n as f64 + shift));
        n += 1;
        factorial *= n as f64;
    }
    c
}

pub(crate) const SERIES_G1: [f64; SERIES_TERMS] = series_coefficients(1.0);
pub(crate) const SERIES_G2: [f64; SERIES_TERMS] = series_coefficients(2.0);

/// Terms of the series in f32 lanes (the packet kernel): for |k| < 0.5 their truncation
/// stays below 4·10⁻⁸ relative, under f32's own rounding (6·10⁻⁸) (test
/// `eight_terms_suffice_in_f32`).
pub(crate) const F32_SERIES_TERMS: usize = 8;

/// The thesis model on one stretch. Each preimage branch runs continuously from r1 = a to
/// r2 = b (the count is constant on a stretch and branches never cross), so the branches at
/// both ends, in increasing s, pair up; each pair contributes eq. 3.6 with its own s1, s2,
/// L1 = E|A_s|/|A_c(s1)| and L2 = E|A_s|/|A_c(s2)|.
pub fn thesis_span(beam: &Beam, ray: &Ray, medium: &Medium, span: &Span) -> Rgb {
    // Just inside the ends, where the branches are well defined (exactly at an end a
    // preimage sits on the beam's boundary and rounding may drop it).
    let eps = 1e-9 * (span.b - span.a);
    let (ra, rb) = (span.a + eps, span.b - eps);
    let at_a = beam.preimages(ray.at(ra));
    let at_b = beam.preimages(ray.at(rb));
    let intensity = |p: &Preimage| medium.irradiance * (beam.area() / (0.5 * beam.cross_at(p.s).length()));
    at_a.iter()
        .zip(at_b.iter())
        .map(|(p1, p2)| eq_3_6(span.a, span.b, p1.s, p2.s, intensity(p1), intensity(p2), medium.sigma_t))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 3.6 as printed, for comparison where it is well conditioned.
    fn printed(r1: f64, r2: f64, s1: f64, s2: f64, l1: f64, l2: f64, b: f64) -> f64 {
        let m = r2 - r1 + s2 - s1;
        let e = (-b * m).exp();
        ((r2 - r1) / m) * (-b * (r1 + s1)).exp() * (l1 * (1.0 - e) - (l2 - l1) * e + (l2 - l1) * (1.0 - e) / (b * m))
    }

    #[test]
    fn equals_the_printed_formula() {
        for &(r1, r2, s1, s2, l1, l2, b) in &[
            (1.0, 3.0, 0.5, 2.0, 1.0, 0.8, 0.0758),
            (2.0, 2.5, 4.0, 3.0, 0.3, 1.7, 0.02197),
            (0.0, 10.0, 0.0, 6.0, 1.0, 1.0, 0.0025),
            (5.0, 40.0, 1.0, 30.0, 2.0, 0.5, 0.9),
        ] {
            let want = printed(r1, r2, s1, s2, l1, l2, b);
            let got = eq_3_6(r1, r2, s1, s2, Rgb::splat(l1), Rgb::splat(l2), Rgb::splat(b)).x;
            // The attenuation's fast exp is good to 3·10⁻⁷ + |b(r1+s1)|·6·10⁻⁸.
            assert!((got / want - 1.0).abs() < 2e-6, "{got} vs {want}");
        }
    }

    #[test]
    fn hand_computed_value() {
        // r1 = 1, r2 = 3, s1 = 0.5, s2 = 2, L1 = 1, L2 = 0.8, b = 0.0758 by hand:
        // M = 3.5, bM = 0.2653, e^{−bM} = 0.766976…, e^{−b(r1+s1)} = e^{−0.1137} = 0.892526…
        // bracket = 1·0.233024 + 0.2·0.766976 − 0.2·0.233024/0.2653 = 0.210751…
        // Color = (2/3.5)·0.892526·0.210751 = 0.107486…
        let got = eq_3_6(1.0, 3.0, 0.5, 2.0, Rgb::ONE, Rgb::splat(0.8), Rgb::splat(0.0758)).x;
        assert!((got - 0.107_486).abs() < 2e-6, "{got}");
    }

    #[test]
    fn limit_bm_to_zero() {
        // M = 0 (the ray along the beam): the integral of b·L e^{−b(r1+s1)} with L linear,
        // (r2 − r1) b e^{−b(r1+s1)} (L1 + L2)/2, exactly, with no NaN.
        let (r1, r2, s1, s2, b) = (2.0, 5.0, 4.0, 1.0, 0.05);
        let got = eq_3_6(r1, r2, s1, s2, Rgb::ONE, Rgb::splat(3.0), Rgb::splat(b)).x;
        let want = (r2 - r1) * b * (-b * (r1 + s1)).exp() * 2.0;
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
        // b → 0: no light scattered, no NaN.
        let zero = eq_3_6(r1, r2, s1, s2, Rgb::ONE, Rgb::ONE, Rgb::ZERO);
        assert_eq!(zero, Rgb::ZERO);
        // The series and the direct forms meet continuously at |k| = 0.5.
        for k in [0.5f64 - 1e-12, -0.5 + 1e-12] {
            let k2 = k + 2e-12 * k.signum();
            assert!((g1(k) - g1(k2)).abs() < 1e-10 && (g2(k) - g2(k2)).abs() < 1e-10);
        }
    }

    #[test]
    fn eight_terms_suffice_in_f32() {
        // At |k| = 0.5 (the largest the series takes, either sign) the truncated series is
        // within 4·10⁻⁸ of the full one; one term fewer would not be.
        let sum = |k: f64, c: &[f64]| c.iter().rev().fold(0.0, |acc, &cn| acc * -k + cn);
        let n = F32_SERIES_TERMS;
        for k in [0.5, -0.5] {
            for c in [&SERIES_G1, &SERIES_G2] {
                let full = sum(k, c);
                assert!((sum(k, &c[..n]) / full - 1.0).abs() < 4e-8, "k = {k}, {n} terms");
                assert!((sum(k, &c[..n - 1]) / full - 1.0).abs() > 4e-8, "k = {k}, {} terms", n - 1);
            }
        }
    }

    #[test]
    fn series_match_the_closed_forms() {
        // Where the closed forms are well conditioned (|k| ≥ 0.05), the truncated series
        // agree with them to 10⁻¹⁰ relative, all the way to |k| = 0.5.
        for i in 1..=20 {
            for k in [0.025 * i as f64, -0.025 * i as f64] {
                let (c1, c2) = (-(-k).exp_m1() / k, (-(-k).exp_m1() - k * (-k).exp()) / (k * k));
                let (s1, s2) = (series(k, 1.0), series(k, 2.0));
                assert!((s1 / c1 - 1.0).abs() < 1e-10 && (s2 / c2 - 1.0).abs() < 1e-10, "k = {k}: {s1} {c1} {s2} {c2}");
            }
        }
    }
}
