//! Tests of the spectra, the amplitudes and the evaluated fields (the mesh and OBJ tests are
//! in `mesh_tests.rs`).

use super::spectrum::{negated, signed};
use super::*;
use glam::DVec3;
use rustfft::num_complex::Complex64;
use std::f64::consts::{PI, TAU};

/// A valid description: N×N over `size` metres, Phillips at 5 m/s along +x.
pub(super) fn desc(resolution: usize, size: f64) -> OceanDesc {
    OceanDesc { resolution, size, wind_speed: 5.0, ..OceanDesc::default() }
}

/// The largest |a − b| over two equal-length slices.
pub(super) fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The wave vector of FFT index (qx, qz).
fn wave_vector(qx: usize, qz: usize, n: usize, size: f64) -> (f64, f64) {
    (TAU / size * signed(qx, n) as f64, TAU / size * signed(qz, n) as f64)
}

/// Σ_k P(k) Δk² over the patch's lattice of wave vectors.
fn discrete_variance(d: &OceanDesc) -> f64 {
    let (n, dk) = (d.resolution, TAU / d.size);
    let mut sum = 0.0;
    for qz in 0..n {
        for qx in 0..n {
            let (kx, kz) = wave_vector(qx, qz, n, d.size);
            sum += spectral_density(d, kx, kz) * dk * dk;
        }
    }
    sum
}

/// The spatial variance of a field's height.
fn spatial_variance(h: &[f64]) -> f64 {
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    h.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / h.len() as f64
}

/// The expected spatial variance of the height is Σ_k P(k) Δk², averaged over seeds.
///
/// Derivation: by Parseval on the grid, the spatial mean of h² is Σ_k |h̃(k, t)|², and the mean
/// of h is h̃(0) = 0 (P(0) = 0), so the variance is Σ_k |h̃(k, t)|². With a = h̃0(k),
/// b = h̃0(−k) and e = e^{−iωt} (ω(k) = ω(−k)), h̃(k, t) = a e + conj(b) conj(e), so
/// |h̃(k, t)|² = |a|² + |b|² + 2 Re(a b e²). For k ≠ −k, a and b are independent zero-mean
/// complex Gaussians, E[a b] = 0 and E|h̃(k, t)|² = E|a|² + E|b|²; for the four self-conjugate
/// k (0 and the Nyquist corners), a = b and E[a²] = 0 since Re and Im of ξ have equal variance,
/// which gives the same. With E|h̃0(k)|² = P(k) Δk²/2, the sum over k counts every P twice:
/// E[variance] = Σ_k (P(k) + P(−k)) Δk²/2 = Σ_k P(k) Δk², at any t.
///
/// Each seed's variance scatters by a few percent; the mean over 64 seeds is checked against
/// the expectation to within 4 standard errors and 5 %.
#[test]
fn height_variance_matches_the_spectrum() {
    let mut jonswap = desc(64, 200.0);
    jonswap.spectrum = Spectrum::Jonswap;
    jonswap.fetch_km = 20.0;
    for (base, time) in [(desc(64, 60.0), 0.0), (jonswap, 3.7)] {
        let expected = discrete_variance(&base);
        let samples: Vec<f64> = (0..64u64)
            .map(|seed| {
                let d = OceanDesc { seed, ..base.clone() };
                spatial_variance(&evaluate(&OceanSpectrum::new(&d), &d, time).height)
            })
            .collect();
        let mean = samples.iter().sum::<f64>() / 64.0;
        let sd = (samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 63.0).sqrt();
        let se = sd / 8.0;
        let rel = mean / expected - 1.0;
        assert!(
            (mean - expected).abs() < 4.0 * se && rel.abs() < 0.05,
            "{:?}: mean {mean:e}, expected {expected:e} ({:+.2} %, se {:.2} %)",
            base.spectrum,
            100.0 * rel,
            100.0 * se / expected
        );
        // The sampling error is small enough for the test to notice a factor 2 or √2.
        assert!(se / expected < 0.03, "{}", se / expected);
    }
}

