//! Normalised modified Phong reflection (Lafortune & Willems 1994).
//!
//! ```text
//! f_r(wo, wi) = kd/π + ks·(e + 2)/(2π)·max(0, r·wi)^e,   r = (−wo.x, −wo.y, wo.z)
//! ```
//!
//! r is the mirror direction of wo about the normal, so r·wi =
//! wo.z·wi.z − wo.x·wi.x − wo.y·wi.y is symmetric in (wo, wi): the model is
//! **reciprocal**. The factor (e + 2)/(2π) (Lafortune & Willems 1994, the normalised specular term)
//! makes the specular albedo exactly ks at normal incidence and smaller
//! elsewhere (part of the lobe falls below the horizon, and cos θi < 1 off the
//! normal), so the model **conserves energy** whenever kd + ks ≤ 1 per
//! channel (their energy-conservation condition): albedo ≤ kd + ks, with equality at θo = 0.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `kd` | `Rgb` | (0.5, 0.5, 0.5) | diffuse albedo, each channel clamped to [0, 1] |
//! | `ks` | `Rgb` | (0.2, 0.2, 0.2) | specular albedo at normal incidence, each channel clamped to [0, 1] |
//! | `exponent` | `f32` | 30 | Phong exponent e, clamped to [0, [`MAX_EXPONENT`]] |
//!
//! kd + ks ≤ 1 per channel is the energy-conservation condition; it is not
//! enforced (the caller's material decides).
//!
//! **Sampling** (Lafortune & Willems 1994, importance sampling): with probability
//! p_s = lum(ks)/(lum(kd) + lum(ks)) the power-cosine lobe around r, density
//! (e + 1)/(2π)·cos^e α with cos α = r·wi (cos α = u₁^{1/(e+1)});
//! otherwise the cosine hemisphere. Lobe directions below the horizon are
//! rejected (`None`). The pdf is the full mixture.
//!
//! Reference: E. P. Lafortune, Y. D. Willems, "Using the modified Phong
//! reflectance model for physically based rendering", Report CW 197,
//! KU Leuven, 1994. See also Mitsuba 0.6 `phong.cpp`.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::BrdfSample;
use crate::color::{luminance, Rgb};
use crate::math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::math::{Frame, INV_2PI, INV_PI};

/// Largest Phong exponent; larger values are clamped (the lobe is then
/// ≈ 0.8° wide, and cos^e stays representable in f32 near the peak).
pub const MAX_EXPONENT: f32 = 10_000.0;

/// Normalised modified Phong; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModifiedPhong {
    kd: Rgb,
    ks: Rgb,
    exponent: f32,
    /// Probability of sampling the specular lobe.
    specular_probability: f32,
}

impl Default for ModifiedPhong {
    /// kd = 0.5, ks = 0.2, e = 30 (the table in the module documentation).
    fn default() -> ModifiedPhong {
        ModifiedPhong::new(Rgb::splat(0.5), Rgb::splat(0.2), 30.0)
    }
}

/// Probability of the specular lobe from the lobe weights: the luminance share,
/// exactly 0 without a specular and 1 without a diffuse lobe (both 0 ⇒ 0).
#[inline]
pub(super) fn lobe_probability(kd: Rgb, ks: Rgb) -> f32 {
    let (d, s) = (luminance(kd), luminance(ks));
    if s <= 0.0 {
        0.0
    } else if d <= 0.0 {
        1.0
    } else {
        s / (d + s)
    }
}

