//! Distant environment lighting: a uniform radiance, an equirectangular
//! (latitude–longitude) EXR map importance-sampled by luminance × sin θ
//! (pbrt-v4 §12.5.3, with the piecewise-constant 2D distribution of §A.5.6),
//! or the Hosek–Wilkie sun and sky ([`super::sunsky`]).
//!
//! The sun is part of the environment: next-event estimation samples it
//! (a one-sample mixture of the sun's cone and the sky), and rays that find
//! it by BRDF sampling are MIS-weighted against that, so the caches, whose
//! gathers leave every environment hit to the shading point's light sample
//! (`transport::PathState::beta_emission`), treat the sun as direct light.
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
use crate::scene::lights::sunsky::{SunSky, SunSkyParams};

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
    /// The Hosek–Wilkie sky with its sun.
    SunSky(SunSky),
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
            Environment::SunSky(s) => s.eval(dir_world),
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
            Environment::SunSky(s) => s.sample(u),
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
            Environment::SunSky(s) => s.pdf(dir_world),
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
            Environment::SunSky(s) => {
                let p = s.params();
                let elevation = p.sun_direction.y.clamp(-1.0, 1.0).asin().to_degrees();
                format!(
                    "sun and sky (Hosek–Wilkie; sun elevation {elevation:.1}°, turbidity {})",
                    p.turbidity
                )
            }
        }
    }

    /// Mean radiance over the sphere (for power-based light selection).
    pub fn mean_radiance(&self) -> Rgb {
        match self {
            Environment::Uniform(c) => *c,
            Environment::Map(m) => m.mean,
            Environment::SunSky(s) => s.mean_radiance(),
        }
    }
}

/// A sun and sky as a user writes it: `--env sunsky:KEY=VALUE,…` or a scene
/// `.toml` light `type = "sunsky"` with the same keys. The sun is given by
/// `direction` (world, toward the sun) or by `elevation` (degrees above the
/// horizon, default 45) and `azimuth` (degrees from −Z toward +X, default 0);
/// the other keys default as [`SunSkyParams`] (Mitsuba 3's `sunsky`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSkySpec {
    pub direction: Option<[f32; 3]>,
    pub elevation: Option<f32>,
    pub azimuth: Option<f32>,
    pub turbidity: Option<f32>,
    pub albedo: Option<crate::brdf::library::Colour>,
    pub sun_scale: Option<f32>,
    pub sky_scale: Option<f32>,
    /// Full apparent angle of the sun, degrees.
    pub aperture: Option<f32>,
}

impl SunSkySpec {
    /// Parse `KEY=VALUE,…` (vectors and colours as `x:y:z`, or one number).
    pub fn parse(spec: &str) -> Result<SunSkySpec, String> {
        let mut out = SunSkySpec::default();
        for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| format!("`{item}`: expected KEY=VALUE"))?;
            let (key, value) = (key.trim(), value.trim());
            let numbers = || -> Result<Vec<f32>, String> {
                value
                    .split(':')
                    .map(|v| v.trim().parse::<f32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("`{key}={value}`: not a number"))
            };
            let number = || -> Result<f32, String> {
                match numbers()?[..] {
                    [v] => Ok(v),
                    _ => Err(format!("`{key}={value}`: expected one number")),
                }
            };
            match key {
                "direction" => match numbers()?[..] {
                    [x, y, z] => out.direction = Some([x, y, z]),
                    _ => return Err(format!("`{key}={value}`: expected x:y:z")),
                },
                "elevation" => out.elevation = Some(number()?),
                "azimuth" => out.azimuth = Some(number()?),
                "turbidity" => out.turbidity = Some(number()?),
                "albedo" => {
                    let rgb = match numbers()?[..] {
                        [v] => Rgb::splat(v),
                        [r, g, b] => Rgb::new(r, g, b),
                        _ => return Err(format!("`{key}={value}`: expected V or R:G:B")),
                    };
                    out.albedo = Some(crate::brdf::library::Colour(rgb));
                }
                "sun_scale" => out.sun_scale = Some(number()?),
                "sky_scale" => out.sky_scale = Some(number()?),
                "aperture" => out.aperture = Some(number()?),
                _ => {
                    return Err(format!(
                        "unknown key `{key}` (direction, elevation, azimuth, turbidity, \
                         albedo, sun_scale, sky_scale, aperture)"
                    ))
                }
            }
        }
        Ok(out)
    }

    /// The emitter (every range checked by [`SunSky::new`]).
    pub fn build(&self) -> Result<SunSky, String> {
        let d = SunSkyParams::default();
        let sun_direction = match (self.direction, self.elevation, self.azimuth) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err("give the sun's direction or its elevation/azimuth, not both".into())
            }
            (Some(v), None, None) => Vec3::from_array(v),
            (None, e, a) => {
                let (e, a) = (e.unwrap_or(45.0), a.unwrap_or(0.0));
                if !e.is_finite() || !(-90.0..=90.0).contains(&e) || !a.is_finite() {
                    return Err(format!(
                        "elevation {e}° / azimuth {a}°: elevation must be in [−90, 90], both finite"
                    ));
                }
                SunSkyParams::from_elevation_azimuth(e, a)
            }
        };
        SunSky::new(&SunSkyParams {
            sun_direction,
            turbidity: self.turbidity.unwrap_or(d.turbidity),
            albedo: self.albedo.map_or(d.albedo, |c| c.0),
            sun_scale: self.sun_scale.unwrap_or(d.sun_scale),
            sky_scale: self.sky_scale.unwrap_or(d.sky_scale),
            sun_aperture_degrees: self.aperture.unwrap_or(d.sun_aperture_degrees),
        })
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
