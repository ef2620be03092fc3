//! e^x for the attenuation factors of the integrands: the three colour channels at once in
//! f32 SIMD lanes, several times cheaper than three calls of the C library's `exp` (which
//! the profile showed at a fifth of the render time).
//!
//! Written by hand (Cody–Waite reduction by ln 2 and a Taylor polynomial, as libms do): the
//! crates that offer a fast exp work on their own SIMD types, not on glam's.

use crate::base::Rgb;

/// Per-channel e^v of an RGB triple of exponents v ≤ 0, in f32 SIMD lanes (glam's Vec4):
/// relative error below 3·10⁻⁷ + |v|·6·10⁻⁸ (the rounding of v to f32; 5·10⁻⁶ at the
/// steepest cut-off attenuation), far inside the integrals' 10⁻³. Exponents below −87
/// give e^−87 ≈ 1.6·10⁻³⁸ (an attenuation that counts for nothing).
#[inline(always)]
pub fn exp_rgb(v: Rgb) -> Rgb {
    let e = exp_lanes(glam::Vec4::new(v.x as f32, v.y as f32, v.z as f32, 0.0));
    Rgb::new(e.x as f64, e.y as f64, e.z as f64)
}

use crate::simd::expf::{CLAMP, LN2_HI, LN2_LO, ROUND32, TAYLOR};

/// e^x in each of four f32 lanes, as [`exp_rgb`] (the same error bound). The packet
/// kernel has the same steps at every width (`simd::exp_steps`), the polynomial's
/// multiply-adds fused (within 2 ulps of this).
#[inline(always)]
pub fn exp_lanes(x: glam::Vec4) -> glam::Vec4 {
    use glam::Vec4;
    let x = x.clamp(Vec4::splat(CLAMP.0), Vec4::splat(CLAMP.1));
    // x = n ln2 + r, |r| ≤ ln2/2 (n rounded by the 1.5·2²³ trick: t = 1.5·2²³ + n is
    // exact, and its bits are those of 1.5·2²³ plus n).
    let t = x * std::f32::consts::LOG2_E + Vec4::splat(ROUND32);
    let n = t - Vec4::splat(ROUND32);
    let r = (x - n * LN2_HI) - n * LN2_LO;
    // Taylor to r⁷: |r|⁸/8! < 6·10⁻¹⁰.
    let mut p = Vec4::splat(TAYLOR[0]);
    for c in &TAYLOR[1..] {
        p = p * r + Vec4::splat(*c);
    }
    // 2^n by the exponent bits (−126 ≤ n ≤ 127 after the clamp), integer arithmetic on
    // t's bits (no float-to-integer conversion).
    let base = ROUND32.to_bits();
    let scale = t.to_array().map(|t| f32::from_bits(t.to_bits().wrapping_sub(base).wrapping_add(127) << 23));
    p * Vec4::from_array(scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..=100_000 {
            let x = -87.0 + 87.0 * i as f64 / 100_000.0;
            let e = exp_rgb(Rgb::new(x, 0.5 * x, 0.01 * x));
            for (got, x) in [(e.x, x), (e.y, 0.5 * x), (e.z, 0.01 * x)] {
                // Rounding x to f32 moves e^x by up to |x|·2⁻²⁴ relative.
                worst = worst.max((got - x.exp()).abs() / x.exp() / (3e-7 + x.abs() * 6e-8));
            }
        }
        assert!(worst < 1.0, "f32 lanes: error {worst} times the bound");
        assert_eq!(exp_rgb(Rgb::ZERO), Rgb::ONE);
        assert!(exp_rgb(Rgb::splat(f64::NEG_INFINITY)).max_element() < 1e-37);
    }
}
