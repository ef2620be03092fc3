//! `sunshaft bench`: the project's benchmark — the production frame, the side-by-side ratio
//! against the thesis's own method, and how the cost scales. Prints a report; BENCHMARKS.md
//! records its numbers.

use anyhow::Result;
use std::time::Instant;
use sunshaft::render::{RayTotals, render_with_totals};
use sunshaft::scene::{Scene, file};

/// Benchmark the renderer: the production frame (a 131,072-triangle FFT ocean at 1920×1080,
/// camera 12 m down looking 30° up toward the sun at 60°), the thesis's brute-force secant
/// method against the BVH on a reduced scene, and the scaling with triangles and pixels.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Render the production frame at 1/STRIDE of its width and height (same view) and
    /// extrapolate its time by STRIDE², for a quick run.
    #[arg(long, default_value_t = 1)]
    pub stride: usize,
    /// Which parts to run.
    #[arg(long, value_delimiter = ',', default_value = "production,preview,ratio,scaling,deep")]
    pub parts: Vec<String>,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Ocean grids (N for N×N cells, 2N² triangles) of the side-by-side ratio, each at
    /// 320×180: 64 is a small surface, 256 the production frame's own (its brute force takes
    /// minutes; BENCHMARKS.md gives measured times).
    #[arg(long, value_delimiter = ',', default_value = "64,128,256")]
    pub grids: Vec<usize>,
    /// Rounds of the deep part: each renders the flat frame and then each deep one, so that
    /// flat and deep interleave; the rows give medians, "×flat" the median of the rounds'
    /// ratios (on a noisy machine, one round's ratio is off by several percent).
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
}

/// The production frame (BENCHMARKS.md), as overrides of the default scene.
fn production(model: &str, width: usize, height: usize) -> Vec<String> {
    let mut o = vec![
        "surface.ocean.resolution=256".to_string(),
        "surface.ocean.size=64".into(),
        "surface.ocean.tiles=[1, 1]".into(),
        "surface.ocean.wind_speed=8".into(),
        "sun.elevation_deg=60".into(),
        "sun.azimuth_deg=0".into(),
        "camera.position=[0, -12, 0]".into(),
        // 30° up toward −z, the sun side.
        "camera.look_at=[0, -11.5, -0.8660254037844386]".into(),
        "camera.vertical_fov_deg=50".into(),
        "camera.spp=1".into(),
    ];
    o.push(format!("camera.width={width}"));
    o.push(format!("camera.height={height}"));
    o.push(format!("water.model={model}"));
    o
}

/// One timed render.
struct Run {
    triangles: usize,
    /// Seconds: the whole preparation (surface, beams, BVH, views), its steps, the render,
    /// and writing the EXR (0 where not written).
    load: f64,
    build: sunshaft::scene::PrepareTimes,
    render: f64,
    write: f64,
    totals: RayTotals,
    /// The rendered image.
    image: sunshaft::output::Image,
}

impl Run {
    /// What `sunshaft render SCENE --no-png` spends, less parsing and process start.
    fn job(&self) -> f64 {
        self.load + self.render + self.write
    }
}

/// Loads, renders and, with `exr`, writes the image there (as `sunshaft render` does).
fn run_to(overrides: &[String], threads: usize, exr: Option<&std::path::Path>) -> Result<Run> {
    let clock = Instant::now();
    let scene = Scene::load(file::default_scene(overrides)?)?;
    let load = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let (image, totals) = render_with_totals(&scene, threads, &|_, _| {})?;
    let render = clock.elapsed().as_secs_f64();
    let write = match exr {
        Some(path) => {
            let clock = Instant::now();
            sunshaft::output::exr::write_exr(path, &image)?;
            clock.elapsed().as_secs_f64()
        }
        None => 0.0,
    };
    Ok(Run { triangles: scene.triangles, load, build: scene.times, render, write, totals, image })
}

fn run(overrides: &[String], threads: usize) -> Result<Run> {
    run_to(overrides, threads, None)
}

/// Resets the peak resident memory (Linux: writing 5 to clear_refs), so that the next
/// [`peak_memory_mb`] measures what comes after.
fn reset_peak_memory() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory of this process (Linux: VmHWM), in MB.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The least-squares slope of log y against log x.
fn exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

