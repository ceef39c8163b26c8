//! The irradiance-cache integrator (`--integrator irradiance-cache`): the
//! diffuse baseline of Ward et al. (1988) with Ward–Heckbert gradients and the
//! Tabellion–Lamorlette metric; the machinery lives in [`crate::cache`].
//!
//! Per pixel sample: the camera-ray vertex gets emission and direct light by
//! NEE + MIS exactly as in the path tracer; if its BRDF has a Lambertian part
//! k(wo)·ρ/π (see `cache`), that part's indirect light is k ρ/π · E from the
//! cache and the BRDF-sampled continuation carries only the remainder
//! f_r − k ρ/π (lobes chosen by what is left, `path::BrdfStrategy`); when f_r
//! is exactly Lambertian and there is no environment light the path ends
//! there and the light sample carries all direct light; every other vertex (and a final-pass cache miss) is path traced.
//! Before the final pass the overture passes fill the cache
//! ([`crate::cache::overture`]); the final pass only reads it.

use std::sync::atomic::Ordering;
use std::time::Instant;

use super::path::{trace_camera, PathParams, Split, Vertex};
use crate::cache::overture::{fill, FillReport};
use crate::cache::{IrradianceCache, LookupCounters, Metric};
use crate::camera::PerspectiveCamera;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::{render, RenderOutput};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Counters;

use super::Integrator;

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
            Some(Split::cached(lambertian * e?, lambertian, exact).ending(scene))
        };
        trace_camera(scene, self.params, ray, sampler, counters, hook)
    }
}

/// What the cache did during a render (stats JSON, debug view).
#[derive(Debug)]
pub struct CacheReport {
    pub cache: IrradianceCache,
    pub fill: FillReport,
    /// Final-pass lookups and hits.
    pub lookups: u64,
    pub hits: u64,
    /// Seconds of the overture passes and of the final pass.
    pub overture_seconds: f64,
    pub final_seconds: f64,
}

impl CacheReport {
    /// Stats JSON fields.
    pub fn to_json(&self) -> serde_json::Value {
        let records = self.cache.records.len();
        let lookups = self.lookups + self.fill.lookups;
        let hits = self.hits + self.fill.hits;
        serde_json::json!({
            "records": records,
            "gather_rays": self.fill.gather_rays,
            "gather_rays_per_record": self.fill.gather_rays as f64 / records.max(1) as f64,
            "overture_rays": self.fill.counters.rays,
            "overture_shadow_rays": self.fill.counters.shadow_rays,
            "lookups": lookups,
            "lookup_hit_rate": hits as f64 / lookups.max(1) as f64,
            "final_lookups": self.lookups,
            "final_hit_rate": self.hits as f64 / self.lookups.max(1) as f64,
            "overture_lookups": self.fill.lookups,
            "overture_hit_rate": self.fill.hits as f64 / self.fill.lookups.max(1) as f64,
            "overture_spacings": self.fill.spacings,
            "records_per_pass": self.fill.pass_records,
            "seconds_per_pass": self.fill.pass_seconds,
            "seconds_merge": self.fill.merge_seconds,
            "seconds_overture": self.overture_seconds,
            "seconds_final_pass": self.final_seconds,
            "neighbour_clamped": self.fill.neighbour_clamped,
            "gradient_limited": self.fill.gradient_limited,
            "slot_records": self.fill.slot_records,
            "cache_memory_bytes": self.cache.memory_bytes(),
            "record_bytes": std::mem::size_of::<crate::cache::IrradianceRecord>(),
        })
    }
}

/// Overture passes, then the final pass. The output's `seconds` covers both
/// and its counters include the overture's rays.
pub fn render_irradiance_cache(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> (RenderOutput, CacheReport) {
    let params = PathParams {
        max_depth: settings.max_depth,
        rr_depth: settings.rr_depth,
    };
    let start = Instant::now();
    let (cache, fill_report) = fill(scene, camera, settings, params);
    let overture_seconds = start.elapsed().as_secs_f64();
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
    let mut out = render(scene, camera, settings, &integrator, show_progress);
    let final_seconds = out.seconds;
    out.seconds += overture_seconds;
    let mut overture = fill_report.counters;
    overture.samples = 0;
    overture.camera_rays = 0;
    out.counters.merge(&overture);
    let report = CacheReport {
        fill: fill_report,
        lookups: lookups.lookups.load(Ordering::Relaxed),
        hits: lookups.hits.load(Ordering::Relaxed),
        overture_seconds,
        final_seconds,
        cache,
    };
    (out, report)
}
