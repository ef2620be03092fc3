//! Eight rays a packet in *f32* lanes on AVX2 ([`Avx2f32`]): the packet kernel's one text at
//! N = 8 with every f64 lane value held in one f32 lane of a 256-bit register ([`S8`], masks
//! [`K8`]), and the kernel's f32 part ([`Narrow`]) in two registers ([`S16`]).
//!
//! The f64 widths run four lanes a register on AVX2; these run eight, so the kernel's
//! arithmetic takes half the instructions (and f32 division and square root are cheaper
//! still). What it costs is precision, and that only where the kernel allows for it:
//! [`Lanes::NEWTON_TOL`] and [`Lanes::MONOTONE_TOL`] are this type's (a root polished to an
//! f32's last bits, a fold-band bound with f32 rounding allowed for), so lanes that f32
//! cannot settle are handed to the general f64 path, as the f64 widths hand theirs over.
//! Where the lanes settle a piece, its ends and value carry f32 rounding (BENCHMARKS.md
//! and docs/model.md give how close the images are to the f64 paths'); `to_array` widens
//! them exactly. Not a default: `SUNSHAFT_SIMD=avx2f32` asks for it.
//!
//! `splat` and `load` round an f64 to the nearest f32 (as `as f32`); the operations are
//! the IEEE f32 ones (`fma` fused, `min`/`max` the x86 ones), so lanes of this width agree
//! with each other bit for bit but not with the f64 widths.
//!
//! Soundness (see the parent module): an [`Avx2f32`] holds an [`Avx2`], made only by
//! [`Avx2::detect`], which checks the CPU for AVX2 and FMA; `S8`, `K8` and `S16` values are
//! made only from an `Avx2f32` or from other such values. So where one exists the CPU has
//! AVX2 and FMA, the instructions of every `unsafe` block below.

use super::{Avx2, ExpLanes, Isa, Lanes, Mask, Narrow, binary};
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Proof that the CPU has AVX2 and FMA, for the f32 lanes.
#[derive(Debug, Clone, Copy)]
pub struct Avx2f32(pub Avx2);

/// Eight lanes, each an f32 standing for one of the kernel's f64 values.
#[derive(Clone, Copy, Debug)]
pub struct S8(__m256);

/// Eight lane masks (all bits set or clear).
#[derive(Clone, Copy, Debug)]
pub struct K8(__m256);

/// Sixteen f32 lanes: the low half (lanes 0–7) in the first register, the high half in
/// the second, lane i of each half for ray i.
#[derive(Clone, Copy, Debug)]
pub struct S16(__m256, __m256);

// SAFETY of every `unsafe` block in this file: an operand or the token is an `Avx2f32`,
// `S8`, `K8` or `S16`, which exist only where the CPU has AVX2 and FMA (module text); the
// loads and stores touch exactly the arrays they are given (`[glam::Vec4; 2]` is eight
// contiguous f32: glam's `Vec4` is 16 bytes of four f32, `repr(C)` or an SSE register).

impl Isa<8> for Avx2f32 {
    type F = S8;
    type H = S16;
    #[inline(always)]
    fn splat(self, x: f64) -> S8 {
        S8(unsafe { _mm256_set1_ps(x as f32) })
    }
    #[inline(always)]
    fn load(self, a: [f64; 8]) -> S8 {
        unsafe {
            let lo = _mm256_cvtpd_ps(_mm256_loadu_pd(a.as_ptr()));
            let hi = _mm256_cvtpd_ps(_mm256_loadu_pd(a.as_ptr().add(4)));
            S8(_mm256_set_m128(hi, lo))
        }
    }
    #[inline(always)]
    fn lanes_f32(self, a: &[glam::Vec4; 2]) -> S8 {
        S8(unsafe { _mm256_loadu_ps(a.as_ptr().cast::<f32>()) })
    }
    #[inline(always)]
    fn none(self) -> K8 {
        K8(unsafe { _mm256_setzero_ps() })
    }
    #[inline(always)]
    fn splat32(self, x: f32) -> S16 {
        let v = unsafe { _mm256_set1_ps(x) };
        S16(v, v)
    }
    #[inline(always)]
    fn pair32(self, lo: f32, hi: f32) -> S16 {
        unsafe { S16(_mm256_set1_ps(lo), _mm256_set1_ps(hi)) }
    }
}

