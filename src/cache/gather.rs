//! Stratified hemisphere gather with Ward–Heckbert irradiance gradients.
//!
//! # References
//! - G. J. Ward, F. M. Rubinstein, R. D. Clear, "A Ray Tracing Solution for
//!   Diffuse Interreflection", SIGGRAPH 1988.
//! - G. J. Ward, P. S. Heckbert, "Irradiance Gradients", Eurographics
//!   Rendering Workshop 1992.
//! - J. Křivánek, P. Gautron, G. Ward, H. W. Jensen, E. Tabellion,
//!   P. H. Christensen, "Practical Global Illumination with Irradiance
//!   Caching", SIGGRAPH 2008 course, ch. 2 (gradient formulas).
//!
//! # Conventions
//! Local frame z = shading normal. Cosine-stratified cells: row j ∈ 0..M has
//! sin²θ ∈ [j/M, (j+1)/M), column k ∈ 0..N has φ ∈ [2πk/N, 2π(k+1)/N); one
//! jittered ray per cell, so every cell carries projected solid angle π/(MN)
//! and E = π/(MN) Σ L_jk (exact for cell-constant radiance).
//!
//! The gradients use the *cell-constant model* throughout, with exact cell
//! integrals instead of the per-sample tan θ of the course notes (which blows
//! up in the last row):
//! - rotational: ∇_r E = Σ_jk L_jk ∫_cell (n × ω) dω
//!   = Σ L_jk (∫ sin²θ dθ)(cos φ₁ − cos φ₀, sin φ₁ − sin φ₀, 0);
//! - translational (Ward–Heckbert): a θ-boundary between rows j−1 and j at
//!   distance r = min of the two cells' hit distances moves by
//!   δθ = −(δ·u) cos θ / r, a φ-boundary by δφ = −(δ·v)/(r sin θ); the swept
//!   projected solid angle times the radiance difference gives
//!   ∇_t E = Σ_k Σ_{j≥1} U_k sin θ_j cos²θ_j (L_jk − L_j−1,k)/r plus
//!   Σ_k Σ_j v(φ_k) (sin θ_j+1 − sin θ_j)(L_jk − L_j,k−1)/r
//!   with U_k = ∫_cell-k u(φ) dφ, u = (cos φ, sin φ, 0), v = (−sin φ, cos φ, 0).
//!   Missed rays have r = ∞ (a distant environment does not move).
//!
//! Each gather ray's radiance is the path tracer's estimate of the radiance
//! *reflected* at its hit ([`trace_path`] with no emission at the first hit),
//! with the depth budget the path tracer has left at that vertex.

use std::f32::consts::PI;

use glam::Vec3;

use crate::color::Rgb;
use crate::geometry::spawn_ray;
use crate::math::{Frame, Sampler};
use crate::scene::Scene;
use crate::stats::Counters;

use crate::transport::{trace_uncached, PathParams, PathState};

/// Sampler domain of gather rays (the camera uses `render::DOMAIN_CAMERA` = 0).
pub const DOMAIN_GATHER: u32 = 0x6761_7468;

/// Gather rays whose direction is more than this many degrees from the normal
/// do not bound the validity radius (10° above the horizon).
pub const RADIUS_MAX_THETA_DEGREES: f32 = 80.0;

/// Where and how to gather.
#[derive(Clone, Copy, Debug)]
pub struct GatherQuery {
    /// Point (world) and its shading frame; `ng` the geometric normal on the
    /// frame's side (for ray offsetting).
    pub p: Vec3,
    pub frame: Frame,
    pub ng: Vec3,
    /// Path depth of the vertex (1 = found by the camera ray).
    pub depth: u32,
    /// Strata in θ (M) and φ (N).
    pub theta_strata: u32,
    pub phi_strata: u32,
    /// Render seed and a key unique to this record (its sampler streams).
    pub seed: u64,
    pub key: u32,
}

/// What a gather returns.
#[derive(Clone, Copy, Debug)]
pub struct Gather {
    pub irradiance: Rgb,
    pub grad_t: [Vec3; 3],
    pub grad_r: [Vec3; 3],
    /// Minimum hit distance over rays ≤ 80° from the normal (∞ if none hit).
    pub min_distance: f32,
    /// Harmonic mean hit distance over the same rays (∞ if none hit).
    pub harmonic_distance: f32,
}

/// Reusable per-thread buffers (one gather's radiance and distances).
#[derive(Default)]
pub struct GatherScratch {
    radiance: Vec<Rgb>,
    distance: Vec<f32>,
}

