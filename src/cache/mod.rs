//! Irradiance caching with gradients — the cache machinery and the diffuse
//! baseline (`--integrator irradiance-cache`). The HSH radiance cache reuses
//! the gather, record layout, index, weights and overture.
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
//!
//! # Components
//! | file | owns |
//! |---|---|
//! | `gather.rs` | M×N cosine-stratified gather: E, ∇_t E, ∇_r E, hit distances |
//! | `record.rs` | [`IrradianceRecord`] and its first-order extrapolation |
//! | `weights.rs` | Ward and Tabellion–Lamorlette error metrics, behind test |
//! | `index.rs` | BVH over validity spheres, lock-free reads |
//! | `overture.rs` | filling passes, radius clamps, deterministic merge, neighbour clamping |
//! | `debug.rs` | record-placement view |
//! | `pilot.rs` | the radiance cache's band pilot: caches materials beyond the BRDF tolerance where the scene shows n-band records err less than path tracing |
//! | `envelope.rs` | lower envelope c(θo) = min f_r: the radiance cache's split of BRDFs without an analytic Lambertian part |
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

pub mod debug;
pub mod envelope;
pub mod gather;
pub mod index;
pub mod overture;
pub mod pilot;
pub mod radiance;
pub mod radiance_gather;
pub mod record;
pub mod splitting;
pub mod weights;

use std::sync::atomic::{AtomicU64, Ordering};

use glam::Vec3;

use crate::color::Rgb;

pub use index::SphereIndex;
pub use record::IrradianceRecord;
pub use weights::Metric;

/// Lookup counters (atomic: the final pass counts from every thread; sums
/// commute, so the totals do not depend on the thread count).
#[derive(Debug, Default)]
pub struct LookupCounters {
    pub lookups: AtomicU64,
    pub hits: AtomicU64,
}

/// The filled cache: records and their index, read-only during rendering.
#[derive(Debug, Default)]
pub struct IrradianceCache {
    pub records: Vec<IrradianceRecord>,
    pub index: SphereIndex,
    /// Smallest quality the index was built for (spheres of radius R/κ_min).
    pub min_quality: f32,
    pub use_gradients: bool,
}

impl IrradianceCache {
    /// Rebuild the index after records changed.
    pub fn rebuild_index(&mut self, min_quality: f32) {
        self.min_quality = min_quality;
        let centers = self.records.iter().map(|r| r.p).collect();
        let radii = self
            .records
            .iter()
            .map(|r| r.radius / min_quality)
            .collect();
        self.index = SphereIndex::build(centers, radii);
    }

    /// Σ w_i E_i(p, n) and Σ w_i over the valid records (no allocation, no lock).
    #[inline]
    pub fn accumulate(&self, p: Vec3, n: Vec3, metric: &Metric) -> (Rgb, f32) {
        debug_assert!(metric.quality >= self.min_quality * 0.999);
        let (mut sum, mut weight) = (Rgb::ZERO, 0.0f32);
        self.index.for_each_overlapping(p, 0.0, |i| {
            let r = &self.records[i as usize];
            if let Some(w) = metric.weight(r, p, n) {
                sum += w * r.extrapolate(p, n, self.use_gradients);
                weight += w;
            }
        });
        (sum, weight)
    }

    /// Interpolated irradiance at (p, n), or `None` on a miss.
    #[inline]
    pub fn lookup(&self, p: Vec3, n: Vec3, metric: &Metric) -> Option<Rgb> {
        let (sum, weight) = self.accumulate(p, n, metric);
        (weight > MIN_WEIGHT).then(|| sum / weight)
    }

    /// Bytes held by records and index.
    pub fn memory_bytes(&self) -> usize {
        self.records.len() * std::mem::size_of::<IrradianceRecord>() + self.index.memory_bytes()
    }
}

/// Σ w below this is a miss (TL weights are in (0, 1]; Ward's ≥ κ).
pub const MIN_WEIGHT: f32 = 1e-4;

impl LookupCounters {
    #[inline]
    pub fn count(&self, hit: bool) {
        self.lookups.fetch_add(1, Ordering::Relaxed);
        if hit {
            self.hits.fetch_add(1, Ordering::Relaxed);
        }
    }
}
