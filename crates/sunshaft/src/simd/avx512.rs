//! Eight f64 lanes in one AVX-512 register, for the kernel that runs eight rays side by side
//! ([`crate::render::packet::x8`]): the types of the parent module at twice the width, with
//! the same operations under the same names (the kernel is one text for both widths).
//!
//! Soundness: a [`D8`] or [`S16`] can only be made by functions compiled with the AVX-512F
//! and FMA target features, which safe code can only call from code compiled with it, and other code
//! only through `unsafe` after checking that the CPU has them. So where one exists, the CPU
//! has AVX-512F and FMA, and the operators below may use its instructions (their `unsafe` blocks rely
//! on exactly this). A [`K8`] is a plain bit mask (AVX-512 compares give one), so its own
//! operations are integer operations; those that touch lanes take a `D8` as the token.
//!
//! As in the parent module, every operation is one IEEE instruction (`fma` the fused
//! multiply-add, one rounding).

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Eight f64 lanes.
#[derive(Clone, Copy, Debug)]
pub struct D8(__m512d);

/// Sixteen f32 lanes (two groups of eight rays), for the integrand's f32 part.
#[derive(Clone, Copy, Debug)]
pub struct S16(__m512);

/// Eight lane masks: bit i for lane i.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct K8(u8);

impl D8 {
    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub fn splat(x: f64) -> D8 {
        D8(_mm512_set1_pd(x))
    }

    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub fn from_array(a: [f64; 8]) -> D8 {
        // SAFETY: `a` holds the eight f64 the unaligned load reads.
        D8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
    }

