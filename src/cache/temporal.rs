//! Temporal radiance caching: records carried from frame to frame of an
//! animation, their gathers refreshed a share at a time.
//!
//! # Reference
//! T. Tawara, K. Myszkowski, H.-P. Seidel, "Exploiting Temporal Coherence in
//! Final Gathering for Dynamic Scenes", CGI 2004: keep each record's
//! stratified gather, give every stratum an age, re-gather the oldest share
//! of strata per frame and first those whose rays see moving objects.
//!
//! # What a carried record keeps
//! Every cell of its M × N gather ([`super::hemisphere`]): the radiance, the
//! first-hit distance and the cell's age (frames since it was traced), plus
//! what rebuilds its [`HemisphereQuery`] (the geometric normal and the
//! sampler key; the rest is in the record). A cell's ray and its path
//! depend only on (seed, key, cell), so re-tracing a cell in an unchanged
//! scene returns exactly its stored value: refreshing adds no noise to
//! static light, and a record's value is that of a fresh gather at its site
//! in which each cell was traced at the frame of its last refresh.
//!
//! # One frame's update (before the overture)
//! [`Motion`] compares the frame's triangles with the previous frame's
//! (same topology; materials, lights and textures unchanged, else the cache
//! starts afresh). Then, per record:
//! 1. a record whose validity sphere meets a moved triangle (either pose) is
//!    dropped: its own surface, or geometry within its radius, moved; the
//!    overture re-places records where coverage is then missing;
//! 2. every cell whose ray segment (origin to the stored hit, or unbounded
//!    on a miss) meets a moved triangle at either pose is re-traced (the
//!    geometry it saw vanished, or new geometry stands in front of it);
//! 3. then the oldest cells up to `refresh · M · N` cells in all, ties by
//!    cell index rotated by the record's key (records do not all refresh the
//!    same rows in one frame);
//! 4. a record whose re-traced cells changed is re-projected (coefficients,
//!    gradients, distance statistics) and its radius becomes the smaller of
//!    the old one and the radius rule's for the new distances.
//!
//! Light that changes without moving geometry in a cell's ray (a shadow of
//! the moving object on a wall the cell sees) is picked up by step 3 only:
//! it is fully refreshed after ⌈1 / refresh⌉ frames.
//!
//! # Eviction
//! A record that no lookup read during [`EVICT_AFTER_FRAMES`] frames of a
//! moving camera is dropped before the frame's update (use marks set by the
//! lookups, `RadianceCache::used`).
//!
//! # What frame k depends on
//! The records carried into it (placed by frames since the cache last
//! started afresh, each at its placing frame's camera), the frame at which
//! each cell was last traced (the refresh history: a function of the frame
//! count since placement and of the moved triangles per frame), and frame k's
//! scene. Not on the thread count.

use glam::Vec3;

use super::hemisphere::{cell_world_ray, trace_cell, GatherRay, HemisphereQuery};
use crate::accel::Accel;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::math::{Frame, Sampler};
use crate::stats::Counters;

/// What rebuilds a carried record's gather query besides the record itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrataSite {
    /// The record's shading frame (its gather's local frame).
    pub frame: Frame,
    /// Geometric normal on the frame's side (ray offsetting).
    pub ng: Vec3,
    /// The record's sampler key.
    pub key: u32,
}

/// The cells of every record of a cache, in record order: `cells` per
/// record (empty when the cache does not keep them).
#[derive(Clone, Debug, Default)]
pub struct StoredStrata {
    pub cells: usize,
    pub sites: Vec<StrataSite>,
    pub radiance: Vec<Rgb>,
    pub distance: Vec<f32>,
    /// Frames since the cell was traced.
    pub age: Vec<u16>,
    /// Per record, frames with a moving camera since a lookup last read it
    /// (eviction, [`EVICT_AFTER_FRAMES`]).
    pub idle: Vec<u16>,
}

/// A carried record that no lookup read for this many frames of a moving
/// camera is evicted (it lies out of view; the overture re-places records
/// if the view comes back). Frames whose view is the previous frame's do
/// not count: a still camera evicts nothing.
pub const EVICT_AFTER_FRAMES: u16 = 8;

