//! Rough plastic: a Lambertian base under a dielectric GGX coat, in the spirit
//! of Mitsuba 3's `roughplastic`.
//!
//! ```text
//! f_r(wo, wi) = F(wo·h; η)·D(h)·G1(wo)·G1(wi) / (4 cos θo cos θi)
//!             + ρ·(1 − E(cos θo))·(1 − E(cos θi)) / (π (1 − Ē))
//! E(μ) = ∫ F D G1 G1 /(4 μ cos θi) · cos θi dωi   (directional albedo of the coat, at cos θo = μ)
//! Ē    = 2 ∫₀¹ E(μ) μ dμ                            (its cosine-weighted average)
//! ```
//!
//! F is the exact unpolarised Fresnel reflectance of a dielectric of relative
//! index η (e.g. Cook & Torrance 1982, eq. 9 / Walter et al. 2007, eq. 22); D, G1 are the GGX distribution and
//! separable Smith masking of [`microfacet`](super::microfacet).
//!
//! **The diffuse term.** Mitsuba 3's `roughplastic` (Jakob et al., after
//! Weidlich & Wilkie 2007) weights the base by the coat's rough transmittances
//! t(μ) = 1 − E(μ) on the way in and out and divides by η²(1 − F̄_int) (light
//! trapped under the coat); for a smooth interface η²(1 − F̄_int) = 1 − F̄_ext, so
//! with its `nonlinear = false` this is ρ·t(μo)·t(μi)/(π (1 − Ē)) — the form used
//! here, which is also the energy-compensating coupling of Kelemen &
//! Szirmay-Kalos 2001. It makes the diffuse albedo exactly ρ·(1 − E(μo))
//! (∫ (1 − E(μi)) cos θi dωi/π = 1 − Ē), so the **total albedo is
//! E(μo) + ρ (1 − E(μo)) ≤ 1 for ρ ≤ 1**, and = 1 for ρ = 1. Both terms are
//! symmetric in (wo, wi) (wo·h = wi·h): the model is **reciprocal**.
//!
//! E is tabulated at [`TABLE_SIZE`] values μ = k/(N − 1) when the model is
//! built (quadrature over the visible-normal sample space, where the weight
//! is F·G1(wi)), raised by [`TABLE_MARGIN`] and interpolated linearly in μ;
//! Ē integrates the interpolant exactly. The margin exceeds the table's
//! quadrature and interpolation error (`tests/brdf.rs`, `white_furnace_plastic`,
//! checks 0 ≤ E_table − E ≤ 2·margin against adaptive quadrature at η ∈ {1.5, 2.5},
//! α ∈ [0.01, 1], θo ≤ 80°), so the white albedo is 1 − [0, 2·[`TABLE_MARGIN`]]
//! rather than ≥ 1.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `rho` | `Rgb` | (0.5, 0.5, 0.5) | base (diffuse) reflectance ρ, each channel in [0, 1] |
//! | `eta` | `f32` | 1.5 | relative index of refraction η of the coat, in [1, 4] |
//! | `alpha` | `f32` | 0.1 | GGX width α of the coat, in [[`MIN_ALPHA`], 1] |
//!
//! Constructor: [`GgxPlastic::new`]`(rho, eta, alpha) -> Result<GgxPlastic, String>`.
//! Building one costs ≈ 3·10⁵ f32 evaluations (the table; a few ms): build
//! once per material, not per hit.
//!
//! **Sampling.** With probability p_s = E(μo)/(E(μo) + lum(ρ)(1 − E(μo))) the
//! GGX visible normals reflected (pdf D_wo(h)/(4 wo·h)), otherwise the cosine
//! hemisphere; the pdf is the mixture.
//!
//! References: W. Jakob et al., Mitsuba 3 `roughplastic` plugin documentation
//! (2022); A. Weidlich, A. Wilkie, "Arbitrarily Layered Micro-Facet Surfaces",
//! GRAPHITE 2007; C. Kelemen, L. Szirmay-Kalos, "A Microfacet Based Coupled
//! Specular-Matte BRDF Model with Importance Sampling", Eurographics 2001
//! short papers; B. Walter et al., EGSR 2007; E. Heitz, JCGT 7(4), 2018.

use glam::{Vec2, Vec3};

