//! The single-scattering integral over the pieces of a chord swept in depth
//! ([`crate::beam::sweep`]).
//!
//! On a piece, the ray point at depth s is X(r(s)) with barycentric λ(s) = u(s)/G(s), so
//! ∫ Σ_preimages f dr = ∫ f |dr/ds| ds over the piece, and for the physical model
//! (docs/model.md §4) f = σs p(d̂·(−w)) φ exp(−σt (r + s|d|)) with φ = Φ/|A_c·d̂| = 2Φ|d|/|J|
//! and |dr/ds| = |J/G|: the integrand in s is
//! σs p(d̂·(−w)) · 2Φ|d|/|G(s)| · exp(−σt (r(s) + s|d|)),
//! smooth on the whole piece, folds included (J, which vanishes there, cancels).

use super::SIMPSON_ACCEPT;
use super::fastexp::{exp_lanes, exp_rgb};
use super::quadrature::integrate_smooth;
use super::{Medium, PHYSICAL_TOLERANCE, thesis};
use crate::base::{Ray, Rgb};
use crate::beam::Beam;
use crate::beam::sweep::{Piece, Sweep};
use glam::Vec4;

/// The physical model's integrand in s (module text), at one depth.
#[inline]
pub fn physical_integrand_in_s(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, s: f64) -> Rgb {
    let (weight, path) = weight_and_path(beam, ray, medium, sw, [s; 4]);
    medium.sigma_s * beam.flux() * weight[0] * exp_rgb(-medium.sigma_t * path[0])
}

/// The Henyey–Greenstein constants of [`weight_f32`] for asymmetry g, in f32.
#[derive(Debug, Clone, Copy)]
pub struct PhaseConsts {
    /// 1 + g², 2g, (1 − g²)/(2π).
    pub k: [f32; 3],
}

impl PhaseConsts {
    /// The constants for asymmetry `g`, in (−1, 1).
    pub fn new(g: f64) -> Self {
        PhaseConsts {
            k: [(1.0 + g * g) as f32, (2.0 * g) as f32, ((1.0 - g * g) / (2.0 * std::f64::consts::PI)) as f32],
        }
    }
}

/// The integrand's factor 2|d|·|1/G|·p(cos), cos = −d̂·w, p the Henyey–Greenstein phase
/// (1 − g²)/(4π (1 + g² − 2g cos)^{3/2}), and |d|, in f32. With D = (1 + g²)|d| + 2g d·w
/// (= |d|(1 + g² − 2g cos) > 0) and q = |d|/D it is (1 − g²)/(2π)·|1/G|·|d|·q·√q: one
/// division and two square roots. f32 is ample here: the cancellation in D (forward
/// scattering, D → (1−g)²|d|) costs a few times (1+g)²/(1−g)² ulps, 5·10⁻⁶ relative at
/// g = 0.8 and 4·10⁻⁵ at g = 0.924, against the integral's 10⁻³. The packet kernel
/// (`render::packet`) does the same operations (its multiply-adds fused) in f32 lanes.
#[inline(always)]
pub fn weight_f32(d: [f32; 3], w: [f32; 3], inv_abs: f32, c: &PhaseConsts) -> (f32, f32) {
    let dl = ((d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]).sqrt();
    let dw = (d[0] * w[0] + d[1] * w[1]) + d[2] * w[2];
    let q = dl / (c.k[0] * dl + c.k[1] * dw);
    ((((c.k[2] * inv_abs) * dl) * q) * q.sqrt(), dl)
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
    integrate_smooth(p.s0, p.s1, PHYSICAL_TOLERANCE, &|s: f64| physical_integrand_in_s(beam, ray, medium, sw, s))
}

/// [`physical_integrand_in_s`] at three depths at once: [`weight_and_path`] in four lanes, then
/// the attenuation of one colour channel at all the nodes in one [`exp_lanes`].
#[inline(always)]
fn integrand_at_nodes(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, nodes: [f64; 3]) -> [Rgb; 3] {
    // Lane 3 repeats node 1 (its result is dropped).
    let (weight, path) = weight_and_path(beam, ray, medium, sw, [nodes[0], nodes[1], nodes[2], nodes[1]]);
    let lanes = |v: [f64; 4]| Vec4::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32);
    let amplitude = medium.sigma_s * beam.flux();
    // The exponent in f64, as exp_rgb has it, then to f32.
    let channel = |sigma_t: f64| exp_lanes(lanes([0, 1, 2, 3].map(|i| -sigma_t * path[i])));
    let (ex, ey, ez) = (channel(medium.sigma_t.x), channel(medium.sigma_t.y), channel(medium.sigma_t.z));
    [0, 1, 2].map(|i| amplitude * weight[i] * Rgb::new(ex[i] as f64, ey[i] as f64, ez[i] as f64))
}

