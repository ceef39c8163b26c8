//! Material evaluation at a surface point: textures → a BRDF value type.

use glam::Vec2;

use crate::brdf::{AnyBrdf, GltfPbr};
use crate::color::Rgb;

use super::description::Material;
use super::texture::Texture;

impl Material {
    /// The BRDF at texture coordinate `uv` (glTF 2.0 metallic-roughness with
    /// KHR_materials_specular; texture channels per glTF §3.9.2: roughness in G and
    /// metallic in B of metallicRoughnessTexture, specularFactor in A of
    /// specularTexture). A bound library BRDF ([`Material::bound_brdf`]) wins.
    #[inline]
    pub fn brdf_at(&self, textures: &[Texture], uv: Vec2) -> AnyBrdf {
        self.brdf_at_color(textures, uv, Rgb::ONE)
    }

    /// [`Material::brdf_at`] with the vertex colour `color` multiplying the
    /// base colour (glTF 2.0 §3.7.2.1 COLOR_0).
    pub fn brdf_at_color(&self, textures: &[Texture], uv: Vec2, color: Rgb) -> AnyBrdf {
        if let Some(bound) = self.bound_brdf {
            return bound;
        }
        let mut base = self.base_color.truncate() * color;
        if let Some(t) = &self.base_color_texture {
            base *= t.sample(textures, uv).truncate();
        }
        let (mut metallic, mut roughness) = (self.metallic, self.roughness);
        if let Some(t) = &self.metallic_roughness_texture {
            let texel = t.sample(textures, uv);
            roughness *= texel.y;
            metallic *= texel.z;
        }
        let mut specular = self.specular_factor;
        if let Some(t) = &self.specular_texture {
            specular *= t.sample(textures, uv).w;
        }
        let mut specular_color: Rgb = self.specular_color;
        if let Some(t) = &self.specular_color_texture {
            specular_color *= t.sample(textures, uv).truncate();
        }
        AnyBrdf::GltfPbr(GltfPbr::new(
            base,
            metallic.clamp(0.0, 1.0),
            roughness.clamp(0.0, 1.0),
            self.ior,
            specular.max(0.0),
            specular_color,
        ))
    }
}
