//! The reference path tracer: unidirectional path tracing with next-event
//! estimation and multiple importance sampling (Veach 1997, ch. 9; power
//! heuristic, β = 2), and Russian roulette — structured like pbrt-v4's
//! `PathIntegrator::Li` and counted like Mitsuba 3's `path` plugin, the
//! independent renderer it is validated against.
//!
//! Depth convention: `max_depth` counts path segments including the camera ray
//! (Mitsuba's `max_depth`): 1 shows emitters only, 2 adds direct lighting, 8 =
//! camera ray + at most 7 bounces. Surfaces are one-sided unless the material is
//! double-sided: a one-sided BRDF is black from behind and a one-sided emitter
//! emits from its front (counter-clockwise) face only.
//!
//! The estimator is [`trace_path`], generic over a per-vertex hook: the path
//! tracer passes a hook that never splits; the caches' gather rays and the
//! irradiance-cache integrator reuse the same loop, splitting a vertex's BRDF
//! into a cached Lambertian part and a path-traced remainder. With a hook that
//! returns `None`, `depth` counts path segments including the ray about to be
//! traced and the sampler request order per vertex is (light 4D, BRDF 4D).

use glam::{Vec2, Vec3};

use crate::brdf::AnyBrdf;
use crate::color::Rgb;
use crate::geometry::{spawn_ray, Ray, SurfaceHit};
use crate::lights::emission_at;
use crate::math::{power_heuristic, Frame, Sampler};
use crate::scene::Scene;
use crate::stats::Counters;

use super::Integrator;

/// Depth limits of the estimator (the path tracer's settings).
#[derive(Clone, Copy, Debug)]
pub struct PathParams {
    pub max_depth: u32,
    pub rr_depth: u32,
}

/// State of a path about to trace its next ray.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    /// Throughput of everything after the next hit's emission.
    pub beta: Rgb,
    /// Throughput applied to the emission found at the next hit (differs from
    /// `beta` only after a split vertex; zero for gather rays, whose direct
    /// light is the pixel's NEE).
    pub beta_emission: Rgb,
    /// Solid-angle pdf of the BRDF sample that produced the ray (0: no MIS).
    pub prev_pdf: f32,
    pub prev_p: Vec3,
    /// Segments including the ray about to be traced.
    pub depth: u32,
}

impl PathState {
    /// A camera path: the ray is segment 1, its emission is seen directly.
    pub fn camera(origin: Vec3) -> PathState {
        PathState {
            beta: Rgb::ONE,
            beta_emission: Rgb::ONE,
            prev_pdf: 0.0,
            prev_p: origin,
            depth: 1,
        }
    }
}

/// A vertex as the split hook sees it.
pub struct Vertex<'a> {
    pub hit: &'a SurfaceHit,
    /// Shading frame, flipped toward the ray for double-sided materials.
    pub frame: Frame,
    /// Geometric normal on the side of `frame`.
    pub ng: Vec3,
    /// Outgoing direction, local frame.
    pub wo: Vec3,
    pub brdf: &'a AnyBrdf,
    pub depth: u32,
}

/// What the hook returns for a vertex whose Lambertian part is cached.
#[derive(Clone, Copy, Debug)]
pub struct Split {
    /// Cached outgoing radiance of the Lambertian part (k·ρ/π · E_indirect).
    pub radiance: Rgb,
    /// The Lambertian part k·ρ/π of f_r subtracted before continuing the path.
    pub lambertian: Rgb,
    /// True when f_r is exactly that Lambertian part (nothing to continue).
    pub exact: bool,
}

/// Shading frame and geometric normal of a hit, flipped toward the incoming ray
/// for double-sided materials (the path tracer's rule).
#[inline]
pub fn shading_frame(hit: &SurfaceHit, double_sided: bool) -> (Frame, Vec3) {
    if double_sided && !hit.front_face {
        let f = hit.shading;
        (
            Frame {
                t: f.t,
                b: -f.b,
                n: -f.n,
            },
            -hit.ng,
        )
    } else {
        (hit.shading, hit.ng)
    }
}

