//! Integrators. Dispatch happens once: [`IntegratorKind`] picks a monomorphic
//! `render::<I>()` in [`render_with`]; inside, everything is static.
//!
//! - `path`: the reference path tracer (NEE + MIS, Russian roulette).
//! - `irradiance_cache`: irradiance caching with gradients (diffuse baseline).

pub mod irradiance_cache;
pub mod path;

use crate::camera::PerspectiveCamera;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::{render, RenderOutput};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Counters;

/// Estimates the radiance arriving along a camera ray.
pub trait Integrator: Sync {
    /// Radiance along `ray` (one sample); `sampler` is this pixel sample's stream.
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut Sampler, counters: &mut Counters) -> Rgb;
}

/// The integrators selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Reference path tracer: next-event estimation with MIS, Russian roulette.
    #[default]
    Path,
    /// Irradiance cache with Ward–Heckbert gradients (diffuse indirect from records).
    IrradianceCache,
}

impl IntegratorKind {
    /// CLI name.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Path => "path",
            IntegratorKind::IrradianceCache => "irradiance-cache",
        }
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
) -> (RenderOutput, Option<irradiance_cache::CacheReport>) {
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
            (out, Some(report))
        }
    }
}
