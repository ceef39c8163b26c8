//! Lafortune's generalised cosine lobes (Lafortune, Foo, Torrance & Greenberg 1997).
//!
//! ```text
//! f_r(wo, wi) = kd/π + Σ_k ρ_k · max(0, Cx,k wo.x wi.x + Cy,k wo.y wi.y + Cz,k wo.z wi.z)^{n_k}
//! ```
//!
//! (the paper's eq. 5 with a diagonal matrix C, in the local frame x = tangent,
//! y = bitangent, z = normal). Each lobe is a cosine power about the
//! generalised reflection direction r_k = (Cx wo.x, Cy wo.y, Cz wo.z):
//! Cx = Cy = −1, Cz = 1 is the mirror direction (modified Phong), Cx = Cy = 1
//! retro-reflection, Cx = Cy = 0 an off-specular lobe about the normal, and
//! Cx ≠ Cy an anisotropic lobe. The lobe value C·(wo ∘ wi) is symmetric in
//! (wo, wi): the model is **reciprocal**.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `kd` | `Rgb` | (0.5, 0.5, 0.5) | diffuse albedo, each channel in [0, 1] |
//! | `lobes` | up to [`MAX_LOBES`] × [`LafortuneLobe`] | one lobe Cx = Cy = −1, Cz = 1, n = 30, ρ = 0.2·32/(2π) | the cosine lobes |
//! | lobe `c` | `Vec3` | — | (Cx, Cy, Cz), each in [−1, 1] |
//! | lobe `exponent` | `f32` | — | n, in [0, [`MAX_EXPONENT`]] |
//! | lobe `rho` | `Rgb` | — | lobe scale ρ (not an albedo), each channel ≥ 0 |
//!
//! Constructor: [`Lafortune::new`]`(kd, &[LafortuneLobe]) -> Result<Lafortune, String>`
//! with [`LafortuneLobe::new`]`(c, exponent, rho) -> Result<LafortuneLobe, String>`.
//!
//! **Energy (the accepted range).** With |Cx|, |Cy|, |Cz| ≤ 1 the lobe axis
//! has |r| ≤ 1, and ∫ max(0, r̂·wi)^n cos θi dωi ≤ 2π/(n + 2) (the cosine and
//! the lobe are both decreasing functions of the angle to their axes, so the
//! integral is largest when the axes coincide — Baernstein & Taylor 1976 — and
//! then equals 2π/(n + 2)). Hence the albedo is at most
//! kd + Σ ρ_k |r_k|^{n_k} 2π/(n_k + 2) ≤ kd + Σ ρ_k 2π/(n_k + 2), and the
//! constructor **rejects** parameters where this bound exceeds 1 in any
//! channel. (Published fits with |C| > 1 are outside this range.)
//!
//! **Sampling.** A mixture: the cosine hemisphere with weight lum(kd), and per
//! lobe the density (n + 1)/(2π)·max(0, r̂_k·wi)^{n_k} about r̂_k = r_k/|r_k|
//! with weight lum(ρ_k)·|r_k|^{n_k}·2π/(n_k + 2) (the albedo bound above);
//! the weights depend on wo only, and `pdf` is the full mixture. Lobe
//! directions below the horizon give `None`.
//!
//! Reference: E. P. F. Lafortune, S.-C. Foo, K. E. Torrance, D. P. Greenberg,
//! "Non-Linear Approximation of Reflectance Functions", SIGGRAPH 1997;
//! A. Baernstein, B. A. Taylor, "Spherical rearrangements, subharmonic
//! functions, and *-functions in n-space", Duke Math. J. 43, 1976.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::phong::{positive_power, sample_power_cosine, MAX_EXPONENT};
use super::{check_range, check_unit_rgb, BrdfSample};
use crate::color::{luminance, Rgb};
use crate::math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::math::{Frame, INV_2PI, INV_PI};

/// Largest number of lobes.
pub const MAX_LOBES: usize = 3;

/// One generalised cosine lobe ρ·max(0, C·(wo ∘ wi))^n.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LafortuneLobe {
    c: Vec3,
    exponent: f32,
    rho: Rgb,
}

