//! Scene files: TOML text → [`SceneDesc`].
//!
//! The text is parsed into a [`toml::Table`], the `--set` overrides are written onto that table,
//! and the table is then walked by hand, key by key, filling in defaults. Walking by hand is what
//! lets every error name the exact dotted key (`camera.width: expected a positive integer, found
//! string "wide"`), suggest the closest valid key for a typo (`camera.fovv: unknown key (did you
//! mean `vertical_fov_deg`?)`) and say which range a value is out of.
//!
//! Each key is documented below where it is read (meaning, units, default) and, as a complete
//! commented scene file, in [`EXAMPLE_SCENE`]. Conventions (docs/model.md): y up, the water below
//! y = 0, lengths in metres, coefficients in 1/m, colours as linear RGB.

mod deep;
mod keys;
mod shot;
mod spans;
#[cfg(test)]
mod tests;

use super::desc::*;
use crate::surface::ocean::{OceanDesc, Spectrum};
use crate::{Error, Result};
use glam::DVec3;
use keys::{Bound, Ctx, Section, describe};
use spans::{LineIndex, Spans};
use std::path::Path;
use toml::{Table, Value};

/// A complete, fully commented scene file: every key with its meaning, units and default
/// (`sunshaft scene --example` prints it). It sets exactly the defaults, so it renders the same
/// as [`default_scene`].
pub const EXAMPLE_SCENE: &str = include_str!("example.toml");

/// The scene `sunshaft render` renders without a scene file: every key at its default, over
/// the FFT ocean with its defaults but tiled 2×2 (64 m of sea, wider than the camera sees).
/// (The defaults themselves live in the readers below, in one place.)
const DEFAULT_SCENE: &str = "\
# The default scene: everything at its default, over an FFT ocean tiled 2×2.
[surface.ocean]
tiles = [2, 2]
";

/// The origin named in errors about the default scene.
const DEFAULT_ORIGIN: &str = "<default scene>";

/// Parses scene-file text. `origin` names the file in errors; `base_dir` resolves relative paths
/// (`surface.obj`); `overrides` are `key=value` strings from `--set`, applied before validation.
pub fn parse_scene(text: &str, origin: &str, base_dir: &Path, overrides: &[String]) -> Result<SceneDesc> {
    parse(text, origin, base_dir, overrides, false)
}

/// Reads and parses a scene file. I/O errors name the path; errors in the file name it as
/// displayed; a relative `surface.obj` is resolved against the file's folder.
pub fn load_scene(path: &Path, overrides: &[String]) -> Result<SceneDesc> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_scene(&text, &path.display().to_string(), base_dir, overrides)
}

/// The embedded default scene (what `sunshaft render` with no scene file renders), with
/// `overrides` applied. An override of another surface variant replaces the default waves
/// (`--set surface.obj=sea.obj` renders that mesh; the path is relative to the current
/// directory).
pub fn default_scene(overrides: &[String]) -> Result<SceneDesc> {
    parse(DEFAULT_SCENE, DEFAULT_ORIGIN, Path::new(""), overrides, true)
}

/// [`parse_scene`]; with `replace_surface`, a surface variant set by an override removes the
/// variants the text gave (used for the default scene, whose surface is only a default).
fn parse(text: &str, origin: &str, base_dir: &Path, overrides: &[String], replace_surface: bool) -> Result<SceneDesc> {
    let mut table: Table = text.parse().map_err(|e| syntax_error(origin, text, &e))?;
    let mut overridden = Vec::new();
    for o in overrides {
        apply_override(&mut table, o, &mut overridden)?;
    }
    if replace_surface && let Some(Value::Table(surface)) = table.get_mut("surface") {
        let set_by_override = |variant: &str| {
            let key = format!("surface.{variant}");
            overridden.iter().any(|(o, _)| *o == key || o.starts_with(&format!("{key}.")))
        };
        if SURFACE_KEYS.iter().any(|v| set_by_override(v)) {
            surface.retain(|k, _| !SURFACE_KEYS.contains(&k) || set_by_override(k));
        }
    }
    let spans = Spans::of(text);
    let ctx = Ctx { file: origin, spans: &spans, overridden: &overridden, all_keys: ALL_KEYS };
    scene(&ctx, &table, base_dir)
}

