//! The vertex-sample pilot (`--vertex-samples auto`): the radiance cache's
//! per-material number k of vertex samples (the module doc of
//! [`super`], "Vertex samples"), chosen for the render's efficiency from a
//! short pilot of the final pass.
//!
//! # Model
//! A camera sample whose first vertex (material m) takes k
//! estimates (light sample + BRDF continuation of what the cache does not
//! serve) has variance `V_A + V_B / k` and costs `c_0 + k c_B` rays (Arvo &
//! Kirk 1990, §3): V_B is the variance of one estimate at a fixed vertex,
//! V_A that of everything else (the pixel position, the vertex, its cached
//! part, the estimates' conditional mean). Summed over the image with the
//! relMSE's weights, the render's error × cost is
//! `V(k) · T(k)`, `V = V_O + Σ_m (V_A,m + V_B,m / k_m)`,
//! `T = T_fixed + C_O + Σ_m (c_0,m + k_m c_B,m)` (O: samples whose camera
//! vertex takes one estimate; T_fixed: the overture's and band pilot's rays per
//! final sample). Its stationary point in each k_m is
//! `k_m = √(V_B,m · T / (V · c_B,m))`, solved by fixed-point iteration
//! (for one material and T_fixed = 0 it is Arvo and Kirk's
//! `√(V_B c_0 / (V_A c_B))`). This is the efficiency-aware splitting factor
//! of EARS (Rath et al., SIGGRAPH 2022) restricted to the camera vertex and
//! indexed by material instead of a spatial tree. Costs are ray counts, not
//! seconds, so the choice is the same on any machine and thread count.
//!
//! # Estimates
//! Pilot pixels on a [`PILOT_STRIDE`]-pixel grid, two independent
//! replicates of the final pass's spp each (each on its own sampler domain
//! with the final pass's sample indices: two halves of one Sobol sequence
//! are stratified against each other, and their difference would
//! overstate the variance). A camera vertex with vertex samples traces two extra
//! estimates e_1, e_2 and drops its own (weight 0), so a sample is
//! `A + (e_1 + e_2) / 2`. The final pass's samples are stratified
//! (`math::sampler`), which shrinks the variance of a pixel's mean far
//! below 1/n of a sample's for the pixel jitter and the first light
//! sample, and less for a deep continuation; per-sample spreads measured
//! that way overstate the rest several times over on roughness_spheres
//! (`docs/decisions.md`, "Trajectory splitting").
//! Every estimate, the pilot's and the final pass's, draws from its own
//! forked stream (`Sampler::fork`), so each is stratified across the
//! pixel's samples alike and the k of them are independent. So both terms
//! are read off means of n = spp stratified samples, as the final pass
//! takes them:
//! - V_B,m = `n E[D_m²] / 2`, D_m the replicate's mean over its samples at
//!   m of e_1 − e_2 (zero-mean, since e_1 and e_2 are exchangeable:
//!   Var(ē_1) − Var((ē_1 + ē_2)/2) = E[(ē_1 − ē_2)²] / 4 for the mean
//!   estimates at k = 1 and 2);
//! - the whole estimate's, `n |X̄_1 − X̄_2|² / 2` per pixel (X̄ the
//!   replicates' means); `V_O + Σ V_A,m` is it less Σ V_B,m / 2, plus the
//!   records' noise (below).
//!
//! The extras' rays give c_B, the rest c_0. Each channel is weighted by
//! 1 / (m² + 0.01), m the pilot pixel's mean over both replicates (the
//! relMSE of `radcache compare`). Sums are reduced in pixel order:
//! deterministic. Materials seen at fewer than [`MIN_VERTEX_SAMPLE_PIXELS`] pilot
//! pixels keep the default k.
//!
//! # The error k does not change
//! Both replicates read one cache, so their difference misses the error
//! the records' gather noise leaves in a pixel, which no k changes either.
//! Record i (relative gather noise σ_i², its own estimate,
//! [`crate::cache::radiance_gather::RadianceGather::noise`]) enters a pixel's mean
//! with the share A_i = 1/n Σ_samples Σ_lookups (w_i / Σw) · (the radiance
//! that lookup gave the sample): the camera vertex's cached part, and, at
//! the depth-2 vertices the extras' continuations read, their throughput
//! times the cached part over 2 (the extras' mean). Independent records
//! leave the variance Σ_i σ_i² (E A_i)², estimated without bias by
//! Σ_i σ_i² A_i,1 A_i,2 from the two replicates (independent given the
//! cache); Σ σ_i² A_i² would count twice the sampling spread of A_i, which
//! e_1 − e_2 already sees as spatial variation of the frozen records. V
//! holds n times it per sample. Still missing: interpolation bias (it
//! would take fresh gathers at the pilot's vertices to compare against)
//! and any correlation between records' errors. glossy_floor's floor,
//! reflecting its walls, has k-independent error the model does not see
//! (docs/results.md §5.2): the pilot chooses more vertex samples than pay
//! there, so `--vertex-samples auto` is opt-in.

