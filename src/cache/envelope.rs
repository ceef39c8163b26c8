//! A Lambertian part for BRDFs without an analytic one (measured RGL and
//! MERL data, SGD fits, the GGX plastic, Ashikhmin–Shirley): the *lower
//! envelope* `c(θo) = min_{φo, wi} f_r(wo, wi)` per channel, so that
//! `f_r = c(θo) + f_rem` with `f_rem` ≥ 0 wherever the minimum holds.
//!
//! The constant part is shaded from a 2-band record's irradiance
//! (`c · E`, exact: a constant in wi sees only the irradiance), and the
//! remainder is path traced like the analytic splits' (`integrators/irradiance_cache.rs`,
//! "What is cached"). The split is unbiased for any `c`: the integrator
//! continues with the *signed* remainder `f_r − c` (no clamp), so where
//! the tabulated minimum overshoots the true one (between grid nodes, near
//! the horizon where it is not searched) the remainder is slightly negative
//! and the estimate stays exact in expectation. Only its variance depends on
//! how tight `c` is: the continuation's weight `(f_r − c) cos/pdf` is at most
//! the path tracer's `f_r cos/pdf` wherever `f_r ≥ c ≥ 0`.
//!
//! Why this helps: a measured paint is a diffuse base plus a narrow
//! coat reflection. Its HSH projection error is dominated by the narrow
//! peak (relative L2 weighs peaks by their square: the RGL terracotta paint
//! keeps 14 % at 10 bands although its base carries most of the albedo), so
//! the whole material would be path traced; with the envelope the base's
//! indirect light comes from the cache and only the peak is path traced.
//!
//! The search grid: θo on [`THETA_NODES`] uniform nodes over [0°, 85°]
//! (linear in θo between nodes, constant beyond); φo ∈ {0, 45°, 90°, 135°}
//! (anisotropic data); wi at the midpoints of a 24 × 48 grid in (θi, φi)
//! with θi ≤ [`THETA_I_MAX`]. Measured data are sparse and noisy at grazing
//! incidence, and `cos θi` makes a negative remainder there cheap.

use std::f32::consts::{FRAC_PI_2, PI};

use glam::Vec3;
use rayon::prelude::*;

use crate::brdf::AnyBrdf;
use crate::color::Rgb;

/// θo nodes of the envelope table.
pub const THETA_NODES: usize = 16;
/// Largest θo node (85°).
const THETA_O_MAX: f32 = 85.0 * PI / 180.0;
/// Largest θi searched for the minimum (80°).
pub const THETA_I_MAX: f32 = 80.0 * PI / 180.0;
const THETA_I_STEPS: usize = 24;
const PHI_I_STEPS: usize = 48;
const PHI_O: [f32; 4] = [0.0, 0.25 * PI, 0.5 * PI, 0.75 * PI];
/// The split is used when the envelope's albedo `π c(0)` is at least this
/// fraction of the BRDF's directional albedo at normal incidence (max over
/// channels): below it the records serve little of the reflected light.
/// Not tuned: every split material of the shipped scenes holds well above
/// it, so somewhat larger thresholds give the same images, and 0.02 splits
/// more materials without a gain (`docs/decisions.md`, "Materials and
/// splits").
pub const MIN_ALBEDO_FRACTION: f32 = 0.1;

/// The tabulated lower envelope c(θo) (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct LambertianEnvelope {
    values: [Rgb; THETA_NODES],
    /// π c(0) / albedo(0), the largest over channels (stats, the threshold).
    pub albedo_fraction: f32,
}

impl LambertianEnvelope {
    /// The envelope of `brdf`, or `None` when it serves less than
    /// [`MIN_ALBEDO_FRACTION`] of the albedo at normal incidence.
    pub fn compute(brdf: &AnyBrdf) -> Option<LambertianEnvelope> {
        let nodes: Vec<(Rgb, Rgb)> = (0..THETA_NODES)
            .into_par_iter()
            .map(|k| node_min_and_albedo(brdf, theta_o(k)))
            .collect();
        let mut values = [Rgb::ZERO; THETA_NODES];
        for (v, (c, _)) in values.iter_mut().zip(&nodes) {
            *v = c.max(Rgb::ZERO);
        }
        let albedo = nodes[0].1;
        let fraction = (0..3)
            .map(|i| {
                let a = albedo.to_array()[i];
                if a > 0.0 {
                    PI * values[0].to_array()[i] / a
                } else {
                    0.0
                }
            })
            .fold(0.0f32, f32::max);
        (fraction >= MIN_ALBEDO_FRACTION && values.iter().all(|v| v.is_finite())).then_some(
            LambertianEnvelope {
                values,
                albedo_fraction: fraction,
            },
        )
    }

