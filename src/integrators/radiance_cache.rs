//! The HSH radiance-cache integrator (`--integrator radiance-cache`):
//! glossy and diffuse indirect light from interpolated, rotated HSH records
//! shaded by one dot product with the pre-projected BRDF (Křivánek et al.,
//! TVCG 2005); the machinery is in [`crate::cache::radiance`].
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
//! (`path::BrdfStrategy::None`); with one, the BRDF ray stays for its MIS. Vertices that are not cached
//! (sharp materials, other textures, a cache miss, depth > 2) are path traced with
//! BRDF importance sampling; their continuation reaches depth 2, where the
//! depth-2 records placed by the overture's probes serve it.
//!
//! Which materials are cached: those whose BRDF table meets the band
//! tolerance, plus those the band pilot ([`crate::cache::pilot`]) finds
//! would err less from n-band records than path traced, measured on the
//! scene before the overture (`--pilot`).
//!
//! Bias: interpolation only — each record's gather has the depth budget of
//! its vertex, so the cache converges to the path tracer as records densify.
//!
//! # Vertex splitting
//! Where the cache serves a camera vertex fully (a Table material) the
//! pixel estimate's variance is the direct light's and the antialiasing's;
//! where it does not (path-traced materials, the specular remainder of a
//! Lambertian split, a miss) the BRDF-sampled continuation dominates it, and
//! a whole camera sample is an expensive way to draw another one. Such a
//! vertex is split into k = `--vertex-samples` estimates (light sample and
//! BRDF continuation, each an unbiased estimate of the vertex's reflected
//! radiance), averaged: the vertex's own pair weighted 1/k
//! ([`Split::weight`]), the other k − 1 traced by the hook, each on its
//! own forked sample stream (`Sampler::fork`: stratified across the
//! pixel's samples like the vertex's own pair, and leaving the path's own
//! requests where an unsplit path has them). Splitting is
//! trajectory splitting at the first vertex (Arvo & Kirk 1990, §3); Russian
//! roulette sees the 1/k throughput, so deep segments are not multiplied.
//! Only depth 1 splits (k paths, not k^d). k is `--vertex-samples` for
//! every material, or per material from the splitting pilot
//! ([`crate::cache::splitting`], `--vertex-samples auto`).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

use super::path::{
    continue_path, direct_light, trace_camera, trace_path, BrdfStrategy, PathParams, Split, Vertex,
};
use super::Integrator;
use crate::brdf::hsh_table::{band_report, BandReport, HshBrdfTable};
use crate::brdf::AnyBrdf;
use crate::cache::envelope::LambertianEnvelope;
use crate::cache::pilot::{run_pilot, PilotContext, PilotEstimate};
use crate::cache::radiance::{
    fill_radiance, irradiance, shade_base_clamped, shade_clamped, FillContext, MaterialShading,
    RadianceCache, RadianceFillReport, RadianceLookupCounters, ShadingMode,
};
use crate::cache::radiance_gather::BoundaryTables;
use crate::cache::splitting::{
    choose_vertex_samples, SplitEstimate, SplitPrediction, SplittingReport,
};
use crate::cache::Metric;
use crate::camera::PerspectiveCamera;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::{render, RenderOutput};
use crate::scene::description::Material;
use crate::scene::Scene;
use crate::settings::{RenderSettings, VertexSamples};
use crate::stats::Counters;

/// Final-pass integrator reading a filled cache.
pub struct RadianceCacheIntegrator<'a> {
    pub cache: &'a RadianceCache,
    pub materials: &'a [MaterialShading],
    pub metric: Metric,
    pub params: PathParams,
    pub counters: &'a RadianceLookupCounters,
    /// Estimates k per camera-path vertex whose BRDF (or remainder) the
    /// cache does not serve, per material (module doc, "Vertex splitting");
    /// 1: no split.
    pub vertex_samples: &'a [u32],
}

impl Integrator for RadianceCacheIntegrator<'_> {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb {
        let hook = |v: &Vertex, s: &mut Sampler, c: &mut Counters| self.vertex(scene, v, s, c);
        trace_camera(scene, self.params, ray, sampler, counters, hook)
    }
}

