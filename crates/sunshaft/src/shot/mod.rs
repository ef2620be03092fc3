//! Shots: a scene rendered over a range of frames, as a render manager runs it — the camera
//! and the sun keyed ([`anim`], or a Nuke `.chan` camera, [`chan`]), an OBJ file per frame
//! or the built-in ocean at each frame's time, outputs named by the pipeline's pattern
//! ([`pattern`]) for the frames of a range ([`frames`]).
//!
//! A [`Shot`] is prepared once per run (the scene parsed and validated, the `.chan` file
//! read, the version resolved, every input of the range checked); [`Shot::frame`] then gives
//! the still scene of one frame, which [`crate::scene::Scene::load`] prepares.

pub mod anim;
pub mod chan;
pub mod frames;
pub mod pattern;
pub mod state;

use crate::scene::{SceneDesc, SurfaceDesc};
use crate::{Error, Result};
use anim::{CameraKey, CameraPose, CameraTrack, SunTrack};
use chan::RotationOrder;
use frames::Frames;
use pattern::{Fields, Pattern};
use std::path::{Path, PathBuf};

/// `[shot]` as written (see the scene reader for each key's meaning and default).
#[derive(Debug, Clone, PartialEq)]
pub struct ShotDesc {
    /// The frames to render (`shot.frames`, e.g. `1-240`). Default frame 1.
    pub frames: Frames,
    /// Frames per second: frame N of the built-in ocean is at its `time` + N / fps. Default 24.
    pub fps: f64,
    /// The asset name in output names (`{asset}`). Default `sunshaft`.
    pub asset: String,
    /// The version in output names (`{version}`). Default 1.
    pub version: Version,
    /// The EXR name pattern, relative to `base_dir` (the scene file's folder).
    pub output: Pattern,
    /// The deep image's name pattern, if one is written.
    pub deep_output: Option<Pattern>,
    /// The scene file's folder, which the name patterns are relative to.
    pub base_dir: PathBuf,
    /// Whether a PNG preview goes beside each EXR.
    pub preview: bool,
}

/// `shot.version`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    /// This version (≥ 1).
    Number(u32),
    /// One more than the highest that exists.
    Next,
}

/// How the camera moves.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CameraAnimation {
    /// It does not: `[camera]` alone.
    #[default]
    None,
    /// `[[camera.keys]]`, sorted by frame (lengths in metres).
    Keys(Vec<CameraKey>),
    /// `camera.chan`, read when the shot is prepared.
    Chan {
        /// The `.chan` file, resolved against the scene file's folder.
        path: PathBuf,
        /// The order of its rotations (`camera.rotation_order`). Default ZXY (Nuke's).
        order: RotationOrder,
    },
}

/// What the command line changes about a shot.
#[derive(Debug, Clone, Default)]
pub struct ShotOptions {
    /// `--frames`: replaces `shot.frames` (and makes a scene without `[shot]` a shot).
    pub frames: Option<Frames>,
    /// `-o`: the output (a pattern in a shot, a plain file name for a still), relative to
    /// the current folder.
    pub output: Option<PathBuf>,
    /// `--deep`: the deep image (a pattern in a shot), relative to the current folder.
    pub deep: Option<PathBuf>,
}

/// A shot prepared for rendering frame by frame.
#[derive(Debug, Clone)]
pub struct Shot {
    /// The scene as parsed (its camera and sun are those of frames without keys).
    pub desc: SceneDesc,
    /// The frames to render: `--frames`, else `shot.frames`, else frame 1.
    pub frames: Frames,
    /// Frames per second (`shot.fps`; 24 for a scene without `[shot]`).
    pub fps: f64,
    /// The asset name in output names (`shot.asset`; `sunshaft` for a scene without `[shot]`).
    pub asset: String,
    /// The version (resolved if it was "next").
    pub version: u32,
    /// Whether the version was "next" (a new one each run).
    pub next_version: bool,
    /// A still: no `[shot]` table and no `--frames`. Its one output is named as given, and
    /// its ocean is at `time` exactly.
    pub still: bool,
    /// Whether a PNG preview goes beside each EXR (a still's is decided by the command line).
    pub preview: bool,
    output: Output,
    deep: Option<Output>,
    camera: Option<CameraTrack>,
    sun: Option<SunTrack>,
    /// The OBJ file name pattern and its folder, when `surface.obj` names a sequence.
    sequence: Option<(PathBuf, Pattern)>,
}

