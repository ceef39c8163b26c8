//! The irradiance record (Ward et al. 1988; gradients: Ward & Heckbert 1992).
//!
//! Conventions: world space; `grad_t[c]` is the translational gradient of
//! channel c (a vector in the record's tangent plane, irradiance per metre) and
//! `grad_r[c]` the rotational gradient (irradiance per radian): rotating the
//! normal by a small angle δ about the unit axis a changes E_c by δ a·grad_r[c],
//! so E_c(n) ≈ E_c + (n_i × n)·grad_r[c]. Irradiance is *indirect* only (the
//! emission seen by the gather rays is the pixel's NEE, not the cache's).

use glam::Vec3;

use crate::color::Rgb;

/// One cache record. 120 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrradianceRecord {
    /// Position (world).
    pub p: Vec3,
    /// Unit shading normal (world).
    pub n: Vec3,
    /// Indirect irradiance E (W m⁻², per channel).
    pub irradiance: Rgb,
    /// Translational gradients ∂E_c/∂x, one world vector per channel.
    pub grad_t: [Vec3; 3],
    /// Rotational gradients, one world vector per channel.
    pub grad_r: [Vec3; 3],
    /// Validity radius R (world units) after all clamps.
    pub radius: f32,
    /// ½ min hit distance of the gather before clamps (the slot probe's bound).
    pub geometric_radius: f32,
    /// World size of one pixel at the record (for the [R_min, R_max] clamp and
    /// the debug view).
    pub pixel_footprint: f32,
    /// Pixel (x, y) whose centre ray created the record, and the overture pass.
    pub pixel: [u16; 2],
    pub pass: u16,
}

impl IrradianceRecord {
    /// E extrapolated to (p, n) with both gradients, clamped at 0 per channel.
    #[inline]
    pub fn extrapolate(&self, p: Vec3, n: Vec3, use_gradients: bool) -> Rgb {
        if !use_gradients {
            return self.irradiance;
        }
        let dp = p - self.p;
        let axis = self.n.cross(n);
        let e = self.irradiance
            + Rgb::new(
                dp.dot(self.grad_t[0]) + axis.dot(self.grad_r[0]),
                dp.dot(self.grad_t[1]) + axis.dot(self.grad_r[1]),
                dp.dot(self.grad_t[2]) + axis.dot(self.grad_r[2]),
            );
        e.max(Rgb::ZERO)
    }
}
