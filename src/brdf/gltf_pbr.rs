//! The glTF 2.0 metallic-roughness BRDF with KHR_materials_specular and
//! KHR_materials_ior.
//!
//! Exactly the reference model of the glTF 2.0 specification, Appendix B
//! ("BRDF Implementation"; single scattering, no energy compensation) — the
//! model of the Mitsuba reference plugin `gltfpbr.py` — with the dielectric
//! Fresnel mix of KHR_materials_specular (ratified form):
//!
//! ```text
//! α          = roughness²                         (GGX, clamped to ≥ 1e-4)
//! spec       = D(h)·G1(l)·G1(v) / (4 |n·l| |n·v|) (separable Smith)
//! w          = (1 − |v·h|)⁵
//! f0_d       = min(((ior − 1)/(ior + 1))² · specularColor, 1)
//! F_d        = f0_d + (1 − f0_d)·w
//! dielectric = (1 − specular·max(F_d))·baseColor/π + specular·F_d·spec
//! metal      = (baseColor + (1 − baseColor)·w)·spec
//! f          = (1 − metallic)·dielectric + metallic·metal
//! ```
//!
//! With ior 1.5 (f0_d = 0.04), specular 1 and specularColor 1 this is the
//! plain glTF 2.0 model of `gltfpbr.py`; specular 0 gives pure Lambert
//! baseColor/π; metallic 1 gives [`GgxConductor`](super::GgxConductor) with
//! F0 = baseColor. One-sided: 0 unless both directions are above the surface.
//!
//! | parameter | type | default (glTF) | meaning |
//! |---|---|---|---|
//! | `base_color` | `Rgb` | (1, 1, 1) | baseColorFactor (× texture): diffuse albedo of the dielectric, F0 of the metal |
//! | `metallic` | `f32` | 1 | metallicFactor in [0, 1]: mix of metal and dielectric |
//! | `roughness` | `f32` | 1 | perceptual roughnessFactor in [0, 1]; GGX α = roughness² |
//! | `ior` | `f32` | 1.5 | KHR_materials_ior: dielectric F0 = ((ior − 1)/(ior + 1))² |
//! | `specular_factor` | `f32` | 1 | KHR_materials_specular specularFactor in [0, 1]: strength of the dielectric specular layer |
//! | `specular_color` | `Rgb` | (1, 1, 1) | KHR_materials_specular specularColorFactor: tint of the dielectric F0 |
//!
//! (The defaults live in `scene::description`, which builds these BRDFs.)
//!
//! **Sampling.** A mixture of the GGX visible-normal lobe (reflected) and a
//! cosine lobe, picked with `u_lobe`. The specular probability is the
//! luminance share of the two lobes' approximate albedos at θo, with |v·h|
//! ≈ cos θo in the Fresnel terms: specular ≈ (1 − metallic)·specular·F_d +
//! metallic·F_metal, diffuse ≈ (1 − metallic)·(1 − specular·max F_d)·baseColor.
//! It is clamped to [0.1, 0.9] when both lobes are present (a floor against a
//! poor estimate), and is exactly 1 without a diffuse lobe (metallic 1, black
//! base, or specular·max F0 = 1) and exactly 0 without a specular lobe
//! (metallic 0 and specular 0). The pdf is the full mixture pdf, so MIS
//! weights are correct whichever lobe produced a direction.
//! `sample_remainder` / `eval_pdf_remainder` are the same mixture for
//! continuing past a cache's Lambertian split k·baseColor/π
//! (`lambertian_factor`): the diffuse albedo is replaced by what the split
//! leaves of it, (1 − m)·s·(F_d(|v·h|_min) − F_d(cos(θo/2)))·baseColor, so
//! most continuations sample the specular lobe that the split leaves.
//!
//! **Lambertian part** ([`lambertian_part`](GltfPbr::lambertian_part), what
//! the irradiance and radiance caches shade from cached irradiance). The
//! dielectric's "diffuse" lobe (1 − m)(1 − s·max F_d(|v·h|))·baseColor/π
//! depends on the half vector, so it is not albedo × irradiance. It splits
//! exactly: for outgoing wo, `f_r(wo, wi) = k(wo)·baseColor/π + f_rem(wo, wi)`
//! with the constant `k(wo) = (1 − m)(1 − s·max F_d(cos(π/4 + θo/2)))`.
//! Because |v·h| ≥ cos(π/4 + θo/2) for every wi in the upper hemisphere and
//! F_d grows as |v·h| falls, f_rem ≥ 0 everywhere. With specular 0 and
//! metallic 0, k = 1 and f_rem = 0: the part is all of f_r. For the bevy
//! Cornell box (roughness 0.5, specular 1, f0 = 0.04) k = 0.958 at normal
//! view and 0.75 at θo = 60°.
//!
//! **Caveats.** Single scattering: rough metals lose energy (white albedo
//! 0.31 at α = 1, θo = 0). The Appendix B dielectric is not energy conserving
//! at grazing θo: the diffuse term is weighted by 1 − F(|v·h|), with |v·h|
//! large for most wi, while the specular peak sees F(cos θo); a white
//! dielectric (ior 1.5) reflects 1.29 of the incident energy at θo = 80°,
//! α = 0.05 (1.10 at α = 0.2, 1.03 at θo = 60°, α = 0.05). The Mitsuba reference
//! plugin has the same property; `tests/brdf.rs` (`white_furnace`) pins it.
//!
//! References: glTF 2.0 specification, Appendix B; KHR_materials_specular and
//! KHR_materials_ior (Khronos, ratified 2022); B. Walter et al., EGSR 2007;
//! E. Heitz, JCGT 7(4), 2018; C. Schlick, CGF 13(3), 1994.

