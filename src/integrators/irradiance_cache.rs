//! The irradiance-cache integrator (`--integrator irradiance-cache`): the
//! diffuse baseline of Ward et al. (1988) with Ward–Heckbert gradients and the
//! Tabellion–Lamorlette metric; the machinery lives in [`crate::cache`].
//!
//! Per pixel sample: the camera-ray vertex gets emission and direct light by
//! NEE + MIS exactly as in the path tracer; if its BRDF has a Lambertian part
//! k(wo)·ρ/π (see `cache`), that part's indirect light is k ρ/π · E from the
//! cache and the BRDF-sampled continuation carries only the remainder
//! f_r − k ρ/π (lobes chosen by what is left, `transport::BrdfStrategy`); when f_r
//! is exactly Lambertian and there is no environment light the path ends
//! there and the light sample carries all direct light; every other vertex (and a final-pass cache miss) is path traced.
//! Before the final pass the overture passes fill the cache
//! ([`crate::cache::overture`]); the final pass only reads it.
//!
//! # What is cached, and why this split is exact
//! The cache is used only at the vertex found by the camera ray (depth 1),
//! so a record's gather has exactly the depth budget the path tracer has at
//! that vertex (max_depth − 1 further segments) and the footprint comes from
//! the camera. Deeper vertices, and vertices without a Lambertian part, are
//! path traced.
//!
//! At that vertex f_r splits exactly into the Lambertian part each model
//! declares and a non-negative rest, `f_r(wo, wi) = k(wo)·ρ/π + f_rem(wo, wi)`
//! ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part); the
//! glTF dielectric's split is derived in `brdf/gltf_pbr.rs`, "Lambertian part").
//! The integrator shades
//! `L_o = Le + NEE(f_r) + k ρ/π · E_cached + ∫ f_rem L_indirect cos`, the last
//! term by continuing the BRDF-sampled path with throughput f_rem cos/pdf (the
//! same ray also finds emitters for MIS with the full f_r). The only
//! approximation left is the cache's interpolation of E; where the part is all
//! of f_r (the glTF walls of the default scene: specular 0, metallic 0, k = 1)
//! f_rem = 0, and nothing but the direct-light MIS ray is traced.
//!
//! # Cost per phase, data sizes
//! See the closing benchmark in the repository's notes; the stats JSON of a
//! render reports records, gather rays, lookups, hit rate, seconds per
//! overture pass and of the final pass, and the cache's memory. A record is
//! `size_of::<IrradianceRecord>()` bytes (position, normal, E, 2 × 3 gradient
//! vectors, radius, footprint, creating pixel and pass); the index adds
//! ~40 bytes per record.
//!
//! # Known issues
//! - Glossy and mirror reflections of diffuse walls are path traced (no cache
//!   at depth > 1), which is exact but slow on glossy scenes.
//! - Final-pass misses (rare after the quality adjustment) fall back to path
//!   tracing the indirect light of that sample: unbiased, but noisy pixels.
//! - The behind test is relaxed by 5 % of R for curved surfaces; thin features
//!   missed by all gather rays are caught by the overture's slot probe and
//!   neighbour clamping (`overture.rs`), not in the final pass.
//! - Gather noise is frozen into the records: it shows as low-frequency blotches,
//!   not as pixel noise, and does not average out with more spp.

use std::time::Instant;

use crate::cache::irradiance::{extend, fill, refresh_irradiance};
use crate::cache::overture::{FillReport, FinalPassStats, PassPlan};
use crate::cache::temporal::{StoredStrata, TemporalReport};
use crate::cache::{IrradianceCache, LookupCounters, Metric};
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::{render, Integrator, RenderOutput};
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Counters;
use crate::transport::{trace_camera, CachedPart, PathParams, Vertex};

/// Final-pass integrator reading a filled cache.
pub struct IrradianceCacheIntegrator<'a> {
    pub cache: &'a IrradianceCache,
    /// Metric with the post-overture quality κ × adjustment.
    pub metric: Metric,
    pub params: PathParams,
    pub lookups: &'a LookupCounters,
}

impl Integrator for IrradianceCacheIntegrator<'_> {
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb {
        let hook = |v: &Vertex, _: &mut Sampler, _: &mut Counters| {
            if v.depth != 1 {
                return None;
            }
            let (lambertian, exact) = v.brdf.lambertian_part(v.wo)?;
            let e = self.cache.lookup(v.hit.p, v.frame.n, &self.metric);
            self.lookups.count(e.is_some());
            Some(CachedPart::cached(lambertian * e?, lambertian, exact).ending(scene))
        };
        trace_camera(scene, self.params, ray, sampler, counters, hook)
    }
}

/// What the irradiance cache did during a render (stats JSON, debug view).
#[derive(Debug)]
pub struct IrradianceCacheReport {
    pub cache: IrradianceCache,
    pub fill: FillReport,
    /// Final-pass lookups and hits.
    pub lookups: u64,
    pub hits: u64,
    /// Seconds of the overture passes and of the final pass.
    pub overture_seconds: f64,
    pub final_seconds: f64,
    /// Rays spent filling, cumulated over the cache files it started from.
    pub fill_rays: u64,
    /// The temporal update of a carried cache (`cache/temporal.rs`).
    pub temporal: Option<TemporalReport>,
    /// Whether every overture pass of this view is merged.
    pub overture_complete: bool,
}

