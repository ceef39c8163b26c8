//! The HSH radiance-cache integrator (`--integrator radiance-cache`):
//! glossy and diffuse indirect light from interpolated, rotated HSH records
//! shaded by one dot product with the pre-projected BRDF (Křivánek et al.,
//! TVCG 2005); the data structures are in [`crate::cache::radiance`]; which material is
//! cached how in [`materials`].
//!
//! Per pixel sample, at a vertex of depth d ∈ {1, 2} whose material is
//! cached (its BRDF table meets the band tolerance; it is untextured, or a
//! metal textured in its base colour b alone: f_i = f_i|b=0 + b ⊙ Δf_i):
//! `L_o = Le + NEE(f_r) + max(0, Σ_i λ_i f_i(wo))` where λ are the
//! interpolated records gathered at the same depth. The cache holds the
//! *indirect* incident radiance (gather rays skip the emission of the
//! surfaces they hit first), so a BRDF ray would only collect emission, which
//! MIS gives almost entirely to the light sample at such vertices: without an
//! environment light the path ends and the light sample takes weight 1
//! (`transport::BrdfStrategy::None`); with one, the BRDF ray stays for its MIS. Vertices that are not cached
//! (sharp materials, other textures, a cache miss, depth > 2) are path traced with
//! BRDF importance sampling; their continuation reaches depth 2, where the
//! depth-2 records placed by the overture's probes serve it.
//!
//! Which materials are cached: those whose BRDF table meets the band
//! tolerance, plus those the band pilot ([`crate::integrators::radiance_cache::band_pilot`]) finds
//! would err less from n-band records than path traced, measured on the
//! scene before the overture (`--pilot`).
//!
//! Bias: interpolation only — each record's gather has the depth budget of
//! its vertex, so the cache converges to the path tracer as records densify.
//!
//! # Vertex samples (trajectory splitting)
//! Where the cache serves a camera vertex fully (a Table material) the
//! pixel estimate's variance is the direct light's and the antialiasing's;
//! where it does not (path-traced materials, the specular remainder of a
//! Lambertian split, a miss) the BRDF-sampled continuation dominates it, and
//! a whole camera sample is an expensive way to draw another one. Such a
//! vertex takes k = `--vertex-samples` estimates (light sample and
//! BRDF continuation, each an unbiased estimate of the vertex's reflected
//! radiance), averaged: the vertex's own pair weighted 1/k
//! ([`CachedPart::weight`]), the other k − 1 traced by the hook, each on its
//! own forked sample stream (`Sampler::fork`: stratified across the
//! pixel's samples like the vertex's own pair, and leaving the path's own
//! requests where a one-estimate path has them). This is
//! trajectory splitting at the first vertex (Arvo & Kirk 1990, §3); Russian
//! roulette sees the 1/k throughput, so deep segments are not multiplied.
//! Only depth 1 takes vertex samples (k paths, not k^d). k is `--vertex-samples` for
//! every material, or per material from the vertex-sample pilot
//! ([`crate::integrators::radiance_cache::vertex_sample_pilot`], `--vertex-samples auto`).

pub mod band_pilot;
pub mod materials;
pub mod report;
pub mod vertex_sample_pilot;

use std::sync::atomic::Ordering;
use std::time::Instant;

use rayon::prelude::*;

use super::TemporalStep;
use crate::brdf::AnyBrdf;
use crate::cache::overture::PassPlan;
use crate::cache::radiance::{
    extend_radiance, fill_radiance, irradiance, refresh_radiance, shade_base_clamped,
    shade_clamped, FillContext, MaterialShading, RadianceCache, ShadingMode,
};
use crate::cache::radiance_gather::BoundaryTables;
use crate::cache::{LookupCounters, Metric};
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::{render, Integrator, RenderOutput};
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{RenderSettings, VertexSamples};
use crate::stats::Counters;
use crate::transport::{
    continue_path, direct_light, trace_camera, trace_path, BrdfStrategy, CachedPart, PathParams,
    Vertex,
};
use band_pilot::{run_pilot, PilotContext, PilotEstimate};
use materials::{material_shading, table_shading};
pub use report::{MaterialShadingSummary, RadianceCacheReport};
use vertex_sample_pilot::{choose_vertex_samples, VertexSampleReport};

