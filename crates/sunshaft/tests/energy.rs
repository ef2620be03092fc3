//! Energy conservation (docs/model.md §4): without attenuation, the downward irradiance
//! below a wavy patch, summed over all beams (φ·(d̂·−ŷ)) and integrated over a horizontal
//! plane wide enough to hold every beam's footprint, equals ΣΦ, the flux that entered all
//! beams at the surface — at depths above, among and past the first foci.
//!
//! The plane integral is done as lines along x (each line integral by the renderer's own
//! stretch machinery: events, folds, adaptive quadrature), then a midpoint rule across z.
//! ΣΦ comes from the specular triangles alone (E·T·A_s·ω), so the two sides are computed
//! independently: the test fails if φ, the Jacobian, the fold handling or the counting of
//! preimages is wrong.

use glam::DVec3;
use rayon::prelude::*;
use sunshaft::base::{Model, Ray, Rgb};
use sunshaft::beam::intersect::{Scratch, SideMethod, spans};
use sunshaft::beam::{BeamSettings, build_beams};
use sunshaft::integrate::integrate_preimages;
use sunshaft::surface::waves::{WavesDesc, waves_mesh};

#[test]
fn downward_flux_through_any_plane_equals_the_flux_in() {
    let waves = WavesDesc { resolution: 17, size: 8.0, amplitude: 0.12, wavelength: 2.0, seed: 3 };
    let mesh = waves_mesh(&waves);
    let (e, a) = (60f64.to_radians(), 20f64.to_radians());
    let settings = BeamSettings {
        sun_direction: -DVec3::new(e.cos() * a.sin(), e.sin(), -e.cos() * a.cos()),
        irradiance: Rgb::ONE,
        ior: 1.33,
        model: Model::Physical,
        floor: None,
        s_cutoff: 200.0,
    };
    let beams = build_beams(&mesh, &settings).beams;
    let flux_in: f64 = beams.iter().map(|b| b.flux().x).sum();
    let first_fold = beams.iter().map(|b| b.s_fold()).fold(f64::INFINITY, f64::min);
    let folded_at = |s: f64| beams.iter().filter(|b| b.s_fold() < s).count();
    assert!(first_fold < 4.0, "the test surface should focus within a few metres (first fold at {first_fold})");

    for depth in [0.5, 3.0, 10.0] {
        // Lines along +x at y = −depth, across every footprint.
        let reach = 4.0 + depth + 1.0;
        let nz = 1200;
        let dz = 2.0 * reach / nz as f64;
        let total: f64 = (0..nz)
            .into_par_iter()
            .map(|k| {
                let z = -reach + (k as f64 + 0.5) * dz;
                let ray = Ray { origin: DVec3::new(-reach, -depth, z), dir: DVec3::X, r_min: 0.0, r_max: 2.0 * reach };
                let mut scratch = Scratch::default();
                let mut out = Vec::new();
                let mut line = 0.0;
                for b in &beams {
                    out.clear();
                    spans(b, &ray, SideMethod::Exact, None, &mut scratch, &mut out);
                    for sp in &out {
                        line +=
                            integrate_preimages(b, &ray, sp, 1e-4, |_, p| b.flux() * (2.0 * -p.d.y / p.jac.abs())).x;
                    }
                }
                line * dz
            })
            .sum();
        let err = total / flux_in - 1.0;
        eprintln!(
            "depth {depth}: ∫E↓ = {total:.6}, ΣΦ = {flux_in:.6} ({err:+.2e}); {} of {} beams fold above",
            folded_at(depth),
            beams.len()
        );
        assert!(err.abs() < 5e-3, "depth {depth}: {total} vs {flux_in}");
    }
    assert!(folded_at(10.0) > beams.len() / 2, "the deepest plane should be past most foci");
}
