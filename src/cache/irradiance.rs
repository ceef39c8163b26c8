//! The irradiance cache (`--integrator irradiance-cache`, the diffuse
//! baseline): records of indirect irradiance with Ward–Heckbert gradients,
//! their store and lookup, the gather that makes them and the overture work
//! per pixel.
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
//! # Record conventions
//! World space; `grad_t[c]` is the translational gradient of channel c (a
//! vector in the record's tangent plane, irradiance per metre) and
//! `grad_r[c]` the rotational gradient (irradiance per radian): rotating the
//! normal by a small angle δ about the unit axis a changes E_c by δ a·grad_r\[c\],
//! so E_c(n) ≈ E_c + (n_i × n)·grad_r\[c\]. Irradiance is *indirect* only (the
//! emission seen by the gather rays is the pixel's NEE, not the cache's).
//!
//! # Gradients from the strata ([`super::hemisphere`])
//! Every cosine-stratified cell carries projected solid angle π/(MN), so
//! E = π/(MN) Σ L_jk (exact for cell-constant radiance). The gradients use
//! the *cell-constant model* throughout, with exact cell integrals instead of
//! the per-sample tan θ of the course notes (which blows up in the last row):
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
//! These are the closed form, for the basis function cos θ, of the boundary
//! terms the radiance cache tabulates for any basis
//! ([`super::radiance_gather::BoundaryTables`]; the two agree, tested there).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::hemisphere::{gather_strata, summarize, GatherRay, HemisphereQuery, Strata};
use super::overture::{
    neighbour_clamp_spheres, pixel_footprint, run_passes, slot_probe, FillReport, OvertureRecords,
    PassPlan, PassTile,
};
use super::radius::RadiusRule;
use super::temporal::{
    budget, refresh_cells, CellRefresh, Motion, StoredStrata, StrataSite, TemporalReport,
};
use super::{Metric, SphereIndex, MIN_WEIGHT};
use crate::color::Rgb;
use crate::geometry::shading_frame;
use crate::math::sampler::hash2;
use crate::math::Sampler;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Counters;

/// One cache record. 120 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrradianceRecord {
    /// Position (world).
    pub p: Vec3,
    /// Unit shading normal (world).
    pub n: Vec3,
    /// Indirect irradiance E (W m⁻², per channel).
    pub irradiance: Rgb,
    /// Translational gradients ∂E_c/∂x, one world vector per channel.
    pub grad_t: [Vec3; 3],
    /// Rotational gradients, one world vector per channel.
    pub grad_r: [Vec3; 3],
    /// Validity radius R (world units) after all clamps.
    pub radius: f32,
    /// ½ min hit distance of the gather before clamps (the slot probe's bound).
    pub geometric_radius: f32,
    /// World size of one pixel at the record (for the [R_min, R_max] clamp and
    /// the debug view).
    pub pixel_footprint: f32,
    /// Pixel (x, y) whose centre ray created the record, and the overture pass.
    pub pixel: [u16; 2],
    pub pass: u16,
}

impl IrradianceRecord {
    /// E extrapolated to (p, n) with both gradients, clamped at 0 per channel.
    #[inline]
    pub fn extrapolate(&self, p: Vec3, n: Vec3, use_gradients: bool) -> Rgb {
        if !use_gradients {
            return self.irradiance;
        }
        let dp = p - self.p;
        let axis = self.n.cross(n);
        let e = self.irradiance
            + Rgb::new(
                dp.dot(self.grad_t[0]) + axis.dot(self.grad_r[0]),
                dp.dot(self.grad_t[1]) + axis.dot(self.grad_r[1]),
                dp.dot(self.grad_t[2]) + axis.dot(self.grad_r[2]),
            );
        e.max(Rgb::ZERO)
    }
}

/// The filled cache: records and their index, read-only during rendering.
#[derive(Debug, Default)]
pub struct IrradianceCache {
    pub records: Vec<IrradianceRecord>,
    /// Each record's gather cells when the cache keeps them (a temporal
    /// cache, [`super::temporal`]: `cells` ≠ 0 asks new records to keep
    /// theirs).
    pub strata: StoredStrata,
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
        self.records.len() * std::mem::size_of::<IrradianceRecord>()
            + self.index.memory_bytes()
            + self.strata.memory_bytes()
    }
}

