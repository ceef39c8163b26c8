//! The stratified hemisphere gather both caches make a record from: one ray
//! per cell of an M × N cosine-stratified grid, its incident radiance and hit
//! distance, and the distance statistics that bound the record's validity
//! radius. What a ray brings is not this module's business: the integrator
//! hands the gather its radiance estimator (Mitsuba 0.6's `irrcache` split:
//! hemisphere sampler and record in the library, the estimator from the
//! integrator plugin).
//!
//! # References
//! - G. J. Ward, F. M. Rubinstein, R. D. Clear, "A Ray Tracing Solution for
//!   Diffuse Interreflection", SIGGRAPH 1988 (stratified hemisphere sampling,
//!   the radius from hit distances).
//! - G. J. Ward, P. S. Heckbert, "Irradiance Gradients", EGWR 1992 (the
//!   cell-boundary model whose terms the caches evaluate from these strata:
//!   [`super::irradiance::irradiance_gradients`] in closed form for cos θ,
//!   [`super::radiance_gather::BoundaryTables`] for any basis).
//!
//! # Conventions
//! Local frame z = shading normal. Row j ∈ 0..M has sin²θ ∈ [j/M, (j+1)/M),
//! column k ∈ 0..N has φ ∈ [2πk/N, 2π(k+1)/N): every cell carries projected
//! solid angle π/(MN). Cell (j, k) is stored at `j · N + k`; its ray is
//! jittered uniformly in projected solid angle by the stream (seed,
//! [`DOMAIN_GATHER`], record key, cell index).

use glam::{Vec2, Vec3};

use crate::color::Rgb;
use crate::geometry::{spawn_ray, Ray};
use crate::math::{Frame, Sampler};
use crate::stats::Counters;

/// Sampler domain of gather rays (the camera uses `render::DOMAIN_CAMERA` = 0).
pub const DOMAIN_GATHER: u32 = 0x6761_7468;

/// Gather rays whose direction is more than this many degrees from the normal
/// do not bound the validity radius (10° above the horizon).
pub const RADIUS_MAX_THETA_DEGREES: f32 = 80.0;

/// Rays this far from the normal feed [`StrataSummary::horizon`].
pub const HORIZON_THETA_DEGREES: f32 = 70.0;

/// Azimuth sectors of [`StrataSummary::horizon`].
pub const HORIZON_SECTORS: usize = 8;

/// Where to gather: a vertex, its shading frame and the grid.
#[derive(Clone, Copy, Debug)]
pub struct HemisphereQuery {
    /// The vertex (world).
    pub p: Vec3,
    pub frame: Frame,
    /// Geometric normal on the frame's side (ray offsetting).
    pub ng: Vec3,
    /// Path depth of the vertex (1 = found by the camera ray).
    pub depth: u32,
    /// Strata in θ (M) and φ (N).
    pub strata: (usize, usize),
    /// Render seed and a key unique to this record (its sampler streams).
    pub seed: u64,
    pub key: u32,
}

/// One gather ray as the estimator sees it.
#[derive(Clone, Copy, Debug)]
pub struct GatherRay {
    /// The gathering vertex (the ray starts at it, offset off the surface).
    pub from: Vec3,
    pub ray: Ray,
    /// Path depth of the gathering vertex.
    pub depth: u32,
}

/// Reusable per-thread buffers: the last gather's radiance and hit distance
/// per cell (`j · N + k`).
#[derive(Default)]
pub struct Strata {
    radiance: Vec<Rgb>,
    distance: Vec<f32>,
}

impl Strata {
    /// Incident radiance per cell.
    pub fn radiance(&self) -> &[Rgb] {
        &self.radiance
    }

    /// First-hit distance per cell (∞ on a miss).
    pub fn distance(&self) -> &[f32] {
        &self.distance
    }
}

/// What bounds a record's validity radius, from one gather's hit distances.
#[derive(Clone, Copy, Debug)]
pub struct StrataSummary {
    /// Minimum hit distance over rays ≤ 80° from the normal (∞ if none hit).
    pub min_distance: f32,
    /// Harmonic mean hit distance over the same rays (∞ if none hit).
    pub harmonic_distance: f32,
    /// Per azimuth sector, the smallest tangent-plane distance t·sin θ of the
    /// near-horizon rays (θ > [`HORIZON_THETA_DEGREES`]): an occluder beside
    /// the record that a lookup must not reach past
    /// ([`super::radiance::RadianceRecord::horizon`]).
    pub horizon: [f32; HORIZON_SECTORS],
}

