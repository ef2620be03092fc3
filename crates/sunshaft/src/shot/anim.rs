//! Animation curves: the camera and the sun keyed over frames.
//!
//! Every animated quantity is a set of scalar channels (a position is three), each a
//! piecewise cubic Hermite curve through its keys with the tangents of Fritsch and Carlson's
//! monotone interpolation (1980; the "PCHIP" of MATLAB and SciPy): at an interior key the
//! weighted harmonic mean of the neighbouring slopes, zero where the curve turns (a key
//! that is a local extreme) — so the curve is smooth (C¹) and never overshoots its keys,
//! as Maya's and Blender's clamped tangents promise — and zero at the first and last key
//! (an ease in and out). Before the first key and after the last the value holds.
//!
//! Orientation: a camera is keyed by `position` and `look_at` (an aim point, each its own
//! curve) and `up`; the view direction is look_at − position at the frame, and `up` is
//! interpolated per component and renormalised (it only has to be off the view axis, the
//! camera orthogonalises it). A sun keyed by `direction` (or its angles) is interpolated per
//! component and renormalised, its irradiance per channel.

use glam::DVec3;

/// One scalar channel: keys at increasing frames, with their tangents.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    frames: Vec<f64>,
    values: Vec<f64>,
    slopes: Vec<f64>,
}

impl Curve {
    /// The curve through `keys` (frame, value), frames distinct and increasing (the scene
    /// reader checks that); `None` without keys.
    pub fn new(keys: &[(f64, f64)]) -> Option<Curve> {
        if keys.is_empty() {
            return None;
        }
        let frames: Vec<f64> = keys.iter().map(|k| k.0).collect();
        let values: Vec<f64> = keys.iter().map(|k| k.1).collect();
        let n = keys.len();
        let h: Vec<f64> = frames.windows(2).map(|w| w[1] - w[0]).collect();
        let d: Vec<f64> = (0..n.saturating_sub(1)).map(|k| (values[k + 1] - values[k]) / h[k]).collect();
        let mut slopes = vec![0.0; n];
        for k in 1..n.saturating_sub(1) {
            let (d0, d1, h0, h1) = (d[k - 1], d[k], h[k - 1], h[k]);
            // Fritsch–Butland weighted harmonic mean; flat at a turn.
            if d0 * d1 > 0.0 {
                slopes[k] = 3.0 * (h0 + h1) / ((2.0 * h1 + h0) / d0 + (h1 + 2.0 * h0) / d1);
            }
        }
        Some(Curve { frames, values, slopes })
    }

    /// The value at `frame` (held outside the keys).
    pub fn at(&self, frame: f64) -> f64 {
        let n = self.frames.len();
        if frame <= self.frames[0] {
            return self.values[0];
        }
        if frame >= self.frames[n - 1] {
            return self.values[n - 1];
        }
        let k = self.frames.partition_point(|&f| f <= frame) - 1;
        let h = self.frames[k + 1] - self.frames[k];
        let t = (frame - self.frames[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        // The cubic Hermite basis.
        let (h00, h10, h01, h11) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2);
        h00 * self.values[k] + h10 * h * self.slopes[k] + h01 * self.values[k + 1] + h11 * h * self.slopes[k + 1]
    }
}

/// Three channels (a point, a direction or an RGB triple).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve3([Curve; 3]);

impl Curve3 {
    /// The curves through `keys` (frame, vector); `None` without keys.
    pub fn new(keys: &[(f64, DVec3)]) -> Option<Curve3> {
        let channel = |c: usize| Curve::new(&keys.iter().map(|&(f, v)| (f, v[c])).collect::<Vec<_>>());
        Some(Curve3([channel(0)?, channel(1)?, channel(2)?]))
    }

    /// The value at `frame`, each channel held outside its keys.
    pub fn at(&self, frame: f64) -> DVec3 {
        DVec3::new(self.0[0].at(frame), self.0[1].at(frame), self.0[2].at(frame))
    }
}

/// One key of the camera: any of its values at a frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CameraKey {
    /// The frame the key is at (it may be fractional).
    pub frame: f64,
    /// The pinhole (m); `None`: not keyed here, as for the values below.
    pub position: Option<DVec3>,
    /// The point the camera aims at (m).
    pub look_at: Option<DVec3>,
    /// The up direction, not zero (it only has to be off the view axis).
    pub up: Option<DVec3>,
    /// Full vertical field of view, degrees, in (0, 180).
    pub vertical_fov_deg: Option<f64>,
}

