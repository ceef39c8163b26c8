//! Light transport along paths: the estimator the path tracer and both caches
//! share — [`trace_path`], next-event estimation ([`direct_light`]), the
//! BRDF-sampled continuation ([`continue_path`]) and the per-vertex hook that
//! lets a cache serve part of a vertex ([`CachedPart`]).
//!
//! # References
//! - E. Veach, *Robust Monte Carlo Methods for Light Transport Simulation*,
//!   PhD thesis, Stanford 1997, ch. 9 (MIS, power heuristic β = 2).
//! - M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed.,
//!   2023, `PathIntegrator::Li` (the loop's stages); Mitsuba 3's `path`
//!   plugin (depth counting, Russian roulette), the renderer the path tracer
//!   is validated against.
//!
//! # Conventions
//! - `max_depth` counts path segments including the camera ray (Mitsuba's
//!   `max_depth`): 1 shows emitters only, 2 adds direct lighting, 8 = camera
//!   ray + at most 7 bounces. `depth` of a [`PathState`] counts the segments
//!   including the ray about to be traced.
//! - Surfaces are one-sided unless the material is double-sided: a one-sided
//!   BRDF is black from behind and a one-sided emitter emits from its front
//!   (counter-clockwise) face only.
//! - The sampler request order per vertex is (light 4D, BRDF 4D), then
//!   whatever the hook draws.
//!
//! # The per-vertex hook
//! [`trace_path`] calls its hook at every vertex. The path tracer's hook
//! returns `None` ([`trace_uncached`]). A cache's hook may return a
//! [`CachedPart`]: radiance the cache serves for part of the vertex's BRDF
//! (the Lambertian or envelope split, `cache::radiance`), after which the
//! path continues with the remainder f_r − that part. The hook may also
//! scale the vertex's own estimate by 1/k and add k − 1 further estimates
//! (trajectory splitting: the radiance cache's vertex samples).

use glam::{Vec2, Vec3};

use crate::brdf::AnyBrdf;
use crate::color::Rgb;
use crate::geometry::{shading_frame, spawn_ray, Ray, SurfaceHit};
use crate::math::{power_heuristic, Frame, Sampler};
use crate::scene::description::Material;
use crate::scene::lights::emission_at;
use crate::scene::Scene;
use crate::stats::Counters;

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
    /// `beta` only past a vertex with a cached part; zero for gather rays, whose direct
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

    /// A cache gather ray leaving `p`, a vertex at path depth `depth`: its
    /// radiance is what is *reflected* at its hit (no emission there, which
    /// the vertex's own light sample counts), with the depth budget the path
    /// tracer has left past that vertex.
    pub fn gather(p: Vec3, depth: u32) -> PathState {
        PathState {
            beta: Rgb::ONE,
            beta_emission: Rgb::ZERO,
            prev_pdf: 0.0,
            prev_p: p,
            depth: depth + 1,
        }
    }
}

/// A vertex as the hook sees it.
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
    /// Throughput of the path up to this vertex: the factor on its outgoing
    /// radiance in the path's estimate.
    pub beta: Rgb,
}

/// What the hook returns for a vertex the cache serves part of.
#[derive(Clone, Copy, Debug)]
pub struct CachedPart {
    /// Cached outgoing radiance of the Lambertian part (k·ρ/π · E_indirect).
    pub radiance: Rgb,
    /// The Lambertian part k·ρ/π of f_r subtracted before continuing the path.
    pub lambertian: Rgb,
    /// True when the cache serves all of f_r (a Table material, or f_r
    /// exactly Lambertian): the continuation only collects emission.
    pub exact: bool,
    /// An exact cached part whose path ends here, direct light from the light
    /// sample alone ([`BrdfStrategy::None`]; set by [`CachedPart::ending`]).
    pub light_only: bool,
    /// Continue with the signed remainder f_r − lambertian (a tabulated
    /// lower envelope, `cache::envelope`) instead of clamping it at zero.
    pub signed: bool,
    /// Factor on this vertex's own light sample and BRDF continuation: 1,
    /// or 1/k when the hook estimates the vertex k times (vertex samples) and put the
    /// other k − 1 (already divided by k) into `radiance`.
    pub weight: f32,
}

