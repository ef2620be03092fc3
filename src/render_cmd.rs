//! `sunshaft render`.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;
use sunshaft::output::{atomic, exr, png};
use sunshaft::scene::{Model, Scene, file, reach};
use sunshaft::shot::frames::Frames;
use sunshaft::shot::{Shot, ShotOptions};

/// Render a scene (a still, or every frame of its `[shot]`) to OpenEXR (linear float RGBA)
/// and PNG previews.
///
/// Without SCENE, renders the embedded default scene: an FFT ocean (wind 8 m/s, 64 m of
/// it), the sun at 60° elevation, the camera 5 m down looking 35° up toward the sun.
///
/// A scene with a `[shot]` table (or any scene with --frames) renders each frame to its own
/// file, named by `shot.output` (or -o, a pattern with `{frame:04}` or `####`), and skips
/// frames that a previous run already wrote completely (--force renders them again).
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene file (TOML). `sunshaft scene --example` prints a commented one.
    pub scene: Option<PathBuf>,
    /// Output OpenEXR file [default: sunshaft.exr]; in a shot, a pattern such as
    /// `out/shot.{frame:04}.exr` that replaces `shot.output`.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// PNG preview file of a still [default: the output's name with .png]. In a shot, set
    /// `shot.preview = true` instead.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Do not write the PNG preview.
    #[arg(long, conflicts_with = "png")]
    pub no_png: bool,
    /// Also write an OpenEXR 2.0 deep image ([deep] in the scene says how); in a shot, a
    /// pattern like -o's that replaces `shot.deep_output`.
    #[arg(long, value_name = "FILE")]
    pub deep: Option<PathBuf>,
    /// Override a scene key, e.g. `--set camera.width=320 --set water.model=thesis`
    /// (repeatable; the value is TOML, or a bare string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Exposure of the PNG preview in stops (the EXR is never changed).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub exposure: f64,
    /// Worker threads (overrides render.threads; 0 = one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar or summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// The frames to render, e.g. `10-20`, `1-240x2`, `1,5,10-20` (replaces shot.frames;
    /// a range that starts below zero as `--frames=-10-10`).
    #[arg(long, value_name = "RANGE")]
    pub frames: Option<String>,
    /// Render every frame, also those already written.
    #[arg(long)]
    pub force: bool,
    /// Render only horizontal band I of N of each frame, to `NAME.tileIofN.exr` beside
    /// the frame's file (`sunshaft merge` joins them).
    #[arg(long, value_name = "I/N")]
    pub tile: Option<String>,
    /// A preview loop: render the still, then watch the scene file and render it again each
    /// time it changes, until Ctrl-C. Where only `[camera]` changed, the beams and their
    /// finder are kept (only the camera's own data is prepared again); a file that does not
    /// parse is reported and the loop waits for the next change.
    #[arg(long, conflicts_with_all = ["deep", "tile", "frames"])]
    pub preview: bool,
    /// With --preview: each change first writes a draft, the same view through a camera of
    /// 1/N the width and height (one sample a pixel, each filling an N×N block; at N = 4 in
    /// about a sixth of the time on the production surface), then the full image replaces
    /// it. A change of the file to another valid scene while the full image renders starts
    /// over from it. 1 = no draft.
    #[arg(long, value_name = "N", default_value_t = 4, requires = "preview", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub draft: u32,
}

