//! The flat-surface closed form (docs/model.md §4).
//!
//! Derivation. Under a flat surface every beam has the same refracted direction t (unit), so
//! A_c(s) = A_s, d = t, |d| = 1 and the fluence is the same everywhere:
//! φ = Φ/|A_s·t| = E T |A_s| cosθi / (|A_s| cosθt) = E T cosθi/cosθt.
//! A point at depth z has light path ℓ = z/|t.y|. Along the view ray X(r) = C + r w from
//! depth z0 the depth is z0 + μ r with μ = −w.y, so
//! σt (r + ℓ) = σt z0/|t.y| + κ r, κ = σt (1 + μ/|t.y|), and
//! L = ∫_near^R σs p(−t·w) φ e^{−σt z0/|t.y|} e^{−κ r} dr
//!   = σs p(−t·w) E T (cosθi/cosθt) e^{−σt z0/|t.y|} (e^{−κ near} − e^{−κ R})/κ,
//! where R is where the ray leaves the water (z0/|μ| when looking up) or meets the floor.
//! As κ → 0 (looking straight at the refracted sun) the last factor is
//! e^{−κ near}(R − near) g1(κ (R − near)), g1(k) = (1 − e^{−k})/k → 1.
//! The thesis model is the same with T = 1, cosθi/cosθt → 1, p ≡ 1 and σs = σt = b.

mod common;

use common::*;
use glam::DVec3;
use sunshaft::beam::optics::{fresnel_transmittance, hg_phase, refract};
use sunshaft::integrate::thesis::g1;
use sunshaft::render::Tracer;
use sunshaft::scene::{Model, Rgb};

const FLOOR: f64 = 30.0;

fn closed_form(scene: &sunshaft::scene::Scene, w: DVec3) -> Rgb {
    let d = &scene.desc;
    let omega = d.sun.direction;
    let t = refract(omega, DVec3::Y, 1.0 / d.water.ior).unwrap();
    let z0 = -d.camera.position.y;
    let mu = -w.y;
    let near = d.camera.near;
    let r_end = if mu < 0.0 {
        z0 / -mu
    } else if mu > 0.0 {
        (FLOOR - z0) / mu
    } else {
        f64::INFINITY
    };
    let ty = -t.y;
    let m = &scene.medium;
    let (phi, p) = match m.model {
        Model::Physical => {
            let cos_i = -omega.y;
            (fresnel_transmittance(cos_i, d.water.ior) * cos_i / ty, hg_phase(-t.dot(w), m.phase_g))
        }
        Model::Thesis => (1.0, 1.0),
    };
    let ch = |st: f64, ss: f64, e: f64| {
        let kappa = st * (1.0 + mu / ty);
        let tail = if r_end.is_infinite() {
            (-kappa * near).exp() / kappa
        } else {
            (-kappa * near).exp() * (r_end - near) * g1(kappa * (r_end - near))
        };
        ss * p * e * phi * (-st * z0 / ty).exp() * tail
    };
    let (st, ss, e) = (m.sigma_t, m.sigma_s, m.irradiance);
    Rgb::new(ch(st.x, ss.x, e.x), ch(st.y, ss.y, e.y), ch(st.z, ss.z, e.z))
}

/// The flat-surface scene of the tests below: `model`, intersection `method`, the sun at
/// (elevation, azimuth) in degrees, `camera.near` = `near`, a floor at [`FLOOR`].
fn flat_case(
    mesh: &sunshaft::surface::Mesh,
    model: &str,
    method: &str,
    (elev, azim): (f64, f64),
    near: f64,
) -> sunshaft::scene::Scene {
    let d = desc(&[
        &format!("water.model={model}"),
        &format!("render.intersection={method}"),
        &format!("sun.elevation_deg={elev}"),
        &format!("sun.azimuth_deg={azim}"),
        &format!("camera.near={near}"),
        &format!("water.floor_depth={FLOOR}"),
        "camera.position=[3.0, -7.0, -2.0]",
        // Looking down, so that the camera's view includes descending rays and the beams are
        // not cut at its depth (`Scene::view_floor`): the directions below go everywhere.
        "camera.look_at=[3.0, -9.0, -2.5]",
        "water.sigma_a=[0.3, 0.08, 0.04]",
        "water.sigma_s=[0.05, 0.06, 0.07]",
        "water.phase_g=0.6",
        "water.attenuation=[0.0758, 0.02197, 0.0025]",
    ]);
    scene(d, mesh)
}

