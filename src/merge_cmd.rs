//! `sunshaft merge`: joins the bands that `sunshaft render --tile I/N` wrote into the frame.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use sunshaft::output::{band, exr};

/// Join the bands of frames rendered with `--tile I/N` into whole frames.
///
/// Each FRAME is a frame's EXR name (as `shot.output` or -o names it); its bands are the
/// files `NAME.tileIofN.exr` beside it. Every band 1..N must be there, of that frame and of
/// one frame size; otherwise nothing is written. The bands are kept.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The frames' EXR files to assemble (e.g. `renders/shafts/v001/shafts_v001.0042.exr`).
    #[arg(required = true, value_name = "FRAME")]
    pub frames: Vec<PathBuf>,
    /// No summary.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: MergeArgs) -> Result<()> {
    for frame in &args.frames {
        crate::render_cmd::check_extension(frame, "exr", "merge")?;
        let bands = bands_of(frame)?;
        let (image, info) = band::merge(&bands)?;
        exr::write_exr(frame, &image).with_context(|| format!("writing {}", frame.display()))?;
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

/// The band files of `frame`: `STEM.tileIofN.EXT` in its folder, sorted by name.
fn bands_of(frame: &Path) -> Result<Vec<PathBuf>> {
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
                .is_some_and(|(i, n)| i.parse::<usize>().is_ok() && n.parse::<usize>().is_ok())
        })
        .map(|e| e.path())
        .collect();
    bands.sort();
    if bands.is_empty() {
        anyhow::bail!("{}: no bands ({prefix}IofN.exr) beside it to merge", frame.display());
    }
    Ok(bands)
}