/// What an irradiance gather returns.
#[derive(Clone, Copy, Debug)]
pub struct IrradianceGather {
    pub irradiance: Rgb,
    pub grad_t: [Vec3; 3],
    pub grad_r: [Vec3; 3],
    /// Minimum hit distance over rays ≤ 80° from the normal (∞ if none hit).
    pub min_distance: f32,
    /// Harmonic mean hit distance over the same rays (∞ if none hit).
    pub harmonic_distance: f32,
}

/// Gathers an irradiance record at `q`: the M × N rays through `estimate`
/// ([`gather_strata`]), then E and its gradients (module doc).
pub fn gather_irradiance<E>(
    q: &HemisphereQuery,
    strata: &mut Strata,
    estimate: &E,
    counters: &mut Counters,
) -> IrradianceGather
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let summary = gather_strata(q, strata, estimate, counters);
    let (irradiance, grad_t, grad_r) =
        irradiance_gradients(q, (strata.radiance(), strata.distance()));
    IrradianceGather {
        irradiance,
        grad_t,
        grad_r,
        min_distance: summary.min_distance,
        harmonic_distance: summary.harmonic_distance,
    }
}

/// E, ∇_t E and ∇_r E (world vectors per channel) of the gathered strata
/// (module doc).
pub fn irradiance_gradients(
    q: &HemisphereQuery,
    (radiance, distance): (&[Rgb], &[f32]),
) -> (Rgb, [Vec3; 3], [Vec3; 3]) {
    let (m, n) = q.strata;
    let at = |j: usize, k: usize| j * n + k;
    let theta_edge = |j: usize| ((j as f32 / m as f32).sqrt()).asin();
    let phi_edge = |k: usize| 2.0 * PI * k as f32 / n as f32;

    // Irradiance: π/(MN) Σ L.
    let sum: Rgb = radiance.iter().copied().sum();
    let irradiance = sum * (PI / (m * n) as f32);

    // Rotational gradient (local xy), exact cell integrals.
    let mut rot = [Vec2::ZERO; 3];
    for j in 0..m {
        let (t0, t1) = (theta_edge(j), theta_edge(j + 1));
        let sin2_integral = 0.5 * ((t1 - t0) - (t1.sin() * t1.cos() - t0.sin() * t0.cos()));
        for k in 0..n {
            let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
            let v = sin2_integral * Vec2::new(p1.cos() - p0.cos(), p1.sin() - p0.sin());
            let l = radiance[at(j, k)];
            for (c, r) in rot.iter_mut().enumerate() {
                *r += l[c] * v;
            }
        }
    }

    // Translational gradient (local xy), Ward–Heckbert boundary terms.
    let mut trans = [Vec2::ZERO; 3];
    for k in 0..n {
        let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
        let u_k = Vec2::new(p1.sin() - p0.sin(), p0.cos() - p1.cos());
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
        let v_k = Vec2::new(-p0.sin(), p0.cos());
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

    let to_world = |v: Vec2| q.frame.t * v.x + q.frame.b * v.y;
    (irradiance, trans.map(to_world), rot.map(to_world))
}

impl OvertureRecords for IrradianceCache {
    type Tile = IrradianceTile;
    fn record_count(&self) -> usize {
        self.records.len()
    }
    fn append(&mut self, tile: IrradianceTile) -> usize {
        let n = tile.records.len();
        self.records.extend(tile.records);
        self.strata.append(tile.strata);
        n
    }
    fn neighbour_clamp(&mut self, first_new: usize) -> u64 {
        neighbour_clamp(&mut self.records, first_new)
    }
    fn rebuild_index(&mut self, min_quality: f32) {
        IrradianceCache::rebuild_index(self, min_quality);
    }
}

/// Records one overture tile makes, with their cells when kept.
#[derive(Default)]
pub struct IrradianceTile {
    pub records: Vec<IrradianceRecord>,
    strata: StoredStrata,
}

/// Fills the cache with the overture passes `settings.cache.overture_spacings`;
/// `estimate` is the radiance a gather ray brings.
pub fn fill<E>(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    estimate: &E,
) -> (IrradianceCache, FillReport)
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    let c = &settings.cache;
    let cache = IrradianceCache {
        use_gradients: c.use_gradients,
        min_quality: c.quality * c.quality_adjustment,
        ..IrradianceCache::default()
    };
    extend(
        scene,
        camera,
        settings,
        estimate,
        cache,
        &PassPlan::all(settings),
    )
}

