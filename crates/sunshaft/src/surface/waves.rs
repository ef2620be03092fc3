//! A deterministic procedural water surface: a sum of sine waves on a square grid, used for
//! the default scene until a real FFT ocean exists.
//!
//! The height field is h(x, z) = Σ a_k sin(k_k · (x, z) + φ_k) over N = 8 waves:
//!
//! - Wavelengths λ_k are spread log-uniformly over [λ/2, 2λ) (λ = `wavelength`): wave k lies
//!   in the k-th of 8 equal log-bins, at a random place within it.
//! - Directions are stratified over ±60° around +x: the 120° fan is cut into 8 sectors, each
//!   wave gets a different sector (a random permutation) at a random angle within it, so the
//!   crests cross at irregular angles and no wave is aligned with the grid.
//! - Phases φ_k are uniform in [0, 2π).
//! - Amplitudes are proportional to wavelength, a_k = c·λ_k, so every wave has the same
//!   steepness a_k·|k_k| = 2πc, and c is chosen so that the RMS height
//!   sqrt(Σ a_k²/2) is exactly `amplitude`.
//!
//! Steepness: the RMS slope |∇h| is then 2π·amplitude/λ_rms, where λ_rms = sqrt(mean λ_k²)
//! ≈ 1.16 λ, i.e. about 5.4·amplitude/λ; the steepest possible point (all waves in phase) has
//! slope at most 8·2πc = 4·RMS slope. For a moderate sea keep amplitude ≲ λ/50 (RMS slope
//! ≲ 0.11, about 6°); the default scene should stay in that range.
//!
//! The random numbers come from a hand-written splitmix64 (no `rand` dependency), seeded by
//! `seed`, so the same description always gives the same waves on every platform.

use super::Mesh;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// `[surface.waves]`: a square grid displaced by a sum of sine waves.
#[derive(Debug, Clone, PartialEq)]
pub struct WavesDesc {
    /// Grid points per side (the mesh has 2·(resolution−1)² triangles).
    pub resolution: usize,
    /// Side of the square patch (m), centred on x = z = 0.
    pub size: f64,
    /// Root-mean-square height of the surface (m).
    pub amplitude: f64,
    /// Dominant wavelength (m).
    pub wavelength: f64,
    /// Seed of the wave directions and phases.
    pub seed: u64,
}

/// How many sine waves are summed.
const WAVES: usize = 8;

