//! The single-scattering integral along each crossed beam stretch (docs/model.md §4):
//! the `physical` model integrates the exact fluence, over s on the pieces of the sweep in
//! depth ([`sweep`]) or over r on the stretches between events ([`quadrature`]); the `thesis`
//! model is the thesis's eq. 3.6 ([`thesis`]). [`trace_beam`] chooses the path.

pub mod fastexp;
pub mod quadrature;
pub mod sweep;
pub mod thesis;

use crate::base::{Model, Ray, Rgb, Span};
use crate::beam::intersect::{Scratch, SideMethod, spans};
use crate::beam::optics::hg_phase;
use crate::beam::sweep::{Piece, Sweep, Viewed, edges, pieces_on};
use crate::beam::{Beam, Preimage};

/// Relative accuracy of each stretch's integral in the physical model. docs/model.md §4 asks for
/// 0.5% of the exact fluence integral; 0.1% per stretch leaves a margin.
pub const PHYSICAL_TOLERANCE: f64 = 1e-3;

/// The medium as the integrals need it (prepared from `[water]` and `[sun]`).
#[derive(Debug, Clone)]
pub struct Medium {
    /// Which integral is taken (docs/model.md §4, §5).
    pub model: Model,
    /// σs (1/m); for the thesis model, b.
    pub sigma_s: Rgb,
    /// σt = σa + σs (1/m); for the thesis model, b.
    pub sigma_t: Rgb,
    /// Henyey–Greenstein g (the thesis model has p ≡ 1).
    pub phase_g: f64,
    /// Sun irradiance E (the thesis's L_s).
    pub irradiance: Rgb,
}

/// Per-element exponential of an RGB triple (the C library's; the renderer uses
/// [`fastexp::exp_rgb`]).
#[inline]
pub fn exp_rgb_libm(v: Rgb) -> Rgb {
    Rgb::new(v.x.exp(), v.y.exp(), v.z.exp())
}

/// Reusable per-thread buffers.
#[derive(Debug, Default)]
pub struct Workspace {
    scratch: Scratch,
    spans: Vec<Span>,
    pieces: Vec<Piece>,
}

/// One crossed stretch of one beam and the light it scatters toward the camera: the unit
/// of a deep sample (Z = a, ZBack = b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contribution {
    /// The stretch of the ray, in r.
    pub span: Span,
    /// The light scattered toward the camera along it (docs/model.md §4, §5); in the physical
    /// model, radiance in the sun's irradiance unit per steradian.
    pub value: Rgb,
}

/// What a caller may know of a ray and a beam before tracing it.
#[derive(Debug, Clone, Copy)]
pub struct Hint<'a> {
    /// The beam seen from the ray's origin (a pinhole camera's), if precomputed.
    pub view: Option<&'a Viewed>,
    /// Whether the ray's start lies in the beam, if known (see [`spans`]).
    pub start_inside: Option<bool>,
    /// The range of s in which the ray may meet the beam (the finder's segments).
    pub s_range: (f64, f64),
}

impl Default for Hint<'_> {
    fn default() -> Self {
        Hint { view: None, start_inside: None, s_range: (0.0, f64::INFINITY) }
    }
}

/// The light that `beam` scatters toward the camera along `ray`, stretch by stretch:
/// `sink` receives each crossed stretch with its value.
///
/// With exact side crossings the chord is swept in depth ([`crate::beam::sweep`]: one
/// stretch per preimage branch, each monotone in r); where that is ill-conditioned, and for
/// the thesis's secant method, by events in r ([`trace_beam_in_r`]).
#[inline(always)]
pub fn trace_beam(
    beam: &Beam,
    ray: &Ray,
    medium: &Medium,
    method: SideMethod,
    hint: &Hint,
    ws: &mut Workspace,
    mut sink: impl FnMut(Contribution),
) {
    if method == SideMethod::Exact {
        let sw = match hint.view {
            Some(view) => Sweep::from_view(view, ray.dir),
            None => Sweep::new(beam, ray),
        };
        let e = edges(beam, &sw, hint.s_range);
        ws.pieces.clear();
        if pieces_on(beam, ray, &sw, &e, &mut ws.pieces) {
            for p in &ws.pieces {
                sink(swept_contribution(beam, ray, medium, &sw, p));
            }
            return;
        }
    }
    trace_beam_in_r(beam, ray, medium, method, hint.start_inside, ws, sink);
}

/// One swept piece's stretch and value.
#[inline(always)]
pub fn swept_contribution(beam: &Beam, ray: &Ray, medium: &Medium, sw: &Sweep, p: &Piece) -> Contribution {
    let value = match medium.model {
        Model::Physical => sweep::physical_piece(beam, ray, medium, sw, p),
        Model::Thesis => sweep::thesis_piece(beam, medium, p),
    };
    Contribution { span: piece_span(p), value }
}

/// A swept piece as a stretch of the ray (one preimage, ends in increasing r).
pub fn piece_span(p: &Piece) -> Span {
    let forward = p.r0 <= p.r1;
    let (a, b, fold_a, fold_b) = if forward { (p.r0, p.r1, p.fold0, p.fold1) } else { (p.r1, p.r0, p.fold1, p.fold0) };
    Span { a, b, fold_a, fold_b, count: 1, s_mid: 0.5 * (p.s0 + p.s1), enter: None, leave: None }
}