/// The overture passes `plan` starting from `cache` (a cache file's
/// records): sites they cover are skipped, new records are neighbour-clamped
/// against them. With a share the result holds only its new records,
/// unclamped ([`PassPlan::share`]).
pub fn extend<E>(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    estimate: &E,
    mut cache: IrradianceCache,
    plan: &PassPlan,
) -> (IrradianceCache, FillReport)
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    let c = &settings.cache;
    let metric = Metric::new(c.metric, c.quality, c.max_angle_degrees);
    let mut part = IrradianceCache {
        use_gradients: cache.use_gradients,
        min_quality: cache.min_quality,
        ..IrradianceCache::default()
    };
    let report = run_passes(
        settings,
        &mut cache,
        plan,
        &mut part,
        |cache, pixel, strata, out| {
            visit_pixel(
                scene, camera, settings, estimate, cache, &metric, pixel, strata, out,
            );
        },
    );
    (if plan.share.is_some() { part } else { cache }, report)
}

/// Overture work at one pixel centre: look up; on a miss gather a new record.
#[allow(clippy::too_many_arguments)]
fn visit_pixel<E>(
    scene: &Scene,
    camera: &PerspectiveCamera,
    settings: &RenderSettings,
    estimate: &E,
    cache: &IrradianceCache,
    metric: &Metric,
    (pass, x, y): (usize, usize, usize),
    strata: &mut Strata,
    out: &mut PassTile<IrradianceTile>,
) where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let c = &settings.cache;
    // The camera ray through the pixel centre and its cacheable hit.
    let ray = camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
    out.stats.counters.rays += 1;
    let Some(hit) = scene.intersect(&ray) else {
        return;
    };
    let material = &scene.materials[hit.material as usize];
    let (frame, ng) = shading_frame(&hit, material.double_sided);
    let wo = frame.to_local(-ray.dir);
    let brdf = material.brdf_at_color(&scene.textures, hit.uv, hit.color);
    if brdf.lambertian_part(wo).is_none() {
        return;
    }

    // Lookup: merged records plus this tile's own, in creation order, and
    // the largest reach min(R_k, R_geom,k) − d_k of the serving records.
    let (mut weight, mut reach) = (0.0f32, 0.0f32);
    let mut visit = |r: &IrradianceRecord| {
        if let Some(w) = metric.weight(r, hit.p, frame.n) {
            weight += w;
            reach = reach.max(r.radius.min(r.geometric_radius) - (hit.p - r.p).length());
        }
    };
    cache
        .index
        .for_each_overlapping(hit.p, 0.0, |i| visit(&cache.records[i as usize]));
    out.new.records.iter().for_each(&mut visit);
    out.stats.lookups += 1;
    let pixel = (y * settings.width + x) as u32;
    if weight > MIN_WEIGHT {
        let key = hash2(pass as u32, pixel);
        if !slot_probe(
            scene,
            (settings.seed, key),
            (hit.p, ng, &frame),
            reach,
            &mut out.stats.counters,
        ) {
            out.stats.hits += 1;
            return;
        }
        out.stats.slot_records += 1;
    }

    // Gather a new record.
    let query = HemisphereQuery {
        p: hit.p,
        frame,
        ng,
        depth: 1,
        strata: (c.gather_theta as usize, c.gather_phi as usize),
        seed: settings.seed,
        key: hash2(pass as u32, pixel),
    };
    let g = gather_irradiance(&query, strata, estimate, &mut out.stats.counters);
    out.stats.gather_rays += u64::from(c.gather_theta * c.gather_phi);
    let footprint = pixel_footprint(camera, x, y, hit.p, ng);
    let (record, limited) = record_of(c, &query, &g, footprint, (pass, x, y));
    out.stats.gradient_limited += limited;
    out.new.records.push(record);
    if cache.strata.cells != 0 {
        out.new.strata.cells = cache.strata.cells;
        let site = StrataSite {
            frame,
            ng,
            key: query.key,
        };
        out.new
            .strata
            .push(site, strata.radiance(), strata.distance());
    }
}