/// Where a shot's EXRs go.
#[derive(Debug, Clone)]
enum Output {
    /// A still's one file.
    File(PathBuf),
    /// A pattern, relative to `base`.
    Pattern { pattern: Pattern, base: PathBuf },
}

/// The default output of a still.
pub const STILL_OUTPUT: &str = "sunshaft.exr";

impl Shot {
    /// Prepares `desc` as a shot: reads the `.chan` file, resolves the version, and checks
    /// that a range of frames has `{frame}` in its output names and that every file of an
    /// OBJ sequence exists (each error names the frame).
    pub fn new(desc: SceneDesc, options: ShotOptions) -> Result<Shot> {
        crate::scene::limits::check(&desc)?;
        let still = desc.shot.is_none() && options.frames.is_none();
        let shot = desc.shot.clone();
        let frames = options.frames.or_else(|| shot.as_ref().map(|s| s.frames.clone())).unwrap_or(Frames::single(1));
        let fps = shot.as_ref().map_or(24.0, |s| s.fps);
        let asset = shot.as_ref().map_or_else(|| "sunshaft".to_string(), |s| s.asset.clone());
        let (output, key) = match (&options.output, &shot) {
            (Some(o), _) if still => (Output::File(o.clone()), "-o"),
            (Some(o), _) => (Output::Pattern { pattern: pattern_option(o, "-o")?, base: PathBuf::new() }, "-o"),
            (None, Some(s)) => (Output::Pattern { pattern: s.output.clone(), base: s.base_dir.clone() }, "shot.output"),
            (None, None) if still => (Output::File(PathBuf::from(STILL_OUTPUT)), "-o"),
            (None, None) => {
                let pattern = Pattern::parse(STILL_OUTPUT).expect("a plain name parses");
                (Output::Pattern { pattern, base: PathBuf::new() }, "-o")
            }
        };
        if let Output::Pattern { pattern, .. } = &output
            && frames.is_sequence()
            && !pattern.has_frame()
        {
            return Err(Error::Invalid(format!(
                "{key} `{}` names one file, but frames {frames} are {} frames: put the frame number in it, \
                 e.g. `{{frame:04}}` or `####`",
                pattern.as_str(),
                frames.len()
            )));
        }
        let first = frames.as_slice()[0];
        let version = match (shot.as_ref().map(|s| s.version), &output) {
            (None, _) | (Some(Version::Next), Output::File(_)) => 1,
            (Some(Version::Number(v)), _) => v,
            (Some(Version::Next), Output::Pattern { pattern, base }) => {
                pattern.next_version(base, &Fields { asset: &asset, version: 0, frame: first })
            }
        };
        let camera = match &desc.camera_animation {
            CameraAnimation::None => None,
            CameraAnimation::Keys(keys) => Some(CameraTrack::new(keys)),
            CameraAnimation::Chan { path, order } => {
                Some(CameraTrack::new(&chan::read_chan(path, *order, desc.units)?))
            }
        };
        let sun = (!desc.sun.keys.is_empty()).then(|| SunTrack::new(&desc.sun.keys));
        // A sequence's frame number is in the file's name (the folders are taken as they
        // are: a `#` or `{` in a folder's name is no field).
        let sequence = match &desc.surface {
            SurfaceDesc::Obj(path) => {
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let p = Pattern::parse(&name).map_err(|e| Error::scene("scene", "surface.obj", e))?;
                p.has_frame().then(|| (path.parent().map(Path::to_path_buf).unwrap_or_default(), p))
            }
            _ => None,
        };
        let preview = shot.as_ref().is_some_and(|s| s.preview);
        let deep = match (&options.deep, &shot) {
            (Some(d), _) if still => Some(Output::File(d.clone())),
            (Some(d), _) => Some(Output::Pattern { pattern: pattern_option(d, "--deep")?, base: PathBuf::new() }),
            (None, Some(s)) => {
                s.deep_output.clone().map(|pattern| Output::Pattern { pattern, base: s.base_dir.clone() })
            }
            (None, None) => None,
        };
        if let Some(Output::Pattern { pattern, .. }) = &deep
            && frames.is_sequence()
            && !pattern.has_frame()
        {
            return Err(Error::Invalid(format!(
                "the deep output `{}` names one file for {} frames: put the frame number in it",
                pattern.as_str(),
                frames.len()
            )));
        }
        let next_version = shot.as_ref().is_some_and(|s| s.version == Version::Next);
        let shot = Shot {
            desc,
            frames,
            fps,
            asset,
            version,
            next_version,
            still,
            preview,
            output,
            deep,
            camera,
            sun,
            sequence,
        };
        shot.check_inputs()?;
        if let Some(deep) = shot.deep_output(first)
            && deep == shot.output(first)
        {
            return Err(Error::Invalid(format!(
                "the deep output {} is the EXR output too: name it apart (shot.deep_output or --deep)",
                deep.display()
            )));
        }
        Ok(shot)
    }