pub fn run_bench(args: BenchArgs) -> Result<()> {
    let want = |p: &str| args.parts.iter().any(|q| q == p);
    let stride = args.stride.max(1);
    println!(
        "machine: {} threads; ray path compiled for {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        sunshaft::render::simd_path()
    );
    if want("production") {
        let (w, h) = (1920 / stride, 1080 / stride);
        println!(
            "\n## Production frame: 131,072 triangles, 1920×1080 (rendered at {w}×{h}, time ×{})",
            stride * stride
        );
        println!(
            "model      triangles  prepare  (surface, beams, BVH, views, other)  render (1920×1080)  EXR write  whole job  rays/s      tests/ray  crossings/ray  ns/crossing  scalar path  lane use"
        );
        // A crossing's cost: the render's seconds on all workers over the crossings.
        let workers = match args.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        };
        let dir = tempfile::tempdir()?;
        for model in ["physical", "thesis"] {
            let exr = dir.path().join(format!("{model}.exr"));
            let r = run_to(&production(model, w, h), args.threads, Some(&exr))?;
            let full = r.render * (stride * stride) as f64;
            let per_ray = |x: u64| x as f64 / r.totals.rays.max(1) as f64;
            println!(
                "{model:<10} {:>9}  {:>5.3} s  ({:.3}, {:.3}, {:.3}, {:.3}, {:.3} s)  {:>17.2} s  {:>7.2} s  {:>7.2} s  {:>10.0}  {:>9.1}  {:>13.1}  {:>11.1}  {:>10.1}%  {:>7.1}%",
                r.triangles,
                r.load,
                r.build.mesh,
                r.build.beams,
                r.build.accel,
                r.build.views,
                r.build.other,
                full,
                r.write,
                r.job() + r.render * ((stride * stride) as f64 - 1.0),
                r.totals.rays as f64 / r.render,
                per_ray(r.totals.beam_tests),
                per_ray(r.totals.crossings),
                1e9 * r.render * workers as f64 / r.totals.crossings.max(1) as f64,
                100.0 * r.totals.handed_over as f64 / r.totals.beam_tests.max(1) as f64,
                100.0 * r.totals.beam_tests as f64 / r.totals.lane_slots.max(1) as f64
            );
        }
        if let Some(mb) = peak_memory_mb() {
            println!("peak memory so far: {mb:.0} MB");
        }
    }
    if want("ratio") {
        // The production view reduced to 320×180, on the production frame's own 256² surface
        // and on coarser ones. The brute force's cost is set by the triangles, ours by the
        // beams each ray crosses: a coarser grid has wider beams, so fewer crossings per ray
        // than the production frame (43 at 64², 215 at 256²), and its ratio understates the
        // production frame's. Reducing only the pixels keeps both sides' cost per ray; our BVH
        // build, which does not shrink with the image, is counted on our side.
        for &grid in &args.grids {
            let triangles = 2 * grid * grid;
            let note = if grid == 256 { ": the production frame's surface" } else { "" };
            println!(
                "\n## The thesis's method side by side: {triangles} triangles ({grid}² grid{note}), 320×180, model = thesis"
            );
            let base = |extra: &[&str]| {
                let mut o = production("thesis", 320, 180);
                o[0] = format!("surface.ocean.resolution={grid}");
                o.extend(extra.iter().map(|s| s.to_string()));
                o
            };
            let brute = run(&base(&["render.accel=none", "render.intersection=secant"]), args.threads)?;
            let ours = run(&base(&["render.accel=bvh", "render.intersection=exact"]), args.threads)?;
            println!("thesis method (accel = none, secant): {:.2} s", brute.render);
            println!(
                "sunshaft      (accel = bvh, exact):   {:.3} s (+ {:.3} s BVH build)",
                ours.render, ours.build.accel
            );
            println!("ratio: {:.0}×", brute.render / (ours.render + ours.build.accel));
            // The two methods compute the same image but where the secant iteration does not
            // converge in `max_iterations` steps: that side counts as not crossed (as in the
            // thesis, §4), and the pixel pairs its stretches wrongly (BENCHMARKS.md).
            let peak = ours.image.pixels.iter().flatten().fold(0.0f32, |m, &x| m.max(x.abs()));
            let diff = ours.image.pixels.iter().flatten().zip(brute.image.pixels.iter().flatten());
            let max_diff = diff.fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
            println!("images: largest difference {:.1e} of the peak", max_diff / peak.max(f32::MIN_POSITIVE));
            // Brute force costs O(pixels × triangles): scale to the production frame.
            let scale = (1920.0 * 1080.0) / (320.0 * 180.0) * (131_072.0 / triangles as f64);
            println!(
                "brute force extrapolated to the production frame: {:.0} s ({:.1} h)",
                brute.render * scale,
                brute.render * scale / 3600.0
            );
        }
    }
    if want("preview") {
        preview_part(&args)?;
    }
    if want("deep") {
        deep_part(&args)?;
    }
    if want("scaling") {
        println!("\n## Scaling (physical, bvh, exact)");
        let mut by_tris = Vec::new();
        for n in [32, 64, 128, 256, 512] {
            let mut o = production("physical", 320, 180);
            o[0] = format!("surface.ocean.resolution={n}");
            let r = run(&o, args.threads)?;
            println!(
                "{:>8} triangles, 320×180: {:.3} s  ({:.1} crossings/ray)",
                r.triangles,
                r.render,
                r.totals.crossings as f64 / r.totals.rays as f64
            );
            by_tris.push((r.triangles as f64, r.render));
        }
        let mut by_pixels = Vec::new();
        for (w, h) in [(160, 90), (320, 180), (640, 360), (1280, 720)] {
            let mut o = production("physical", w, h);
            o[0] = "surface.ocean.resolution=128".into();
            let r = run(&o, args.threads)?;
            println!("32,768 triangles, {w}×{h}: {:.3} s", r.render);
            by_pixels.push(((w * h) as f64, r.render));
        }
        println!(
            "time ∝ triangles^{:.2} (at fixed pixels), ∝ pixels^{:.2} (at fixed triangles)",
            exponent(&by_tris),
            exponent(&by_pixels)
        );
    }
    Ok(())
}

