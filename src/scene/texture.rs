//! Textures: decoded texels in linear float RGBA, bilinear lookup with glTF
//! sampler wrap modes, and KHR_texture_transform.
//!
//! Conventions: glTF UV origin is the top-left of the image (§3.8.4.1): u to the
//! right, v down. Colour textures (baseColor, emissive, specularColor) are
//! sRGB-encoded and decoded to linear when loaded; data textures stay linear.

use glam::{Affine2, Vec2, Vec4};

/// glTF sampler wrap mode (§5.26).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

impl Wrap {
    /// Map an integer texel coordinate into [0, n).
    #[inline]
    fn apply(self, i: i64, n: usize) -> usize {
        let n = n as i64;
        match self {
            Wrap::Repeat => i.rem_euclid(n) as usize,
            Wrap::ClampToEdge => i.clamp(0, n - 1) as usize,
            Wrap::MirroredRepeat => {
                let period = 2 * n;
                let k = i.rem_euclid(period);
                (if k < n { k } else { period - 1 - k }) as usize
            }
        }
    }
}

/// A decoded image, row-major from the top row, linear RGBA.
/// Invariant (the loaders guarantee it): `width, height ≥ 1` and
/// `texels.len() == width * height`.
#[derive(Clone, Debug)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Vec4>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    /// Nearest-neighbour lookup (glTF magFilter NEAREST); bilinear otherwise.
    pub nearest: bool,
}

impl Texture {
    /// Look up at glTF UV coordinates (bilinear unless `nearest`).
    #[inline]
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        if self.nearest {
            return self.texel((x + 0.5).floor() as i64, (y + 0.5).floor() as i64);
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i, j) = (x0 as i64, y0 as i64);
        // `as i64` saturates for huge or NaN coordinates; saturating_add keeps the neighbour in range.
        let (i1, j1) = (i.saturating_add(1), j.saturating_add(1));
        let a = self.texel(i, j).lerp(self.texel(i1, j), fx);
        let b = self.texel(i, j1).lerp(self.texel(i1, j1), fx);
        a.lerp(b, fy)
    }

    #[inline]
    fn texel(&self, i: i64, j: i64) -> Vec4 {
        let x = self.wrap_s.apply(i, self.width);
        let y = self.wrap_t.apply(j, self.height);
        self.texels[y * self.width + x]
    }

    /// Mean texel value (used for light power estimates).
    pub fn mean(&self) -> Vec4 {
        let sum: Vec4 = self.texels.iter().copied().sum();
        sum / self.texels.len().max(1) as f32
    }
}

/// A material's reference to a texture: index, UV set and KHR_texture_transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into `SceneDescription::textures`.
    pub texture: u32,
    /// TEXCOORD set (radcache loads TEXCOORD_0 only; other sets fall back to it).
    pub texcoord: u32,
    /// KHR_texture_transform as a matrix: uv' = T · R · S · uv, with the
    /// extension's rotation sense: "rotate the UVs counter-clockwise" in glTF's
    /// v-down UV space, i.e. the matrix with rows [[cos, sin], [−sin, cos]]
    /// (uv (1, 0) ↦ (cos, −sin)).
    ///
    /// This is the sense of the TextureTransformTest sample (its green
    /// "correct" marker, see the test `transform_matches_texture_transform_test_sample`)
    /// and of three.js, Babylon.js and the Khronos sample viewer. The GLSL listing
    /// in the ratified extension text builds the transpose (column-major
    /// `mat3(cos, sin, 0, -sin, cos, 0, …)`, uv (1, 0) ↦ (cos, sin)), which
    /// lands on the sample's red "error" marker: a known erratum
    /// (KhronosGroup/glTF issue #1563); radcache follows the sample and those viewers.
    pub transform: Affine2,
}

impl TextureRef {
    /// Build from KHR_texture_transform offset, rotation (radians) and scale;
    /// `texcoord` is the set after the extension's override.
    pub fn with_transform(
        texture: u32,
        texcoord: u32,
        offset: Vec2,
        rotation: f32,
        scale: Vec2,
    ) -> TextureRef {
        let (s, c) = rotation.sin_cos();
        let translation = Affine2::from_translation(offset);
        let rotation = Affine2::from_mat2(glam::Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c)));
        let scale = Affine2::from_scale(scale);
        TextureRef {
            texture,
            texcoord,
            transform: translation * rotation * scale,
        }
    }

    /// Plain reference without a transform.
    pub fn new(texture: u32, texcoord: u32) -> TextureRef {
        TextureRef {
            texture,
            texcoord,
            transform: Affine2::IDENTITY,
        }
    }

    /// Look the texture up at mesh UV `uv`.
    #[inline]
    pub fn sample(&self, textures: &[Texture], uv: Vec2) -> Vec4 {
        textures[self.texture as usize].sample(self.transform.transform_point2(uv))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes() {
        assert_eq!(Wrap::Repeat.apply(-1, 4), 3);
        assert_eq!(Wrap::ClampToEdge.apply(7, 4), 3);
        assert_eq!(Wrap::MirroredRepeat.apply(4, 4), 3);
        assert_eq!(Wrap::MirroredRepeat.apply(-1, 4), 0);
    }

    /// Counter-clockwise in v-down UV space: rotation π/2 maps uv (1, 0) to (0, −1).
    #[test]
    fn transform_rotation_sense() {
        let t =
            TextureRef::with_transform(0, 0, Vec2::ZERO, std::f32::consts::FRAC_PI_2, Vec2::ONE);
        let p = t.transform.transform_point2(Vec2::new(1.0, 0.0));
        assert!((p - Vec2::new(0.0, -1.0)).length() < 1e-6, "{p}");
    }

    /// The TextureTransformTest sample (glTF-Sample-Models, CC0), "Rotation" quad:
    /// positions (−0.5, 0.5)…(0.5, −0.5) with uv (0, 0) at the top-left, u along
    /// +x and v along −y; rotation 0.39269908 (22.5°). The arrow's tip sits at
    /// texture uv (0.7778, 0.7778), where the "Not Supported" marker is (node
    /// translation (0.2778, −0.2778) = uv − (0.5, 0.5) with v negated). The
    /// surface point that must show the tip is the "Correct" marker at
    /// (−0.07905, −0.51627), and the opposite sense lands on the "Error" marker
    /// at (0.51627, 0.07905). All numbers from TextureTransformTest.gltf.
    #[test]
    fn transform_matches_texture_transform_test_sample() {
        let uv_of = |x: f32, y: f32| Vec2::new(x + 0.5, 0.5 - y);
        let tip = uv_of(0.277_817_46, -0.277_817_46);
        let correct = uv_of(-0.079_048_22, -0.516_267_5);
        let error = uv_of(0.516_267_5, 0.079_048_22);
        // The file gives 0.39269908169872414 = π/8.
        let t =
            TextureRef::with_transform(0, 0, Vec2::ZERO, std::f32::consts::FRAC_PI_8, Vec2::ONE);
        let at_correct = t.transform.transform_point2(correct);
        assert!(
            (at_correct - tip).length() < 1e-5,
            "correct marker samples {at_correct}, tip is {tip}"
        );
        let at_error = t.transform.transform_point2(error);
        assert!(
            (at_error - tip).length() > 0.1,
            "error marker must not show the tip"
        );
    }
}
