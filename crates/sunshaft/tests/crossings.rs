//! One beam, every crossing case: the renderer's value (the sweep in depth, and the events
//! along r of the secant path) against two brute-force integrals along the same ray:
//! (a) fine midpoint steps in r, summing over every root of the beam cubic at each step;
//! (b) fine midpoint steps in s along the ray's preimage curve, where for each s the ray
//!     meets the caustic triangle's plane at one point (a 3×3 solve, no cubic at all), and
//!     φ dr = Φ |d| / |w·A_c(s)| ds (the fluence's 1/|A_c·d̂| cancels against dr/ds =
//!     (A_c·d)/(A_c·w)), so folds are no singularity there.

mod common;

use glam::{DMat3, DVec3};
use sunshaft::base::{Model, Ray, Rgb};
use sunshaft::beam::intersect::SideMethod;
use sunshaft::beam::optics::hg_phase;
use sunshaft::beam::{Beam, BeamSettings, build::make_beam};
use sunshaft::integrate::{Hint, Medium, Workspace, exp_rgb_libm, physical_integrand_at, trace_beam, trace_beam_in_r};

fn medium() -> Medium {
    Medium {
        model: Model::Physical,
        sigma_s: Rgb::new(0.05, 0.06, 0.07),
        sigma_t: Rgb::new(0.35, 0.12, 0.08),
        phase_g: 0.5,
        irradiance: Rgb::ONE,
    }
}

/// A 1 m beam whose directions converge astigmatically by `spread` per metre.
fn beam(spread: f64) -> Beam {
    let p = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.05, 0.0), DVec3::new(0.2, -0.03, -1.0)];
    let centre = (p[0] + p[1] + p[2]) / 3.0;
    let axis = DVec3::new(0.15, -1.0, 0.05).normalize();
    let t = p.map(|pi| {
        let q = pi - centre;
        (axis - spread * DVec3::new(q.x, 0.0, 0.5 * q.z + 0.3 * q.x)).normalize()
    });
    let settings = BeamSettings {
        sun_direction: axis,
        irradiance: Rgb::ONE,
        ior: 1.33,
        model: Model::Physical,
        floor: None,
        s_cutoff: 25.0,
    };
    make_beam(p, t, Rgb::new(0.4, 0.45, 0.5), &settings)
}

/// The renderer's value: the sweep in depth (the default), and the events along r (the
/// secant method's path and the sweep's fallback, here with exact side crossings).
fn renderer(b: &Beam, ray: &Ray) -> (Rgb, usize, Rgb) {
    let mut sum = Rgb::ZERO;
    let mut n = 0;
    trace_beam(b, ray, &medium(), SideMethod::Exact, &Hint::default(), &mut Workspace::default(), |c| {
        sum += c.value;
        n += 1;
    });
    let mut in_r = Rgb::ZERO;
    trace_beam_in_r(b, ray, &medium(), SideMethod::Exact, None, &mut Workspace::default(), |c| in_r += c.value);
    (sum, n, in_r)
}

fn brute_r(b: &Beam, ray: &Ray) -> Rgb {
    // Coarse steps find the runs of r inside the beam; each run (padded by a coarse step)
    // is integrated with fine midpoint steps, summing over every root of the beam cubic.
    let m = medium();
    let coarse = 20_000;
    let hc = (ray.r_max - ray.r_min) / coarse as f64;
    let inside = |k: usize| b.preimages(ray.at(ray.r_min + (k as f64 + 0.5) * hc)).iter().next().is_some();
    let mut sum = Rgb::ZERO;
    let mut k = 0;
    while k < coarse {
        if !inside(k) {
            k += 1;
            continue;
        }
        let k0 = k;
        while k < coarse && inside(k) {
            k += 1;
        }
        let r0 = ray.r_min + (k0 as f64 - 1.0).max(0.0) * hc;
        let r1 = (ray.r_min + (k + 1) as f64 * hc).min(ray.r_max);
        let fine = 400_000;
        let h = (r1 - r0) / fine as f64;
        for i in 0..fine {
            let r = r0 + (i as f64 + 0.5) * h;
            for p in b.preimages(ray.at(r)).iter() {
                sum += physical_integrand_at(b, &m, ray.dir, r, p) * h;
            }
        }
        k += 1;
    }
    sum
}

