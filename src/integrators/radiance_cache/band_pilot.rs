//! The radiance cache's band pilot: for each material the BRDF tolerance
//! rejects (its f·cos is more than `--tolerance` off at 10 bands), measure
//! on the scene whether shading it from n-band records would err less than
//! path tracing what the cache leaves of it, and cache it if so.
//!
//! # Why a pilot
//! The band criterion bounds the shading error for the worst incident
//! field: with an orthonormal basis the error of an n-band shading is
//! `⟨L − P_n L, f − P_n f⟩ ≤ ‖L − P_n L‖ ‖f − P_n f‖` (Cauchy–Schwarz), and
//! the tolerance bounds only the second factor. A glossy floor reflecting
//! sharp coloured walls and one reflecting blurred metal walls have the same
//! second factor and very different errors; path tracing the material
//! instead costs variance that depends on the scene too. Neither is known
//! from the BRDF alone; both are read off a few record gathers.
//!
//! # Estimates at a pilot site
//! Sites are camera hits on candidate materials at the pixel centres of a
//! 16-pixel grid (materials on fewer than [`MIN_PILOT_SITES`] of its points
//! are not measured). Each site traces two independent record gathers A and
//! B (K = M·N cosine-stratified rays with full path continuation: indirect
//! radiance L_k, each cell of projected solid angle π/K; coefficients λ and
//! translational gradients as the overture's records get them), in a frame
//! whose x axis is wo's tangent direction (φo = 0: an isotropic BRDF is
//! projected on half the nodes). With f_i(wo) = ∫ f cos H_i dω projected at
//! wo ([`PointProjector`]), per channel and band count n:
//! - truncation: `d_n = (π/K) Σ_k L_k f(ω_k, wo) − Σ_{i<n²} λ_i f_i(wo)`,
//!   the Monte Carlo value of ∫ L f cos dω minus the n-band shading of the
//!   same samples; `b_n² = d_n,A · d_n,B` estimates its square without the
//!   gathers' noise (E\[d_A d_B\] = E\[d_A\] E\[d_B\] for independent gathers);
//! - record noise at a typical lookup: `S_n(δ) = Σ_i (λ_i + δ·∇λ_i) f_i(wo)`
//!   at δ = ±r t, ±r b, r half the radius the overture would give an n-band
//!   record here (½ the nearest hit, gradient-limited, over the glossy
//!   scale); `var S_n ≈ mean_δ (S_n,A(δ) − S_n,B(δ))² / 2`;
//! - the per-continuation variance of what the cache would replace
//!   (w = f − c, c the Lambertian part a split caches, p the pdf of the
//!   strategy that samples it): `V = ∫ (L w cos)² / p dω − (∫ L w cos dω)²`.
//!   Its second moment has two parts: the incident field's own, from the
//!   products of the two gathers' samples in each cell (noise-free),
//!   `(π/K) Σ_k g_k,A g_k,B` with g_k = L_k w_k √(cos θ_k / p_k); and the
//!   continuation's noise σ_k² ≈ ½ (L_k,A − L_k,B)², counted only in cells
//!   whose first hit is not a Table material (there the final pass's
//!   continuation traces a path; at a Table material it reads a record).
//!
//! # Decision
//! Per material, summed over its sites: cached when `Σ b_n² + Σ var S_n`
//! is below `Σ V / (spp · k)` — the per-pixel variance of the k split
//! continuations of spp pixel samples it replaces — by at least
//! [`PILOT_CONFIDENCE_Z`] standard errors of the paired site differences,
//! at the band count n ≥ 2 with the largest such margin (interpolation
//! error beyond the record noise and the time saved are left out; the
//! first favours path tracing, the second caching). The site terms are
//! noisy (b² is a product of two gathers' errors) and the best of nine
//! sums is the luckiest: without the margin a chance low sum decides. As
//! spp grows the comparison moves towards path tracing, so the cache still
//! converges to the path tracer as its quality rises. Deterministic: sites
//! are reduced in pixel order, each from its own sampler streams.
//!
//! # Measured (`radcache render … --integrator radiance-cache --pilot on|off`)
//! The rough-metal room and the bevy box gain, the shipped glossy scenes
//! keep their choice and pay the pilot's gathers (`docs/results.md` §4).

