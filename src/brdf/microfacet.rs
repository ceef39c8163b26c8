//! Isotropic GGX / Trowbridge–Reitz microfacet distribution, Smith masking and
//! visible-normal sampling: the shared core of [`GgxConductor`](super::GgxConductor)
//! and [`GltfPbr`](super::GltfPbr).
//!
//! # References
//! - T. S. Trowbridge, K. P. Reitz, "Average irregularity representation of a
//!   rough surface for ray reflection", JOSA 65(5), 1975.
//! - B. Walter, S. R. Marschner, H. Li, K. E. Torrance, "Microfacet Models for
//!   Refraction through Rough Surfaces", EGSR 2007 (eqs. 14, 33, 34).
//! - E. Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based
//!   BRDFs", JCGT 3(2), 2014 (Λ for GGX, §5.3; the separable form, §6).
//! - E. Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018
//!   (the visible-normal distribution D_wo, §2).
//! - J. Dupuy, A. Benyoub, "Sampling Visible GGX Normals with Spherical Caps",
//!   Computer Graphics Forum 42(8), HPG 2023 (the sampling routine).
//! - C. Schlick, "An Inexpensive BRDF Model for Physically-based Rendering",
//!   Computer Graphics Forum 13(3), 1994 (the Fresnel approximation).
//! - glTF 2.0 specification, Appendix B "BRDF Implementation" (the same D and
//!   the separable Smith G, written as the visibility term V).
//!
//! # Conventions
//! Local shading frame, z = normal; `wo`, `wi`, `h` unit vectors pointing away
//! from the surface. α is the GGX width (glTF: α = roughness²), clamped to
//! [`MIN_ALPHA`] like Mitsuba 3's `MicrofacetDistribution`.
//! Masking is Smith's *height-uncorrelated* form G = G1(wo)·G1(wi) (glTF
//! Appendix B and the Mitsuba reference plugin), not the height-correlated one.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::BrdfSample;
use crate::color::Rgb;
use crate::math::sampling::sample_cosine_hemisphere;
use crate::math::INV_PI;

/// Smallest GGX α; smaller values are clamped (as in Mitsuba 3), which keeps
/// D finite in f32 (D(n) = 1/(π α²) ≈ 3.2e7 at the clamp).
pub const MIN_ALPHA: f32 = 1e-4;

/// Isotropic GGX (Trowbridge–Reitz) normal distribution with Smith masking.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GgxDistribution {
    alpha: f32,
}

impl GgxDistribution {
    /// Distribution of width `alpha`, clamped to ≥ [`MIN_ALPHA`].
    #[inline]
    pub fn new(alpha: f32) -> GgxDistribution {
        debug_assert!(alpha.is_finite(), "GGX alpha {alpha}");
        GgxDistribution {
            alpha: alpha.max(MIN_ALPHA),
        }
    }

