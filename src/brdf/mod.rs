//! BRDFs (placeholder interface; the BRDF helper replaces this file).
use glam::{Vec2, Vec3};

use crate::color::Rgb;

/// Result of [`AnyBrdf::sample`].
#[derive(Clone, Copy, Debug)]
pub struct BrdfSample {
    pub wi: Vec3,
    pub f: Rgb,
    pub pdf: f32,
}

/// glTF metallic-roughness BRDF.
#[derive(Clone, Copy, Debug)]
pub struct GltfPbr {
    pub base_color: Rgb,
}

impl GltfPbr {
    pub fn new(base_color: Rgb, _metallic: f32, _roughness: f32, _ior: f32, _specular_factor: f32, _specular_color: Rgb) -> GltfPbr {
        GltfPbr { base_color }
    }
}

/// Closed set of BRDFs.
#[derive(Clone, Copy, Debug)]
pub enum AnyBrdf {
    GltfPbr(GltfPbr),
}

impl AnyBrdf {
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let AnyBrdf::GltfPbr(b) = self;
        if wo.z > 0.0 && wi.z > 0.0 { b.base_color * crate::math::INV_PI } else { Rgb::ZERO }
    }
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z > 0.0 { crate::math::sampling::cosine_hemisphere_pdf(wi) } else { 0.0 }
    }
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        let wi = crate::math::sampling::sample_cosine_hemisphere(u);
        let pdf = self.pdf(wo, wi);
        (pdf > 0.0).then(|| BrdfSample { wi, f: self.eval(wo, wi), pdf })
    }
}
