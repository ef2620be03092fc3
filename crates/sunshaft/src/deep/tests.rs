use super::*;

fn samples(stretches: &[Stretch], max: usize) -> Vec<Sample> {
    let (mut scratch, mut out) = (Scratch::default(), Vec::new());
    bin(stretches, max, &mut scratch, &mut out);
    out
}

fn grey(z0: f64, z1: f64, v: f64) -> Stretch {
    Stretch { z0, z1, rgb: [v; 3] }
}

/// The light in front of `z` if every stretch's light is spread evenly over its depth.
fn even_holdout(stretches: &[Stretch], z: f64) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for s in stretches {
        let f = if s.z1 <= z {
            1.0
        } else if s.z0 >= z {
            0.0
        } else {
            (z - s.z0) / (s.z1 - s.z0)
        };
        for (total, &c) in sum.iter_mut().zip(&s.rgb) {
            *total += f * c;
        }
    }
    sum
}

/// Random stretches: a small LCG, so the test is the same every run.
fn random_stretches(seed: u64, n: usize) -> Vec<Stretch> {
    let mut x = seed;
    let mut next = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let z0 = 20.0 * next();
            let len = if next() < 0.05 { 0.0 } else { 3.0 * next() };
            Stretch { z0, z1: z0 + len, rgb: [next(), 0.5 * next(), 0.1 * next()] }
        })
        .collect()
}

#[test]
fn overlapping_stretches_by_hand() {
    // [0, 2] with 2 and [1, 3] with 4: densities 1 and 2.
    let s = [grey(0.0, 2.0, 2.0), grey(1.0, 3.0, 4.0)];
    let all = samples(&s, 0);
    let got: Vec<(f32, f32, f32)> = all.iter().map(|s| (s.z, s.z_back, s.rgb[0])).collect();
    assert_eq!(got, [(0.0, 1.0, 1.0), (1.0, 2.0, 3.0), (2.0, 3.0, 2.0)]);
    // Two bins: the light is 6, the first bin closes at the first of the 16 bucket edges
    // (3/16 apart) where 3 is reached: at 9·3/16 = 1.6875, with 1 + 3·0.6875 = 3.0625.
    let two: Vec<(f32, f32, f32)> = samples(&s, 2).iter().map(|s| (s.z, s.z_back, s.rgb[0])).collect();
    assert_eq!(two, [(0.0, 1.6875, 3.0625), (1.6875, 3.0, 2.9375)]);
    let one: Vec<(f32, f32, f32)> = samples(&s, 1).iter().map(|s| (s.z, s.z_back, s.rgb[0])).collect();
    assert_eq!(one, [(0.0, 3.0, 6.0)]);
    // A gap of no light is no sample.
    let gap = samples(&[grey(0.0, 1.0, 1.0), grey(5.0, 6.0, 1.0)], 0);
    assert_eq!(gap.len(), 2);
    assert_eq!((gap[0].z_back, gap[1].z), (1.0, 5.0));
    // A stretch of no depth is a sample of no depth; two at one depth are one.
    let point = samples(&[grey(2.0, 2.0, 1.0), grey(2.0, 2.0, 0.5), grey(1.0, 3.0, 2.0)], 0);
    let got: Vec<(f32, f32, f32)> = point.iter().map(|s| (s.z, s.z_back, s.rgb[0])).collect();
    assert_eq!(got, [(1.0, 2.0, 1.0), (2.0, 2.0, 1.5), (2.0, 3.0, 1.0)]);
    assert!(samples(&[], 8).is_empty());
}

