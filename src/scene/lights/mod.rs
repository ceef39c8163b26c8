//! Lights: emissive triangles, KHR_lights_punctual point/spot/directional
//! lights and the environment, chosen for next-event estimation in proportion to
//! their power (pbrt-v4 §12.6 `PowerLightSampler`).
//!
//! Conventions: a [`LightSample`] carries the unit direction from the shading
//! point toward the light (`wi_world`), the radiance arriving along it (for
//! delta lights: intensity / distance² or irradiance), the solid-angle pdf
//! *including* the light-selection probability, and the shadow ray to trace.
//! Emissive triangles emit from their front (counter-clockwise) face only,
//! unless their material is double-sided.

pub mod environment;
pub mod sunsky;

use glam::{Vec2, Vec3};

use crate::color::{luminance, Rgb};
use crate::geometry::{spawn_ray, spawn_ray_to, Ray};
use crate::math::sampling::sample_uniform_triangle;
use crate::math::Distribution1D;
use crate::scene::description::{Material, PunctualLight};
use crate::scene::texture::Texture;

pub use environment::Environment;

/// An emissive triangle.
#[derive(Clone, Copy, Debug)]
pub struct TriangleLight {
    pub triangle: u32,
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit normal of the CCW face.
    pub n: Vec3,
    pub area: f32,
    /// Texture coordinates of the three vertices (for emissive textures).
    pub uvs: [Vec2; 3],
    pub material: u32,
    pub two_sided: bool,
}

/// One light of the scene.
#[derive(Clone, Copy, Debug)]
pub enum Light {
    Triangle(TriangleLight),
    Punctual(PunctualLight),
    /// The scene's environment (at most one).
    Environment,
}

/// A sampled light direction for next-event estimation.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub wi_world: Vec3,
    pub radiance: Rgb,
    /// Solid-angle pdf including the selection probability; for delta lights the
    /// selection probability alone.
    pub pdf: f32,
    pub is_delta: bool,
    pub shadow_ray: Ray,
}

/// An emissive triangle in world space, as the scene hands it to [`LightSet::new`].
#[derive(Clone, Copy, Debug)]
pub struct EmitterTriangle {
    /// Triangle id (`accel.rs` module doc); ascending across the list.
    pub triangle: u32,
    /// Counter-clockwise = front.
    pub vertices: [Vec3; 3],
    pub uvs: [Vec2; 3],
    pub material: u32,
}

/// All lights with the power-proportional selection distribution.
pub struct LightSet {
    pub lights: Vec<Light>,
    selection: Distribution1D,
    /// (triangle id, index into `lights`) of the emissive triangles, by id.
    triangle_light: Vec<(u32, u32)>,
    /// Power of each light (the selection weights), indexed like `lights`.
    power: Vec<f32>,
    pub environment: Option<Environment>,
}

/// Total power of the lights by kind (the selection weights' units: W for a
/// unit of radiance, pbrt-v4 `Light::Phi`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightPower {
    pub triangles: f32,
    pub punctual: f32,
    pub environment: f32,
}

impl LightPower {
    pub fn total(&self) -> f32 {
        self.triangles + self.punctual + self.environment
    }
}

/// Power of a distant environment of mean radiance `mean` around a scene of
/// bounding radius `scene_radius`: pbrt-v4 `ImageInfiniteLight::Phi`,
/// 4π · π r² · L̄ (the flux through a disc of radius r from every direction).
fn environment_power(mean: Rgb, scene_radius: f32) -> f32 {
    4.0 * std::f32::consts::PI
        * std::f32::consts::PI
        * scene_radius
        * scene_radius
        * luminance(mean)
}

/// Emitted radiance of a material at `uv` (emissive factor × strength × texture).
#[inline]
pub fn emission_at(material: &Material, textures: &[Texture], uv: Vec2) -> Rgb {
    match &material.emissive_texture {
        Some(t) => material.emissive * t.sample(textures, uv).truncate(),
        None => material.emissive,
    }
}

