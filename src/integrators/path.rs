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

use glam::Vec2;

use crate::color::Rgb;
use crate::geometry::{spawn_ray, Ray};
use crate::lights::emission_at;
use crate::math::{power_heuristic, Frame, Sampler};
use crate::scene::Scene;
use crate::stats::Counters;

use super::Integrator;

/// Path tracer parameters.
#[derive(Clone, Copy, Debug)]
pub struct PathIntegrator {
    /// Maximum number of path segments (see module doc).
    pub max_depth: u32,
    /// Segment count from which Russian roulette may end a path.
    pub rr_depth: u32,
}

impl Integrator for PathIntegrator {
    fn li(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut Sampler,
        counters: &mut Counters,
    ) -> Rgb {
        let mut radiance = Rgb::ZERO;
        let mut beta = Rgb::ONE;
        // Solid-angle pdf of the BRDF sample that produced `ray` (for MIS at emitters).
        let mut prev_pdf = 0.0f32;
        let mut prev_p = ray.origin;
        let mut depth = 1u32;
        loop {
            // Find the next vertex; add the environment on a miss.
            counters.rays += 1;
            let Some(hit) = scene.intersect(&ray) else {
                if let Some(env) = &scene.lights.environment {
                    let le = env.eval(ray.dir);
                    let w = if depth == 1 {
                        1.0
                    } else {
                        power_heuristic(prev_pdf, scene.lights.pdf_environment(ray.dir))
                    };
                    radiance += beta * le * w;
                }
                break;
            };
            let material = &scene.materials[hit.material as usize];

            // Emission found by BRDF sampling, MIS-weighted against light sampling.
            if (hit.front_face || material.double_sided) && material.emissive.max_element() > 0.0 {
                let le = emission_at(material, &scene.textures, hit.uv);
                let w = match scene.lights.triangle_light(hit.triangle) {
                    Some(light) if depth > 1 => {
                        power_heuristic(prev_pdf, scene.lights.pdf_triangle(light, prev_p, hit.p))
                    }
                    _ => 1.0,
                };
                radiance += beta * le * w;
            }
            if depth >= self.max_depth {
                break;
            }

            // Local shading frame; double-sided materials face the incoming ray.
            let (frame, ng) = if material.double_sided && !hit.front_face {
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
            };
            let wo = frame.to_local(-ray.dir);
            let brdf = material.brdf_at(&scene.textures, hit.uv);

            // Next-event estimation: one light sample, MIS-weighted against the BRDF.
            // Two 4D requests per vertex: (light uv, light choice, –), (BRDF uv, lobe, roulette).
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

            // Continue the path by sampling the BRDF.
            let u_rr = u_brdf[3];
            let Some(bs) = brdf.sample(wo, u_brdf[2], Vec2::new(u_brdf[0], u_brdf[1])) else {
                break;
            };
            beta *= bs.f * (bs.wi.z.abs() / bs.pdf);
            if beta.max_element() <= 0.0 {
                break;
            }
            let wi_world = frame.from_local(bs.wi);
            prev_pdf = bs.pdf;
            prev_p = hit.p;
            ray = spawn_ray(hit.p, ng, wi_world);
            depth += 1;

            // Russian roulette (Mitsuba 3 `path`: q = min(max throughput, 0.95)).
            if depth > self.rr_depth {
                let q = beta.max_element().min(0.95);
                if u_rr >= q {
                    counters.russian_roulette_kills += 1;
                    break;
                }
                beta /= q;
            }
        }
        radiance
    }
}