use glam::{Vec2, Vec3};

use super::microfacet::{sample_lobe_or_cosine, schlick_weight, GgxDistribution};
use super::BrdfSample;
use crate::color::{luminance, Rgb};
use crate::math::sampling::cosine_hemisphere_pdf;
use crate::math::INV_PI;

/// Floor (and 1 − ceiling) of the specular lobe probability when both lobes exist.
const MIN_LOBE_PROBABILITY: f32 = 0.1;

/// glTF 2.0 metallic-roughness BRDF; see the [module documentation](self).
///
/// Build it with [`GltfPbr::new`]. `base_color` is public (integrators read it
/// as the surface albedo); nothing derived from it is cached, so changing it is safe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfPbr {
    /// Linear baseColor.
    pub base_color: Rgb,
    metallic: f32,
    roughness: f32,
    specular_factor: f32,
    /// The GGX distribution, α = max(roughness², 1e-4).
    ggx: GgxDistribution,
    /// Dielectric F0 = min(((ior − 1)/(ior + 1))² · specularColor, 1).
    dielectric_f0: Rgb,
    /// max component of `dielectric_f0`: max(F_d) = f0_max + (1 − f0_max)·w,
    /// because F_d is increasing in f0 for every w ∈ [0, 1].
    dielectric_f0_max: f32,
}

impl GltfPbr {
    /// The BRDF of a glTF material point; see the module's parameter table.
    /// `metallic`, `roughness` and `specular_factor` are clamped to [0, 1].
    pub fn new(
        base_color: Rgb,
        metallic: f32,
        roughness: f32,
        ior: f32,
        specular_factor: f32,
        specular_color: Rgb,
    ) -> GltfPbr {
        debug_assert!(
            base_color.is_finite() && base_color.min_element() >= 0.0,
            "base {base_color}"
        );
        debug_assert!(metallic.is_finite() && roughness.is_finite() && specular_factor.is_finite());
        debug_assert!(ior.is_finite() && ior >= 0.0, "ior {ior}");
        debug_assert!(specular_color.is_finite() && specular_color.min_element() >= 0.0);
        let roughness = roughness.clamp(0.0, 1.0);
        // KHR_materials_ior: F0 of a dielectric at normal incidence (Fresnel 1823).
        let r = (ior - 1.0) / (ior + 1.0);
        // KHR_materials_specular: tinted and clamped F0.
        let dielectric_f0 = (r * r * specular_color).min(Rgb::ONE);
        GltfPbr {
            base_color,
            metallic: metallic.clamp(0.0, 1.0),
            roughness,
            specular_factor: specular_factor.clamp(0.0, 1.0),
            ggx: GgxDistribution::new(roughness * roughness),
            dielectric_f0,
            dielectric_f0_max: dielectric_f0.max_element(),
        }
    }

    /// metallicFactor in [0, 1].
    #[inline]
    pub fn metallic(&self) -> f32 {
        self.metallic
    }

    /// Perceptual roughness in [0, 1].
    #[inline]
    pub fn roughness(&self) -> f32 {
        self.roughness
    }