/// Direction around +z with density (n + 1)/(2π)·cos^n θ per steradian:
/// cos θ = u.x^{1/(n+1)}, φ = 2π u.y (Lafortune & Willems 1994).
#[inline]
pub(super) fn sample_power_cosine(u: Vec2, n: f32) -> Vec3 {
    let cos_theta = u.x.powf(1.0 / (n + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (2.0 * PI * u.y).sin_cos();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// max(0, c)^n with 0 for c ≤ 0 even when n = 0 (`powf` gives 0⁰ = 1).
#[inline]
pub(super) fn positive_power(c: f32, n: f32) -> f32 {
    if c > 0.0 {
        c.powf(n)
    } else {
        0.0
    }
}

impl ModifiedPhong {
    /// Modified Phong with diffuse albedo `kd`, specular albedo `ks` and
    /// exponent `exponent`; see the module's parameter table for the clamps.
    pub fn new(kd: Rgb, ks: Rgb, exponent: f32) -> ModifiedPhong {
        debug_assert!(kd.is_finite() && ks.is_finite(), "kd {kd} ks {ks}");
        debug_assert!(!exponent.is_nan(), "exponent {exponent}");
        let kd = kd.clamp(Rgb::ZERO, Rgb::ONE);
        let ks = ks.clamp(Rgb::ZERO, Rgb::ONE);
        ModifiedPhong {
            kd,
            ks,
            exponent: exponent.clamp(0.0, MAX_EXPONENT),
            specular_probability: lobe_probability(kd, ks),
        }
    }

    /// Diffuse albedo kd.
    #[inline]
    pub fn kd(&self) -> Rgb {
        self.kd
    }

    /// Specular albedo at normal incidence ks.
    #[inline]
    pub fn ks(&self) -> Rgb {
        self.ks
    }

    /// Phong exponent e.
    #[inline]
    pub fn exponent(&self) -> f32 {
        self.exponent
    }

    /// r·wi with r the mirror of wo, written symmetrically in wo and wi.
    #[inline]
    fn cos_mirror(wo: Vec3, wi: Vec3) -> f32 {
        wo.z * wi.z - wo.x * wi.x - wo.y * wi.y
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)):
    /// f = kd/π + a specular lobe, so kd/π is exactly Lambertian, and all of
    /// f_r when ks = 0; `None` when kd = 0.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        (self.kd().max_element() > 0.0).then_some((self.kd() * INV_PI, self.ks() == Rgb::ZERO))
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): the lobe is a power of
    /// r·wi with r = (−wo.x, −wo.y, wo.z), which rotations about the normal
    /// keep: isotropic.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): r·wi is unchanged by it:
    /// symmetric.
    #[inline]
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r without the cosine (0 unless wo.z > 0 and wi.z > 0).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        self.eval_pdf(wo, wi).0
    }

    /// Mixture density of [`sample`](Self::sample) per steradian of wi.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf(wo, wi).1
    }

    /// `(eval, pdf)` sharing cos^e α.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let e = self.exponent;
        let lobe = positive_power(Self::cos_mirror(wo, wi), e);
        // kd/π + ks (e + 2)/(2π) cos^e α.
        let f = self.kd * INV_PI + self.ks * ((e + 2.0) * INV_2PI * lobe);
        // Mixture of the lobe density (e + 1)/(2π) cos^e α and cos θi/π.
        let p = self.specular_probability;
        let pdf = p * (e + 1.0) * INV_2PI * lobe + (1.0 - p) * cosine_hemisphere_pdf(wi);
        (f, pdf)
    }

    /// Specular lobe around the mirror direction if `u_lobe` < p_s, else the
    /// cosine lobe, from `u`. None when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = if u_lobe < self.specular_probability {
            let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
            Frame::from_normal(mirror)
                .from_local(sample_power_cosine(u, self.exponent))
                .normalize()
        } else {
            sample_cosine_hemisphere(u)
        };
        if wi.z <= 0.0 {
            return None;
        }
        // Evaluate at the returned wi so that f and pdf equal eval/pdf exactly.
        let (f, pdf) = self.eval_pdf(wo, wi);
        (pdf > 0.0).then_some(BrdfSample { wi, f, pdf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clamps, lobe probabilities and the peak value (ks·(e+2)/(2π) + kd/π at
    /// wi = r; f32 rounding of r·wi = 1 − O(ulp) raised to e = 30: 1e-5 relative).
    #[test]
    fn clamps_probabilities_and_peak() {
        let b = ModifiedPhong::new(Rgb::new(-1.0, 0.5, 2.0), Rgb::splat(0.3), 1e9);
        assert_eq!(b.kd(), Rgb::new(0.0, 0.5, 1.0));
        assert_eq!(b.exponent(), MAX_EXPONENT);
        assert_eq!(
            ModifiedPhong::new(Rgb::ONE, Rgb::ZERO, 5.0).specular_probability,
            0.0
        );
        assert_eq!(
            ModifiedPhong::new(Rgb::ZERO, Rgb::ONE, 5.0).specular_probability,
            1.0
        );
        let p = ModifiedPhong::default();
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let r = Vec3::new(-0.6, 0.0, 0.8);
        let expected = p.kd() * INV_PI + p.ks() * (32.0 * INV_2PI);
        assert!(((p.eval(wo, r) - expected).abs() / expected).max_element() < 1e-5);
        // e = 0: the lobe is a half-space cut at r·wi = 0, not the whole hemisphere.
        let flat = ModifiedPhong::new(Rgb::ZERO, Rgb::ONE, 0.0);
        assert_eq!(flat.eval(wo, Vec3::new(0.8, 0.0, 0.6)), Rgb::ZERO);
    }

    /// Power-cosine samples are unit and above their axis.
    #[test]
    fn power_cosine_samples_are_unit() {
        for n in [0.0, 1.0, 100.0, MAX_EXPONENT] {
            for i in 0..16 {
                let u = Vec2::new((i as f32 + 0.5) / 16.0, 0.3);
                let w = sample_power_cosine(u, n);
                assert!((w.length() - 1.0).abs() < 1e-5 && w.z >= 0.0, "{w}");
            }
        }
    }
}
