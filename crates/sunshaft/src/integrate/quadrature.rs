//! Adaptive Gauss–Legendre quadrature on a stretch of a ray, with the 1/√ end peaks of a
//! fold taken apart by a change of variable.
//!
//! Near a fold at r_f the two merging preimages have s − s_f ∝ ±√(r − r_f) and
//! φ ∝ 1/|J| ∝ 1/√(r − r_f). Substituting r = a + L u² (fold at a), r = b − L (1−u)² (fold
//! at b) or r = a + L (1 − cos πu)/2 (both) cancels the 1/√ against dr/du, leaving a smooth
//! integrand in u on [0, 1]. The Gauss nodes never touch the ends, so the peak never turns
//! into an infinity or a NaN. Each piece is estimated with 2- and 3-point Gauss; where they
//! differ by more than `tol` (relative, in any channel) the piece is halved. The 3-point error is far below
//! that difference, so the result is typically well inside `tol`.

use crate::base::{Rgb, Span};
use std::f64::consts::PI;

/// Halvings allowed below the whole stretch (at most 2^MAX_DEPTH pieces).
const MAX_DEPTH: u32 = 10;

const G2_X: [f64; 2] = [0.5 - 0.288_675_134_594_812_9, 0.5 + 0.288_675_134_594_812_9];
const G3_X: [f64; 3] = [0.5 - 0.387_298_334_620_741_7, 0.5, 0.5 + 0.387_298_334_620_741_7];
const G3_W: [f64; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];

/// The change of variable r(u), u ∈ [0, 1], and its derivative, for a stretch.
#[derive(Debug, Clone, Copy)]
struct Map {
    a: f64,
    len: f64,
    kind: (bool, bool),
}

impl Map {
    #[inline]
    fn eval(&self, u: f64) -> (f64, f64) {
        let l = self.len;
        match self.kind {
            (false, false) => (self.a + l * u, l),
            (true, false) => (self.a + l * u * u, 2.0 * l * u),
            (false, true) => {
                let v = 1.0 - u;
                (self.a + l - l * v * v, 2.0 * l * v)
            }
            (true, true) => (self.a + 0.5 * l * (1.0 - (PI * u).cos()), 0.5 * l * PI * (PI * u).sin()),
        }
    }
}

/// ∫_a^b f(r) dr over a stretch, to relative accuracy `tol`.
///
/// `noise` is how close to a fold end the integrand can be evaluated: closer than the
/// rounding of the ray's points allows, the two merging preimages (and so J and φ) are
/// noise, and one unlucky node would make a firefly. The integrand is taken as 0 within
/// `noise` of a fold end; that drops at most √(noise/(b − a)) of the stretch's light
/// (∫_0^δ r^{−1/2} dr = 2√δ).
pub fn integrate(span: &Span, tol: f64, noise: f64, f: &impl Fn(f64) -> Rgb) -> Rgb {
    let map = Map { a: span.a, len: span.b - span.a, kind: (span.fold_a, span.fold_b) };
    let g = |u: f64| {
        let (r, dr) = map.eval(u);
        if (span.fold_a && r - span.a < noise) || (span.fold_b && span.b - r < noise) {
            return Rgb::ZERO;
        }
        f(r) * dr
    };
    piece(&g, 0.0, 1.0, tol, MAX_DEPTH)
}

/// ∫_a^b f(x) dx of a smooth f, to relative accuracy `tol` (no end peaks).
pub fn integrate_smooth(a: f64, b: f64, tol: f64, f: &impl Fn(f64) -> Rgb) -> Rgb {
    let len = b - a;
    piece(&|u: f64| f(a + len * u) * len, 0.0, 1.0, tol, MAX_DEPTH)
}

fn piece(g: &impl Fn(f64) -> Rgb, u0: f64, u1: f64, tol: f64, depth: u32) -> Rgb {
    let h = u1 - u0;
    let g2 = (g(u0 + h * G2_X[0]) + g(u0 + h * G2_X[1])) * (0.5 * h);
    let g3 = (g(u0 + h * G3_X[0]) * G3_W[0] + g(u0 + h * G3_X[1]) * G3_W[1] + g(u0 + h * G3_X[2]) * G3_W[2]) * h;
    // Every channel to its own relative accuracy: a dim channel (red, deep down) counts.
    if depth == 0 || (g3 - g2).abs().cmple(tol * g3.abs()).all() {
        return g3;
    }
    let m = 0.5 * (u0 + u1);
    piece(g, u0, m, tol, depth - 1) + piece(g, m, u1, tol, depth - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span(a: f64, b: f64, fa: bool, fb: bool) -> Span {
        Span { a, b, fold_a: fa, fold_b: fb, count: 0, s_mid: 0.0, enter: None, leave: None }
    }

    #[test]
    fn smooth_integrands_to_tolerance() {
        let f = |r: f64| Rgb::splat((-0.7 * r).exp());
        let exact = ((-0.7f64 * 1.0).exp() - (-0.7f64 * 9.0).exp()) / 0.7;
        for kind in [(false, false), (true, false), (false, true), (true, true)] {
            let got = integrate(&span(1.0, 9.0, kind.0, kind.1), 1e-4, 0.0, &f).x;
            assert!((got / exact - 1.0).abs() < 1e-6, "{kind:?}: {got} vs {exact}");
        }
    }

    #[test]
    fn inverse_square_root_peaks_at_either_end() {
        // ∫_0^1 1/√r dr = 2 and ∫_0^1 1/√(1−r) dr = 2; both at once: ∫ 1/√(r(1−r)) = π.
        let a = integrate(&span(0.0, 1.0, true, false), 1e-4, 0.0, &|r: f64| Rgb::splat(1.0 / r.sqrt())).x;
        let b = integrate(&span(0.0, 1.0, false, true), 1e-4, 0.0, &|r: f64| Rgb::splat(1.0 / (1.0 - r).sqrt())).x;
        let c = integrate(&span(0.0, 1.0, true, true), 1e-4, 0.0, &|r: f64| Rgb::splat(1.0 / (r * (1.0 - r)).sqrt())).x;
        assert!((a - 2.0).abs() < 1e-9 && (b - 2.0).abs() < 1e-9, "{a} {b}");
        assert!((c - PI).abs() < 1e-6, "{c}");
    }

    #[test]
    fn noise_floor_drops_only_the_last_sliver_and_tames_a_noisy_peak() {
        // A noisy 1/√r (as rounding makes it within 1e-12 of a fold) integrates to 2 within
        // √(1e-12) once the floor hides the noise.
        let noisy = |r: f64| Rgb::splat(if r < 1e-12 { 1e12 } else { 1.0 / r.sqrt() });
        let got = integrate(&span(0.0, 1.0, true, false), 1e-4, 1e-12, &noisy).x;
        assert!((got - 2.0).abs() < 1e-5, "{got}");
    }
}
