//! The reference path tracer (`--integrator path`): [`trace_path`](crate::transport::trace_path)
//! with no per-vertex hook, from every camera ray (Veach 1997; pbrt-v4's
//! `PathIntegrator`, Mitsuba 3's `path`, the renderer it is validated against).
//! The estimator and its conventions live in [`crate::transport`].

use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::Sampler;
use crate::render::Integrator;
use crate::scene::Scene;
use crate::stats::Counters;
use crate::transport::{trace_uncached, PathParams, PathState};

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
        trace_uncached(
            scene,
            params,
            ray,
            PathState::camera(ray.origin),
            sampler,
            counters,
        )
        .0
    }
}