/// With A = α/(2π) the Phillips variance is α L_w²/4 (Hs ≈ 0.18 U²/g) on a patch that resolves
/// the whole spectrum; the JONSWAP conversion to wave vectors keeps ∫ S dω, deep or shallow.
#[test]
fn spectra_integrate_to_their_variance() {
    let mut d = desc(1024, 2000.0);
    d.wind_speed = 10.0;
    let lw = 100.0 / GRAVITY;
    let phillips = PHILLIPS_ALPHA * lw * lw / 4.0;
    let sum = discrete_variance(&d);
    assert!((sum / phillips - 1.0).abs() < 0.02, "{sum} vs {phillips}");
    let hs = 4.0 * sum.sqrt();
    assert!((hs / (100.0 / GRAVITY) - 2.0 * PHILLIPS_ALPHA.sqrt()).abs() < 0.01, "Hs {hs}");

    let (u, fetch) = (10.0, 100e3);
    // ∫ S dω by the trapezoid rule over (0, 20 ωp).
    let omega_p = 22.0 * (GRAVITY * GRAVITY / (u * fetch)).cbrt();
    let steps = 200_000;
    let h = 20.0 * omega_p / steps as f64;
    let integral: f64 = (1..steps).map(|i| jonswap_frequency_spectrum(i as f64 * h, u, fetch, 3.3)).sum::<f64>() * h;
    for depth in [None, Some(8.0)] {
        let mut j = desc(1024, 1500.0);
        j.spectrum = Spectrum::Jonswap;
        j.wind_speed = u;
        j.fetch_km = fetch / 1e3;
        j.depth = depth;
        let sum = discrete_variance(&j);
        assert!((sum / integral - 1.0).abs() < 0.02, "{depth:?}: {sum} vs {integral}");
    }
    // The peak enhancement raises the variance over Pierson–Moskowitz's shape (γ = 1).
    let pm: f64 = (1..steps).map(|i| jonswap_frequency_spectrum(i as f64 * h, u, fetch, 1.0)).sum::<f64>() * h;
    assert!(integral > 1.3 * pm, "{integral} {pm}");
}

#[test]
fn spreading_is_normalised_and_downwind() {
    let steps = 100_000;
    let h = TAU / steps as f64;
    let total: f64 = (0..steps).map(|i| spreading(-PI + (i as f64 + 0.5) * h)).sum::<f64>() * h;
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    assert_eq!(spreading(PI), 0.0);
    assert_eq!(spreading(0.75 * PI), 0.0);
    assert!((spreading(0.0) - 2.0 / PI).abs() < 1e-15);
    // JONSWAP puts no energy upwind; Phillips (Tessendorf) is symmetric in ±k.
    let mut d = desc(64, 100.0);
    d.wind_direction_deg = 90.0;
    assert!(spectral_density(&d, 0.0, 0.3) > 0.0);
    assert_eq!(spectral_density(&d, 0.0, 0.3), spectral_density(&d, 0.0, -0.3));
    assert!(spectral_density(&d, 0.3, 0.0) < 1e-20 * spectral_density(&d, 0.0, 0.3));
    d.spectrum = Spectrum::Jonswap;
    assert!(spectral_density(&d, 0.0, 0.3) > 0.0);
    assert_eq!(spectral_density(&d, 0.0, -0.3), 0.0);
    assert_eq!(spectral_density(&d, 0.0, 0.0), 0.0);
}

/// A hand-made spectrum with the single amplitude `a` at the wave (nk, mk) (and so, through
/// conj(h̃0(−k)), its conjugate wave), with the exact ω of `depth` everywhere.
fn single_wave(n: usize, size: f64, (nk, mk): (i64, i64), a: Complex64, depth: Option<f64>) -> OceanSpectrum {
    let mut h0 = vec![Complex64::ZERO; n * n];
    let mut omega = vec![0.0; n * n];
    for qz in 0..n {
        for qx in 0..n {
            let (kx, kz) = wave_vector(qx, qz, n, size);
            omega[qz * n + qx] = dispersion(kx.hypot(kz), depth);
            if (signed(qx, n), signed(qz, n)) == (nk, mk) {
                h0[qz * n + qx] = a;
            }
        }
    }
    OceanSpectrum { n, size, h0, omega }
}

