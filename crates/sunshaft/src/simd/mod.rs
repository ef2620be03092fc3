//! Four f64 lanes in one AVX register, for the kernel that runs four rays side by side
//! ([`crate::render::packet`]); eight in one AVX-512 register in [`avx512`].
//!
//! Written by hand because the SIMD crates pick their instructions when they are compiled
//! (`wide` follows the crate's `target-feature` flags, `std::simd` is not stable), while the
//! renderer is one binary that chooses AVX2 at run time.
//!
//! Soundness: an [`F4`], [`F8`] or [`M4`] can only be made by functions compiled with the
//! AVX2 and FMA target features (`#[target_feature(enable = "avx2,fma")]`), which safe code
//! can only call from code compiled with those features, and other code only through
//! `unsafe` after checking that the CPU has them. So where an `F4` exists, the CPU has AVX2
//! and FMA, and the operators below may use their instructions (their `unsafe` blocks rely
//! on exactly this).
//!
//! Every operation is one IEEE instruction, as the scalar code's; `fma` is the fused
//! multiply-add (one rounding, as `f64::mul_add`), which the kernels use where the scalar
//! code multiplies and adds: their lanes agree with the scalar path to rounding, not in
//! every bit.

#![cfg(target_arch = "x86_64")]

/// `impl $trait for $ty` by the one intrinsic `$intrinsic` on the lanes (`$ty` a lane type
/// here or in [`avx512`]: see each module's soundness text for its `unsafe`).
macro_rules! binary {
    ($trait:ident, $method:ident, $ty:ident, $intrinsic:ident) => {
        impl $trait for $ty {
            type Output = $ty;
            #[inline(always)]
            fn $method(self, o: $ty) -> $ty {
                $ty(unsafe { $intrinsic(self.0, o.0) })
            }
        }
    };
}

/// The steps of `integrate::fastexp::exp_lanes` on `$x` of the f32 lane type `$t` (which has
/// `*`, `+`, `-` and `fma`), with that width's intrinsics for the rest: clamp (glam's order:
/// max with the lower bound, then min with the upper), the reduction by ln 2, the Taylor
/// polynomial by fused steps, and 2^n from t's bits. One text for [`F8::exp`] and
/// `avx512::S16::exp`; to be expanded inside an `unsafe` block whose lane type's token
/// holds.
macro_rules! exp_steps {
    ($t:ident, $x:expr, $set1:ident, $min:ident, $max:ident, $to_int:ident, $to_float:ident,
     $set1_int:ident, $sub_int:ident, $add_int:ident, $shift_left:ident) => {{
        use crate::integrate::fastexp::{CLAMP, LN2_HI, LN2_LO, ROUND32, TAYLOR};
        let s = |x: f32| $t($set1(x));
        let x = $t($min($max($x.0, s(CLAMP.0).0), s(CLAMP.1).0));
        let t = x * s(std::f32::consts::LOG2_E) + s(ROUND32);
        let n = t - s(ROUND32);
        let r = (x - n * s(LN2_HI)) - n * s(LN2_LO);
        let mut p = s(TAYLOR[0]);
        for c in &TAYLOR[1..] {
            p = p.fma(r, s(*c));
        }
        let bits = $sub_int($to_int(t.0), $set1_int(ROUND32.to_bits() as i32));
        p * $t($to_float($shift_left::<23>($add_int(bits, $set1_int(127)))))
    }};
}

pub mod avx512;

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Four f64 lanes.
#[derive(Clone, Copy, Debug)]
pub struct F4(__m256d);

/// Eight f32 lanes (two groups of four rays), for the integrand's f32 part.
#[derive(Clone, Copy, Debug)]
pub struct F8(__m256);

/// Four lane masks (all bits set or clear), the results of comparisons.
#[derive(Clone, Copy, Debug)]
pub struct M4(__m256d);

impl F4 {
    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn splat(x: f64) -> F4 {
        F4(_mm256_set1_pd(x))
    }

    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn from_array(a: [f64; 4]) -> F4 {
        F4(_mm256_set_pd(a[3], a[2], a[1], a[0]))
    }

    /// A constructor: the four f32 lanes of `a[0]`, widened (exactly); `a[1]` is for the
    /// eight-lane type ([`avx512::D8::lanes_f32`]).
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn lanes_f32(a: &[glam::Vec4; 2]) -> F4 {
        F4(_mm256_cvtps_pd(a[0].into()))
    }