/// The record of gather `g` at `q` (placed by pass `pass` at pixel (x, y)):
/// the validity radius (`radius.rs`: the gradient limit on each channel's E,
/// the gradient scaled where the rule says), and how many channels the limit
/// bound.
fn record_of(
    c: &crate::settings::CacheSettings,
    q: &HemisphereQuery,
    g: &IrradianceGather,
    footprint: f32,
    (pass, x, y): (usize, usize, usize),
) -> (IrradianceRecord, u64) {
    let limit = |radius: &mut f32| {
        let mut limited = 0;
        for ch in 0..3 {
            let norm = g.grad_t[ch].length();
            if norm > 0.0 && g.irradiance[ch] / norm < *radius {
                *radius = g.irradiance[ch] / norm;
                limited += 1;
            }
        }
        limited
    };
    let r = RadiusRule::new(c).radius((g.min_distance, g.harmonic_distance), limit, 0, footprint);
    let grad_t = match r.gradient_scale {
        Some(scale) => g.grad_t.map(|v| v * scale),
        None => g.grad_t,
    };
    let record = IrradianceRecord {
        p: q.p,
        n: q.frame.n,
        irradiance: g.irradiance,
        grad_t,
        grad_r: g.grad_r,
        radius: r.radius,
        geometric_radius: r.geometric,
        pixel_footprint: footprint,
        pixel: [x as u16, y as u16],
        pass: pass as u16,
    };
    (record, r.gradient_limited)
}

/// One frame's temporal update of `cache` (records carried from the previous
/// frame with their cells), as [`super::temporal`] says and as
/// [`super::radiance::refresh_radiance`] does for radiance records: drop the
/// records moving geometry reaches, re-trace cells, re-compute E and its
/// gradients where cells changed (the radius never grows).
pub fn refresh_irradiance<E>(
    settings: &RenderSettings,
    estimate: &E,
    cache: &mut IrradianceCache,
    motion: Option<&Motion>,
    refresh: f32,
) -> TemporalReport
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    let c = &settings.cache;
    let cells = cache.strata.cells;
    assert_eq!(
        cache.strata.len(),
        cache.records.len(),
        "every carried record keeps its cells"
    );
    let (mut report, keep) =
        TemporalReport::start(cache.records.iter().map(|r| (r.p, r.radius)), cells, motion);
    let Some(keep) = keep else {
        return report;
    };
    if report.records_dropped > 0 {
        cache.strata.retain(&keep);
        let mut k = keep.iter();
        cache.records.retain(|_| *k.next().unwrap_or(&true));
    }
    let per_record = budget(refresh, cells);
    let strata = &mut cache.strata;
    let results: Vec<(CellRefresh, bool, Counters)> = cache
        .records
        .par_iter_mut()
        .zip(strata.sites.par_iter())
        .zip(strata.radiance.par_chunks_mut(cells))
        .zip(strata.distance.par_chunks_mut(cells))
        .zip(strata.age.par_chunks_mut(cells))
        .map_init(Vec::new, |order, ((((record, site), l), d), a)| {
            let mut counters = Counters::default();
            let q = HemisphereQuery {
                p: record.p,
                frame: site.frame,
                ng: site.ng,
                depth: 1,
                strata: (c.gather_theta as usize, c.gather_phi as usize),
                seed: settings.seed,
                key: site.key,
            };
            let done = refresh_cells(
                &q,
                (l, d, a),
                motion,
                per_record,
                estimate,
                &mut counters,
                order,
            );
            let mut shrunk = false;
            if done.changed {
                let summary = summarize(&q, d);
                let (irradiance, grad_t, grad_r) = irradiance_gradients(&q, (l, d));
                let g = IrradianceGather {
                    irradiance,
                    grad_t,
                    grad_r,
                    min_distance: summary.min_distance,
                    harmonic_distance: summary.harmonic_distance,
                };
                let placed = (
                    record.pass as usize,
                    record.pixel[0] as usize,
                    record.pixel[1] as usize,
                );
                let (new, _) = record_of(c, &q, &g, record.pixel_footprint, placed);
                shrunk = new.radius < record.radius;
                *record = IrradianceRecord {
                    radius: new.radius.min(record.radius),
                    geometric_radius: new.geometric_radius.min(record.geometric_radius),
                    ..new
                };
            }
            (done, shrunk, counters)
        })
        .collect();
    report.tally(results, cache.records.len());
    let min_quality = cache.min_quality;
    cache.rebuild_index(min_quality);
    report.seconds = start.elapsed().as_secs_f64();
    report
}

/// Neighbour clamping (Křivánek et al. 2006) of irradiance records; see
/// [`neighbour_clamp_spheres`].
pub fn neighbour_clamp(records: &mut [IrradianceRecord], first_new: usize) -> u64 {
    let mut spheres: Vec<(Vec3, f32)> = records.iter().map(|r| (r.p, r.radius)).collect();
    let shrunk = neighbour_clamp_spheres(&mut spheres, first_new);
    for (r, (_, radius)) in records.iter_mut().zip(spheres) {
        r.radius = radius;
    }
    shrunk
}