/// A single component moves along its k at the phase speed ω/k, with ω² = g k tanh(k d), and
/// the FFT gives exactly h = 2|a| cos(k·x − ωt + arg a).
#[test]
fn a_single_wave_moves_at_the_phase_speed() {
    let (n, size) = (32, 50.0);
    let (nk, mk) = (3, -2);
    let a = Complex64::new(0.1, 0.05);
    let (kx, kz) = (TAU / size * nk as f64, TAU / size * mk as f64);
    let k = kx.hypot(kz);
    let mut speeds = Vec::new();
    for depth in [None, Some(1.0)] {
        let spec = single_wave(n, size, (nk, mk), a, depth);
        let omega = (GRAVITY * k * depth.map_or(1.0, |d| (k * d).tanh())).sqrt();
        let d = desc(n, size);
        let (t, dt) = (1.3, 0.4);
        let phase = |time: f64| {
            let f = evaluate(&spec, &d, time);
            // c = Σ h e^{−i k·x}/N² = a e^{−iωt}; also check every sample against the cosine.
            let mut c = Complex64::ZERO;
            for (v, &h) in f.height.iter().enumerate() {
                let (x, z) = ((v % n) as f64 * size / n as f64, (v / n) as f64 * size / n as f64);
                let arg = kx * x + kz * z;
                let exact = 2.0 * a.norm() * (arg - omega * time + a.arg()).cos();
                assert!((h - exact).abs() < 1e-12, "{h} {exact}");
                c += Complex64::from_polar(h, -arg);
            }
            (c / (n * n) as f64).arg()
        };
        let (p0, p1) = (phase(t), phase(t + dt));
        // The crest is where k·x = ωt − arg a, so it moves by Δ(−arg c)/k along k̂.
        let moved = (p0 - p1).rem_euclid(TAU) / k;
        let speed = omega / k;
        assert!((moved - speed * dt).abs() < 1e-9, "{depth:?}: moved {moved}, expected {}", speed * dt);
        speeds.push(moved / dt);
    }
    // Shallow water is markedly slower (k d ≈ 0.45).
    assert!(speeds[1] < 0.7 * speeds[0], "{speeds:?}");
}

/// With choppiness a single wave is a Gerstner (trochoidal) wave: h = A cos θ and
/// D = −A k̂ sin θ, so crests sharpen (points crowd there) and troughs flatten.
#[test]
fn choppiness_sharpens_crests_like_gerstner() {
    let (n, size) = (32, 40.0);
    let spec = single_wave(n, size, (2, 0), Complex64::new(0.2, 0.0), None);
    let mut d = desc(n, size);
    d.choppiness = 1.5;
    let f = evaluate(&spec, &d, 0.0);
    let k = TAU / size * 2.0;
    for v in 0..n * n {
        let theta = k * (v % n) as f64 * size / n as f64;
        assert!((f.height[v] - 0.4 * theta.cos()).abs() < 1e-12);
        assert!((f.disp_x[v] + 1.5 * 0.4 * theta.sin()).abs() < 1e-12, "{v}");
        assert!(f.disp_z[v].abs() < 1e-12);
        // J = 1 − λ k A cos θ.
        assert!((f.jacobian[v] - (1.0 - 1.5 * k * 0.4 * theta.cos())).abs() < 1e-12);
    }
    assert_eq!(f.folded_fraction, 0.0);
}

