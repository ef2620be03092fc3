//! SIMD lanes for the packet kernel ([`crate::render::packet`]), which traces N camera rays
//! side by side (lane = ray): one text of the kernel, generic over the lane types here.
//!
//! - [`Lanes`]: N f64 lanes; [`Mask`]: their comparison results; [`Narrow`]: 2N f32 lanes
//!   (two values per ray, for the integrand's f32 part).
//! - [`Isa`]: a token that proves the CPU can run one width's instructions, and makes its
//!   values: [`Scalar`] (N = 1, plain Rust, every CPU), [`Avx2`] (N = 4, AVX2 and FMA),
//!   [`Avx2x2`] (N = 8, pairs of AVX2 registers: [`twice`]) and [`Avx512`] (N = 8,
//!   AVX-512F and FMA). [`path`] finds the widest this CPU has, capped by
//!   `SUNSHAFT_SIMD=scalar|avx2|avx2x2|avx512` in the environment.
//! - [`Avx2f32`] (N = 8, one AVX2 register of f32 lanes: [`avx2f32`]) holds the kernel's
//!   values in f32, twice the lanes a register of the f64 widths; never chosen by itself,
//!   only by `SUNSHAFT_SIMD=avx2f32` (its images agree with the others' to f32 rounding,
//!   not bit for bit).
//!
//! Written by hand because the SIMD crates pick their instructions when they are compiled
//! (`wide` follows the crate's `target-feature` flags, `std::simd` is not stable), while the
//! renderer is one binary that chooses its width at run time. The shape follows the memchr
//! crate's `Vector` trait: thin lane types, tokens, and entry points compiled with
//! `#[target_feature]` into which the generic text inlines.
//!
//! Soundness: the AVX2 and AVX-512 tokens have a private field and one constructor, which
//! returns one only where `is_x86_feature_detected!` found the features; their lane values
//! are made only from a token (the [`Isa`] methods) or from other values of the type. So
//! where a value exists, the CPU has the features, and the operations on it may use the
//! instructions (every `unsafe` block in `avx2.rs` and `avx512.rs` relies on exactly this).
//!
//! Every operation is one IEEE operation, the same at every width, so that the lanes of all
//! widths give the same bits: `fma` is the fused multiply-add (one rounding, as
//! `f64::mul_add`), `min` and `max` return the second operand where either is NaN (as the
//! x86 instructions), and `exp` is one sequence of steps.

#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(target_arch = "x86_64")]
pub mod avx2f32;
#[cfg(target_arch = "x86_64")]
pub mod avx512;
pub mod scalar;
#[cfg(test)]
mod tests;
pub mod twice;

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

pub use scalar::Scalar;
#[cfg(target_arch = "x86_64")]
pub use twice::Avx2x2;
#[cfg(target_arch = "x86_64")]
pub use {avx2::Avx2, avx2f32::Avx2f32, avx512::Avx512};

/// N f64 lanes.
pub trait Lanes<const N: usize>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// The lanes' comparison results.
    type Mask: Mask<Self>;
    /// The lanes, one f64 each.
    fn to_array(self) -> [f64; N];
    /// self·b + c with one rounding (`f64::mul_add`).
    fn fma(self, b: Self, c: Self) -> Self;
    /// The square root (IEEE, correctly rounded).
    fn sqrt(self) -> Self;
    /// |x| (the sign bit cleared).
    fn abs(self) -> Self;
    /// |self| with the sign of `sign` (`f64::copysign`).
    fn copysign(self, sign: Self) -> Self;
    /// The larger lane of each pair; `o` where either is NaN (`f64::max` where `o` is a number).
    fn max(self, o: Self) -> Self;
    /// The smaller lane of each pair; `o` where either is NaN (`f64::min` where `o` is a number).
    fn min(self, o: Self) -> Self;
    /// self < o (false with a NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// self ≤ o (false with a NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// self > o (false with a NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// self = o (false with a NaN).
    fn eq(self, o: Self) -> Self::Mask;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> Self::Mask;
    /// The kernel's bound on Newton's last step, relative to the chord, for a crossing of a
    /// range end to count as found (`render::packet::chord::crossing`): 10⁻¹⁰ in f64 lanes.
    const NEWTON_TOL: f64 = 1e-10;
    /// The margin, relative to the polynomial's size, by which the fold-band test must clear
    /// its rounding (`poly::surely_monotone`): 10⁻¹³ in f64 lanes.
    const MONOTONE_TOL: f64 = 1e-13;
    /// Whether the lanes round too coarsely for the kernel's f64 tolerances (f32 lanes): then
    /// the kernel bounds how far rounding may move each edge root and hands over every lane
    /// where that could change what it finds (a cut that may be on the other side of an end
    /// or of another cut, a discriminant that may have the other sign). In f64 lanes the
    /// roots' rounding is far below the sliver tolerance, 10⁻⁶(1 + s_max), and none of this
    /// is done.
    const COARSE: bool = false;
}

