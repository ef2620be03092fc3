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

/// [`physical_integrand`] at three depths at once: the same arithmetic, lane by lane over
/// plain arrays so that the compiler can keep the lanes in SIMD registers, and the
/// attenuation of one colour channel at all the nodes in one [`exp_lanes`].
#[inline(always)]
fn integrand_at_nodes(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, nodes: [f64; 3]) -> [Rgb; 3] {
    // Lane 3 repeats node 1 (its result is dropped).
    let s = [nodes[0], nodes[1], nodes[2], nodes[1]];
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
    let lanes = |v: [f64; 4]| Vec4::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32);
    let amplitude = medium.sigma_s * beam.flux;
    // The exponent in f64, as exp_rgb has it, then to f32.
    let channel = |sigma_t: f64| exp_lanes(lanes(path.map(|l| -sigma_t * l)));
    let (ex, ey, ez) = (channel(medium.sigma_t.x), channel(medium.sigma_t.y), channel(medium.sigma_t.z));
    std::array::from_fn(|i| amplitude * weight[i] * Rgb::new(ex[i] as f64, ey[i] as f64, ez[i] as f64))
}

/// The thesis model on one piece: eq. 3.6 between its ends, in increasing r, with
/// L = E|A_s|/|A_c(s)| at each end (the branch runs monotonically from one end to the other).
#[inline(always)]
pub fn thesis_piece(beam: &Beam, medium: &Medium, p: &Piece) -> Rgb {
    let intensity = |s: f64| medium.irradiance * (beam.area / (0.5 * beam.cross_at(s).length()));
    let ((r1, s1), (r2, s2)) = if p.r0 <= p.r1 { ((p.r0, p.s0), (p.r1, p.s1)) } else { ((p.r1, p.s1), (p.r0, p.s0)) };
    thesis::eq_3_6(r1, r2, s1, s2, intensity(s1), intensity(s2), medium.sigma_t)
}
