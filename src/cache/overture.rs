//! Filling the cache: overture passes over the image at coarse-to-fine pixel
//! spacing (Mitsuba 0.6 `irrcache` "overture"; Křivánek et al. 2008 course,
//! ch. 3), then a read-only final pass (the integrator).
//!
//! Determinism: a pass visits the pixel centres on its spacing grid tile by
//! tile. A tile sees the records merged before the pass (through the index)
//! plus its own new records in creation order, never another tile's, so what it
//! creates does not depend on scheduling. After the pass the tile buffers are
//! merged in tile order, neighbour clamping runs in that order, and the index
//! is rebuilt; a record's gather streams are keyed by (pass, pixel). Hence the
//! cache, and the image, are identical for any thread count.
//!
//! A new record's radius follows the one rule in [`super::radius`]; at merge,
//! neighbour clamping R_i ≤ R_j + ‖p_i − p_j‖ runs both ways for all pairs
//! whose spheres overlap (Křivánek et al. 2006; R_j ≥ R_min, so the floor
//! survives).
//!
//! A covered pixel still gets a record when its slot probe ([`slot_probe`])
//! finds geometry within the serving records' reach: thin gaps that no
//! gather saw (e.g. a light fixture 1 cm below a ceiling) then get records of
//! their own, and neighbour clamping bounds the records across the gap.

use std::time::Instant;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{RenderSettings, TILE_SIZE};
use crate::stats::Counters;

/// What filling cost, per pass.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FillReport {
    /// Pixel spacing of each overture pass.
    pub spacings: Vec<u32>,
    /// Records created by each pass (before merge; all are kept).
    pub pass_records: Vec<usize>,
    /// Wall-clock seconds of each pass (gathers + merge + index rebuild).
    pub pass_seconds: Vec<f64>,
    /// Seconds spent merging and neighbour clamping, all passes.
    pub merge_seconds: f64,
    /// Cache lookups made by the overture passes, and how many found records.
    pub lookups: u64,
    pub hits: u64,
    /// Gather rays (first segments; their path continuations are in `counters`).
    pub gather_rays: u64,
    /// Radii shrunk by neighbour clamping, and by gradient limiting.
    pub neighbour_clamped: u64,
    pub gradient_limited: u64,
    /// Records created at covered pixels whose slot probe found over-reach.
    pub slot_records: u64,
    /// Rays and shadow rays of the overture (camera rays, gathers, continuations).
    pub counters: Counters,
}

/// The final pass's side of a cache's stats.
#[derive(Clone, Copy, Debug)]
pub struct FinalPassStats {
    pub lookups: u64,
    pub hits: u64,
    pub seconds: f64,
}

impl FillReport {
    /// The stats-JSON fields every cache reports (records, rays, lookups and
    /// hit rates, time per phase, radius clamps, memory); each cache's report
    /// adds its own.
    pub fn stats_json(
        &self,
        records: usize,
        memory_bytes: usize,
        overture_seconds: f64,
        last: FinalPassStats,
    ) -> serde_json::Map<String, serde_json::Value> {
        let lookups = last.lookups + self.lookups;
        let hits = last.hits + self.hits;
        let value = serde_json::json!({
            "records": records,
            "gather_rays": self.gather_rays,
            "gather_rays_per_record": self.gather_rays as f64 / records.max(1) as f64,
            "overture_rays": self.counters.rays,
            "overture_shadow_rays": self.counters.shadow_rays,
            "lookups": lookups,
            "lookup_hit_rate": hits as f64 / lookups.max(1) as f64,
            "final_lookups": last.lookups,
            "final_hit_rate": last.hits as f64 / last.lookups.max(1) as f64,
            "overture_lookups": self.lookups,
            "overture_hit_rate": self.hits as f64 / self.lookups.max(1) as f64,
            "overture_spacings": self.spacings,
            "records_per_pass": self.pass_records,
            "seconds_per_pass": self.pass_seconds,
            "seconds_merge": self.merge_seconds,
            "seconds_overture": overture_seconds,
            "seconds_final_pass": last.seconds,
            "neighbour_clamped": self.neighbour_clamped,
            "gradient_limited": self.gradient_limited,
            "slot_records": self.slot_records,
            "cache_memory_bytes": memory_bytes,
        });
        match value {
            serde_json::Value::Object(map) => map,
            _ => serde_json::Map::new(),
        }
    }
}

