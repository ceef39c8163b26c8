//! Cook–Torrance microfacet reflection with the Beckmann distribution, Smith
//! masking and Schlick's Fresnel, plus an optional Lambertian term.
//!
//! ```text
//! f_r(wo, wi) = kd/π + F(wi·h)·D(h)·G1(wo)·G1(wi) / (4 cos θo cos θi),   h = (wo + wi)/|wo + wi|
//! D(h)  = exp(−tan²θh/α²) / (π α² cos⁴θh)                      (Beckmann; Cook & Torrance 1982, eq. 3)
//! G1(v) = (3.535 a + 2.181 a²)/(1 + 2.276 a + 2.577 a²) if a < 1.6, else 1,
//!         a = 1/(α tan θv)                                       (Walter et al. 2007, eq. 27)
//! F(c)  = f0 + (1 − f0)(1 − c)⁵                                  (Schlick 1994)
//! ```
//!
//! Cook & Torrance's own masking term min(1, 2(n·h)(n·v)/(v·h), …) is replaced
//! by the Smith–Beckmann form (Walter et al. 2007, §5.1), whose rational fit
//! is within 0.35 % of the exact Λ(a) = (erf a − 1)/2 + e^{−a²}/(2a√π). Every
//! term is symmetric in (wo, wi): the model is **reciprocal**.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `kd` | `Rgb` | (0, 0, 0) | Lambertian albedo, each channel in [0, 1] |
//! | `f0` | `Rgb` | (0.04, 0.04, 0.04) | Schlick reflectance at normal incidence, each channel in [0, 1] |
//! | `alpha` | `f32` | 0.2 | Beckmann RMS slope α (Cook & Torrance's m), in [[`MIN_ALPHA`], 1] |
//!
//! Constructor: [`CookTorrance::new`]`(kd, f0, alpha) -> Result<CookTorrance, String>`;
//! NaN, negative or out-of-range values are errors naming the parameter.
//!
//! **Energy.** The specular lobe alone (kd = 0) reflects at most F ≤ 1 of the
//! light (single scattering loses the rest; `tests/brdf.rs` checks white
//! f0 = 1 ≤ 1). The Lambertian term is simply added, as in the paper
//! (R = s·Rs + d·Rd): kd + specular albedo can exceed 1 at grazing θo, where
//! Schlick's F → 1; choose kd ≤ 1 − max f0 for near-normal views.
//!
//! **Sampling.** With probability p_s = s/(s + lum(kd)), s = lum(F(cos θo)),
//! a half vector from D(h) cos θh (tan²θh = −α² ln(1 − u₁), φh = 2π u₂;
//! Walter et al. 2007, eqs. 28–29) reflected about h:
//! pdf(wi) = D(h) cos θh / (4 wo·h); otherwise the cosine hemisphere. Half
//! vectors facing away from wo and reflections below the horizon give `None`.
//!
//! References: R. L. Cook, K. E. Torrance, "A Reflectance Model for Computer
//! Graphics", ACM TOG 1(1), 1982; B. Walter, S. R. Marschner, H. Li,
//! K. E. Torrance, "Microfacet Models for Refraction through Rough Surfaces",
//! EGSR 2007; C. Schlick, Computer Graphics Forum 13(3), 1994.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::microfacet::{sample_lobe_or_cosine, schlick_weight};
use super::{check_range, check_unit_rgb, BrdfSample};
use crate::color::{luminance, Rgb};
use crate::math::sampling::cosine_hemisphere_pdf;
use crate::math::INV_PI;

/// Smallest accepted Beckmann α (D(n) = 1/(π α²) ≈ 3.2e5).
pub const MIN_ALPHA: f32 = 1e-3;

/// Beckmann distribution with Smith masking (Walter et al. 2007, §5.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeckmannDistribution {
    alpha: f32,
}

impl BeckmannDistribution {
    /// Distribution of RMS slope `alpha` (> 0).
    #[inline]
    pub fn new(alpha: f32) -> BeckmannDistribution {
        debug_assert!(alpha > 0.0 && alpha.is_finite());
        BeckmannDistribution { alpha }
    }

    /// D(h) per steradian of h, ∫ D cos θh dωh = 1; 0 for h.z ≤ 0.
    #[inline]
    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let cos2 = h.z * h.z;
        // tan²θh = (h.x² + h.y²)/h.z², free of the 1 − cos² cancellation.
        let tan2 = (h.x * h.x + h.y * h.y) / cos2;
        (-tan2 / a2).exp() * INV_PI / (a2 * cos2 * cos2)
    }

    /// Smith G1(v) by Walter et al.'s rational approximation; 0 for v.z ≤ 0.
    #[inline]
    pub fn g1(&self, v: Vec3) -> f32 {
        if v.z <= 0.0 {
            return 0.0;
        }
        let sin = (v.x * v.x + v.y * v.y).sqrt();
        // a = 1/(α tan θ) = cos θ/(α sin θ) ≥ 1.6 ⇔ cos θ ≥ 1.6 α sin θ.
        if v.z >= 1.6 * self.alpha * sin {
            return 1.0;
        }
        let a = v.z / (self.alpha * sin);
        (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    }

    /// Half vector with density D(h) cos θh per steradian (Walter et al. 2007, eqs. 28–29).
    #[inline]
    pub fn sample(&self, u: Vec2) -> Vec3 {
        // 1 − u₁ ∈ (0, 1] avoids ln 0.
        let tan2 = -self.alpha * self.alpha * (1.0 - u.x).ln();
        let cos_theta = 1.0 / (1.0 + tan2).sqrt();
        let sin_theta = (tan2 / (1.0 + tan2)).sqrt();
        let (sin_phi, cos_phi) = (2.0 * PI * u.y).sin_cos();
        Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
    }
}