#[test]
fn samples_are_sorted_disjoint_and_flatten_to_the_pixel() {
    for seed in 0..200 {
        let s = random_stretches(seed, 1 + (seed as usize * 7) % 300);
        let want: [f64; 3] = s.iter().fold([0.0; 3], |a, s| std::array::from_fn(|c| a[c] + s.rgb[c]));
        for max in [0, 1, 2, 8, 16] {
            let out = samples(&s, max);
            assert!(max == 0 || out.len() <= max, "seed {seed}: {} samples > {max}", out.len());
            for w in out.windows(2) {
                assert!(w[0].z_back <= w[1].z, "seed {seed}, max {max}: overlap {:?} {:?}", w[0], w[1]);
            }
            assert!(out.iter().all(|s| s.z <= s.z_back));
            let flat = flatten(&out);
            for c in 0..3 {
                assert!(
                    (flat[c] - want[c]).abs() <= 1e-6 * want[c].max(1.0),
                    "seed {seed}, max {max}: {flat:?} vs {want:?}"
                );
            }
        }
    }
}

#[test]
fn a_holdout_is_exact_unmerged_and_within_a_bin_merged() {
    for seed in 0..100 {
        let s = random_stretches(1000 + seed, 150);
        let total: f64 = s.iter().map(|s| s.rgb.iter().sum::<f64>()).sum();
        let all = samples(&s, 0);
        let largest = all.iter().map(|s| s.rgb.iter().map(|&c| f64::from(c)).sum::<f64>()).fold(0.0, f64::max);
        for k in 0..=40 {
            let z = -1.0 + 24.0 * k as f64 / 40.0;
            let want = even_holdout(&s, z);
            let got = holdout(&all, z);
            for c in 0..3 {
                assert!((got[c] - want[c]).abs() <= 1e-5 * total, "seed {seed} z {z}: {got:?} vs {want:?}");
            }
            for max in [4, 8, 16] {
                let merged = samples(&s, max);
                let got = holdout(&merged, z);
                let off: f64 = (0..3).map(|c| (got[c] - want[c]).abs()).sum();
                // Off by at most the light of the bin that straddles z ...
                let straddling: f64 = merged
                    .iter()
                    .filter(|m| f64::from(m.z) < z && z < f64::from(m.z_back))
                    .map(|m| m.rgb.iter().map(|&c| f64::from(c)).sum::<f64>())
                    .sum();
                assert!(off <= straddling + 1e-5 * total, "seed {seed}, max {max}, z {z}: off by {off} > {straddling}");
                // ... and each bin is about a 1/max share (and one bucket, 1/(8·max) of the
                // depth, or the largest interval, over it).
                for m in &merged {
                    let light: f64 = m.rgb.iter().map(|&c| f64::from(c)).sum();
                    assert!(
                        light <= 1.6 * total / max as f64 + largest,
                        "seed {seed}, max {max}: a bin of {light} of {total}"
                    );
                }
            }
        }
    }
}

/// A stretch of no depth just past a bucket edge, or at the top of the range, and stretches
/// whose ends lie within a rounding of an edge: no light lost or made, none negative, and no
/// sample that begins after it ends (the edge after a stretch's bucket is clamped to it).
#[test]
fn stretches_at_bucket_edges_keep_their_light() {
    let (lo, hi) = (1.783, 7.957);
    let width = (hi - lo) / 16.0;
    let mut cases = vec![vec![grey(lo, hi, 1.0), grey(hi, hi, 0.5)], vec![grey(lo, hi, 1.0), grey(lo, lo, 0.25)]];
    for b in 1..16 {
        let edge = lo + b as f64 * width;
        for z in [edge.next_down(), edge, edge.next_up()] {
            cases.push(vec![
                grey(lo, hi, 1.0),
                grey(z, z, 0.5),
                grey(z, z + 0.3 * width, 0.5),
                grey(z - 0.2 * width, z, 0.5),
            ]);
        }
    }
    for (k, s) in cases.iter().enumerate() {
        let want: f64 = s.iter().map(|s| s.rgb[0]).sum();
        let (mut scratch, mut out) = (Scratch::default(), Vec::new());
        bin_within(s, (lo, hi), 2, &mut scratch, &mut out);
        let got = flatten(&out)[0];
        assert!((got - want).abs() <= 1e-6 * want, "case {k}: {got} of {want}: {out:?}");
        for x in &out {
            assert!(x.rgb.iter().all(|&c| c >= 0.0) && x.z <= x.z_back, "case {k}: {x:?}");
        }
    }
}
