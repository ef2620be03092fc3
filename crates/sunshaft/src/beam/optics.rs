//! Refraction and Fresnel transmission at the air–water interface, and the
//! Henyey–Greenstein phase function.

use glam::DVec3;
use std::f64::consts::PI;

/// Refracts the unit direction `omega` at a surface with unit normal `n` facing the
/// incoming light (n·ω < 0), with `eta` = n_air / n_water (docs/model.md §3; the thesis's
/// eq. 3.2 in its standard vector form):
/// t = η ω + (η c − sqrt(1 − η²(1 − c²))) n, c = −n·ω.
/// Returns `None` on total internal reflection (impossible for air → water).
pub fn refract(omega: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let c = -n.dot(omega);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    if k < 0.0 {
        return None;
    }
    Some((eta * omega + (eta * c - k.sqrt()) * n).normalize())
}

/// Unpolarised Fresnel transmittance from air into a medium of index `ior`, for the cosine
/// `cos_i` of the angle of incidence: T = 1 − (R_s + R_p)/2 with the exact Fresnel
/// equations (docs/model.md §4: Φ = E·T·…).
pub fn fresnel_transmittance(cos_i: f64, ior: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin_t2 = (1.0 - cos_i * cos_i) / (ior * ior);
    if sin_t2 >= 1.0 {
        return 0.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = ((cos_i - ior * cos_t) / (cos_i + ior * cos_t)).powi(2);
    let rp = ((ior * cos_i - cos_t) / (ior * cos_i + cos_t)).powi(2);
    1.0 - 0.5 * (rs + rp)
}

/// The normalised Henyey–Greenstein phase function (1/sr) for the cosine of the scattering
/// angle: p = (1 − g²) / (4π (1 + g² − 2g cosθ)^{3/2}); 1/4π when g = 0 (docs/model.md §4).
pub fn hg_phase(cos_theta: f64, g: f64) -> f64 {
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * PI * denom * denom.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refraction_obeys_snell() {
        let n = DVec3::Y;
        for deg in [0.0f64, 10.0, 30.0, 60.0, 85.0] {
            let th = deg.to_radians();
            let omega = DVec3::new(th.sin(), -th.cos(), 0.0);
            let t = refract(omega, n, 1.0 / 1.33).unwrap();
            assert!((t.length() - 1.0).abs() < 1e-12);
            let sin_t = t.x;
            assert!((th.sin() - 1.33 * sin_t).abs() < 1e-12, "Snell at {deg}°");
            assert!(t.y < 0.0);
        }
    }

    #[test]
    fn fresnel_known_values() {
        // Normal incidence: R = ((n−1)/(n+1))².
        let r0 = ((1.33f64 - 1.0) / 2.33).powi(2);
        assert!((fresnel_transmittance(1.0, 1.33) - (1.0 - r0)).abs() < 1e-12);
        // Grazing incidence transmits nothing; Brewster's angle has R_p = 0.
        assert!(fresnel_transmittance(0.0, 1.33) < 1e-12);
        let brewster = 1.33f64.atan();
        let ci = brewster.cos();
        let st = brewster.sin() / 1.33;
        let ct = (1.0 - st * st).sqrt();
        let rs = ((ci - 1.33 * ct) / (ci + 1.33 * ct)).powi(2);
        assert!((fresnel_transmittance(ci, 1.33) - (1.0 - 0.5 * rs)).abs() < 1e-12);
    }

    #[test]
    fn phase_is_normalised() {
        for g in [0.0, 0.5, 0.8, -0.3] {
            // ∫ p dω = 2π ∫_{-1}^{1} p(μ) dμ, by the midpoint rule.
            let n = 200_000;
            let sum: f64 =
                (0..n).map(|i| hg_phase(-1.0 + (i as f64 + 0.5) * 2.0 / n as f64, g)).sum::<f64>() * 2.0 / n as f64;
            assert!((2.0 * PI * sum - 1.0).abs() < 1e-4, "g = {g}: {}", 2.0 * PI * sum);
        }
        assert!((hg_phase(0.3, 0.0) - 1.0 / (4.0 * PI)).abs() < 1e-15);
    }
}
