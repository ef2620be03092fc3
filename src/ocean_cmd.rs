//! `sunshaft ocean`: writes the FFT ocean surface of each frame as an OBJ sequence.

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use sunshaft::output::atomic;
use sunshaft::scene::{SurfaceDesc, file};
use sunshaft::shot::frames::Frames;
use sunshaft::shot::pattern::{Fields, Pattern};
use sunshaft::surface::ocean;

/// Write the ocean surface of each frame as OBJ (`v`, `vn`, `f v//vn`), for a DCC tool, a
/// farm or `surface.obj`.
///
/// The ocean is the `[surface.ocean]` table of --scene (or of the default scene), with
/// --set overrides. Frame f is the surface at time = surface.ocean.time + f / fps.
#[derive(clap::Args, Debug)]
pub struct OceanArgs {
    /// Scene file whose `[surface.ocean]` table describes the ocean [default: the default
    /// scene's ocean].
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// Frames to write: `1-240`, `1-240x2`, `1,5,10-20` or a single frame `12`.
    #[arg(long, default_value = "1", value_name = "RANGE")]
    pub frames: String,
    /// Frames per second [default: the scene's shot.fps, else 24].
    #[arg(long)]
    pub fps: Option<f64>,
    /// Output file pattern: the frame number as a run of `#` (zero-padded to its length:
    /// `ocean.####.obj` → `ocean.0007.obj`), `%04d` or `{frame:04}`. The OBJ is in the
    /// scene's `units`.
    #[arg(short, long, default_value = "ocean.####.obj", value_name = "PATTERN")]
    pub output: String,
    /// Make the animation repeat seamlessly every SECONDS (the dispersion frequencies are
    /// quantised to multiples of 2π/SECONDS, as Tessendorf describes).
    #[arg(long = "loop", value_name = "SECONDS")]
    pub loop_seconds: Option<f64>,
    /// Override a scene key, e.g. `--set surface.ocean.wind_speed=12` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress bar or summary.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: OceanArgs) -> Result<()> {
    let desc = match &args.scene {
        Some(path) => file::load_scene(path, &args.set)?,
        None => file::default_scene(&args.set)?,
    };
    let SurfaceDesc::Ocean(mut ocean) = desc.surface else {
        bail!(
            "{}: the surface is not an ocean: `sunshaft ocean` needs a `[surface.ocean]` table",
            args.scene.as_deref().map_or("<default scene>".into(), |p: &Path| p.display().to_string())
        );
    };
    let fps = args.fps.unwrap_or_else(|| desc.shot.as_ref().map_or(24.0, |s| s.fps));
    if !(fps.is_finite() && fps > 0.0) {
        bail!("--fps {fps}: must be a positive number");
    }
    if let Some(t) = args.loop_seconds {
        if !(t.is_finite() && t > 0.0) {
            bail!("--loop {t}: must be a positive number of seconds");
        }
        ocean.loop_seconds = Some(t);
    }
    let frames = Frames::parse(&args.frames).map_err(|e| anyhow::anyhow!("--frames {}: {e}", args.frames))?;
    let pattern = Pattern::parse(&args.output).map_err(|e| anyhow::anyhow!("--output {e}"))?;
    if !pattern.has_frame() {
        bail!("--output {}: no frame number in it (e.g. ocean.####.obj)", args.output);
    }
    let fields = |frame| Fields { asset: "ocean", version: 1, frame };
    let paths: Vec<PathBuf> = frames.as_slice().iter().map(|&f| pattern.expand(&fields(f))).collect();
    for p in paths.iter().take(1) {
        atomic::check_writable(p)?;
    }

    let spectrum = ocean::OceanSpectrum::new(&ocean);
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(paths.len() as u64) };
    bar.set_style(
        ProgressStyle::with_template("{spinner} ocean [{bar:40}] {pos}/{len} frames (eta {eta})")?
            .progress_chars("=> "),
    );
    let start = std::time::Instant::now();
    let mut worst_fold: f64 = 0.0;
    for (&frame, path) in frames.as_slice().iter().zip(&paths) {
        let time = ocean.time + frame as f64 / fps;
        let field = ocean::evaluate(&spectrum, &ocean, time);
        worst_fold = worst_fold.max(field.folded_fraction);
        let mut mesh = ocean::ocean_mesh(&field, ocean.tiles);
        // Back to the scene's units, so that `surface.obj` of the same scene reads it as is.
        if desc.units != 1.0 {
            mesh.positions.iter_mut().for_each(|p| *p /= desc.units);
        }
        atomic::write_atomic(path, |w| ocean::write_obj(&mesh, w).map_err(|e| sunshaft::Error::io(path.clone(), e)))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if worst_fold > 0.0 {
        eprintln!("sunshaft: warning: {} (worst frame)", ocean::fold_warning(worst_fold));
    }
    if !args.quiet {
        eprintln!(
            "sunshaft: wrote {} frame(s) {}..{} in {:.2} s",
            paths.len(),
            paths[0].display(),
            paths[paths.len() - 1].display(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
