//! One lane: the packet kernel at N = 1, in plain Rust, on every CPU. Each operation is the
//! IEEE operation of the wider lanes (`min`/`max` as the x86 instructions, `fma` fused), so
//! a ray gets the same bits here as in a lane of [`super::avx2`] or [`super::avx512`].

use super::{ExpLanes, Isa, Lanes, Mask, Narrow};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The token of the one-lane path (every CPU has it).
#[derive(Debug, Clone, Copy, Default)]
pub struct Scalar;

/// One f64 lane.
#[derive(Debug, Clone, Copy)]
pub struct F1(f64);

/// One lane mask.
#[derive(Debug, Clone, Copy)]
pub struct M1(bool);

/// Two f32 lanes (the low and the high half, one lane each).
#[derive(Debug, Clone, Copy)]
pub struct H2([f32; 2]);

/// The x86 `max`: `o` unless self > o (so `o` where either is NaN).
#[inline(always)]
fn max_x86<T: PartialOrd>(a: T, o: T) -> T {
    if a > o { a } else { o }
}

/// The x86 `min`: `o` unless self < o.
#[inline(always)]
fn min_x86<T: PartialOrd>(a: T, o: T) -> T {
    if a < o { a } else { o }
}

impl Isa<1> for Scalar {
    type F = F1;
    type H = H2;
    #[inline(always)]
    fn splat(self, x: f64) -> F1 {
        F1(x)
    }
    #[inline(always)]
    fn load(self, a: [f64; 1]) -> F1 {
        F1(a[0])
    }
    #[inline(always)]
    fn lanes_f32(self, a: &[glam::Vec4; 2]) -> F1 {
        F1(f64::from(a[0].x))
    }
    #[inline(always)]
    fn none(self) -> M1 {
        M1(false)
    }
    #[inline(always)]
    fn splat32(self, x: f32) -> H2 {
        H2([x, x])
    }
    #[inline(always)]
    fn pair32(self, lo: f32, hi: f32) -> H2 {
        H2([lo, hi])
    }
}

impl Lanes<1> for F1 {
    type Mask = M1;
    #[inline(always)]
    fn to_array(self) -> [f64; 1] {
        [self.0]
    }
    #[inline(always)]
    fn fma(self, b: F1, c: F1) -> F1 {
        F1(self.0.mul_add(b.0, c.0))
    }
    #[inline(always)]
    fn sqrt(self) -> F1 {
        F1(self.0.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> F1 {
        F1(self.0.abs())
    }
    #[inline(always)]
    fn copysign(self, sign: F1) -> F1 {
        F1(self.0.copysign(sign.0))
    }
    #[inline(always)]
    fn max(self, o: F1) -> F1 {
        F1(max_x86(self.0, o.0))
    }
    #[inline(always)]
    fn min(self, o: F1) -> F1 {
        F1(min_x86(self.0, o.0))
    }
    #[inline(always)]
    fn lt(self, o: F1) -> M1 {
        M1(self.0 < o.0)
    }
    #[inline(always)]
    fn le(self, o: F1) -> M1 {
        M1(self.0 <= o.0)
    }
    #[inline(always)]
    fn gt(self, o: F1) -> M1 {
        M1(self.0 > o.0)
    }
    #[inline(always)]
    fn eq(self, o: F1) -> M1 {
        M1(self.0 == o.0)
    }
    #[inline(always)]
    fn is_finite(self) -> M1 {
        M1(self.0.is_finite())
    }
}

impl Mask<F1> for M1 {
    #[inline(always)]
    fn select(self, a: F1, b: F1) -> F1 {
        if self.0 { a } else { b }
    }
    #[inline(always)]
    fn pick(self, a: M1, b: M1) -> M1 {
        if self.0 { a } else { b }
    }
    #[inline(always)]
    fn same(self, o: M1) -> M1 {
        M1(self.0 == o.0)
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        u32::from(self.0)
    }
}

impl Narrow<1, F1> for H2 {
    #[inline(always)]
    fn from_halves(lo: F1, hi: F1) -> H2 {
        H2([lo.0 as f32, hi.0 as f32])
    }
    #[inline(always)]
    fn halves(self) -> (F1, F1) {
        (F1(f64::from(self.0[0])), F1(f64::from(self.0[1])))
    }
    #[inline(always)]
    fn swap_halves(self) -> H2 {
        H2([self.0[1], self.0[0]])
    }
    #[inline(always)]
    fn low_both(self) -> H2 {
        H2([self.0[0]; 2])
    }
    #[inline(always)]
    fn high_both(self) -> H2 {
        H2([self.0[1]; 2])
    }
    #[inline(always)]
    fn abs(self) -> H2 {
        H2(self.0.map(f32::abs))
    }
    #[inline(always)]
    fn le_bits(self, o: H2) -> u32 {
        u32::from(self.0[0] <= o.0[0]) | u32::from(self.0[1] <= o.0[1]) << 1
    }
    #[inline(always)]
    fn fma(self, b: H2, c: H2) -> H2 {
        H2([self.0[0].mul_add(b.0[0], c.0[0]), self.0[1].mul_add(b.0[1], c.0[1])])
    }
    #[inline(always)]
    fn sqrt(self) -> H2 {
        H2(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn exp(self) -> H2 {
        super::exp_steps(self)
    }
}

impl ExpLanes for H2 {
    #[inline(always)]
    fn splat_as(self, c: f32) -> H2 {
        H2([c, c])
    }
    #[inline(always)]
    fn mul_add(self, b: H2, c: H2) -> H2 {
        Narrow::fma(self, b, c)
    }
    #[inline(always)]
    fn clamp_to(self, lo: f32, hi: f32) -> H2 {
        H2(self.0.map(|x| min_x86(max_x86(x, lo), hi)))
    }
    #[inline(always)]
    fn pow2_of_bits(self) -> H2 {
        let base = super::expf::ROUND32.to_bits();
        H2(self.0.map(|t| f32::from_bits(t.to_bits().wrapping_sub(base).wrapping_add(127) << 23)))
    }
}

/// `impl $trait for $ty` lane by lane with the operator `$op`.
macro_rules! by_lane {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F1 {
            type Output = F1;
            #[inline(always)]
            fn $method(self, o: F1) -> F1 {
                F1(self.0 $op o.0)
            }
        }
        impl $trait for H2 {
            type Output = H2;
            #[inline(always)]
            fn $method(self, o: H2) -> H2 {
                H2([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
    };
}

by_lane!(Add, add, +);
by_lane!(Sub, sub, -);
by_lane!(Mul, mul, *);
by_lane!(Div, div, /);

impl Neg for F1 {
    type Output = F1;
    #[inline(always)]
    fn neg(self) -> F1 {
        F1(-self.0)
    }
}

super::bit_mask_ops!(M1);
