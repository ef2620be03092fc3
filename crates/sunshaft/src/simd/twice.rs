//! Two values of one width side by side as one of twice the lanes ([`Twice`]): the AVX2
//! path's eight rays a packet in pairs of four-lane registers ([`Avx2x2`]).
//!
//! Every operation is the narrower width's, on each half: the lanes do the same IEEE
//! operations as at every other width, so they give the same bits. What the pairing buys is
//! the packet: eight rays share one walk of the candidate list, one box test of eight lanes
//! and one broadcast of each beam's data, and the two halves' chains of dependent
//! operations (square roots and divisions among them) run side by side.
//!
//! Lane order: lanes 0..N/2 are the first half's, N/2..N the second's. In the f32 lanes
//! ([`Narrow`]) each half holds its own low and high halves, so the pair's low half (its
//! first N lanes) is spread over both; `le_bits` puts the bits back in the pair's order.

use super::{Isa, Lanes, Mask, Narrow};
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Two values of a width, or its token twice: one of twice the lanes.
#[derive(Clone, Copy, Debug)]
pub struct Twice<T>(pub T, pub T);

/// The AVX2 path at eight rays a packet: pairs of AVX2 registers.
#[cfg(target_arch = "x86_64")]
pub type Avx2x2 = Twice<super::Avx2>;

macro_rules! halves_op {
    ($trait:ident, $method:ident) => {
        impl<T: $trait<Output = T>> $trait for Twice<T> {
            type Output = Twice<T>;
            #[inline(always)]
            fn $method(self, o: Twice<T>) -> Twice<T> {
                Twice(self.0.$method(o.0), self.1.$method(o.1))
            }
        }
    };
}
halves_op!(Add, add);
halves_op!(Sub, sub);
halves_op!(Mul, mul);
halves_op!(Div, div);
halves_op!(BitAnd, bitand);
halves_op!(BitOr, bitor);

impl<T: Neg<Output = T>> Neg for Twice<T> {
    type Output = Twice<T>;
    #[inline(always)]
    fn neg(self) -> Twice<T> {
        Twice(-self.0, -self.1)
    }
}

impl<T: Not<Output = T>> Not for Twice<T> {
    type Output = Twice<T>;
    #[inline(always)]
    fn not(self) -> Twice<T> {
        Twice(!self.0, !self.1)
    }
}