impl StoredStrata {
    /// Strata of `cells` cells per record.
    pub fn new(cells: usize) -> StoredStrata {
        StoredStrata {
            cells,
            ..StoredStrata::default()
        }
    }

    /// Records held.
    pub fn len(&self) -> usize {
        self.sites.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }

    /// Keep a freshly gathered record's cells (all of age 0).
    pub fn push(&mut self, site: StrataSite, radiance: &[Rgb], distance: &[f32]) {
        debug_assert_eq!(radiance.len(), self.cells);
        self.sites.push(site);
        self.radiance.extend_from_slice(radiance);
        self.distance.extend_from_slice(distance);
        self.age.resize(self.age.len() + radiance.len(), 0);
        self.idle.push(0);
    }

    /// Append another store's records (a tile's, in record order).
    pub fn append(&mut self, other: StoredStrata) {
        if other.sites.is_empty() {
            return;
        }
        debug_assert!(self.cells == other.cells || self.sites.is_empty());
        self.cells = other.cells;
        self.sites.extend(other.sites);
        self.radiance.extend(other.radiance);
        self.distance.extend(other.distance);
        self.age.extend(other.age);
        self.idle.extend(other.idle);
    }

    /// Keep the records whose `keep` is true (same order).
    pub fn retain(&mut self, keep: &[bool]) {
        let c = self.cells;
        let mut w = 0;
        for (r, &k) in keep.iter().enumerate() {
            if k {
                if w != r {
                    self.sites[w] = self.sites[r];
                    self.idle[w] = self.idle[r];
                    self.radiance.copy_within(r * c..(r + 1) * c, w * c);
                    self.distance.copy_within(r * c..(r + 1) * c, w * c);
                    self.age.copy_within(r * c..(r + 1) * c, w * c);
                }
                w += 1;
            }
        }
        self.sites.truncate(w);
        self.idle.truncate(w);
        self.radiance.truncate(w * c);
        self.distance.truncate(w * c);
        self.age.truncate(w * c);
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.sites.len() * std::mem::size_of::<StrataSite>()
            + self.radiance.len() * std::mem::size_of::<Rgb>()
            + self.distance.len() * 4
            + self.age.len() * 2
            + self.idle.len() * 2
    }

    /// Count a frame for eviction: records `used` by a lookup are no longer
    /// idle, the others one frame more; returns which to keep (idle at most
    /// [`EVICT_AFTER_FRAMES`]).
    pub fn age_records(&mut self, used: &[bool]) -> Vec<bool> {
        debug_assert_eq!(used.len(), self.idle.len());
        self.idle
            .iter_mut()
            .zip(used)
            .map(|(idle, &u)| {
                *idle = if u { 0 } else { idle.saturating_add(1) };
                *idle <= EVICT_AFTER_FRAMES
            })
            .collect()
    }
}

/// The triangles that moved between two frames of one scene: both poses
/// of each, indexed for segment tests, and their bounding boxes.
pub struct Motion {
    accel: Accel,
    /// Per moved triangle, the box of both poses.
    boxes: Vec<(Vec3, Vec3)>,
}

impl Motion {
    /// The motion from `previous` to `current` (the same triangles in the
    /// same order); `None` when no vertex moved.
    pub fn between(previous: &[[Vec3; 3]], current: &[[Vec3; 3]]) -> Option<Motion> {
        debug_assert_eq!(previous.len(), current.len());
        let mut poses = Vec::new();
        let mut boxes = Vec::new();
        for (a, b) in previous.iter().zip(current) {
            if a == b {
                continue;
            }
            let lo = a.iter().chain(b).fold(Vec3::INFINITY, |m, &v| m.min(v));
            let hi = a.iter().chain(b).fold(Vec3::NEG_INFINITY, |m, &v| m.max(v));
            boxes.push((lo, hi));
            poses.push(*a);
            poses.push(*b);
        }
        if boxes.is_empty() {
            return None;
        }
        let (accel, _) = Accel::build(&poses);
        Some(Motion { accel, boxes })
    }

    /// Triangles that moved.
    pub fn triangles(&self) -> usize {
        self.boxes.len()
    }

    /// Whether a moved triangle (either pose) meets the sphere (c, r).
    pub fn meets_sphere(&self, c: Vec3, r: f32) -> bool {
        self.boxes.iter().any(|&(lo, hi)| {
            let d = c - c.clamp(lo, hi);
            d.length_squared() <= r * r
        })
    }