/// World size of one pixel at `p` on the plane with normal `n`: the square root
/// of the area the pixel's footprint covers on that plane.
pub fn pixel_footprint(camera: &PerspectiveCamera, x: usize, y: usize, p: Vec3, n: Vec3) -> f32 {
    let on_plane = |fx: f32, fy: f32| {
        let r = camera.generate_ray(Vec2::new(fx, fy));
        let denominator = r.dir.dot(n);
        if denominator.abs() < 1e-6 {
            return None;
        }
        let t = (p - r.origin).dot(n) / denominator;
        (t > 0.0).then(|| r.at(t))
    };
    let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
    match (
        on_plane(fx, fy),
        on_plane(fx + 1.0, fy),
        on_plane(fx, fy + 1.0),
    ) {
        (Some(c), Some(a), Some(b)) => (a - c).cross(b - c).length().sqrt(),
        _ => {
            // Grazing plane: distance × the angle between neighbouring pixel rays.
            let c = camera.generate_ray(Vec2::new(fx, fy));
            let a = camera.generate_ray(Vec2::new(fx + 1.0, fy));
            (p - c.origin).length() * c.dir.angle_between(a.dir)
        }
    }
}

/// Sampler domain of the overture's slot probes.
pub const DOMAIN_SLOT: u32 = 0x736c_6f74;
/// Rays of the overture's slot probe ([`slot_probe`]).
pub const SLOT_PROBE_RAYS: u32 = 8;

/// Whether geometry closer than 2·`reach` lies within 80° of the normal at a
/// covered site (p, ng, frame): then the serving records over-reach (a record
/// at p_k with R_k = ½ min distance cannot see such geometry from within
/// R_k − d_k of the site by the triangle inequality, unless its gather missed
/// a thin feature, e.g. the 1 cm slot between a light fixture and the
/// ceiling), and the site gets its own record, which neighbour clamping then
/// bounds the others by. Eight cosine-distributed probe rays, deterministic
/// per (seed, key).
pub fn slot_probe(
    scene: &Scene,
    (seed, key): (u64, u32),
    (p, ng, frame): (Vec3, Vec3, &crate::math::Frame),
    reach: f32,
    counters: &mut Counters,
) -> bool {
    if reach <= 0.0 {
        return false;
    }
    let sin2_max = super::hemisphere::RADIUS_MAX_THETA_DEGREES
        .to_radians()
        .sin()
        .powi(2);
    for k in 0..SLOT_PROBE_RAYS {
        let mut sampler = crate::math::Sampler::new(seed, DOMAIN_SLOT, key, k);
        let u = sampler.next_2d();
        let sin2 = sin2_max * (k as f32 + u.x) / SLOT_PROBE_RAYS as f32;
        let (sin_t, cos_t) = (sin2.sqrt(), (1.0 - sin2).sqrt());
        let phi = std::f32::consts::TAU * u.y;
        let local = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
        let mut ray = crate::geometry::spawn_ray(p, ng, frame.from_local(local));
        ray.tmax = 2.0 * reach;
        counters.shadow_rays += 1;
        if scene.occluded(&ray) {
            return true;
        }
    }
    false
}

