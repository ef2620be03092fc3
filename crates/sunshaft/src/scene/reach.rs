//! Where the light is, and why an image came out black: the surface's and the beams' extent,
//! a check before rendering that no light can reach the camera at all, and a diagnosis of an
//! image that rendered black or nearly so.
//!
//! Light reaches the camera only along view rays, which end [`Scene::r_cutoff`] from it (the
//! attenuation cut-off, [`TAU_CUTOFF`]), from inside beams, which end where their own
//! cut-off or the view floor ends them. A scene in the wrong units — a mesh exported in
//! centimetres, with the coefficients per metre — puts the camera hundreds of "metres" under
//! a surface whose light dies out in tens: the image is exactly black, and the user is told
//! why.

use super::{Model, Scene, TAU_CUTOFF};
use crate::beam::Beam;
use crate::output::Image;
use glam::DVec3;

/// Wave heights above this span (m) are no real sea's: the mesh is probably not in metres.
const UNLIKELY_HEIGHT_SPAN: f64 = 30.0;

/// An image whose brightest pixel is below this fraction of the light level of lit water
/// ([`light_level`]) is reported as nearly black. A rendered scene is 10⁻³–1 of that level
/// (10⁻³ looking straight down, against the forward-peaked phase function).
const NEARLY_BLACK: f64 = 1e-4;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// The lowest corner: the least x, y and z.
    pub min: DVec3,
    /// The highest corner: the greatest x, y and z.
    pub max: DVec3,
}

impl Bounds {
    /// The smallest box holding `points`; `None` if there are none.
    pub fn of(points: impl IntoIterator<Item = DVec3>) -> Option<Bounds> {
        points.into_iter().fold(None, |b: Option<Bounds>, p| {
            Some(b.map_or(Bounds { min: p, max: p }, |b| Bounds { min: b.min.min(p), max: b.max.max(p) }))
        })
    }

    /// The box holding every beam: each lies in the hull of its top (the specular triangle)
    /// and its bottom cap (P_i + s_max t_i), since x(λ, s) is linear in s.
    pub fn of_beams(beams: &[Beam]) -> Option<Bounds> {
        Bounds::of(beams.iter().flat_map(|b| (0..3).flat_map(move |i| [b.p()[i], b.p()[i] + b.s_max() * b.t()[i]])))
    }

    /// The distance from `p` to the box (0 inside it).
    pub fn distance(&self, p: DVec3) -> f64 {
        (self.min - p).max(p - self.max).max(DVec3::ZERO).length()
    }

    /// Whether the ray `origin + r dir`, r ∈ [r_min, r_max], meets the box (slab test).
    pub fn hit(&self, origin: DVec3, dir: DVec3, r_min: f64, r_max: f64) -> bool {
        self.span(origin, dir, r_min, r_max).is_some()
    }