use super::microfacet::{reflect, sample_lobe_or_cosine, GgxDistribution, MIN_ALPHA};
use super::{check_range, check_unit_rgb, BrdfSample};
use crate::color::{luminance, Rgb};
use crate::math::sampling::cosine_hemisphere_pdf;
use crate::math::INV_PI;

/// Number of μ nodes of the coat-albedo table.
pub const TABLE_SIZE: usize = 64;
/// Amount added to every tabulated coat albedo: an upper bound of the table's
/// error (so that E(μ) ≤ E_table(μ) and the total albedo stays ≤ 1).
pub const TABLE_MARGIN: f32 = 1e-3;
/// Cosine of the first table node (μ = 0 itself has no visible normals).
const GRAZING_MU: f32 = 1e-3;
/// Quadrature resolution of the table (u₁ over half the azimuths × u₂).
const QUADRATURE: (usize, usize) = (48, 96);

/// Unpolarised Fresnel reflectance of a dielectric of relative index `eta`
/// (≥ 1) at external incidence cosine `c` ∈ [0, 1] (exact form, no TIR outside).
#[inline]
pub fn fresnel_dielectric(c: f32, eta: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    let g = (eta * eta - 1.0 + c * c).max(0.0).sqrt();
    let (a, b) = (g - c, g + c);
    if b <= 0.0 {
        return 1.0;
    }
    let s = a / b;
    let num = c * b - 1.0;
    let den = c * a + 1.0;
    let p = num / den;
    (0.5 * s * s * (1.0 + p * p)).clamp(0.0, 1.0)
}

/// GGX plastic; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GgxPlastic {
    rho: Rgb,
    eta: f32,
    alpha: f32,
    /// E_table at μ = k/(N − 1) (margin included, ≤ 1).
    albedo_table: [f32; TABLE_SIZE],
    /// 1/(π (1 − Ē)).
    diffuse_norm: f32,
}

impl Default for GgxPlastic {
    /// ρ = 0.5, η = 1.5, α = 0.1 (the table in the module documentation).
    fn default() -> GgxPlastic {
        GgxPlastic::build(Rgb::splat(0.5), 1.5, 0.1)
    }
}

impl GgxPlastic {
    /// Plastic with base reflectance `rho`, coat index `eta` and GGX width
    /// `alpha`; errors name the first invalid parameter.
    pub fn new(rho: Rgb, eta: f32, alpha: f32) -> Result<GgxPlastic, String> {
        check_unit_rgb("rho", rho)?;
        check_range("eta", eta, 1.0, 4.0)?;
        check_range("alpha", alpha, MIN_ALPHA, 1.0)?;
        Ok(GgxPlastic::build(rho, eta, alpha))
    }

    /// Builds the table for valid parameters.
    fn build(rho: Rgb, eta: f32, alpha: f32) -> GgxPlastic {
        let ggx = GgxDistribution::new(alpha);
        let mut albedo_table = [0.0; TABLE_SIZE];
        for (k, e) in albedo_table.iter_mut().enumerate() {
            let mu = (k as f32 / (TABLE_SIZE - 1) as f32).max(GRAZING_MU);
            *e = (coat_albedo(ggx, eta, mu) + TABLE_MARGIN).min(1.0);
        }
        // Ē = 2 ∫ E μ dμ of the piecewise-linear interpolant, exactly (f64):
        // on [a, b] with values ea, eb: (b − a)(ea (2a + b) + eb (a + 2b))/6.
        let step = 1.0 / (TABLE_SIZE - 1) as f64;
        let mut average = 0.0f64;
        for k in 0..TABLE_SIZE - 1 {
            let (a, b) = (k as f64 * step, (k + 1) as f64 * step);
            let (ea, eb) = (albedo_table[k] as f64, albedo_table[k + 1] as f64);
            average += 2.0 * (b - a) * (ea * (2.0 * a + b) + eb * (a + 2.0 * b)) / 6.0;
        }
        GgxPlastic {
            rho,
            eta,
            alpha,
            albedo_table,
            diffuse_norm: (INV_PI as f64 / (1.0 - average)) as f32,
        }
    }

    /// Base reflectance ρ.
    #[inline]
    pub fn rho(&self) -> Rgb {
        self.rho
    }

    /// Relative index of refraction η.
    #[inline]
    pub fn eta(&self) -> f32 {
        self.eta
    }