impl LafortuneLobe {
    /// Lobe with coefficients `c` = (Cx, Cy, Cz) ∈ [−1, 1]³, exponent
    /// `exponent` ∈ [0, [`MAX_EXPONENT`]] and scale `rho` ≥ 0.
    pub fn new(c: Vec3, exponent: f32, rho: Rgb) -> Result<LafortuneLobe, String> {
        for (name, v) in [("Cx", c.x), ("Cy", c.y), ("Cz", c.z)] {
            check_range(name, v, -1.0, 1.0)?;
        }
        check_range("exponent", exponent, 0.0, MAX_EXPONENT)?;
        if !(rho.is_finite() && rho.min_element() >= 0.0) {
            return Err(format!("lobe rho {rho} must be finite and ≥ 0"));
        }
        Ok(LafortuneLobe { c, exponent, rho })
    }

    /// The lobe that equals modified Phong's ks·(e + 2)/(2π)·cos^e (Cx = Cy = −1, Cz = 1).
    pub fn phong(ks: Rgb, exponent: f32) -> Result<LafortuneLobe, String> {
        LafortuneLobe::new(
            Vec3::new(-1.0, -1.0, 1.0),
            exponent,
            ks * ((exponent + 2.0) * INV_2PI),
        )
    }

    /// (Cx, Cy, Cz).
    #[inline]
    pub fn c(&self) -> Vec3 {
        self.c
    }

    /// Exponent n.
    #[inline]
    pub fn exponent(&self) -> f32 {
        self.exponent
    }

    /// Scale ρ.
    #[inline]
    pub fn rho(&self) -> Rgb {
        self.rho
    }

    /// Upper bound ρ·2π/(n + 2) of the lobe's albedo for |r| ≤ 1 (module doc).
    #[inline]
    fn albedo_bound(&self) -> Rgb {
        self.rho * (2.0 * PI / (self.exponent + 2.0))
    }
}

/// Lafortune BRDF; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lafortune {
    kd: Rgb,
    lobes: [LafortuneLobe; MAX_LOBES],
    count: usize,
}

impl Default for Lafortune {
    /// kd = 0.5 and one Phong lobe with ks = 0.2, n = 30 (the module table).
    fn default() -> Lafortune {
        let lobe = LafortuneLobe {
            c: Vec3::new(-1.0, -1.0, 1.0),
            exponent: 30.0,
            rho: Rgb::splat(0.2 * 32.0 * INV_2PI),
        };
        Lafortune {
            kd: Rgb::splat(0.5),
            lobes: [lobe; MAX_LOBES],
            count: 1,
        }
    }
}

impl Lafortune {
    /// Diffuse `kd` plus up to [`MAX_LOBES`] lobes; rejects more lobes, kd
    /// outside [0, 1] and parameters whose albedo bound exceeds 1 (module doc).
    pub fn new(kd: Rgb, lobes: &[LafortuneLobe]) -> Result<Lafortune, String> {
        check_unit_rgb("kd", kd)?;
        if lobes.len() > MAX_LOBES {
            return Err(format!(
                "{} lobes given, at most {MAX_LOBES} supported",
                lobes.len()
            ));
        }
        let bound = lobes.iter().fold(kd, |b, l| b + l.albedo_bound());
        if bound.max_element() > 1.0 {
            return Err(format!(
                "kd + Σ rho·2π/(n + 2) = {bound} exceeds 1: the model could reflect more than it receives"
            ));
        }
        let zero = LafortuneLobe {
            c: Vec3::ZERO,
            exponent: 0.0,
            rho: Rgb::ZERO,
        };
        let mut array = [zero; MAX_LOBES];
        array[..lobes.len()].copy_from_slice(lobes);
        Ok(Lafortune {
            kd,
            lobes: array,
            count: lobes.len(),
        })
    }

    /// Diffuse albedo kd.
    #[inline]
    pub fn kd(&self) -> Rgb {
        self.kd
    }

