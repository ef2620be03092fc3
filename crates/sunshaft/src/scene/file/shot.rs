//! The keys of a scene file that make it a shot: `[shot]` (frames, fps, naming), the
//! top-level `units`, the camera's `[[camera.keys]]` or `camera.chan`, and `[[sun.keys]]`.
//! Each is documented where it is read, as in [`super`].

use super::keys::{Bound, Section, describe};
use crate::Result;
use crate::shot::anim::{CameraKey, SunKey};
use crate::shot::chan::RotationOrder;
use crate::shot::frames::Frames;
use crate::shot::pattern::Pattern;
use crate::shot::{CameraAnimation, ShotDesc, Version};
use glam::DVec3;
use std::path::Path;
use toml::Value;

pub(super) const SHOT_KEYS: &[&str] = &["frames", "fps", "asset", "version", "output", "preview", "deep_output"];
pub(super) const CAMERA_KEY_KEYS: &[&str] = &["frame", "position", "look_at", "up", "vertical_fov_deg"];
pub(super) const SUN_KEY_KEYS: &[&str] = &["frame", "direction", "elevation_deg", "azimuth_deg", "irradiance"];

/// The named units, in metres per unit.
const UNITS: &[(&str, f64)] = &[("m", 1.0), ("cm", 0.01), ("mm", 0.001), ("ft", 0.3048), ("in", 0.0254)];

/// `units` (top level): the unit of every length in the scene file, the OBJ files and the
/// `.chan` file — "m" (default), "cm" (Maya's), "mm", "ft", "in", or a number of metres per
/// unit (> 0). Coefficients (sigma_a, sigma_s, attenuation) stay per metre, wind speeds in
/// m/s and the ocean's fetch in km. Everything is converted to metres on reading.
pub(super) fn units(s: &Section) -> Result<f64> {
    match s.get("units") {
        None => Ok(1.0),
        Some(Value::String(name)) => UNITS.iter().find(|(n, _)| n == name).map(|u| u.1).ok_or_else(|| {
            let names: Vec<&str> = UNITS.iter().map(|u| u.0).collect();
            s.err(
                "units",
                format!("unknown unit \"{name}\" (expected one of {} or metres per unit, a number)", names.join(", ")),
            )
        }),
        Some(_) => s.float("units", 1.0, Bound::Gt(0.0)),
    }
}

/// `[shot]`: the frames to render and how the outputs are named. Without it a scene is a
/// still (one image, named by `-o`).
pub(super) fn shot(s: &Section, base_dir: &Path) -> Result<ShotDesc> {
    // `frames`: the frames, e.g. "1-240", "1-240x2" (every 2nd), "1,5,10-20", or one frame
    // as a number or string. Default "1". `--frames` overrides it.
    let frames = match s.get("frames") {
        None => Frames::single(1),
        Some(Value::Integer(n)) => Frames::single(*n),
        Some(Value::String(t)) => Frames::parse(t).map_err(|e| s.err("frames", e))?,
        Some(v) => return Err(s.err("frames", format!("expected a frame range like \"1-240\", found {}", describe(v)))),
    };
    // `fps`: frames per second (> 0): frame N of the built-in ocean is its `time` + N / fps.
    // Default 24.
    let fps = s.float("fps", 24.0, Bound::Gt(0.0))?;
    // `asset`: the asset name in output names ({asset}); letters, digits, `_`, `-`, `.`.
    // Default "sunshaft".
    let asset = s.opt_str("asset")?.unwrap_or("sunshaft").to_string();
    if asset.is_empty()
        || !asset.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        || asset.starts_with('.')
    {
        return Err(s.err(
            "asset",
            format!("must be letters, digits, `_`, `-` or `.`, not starting with `.` (found {asset:?})"),
        ));
    }
    // `version`: the version in output names ({version}), an integer >= 1, or "next": one
    // more than the highest version that exists on disk (a new version each run: give the
    // number to resume one). Default 1.
    let version = match s.get("version") {
        Some(Value::String(t)) if t == "next" => Version::Next,
        Some(Value::String(t)) => {
            return Err(s.err("version", format!("expected an integer >= 1 or \"next\", found {t:?}")));
        }
        _ => Version::Number(s.int("version", 1, 1, u64::from(u32::MAX))? as u32),
    };
    // `output`: the EXR of each frame, a pattern with {asset}, {version:03}, {frame:04} (or
    // `####`), relative to the scene file's folder. The PNG preview, when `preview` is on,
    // is the same name with .png. Default
    // "renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr".
    let text = s.opt_str("output")?.unwrap_or("renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr");
    let output = Pattern::parse(text).map_err(|e| s.err("output", e))?;
    if !text.to_ascii_lowercase().ends_with(".exr") {
        return Err(s.err("output", format!("must end in .exr (found {text:?})")));
    }
    // `preview`: also write a PNG preview of each frame (true/false). Default false.
    let preview = match s.get("preview") {
        None => false,
        Some(Value::Boolean(b)) => *b,
        Some(v) => return Err(s.err("preview", format!("expected true or false, found {}", describe(v)))),
    };
    // `deep_output`: also write a deep image of each frame (see [deep]), named by this
    // pattern (as `output`). Default: none.
    let deep_output = match s.opt_str("deep_output")? {
        None => None,
        Some(t) if !t.to_ascii_lowercase().ends_with(".exr") => {
            return Err(s.err("deep_output", format!("must end in .exr (found {t:?})")));
        }
        Some(t) => Some(Pattern::parse(t).map_err(|e| s.err("deep_output", e))?),
    };
    Ok(ShotDesc { frames, fps, asset, version, output, deep_output, base_dir: base_dir.to_path_buf(), preview })
}

