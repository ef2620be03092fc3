//! The single-scattering integral over the pieces of a chord swept in depth
//! ([`crate::beam::sweep`]).
//!
//! On a piece, the ray point at depth s is X(r(s)) with barycentric λ(s) = u(s)/G(s), so
//! ∫ Σ_preimages f dr = ∫ f |dr/ds| ds over the piece, and for the physical model
//! (SPEC.md, Radiometry) f = σs p(d̂·(−w)) φ exp(−σt (r + s|d|)) with φ = Φ/|A_c·d̂| = 2Φ|d|/|J|
//! and |dr/ds| = |J/G|: the integrand in s is
//! σs p(d̂·(−w)) · 2Φ|d|/|G(s)| · exp(−σt (r(s) + s|d|)),
//! smooth on the whole piece, folds included (J, which vanishes there, cancels).

use super::fastexp::{exp_lanes, exp_rgb};
use super::quadrature::integrate_smooth;
use super::{Medium, PHYSICAL_TOLERANCE, thesis};
use crate::beam::Beam;
use crate::beam::intersect::Ray;
use crate::beam::optics::hg_phase;
use crate::beam::sweep::{Piece, Sweep};
use crate::scene::Rgb;
use glam::Vec4;

/// Where the trapezoid rule is within this fraction of Simpson's rule, Simpson's is taken
/// (as for the chords in r, see `SIMPSON_ACCEPT` there): the integrand in s is smooth and a
/// piece is short next to the scales on which it varies.
const SIMPSON_ACCEPT: f64 = 0.01;

/// The physical model's integrand in s (module text).
#[inline]
pub fn physical_integrand(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, s: f64) -> Rgb {
    let (l, inv) = sw.lambda_at(s);
    let r = -crate::beam::poly::eval(&sw.h, s) * inv;
    let d = l[0] * beam.t[0] + l[1] * beam.t[1] + l[2] * beam.t[2];
    let dl = d.length();
    let cos = -d.dot(ray.dir) / dl;
    let weight = 2.0 * dl * inv.abs() * hg_phase(cos, medium.phase_g);
    medium.sigma_s * beam.flux * weight * exp_rgb(-medium.sigma_t * (r + s * dl))
}

/// The physical model's radiance from one piece: Simpson's rule on [s0, s1] where the
/// trapezoid rule agrees with it, else adaptive Gauss–Legendre to [`PHYSICAL_TOLERANCE`].
#[inline(always)]
pub fn physical_piece(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, p: &Piece) -> Rgb {
    let len = p.s1 - p.s0;
    let [fa, fm, fb] = integrand_at_nodes(beam, ray, medium, sw, [p.s0, 0.5 * (p.s0 + p.s1), p.s1]);
    let simpson = (fa + 4.0 * fm + fb) * (len / 6.0);
    let trapezoid = (fa + fb) * (0.5 * len);
    if (simpson - trapezoid).abs().cmple(SIMPSON_ACCEPT * simpson.abs()).all() && simpson.is_finite() {
        return simpson;
    }
    integrate_smooth(p.s0, p.s1, PHYSICAL_TOLERANCE, &|s: f64| physical_integrand(beam, ray, medium, sw, s))
}

/// [`physical_integrand`] at three depths at once: [`weight_and_path`] in four lanes, then
/// the attenuation of one colour channel at all the nodes in one [`exp_lanes`].
#[inline(always)]
fn integrand_at_nodes(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, nodes: [f64; 3]) -> [Rgb; 3] {
    // Lane 3 repeats node 1 (its result is dropped).
    let s = [nodes[0], nodes[1], nodes[2], nodes[1]];
    #[cfg(target_arch = "x86_64")]
    let (weight, path) = if std::is_x86_feature_detected!("avx2") {
        // SAFETY: `avx2::weight_and_path` is compiled with the AVX2 target feature; the
        // detection just above says this CPU has it, so every instruction it uses exists
        // here (the detection is cached: an atomic load).
        unsafe { avx2::weight_and_path(beam, ray, medium, sw, s) }
    } else {
        weight_and_path(beam, ray, medium, sw, s)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (weight, path) = weight_and_path(beam, ray, medium, sw, s);
    let lanes = |v: [f64; 4]| Vec4::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32);
    let amplitude = medium.sigma_s * beam.flux;
    // The exponent in f64, as exp_rgb has it, then to f32.
    let channel = |sigma_t: f64| exp_lanes(lanes([0, 1, 2, 3].map(|i| -sigma_t * path[i])));
    let (ex, ey, ez) = (channel(medium.sigma_t.x), channel(medium.sigma_t.y), channel(medium.sigma_t.z));
    [0, 1, 2].map(|i| amplitude * weight[i] * Rgb::new(ex[i] as f64, ey[i] as f64, ez[i] as f64))
}