impl CachedPart {
    /// A cached part of the vertex's BRDF (weight 1).
    pub fn cached(radiance: Rgb, lambertian: Rgb, exact: bool) -> CachedPart {
        CachedPart {
            radiance,
            lambertian,
            exact,
            light_only: false,
            signed: false,
            weight: 1.0,
        }
    }

    /// This cached part, ending the path if it is exact and `scene` has no
    /// environment light. (Under an environment the BRDF ray stays: MIS
    /// with cosine sampling matters for a light that fills the hemisphere —
    /// metal_rough_spheres, uniform sky: relMSE +6 % without it.)
    #[inline]
    pub fn ending(mut self, scene: &Scene) -> CachedPart {
        self.light_only = self.exact && scene.lights.environment.is_none();
        self
    }
}

/// The BRDF-sampling strategy a vertex's light sample is MIS-weighted
/// against (it must be the one its continuation uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrdfStrategy {
    /// [`AnyBrdf::sample`]: no cached part, or one with nothing subtracted.
    Full,
    /// [`AnyBrdf::sample_remainder`]: past a non-exact cached part.
    Remainder,
    /// No BRDF ray: the cache serves the whole f_r (an exact cached part) and the
    /// scene has no environment ([`CachedPart::ending`]), so the path ends and the
    /// light sample carries all direct light (weight 1). Its continuation
    /// would only have collected emission, which MIS gives almost entirely
    /// to the light sample at such vertices (default scene: relMSE unchanged
    /// to four digits, final pass −22 %). Unbiased: every emitter with
    /// non-zero radiance and area is in the light set (`lights::LightSet::new`).
    None,
}

impl BrdfStrategy {
    /// The strategy at a vertex the hook answered with `taken`.
    #[inline]
    pub fn of(taken: Option<&CachedPart>) -> BrdfStrategy {
        match taken {
            Some(s) if s.light_only => BrdfStrategy::None,
            Some(s) if !s.exact && s.lambertian != Rgb::ZERO => BrdfStrategy::Remainder,
            _ => BrdfStrategy::Full,
        }
    }
}

/// Next-event estimation at a vertex: one light sample (`u_light`: position
/// on the light in components 0–1, light choice in 2), MIS-weighted against
/// the vertex's BRDF strategy (power heuristic), with unit throughput.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn direct_light(
    scene: &Scene,
    hit: &SurfaceHit,
    frame: &Frame,
    ng: Vec3,
    wo: Vec3,
    brdf: &AnyBrdf,
    u_light: [f32; 4],
    strategy: BrdfStrategy,
    counters: &mut Counters,
) -> Rgb {
    let Some(ls) = scene.lights.sample(
        hit.p,
        ng,
        &scene.materials,
        &scene.textures,
        u_light[2],
        Vec2::new(u_light[0], u_light[1]),
    ) else {
        return Rgb::ZERO;
    };
    let wi = frame.to_local(ls.wi_world);
    let (f, pdf_brdf) = match strategy {
        BrdfStrategy::Full => brdf.eval_pdf(wo, wi),
        BrdfStrategy::Remainder => brdf.eval_pdf_remainder(wo, wi),
        BrdfStrategy::None => (brdf.eval(wo, wi), 0.0),
    };
    let contribution = f * ls.radiance * wi.z.abs();
    if contribution.max_element() <= 0.0 || ls.pdf <= 0.0 {
        return Rgb::ZERO;
    }
    counters.shadow_rays += 1;
    if scene.occluded(&ls.shadow_ray) {
        return Rgb::ZERO;
    }
    let w = if ls.is_delta || strategy == BrdfStrategy::None {
        1.0
    } else {
        power_heuristic(ls.pdf, pdf_brdf)
    };
    contribution * (w / ls.pdf)
}

