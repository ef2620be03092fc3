//! Limits before allocation: a scene that would need more memory than the machine has is
//! refused at validation, with the key that asks for it and the estimate, before anything
//! big is allocated (a farm node that swaps or is killed by the kernel helps nobody).
//!
//! The estimates are measured, not derived: on the production frame (131,072 triangles,
//! 1920×1080) a render peaks at about 220 MB, of which the image and its tiles take about
//! 40 bytes a pixel and the surface, its beams, their views and the BVH about 1.2 kB a
//! triangle (BENCHMARKS.md); an OBJ file's mesh takes about 4 times its size while it is read.

use super::{SceneDesc, SurfaceDesc};
use crate::{Error, Result};

/// Bytes a pixel needs while rendering (the image and the tiles' results).
const BYTES_PER_PIXEL: u64 = 40;
/// Bytes a surface triangle needs (the mesh, its beam, the beam's view, the BVH).
const BYTES_PER_TRIANGLE: u64 = 1200;
/// Bytes an OBJ file's byte needs while it is read (the text, then the mesh).
const BYTES_PER_OBJ_BYTE: u64 = 4;

/// The default `render.max_memory`: half the machine's memory (Linux: MemTotal in
/// /proc/meminfo), or 8 GiB where that cannot be read.
pub fn default_max_memory() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
        line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
    });
    total.map_or(8 << 30, |t| t / 2)
}

/// `"8G"`, `"512M"`, `"64k"`, a plain number of bytes (binary units: G = 2³⁰).
pub fn parse_size(text: &str) -> Option<u64> {
    let t = text.trim();
    let (digits, unit) = t.split_at(t.find(|c: char| !c.is_ascii_digit() && c != '.').unwrap_or(t.len()));
    let value: f64 = digits.parse().ok()?;
    let scale = match unit.trim().to_ascii_uppercase().trim_end_matches(['B', 'I']) {
        "" => 1u64,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        "T" => 1 << 40,
        _ => return None,
    };
    let bytes = value * scale as f64;
    (bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// `bytes` for people: `1.6 TB`, `380 MB`.
pub fn describe_size(bytes: u64) -> String {
    let b = bytes as f64;
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        _ => format!("{:.0} MB", b / 1e6),
    }
}

/// Refuses `desc` if its image or its surface would need more than `render.max_memory`
/// (naming the key and the estimate); called before the surface is read or generated.
pub fn check(desc: &SceneDesc) -> Result<()> {
    let limit = desc.render.max_memory.unwrap_or_else(default_max_memory);
    let c = &desc.camera;
    let pixels = (c.width as u64).saturating_mul(c.height as u64);
    let image = pixels.saturating_mul(BYTES_PER_PIXEL);
    let (surface, key) = match &desc.surface {
        SurfaceDesc::Ocean(o) => {
            let triangles = 2 * (o.resolution as u64).pow(2) * o.tiles[0] as u64 * o.tiles[1] as u64;
            (triangles.saturating_mul(BYTES_PER_TRIANGLE), "surface.ocean.resolution and surface.ocean.tiles")
        }
        SurfaceDesc::Waves(w) => {
            let triangles = 2 * (w.resolution as u64 - 1).pow(2);
            (triangles.saturating_mul(BYTES_PER_TRIANGLE), "surface.waves.resolution")
        }
        SurfaceDesc::Obj(path) => {
            let size = std::fs::metadata(path).map_or(0, |m| m.len());
            (size.saturating_mul(BYTES_PER_OBJ_BYTE).max(size / 8 * BYTES_PER_TRIANGLE), "surface.obj")
        }
    };
    let need = image.saturating_add(surface);
    if need <= limit {
        return Ok(());
    }
    let (what, key) = if image >= surface {
        (format!("a {}×{} image", c.width, c.height), "camera.width and camera.height")
    } else {
        (format!("the surface ({key})"), key)
    };
    Err(Error::Invalid(format!(
        "{key}: {what} needs about {} of memory, more than render.max_memory ({}; default: half the machine's): \
         render a smaller image or surface, or raise render.max_memory",
        describe_size(need),
        describe_size(limit)
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_size("8G"), Some(8 << 30));
        assert_eq!(parse_size("512M"), Some(512 << 20));
        assert_eq!(parse_size("1.5GiB"), Some(3 << 29));
        assert_eq!(parse_size("64k"), Some(64 << 10));
        assert_eq!(parse_size("1000"), Some(1000));
        for bad in ["", "G", "-1G", "8X", "0", "1e400"] {
            assert_eq!(parse_size(bad), None, "{bad}");
        }
        assert_eq!(describe_size(1_600_000_000_000), "1.6 TB");
        assert!(default_max_memory() > 1 << 20);
    }
}