pub fn run(args: RenderArgs) -> Result<()> {
    let start = Instant::now();
    if let Some(o) = &args.output {
        check_extension(o, "exr", "-o")?;
    }
    if let Some(p) = &args.png {
        check_extension(p, "png", "--png")?;
    }
    if let Some(d) = &args.deep {
        check_extension(d, "exr", "--deep")?;
    }
    let tile = args.tile.as_deref().map(parse_tile).transpose()?;
    let frames = match &args.frames {
        Some(text) => Some(Frames::parse(text).map_err(|e| anyhow::anyhow!("--frames {text}: {e}"))?),
        None => None,
    };
    // The text the first render is made from (the preview loop renders again once it
    // changes, also while the first render runs).
    let first_text = args.scene.as_ref().and_then(|p| std::fs::read(p).ok());
    let desc = match &args.scene {
        Some(path) => file::load_scene(path, &args.set)?,
        None => file::default_scene(&args.set)?,
    };
    let options = ShotOptions { frames, output: args.output.clone(), deep: args.deep.clone() };
    let shot = Shot::new(desc, options)?;
    if args.preview && (args.scene.is_none() || !shot.still) {
        anyhow::bail!("--preview watches the file of a still: name a scene file without a [shot]");
    }
    if !shot.still || tile.is_some() {
        if args.png.is_some() {
            anyhow::bail!("--png names one file; a shot writes a preview of each frame with `shot.preview = true`");
        }
        return crate::shot_cmd::run(&args, &shot, tile, start);
    }
    let output = shot.output(1);
    let desc = shot.frame(1)?;
    let png_path = (!args.no_png).then(|| args.png.clone().unwrap_or_else(|| output.with_extension("png")));
    // Fail before the expensive part if an output cannot be written, or if the preview would
    // overwrite the EXR (e.g. `-o shot.png`, whose default preview is shot.png too).
    if let Some(p) = &png_path
        && same_target(p, &output)
    {
        anyhow::bail!(
            "{}: the PNG preview would overwrite the EXR output {}; name another file with --png, or use --no-png",
            p.display(),
            output.display()
        );
    }
    let deep_path = shot.deep_output(1);
    for (a, b) in [(Some(&output), deep_path.as_ref()), (png_path.as_ref(), deep_path.as_ref())] {
        if let (Some(a), Some(b)) = (a, b)
            && same_target(a, b)
        {
            anyhow::bail!("--deep {}: the deep image would overwrite {}", b.display(), a.display());
        }
    }
    for p in std::iter::once(&output).chain(&png_path).chain(&deep_path) {
        atomic::check_writable(p)?;
    }
    let threads = args.threads.unwrap_or(desc.render.threads);

    let bar = progress_bar();
    crate::interrupt::install(vec![bar.clone()])?;
    let scene = Scene::load(desc)?;
    for w in &scene.warnings {
        eprintln!("sunshaft: warning: {w}");
    }
    let prepared = start.elapsed();

    bar.set_length((scene.camera.width * scene.camera.height) as u64);
    if !args.quiet {
        bar.set_draw_target(ProgressDrawTarget::stderr());
    }
    let progress = |done: usize, _| bar.set_position(done as u64);
    let (image, deep) = match &deep_path {
        Some(d) => {
            crate::interrupt::remove_on_interrupt(d.clone());
            let pool = sunshaft::render::thread_pool(threads)?;
            let (image, stats, _) = sunshaft::render::deep::render_deep_file_then(
                &pool,
                &scene,
                d,
                &progress,
                crate::interrupt::begin_writing,
            )
            .with_context(|| format!("writing {}", d.display()))?;
            (image, Some((d.clone(), stats)))
        }
        None => (sunshaft::render::render(&scene, threads, &progress)?, None),
    };
    bar.finish_and_clear();
    let rendered = start.elapsed();
    if let Some(w) = reach::dark_image(&scene, &image) {
        eprintln!("sunshaft: warning: {w}");
    }

    let exr_name = output.display().to_string();
    let png_name = png_path.as_deref().map(|p| p.display().to_string());
    crate::interrupt::begin_writing();
    exr::write_exr(&output, &image).with_context(|| format!("writing {exr_name}"))?;
    crate::interrupt::after_write(std::slice::from_ref(&exr_name), png_name.as_slice());
    if let Some(p) = &png_path {
        png::write_png(p, &image, &png::Preview { exposure: args.exposure })
            .with_context(|| format!("writing {}", p.display()))?;
        crate::interrupt::after_write(&[exr_name.clone(), p.display().to_string()], &[]);
    }
    // Every output is written: a signal that came during the last write ends the run now,
    // with its exit code (not 0), and a later one at once.
    let written: Vec<String> = std::iter::once(exr_name.clone()).chain(png_name.clone()).collect();
    crate::interrupt::working(Vec::new(), format!("wrote {} (complete)", written.join(" and ")));
    if !args.quiet {
        for line in describe_scene(&scene) {
            eprintln!("sunshaft: {line}");
        }
        eprintln!(
            "sunshaft: {}×{} px; prepared in {:.2} s, rendered in {:.2} s; wrote {exr_name}{}",
            scene.camera.width,
            scene.camera.height,
            prepared.as_secs_f64(),
            (rendered - prepared).as_secs_f64(),
            png_name.map(|p| format!(" and {p}")).unwrap_or_default(),
        );
        if let Some((path, stats)) = &deep {
            eprintln!("sunshaft: {}", describe_deep(path, stats));
        }
    }
    if args.preview {
        return preview_loop(&args, scene, first_text, threads, &output, png_path.as_deref());
    }
    Ok(())
}