/// At each depth s of `s`: the integrand's factor 2|d|/|G| · p(cos) (its `weight`) and the
/// light's path r + s|d| (the attenuation's argument over σt), lane by lane.
#[inline(always)]
fn weight_and_path(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, s: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let quad = |c: &[f64; 3], x: f64| (c[2] * x + c[1]) * x + c[0];
    let (t, w, g) = (&beam.t, ray.dir, medium.phase_g);
    let mut weight = [0.0; 4];
    let mut path = [0.0; 4];
    for i in 0..4 {
        let x = s[i];
        let inv = 1.0 / quad(&sw.g, x);
        let l = [quad(&sw.u[0], x) * inv, quad(&sw.u[1], x) * inv, quad(&sw.u[2], x) * inv];
        let r = -(((sw.h[3] * x + sw.h[2]) * x + sw.h[1]) * x + sw.h[0]) * inv;
        let dx = l[0] * t[0].x + l[1] * t[1].x + l[2] * t[2].x;
        let dy = l[0] * t[0].y + l[1] * t[1].y + l[2] * t[2].y;
        let dz = l[0] * t[0].z + l[1] * t[1].z + l[2] * t[2].z;
        let dl = (dx * dx + dy * dy + dz * dz).sqrt();
        let cos = -(dx * w.x + dy * w.y + dz * w.z) / dl;
        // hg_phase, inline.
        let denom = 1.0 + g * g - 2.0 * g * cos;
        let phase = (1.0 - g * g) / (4.0 * std::f64::consts::PI * denom * denom.sqrt());
        weight[i] = 2.0 * dl * inv.abs() * phase;
        path[i] = r + x * dl;
    }
    (weight, path)
}

/// [`weight_and_path`] in one AVX register per quantity: the same operations in the same
/// order (no fused multiply-add), so the same bits. Written with intrinsics because the
/// compiler leaves the lane loop above scalar.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Beam, Medium, Ray, Sweep};
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx2")]
    fn quad(c: &[f64; 3], x: __m256d) -> __m256d {
        let s = _mm256_set1_pd;
        _mm256_add_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(s(c[2]), x), s(c[1])), x), s(c[0]))
    }

    /// a·x + b·y + c·z, summed left to right.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn dot3(a: __m256d, x: f64, b: __m256d, y: f64, c: __m256d, z: f64) -> __m256d {
        let s = _mm256_set1_pd;
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a, s(x)), _mm256_mul_pd(b, s(y))), _mm256_mul_pd(c, s(z)))
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn lanes(v: __m256d) -> [f64; 4] {
        // SAFETY: __m256d and [f64; 4] have the same size, and every bit pattern is a valid
        // [f64; 4].
        unsafe { std::mem::transmute::<__m256d, [f64; 4]>(v) }
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) fn weight_and_path(
        beam: &Beam,
        ray: &Ray,
        medium: &Medium,
        sw: &Sweep,
        s: [f64; 4],
    ) -> ([f64; 4], [f64; 4]) {
        let v = _mm256_set1_pd;
        let (t, w, g) = (&beam.t, ray.dir, medium.phase_g);
        let neg = |a: __m256d| _mm256_xor_pd(a, v(-0.0));
        let x = _mm256_set_pd(s[3], s[2], s[1], s[0]);
        let inv = _mm256_div_pd(v(1.0), quad(&sw.g, x));
        let l = [
            _mm256_mul_pd(quad(&sw.u[0], x), inv),
            _mm256_mul_pd(quad(&sw.u[1], x), inv),
            _mm256_mul_pd(quad(&sw.u[2], x), inv),
        ];
        let h = _mm256_add_pd(
            _mm256_mul_pd(
                _mm256_add_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(v(sw.h[3]), x), v(sw.h[2])), x), v(sw.h[1])),
                x,
            ),
            v(sw.h[0]),
        );
        let r = _mm256_mul_pd(neg(h), inv);
        let dx = dot3(l[0], t[0].x, l[1], t[1].x, l[2], t[2].x);
        let dy = dot3(l[0], t[0].y, l[1], t[1].y, l[2], t[2].y);
        let dz = dot3(l[0], t[0].z, l[1], t[1].z, l[2], t[2].z);
        let dd = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        let dl = _mm256_sqrt_pd(dd);
        let dw = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, v(w.x)), _mm256_mul_pd(dy, v(w.y))),
            _mm256_mul_pd(dz, v(w.z)),
        );
        let cos = _mm256_div_pd(neg(dw), dl);
        let denom = _mm256_sub_pd(v(1.0 + g * g), _mm256_mul_pd(v(2.0 * g), cos));
        let phase = _mm256_div_pd(
            v(1.0 - g * g),
            _mm256_mul_pd(_mm256_mul_pd(v(4.0 * std::f64::consts::PI), denom), _mm256_sqrt_pd(denom)),
        );
        let abs_inv = _mm256_andnot_pd(v(-0.0), inv);
        let weight = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(v(2.0), dl), abs_inv), phase);
        let path = _mm256_add_pd(r, _mm256_mul_pd(x, dl));
        (lanes(weight), lanes(path))
    }
}