/// A TOML syntax error, reported at its line and column (`scene.toml:3:7: <syntax>: ...`).
fn syntax_error(origin: &str, text: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', "; ");
    let at = e.span().map(|span| LineIndex::new(text).locate(span.start));
    Error::scene_at(origin, at, "<syntax>", message)
}

/// Writes one `--set section.key=value` override onto `root`, creating tables as needed, and
/// appends to `written` the dotted keys it assigned or created, each with the override's text
/// (errors there report `--set section.key=value`).
/// The value is read as a TOML value (`320`, `[1, 0.9, 0.8]`, `"x"`, `true`); text that is not
/// one is taken as a plain string, so `water.model=thesis` needs no quotes.
fn apply_override(root: &mut Table, text: &str, written: &mut Vec<(String, String)>) -> Result<()> {
    const USAGE: &str = "expected `section.key=value`, e.g. `camera.width=320`";
    let origin = format!("--set {text}");
    let malformed = |why: &str| Error::scene(&origin, "", format!("{why}: {USAGE}"));
    let Some((key, raw)) = text.split_once('=') else {
        return Err(malformed("no `=`"));
    };
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if key.trim().is_empty() {
        return Err(malformed("empty key"));
    }
    if parts.iter().any(|p| p.is_empty()) {
        return Err(malformed("empty key component"));
    }
    let Some((last, parents)) = parts.split_last() else {
        return Err(malformed("empty key"));
    };
    let mut table = root;
    for (i, part) in parents.iter().enumerate() {
        let path = parts[..=i].join(".");
        if !table.contains_key(*part) {
            written.push((path.clone(), text.to_string()));
        }
        let entry = table.entry(part.to_string()).or_insert_with(|| Value::Table(Table::new()));
        table = match entry {
            Value::Table(t) => t,
            other => {
                let msg = format!("cannot set `{}`: `{path}` is {}, not a table", parts.join("."), describe(other));
                return Err(Error::scene(&origin, "", msg));
            }
        };
    }
    table.insert(last.to_string(), override_value(raw.trim()));
    written.push((parts.join("."), text.to_string()));
    Ok(())
}

/// `raw` as a TOML value, or else as a plain string.
fn override_value(raw: &str) -> Value {
    if let Ok(mut t) = format!("v = {raw}").parse::<Table>()
        && t.len() == 1
        && let Some(v) = t.remove("v")
    {
        return v;
    }
    Value::String(raw.to_string())
}

const ROOT_KEYS: &[&str] = &["units", "shot", "camera", "sun", "water", "surface", "render", "deep"];
const CAMERA_KEYS: &[&str] = &[
    "position",
    "look_at",
    "up",
    "vertical_fov_deg",
    "width",
    "height",
    "near",
    "far",
    "spp",
    "keys",
    "chan",
    "rotation_order",
];
const SUN_KEYS: &[&str] = &["direction", "elevation_deg", "azimuth_deg", "irradiance", "keys"];
const WATER_KEYS: &[&str] = &["ior", "sigma_a", "sigma_s", "phase_g", "floor_depth", "model", "attenuation"];
/// The keys of `[surface]`: those of [`SURFACE_VARIANTS`].
const SURFACE_KEYS: &[&str] = &["obj", "waves", "ocean"];
const WAVES_KEYS: &[&str] = &["resolution", "size", "amplitude", "wavelength", "seed"];
const OCEAN_KEYS: &[&str] = &[
    "resolution",
    "size",
    "spectrum",
    "wind_speed",
    "wind_direction_deg",
    "fetch_km",
    "gamma",
    "depth",
    "choppiness",
    "small_wave_cutoff",
    "seed",
    "time",
    "loop_seconds",
    "tiles",
    "amplitude_scale",
];
const RENDER_KEYS: &[&str] = &["intersection", "max_iterations", "accel", "threads", "max_memory"];

/// Every table and its keys (for the hint that a key belongs in another table).
const ALL_KEYS: &[(&str, &[&str])] = &[
    ("", ROOT_KEYS),
    ("shot", shot::SHOT_KEYS),
    ("camera", CAMERA_KEYS),
    ("camera.keys", shot::CAMERA_KEY_KEYS),
    ("sun", SUN_KEYS),
    ("sun.keys", shot::SUN_KEY_KEYS),
    ("water", WATER_KEYS),
    ("surface", SURFACE_KEYS),
    ("surface.waves", WAVES_KEYS),
    ("surface.ocean", OCEAN_KEYS),
    ("render", RENDER_KEYS),
    ("deep", deep::DEEP_KEYS),
];