/// The render's tiles as [x0, y0, x1, y1], row-major (the merge order).
pub fn tiles(w: usize, h: usize) -> Vec<[usize; 4]> {
    (0..h.div_ceil(TILE_SIZE))
        .flat_map(|ty| {
            (0..w.div_ceil(TILE_SIZE)).map(move |tx| {
                [
                    tx * TILE_SIZE,
                    ty * TILE_SIZE,
                    ((tx + 1) * TILE_SIZE).min(w),
                    ((ty + 1) * TILE_SIZE).min(h),
                ]
            })
        })
        .collect()
}

/// A pool with the settings' thread count (None: rayon's global pool).
pub fn thread_pool(settings: &RenderSettings) -> Option<rayon::ThreadPool> {
    let threads = settings.threads.unwrap_or_else(rayon::current_num_threads);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .ok()
}

/// What one tile of an overture pass adds to the report (both caches).
#[derive(Clone, Debug, Default)]
pub struct TileStats {
    pub counters: Counters,
    pub lookups: u64,
    pub hits: u64,
    pub gather_rays: u64,
    pub gradient_limited: u64,
    pub slot_records: u64,
}

/// One tile's output: the records it made (`R`: the cache's own layout) and
/// its statistics.
#[derive(Default)]
pub struct PassTile<R> {
    pub new: R,
    pub stats: TileStats,
}

/// What the shared overture driver ([`run_passes`]) needs of a cache.
pub trait OvertureRecords: Sync {
    /// Records one tile makes, before they are merged.
    type Tile: Default + Send;
    /// Records merged so far.
    fn record_count(&self) -> usize;
    /// Append a tile's records (tiles arrive in tile order); returns how many.
    fn append(&mut self, tile: Self::Tile) -> usize;
    /// Neighbour clamping of the records from `first_new` on; returns how many shrank.
    fn neighbour_clamp(&mut self, first_new: usize) -> u64;
    fn rebuild_index(&mut self, min_quality: f32);
}

/// Which overture work one call does: passes `passes` (a range of
/// indices into the spacings) over every tile, merged after each; or, with
/// `share = Some((i, n))`, the single pass `passes.start` over the i-th of n
/// contiguous runs of tiles (1-based), left unmerged — a part of a
/// distributed pass that `radcache cache merge` appends in tile order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PassPlan {
    pub passes: std::ops::Range<usize>,
    pub share: Option<(usize, usize)>,
}

impl PassPlan {
    /// Every pass of the settings over every tile.
    pub fn all(settings: &RenderSettings) -> PassPlan {
        PassPlan {
            passes: 0..settings.cache.overture_spacings.len(),
            share: None,
        }
    }
}

/// The tiles `[first, last)` of share `(i, n)` of `count` tiles: contiguous
/// runs in tile order, sizes differing by at most one.
pub fn share_range(count: usize, (i, n): (usize, usize)) -> std::ops::Range<usize> {
    (i - 1) * count / n..i * count / n
}

