//! Integrators. Dispatch happens once: [`IntegratorKind`] picks a monomorphic
//! `render::<I>()` in [`render_with`]; inside, everything is static.
//!
//! - `path`: the reference path tracer (NEE + MIS, Russian roulette).
//! - `irradiance_cache`: irradiance caching with gradients (diffuse baseline).
//! - `radiance_cache`: HSH radiance caching (glossy and diffuse indirect).

pub mod cache_file;
pub mod irradiance_cache;
pub mod path;
pub mod radiance_cache;

use crate::cache::hemisphere::GatherRay;
use crate::color::Rgb;
use crate::math::Sampler;
use crate::render::{render, RenderOutput};
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{IntegratorKind, RenderSettings};
use crate::stats::Counters;
use crate::transport::{trace_uncached, PathParams, PathState};

/// The radiance a cache gather ray brings (the cache's estimator, handed to
/// its gathers): the path tracer's estimate of what is reflected at the
/// ray's hit, with the depth budget left past the gathering vertex.
pub fn gather_estimator(
    scene: &Scene,
    params: PathParams,
) -> impl Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync + '_ {
    move |g: &GatherRay, sampler: &mut Sampler, counters: &mut Counters| {
        let state = PathState::gather(g.from, g.depth);
        trace_uncached(scene, params, g.ray, state, sampler, counters)
    }
}

/// Render `scene` with the integrator the settings name.
pub fn render_with(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> RenderOutput {
    render_with_report(scene, camera, settings, show_progress).0
}

/// [`render_with`], also returning the cache's report for caching integrators.
pub fn render_with_report(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    show_progress: bool,
) -> (RenderOutput, Option<CacheReport>) {
    match settings.integrator {
        IntegratorKind::Path => {
            let integrator = path::PathIntegrator {
                max_depth: settings.max_depth,
                rr_depth: settings.rr_depth,
            };
            let out = render(scene, camera, settings, &integrator, show_progress);
            (out, None)
        }
        IntegratorKind::IrradianceCache => {
            let (out, report) =
                irradiance_cache::render_irradiance_cache(scene, camera, settings, show_progress);
            (out, Some(CacheReport::Irradiance(Box::new(report))))
        }
        IntegratorKind::RadianceCache => {
            let (out, report) =
                radiance_cache::render_radiance_cache(scene, camera, settings, show_progress);
            (out, Some(CacheReport::Radiance(Box::new(report))))
        }
    }
}

/// A frame of a temporal sequence (`cache/temporal.rs`): the motion since the
/// previous frame (with a carried cache), the refresh share, and whether the
/// camera view is the previous frame's.
#[derive(Default)]
pub struct TemporalStep {
    pub motion: Option<crate::cache::temporal::Motion>,
    pub refresh: f32,
    pub same_view: bool,
}

/// What a caching integrator reports.
#[derive(Debug)]
pub enum CacheReport {
    Irradiance(Box<irradiance_cache::IrradianceCacheReport>),
    Radiance(Box<radiance_cache::RadianceCacheReport>),
}

impl CacheReport {
    /// Stats JSON fields.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            CacheReport::Irradiance(r) => r.to_json(),
            CacheReport::Radiance(r) => r.to_json(),
        }
    }

    /// Record marks for the placement view.
    pub fn marks(&self) -> Vec<crate::cache::debug::RecordMark> {
        use crate::cache::debug::RecordMark;
        match self {
            CacheReport::Irradiance(r) => r
                .cache
                .records
                .iter()
                .map(|r| RecordMark {
                    pixel: r.pixel,
                    pass: r.pass,
                    radius_pixels: r.radius / r.pixel_footprint.max(1e-12),
                })
                .collect(),
            CacheReport::Radiance(r) => r
                .cache
                .records
                .iter()
                .filter(|r| r.depth == 1)
                .map(|r| RecordMark {
                    pixel: r.pixel,
                    pass: r.pass,
                    radius_pixels: r.radius / r.pixel_footprint.max(1e-12),
                })
                .collect(),
        }
    }

    /// The irradiance cache's report, if that is what this is.
    pub fn into_irradiance(self) -> Option<irradiance_cache::IrradianceCacheReport> {
        match self {
            CacheReport::Irradiance(r) => Some(*r),
            CacheReport::Radiance(_) => None,
        }
    }

    /// The radiance cache's report, if that is what this is.
    pub fn into_radiance(self) -> Option<radiance_cache::RadianceCacheReport> {
        match self {
            CacheReport::Radiance(r) => Some(*r),
            CacheReport::Irradiance(_) => None,
        }
    }
}
