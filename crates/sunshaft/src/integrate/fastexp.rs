//! e^x for the attenuation factors, several times cheaper than the C library's `exp` (which
//! the profile showed at a fifth of the render time) and within 10⁻¹³ of it.
//!
//! Written by hand (Cody–Waite reduction by ln2/8, a table of 2^(j/8) and a short Taylor
//! polynomial, as libms do): the crates that offer a fast exp are f32 or SIMD-lane
//! approximations.

use crate::scene::Rgb;

/// ln 2 / 8 in two parts: the high part has its low 32 bits zero, so n·LN2_8_HI is exact
/// for |n| < 2²⁰.
const LN2_8_HI: f64 = f64::from_bits(0x3fb6_2e42_fee0_0000 & 0xffff_ffff_0000_0000);
const LN2_8_LO: f64 = std::f64::consts::LN_2 / 8.0 - LN2_8_HI;
/// 2^(j/8), j = 0..8.
const TABLE: [f64; 8] = [
    1.0,
    1.0905077326652577,
    1.189207115002721,
    1.2968395546510096,
    std::f64::consts::SQRT_2,
    1.5422108254079407,
    1.681792830507429,
    1.8340080864093424,
];
/// Adding and subtracting 1.5·2⁵² rounds an f64 of magnitude < 2⁵¹ to an integer (without
/// the library call `f64::round` compiles to on baseline x86-64).
const ROUND: f64 = 6_755_399_441_055_744.0;

/// e^x for x ≤ 0 (x > 0 is allowed and correct up to x = 700). Below −708 it defers to
/// `f64::exp` (subnormal results, then 0); NaN stays NaN.
#[inline]
pub fn exp(x: f64) -> f64 {
    if !(x > -708.0 && x < 700.0) {
        return x.exp();
    }
    // x = (8k + j) ln2/8 + r, |r| ≤ ln2/16; e^x = 2^k 2^(j/8) e^r.
    let n = (x * (8.0 * std::f64::consts::LOG2_E) + ROUND) - ROUND;
    let r = (x - n * LN2_8_HI) - n * LN2_8_LO;
    // Taylor to r⁶: the remainder |r|⁷/7! < 6·10⁻¹⁴ relative.
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let n = n as i64;
    let (k, j) = (n >> 3, (n & 7) as usize);
    // 2^k by its exponent bits (−89 ≤ k ≤ 88 here, a normal number).
    p * TABLE[j] * f64::from_bits(((k + 1023) as u64) << 52)
}

/// Per-channel [`exp`] of an RGB triple.
#[inline]
pub fn exp_rgb(v: Rgb) -> Rgb {
    Rgb::new(exp(v.x), exp(v.y), exp(v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -720.0 + 730.0 * i as f64 / 200_000.0;
            let (a, b) = (exp(x), x.exp());
            worst = worst.max((a - b).abs() / b);
        }
        assert!(worst < 1e-13, "worst relative error {worst:e}");
        for x in [0.0, -1e-300, -0.5 * std::f64::consts::LN_2, 1e-17, -707.9, -708.5, -745.0] {
            assert!((exp(x) - x.exp()).abs() <= 1e-13 * x.exp(), "{x}");
        }
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
    }
}