    /// c at `wo` (local frame, wo.z = cos θo > 0).
    #[inline]
    pub fn at(&self, wo: Vec3) -> Rgb {
        let theta = wo.z.clamp(-1.0, 1.0).acos();
        let x =
            (theta / THETA_O_MAX * (THETA_NODES - 1) as f32).clamp(0.0, (THETA_NODES - 1) as f32);
        let i = (x as usize).min(THETA_NODES - 2);
        let t = x - i as f32;
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

fn theta_o(k: usize) -> f32 {
    k as f32 * THETA_O_MAX / (THETA_NODES - 1) as f32
}

/// min over the search grid of f_r(wo, wi) at θo (over all φo), and the
/// directional albedo at (θo, φo = 0) by the midpoint rule on the same grid
/// (θi up to 90° for the albedo).
fn node_min_and_albedo(brdf: &AnyBrdf, theta_o: f32) -> (Rgb, Rgb) {
    let mut min = Rgb::splat(f32::INFINITY);
    let mut albedo = Rgb::ZERO;
    let (st, ct) = theta_o.sin_cos();
    let d_phi = 2.0 * PI / PHI_I_STEPS as f32;
    for (o, &phi_o) in PHI_O.iter().enumerate() {
        let (sp, cp) = phi_o.sin_cos();
        let wo = Vec3::new(st * cp, st * sp, ct);
        // Envelope search.
        let d_theta = THETA_I_MAX / THETA_I_STEPS as f32;
        for j in 0..THETA_I_STEPS {
            let wi_theta = (j as f32 + 0.5) * d_theta;
            for l in 0..PHI_I_STEPS {
                let f = brdf.eval(wo, direction(wi_theta, (l as f32 + 0.5) * d_phi));
                min = min.min(f);
            }
        }
        if o == 0 {
            let d_theta = FRAC_PI_2 / THETA_I_STEPS as f32;
            for j in 0..THETA_I_STEPS {
                let wi_theta = (j as f32 + 0.5) * d_theta;
                let w = wi_theta.cos() * wi_theta.sin() * d_theta * d_phi;
                for l in 0..PHI_I_STEPS {
                    albedo += brdf.eval(wo, direction(wi_theta, (l as f32 + 0.5) * d_phi)) * w;
                }
            }
        }
    }
    (min, albedo)
}

fn direction(theta: f32, phi: f32) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * cp, st * sp, ct)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brdf::{GgxConductor, Lambertian, ModifiedPhong};
    use crate::math::INV_PI;

    fn dir(theta_deg: f32) -> Vec3 {
        direction(theta_deg.to_radians(), 0.0)
    }

    /// A Lambertian BRDF is its own envelope: c = ρ/π at every θo (f32
    /// rounding), and all of its albedo is served (the grid's midpoint-rule
    /// albedo is within 1 % of ρ: 24 θ steps of a cos·sin integrand).
    #[test]
    fn lambertian_is_its_own_envelope() {
        let rho = Rgb::new(0.8, 0.5, 0.2);
        let e = LambertianEnvelope::compute(&AnyBrdf::Lambertian(Lambertian::new(rho))).unwrap();
        for t in [0.0f32, 30.0, 60.0, 85.0, 89.0] {
            let c = e.at(dir(t));
            assert!((c - rho * INV_PI).abs().max_element() < 1e-6, "θo {t}: {c}");
        }
        assert!(
            (e.albedo_fraction - 1.0).abs() < 0.01,
            "{}",
            e.albedo_fraction
        );
    }

    /// kd/π + a narrow Phong lobe (e = 200): the lobe's minimum over θi ≤ 80°
    /// is cos²⁰⁰ of ≥ 40° from the mirror direction (< 1e-20), so the envelope
    /// is kd/π.
    #[test]
    fn phong_envelope_is_its_diffuse_term() {
        let kd = Rgb::new(0.3, 0.2, 0.1);
        let b = AnyBrdf::ModifiedPhong(ModifiedPhong::new(kd, Rgb::splat(0.5), 200.0));
        let e = LambertianEnvelope::compute(&b).unwrap();
        for t in [0.0f32, 20.0, 45.0, 70.0] {
            let c = e.at(dir(t));
            assert!((c - kd * INV_PI).abs().max_element() < 1e-6, "θo {t}: {c}");
        }
    }

    /// A sharp conductor (GGX α = 0.02) has almost nothing below its lobe:
    /// no envelope (the material stays path traced).
    #[test]
    fn sharp_conductor_has_no_envelope() {
        let b = AnyBrdf::Conductor(GgxConductor::new(Rgb::splat(0.9), 0.02));
        assert!(LambertianEnvelope::compute(&b).is_none());
    }
}