use glam::Vec2;
use rayon::prelude::*;

use crate::cache::radiance::RadianceRecord;
use crate::color::Rgb;
use crate::integrators::radiance_cache::RadianceCacheIntegrator;
use crate::math::Sampler;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{
    RenderSettings, DEFAULT_RADIANCE_VERTEX_SAMPLES, MAX_RADIANCE_VERTEX_SAMPLES,
};
use crate::stats::Counters;
use crate::transport::{trace_camera, CachedPart, Vertex};

/// Sampler domain of the vertex-sample pilot's camera samples (replicate r in
/// domain + r, sample indices 0..spp as in the final pass).
pub const DOMAIN_VERTEX_SAMPLE_PILOT: u32 = 0x7370_6c74;
/// Pixel stride of the pilot grid: 1/64 of the pixels, each with two
/// replicates at the final spp, so the pilot costs ≈ 1/32 of a k = 2 final
/// pass.
pub const PILOT_STRIDE: usize = 8;
/// Pilot pixels a material needs for its own k: V_B,m is a sum of two
/// |D|² terms per pixel, whose relative error falls like 1/√(2 pixels);
/// with fewer than 4 (±50 % in V_B, ±25 % in k) the material keeps the
/// default k — it then covers about 256 pixels or fewer, too few to matter.
pub const MIN_VERTEX_SAMPLE_PIXELS: u64 = 4;
/// The relMSE's ε (`compare::RELMSE_EPSILON`).
const EPSILON: f64 = crate::compare::RELMSE_EPSILON;

/// What the pilot measured for one material (per pilot sample, summed over
/// the image's pilot samples and divided by their count).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct VertexSampleEstimate {
    /// Pilot pixels and samples whose camera vertex had this material and
    /// took vertex samples.
    pub pixels: u64,
    pub samples: u64,
    /// V_B: relative variance of one estimate at a fixed vertex.
    pub estimate_variance: f64,
    /// c_B: rays per estimate.
    pub estimate_rays: f64,
    /// c_0: rays of the rest of the camera sample.
    pub sample_rays: f64,
    /// The chosen k.
    pub vertex_samples: u32,
}

/// The pilot's choice: k per material, and what it measured.
#[derive(Clone, Debug, Default)]
pub struct VertexSampleReport {
    pub vertex_samples: Vec<u32>,
    pub estimates: Vec<Option<VertexSampleEstimate>>,
    /// The model's prediction for the final pass, at the default k and at
    /// the chosen one: the pixel variance's relMSE (V / spp) and the rays
    /// per camera sample, overture included (T).
    pub predicted: Option<VertexSamplePrediction>,
}

/// [`VertexSampleReport::predicted`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VertexSamplePrediction {
    /// The part of both relMSEs the records' gather noise leaves (no k
    /// changes it).
    pub pixel_relmse_records: f64,
    pub pixel_relmse_default_k: f64,
    pub pixel_relmse_chosen_k: f64,
    pub rays_per_sample_default_k: f64,
    pub rays_per_sample_chosen_k: f64,
}

/// One material's sums over a pilot pixel's samples with vertex samples there: samples,
/// Σ (e_1 − e_2) per replicate, the extras' rays and the rest's.
#[derive(Clone, Copy)]
struct PixelTerm {
    material: u32,
    samples: u64,
    differences: [Rgb; 2],
    extra_rays: u64,
    rest_rays: u64,
}

/// A pilot pixel: each replicate's radiance sum, its materials with vertex samples, and
/// the one-estimate samples' rays; `None` if a sample was not finite.
struct PilotPixel {
    sums: [Rgb; 2],
    terms: Vec<PixelTerm>,
    samples: u64,
    one_estimate_rays: u64,
    /// The variance the records' gather noise leaves in the pixel's mean,
    /// per channel ([`record_noise`]).
    record_noise: [f64; 3],
}