    /// Whether a moved triangle (either pose) lies along `ray` before
    /// `t` (its stored first hit, ∞ on a miss; a hit on the moved triangle
    /// itself at t counts, hence the relative margin).
    pub fn crosses(&self, ray: &Ray, t: f32) -> bool {
        let tmax = if t.is_finite() {
            t * (1.0 + 1e-3) + 1e-4
        } else {
            f32::INFINITY
        };
        self.accel.occluded(&Ray { tmax, ..*ray })
    }
}

/// What one frame's temporal update did to a carried cache
/// ([`super::temporal`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TemporalReport {
    pub records_carried: usize,
    /// Dropped: moving geometry within their validity sphere.
    pub records_dropped: usize,
    /// Evicted: no lookup read them for [`EVICT_AFTER_FRAMES`] frames.
    pub records_evicted: usize,
    /// Re-projected after re-traced cells of theirs changed.
    pub records_refreshed: usize,
    /// Whose radius shrank (coverage may be missing where they were).
    pub radius_shrunk: usize,
    pub cells: u64,
    pub cells_moving: u64,
    pub cells_oldest: u64,
    pub moved_triangles: usize,
    pub counters: Counters,
    pub seconds: f64,
}

impl TemporalReport {
    /// A frame's report begun for carried records (centre, validity radius)
    /// of `cells` cells each, and which to keep: those whose validity sphere
    /// no moved triangle meets (`None`: no record, nothing to do).
    pub fn start(
        records: impl ExactSizeIterator<Item = (Vec3, f32)>,
        cells: usize,
        motion: Option<&Motion>,
    ) -> (TemporalReport, Option<Vec<bool>>) {
        let mut report = TemporalReport {
            records_carried: records.len(),
            moved_triangles: motion.map_or(0, Motion::triangles),
            ..TemporalReport::default()
        };
        if report.records_carried == 0 || cells == 0 {
            return (report, None);
        }
        let keep: Vec<bool> = records
            .map(|(p, r)| motion.is_none_or(|m| !m.meets_sphere(p, r)))
            .collect();
        report.records_dropped = keep.iter().filter(|&&k| !k).count();
        report.cells = cells as u64;
        (report, Some(keep))
    }

    /// Add the per-record outcomes (cells re-traced, radius shrunk, rays) of
    /// the `records` kept.
    pub fn tally(&mut self, results: Vec<(CellRefresh, bool, Counters)>, records: usize) {
        for (done, shrunk, counters) in results {
            self.cells_moving += u64::from(done.moving);
            self.cells_oldest += u64::from(done.oldest);
            self.records_refreshed += usize::from(done.changed);
            self.radius_shrunk += usize::from(shrunk);
            self.counters.merge(&counters);
        }
        self.cells *= records as u64;
    }

    /// Whether every carried record is still there at its old radius or
    /// larger: the coverage is the previous frame's (an unchanged view then
    /// needs no overture).
    pub fn keeps_coverage(&self) -> bool {
        self.records_dropped + self.records_evicted == 0 && self.radius_shrunk == 0
    }

    /// The stats JSON's `temporal` object.
    pub fn to_json(&self) -> serde_json::Value {
        let cells = self.cells.max(1) as f64;
        serde_json::json!({
            "records_carried": self.records_carried,
            "records_dropped": self.records_dropped,
            "records_evicted": self.records_evicted,
            "records_refreshed": self.records_refreshed,
            "records_radius_shrunk": self.radius_shrunk,
            "moved_triangles": self.moved_triangles,
            "cells": self.cells,
            "cells_moving": self.cells_moving,
            "cells_oldest": self.cells_oldest,
            "refreshed_share": (self.cells_moving + self.cells_oldest) as f64 / cells,
            "rays": self.counters.rays + self.counters.shadow_rays,
            "seconds": self.seconds,
        })
    }
}

/// Cells one record's update re-traced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CellRefresh {
    /// Re-traced because their ray met moving geometry.
    pub moving: u32,
    /// Re-traced because they were the oldest.
    pub oldest: u32,
    /// Whether any re-traced cell's radiance or distance changed (else the
    /// record's projection is still exact).
    pub changed: bool,
}

