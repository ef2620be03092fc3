//! `sunshaft render` of a shot: every frame of the range to its own file, skipping those a
//! previous run wrote completely (resume), one log line per frame, and with `--tile I/N` one
//! band of each frame.
//!
//! Done once per run: parsing and validating the scene and the whole range (every input file,
//! the `.chan` camera, the version), the worker threads. Done per frame: the surface, the
//! beams and the BVH (they move), the render, the writes.

use crate::render_cmd::{RenderArgs, describe_scene};
use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;
use sunshaft::output::band;
use sunshaft::output::{Image, exr, png};
use sunshaft::render::deep::render_deep_file_then;
use sunshaft::render::{band_rows, render_rows_in, thread_pool};
use sunshaft::scene::{Scene, reach};
use sunshaft::shot::Shot;
use sunshaft::shot::frames::Frames;
use sunshaft::shot::state::{FrameFiles, State};

/// Renders `shot` (or band `tile` = (I, N) of each of its frames).
pub fn run(args: &RenderArgs, shot: &Shot, tile: Option<(usize, usize)>, start: Instant) -> Result<()> {
    let (width, height) = (shot.desc.camera.width, shot.desc.camera.height);
    if let Some((_, n)) = tile {
        let tiles = height.div_ceil(sunshaft::render::TILE);
        if n > tiles {
            anyhow::bail!(
                "--tile ?/{n}: a {height}-row frame has only {tiles} bands of {} rows",
                sunshaft::render::TILE
            );
        }
    }
    let rows = tile.map_or(0..height, |(i, n)| band_rows(height, i - 1, n));
    if tile.is_some() && shot.next_version {
        anyhow::bail!(
            "--tile: shot.version = \"next\" picks a new version each run, so the bands of one frame would land \
             in different versions: give the version's number (this run would be version {})",
            shot.version
        );
    }
    if tile.is_some() && shot.deep_output(shot.frames.as_slice()[0]).is_some() {
        anyhow::bail!("--tile: deep images are not rendered in bands yet; render the deep output without --tile");
    }
    let threads = args.threads.unwrap_or(shot.desc.render.threads);
    let pool = thread_pool(threads)?;

    let frames = shot.frames.as_slice();
    let terminal = !args.quiet && std::io::stderr().is_terminal();
    let bars = MultiProgress::with_draw_target(if terminal {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let range_bar = bars.add(ProgressBar::new(frames.len() as u64));
    range_bar.set_style(style("{spinner} shot  [{bar:40}] {pos}/{len} frames {elapsed_precise} (eta {eta})"));
    let frame_bar = bars.add(ProgressBar::new((width * rows.len()) as u64));
    frame_bar.set_style(style("  frame {msg:>6} [{bar:40}] {percent:>3}%"));
    crate::interrupt::install(vec![frame_bar.clone(), range_bar.clone()])?;
    // Log lines: above the bars on a terminal, else plain lines on stdout (farm logs).
    let log = |line: String| {
        if args.quiet {
        } else if terminal {
            bars.println(line).ok();
        } else {
            println!("{line}");
        }
    };
    log(format!(
        "sunshaft: shot {} v{:03}: {} frame{} ({}) at {width}×{height}{}",
        shot.asset,
        shot.version,
        frames.len(),
        if frames.len() == 1 { "" } else { "s" },
        shot.frames,
        tile.map(|(i, n)| format!(", band {i}/{n} (rows {}–{})", rows.start, rows.end - 1)).unwrap_or_default()
    ));

    let (mut rendered, mut skipped) = (Vec::new(), 0usize);
    // Seconds over the rendered frames: in all, preparing, writing.
    let mut frame_seconds = (0.0, 0.0, 0.0);
    let mut previous: Option<Scene> = None;
    for &frame in frames {
        let outputs = shot.files(frame, tile, args.no_png);
        if !args.force && shot.state(&outputs) == State::Complete {
            log(format!("sunshaft: frame {frame}: skipped ({} is complete)", outputs.exr.display()));
            skipped += 1;
            range_bar.inc(1);
            continue;
        }
        let clock = Instant::now();
        let desc = shot.frame(frame)?;
        // Where only the camera moved since the last frame rendered and its beams and finder
        // serve this one (`Scene::with_camera`), they are kept; otherwise the last scene is
        // dropped first (one in memory).
        let kept = previous.take().filter(|p: &Scene| p.desc.same_but_camera(&desc) && p.serves(&desc.camera));
        let (scene, reused) = match kept {
            Some(p) => p.with_camera(desc.camera).map(|s| (s, true)),
            None => Scene::load(desc).map(|s| (s, false)),
        }
        .map_err(|e| frame_error(frame, e))?;
        for w in &scene.warnings {
            log(format!("sunshaft: warning: frame {frame}: {w}"));
        }
        let prepared = clock.elapsed().as_secs_f64();
        frame_bar.set_message(frame.to_string());
        frame_bar.set_position(0);
        let progress = |done: usize, _| frame_bar.set_position(done as u64);
        let (image, deep) = match &outputs.deep {
            Some(d) => {
                if let Some(folder) = d.parent().filter(|f| !f.as_os_str().is_empty()) {
                    std::fs::create_dir_all(folder)
                        .with_context(|| format!("creating the folder of {}", d.display()))?;
                }
                crate::interrupt::remove_on_interrupt(d.clone());
                let (image, stats, _) =
                    render_deep_file_then(&pool, &scene, d, &progress, crate::interrupt::begin_writing)
                        .map_err(|e| frame_error(frame, e))?;
                (image, Some(stats))
            }
            None => {
                (render_rows_in(&pool, &scene, rows.clone(), &progress).map_err(|e| frame_error(frame, e))?.0, None)
            }
        };
        let rendered_at = clock.elapsed().as_secs_f64();
        if let Some(w) = reach::dark_image(&scene, &image).filter(|_| tile.is_none()) {
            log(format!("sunshaft: warning: frame {frame}: {w}"));
        }
        if rendered.is_empty() {
            describe_scene(&scene).into_iter().for_each(|l| log(format!("sunshaft: {l}")));
        }
        write(&outputs, &image, args.exposure)?;
        rendered.push(frame);
        let done = Frames::from_list(rendered.clone()).map(|f| f.to_string()).unwrap_or_default();
        let again = if shot.next_version {
            format!("run it again with --set shot.version={} to resume", shot.version)
        } else {
            "run the same command again to resume".to_string()
        };
        let kept = format!("wrote frame(s) {done}, each complete; {again}");
        crate::interrupt::working(vec![frame_bar.clone(), range_bar.clone()], kept);
        let total = clock.elapsed().as_secs_f64();
        let (render, writing) = (rendered_at - prepared, total - rendered_at);
        frame_seconds = (frame_seconds.0 + total, frame_seconds.1 + prepared, frame_seconds.2 + writing);
        log(format!(
            "sunshaft: frame {frame}: rendered in {total:.2} s (preparation {prepared:.2} s{}, render {render:.2} s, \
             writing {writing:.2} s) → {}",
            if reused { ", the last frame's beams" } else { "" },
            outputs.exr.display()
        ));
        if let (Some(path), Some(stats)) = (&outputs.deep, &deep) {
            log(format!("sunshaft: frame {frame}: {}", crate::render_cmd::describe_deep(path, stats)));
        }
        range_bar.inc(1);
        previous = Some(scene);
    }
    frame_bar.finish_and_clear();
    range_bar.finish_and_clear();
    let n = rendered.len().max(1) as f64;
    log(format!(
        "sunshaft: shot done in {:.2} s: {} rendered, {skipped} skipped{}",
        start.elapsed().as_secs_f64(),
        rendered.len(),
        if rendered.is_empty() {
            String::new()
        } else {
            format!(
                "; {:.2} s a frame, of it {:.2} s preparation and {:.2} s writing",
                frame_seconds.0 / n,
                frame_seconds.1 / n,
                frame_seconds.2 / n
            )
        }
    ));
    Ok(())
}

fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).expect("the template is valid").progress_chars("=> ")
}