/// Σ_i σ_i² A_i,1 A_i,2 per channel: σ_i² record i's relative gather noise,
/// A_i,r its share of replicate r's mean (1/n Σ over the replicate's
/// samples of each lookup's w_i / Σw times the radiance the lookup gave the
/// sample). The replicates read one cache and are otherwise independent,
/// so the product estimates (E A_i)² without the sampling spread of A_i,
/// which V_B already holds (module doc, "The error k does not change").
fn record_noise(shares: &mut [(u32, usize, Rgb)], records: &[RadianceRecord], n: u32) -> [f64; 3] {
    shares.sort_by_key(|&(i, r, _)| (i, r));
    let n = f64::from(n);
    let mut noise = [0.0f64; 3];
    for group in shares.chunk_by(|a, b| a.0 == b.0) {
        let mut a = [[0.0f64; 3]; 2];
        for &(_, r, x) in group {
            for (a, x) in a[r].iter_mut().zip(x.to_array()) {
                *a += f64::from(x) / n;
            }
        }
        let sigma2 = f64::from(records[group[0].0 as usize].noise);
        for c in 0..3 {
            noise[c] += sigma2 * a[0][c] * a[1][c];
        }
    }
    noise
}

/// Relative squared norm Σ_c x_c² w_c / 3.
fn relative(x: Rgb, w: [f64; 3]) -> f64 {
    let x = x.to_array();
    (0..3).map(|c| f64::from(x[c]).powi(2) * w[c]).sum::<f64>() / 3.0
}