/// The whole scene. Top level: `units`, and the tables `[shot]`, `[camera]`, `[sun]`,
/// `[water]`, `[surface]` (required), `[render]`; anything else is an error. Lengths are
/// read in `units` and converted to metres here, once ([`SceneDesc::scale_lengths`]).
fn scene(ctx: &Ctx, root: &Table, base_dir: &Path) -> Result<SceneDesc> {
    let s = Section::new(ctx, "", Some(root), ROOT_KEYS)?;
    let units = shot::units(&s)?;
    let camera_section = Section::new(ctx, "camera", s.table("camera")?, CAMERA_KEYS)?;
    let shot = match s.table("shot")? {
        Some(t) => Some(shot::shot(&Section::new(ctx, "shot", Some(t), shot::SHOT_KEYS)?, base_dir)?),
        None => None,
    };
    let mut desc = SceneDesc {
        units,
        shot,
        camera: camera(&camera_section)?,
        camera_animation: shot::camera_animation(&camera_section, base_dir)?,
        sun: sun(&Section::new(ctx, "sun", s.table("sun")?, SUN_KEYS)?)?,
        water: water(&Section::new(ctx, "water", s.table("water")?, WATER_KEYS)?)?,
        surface: surface(&Section::new(ctx, "surface", s.table("surface")?, SURFACE_KEYS)?, base_dir)?,
        render: render(&Section::new(ctx, "render", s.table("render")?, RENDER_KEYS)?)?,
        deep: deep::deep(&Section::new(ctx, "deep", s.table("deep")?, deep::DEEP_KEYS)?)?,
    };
    desc.scale_lengths(units);
    Ok(desc)
}

/// `[camera]`: a pinhole camera under water (docs/model.md §2).
fn camera(s: &Section) -> Result<CameraDesc> {
    // `position`: the pinhole (m). Default [0, -5, 8]: 5 m below the mean surface, 8 m behind
    // the centre of the default wave patch.
    let position = s.vec3("position", DVec3::new(0.0, -5.0, 8.0))?;
    // `look_at`: a point the camera looks at (m). Default [0, 2, -2]: toward -z (the sun
    // side), tilted up 35° so that the shafts converge toward the top of the frame. Must
    // differ from `position`.
    let look_at = s.vec3("look_at", DVec3::new(0.0, 2.0, -2.0))?;
    // `up`: the camera's up direction (any length, not parallel to the view). Default [0, 1, 0].
    let up = s.vec3("up", DVec3::Y)?;
    // `vertical_fov_deg`: full vertical field of view, degrees, in (0, 180). Default 50.
    let vertical_fov_deg = s.float("vertical_fov_deg", 50.0, Bound::Open(0.0, 180.0))?;
    // `width`, `height`: image size in pixels, integers in [1, 65536]. Default 960 × 540.
    let width = s.int("width", 960, 1, 65536)? as usize;
    let height = s.int("height", 540, 1, 65536)? as usize;
    // `near`: no scattering is counted closer than this to the camera (m, >= 0; the thesis's
    // workaround for artifacts at the camera). Default 0.
    let near = s.float("near", 0.0, Bound::Ge(0.0))?;
    // `far`: view rays end at this distance along the view axis (the depth of a far plane,
    // in scene units, > near), as if an opaque card stood there. Default: none.
    let far = s.opt_float("far", Bound::Gt(0.0))?;
    if let Some(f) = far
        && f <= near
    {
        return Err(s.err("far", format!("must be > camera.near ({near}), found {f}")));
    }
    // `spp`: samples per pixel, any integer >= 1, stratified over the pixel (box filter);
    // 1 = the pixel centre. Default 1.
    let spp = s.int("spp", 1, 1, u64::from(u32::MAX))? as u32;

    let both = [s.key("look_at"), s.key("position")];
    let Some(view) = (look_at - position).try_normalize() else {
        let msg = format!("must differ from `camera.position` (both are {:?})", look_at.to_array());
        return Err(s.ctx().err_among(&s.key("look_at"), &both, msg));
    };
    let Some(up_unit) = up.try_normalize() else {
        return Err(s.err("up", "must not be zero"));
    };
    if view.cross(up_unit).length() < 1e-9 {
        let msg = "must not be parallel to the view direction (look_at - position)";
        let involved = [s.key("up"), both[0].clone(), both[1].clone()];
        return Err(s.ctx().err_among(&s.key("up"), &involved, msg));
    }
    Ok(CameraDesc { position, look_at, up, vertical_fov_deg, width, height, near, far, spp })
}