    /// GGX α = max(roughness², 1e-4).
    #[inline]
    pub fn alpha(&self) -> f32 {
        self.ggx.alpha()
    }

    /// KHR_materials_specular specularFactor in [0, 1].
    #[inline]
    pub fn specular_factor(&self) -> f32 {
        self.specular_factor
    }

    /// Dielectric F0 (from ior and specularColor, clamped to 1).
    #[inline]
    pub fn dielectric_f0(&self) -> Rgb {
        self.dielectric_f0
    }

    /// The factor k(θo) of the Lambertian part k·baseColor/π that is a lower
    /// bound of f_r for every wi ([`lambertian_part`](Self::lambertian_part)): the diffuse
    /// weight (1 − m)(1 − s·F_d(|v·h|)) at the smallest |v·h| over the upper
    /// hemisphere, cos(π/4 + θo/2) (F_d grows as |v·h| falls); 1 without a
    /// specular lobe.
    #[inline]
    pub fn lambertian_factor(&self, cos_o: f32) -> f32 {
        let (m, s) = (self.metallic, self.specular_factor);
        if self.is_lambertian() {
            return 1.0;
        }
        (1.0 - m) * (1.0 - s * self.fresnel_max(Self::min_cos_vh(cos_o)))
    }

    /// Smallest |v·h| over wi in the upper hemisphere for wo at cosine `cos_o`.
    #[inline]
    fn min_cos_vh(cos_o: f32) -> f32 {
        let theta_o = cos_o.min(1.0).acos();
        (std::f32::consts::FRAC_PI_4 + 0.5 * theta_o).cos().max(0.0)
    }

    /// max over channels of the dielectric Fresnel F_d at |v·h| = `cos`.
    #[inline]
    fn fresnel_max(&self, cos: f32) -> f32 {
        self.dielectric_f0_max + (1.0 - self.dielectric_f0_max) * schlick_weight(cos)
    }

    /// Specular-lobe probability for sampling the remainder f_r − k·c/π of a
    /// Lambertian split ([`lambertian_factor`](Self::lambertian_factor)):
    /// the lobe albedos of [`specular_probability`](Self::specular_probability)
    /// with the diffuse one replaced by what the split leaves of it,
    /// (1 − m)·s·c·(F_d(|v·h|_min) − F_d(|v·h|₀)), where |v·h|₀ = cos(θo/2) is
    /// the value at wi = n (a typical direction of the cosine lobe).
    #[inline]
    fn remainder_specular_probability(&self, cos_o: f32) -> f32 {
        let Some(specular) = self.specular_albedo(cos_o) else {
            return 0.0;
        };
        if !self.has_diffuse() {
            return 1.0;
        }
        let (m, s) = (self.metallic, self.specular_factor);
        let half = (0.5 * (1.0 + cos_o.clamp(0.0, 1.0))).sqrt();
        let left = (self.fresnel_max(Self::min_cos_vh(cos_o)) - self.fresnel_max(half)).max(0.0);
        let diffuse = luminance((1.0 - m) * s * left * self.base_color);
        Self::lobe_probability(specular, diffuse)
    }

    /// True when the diffuse lobe is present (metallic < 1, non-black base,
    /// specular·max F0 < 1).
    #[inline]
    fn has_diffuse(&self) -> bool {
        self.metallic < 1.0
            && self.base_color.max_element() > 0.0
            && self.specular_factor * self.dielectric_f0_max < 1.0
    }

    /// Specular share of two lobe albedos, clamped to [0.1, 0.9] (a floor
    /// against a poor estimate).
    #[inline]
    fn lobe_probability(specular: f32, diffuse: f32) -> f32 {
        let p = specular / (specular + diffuse);
        // NaN-safe clamp (0/0 cannot occur with both lobes present, up to rounding).
        if p.is_nan() {
            return 0.5;
        }
        p.clamp(MIN_LOBE_PROBABILITY, 1.0 - MIN_LOBE_PROBABILITY)
    }

    /// Approximate specular-lobe albedo (|v·h| ≈ cos θo); `None` without a lobe.
    #[inline]
    fn specular_albedo(&self, cos_o: f32) -> Option<f32> {
        let (m, s) = (self.metallic, self.specular_factor);
        if m <= 0.0 && s <= 0.0 {
            return None;
        }
        let w = schlick_weight(cos_o);
        let c = self.base_color;
        let fresnel_dielectric = self.dielectric_f0 + (Rgb::ONE - self.dielectric_f0) * w;
        let fresnel_metal = c + (Rgb::ONE - c) * w;
        Some(luminance(
            (1.0 - m) * s * fresnel_dielectric + m * fresnel_metal,
        ))
    }

