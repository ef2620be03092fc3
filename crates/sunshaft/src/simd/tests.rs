//! Every width's lanes against the plain f64 and f32 operations, bit for bit, NaN and signed
//! zeros included: the property that makes the kernel's lanes agree across widths.

use super::*;

/// Says on stderr, past the test harness's capture, that a test skipped a width.
pub(crate) fn skipped(what: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "SKIPPED: {what}");
}

/// Runs `check` on every width, saying which this CPU lacks.
fn on_every_width(check: &dyn Fn(Path)) {
    let have = Path::available();
    for name in ["scalar", "avx2", "avx2f32", "avx2x2", "avx512"] {
        match have.iter().find(|p| p.name() == name) {
            Some(&p) => check(p),
            None => skipped(&format!("no {name} on this CPU: its lanes are not tested here")),
        }
    }
}

#[test]
fn lanes_match_scalar_operations() {
    on_every_width(&|p| match p {
        Path::Scalar(t) => check(t),
        #[cfg(target_arch = "x86_64")]
        Path::Avx2(t) => check(t),
        #[cfg(target_arch = "x86_64")]
        Path::Avx2f32(t) => check(t),
        #[cfg(target_arch = "x86_64")]
        Path::Avx2x2(t) => check(t),
        #[cfg(target_arch = "x86_64")]
        Path::Avx512(t) => check(t),
    });
}