/// Local direction of cell (j, k) of the M × N cosine-stratified grid at
/// jitter `u`: sin²θ = (j + u.x)/M, φ = 2π(k + u.y)/N.
#[inline]
pub fn stratum_direction((j, k): (usize, usize), (m, n): (usize, usize), u: Vec2) -> Vec3 {
    let sin2 = (j as f32 + u.x) / m as f32;
    let (sin_t, cos_t) = (sin2.sqrt(), (1.0 - sin2).max(0.0).sqrt());
    let phi = std::f32::consts::TAU * (k as f32 + u.y) / n as f32;
    Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

/// Sector ⌊φ / 45°⌋ of a local tangent-plane direction (x, y), φ =
/// atan2(y, x) ∈ [0, 2π), by sign and magnitude comparisons (no atan2:
/// this runs per record per lookup).
#[inline]
pub fn horizon_sector(x: f32, y: f32) -> usize {
    const _: () = assert!(HORIZON_SECTORS == 8);
    // Quadrant q (φ ∈ [qπ/2, (q+1)π/2)) and (u, v) = (x, y) turned back by qπ/2.
    let (q, u, v) = if y >= 0.0 && x > 0.0 {
        (0, x, y)
    } else if x <= 0.0 && y > 0.0 {
        (1, y, -x)
    } else if y <= 0.0 && x < 0.0 {
        (2, -x, -y)
    } else {
        (3, -y, x)
    };
    2 * q + usize::from(v >= u)
}

/// Traces cell `index` (`j · N + k`) of `q`'s grid through `estimate`: the
/// radiance arriving along its ray (a non-finite value counts as zero) and
/// the first-hit distance. The cell's sampler stream depends only on (seed,
/// key, index), so a cell re-traced in an unchanged scene returns the same
/// value (the temporal cache relies on it, `temporal.rs`).
#[inline]
pub fn trace_cell<E>(
    q: &HemisphereQuery,
    index: usize,
    estimate: &E,
    counters: &mut Counters,
) -> (Rgb, f32)
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let (m, n) = q.strata;
    let mut sampler = Sampler::new(q.seed, DOMAIN_GATHER, q.key, index as u32);
    let u = sampler.next_2d();
    let local = stratum_direction((index / n, index % n), (m, n), u);
    let ray = GatherRay {
        from: q.p,
        ray: cell_ray(q, local),
        depth: q.depth,
    };
    let (l, t) = estimate(&ray, &mut sampler, counters);
    (if l.is_finite() { l } else { Rgb::ZERO }, t)
}

/// The world ray of a cell's local direction.
#[inline]
fn cell_ray(q: &HemisphereQuery, local: Vec3) -> Ray {
    spawn_ray(q.p, q.ng, q.frame.from_local(local).normalize())
}

/// Local direction of cell `index` of `q`'s grid (its jitter re-drawn from
/// the cell's stream, as [`trace_cell`] draws it).
#[inline]
pub fn cell_direction(q: &HemisphereQuery, index: usize) -> Vec3 {
    let (m, n) = q.strata;
    let u = Sampler::new(q.seed, DOMAIN_GATHER, q.key, index as u32).next_2d();
    stratum_direction((index / n, index % n), (m, n), u)
}

/// The world ray cell `index` of `q` traces.
pub fn cell_world_ray(q: &HemisphereQuery, index: usize) -> Ray {
    cell_ray(q, cell_direction(q, index))
}

/// Traces the M × N gather rays of `q`, each through [`trace_cell`], into
/// `strata`; returns the distance statistics.
pub fn gather_strata<E>(
    q: &HemisphereQuery,
    strata: &mut Strata,
    estimate: &E,
    counters: &mut Counters,
) -> StrataSummary
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let (m, n) = q.strata;
    strata.radiance.clear();
    strata.distance.clear();
    // One jittered ray per cell, row-major (j, k).
    for index in 0..m * n {
        let (l, t) = trace_cell(q, index, estimate, counters);
        strata.radiance.push(l);
        strata.distance.push(t);
    }
    summarize(q, &strata.distance)
}

/// The distance statistics of `q`'s cells with first-hit distances
/// `distance` (each cell's direction re-drawn from its stream).
pub fn summarize(q: &HemisphereQuery, distance: &[f32]) -> StrataSummary {
    let cos_limit = RADIUS_MAX_THETA_DEGREES.to_radians().cos();
    let cos_horizon = HORIZON_THETA_DEGREES.to_radians().cos();
    let (mut min_distance, mut inverse_sum, mut counted) = (f32::INFINITY, 0.0f64, 0u32);
    let mut horizon = [f32::INFINITY; HORIZON_SECTORS];
    for (index, &t) in distance.iter().enumerate() {
        if !t.is_finite() {
            continue;
        }
        let (m, n) = q.strata;
        let u = Sampler::new(q.seed, DOMAIN_GATHER, q.key, index as u32).next_2d();
        let j = index / n;
        let local = stratum_direction((j, index % n), (m, n), u);
        // Distances that bound the radius, and the near-horizon occluders.
        if local.z >= cos_limit {
            min_distance = min_distance.min(t);
            inverse_sum += 1.0 / f64::from(t.max(1e-6));
            counted += 1;
        }
        if local.z < cos_horizon {
            let sin_t = ((j as f32 + u.x) / m as f32).sqrt();
            let sector = horizon_sector(local.x, local.y);
            horizon[sector] = horizon[sector].min(t * sin_t);
        }
    }
    let harmonic_distance = if counted > 0 && inverse_sum > 0.0 {
        (f64::from(counted) / inverse_sum) as f32
    } else {
        f32::INFINITY
    };
    StrataSummary {
        min_distance,
        harmonic_distance,
        horizon,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The comparison-based sector equals ⌊φ / 45°⌋ from atan2 away from the
    /// sector boundaries.
    #[test]
    fn horizon_sector_matches_atan2() {
        for k in 0..3600 {
            let phi = (k as f32 + 0.37) * std::f32::consts::TAU / 3600.0;
            let (y, x) = phi.sin_cos();
            let expected = ((phi / std::f32::consts::FRAC_PI_4) as usize).min(7);
            assert_eq!(horizon_sector(2.0 * x, 2.0 * y), expected, "φ = {phi}");
        }
    }
}