/// Final-pass integrator reading a filled cache.
pub struct RadianceCacheIntegrator<'a> {
    pub cache: &'a RadianceCache,
    pub materials: &'a [MaterialShading],
    pub metric: Metric,
    pub params: PathParams,
    pub counters: &'a LookupCounters,
    /// Estimates k per camera-path vertex whose BRDF (or remainder) the
    /// cache does not serve, per material (module doc, "Vertex samples");
    /// 1: one estimate.
    pub vertex_samples: &'a [u32],
}

impl Integrator for RadianceCacheIntegrator<'_> {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb {
        let hook = |v: &Vertex, s: &mut Sampler, c: &mut Counters| self.vertex(scene, v, s, c);
        trace_camera(scene, self.params, ray, sampler, counters, hook)
    }
}

impl RadianceCacheIntegrator<'_> {
    /// The hook: the cached part of vertex `v` (None: path traced),
    /// plus, at the camera vertex, k − 1 extra estimates of what is path
    /// traced there (k of its material).
    fn vertex(
        &self,
        scene: &Scene,
        v: &Vertex,
        sampler: &mut Sampler,
        counters: &mut Counters,
    ) -> Option<CachedPart> {
        let k = self.vertex_samples[v.hit.material as usize];
        if k <= 1 {
            return self.cached(scene, v);
        }
        self.with_vertex_samples(
            scene,
            v,
            k - 1,
            true,
            sampler,
            counters,
            |_, _| {},
            |_, _| {},
        )
    }

    /// The cached part of the camera vertex `v` plus `extras` extra
    /// estimates of what is path traced there, averaged with the vertex's
    /// own (`own`: weight 1/(extras + 1)) or without it (weight 0: the path
    /// ends; the vertex-sample pilot's separable form). `extra_estimate(e,
    /// rays)` sees each extra estimate and the rays it took, `deep(v, s)`
    /// each cached vertex of their continuations (throughput `v.beta`
    /// within its estimate) and its cached part.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn with_vertex_samples(
        &self,
        scene: &Scene,
        v: &Vertex,
        extras: u32,
        own: bool,
        sampler: &mut Sampler,
        counters: &mut Counters,
        mut extra_estimate: impl FnMut(Rgb, u64),
        mut deep: impl FnMut(&Vertex, &CachedPart),
    ) -> Option<CachedPart> {
        let cached = self.cached(scene, v);
        let exact = cached.as_ref().is_some_and(|s| s.exact);
        if v.depth != 1 || extras == 0 || exact {
            return cached;
        }
        let mut split = cached.unwrap_or(CachedPart::cached(Rgb::ZERO, Rgb::ZERO, false));
        let mut extra = Rgb::ZERO;
        for j in 0..extras {
            // Each estimate on its own stream: stratified across the pixel's
            // samples like the vertex's own pair (`Sampler::fork`).
            let mut sampler = sampler.fork(j);
            let sampler = &mut sampler;
            let rays = counters.rays + counters.shadow_rays;
            let u_light = sampler.next_4d();
            let u_brdf = sampler.next_4d();
            let mut estimate = direct_light(
                scene,
                v.hit,
                &v.frame,
                v.ng,
                v.wo,
                v.brdf,
                u_light,
                BrdfStrategy::of(Some(&split)),
                counters,
            );
            if let Some((ray, state)) =
                continue_path(self.params, v, u_brdf, Some(&split), Rgb::ONE, counters)
            {
                let hook = |v: &Vertex, _: &mut Sampler, _: &mut Counters| {
                    let cached = self.cached(scene, v);
                    if let Some(s) = &cached {
                        deep(v, s);
                    }
                    cached
                };
                estimate += trace_path(scene, self.params, ray, state, sampler, counters, hook).0;
            }
            extra_estimate(estimate, counters.rays + counters.shadow_rays - rays);
            extra += estimate;
        }
        let w = 1.0 / if own { extras + 1 } else { extras } as f32;
        split.radiance += extra * w;
        split.weight = if own { w } else { 0.0 };
        Some(split)
    }

    /// The records serving the cached part of vertex `v` as (index, w / Σw)
    /// in `out` (cleared first; the same records and weights as its
    /// lookup); false where `v` is not cached.
    pub(crate) fn record_weights(&self, v: &Vertex, out: &mut Vec<(u32, f32)>) -> bool {
        out.clear();
        if v.depth > 2 {
            return false;
        }
        let shading = &self.materials[v.hit.material as usize];
        let bands = match shading.mode {
            ShadingMode::PathTraced => return false,
            ShadingMode::LambertianSplit => 2,
            ShadingMode::Table => shading.bands,
        };
        let hit = crate::with_band_count!(bands, N2 => {
            self.cache
                .lookup_observed::<N2>(v.hit.p, &v.frame, v.depth as u8, &self.metric, |i, w| {
                    out.push((i, w))
                })
                .is_some()
        })
        .unwrap_or(false);
        if !hit {
            out.clear();
            return false;
        }
        let total: f32 = out.iter().map(|&(_, w)| w).sum();
        for (_, w) in out.iter_mut() {
            *w /= total;
        }
        true
    }

    /// The cached part of vertex `v`: a Table material's shaded records, a
    /// Lambertian-split material's Lambertian part; `None` when the vertex
    /// is path traced (mode, depth > 2 or a cache miss).
    pub(crate) fn cached(&self, scene: &Scene, v: &Vertex) -> Option<CachedPart> {
        if v.depth > 2 {
            return None;
        }
        let shading = &self.materials[v.hit.material as usize];
        match shading.mode {
            ShadingMode::PathTraced => None,
            ShadingMode::LambertianSplit => {
                let (lambertian, exact, signed) = match &shading.envelope {
                    Some(e) => (e.at(v.wo), false, true),
                    None => {
                        let (l, exact) = v.brdf.lambertian_part(v.wo)?;
                        (l, exact, false)
                    }
                };
                let lambda = self
                    .cache
                    .lookup::<4>(v.hit.p, &v.frame, v.depth as u8, &self.metric);
                self.counters.count(lambda.is_some());
                let lambda = lambda?.coefficients;
                let mut split =
                    CachedPart::cached(lambertian * irradiance(&lambda), lambertian, exact)
                        .ending(scene);
                split.signed = signed;
                Some(split)
            }
            ShadingMode::Table => {
                let table = shading.table.as_deref()?;
                let base_table = shading.base_table.as_deref();
                let shaded = crate::with_band_count!(shading.bands, N2 => {
                    self.cache
                        .lookup::<N2>(v.hit.p, &v.frame, v.depth as u8, &self.metric)
                        .map(|lambda| {
                            if v.depth == 1 {
                                self.counters
                                    .count_effective(shading.bands, lambda.effective_records);
                            }
                            match (base_table, v.brdf) {
                                (Some(b), AnyBrdf::GltfPbr(pbr)) => shade_base_clamped::<N2>(
                                    (table, b),
                                    pbr.base_color,
                                    v.wo,
                                    &lambda.coefficients,
                                ),
                                _ => shade_clamped::<N2>(table, v.wo, &lambda.coefficients),
                            }
                        })
                })
                .flatten();
                self.counters.count(shaded.is_some());
                let (radiance, clamped) = shaded?;
                if clamped {
                    self.counters
                        .negative_clamps
                        .fetch_add(1, Ordering::Relaxed);
                }
                Some(CachedPart::cached(radiance, Rgb::ZERO, true).ending(scene))
            }
        }
    }
}