impl RadianceCacheIntegrator<'_> {
    /// The split hook: the cached part of vertex `v` (None: path traced),
    /// plus, at the camera vertex, k − 1 extra estimates of what is path
    /// traced there (k of its material).
    fn vertex(
        &self,
        scene: &Scene,
        v: &Vertex,
        sampler: &mut Sampler,
        counters: &mut Counters,
    ) -> Option<Split> {
        let k = self.vertex_samples[v.hit.material as usize];
        if k <= 1 {
            return self.cached(scene, v);
        }
        self.split_vertex(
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
    /// ends; the splitting pilot's separable form). `extra_estimate(e,
    /// rays)` sees each extra estimate and the rays it took, `deep(v, s)`
    /// each cached vertex of their continuations (throughput `v.beta`
    /// within its estimate) and its cached part.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn split_vertex(
        &self,
        scene: &Scene,
        v: &Vertex,
        extras: u32,
        own: bool,
        sampler: &mut Sampler,
        counters: &mut Counters,
        mut extra_estimate: impl FnMut(Rgb, u64),
        mut deep: impl FnMut(&Vertex, &Split),
    ) -> Option<Split> {
        let cached = self.cached(scene, v);
        let exact = cached.as_ref().is_some_and(|s| s.exact);
        if v.depth != 1 || extras == 0 || exact {
            return cached;
        }
        let mut split = cached.unwrap_or(Split::cached(Rgb::ZERO, Rgb::ZERO, false));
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
    pub(crate) fn cached(&self, scene: &Scene, v: &Vertex) -> Option<Split> {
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
                let mut split = Split::cached(lambertian * irradiance(&lambda), lambertian, exact)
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
                Some(Split::cached(radiance, Rgb::ZERO, true).ending(scene))
            }
        }
    }
}

/// Whether a material's BRDF varies over the surface (then no single table
/// serves it: [`base_textured_shading`] handles a base-colour texture alone).
fn is_textured(m: &Material) -> bool {
    m.base_color_texture.is_some()
        || m.metallic_roughness_texture.is_some()
        || m.specular_texture.is_some()
        || m.specular_color_texture.is_some()
}

/// Whether f_r is zero everywhere (checked on a fixed set of directions).
fn is_black(brdf: &crate::brdf::AnyBrdf) -> bool {
    let dirs =
        [0.05f32, 0.3, 0.6, 0.9, 0.99].map(|z| glam::Vec3::new((1.0 - z * z).sqrt(), 0.0, z));
    let flip = |v: glam::Vec3| glam::Vec3::new(-v.x, v.y, v.z);
    dirs.iter().all(|&wo| {
        dirs.iter()
            .all(|&wi| brdf.eval(wo, wi) == Rgb::ZERO && brdf.eval(wo, flip(wi)) == Rgb::ZERO)
    })
}

/// Per-material shading modes, tables and band counts: each untextured
/// material's band report (16 θo nodes) gives the smallest band count within
/// `tolerance` (or the forced `bands`), baked at that count →
/// [`ShadingMode::Table`] (a metal textured in its base colour alone: the
/// report at the texture's mean colour, two tables,
/// [`MaterialShading::base_table`]); otherwise, if
/// its BRDF has a Lambertian part (checked at normal incidence and 60°) or
/// a lower envelope holding ≥ 10 % of its albedo ([`LambertianEnvelope`]),
/// [`ShadingMode::LambertianSplit`]; else path traced.
pub fn material_shading(
    scene: &Scene,
    tolerance: f64,
    forced_bands: Option<usize>,
) -> Vec<(MaterialShading, Option<BandReport>)> {
    use rayon::prelude::*;
    // Untextured, unbound materials with equal BRDFs share one bake (and its
    // table); the distinct ones are projected in parallel (a scene with many
    // materials spends most of its bake here).
    let brdfs: Vec<_> = scene
        .materials
        .iter()
        .map(|m| m.brdf_at(&scene.textures, glam::Vec2::ZERO))
        .collect();
    let shareable =
        |i: usize| !is_textured(&scene.materials[i]) && scene.materials[i].bound_brdf.is_none();
    let first: Vec<usize> = (0..brdfs.len())
        .map(|i| {
            (0..i)
                .find(|&j| shareable(i) && shareable(j) && brdfs[j] == brdfs[i])
                .unwrap_or(i)
        })
        .collect();
    let distinct: Vec<usize> = (0..brdfs.len()).filter(|&i| first[i] == i).collect();
    let shaded: Vec<(MaterialShading, Option<BandReport>)> = distinct
        .par_iter()
        .map(|&i| {
            let m = &scene.materials[i];
            match base_textured_shading(m, &scene.textures, tolerance, forced_bands) {
                Some(shading) => (shading, None),
                None => shade_material(m, &scene.textures, &brdfs[i], tolerance, forced_bands),
            }
        })
        .collect();
    first
        .iter()
        .map(|f| {
            let k = distinct
                .binary_search(f)
                .expect("first occurrence is distinct");
            shaded[k].clone()
        })
        .collect()
}