/// Radiance along `ray` for a path in `state`; also returns the first hit
/// distance (∞ on a miss). `split` is called at every vertex; returning
/// `Some` adds its cached radiance and continues with f_r − lambertian.
#[allow(clippy::too_many_arguments)]
pub fn trace_path<F>(
    scene: &Scene,
    params: PathParams,
    mut ray: Ray,
    state: PathState,
    sampler: &mut Sampler,
    counters: &mut Counters,
    mut split: F,
) -> (Rgb, f32)
where
    F: FnMut(&Vertex, &mut Counters) -> Option<Split>,
{
    let PathState {
        mut beta,
        mut beta_emission,
        mut prev_pdf,
        mut prev_p,
        mut depth,
    } = state;
    let mut radiance = Rgb::ZERO;
    let mut first_t = None;
    loop {
        // Find the next vertex; add the environment on a miss.
        counters.rays += 1;
        let Some(hit) = scene.intersect(&ray) else {
            if let Some(env) = &scene.lights.environment {
                let le = env.eval(ray.dir);
                let w = if prev_pdf == 0.0 {
                    1.0
                } else {
                    power_heuristic(prev_pdf, scene.lights.pdf_environment(ray.dir))
                };
                radiance += beta_emission * le * w;
            }
            break;
        };
        first_t.get_or_insert(hit.t);
        let material = &scene.materials[hit.material as usize];

        // Emission found by BRDF sampling, MIS-weighted against light sampling.
        if (hit.front_face || material.double_sided) && material.emissive.max_element() > 0.0 {
            let le = emission_at(material, &scene.textures, hit.uv);
            let w = match scene.lights.triangle_light(hit.triangle) {
                Some(light) if prev_pdf > 0.0 => {
                    power_heuristic(prev_pdf, scene.lights.pdf_triangle(light, prev_p, hit.p))
                }
                _ => 1.0,
            };
            radiance += beta_emission * le * w;
        }
        if depth >= params.max_depth || beta.max_element() <= 0.0 {
            break;
        }

        // Local shading frame; double-sided materials face the incoming ray.
        let (frame, ng) = shading_frame(&hit, material.double_sided);
        let wo = frame.to_local(-ray.dir);
        let brdf = material.brdf_at(&scene.textures, hit.uv);

        // Next-event estimation: one light sample, MIS-weighted against the BRDF.
        let u_light = sampler.next_4d();
        let u_brdf = sampler.next_4d();
        if let Some(ls) = scene.lights.sample(
            hit.p,
            ng,
            &scene.materials,
            &scene.textures,
            u_light[2],
            Vec2::new(u_light[0], u_light[1]),
        ) {
            let wi = frame.to_local(ls.wi_world);
            let (f, pdf_brdf) = brdf.eval_pdf(wo, wi);
            let contribution = f * ls.radiance * wi.z.abs();
            if contribution.max_element() > 0.0 && ls.pdf > 0.0 {
                counters.shadow_rays += 1;
                if !scene.occluded(&ls.shadow_ray) {
                    let w = if ls.is_delta {
                        1.0
                    } else {
                        power_heuristic(ls.pdf, pdf_brdf)
                    };
                    radiance += beta * contribution * (w / ls.pdf);
                }
            }
        }

        // The cached Lambertian part, if the hook takes this vertex.
        let vertex = Vertex {
            hit: &hit,
            frame,
            ng,
            wo,
            brdf: &brdf,
            depth,
        };
        let taken = split(&vertex, counters);
        if let Some(s) = &taken {
            radiance += beta * s.radiance;
        }

        // Continue the path by sampling the BRDF.
        let u_rr = u_brdf[3];
        let Some(bs) = brdf.sample(wo, u_brdf[2], Vec2::new(u_brdf[0], u_brdf[1])) else {
            break;
        };
        let weight = bs.wi.z.abs() / bs.pdf;
        let f_continue = match &taken {
            None => bs.f,
            Some(s) if s.exact => Rgb::ZERO,
            Some(s) => (bs.f - s.lambertian).max(Rgb::ZERO),
        };
        beta_emission = beta * bs.f * weight;
        beta *= f_continue * weight;
        if beta_emission.max_element() <= 0.0 {
            break;
        }
        let wi_world = frame.from_local(bs.wi);
        prev_pdf = bs.pdf;
        prev_p = hit.p;
        ray = spawn_ray(hit.p, ng, wi_world);
        depth += 1;

        // Russian roulette (Mitsuba 3 `path`: q = min(max throughput, 0.95)).
        if depth > params.rr_depth {
            let q = beta_emission.max_element().min(0.95);
            if u_rr >= q {
                counters.russian_roulette_kills += 1;
                break;
            }
            beta /= q;
            beta_emission /= q;
        }
    }
    (radiance, first_t.unwrap_or(f32::INFINITY))
}

/// Path tracer parameters.
#[derive(Clone, Copy, Debug)]
pub struct PathIntegrator {
    /// Maximum number of path segments (see module doc).
    pub max_depth: u32,
    /// Segment count from which Russian roulette may end a path.
    pub rr_depth: u32,
}

impl Integrator for PathIntegrator {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb {
        let params = PathParams {
            max_depth: self.max_depth,
            rr_depth: self.rr_depth,
        };
        let state = PathState::camera(ray.origin);
        trace_path(scene, params, ray, state, sampler, counters, |_, _| None).0
    }
}