/// At each depth s of `s`: the integrand's factor 2|d|/|G| · p(cos) (its `weight`, by
/// [`weight_f32`]) and the light's path r + s|d| (the attenuation's argument over σt).
/// The packet kernel (`render::packet`) repeats these operations, lane = ray.
#[inline(always)]
fn weight_and_path(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, s: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let quad = |c: &[f64; 3], x: f64| (c[2] * x + c[1]) * x + c[0];
    let t = beam.t().map(|t| [t.x as f32, t.y as f32, t.z as f32]);
    let w = [ray.dir.x as f32, ray.dir.y as f32, ray.dir.z as f32];
    let consts = PhaseConsts::new(medium.phase_g);
    let mut weight = [0.0; 4];
    let mut path = [0.0; 4];
    for i in 0..4 {
        let x = s[i];
        let inv = 1.0 / sw.g_at(x);
        let l = [(quad(&sw.u[0], x) * inv) as f32, (quad(&sw.u[1], x) * inv) as f32, (quad(&sw.u[2], x) * inv) as f32];
        let r = -sw.h_at(x) * inv;
        let d: [f32; 3] = std::array::from_fn(|c| (l[0] * t[0][c] + l[1] * t[1][c]) + l[2] * t[2][c]);
        let (wt, dl) = weight_f32(d, w, inv.abs() as f32, &consts);
        weight[i] = wt as f64;
        path[i] = r + x * dl as f64;
    }
    (weight, path)
}

/// The thesis model on one piece: eq. 3.6 between its ends, in increasing r, with
/// L = E|A_s|/|A_c(s)| at each end (the branch runs monotonically from one end to the other).
#[inline(always)]
pub fn thesis_piece(beam: &Beam, medium: &Medium, p: &Piece) -> Rgb {
    let intensity = |s: f64| medium.irradiance * (beam.area() / (0.5 * beam.cross_at(s).length()));
    let ((r1, s1), (r2, s2)) = if p.r0 <= p.r1 { ((p.r0, p.s0), (p.r1, p.s1)) } else { ((p.r1, p.s1), (p.r0, p.s0)) };
    thesis::eq_3_6(r1, r2, s1, s2, intensity(s1), intensity(s2), medium.sigma_t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::Model;
    use crate::beam::build::tests::{ray_through, tilted_beam};
    use crate::beam::optics::hg_phase;
    use glam::DVec3;

    fn medium() -> Medium {
        Medium {
            model: Model::Physical,
            sigma_s: Rgb::new(0.04, 0.05, 0.06),
            sigma_t: Rgb::new(0.39, 0.12, 0.09),
            phase_g: 0.8,
            irradiance: Rgb::ONE,
        }
    }

    /// The three nodes at once give what the integrand gives at each, bit for bit.
    #[test]
    fn nodes_agree_with_the_integrand() {
        let medium = medium();
        let beam = tilted_beam(0.2);
        for k in 0..50 {
            let at = beam.point([0.2 + 0.01 * k as f64, 0.3, 0.5 - 0.01 * k as f64], 0.1 * k as f64);
            let ray = ray_through(at + DVec3::new(-3.0 + 0.1 * k as f64, 0.7, 2.0), at);
            let sw = Sweep::new(&beam, &ray);
            let s = [0.1 * k as f64, 0.1 * k as f64 + 0.05, 0.1 * k as f64 + 0.1];
            let nodes = integrand_at_nodes(&beam, &ray, &medium, &sw, s);
            for (f, &s) in nodes.iter().zip(&s) {
                assert_eq!(*f, physical_integrand_in_s(&beam, &ray, &medium, &sw, s), "ray {k}");
            }
        }
    }

    /// The f32 weight against the printed formula in f64: 2|d|/|G| times hg_phase, within
    /// the bound of `weight_f32`'s text.
    #[test]
    fn weight_agrees_with_the_phase_function() {
        for g in [0.0, 0.5, 0.8, 0.924, -0.3] {
            let consts = PhaseConsts::new(g);
            let ulps = ((1.0 + g.abs()) / (1.0 - g.abs())).powi(2);
            let mut worst: f64 = 0.0;
            for k in 0..200 {
                let a = k as f64 * 0.0314;
                // |d| ≤ 1, any angle to w (forward scattering included).
                let dl = 0.6 + 0.002 * k as f64;
                let d = DVec3::new(a.cos(), a.sin() * 0.6, a.sin() * 0.8) * dl;
                let w = DVec3::new(-1.0, 0.0, 0.0);
                let inv = 0.37;
                let (wt, l) = weight_f32(
                    [d.x as f32, d.y as f32, d.z as f32],
                    [w.x as f32, w.y as f32, w.z as f32],
                    inv as f32,
                    &consts,
                );
                let want = 2.0 * dl * inv * hg_phase(-d.dot(w) / dl, g);
                worst = worst.max((wt as f64 - want).abs() / want).max((l as f64 - dl).abs() / dl);
            }
            let bound = 8.0 * ulps * f32::EPSILON as f64;
            assert!(worst < bound, "g = {g}: relative error {worst}, bound {bound}");
            assert!(worst > 0.0, "g = {g}: exact?");
        }
    }
}