impl IrradianceCacheReport {
    /// Stats JSON fields.
    pub fn to_json(&self) -> serde_json::Value {
        let last = FinalPassStats {
            lookups: self.lookups,
            hits: self.hits,
            seconds: self.final_seconds,
        };
        let mut map = self.fill.stats_json(
            self.cache.records.len(),
            self.cache.memory_bytes(),
            self.overture_seconds,
            last,
        );
        map.insert(
            "record_bytes".into(),
            std::mem::size_of::<crate::cache::IrradianceRecord>().into(),
        );
        if let Some(t) = &self.temporal {
            map.insert("temporal".into(), t.to_json());
        }
        serde_json::Value::Object(map)
    }
}

/// Overture passes, then the final pass. The output's `seconds` covers both
/// and its counters include the overture's rays.
pub fn render_irradiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> (RenderOutput, IrradianceCacheReport) {
    let plan = PassPlan::all(settings);
    let (out, report) = run_irradiance_cache(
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

/// [`render_irradiance_cache`] from a cache file's records `input` (and the
/// rays their fill spent), running
/// the overture passes `plan` only (none: the file covers the view; a share:
/// one process's part of a distributed pass, returned as the report's
/// cache), and the final pass when `final_pass`. With `temporal` the cache
/// keeps its records' cells and a carried `input` is refreshed first
/// ([`refresh_irradiance`]; the overture is skipped when the view is the
/// previous frame's and no record was dropped or shrank).
#[allow(clippy::too_many_arguments)]
pub fn run_irradiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
    input: Option<(IrradianceCache, u64)>,
    plan: &PassPlan,
    final_pass: bool,
    temporal: Option<super::TemporalStep>,
) -> (Option<RenderOutput>, IrradianceCacheReport) {
    let params = PathParams {
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
    };
    let start = Instant::now();
    let estimate = crate::integrators::gather_estimator(scene, params);
    let prior_rays = input.as_ref().map_or(0, |(_, rays)| *rays);
    let mut initial = input.map(|(c, _)| c);
    let mut temporal_report = None;
    let mut skip_overture = false;
    if let Some(step) = &temporal {
        match initial.as_mut() {
            Some(cache) => {
                let r = refresh_irradiance(
                    settings,
                    &estimate,
                    cache,
                    step.motion.as_ref(),
                    step.refresh,
                );
                skip_overture = step.same_view && r.keeps_coverage();
                temporal_report = Some(r);
            }
            None => {
                // The first frame: new records keep their cells.
                let c = &settings.cache;
                initial = Some(IrradianceCache {
                    use_gradients: c.use_gradients,
                    min_quality: c.quality * c.quality_adjustment,
                    strata: StoredStrata::new((c.gather_theta * c.gather_phi) as usize),
                    ..IrradianceCache::default()
                });
            }
        }
    }
    let temporal_seconds = temporal_report.as_ref().map_or(0.0, |r| r.seconds);
    let (cache, fill_report) = match initial {
        Some(cache) if plan.passes.is_empty() || skip_overture => (cache, FillReport::default()),
        Some(cache) => extend(scene, camera, settings, &estimate, cache, plan),
        None if *plan == PassPlan::all(settings) => fill(scene, camera, settings, &estimate),
        None => {
            let c = &settings.cache;
            let empty = IrradianceCache {
                use_gradients: c.use_gradients,
                min_quality: c.quality * c.quality_adjustment,
                ..IrradianceCache::default()
            };
            extend(scene, camera, settings, &estimate, empty, plan)
        }
    };
    let overture_complete =
        plan.share.is_none() && plan.passes.end >= settings.cache.overture_spacings.len();
    let overture_seconds = start.elapsed().as_secs_f64() - temporal_seconds;
    let c = &settings.cache;
    let lookups = LookupCounters::default();
    let integrator = IrradianceCacheIntegrator {
        cache: &cache,
        metric: Metric::new(
            c.metric,
            c.quality * c.quality_adjustment,
            c.max_angle_degrees,
        ),
        params,
        lookups: &lookups,
    };
    let mut out = final_pass.then(|| render(scene, camera, settings, &integrator, show_progress));
    let final_seconds = out.as_ref().map_or(0.0, |o| o.seconds);
    if let Some(out) = &mut out {
        out.seconds += overture_seconds + temporal_seconds;
        let mut overture = fill_report.counters;
        overture.samples = 0;
        overture.camera_rays = 0;
        out.counters.merge(&overture);
        if let Some(t) = &temporal_report {
            out.counters.merge(&t.counters);
        }
    }
    let (final_lookups, final_hits) = lookups.totals();
    let refresh_rays = temporal_report
        .as_ref()
        .map_or(0, |t| t.counters.rays + t.counters.shadow_rays);
    let fill_report_rays =
        prior_rays + fill_report.counters.rays + fill_report.counters.shadow_rays + refresh_rays;
    let report = IrradianceCacheReport {
        fill: fill_report,
        lookups: final_lookups,
        hits: final_hits,
        overture_seconds,
        final_seconds,
        cache,
        fill_rays: fill_report_rays,
        overture_complete,
        temporal: temporal_report,
    };
    (out, report)
}
