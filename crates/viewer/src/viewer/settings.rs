//! What the viewport shows, apart from the model: the structure, the shading mode, the level of
//! detail, the light, the camera and the colour and normal toggles; [`RenderSettings::view`] turns them into the kernel's
//! [`View`].

use super::camera::OrbitCamera;
use svdag_core::{Depth, ShadeMode, StructureKind, View};

/// The viewer's render settings.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// The structure shown.
    pub structure: StructureKind,
    /// The shading mode.
    pub mode: ShadeMode,
    /// Deepest level traversed; 0 = the voxels.
    pub lod: u32,
    /// Light direction: azimuth, degrees.
    pub light_azimuth: f32,
    /// Light direction: elevation, degrees.
    pub light_elevation: f32,
    /// Ambient-occlusion rays per pixel.
    pub ao_samples: u32,
    /// The camera.
    pub camera: OrbitCamera,
    /// Whether hits show their voxels' colours when the model has them.
    pub colours: bool,
    /// Whether hits are lit along their voxels' smooth normals when the model has them.
    pub normals: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            structure: StructureKind::Dag,
            mode: ShadeMode::Shaded,
            lod: 0,
            light_azimuth: 40.0,
            light_elevation: 55.0,
            ao_samples: 8,
            camera: OrbitCamera::default(),
            colours: true,
            normals: true,
        }
    }
}

impl RenderSettings {
    /// The direction towards the light.
    pub fn light(&self) -> [f32; 3] {
        super::camera::unit_from_angles(self.light_azimuth.to_radians(), self.light_elevation.to_radians())
    }

    /// The kernel's view of a `width`×`height` viewport on a structure of `depth`.
    pub fn view(&self, width: u32, height: u32, depth: u32) -> View {
        let mut view = View::new(self.camera.camera(), width, height, self.mode);
        view.max_level = Depth::new(depth).ok().and_then(|d| d.level(self.lod).ok()).filter(|_| self.lod > 0);
        view.light = self.light();
        view.ao_samples = self.ao_samples;
        view.colours = self.colours;
        view.normals = self.normals;
        view
    }
}
