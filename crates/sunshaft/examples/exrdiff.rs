//! Compares two float EXR images: the largest difference relative to the brighter image's
//! peak, and the largest per-channel relative difference among values above 1% of it.
//! `cargo run --release --example exrdiff -- a.exr b.exr`
use std::path::Path;
use sunshaft::output::exr::read_exr;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = &args[..] else {
        eprintln!("usage: exrdiff A.exr B.exr");
        std::process::exit(2);
    };
    let (a, b) = match (read_exr(Path::new(a)), read_exr(Path::new(b))) {
        (Ok((a, _)), Ok((b, _))) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("exrdiff: {e}");
            std::process::exit(1);
        }
    };
    if (a.width, a.height) != (b.width, b.height) {
        eprintln!("exrdiff: sizes differ");
        std::process::exit(1);
    }
    let peak = a.pixels.iter().flat_map(|p| p.iter()).fold(0f32, |m, &v| m.max(v)) as f64;
    let (mut abs, mut rel, mut sum_a, mut sum_b) = (0f64, 0f64, 0f64, 0f64);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, y) = (p[c] as f64, q[c] as f64);
            sum_a += x;
            sum_b += y;
            abs = abs.max((x - y).abs() / peak);
            if x > 0.01 * peak {
                rel = rel.max((x - y).abs() / x);
            }
        }
    }
    println!("peak {peak:.4e}; max diff {abs:.2e} of peak; max relative {rel:.2e}; sums {sum_a:.6e} vs {sum_b:.6e}");
}