/// Cook–Torrance (Beckmann, Smith, Schlick) + Lambertian; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CookTorrance {
    kd: Rgb,
    f0: Rgb,
    alpha: f32,
}

impl Default for CookTorrance {
    /// kd = 0, f0 = 0.04, α = 0.2 (the table in the module documentation).
    fn default() -> CookTorrance {
        CookTorrance {
            kd: Rgb::ZERO,
            f0: Rgb::splat(0.04),
            alpha: 0.2,
        }
    }
}

impl CookTorrance {
    /// Cook–Torrance with Lambertian albedo `kd`, Schlick `f0` and Beckmann
    /// slope `alpha`; errors name the first invalid parameter.
    pub fn new(kd: Rgb, f0: Rgb, alpha: f32) -> Result<CookTorrance, String> {
        check_unit_rgb("kd", kd)?;
        check_unit_rgb("f0", f0)?;
        check_range("alpha", alpha, MIN_ALPHA, 1.0)?;
        Ok(CookTorrance { kd, f0, alpha })
    }

    /// Lambertian albedo kd.
    #[inline]
    pub fn kd(&self) -> Rgb {
        self.kd
    }

    /// Schlick reflectance at normal incidence.
    #[inline]
    pub fn f0(&self) -> Rgb {
        self.f0
    }

    /// Beckmann RMS slope α.
    #[inline]
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    #[inline]
    fn distribution(&self) -> BeckmannDistribution {
        BeckmannDistribution::new(self.alpha)
    }

    /// Probability of the specular lobe for `wo` (luminance of F(cos θo) vs kd).
    #[inline]
    fn specular_probability(&self, wo: Vec3) -> f32 {
        let s = luminance(self.f0 + (Rgb::ONE - self.f0) * schlick_weight(wo.z));
        let d = luminance(self.kd);
        if s <= 0.0 {
            0.0
        } else {
            s / (s + d)
        }
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)):
    /// kd/π (f = kd/π + the microfacet lobe), never all of f_r; `None` when
    /// kd = 0.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        (self.kd().max_element() > 0.0).then_some((self.kd() * INV_PI, false))
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): f_r depends on the
    /// directions only through z components and dot products (the half
    /// vector's), which rotations about the normal keep: isotropic.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): the same z components
    /// and dot products are unchanged by it: symmetric.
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

    /// `(eval, pdf)` sharing the half vector and D.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let beckmann = self.distribution();
        let sum = wo + wi;
        let length = sum.length();
        let h = sum / length;
        let d = beckmann.d(h);
        // wi·h = wo·h = |wo + wi|/2, written symmetrically (exact reciprocity).
        let fresnel = self.f0 + (Rgb::ONE - self.f0) * schlick_weight(0.5 * length);
        let g = beckmann.g1(wo) * beckmann.g1(wi);
        let f = self.kd * INV_PI + fresnel * (d * g / (4.0 * wo.z * wi.z));
        // D cos θh / (4 wo·h) mixed with cos θi/π; wo·h > 0 for upper wo, wi.
        let p = self.specular_probability(wo);
        let lobe = d * h.z / (2.0 * length);
        let pdf = p * lobe + (1.0 - p) * cosine_hemisphere_pdf(wi);
        (f, pdf)
    }

    /// Beckmann half vector reflected about h if `u_lobe` < p_s, else the
    /// cosine lobe. None when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        sample_lobe_or_cosine(
            wo,
            u_lobe,
            u,
            self.specular_probability(wo),
            |u| self.distribution().sample(u),
            |wi| self.eval_pdf(wo, wi),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Validation names the parameter; the mirror value is F(cos θo)·D(n)·G/(4 cos²θo)
    /// with D(n) = 1/(π α²) (f32 rounding: 1e-5 relative).
    #[test]
    fn validation_and_mirror_value() {
        assert!(CookTorrance::new(Rgb::ZERO, Rgb::ONE, f32::NAN)
            .unwrap_err()
            .contains("alpha"));
        assert!(CookTorrance::new(Rgb::new(0.1, -0.1, 0.0), Rgb::ONE, 0.3)
            .unwrap_err()
            .contains("kd"));
        assert!(CookTorrance::new(Rgb::ZERO, Rgb::splat(1.5), 0.3)
            .unwrap_err()
            .contains("f0"));
        assert!(CookTorrance::new(Rgb::ZERO, Rgb::ONE, 0.0).is_err());
        let alpha = 0.3;
        let c = CookTorrance::new(Rgb::splat(0.2), Rgb::new(0.9, 0.5, 0.1), alpha).unwrap();
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let wi = Vec3::new(-0.6, 0.0, 0.8);
        let b = BeckmannDistribution::new(alpha);
        let fresnel = c.f0() + (Rgb::ONE - c.f0()) * 0.2f32.powi(5);
        let expected =
            c.kd() * INV_PI + fresnel * (b.g1(wo) * b.g1(wi) / (PI * alpha * alpha * 4.0 * 0.64));
        let f = c.eval(wo, wi);
        assert!(
            ((f - expected).abs() / expected).max_element() < 1e-5,
            "{f} {expected}"
        );
        // G1 is continuous at the switch a = 1.6 (the fit gives 0.99997 there).
        let a = 1.6f32;
        let fit = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
        assert!((fit - 1.0).abs() < 1e-4, "{fit}");
    }
}