impl LightSet {
    /// Collect the emissive triangles, the punctual lights and the environment.
    pub fn new(
        emitters: Vec<EmitterTriangle>,
        materials: &[Material],
        textures: &[Texture],
        punctual: &[PunctualLight],
        environment: Option<Environment>,
        scene_radius: f32,
    ) -> LightSet {
        let mut lights = Vec::new();
        let mut power = Vec::new();
        let mut triangle_light = Vec::new();
        for e in emitters {
            let material = &materials[e.material as usize];
            let mut radiance = material.emissive;
            if let Some(t) = &material.emissive_texture {
                radiance *= textures[t.texture as usize].mean().truncate();
            }
            if luminance(radiance) <= 0.0 {
                continue;
            }
            let v0 = e.vertices[0];
            let e1 = e.vertices[1] - v0;
            let e2 = e.vertices[2] - v0;
            let c = e1.cross(e2);
            let area = 0.5 * c.length();
            if area.is_nan() || area <= 0.0 {
                continue;
            }
            let two_sided = material.double_sided;
            triangle_light.push((e.triangle, lights.len() as u32));
            lights.push(Light::Triangle(TriangleLight {
                triangle: e.triangle,
                v0,
                e1,
                e2,
                n: c.normalize(),
                area,
                uvs: e.uvs,
                material: e.material,
                two_sided,
            }));
            // Φ = π A L per emitting side (Lambertian emitter).
            power.push(
                std::f32::consts::PI
                    * area
                    * luminance(radiance)
                    * if two_sided { 2.0 } else { 1.0 },
            );
        }
        for p in punctual {
            lights.push(Light::Punctual(*p));
            power.push(match *p {
                PunctualLight::Point { intensity, .. } => {
                    4.0 * std::f32::consts::PI * luminance(intensity)
                }
                PunctualLight::Spot {
                    intensity,
                    cos_inner,
                    cos_outer,
                    ..
                } => {
                    2.0 * std::f32::consts::PI
                        * luminance(intensity)
                        * (1.0 - 0.5 * (cos_inner + cos_outer))
                }
                PunctualLight::Directional { irradiance, .. } => {
                    std::f32::consts::PI * scene_radius * scene_radius * luminance(irradiance)
                }
            });
        }
        let mut set = LightSet {
            selection: Distribution1D::new(&power),
            lights,
            triangle_light,
            power,
            environment: None,
        };
        if let Some(env) = environment {
            set.add_environment(env, scene_radius);
        }
        set
    }

    /// Add the environment (the scene's only one). A black environment is no
    /// light: it is dropped, so escaping rays cost nothing (`--env none`).
    pub fn add_environment(&mut self, environment: Environment, scene_radius: f32) {
        debug_assert!(self.environment.is_none(), "one environment per scene");
        let mean = environment.mean_radiance();
        if mean.max_element() <= 0.0 {
            return;
        }
        self.lights.push(Light::Environment);
        self.power.push(environment_power(mean, scene_radius));
        self.selection = Distribution1D::new(&self.power);
        self.environment = Some(environment);
    }

    /// Numbers of emissive triangles and of punctual lights.
    pub fn counts(&self) -> (usize, usize) {
        let punctual = self
            .lights
            .iter()
            .filter(|l| matches!(l, Light::Punctual(_)))
            .count();
        (self.triangle_light.len(), punctual)
    }

    /// Power of the lights by kind.
    pub fn power(&self) -> LightPower {
        let mut p = LightPower::default();
        for (light, &w) in self.lights.iter().zip(&self.power) {
            match light {
                Light::Triangle(_) => p.triangles += w,
                Light::Punctual(_) => p.punctual += w,
                Light::Environment => p.environment += w,
            }
        }
        p
    }

    /// True when the scene has no light at all.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// Light index of scene triangle `triangle`, if it is emissive.
    #[inline]
    pub fn triangle_light(&self, triangle: u32) -> Option<u32> {
        self.triangle_light
            .binary_search_by_key(&triangle, |&(t, _)| t)
            .ok()
            .map(|k| self.triangle_light[k].1)
    }

