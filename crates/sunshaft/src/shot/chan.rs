//! Nuke's `.chan` camera files: one line per frame, `frame tx ty tz rx ry rz [vfov]`, the
//! translation in scene units, the rotations and the vertical field of view in degrees, Y up
//! (as in docs/model.md). Nuke, Maya and 3DEqualizer write them; `#` starts a comment.
//!
//! A rotation order names the axes in the order the rotations are applied, about the fixed
//! world axes: `ZXY` (Nuke's default) rolls about Z first, then tilts about X, then pans
//! about Y, the matrix R = R_Y · R_X · R_Z. The camera looks down its local −Z with +Y up:
//! its view direction is R·(0, 0, −1) and its up R·(0, 1, 0). Rotations are right-handed
//! (a positive pan about Y turns the view from −Z toward −X).

use super::anim::CameraKey;
use crate::{Error, Result};
use glam::{DMat3, DVec3};
use std::path::Path;

/// The order in which the three rotations are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RotationOrder([usize; 3]);

impl RotationOrder {
    /// Nuke's default.
    pub const ZXY: RotationOrder = RotationOrder([2, 0, 1]);

    /// `"XYZ"`, `"ZXY"`, … (any case); `None` for anything but the six orders.
    pub fn parse(text: &str) -> Option<RotationOrder> {
        let axes: Vec<usize> = text
            .chars()
            .map(|c| match c.to_ascii_uppercase() {
                'X' => Some(0),
                'Y' => Some(1),
                'Z' => Some(2),
                _ => None,
            })
            .collect::<Option<_>>()?;
        let order: [usize; 3] = axes.try_into().ok()?;
        let distinct = order[0] != order[1] && order[1] != order[2] && order[0] != order[2];
        distinct.then_some(RotationOrder(order))
    }

    /// The six orders' names, for errors.
    pub const NAMES: [&str; 6] = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"];

    /// The rotation for angles (rx, ry, rz) in degrees: the first axis's rotation applied
    /// first.
    pub fn matrix(self, degrees: DVec3) -> DMat3 {
        let r = degrees * (std::f64::consts::PI / 180.0);
        let about = [DMat3::from_rotation_x(r.x), DMat3::from_rotation_y(r.y), DMat3::from_rotation_z(r.z)];
        let [a, b, c] = self.0;
        about[c] * about[b] * about[a]
    }
}

/// The camera keys of a `.chan` file: one per line, the translation scaled by
/// `metres_per_unit`, `look_at` one metre along the view. A line that is not 7 or 8 numbers,
/// a frame given twice, or a field of view outside (0, 180) is an error naming the file and
/// line.
pub fn read_chan(path: &Path, order: RotationOrder, metres_per_unit: f64) -> Result<Vec<CameraKey>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_chan(&text, path, order, metres_per_unit)
}

