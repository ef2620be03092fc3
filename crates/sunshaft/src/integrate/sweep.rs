//! The single-scattering integral over the pieces of a chord swept in depth
//! ([`crate::beam::sweep`]).
//!
//! On a piece, the ray point at depth s is X(r(s)) with barycentric λ(s) = u(s)/G(s), so
//! ∫ Σ_preimages f dr = ∫ f |dr/ds| ds over the piece, and for the physical model
//! (SPEC.md, Radiometry) f = σs p(d̂·(−w)) φ exp(−σt (r + s|d|)) with φ = Φ/|A_c·d̂| = 2Φ|d|/|J|
//! and |dr/ds| = |J/G|: the integrand in s is
//! σs p(d̂·(−w)) · 2Φ|d|/|G(s)| · exp(−σt (r(s) + s|d|)),
//! smooth on the whole piece, folds included (J, which vanishes there, cancels).

use super::fastexp::exp_rgb;
use super::quadrature::integrate_smooth;
use super::{Medium, PHYSICAL_TOLERANCE, thesis};
use crate::beam::Beam;
use crate::beam::intersect::Ray;
use crate::beam::optics::hg_phase;
use crate::beam::sweep::{Piece, Sweep};
use crate::scene::Rgb;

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
pub fn physical_piece(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, p: &Piece) -> Rgb {
    let f = |s: f64| physical_integrand(beam, ray, medium, sw, s);
    let (fa, fm, fb) = (f(p.s0), f(0.5 * (p.s0 + p.s1)), f(p.s1));
    let len = p.s1 - p.s0;
    let simpson = (fa + 4.0 * fm + fb) * (len / 6.0);
    let trapezoid = (fa + fb) * (0.5 * len);
    if (simpson - trapezoid).abs().cmple(SIMPSON_ACCEPT * simpson.abs()).all() && simpson.is_finite() {
        return simpson;
    }
    integrate_smooth(p.s0, p.s1, PHYSICAL_TOLERANCE, &f)
}

/// The thesis model on one piece: eq. 3.6 between its ends, in increasing r, with
/// L = E|A_s|/|A_c(s)| at each end (the branch runs monotonically from one end to the other).
pub fn thesis_piece(beam: &Beam, medium: &Medium, p: &Piece) -> Rgb {
    let intensity = |s: f64| medium.irradiance * (beam.area / (0.5 * beam.cross_at(s).length()));
    let ((r1, s1), (r2, s2)) = if p.r0 <= p.r1 { ((p.r0, p.s0), (p.r1, p.s1)) } else { ((p.r1, p.s1), (p.r0, p.s0)) };
    thesis::eq_3_6(r1, r2, s1, s2, intensity(s1), intensity(s2), medium.sigma_t)
}
