//! Ashikhmin & Shirley's anisotropic Phong BRDF (Ashikhmin & Shirley 2000).
//!
//! ```text
//! f_s = √((nu + 1)(nv + 1))/(8π) · (n·h)^{(nu (h·x)² + nv (h·y)²)/(1 − (n·h)²)}
//!       / ((h·wi) max(cos θi, cos θo)) · F(h·wi),      F(c) = Rs + (1 − Rs)(1 − c)⁵
//! f_d = 28 Rd/(23π) · (1 − Rs) · (1 − (1 − cos θi/2)⁵) · (1 − (1 − cos θo/2)⁵)
//! f_r = f_s + f_d,  h = (wo + wi)/|wo + wi|
//! ```
//!
//! (the paper's eqs. 4, 5 and 2). x and y are the local tangent axes; nu = nv
//! is isotropic. Both terms are symmetric in (wo, wi): the model is
//! **reciprocal**. The diffuse term is coupled to the specular one through
//! (1 − Rs), and its constant 28/23 makes its albedo exactly
//! Rd (1 − Rs)(1 − (1 − cos θo/2)⁵) (∫₀¹ (1 − (1 − μ/2)⁵) 2μ dμ = 23/28),
//! checked in `tests/brdf.rs`.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `rs` | `Rgb` | (0.05, 0.05, 0.05) | specular reflectance at normal incidence, each channel in [0, 1] |
//! | `rd` | `Rgb` | (0.5, 0.5, 0.5) | diffuse reflectance, each channel in [0, 1] |
//! | `nu` | `f32` | 100 | Phong exponent along the tangent x, in [0, [`MAX_EXPONENT`]] |
//! | `nv` | `f32` | 100 | Phong exponent along the bitangent y, in [0, [`MAX_EXPONENT`]] |
//!
//! Constructor: [`AshikhminShirley::new`]`(rs, rd, nu, nv) -> Result<AshikhminShirley, String>`.
//!
//! **Energy.** The paper designs the model to conserve energy (§3) but proves
//! no bound. Measured (`tests/brdf.rs`, `white_furnace_ashikhmin_shirley`,
//! against an independent f64 quadrature): with Rs = 1, Rd = 0 the albedo is
//! ≤ 0.996 for nu = nv ∈ {1, 10, 100, 1000} and (nu, nv) = (10, 1000) at
//! θo ≤ 80° (0.25 at nu = nv = 1, θo = 0); with Rs = 0.04, Rd = 1 it is
//! ≤ 0.97.
//!
//! **Sampling** (the paper's §3.2, eqs. 9–10): with probability
//! p_s = s/(s + lum(Rd)(1 − lum(Rs))), s = lum(F(cos θo)), a half vector with
//! φ = atan(√((nu + 1)/(nv + 1)) tan(π u₁/2)) (mapped to the quadrant of u₁) and
//! cos θh = (1 − u₂)^{1/(nu cos²φ + nv sin²φ + 1)}, whose density is exactly
//! √((nu + 1)(nv + 1))/(2π)·(n·h)^{nu cos²φ + nv sin²φ} per steradian of h, reflected:
//! pdf(wi) = p_h(h)/(4 wo·h); otherwise the cosine hemisphere.
//!
//! Reference: M. Ashikhmin, P. Shirley, "An Anisotropic Phong BRDF Model",
//! Journal of Graphics Tools 5(2), 2000.

use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_PI_2;

use super::microfacet::{sample_lobe_or_cosine, schlick_weight};
use super::phong::MAX_EXPONENT;
use super::{check_range, check_unit_rgb, BrdfSample};
use crate::color::{luminance, Rgb};
use crate::math::sampling::cosine_hemisphere_pdf;
use crate::math::INV_PI;

/// Ashikhmin–Shirley BRDF; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AshikhminShirley {
    rs: Rgb,
    rd: Rgb,
    nu: f32,
    nv: f32,
}

impl Default for AshikhminShirley {
    /// Rs = 0.05, Rd = 0.5, nu = nv = 100 (the table in the module documentation).
    fn default() -> AshikhminShirley {
        AshikhminShirley {
            rs: Rgb::splat(0.05),
            rd: Rgb::splat(0.5),
            nu: 100.0,
            nv: 100.0,
        }
    }
}

/// 1 − (1 − c/2)⁵, the diffuse term's angular factor.
#[inline]
fn diffuse_factor(c: f32) -> f32 {
    let m = 1.0 - 0.5 * c;
    let m2 = m * m;
    1.0 - m2 * m2 * m
}

impl AshikhminShirley {
    /// Model with specular reflectance `rs`, diffuse `rd` and exponents `nu`
    /// (along x), `nv` (along y); errors name the first invalid parameter.
    pub fn new(rs: Rgb, rd: Rgb, nu: f32, nv: f32) -> Result<AshikhminShirley, String> {
        check_unit_rgb("rs", rs)?;
        check_unit_rgb("rd", rd)?;
        check_range("nu", nu, 0.0, MAX_EXPONENT)?;
        check_range("nv", nv, 0.0, MAX_EXPONENT)?;
        Ok(AshikhminShirley { rs, rd, nu, nv })
    }

    /// Specular reflectance Rs.
    #[inline]
    pub fn rs(&self) -> Rgb {
        self.rs
    }

    /// Diffuse reflectance Rd.
    #[inline]
    pub fn rd(&self) -> Rgb {
        self.rd
    }

    /// (nu, nv).
    #[inline]
    pub fn exponents(&self) -> (f32, f32) {
        (self.nu, self.nv)
    }