/// Lane masks: each lane set or clear.
pub trait Mask<F>: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// `a` where the mask is set, else `b`.
    fn select(self, a: F, b: F) -> F;
    /// The mask `a` where this one is set, else `b`.
    fn pick(self, a: Self, b: Self) -> Self;
    /// Lane-wise equality of two masks (both set or both clear).
    fn same(self, o: Self) -> Self;
    /// Bit i set where lane i is.
    fn bits(self) -> u32;
}

/// 2N f32 lanes: a low half (lanes 0..N) and a high half (N..2N), each lane of a half for
/// the ray of that lane in `F`.
pub trait Narrow<const N: usize, F>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// `lo` in the low half and `hi` in the high half, each rounded to f32 (as `as f32`).
    fn from_halves(lo: F, hi: F) -> Self;
    /// The low and the high half, widened to f64 (exactly).
    fn halves(self) -> (F, F);
    /// The halves swapped.
    fn swap_halves(self) -> Self;
    /// The low half in both halves.
    fn low_both(self) -> Self;
    /// The high half in both halves.
    fn high_both(self) -> Self;
    /// |x| lane by lane.
    fn abs(self) -> Self;
    /// Bit i set where lane i of `self` ≤ lane i of `o` (false with a NaN).
    fn le_bits(self, o: Self) -> u32;
    /// self·b + c with one rounding (`f32::mul_add`).
    fn fma(self, b: Self, c: Self) -> Self;
    /// The square root (IEEE).
    fn sqrt(self) -> Self;
    /// e^x lane by lane: the steps of [`exp_steps`], the same at every width.
    fn exp(self) -> Self;
}

/// A width's token: it exists only where the CPU runs the width's instructions, and it
/// makes the width's values (the only way to make them from numbers).
pub trait Isa<const N: usize>: Copy {
    /// N f64 lanes.
    type F: Lanes<N>;
    /// 2N f32 lanes.
    type H: Narrow<N, Self::F>;
    /// x in every lane.
    fn splat(self, x: f64) -> Self::F;
    /// The lanes from an array.
    fn load(self, a: [f64; N]) -> Self::F;
    /// The first N of eight f32 lanes (four in each of `a`), widened (exactly).
    fn lanes_f32(self, a: &[glam::Vec4; 2]) -> Self::F;
    /// No lane set.
    fn none(self) -> <Self::F as Lanes<N>>::Mask;
    /// x in every f32 lane.
    fn splat32(self, x: f32) -> Self::H;
    /// `lo` in the low half and `hi` in the high half.
    fn pair32(self, lo: f32, hi: f32) -> Self::H;
}