    /// GGX width α.
    #[inline]
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// Tabulated coat albedo E(μ) (margin included), linear in μ = cos θ.
    #[inline]
    pub fn coat_albedo(&self, mu: f32) -> f32 {
        let x = mu.clamp(0.0, 1.0) * (TABLE_SIZE - 1) as f32;
        let k = (x as usize).min(TABLE_SIZE - 2);
        let t = x - k as f32;
        self.albedo_table[k] * (1.0 - t) + self.albedo_table[k + 1] * t
    }

    #[inline]
    fn distribution(&self) -> GgxDistribution {
        GgxDistribution::new(self.alpha)
    }

    /// Probability of the coat lobe for outgoing cosine `mu`.
    #[inline]
    fn specular_probability(&self, mu: f32) -> f32 {
        let e = self.coat_albedo(mu);
        let d = luminance(self.rho) * (1.0 - e);
        if e + d <= 0.0 {
            1.0
        } else {
            e / (e + d)
        }
    }

    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)): none. The base's diffuse term
    /// is weighted by the coat's transmission, a function of θi that
    /// vanishes at the horizon, so no constant part can be split off.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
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
        let ggx = self.distribution();
        let sum = wo + wi;
        let length = sum.length();
        let h = sum / length;
        let d = ggx.d(h);
        // wo·h = wi·h = |wo + wi|/2, written symmetrically (exact reciprocity).
        let fresnel = fresnel_dielectric(0.5 * length, self.eta);
        let specular = fresnel * d * ggx.visibility(wo, wi);
        let transmitted = (1.0 - self.coat_albedo(wo.z)) * (1.0 - self.coat_albedo(wi.z));
        let f = self.rho * (self.diffuse_norm * transmitted) + Rgb::splat(specular);
        let p = self.specular_probability(wo.z);
        let pdf = p * ggx.reflection_pdf(wo, h) + (1.0 - p) * cosine_hemisphere_pdf(wi);
        (f, pdf)
    }

    /// Visible-normal reflection if `u_lobe` < p_s, else the cosine lobe.
    /// None when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        sample_lobe_or_cosine(
            wo,
            u_lobe,
            u,
            self.specular_probability(wo.z),
            |u| self.distribution().sample_visible_normal(wo, u),
            |wi| self.eval_pdf(wo, wi),
        )
    }
}

/// Directional albedo of the coat alone at cos θo = `mu`: the mean of the
/// visible-normal sampling weight F(wo·h)·G1(wi) (wi below the horizon: 0),
/// by the midpoint rule over the sample square; φ-symmetric, so u₁ ∈ [0, ½).
fn coat_albedo(ggx: GgxDistribution, eta: f32, mu: f32) -> f32 {
    let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let (n1, n2) = QUADRATURE;
    let mut sum = 0.0f64;
    for i in 0..n1 {
        let u1 = 0.5 * (i as f32 + 0.5) / n1 as f32;
        for j in 0..n2 {
            let u2 = (j as f32 + 0.5) / n2 as f32;
            let h = ggx.sample_visible_normal(wo, Vec2::new(u1, u2));
            let wi = reflect(wo, h);
            if wi.z > 0.0 {
                sum += (fresnel_dielectric(wo.dot(h), eta) * ggx.g1(wi)) as f64;
            }
        }
    }
    (sum / (n1 * n2) as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fresnel endpoints: F(1) = ((η − 1)/(η + 1))², F(0) = 1, η = 1 ⇒ 0
    /// (f32 rounding, 1e-6); validation names the parameter.
    #[test]
    fn fresnel_endpoints_and_validation() {
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((fresnel_dielectric(0.0, 1.5) - 1.0).abs() < 1e-6);
        assert!(fresnel_dielectric(0.5, 1.0).abs() < 1e-6);
        assert!(GgxPlastic::new(Rgb::ONE, 0.5, 0.1)
            .unwrap_err()
            .contains("eta"));
        assert!(GgxPlastic::new(Rgb::splat(f32::NAN), 1.5, 0.1)
            .unwrap_err()
            .contains("rho"));
        assert!(GgxPlastic::new(Rgb::ONE, 1.5, 2.0)
            .unwrap_err()
            .contains("alpha"));
        let p = GgxPlastic::default();
        // E at normal incidence of a smooth coat ≈ F(1) = 0.04 (+ margin; the
        // α = 0.1 lobe adds ≲ 1e-4 of Fresnel growth and masking loss).
        assert!((p.coat_albedo(1.0) - 0.04 - TABLE_MARGIN).abs() < 5e-4);
    }
}