/// Builds the grid mesh of `desc` (resolution×resolution points over a size×size square
/// centred at x = z = 0, y = height).
///
/// Vertex (i, j) is at x = −size/2 + size·i/(resolution−1), z likewise with j, and has index
/// j·resolution + i. Each grid cell has two triangles wound so that (b−a)×(c−a) points up
/// (+y). Normals are exact: normalize(−dh/dx, 1, −dh/dz). `desc` is assumed validated
/// (size > 0, wavelength > 0); a resolution below 2 gives a mesh without triangles, and the
/// resolution is capped at 65 536 so that vertex indices fit in `u32`.
pub fn waves_mesh(desc: &WavesDesc) -> Mesh {
    let waves = Waves::new(desc);
    let res = desc.resolution.min(1 << 16);
    let step = if res > 1 { desc.size / (res - 1) as f64 } else { 0.0 };
    let coord = |i: usize| -0.5 * desc.size + step * i as f64;
    let (positions, normals): (Vec<DVec3>, Vec<DVec3>) = (0..res * res)
        .into_par_iter()
        .map(|v| {
            let (x, z) = (coord(v % res), coord(v / res));
            let (h, dx, dz) = waves.height(x, z);
            (DVec3::new(x, h, z), normal(dx, dz))
        })
        .unzip();
    let cells = res.saturating_sub(1);
    let mut triangles = Vec::with_capacity(2 * cells * cells);
    for j in 0..cells {
        for i in 0..cells {
            // a = (i, j), b = (i+1, j), c = (i, j+1), d = (i+1, j+1). For [a, c, b] the y of
            // (c−a)×(b−a) is step·step > 0 whatever the heights (ẑ×x̂ = ŷ); [b, c, d] likewise.
            let a = (j * res + i) as u32;
            let (b, c, d) = (a + 1, a + res as u32, a + res as u32 + 1);
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    Mesh { positions, normals, triangles }
}

/// Height and exact analytic gradient (dh/dx, dh/dz) at (x, z).
///
/// Returns `(h, dh/dx, dh/dz)`. This sets up the waves of `desc` on every call; it is cheap,
/// but [`waves_mesh`] sets them up once for the whole grid.
pub fn height(desc: &WavesDesc, x: f64, z: f64) -> (f64, f64, f64) {
    Waves::new(desc).height(x, z)
}

/// The unit normal of a height field with gradient (dx, dz).
fn normal(dx: f64, dz: f64) -> DVec3 {
    DVec3::new(-dx, 1.0, -dz).normalize()
}

/// One sine wave: a sin(kx·x + kz·z + phase).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wave {
    amplitude: f64,
    kx: f64,
    kz: f64,
    phase: f64,
}

/// The waves of a [`WavesDesc`].
#[derive(Debug, Clone, PartialEq)]
struct Waves([Wave; WAVES]);

impl Waves {
    fn new(desc: &WavesDesc) -> Self {
        let mut rng = SplitMix64(desc.seed);
        // A random permutation of the direction sectors (Fisher–Yates).
        let mut sector: [usize; WAVES] = std::array::from_fn(|k| k);
        for k in (1..WAVES).rev() {
            sector.swap(k, (rng.next() % (k as u64 + 1)) as usize);
        }
        let spread = 2.0 * PI / 3.0; // ±60°
        let mut waves = [Wave { amplitude: 0.0, kx: 0.0, kz: 0.0, phase: 0.0 }; WAVES];
        let mut sum_sq = 0.0;
        for (k, wave) in waves.iter_mut().enumerate() {
            let log2 = -1.0 + 2.0 * (k as f64 + rng.uniform()) / WAVES as f64;
            let lambda = desc.wavelength * log2.exp2();
            let angle = spread * ((sector[k] as f64 + rng.uniform()) / WAVES as f64 - 0.5);
            let wavenumber = TAU / lambda;
            *wave = Wave {
                amplitude: lambda,
                kx: wavenumber * angle.cos(),
                kz: wavenumber * angle.sin(),
                phase: TAU * rng.uniform(),
            };
            sum_sq += lambda * lambda;
        }
        // RMS of independent sines: sqrt(Σ a_k² / 2) = amplitude.
        let scale = desc.amplitude / (0.5 * sum_sq).sqrt();
        for wave in &mut waves {
            wave.amplitude *= scale;
        }
        Waves(waves)
    }

    /// (h, dh/dx, dh/dz) at (x, z).
    fn height(&self, x: f64, z: f64) -> (f64, f64, f64) {
        self.0.iter().fold((0.0, 0.0, 0.0), |(h, dx, dz), w| {
            let (sin, cos) = (w.kx * x + w.kz * z + w.phase).sin_cos();
            let slope = w.amplitude * cos;
            (h + w.amplitude * sin, dx + slope * w.kx, dz + slope * w.kz)
        })
    }
}

/// splitmix64 (Steele, Lea & Flood 2014), written out here to avoid a `rand` dependency and
/// to keep the surface identical across platforms and library versions.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(resolution: usize, size: f64, seed: u64) -> WavesDesc {
        WavesDesc { resolution, size, amplitude: 0.05, wavelength: 2.0, seed }
    }

    #[test]
    fn counts_and_layout() {
        let d = desc(7, 3.0, 1);
        let m = waves_mesh(&d);
        assert_eq!(m.positions.len(), 49);
        assert_eq!(m.normals.len(), 49);
        assert_eq!(m.triangles.len(), 2 * 6 * 6);
        assert_eq!((m.positions[0].x, m.positions[0].z), (-1.5, -1.5));
        assert_eq!((m.positions[48].x, m.positions[48].z), (1.5, 1.5));
        assert_eq!(m.positions[1].z, -1.5);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let (h, dx, dz) = height(&d, p.x, p.z);
            assert_eq!(p.y, h);
            assert_eq!(*n, normal(dx, dz));
        }
        let max = m.triangles.iter().flatten().max();
        assert_eq!(max, Some(&48));
        assert!(waves_mesh(&desc(1, 3.0, 1)).triangles.is_empty());
        assert_eq!(waves_mesh(&desc(0, 3.0, 1)), Mesh::default());
    }

    #[test]
    fn triangles_face_up() {
        // A steep sea, to make sure the winding does not depend on the heights.
        let mut d = desc(64, 10.0, 3);
        d.amplitude = 0.3;
        let m = waves_mesh(&d);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            assert!((b - a).cross(c - a).y > 0.0, "{t:?}");
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let d = desc(2, 1.0, 42);
        let e = 1e-5;
        for i in 0..200 {
            let (x, z) = (0.37 * i as f64 - 30.0, 11.0 - 0.23 * i as f64);
            let (_, dx, dz) = height(&d, x, z);
            let fx = (height(&d, x + e, z).0 - height(&d, x - e, z).0) / (2.0 * e);
            let fz = (height(&d, x, z + e).0 - height(&d, x, z - e).0) / (2.0 * e);
            assert!((dx - fx).abs() < 1e-6 && (dz - fz).abs() < 1e-6, "{dx} {fx} {dz} {fz}");
        }
    }

    #[test]
    fn normals_match_a_fine_grid() {
        let d = desc(401, 4.0, 7);
        let m = waves_mesh(&d);
        let faces = Mesh::compute_normals(&m.positions, &m.triangles);
        let mut worst = 0.0f64;
        for j in 1..400 {
            for i in 1..400 {
                let v = j * 401 + i;
                let n = m.normals[v];
                assert!((n.length() - 1.0).abs() < 1e-12);
                assert!(n.y > 0.0);
                worst = worst.max(n.angle_between(faces[v]));
            }
        }
        assert!(worst.to_degrees() < 0.02, "{}°", worst.to_degrees());
    }

    #[test]
    fn rms_height_is_the_amplitude() {
        // 100 wavelengths across, 6 samples per shortest wavelength.
        let d = desc(2, 1.0, 5);
        let n = 1200;
        let step = 200.0 / n as f64;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for j in 0..n {
            for i in 0..n {
                let h = height(&d, step * i as f64 - 100.0, step * j as f64 - 100.0).0;
                sum += h;
                sum_sq += h * h;
            }
        }
        let count = (n * n) as f64;
        let rms = (sum_sq / count).sqrt();
        assert!((rms / d.amplitude - 1.0).abs() < 0.03, "{rms}");
        assert!((sum / count).abs() < 0.03 * d.amplitude);
        // And exactly, from the amplitudes.
        let waves = Waves::new(&d);
        let exact = (waves.0.iter().map(|w| w.amplitude * w.amplitude).sum::<f64>() / 2.0).sqrt();
        assert!((exact - d.amplitude).abs() < 1e-15);
    }

    #[test]
    fn spectrum_is_spread() {
        for seed in 0..20 {
            let d = desc(2, 1.0, seed);
            let waves = Waves::new(&d);
            let mut angles: Vec<f64> = waves.0.iter().map(|w| w.kz.atan2(w.kx)).collect();
            for (k, w) in waves.0.iter().enumerate() {
                let lambda = TAU / w.kx.hypot(w.kz);
                let bin = 2f64.powf(-1.0 + 2.0 * k as f64 / 8.0) * d.wavelength;
                assert!(lambda >= bin && lambda < bin * 2f64.powf(0.25), "{lambda}");
                assert!((0.0..TAU).contains(&w.phase));
                // Same steepness for every wave.
                let steepness = w.amplitude * TAU / lambda;
                let first = waves.0[0].amplitude * waves.0[0].kx.hypot(waves.0[0].kz);
                assert!((steepness - first).abs() < 1e-12);
            }
            angles.sort_by(f64::total_cmp);
            for (s, a) in angles.iter().enumerate() {
                let lo = (-60.0 + 15.0 * s as f64).to_radians();
                assert!(*a >= lo - 1e-12 && *a <= lo + 15f64.to_radians() + 1e-12, "{a}");
            }
        }
    }

    #[test]
    fn deterministic_per_seed() {
        let a = waves_mesh(&desc(33, 5.0, 11));
        assert_eq!(a, waves_mesh(&desc(33, 5.0, 11)));
        assert_ne!(a, waves_mesh(&desc(33, 5.0, 12)));
        // A pinned value, so that any change of the generator shows up.
        let (h, _, _) = height(&desc(2, 1.0, 0), 0.5, -0.25);
        assert!((h - -0.043_887_161_856_598_06).abs() < 1e-12, "{h:.17}");
    }
}