/// Whether `brdf` has an analytic Lambertian part (checked at normal
/// incidence and θo = 60°).
fn has_lambertian_part(brdf: &AnyBrdf) -> bool {
    [glam::Vec3::Z, glam::Vec3::new(0.866, 0.0, 0.5)]
        .iter()
        .all(|&wo| brdf.lambertian_part(wo).is_some())
}

/// Table shading of a glTF material without a Lambertian part whose only
/// texture is its base colour ([`MaterialShading::base_table`]), when its
/// BRDF at the texture's mean colour meets `tolerance` (or bands are
/// forced); `None` otherwise (then [`shade_material`] splits it or path
/// traces it).
fn base_textured_shading(
    m: &Material,
    textures: &[crate::scene::texture::Texture],
    tolerance: f64,
    forced_bands: Option<usize>,
) -> Option<MaterialShading> {
    let texture = m.base_color_texture.as_ref()?;
    let other_textures = m.metallic_roughness_texture.is_some()
        || m.specular_texture.is_some()
        || m.specular_color_texture.is_some();
    if other_textures || m.bound_brdf.is_some() {
        return None;
    }
    let with_base = |base: Rgb| {
        let mut plain = m.clone();
        plain.base_color_texture = None;
        plain.base_color = base.extend(m.base_color.w);
        plain.brdf_at(textures, glam::Vec2::ZERO)
    };
    let mean = m.base_color.truncate() * textures[texture.texture as usize].mean().truncate();
    // With a Lambertian part (a dielectric) the split already caches the
    // texel's diffuse light and k continuations sample the rest; measured
    // as good or better than two tables (README, known issues), so only
    // materials the split cannot serve (metals) take the tables.
    let mean_brdf = with_base(mean);
    if has_lambertian_part(&mean_brdf) {
        return None;
    }
    let report = band_report(&mean_brdf, tolerance);
    let bands = forced_bands
        .or(report.chosen)?
        .clamp(2, crate::hsh::MAX_BANDS);
    let black = HshBrdfTable::bake_reported(&with_base(Rgb::ZERO), bands, &report);
    let white = HshBrdfTable::bake_reported(&with_base(Rgb::ONE), bands, &report);
    if black.is_tabulated_in_theta_only() != white.is_tabulated_in_theta_only() {
        // Not expected of the glTF BRDF; no table pair then, not a panic.
        return None;
    }
    Some(MaterialShading {
        mode: ShadingMode::Table,
        base_table: Some(Arc::new(white.difference(&black))),
        table: Some(Arc::new(black)),
        bands,
        error: report.error(bands),
        envelope: None,
    })
}

/// [`material_shading`] of one material whose BRDF (at uv 0) is `brdf`, and
/// its band report when the tolerance rejects it (a candidate of the band
/// pilot, [`crate::cache::pilot`]).
fn shade_material(
    m: &Material,
    textures: &[crate::scene::texture::Texture],
    brdf: &crate::brdf::AnyBrdf,
    tolerance: f64,
    forced_bands: Option<usize>,
) -> (MaterialShading, Option<BandReport>) {
    let max = crate::hsh::MAX_BANDS;
    let textured = is_textured(m);
    if !textured && is_black(brdf) {
        // f_r = 0 (e.g. an emitter's black base): nothing to cache.
        return (MaterialShading::default(), None);
    }
    // A textured material splits if any texel has a Lambertian part (on a
    // 32 × 32 grid over [0, 1)² in uv): each hit then caches its own texel's
    // part, or is path traced where it has none (a metal texel).
    let has_lambertian = if textured {
        (0..32 * 32).any(|k| {
            let uv = (glam::Vec2::new((k % 32) as f32, (k / 32) as f32) + 0.5) / 32.0;
            has_lambertian_part(&m.brdf_at(textures, uv))
        })
    } else {
        has_lambertian_part(brdf)
    };
    // Not cacheable: an analytic Lambertian part, else (untextured) the
    // tabulated lower envelope, else path traced.
    let split_or_path = |error: f64| {
        let envelope = (!has_lambertian && !textured)
            .then(|| LambertianEnvelope::compute(brdf))
            .flatten();
        let split = has_lambertian || envelope.is_some();
        MaterialShading {
            mode: if split {
                ShadingMode::LambertianSplit
            } else {
                ShadingMode::PathTraced
            },
            table: None,
            base_table: None,
            bands: if split { 2 } else { 0 },
            error,
            envelope,
        }
    };
    if textured {
        return (split_or_path(f64::NAN), None);
    }
    // A BRDF-library binding brings its baked table (band choice made by
    // the library at the entry's tolerance) or none (not cacheable).
    if m.bound_brdf.is_some() && forced_bands.is_none() {
        let shading = match &m.bound_table {
            Some(t) => MaterialShading {
                mode: ShadingMode::Table,
                table: Some(t.clone()),
                base_table: None,
                bands: t.bands(),
                error: t.band_report(tolerance).error(t.bands()),
                envelope: None,
            },
            None => split_or_path(f64::NAN),
        };
        return (shading, None);
    }
    // Band choice from the coarse report, then one bake at that count.
    let report = band_report(brdf, tolerance);
    match forced_bands.or(report.chosen) {
        Some(n) => (table_shading(brdf, n, &report), None),
        None => (split_or_path(report.error(max)), Some(report)),
    }
}