/// Per-material k for `integrator` (whose own `vertex_samples` are not
/// used): the pilot of the module doc. `fixed_rays`: the rays already spent
/// (overture, band pilot), part of T. The pilot's rays go into `counters`.
pub fn choose_vertex_samples(
    integrator: &RadianceCacheIntegrator,
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    fixed_rays: u64,
    counters: &mut Counters,
) -> VertexSampleReport {
    let (w, h) = (settings.width, settings.height);
    let pixels: Vec<(usize, usize)> = (0..h)
        .step_by(PILOT_STRIDE)
        .flat_map(|y| (0..w).step_by(PILOT_STRIDE).map(move |x| (x, y)))
        .collect();
    let spp = settings.spp.max(2);
    let traced: Vec<(Option<PilotPixel>, Counters)> = pixels
        .par_iter()
        .map(|&(x, y)| {
            let mut c = Counters::default();
            let pixel_index = (y * w + x) as u32;
            let mut pixel = PilotPixel {
                sums: [Rgb::ZERO; 2],
                terms: Vec::new(),
                samples: 0,
                one_estimate_rays: 0,
                record_noise: [0.0; 3],
            };
            // (record, replicate, share a of the sample's radiance): the
            // records each sample read, module doc "The error k does not change".
            let mut shares: Vec<(u32, usize, Rgb)> = Vec::new();
            let mut weights: Vec<(u32, f32)> = Vec::new();
            for s in 0..2 * spp {
                let replicate = (s / spp) as usize;
                // Each replicate on its own scramble with the final pass's
                // indices 0..spp: two halves of one sequence would be
                // stratified against each other (negatively correlated means).
                let domain = DOMAIN_VERTEX_SAMPLE_PILOT.wrapping_add(replicate as u32);
                let mut sampler = Sampler::new(settings.seed, domain, pixel_index, s % spp);
                let jitter = sampler.next_2d();
                let ray = camera.generate_ray(Vec2::new(x as f32, y as f32) + jitter);
                let rays = c.rays + c.shadow_rays;
                let mut extras = [Rgb::ZERO; 2];
                let (mut n, mut extra_rays, mut material) = (0, 0, None);
                let hook = |v: &Vertex, s: &mut Sampler, c: &mut Counters| {
                    // A continuation's cached vertex: its part of the sample
                    // is v.beta · radiance / 2 (the mean of two extras).
                    let deep = |v: &Vertex, cached: &CachedPart| {
                        if integrator.record_weights(v, &mut weights) {
                            let a = v.beta * cached.radiance * 0.5;
                            shares.extend(weights.iter().map(|&(i, w)| (i, replicate, a * w)));
                        }
                    };
                    let cached = integrator.with_vertex_samples(
                        scene,
                        v,
                        2,
                        false,
                        s,
                        c,
                        |e, r| {
                            extras[n.min(1)] = e;
                            n += 1;
                            extra_rays += r;
                        },
                        deep,
                    );
                    if v.depth == 1 {
                        if n > 0 {
                            material = Some(v.hit.material);
                        }
                        if let Some(cached) = &cached {
                            if integrator.record_weights(v, &mut weights) {
                                let cached = if n > 0 {
                                    cached.radiance - (extras[0] + extras[1]) * 0.5
                                } else {
                                    cached.radiance
                                };
                                shares.extend(
                                    weights.iter().map(|&(i, w)| (i, replicate, cached * w)),
                                );
                            }
                        }
                    }
                    cached
                };
                let radiance =
                    trace_camera(scene, integrator.params, ray, &mut sampler, &mut c, hook);
                if !radiance.is_finite() {
                    return (None, c);
                }
                let rays = c.rays + c.shadow_rays - rays;
                pixel.sums[replicate] += radiance;
                pixel.samples += 1;
                let Some(m) = material else {
                    pixel.one_estimate_rays += rays;
                    continue;
                };
                let k = match pixel.terms.iter().position(|t| t.material == m) {
                    Some(k) => k,
                    None => {
                        pixel.terms.push(PixelTerm {
                            material: m,
                            samples: 0,
                            differences: [Rgb::ZERO; 2],
                            extra_rays: 0,
                            rest_rays: 0,
                        });
                        pixel.terms.len() - 1
                    }
                };
                let t = &mut pixel.terms[k];
                t.samples += 1;
                t.differences[replicate] += extras[0] - extras[1];
                t.extra_rays += extra_rays;
                t.rest_rays += rays - extra_rays;
            }
            pixel.record_noise = record_noise(&mut shares, &integrator.cache.records, spp);
            (Some(pixel), c)
        })
        .collect();

    // Per-material sums of V_B and the rays (index m; the one-estimate samples'
    // rays in the last slot) and the replicates' variance, per sample.
    let n_materials = scene.materials.len();
    #[derive(Clone, Copy, Default)]
    struct Sums {
        pixels: u64,
        samples: u64,
        v_b: f64,
        c_b: f64,
        c_0: f64,
    }
    let mut sums = vec![Sums::default(); n_materials + 1];
    let mut v_total = 0.0f64;
    let mut v_records = 0.0f64;
    let mut count = 0u64;
    let n = f64::from(spp);
    for (pixel, c) in &traced {
        counters.merge(c);
        let Some(pixel) = pixel else { continue };
        let means = pixel.sums.map(|s| s / spp as f32);
        let mean = ((means[0] + means[1]) * 0.5).to_array();
        let weight = std::array::from_fn(|c| 1.0 / (f64::from(mean[c]).powi(2) + EPSILON));
        // n |X̄_1 − X̄_2|² / 2 per sample, for each of the pixel's 2n samples.
        v_total += 2.0 * n * n * relative(means[0] - means[1], weight) / 2.0;
        // The records' noise in the pixel's mean; per sample, n times that,
        // for each of the 2n samples.
        let record: f64 = (0..3)
            .map(|c| pixel.record_noise[c] * weight[c])
            .sum::<f64>()
            / 3.0;
        v_records += 2.0 * n * n * record;
        count += pixel.samples;
        sums[n_materials].samples += pixel.samples;
        sums[n_materials].c_0 += pixel.one_estimate_rays as f64;
        for t in &pixel.terms {
            let sum = &mut sums[t.material as usize];
            // V_B,m of the n-sample mean, n E[D_m²] / 2 with D_m the mean
            // over a replicate of e_1 − e_2 at m (zero-mean: e_1 and e_2 are
            // exchangeable), as the final pass's stratified samples see it;
            // per sample, for each of the pixel's 2n samples: n² Σ_r |D_r|² / 2.
            for d in t.differences {
                sum.v_b += n * n * relative(d / spp as f32, weight) / 2.0;
            }
            sum.samples += t.samples;
            sum.c_b += t.extra_rays as f64 / 2.0;
            sum.c_0 += t.rest_rays as f64;
            sum.pixels += 1;
            sums[n_materials].samples -= t.samples;
        }
    }
    let count = count.max(1) as f64;
    let default_k = DEFAULT_RADIANCE_VERTEX_SAMPLES;
    let mut estimates: Vec<Option<VertexSampleEstimate>> = sums[..n_materials]
        .iter()
        .map(|s| {
            (s.samples > 0).then(|| VertexSampleEstimate {
                pixels: s.pixels,
                samples: s.samples,
                estimate_variance: s.v_b / count,
                estimate_rays: s.c_b / count,
                sample_rays: s.c_0 / count,
                vertex_samples: default_k,
            })
        })
        .collect();
    let final_samples = (w * h) as f64 * f64::from(settings.spp.max(1));
    let fixed = fixed_rays as f64 / final_samples + sums[n_materials].c_0 / count;
    let split_variance: f64 = estimates
        .iter()
        .flatten()
        .map(|e| e.estimate_variance)
        .sum();
    // What k does not change; kept positive so that k stays finite.
    let rest = (v_total / count - split_variance / 2.0).max(1e-3 * split_variance);
    let rest = rest + v_records / count;
    let terms: Vec<Option<VertexSampleTerm>> = estimates
        .iter()
        .map(|e| {
            e.as_ref().map(|e| VertexSampleTerm {
                variance: e.estimate_variance,
                rays: e.estimate_rays,
                rest_rays: e.sample_rays,
                free: e.pixels >= MIN_VERTEX_SAMPLE_PIXELS,
            })
        })
        .collect();
    let vertex_samples = optimal_vertex_samples(&terms, rest, fixed, default_k);
    for (e, &k) in estimates.iter_mut().zip(&vertex_samples) {
        if let Some(e) = e {
            e.vertex_samples = k;
        }
    }
    let spp = f64::from(settings.spp.max(1));
    let (v_default, t_default) = model(
        &terms,
        &vec![f64::from(default_k); terms.len()],
        rest,
        fixed,
    );
    let chosen: Vec<f64> = vertex_samples.iter().map(|&k| f64::from(k)).collect();
    let (v_chosen, t_chosen) = model(&terms, &chosen, rest, fixed);
    let (v_default, v_chosen) = (v_default / spp, v_chosen / spp);
    VertexSampleReport {
        vertex_samples,
        estimates,
        predicted: Some(VertexSamplePrediction {
            pixel_relmse_records: v_records / count / spp,
            pixel_relmse_default_k: v_default,
            pixel_relmse_chosen_k: v_chosen,
            rays_per_sample_default_k: t_default,
            rays_per_sample_chosen_k: t_chosen,
        }),
    }
}