/// What a radiance-cache render starts from when it reads a cache file
/// (`--cache-in`): the records, and the decisions of the render that made
/// them, which the records depend on (each material's shading and band
/// count) or which its final pass used (k per material).
pub struct RadianceInput {
    pub cache: RadianceCache,
    pub materials: Vec<MaterialShading>,
    /// k per material; `None` while the fill is unfinished (the
    /// vertex-sample pilot runs once the overture is complete).
    pub vertex_samples: Option<Vec<u32>>,
    /// Seconds spent re-baking the materials' tables.
    pub bake_seconds: f64,
    /// Rays the fill has spent so far ([`crate::cache::file::CacheMeta::fill_rays`]).
    pub fill_rays: u64,
}

/// The materials' shading a cache file's `choices` record, re-baked for
/// `scene` and checked: the same mode and band count as this build's bake,
/// or a table the band pilot admitted, and the same table fingerprint; and
/// the per-material k. The error names the first material that differs.
pub fn input_materials(
    scene: &Scene,
    settings: &RenderSettings,
    choices: &[crate::cache::file::MaterialChoice],
) -> Result<(Vec<MaterialShading>, Vec<u32>), String> {
    let rc = &settings.radiance;
    let shaded = material_shading(scene, rc.tolerance, rc.bands);
    if choices.len() != shaded.len() {
        return Err(format!(
            "band layout differs: {} materials in the file, {} in the scene",
            choices.len(),
            shaded.len()
        ));
    }
    let brdf = |i: usize| scene.materials[i].brdf_at(&scene.textures, glam::Vec2::ZERO);
    let mut materials = Vec::with_capacity(shaded.len());
    let mut vertex_samples = Vec::with_capacity(shaded.len());
    for (i, (choice, (shading, report))) in choices.iter().zip(&shaded).enumerate() {
        let name = &scene.materials[i].name;
        let m = if shading.mode == choice.mode && shading.bands == choice.bands {
            shading.clone()
        } else if let (ShadingMode::Table, Some(report), 2..=crate::hsh::MAX_BANDS) =
            (choice.mode, report, choice.bands)
        {
            // A material the band pilot admitted at `bands`.
            table_shading(&brdf(i), choice.bands, report)
        } else {
            return Err(format!(
                "band layout differs: material {i} {name:?} is {:?} at {} bands in the file, {:?} at {} here",
                choice.mode, choice.bands, shading.mode, shading.bands
            ));
        };
        if materials::table_hash(&m) != choice.table_hash {
            return Err(format!(
                "band layout differs: material {i} {name:?}'s HSH table is not the one the file was made with"
            ));
        }
        if !(1..=64).contains(&choice.vertex_samples) {
            return Err(format!(
                "material {i} {name:?}: vertex samples {} out of range 1..=64",
                choice.vertex_samples
            ));
        }
        materials.push(m);
        vertex_samples.push(choice.vertex_samples);
    }
    Ok((materials, vertex_samples))
}