/// The constants of [`exp_steps`] (and of `integrate::fastexp`, which has the same steps
/// on glam's four lanes).
pub mod expf {
    /// The range exponents are clamped to.
    pub const CLAMP: (f32, f32) = (-87.0, 88.0);
    /// 1.5·2²³: adding it rounds to an integer n and leaves n in the low mantissa bits.
    pub const ROUND32: f32 = 12_582_912.0;
    /// ln 2 in two parts (Cody–Waite): n·LN2_HI is exact for |n| ≤ 127.
    pub const LN2_HI: f32 = 0.693_145_75;
    /// The low part of ln 2.
    pub const LN2_LO: f32 = 1.428_606_8e-6;
    /// The Taylor coefficients of e^r, highest order first (Horner's order).
    pub const TAYLOR: [f32; 8] = [1.0 / 5040.0, 1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
}

/// The steps of e^x on f32 lanes, one text for every width ([`Narrow::exp`]): the clamp,
/// the reduction by ln 2 (x = n ln 2 + r, |r| ≤ ln 2 / 2, n rounded by the 1.5·2²³ trick),
/// the Taylor polynomial to r⁷ by fused steps, and 2^n from t's bits (integer arithmetic,
/// no float-to-integer conversion). `integrate::fastexp::exp_lanes` has the same steps,
/// its polynomial unfused (within 2 ulps of this).
#[inline(always)]
pub fn exp_steps<T: ExpLanes>(x: T) -> T {
    use expf::{CLAMP, LN2_HI, LN2_LO, ROUND32, TAYLOR};
    let s = |c: f32| x.splat_as(c);
    let x = x.clamp_to(CLAMP.0, CLAMP.1);
    let t = x * s(std::f32::consts::LOG2_E) + s(ROUND32);
    let n = t - s(ROUND32);
    let r = (x - n * s(LN2_HI)) - n * s(LN2_LO);
    let mut p = s(TAYLOR[0]);
    for c in &TAYLOR[1..] {
        p = p.mul_add(r, s(*c));
    }
    p * t.pow2_of_bits()
}

/// What [`exp_steps`] needs of an f32 lane type beyond its arithmetic.
pub trait ExpLanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// `c` in every lane (`self`, a value of the type, is the token).
    fn splat_as(self, c: f32) -> Self;
    /// self·b + c with one rounding.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// max(self, lo), then min with hi (the x86 order: a NaN lane becomes lo).
    fn clamp_to(self, lo: f32, hi: f32) -> Self;
    /// The f32 whose bits are ((t.bits − ROUND32.bits + 127) << 23), wrapping (2^n where
    /// t = ROUND32 + n).
    fn pow2_of_bits(self) -> Self;
}