/// One key of the sun.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SunKey {
    /// The frame the key is at (it may be fractional).
    pub frame: f64,
    /// The unit direction the light travels; `None`: not keyed here, as for `irradiance`.
    pub direction: Option<DVec3>,
    /// Irradiance on a plane perpendicular to the light, just above the water, linear RGB.
    pub irradiance: Option<DVec3>,
}

/// The camera's curves; a value no key gives stays at the `[camera]` table's.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraTrack {
    /// The pinhole's curve (m); `None` where no key gives it, as for the curves below.
    pub position: Option<Curve3>,
    /// The aim point's curve (m).
    pub look_at: Option<Curve3>,
    /// The up direction's curve, per component (renormalised at each frame).
    pub up: Option<Curve3>,
    /// The vertical field of view's curve, degrees.
    pub vertical_fov_deg: Option<Curve>,
}

/// The camera at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// The pinhole (m).
    pub position: DVec3,
    /// The point the camera aims at (m).
    pub look_at: DVec3,
    /// The up direction (unit where it is interpolated).
    pub up: DVec3,
    /// Full vertical field of view, degrees, in (0, 180).
    pub vertical_fov_deg: f64,
}

impl CameraTrack {
    /// The curves through `keys` (sorted by frame, frames distinct).
    pub fn new(keys: &[CameraKey]) -> CameraTrack {
        let v3 = |get: fn(&CameraKey) -> Option<DVec3>| {
            Curve3::new(&keys.iter().filter_map(|k| Some((k.frame, get(k)?))).collect::<Vec<_>>())
        };
        let fov: Vec<(f64, f64)> = keys.iter().filter_map(|k| Some((k.frame, k.vertical_fov_deg?))).collect();
        CameraTrack {
            position: v3(|k| k.position),
            look_at: v3(|k| k.look_at),
            up: v3(|k| k.up),
            vertical_fov_deg: Curve::new(&fov),
        }
    }

    /// The pose at `frame`; `rest` gives the values that are not animated.
    pub fn at(&self, frame: f64, rest: CameraPose) -> CameraPose {
        CameraPose {
            position: self.position.as_ref().map_or(rest.position, |c| c.at(frame)),
            look_at: self.look_at.as_ref().map_or(rest.look_at, |c| c.at(frame)),
            up: self.up.as_ref().map_or(rest.up, |c| c.at(frame).normalize_or(rest.up)),
            // Monotone between keys: it stays in (0, 180) as every key is.
            vertical_fov_deg: self.vertical_fov_deg.as_ref().map_or(rest.vertical_fov_deg, |c| c.at(frame)),
        }
    }
}

/// The sun's curves; a value no key gives stays at the `[sun]` table's.
#[derive(Debug, Clone, PartialEq)]
pub struct SunTrack {
    /// The direction's curve, per component (renormalised at each frame); `None` where no
    /// key gives it, as for `irradiance`.
    pub direction: Option<Curve3>,
    /// The irradiance's curve, per channel.
    pub irradiance: Option<Curve3>,
}

impl SunTrack {
    /// The curves through `keys` (sorted by frame, frames distinct).
    pub fn new(keys: &[SunKey]) -> SunTrack {
        let v3 = |get: fn(&SunKey) -> Option<DVec3>| {
            Curve3::new(&keys.iter().filter_map(|k| Some((k.frame, get(k)?))).collect::<Vec<_>>())
        };
        SunTrack { direction: v3(|k| k.direction), irradiance: v3(|k| k.irradiance) }
    }