impl Lanes<8> for S8 {
    type Mask = K8;
    /// A root polished in f32 moves by an ulp or so of s at the end: 10⁻⁵ of the chord.
    const NEWTON_TOL: f64 = 1e-5;
    /// The fold-band bound's rounding in f32 (a degree-four Taylor shift, ≈ 20 roundings of
    /// 2⁻²⁴ relative to `size`), with a margin of 20.
    const MONOTONE_TOL: f64 = 5e-5;
    const COARSE: bool = true;
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        let mut out = [0.0; 8];
        unsafe {
            _mm256_storeu_pd(out.as_mut_ptr(), _mm256_cvtps_pd(_mm256_castps256_ps128(self.0)));
            _mm256_storeu_pd(out.as_mut_ptr().add(4), _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(self.0)));
        }
        out
    }
    #[inline(always)]
    fn fma(self, b: S8, c: S8) -> S8 {
        S8(unsafe { _mm256_fmadd_ps(self.0, b.0, c.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> S8 {
        S8(unsafe { _mm256_sqrt_ps(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> S8 {
        S8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
    }
    #[inline(always)]
    fn copysign(self, sign: S8) -> S8 {
        unsafe {
            let bit = _mm256_set1_ps(-0.0);
            S8(_mm256_or_ps(_mm256_andnot_ps(bit, self.0), _mm256_and_ps(bit, sign.0)))
        }
    }
    #[inline(always)]
    fn max(self, o: S8) -> S8 {
        S8(unsafe { _mm256_max_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn min(self, o: S8) -> S8 {
        S8(unsafe { _mm256_min_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn lt(self, o: S8) -> K8 {
        K8(unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn le(self, o: S8) -> K8 {
        K8(unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: S8) -> K8 {
        K8(unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn eq(self, o: S8) -> K8 {
        K8(unsafe { _mm256_cmp_ps::<_CMP_EQ_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn is_finite(self) -> K8 {
        self.abs().lt(S8(unsafe { _mm256_set1_ps(f32::INFINITY) }))
    }
}

impl Mask<S8> for K8 {
    #[inline(always)]
    fn select(self, a: S8, b: S8) -> S8 {
        S8(unsafe { _mm256_blendv_ps(b.0, a.0, self.0) })
    }
    #[inline(always)]
    fn pick(self, a: K8, b: K8) -> K8 {
        K8(unsafe { _mm256_blendv_ps(b.0, a.0, self.0) })
    }
    #[inline(always)]
    fn same(self, o: K8) -> K8 {
        !K8(unsafe { _mm256_xor_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        (unsafe { _mm256_movemask_ps(self.0) }) as u32
    }
}

impl Narrow<8, S8> for S16 {
    #[inline(always)]
    fn from_halves(lo: S8, hi: S8) -> S16 {
        S16(lo.0, hi.0)
    }
    #[inline(always)]
    fn halves(self) -> (S8, S8) {
        (S8(self.0), S8(self.1))
    }
    #[inline(always)]
    fn swap_halves(self) -> S16 {
        S16(self.1, self.0)
    }
    #[inline(always)]
    fn low_both(self) -> S16 {
        S16(self.0, self.0)
    }
    #[inline(always)]
    fn high_both(self) -> S16 {
        S16(self.1, self.1)
    }
    #[inline(always)]
    fn abs(self) -> S16 {
        let (a, b) = (S8(self.0).abs(), S8(self.1).abs());
        S16(a.0, b.0)
    }
    #[inline(always)]
    fn le_bits(self, o: S16) -> u32 {
        S8(self.0).le(S8(o.0)).bits() | S8(self.1).le(S8(o.1)).bits() << 8
    }
    #[inline(always)]
    fn fma(self, b: S16, c: S16) -> S16 {
        let (x, y) = (S8(self.0).fma(S8(b.0), S8(c.0)), S8(self.1).fma(S8(b.1), S8(c.1)));
        S16(x.0, y.0)
    }
    #[inline(always)]
    fn sqrt(self) -> S16 {
        let (x, y) = (S8(self.0).sqrt(), S8(self.1).sqrt());
        S16(x.0, y.0)
    }
    #[inline(always)]
    fn exp(self) -> S16 {
        let (x, y) = (super::exp_steps(S8(self.0)), super::exp_steps(S8(self.1)));
        S16(x.0, y.0)
    }
}

impl ExpLanes for S8 {
    #[inline(always)]
    fn splat_as(self, c: f32) -> S8 {
        S8(unsafe { _mm256_set1_ps(c) })
    }
    #[inline(always)]
    fn mul_add(self, b: S8, c: S8) -> S8 {
        Lanes::fma(self, b, c)
    }
    #[inline(always)]
    fn clamp_to(self, lo: f32, hi: f32) -> S8 {
        S8(unsafe { _mm256_min_ps(_mm256_max_ps(self.0, _mm256_set1_ps(lo)), _mm256_set1_ps(hi)) })
    }
    #[inline(always)]
    fn pow2_of_bits(self) -> S8 {
        unsafe {
            let bits =
                _mm256_sub_epi32(_mm256_castps_si256(self.0), _mm256_set1_epi32(super::expf::ROUND32.to_bits() as i32));
            S8(_mm256_castsi256_ps(_mm256_slli_epi32::<23>(_mm256_add_epi32(bits, _mm256_set1_epi32(127)))))
        }
    }
}

binary!(Add, add, S8, _mm256_add_ps);
binary!(Sub, sub, S8, _mm256_sub_ps);
binary!(Mul, mul, S8, _mm256_mul_ps);
binary!(Div, div, S8, _mm256_div_ps);
binary!(BitAnd, bitand, K8, _mm256_and_ps);
binary!(BitOr, bitor, K8, _mm256_or_ps);

impl Neg for S8 {
    type Output = S8;
    /// The sign bit flipped, as scalar negation.
    #[inline(always)]
    fn neg(self) -> S8 {
        S8(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
    }
}

impl Not for K8 {
    type Output = K8;
    #[inline(always)]
    fn not(self) -> K8 {
        K8(unsafe { _mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
    }
}

/// `impl $trait for S16`: the f32 operation on each register.
macro_rules! pair_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for S16 {
            type Output = S16;
            #[inline(always)]
            fn $method(self, o: S16) -> S16 {
                unsafe { S16($intrinsic(self.0, o.0), $intrinsic(self.1, o.1)) }
            }
        }
    };
}
pair_op!(Add, add, _mm256_add_ps);
pair_op!(Sub, sub, _mm256_sub_ps);
pair_op!(Mul, mul, _mm256_mul_ps);
pair_op!(Div, div, _mm256_div_ps);