/// Table shading of `brdf` at `bands` (clamped to 2..=10) from its report.
fn table_shading(
    brdf: &crate::brdf::AnyBrdf,
    bands: usize,
    report: &BandReport,
) -> MaterialShading {
    let n = bands.clamp(2, crate::hsh::MAX_BANDS);
    MaterialShading {
        mode: ShadingMode::Table,
        table: Some(Arc::new(HshBrdfTable::bake_reported(brdf, n, report))),
        base_table: None,
        bands: n,
        error: report.error(n),
        envelope: None,
    }
}

/// What the radiance cache did during a render (stats JSON, debug view).
#[derive(Debug)]
pub struct RadianceCacheReport {
    pub cache: RadianceCache,
    pub fill: RadianceFillReport,
    pub materials: Vec<(String, MaterialShadingSummary)>,
    pub lookups: u64,
    pub hits: u64,
    pub negative_clamps: u64,
    /// Mean (Σw)²/Σw² of camera-vertex Table lookups per band count.
    pub effective_records: Vec<(usize, f64)>,
    pub bake_seconds: f64,
    pub pilot_seconds: f64,
    pub overture_seconds: f64,
    /// The splitting pilot's (`cache::splitting`).
    pub split_seconds: f64,
    /// Its model's prediction (`--vertex-samples auto`).
    pub split_prediction: Option<SplitPrediction>,
    pub final_seconds: f64,
}

/// Per-material summary for the stats.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MaterialShadingSummary {
    pub mode: ShadingMode,
    /// 0: path traced.
    pub bands: usize,
    pub projection_error: f64,
    /// π c(0) / albedo(0) of the lower envelope a Lambertian split caches
    /// (absent: no envelope; an analytic part or none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envelope_albedo_fraction: Option<f32>,
    /// The band pilot's measurement (candidates with pilot sites only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pilot: Option<PilotEstimate>,
    /// Estimates per camera vertex the cache does not serve (k).
    pub vertex_samples: u32,
    /// The splitting pilot's measurement (materials it saw split).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub splitting: Option<SplitEstimate>,
}

impl RadianceCacheReport {
    pub fn to_json(&self) -> serde_json::Value {
        let records = self.cache.records.len();
        let lookups = self.lookups + self.fill.lookups;
        let hits = self.hits + self.fill.hits;
        let per_bands: serde_json::Map<String, serde_json::Value> = self
            .cache
            .records_per_bands()
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(|(b, &c)| (b.to_string(), c.into()))
            .collect();
        let depth2 = self.cache.records.iter().filter(|r| r.depth == 2).count();
        serde_json::json!({
            "records": records,
            "rotation": self.cache.rotation,
            "records_per_bands": per_bands,
            "records_depth_2": depth2,
            "gather_rays": self.fill.gather_rays,
            "gather_rays_per_record": self.fill.gather_rays as f64 / records.max(1) as f64,
            "overture_rays": self.fill.counters.rays,
            "overture_shadow_rays": self.fill.counters.shadow_rays,
            "lookups": lookups,
            "lookup_hit_rate": hits as f64 / lookups.max(1) as f64,
            "final_lookups": self.lookups,
            "final_hit_rate": self.hits as f64 / self.lookups.max(1) as f64,
            "negative_radiance_clamps": self.negative_clamps,
            "lookup_effective_records": self
                .effective_records
                .iter()
                .map(|(b, n)| (b.to_string(), serde_json::Value::from(*n)))
                .collect::<serde_json::Map<_, _>>(),
            "overture_spacings": self.fill.spacings,
            "records_per_pass": self.fill.pass_records,
            "seconds_per_pass": self.fill.pass_seconds,
            "seconds_merge": self.fill.merge_seconds,
            "seconds_bake": self.bake_seconds,
            "seconds_pilot": self.pilot_seconds,
            "seconds_overture": self.overture_seconds,
            "seconds_split_pilot": self.split_seconds,
            "split_pilot_prediction": self.split_prediction,
            "seconds_final_pass": self.final_seconds,
            "neighbour_clamped": self.fill.neighbour_clamped,
            "gradient_limited": self.fill.gradient_limited,
            "slot_records": self.fill.slot_records,
            "cache_memory_bytes": self.cache.memory_bytes(),
            "materials": self.materials.iter().map(|(n, s)| {
                let mut m = serde_json::json!({ "name": n });
                if let (Some(m), serde_json::Value::Object(s)) = (m.as_object_mut(), serde_json::json!(s)) {
                    m.extend(s);
                }
                m
            }).collect::<Vec<_>>(),
        })
    }
}