/// The phases of a radiance-cache render, in order (`docs/radiance-cache.md`):
/// bake the BRDF tables, run the band pilot, fill the cache (overture
/// passes), choose the vertex samples, render the final pass.
pub fn render_radiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> (RenderOutput, RadianceCacheReport) {
    let plan = PassPlan::all(settings);
    let (out, report) = run_radiance_cache(
        scene,
        camera,
        settings,
        show_progress,
        None,
        &plan,
        true,
        None,
    );
    (
        out.unwrap_or_else(|| unreachable!("the final pass ran")),
        report,
    )
}

/// [`render_radiance_cache`] from a cache file's `input` (the band pilot is
/// skipped: its decisions are the file's; k comes from the file once
/// chosen), running the overture passes `plan` only (none: the file covers
/// the view; a share: one process's part of a distributed pass, returned
/// as the report's cache), the vertex-sample pilot when the plan completes
/// the overture and k is not chosen yet, and the final pass when
/// `final_pass` (the caller makes sure the overture is then complete).
/// With `temporal` the cache keeps every record's cells, and a carried
/// `input` is first refreshed ([`refresh_radiance`]); the overture is then
/// skipped when the view is the previous frame's and no record was dropped
/// or shrank (the coverage is the previous frame's).
#[allow(clippy::too_many_arguments)]
pub fn run_radiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
    input: Option<RadianceInput>,
    plan: &PassPlan,
    final_pass: bool,
    temporal: Option<TemporalStep>,
) -> (Option<RenderOutput>, RadianceCacheReport) {
    let params = PathParams {
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
    };
    let rc = &settings.radiance;

    let prior_rays = input.as_ref().map_or(0, |i| i.fill_rays);
    let (materials, pilot, pilot_counters, bake_seconds, pilot_seconds, initial, loaded_k) =
        match input {
            Some(input) => {
                let none = vec![None; input.materials.len()];
                (
                    input.materials,
                    none,
                    Counters::default(),
                    input.bake_seconds,
                    0.0,
                    Some(input.cache),
                    input.vertex_samples,
                )
            }
            None => {
                // Bake: each material's shading mode and HSH table at its band count.
                let start = Instant::now();
                let shaded = material_shading(scene, rc.tolerance, rc.bands);
                let bake_seconds = start.elapsed().as_secs_f64();
                // Band pilot: materials the tolerance rejects, cached where the scene
                // shows records err less than path tracing them.
                let start = Instant::now();
                let (materials, pilot, pilot_counters) =
                    band_pilot_phase(scene, camera, settings, &shaded);
                let pilot_seconds = start.elapsed().as_secs_f64();
                (
                    materials,
                    pilot,
                    pilot_counters,
                    bake_seconds,
                    pilot_seconds,
                    None,
                    None,
                )
            }
        };

    // Gather tables for the largest band count any material's records use.
    let start = Instant::now();
    let max_bands = materials.iter().map(|m| m.bands).max().unwrap_or(2).max(2);
    let tables = BoundaryTables::hsh(rc.gather_theta as usize, rc.gather_phi as usize, max_bands);
    let bake_seconds = bake_seconds + start.elapsed().as_secs_f64();

    // Overture: fill the cache (or extend a loaded one for this view).
    let start = Instant::now();
    let ctx = FillContext {
        scene,
        camera,
        settings,
        materials: &materials,
        tables: &tables,
        probes: rc.probes,
        keep_strata: temporal.is_some(),
    };
    let estimator = super::gather_estimator(scene, params);
    // A carried cache's temporal update (`cache/temporal.rs`).
    let mut initial = initial;
    let mut temporal_report = None;
    let mut skip_overture = false;
    if let (Some(step), Some(cache)) = (&temporal, initial.as_mut()) {
        let r = refresh_radiance(
            &ctx,
            &estimator,
            cache,
            step.motion.as_ref(),
            step.refresh,
            step.same_view,
        );
        skip_overture = step.same_view && r.keeps_coverage();
        temporal_report = Some(r);
    }
    let (mut cache, fill) = match initial {
        Some(cache) if plan.passes.is_empty() || skip_overture => (cache, Default::default()),
        Some(cache) => extend_radiance(&ctx, &estimator, cache, plan),
        None if *plan == PassPlan::all(settings) => fill_radiance(&ctx, &estimator),
        None => {
            let c = &settings.cache;
            let empty = RadianceCache {
                use_gradients: c.use_gradients,
                rotation: rc.rotation,
                min_quality: c.quality * c.quality_adjustment,
                ..RadianceCache::default()
            };
            extend_radiance(&ctx, &estimator, empty, plan)
        }
    };
    if temporal.is_some() {
        // Which records this frame's lookups read (eviction, `cache/temporal.rs`).
        cache.extend_use_marks();
    }
    let overture_complete =
        plan.share.is_none() && plan.passes.end >= settings.cache.overture_spacings.len();
    let spent = |c: &Counters| c.rays + c.shadow_rays;
    let refresh_rays = temporal_report.as_ref().map_or(0, |r| spent(&r.counters));
    let fill_rays = prior_rays + spent(&fill.counters) + spent(&pilot_counters) + refresh_rays;
    // The temporal update is reported on its own (`temporal.seconds`).
    let temporal_seconds = temporal_report.as_ref().map_or(0.0, |r| r.seconds);
    let overture_seconds = start.elapsed().as_secs_f64() - temporal_seconds;

    // Vertex samples: k per material, fixed, from the file, or from the vertex-sample pilot.
    let c = &settings.cache;
    let counters = LookupCounters::default();
    let fixed = vec![rc.vertex_samples.fixed_or_default(); materials.len()];
    let mut integrator = RadianceCacheIntegrator {
        cache: &cache,
        materials: &materials,
        metric: Metric::new(
            c.metric,
            c.quality * c.quality_adjustment,
            rc.max_angle_degrees,
        ),
        params,
        counters: &counters,
        vertex_samples: &fixed,
    };
    let start = Instant::now();
    let mut vertex_sample_counters = Counters::default();
    let vertex_samples = match (loaded_k, rc.vertex_samples) {
        (Some(k), _) => VertexSampleReport {
            vertex_samples: k,
            ..VertexSampleReport::default()
        },
        (None, VertexSamples::Auto) if overture_complete => {
            let fixed_rays = fill_rays;
            // Its lookups are not the final pass's (stats).
            let pilot_lookups = LookupCounters::default();
            let pilot = RadianceCacheIntegrator {
                counters: &pilot_lookups,
                ..integrator
            };
            choose_vertex_samples(
                &pilot,
                scene,
                camera,
                settings,
                fixed_rays,
                &mut vertex_sample_counters,
            )
        }
        (None, _) => VertexSampleReport::default(),
    };
    if !vertex_samples.vertex_samples.is_empty() {
        integrator.vertex_samples = &vertex_samples.vertex_samples;
    }
    let vertex_sample_seconds = start.elapsed().as_secs_f64();

    // Final pass: read-only lookups.
    let mut out = final_pass.then(|| render(scene, camera, settings, &integrator, show_progress));
    let final_seconds = out.as_ref().map_or(0.0, |o| o.seconds);
    if let Some(out) = &mut out {
        out.seconds += bake_seconds
            + pilot_seconds
            + temporal_seconds
            + overture_seconds
            + vertex_sample_seconds;
        let mut overture = fill.counters;
        overture.samples = 0;
        overture.camera_rays = 0;
        out.counters.merge(&overture);
        out.counters.merge(&pilot_counters);
        out.counters.merge(&vertex_sample_counters);
        if let Some(t) = &temporal_report {
            out.counters.merge(&t.counters);
        }
    }
    let report = RadianceCacheReport {
        materials: scene
            .materials
            .iter()
            .zip(&materials)
            .zip(pilot)
            .enumerate()
            .map(|(i, ((m, s), pilot))| {
                (
                    m.name.clone(),
                    MaterialShadingSummary {
                        mode: s.mode,
                        bands: s.bands,
                        projection_error: s.error,
                        envelope_albedo_fraction: s.envelope.as_ref().map(|e| e.albedo_fraction),
                        pilot,
                        vertex_samples: integrator.vertex_samples[i],
                        vertex_sample_pilot: vertex_samples.estimates.get(i).cloned().flatten(),
                        table_hash: materials::table_hash(s),
                    },
                )
            })
            .collect(),
        fill,
        lookups: counters.lookups.load(Ordering::Relaxed),
        hits: counters.hits.load(Ordering::Relaxed),
        negative_clamps: counters.negative_clamps.load(Ordering::Relaxed),
        effective_records: counters.mean_effective(),
        bake_seconds,
        pilot_seconds,
        overture_seconds,
        vertex_sample_seconds,
        vertex_sample_prediction: vertex_samples.predicted.clone(),
        final_seconds,
        cache,
        fill_rays,
        overture_complete,
        temporal: temporal_report.map(Box::new),
        shading: materials,
    };
    (out, report)
}