/// The preview part: the production surface at 480×270 (physical), the whole job as
/// `sunshaft render` does it (preparation, render, EXR and PNG written; less process start
/// and parsing), then the same frame from five other cameras on the prepared beams
/// (`Scene::with_camera`: per-camera data, render, EXR and PNG), as an artist's preview
/// loop re-renders when the camera moves.
fn preview_part(args: &BenchArgs) -> Result<()> {
    println!("\n## Preview: the production surface at 480×270 (physical)");
    let dir = tempfile::tempdir()?;
    let pool = sunshaft::render::thread_pool(args.threads)?;
    let write = |image: &sunshaft::output::Image| -> Result<()> {
        sunshaft::output::exr::write_exr(&dir.path().join("preview.exr"), image)?;
        // `sunshaft render`'s default exposure (one stop).
        let preview = sunshaft::output::png::Preview { exposure: 1.0 };
        sunshaft::output::png::write_png(&dir.path().join("preview.png"), image, &preview)?;
        Ok(())
    };
    let clock = Instant::now();
    let scene = Scene::load(file::default_scene(&production("physical", 480, 270))?)?;
    let prepared = clock.elapsed().as_secs_f64();
    let (image, _) = sunshaft::render::render_rows_in(&pool, &scene, 0..270, &|_, _| {})?;
    let rendered = clock.elapsed().as_secs_f64();
    write(&image)?;
    let job = clock.elapsed().as_secs_f64();
    println!(
        "fresh:        whole job {job:.3} s (preparation {prepared:.3} s, render {:.3} s, EXR + PNG {:.3} s)",
        rendered - prepared,
        job - rendered
    );
    let mut times = Vec::new();
    for k in 1..=5 {
        // The camera turns and rises a little each time (its beams stay deep enough).
        let a = 0.1 * k as f64;
        let mut cam = scene.desc.camera.clone();
        cam.position.y += 0.2 * k as f64;
        cam.look_at = cam.position;
        (cam.look_at.x, cam.look_at.y, cam.look_at.z) =
            (cam.look_at.x + a.sin(), cam.look_at.y + 0.5, cam.look_at.z - 0.866 * a.cos());
        let clock = Instant::now();
        let moved = scene.with_camera(cam)?;
        let prepared = clock.elapsed().as_secs_f64();
        let (image, _) = sunshaft::render::render_rows_in(&pool, &moved, 0..270, &|_, _| {})?;
        write(&image)?;
        times.push((clock.elapsed().as_secs_f64(), prepared));
    }
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (median, prepared) = times[times.len() / 2];
    println!("camera moved: whole job {median:.3} s (median of 5; its per-camera preparation {prepared:.3} s)");
    Ok(())
}