/// `--preview`: after the first render, reads the scene file every 0.1 s and renders it
/// again (EXR and PNG, each written atomically) whenever its text changes (the text, not
/// the modification time: a file read while an editor was still writing it is read again
/// once complete, whatever the clock's resolution), until a signal ends the process (see
/// `interrupt`: it waits for a write in progress).
/// `first_text` is the file's text that `scene` was made from.
fn preview_loop(
    args: &RenderArgs,
    scene: Scene,
    first_text: Option<Vec<u8>>,
    threads: usize,
    output: &Path,
    png_path: Option<&Path>,
) -> Result<()> {
    let pool = sunshaft::render::thread_pool(threads)?;
    let path = args.scene.as_deref().context("--preview needs a scene file")?;
    let text = || std::fs::read(path).ok();
    let say = |line: String| {
        if !args.quiet {
            eprintln!("sunshaft: preview: {line}");
        }
    };
    // The EXR and the PNG of a draft or of the image (`what`), each written to a temporary
    // name and renamed: their names, or the error (a full disk), the files left as they were.
    let write = |image: &sunshaft::output::Image, what: &str| -> Result<Vec<String>> {
        let exr_name = output.display().to_string();
        let png_name = png_path.map(|p| p.display().to_string());
        crate::interrupt::begin_writing();
        exr::write_exr(output, image).with_context(|| format!("writing {exr_name} ({what})"))?;
        crate::interrupt::after_write_as(std::slice::from_ref(&exr_name), png_name.as_slice(), what);
        if let Some(p) = png_path {
            png::write_png(p, image, &png::Preview { exposure: args.exposure })
                .with_context(|| format!("writing {} ({what})", p.display()))?;
        }
        Ok(std::iter::once(exr_name).chain(png_name).collect())
    };
    say(format!("watching {} for changes (Ctrl-C ends)", path.display()));
    let (mut stamp, mut scene) = (first_text, Some(scene));
    // Whether the last image was stopped by a change (so the files may hold its draft): the
    // file is read again even if its text is back to what was rendered (an editor that
    // rewrites a file with the same text).
    let mut stopped = false;
    loop {
        std::thread::sleep(std::time::Duration::from_millis(100));
        let now = text();
        if now == stamp && !stopped {
            continue;
        }
        (stamp, stopped) = (now, false);
        let clock = Instant::now();
        let options = ShotOptions { frames: None, output: None, deep: None };
        let desc = match file::load_scene(path, &args.set).and_then(|d| Shot::new(d, options)) {
            Ok(shot) if !shot.still => {
                say(format!("{}: a [shot] is not previewed; waiting for the next change", path.display()));
                continue;
            }
            Ok(shot) => shot.frame(1),
            Err(e) => Err(e),
        };
        let desc = match desc {
            Ok(d) => d,
            Err(e) => {
                say(format!("{e}; waiting for the next change"));
                continue;
            }
        };
        // Only the camera changed and the beams and finder serve it: they are kept
        // (`Scene::with_camera`), and the old scene too where the new camera fails its
        // checks. Otherwise the old scene goes before the new one is built (one in memory).
        let (next, reused) = match scene.take() {
            Some(old) if old.desc.same_but_camera(&desc) && old.serves(&desc.camera) => {
                match old.with_camera(desc.camera) {
                    Ok(next) => (next, true),
                    Err(e) => {
                        say(format!("{e}; waiting for the next change"));
                        scene = Some(old);
                        continue;
                    }
                }
            }
            old => {
                drop(old);
                match Scene::load(desc) {
                    Ok(next) => (next, false),
                    Err(e) => {
                        say(format!("{e}; waiting for the next change"));
                        continue;
                    }
                }
            }
        };
        for w in &next.warnings {
            say(format!("warning: {w}"));
        }
        let prepared = clock.elapsed().as_secs_f64();
        let reused = if reused { ", the beams kept: only the camera changed" } else { "" };
        // The draft first (where the kept beams serve its smaller camera), then the full
        // image, which a change of the file to another valid scene stops (a half-edited
        // file that does not parse lets it finish): the loop starts over from the file.
        let mut drafted = false;
        match sunshaft::render::preview::draft(&pool, &next, args.draft as usize) {
            Ok(Some(image)) => match write(&image, "a draft") {
                Ok(written) => {
                    drafted = true;
                    crate::interrupt::working(Vec::new(), format!("wrote {} (a draft)", written.join(" and ")));
                    say(format!(
                        "draft (1/{} of the width and height) in {:.2} s (preparation {prepared:.2} s{reused}) → {}",
                        args.draft,
                        clock.elapsed().as_secs_f64(),
                        written.join(" and ")
                    ));
                }
                Err(e) => {
                    // Back to rendering: an interrupt ends the run at once again.
                    crate::interrupt::working(Vec::new(), "the files as last written kept".into());
                    say(format!("{e:#}; rendering the full image"));
                }
            },
            Ok(None) => {}
            Err(e) => say(format!("the draft: {e}; rendering the full image")),
        }
        let mut changed = || text() != stamp && file::load_scene(path, &args.set).is_ok();
        let image = match sunshaft::render::preview::render_unless(&pool, &next, &mut changed) {
            Ok(Some(image)) => image,
            Ok(None) => {
                say(format!("{} changed while rendering; starting over", path.display()));
                (scene, stopped) = (Some(next), true);
                continue;
            }
            Err(e) => {
                say(format!("{e}; waiting for the next change"));
                scene = Some(next);
                continue;
            }
        };
        if let Some(w) = reach::dark_image(&next, &image) {
            say(format!("warning: {w}"));
        }
        let written = match write(&image, "complete") {
            Ok(written) => written,
            Err(e) => {
                let kept = if drafted { "the draft kept" } else { "the last complete preview kept" };
                crate::interrupt::working(Vec::new(), kept.into());
                say(format!("{e:#}; waiting for the next change"));
                scene = Some(next);
                continue;
            }
        };
        crate::interrupt::working(Vec::new(), format!("wrote {} (complete)", written.join(" and ")));
        say(format!(
            "rendered in {:.2} s (preparation {prepared:.2} s{reused}) → {}",
            clock.elapsed().as_secs_f64(),
            written.join(" and ")
        ));
        scene = Some(next);
    }
}

