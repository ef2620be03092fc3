//! Eight f64 lanes in one AVX-512 register ([`D8`], masks [`K8`]) and sixteen f32 lanes
//! ([`S16`]): the packet kernel at N = 8.
//!
//! Soundness (see the parent module): an [`Avx512`] is made only by [`Avx512::detect`],
//! which checks the CPU for AVX-512F, AVX2 and FMA; `D8` and `S16` values only from an `Avx512`
//! or from other such values. So where one exists the CPU has AVX-512F and FMA, the
//! instructions of every `unsafe` block below. A [`K8`] is a plain bit mask (what AVX-512
//! compares give), so its own operations are integer operations; `select` takes `D8`s.

use super::avx2::Avx2;
use super::{ExpLanes, Isa, Lanes, Mask, Narrow, binary, bit_mask_ops, x86_width};
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Proof that the CPU has AVX-512F, and AVX2 and FMA (the AVX2 token it holds).
#[derive(Debug, Clone, Copy)]
pub struct Avx512(Avx2);

impl Avx512 {
    /// The token, where the CPU has AVX-512F, AVX2 and FMA.
    pub fn detect() -> Option<Avx512> {
        Avx2::detect().filter(|_| std::is_x86_feature_detected!("avx512f")).map(Avx512)
    }

    /// The AVX2 token (for the hierarchy's eight-ray box test), with no detection.
    #[inline(always)]
    pub fn avx2(self) -> Avx2 {
        self.0
    }
}

/// Eight f64 lanes.
#[derive(Clone, Copy, Debug)]
pub struct D8(__m512d);

/// Sixteen f32 lanes: lanes 0–7 the low half, 8–15 the high half.
#[derive(Clone, Copy, Debug)]
pub struct S16(__m512);

/// Eight lane masks: bit i for lane i.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct K8(u8);

// SAFETY of every `unsafe` block in this file: an operand or the token is an `Avx512`,
// `D8` or `S16`, which exist only where the CPU has AVX-512F and FMA (module text); the
// loads and stores touch exactly the arrays they are given.

x86_width! {
    Avx512, 8, f64: D8, mask: K8, f32: S16,
    pd: [_mm512_set1_pd, _mm512_loadu_pd, _mm512_storeu_pd, _mm512_fmadd_pd, _mm512_sqrt_pd, _mm512_max_pd,
         _mm512_min_pd, _mm512_cmp_pd_mask],
    ps: [_mm512_set1_ps, _mm512_fmadd_ps, _mm512_sqrt_ps, _mm512_max_ps, _mm512_min_ps],
    epi32: [_mm512_set1_epi32, _mm512_sub_epi32, _mm512_add_epi32, _mm512_slli_epi32, _mm512_castps_si512,
            _mm512_castsi512_ps],
    isa {
        #[inline(always)]
        fn lanes_f32(self, a: &[glam::Vec4; 2]) -> D8 {
            D8(unsafe { _mm512_cvtps_pd(_mm256_set_m128(a[1].into(), a[0].into())) })
        }
        #[inline(always)]
        fn none(self) -> K8 {
            K8(0)
        }
        #[inline(always)]
        fn pair32(self, lo: f32, hi: f32) -> S16 {
            S16(unsafe { _mm512_mask_blend_ps(0xFF00, _mm512_set1_ps(lo), _mm512_set1_ps(hi)) })
        }
    }
    lanes {
        #[inline(always)]
        fn abs(self) -> D8 {
            D8(unsafe { _mm512_abs_pd(self.0) })
        }
        #[inline(always)]
        fn copysign(self, sign: D8) -> D8 {
            unsafe {
                let bit = _mm512_set1_epi64(i64::MIN);
                let (x, s) = (_mm512_castpd_si512(self.0), _mm512_castpd_si512(sign.0));
                D8(_mm512_castsi512_pd(_mm512_or_si512(_mm512_andnot_si512(bit, x), _mm512_and_si512(bit, s))))
            }
        }
    }
    narrow {
        #[inline(always)]
        fn from_halves(lo: D8, hi: D8) -> S16 {
            unsafe {
                let (l, h) = (_mm256_castps_pd(_mm512_cvtpd_ps(lo.0)), _mm256_castps_pd(_mm512_cvtpd_ps(hi.0)));
                S16(_mm512_castpd_ps(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(l), h)))
            }
        }
        #[inline(always)]
        fn halves(self) -> (D8, D8) {
            unsafe {
                let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(self.0)));
                (D8(_mm512_cvtps_pd(_mm512_castps512_ps256(self.0))), D8(_mm512_cvtps_pd(hi)))
            }
        }
        #[inline(always)]
        fn swap_halves(self) -> S16 {
            S16(unsafe { _mm512_shuffle_f32x4::<0b01_00_11_10>(self.0, self.0) })
        }
        #[inline(always)]
        fn low_both(self) -> S16 {
            S16(unsafe { _mm512_shuffle_f32x4::<0b01_00_01_00>(self.0, self.0) })
        }
        #[inline(always)]
        fn high_both(self) -> S16 {
            S16(unsafe { _mm512_shuffle_f32x4::<0b11_10_11_10>(self.0, self.0) })
        }
        #[inline(always)]
        fn abs(self) -> S16 {
            S16(unsafe { _mm512_abs_ps(self.0) })
        }
        #[inline(always)]
        fn le_bits(self, o: S16) -> u32 {
            u32::from(unsafe { _mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, o.0) })
        }
    }
}

impl Mask<D8> for K8 {
    #[inline(always)]
    fn select(self, a: D8, b: D8) -> D8 {
        D8(unsafe { _mm512_mask_blend_pd(self.0, b.0, a.0) })
    }
    #[inline(always)]
    fn pick(self, a: K8, b: K8) -> K8 {
        K8(self.0 & a.0 | !self.0 & b.0)
    }
    #[inline(always)]
    fn same(self, o: K8) -> K8 {
        K8(!(self.0 ^ o.0))
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        u32::from(self.0)
    }
}

binary!(Add, add, D8, _mm512_add_pd);
binary!(Sub, sub, D8, _mm512_sub_pd);
binary!(Mul, mul, D8, _mm512_mul_pd);
binary!(Div, div, D8, _mm512_div_pd);
binary!(Add, add, S16, _mm512_add_ps);
binary!(Sub, sub, S16, _mm512_sub_ps);
binary!(Mul, mul, S16, _mm512_mul_ps);
binary!(Div, div, S16, _mm512_div_ps);

impl Neg for D8 {
    type Output = D8;
    /// The sign bit flipped, as scalar negation.
    #[inline(always)]
    fn neg(self) -> D8 {
        D8(unsafe { _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN))) })
    }
}

bit_mask_ops!(K8);