fn brute_s(b: &Beam, ray: &Ray) -> Rgb {
    // Coarse steps find where the preimage curve is inside the beam; each such run of s is
    // then integrated with fine midpoint steps (the curve may span a tiny range of s when
    // the ray is nearly parallel to the caustic triangles).
    let coarse = 20_000;
    let hc = b.s_max() / coarse as f64;
    let inside = |k: usize| sample_s(b, ray, (k as f64 + 0.5) * hc) != Rgb::ZERO;
    let mut sum = Rgb::ZERO;
    let mut k = 0;
    while k < coarse {
        if !inside(k) {
            k += 1;
            continue;
        }
        let k0 = k;
        while k < coarse && inside(k) {
            k += 1;
        }
        let (s0, s1) = ((k0 as f64 - 1.0).max(0.0) * hc, ((k + 1) as f64 * hc).min(b.s_max()));
        let fine = 200_000;
        let h = (s1 - s0) / fine as f64;
        sum += (0..fine).map(|i| sample_s(b, ray, s0 + (i as f64 + 0.5) * h)).sum::<Rgb>() * h;
        k += 1;
    }
    sum
}

/// The integrand in s: where the ray meets the caustic plane at s, if inside the beam.
fn sample_s(b: &Beam, ray: &Ray, s: f64) -> Rgb {
    let m = medium();
    let w = ray.dir;
    let (p, t) = (b.p(), b.t());
    let e1 = (p[1] - p[0]) + s * (t[1] - t[0]);
    let e2 = (p[2] - p[0]) + s * (t[2] - t[0]);
    // P0 + s t0 + λ1 e1 + λ2 e2 = C + r w.
    let mat = DMat3::from_cols(e1, e2, -w);
    if mat.determinant().abs() < 1e-14 {
        return Rgb::ZERO;
    }
    let sol = mat.inverse() * (ray.origin - b.p()[0] - s * b.t()[0]);
    let (l1, l2, r) = (sol.x, sol.y, sol.z);
    if l1 < 0.0 || l2 < 0.0 || l1 + l2 > 1.0 || r < ray.r_min || r > ray.r_max {
        return Rgb::ZERO;
    }
    let d = (1.0 - l1 - l2) * b.t()[0] + l1 * b.t()[1] + l2 * b.t()[2];
    let dl = d.length();
    let ac_w = 0.5 * e1.cross(e2).dot(w);
    let cos = -d.dot(w) / dl;
    m.sigma_s * b.flux() * (dl / ac_w.abs()) * hg_phase(cos, m.phase_g) * exp_rgb_libm(-m.sigma_t * (r + s * dl))
}

fn ray(origin: DVec3, toward: DVec3, r_max: f64) -> Ray {
    Ray { origin, dir: (toward - origin).normalize(), r_min: 0.0, r_max }
}

/// Checks one case; returns the number of crossed stretches.
/// `tol` bounds the difference to the s-integral; the r-steps converge only as √h where a
/// stretch ends on a fold (the 1/√ peak), so they get `tol_r`.
fn check(name: &str, b: &Beam, ray: Ray, tol: f64, tol_r: f64) -> usize {
    let (got, n, in_r) = renderer(b, &ray);
    let by_s = brute_s(b, &ray);
    let by_r = brute_r(b, &ray);
    let scale = by_s.max_element().max(1e-12);
    let e_s = ((got - by_s).abs() / scale).max_element();
    let e_r = ((got - by_r).abs() / scale).max_element();
    let e_in_r = ((in_r - by_s).abs() / scale).max_element();
    eprintln!(
        "{name}: {n} stretches, renderer {got:.6}, by s {by_s:.6}  ({e_s:.1e}), by r {by_r:.6} ({e_r:.1e}); \
         events in r {in_r:.6} ({e_in_r:.1e})"
    );
    assert!(got.is_finite() && got.min_element() >= 0.0, "{name}: {got}");
    assert!(e_s < tol, "{name}: renderer {got} vs s-integral {by_s} ({e_s:.2e})");
    assert!(e_r < tol_r, "{name}: renderer {got} vs r-steps {by_r} ({e_r:.2e})");
    assert!(e_in_r < tol, "{name}: events in r {in_r} vs s-integral {by_s} ({e_in_r:.2e})");
    n
}