use glam::Vec2;
use rayon::prelude::*;

use crate::brdf::hsh_table::PointProjector;
use crate::brdf::AnyBrdf;
use crate::cache::hemisphere::{stratum_direction, HemisphereQuery, Strata, DOMAIN_GATHER};
use crate::cache::overture::pixel_footprint;
use crate::cache::radiance::{MaterialShading, ShadingMode};
use crate::cache::radiance_gather::{gather_radiance, BoundaryTables};
use crate::cache::radius::RadiusRule;
use crate::color::Rgb;
use crate::geometry::shading_frame;
use crate::geometry::spawn_ray;
use crate::hsh::{MAX_BANDS, MAX_COEFFICIENTS};
use crate::math::sampler::hash2;
use crate::math::{Frame, Sampler};
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Counters;
use crate::transport::PathParams;

/// Sampler domain of the pilot's gathers.
pub const DOMAIN_PILOT: u32 = 0x7069_6c6f;
/// Pixel spacing of the pilot sites (the overture's first pass).
pub const PILOT_SPACING: usize = 16;
/// Pilot pixels a material must cover to be measured: the decision compares
/// sums of per-site estimates whose relative error falls like 1/√sites, and
/// a material on fewer than 8 of the 16-pixel grid's points (3 % of the
/// image) is both too small to measure and to matter.
pub const MIN_PILOT_SITES: usize = 8;

/// Standard errors by which the cached error's site sum must fall below the
/// path-traced one ([`PilotEstimate::margin_error`]): a one-sided test at
/// ≈ 98 % under the normal approximation of a sum of ≥ [`MIN_PILOT_SITES`]
/// site terms. Without it the smallest of ten noisy sums decides: the default
/// scene cached its gold sphere at 10 bands at one seed, on a site sum far
/// below the other seeds', and erred several times more (`docs/results.md`
/// §4.2).
pub const PILOT_CONFIDENCE_Z: f64 = 2.0;
/// Independent record gathers per pilot site: each estimate is the mean of
/// its two-gather form over their pairs. 3 and 4 cost more and changed the
/// decisions without a gain that cleared the seeds' spread, and at 3 the
/// 128² metal-room test caches its red wall instead of its back wall and
/// gains less (`docs/decisions.md`, "Band pilot").
pub const PILOT_GATHERS: usize = 2;

/// What the pilot measured for one material (sums over its sites).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PilotEstimate {
    pub sites: u32,
    /// Σ b_n² + Σ var S_n for n = 1..=10 (module doc).
    pub cached_error: [f64; MAX_BANDS],
    /// Σ V / (spp · k): the path-traced error the cache would replace.
    pub path_error: f64,
    /// Standard error of Σ_sites (cached_n − path) per n, from the sites'
    /// spread: `√(N/(N − 1) · Σ (d − d̄)²)`.
    pub margin_error: [f64; MAX_BANDS],
    /// The chosen band count (None: stays path traced or split).
    pub bands: Option<usize>,
}

/// Inputs of [`run_pilot`].
pub struct PilotContext<'a> {
    pub scene: &'a Scene,
    pub camera: &'a PerspectiveCamera,
    pub settings: &'a RenderSettings,
    pub params: PathParams,
    /// The render's gather grid, M θ × N φ strata.
    pub strata: (usize, usize),
    /// Continuations per camera vertex the cache does not serve.
    pub vertex_samples: u32,
}

/// Per-site sums (module doc), before the per-material reduction.
struct SiteEstimate {
    material: u32,
    cached_error: [f64; MAX_BANDS],
    variance: f64,
}