    /// The (clamped) width α.
    #[inline]
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// Microfacet normal density D(h) per steradian of h, normalised so that
    /// ∫ D(h) cos θh dωh = 1 (Walter et al. 2007, eq. 33):
    /// D = α² / (π ((n·h)² (α² − 1) + 1)²), written as
    /// 1 / (π α² ((h.x² + h.y²)/α² + h.z²)²) to avoid the cancellation in
    /// 1 − cos²θ at small α (Mitsuba 3's form). Zero for h below the surface.
    #[inline]
    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let q = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
        INV_PI / (a2 * q * q)
    }

    /// √(cos²θ + α² sin²θ) of a unit vector: the common factor of Λ and G1.
    #[inline]
    fn root(&self, v: Vec3) -> f32 {
        let a2 = self.alpha * self.alpha;
        (v.z * v.z + a2 * (v.x * v.x + v.y * v.y)).sqrt()
    }

    /// Smith Λ(v) = (−1 + √(1 + α² tan²θ)) / 2 (Heitz 2014, §5.3), for v.z > 0.
    #[inline]
    pub fn lambda(&self, v: Vec3) -> f32 {
        debug_assert!(v.z > 0.0);
        0.5 * (self.root(v) / v.z - 1.0)
    }

    /// Smith masking G1(v) = 1 / (1 + Λ(v)) = 2 cos θ / (cos θ + √(cos²θ + α² sin²θ))
    /// (Walter et al. 2007, eq. 34); 0 for v.z ≤ 0. The χ⁺(v·h) factor is 1 for
    /// every reflection half vector of two upper-hemisphere directions, the only
    /// use here.
    #[inline]
    pub fn g1(&self, v: Vec3) -> f32 {
        if v.z <= 0.0 {
            return 0.0;
        }
        2.0 * v.z / (v.z + self.root(v))
    }

    /// Separable Smith masking-shadowing G(wo, wi) = G1(wo)·G1(wi) (Heitz 2014, §6).
    #[inline]
    pub fn g(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.g1(wo) * self.g1(wi)
    }

    /// Visibility V = G / (4 cos θo cos θi) = 1 / ((cos θo + √·o)(cos θi + √·i))
    /// (glTF 2.0 Appendix B, "V_GGX"): finite at grazing angles where G and the
    /// cosines both vanish. Requires wo.z > 0 and wi.z > 0.
    #[inline]
    pub fn visibility(&self, wo: Vec3, wi: Vec3) -> f32 {
        debug_assert!(wo.z > 0.0 && wi.z > 0.0);
        1.0 / ((wo.z + self.root(wo)) * (wi.z + self.root(wi)))
    }

    /// Sample a microfacet normal h from the distribution of normals visible
    /// from `wo` (wo.z > 0), D_wo(h), with the spherical-cap method of Dupuy &
    /// Benyoub 2023: stretch wo to the α = 1 configuration, sample
    /// the spherical cap of directions c with c·wo_std ≥ −wo_std.z uniformly,
    /// take h_std = c + wo_std and unstretch. The result has h.z ≥ 0; it is
    /// zero only in a measure-zero degenerate case, which callers reject.
    #[inline]
    pub fn sample_visible_normal(&self, wo: Vec3, u: Vec2) -> Vec3 {
        debug_assert!(wo.z > 0.0);
        let a = self.alpha;
        // Warp to the hemisphere configuration (α = 1).
        let wo_std = Vec3::new(wo.x * a, wo.y * a, wo.z).normalize();
        // Uniform point on the spherical cap z ∈ [−wo_std.z, 1].
        let (sin_phi, cos_phi) = (2.0 * PI * u.x).sin_cos();
        let z = (1.0 - u.y) * (1.0 + wo_std.z) - wo_std.z;
        let sin_theta = (1.0 - z * z).clamp(0.0, 1.0).sqrt();
        let c = Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, z);
        // Microfacet normal of the α = 1 configuration, warped back to α.
        let h_std = c + wo_std;
        Vec3::new(h_std.x * a, h_std.y * a, h_std.z).normalize_or_zero()
    }

    /// Density of [`sample_visible_normal`](Self::sample_visible_normal) per
    /// steradian of h: D_wo(h) = G1(wo)·max(0, wo·h)·D(h) / wo.z (Heitz 2018, §2).
    #[inline]
    pub fn visible_normal_pdf(&self, wo: Vec3, h: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        self.g1(wo) * wo.dot(h).max(0.0) * self.d(h) / wo.z
    }

    /// Density per steradian of wi = reflect(wo, h) for h drawn by
    /// [`sample_visible_normal`](Self::sample_visible_normal):
    /// D_wo(h) / (4 |wo·h|) (Jacobian of reflection, Walter et al. 2007, eq. 14)
    /// = G1(wo)·D(h) / (4 wo.z) = D(h) / (2 (cos θo + √(cos²θo + α² sin²θo))),
    /// since the wo·h of D_wo cancels. `h` is the half vector of wo and wi.
    #[inline]
    pub fn reflection_pdf(&self, wo: Vec3, h: Vec3) -> f32 {
        if wo.z <= 0.0 || wo.dot(h) <= 0.0 {
            return 0.0;
        }
        self.d(h) / (2.0 * (wo.z + self.root(wo)))
    }
}

/// Mirror reflection of `wo` about the unit normal `h`: 2 (wo·h) h − wo.
#[inline]
pub fn reflect(wo: Vec3, h: Vec3) -> Vec3 {
    2.0 * wo.dot(h) * h - wo
}