/// `[sun]`: a directional light, given either as `direction` or as `elevation_deg` and
/// `azimuth_deg` (not both); `[[sun.keys]]` animates it.
fn sun(s: &Section) -> Result<SunDesc> {
    // The default: the angles' defaults.
    let direction = sun_direction(s)?.unwrap_or_else(|| direction_from_angles(60.0, 0.0));
    // `irradiance`: RGB irradiance on a plane perpendicular to the light, just above the water
    // (W/m² or any linear unit; each >= 0; one number = grey). Default [1, 1, 1].
    let irradiance = s.rgb("irradiance", DVec3::ONE)?;
    // `[[sun.keys]]`: keys of the sun, each a `frame` and any of `direction` (or
    // `elevation_deg`/`azimuth_deg`, a missing one at its default) and `irradiance`,
    // interpolated between keys (direction per component, renormalised) and held outside.
    let keys = shot::sun_keys(s, sun_direction)?;
    Ok(SunDesc { direction, irradiance, keys })
}

/// The light's unit direction from the sun's angles (degrees).
fn direction_from_angles(elevation: f64, azimuth: f64) -> DVec3 {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    let toward_sun = DVec3::new(e.cos() * a.sin(), e.sin(), -e.cos() * a.cos());
    -toward_sun.normalize_or(DVec3::Y)
}

/// The direction a `[sun]` table or a sun key gives (`direction`, or the angles, not both);
/// `None` if it gives neither.
fn sun_direction(s: &Section) -> Result<Option<DVec3>> {
    let angles = s.has("elevation_deg") || s.has("azimuth_deg");
    if s.has("direction") && angles {
        let msg = "give either `direction` or `elevation_deg`/`azimuth_deg`, not both";
        let involved = ["direction", "elevation_deg", "azimuth_deg"].map(|k| s.key(k));
        return Err(s.ctx().err_among(&s.key("direction"), &involved, msg));
    }
    // `direction`: the direction the light travels, from the sun down into the water (any
    // length, normalised on read; y < 0). No default: the angles below are the default.
    let given = s.opt_vec3("direction")?;
    // `elevation_deg`: the sun's angle above the horizon, degrees, in (0, 90]; 90 = overhead.
    // Default 60.
    let elevation = s.float("elevation_deg", 60.0, Bound::OpenClosed(0.0, 90.0))?;
    // `azimuth_deg`: the sun's compass angle, degrees, any value (it wraps around): 0 puts the
    // sun toward -z (where the default camera looks), increasing toward +x (90 = toward +x).
    // Default 0.
    let azimuth = s.float("azimuth_deg", 0.0, Bound::Any)?;
    if given.is_none() && !angles {
        return Ok(None);
    }
    let direction = match given {
        Some(d) => {
            let Some(d) = d.try_normalize() else {
                return Err(s.err("direction", "must not be zero"));
            };
            if d.y >= 0.0 {
                let msg = format!(
                    "must point down (y < 0): it is the direction the light travels (found {:?})",
                    d.to_array()
                );
                return Err(s.err("direction", msg));
            }
            d
        }
        None => direction_from_angles(elevation, azimuth),
    };
    Ok(Some(direction))
}

