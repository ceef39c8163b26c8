//! Linear Rec.709 RGB radiometric quantities.
//!
//! Conventions: every colour in the renderer is linear Rec.709 / sRGB-primaries RGB
//! in `f32`. Texture texels stored as sRGB-encoded 8-bit values are decoded with
//! [`srgb_to_linear`] at load time (glTF 2.0 §3.9.2: baseColor and emissive
//! textures are sRGB, all other textures linear).

/// Linear RGB triple. An alias of `glam::Vec3` so that radiance arithmetic uses
/// glam's component-wise operators; the `Rgb` name marks the meaning.
pub type Rgb = glam::Vec3;

/// Rec.709 luminance weights (ITU-R BT.709-6, item 3.3).
pub const LUMINANCE_WEIGHTS: Rgb = glam::Vec3::new(0.2126, 0.7152, 0.0722);

/// Rec.709 relative luminance of a linear RGB value.
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    c.dot(LUMINANCE_WEIGHTS)
}

/// Decode one sRGB-encoded channel in [0, 1] to linear (IEC 61966-2-1).
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Encode one linear channel to sRGB in [0, 1] (IEC 61966-2-1); input clamped to [0, 1].
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255 {
            let v = i as f32 / 255.0;
            // f32 powf round trip: a few ulps.
            assert!((linear_to_srgb(srgb_to_linear(v)) - v).abs() < 1e-5);
        }
        // IEC 61966-2-1 reference point: sRGB 0.5 -> linear 0.21404.
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }
}
