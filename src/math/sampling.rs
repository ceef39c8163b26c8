//! Sampling warps from [0,1)² to directions and points (pbrt-v4 §A.5, Mitsuba 3 `warp`).
//!
//! Each warp has a pdf (per steradian for directions, per unit area for points).

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use super::{INV_2PI, INV_4PI, INV_PI};

/// Concentric map of the square to the unit disk (Shirley & Chiu 1997).
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Cosine-weighted hemisphere around +z (Malley's method); pdf = cos θ / π.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Pdf of [`sample_cosine_hemisphere`] per steradian.
#[inline]
pub fn cosine_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 {
        w.z * INV_PI
    } else {
        0.0
    }
}

/// Uniform hemisphere around +z; pdf = 1 / (2π).
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`sample_uniform_hemisphere`].
#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    INV_2PI
}

/// Uniform sphere; pdf = 1 / (4π).
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`sample_uniform_sphere`].
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

/// Uniform barycentrics (b0, b1) on a triangle; b2 = 1 − b0 − b1. Area pdf = 1/area.
/// Low-distortion square-to-triangle map of Heitz, "A Low-Distortion Map Between
/// Triangle and Square", 2019.
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> (f32, f32) {
    let (b0, b1);
    if u.x < u.y {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    (b0, b1)
}

/// Cone of directions around +z with cos θ ≥ `cos_max`, uniform in solid angle.
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Pdf of [`sample_uniform_cone`].
#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Monte-Carlo integral of pdf-weighted 1 over the domain must be 1; with
    /// 64×64 stratified samples the estimate of ∫ cos θ dω = π is accurate to ~1e-3.
    #[test]
    fn cosine_hemisphere_estimates_pi() {
        let n = 64;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let w = sample_cosine_hemisphere(u);
                assert!((w.length() - 1.0).abs() < 1e-5);
                sum += (w.z / cosine_hemisphere_pdf(w)) as f64;
            }
        }
        let est = sum / (n * n) as f64;
        assert!((est - std::f64::consts::PI).abs() < 1e-3, "{est}");
    }

    #[test]
    fn triangle_barycentrics_in_range() {
        for i in 0..32 {
            for j in 0..32 {
                let (b0, b1) = sample_uniform_triangle(Vec2::new(i as f32 / 32.0, j as f32 / 32.0));
                assert!(b0 >= 0.0 && b1 >= 0.0 && b0 + b1 <= 1.0 + 1e-6);
            }
        }
    }
}
