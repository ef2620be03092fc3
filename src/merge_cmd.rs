//! `sunshaft merge`: joins the bands that `sunshaft render --tile I/N` wrote into the frame.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use sunshaft::output::{band, exr, png};
use sunshaft::shot::frames::Frames;
use sunshaft::shot::{Shot, ShotOptions};

/// Join the bands of frames rendered with `--tile I/N` into whole frames.
///
/// Each FRAME is a frame's EXR name (as `shot.output` or -o names it), or with --shot the
/// frames of a shot are named by its output pattern; a frame's bands are the files
/// `NAME.tileIofN.exr` beside it. Every band 1..N must be there, of that frame and of one
/// frame size; otherwise nothing is written. The bands are kept. With --shot, a shot that
/// writes previews gets the PNG of each merged frame too.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The frames' EXR files to assemble (e.g. `renders/shafts/v001/shafts_v001.0042.exr`).
    #[arg(required_unless_present = "shot", conflicts_with = "shot", value_name = "FRAME")]
    pub files: Vec<PathBuf>,
    /// Merge the frames of this shot (its scene file), named by its output pattern.
    #[arg(long, value_name = "SCENE")]
    pub shot: Option<PathBuf>,
    /// With --shot: the frames to merge (replaces shot.frames).
    #[arg(long, value_name = "RANGE", requires = "shot")]
    pub frames: Option<String>,
    /// With --shot: override a scene key, as the render did (e.g. `--set shot.version=2`).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "shot")]
    pub set: Vec<String>,
    /// Merge the bands of a split into N (`NAME.tileIofN.exr`), ignoring those of another
    /// split left beside them [default: the bands there, which must be of one split].
    #[arg(long, value_name = "N")]
    pub tiles: Option<usize>,
    /// No summary.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: MergeArgs) -> Result<()> {
    // Each frame's EXR, and its preview if the shot writes one.
    let frames: Vec<(PathBuf, Option<PathBuf>)> = match &args.shot {
        None => args.files.iter().map(|f| (f.clone(), None)).collect(),
        Some(scene) => {
            let frames = match &args.frames {
                Some(t) => Some(Frames::parse(t).map_err(|e| anyhow::anyhow!("--frames {t}: {e}"))?),
                None => None,
            };
            let desc = sunshaft::scene::file::load_scene(scene, &args.set)?;
            if desc.shot.is_none() {
                anyhow::bail!("{}: no [shot] table: name the frames' EXR files instead of --shot", scene.display());
            }
            let shot = Shot::new(desc, ShotOptions { frames, ..Default::default() })?;
            if shot.next_version {
                anyhow::bail!(
                    "{}: shot.version = \"next\" would be a new version: give the version the bands were rendered \
                     in, e.g. --set shot.version={}",
                    scene.display(),
                    shot.version.saturating_sub(1).max(1)
                );
            }
            shot.frames.as_slice().iter().map(|&f| (shot.output(f), shot.preview(f))).collect()
        }
    };
    for (frame, preview) in &frames {
        crate::render_cmd::check_extension(frame, "exr", "merge")?;
        let bands = bands_of(frame, args.tiles)?;
        let (image, info) = band::merge(&bands)?;
        exr::write_exr(frame, &image).with_context(|| format!("writing {}", frame.display()))?;
        if let Some(p) = preview {
            png::write_png(p, &image, &png::Preview { exposure: 1.0 })
                .with_context(|| format!("writing {}", p.display()))?;
        }
        if !args.quiet {
            eprintln!(
                "sunshaft: merged {} bands of frame {} ({}×{}) → {}",
                info.count,
                info.frame,
                info.frame_width,
                info.frame_height,
                frame.display()
            );
        }
    }
    Ok(())
}

/// The band files of `frame`: `STEM.tileIofN.EXT` in its folder (of `tiles` = N only, when
/// given), sorted by name.
fn bands_of(frame: &Path, tiles: Option<usize>) -> Result<Vec<PathBuf>> {
    let folder = frame.parent().filter(|f| !f.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = frame.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let prefix = format!("{stem}.tile");
    let entries = std::fs::read_dir(folder).with_context(|| format!("listing {}", folder.display()))?;
    let mut bands: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_prefix(&prefix)
                .and_then(|rest| rest.rsplit_once('.'))
                .and_then(|(band, _)| band.split_once("of"))
                .is_some_and(|(i, n)| {
                    i.parse::<usize>().is_ok() && n.parse::<usize>().is_ok_and(|n| tiles.is_none_or(|t| t == n))
                })
        })
        .map(|e| e.path())
        .collect();
    bands.sort();
    if bands.is_empty() {
        anyhow::bail!("{}: no bands ({prefix}IofN.exr) beside it to merge", frame.display());
    }
    Ok(bands)
}