    /// √((nu + 1)(nv + 1))/(2π)·(n·h)^{e(h)}: the half-vector density (per
    /// steradian of h), and 4× the specular normalisation.
    #[inline]
    fn half_vector_pdf(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let s2 = h.x * h.x + h.y * h.y;
        let norm = ((self.nu + 1.0) * (self.nv + 1.0)).sqrt() * 0.5 * INV_PI;
        // (n·h)^{(nu h.x² + nv h.y²)/s2} = exp((nu h.x² + nv h.y²)·ln(h.z)/s2),
        // ln h.z = ½ ln(1 − s2): finite as s2 → 0, where the power → 1.
        if s2 < 1e-12 {
            return norm;
        }
        let exponent = self.nu * h.x * h.x + self.nv * h.y * h.y;
        let log_cos = 0.5 * (-s2.min(1.0)).ln_1p();
        norm * (exponent * log_cos / s2).exp()
    }

    /// Probability of the specular lobe for `wo`.
    #[inline]
    fn specular_probability(&self, wo: Vec3) -> f32 {
        let s = luminance(self.rs + (Rgb::ONE - self.rs) * schlick_weight(wo.z));
        let d = luminance(self.rd) * (1.0 - luminance(self.rs));
        if s <= 0.0 {
            0.0
        } else {
            s / (s + d)
        }
    }

    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)): none. The diffuse term is
    /// weighted by 1 − (1 − cos θi/2)⁵, which vanishes at the horizon, so no
    /// constant part can be split off.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): the lobe's exponent
    /// (nu h.x² + nv h.y²)/(1 − h.z²) is invariant under rotations about the
    /// normal only when nu = nv (the Schlick and diffuse terms are isotropic,
    /// and the lobe does not vanish with Rs = 0).
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        self.nu == self.nv
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): h.y enters squared:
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

    /// `(eval, pdf)` sharing the half-vector power.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let sum = wo + wi;
        let length = sum.length();
        let h = sum / length;
        // h·wi = h·wo = |wo + wi|/2 > 0 for upper directions (symmetric in wo, wi).
        let hk = (0.5 * length).max(1e-7);
        let ph = self.half_vector_pdf(h);
        let fresnel = self.rs + (Rgb::ONE - self.rs) * schlick_weight(hk);
        // √(…)/(8π) = p_h normalisation / 4.
        let specular = fresnel * (0.25 * ph / (hk * wo.z.max(wi.z)));
        let diffuse = (Rgb::ONE - self.rs)
            * self.rd
            * (28.0 / 23.0 * INV_PI * diffuse_factor(wi.z) * diffuse_factor(wo.z));
        let p = self.specular_probability(wo);
        let pdf = p * ph / (4.0 * hk) + (1.0 - p) * cosine_hemisphere_pdf(wi);
        (specular + diffuse, pdf)
    }

    /// Half vector by the paper's eqs. 9–10 (density [`half_vector_pdf`](Self::half_vector_pdf)).
    #[inline]
    fn sample_half_vector(&self, u: Vec2) -> Vec3 {
        // φ in the first quadrant from u₁ rescaled, then mirrored into the quadrant of u₁.
        let q = (4.0 * u.x).min(3.999_999_8);
        let quadrant = q as u32;
        let t = q - quadrant as f32;
        let k = ((self.nu + 1.0) / (self.nv + 1.0)).sqrt();
        let phi = (k * (FRAC_PI_2 * t).tan()).atan();
        let (mut sin_phi, mut cos_phi) = phi.sin_cos();
        match quadrant {
            0 => {}
            1 => cos_phi = -cos_phi,
            2 => (sin_phi, cos_phi) = (-sin_phi, -cos_phi),
            _ => sin_phi = -sin_phi,
        }
        let e = self.nu * cos_phi * cos_phi + self.nv * sin_phi * sin_phi;
        let cos_theta = (1.0 - u.y).powf(1.0 / (e + 1.0));
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
    }

    /// Half-vector lobe reflected if `u_lobe` < p_s, else the cosine lobe.
    /// None when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        sample_lobe_or_cosine(
            wo,
            u_lobe,
            u,
            self.specular_probability(wo),
            |u| self.sample_half_vector(u),
            |wi| self.eval_pdf(wo, wi),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    /// Validation; the mirror value at h = n: √((nu+1)(nv+1))/(8π)·F(cos θo)/cos²θo
    /// + the diffuse term (f32 rounding, 1e-5 relative); unit half vectors.
    #[test]
    fn validation_mirror_value_and_unit_half_vectors() {
        assert!(AshikhminShirley::new(Rgb::ONE, Rgb::ONE, -1.0, 1.0)
            .unwrap_err()
            .contains("nu"));
        assert!(AshikhminShirley::new(Rgb::ONE, Rgb::splat(2.0), 1.0, 1.0)
            .unwrap_err()
            .contains("rd"));
        let a = AshikhminShirley::new(Rgb::splat(0.1), Rgb::splat(0.4), 20.0, 200.0).unwrap();
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let wi = Vec3::new(-0.6, 0.0, 0.8);
        let fresnel = 0.1 + 0.9 * 0.2f32.powi(5);
        let d = 1.0 - (1.0 - 0.4f32).powi(5);
        let expected = (21.0f32 * 201.0).sqrt() / (8.0 * PI) * fresnel / 0.64
            + 28.0 / (23.0 * PI) * 0.9 * 0.4 * d * d;
        let f = a.eval(wo, wi).x;
        assert!((f - expected).abs() < 1e-5 * expected, "{f} {expected}");
        for i in 0..16 {
            for j in 0..16 {
                let u = Vec2::new((i as f32 + 0.5) / 16.0, j as f32 / 16.0);
                let h = a.sample_half_vector(u);
                assert!((h.length() - 1.0).abs() < 1e-5 && h.z > 0.0, "{h}");
            }
        }
    }
}