/// The FFT path (packing, Nyquist handling, sign conventions) against direct O(N⁴) sums of
/// Σ_k F(k) h̃(k, t) e^{i k·x}, which must also come out real.
#[test]
fn fft_matches_direct_sums() {
    let (n, size) = (8, 10.0);
    let mut d = desc(n, size);
    d.wind_speed = 3.0;
    d.choppiness = 0.7;
    d.seed = 9;
    let spec = OceanSpectrum::new(&d);
    let t = 2.1;
    let f = evaluate(&spec, &d, t);
    let nyq = |q: usize| if q == n / 2 { 0.0 } else { 1.0 };
    let mut worst = 0.0f64;
    for v in 0..n * n {
        let (x, z) = ((v % n) as f64 * size / n as f64, (v / n) as f64 * size / n as f64);
        let mut s = [Complex64::ZERO; 8];
        for qz in 0..n {
            for qx in 0..n {
                let q = qz * n + qx;
                let e = Complex64::from_polar(1.0, -spec.omega[q] * t);
                let ht = spec.h0[q] * e + spec.h0[negated(qz, n) * n + negated(qx, n)].conj() * e.conj();
                let (kx, kz) = wave_vector(qx, qz, n, size);
                let k = kx.hypot(kz);
                let (ux, uz) = if k > 0.0 { (kx / k, kz / k) } else { (0.0, 0.0) };
                let (fx, fz) = (nyq(qx), nyq(qz));
                let i = Complex64::I;
                let factors = [
                    Complex64::ONE,
                    i * kx * fx,
                    i * kz * fz,
                    i * ux * fx,
                    i * uz * fz,
                    -Complex64::ONE * kx * ux * fx,
                    -Complex64::ONE * kz * uz * fz,
                    -Complex64::ONE * kx * uz * fx * fz,
                ];
                let wave = ht * Complex64::from_polar(1.0, kx * x + kz * z);
                for (acc, factor) in s.iter_mut().zip(factors) {
                    *acc += factor * wave;
                }
            }
        }
        for c in &s {
            assert!(c.im.abs() < 1e-12, "imaginary part {c}");
        }
        let [h, hx, hz, dx, dz, dxx, dzz, dxz] = s.map(|c| c.re);
        let l = d.choppiness;
        let tx = DVec3::new(1.0 + l * dxx, hx, l * dxz);
        let tz = DVec3::new(l * dxz, hz, 1.0 + l * dzz);
        let normal = tz.cross(tx).normalize();
        worst = worst
            .max((f.height[v] - h).abs())
            .max((f.disp_x[v] - l * dx).abs())
            .max((f.disp_z[v] - l * dz).abs())
            .max((f.normals[v] - normal).length())
            .max((f.jacobian[v] - tz.cross(tx).y).abs());
    }
    assert!(worst < 1e-12, "{worst}");
    assert!(f.height.iter().any(|h| h.abs() > 1e-3), "a flat test sea");
}

/// Central differences over the periodic grid (the wrapped neighbour across each edge).
fn periodic_slopes(h: &[f64], n: usize, step: f64) -> Vec<(f64, f64)> {
    (0..n * n)
        .map(|v| {
            let (i, j) = (v % n, v / n);
            let at = |i: usize, j: usize| h[(j % n) * n + i % n];
            let sx = (at(i + 1, j) - at(i + n - 1, j)) / (2.0 * step);
            let sz = (at(i, j + 1) - at(i, j + n - 1)) / (2.0 * step);
            (sx, sz)
        })
        .collect()
}

/// Without choppiness the normals are those of the height field: the largest angle to the
/// normals of periodic central differences (edges included, through the wrapped neighbour)
/// shrinks like Δx² as N doubles over the same spectrum, and the edges are no worse.
#[test]
fn normals_match_finite_differences() {
    let mut errors = Vec::new();
    for n in [128, 256] {
        let mut d = desc(n, 40.0);
        // Resolve the spectrum: suppress waves shorter than a few cells of the coarse grid.
        d.small_wave_cutoff = 4.0 * 40.0 / 128.0;
        d.seed = 3;
        let f = evaluate(&OceanSpectrum::new(&d), &d, 0.5);
        let step = d.size / n as f64;
        let (mut worst, mut edge) = (0.0f64, 0.0f64);
        for (v, (sx, sz)) in periodic_slopes(&f.height, n, step).into_iter().enumerate() {
            let fd = DVec3::new(-sx, 1.0, -sz).normalize();
            assert!((f.normals[v].length() - 1.0).abs() < 1e-12 && f.normals[v].y > 0.0);
            let angle = f.normals[v].angle_between(fd);
            worst = worst.max(angle);
            let (i, j) = (v % n, v / n);
            if i == 0 || j == 0 || i == n - 1 || j == n - 1 {
                edge = edge.max(angle);
            }
        }
        let tilt = f.normals.iter().map(|n| n.y.acos()).fold(0.0, f64::max);
        assert!(tilt > 0.05, "too flat a test sea: {tilt}");
        assert!(edge <= worst && edge > 0.0);
        errors.push(worst);
    }
    assert!(errors[0] < 2e-3, "{errors:?}");
    assert!(errors[1] < 0.3 * errors[0], "{errors:?}");
}