/// `[water]`: the medium below y = 0.
fn water(s: &Section) -> Result<WaterDesc> {
    // `ior`: index of refraction of the water (air = 1), >= 1 (1: no refraction, no
    // reflection, the light goes straight on). Default 1.33.
    let ior = s.float("ior", 1.33, Bound::Ge(1.0))?;
    // `sigma_a`: absorption coefficient, RGB, 1/m, each >= 0 (one number = grey). Default
    // [0.35, 0.07, 0.03]: clear tropical sea water, red absorbed strongly.
    let sigma_a = s.rgb("sigma_a", DVec3::new(0.35, 0.07, 0.03))?;
    // `sigma_s`: scattering coefficient, RGB, 1/m, each >= 0 (one number = grey). Default
    // [0.04, 0.05, 0.06].
    let sigma_s = s.rgb("sigma_s", DVec3::new(0.04, 0.05, 0.06))?;
    // `phase_g`: Henyey–Greenstein asymmetry, in (-1, 1); 0 = isotropic, > 0 = forward.
    // Default 0.8 (ocean particles scatter strongly forward).
    let phase_g = s.float("phase_g", 0.8, Bound::Open(-1.0, 1.0))?;
    // `floor_depth`: an opaque floor at y = -floor_depth where view rays end (m, > 0).
    // Default: none (rays go on until they leave the water).
    let floor_depth = s.opt_float("floor_depth", Bound::Gt(0.0))?;
    // `model`: "physical" (Fresnel, HG phase, σa/σs, the exact fluence) or "thesis" (the
    // thesis's eq. 3.6 literally, with `attenuation`). Default "physical".
    let model = s.choice("model", &[("physical", Model::Physical), ("thesis", Model::Thesis)], Model::Physical)?;
    // `attenuation`: the thesis's b, RGB, 1/m, each >= 0 (one number = grey), used only by
    // model = "thesis". Default [0.0758, 0.02197, 0.0025].
    let attenuation = s.rgb("attenuation", DVec3::new(0.0758, 0.02197, 0.0025))?;
    Ok(WaterDesc { ior, sigma_a, sigma_s, phase_g, floor_depth, model, attenuation })
}

/// The surface variants, exactly one of which a scene gives: its key under `[surface]`, how it
/// is written, and how to add it.
const SURFACE_VARIANTS: &[(&str, &str, &str)] = &[
    ("obj", "`surface.obj`", "set `surface.obj = \"sea.obj\"` (an OBJ file)"),
    ("waves", "`[surface.waves]`", "add a `[surface.waves]` table (procedural waves)"),
    ("ocean", "`[surface.ocean]`", "add a `[surface.ocean]` table (an FFT ocean)"),
];

/// `[surface]`: where the water surface mesh comes from — exactly one of
/// [`SURFACE_VARIANTS`]. To add a variant (e.g. `[surface.ocean]`): add it there and to
/// [`SURFACE_KEYS`], its table and keys to [`ALL_KEYS`], a reader like [`waves`], and an arm
/// below.
fn surface(s: &Section, base_dir: &Path) -> Result<SurfaceDesc> {
    let given: Vec<_> = SURFACE_VARIANTS.iter().filter(|v| s.has(v.0)).collect();
    match given.as_slice() {
        [("obj", ..)] => {
            // `obj`: path of an OBJ file (a string; relative paths are relative to the scene
            // file's folder). The file is read later, not here.
            let path = s.opt_str("obj")?.unwrap_or_default();
            if path.is_empty() {
                return Err(s.err("obj", "must not be empty"));
            }
            Ok(SurfaceDesc::Obj(base_dir.join(path)))
        }
        [("waves", ..)] => {
            // `[surface.waves]`: a procedural surface, see `waves`.
            let section = Section::new(s.ctx(), "surface.waves", s.table("waves")?, WAVES_KEYS)?;
            Ok(SurfaceDesc::Waves(waves(&section)?))
        }
        [("ocean", ..)] => {
            // `[surface.ocean]`: a Tessendorf FFT ocean, see `ocean`.
            let section = Section::new(s.ctx(), "surface.ocean", s.table("ocean")?, OCEAN_KEYS)?;
            Ok(SurfaceDesc::Ocean(ocean(&section)?))
        }
        [] => {
            let how: Vec<&str> = SURFACE_VARIANTS.iter().map(|v| v.2).collect();
            let msg = format!("no surface: {}", keys::one_of(&how, str::to_string));
            Err(s.ctx().err("surface", msg))
        }
        several => {
            let all: Vec<&str> = SURFACE_VARIANTS.iter().map(|v| v.1).collect();
            let found: Vec<&str> = several.iter().map(|v| v.1).collect();
            let msg = format!(
                "give exactly one surface, {} (found {})",
                keys::one_of(&all, str::to_string),
                found.join(" and ")
            );
            let involved: Vec<String> = several.iter().map(|v| s.key(v.0)).collect();
            Err(s.ctx().err_among("surface", &involved, msg))
        }
    }
}