/// The band pilot's phase: the materials' shading after the pilot admitted
/// some to tables, its per-material estimates, and the rays it spent.
#[allow(clippy::type_complexity)]
fn band_pilot_phase(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    shaded: &[(MaterialShading, Option<crate::brdf::hsh_table::BandReport>)],
) -> (Vec<MaterialShading>, Vec<Option<PilotEstimate>>, Counters) {
    let rc = &settings.radiance;
    let params = PathParams {
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
    };
    let candidates: Vec<bool> = shaded
        .iter()
        .map(|(_, r)| rc.pilot && r.is_some())
        .collect();
    let mut counters = Counters::default();
    let mut materials: Vec<MaterialShading> = shaded.iter().map(|(m, _)| m.clone()).collect();
    if !candidates.iter().any(|&c| c) {
        let none = vec![None; materials.len()];
        return (materials, none, counters);
    }
    let ctx = PilotContext {
        scene,
        camera,
        settings,
        params,
        strata: (rc.gather_theta as usize, rc.gather_phi as usize),
        vertex_samples: rc.vertex_samples.fixed_or_default(),
    };
    let estimates = run_pilot(&ctx, &materials, &candidates, &mut counters);
    let brdf = |i: usize| scene.materials[i].brdf_at(&scene.textures, glam::Vec2::ZERO);
    let chosen: Vec<(usize, usize)> = estimates
        .iter()
        .enumerate()
        .filter_map(|(i, e)| Some((i, e.as_ref()?.bands?)))
        .collect();
    let tables: Vec<MaterialShading> = chosen
        .par_iter()
        .map(|&(i, n)| {
            let report = shaded[i].1.as_ref().expect("candidates have reports");
            table_shading(&brdf(i), n, report)
        })
        .collect();
    for (&(i, _), t) in chosen.iter().zip(tables) {
        materials[i] = t;
    }
    (materials, estimates, counters)
}
