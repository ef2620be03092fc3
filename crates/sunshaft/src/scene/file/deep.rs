//! `[deep]`: how deep images are made (`sunshaft render --deep`, `shot.deep_output`).

use super::keys::Section;
use crate::Result;
use crate::deep::{DeepSettings, Depth};
use crate::output::deep::Compression;

pub(super) const DEEP_KEYS: &[&str] = &["z", "max_samples", "precision", "compression"];

/// The most samples per pixel `max_samples` may ask for.
const MAX_SAMPLES: u64 = 65_536;

pub(super) fn deep(s: &Section) -> Result<DeepSettings> {
    // `z`: what a sample's depth measures, in scene units: "planar" (along the camera's view
    // axis, as most renderers write Z) or "ray" (along the pixel's ray). Default "planar".
    let z = s.choice("z", &[("planar", Depth::Planar), ("ray", Depth::Ray)], Depth::Planar)?;
    // `max_samples`: at most this many samples per pixel, each about an equal share of the
    // pixel's light (so a holdout at any depth is off by at most about one share); 0 keeps
    // every crossed stretch (cut where stretches overlap). Integer in [0, 65536]. Default 8.
    let max_samples = s.int("max_samples", 8, 0, MAX_SAMPLES)? as usize;
    // `precision`: the colour channels (and A) as "half" (16-bit) or "float" (32-bit); Z and
    // ZBack are always float. Default "half".
    let half = s.choice("precision", &[("half", true), ("float", false)], true)?;
    // `compression`: lossless, "none", "rle" or "zips" (zlib, one scanline a chunk: what deep
    // compositing reads fastest). OpenEXR's library reads no other for deep scanlines (not
    // "zip"). Default "zips".
    if s.opt_str("compression")? == Some("zip") {
        let msg = "\"zip\" is not allowed in deep images (the OpenEXR library rejects it): use \"zips\"";
        return Err(s.err("compression", msg));
    }
    let compression = s.choice(
        "compression",
        &[("none", Compression::None), ("rle", Compression::Rle), ("zips", Compression::Zips)],
        Compression::Zips,
    )?;
    Ok(DeepSettings { z, max_samples, half, compression })
}