/// Run the gather (M·N rays plus their path continuations).
pub fn gather(
    scene: &Scene,
    params: PathParams,
    q: &GatherQuery,
    scratch: &mut GatherScratch,
    counters: &mut Counters,
) -> Gather {
    let (m, n) = (q.theta_strata as usize, q.phi_strata as usize);
    scratch.radiance.clear();
    scratch.distance.clear();
    let cos_limit = RADIUS_MAX_THETA_DEGREES.to_radians().cos();
    let (mut min_distance, mut inverse_sum, mut counted) = (f32::INFINITY, 0.0f64, 0u32);

    // Trace one jittered ray per cell, row-major (j, k).
    for j in 0..m {
        for k in 0..n {
            let index = (j * n + k) as u32;
            let mut sampler = Sampler::new(q.seed, DOMAIN_GATHER, q.key, index);
            let u = sampler.next_2d();
            let sin2 = (j as f32 + u.x) / m as f32;
            let (sin_t, cos_t) = (sin2.sqrt(), (1.0 - sin2).max(0.0).sqrt());
            let phi = 2.0 * PI * (k as f32 + u.y) / n as f32;
            let local = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
            let dir = q.frame.from_local(local).normalize();
            let ray = spawn_ray(q.p, q.ng, dir);
            let state = PathState {
                beta: Rgb::ONE,
                beta_emission: Rgb::ZERO,
                prev_pdf: 0.0,
                prev_p: q.p,
                depth: q.depth + 1,
            };
            let (l, t) = trace_uncached(scene, params, ray, state, &mut sampler, counters);
            let l = if l.is_finite() { l } else { Rgb::ZERO };
            scratch.radiance.push(l);
            scratch.distance.push(t);
            if cos_t >= cos_limit && t.is_finite() {
                min_distance = min_distance.min(t);
                inverse_sum += 1.0 / f64::from(t.max(1e-6));
                counted += 1;
            }
        }
    }
    let harmonic_distance = if counted > 0 && inverse_sum > 0.0 {
        (f64::from(counted) / inverse_sum) as f32
    } else {
        f32::INFINITY
    };

    let (radiance, distance) = (&scratch.radiance, &scratch.distance);
    let at = |j: usize, k: usize| j * n + k;
    let theta_edge = |j: usize| ((j as f32 / m as f32).sqrt()).asin();
    let phi_edge = |k: usize| 2.0 * PI * k as f32 / n as f32;

    // Irradiance: π/(MN) Σ L.
    let sum: Rgb = radiance.iter().copied().sum();
    let irradiance = sum * (PI / (m * n) as f32);

    // Rotational gradient (local xy), exact cell integrals.
    let mut rot = [glam::Vec2::ZERO; 3];
    for j in 0..m {
        let (t0, t1) = (theta_edge(j), theta_edge(j + 1));
        let sin2_integral = 0.5 * ((t1 - t0) - (t1.sin() * t1.cos() - t0.sin() * t0.cos()));
        for k in 0..n {
            let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
            let v = sin2_integral * glam::Vec2::new(p1.cos() - p0.cos(), p1.sin() - p0.sin());
            let l = radiance[at(j, k)];
            for (c, r) in rot.iter_mut().enumerate() {
                *r += l[c] * v;
            }
        }
    }

    // Translational gradient (local xy), Ward–Heckbert boundary terms.
    let mut trans = [glam::Vec2::ZERO; 3];
    for k in 0..n {
        let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
        let u_k = glam::Vec2::new(p1.sin() - p0.sin(), p0.cos() - p1.cos());
        // Boundaries of constant θ (rows j−1 | j).
        for j in 1..m {
            let r = distance[at(j - 1, k)].min(distance[at(j, k)]);
            if !r.is_finite() {
                continue;
            }
            let t = theta_edge(j);
            let coefficient = t.sin() * t.cos() * t.cos() / r.max(1e-6);
            let dl = radiance[at(j, k)] - radiance[at(j - 1, k)];
            for (c, g) in trans.iter_mut().enumerate() {
                *g += (coefficient * dl[c]) * u_k;
            }
        }
        // Boundaries of constant φ (columns k−1 | k), at φ = 2πk/N.
        let km = (k + n - 1) % n;
        if km == k {
            continue;
        }
        let v_k = glam::Vec2::new(-p0.sin(), p0.cos());
        for j in 0..m {
            let r = distance[at(j, km)].min(distance[at(j, k)]);
            if !r.is_finite() {
                continue;
            }
            let coefficient = (theta_edge(j + 1).sin() - theta_edge(j).sin()) / r.max(1e-6);
            let dl = radiance[at(j, k)] - radiance[at(j, km)];
            for (c, g) in trans.iter_mut().enumerate() {
                *g += (coefficient * dl[c]) * v_k;
            }
        }
    }

    let to_world = |v: glam::Vec2| q.frame.t * v.x + q.frame.b * v.y;
    Gather {
        irradiance,
        grad_t: trans.map(to_world),
        grad_r: rot.map(to_world),
        min_distance,
        harmonic_distance,
    }
}