#[test]
fn every_crossing_case_matches_brute_force() {
    let straight = beam(0.0);
    let mid = |b: &Beam, l: [f64; 3], s: f64| b.point(l, s);
    let c3 = [1.0 / 3.0; 3];

    // Two sides: a horizontal chord at s = 4.
    let x = mid(&straight, c3, 4.0);
    assert_eq!(check("two sides", &straight, ray(x + DVec3::new(-3.0, 0.0, 0.4), x, 10.0), 1e-4, 1e-4), 1);
    // Side then top: from below and beside, rising out through the specular triangle.
    let top = mid(&straight, [0.3, 0.4, 0.3], 0.0);
    assert_eq!(check("side and top", &straight, ray(top + DVec3::new(-2.5, -3.0, 0.3), top, 4.5), 1e-4, 1e-4), 1);
    // Camera inside, leaving through a side.
    let inside = mid(&straight, c3, 3.0);
    assert_eq!(
        check("inside then side", &straight, ray(inside, inside + DVec3::new(1.0, 0.1, 0.2), 5.0), 1e-4, 1e-4),
        1
    );
    // Camera inside, leaving through the top.
    let up = mid(&straight, [0.5, 0.3, 0.2], 0.0);
    assert_eq!(check("inside then top", &straight, ray(inside, up, 5.0), 1e-4, 1e-4), 1);
    // Grazing an edge: through a point 1e-7 inside the edge line P0 + s t0.
    let edge = straight.point([1.0 - 2e-7, 1e-7, 1e-7], 5.0);
    check("grazing an edge", &straight, ray(edge + DVec3::new(-1.0, 0.3, 1.0), edge, 3.0), 1e-4, 1e-4);
    // Parallel to a side: the side between P0 and P1 of a straight beam is the plane
    // spanned by P1 − P0 and t0; the ray runs in a parallel plane inside the beam.
    let dir = (straight.p()[1] - straight.p()[0] + 0.7 * straight.t()[0]).normalize();
    let o = mid(&straight, [0.45, 0.45, 0.1], 2.0) - 3.0 * dir;
    check("parallel to a side", &straight, Ray { origin: o, dir, r_min: 0.0, r_max: 8.0 }, 1e-4, 1e-4);

    // A focusing beam: along its axis, from inside near the top down through the focus.
    let focusing = beam(0.25);
    assert!(focusing.s_fold() < focusing.s_max());
    let a = mid(&focusing, c3, 0.5);
    let far = mid(&focusing, [0.36, 0.32, 0.32], 12.0);
    check("along a focusing beam", &focusing, ray(a, far, 20.0), 1e-4, 3e-3);
    // Looking up the beam toward the sun, from below the focus.
    check("up a focusing beam", &focusing, ray(far, a, 12.0), 1e-4, 3e-3);
    // Folded: chords through points that lie in the beam twice, found by scanning
    // horizontal lines through the focal region and counting preimages.
    let mut targets = Vec::new();
    let centre = mid(&focusing, c3, 0.0);
    let axis = mid(&focusing, c3, 1.0) - centre;
    'search: for k in 0..60 {
        let s = focusing.s_fold() * (0.9 + 0.05 * k as f64);
        for m in 0..31 {
            let at = centre + s * axis + DVec3::new(-1.5, 0.0, 0.02 * (m as f64 - 15.0));
            for i in 0..3000 {
                let x = at + DVec3::new(3.0 * i as f64 / 3000.0, 0.0, 0.0);
                if focusing.preimages(x).iter().count() >= 2 {
                    targets.push((s, x));
                    if targets.len() == 4 {
                        break 'search;
                    }
                    break; // the next line
                }
            }
        }
    }
    let mut folded = 0;
    for (k, &(s, at)) in targets.iter().enumerate() {
        let side = [DVec3::new(-2.0, 0.2, 0.7), DVec3::new(0.5, -0.4, -2.0), DVec3::new(1.5, 1.0, 1.0)][k % 3];
        let r = ray(at + side, at, 5.0);
        assert!(r.at(side.length()).distance(at) < 1e-9);
        folded += 1;
        check(&format!("folded chord at s = {s:.2}"), &focusing, r, 1e-4, 3e-3);
    }
    assert!(folded >= 2, "only {folded} chords met a doubly covered region");
}
