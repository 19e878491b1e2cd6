//! The viewer's orbit camera, in the unit cube the grid spans (the convention of `--camera`).
//!
//! The eye circles a target point at `distance`, at angles `yaw` (about +y) and `pitch`
//! (elevation); panning and flying move the target, zooming the distance.

use svdag_core::Camera;

/// An orbit camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at.
    pub target: [f32; 3],
    /// Angle about +y, radians.
    pub yaw: f32,
    /// Elevation, radians, within ±1.55.
    pub pitch: f32,
    /// Eye-to-target distance.
    pub distance: f32,
    /// Vertical field of view, degrees.
    pub fov_deg: f32,
}

impl Default for OrbitCamera {
    /// The default view of `svdag render`: eye (1.8, 1.4, 2.0) looking at the centre, 45°.
    fn default() -> Self {
        let offset = [1.3f64, 0.9, 1.5];
        let distance = (offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]).sqrt();
        OrbitCamera {
            target: [0.5; 3],
            yaw: offset[0].atan2(offset[2]) as f32,
            pitch: (offset[1] / distance).asin() as f32,
            distance: distance as f32,
            fov_deg: 45.0,
        }
    }
}

impl OrbitCamera {
    /// The eye position.
    pub fn eye(&self) -> [f32; 3] {
        let dir = unit_from_angles(self.yaw, self.pitch);
        [0, 1, 2].map(|k| self.target[k] + self.distance * dir[k])
    }

    /// Forward (eye to target) and right unit vectors on the ground plane and in view.
    fn basis(&self) -> ([f32; 3], [f32; 3], [f32; 3]) {
        let eye = self.eye();
        let f = normalize([0, 1, 2].map(|k| self.target[k] - eye[k]));
        let r = normalize([-f[2], 0.0, f[0]]);
        let u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
        (f, r, u)
    }

    /// Orbits by a mouse drag of `(dx, dy)` points.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.55, 1.55);
    }

    /// Pans the target in the view plane by a drag of `(dx, dy)` points.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let (_, r, u) = self.basis();
        let s = self.distance * 0.0015;
        for k in 0..3 {
            self.target[k] += (-dx * r[k] + dy * u[k]) * s;
        }
    }

    /// Zooms by a factor (`< 1` moves closer).
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(0.02, 20.0);
    }

    /// Flies: moves eye and target together along the view (`forward`), sideways (`right`) and
    /// up, in unit-cube lengths.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32) {
        let (f, r, _) = self.basis();
        for k in 0..3 {
            self.target[k] += forward * f[k] + right * r[k];
        }
        self.target[1] += up;
    }

    /// The camera for the renderer.
    pub fn camera(&self) -> Camera {
        Camera::Perspective { eye: self.eye(), target: self.target, up: [0.0, 1.0, 0.0], fov_deg: self.fov_deg }
    }
}

fn normalize(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 { v.map(|x| x / l) } else { v }
}

/// The unit vector at `azimuth` about the vertical axis (from +z towards +x) and `elevation` above
/// the ground plane, in radians. Its trigonometry runs in `f64`: a release build folds the calls
/// on constant angles at compile time, and LLVM folds `f32` ones through `f64` where the runtime
/// calls the `f32` functions, which can differ in the last bit (the viewer's default view came
/// out 2–3 pixels apart between debug and release builds); `f64` calls fold to what they return.
pub fn unit_from_angles(azimuth: f32, elevation: f32) -> [f32; 3] {
    let (a, e) = (f64::from(azimuth), f64::from(elevation));
    [e.cos() * a.sin(), e.sin(), e.cos() * a.cos()].map(|x| x as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_the_render_default() {
        let e = OrbitCamera::default().eye();
        for (a, b) in e.iter().zip([1.8, 1.4, 2.0]) {
            assert!((a - b).abs() < 1e-5, "{e:?}");
        }
    }
}