    /// [`sample`](Self::sample) with the lobe chosen for the remainder of a
    /// Lambertian split; f is the full f_r, the pdf that mixture's.
    #[inline]
    pub fn sample_remainder(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        self.sample_with_probability(wo, u_lobe, u, self.remainder_specular_probability(wo.z))
    }

    /// The lobe mixture with specular probability `p_spec`.
    #[inline]
    fn sample_with_probability(
        &self,
        wo: Vec3,
        u_lobe: f32,
        u: Vec2,
        p_spec: f32,
    ) -> Option<BrdfSample> {
        sample_lobe_or_cosine(
            wo,
            u_lobe,
            u,
            p_spec,
            |u| self.ggx.sample_visible_normal(wo, u),
            |wi| self.eval_pdf_with_probability(wo, wi, Some(p_spec)),
        )
    }

    /// `(eval, pdf)` of [`sample_remainder`](Self::sample_remainder).
    #[inline]
    pub fn eval_pdf_remainder(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        self.eval_pdf_with_probability(wo, wi, Some(self.remainder_specular_probability(wo.z)))
    }

    /// Probability of sampling the specular lobe for outgoing cosine `cos_o` > 0.
    #[inline]
    fn specular_probability(&self, cos_o: f32) -> f32 {
        let Some(specular) = self.specular_albedo(cos_o) else {
            return 0.0;
        };
        if !self.has_diffuse() {
            return 1.0;
        }
        // Approximate lobe albedos with |v·h| ≈ cos θo.
        let m = self.metallic;
        let fd_max = self.fresnel_max(cos_o);
        let diffuse =
            luminance((1.0 - m) * (1.0 - self.specular_factor * fd_max) * self.base_color);
        Self::lobe_probability(specular, diffuse)
    }

    /// f_r (glTF Appendix B + KHR_materials_specular) at half vector `h`.
    #[inline]
    fn eval_with_half(&self, wo: Vec3, wi: Vec3, h: Vec3, d: f32) -> Rgb {
        let (m, s, c) = (self.metallic, self.specular_factor, self.base_color);
        // Schlick weight w = (1 − |v·h|)⁵, v = wo.
        let w = schlick_weight(wo.dot(h));
        // spec = D·G/(4 |n·l| |n·v|) = D·V.
        let spec = d * self.ggx.visibility(wo, wi);
        // Dielectric: fresnel_mix(specularColor, ior, specular, diffuse, spec).
        let fresnel_dielectric = self.dielectric_f0 + (Rgb::ONE - self.dielectric_f0) * w;
        let fd_max = self.dielectric_f0_max + (1.0 - self.dielectric_f0_max) * w;
        let dielectric = (1.0 - s * fd_max) * INV_PI * c + s * spec * fresnel_dielectric;
        // Metal: conductor_fresnel(baseColor, spec).
        let metal = (c + (Rgb::ONE - c) * w) * spec;
        // mix(dielectric, metal, metallic).
        (1.0 - m) * dielectric + m * metal
    }

    /// Mixture pdf at half vector `h` with specular probability `p_spec`.
    #[inline]
    fn pdf_with_half(&self, wo: Vec3, wi: Vec3, h: Vec3, p_spec: f32) -> f32 {
        let specular = if p_spec > 0.0 {
            p_spec * self.ggx.reflection_pdf(wo, h)
        } else {
            0.0
        };
        let diffuse = if p_spec < 1.0 {
            (1.0 - p_spec) * cosine_hemisphere_pdf(wi)
        } else {
            0.0
        };
        specular + diffuse
    }

    /// True without a specular lobe (metallic 0, specular 0): f = baseColor/π
    /// exactly, and the microfacet terms need not be computed.
    #[inline]
    fn is_lambertian(&self) -> bool {
        self.metallic == 0.0 && self.specular_factor == 0.0
    }