/// `[surface.waves]`: a deterministic procedural surface, a square grid centred on x = z = 0
/// displaced by a sum of sine waves.
fn waves(s: &Section) -> Result<WavesDesc> {
    // `resolution`: grid points per side, integer in [2, 8193] (2·(resolution−1)² triangles).
    // Default 80 (0.5 m cells on the default patch).
    let resolution = s.int("resolution", 80, 2, 8193)? as usize;
    // `size`: side of the square patch (m, > 0). Default 40.
    let size = s.float("size", 40.0, Bound::Gt(0.0))?;
    // `amplitude`: root-mean-square height of the surface (m, >= 0; 0 = flat). Default 0.15:
    // with the default wavelength the surface focuses the sun a few metres down, where the
    // shafts form.
    let amplitude = s.float("amplitude", 0.15, Bound::Ge(0.0))?;
    // `wavelength`: dominant wavelength (m, > 0). Default 3.
    let wavelength = s.float("wavelength", 3.0, Bound::Gt(0.0))?;
    // `seed`: seed of the wave directions and phases, a non-negative integer. Default 1.
    let seed = s.int("seed", 1, 0, i64::MAX as u64)?;
    Ok(WavesDesc { resolution, size, amplitude, wavelength, seed })
}

/// `[surface.ocean]`: a Tessendorf FFT ocean (`surface::ocean`, Tessendorf 1999): a periodic
/// patch of N×N waves drawn from a wind-driven spectrum, advanced in time by the dispersion
/// relation, centred on x = z = 0 and repeated over `tiles`.
fn ocean(s: &Section) -> Result<OceanDesc> {
    // `resolution`: grid points per side N, a power of two in [4, 4096] (2N² triangles per
    // tile). Default 128.
    let resolution = s.int("resolution", 128, 4, 4096)? as usize;
    // `size`: side L of the periodic patch (m, > 0). Default 32.
    let size = s.float("size", 32.0, Bound::Gt(0.0))?;
    // `spectrum`: "phillips" (Tessendorf's Phillips spectrum, eq. 23–24) or "jonswap"
    // (Hasselmann et al. 1973, fetch-limited, with cos² spreading). Default "phillips".
    let spectrum =
        s.choice("spectrum", &[("phillips", Spectrum::Phillips), ("jonswap", Spectrum::Jonswap)], Spectrum::Phillips)?;
    // `wind_speed`: wind speed U10 at 10 m (m/s, > 0). Default 8.
    let wind_speed = s.float("wind_speed", 8.0, Bound::Gt(0.0))?;
    // `wind_direction_deg`: direction the wind blows toward, degrees from +x toward +z.
    // Default 0.
    let wind_direction_deg = s.float("wind_direction_deg", 0.0, Bound::Any)?;
    // `fetch_km`: JONSWAP fetch, the distance over which the wind has blown (km, > 0).
    // Default 100.
    let fetch_km = s.float("fetch_km", 100.0, Bound::Gt(0.0))?;
    // `gamma`: JONSWAP peak enhancement γ (≥ 1; 1 = Pierson–Moskowitz). Default 3.3.
    let gamma = s.float("gamma", 3.3, Bound::Ge(1.0))?;
    // `depth`: water depth d (m, > 0) for the finite-depth dispersion ω² = g k tanh(k d).
    // Default: none (deep water, ω² = g k).
    let depth = s.opt_float("depth", Bound::Gt(0.0))?;
    // `choppiness`: λ of the horizontal (choppy) displacement (≥ 0; 0 = heights only).
    // Default 0.8. Where it folds the surface over, a warning gives the fraction.
    let choppiness = s.float("choppiness", 0.8, Bound::Ge(0.0))?;
    // `small_wave_cutoff`: l (m, ≥ 0) of the small-wave suppression e^{−k² l²}. Default 0.
    let small_wave_cutoff = s.float("small_wave_cutoff", 0.0, Bound::Ge(0.0))?;
    // `seed`: seed of the random amplitudes, a non-negative integer. Default 1.
    let seed = s.int("seed", 1, 0, i64::MAX as u64)?;
    // `time`: time of the surface (s); `sunshaft ocean` adds frame / fps. Default 0.
    let time = s.float("time", 0.0, Bound::Any)?;
    // `loop_seconds`: period T (s, > 0) of a seamless loop (ω quantised to multiples of
    // 2π/T). Default: none.
    let loop_seconds = s.opt_float("loop_seconds", Bound::Gt(0.0))?;
    // `tiles`: [nx, nz], how often the periodic patch repeats along x and z (integers ≥ 1),
    // without a seam. Default [1, 1]: one patch, 2N² triangles (the default scene sets
    // [2, 2]).
    let tiles = int_pair(s, "tiles", [1, 1])?;
    // `amplitude_scale`: multiplier on the wave heights (≥ 0). Default 1.
    let amplitude_scale = s.float("amplitude_scale", 1.0, Bound::Ge(0.0))?;
    let desc = OceanDesc {
        resolution,
        size,
        spectrum,
        wind_speed,
        wind_direction_deg,
        fetch_km,
        gamma,
        depth,
        choppiness,
        small_wave_cutoff,
        seed,
        time,
        loop_seconds,
        tiles,
        amplitude_scale,
    };
    // The remaining checks (a power of two, the mesh size) name their key too; reported here
    // at its line or its override.
    match crate::surface::ocean::validate(&desc, "") {
        Err(Error::Scene { key, msg, .. }) => return Err(s.ctx().err(&key, msg)),
        other => other?,
    }
    Ok(desc)
}