/// The overture passes both caches share: per pass, every tile visits its
/// pixel centres on the pass's spacing in parallel (reading the records
/// merged so far and the tile's own), then the tiles are merged in tile
/// order, neighbour-clamped and re-indexed — the same records for any
/// thread count, and for any split of a pass's tiles over processes merged
/// in tile order ([`PassPlan::share`]). `visit` is the cache's work at one
/// pixel `(pass, x, y)`. With a share, the tiles' records go into `part`
/// (appended in tile order, not clamped) and `cache` is left as it was.
pub fn run_passes<C, S>(
    settings: &RenderSettings,
    cache: &mut C,
    plan: &PassPlan,
    part: &mut C,
    visit: impl Fn(&C, (usize, usize, usize), &mut S, &mut PassTile<C::Tile>) + Sync,
) -> FillReport
where
    C: OvertureRecords,
    S: Default,
{
    let c = &settings.cache;
    let final_quality = c.quality * c.quality_adjustment;
    let mut report = FillReport {
        spacings: c.overture_spacings.clone(),
        ..FillReport::default()
    };
    let all_tiles = tiles(settings.width, settings.height);
    let tiles = match plan.share {
        Some(share) => &all_tiles[share_range(all_tiles.len(), share)],
        None => &all_tiles[..],
    };
    let pool = thread_pool(settings);
    let passes = match plan.share {
        Some(_) => plan.passes.start..plan.passes.start + 1,
        None => plan.passes.clone(),
    };
    for pass in passes {
        let Some(&spacing) = c.overture_spacings.get(pass) else {
            break;
        };
        let start = Instant::now();
        let spacing = spacing as usize;
        let shared: &C = cache;
        let run_tile = |tile: &[usize; 4]| -> PassTile<C::Tile> {
            let mut out = PassTile::default();
            let mut scratch = S::default();
            for y in (tile[1]..tile[3]).filter(|y| y % spacing == 0) {
                for x in (tile[0]..tile[2]).filter(|x| x % spacing == 0) {
                    visit(shared, (pass, x, y), &mut scratch, &mut out);
                }
            }
            out
        };
        let outputs: Vec<PassTile<C::Tile>> = match &pool {
            Some(pool) => pool.install(|| tiles.par_iter().map(run_tile).collect()),
            None => tiles.par_iter().map(run_tile).collect(),
        };

        // Merge in tile order, then neighbour clamping, then a new index.
        let merge_start = Instant::now();
        let target: &mut C = if plan.share.is_some() {
            &mut *part
        } else {
            &mut *cache
        };
        let first_new = target.record_count();
        let mut created = 0;
        for o in outputs {
            created += target.append(o.new);
            let s = &o.stats;
            report.counters.merge(&s.counters);
            report.lookups += s.lookups;
            report.hits += s.hits;
            report.gather_rays += s.gather_rays;
            report.gradient_limited += s.gradient_limited;
            report.slot_records += s.slot_records;
        }
        if plan.share.is_none() {
            report.neighbour_clamped += merge_pass(cache, first_new, settings);
            cache.rebuild_index(final_quality);
        }
        report.merge_seconds += merge_start.elapsed().as_secs_f64();
        report.pass_records.push(created);
        report.pass_seconds.push(start.elapsed().as_secs_f64());
    }
    report
}

/// The end of a pass after its records (from `first_new` on) were appended
/// in tile order: neighbour clamping when the settings ask for it; returns
/// how many radii shrank. The caller rebuilds the index.
pub fn merge_pass<C: OvertureRecords>(
    cache: &mut C,
    first_new: usize,
    settings: &RenderSettings,
) -> u64 {
    if settings.cache.neighbour_clamping {
        cache.neighbour_clamp(first_new)
    } else {
        0
    }
}

/// Neighbour clamping (Křivánek et al. 2006) of (centre, radius) spheres:
/// R_i ≤ R_j + ‖p_i − p_j‖ and R_j ≤ R_i + ‖p_i − p_j‖ for every new sphere i
/// (index ≥ `first_new`, in order) and every sphere j overlapping it.
/// Returns how many radii shrank.
pub fn neighbour_clamp_spheres(records: &mut [(Vec3, f32)], first_new: usize) -> u64 {
    if first_new == records.len() {
        return 0;
    }
    let index = super::SphereIndex::build(
        records.iter().map(|r| r.0).collect(),
        records.iter().map(|r| r.1).collect(),
    );
    let mut shrunk = 0;
    let mut neighbours = Vec::new();
    for i in first_new..records.len() {
        neighbours.clear();
        index.for_each_overlapping(records[i].0, records[i].1, |j| neighbours.push(j));
        neighbours.sort_unstable();
        for &j in &neighbours {
            let j = j as usize;
            if j == i {
                continue;
            }
            let d = (records[i].0 - records[j].0).length();
            if records[i].1 > records[j].1 + d {
                records[i].1 = records[j].1 + d;
                shrunk += 1;
            }
            if records[j].1 > records[i].1 + d {
                records[j].1 = records[i].1 + d;
                shrunk += 1;
            }
        }
    }
    shrunk
}