/// [`read_chan`] on text; `path` names the file in errors.
pub fn parse_chan(text: &str, path: &Path, order: RotationOrder, metres_per_unit: f64) -> Result<Vec<CameraKey>> {
    let err = |line: usize, msg: String| Error::Parse { path: path.to_path_buf(), line, msg };
    let mut keys: Vec<(usize, CameraKey)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields: Vec<&str> = content.split_whitespace().collect();
        if fields.len() != 7 && fields.len() != 8 {
            let msg = format!("expected 7 or 8 columns (frame tx ty tz rx ry rz [vfov]), found {}", fields.len());
            return Err(err(line, msg));
        }
        let mut v = [0.0; 8];
        for (k, f) in fields.iter().enumerate() {
            v[k] = match f.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => return Err(err(line, format!("column {}: `{f}` is not a finite number", k + 1))),
            };
        }
        let rotation = order.matrix(DVec3::new(v[4], v[5], v[6]));
        let position = DVec3::new(v[1], v[2], v[3]) * metres_per_unit;
        let fov = (fields.len() == 8).then_some(v[7]);
        if let Some(f) = fov
            && !(f > 0.0 && f < 180.0)
        {
            return Err(err(
                line,
                format!("column 8: the vertical field of view must be in (0, 180) degrees (found {f})"),
            ));
        }
        if let Some((first, _)) = keys.iter().find(|(_, k)| k.frame == v[0]) {
            return Err(err(line, format!("frame {} is given twice (first on line {first})", v[0])));
        }
        keys.push((
            line,
            CameraKey {
                frame: v[0],
                position: Some(position),
                look_at: Some(position + rotation * DVec3::NEG_Z),
                up: Some(rotation * DVec3::Y),
                vertical_fov_deg: fov,
            },
        ));
    }
    if keys.is_empty() {
        return Err(err(text.lines().count().max(1), "no frames: a .chan file has one line per frame".into()));
    }
    let mut keys: Vec<CameraKey> = keys.into_iter().map(|(_, k)| k).collect();
    keys.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    Ok(keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    fn view(k: &CameraKey) -> DVec3 {
        k.look_at.unwrap() - k.position.unwrap()
    }

    #[test]
    fn pan_and_tilt_by_hand_in_two_orders() {
        let p = Path::new("shot.chan");
        // Tilt 30° up, pan 90° left. ZXY: tilt about X first (view (0, sin 30, −cos 30)),
        // then pan about Y: (−cos 30, sin 30, 0), up (sin 30, cos 30, 0).
        let zxy = parse_chan("1 1 -2 3 30 90 0\n", p, RotationOrder::ZXY, 1.0).unwrap();
        let (c, s) = (30f64.to_radians().cos(), 0.5);
        assert!(close(zxy[0].position.unwrap(), DVec3::new(1.0, -2.0, 3.0)));
        assert!(close(view(&zxy[0]), DVec3::new(-c, s, 0.0)), "{}", view(&zxy[0]));
        assert!(close(zxy[0].up.unwrap(), DVec3::new(s, c, 0.0)), "{}", zxy[0].up.unwrap());
        // YXZ: pan first (view −X), then the tilt about world X is a roll about the view:
        // the view stays −X, up turns to (0, cos 30, sin 30).
        let yxz = parse_chan("1 1 -2 3 30 90 0\n", p, RotationOrder::parse("yxz").unwrap(), 1.0).unwrap();
        assert!(close(view(&yxz[0]), DVec3::NEG_X), "{}", view(&yxz[0]));
        assert!(close(yxz[0].up.unwrap(), DVec3::new(0.0, c, s)), "{}", yxz[0].up.unwrap());
    }

    #[test]
    fn units_fov_comments_and_order() {
        let text = "# exported\n\n2 100 -500 0 0 0 0 40\n1 0 -500 0 0 0 0 45 # first\n";
        let keys = parse_chan(text, Path::new("s.chan"), RotationOrder::ZXY, 0.01).unwrap();
        assert_eq!(keys.iter().map(|k| k.frame).collect::<Vec<_>>(), [1.0, 2.0]);
        assert!(close(keys[1].position.unwrap(), DVec3::new(1.0, -5.0, 0.0)));
        assert_eq!(keys[0].vertical_fov_deg, Some(45.0));
        assert!(close(view(&keys[0]), DVec3::NEG_Z));
        assert_eq!(
            parse_chan("1 0 0 0 0 0 0\n", Path::new("s"), RotationOrder::ZXY, 1.0).unwrap()[0].vertical_fov_deg,
            None
        );
    }

    #[test]
    fn bad_lines_name_the_file_and_line() {
        let err = |t: &str| parse_chan(t, Path::new("shot.chan"), RotationOrder::ZXY, 1.0).unwrap_err().to_string();
        let e = err("1 0 0 0 0 0 0\n2 0 0 0 0 0\n");
        assert!(e.starts_with("shot.chan:2: expected 7 or 8 columns") && e.contains("found 6"), "{e}");
        assert!(err("1 0 0 0 0 0 0 0 0\n").contains("found 9"));
        assert!(err("1 0 0 x 0 0 0\n").starts_with("shot.chan:1: column 4: `x`"));
        assert!(err("1 0 0 nan 0 0 0\n").contains("column 4"));
        assert!(err("1 0 0 0 0 0 0 180\n").contains("field of view"));
        assert!(
            err("1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n").starts_with("shot.chan:2: frame 1 is given twice (first on line 1)")
        );
        assert!(err("# nothing\n").contains("no frames"));
        assert!(RotationOrder::parse("XXY").is_none() && RotationOrder::parse("XY").is_none());
        for name in RotationOrder::NAMES {
            assert!(RotationOrder::parse(name).is_some());
        }
    }
}
