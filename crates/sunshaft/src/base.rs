//! The bottom layer: the types every stage speaks — a colour ([`Rgb`]), a view ray
//! ([`Ray`]), an interval of it inside a beam ([`Span`]) and the choices a scene makes of
//! the stages ([`Model`], [`Intersection`], [`AccelKind`]).
//!
//! It imports nothing of the crate, so that the lower stages (`surface`, `beam`, `accel`,
//! `integrate`, `simd`) take these from here and none of them imports `scene`, which
//! re-exports them for its public API.

use glam::DVec3;

/// A linear RGB triple (one value per channel), e.g. an irradiance or a coefficient in 1/m.
pub type Rgb = DVec3;

/// A view ray X(r) = origin + r·dir, |dir| = 1, restricted to r ∈ [r_min, r_max].
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    /// Where the ray starts (r = 0).
    pub origin: DVec3,
    /// Its unit direction.
    pub dir: DVec3,
    /// The nearest distance counted.
    pub r_min: f64,
    /// The farthest distance counted.
    pub r_max: f64,
}

impl Ray {
    /// The point at distance r.
    #[inline]
    pub fn at(&self, r: f64) -> DVec3 {
        self.origin + r * self.dir
    }
}

/// A stretch [a, b] of a ray inside a beam, with the preimage count constant on it (what
/// `beam::intersect` finds and `integrate` integrates). `fold_a`/`fold_b` mark an end on
/// the fold surface, where the fluence has a 1/√ peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Where the stretch starts along the ray (r).
    pub a: f64,
    /// Where it ends (r ≥ a).
    pub b: f64,
    /// Whether `a` lies on the fold surface.
    pub fold_a: bool,
    /// Whether `b` lies on the fold surface.
    pub fold_b: bool,
    /// The preimage count at the midpoint, and the s of the first preimage there, if they
    /// were computed (0 = not known).
    pub count: usize,
    /// The s of the first preimage at the midpoint (with `count`).
    pub s_mid: f64,
    /// Where the stretch's single preimage enters and leaves the beam, when both ends are
    /// boundary crossings (side, top or bottom) into or out of a stretch with no preimage:
    /// then the crossing's own (λ, s) is that preimage, and no root needs solving there.
    pub enter: Option<EndPoint>,
    /// Where it leaves (as `enter`).
    pub leave: Option<EndPoint>,
}

/// A point's beam coordinates (λ, s), known from where the ray crosses the beam boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndPoint {
    /// Barycentric coordinates in the beam's cross-section.
    pub lambda: [f64; 3],
    /// Depth parameter along the beam.
    pub s: f64,
}

/// Which radiometric model integrates a crossed beam interval (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Fresnel, Henyey–Greenstein phase, σa/σs, the exact fluence integrated to 0.5%.
    Physical,
    /// The thesis's eq. 3.6, literally.
    Thesis,
}

/// Ray/beam side intersection method (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Intersection {
    /// Exact roots of quadratics: each beam swept in depth (`beam::sweep`), the side
    /// crossings as the roots of the edge functions u_k(s); eq. 4.4's f(t) where the sweep is
    /// ill-conditioned.
    Exact,
    /// The thesis's secant iteration on eq. 4.4, with `max_iterations`.
    Secant,
}

/// How each ray finds the beams it may cross (the scene's choice; `accel::Accel` is the
/// finder built from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelKind {
    /// A bounding volume hierarchy over the beams.
    Bvh,
    /// Brute force over every beam (the thesis's method; the reference).
    None,
}