    #[inline(always)]
    pub fn to_array(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: `self` is an F4: the CPU has AVX2 (module text); `out` holds four f64,
        // the 32 bytes the unaligned store writes.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    /// self·b + c with one rounding (f64::mul_add).
    #[inline(always)]
    pub fn fma(self, b: F4, c: F4) -> F4 {
        // SAFETY: `self` is an F4: the CPU has AVX2 and FMA (module text).
        unsafe { F4(_mm256_fmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { F4(_mm256_sqrt_pd(self.0)) }
    }

    /// |x| (the sign bit cleared).
    #[inline(always)]
    pub fn abs(self) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { F4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
    }

    /// |self| with the sign of `sign` (f64::copysign).
    #[inline(always)]
    pub fn copysign(self, sign: F4) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe {
            let bit = _mm256_set1_pd(-0.0);
            F4(_mm256_or_pd(_mm256_andnot_pd(bit, self.0), _mm256_and_pd(bit, sign.0)))
        }
    }

    /// The larger lane of each pair; `o` where either is NaN (f64::max where `o` is a number).
    #[inline(always)]
    pub fn max(self, o: F4) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { F4(_mm256_max_pd(self.0, o.0)) }
    }

    /// The smaller lane of each pair; `o` where either is NaN (f64::min where `o` is a number).
    #[inline(always)]
    pub fn min(self, o: F4) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { F4(_mm256_min_pd(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn lt(self, o: F4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn le(self, o: F4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn gt(self, o: F4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn eq(self, o: F4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn is_nan(self) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0)) }
    }

    /// Neither NaN nor infinite.
    #[inline(always)]
    pub fn is_finite(self) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { self.abs().lt(F4::splat(f64::INFINITY)) }
    }
}

impl M4 {
    /// No lane set.
    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn none() -> M4 {
        M4(_mm256_setzero_pd())
    }

    /// The mask `a` where this one is set, else `b`.
    #[inline(always)]
    pub fn pick(self, a: M4, b: M4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { M4(_mm256_blendv_pd(b.0, a.0, self.0)) }
    }

    /// `a` where the mask is set, else `b`.
    #[inline(always)]
    pub fn select(self, a: F4, b: F4) -> F4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { F4(_mm256_blendv_pd(b.0, a.0, self.0)) }
    }

    /// Bit i set where lane i is.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { _mm256_movemask_pd(self.0) as u32 }
    }

    /// Lane-wise equality of two masks (both set or both clear).
    #[inline(always)]
    pub fn same(self, o: M4) -> M4 {
        // SAFETY: `self` is an F4 or M4: the CPU has AVX2 (module text).
        unsafe { !M4(_mm256_xor_pd(self.0, o.0)) }
    }
}

impl F8 {
    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn splat(x: f32) -> F8 {
        F8(_mm256_set1_ps(x))
    }

    /// `lo` in lanes 0–3 and `hi` in lanes 4–7.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn pair(lo: f32, hi: f32) -> F8 {
        F8(_mm256_blend_ps::<0xF0>(_mm256_set1_ps(lo), _mm256_set1_ps(hi)))
    }

    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub fn from_array(a: [f32; 8]) -> F8 {
        // SAFETY: `a` holds the eight f32 the unaligned load reads.
        F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }

    /// The smaller lane of each pair; `o` where either is NaN (as SSE's and glam's `min`).
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_min_ps(self.0, o.0)) }
    }

    /// The larger lane of each pair; `o` where either is NaN (as SSE's and glam's `max`).
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_max_ps(self.0, o.0)) }
    }

    /// Bit i set where lane i of `self` ≤ lane i of `o` (false with a NaN).
    #[inline(always)]
    pub fn le_bits(self, o: F8) -> u32 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0)) as u32 }
    }

    /// `lo` in lanes 0–3 and `hi` in lanes 4–7, each rounded to f32 (as `as f32` rounds).
    #[inline(always)]
    pub fn from_halves(lo: F4, hi: F4) -> F8 {
        // SAFETY: `lo` is an F4: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_set_m128(_mm256_cvtpd_ps(hi.0), _mm256_cvtpd_ps(lo.0))) }
    }

    /// Lanes 0–3 and lanes 4–7, widened to f64 (exactly).
    #[inline(always)]
    pub fn halves(self) -> (F4, F4) {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe {
            (
                F4(_mm256_cvtps_pd(_mm256_castps256_ps128(self.0))),
                F4(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(self.0))),
            )
        }
    }

    /// Lanes 4–7, then lanes 0–3 (the halves swapped).
    #[inline(always)]
    pub fn swap_halves(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_permute2f128_ps::<0x01>(self.0, self.0)) }
    }

    /// Lanes 0–3 in both halves.
    #[inline(always)]
    pub fn low_both(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_permute2f128_ps::<0x00>(self.0, self.0)) }
    }

    /// Lanes 4–7 in both halves.
    #[inline(always)]
    pub fn high_both(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_permute2f128_ps::<0x11>(self.0, self.0)) }
    }

    /// |x| lane by lane (the sign bit cleared).
    #[inline(always)]
    pub fn abs(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0)) }
    }

    /// self·b + c with one rounding (f32::mul_add).
    #[inline(always)]
    pub fn fma(self, b: F8, c: F8) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 and FMA (module text).
        unsafe { F8(_mm256_fmadd_ps(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 (module text).
        unsafe { F8(_mm256_sqrt_ps(self.0)) }
    }

    /// e^x lane by lane: `integrate::fastexp::exp_lanes` step by step, its polynomial's
    /// multiply-adds fused (within 2 ulps of it).
    #[inline(always)]
    pub fn exp(self) -> F8 {
        // SAFETY: `self` is an F8: the CPU has AVX2 and FMA (module text).
        unsafe {
            exp_steps!(
                F8,
                self,
                _mm256_set1_ps,
                _mm256_min_ps,
                _mm256_max_ps,
                _mm256_castps_si256,
                _mm256_castsi256_ps,
                _mm256_set1_epi32,
                _mm256_sub_epi32,
                _mm256_add_epi32,
                _mm256_slli_epi32
            )
        }
    }
}

// SAFETY (every `unsafe` block the `binary!` lines below make): the operands are `F4`s, `F8`s
// or `M4`s, which exist only where the CPU has AVX2 and FMA (module text), so the AVX
// instruction exists.
binary!(Add, add, F4, _mm256_add_pd);
binary!(Sub, sub, F4, _mm256_sub_pd);
binary!(Mul, mul, F4, _mm256_mul_pd);
binary!(Div, div, F4, _mm256_div_pd);
binary!(BitAnd, bitand, M4, _mm256_and_pd);
binary!(Add, add, F8, _mm256_add_ps);
binary!(Sub, sub, F8, _mm256_sub_ps);
binary!(Mul, mul, F8, _mm256_mul_ps);
binary!(Div, div, F8, _mm256_div_ps);
binary!(BitOr, bitor, M4, _mm256_or_pd);

impl Neg for F4 {
    type Output = F4;
    /// The sign bit flipped, as scalar negation.
    #[inline(always)]
    fn neg(self) -> F4 {
        F4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes do what the scalar operations do, bit for bit, NaN and signed zeros included.
    #[test]
    fn lanes_match_scalar_operations() {
        if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
            return;
        }
        // SAFETY: AVX2 and FMA were just detected.
        unsafe { check() }
    }

    #[target_feature(enable = "avx2,fma")]
    fn check() {
        let xs = [1.5, -0.0, 0.0, -2.25, f64::NAN, f64::INFINITY, 3e-300, -7.0];
        for (i, &a) in xs.iter().enumerate() {
            let b = xs[(i + 3) % xs.len()];
            let (fa, fb) = (F4::splat(a), F4::splat(b));
            let same = |v: F4, want: f64| assert_eq!(v.to_array()[2].to_bits(), want.to_bits(), "{a} {b}");
            same(fa + fb, a + b);
            same(fa - fb, a - b);
            same(fa * fb, a * b);
            same(fa / fb, a / b);
            same(-fa, -a);
            same(fa.abs(), a.abs());
            same(fa.copysign(fb), a.copysign(b));
            // The fused multiply-add rounds once, as f64::mul_add.
            let c = xs[(i + 5) % xs.len()];
            same(fa.fma(fb, F4::splat(c)), a.mul_add(b, c));
            same(F4::splat(0.1).fma(fa, F4::splat(1.0 / 3.0)), 0.1f64.mul_add(a, 1.0 / 3.0));
            if !b.is_nan() {
                same(fa.max(fb), a.max(b));
                same(fa.min(fb), a.min(b));
            }
            if !a.is_nan() {
                same(fa.sqrt(), a.sqrt());
            }
            assert_eq!(fa.lt(fb).bits() == 0xF, a < b);
            assert_eq!(fa.le(fb).bits() == 0xF, a <= b);
            assert_eq!(fa.gt(fb).bits() == 0xF, a > b);
            assert_eq!(fa.eq(fb).bits() == 0xF, a == b);
            assert_eq!(fa.is_nan().bits() == 0xF, a.is_nan());
            assert_eq!(fa.is_finite().bits() == 0xF, a.is_finite());
            let m = fa.lt(fb);
            assert_eq!(m.select(fa, fb).to_array()[0].to_bits(), if a < b { a } else { b }.to_bits());
            assert_eq!((!m).bits() == 0xF, a.partial_cmp(&b) != Some(std::cmp::Ordering::Less));
            assert_eq!(m.same(fa.le(fb)).bits() == 0xF, (a < b) == (a <= b));
        }
        // F8: the halves round and widen as `as` does, and exp is exp_lanes but for the
        // rounding of its fused polynomial steps: within 2 ulps.
        for k in 0..2000 {
            let x = -90.0 + 0.0451 * k as f64;
            let lo = F4::from_array([x, x + 0.01, x - 0.013, 0.5 * x]);
            let hi = F4::from_array([x * 0.3, -x * 1e-3, x + 0.5, 0.0]);
            let (a, b) = F8::from_halves(lo, hi).exp().halves();
            let want = |v: [f64; 4]| crate::integrate::fastexp::exp_lanes(glam::Vec4::from_array(v.map(|x| x as f32)));
            let ulps = |f: F4, w: glam::Vec4| {
                let w = w.to_array();
                f.to_array().iter().zip(w).map(|(&x, w)| ((x as f32).to_bits() as i64 - w.to_bits() as i64).abs()).max()
            };
            assert!(ulps(a, want(lo.to_array())) <= Some(2), "x = {x}");
            assert!(ulps(b, want(hi.to_array())) <= Some(2), "x = {x}");
        }
        let v = F4::from_array([1.0, 2.0, 3.0, 4.0]);
        assert_eq!(v.to_array(), [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(v.gt(F4::splat(2.5)).bits(), 0b1100);
    }
}