    /// The lobes.
    #[inline]
    pub fn lobes(&self) -> &[LafortuneLobe] {
        &self.lobes[..self.count]
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](super::AnyBrdf::is_isotropic)): a lobe's
    /// Cx wo.x wi.x + Cy wo.y wi.y + Cz wo.z wi.z is invariant under rotations
    /// about the normal when Cx = Cy (then the tangential terms are Cx times
    /// a dot product); lobes with ρ = 0 contribute nothing.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        self.lobes()
            .iter()
            .all(|l| l.c.x == l.c.y || l.rho == Rgb::ZERO)
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](super::AnyBrdf::is_mirror_symmetric)): wo.y wi.y is
    /// unchanged by it, for any C: symmetric.
    #[inline]
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// Per lobe: unit axis r̂ (or zero), |r|^n and the sampling weight; and the
    /// diffuse weight. Depends on wo only.
    #[inline]
    fn mixture(&self, wo: Vec3) -> ([(Vec3, f32); MAX_LOBES], [f32; MAX_LOBES], f32) {
        let mut axes = [(Vec3::ZERO, 0.0); MAX_LOBES];
        let mut weights = [0.0; MAX_LOBES];
        let mut total = luminance(self.kd);
        for (k, lobe) in self.lobes().iter().enumerate() {
            let r = lobe.c * wo;
            let length = r.length();
            if length <= 1e-6 {
                continue;
            }
            let scale = length.powf(lobe.exponent);
            axes[k] = (r / length, scale);
            weights[k] = luminance(lobe.albedo_bound()) * scale;
            total += weights[k];
        }
        let diffuse = if total > 0.0 {
            for w in &mut weights {
                *w /= total;
            }
            luminance(self.kd) / total
        } else {
            1.0
        };
        (axes, weights, diffuse)
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](super::AnyBrdf::lambertian_part)):
    /// kd/π (f = kd/π + the cosine lobes), all of f_r when every lobe has
    /// ρ = 0; `None` when kd = 0.
    #[inline]
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        (self.kd().max_element() > 0.0).then_some((
            self.kd() * INV_PI,
            self.lobes().iter().all(|l| l.rho() == Rgb::ZERO),
        ))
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

    /// `(eval, pdf)` sharing each lobe's cosine power.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (axes, weights, diffuse) = self.mixture(wo);
        let mut f = self.kd * INV_PI;
        let mut pdf = diffuse * cosine_hemisphere_pdf(wi);
        for (k, lobe) in self.lobes().iter().enumerate() {
            let (axis, scale) = axes[k];
            if scale <= 0.0 {
                // |r| ≈ 0: the lobe vanishes (and has no axis to sample).
                continue;
            }
            // The value from the symmetric form C·(wo ∘ wi), keeping reciprocity exact.
            let n = lobe.exponent;
            f += lobe.rho * positive_power(lobe.c.dot(wo * wi), n);
            if weights[k] > 0.0 {
                pdf += weights[k] * (n + 1.0) * INV_2PI * positive_power(axis.dot(wi), n);
            }
        }
        (f, pdf)
    }

    /// Picks the cosine lobe or one cosine-power lobe by `u_lobe` (weights of
    /// the module doc) and warps `u` within it. None when wo or wi is below the surface.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let (axes, weights, diffuse) = self.mixture(wo);
        let mut lobe = None;
        let mut cdf = 0.0;
        for (k, &w) in weights.iter().enumerate().take(self.count) {
            cdf += w;
            if w > 0.0 && u_lobe < cdf {
                lobe = Some(k);
                break;
            }
        }
        if lobe.is_none() && diffuse <= 0.0 {
            // No cosine lobe: rounding left u_lobe past the last cdf value.
            lobe = (0..self.count).rev().find(|&k| weights[k] > 0.0);
        }
        let wi = match lobe {
            Some(k) => Frame::from_normal(axes[k].0)
                .from_local(sample_power_cosine(u, self.lobes[k].exponent))
                .normalize(),
            None => sample_cosine_hemisphere(u),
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

    #[test]
    fn validation_names_the_problem() {
        let ok = LafortuneLobe::new(Vec3::new(-1.0, -1.0, 1.0), 10.0, Rgb::splat(0.5)).unwrap();
        assert!(
            LafortuneLobe::new(Vec3::new(-1.1, -1.0, 1.0), 10.0, Rgb::ONE)
                .unwrap_err()
                .contains("Cx")
        );
        assert!(LafortuneLobe::new(Vec3::ONE, f32::NAN, Rgb::ONE)
            .unwrap_err()
            .contains("exponent"));
        assert!(LafortuneLobe::new(Vec3::ONE, 1.0, -Rgb::ONE)
            .unwrap_err()
            .contains("rho"));
        assert!(Lafortune::new(Rgb::ZERO, &[ok; 4])
            .unwrap_err()
            .contains("lobes"));
        // 0.5 + 0.5·2π/12 = 0.76 ≤ 1 passes; kd = 0.9 gives 1.16 and is rejected.
        assert!(Lafortune::new(Rgb::splat(0.5), &[ok]).is_ok());
        assert!(Lafortune::new(Rgb::splat(0.9), &[ok])
            .unwrap_err()
            .contains("exceeds 1"));
    }
}