/// The one-sample mixture of the analytic glossy BRDFs (Blinn–Phong, Ward,
/// Cook–Torrance, Ashikhmin–Shirley, plastic): with probability `p_lobe`
/// (`u_lobe` < `p_lobe`) the half vector `sample_half(u)` with wo reflected
/// about it, else the cosine hemisphere. `f` and `pdf` come from
/// `eval_pdf(wi)` at the returned direction, so they equal the model's
/// eval/pdf exactly and f/pdf is that of the mixture density (Veach 1997,
/// §9.2.2, one-sample model). `None` when wo is below the surface, the half
/// vector faces away from wo (or is not finite), wi falls below, or pdf = 0.
#[inline]
pub fn sample_lobe_or_cosine(
    wo: Vec3,
    u_lobe: f32,
    u: Vec2,
    p_lobe: f32,
    sample_half: impl FnOnce(Vec2) -> Vec3,
    eval_pdf: impl FnOnce(Vec3) -> (Rgb, f32),
) -> Option<BrdfSample> {
    if wo.z <= 0.0 {
        return None;
    }
    let wi = if u_lobe < p_lobe {
        let h = sample_half(u);
        if wo.dot(h) <= 0.0 || !h.is_finite() {
            return None;
        }
        reflect(wo, h)
    } else {
        sample_cosine_hemisphere(u)
    };
    if wi.z <= 0.0 {
        return None;
    }
    let (f, pdf) = eval_pdf(wi);
    (pdf > 0.0).then_some(BrdfSample { wi, f, pdf })
}