/// Measure every candidate (`candidates[i]`: material i may be cached by the
/// pilot) seen at [`MIN_PILOT_SITES`] or more grid points and return their
/// estimates (None for the others); `counters` receives the pilot's rays.
pub fn run_pilot(
    ctx: &PilotContext,
    materials: &[MaterialShading],
    candidates: &[bool],
    counters: &mut Counters,
) -> Vec<Option<PilotEstimate>> {
    let mut out = vec![None; materials.len()];
    if !candidates.iter().any(|&c| c) {
        return out;
    }
    let s = &ctx.settings;
    let brdfs: Vec<AnyBrdf> = ctx
        .scene
        .materials
        .iter()
        .map(|m| m.brdf_at(&ctx.scene.textures, Vec2::ZERO))
        .collect();
    let even: Vec<bool> = brdfs
        .iter()
        .zip(candidates)
        .map(|(b, &c)| c && b.is_isotropic() && b.is_mirror_symmetric())
        .collect();
    let offset = PILOT_SPACING / 2;
    let pixels: Vec<(usize, usize)> = (offset..s.height)
        .step_by(PILOT_SPACING)
        .flat_map(|y| {
            (offset..s.width)
                .step_by(PILOT_SPACING)
                .map(move |x| (x, y))
        })
        .collect();
    // Only materials seen at MIN_PILOT_SITES pilot pixels are measured.
    let mut seen = vec![0usize; materials.len()];
    for &(x, y) in &pixels {
        counters.rays += 1;
        let ray = ctx
            .camera
            .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
        if let Some(hit) = ctx.scene.intersect(&ray) {
            seen[hit.material as usize] += 1;
        }
    }
    let candidates: Vec<bool> = candidates
        .iter()
        .zip(&seen)
        .map(|(&c, &n)| c && n >= MIN_PILOT_SITES)
        .collect();
    if !candidates.iter().any(|&c| c) {
        return out;
    }
    let candidates = &candidates[..];
    let tables = BoundaryTables::hsh(ctx.strata.0, ctx.strata.1, MAX_BANDS);
    let projector = PointProjector::default();
    let sites: Vec<(Option<SiteEstimate>, Counters)> = pixels
        .par_iter()
        .map(|&(x, y)| {
            let mut c = Counters::default();
            let site = measure_site(
                ctx,
                &tables,
                (x, y),
                (materials, candidates),
                (&brdfs, &even),
                &projector,
                &mut c,
            );
            (site, c)
        })
        .collect();
    let scale = 1.0 / (f64::from(s.spp.max(1)) * f64::from(ctx.vertex_samples.max(1)));
    let mut sums: Vec<Option<SiteSums>> = vec![None; materials.len()];
    for (site, c) in sites {
        counters.merge(&c);
        let Some(site) = site else { continue };
        sums[site.material as usize]
            .get_or_insert_with(SiteSums::default)
            .add(&site.cached_error, site.variance * scale);
    }
    for (o, s) in out.iter_mut().zip(sums) {
        *o = s.map(SiteSums::decide);
    }
    out
}

/// A material's site sums and, for their spread, Σ d² of the paired site
/// differences d = cached_n − path.
#[derive(Clone, Default)]
struct SiteSums {
    estimate: PilotEstimate,
    squares: [f64; MAX_BANDS],
}

impl SiteSums {
    fn add(&mut self, cached: &[f64; MAX_BANDS], path: f64) {
        let e = &mut self.estimate;
        e.sites += 1;
        e.path_error += path;
        for ((a, q), b) in e.cached_error.iter_mut().zip(&mut self.squares).zip(cached) {
            *a += b;
            *q += (b - path).powi(2);
        }
    }

