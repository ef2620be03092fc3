//! Four f64 lanes in one AVX register ([`F4`], masks [`M4`]) and eight f32 lanes
//! ([`F8`]): the packet kernel at N = 4, and the hierarchy's box test for eight rays.
//!
//! Soundness (see the parent module): an [`Avx2`] is made only by [`Avx2::detect`], which
//! checks the CPU for AVX2 and FMA; `F4`, `M4` and `F8` values only from an `Avx2` or from
//! other such values. So where one exists the CPU has AVX2 and FMA, the instructions of
//! every `unsafe` block below.

use super::{ExpLanes, Isa, Lanes, Mask, Narrow, binary, x86_width};
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Proof that the CPU has AVX2 and FMA.
#[derive(Debug, Clone, Copy)]
pub struct Avx2(());

impl Avx2 {
    /// The token, where the CPU has AVX2 and FMA.
    pub fn detect() -> Option<Avx2> {
        (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")).then_some(Avx2(()))
    }
}

/// Four f64 lanes.
#[derive(Clone, Copy, Debug)]
pub struct F4(__m256d);

/// Four lane masks (all bits set or clear), the results of comparisons.
#[derive(Clone, Copy, Debug)]
pub struct M4(__m256d);

/// Eight f32 lanes: lanes 0–3 the low half, 4–7 the high half.
#[derive(Clone, Copy, Debug)]
pub struct F8(__m256);

// SAFETY of every `unsafe` block in this file: an operand or the token is an `Avx2`, `F4`,
// `M4` or `F8`, which exist only where the CPU has AVX2 and FMA (module text); the loads
// and stores touch exactly the arrays they are given.

x86_width! {
    Avx2, 4, f64: F4, mask: M4, f32: F8,
    pd: [_mm256_set1_pd, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_fmadd_pd, _mm256_sqrt_pd, _mm256_max_pd,
         _mm256_min_pd, _mm256_cmp_pd],
    ps: [_mm256_set1_ps, _mm256_fmadd_ps, _mm256_sqrt_ps, _mm256_max_ps, _mm256_min_ps],
    epi32: [_mm256_set1_epi32, _mm256_sub_epi32, _mm256_add_epi32, _mm256_slli_epi32, _mm256_castps_si256,
            _mm256_castsi256_ps],
    isa {
        #[inline(always)]
        fn lanes_f32(self, a: &[glam::Vec4; 2]) -> F4 {
            F4(unsafe { _mm256_cvtps_pd(a[0].into()) })
        }
        #[inline(always)]
        fn none(self) -> M4 {
            M4(unsafe { _mm256_setzero_pd() })
        }
        #[inline(always)]
        fn pair32(self, lo: f32, hi: f32) -> F8 {
            F8(unsafe { _mm256_blend_ps::<0xF0>(_mm256_set1_ps(lo), _mm256_set1_ps(hi)) })
        }
    }
    lanes {
        #[inline(always)]
        fn abs(self) -> F4 {
            F4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn copysign(self, sign: F4) -> F4 {
            unsafe {
                let bit = _mm256_set1_pd(-0.0);
                F4(_mm256_or_pd(_mm256_andnot_pd(bit, self.0), _mm256_and_pd(bit, sign.0)))
            }
        }
    }
    narrow {
        #[inline(always)]
        fn from_halves(lo: F4, hi: F4) -> F8 {
            F8(unsafe { _mm256_set_m128(_mm256_cvtpd_ps(hi.0), _mm256_cvtpd_ps(lo.0)) })
        }
        #[inline(always)]
        fn halves(self) -> (F4, F4) {
            unsafe {
                (
                    F4(_mm256_cvtps_pd(_mm256_castps256_ps128(self.0))),
                    F4(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(self.0))),
                )
            }
        }
        #[inline(always)]
        fn swap_halves(self) -> F8 {
            F8(unsafe { _mm256_permute2f128_ps::<0x01>(self.0, self.0) })
        }
        #[inline(always)]
        fn low_both(self) -> F8 {
            F8(unsafe { _mm256_permute2f128_ps::<0x00>(self.0, self.0) })
        }
        #[inline(always)]
        fn high_both(self) -> F8 {
            F8(unsafe { _mm256_permute2f128_ps::<0x11>(self.0, self.0) })
        }
        #[inline(always)]
        fn abs(self) -> F8 {
            F8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }
        #[inline(always)]
        fn le_bits(self, o: F8) -> u32 {
            (unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0)) }) as u32
        }
    }
}

impl Avx2 {
    /// Eight f32 lanes from an array (the hierarchy's box test).
    #[inline(always)]
    pub fn load32(self, a: [f32; 8]) -> F8 {
        F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }
}

impl Mask<F4> for M4 {
    #[inline(always)]
    fn select(self, a: F4, b: F4) -> F4 {
        F4(unsafe { _mm256_blendv_pd(b.0, a.0, self.0) })
    }
    #[inline(always)]
    fn pick(self, a: M4, b: M4) -> M4 {
        M4(unsafe { _mm256_blendv_pd(b.0, a.0, self.0) })
    }
    #[inline(always)]
    fn same(self, o: M4) -> M4 {
        !M4(unsafe { _mm256_xor_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        (unsafe { _mm256_movemask_pd(self.0) }) as u32
    }
}

impl F8 {
    /// The smaller lane of each pair; `o` where either is NaN.
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        F8(unsafe { _mm256_min_ps(self.0, o.0) })
    }
    /// The larger lane of each pair; `o` where either is NaN.
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        F8(unsafe { _mm256_max_ps(self.0, o.0) })
    }
}

binary!(Add, add, F4, _mm256_add_pd);
binary!(Sub, sub, F4, _mm256_sub_pd);
binary!(Mul, mul, F4, _mm256_mul_pd);
binary!(Div, div, F4, _mm256_div_pd);
binary!(BitAnd, bitand, M4, _mm256_and_pd);
binary!(BitOr, bitor, M4, _mm256_or_pd);
binary!(Add, add, F8, _mm256_add_ps);
binary!(Sub, sub, F8, _mm256_sub_ps);
binary!(Mul, mul, F8, _mm256_mul_ps);
binary!(Div, div, F8, _mm256_div_ps);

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