/// With choppiness the normals are those of the displaced surface: periodic central
/// differences of the displaced points along i and j give tangents whose cross product
/// approaches the exact normal as Δx².
#[test]
fn choppy_normals_match_the_displaced_surface() {
    let mut errors = Vec::new();
    for n in [128, 256] {
        let mut d = desc(n, 40.0);
        d.small_wave_cutoff = 4.0 * 40.0 / 128.0;
        d.choppiness = 1.0;
        d.seed = 4;
        let f = evaluate(&OceanSpectrum::new(&d), &d, 0.0);
        assert_eq!(f.folded_fraction, 0.0);
        let step = d.size / n as f64;
        let point = |i: usize, j: usize| {
            let s = (j % n) * n + i % n;
            // Unwrapped grid coordinates: i, j up to n + 1 continue into the next patch.
            DVec3::new(i as f64 * step + f.disp_x[s], f.height[s], j as f64 * step + f.disp_z[s])
        };
        let mut worst = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let tx = point(i + 2, j + 1) - point(i, j + 1);
                let tz = point(i + 1, j + 2) - point(i + 1, j);
                let fd = tz.cross(tx).normalize();
                worst = worst.max(f.normals[(j + 1) % n * n + (i + 1) % n].angle_between(fd));
            }
        }
        let displaced = f.disp_x.iter().map(|x| x.abs()).fold(0.0, f64::max);
        assert!(displaced > 0.05, "{displaced}");
        errors.push(worst);
    }
    assert!(errors[0] < 3e-3, "{errors:?}");
    assert!(errors[1] < 0.3 * errors[0], "{errors:?}");
}

/// Strong choppiness folds the surface, at the crests; none fold without it. The normals stay
/// unit and up-facing either way.
#[test]
fn folding_is_detected_at_crests() {
    let mut d = desc(128, 40.0);
    d.wind_speed = 8.0;
    d.seed = 5;
    let spec = OceanSpectrum::new(&d);
    let flat = evaluate(&spec, &d, 0.0);
    assert_eq!(flat.folded_fraction, 0.0);
    assert!(flat.jacobian.iter().all(|&j| j == 1.0));
    d.choppiness = 4.0;
    let f = evaluate(&spec, &d, 0.0);
    assert!(f.folded_fraction > 0.001 && f.folded_fraction < 0.5, "{}", f.folded_fraction);
    let folded = f.jacobian.iter().filter(|&&j| j < 0.0).count();
    assert_eq!(f.folded_fraction, folded as f64 / (128.0 * 128.0));
    for n in &f.normals {
        assert!((n.length() - 1.0).abs() < 1e-12 && n.y > 0.0, "{n}");
    }
    // The heights are the same; the folds sit well above the mean level.
    assert_eq!(f.height, flat.height);
    let rms = spatial_variance(&f.height).sqrt();
    let at_folds = f.height.iter().zip(&f.jacobian).filter(|(_, j)| **j < 0.0).map(|(h, _)| h).sum::<f64>();
    assert!(at_folds / folded as f64 > rms, "{} vs rms {rms}", at_folds / folded as f64);
}

/// A looping desc repeats after T exactly (to rounding); without the loop it does not.
#[test]
fn loops_repeat_after_their_period() {
    let mut d = desc(32, 30.0);
    d.choppiness = 1.0;
    d.loop_seconds = Some(7.5);
    let spec = OceanSpectrum::new(&d);
    let w0 = TAU / 7.5;
    assert!(spec.omega().iter().all(|w| ((w / w0) - (w / w0).round()).abs() < 1e-9));
    let (a, b) = (evaluate(&spec, &d, 2.3), evaluate(&spec, &d, 2.3 + 7.5));
    let diff = |a: &OceanField, b: &OceanField| {
        let normals = a.normals.iter().zip(&b.normals).map(|(x, y)| (*x - *y).length()).fold(0.0, f64::max);
        max_diff(&a.height, &b.height)
            .max(max_diff(&a.disp_x, &b.disp_x))
            .max(max_diff(&a.disp_z, &b.disp_z))
            .max(normals)
    };
    assert!(diff(&a, &b) < 1e-9, "{}", diff(&a, &b));
    d.loop_seconds = None;
    let spec = OceanSpectrum::new(&d);
    let (a, b) = (evaluate(&spec, &d, 2.3), evaluate(&spec, &d, 2.3 + 7.5));
    assert!(diff(&a, &b) > 1e-3, "{}", diff(&a, &b));
}