/// An array of two positive integers, e.g. `tiles = [2, 3]`.
fn int_pair(s: &Section, k: &str, default: [usize; 2]) -> Result<[usize; 2]> {
    let Some(v) = s.get(k) else {
        return Ok(default);
    };
    let bad = || s.err(k, format!("expected two positive integers like [2, 2], found {v}"));
    let arr = v.as_array().ok_or_else(bad)?;
    match arr.as_slice() {
        [a, b] => {
            let (Some(a), Some(b)) = (a.as_integer(), b.as_integer()) else {
                return Err(bad());
            };
            if a < 1 || b < 1 || a > 1024 || b > 1024 {
                return Err(s.err(k, format!("each must be in [1, 1024], found [{a}, {b}]")));
            }
            Ok([a as usize, b as usize])
        }
        _ => Err(bad()),
    }
}

/// `[render]`: how to render.
fn render(s: &Section) -> Result<RenderDesc> {
    // `intersection`: how view rays cross beam sides: "exact" (roots of quadratics, each beam
    // swept in depth, `beam::sweep`) or "secant" (the thesis's secant iteration on eq. 4.4,
    // events along the ray, `beam::intersect`). Default "exact".
    let intersection = s.choice(
        "intersection",
        &[("exact", Intersection::Exact), ("secant", Intersection::Secant)],
        Intersection::Exact,
    )?;
    // `max_iterations`: secant iterations, integer in [1, 1000] (used by "secant"). Default 32.
    let max_iterations = s.int("max_iterations", 32, 1, 1000)? as u32;
    // `accel`: how each ray finds the beams it may cross: "bvh" (a bounding volume hierarchy)
    // or "none" (brute force over every beam, the thesis's method). Default "bvh".
    let accel = s.choice("accel", &[("bvh", AccelKind::Bvh), ("none", AccelKind::None)], AccelKind::Bvh)?;
    // `threads`: worker threads, integer in [0, 4096]; 0 = one per core. Default 0.
    let threads = s.int("threads", 0, 0, 4096)? as usize;
    // `max_memory`: a scene whose image or surface would need more memory than this is
    // refused before anything big is allocated: a size like "8G" or "512M", or bytes.
    // Default: half the machine's memory.
    let max_memory = match s.get("max_memory") {
        None => None,
        Some(Value::String(t)) => Some(
            crate::scene::limits::parse_size(t)
                .ok_or_else(|| s.err("max_memory", format!("expected a size like \"8G\" or \"512M\", found {t:?}")))?,
        ),
        Some(_) => Some(s.int("max_memory", 0, 1, u64::MAX)?),
    };
    Ok(RenderDesc { intersection, max_iterations, accel, threads, max_memory })
}