/// The parts of an x86 width's [`Isa`], [`Lanes`], [`Narrow`] and [`ExpLanes`] impls that
/// are one intrinsic per operation (the same text for AVX2 and AVX-512, with that width's
/// intrinsics); the parts whose instructions differ in shape come in the `{ ... }` blocks.
/// To be expanded in a module whose soundness text covers its `unsafe` blocks (an operand
/// or the token proves the CPU has the width's features).
#[cfg(target_arch = "x86_64")]
macro_rules! x86_width {
    (
        $isa:ident, $n:literal, f64: $f:ident, mask: $m:ident, f32: $h:ident,
        pd: [$set1:ident, $load:ident, $store:ident, $fmadd:ident, $sqrt:ident, $max:ident, $min:ident, $cmp:ident],
        ps: [$set1s:ident, $fmadds:ident, $sqrts:ident, $maxs:ident, $mins:ident],
        epi32: [$set1i:ident, $subi:ident, $addi:ident, $slli:ident, $tosi:ident, $fromsi:ident],
        isa { $($isa_items:tt)* }
        lanes { $($lanes_items:tt)* }
        narrow { $($narrow_items:tt)* }
    ) => {
        impl Isa<$n> for $isa {
            type F = $f;
            type H = $h;
            #[inline(always)]
            fn splat(self, x: f64) -> $f {
                $f(unsafe { $set1(x) })
            }
            #[inline(always)]
            fn load(self, a: [f64; $n]) -> $f {
                $f(unsafe { $load(a.as_ptr()) })
            }
            #[inline(always)]
            fn splat32(self, x: f32) -> $h {
                $h(unsafe { $set1s(x) })
            }
            $($isa_items)*
        }

        impl Lanes<$n> for $f {
            type Mask = $m;
            #[inline(always)]
            fn to_array(self) -> [f64; $n] {
                let mut out = [0.0; $n];
                unsafe { $store(out.as_mut_ptr(), self.0) };
                out
            }
            #[inline(always)]
            fn fma(self, b: $f, c: $f) -> $f {
                $f(unsafe { $fmadd(self.0, b.0, c.0) })
            }
            #[inline(always)]
            fn sqrt(self) -> $f {
                $f(unsafe { $sqrt(self.0) })
            }
            #[inline(always)]
            fn max(self, o: $f) -> $f {
                $f(unsafe { $max(self.0, o.0) })
            }
            #[inline(always)]
            fn min(self, o: $f) -> $f {
                $f(unsafe { $min(self.0, o.0) })
            }
            #[inline(always)]
            fn lt(self, o: $f) -> $m {
                $m(unsafe { $cmp::<_CMP_LT_OQ>(self.0, o.0) })
            }
            #[inline(always)]
            fn le(self, o: $f) -> $m {
                $m(unsafe { $cmp::<_CMP_LE_OQ>(self.0, o.0) })
            }
            #[inline(always)]
            fn gt(self, o: $f) -> $m {
                $m(unsafe { $cmp::<_CMP_GT_OQ>(self.0, o.0) })
            }
            #[inline(always)]
            fn eq(self, o: $f) -> $m {
                $m(unsafe { $cmp::<_CMP_EQ_OQ>(self.0, o.0) })
            }
            #[inline(always)]
            fn is_finite(self) -> $m {
                self.abs().lt($f(unsafe { $set1(f64::INFINITY) }))
            }
            $($lanes_items)*
        }

        impl Narrow<$n, $f> for $h {
            #[inline(always)]
            fn fma(self, b: $h, c: $h) -> $h {
                $h(unsafe { $fmadds(self.0, b.0, c.0) })
            }
            #[inline(always)]
            fn sqrt(self) -> $h {
                $h(unsafe { $sqrts(self.0) })
            }
            #[inline(always)]
            fn exp(self) -> $h {
                super::exp_steps(self)
            }
            $($narrow_items)*
        }

        impl ExpLanes for $h {
            #[inline(always)]
            fn splat_as(self, c: f32) -> $h {
                $h(unsafe { $set1s(c) })
            }
            #[inline(always)]
            fn mul_add(self, b: $h, c: $h) -> $h {
                Narrow::fma(self, b, c)
            }
            #[inline(always)]
            fn clamp_to(self, lo: f32, hi: f32) -> $h {
                $h(unsafe { $mins($maxs(self.0, $set1s(lo)), $set1s(hi)) })
            }
            #[inline(always)]
            fn pow2_of_bits(self) -> $h {
                unsafe {
                    let bits = $subi($tosi(self.0), $set1i(super::expf::ROUND32.to_bits() as i32));
                    $h($fromsi($slli::<23>($addi(bits, $set1i(127)))))
                }
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
use x86_width;

/// `impl $trait for $ty` by the one intrinsic `$intrinsic` on the lanes (`$ty` an x86
/// lane type: see its module's soundness text for the `unsafe`).
#[cfg(target_arch = "x86_64")]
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
#[cfg(target_arch = "x86_64")]
use binary;

/// `&`, `|` and `!` of a mask type that wraps plain bits (`bool` or an integer).
macro_rules! bit_mask_ops {
    ($ty:ident) => {
        impl std::ops::BitAnd for $ty {
            type Output = $ty;
            #[inline(always)]
            fn bitand(self, o: $ty) -> $ty {
                $ty(self.0 & o.0)
            }
        }
        impl std::ops::BitOr for $ty {
            type Output = $ty;
            #[inline(always)]
            fn bitor(self, o: $ty) -> $ty {
                $ty(self.0 | o.0)
            }
        }
        impl std::ops::Not for $ty {
            type Output = $ty;
            #[inline(always)]
            fn not(self) -> $ty {
                $ty(!self.0)
            }
        }
    };
}
use bit_mask_ops;

/// The SIMD path the renderer takes: the widest this CPU has, or the one `SUNSHAFT_SIMD`
/// asks for.
#[derive(Debug, Clone, Copy)]
pub enum Path {
    /// One ray at a time, plain Rust (every CPU).
    Scalar(Scalar),
    /// Four rays, AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    Avx2(Avx2),
    /// Eight rays, AVX2 and FMA, the kernel in f32 lanes ([`avx2f32`]).
    #[cfg(target_arch = "x86_64")]
    Avx2f32(Avx2f32),
    /// Eight rays, AVX2 and FMA: pairs of four-lane registers ([`twice`]).
    #[cfg(target_arch = "x86_64")]
    Avx2x2(Avx2x2),
    /// Eight rays, AVX-512F and FMA.
    #[cfg(target_arch = "x86_64")]
    Avx512(Avx512),
}

impl Path {
    /// Rays per packet.
    pub fn lanes(self) -> usize {
        match self {
            Path::Scalar(_) => 1,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2(_) => 4,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2f32(_) => 8,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2x2(_) => 8,
            #[cfg(target_arch = "x86_64")]
            Path::Avx512(_) => 8,
        }
    }

    /// Whether the kernel's lanes are coarse (f32: [`Lanes::COARSE`]): its stretches then
    /// agree with the general path to f32 rounding, not to 10⁻⁹, and with no other width
    /// bit for bit.
    pub fn coarse(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Path::Avx2f32(_) => true,
            _ => false,
        }
    }

    /// The name `SUNSHAFT_SIMD` takes.
    pub fn name(self) -> &'static str {
        match self {
            Path::Scalar(_) => "scalar",
            #[cfg(target_arch = "x86_64")]
            Path::Avx2(_) => "avx2",
            #[cfg(target_arch = "x86_64")]
            Path::Avx2f32(_) => "avx2f32",
            #[cfg(target_arch = "x86_64")]
            Path::Avx2x2(_) => "avx2x2",
            #[cfg(target_arch = "x86_64")]
            Path::Avx512(_) => "avx512",
        }
    }

    /// The AVX2 token, where the path is AVX2 or wider (for the hierarchy's box tests).
    #[cfg(target_arch = "x86_64")]
    pub fn avx2(self) -> Option<Avx2> {
        match self {
            Path::Scalar(_) => None,
            Path::Avx2(t) => Some(t),
            Path::Avx2f32(t) => Some(t.0),
            Path::Avx2x2(t) => Some(t.0),
            Path::Avx512(t) => Some(t.avx2()),
        }
    }

    /// Every path this CPU has, narrowest first (for the tests).
    pub fn available() -> Vec<Path> {
        let mut v = vec![Path::Scalar(Scalar)];
        #[cfg(target_arch = "x86_64")]
        {
            v.extend(Avx2::detect().map(Path::Avx2));
            v.extend(Avx2::detect().map(|t| Path::Avx2f32(Avx2f32(t))));
            v.extend(Avx2::detect().map(|t| Path::Avx2x2(twice::Twice(t, t))));
            v.extend(Avx512::detect().map(Path::Avx512));
        }
        v
    }
}

/// The path for this run: the widest this CPU has, at most the one named by
/// `SUNSHAFT_SIMD` (`scalar`, `avx2`, `avx2x2` or `avx512`; `none` is `scalar`; `avx2f32`, the
/// f32 lanes, only when named), found once. A name
/// this CPU lacks, or one not in the list, gets a warning on stderr and the widest path.
pub fn path() -> Path {
    static PATH: std::sync::OnceLock<Path> = std::sync::OnceLock::new();
    *PATH.get_or_init(|| {
        let want = std::env::var("SUNSHAFT_SIMD").unwrap_or_default();
        let (path, warning) = choose(&want, &Path::available());
        if let Some(w) = warning {
            eprintln!("warning: {w}");
        }
        path
    })
}

/// [`path`]'s choice for `SUNSHAFT_SIMD=want` among the `available` paths (narrowest
/// first), and what to warn of.
fn choose(want: &str, available: &[Path]) -> (Path, Option<String>) {
    let widest = available[available.len() - 1];
    let want = if want == "none" { "scalar" } else { want };
    if want.is_empty() {
        return (widest, None);
    }
    if let Some(p) = available.iter().find(|p| p.name() == want) {
        return (*p, None);
    }
    let why = if ["scalar", "avx2", "avx2f32", "avx2x2", "avx512"].contains(&want) {
        format!("SUNSHAFT_SIMD={want}: this CPU lacks its instructions; using {}", widest.name())
    } else {
        format!("SUNSHAFT_SIMD={want} is not one of scalar, avx2, avx2f32, avx2x2, avx512; using {}", widest.name())
    };
    (widest, Some(why))
}