/// `Lanes`, `Mask`, `Narrow` and `Isa` at 2·`$half` lanes from those at `$half` (four: the
/// f32 lanes' `lanes_f32` reads one vector per half).
macro_rules! twice_of {
    ($half:literal, $n:literal) => {
        impl<F: Lanes<$half>> Lanes<$n> for Twice<F> {
            type Mask = Twice<F::Mask>;
            #[inline(always)]
            fn to_array(self) -> [f64; $n] {
                let (a, b) = (self.0.to_array(), self.1.to_array());
                std::array::from_fn(|i| if i < $half { a[i] } else { b[i - $half] })
            }
            #[inline(always)]
            fn fma(self, b: Self, c: Self) -> Self {
                Twice(self.0.fma(b.0, c.0), self.1.fma(b.1, c.1))
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                Twice(self.0.sqrt(), self.1.sqrt())
            }
            #[inline(always)]
            fn abs(self) -> Self {
                Twice(self.0.abs(), self.1.abs())
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                Twice(self.0.copysign(sign.0), self.1.copysign(sign.1))
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                Twice(self.0.max(o.0), self.1.max(o.1))
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                Twice(self.0.min(o.0), self.1.min(o.1))
            }
            #[inline(always)]
            fn lt(self, o: Self) -> Self::Mask {
                Twice(self.0.lt(o.0), self.1.lt(o.1))
            }
            #[inline(always)]
            fn le(self, o: Self) -> Self::Mask {
                Twice(self.0.le(o.0), self.1.le(o.1))
            }
            #[inline(always)]
            fn gt(self, o: Self) -> Self::Mask {
                Twice(self.0.gt(o.0), self.1.gt(o.1))
            }
            #[inline(always)]
            fn eq(self, o: Self) -> Self::Mask {
                Twice(self.0.eq(o.0), self.1.eq(o.1))
            }
            #[inline(always)]
            fn is_finite(self) -> Self::Mask {
                Twice(self.0.is_finite(), self.1.is_finite())
            }
        }

        impl<F: Lanes<$half>> Mask<Twice<F>> for Twice<F::Mask> {
            #[inline(always)]
            fn select(self, a: Twice<F>, b: Twice<F>) -> Twice<F> {
                Twice(self.0.select(a.0, b.0), self.1.select(a.1, b.1))
            }
            #[inline(always)]
            fn pick(self, a: Self, b: Self) -> Self {
                Twice(self.0.pick(a.0, b.0), self.1.pick(a.1, b.1))
            }
            #[inline(always)]
            fn same(self, o: Self) -> Self {
                Twice(self.0.same(o.0), self.1.same(o.1))
            }
            #[inline(always)]
            fn bits(self) -> u32 {
                self.0.bits() | self.1.bits() << $half
            }
        }

        impl<F: Lanes<$half>, H: Narrow<$half, F>> Narrow<$n, Twice<F>> for Twice<H> {
            #[inline(always)]
            fn from_halves(lo: Twice<F>, hi: Twice<F>) -> Self {
                Twice(H::from_halves(lo.0, hi.0), H::from_halves(lo.1, hi.1))
            }
            #[inline(always)]
            fn halves(self) -> (Twice<F>, Twice<F>) {
                let ((a0, b0), (a1, b1)) = (self.0.halves(), self.1.halves());
                (Twice(a0, a1), Twice(b0, b1))
            }
            #[inline(always)]
            fn swap_halves(self) -> Self {
                Twice(self.0.swap_halves(), self.1.swap_halves())
            }
            #[inline(always)]
            fn low_both(self) -> Self {
                Twice(self.0.low_both(), self.1.low_both())
            }
            #[inline(always)]
            fn high_both(self) -> Self {
                Twice(self.0.high_both(), self.1.high_both())
            }
            #[inline(always)]
            fn abs(self) -> Self {
                Twice(self.0.abs(), self.1.abs())
            }
            #[inline(always)]
            fn le_bits(self, o: Self) -> u32 {
                // Each half's bits: its low half's lanes, then its high half's.
                let (a, b, m) = (self.0.le_bits(o.0), self.1.le_bits(o.1), (1u32 << $half) - 1);
                (a & m) | (b & m) << $half | (a >> $half) << (2 * $half) | (b >> $half) << (3 * $half)
            }
            #[inline(always)]
            fn fma(self, b: Self, c: Self) -> Self {
                Twice(self.0.fma(b.0, c.0), self.1.fma(b.1, c.1))
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                Twice(self.0.sqrt(), self.1.sqrt())
            }
            #[inline(always)]
            fn exp(self) -> Self {
                Twice(self.0.exp(), self.1.exp())
            }
        }

        impl<I: Isa<$half>> Isa<$n> for Twice<I> {
            type F = Twice<I::F>;
            type H = Twice<I::H>;
            #[inline(always)]
            fn splat(self, x: f64) -> Self::F {
                Twice(self.0.splat(x), self.1.splat(x))
            }
            #[inline(always)]
            fn load(self, a: [f64; $n]) -> Self::F {
                let half = |k: usize| std::array::from_fn(|i| a[k * $half + i]);
                Twice(self.0.load(half(0)), self.1.load(half(1)))
            }
            #[inline(always)]
            fn lanes_f32(self, a: &[glam::Vec4; 2]) -> Self::F {
                // A four-lane width reads a[0]: the first half takes a[0]'s four lanes,
                // the second a[1]'s.
                Twice(self.0.lanes_f32(a), self.1.lanes_f32(&[a[1], a[1]]))
            }
            #[inline(always)]
            fn none(self) -> <Self::F as Lanes<$n>>::Mask {
                Twice(self.0.none(), self.1.none())
            }
            #[inline(always)]
            fn splat32(self, x: f32) -> Self::H {
                Twice(self.0.splat32(x), self.1.splat32(x))
            }
            #[inline(always)]
            fn pair32(self, lo: f32, hi: f32) -> Self::H {
                Twice(self.0.pair32(lo, hi), self.1.pair32(lo, hi))
            }
        }
    };
}
twice_of!(4, 8);