/// Bake tables, fill the cache, render the final pass.
pub fn render_radiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> (RenderOutput, RadianceCacheReport) {
    let params = PathParams {
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
    };
    let rc = &settings.radiance;
    let start = Instant::now();
    let shaded = material_shading(scene, rc.tolerance, rc.bands);
    let bake_seconds = start.elapsed().as_secs_f64();
    // The band pilot: materials the tolerance rejects, cached where the
    // scene shows records err less than path tracing them.
    let start = Instant::now();
    let (gather_theta, gather_phi) = (rc.gather_theta as usize, rc.gather_phi as usize);
    let candidates: Vec<bool> = shaded
        .iter()
        .map(|(_, r)| rc.pilot && r.is_some())
        .collect();
    let mut pilot_counters = Counters::default();
    let mut materials: Vec<MaterialShading> = shaded.iter().map(|(m, _)| m.clone()).collect();
    let pilot = if candidates.iter().any(|&c| c) {
        let ctx = PilotContext {
            scene,
            camera,
            settings,
            params,
            strata: (gather_theta, gather_phi),
            vertex_samples: rc.vertex_samples.fixed_or_default(),
        };
        let estimates = run_pilot(&ctx, &materials, &candidates, &mut pilot_counters);
        let brdf = |i: usize| scene.materials[i].brdf_at(&scene.textures, glam::Vec2::ZERO);
        let chosen: Vec<(usize, usize)> = estimates
            .iter()
            .enumerate()
            .filter_map(|(i, e)| Some((i, e.as_ref()?.bands?)))
            .collect();
        use rayon::prelude::*;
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
        estimates
    } else {
        vec![None; materials.len()]
    };
    let pilot_seconds = start.elapsed().as_secs_f64();
    // Gather tables for the largest band count any material's records use.
    let start = Instant::now();
    let max_bands = materials.iter().map(|m| m.bands).max().unwrap_or(2).max(2);
    let tables = BoundaryTables::hsh(gather_theta, gather_phi, max_bands);
    let bake_seconds = bake_seconds + start.elapsed().as_secs_f64();
    let start = Instant::now();
    let ctx = FillContext {
        scene,
        camera,
        settings,
        params,
        materials: &materials,
        tables: &tables,
        probes: rc.probes,
    };
    let (cache, fill) = fill_radiance(&ctx);
    let overture_seconds = start.elapsed().as_secs_f64();
    let c = &settings.cache;
    let counters = RadianceLookupCounters::default();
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
    // The splitting pilot (`--vertex-samples auto`): k per material.
    let start = Instant::now();
    let mut split_counters = Counters::default();
    let splitting = match rc.vertex_samples {
        VertexSamples::Auto => {
            let spent = |c: &Counters| c.rays + c.shadow_rays;
            let fixed_rays = spent(&fill.counters) + spent(&pilot_counters);
            // Its lookups are not the final pass's (stats).
            let pilot_lookups = RadianceLookupCounters::default();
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
                &mut split_counters,
            )
        }
        VertexSamples::Fixed(_) => SplittingReport::default(),
    };
    if !splitting.vertex_samples.is_empty() {
        integrator.vertex_samples = &splitting.vertex_samples;
    }
    let split_seconds = start.elapsed().as_secs_f64();
    let mut out = render(scene, camera, settings, &integrator, show_progress);
    let final_seconds = out.seconds;
    out.seconds += bake_seconds + pilot_seconds + overture_seconds + split_seconds;
    let mut overture = fill.counters;
    overture.samples = 0;
    overture.camera_rays = 0;
    out.counters.merge(&overture);
    out.counters.merge(&pilot_counters);
    out.counters.merge(&split_counters);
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
                        splitting: splitting.estimates.get(i).cloned().flatten(),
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
        split_seconds,
        split_prediction: splitting.predicted.clone(),
        final_seconds,
        cache,
    };
    (out, report)
}