/// The frame of one key (`[[camera.keys]]`, `[[sun.keys]]`): a number (fractional frames
/// are fine).
fn key_frame(s: &Section) -> Result<f64> {
    if !s.has("frame") {
        return Err(s.err("frame", "every key needs its frame"));
    }
    s.float("frame", 0.0, Bound::Any)
}

/// Sorts keys by frame; a frame given twice is an error naming both keys.
fn sorted<K: Clone>(mut keys: Vec<(String, f64, K)>, s: &Section, what: &str) -> Result<Vec<K>> {
    keys.sort_by(|a, b| a.1.total_cmp(&b.1));
    if let Some(w) = keys.windows(2).find(|w| w[0].1 == w[1].1) {
        let msg = format!("frame {} is keyed twice (also in `{}`)", w[0].1, w[0].0);
        return Err(s.ctx().err(&format!("{}.frame", w[1].0), format!("{what}: {msg}")));
    }
    Ok(keys.into_iter().map(|k| k.2).collect())
}

/// `[[camera.keys]]` or `camera.chan` (not both), and `camera.rotation_order`.
pub(super) fn camera_animation(s: &Section, base_dir: &Path) -> Result<CameraAnimation> {
    // `rotation_order`: the order of the .chan file's rotations (any of XYZ, XZY, YXZ, YZX,
    // ZXY, ZYX: the first applied first, about the world axes). Default "ZXY" (Nuke's).
    let order = match s.opt_str("rotation_order")? {
        None => RotationOrder::ZXY,
        Some(t) => RotationOrder::parse(t).ok_or_else(|| {
            s.err("rotation_order", format!("expected one of {}, found {t:?}", RotationOrder::NAMES.join(", ")))
        })?,
    };
    let tables = s.tables("keys")?;
    // `chan`: a Nuke .chan file (one line per frame: frame tx ty tz rx ry rz [vfov], degrees),
    // relative to the scene file's folder; its lengths in `units`.
    if let Some(path) = s.opt_str("chan")? {
        if !tables.is_empty() {
            let msg = "give either `camera.chan` or `[[camera.keys]]`, not both";
            return Err(s.ctx().err_among(&s.key("chan"), &[s.key("keys")], msg));
        }
        if path.is_empty() {
            return Err(s.err("chan", "must not be empty"));
        }
        return Ok(CameraAnimation::Chan { path: base_dir.join(path), order });
    }
    if tables.is_empty() {
        return Ok(CameraAnimation::None);
    }
    // `[[camera.keys]]`: keys of the camera, each a `frame` and any of `position`, `look_at`,
    // `up` and `vertical_fov_deg` (as in [camera]); each value is interpolated between the
    // keys that give it (monotone cubic, held before the first and after the last) and stays
    // at [camera]'s where no key gives it.
    let mut keys = Vec::new();
    for (i, table) in tables.into_iter().enumerate() {
        let path = format!("{}[{i}]", s.key("keys"));
        let k = Section::new(s.ctx(), &path, Some(table), CAMERA_KEY_KEYS)?;
        let key = CameraKey {
            frame: key_frame(&k)?,
            position: k.opt_vec3("position")?,
            look_at: k.opt_vec3("look_at")?,
            up: k.opt_vec3("up")?,
            vertical_fov_deg: k.opt_float("vertical_fov_deg", Bound::Open(0.0, 180.0))?,
        };
        if key.up.is_some_and(|u| u.length() == 0.0) {
            return Err(k.err("up", "must not be zero"));
        }
        keys.push((path, key.frame, key));
    }
    Ok(CameraAnimation::Keys(sorted(keys, s, "camera.keys")?))
}

/// `[[sun.keys]]`: keys of the sun, each a `frame` and any of `direction` (or
/// `elevation_deg` and `azimuth_deg`, as in [sun]) and `irradiance`.
pub(super) fn sun_keys(s: &Section, to_direction: impl Fn(&Section) -> Result<Option<DVec3>>) -> Result<Vec<SunKey>> {
    let mut keys = Vec::new();
    for (i, table) in s.tables("keys")?.into_iter().enumerate() {
        let path = format!("{}[{i}]", s.key("keys"));
        let k = Section::new(s.ctx(), &path, Some(table), SUN_KEY_KEYS)?;
        let irradiance = if k.has("irradiance") { Some(k.rgb("irradiance", DVec3::ONE)?) } else { None };
        let key = SunKey { frame: key_frame(&k)?, direction: to_direction(&k)?, irradiance };
        keys.push((path, key.frame, key));
    }
    sorted(keys, s, "sun.keys")
}