/// The x86 `max`/`min`: the second operand unless the first is larger/smaller.
fn max_x86(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}
fn min_x86(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// The lanes' operations against the plain ones at the lanes' precision: f64, or f32 for
/// the coarse lanes ([`Lanes::COARSE`], whose inputs are rounded to f32 first; their sums,
/// products, quotients and square roots are then the f64 results rounded once more, which
/// for f32 operands is the correctly rounded f32 result, 53 ≥ 2·24 + 2).
fn check<const N: usize, I: Isa<N>>(isa: I) {
    let coarse = <I::F as Lanes<N>>::COARSE;
    let q = |x: f64| if coarse { f64::from(x as f32) } else { x };
    let fused = |x: f64, y: f64, z: f64| {
        if coarse { f64::from((x as f32).mul_add(y as f32, z as f32)) } else { x.mul_add(y, z) }
    };
    let xs = [1.5, -0.0, 0.0, -2.25, f64::NAN, f64::INFINITY, 3e-300, -7.0, 0.1];
    let lanes = |k: usize| std::array::from_fn::<f64, N, _>(|i| q(xs[(k + i) % xs.len()]));
    let all = (1u32 << N) - 1;
    for i in 0..xs.len() {
        let (a, b, c) = (lanes(i), lanes(i + 3), lanes(i + 5));
        let (fa, fb, fc) = (isa.load(a), isa.load(b), isa.load(c));
        let same = |v: I::F, want: &dyn Fn(usize) -> f64, what: &str| {
            let v = v.to_array();
            for k in 0..N {
                assert_eq!(v[k].to_bits(), q(want(k)).to_bits(), "{what}({}, {}) lane {k} of {N}", a[k], b[k]);
            }
        };
        same(fa + fb, &|k| a[k] + b[k], "add");
        same(fa - fb, &|k| a[k] - b[k], "sub");
        same(fa * fb, &|k| a[k] * b[k], "mul");
        same(fa / fb, &|k| a[k] / b[k], "div");
        same(-fa, &|k| -a[k], "neg");
        same(fa.abs(), &|k| a[k].abs(), "abs");
        same(fa.copysign(fb), &|k| a[k].copysign(b[k]), "copysign");
        same(fa.fma(fb, fc), &|k| fused(a[k], b[k], c[k]), "fma");
        same(isa.splat(0.1).fma(fa, isa.splat(1.0 / 3.0)), &|k| fused(q(0.1), a[k], q(1.0 / 3.0)), "fma");
        same(fa.max(fb), &|k| max_x86(a[k], b[k]), "max");
        same(fa.min(fb), &|k| min_x86(a[k], b[k]), "min");
        same(fa.sqrt(), &|k| a[k].sqrt(), "sqrt");
        let bits = |f: &dyn Fn(usize) -> bool| (0..N).fold(0, |m, k| m | u32::from(f(k)) << k);
        assert_eq!(fa.lt(fb).bits(), bits(&|k| a[k] < b[k]));
        assert_eq!(fa.le(fb).bits(), bits(&|k| a[k] <= b[k]));
        assert_eq!(fa.gt(fb).bits(), bits(&|k| a[k] > b[k]));
        assert_eq!(fa.eq(fb).bits(), bits(&|k| a[k] == b[k]));
        assert_eq!(fa.is_finite().bits(), bits(&|k| a[k].is_finite()));
        let m = fa.lt(fb);
        same(m.select(fa, fb), &|k| if a[k] < b[k] { a[k] } else { b[k] }, "select");
        assert_eq!((!m).bits(), all & !m.bits());
        assert_eq!((m & fa.le(fb)).bits(), m.bits() & fa.le(fb).bits());
        assert_eq!((m | fb.lt(fa)).bits(), m.bits() | fb.lt(fa).bits());
        assert_eq!(m.same(fa.le(fb)).bits(), all & !(m.bits() ^ fa.le(fb).bits()));
        assert_eq!(m.pick(fa.le(fb), isa.none()).bits(), m.bits() & fa.le(fb).bits());
        assert_eq!(isa.none().bits(), 0);
        // The f32 lanes: rounding and widening as `as`, the halves moved as named.
        let h = I::H::from_halves(fa, fb);
        let f32s = |v: I::F| v.to_array().map(|x| (x as f32).to_bits());
        let (lo, hi) = h.halves();
        assert_eq!((f32s(lo), f32s(hi)), (a.map(|x| (x as f32).to_bits()), b.map(|x| (x as f32).to_bits())));
        let (l2, h2) = h.swap_halves().halves();
        assert_eq!((f32s(l2), f32s(h2)), (f32s(hi), f32s(lo)));
        assert_eq!(f32s(h.low_both().halves().1), f32s(lo));
        assert_eq!(f32s(h.high_both().halves().0), f32s(hi));
        let narrow = |v: I::H| {
            let (l, h) = v.halves();
            [l.to_array(), h.to_array()].concat().iter().map(|&x| (x as f32).to_bits()).collect::<Vec<_>>()
        };
        let a32: Vec<f32> = [a, b].concat().iter().map(|&x| x as f32).collect();
        let c32: Vec<f32> = [c, a].concat().iter().map(|&x| x as f32).collect();
        let hc = I::H::from_halves(fc, fa);
        let want =
            |f: &dyn Fn(f32, f32) -> f32| a32.iter().zip(&c32).map(|(&x, &y)| f(x, y).to_bits()).collect::<Vec<_>>();
        assert_eq!(narrow(h + hc), want(&|x, y| x + y));
        assert_eq!(narrow(h - hc), want(&|x, y| x - y));
        assert_eq!(narrow(h * hc), want(&|x, y| x * y));
        assert_eq!(narrow(h / hc), want(&|x, y| x / y));
        assert_eq!(narrow(h.fma(hc, h)), want(&|x, y| x.mul_add(y, x)));
        assert_eq!(narrow(h.abs()), want(&|x, _| x.abs()));
        assert_eq!(narrow(h.sqrt()), want(&|x, _| x.sqrt()));
        let le = a32.iter().zip(&c32).enumerate().fold(0, |m, (k, (x, y))| m | u32::from(x <= y) << k);
        assert_eq!(h.le_bits(hc), le);
        assert_eq!(
            narrow(isa.pair32(1.5, -2.0)),
            [[1.5f32; N], [-2.0; N]].concat().into_iter().map(f32::to_bits).collect::<Vec<_>>()
        );
        assert_eq!(narrow(isa.splat32(0.25)), vec![0.25f32.to_bits(); 2 * N]);
    }
    // exp: the same bits as the one-lane steps, and within its error bound of e^x.
    for k in 0..2000 {
        let x = -90.0 + 0.0451 * k as f64;
        let lo: [f64; N] = std::array::from_fn(|i| x * (1.0 - 0.3 * i as f64) + 0.01 * i as f64);
        let hi: [f64; N] = std::array::from_fn(|i| -x * 1e-3 * i as f64 + 0.5);
        let (ea, eb) = I::H::from_halves(isa.load(lo), isa.load(hi)).exp().halves();
        for (got, from) in [(ea, lo), (eb, hi)] {
            for (g, x) in got.to_array().iter().zip(from) {
                let one = scalar::Scalar.load([x]);
                let single = <scalar::H2 as Narrow<1, _>>::from_halves(one, one).exp().halves().0.to_array()[0];
                assert_eq!(g.to_bits(), single.to_bits(), "exp({x}): {N} lanes and one");
                // The error bound of `integrate::fastexp::exp_rgb` (the rounding of x to f32 and
                // the polynomial), against the C library's exp in f64.
                let (xf, want) = (f64::from(x as f32), f64::from(x as f32).clamp(-87.0, 88.0).exp());
                assert!((g - want).abs() <= want * (3e-7 + xf.abs() * 6e-8), "exp({x}) = {g}, not {want}");
            }
        }
    }
    let f = [glam::Vec4::new(0.5, 1.5, 2.5, 3.5), glam::Vec4::new(4.5, 5.5, 6.5, 7.5)];
    let want: [f64; N] = std::array::from_fn(|i| 0.5 + i as f64);
    assert_eq!(isa.lanes_f32(&f).to_array(), want);
}

#[test]
fn simd_path_choice() {
    let only = [Path::Scalar(Scalar)];
    assert_eq!(choose("", &only).0.name(), "scalar");
    assert!(choose("", &only).1.is_none());
    assert_eq!(choose("none", &only).0.name(), "scalar");
    let (p, why) = choose("avx512", &only);
    assert_eq!(p.name(), "scalar");
    assert!(why.unwrap().contains("lacks"));
    let (_, why) = choose("sse9", &only);
    assert!(why.unwrap().contains("not one of"));
    let all = Path::available();
    for p in &all {
        assert_eq!(choose(p.name(), &all).0.name(), p.name());
    }
}