    /// A constructor: eight f32 lanes (four in each of `a`), widened (exactly).
    ///
    /// # Safety
    /// The CPU must have AVX-512F and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub fn lanes_f32(a: &[glam::Vec4; 2]) -> D8 {
        D8(_mm512_cvtps_pd(_mm256_set_m128(a[1].into(), a[0].into())))
    }

    #[inline(always)]
    pub fn to_array(self) -> [f64; 8] {
        let mut out = [0.0; 8];
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text); `out` holds eight
        // f64, the 64 bytes the unaligned store writes.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    /// self·b + c with one rounding (f64::mul_add).
    #[inline(always)]
    pub fn fma(self, b: D8, c: D8) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_fmadd_pd(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    pub fn sqrt(self) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_sqrt_pd(self.0)) }
    }

    /// |x| (the sign bit cleared).
    #[inline(always)]
    pub fn abs(self) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_abs_pd(self.0)) }
    }

    /// |self| with the sign of `sign` (f64::copysign).
    #[inline(always)]
    pub fn copysign(self, sign: D8) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe {
            let bit = _mm512_set1_epi64(i64::MIN);
            let (x, s) = (_mm512_castpd_si512(self.0), _mm512_castpd_si512(sign.0));
            D8(_mm512_castsi512_pd(_mm512_or_si512(_mm512_andnot_si512(bit, x), _mm512_and_si512(bit, s))))
        }
    }

    /// The larger lane of each pair; `o` where either is NaN (as the AVX2 `max`).
    #[inline(always)]
    pub fn max(self, o: D8) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_max_pd(self.0, o.0)) }
    }

    /// The smaller lane of each pair; `o` where either is NaN (as the AVX2 `min`).
    #[inline(always)]
    pub fn min(self, o: D8) -> D8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_min_pd(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn lt(self, o: D8) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { K8(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn le(self, o: D8) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { K8(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn gt(self, o: D8) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { K8(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn eq(self, o: D8) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { K8(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0)) }
    }

    #[inline(always)]
    pub fn is_nan(self) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { K8(_mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0)) }
    }

    /// Neither NaN nor infinite.
    #[inline(always)]
    pub fn is_finite(self) -> K8 {
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        unsafe { self.abs().lt(D8::splat(f64::INFINITY)) }
    }
}

impl K8 {
    /// No lane set.
    #[inline(always)]
    pub fn none() -> K8 {
        K8(0)
    }

    /// The mask `a` where this one is set, else `b`.
    #[inline(always)]
    pub fn pick(self, a: K8, b: K8) -> K8 {
        K8(self.0 & a.0 | !self.0 & b.0)
    }

    /// `a` where the mask is set, else `b`.
    #[inline(always)]
    pub fn select(self, a: D8, b: D8) -> D8 {
        // SAFETY: `a` is a D8: the CPU has AVX-512F (module text).
        unsafe { D8(_mm512_mask_blend_pd(self.0, b.0, a.0)) }
    }

    /// Bit i set where lane i is.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        u32::from(self.0)
    }

    /// Lane-wise equality of two masks (both set or both clear).
    #[inline(always)]
    pub fn same(self, o: K8) -> K8 {
        K8(!(self.0 ^ o.0))
    }
}

impl S16 {
    /// A constructor.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub fn splat(x: f32) -> S16 {
        S16(_mm512_set1_ps(x))
    }

    /// `lo` in lanes 0–7 and `hi` in lanes 8–15.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and FMA (this makes the token that the other operations rely on).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub fn pair(lo: f32, hi: f32) -> S16 {
        S16(_mm512_mask_blend_ps(0xFF00, _mm512_set1_ps(lo), _mm512_set1_ps(hi)))
    }

    /// `lo` in lanes 0–7 and `hi` in lanes 8–15, each rounded to f32 (as `as f32` rounds).
    #[inline(always)]
    pub fn from_halves(lo: D8, hi: D8) -> S16 {
        // SAFETY: `lo` is a D8: the CPU has AVX-512F (module text).
        unsafe {
            let (l, h) = (_mm256_castps_pd(_mm512_cvtpd_ps(lo.0)), _mm256_castps_pd(_mm512_cvtpd_ps(hi.0)));
            S16(_mm512_castpd_ps(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(l), h)))
        }
    }

    /// Lanes 0–7 and lanes 8–15, widened to f64 (exactly).
    #[inline(always)]
    pub fn halves(self) -> (D8, D8) {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe {
            let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(self.0)));
            (D8(_mm512_cvtps_pd(_mm512_castps512_ps256(self.0))), D8(_mm512_cvtps_pd(hi)))
        }
    }

    /// Lanes 8–15, then lanes 0–7 (the halves swapped).
    #[inline(always)]
    pub fn swap_halves(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_shuffle_f32x4::<0b01_00_11_10>(self.0, self.0)) }
    }

    /// Lanes 0–7 in both halves.
    #[inline(always)]
    pub fn low_both(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_shuffle_f32x4::<0b01_00_01_00>(self.0, self.0)) }
    }

    /// Lanes 8–15 in both halves.
    #[inline(always)]
    pub fn high_both(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_shuffle_f32x4::<0b11_10_11_10>(self.0, self.0)) }
    }

    /// |x| lane by lane.
    #[inline(always)]
    pub fn abs(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_abs_ps(self.0)) }
    }

    /// Bit i set where lane i of `self` ≤ lane i of `o` (false with a NaN).
    #[inline(always)]
    pub fn le_bits(self, o: S16) -> u32 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { u32::from(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, o.0)) }
    }

    /// self·b + c with one rounding (f32::mul_add).
    #[inline(always)]
    pub fn fma(self, b: S16, c: S16) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_fmadd_ps(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    pub fn sqrt(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F (module text).
        unsafe { S16(_mm512_sqrt_ps(self.0)) }
    }

    /// e^x lane by lane: `integrate::fastexp::exp_lanes` step by step, its polynomial's
    /// multiply-adds fused (within 2 ulps of it).
    #[inline(always)]
    pub fn exp(self) -> S16 {
        // SAFETY: `self` is an S16: the CPU has AVX-512F and FMA (module text).
        unsafe {
            exp_steps!(
                S16,
                self,
                _mm512_set1_ps,
                _mm512_min_ps,
                _mm512_max_ps,
                _mm512_castps_si512,
                _mm512_castsi512_ps,
                _mm512_set1_epi32,
                _mm512_sub_epi32,
                _mm512_add_epi32,
                _mm512_slli_epi32
            )
        }
    }
}

// SAFETY (every `unsafe` block the `binary!` lines below make): the operands are `D8`s or
// `S16`s, which exist only where the CPU has AVX-512F and FMA (module text), so the
// instruction exists.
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
        // SAFETY: `self` is a D8: the CPU has AVX-512F (module text).
        D8(unsafe { _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN))) })
    }
}

impl BitAnd for K8 {
    type Output = K8;
    #[inline(always)]
    fn bitand(self, o: K8) -> K8 {
        K8(self.0 & o.0)
    }
}

impl BitOr for K8 {
    type Output = K8;
    #[inline(always)]
    fn bitor(self, o: K8) -> K8 {
        K8(self.0 | o.0)
    }
}