/// The same seed and patch give the same waves at every resolution, and the generator is
/// pinned.
#[test]
fn amplitudes_are_seeded_per_wave() {
    let (a, b) = (desc(32, 50.0), desc(64, 50.0));
    let (sa, sb) = (OceanSpectrum::new(&a), OceanSpectrum::new(&b));
    for qz in 0..32 {
        for qx in 0..32 {
            let (n, m) = (signed(qx, 32), signed(qz, 32));
            let q64 = (m.rem_euclid(64) * 64 + n.rem_euclid(64)) as usize;
            assert_eq!(sa.h0()[qz * 32 + qx], sb.h0()[q64]);
            assert_eq!(sa.omega()[qz * 32 + qx], sb.omega()[q64]);
        }
    }
    let other = OceanSpectrum::new(&OceanDesc { seed: 1, ..a.clone() });
    assert_ne!(sa.h0(), other.h0());
    assert_eq!(sa.h0()[0], Complex64::ZERO);
    // h̃0 at (n, m) = (1, 0), seed 0.
    let h = sa.h0()[1];
    assert!((h - Complex64::new(PINNED.0, PINNED.1)).norm() < 1e-15, "{:.17e} {:.17e}", h.re, h.im);
}

const PINNED: (f64, f64) = (-1.921_050_674_419_436_2e-3, 5.302_570_321_927_967e-4);

/// Each invalid value is an error naming its key.
#[test]
fn validation_names_the_key() {
    assert!(validate(&OceanDesc::default(), "scene.toml").is_ok());
    assert!(validate(&OceanDesc { resolution: 4, tiles: [3, 7], ..OceanDesc::default() }, "s").is_ok());
    let base = OceanDesc::default();
    let cases: Vec<(OceanDesc, &str, &str)> = vec![
        (OceanDesc { resolution: 100, ..base.clone() }, "resolution", "must be a power of two (found 100)"),
        (OceanDesc { resolution: 2, ..base.clone() }, "resolution", "must be in [4, 4096] (found 2)"),
        (OceanDesc { resolution: 8192, ..base.clone() }, "resolution", "found 8192"),
        (OceanDesc { wind_speed: -1.0, ..base.clone() }, "wind_speed", "must be > 0.0 (found -1.0)"),
        (OceanDesc { size: 0.0, ..base.clone() }, "size", "must be > 0.0 (found 0.0)"),
        (OceanDesc { size: f64::NAN, ..base.clone() }, "size", "must be > 0.0"),
        (OceanDesc { gamma: 0.5, ..base.clone() }, "gamma", "must be >= 1.0 (found 0.5)"),
        (OceanDesc { tiles: [0, 1], ..base.clone() }, "tiles", "must be >= 1 each (found [0, 1])"),
        (OceanDesc { tiles: [2, 0], ..base.clone() }, "tiles", "must be >= 1 each"),
        (OceanDesc { resolution: 4096, tiles: [64, 16], ..base.clone() }, "tiles", "vertices"),
        (OceanDesc { fetch_km: 0.0, ..base.clone() }, "fetch_km", "must be > 0.0"),
        (OceanDesc { depth: Some(0.0), ..base.clone() }, "depth", "must be > 0.0"),
        (OceanDesc { loop_seconds: Some(-2.0), ..base.clone() }, "loop_seconds", "must be > 0.0"),
        (OceanDesc { choppiness: -0.1, ..base.clone() }, "choppiness", "must be >= 0.0"),
        (OceanDesc { small_wave_cutoff: -1.0, ..base.clone() }, "small_wave_cutoff", "must be >= 0.0"),
        (OceanDesc { amplitude_scale: f64::INFINITY, ..base.clone() }, "amplitude_scale", "must be >= 0.0"),
        (OceanDesc { wind_direction_deg: f64::NAN, ..base.clone() }, "wind_direction_deg", "must be finite"),
        (OceanDesc { time: f64::INFINITY, ..base.clone() }, "time", "must be finite"),
    ];
    for (d, key, msg) in cases {
        match validate(&d, "scene.toml") {
            Err(crate::Error::Scene { origin, key: k, msg: m, .. }) => {
                assert_eq!((origin.as_str(), k.as_str()), ("scene.toml", format!("surface.ocean.{key}").as_str()));
                assert!(m.contains(msg), "{key}: `{m}` lacks `{msg}`");
            }
            other => panic!("{key}: expected a scene error, got {other:?}"),
        }
    }
}
