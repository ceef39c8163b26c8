//! The caches' data structures and their maths — records, stores, lookups,
//! the hemisphere gather and the filling passes — for the irradiance cache
//! (Ward et al. 1988) and the HSH radiance cache (Křivánek et al. 2005).
//! Nothing here knows an integrator: a gather receives the radiance a ray
//! brings through the estimator the integrator hands it (Mitsuba 0.6's
//! `irrcache` split), and which material is cached how is the integrators'
//! policy (`integrators::radiance_cache::materials`).
//!
//! # References
//! - G. J. Ward, F. M. Rubinstein, R. D. Clear, "A Ray Tracing Solution for
//!   Diffuse Interreflection", SIGGRAPH 1988.
//! - G. J. Ward, P. S. Heckbert, "Irradiance Gradients", EGWR 1992.
//! - E. Tabellion, A. Lamorlette, "An Approximate Global Illumination System
//!   for Computer Generated Films", SIGGRAPH 2004.
//! - J. Křivánek, K. Bouatouch, S. Pattanaik, J. Žára, "Making Radiance and
//!   Irradiance Caching Practical: Adaptive Caching and Neighbor Clamping",
//!   EGSR 2006.
//! - J. Křivánek, P. Gautron, S. Pattanaik, K. Bouatouch, "Radiance Caching
//!   for Efficient Global Illumination Computation", IEEE TVCG 11(5), 2005.
//!
//! # Components
//! | file | owns |
//! |---|---|
//! | `hemisphere.rs` | the M×N cosine-stratified gather both caches share: per-cell radiance (from the integrator's estimator), hit distances, radius distances, horizon occluders |
//! | `radius.rs` | the one validity-radius rule: ½ min hit → gradient limit → glossy scale → pixel-footprint clamp |
//! | `irradiance.rs` | irradiance records, their store and lookup, E and Ward–Heckbert gradients from the strata, the overture work per pixel |
//! | `radiance_gather.rs` | HSH projection of the strata, translational and rotational gradients (boundary tables for any basis) |
//! | `radiance.rs` | radiance records, their store, interpolation with rotation, the overture work per pixel and depth-2 site |
//! | `weights.rs` | Ward and Tabellion–Lamorlette error metrics, behind test |
//! | `index.rs` | BVH over validity spheres, lock-free reads |
//! | `overture.rs` | the filling passes, generic over the record type: deterministic tile-order merge, neighbour clamping, slot probes, pixel footprints |
//! | `counters.rs` | the final passes' lookup counters |
//! | `envelope.rs` | lower envelope c(θo) = min f_r: the split of BRDFs without an analytic Lambertian part |
//! | `debug.rs` | record-placement view |
//! | `file.rs` | cache files (`.rcache`): the versioned, checksummed binary format, atomic writes, checked reads |
//!
//! Design, phases and their costs: `docs/radiance-cache.md`.

pub mod counters;
pub mod debug;
pub mod envelope;
pub mod file;
pub mod hemisphere;
pub mod index;
pub mod irradiance;
pub mod overture;
pub mod radiance;
pub mod radiance_gather;
pub mod radius;
pub mod temporal;
pub mod weights;

pub use counters::LookupCounters;
pub use index::SphereIndex;
pub use irradiance::{IrradianceCache, IrradianceRecord};
pub use weights::Metric;

/// Σ w below this is a miss (TL weights are in (0, 1]; Ward's ≥ κ).
pub const MIN_WEIGHT: f32 = 1e-4;