    /// Sample a light and a point or direction on it, seen from surface point `p`
    /// with geometric normal `ng`.
    #[inline]
    pub fn sample(
        &self,
        p: Vec3,
        ng: Vec3,
        materials: &[Material],
        textures: &[Texture],
        u_select: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        if self.lights.is_empty() {
            return None;
        }
        let (index, pmf, _) = self.selection.sample_discrete(u_select);
        if pmf <= 0.0 {
            return None;
        }
        match &self.lights[index] {
            Light::Triangle(tl) => {
                let (b1, b2) = sample_uniform_triangle(u);
                let q = tl.v0 + tl.e1 * b1 + tl.e2 * b2;
                let d = q - p;
                let dist2 = d.length_squared();
                if dist2.is_nan() || dist2 <= 0.0 {
                    return None;
                }
                let wi = d / dist2.sqrt();
                let cos_light = -wi.dot(tl.n);
                if !(cos_light > 0.0 || (tl.two_sided && cos_light < 0.0)) {
                    return None;
                }
                let uv = tl.uvs[0] * (1.0 - b1 - b2) + tl.uvs[1] * b1 + tl.uvs[2] * b2;
                let radiance = emission_at(&materials[tl.material as usize], textures, uv);
                let pdf = pmf * dist2 / (cos_light.abs() * tl.area);
                Some(LightSample {
                    wi_world: wi,
                    radiance,
                    pdf,
                    is_delta: false,
                    shadow_ray: spawn_ray_to(p, ng, q, Some(tl.n)),
                })
            }
            Light::Punctual(PunctualLight::Point {
                position,
                intensity,
                range,
            }) => {
                let d = *position - p;
                let dist2 = d.length_squared();
                let window = range_window(dist2, *range);
                if window <= 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi_world: d / dist2.sqrt(),
                    // (I / d² as before when unbounded: the same bits.)
                    radiance: if window == 1.0 {
                        *intensity / dist2
                    } else {
                        *intensity * (window / dist2)
                    },
                    pdf: pmf,
                    is_delta: true,
                    shadow_ray: spawn_ray_to(p, ng, *position, None),
                })
            }
            Light::Punctual(PunctualLight::Spot {
                position,
                direction,
                intensity,
                cos_inner,
                cos_outer,
                range,
            }) => {
                let d = *position - p;
                let dist2 = d.length_squared();
                let wi = d / dist2.sqrt();
                let falloff = spot_falloff(-wi.dot(*direction), *cos_inner, *cos_outer)
                    * range_window(dist2, *range);
                if falloff <= 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi_world: wi,
                    radiance: *intensity * (falloff / dist2),
                    pdf: pmf,
                    is_delta: true,
                    shadow_ray: spawn_ray_to(p, ng, *position, None),
                })
            }
            Light::Punctual(PunctualLight::Directional {
                direction,
                irradiance,
            }) => {
                let wi = -*direction;
                Some(LightSample {
                    wi_world: wi,
                    radiance: *irradiance,
                    pdf: pmf,
                    is_delta: true,
                    shadow_ray: spawn_ray(p, ng, wi),
                })
            }
            Light::Environment => {
                let env = self.environment.as_ref()?;
                let (wi, radiance, pdf_dir) = env.sample(u)?;
                Some(LightSample {
                    wi_world: wi,
                    radiance,
                    pdf: pmf * pdf_dir,
                    is_delta: false,
                    shadow_ray: spawn_ray(p, ng, wi),
                })
            }
        }
    }

    /// Solid-angle pdf with which [`LightSet::sample`] would have produced the
    /// direction from `p` to point `q` on emissive light `light` (a triangle), for MIS.
    #[inline]
    pub fn pdf_triangle(&self, light: u32, p: Vec3, q: Vec3) -> f32 {
        match &self.lights[light as usize] {
            Light::Triangle(tl) => {
                let d = q - p;
                let dist2 = d.length_squared();
                let cos_light = (d.dot(tl.n) / dist2.sqrt()).abs();
                if cos_light <= 0.0 {
                    return 0.0;
                }
                self.selection.pmf(light as usize) * dist2 / (cos_light * tl.area)
            }
            _ => 0.0,
        }
    }

    /// Solid-angle pdf of sampling the environment in direction `dir_world`, for MIS.
    #[inline]
    pub fn pdf_environment(&self, dir_world: Vec3) -> f32 {
        match &self.environment {
            Some(env) => self.selection.pmf(self.lights.len() - 1) * env.pdf(dir_world),
            None => 0.0,
        }
    }
}

/// KHR_lights_punctual range window at squared distance `dist2`: the
/// extension's recommended max(min(1 − (d/range)⁴, 1), 0), multiplying the
/// inverse square; exactly 1 for an unbounded light.
#[inline]
pub fn range_window(dist2: f32, range: f32) -> f32 {
    if range == f32::INFINITY {
        return 1.0;
    }
    let x2 = dist2 / (range * range);
    (1.0 - x2 * x2).clamp(0.0, 1.0)
}

/// KHR_lights_punctual spot attenuation: smooth from 1 inside the inner cone to 0
/// at the outer cone (the extension's recommended implementation: a linear ramp
/// in cos θ, squared).
#[inline]
pub fn spot_falloff(cos_theta: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    if cos_theta <= cos_outer {
        return 0.0;
    }
    if cos_theta >= cos_inner {
        return 1.0;
    }
    let t = (cos_theta - cos_outer) / (cos_inner - cos_outer).max(1e-6);
    t * t
}
