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
    /// in metres; the OBJ files and the `.chan` file are scaled by it when read. The length
    /// defaults below are in these units too.
    pub units: f64,
    /// `[shot]`: frames and output names; `None` for a still.
    pub shot: Option<crate::shot::ShotDesc>,
    /// `[camera]`: the pinhole camera (`camera_animation` moves it over a shot).
    pub camera: CameraDesc,
    /// `[[camera.keys]]` or `camera.chan`.
    pub camera_animation: crate::shot::CameraAnimation,
    /// `[sun]`: the directional light.
    pub sun: SunDesc,
    /// `[water]`: the medium below the surface.
    pub water: WaterDesc,
    /// `[surface]`: where the water surface mesh comes from (required).
    pub surface: SurfaceDesc,
    /// `[render]`: how rays cross and find the beams, threads, memory limit.
    pub render: RenderDesc,
    /// `[deep]`: how deep images are made, when one is written.
    pub deep: crate::deep::DeepSettings,
}

/// `[camera]`: a pinhole camera under water (docs/model.md §2).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraDesc {
    /// The pinhole (m). Default [0, −5, 8].
    pub position: DVec3,
    /// A point the camera looks at (m), not `position`. Default [0, 2, −2].
    pub look_at: DVec3,
    /// The camera's up direction, any length, not parallel to the view. Default [0, 1, 0].
    pub up: DVec3,
    /// Full vertical field of view, degrees, in (0, 180). Default 50.
    pub vertical_fov_deg: f64,
    /// Image width in pixels, in [1, 65536]. Default 960.
    pub width: usize,
    /// Image height in pixels, in [1, 65536]. Default 540.
    pub height: usize,
    /// No scattering is counted closer than this distance (m) to the camera. Default 0.
    pub near: f64,
    /// View rays end at this depth along the view axis (m, > `near`), if set. Default: none.
    pub far: Option<f64>,
    /// Samples per pixel, stratified over the pixel (box filter); 1 = the pixel centre.
    /// Default 1.
    pub spp: u32,
}

/// `[sun]`: a directional light.
#[derive(Debug, Clone, PartialEq)]
pub struct SunDesc {
    /// Unit direction the light travels (y < 0). Default: from elevation 60°, azimuth 0°
    /// (the sun toward −z).
    pub direction: DVec3,
    /// Irradiance E on a plane perpendicular to the light, just above the water (any linear
    /// unit). Default [1, 1, 1].
    pub irradiance: Rgb,
    /// `[[sun.keys]]`, sorted by frame (empty: not animated).
    pub keys: Vec<crate::shot::anim::SunKey>,
}

/// `[water]`: the medium.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterDesc {
    /// Index of refraction, ≥ 1 (1: no refraction, no reflection). Default 1.33.
    pub ior: f64,
    /// Absorption coefficient σa (1/m). Default [0.35, 0.07, 0.03].
    pub sigma_a: Rgb,
    /// Scattering coefficient σs (1/m). Default [0.04, 0.05, 0.06].
    pub sigma_s: Rgb,
    /// Henyey–Greenstein asymmetry g, in (−1, 1); 0 = isotropic, > 0 = forward. Default 0.8.
    pub phase_g: f64,
    /// An opaque floor at y = -floor_depth where view rays end (m). Default: none.
    pub floor_depth: Option<f64>,
    /// The radiometric model (docs/model.md §4, §5). Default "physical".
    pub model: Model,
    /// The thesis's attenuation b (1/m), used by `model = "thesis"` (docs/model.md §5).
    /// Default [0.0758, 0.02197, 0.0025].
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
    /// How view rays cross beam sides (docs/model.md §6). Default "exact".
    pub intersection: Intersection,
    /// Most secant iterations per side crossing, in [1, 1000]; used by `Intersection::Secant`.
    /// Default 32.
    pub max_iterations: u32,
    /// How each ray finds the beams it may cross (docs/model.md §7). Default "bvh".
    pub accel: AccelKind,
    /// Worker threads; 0 = one per core. Default 0.
    pub threads: usize,
    /// The most memory a render may need (bytes); `None`: half the machine's.
    pub max_memory: Option<u64>,
}

impl SceneDesc {
    /// Whether `other` is this scene but for its `[camera]` (the camera's pose, lens and
    /// image): then [`super::Scene::with_camera`] can serve it from this scene's beams.
    pub fn same_but_camera(&self, other: &SceneDesc) -> bool {
        let mut moved = self.clone();
        moved.camera = other.camera.clone();
        moved == *other
    }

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