impl Not for K8 {
    type Output = K8;
    #[inline(always)]
    fn not(self) -> K8 {
        K8(!self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes do what the scalar operations do, bit for bit, NaN and signed zeros included.
    #[test]
    fn lanes_match_scalar_operations() {
        if !(std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma")) {
            return;
        }
        // SAFETY: AVX-512F and FMA were just detected.
        unsafe { check() }
    }

    #[target_feature(enable = "avx512f,fma")]
    fn check() {
        let xs = [1.5, -0.0, 0.0, -2.25, f64::NAN, f64::INFINITY, 3e-300, -7.0];
        for (i, &a) in xs.iter().enumerate() {
            let b = xs[(i + 3) % xs.len()];
            let (fa, fb) = (D8::splat(a), D8::splat(b));
            let same = |v: D8, want: f64| assert_eq!(v.to_array()[5].to_bits(), want.to_bits(), "{a} {b}");
            same(fa + fb, a + b);
            same(fa - fb, a - b);
            same(fa * fb, a * b);
            same(fa / fb, a / b);
            same(-fa, -a);
            same(fa.abs(), a.abs());
            same(fa.copysign(fb), a.copysign(b));
            // The fused multiply-add rounds once, as f64::mul_add.
            let c = xs[(i + 5) % xs.len()];
            same(fa.fma(fb, D8::splat(c)), a.mul_add(b, c));
            same(D8::splat(0.1).fma(fa, D8::splat(1.0 / 3.0)), 0.1f64.mul_add(a, 1.0 / 3.0));
            // NaN in either: the second operand (as the AVX2 lanes).
            same(fa.max(fb), if a.is_nan() || b.is_nan() { b } else { a.max(b) });
            same(fa.min(fb), if a.is_nan() || b.is_nan() { b } else { a.min(b) });
            if !a.is_nan() {
                same(fa.sqrt(), a.sqrt());
            }
            assert_eq!(fa.lt(fb).bits() == 0xFF, a < b);
            assert_eq!(fa.le(fb).bits() == 0xFF, a <= b);
            assert_eq!(fa.gt(fb).bits() == 0xFF, a > b);
            assert_eq!(fa.eq(fb).bits() == 0xFF, a == b);
            assert_eq!(fa.is_nan().bits() == 0xFF, a.is_nan());
            assert_eq!(fa.is_finite().bits() == 0xFF, a.is_finite());
            let m = fa.lt(fb);
            assert_eq!(m.select(fa, fb).to_array()[0].to_bits(), if a < b { a } else { b }.to_bits());
            assert_eq!((!m).bits() == 0xFF, a.partial_cmp(&b) != Some(std::cmp::Ordering::Less));
            assert_eq!(m.same(fa.le(fb)).bits() == 0xFF, (a < b) == (a <= b));
            assert_eq!(m.pick(K8(0xFF), K8(0)), m);
        }
        // S16: the halves round and widen as `as` does, and exp is exp_lanes but for the
        // rounding of its fused polynomial steps: within 2 ulps.
        for k in 0..2000 {
            let x = -90.0 + 0.0451 * k as f64;
            let lo = D8::from_array([x, x + 0.01, x - 0.013, 0.5 * x, -x, 2.0 * x, x - 1.0, 0.1]);
            let hi = D8::from_array([x * 0.3, -x * 1e-3, x + 0.5, 0.0, x, x, -0.0, 1e-3 * x]);
            let (a, b) = S16::from_halves(lo, hi).exp().halves();
            let want = |v: [f64; 8]| {
                let e = |q: &[f64]| {
                    let l = glam::Vec4::from_slice(&q.iter().map(|&x| x as f32).collect::<Vec<_>>());
                    crate::integrate::fastexp::exp_lanes(l).to_array().map(f32::to_bits)
                };
                [e(&v[..4]), e(&v[4..])].concat()
            };
            let ulps = |f: D8, w: Vec<u32>| {
                f.to_array().iter().zip(w).map(|(&x, w)| ((x as f32).to_bits() as i64 - w as i64).abs()).max()
            };
            assert!(ulps(a, want(lo.to_array())) <= Some(2), "x = {x}");
            assert!(ulps(b, want(hi.to_array())) <= Some(2), "x = {x}");
        }
        let v = D8::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(v.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(v.gt(D8::splat(2.5)).bits(), 0b1111_1100);
        let f = [glam::Vec4::new(0.5, 1.5, 2.5, 3.5), glam::Vec4::new(4.5, 5.5, 6.5, 7.5)];
        assert_eq!(D8::lanes_f32(&f).to_array(), [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5]);
    }
}
