//! What of a shot is on disk: for each frame (or band of a frame) whether its outputs are
//! complete, missing or partial. The renderer's resume skips a frame that is complete, and
//! `sunshaft farm status` reports the same test, so that what the report calls done is what a
//! re-queued task will skip.
//!
//! Complete means every output reads back whole at the frame's size: the EXR (a band: as the
//! same band of the same frame), the deep EXR, and the PNG preview is not empty. A file cut
//! short by a kill fails to read back, so a partial frame is rendered again.

use super::{Shot, tile_path};
use crate::output::band::{self, Band};
use crate::output::{deep, exr};
use crate::render::band_rows;
use std::path::{Path, PathBuf};

/// The files one frame (or one band of it) writes.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFiles {
    /// The EXR (the band's file for a band).
    pub exr: PathBuf,
    /// The PNG preview, if one is written.
    pub png: Option<PathBuf>,
    /// The deep image, if one is written.
    pub deep: Option<PathBuf>,
    /// The band, for a band file (`--tile I/N`).
    pub band: Option<Band>,
}

/// Whether a frame's (or a band's) outputs are on disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum State {
    /// Every output reads back whole.
    Complete,
    /// None of its outputs exists.
    Missing,
    /// Some exist but not all read back whole: why, file by file.
    Partial(Vec<String>),
}

impl Shot {
    /// The files of `frame`: its EXR and, when the shot writes them, the preview (unless
    /// `no_png`) and the deep image; with `tile` = (I, N), band I's file alone.
    pub fn files(&self, frame: i64, tile: Option<(usize, usize)>, no_png: bool) -> FrameFiles {
        let exr = self.output(frame);
        match tile {
            Some((index, count)) => {
                let (width, height) = (self.desc.camera.width, self.desc.camera.height);
                let rows = band_rows(height, index - 1, count);
                let band = Band { frame, index, count, top: rows.start, frame_width: width, frame_height: height };
                FrameFiles { exr: tile_path(&exr, index, count), png: None, deep: None, band: Some(band) }
            }
            None => FrameFiles {
                png: self.preview(frame).filter(|_| !no_png),
                deep: self.deep_output(frame),
                exr,
                band: None,
            },
        }
    }

    /// What of `files` (of this shot, see [`Shot::files`]) is on disk.
    pub fn state(&self, files: &FrameFiles) -> State {
        let (width, height) = (self.desc.camera.width, self.desc.camera.height);
        let mut present = 0;
        let mut problems = Vec::new();
        let mut check = |path: &Path, whole: Result<(), String>| {
            if std::fs::symlink_metadata(path).is_err() {
                problems.push(format!("{} is missing", path.display()));
                return;
            }
            present += 1;
            if let Err(why) = whole {
                problems.push(format!("{} {why}", path.display()));
            }
        };
        let exr_whole = match &files.band {
            Some(b) => match band::read_band(&files.exr) {
                Ok((image, got)) if got == *b && image.height == band_rows(height, b.index - 1, b.count).len() => {
                    Ok(())
                }
                Ok((_, got)) => Err(format!(
                    "is band {}/{} of frame {} at {}×{}, not this one",
                    got.index, got.count, got.frame, got.frame_width, got.frame_height
                )),
                Err(e) => Err(format!("does not read back ({e})")),
            },
            None => match exr::read_exr(&files.exr) {
                Ok((image, _)) if (image.width, image.height) == (width, height) => Ok(()),
                Ok((image, _)) => Err(format!("is {}×{}, not {width}×{height}", image.width, image.height)),
                Err(e) => Err(format!("does not read back ({e})")),
            },
        };
        check(&files.exr, exr_whole);
        if let Some(png) = &files.png {
            let whole = match std::fs::metadata(png) {
                Ok(m) if m.len() > 0 => Ok(()),
                _ => Err("is empty".to_string()),
            };
            check(png, whole);
        }
        if let Some(d) = &files.deep {
            let whole = match deep::read_deep(d) {
                Ok(image) if (image.width, image.height) == (width, height) => Ok(()),
                Ok(image) => Err(format!("is {}×{}, not {width}×{height}", image.width, image.height)),
                Err(e) => Err(format!("does not read back ({e})")),
            };
            check(d, whole);
        }
        match (present, problems.is_empty()) {
            (_, true) => State::Complete,
            (0, false) => State::Missing,
            _ => State::Partial(problems),
        }
    }
}