/// The BRDF-sampled continuation of the vertex `v` for a path of throughput
/// `beta` (`u_brdf`: direction in components 0–2, Russian roulette in 3):
/// the next ray and its state, or `None` when the path ends. `taken` is what
/// the hook returned: its cached part is not continued, its weight scales
/// the throughput, and a light-only cached part ends the path.
#[inline(always)]
pub fn continue_path(
    params: PathParams,
    v: &Vertex,
    u_brdf: [f32; 4],
    taken: Option<&CachedPart>,
    beta: Rgb,
    counters: &mut Counters,
) -> Option<(Ray, PathState)> {
    let u = Vec2::new(u_brdf[0], u_brdf[1]);
    let bs = match BrdfStrategy::of(taken) {
        BrdfStrategy::Full => v.brdf.sample(v.wo, u_brdf[2], u)?,
        // For glTF PBR the cached part is most of the diffuse lobe, so the
        // lobe choice follows what is left (mostly the specular lobe)
        // instead of spending most continuations on directions whose
        // remainder is near zero; unbiased with any lobe probability in
        // (0, 1), and the light sample's MIS uses the same pdf.
        BrdfStrategy::Remainder => v.brdf.sample_remainder(v.wo, u_brdf[2], u)?,
        BrdfStrategy::None => return None,
    };
    let (weight, f_continue) = match taken {
        None => (1.0, bs.f),
        Some(s) if s.exact => (s.weight, Rgb::ZERO),
        Some(s) if s.signed => (s.weight, bs.f - s.lambertian),
        Some(s) => (s.weight, (bs.f - s.lambertian).max(Rgb::ZERO)),
    };
    let weight = weight * bs.wi.z.abs() / bs.pdf;
    let mut state = PathState {
        beta: beta * f_continue * weight,
        beta_emission: beta * bs.f * weight,
        prev_pdf: bs.pdf,
        prev_p: v.hit.p,
        depth: v.depth + 1,
    };
    // A signed remainder (`CachedPart::signed`) makes both throughputs negative in
    // some channels past its vertex: test for zero and take magnitudes
    // (identical to `<= 0` / the max for the path tracer's non-negative ones).
    if state.beta_emission == Rgb::ZERO {
        return None;
    }
    let ray = spawn_ray(v.hit.p, v.ng, v.frame.from_local(bs.wi));

    // Russian roulette (Mitsuba 3 `path`: q = min(max throughput, 0.95)).
    if state.depth > params.rr_depth {
        let q = state.beta_emission.abs().max_element().min(0.95);
        if u_brdf[3] >= q {
            counters.russian_roulette_kills += 1;
            return None;
        }
        state.beta /= q;
        state.beta_emission /= q;
    }
    Some((ray, state))
}

