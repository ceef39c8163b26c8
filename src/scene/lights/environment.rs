//! Distant environment lighting: a uniform radiance, or an equirectangular
//! (latitude–longitude) EXR map importance-sampled by luminance × sin θ
//! (pbrt-v4 §12.5.3, with the piecewise-constant 2D distribution of §A.5.6).
//!
//! Direction convention (world, +Y up, glTF): v = θ/π with θ = acos(y) (row 0 is
//! straight up), u = 0.5 + atan2(x, −z)/(2π), so the centre of the image is seen
//! by a camera looking down −Z (the glTF camera's default forward direction) and
//! u grows toward +X.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use crate::color::{luminance, Rgb};
use crate::image_io::Image;
use crate::math::sampling::{sample_uniform_sphere, uniform_sphere_pdf};
use crate::math::Distribution2D;

/// An equirectangular environment map.
#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    image: Image,
    distribution: Distribution2D,
    mean: Rgb,
}

/// Light arriving from infinitely far away.
#[derive(Clone, Debug)]
pub enum Environment {
    /// The same radiance from every direction.
    Uniform(Rgb),
    Map(EnvironmentMap),
}

/// Map a unit direction to equirectangular (u, v) ∈ [0,1)².
#[inline]
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.x.atan2(-d.z);
    let u = 0.5 + phi * (0.5 / PI);
    Vec2::new(u.rem_euclid(1.0), (theta / PI).clamp(0.0, 1.0))
}

/// Inverse of [`direction_to_uv`]; also returns sin θ.
#[inline]
pub fn uv_to_direction(uv: Vec2) -> (Vec3, f32) {
    let theta = uv.y * PI;
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    (Vec3::new(st * sp, ct, -st * cp), st)
}

impl EnvironmentMap {
    /// Build from a linear RGB image. Negative or non-finite texels are treated as 0.
    pub fn new(mut image: Image) -> EnvironmentMap {
        for p in image.pixels.iter_mut() {
            *p = if p.is_finite() {
                p.max(Rgb::ZERO)
            } else {
                Rgb::ZERO
            };
        }
        let (w, h) = (image.width, image.height);
        let mut weights = vec![0.0f32; w * h];
        let mut sum = Rgb::ZERO;
        let mut weight_sum = 0.0f32;
        for y in 0..h {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                let c = image.pixels[y * w + x];
                weights[y * w + x] = luminance(c) * sin_theta;
                sum += c * sin_theta;
                weight_sum += sin_theta;
            }
        }
        let distribution = Distribution2D::new(&weights, w, h);
        // Solid-angle mean radiance (sin θ weighted).
        let mean = if weight_sum > 0.0 {
            sum / weight_sum
        } else {
            Rgb::ZERO
        };
        EnvironmentMap {
            image,
            distribution,
            mean,
        }
    }

    /// Texel lookup (nearest; the importance sampling pdf is piecewise constant
    /// per texel, so nearest keeps eval and pdf consistent).
    #[inline]
    fn lookup(&self, uv: Vec2) -> Rgb {
        let x = ((uv.x * self.image.width as f32) as usize).min(self.image.width - 1);
        let y = ((uv.y * self.image.height as f32) as usize).min(self.image.height - 1);
        self.image.pixels[y * self.image.width + x]
    }
}

impl Environment {
    /// Radiance arriving along −`dir_world` (i.e. seen looking toward `dir_world`).
    #[inline]
    pub fn eval(&self, dir_world: Vec3) -> Rgb {
        match self {
            Environment::Uniform(c) => *c,
            Environment::Map(m) => m.lookup(direction_to_uv(dir_world)),
        }
    }

    /// Sample a direction toward the environment: (direction, radiance, pdf per sr).
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
        match self {
            Environment::Uniform(c) => Some((sample_uniform_sphere(u), *c, uniform_sphere_pdf())),
            Environment::Map(m) => {
                let (uv, pdf_uv) = m.distribution.sample(u);
                let (d, sin_theta) = uv_to_direction(uv);
                if pdf_uv <= 0.0 || sin_theta <= 0.0 {
                    return None;
                }
                // Jacobian of (u, v) → direction: dω = 2π² sin θ du dv.
                Some((d, m.lookup(uv), pdf_uv / (2.0 * PI * PI * sin_theta)))
            }
        }
    }

    /// Solid-angle pdf of [`Environment::sample`] for `dir_world`.
    #[inline]
    pub fn pdf(&self, dir_world: Vec3) -> f32 {
        match self {
            Environment::Uniform(_) => uniform_sphere_pdf(),
            Environment::Map(m) => {
                let uv = direction_to_uv(dir_world);
                let (_, sin_theta) = uv_to_direction(uv);
                if sin_theta <= 0.0 {
                    return 0.0;
                }
                m.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta)
            }
        }
    }

    /// One phrase for the lighting line, e.g. "uniform radiance 1".
    pub fn describe(&self) -> String {
        match self {
            Environment::Uniform(c) if c.x == c.y && c.y == c.z => {
                format!("uniform radiance {}", c.x)
            }
            Environment::Uniform(c) => format!("uniform radiance ({}, {}, {})", c.x, c.y, c.z),
            Environment::Map(m) => format!(
                "environment map {}×{} (mean radiance {:.3})",
                m.image.width,
                m.image.height,
                crate::color::luminance(m.mean)
            ),
        }
    }

    /// Mean radiance over the sphere (for power-based light selection).
    pub fn mean_radiance(&self) -> Rgb {
        match self {
            Environment::Uniform(c) => *c,
            Environment::Map(m) => m.mean,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_direction_round_trip() {
        for &(u, v) in &[(0.1f32, 0.2f32), (0.5, 0.5), (0.9, 0.7), (0.26, 0.99)] {
            let (d, _) = uv_to_direction(Vec2::new(u, v));
            let uv = direction_to_uv(d);
            assert!((uv - Vec2::new(u, v)).length() < 1e-5, "{uv} vs {u},{v}");
        }
        // Image centre is straight ahead of a camera looking down −Z.
        let (d, _) = uv_to_direction(Vec2::new(0.5, 0.5));
        assert!((d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
    }

    /// Sampling a map is unbiased: E[L/pdf] over the sphere = ∫ L dω, which for a
    /// map whose top half is 1 and bottom half 0 equals 2π.
    #[test]
    fn map_sampling_integrates_the_map() {
        let (w, h) = (32, 16);
        let pixels = (0..w * h)
            .map(|i| if i / w < h / 2 { Rgb::ONE } else { Rgb::ZERO })
            .collect();
        let env = Environment::Map(EnvironmentMap::new(Image {
            width: w,
            height: h,
            pixels,
        }));
        let n = 256;
        let mut est = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                if let Some((d, l, pdf)) = env.sample(u) {
                    assert!((env.pdf(d) - pdf).abs() < 1e-3 * pdf, "pdf mismatch");
                    est += (l.x / pdf) as f64;
                }
            }
        }
        est /= (n * n) as f64;
        // Stratified estimate of a piecewise-constant integrand: ~1e-3 accuracy.
        assert!((est - 2.0 * std::f64::consts::PI).abs() < 1e-2, "{est}");
    }
}