/// One material's part of the efficiency model (module doc, per camera
/// sample of the image): V_B,m, c_B,m, c_0,m, and whether its k is chosen
/// (else it stays at the default).
#[derive(Clone, Copy, Debug)]
pub struct VertexSampleTerm {
    pub variance: f64,
    pub rays: f64,
    pub rest_rays: f64,
    pub free: bool,
}

/// `V(k) · T(k)` of the module doc, `V = rest + Σ V_B,m / k_m`,
/// `T = fixed + Σ (c_0,m + k_m c_B,m)`.
pub fn efficiency_cost(
    terms: &[Option<VertexSampleTerm>],
    k: &[f64],
    rest: f64,
    fixed: f64,
) -> f64 {
    let (v, t) = model(terms, k, rest, fixed);
    v * t
}

/// V(k) and T(k) of [`efficiency_cost`].
fn model(terms: &[Option<VertexSampleTerm>], k: &[f64], rest: f64, fixed: f64) -> (f64, f64) {
    let (mut v, mut t) = (rest, fixed);
    for (e, &k) in terms.iter().zip(k) {
        if let Some(e) = e {
            v += e.variance / k;
            t += e.rest_rays + k * e.rays;
        }
    }
    (v, t)
}

/// The integer k_m in 1..=K_max minimising [`efficiency_cost`] over the
/// free materials: the fixed point of `k_m = √(V_B,m T / (V c_B,m))` over
/// real k, then each k_m rounded down or up, whichever costs less (two
/// coordinate sweeps). Free materials with V_B = 0 take k = 1 (splitting
/// only costs); the others keep `default_k`.
pub fn optimal_vertex_samples(
    terms: &[Option<VertexSampleTerm>],
    rest: f64,
    fixed: f64,
    default_k: u32,
) -> Vec<u32> {
    let max_k = f64::from(MAX_RADIANCE_VERTEX_SAMPLES);
    let free = |e: &Option<VertexSampleTerm>| e.filter(|e| e.free);
    let mut k: Vec<f64> = terms
        .iter()
        .map(|e| match free(e) {
            Some(e) if e.variance <= 0.0 => 1.0,
            _ => f64::from(default_k),
        })
        .collect();
    let splits = |e: &Option<VertexSampleTerm>| free(e).filter(|e| e.variance > 0.0);
    for _ in 0..64 {
        let (v, t) = model(terms, &k, rest, fixed);
        if v <= 0.0 {
            break;
        }
        for (e, k) in terms.iter().zip(k.iter_mut()) {
            if let Some(e) = splits(e) {
                *k = if e.rays > 0.0 {
                    (e.variance * t / (v * e.rays)).sqrt().clamp(1.0, max_k)
                } else {
                    max_k
                };
            }
        }
    }
    for _ in 0..2 {
        for m in 0..k.len() {
            if splits(&terms[m]).is_none() {
                continue;
            }
            let (lo, hi) = (k[m].floor().max(1.0), k[m].ceil().min(max_k));
            let mut at = |x: f64| {
                k[m] = x;
                efficiency_cost(terms, &k, rest, fixed)
            };
            let (c_lo, c_hi) = (at(lo), at(hi));
            k[m] = if c_lo <= c_hi { lo } else { hi };
        }
    }
    k.iter().map(|&k| k as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chosen k against exhaustive search over every integer k in
    /// 1..=K_max for two and three free materials (independent truth: the
    /// objective evaluated at all 16² / 16³ points), on random model
    /// parameters spanning the measured range (V_B / V ∈ [0.01, 10], c_B /
    /// T ∈ [0.001, 0.1]; docs/results.md §5.2). Rounding each coordinate of the real
    /// fixed point need not be the integer optimum, so the chosen point may
    /// cost more, by at most 1 % (the objective is flat near its optimum:
    /// one step in k changes it by ~(Δk/k)² / 2).
    #[test]
    fn chosen_k_is_within_a_percent_of_exhaustive_search() {
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = |lo: f64, hi: f64| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            lo * (hi / lo).powf((rng >> 11) as f64 / (1u64 << 53) as f64)
        };
        let max = MAX_RADIANCE_VERTEX_SAMPLES as usize;
        for case in 0..200 {
            let materials = 2 + case % 2;
            let (rest, fixed) = (uniform(0.01, 1.0), uniform(1.0, 10.0));
            let mut terms: Vec<Option<VertexSampleTerm>> = (0..materials)
                .map(|_| {
                    Some(VertexSampleTerm {
                        variance: uniform(0.01, 10.0) * rest,
                        rays: uniform(0.001, 0.1) * fixed,
                        rest_rays: uniform(0.001, 0.1) * fixed,
                        free: true,
                    })
                })
                .collect();
            terms.push(None);
            let chosen: Vec<f64> = optimal_vertex_samples(&terms, rest, fixed, 2)
                .iter()
                .map(|&k| f64::from(k))
                .collect();
            assert_eq!(
                chosen[materials], 2.0,
                "a material without a term keeps the default"
            );
            let mut best = f64::INFINITY;
            for index in 0..max.pow(materials as u32) {
                let mut k = vec![2.0; materials + 1];
                for (m, k) in k.iter_mut().take(materials).enumerate() {
                    *k = (index / max.pow(m as u32) % max + 1) as f64;
                }
                best = best.min(efficiency_cost(&terms, &k, rest, fixed));
            }
            let cost = efficiency_cost(&terms, &chosen, rest, fixed);
            assert!(
                cost <= best * 1.01,
                "case {case}: chosen {chosen:?} costs {cost}, exhaustive search {best}"
            );
        }
    }

    /// A free material whose estimates do not vary is not split; one that
    /// is not free keeps the default k.
    #[test]
    fn noiseless_materials_are_not_split() {
        let term = |variance: f64, free: bool| {
            Some(VertexSampleTerm {
                variance,
                rays: 0.1,
                rest_rays: 0.1,
                free,
            })
        };
        let k = optimal_vertex_samples(
            &[term(0.0, true), term(1.0, false), term(1.0, true)],
            0.1,
            1.0,
            2,
        );
        assert_eq!(k[0], 1);
        assert_eq!(k[1], 2);
        assert!(
            k[2] > 2,
            "a noisy continuation next to a small rest splits: {k:?}"
        );
    }
}