#[test]
fn flat_surface_matches_the_closed_form() {
    let mesh = flat_mesh(400.0, 6);
    let mut worst: f64 = 0.0;
    for model in ["physical", "thesis"] {
        for method in ["exact", "secant"] {
            for (elev, azim) in [(60.0, 0.0), (35.0, 40.0), (85.0, -120.0)] {
                for near in [0.0, 1.5] {
                    let sc = flat_case(&mesh, model, method, (elev, azim), near);
                    let t = refract(sc.desc.sun.direction, DVec3::Y, 1.0 / 1.33).unwrap();
                    let mut dirs = vec![
                        -t,                                            // straight at the refracted sun: κ = 0
                        (-t + DVec3::new(0.01, 0.0, 0.0)).normalize(), // nearly
                        DVec3::new(0.3, 0.5, -1.0).normalize(),
                        DVec3::new(-0.7, 0.1, 0.2).normalize(),
                        DVec3::new(0.2, -0.6, 0.4).normalize(), // down to the floor
                        DVec3::new(0.0, -1.0, 0.0),
                        t,
                    ];
                    if model == "physical" {
                        dirs.push(DVec3::new(1.0, 0.0, 0.3).normalize()); // horizontal: R = ∞
                    }
                    let mut tracer = Tracer::default();
                    for w in dirs {
                        let got = tracer.radiance(&sc, &sc.ray(w));
                        let want = closed_form(&sc, w);
                        let e = rel(got, want);
                        worst = worst.max(e);
                        assert!(
                            e < 1e-4,
                            "{model}/{method} sun ({elev}, {azim}) near {near} w {w}: {got} vs {want} ({e:.2e})"
                        );
                    }
                }
            }
        }
    }
    eprintln!("worst relative error {worst:.2e}");
}

/// The same closed form through the packet kernel at every width this CPU has (the rays of
/// each case in one packet), the f32 lanes (`avx2f32`) included: 10⁻⁴ on every path. Rays
/// parallel to a beam's side (here w = ±t and straight down, with the sun at azimuth 0)
/// make an edge function constant, b = c = 0: the kernel took its sign from the sign of
/// b's zero and lost the light (relative error 1) until it read it off a.
#[test]
fn flat_surface_matches_the_closed_form_on_every_ray_path() {
    use sunshaft::simd::Path;
    let mesh = flat_mesh(400.0, 6);
    if !Path::available().iter().any(|p| p.coarse()) {
        common::skipped("no AVX2 on this CPU: the f32 lanes are not checked against the closed form");
    }
    for path in Path::available() {
        let mut worst: f64 = 0.0;
        for model in ["physical", "thesis"] {
            for (elev, azim) in [(60.0, 0.0), (35.0, 40.0), (85.0, -120.0)] {
                for near in [0.0, 1.5] {
                    let sc = flat_case(&mesh, model, "exact", (elev, azim), near);
                    assert!(sunshaft::render::ray_path(&sc).is_some(), "the kernel applies");
                    let t = refract(sc.desc.sun.direction, DVec3::Y, 1.0 / 1.33).unwrap();
                    let dirs = [
                        -t,
                        (-t + DVec3::new(0.01, 0.0, 0.0)).normalize(),
                        DVec3::new(0.3, 0.5, -1.0).normalize(),
                        DVec3::new(-0.7, 0.1, 0.2).normalize(),
                        DVec3::new(0.2, -0.6, 0.4).normalize(),
                        DVec3::new(0.0, -1.0, 0.0),
                        t,
                        DVec3::new(0.25, 0.45, -1.0).normalize(),
                    ];
                    let mut tracer = Tracer::default();
                    for chunk in dirs.chunks(path.lanes()) {
                        let rays: Vec<_> = chunk.iter().map(|&w| sc.ray(w)).collect();
                        let (got, _) = tracer.trace_packet_sums(&sc, &rays, path);
                        for (k, &w) in chunk.iter().enumerate() {
                            let e = rel(got[k], closed_form(&sc, w));
                            worst = worst.max(e);
                            assert!(
                                e < 1e-4,
                                "{} {model} sun ({elev}, {azim}) near {near} w {w}: {e:.2e}",
                                path.name()
                            );
                        }
                    }
                }
            }
        }
        eprintln!("{}: worst relative error {worst:.2e}", path.name());
    }
}