    /// Every input file of every frame exists (the OBJ sequence's), checked before any frame
    /// is rendered; the error names the first missing file and its frame.
    fn check_inputs(&self) -> Result<()> {
        let Some((folder, pattern)) = &self.sequence else {
            return Ok(());
        };
        for &frame in self.frames.as_slice() {
            let path = folder.join(pattern.expand(&self.fields(frame)));
            if !path.is_file() {
                let err = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file (an OBJ of the sequence)");
                return Err(Error::Frame { frame, source: Box::new(Error::io(path, err)) });
            }
        }
        Ok(())
    }

    fn fields(&self, frame: i64) -> Fields<'_> {
        Fields { asset: &self.asset, version: self.version, frame }
    }

    /// The still scene of `frame`: the camera and the sun at that frame, its OBJ file, the
    /// ocean at `time + frame / fps` (a still's at `time`). A pose that cannot be rendered
    /// (the camera's aim on itself, the sun below the horizon) is an error naming the frame.
    pub fn frame(&self, frame: i64) -> Result<SceneDesc> {
        let mut d = self.desc.clone();
        let err = |msg: String| Error::Frame { frame, source: Box::new(Error::Invalid(msg)) };
        let f = frame as f64;
        if let Some(track) = &self.camera {
            let c = &d.camera;
            let rest =
                CameraPose { position: c.position, look_at: c.look_at, up: c.up, vertical_fov_deg: c.vertical_fov_deg };
            let pose = track.at(f, rest);
            let view = (pose.look_at - pose.position).normalize_or_zero();
            if view == glam::DVec3::ZERO || view.cross(pose.up.normalize_or_zero()).length() < 1e-9 {
                return Err(err(format!(
                    "the keyed camera has no view: position {}, look_at {}, up {} (the aim on the camera, or up along the view)",
                    pose.position, pose.look_at, pose.up
                )));
            }
            let c = &mut d.camera;
            (c.position, c.look_at, c.up, c.vertical_fov_deg) =
                (pose.position, pose.look_at, pose.up, pose.vertical_fov_deg);
        }
        if let Some(track) = &self.sun {
            let (direction, irradiance) = track.at(f, (d.sun.direction, d.sun.irradiance));
            if direction.y >= 0.0 {
                return Err(err(format!("the keyed sun's direction {direction} does not point down (y < 0)")));
            }
            (d.sun.direction, d.sun.irradiance) = (direction, irradiance);
        }
        if let Some((folder, pattern)) = &self.sequence {
            d.surface = SurfaceDesc::Obj(folder.join(pattern.expand(&self.fields(frame))));
        }
        if let SurfaceDesc::Ocean(o) = &mut d.surface
            && !self.still
        {
            o.time += f / self.fps;
        }
        Ok(d)
    }

    /// The EXR of `frame`.
    pub fn output(&self, frame: i64) -> PathBuf {
        self.name(&self.output, frame)
    }

    /// The deep EXR of `frame`, if the shot writes one.
    pub fn deep_output(&self, frame: i64) -> Option<PathBuf> {
        self.deep.as_ref().map(|o| self.name(o, frame))
    }

    fn name(&self, output: &Output, frame: i64) -> PathBuf {
        match output {
            Output::File(p) => p.clone(),
            Output::Pattern { pattern, base } => base.join(pattern.expand(&self.fields(frame))),
        }
    }

    /// The PNG preview of `frame`, if the shot writes one: the EXR's name with `.png`.
    pub fn preview(&self, frame: i64) -> Option<PathBuf> {
        self.preview.then(|| self.output(frame).with_extension("png"))
    }
}

/// A command-line pattern (`-o`, `--deep`).
fn pattern_option(path: &Path, option: &str) -> Result<Pattern> {
    Pattern::parse(&path.to_string_lossy()).map_err(|e| Error::Invalid(format!("{option}: {e}")))
}

/// `name.exr` → `name.tile3of8.exr`: the file of band `index` (1-based) of `count`.
pub fn tile_path(path: &Path, index: usize, count: usize) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_else(|| "exr".into());
    path.with_file_name(format!("{stem}.tile{index}of{count}.{ext}"))
}

#[cfg(test)]
mod tests;