impl CellRefresh {
    pub fn total(&self) -> u32 {
        self.moving + self.oldest
    }
}

/// Cells re-traced per record per frame at refresh share `refresh`.
pub fn budget(refresh: f32, cells: usize) -> usize {
    ((f64::from(refresh) * cells as f64).ceil() as usize).min(cells)
}

/// Age the cells of one record by a frame, then re-trace those whose ray
/// meets `motion`, then the oldest up to `budget` in all (module doc),
/// writing their new radiance and distance and resetting their age.
#[allow(clippy::too_many_arguments)]
pub fn refresh_cells<E>(
    q: &HemisphereQuery,
    (radiance, distance, age): (&mut [Rgb], &mut [f32], &mut [u16]),
    motion: Option<&Motion>,
    budget: usize,
    estimate: &E,
    counters: &mut Counters,
    order: &mut Vec<u32>,
) -> CellRefresh
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let cells = radiance.len();
    let mut done = CellRefresh::default();
    for a in age.iter_mut() {
        *a = a.saturating_add(1);
    }
    let mut changed = false;
    let mut retrace = |i: usize, radiance: &mut [Rgb], distance: &mut [f32], age: &mut [u16]| {
        let (l, t) = trace_cell(q, i, estimate, counters);
        changed |= l != radiance[i] || t.to_bits() != distance[i].to_bits();
        radiance[i] = l;
        distance[i] = t;
        age[i] = 0;
    };
    if let Some(m) = motion {
        for i in 0..cells {
            if m.crosses(&cell_world_ray(q, i), distance[i]) {
                retrace(i, radiance, distance, age);
                done.moving += 1;
            }
        }
    }
    let left = budget.saturating_sub(done.moving as usize);
    if left > 0 {
        // Oldest first; among equal ages, cell order rotated by the key.
        let rotate = (q.key as usize) % cells.max(1);
        order.clear();
        order.extend((0..cells as u32).filter(|&i| age[i as usize] > 0));
        let rank = |i: u32| {
            let i = i as usize;
            (
                std::cmp::Reverse(age[i]),
                (i + cells - rotate) % cells.max(1),
            )
        };
        if order.len() > left {
            order.select_nth_unstable_by_key(left - 1, |&i| rank(i));
            order.truncate(left);
        }
        for &i in order.iter() {
            retrace(i as usize, radiance, distance, age);
            done.oldest += 1;
        }
    }
    done.changed = changed;
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    fn query() -> HemisphereQuery {
        HemisphereQuery {
            p: Vec3::ZERO,
            frame: Frame::from_normal(Vec3::Z),
            ng: Vec3::Z,
            depth: 1,
            strata: (4, 8),
            seed: 7,
            key: 11,
        }
    }

    /// A sky of radiance 1 above a unit-high ceiling of radiance `ceiling`
    /// that may have a hole: radiance depends only on what the ray sees.
    fn estimator(ceiling: f32) -> impl Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) {
        move |r: &GatherRay, _: &mut Sampler, c: &mut Counters| {
            c.rays += 1;
            let t = 1.0 / r.ray.dir.z.max(1e-6);
            (Rgb::splat(ceiling), t)
        }
    }

    /// The oldest cells go first, each cell once per ⌈1/refresh⌉ frames, and
    /// re-traced cells of an unchanged scene keep their values.
    #[test]
    fn every_cell_is_refreshed_once_per_cycle() {
        let q = query();
        let cells = 32;
        let e = estimator(0.5);
        let mut c = Counters::default();
        let (mut l, mut d) = (Vec::new(), Vec::new());
        for i in 0..cells {
            let (li, ti) = trace_cell(&q, i, &e, &mut c);
            l.push(li);
            d.push(ti);
        }
        let (l0, d0) = (l.clone(), d.clone());
        let mut age = vec![0u16; cells];
        let mut seen = vec![0u32; cells];
        let b = budget(0.25, cells);
        assert_eq!(b, 8);
        let mut order = Vec::new();
        for frame in 0..4 {
            let before = age.clone();
            let r = refresh_cells(
                &q,
                (&mut l, &mut d, &mut age),
                None,
                b,
                &e,
                &mut c,
                &mut order,
            );
            let expected = CellRefresh {
                moving: 0,
                oldest: 8,
                changed: false,
            };
            assert_eq!(r, expected, "frame {frame}");
            for i in 0..cells {
                if age[i] == 0 {
                    seen[i] += 1;
                    // Among the oldest before this frame.
                    let oldest = *before.iter().max().unwrap();
                    assert_eq!(before[i], oldest);
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
        assert_eq!((l, d), (l0, d0));
    }

    /// A cell whose ray meets a moved triangle is re-traced whatever its age;
    /// cells whose rays miss it are not (with no age budget).
    #[test]
    fn cells_that_see_motion_are_retraced() {
        let q = query();
        let cells = 32;
        // A small triangle moving above the record along +z.
        let tri = |z: f32| {
            [
                Vec3::new(-0.2, -0.2, z),
                Vec3::new(0.2, -0.2, z),
                Vec3::new(0.0, 0.3, z),
            ]
        };
        let motion = Motion::between(&[tri(0.5)], &[tri(0.6)]).expect("moved");
        assert_eq!(motion.triangles(), 1);
        let e = estimator(1.0);
        let mut c = Counters::default();
        let mut l = vec![Rgb::ZERO; cells];
        let mut d = vec![f32::INFINITY; cells];
        let mut age = vec![0u16; cells];
        let mut order = Vec::new();
        let r = refresh_cells(
            &q,
            (&mut l, &mut d, &mut age),
            Some(&motion),
            0,
            &e,
            &mut c,
            &mut order,
        );
        let expected = (0..cells)
            .filter(|&i| {
                let ray = cell_world_ray(&q, i);
                let t = (0.55 - ray.origin.z) / ray.dir.z;
                let p = ray.origin + t * ray.dir;
                // Inside the triangle's xy footprint (both poses share it).
                let inside =
                    |a: glam::Vec2, b: glam::Vec2, p: glam::Vec2| (b - a).perp_dot(p - a) >= 0.0;
                let (a, b, cc) = (
                    tri(0.0)[0].truncate(),
                    tri(0.0)[1].truncate(),
                    tri(0.0)[2].truncate(),
                );
                let p = p.truncate();
                inside(a, b, p) && inside(b, cc, p) && inside(cc, a, p)
            })
            .count();
        assert!(expected > 0);
        assert_eq!(r.moving as usize, expected);
        assert_eq!(r.oldest, 0);
        assert!(motion.meets_sphere(Vec3::new(0.0, 0.0, 0.2), 0.31));
        assert!(!motion.meets_sphere(Vec3::new(0.0, 0.0, 0.2), 0.29));
    }

    /// A record no lookup reads is evicted after `EVICT_AFTER_FRAMES` counted
    /// frames; a read resets its count.
    #[test]
    fn idle_records_are_evicted() {
        let mut s = StoredStrata::new(1);
        for k in 0..2u32 {
            let site = StrataSite {
                frame: Frame::from_normal(Vec3::Z),
                ng: Vec3::Z,
                key: k,
            };
            s.push(site, &[Rgb::ZERO], &[1.0]);
        }
        for frame in 1..=EVICT_AFTER_FRAMES {
            // Record 1 is read every other frame.
            let keep = s.age_records(&[false, frame % 2 == 0]);
            assert_eq!(keep, vec![true, true], "frame {frame}");
        }
        assert_eq!(s.age_records(&[false, false]), vec![false, true]);
        assert_eq!(s.idle, vec![EVICT_AFTER_FRAMES + 1, 1]);
    }

    #[test]
    fn retain_keeps_records_in_order() {
        let mut s = StoredStrata::new(2);
        for k in 0..4u32 {
            let site = StrataSite {
                frame: Frame::from_normal(Vec3::Z),
                ng: Vec3::Z,
                key: k,
            };
            s.push(site, &[Rgb::splat(k as f32); 2], &[k as f32; 2]);
        }
        s.retain(&[true, false, false, true]);
        assert_eq!(
            s.sites.iter().map(|x| x.key).collect::<Vec<_>>(),
            vec![0, 3]
        );
        assert_eq!(s.distance, vec![0.0, 0.0, 3.0, 3.0]);
    }
}