    /// The module doc's decision: the paired upper bound on cached − path
    /// per n, cached at the n that minimises it if it is below zero.
    fn decide(self) -> PilotEstimate {
        let mut e = self.estimate;
        let sites = f64::from(e.sites);
        for (n, se) in e.margin_error.iter_mut().enumerate() {
            let sum = e.cached_error[n] - e.path_error;
            let spread = (self.squares[n] - sum * sum / sites).max(0.0);
            *se = (sites / (sites - 1.0).max(1.0) * spread).sqrt();
        }
        let bound = |n: usize| {
            e.cached_error[n - 1] - e.path_error + PILOT_CONFIDENCE_Z * e.margin_error[n - 1]
        };
        let best = (2..=MAX_BANDS)
            .min_by(|&a, &b| bound(a).total_cmp(&bound(b)))
            .expect("band range is not empty");
        e.bands = (bound(best) < 0.0).then_some(best);
        e
    }
}

/// The estimates at the camera hit of pixel (x, y), if it is a candidate's.
fn measure_site(
    ctx: &PilotContext,
    tables: &BoundaryTables,
    (x, y): (usize, usize),
    (materials, candidates): (&[MaterialShading], &[bool]),
    (brdfs, even): (&[AnyBrdf], &[bool]),
    projector: &PointProjector,
    counters: &mut Counters,
) -> Option<SiteEstimate> {
    let scene = ctx.scene;
    let ray = ctx
        .camera
        .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
    counters.rays += 1;
    let hit = scene.intersect(&ray)?;
    let index = hit.material as usize;
    if !candidates[index] {
        return None;
    }
    let (shading, ng) = shading_frame(&hit, scene.materials[index].double_sided);
    // φo = 0: the frame's x axis along wo's tangential part.
    let frame = Frame::from_normal_tangent(shading.n, -ray.dir);
    let wo = frame.to_local(-ray.dir);
    if wo.z <= 0.0 {
        return None;
    }
    let brdf = &brdfs[index];
    let split = &materials[index];
    // The part a split caches (zero when path traced): what V leaves out.
    let lambertian = match (split.mode, &split.envelope) {
        (ShadingMode::LambertianSplit, Some(e)) => e.at(wo),
        (ShadingMode::LambertianSplit, None) => {
            brdf.lambertian_part(wo).map_or(Rgb::ZERO, |(l, _)| l)
        }
        _ => Rgb::ZERO,
    };
    let settings = ctx.settings;
    let (m, n) = (tables.theta_strata, tables.phi_strata);
    let cell = std::f64::consts::PI / (m * n) as f64;
    let pixel = (y * settings.width + x) as u32;
    let fi = projector.project(brdf, wo, even[index]);
    let footprint = pixel_footprint(ctx.camera, x, y, hit.p, ng);
    let mut strata = Strata::default();
    let estimate = crate::integrators::gather_estimator(scene, ctx.params);
    let rule = RadiusRule::new(&settings.cache);
    // PILOT_GATHERS independent gathers (module doc).
    const G: usize = PILOT_GATHERS;
    let mut truth = [[0.0f64; 3]; G];
    let mut first = [[0.0f64; 3]; G];
    let mut weighted: [Vec<[f64; 3]>; G] = std::array::from_fn(|_| vec![[0.0f64; 3]; m * n]);
    let mut radiance: [Vec<Rgb>; G] = std::array::from_fn(|_| vec![Rgb::ZERO; m * n]);
    // (f − c)² cos / p at gather A's directions, zero where the final pass's
    // continuation would read a record (the first hit's material is a
    // Table one) instead of tracing a path.
    let mut noise_weight = vec![[0.0f64; 3]; m * n];
    // Shaded values per gather, channel, band count and offset (0: none).
    let mut shaded = [[[[0.0f64; 5]; MAX_BANDS]; 3]; G];
    for g in 0..G {
        let key = hash2(DOMAIN_PILOT, hash2(pixel, g as u32));
        let query = HemisphereQuery {
            p: hit.p,
            frame,
            ng,
            depth: 1,
            strata: (m, n),
            seed: settings.seed,
            key,
        };
        let gather = gather_radiance::<MAX_COEFFICIENTS, _>(
            tables,
            &query,
            false,
            &mut strata,
            &estimate,
            counters,
        );
        radiance[g].copy_from_slice(strata.radiance());
        for (cell_index, &l) in strata.radiance().iter().enumerate() {
            let (j, k) = (cell_index / n, cell_index % n);
            let mut sampler = Sampler::new(settings.seed, DOMAIN_GATHER, key, cell_index as u32);
            let local = stratum_direction((j, k), (m, n), sampler.next_2d());
            let f = brdf.eval(wo, local);
            let pdf = if split.mode == ShadingMode::LambertianSplit {
                brdf.eval_pdf_remainder(wo, local).1
            } else {
                brdf.pdf(wo, local)
            };
            let w = f - lambertian;
            for ch in 0..3 {
                let (lc, fc, wc) = (f64::from(l[ch]), f64::from(f[ch]), f64::from(w[ch]));
                truth[g][ch] += cell * lc * fc;
                first[g][ch] += cell * lc * wc;
                if pdf > 0.0 && local.z > 0.0 {
                    weighted[g][cell_index][ch] =
                        lc * wc * (f64::from(local.z) / f64::from(pdf)).sqrt();
                }
            }
            if g == 0 && pdf > 0.0 && local.z > 0.0 {
                counters.rays += 1;
                let first_hit =
                    scene.intersect(&spawn_ray(hit.p, ng, frame.from_local(local).normalize()));
                let traced = first_hit
                    .is_some_and(|h| materials[h.material as usize].mode != ShadingMode::Table);
                if traced {
                    for ch in 0..3 {
                        noise_weight[cell_index][ch] =
                            f64::from(w[ch]).powi(2) * f64::from(local.z) / f64::from(pdf);
                    }
                }
            }
        }
        // The record's radius before the glossy scale, by the overture's
        // rule (`cache::radius`): ½ the nearest hit, gradient-limited on
        // each channel's λ₀.
        let distances = (gather.min_distance, gather.harmonic_distance);
        let (_, limited_radius, _) = rule.limited(distances, |r| gather.limit_radius(r));
        // Σ_{i<n²} (λ_i + δ·∇λ_i) f_i(wo) at δ = 0 and ±δ_n t, ±δ_n b.
        for ch in 0..3 {
            let (lambda, gt, gb) = (
                &gather.coefficients.channels[ch].0,
                &gather.grad_t.channels[ch].0,
                &gather.grad_b.channels[ch].0,
            );
            let (mut s0, mut st, mut sb) = (0.0f64, 0.0f64, 0.0f64);
            let mut i = 0;
            for (band, out) in shaded[g][ch].iter_mut().enumerate() {
                while i < (band + 1) * (band + 1) {
                    s0 += f64::from(lambda[i]) * fi[ch][i];
                    st += f64::from(gt[i]) * fi[ch][i];
                    sb += f64::from(gb[i]) * fi[ch][i];
                    i += 1;
                }
                let delta = f64::from(rule.mean_extrapolation(limited_radius, band + 1, footprint));
                *out = [
                    s0,
                    s0 + delta * st,
                    s0 - delta * st,
                    s0 + delta * sb,
                    s0 - delta * sb,
                ];
            }
        }
    }
    // Every estimate below is the mean over the gathers' pairs (A, B) of
    // the two-gather estimate (a U-statistic: unbiased as each pair's term).
    let pairs: Vec<(usize, usize)> = (0..G)
        .flat_map(|a| (a + 1..G).map(move |b| (a, b)))
        .collect();
    let per_pair = 1.0 / pairs.len() as f64;
    let mut cached_error = [0.0f64; MAX_BANDS];
    let mut variance = 0.0f64;
    let mut field = [0.0f64; 3];
    for &(ga, gb) in &pairs {
        for (band, e) in cached_error.iter_mut().enumerate() {
            for ch in 0..3 {
                let (a, b) = (&shaded[ga][ch][band], &shaded[gb][ch][band]);
                // Truncation error² from independent gathers, plus the
                // record's noise at the typical lookup offset (the mean of
                // its four).
                let bias2 = (truth[ga][ch] - a[0]) * (truth[gb][ch] - b[0]);
                let noise = (1..5).map(|o| (a[o] - b[o]).powi(2)).sum::<f64>() / 8.0;
                *e += per_pair * (bias2 + noise);
            }
        }
        for ch in 0..3 {
            let second: f64 = (0..m * n)
                .map(|c| cell * weighted[ga][c][ch] * weighted[gb][c][ch])
                .sum();
            field[ch] += per_pair * (second - first[ga][ch] * first[gb][ch]);
            // The continuation's own noise where it traces a path: per cell
            // σ² ≈ ½ (L_A − L_B)².
            variance += per_pair
                * (0..m * n)
                    .map(|c| {
                        let d = f64::from(radiance[ga][c][ch] - radiance[gb][c][ch]);
                        cell * 0.5 * d * d * noise_weight[c][ch]
                    })
                    .sum::<f64>();
        }
    }
    variance += field.iter().map(|v| v.max(0.0)).sum::<f64>();
    Some(SiteEstimate {
        material: hit.material,
        cached_error,
        variance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normal deviates from xorshift64 + Box–Muller (deterministic).
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn sample(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    /// Fraction of 400 simulated materials (11 sites, the default scene's
    /// gold sphere) cached, by the margin rule and by the bare minimum, when
    /// each site's cached error at every n is `mean + sd · z` (independent
    /// over n: the worst case for picking the smallest sum) against a path
    /// error of 1.
    fn cached_fraction(mean: f64, sd: f64) -> (f64, f64) {
        let mut normal = Normal(0x9e37_79b9_7f4a_7c15);
        let (mut margin, mut bare) = (0, 0);
        let trials = 400;
        for _ in 0..trials {
            let mut sums = SiteSums::default();
            for _ in 0..11 {
                let cached: [f64; MAX_BANDS] = std::array::from_fn(|_| mean + sd * normal.sample());
                sums.add(&cached, 1.0);
            }
            let bare_min = (2..=MAX_BANDS)
                .map(|n| sums.estimate.cached_error[n - 1])
                .fold(f64::INFINITY, f64::min);
            bare += usize::from(bare_min < sums.estimate.path_error);
            margin += usize::from(sums.decide().bands.is_some());
        }
        (margin as f64 / trials as f64, bare as f64 / trials as f64)
    }

    /// Three times the path tracer's error, site noise twice that: the
    /// bare minimum of nine sums caches about 3/4 of such materials
    /// (P(z < −1.1) ≈ 0.135 per n); the margin, P(z < −3.1) per n, about
    /// 1 %. Bounds: 5 % (a binomial of 400 at 1 % exceeds it with
    /// probability < 1e-6) and 50 % for the bare rule.
    #[test]
    fn pilot_does_not_cache_on_a_lucky_sum() {
        let (margin, bare) = cached_fraction(3.0, 6.0);
        eprintln!("cached: margin rule {margin}, bare minimum {bare}");
        assert!(margin <= 0.05, "margin rule cached {margin}");
        assert!(bare >= 0.5, "the bare rule should fail here: {bare}");
    }

    /// A third of the path tracer's error with site noise 0.6: the margin
    /// rule still caches (sum 3.7 ± 2.0 below 11 − 2 · 2.0 with P ≈ 0.95 per
    /// n, and the smallest of nine bounds decides: ≈ 1).
    #[test]
    fn pilot_caches_a_clear_gain() {
        let (margin, bare) = cached_fraction(1.0 / 3.0, 0.6);
        eprintln!("cached: margin rule {margin}, bare minimum {bare}");
        assert!(margin >= 0.95, "margin rule cached only {margin}");
    }
}