    /// (direction, irradiance) at `frame`, from `rest` where not animated. The irradiance
    /// never overshoots its keys, so it stays ≥ 0.
    pub fn at(&self, frame: f64, rest: (DVec3, DVec3)) -> (DVec3, DVec3) {
        let direction = self.direction.as_ref().map_or(rest.0, |c| c.at(frame).normalize_or(rest.0));
        (direction, self.irradiance.as_ref().map_or(rest.1, |c| c.at(frame)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_passes_its_keys_and_holds_outside() {
        let c = Curve::new(&[(1.0, 2.0), (5.0, -1.0), (9.0, 4.0), (10.0, 4.5)]).unwrap();
        for (f, v) in [(1.0, 2.0), (5.0, -1.0), (9.0, 4.0), (10.0, 4.5)] {
            assert_eq!(c.at(f), v);
        }
        assert_eq!(c.at(-100.0), 2.0);
        assert_eq!(c.at(11.0), 4.5);
        assert_eq!(Curve::new(&[(3.0, 7.0)]).unwrap().at(100.0), 7.0);
        assert!(Curve::new(&[]).is_none());
    }

    #[test]
    fn two_keys_ease_in_and_out() {
        // Zero end tangents: the smoothstep 3t² − 2t³ between the keys.
        let c = Curve::new(&[(0.0, 0.0), (10.0, 10.0)]).unwrap();
        assert!((c.at(5.0) - 5.0).abs() < 1e-12);
        assert!((c.at(2.5) - 1.5625).abs() < 1e-12);
        assert!((c.at(7.5) - 8.4375).abs() < 1e-12);
    }

    #[test]
    fn interior_tangents_are_the_harmonic_mean_by_hand() {
        // Keys (0,0), (1,1), (3,5): slopes 1 and 2, h 1 and 2: m = 3·3/((4+1)/1 + (2+2)/2) = 9/7.
        let c = Curve::new(&[(0.0, 0.0), (1.0, 1.0), (3.0, 5.0)]).unwrap();
        let m = 9.0 / 7.0;
        // Halfway in the second interval: h00 = h01 = 1/2, h10 = 1/8, h11 = −1/8, h = 2.
        let want = 0.5 * 1.0 + 0.125 * 2.0 * m + 0.5 * 5.0 - 0.125 * 2.0 * 0.0;
        assert!((c.at(2.0) - want).abs() < 1e-12, "{} vs {want}", c.at(2.0));
        // C¹ at the interior key: the one-sided slopes agree.
        let e = 1e-6;
        let (left, right) = ((c.at(1.0) - c.at(1.0 - e)) / e, (c.at(1.0 + e) - c.at(1.0)) / e);
        assert!((left - m).abs() < 1e-4 && (right - m).abs() < 1e-4, "{left} {right}");
    }

    #[test]
    fn no_overshoot_between_keys() {
        let keys = [(0.0, 0.0), (1.0, 0.0), (2.0, 10.0), (3.0, 10.0), (4.0, 3.0), (10.0, 2.9)];
        let c = Curve::new(&keys).unwrap();
        for w in keys.windows(2) {
            let (lo, hi) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
            for i in 0..=100 {
                let f = w[0].0 + (w[1].0 - w[0].0) * i as f64 / 100.0;
                let v = c.at(f);
                assert!(v >= lo - 1e-12 && v <= hi + 1e-12, "{v} outside [{lo}, {hi}] at frame {f}");
            }
        }
    }

    #[test]
    fn the_camera_holds_what_is_not_keyed() {
        let rest = CameraPose {
            position: DVec3::new(0.0, -5.0, 0.0),
            look_at: DVec3::NEG_Z,
            up: DVec3::Y,
            vertical_fov_deg: 50.0,
        };
        let keys = [
            CameraKey { frame: 1.0, position: Some(DVec3::new(0.0, -5.0, 0.0)), ..Default::default() },
            CameraKey {
                frame: 11.0,
                position: Some(DVec3::new(10.0, -5.0, 0.0)),
                vertical_fov_deg: Some(30.0),
                ..Default::default()
            },
        ];
        let t = CameraTrack::new(&keys);
        let p = t.at(6.0, rest);
        assert!((p.position - DVec3::new(5.0, -5.0, 0.0)).length() < 1e-12);
        assert_eq!((p.look_at, p.up), (rest.look_at, rest.up));
        assert_eq!(p.vertical_fov_deg, 30.0, "a single fov key holds everywhere");
        assert_eq!(t.at(-3.0, rest).position, DVec3::new(0.0, -5.0, 0.0));
    }
}