/// Schlick's Fresnel weight (1 − cos)⁵ (Schlick 1994) for cos = |v·h|,
/// clamped to [0, 1]: F = F0 + (F90 − F0)·weight.
#[inline]
pub fn schlick_weight(cos: f32) -> f32 {
    let m = (1.0 - cos.abs()).clamp(0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫₀^{π/2} g(θ) dθ by composite Gauss–Legendre (5 points) on `n` panels, in f64.
    fn integrate_theta(n: usize, g: impl Fn(f64) -> f64) -> f64 {
        const X: [f64; 5] = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683,
            0.0,
            0.538_469_310_105_683,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let step = std::f64::consts::FRAC_PI_2 / n as f64;
        let mut sum = 0.0;
        for k in 0..n {
            let mid = (k as f64 + 0.5) * step;
            for (x, w) in X.iter().zip(W) {
                sum += w * 0.5 * step * g(mid + 0.5 * step * x);
            }
        }
        sum
    }

    fn dir(theta: f64, phi: f64) -> Vec3 {
        Vec3::new(
            (theta.sin() * phi.cos()) as f32,
            (theta.sin() * phi.sin()) as f32,
            theta.cos() as f32,
        )
    }

    /// Projected-area normalisation ∫ D(h) cos θh dωh = 1 (Walter et al. 2007,
    /// eq. 4). D is isotropic, so the φ integral is 2π. The lobe is ≥ α wide and
    /// 4000 Gauss panels of 0.02° resolve it to ~1e-10; the 1e-5 tolerance is the
    /// f32 evaluation of D (a few ulps, ≈ 1e-6 relative, systematic at worst).
    #[test]
    fn d_is_normalised() {
        for alpha in [0.01, 0.05, 0.2, 0.5, 1.0] {
            let ggx = GgxDistribution::new(alpha);
            let integral = integrate_theta(4000, |t| {
                2.0 * std::f64::consts::PI * ggx.d(dir(t, 0.3)) as f64 * t.cos() * t.sin()
            });
            assert!(
                (integral - 1.0).abs() < 1e-5,
                "alpha {alpha}: ∫ D cos = {integral}"
            );
        }
    }

    /// Visible-normal normalisation ∫ G1(wo) max(0, wo·h) D(h) dωh = wo.z
    /// (Heitz 2014, §3; Heitz 2018, §2): ties G1 to D. 2-D Gauss quadrature over h; the
    /// integrand has a kink along wo·h = 0, so the panels there converge only
    /// algebraically: 400 × 800 panels give ~1e-6, the tolerance 2e-5 adds f32
    /// evaluation error.
    #[test]
    fn visible_normals_are_normalised() {
        for alpha in [0.3, 0.7, 1.0] {
            let ggx = GgxDistribution::new(alpha);
            for theta_o in [0.0f64, 0.5, 1.2, 1.45] {
                let wo = dir(theta_o, 0.0);
                let n_phi = 800;
                let dphi = 2.0 * std::f64::consts::PI / n_phi as f64;
                let mut total = 0.0;
                for j in 0..n_phi {
                    let phi = (j as f64 + 0.5) * dphi;
                    total += dphi
                        * integrate_theta(400, |t| {
                            let h = dir(t, phi);
                            ggx.visible_normal_pdf(wo, h) as f64 * t.sin()
                        });
                }
                assert!(
                    (total - 1.0).abs() < 2e-5,
                    "alpha {alpha}, θo {theta_o}: ∫ D_wo = {total}"
                );
            }
        }
    }

    /// Closed-form values: G1(n) = 1; α = 1, θ = 60° ⇒ tan²θ = 3, Λ = (−1 + 2)/2,
    /// G1 = 2/3; α = 0.5, θ = 60° ⇒ Λ = (√1.75 − 1)/2, G1 = 2/(1 + √1.75).
    /// Tolerance: f32 rounding of the inputs and the square root (≤ 1e-6).
    #[test]
    fn g1_known_values() {
        let v60 = dir(std::f64::consts::FRAC_PI_3, 0.4);
        assert_eq!(GgxDistribution::new(0.3).g1(Vec3::Z), 1.0);
        assert!((GgxDistribution::new(1.0).g1(v60) - 2.0 / 3.0).abs() < 1e-6);
        assert!((GgxDistribution::new(1.0).lambda(v60) - 0.5).abs() < 1e-6);
        let expected = 2.0 / (1.0 + 1.75f32.sqrt());
        assert!((GgxDistribution::new(0.5).g1(v60) - expected).abs() < 1e-6);
        assert_eq!(GgxDistribution::new(0.5).g1(Vec3::new(1.0, 0.0, 0.0)), 0.0);
        // G1 = 1/(1+Λ) identity, f32 rounding.
        let g = GgxDistribution::new(0.37);
        let v = dir(1.1, 2.0);
        assert!((g.g1(v) - 1.0 / (1.0 + g.lambda(v))).abs() < 1e-6);
    }

    /// V = G / (4 cos θo cos θi) and the reflected pdf = D_wo(h) / (4 wo·h),
    /// against the literal formulas (relative f32 rounding, 1e-5).
    #[test]
    fn visibility_and_reflection_pdf_identities() {
        let g = GgxDistribution::new(0.23);
        let wo = dir(0.9, 0.2);
        let wi = dir(0.4, 2.5);
        let h = (wo + wi).normalize();
        let v = g.g(wo, wi) / (4.0 * wo.z * wi.z);
        assert!((g.visibility(wo, wi) - v).abs() < 1e-5 * v);
        let p = g.visible_normal_pdf(wo, h) / (4.0 * wo.dot(h));
        assert!((g.reflection_pdf(wo, h) - p).abs() < 1e-5 * p);
    }

    /// Sampled normals face wo (wo·h ≥ 0, h.z ≥ 0) and are unit (f32 normalise: 1e-5).
    #[test]
    fn visible_normals_face_wo() {
        for alpha in [1e-4, 0.05, 0.5, 1.0] {
            let g = GgxDistribution::new(alpha);
            for theta_o in [0.0, 0.7, 1.5] {
                let wo = dir(theta_o, 1.0);
                for i in 0..32 {
                    for j in 0..32 {
                        let u = Vec2::new((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
                        let h = g.sample_visible_normal(wo, u);
                        assert!((h.length() - 1.0).abs() < 1e-5);
                        assert!(h.z >= 0.0 && wo.dot(h) >= -1e-6, "{h} for {wo}");
                    }
                }
            }
        }
    }

    #[test]
    fn alpha_is_clamped_and_schlick_endpoints() {
        assert_eq!(GgxDistribution::new(0.0).alpha(), MIN_ALPHA);
        assert!(GgxDistribution::new(0.0).d(Vec3::Z).is_finite());
        assert_eq!(schlick_weight(1.0), 0.0);
        assert_eq!(schlick_weight(0.0), 1.0);
        assert_eq!(schlick_weight(-1.0), 0.0);
    }
}