/// Names the frame in an error (unless it already does).
fn frame_error(frame: i64, e: sunshaft::Error) -> anyhow::Error {
    match e {
        e @ sunshaft::Error::Frame { .. } => e.into(),
        e => sunshaft::Error::Frame { frame, source: Box::new(e) }.into(),
    }
}

/// Writes a frame's outputs, each atomically, creating their folders.
fn write(outputs: &FrameFiles, image: &Image, exposure: f64) -> Result<()> {
    for path in std::iter::once(&outputs.exr).chain(outputs.png.as_ref()) {
        if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
            std::fs::create_dir_all(folder).with_context(|| format!("creating the folder of {}", path.display()))?;
        }
    }
    let exr_name = outputs.exr.display().to_string();
    crate::interrupt::begin_writing();
    match &outputs.band {
        Some(b) => band::write_band(&outputs.exr, image, b),
        None => exr::write_exr(&outputs.exr, image),
    }
    .with_context(|| format!("writing {exr_name}"))?;
    let png_name = outputs.png.as_deref().map(|p: &Path| p.display().to_string());
    crate::interrupt::after_write(std::slice::from_ref(&exr_name), png_name.as_slice());
    if let (Some(p), Some(name)) = (&outputs.png, png_name) {
        png::write_png(p, image, &png::Preview { exposure }).with_context(|| format!("writing {name}"))?;
        crate::interrupt::after_write(&[exr_name, name], &[]);
    }
    Ok(())
}