/// [`trace_beam`] by events along r ([`spans`]): the thesis's side crossings, and the
/// reference for the sweep.
pub fn trace_beam_in_r(
    beam: &Beam,
    ray: &Ray,
    medium: &Medium,
    method: SideMethod,
    start_inside: Option<bool>,
    ws: &mut Workspace,
    mut sink: impl FnMut(Contribution),
) {
    ws.spans.clear();
    spans(beam, ray, method, start_inside, &mut ws.scratch, &mut ws.spans);
    for span in &ws.spans {
        let value = match medium.model {
            Model::Physical => physical_span(beam, ray, medium, span),
            Model::Thesis => thesis::thesis_span(beam, ray, medium, span),
        };
        sink(Contribution { span: *span, value });
    }
}

/// ∫ Σ_preimages f(r, preimage) dr over a stretch, for any per-preimage integrand.
///
/// The preimage count is constant on a stretch. Where it is one (most stretches), each
/// quadrature node follows that single branch by Newton's iteration from the midpoint's s
/// ([`Beam::preimage_near`]: a root in the beam is then the preimage); elsewhere, or if
/// Newton fails, every root of the cubic is found.
pub fn integrate_preimages(beam: &Beam, ray: &Ray, span: &Span, tol: f64, f: impl Fn(f64, &Preimage) -> Rgb) -> Rgb {
    let single = match span.count {
        1 => Some(span.s_mid),
        0 => {
            let mid = beam.preimages(ray.at(0.5 * (span.a + span.b)));
            let mut it = mid.iter();
            match (it.next(), it.next()) {
                (Some(p), None) => Some(p.s),
                _ => None,
            }
        }
        _ => None,
    };
    // Rounding of X(r) = C + r w, with a margin (see quadrature::integrate).
    let noise = 1e-11 * (1.0 + ray.origin.abs().max_element() + span.b.abs());
    quadrature::integrate(span, tol, noise, &|r| {
        let x = ray.at(r);
        if let Some(guess) = single
            && let Some(p) = beam.preimage_near(x, guess)
        {
            return f(r, &p);
        }
        let pre = beam.preimages(x);
        pre.iter().fold(Rgb::ZERO, |acc, p| acc + f(r, p))
    })
}

/// Where the trapezoid rule on a single-preimage chord (in r, or a swept piece in s) is within
/// this fraction of Simpson's, Simpson's rule is taken: its error is then smaller by a
/// further factor of ≈ (b−a)²f⁗/(240 f″), below 10⁻⁵ for the exponentials and the slowly
/// varying fluence of a chord across a beam (the brute-force tests bound it); in s the
/// integrand is smooth and a piece is short next to the scales on which it varies.
pub(crate) const SIMPSON_ACCEPT: f64 = 0.01;

/// The physical model's radiance from one stretch (docs/model.md §4):
/// L = ∫ σs p(d̂·(−w)) φ(X(r)) exp(−σt (r + ℓ)) dr, φ = Φ/|A_c·d̂|, ℓ = s|d|.
///
/// A chord that enters and leaves the beam through its boundary with one preimage (most
/// stretches) has its integrand at both ends from the crossings' own (λ, s) and at the
/// midpoint from the stretch test: Simpson's rule on those three values, checked against
/// the trapezoid rule, costs no root solving. Otherwise, or if the check fails, adaptive
/// Gauss–Legendre quadrature ([`integrate_preimages`]).
pub fn physical_span(beam: &Beam, ray: &Ray, medium: &Medium, span: &Span) -> Rgb {
    let w = ray.dir;
    if span.count == 1
        && let (Some(enter), Some(leave)) = (span.enter, span.leave)
    {
        let r_mid = 0.5 * (span.a + span.b);
        if let Some(mid) = beam.preimage_at(ray.at(r_mid), span.s_mid) {
            let fa = physical_integrand_at(beam, medium, w, span.a, &beam.preimage_from(enter.lambda, enter.s));
            let fb = physical_integrand_at(beam, medium, w, span.b, &beam.preimage_from(leave.lambda, leave.s));
            let fm = physical_integrand_at(beam, medium, w, r_mid, &mid);
            let len = span.b - span.a;
            let simpson = (fa + 4.0 * fm + fb) * (len / 6.0);
            let trapezoid = (fa + fb) * (0.5 * len);
            if (simpson - trapezoid).abs().cmple(SIMPSON_ACCEPT * simpson.abs()).all() && simpson.is_finite() {
                return simpson;
            }
        }
    }
    integrate_preimages(beam, ray, span, PHYSICAL_TOLERANCE, |r, p| physical_integrand_at(beam, medium, w, r, p))
}

/// The physical model's integrand at one preimage of X(r).
#[inline]
pub fn physical_integrand_at(beam: &Beam, medium: &Medium, w: glam::DVec3, r: f64, p: &Preimage) -> Rgb {
    let dl = p.d.length();
    let cos = -p.d.dot(w) / dl;
    let phi = beam.flux() * p.fluence_per_flux();
    let path = r + p.s * dl;
    medium.sigma_s * phi * hg_phase(cos, medium.phase_g) * fastexp::exp_rgb(-medium.sigma_t * path)
}