    /// The Lambertian part k(θo)·baseColor/π of f_r for `wo` above the
    /// surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part); module doc, "Lambertian part"): `None` for a pure
    /// metal (m = 1), a black base or k = 0; all of f_r when m = 0 and s = 0.
    #[inline]
    pub fn lambertian_part(&self, wo: Vec3) -> Option<(Rgb, bool)> {
        let (m, s) = (self.metallic(), self.specular_factor());
        if m >= 1.0 || self.base_color.max_element() <= 0.0 {
            return None;
        }
        let exact = m == 0.0 && s == 0.0;
        let k = self.lambertian_factor(wo.z);
        (k > 0.0).then_some((self.base_color * (k * INV_PI), exact))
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
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        if self.is_lambertian() {
            return INV_PI * self.base_color;
        }
        let h = (wo + wi).normalize();
        self.eval_with_half(wo, wi, h, self.ggx.d(h))
    }

    /// Mixture density of [`sample`](Self::sample) per steradian of wi.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf_with_probability(wo, wi, None).1
    }

    /// `(eval, pdf)` sharing the half vector.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        self.eval_pdf_with_probability(wo, wi, None)
    }

    /// `(eval, pdf)` with the specular probability for wo if already known
    /// (it depends on wo only).
    #[inline]
    fn eval_pdf_with_probability(&self, wo: Vec3, wi: Vec3, p_spec: Option<f32>) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        // Same values as the general path (1·c/π + 0, p_spec = 0), faster.
        if self.is_lambertian() {
            return (INV_PI * self.base_color, cosine_hemisphere_pdf(wi));
        }
        let p_spec = p_spec.unwrap_or_else(|| self.specular_probability(wo.z));
        let h = (wo + wi).normalize();
        let f = self.eval_with_half(wo, wi, h, self.ggx.d(h));
        (f, self.pdf_with_half(wo, wi, h, p_spec))
    }

    /// Specular lobe (visible normals, reflected) if `u_lobe` < p_spec, else the
    /// cosine lobe, both from `u`. Returns the full f and the mixture pdf; None
    /// when wo or the sampled wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        self.sample_with_probability(wo, u_lobe, u, self.specular_probability(wo.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructor_derives_constants() {
        let b = GltfPbr::new(Rgb::splat(0.5), 0.0, 0.5, 1.5, 1.0, Rgb::ONE);
        // ((1.5 − 1)/(1.5 + 1))² = 0.04, f32 rounding.
        assert!((b.dielectric_f0() - Rgb::splat(0.04)).abs().max_element() < 1e-7);
        assert_eq!(b.alpha(), 0.25);
        // Tinted F0 is clamped to 1 (KHR_materials_specular).
        let t = GltfPbr::new(Rgb::ONE, 0.0, 0.5, 3.0, 1.0, Rgb::new(10.0, 1.0, 0.0));
        assert_eq!(t.dielectric_f0().x, 1.0);
        assert!((t.dielectric_f0().y - 0.25).abs() < 1e-7);
        assert_eq!(t.dielectric_f0().z, 0.0);
        // roughness 0 ⇒ α clamped.
        assert_eq!(
            GltfPbr::new(Rgb::ONE, 1.0, 0.0, 1.5, 1.0, Rgb::ONE).alpha(),
            1e-4
        );
    }

    #[test]
    fn lobe_probabilities() {
        let metal = GltfPbr::new(Rgb::new(0.9, 0.6, 0.3), 1.0, 0.3, 1.5, 1.0, Rgb::ONE);
        let lambert = GltfPbr::new(Rgb::new(0.9, 0.6, 0.3), 0.0, 0.3, 1.5, 0.0, Rgb::ONE);
        let plastic = GltfPbr::new(Rgb::new(0.25, 0.4, 0.7), 0.0, 0.447, 1.5, 1.0, Rgb::ONE);
        let black = GltfPbr::new(Rgb::ZERO, 0.0, 0.3, 1.5, 1.0, Rgb::ONE);
        for cos_o in [1.0, 0.5, 0.01] {
            assert_eq!(metal.specular_probability(cos_o), 1.0);
            assert_eq!(lambert.specular_probability(cos_o), 0.0);
            assert_eq!(black.specular_probability(cos_o), 1.0);
            let p = plastic.specular_probability(cos_o);
            assert!((MIN_LOBE_PROBABILITY..=1.0 - MIN_LOBE_PROBABILITY).contains(&p));
        }
        // Fresnel grows at grazing angles, and so does the specular share.
        assert!(plastic.specular_probability(0.05) > plastic.specular_probability(1.0));
    }
}
