//! The scene as plain data: what a scene file says, with every default filled in and every
//! value validated (see [`super::file`] for the keys, their meaning, units and defaults).
//! Nothing here is derived; [`super::Scene::prepare`] precomputes.

pub use crate::base::{AccelKind, Intersection, Model, Rgb};
pub use crate::surface::waves::WavesDesc;
use glam::DVec3;
use std::path::PathBuf;

/// A whole scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDesc {
    /// Metres per unit of the scene file's lengths (`units`). Every length here is already
    /// in metres; the OBJ files and the `.chan` file are scaled by it when read.
    pub units: f64,
    /// `[shot]`: frames and output names; `None` for a still.
    pub shot: Option<crate::shot::ShotDesc>,
    pub camera: CameraDesc,
    /// `[[camera.keys]]` or `camera.chan`.
    pub camera_animation: crate::shot::CameraAnimation,
    pub sun: SunDesc,
    pub water: WaterDesc,
    pub surface: SurfaceDesc,
    pub render: RenderDesc,
    /// `[deep]`: how deep images are made, when one is written.
    pub deep: crate::deep::DeepSettings,
}

/// `[camera]`: a pinhole camera under water (docs/model.md §2).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraDesc {
    pub position: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    /// Full vertical field of view, degrees, in (0, 180).
    pub vertical_fov_deg: f64,
    pub width: usize,
    pub height: usize,
    /// No scattering is counted closer than this distance (m) to the camera.
    pub near: f64,
    /// View rays end at this depth along the view axis (m), if set.
    pub far: Option<f64>,
    /// Samples per pixel, stratified over the pixel (box filter); 1 = the pixel centre.
    pub spp: u32,
}

/// `[sun]`: a directional light.
#[derive(Debug, Clone, PartialEq)]
pub struct SunDesc {
    /// Unit direction the light travels (y < 0).
    pub direction: DVec3,
    /// Irradiance on a plane perpendicular to the light, just above the water.
    pub irradiance: Rgb,
    /// `[[sun.keys]]`, sorted by frame (empty: not animated).
    pub keys: Vec<crate::shot::anim::SunKey>,
}

/// `[water]`: the medium.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterDesc {
    pub ior: f64,
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    pub phase_g: f64,
    /// An opaque floor at y = -floor_depth where view rays end.
    pub floor_depth: Option<f64>,
    pub model: Model,
    /// The thesis's attenuation b (1/m), used by `model = "thesis"`.
    pub attenuation: Rgb,
}

/// `[surface]`: where the mesh comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SurfaceDesc {
    /// `surface.obj`: an OBJ file (resolved against the scene file's folder).
    Obj(PathBuf),
    /// `[surface.waves]`: a deterministic procedural surface (a sum of sine waves).
    Waves(WavesDesc),
    /// `[surface.ocean]`: a Tessendorf FFT ocean.
    Ocean(crate::surface::ocean::OceanDesc),
}

/// `[render]`: how to render.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderDesc {
    pub intersection: Intersection,
    pub max_iterations: u32,
    pub accel: AccelKind,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// The most memory a render may need (bytes); `None`: half the machine's.
    pub max_memory: Option<u64>,
}

impl SceneDesc {
    /// Converts every length of the scene file from its `units` (`metres_per_unit`) to
    /// metres: the camera's position, aim and near distance (and those of its keys), the
    /// floor depth, and the lengths of the procedural surfaces. Directions, angles,
    /// coefficients (per metre), wind speeds (m/s) and the fetch (km) are not lengths in the
    /// file's units and stay as they are.
    pub fn scale_lengths(&mut self, metres_per_unit: f64) {
        let k = metres_per_unit;
        if k == 1.0 {
            return;
        }
        let c = &mut self.camera;
        (c.position, c.look_at, c.near) = (c.position * k, c.look_at * k, c.near * k);
        c.far = c.far.map(|f| f * k);
        if let crate::shot::CameraAnimation::Keys(keys) = &mut self.camera_animation {
            for key in keys {
                key.position = key.position.map(|p| p * k);
                key.look_at = key.look_at.map(|p| p * k);
            }
        }
        self.water.floor_depth = self.water.floor_depth.map(|d| d * k);
        match &mut self.surface {
            SurfaceDesc::Obj(_) => {}
            SurfaceDesc::Waves(w) => {
                (w.size, w.amplitude, w.wavelength) = (w.size * k, w.amplitude * k, w.wavelength * k)
            }
            SurfaceDesc::Ocean(o) => {
                o.size *= k;
                o.depth = o.depth.map(|d| d * k);
                o.small_wave_cutoff *= k;
            }
        }
    }
}