/// The summary's line about a deep image: its size and samples.
pub fn describe_deep(path: &Path, s: &sunshaft::output::deep::DeepStats) -> String {
    format!(
        "deep {}: {:.1} MB, {} samples, per pixel {} / {:.2} / {} (min / mean / max)",
        path.display(),
        s.bytes as f64 / 1e6,
        s.samples,
        s.min_per_pixel,
        s.samples as f64 / s.pixels.max(1) as f64,
        s.max_per_pixel
    )
}

/// The summary's lines about a prepared scene: its surface, and the thesis model's note.
pub fn describe_scene(scene: &Scene) -> Vec<String> {
    let surface = scene.surface_bounds.as_ref().map(reach::describe_surface).unwrap_or_default();
    let mut lines = vec![format!("surface {} triangles, {surface}; {} beams", scene.triangles, scene.beams.len())];
    if scene.desc.water.model == Model::Thesis {
        lines.push(format!("note: {THESIS_NOTE}"));
    }
    lines
}

/// `--tile I/N` → (I, N), 1 ≤ I ≤ N.
fn parse_tile(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(i, n)| Some((i.trim().parse::<usize>().ok()?, n.trim().parse::<usize>().ok()?)));
    match parsed {
        Some((i, n)) if i >= 1 && i <= n => Ok((i, n)),
        _ => anyhow::bail!("--tile {text}: expected I/N with 1 <= I <= N, e.g. --tile 3/8"),
    }
}

/// What the render summary says of `water.model = "thesis"`.
const THESIS_NOTE: &str = "water.model = \"thesis\" (eq. 3.6 as written, with the thesis's attenuation) looks \
     orange and brightens with depth; the thesis's film graded its colour in comp";

/// The render's progress bar, hidden until the render starts (then drawn on stderr, unless
/// --quiet; indicatif draws nothing where stderr is not a terminal).
pub fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar
}

/// Refuses an output whose file name does not end in `.EXTENSION` (any case): `-o shexr` would
/// write an EXR named `shexr`, `-o x.tif` one named `x.tif`.
pub fn check_extension(path: &Path, extension: &str, option: &str) -> Result<()> {
    let found = path.extension().and_then(|e| e.to_str());
    if found.is_some_and(|e| e.eq_ignore_ascii_case(extension)) {
        return Ok(());
    }
    let what = if extension == "exr" { "an OpenEXR image" } else { "a PNG preview" };
    let found = found.map(|e| format!("`.{e}`")).unwrap_or_else(|| "no extension".to_string());
    anyhow::bail!(
        "{option} {}: {option} writes {what}, so its name must end in .{extension} (found {found})",
        path.display()
    )
}

/// Whether two output paths name the same file: the same file name in the same folder (the
/// folders compared after resolving `.`, `..` and links). False if a folder does not exist
/// (the writability check reports that).
fn same_target(a: &Path, b: &Path) -> bool {
    fn resolve(p: &Path) -> Option<PathBuf> {
        let name = p.file_name()?;
        let folder = p.parent().filter(|f| !f.as_os_str().is_empty()).unwrap_or(Path::new("."));
        Some(std::fs::canonicalize(folder).ok()?.join(name))
    }
    a == b || matches!((resolve(a), resolve(b)), (Some(x), Some(y)) if x == y)
}