/// The thesis model on one piece: eq. 3.6 between its ends, in increasing r, with
/// L = E|A_s|/|A_c(s)| at each end (the branch runs monotonically from one end to the other).
#[inline(always)]
pub fn thesis_piece(beam: &Beam, medium: &Medium, p: &Piece) -> Rgb {
    let intensity = |s: f64| medium.irradiance * (beam.area / (0.5 * beam.cross_at(s).length()));
    let ((r1, s1), (r2, s2)) = if p.r0 <= p.r1 { ((p.r0, p.s0), (p.r1, p.s1)) } else { ((p.r1, p.s1), (p.r0, p.s0)) };
    thesis::eq_3_6(r1, r2, s1, s2, intensity(s1), intensity(s2), medium.sigma_t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beam::build::tests::{ray_through, tilted_beam};
    use crate::scene::Model;
    use glam::DVec3;

    /// The AVX2 version (where this CPU has AVX2) and the portable version of
    /// `weight_and_path` give the same bits, and both agree with `physical_integrand`.
    #[test]
    fn both_versions_of_the_nodes_agree() {
        let medium = Medium {
            model: Model::Physical,
            sigma_s: Rgb::new(0.04, 0.05, 0.06),
            sigma_t: Rgb::new(0.39, 0.12, 0.09),
            phase_g: 0.8,
            irradiance: Rgb::ONE,
        };
        let beam = tilted_beam(0.2);
        let mut checked = 0;
        for k in 0..50 {
            let at = beam.point([0.2 + 0.01 * k as f64, 0.3, 0.5 - 0.01 * k as f64], 0.1 * k as f64);
            let ray = ray_through(at + DVec3::new(-3.0 + 0.1 * k as f64, 0.7, 2.0), at);
            let sw = Sweep::new(&beam, &ray);
            let s = [0.1 * k as f64, 0.1 * k as f64 + 0.05, 0.1 * k as f64 + 0.1, 0.1 * k as f64 + 0.05];
            let (weight, path) = weight_and_path(&beam, &ray, &medium, &sw, s);
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 was just detected.
                let (w2, p2) = unsafe { avx2::weight_and_path(&beam, &ray, &medium, &sw, s) };
                assert_eq!(weight.map(f64::to_bits), w2.map(f64::to_bits), "ray {k}");
                assert_eq!(path.map(f64::to_bits), p2.map(f64::to_bits), "ray {k}");
                checked += 1;
            }
            let nodes = integrand_at_nodes(&beam, &ray, &medium, &sw, [s[0], s[1], s[2]]);
            for (i, f) in nodes.iter().enumerate() {
                let want = physical_integrand(&beam, &ray, &medium, &sw, s[i]);
                assert!((*f - want).abs().max_element() <= 1e-12 * want.abs().max_element(), "ray {k}: {f} vs {want}");
            }
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            assert_eq!(checked, 50);
        }
    }
}