/// Radiance along `ray` for a path in `state`; also returns the first hit
/// distance (∞ on a miss). `hook` is called at every vertex (after its two
/// sample requests, before its light sample); returning `Some` adds its
/// cached radiance and continues with f_r − lambertian, the vertex's own
/// light sample and continuation scaled by its weight.
#[allow(clippy::too_many_arguments)]
pub fn trace_path<F>(
    scene: &Scene,
    params: PathParams,
    mut ray: Ray,
    mut state: PathState,
    sampler: &mut Sampler,
    counters: &mut Counters,
    mut hook: F,
) -> (Rgb, f32)
where
    F: FnMut(&Vertex, &mut Sampler, &mut Counters) -> Option<CachedPart>,
{
    let mut radiance = Rgb::ZERO;
    let mut first_t = None;
    loop {
        // Find the next vertex; add the environment on a miss.
        counters.rays += 1;
        let Some(hit) = scene.intersect(&ray) else {
            if let Some(env) = &scene.lights.environment {
                let le = env.eval(ray.dir);
                let w = if state.prev_pdf == 0.0 {
                    1.0
                } else {
                    power_heuristic(state.prev_pdf, scene.lights.pdf_environment(ray.dir))
                };
                radiance += state.beta_emission * le * w;
            }
            break;
        };
        first_t.get_or_insert(hit.t);
        let material = &scene.materials[hit.material as usize];

        // Emission found by BRDF sampling, MIS-weighted against light sampling.
        if let Some(le) = surface_emission(scene, &hit, material) {
            let w = match scene.lights.triangle_light(hit.triangle) {
                Some(light) if state.prev_pdf > 0.0 => power_heuristic(
                    state.prev_pdf,
                    scene.lights.pdf_triangle(light, state.prev_p, hit.p),
                ),
                _ => 1.0,
            };
            radiance += state.beta_emission * le * w;
        }
        if state.depth >= params.max_depth || state.beta == Rgb::ZERO {
            break;
        }

        // Local shading frame; double-sided materials face the incoming ray.
        let (frame, ng) = shading_frame(&hit, material.double_sided);
        let wo = frame.to_local(-ray.dir);
        let brdf = material.brdf_at_color(&scene.textures, hit.uv, hit.color);
        let vertex = Vertex {
            hit: &hit,
            frame,
            ng,
            wo,
            brdf: &brdf,
            depth: state.depth,
            beta: state.beta,
        };
        let u_light = sampler.next_4d();
        let u_brdf = sampler.next_4d();

        // The cached part, if the hook takes this vertex.
        let taken = hook(&vertex, sampler, counters);
        let own = taken.as_ref().map_or(1.0, |s| s.weight);
        if let Some(s) = &taken {
            radiance += state.beta * s.radiance;
        }

        // Next-event estimation: one light sample, MIS-weighted against the BRDF.
        radiance += state.beta
            * own
            * direct_light(
                scene,
                &hit,
                &frame,
                ng,
                wo,
                &brdf,
                u_light,
                BrdfStrategy::of(taken.as_ref()),
                counters,
            );

        // Continue the path by sampling the BRDF.
        let Some((next_ray, next_state)) = continue_path(
            params,
            &vertex,
            u_brdf,
            taken.as_ref(),
            state.beta,
            counters,
        ) else {
            break;
        };
        ray = next_ray;
        state = next_state;
    }
    (radiance, first_t.unwrap_or(f32::INFINITY))
}

/// [`trace_path`] with a hook that serves nothing (gather rays, the path tracer).
#[inline]
pub fn trace_uncached(
    scene: &Scene,
    params: PathParams,
    ray: Ray,
    state: PathState,
    sampler: &mut Sampler,
    counters: &mut Counters,
) -> (Rgb, f32) {
    trace_path(scene, params, ray, state, sampler, counters, |_, _, _| None)
}

/// Radiance along a camera ray with the hook `hook` (the caches' final
/// passes).
#[inline]
pub fn trace_camera<F>(
    scene: &Scene,
    params: PathParams,
    ray: Ray,
    sampler: &mut Sampler,
    counters: &mut Counters,
    hook: F,
) -> Rgb
where
    F: FnMut(&Vertex, &mut Sampler, &mut Counters) -> Option<CachedPart>,
{
    let state = PathState::camera(ray.origin);
    trace_path(scene, params, ray, state, sampler, counters, hook).0
}

/// The surface emission a camera ray's first segment contributes: Le at its
/// hit (front face, or either side of a double-sided material), zero on a
/// miss — the depth-1 surface term of [`trace_path`], which has no MIS weight
/// at the camera vertex. (The environment is left out: `render.rs`,
/// "Emitter edges".)
pub fn primary_surface_emission(scene: &Scene, ray: &Ray) -> Rgb {
    let Some(hit) = scene.intersect(ray) else {
        return Rgb::ZERO;
    };
    let material = &scene.materials[hit.material as usize];
    surface_emission(scene, &hit, material).unwrap_or(Rgb::ZERO)
}

/// Le of `hit` toward the ray: emissive materials emit from the front face,
/// or from either side when double-sided; `None` when nothing is emitted.
#[inline]
fn surface_emission(scene: &Scene, hit: &SurfaceHit, material: &Material) -> Option<Rgb> {
    ((hit.front_face || material.double_sided) && material.emissive.max_element() > 0.0)
        .then(|| emission_at(material, &scene.textures, hit.uv))
}
