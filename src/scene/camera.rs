//! The render camera: a pinhole perspective camera with a 1-pixel box filter.
//!
//! Conventions: camera space looks down −Z with +Y up and +X right (glTF
//! §3.10.1); pixel (0, 0) is the top-left; `yfov` is the full vertical field of
//! view. The image aspect ratio comes from the output resolution.

use glam::{Affine3A, Vec2, Vec3};

use crate::geometry::Ray;
use crate::scene::description::Camera as CameraDescription;

/// Default vertical field of view when a scene has no camera: 40°.
pub const DEFAULT_YFOV_DEGREES: f32 = 40.0;

/// A perspective camera ready to generate rays for a given image size.
#[derive(Clone, Copy, Debug)]
pub struct PerspectiveCamera {
    world_from_camera: Affine3A,
    /// Half-extent of the image plane at distance 1: (tan(xfov/2), tan(yfov/2)).
    tan_half: Vec2,
    width: usize,
    height: usize,
}

impl PerspectiveCamera {
    /// Camera from a glTF description for an image of `width` × `height`.
    pub fn new(desc: &CameraDescription, width: usize, height: usize) -> PerspectiveCamera {
        let aspect = width as f32 / height as f32;
        let ty = (0.5 * desc.yfov).tan();
        PerspectiveCamera {
            world_from_camera: desc.world_from_camera,
            tan_half: Vec2::new(ty * aspect, ty),
            width,
            height,
        }
    }

    /// A camera framing a bounding sphere (centre, radius) from +Z, looking down −Z,
    /// so that the sphere fits the narrower field of view with a 5 % margin.
    pub fn framing(center: Vec3, radius: f32, width: usize, height: usize) -> PerspectiveCamera {
        let yfov = DEFAULT_YFOV_DEGREES.to_radians();
        let aspect = width as f32 / height as f32;
        let half_min = (0.5 * yfov).tan().min((0.5 * yfov).tan() * aspect).atan();
        let radius = if radius > 0.0 && radius.is_finite() {
            radius
        } else {
            1.0
        };
        let distance = 1.05 * radius / half_min.sin();
        let desc = CameraDescription {
            world_from_camera: Affine3A::from_translation(center + Vec3::Z * distance),
            yfov,
            aspect_ratio: None,
        };
        PerspectiveCamera::new(&desc, width, height)
    }

    /// Primary ray through image-plane position `film` in pixels ((0,0) top-left,
    /// (width, height) bottom-right).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        let ndc_x = 2.0 * film.x / self.width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * film.y / self.height as f32;
        let d_camera = Vec3::new(ndc_x * self.tan_half.x, ndc_y * self.tan_half.y, -1.0);
        let origin = self.world_from_camera.transform_point3(Vec3::ZERO);
        let dir = self
            .world_from_camera
            .transform_vector3(d_camera)
            .normalize();
        Ray::new(origin, dir)
    }

    /// Camera position (world).
    pub fn position(&self) -> Vec3 {
        self.world_from_camera.transform_point3(Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_and_corner_rays() {
        let desc = CameraDescription {
            world_from_camera: Affine3A::from_translation(Vec3::new(0.0, 0.0, 3.9)),
            yfov: 90f32.to_radians(),
            aspect_ratio: None,
        };
        let cam = PerspectiveCamera::new(&desc, 200, 100);
        let c = cam.generate_ray(Vec2::new(100.0, 50.0));
        assert!((c.dir - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert_eq!(c.origin, Vec3::new(0.0, 0.0, 3.9));
        // Top-left corner: tan(45°) = 1 vertically, aspect 2 horizontally.
        let tl = cam.generate_ray(Vec2::ZERO);
        assert!((tl.dir - Vec3::new(-2.0, 1.0, -1.0).normalize()).length() < 1e-6);
    }
}