    /// The part [a, b] of r ∈ [r_min, r_max] where the ray `origin + r dir` is in the box
    /// (slab test); `None` if it misses it.
    pub fn span(&self, origin: DVec3, dir: DVec3, r_min: f64, r_max: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (r_min, r_max);
        for a in 0..3 {
            let (o, d) = (origin[a], dir[a]);
            if d == 0.0 {
                if o < self.min[a] || o > self.max[a] {
                    return None;
                }
                continue;
            }
            let (t0, t1) = ((self.min[a] - o) / d, (self.max[a] - o) / d);
            lo = lo.max(t0.min(t1));
            hi = hi.min(t0.max(t1));
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// The surface's extent for the render summary: `x −32.0…32.0 m, z −32.0…32.0 m, heights
/// −1.21…1.35 m`.
pub fn describe_surface(b: &Bounds) -> String {
    format!(
        "x {:.2}…{:.2} m, z {:.2}…{:.2} m, heights {:.2}…{:.2} m",
        b.min.x, b.max.x, b.min.z, b.max.z, b.min.y, b.max.y
    )
}

/// The clearest channel: its index and σt (1/m).
fn clearest(scene: &Scene) -> (usize, f64) {
    let s = scene.medium.sigma_t.to_array();
    (0..3).map(|c| (c, s[c])).fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
}

/// A hint when the surface is not plausibly in metres: "the surface's heights span 116 m,
/// ...", starting with a capital where it starts a sentence.
fn units_hint(surface: &Bounds, capital: bool) -> Option<String> {
    let span = surface.max.y - surface.min.y;
    (span > UNLIKELY_HEIGHT_SPAN).then(|| {
        format!(
            "{}he surface's heights span {span:.0} m, more than any sea's: is it in centimetres? Lengths \
             are metres and coefficients 1/m: scale the mesh (and the camera) to metres",
            if capital { 'T' } else { 't' }
        )
    })
}

/// Why no light can reach the camera at all, if that is so before rendering: the nearest
/// beam lies farther from the camera than any view ray reaches. The image is then exactly
/// black.
pub fn unreachable(scene: &Scene) -> Option<String> {
    let (surface, beams) = (scene.surface_bounds?, scene.beam_bounds?);
    let camera = scene.camera.position;
    let gap = beams.distance(camera);
    if gap <= scene.r_cutoff {
        return None;
    }
    let (channel, sigma) = clearest(scene);
    let name = ["red", "green", "blue"][channel];
    Some(format!(
        "no light can reach the camera: the image will be black. The beams end at most {:.1} m below \
         the surface's lowest point (optical depth {TAU_CUTOFF} in the clearest channel, {name}, σt = \
         {sigma} 1/m) and view rays end {:.1} m from the camera, but the camera is {:.1} m below the \
         surface's lowest point and {gap:.1} m from the nearest beam{}",
        surface.min.y - beams.min.y,
        scene.r_cutoff,
        surface.min.y - camera.y,
        units_hint(&surface, true).map(|h| format!(". {h}")).unwrap_or_default(),
    ))
}

/// The light level of lit water per channel, E σs/σt (the physical model; the thesis model
/// has σs = σt): the radiance a ray would see through a uniformly lit medium with a
/// phase function of 1, the scale a rendered image's pixels are measured against.
pub fn light_level(scene: &Scene) -> [f64; 3] {
    let m = &scene.medium;
    let ratio = match m.model {
        Model::Physical => (m.sigma_s / m.sigma_t).to_array(),
        Model::Thesis => [1.0; 3],
    };
    std::array::from_fn(|c| if m.sigma_t[c] > 0.0 { m.irradiance[c] * ratio[c] } else { 0.0 })
}

/// If `image` of `scene` is black or nearly so (its brightest pixel below 10⁻⁴ of the
/// [`light_level`]), a warning that says so and gives the likely causes; `None` for an
/// image with light in it, and where [`unreachable()`] already said why before rendering (it
/// is among the scene's warnings).
pub fn dark_image(scene: &Scene, image: &Image) -> Option<String> {
    if unreachable(scene).is_some() {
        return None;
    }
    let level = light_level(scene);
    if level.iter().all(|&l| l <= 0.0) {
        return Some(
            "the image is black: there is no light to scatter (sun.irradiance, or the scattering \
             coefficient, water.sigma_s or in the thesis model water.attenuation, is 0 in every channel)"
                .to_string(),
        );
    }
    let peak = image
        .pixels
        .iter()
        .flat_map(|p| (0..3).filter(|&c| level[c] > 0.0).map(move |c| f64::from(p[c]) / level[c]))
        .fold(0.0, f64::max);
    if peak >= NEARLY_BLACK {
        return None;
    }
    let what = if peak == 0.0 {
        "black".to_string()
    } else {
        format!("nearly black (brightest pixel {peak:.1e} of E·σs/σt)")
    };
    let mut causes = Vec::new();
    if let (Some(surface), Some(beams)) = (scene.surface_bounds, scene.beam_bounds) {
        let camera = scene.camera.position;
        let (_, sigma) = clearest(scene);
        // Light enters at the surface and ends at the camera: whatever the way, it runs at
        // least the camera's depth below the surface's lowest point through the water.
        let depth = surface.min.y - camera.y;
        if sigma * depth > 3.0 {
            causes.push(format!(
                "every path of light to the camera runs at least {depth:.1} m through the water, the camera's \
                 depth below the surface's lowest point (optical depth {:.1} in the clearest channel: the \
                 light is dimmed {:.0e}-fold)",
                sigma * depth,
                (sigma * depth).exp()
            ));
        }
        let gap = beams.distance(camera);
        if gap > 0.0 {
            causes.push(format!("the nearest beam is {gap:.1} m from the camera"));
        }
        if !sees_beams(scene, &beams) {
            causes.push(format!(
                "no pixel's ray points at the lit water (the beams fill x {:.1}…{:.1}, y {:.1}…{:.1}, z \
                 {:.1}…{:.1} m): turn the camera toward it",
                beams.min.x, beams.max.x, beams.min.y, beams.max.y, beams.min.z, beams.max.z
            ));
        }
        causes.extend(units_hint(&surface, false));
    }
    if causes.is_empty() {
        causes.push("check where the camera looks, the sun's direction and the water's coefficients".to_string());
    }
    Some(format!("the image is {what}: {}", causes.join("; ")))
}

/// Whether some pixel's central view ray meets the beams' box within its reach.
fn sees_beams(scene: &Scene, beams: &Bounds) -> bool {
    let c = &scene.camera;
    (0..c.height).any(|j| {
        (0..c.width).any(|i| {
            let ray = scene.ray(c.direction(i, j, 0.5, 0.5));
            beams.hit(ray.origin, ray.dir, ray.r_min, ray.r_max)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_distance_and_hits() {
        let b = Bounds::of([DVec3::new(-1.0, -2.0, -1.0), DVec3::new(1.0, 0.0, 1.0)]).unwrap();
        assert_eq!(b.distance(DVec3::new(0.0, -1.0, 0.0)), 0.0);
        assert!((b.distance(DVec3::new(0.0, -5.0, 0.0)) - 3.0).abs() < 1e-12);
        assert!((b.distance(DVec3::new(4.0, -6.0, 0.0)) - 5.0).abs() < 1e-12);
        let o = DVec3::new(0.0, -5.0, 0.0);
        assert!(b.hit(o, DVec3::Y, 0.0, 10.0));
        assert!(!b.hit(o, DVec3::Y, 0.0, 2.9), "the box starts 3 m up");
        assert!(!b.hit(o, -DVec3::Y, 0.0, 10.0));
        assert!(!b.hit(o, DVec3::X, 0.0, 10.0));
        assert!(Bounds::of([]).is_none());
        // The span: from 3 m (the box's bottom) to 5 m (its top), clipped to the range.
        assert_eq!(b.span(o, DVec3::Y, 0.0, 10.0), Some((3.0, 5.0)));
        assert_eq!(b.span(o, DVec3::Y, 3.5, 4.0), Some((3.5, 4.0)));
        assert_eq!(b.span(o, DVec3::Y, 0.0, 2.9), None);
        // Slanted, from inside: out through the side x = 1 at r = √2.
        let (_, out) = b.span(DVec3::new(0.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0).normalize(), 0.0, 10.0).unwrap();
        assert!((out - 2f64.sqrt()).abs() < 1e-12, "{out}");
    }
}