/// The deep part: the flat render against the same frame with a deep image (rendered in one
/// pass, streamed to a file), on the production frame (max_samples 8 and 16) and the default
/// scene (also 0: every stretch).
fn deep_part(args: &BenchArgs) -> Result<()> {
    let stride = args.stride.max(1);
    let dir = tempfile::tempdir()?;
    let pool = sunshaft::render::thread_pool(args.threads)?;
    let cases: [(&str, Vec<String>, &[usize]); 2] = [
        ("production frame (physical)", production("physical", 1920 / stride, 1080 / stride), &[8, 16]),
        ("default scene (960×540)", Vec::new(), &[0, 8, 16]),
    ];
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let runs = args.runs.max(1);
    for (name, overrides, maxima) in cases {
        println!("\n## Deep output: {name}");
        if runs > 1 {
            println!("({runs} rounds, flat and deep interleaved: medians)");
        }
        println!(
            "max_samples  render   ×flat  EXR+deep write  whole job  deep file     samples  per pixel (min/mean/max)  peak memory"
        );
        // Per row (flat first, then each maximum): its render and write times, round by round.
        let mut times: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); maxima.len() + 1];
        let mut last = Vec::new();
        let mut flat_mb = 0.0;
        for _ in 0..runs {
            reset_peak_memory();
            // The flat frame's scene is dropped before the deep ones load (one scene at a
            // time, as in a process of its own).
            let scene = Scene::load(file::default_scene(&overrides)?)?;
            let clock = Instant::now();
            let (image, _) = sunshaft::render::render_rows_in(&pool, &scene, 0..scene.camera.height, &|_, _| {})?;
            times[0].0.push(clock.elapsed().as_secs_f64());
            drop(scene);
            let clock = Instant::now();
            sunshaft::output::exr::write_exr(&dir.path().join("flat.exr"), &image)?;
            times[0].1.push(clock.elapsed().as_secs_f64());
            flat_mb = peak_memory_mb().unwrap_or(0.0);
            last.clear();
            for (k, &max) in maxima.iter().enumerate() {
                let mut o = overrides.clone();
                o.push(format!("deep.max_samples={max}"));
                reset_peak_memory();
                let scene = Scene::load(file::default_scene(&o)?)?;
                let deep = dir.path().join(format!("deep{max}.exr"));
                let clock = Instant::now();
                let (image, stats, _) = sunshaft::render::deep::render_deep_file(&pool, &scene, &deep, &|_, _| {})?;
                times[k + 1].0.push(clock.elapsed().as_secs_f64());
                let clock = Instant::now();
                sunshaft::output::exr::write_exr(&dir.path().join("flat.exr"), &image)?;
                times[k + 1].1.push(clock.elapsed().as_secs_f64());
                last.push((stats, peak_memory_mb().unwrap_or(0.0)));
            }
        }
        let flats = &times[0].0;
        let (flat, write) = (median(flats), median(&times[0].1));
        println!(
            "flat         {flat:>6.2} s  1.00  {write:>12.2} s  {:>7.2} s  -             -        -                         {flat_mb:.0} MB",
            flat + write
        );
        for (k, &max) in maxima.iter().enumerate() {
            let (renders, writes) = &times[k + 1];
            let ratios: Vec<f64> = renders.iter().zip(flats).map(|(d, f)| d / f).collect();
            let rounds: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
            let (render, write, ratio) = (median(renders), median(writes), median(&ratios));
            let (stats, mb) = &last[k];
            println!(
                "{max:>11}  {render:>6.2} s  {ratio:.2}  {write:>12.2} s  {:>7.2} s  {:>8.1} MB  {:>10}  {} / {:.2} / {}  {:>22.0} MB{}",
                render + write,
                stats.bytes as f64 / 1e6,
                stats.samples,
                stats.min_per_pixel,
                stats.samples as f64 / stats.pixels.max(1) as f64,
                stats.max_per_pixel,
                mb,
                if runs > 1 { format!("  (rounds: {})", rounds.join(" ")) } else { String::new() }
            );
        }
    }
    println!(
        "(the deep render includes writing the deep file, streamed as it goes; \"EXR+deep write\" is the flat EXR)"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn exponent_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0].iter().map(|&x: &f64| (x, 3.0 * x.powf(1.5))).collect();
        assert!((super::exponent(&pts) - 1.5).abs() < 1e-12);
    }
}
