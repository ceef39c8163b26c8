//! The HSH radiance cache (Křivánek, Gautron, Pattanaik, Bouatouch, TVCG
//! 2005; Křivánek et al., SCCG 2005 and EGSR 2006): records of incident
//! indirect radiance as HSH coefficients with translational gradients,
//! interpolated after exact rotation into the query frame.
//!
//! # Record
//! Position, frame (t, b, n), band count n (the material's), RGB coefficients
//! Λ (n² per channel), ∂Λ/∂t and ∂Λ/∂b (record-frame x and y), validity radius,
//! and the path depth it was gathered at. Coefficients live in one arena
//! (`9 n²` f32 per record: Λ, ∂Λ/∂t, ∂Λ/∂b), so storage is sized to the band
//! count actually needed.
//!
//! # Radius
//! As the irradiance cache (`overture.rs`): R = ½ min hit distance (rays
//! ≤ 80° from n), gradient limiting R ≤ λ₀/‖∇λ₀‖ per channel, divided by
//! the glossiness factor s(n) below, then clamped to [κ R_min, R_max / s(n)]
//! (R_min, R_max in pixel footprints; gradients scaled when R is raised) and
//! neighbour-clamped at merge. The floor is on the *support* R/κ: a record
//! covers at least R_min of the image at any quality κ and band count, so
//! raising κ or the band count never leaves gaps between the overture's
//! pixel-centre sites that the jittered final samples would miss (with the
//! floor on R instead, the final pass's hit rate fell steeply at large κ:
//! `docs/decisions.md`, "Interpolation and records"). The glossiness factor is
//! `s(n) = sqrt(n / 2)` ([`glossy_radius_scale`](super::radius::glossy_radius_scale)): a glossy lobe resolves
//! angular detail ~π/n of the incident field, which changes faster under
//! translation than the cos-weighted integral a 2-band (diffuse) record
//! serves. √n (records grow ∝ n rather than n²) is a conservative choice:
//! the calibration test (`tests/radiance_cache.rs`,
//! `glossy_radius_scale_keeps_boundary_error`) measures the first-order
//! extrapolation error of records shaded by lobes of 2, 4 and 6 bands on an
//! occluder scene; it grows like d² for all of them, but the glossy lobes'
//! relative error at a given d is *lower* than the Lambertian one (the
//! fitted scale is below 1: `docs/results.md` §7), so √(n/2) over-tightens
//! there. On `roughness_spheres` s = 1 barely changes the records or the
//! error (radii are mostly set by the pixel-footprint clamps;
//! `docs/results.md` §2.3), so the shipped scale stays until a scene shows
//! otherwise. Only the distance term tightens: rotation is exact.
//!
//! # Lookup (interpolation)
//! A record k serves a query (p, frame, bands B, depth d) if it was gathered
//! at the same depth d (so its gather had exactly the depth budget the path
//! tracer has there), has ≥ B bands, the Tabellion–Lamorlette weight w_k > 0
//! and it is not behind p. Its coefficients are extrapolated in its own frame,
//! `Λ_k + (Δp·t_k) ∂Λ/∂t + (Δp·b_k) ∂Λ/∂b`, truncated to B bands, rotated
//! into the query frame (z-rotations + tabulated tilt, [`crate::hsh::Rotation`];
//! records beyond the tilt table's range are skipped) and averaged with
//! weights w_k. The metric's normal cutoff α_max is the radiance cache's own
//! (`RadianceSettings::max_angle_degrees`, 25°, vs the irradiance cache's
//! 10°): rotation carries the incident field into the query frame, so what
//! limits the tilt is only the wedge below the record's horizon (taken as
//! zero). On curved scenes 10° → 25° keeps the error and drops records and
//! time; scenes of flat surfaces are unchanged; 35° is no better than 25°
//! (`docs/decisions.md`, "Interpolation and records").
//!
//! # Rotation modes (`--rotation`)
//! - `exact` (default): z-rotations and the tabulated tilt T(β), which takes
//!   the radiance below the record's horizon as zero.
//! - `gradient`: the first-order update `Λ + θ_x ∂Λ/∂θ_x + θ_y ∂Λ/∂θ_y`
//!   with the record's rotational gradients (`radiance_gather.rs`; 6 more
//!   n² blocks per record, 15 n² floats in all), θ the minimal rotation
//!   between the normals, then the exact z-rotation
//!   ([`rotate_into_first_order`]). Its residual is second order in the
//!   tilt (tested): on the occluder test scene it removes much less of the
//!   change a tilt makes than the exact rotation, which matches a re-gathered
//!   record closely (`docs/results.md` §7). On flat surfaces both are the
//!   same z-rotation. In renders at equal settings: same error, slightly
//!   cheaper lookups (`docs/decisions.md`, "Interpolation and records");
//!   exact stays the default (its per-lookup error is far lower and it needs
//!   no extra storage).
//!
//! # Index
//! One sphere index per record depth: a query visits only records that can
//! serve it (the depth test was the first rejection in a shared index).
//!
//! # Determinism
//! As in the irradiance cache: tile-local buffers merged in tile order.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::envelope::LambertianEnvelope;
use super::hemisphere::{horizon_sector, GatherRay, HemisphereQuery, Strata, HORIZON_SECTORS};
use super::overture::{
    neighbour_clamp_spheres, pixel_footprint, run_passes, FillReport, OvertureRecords, PassPlan,
    PassTile,
};
use super::radiance_gather::{gather_radiance, project_strata, BoundaryTables, RadianceGather};
use super::radius::RadiusRule;
use super::temporal::{
    budget, refresh_cells, CellRefresh, Motion, StoredStrata, StrataSite, TemporalReport,
};
use super::{Metric, SphereIndex, MIN_WEIGHT};
use crate::brdf::hsh_table::HshBrdfTable;
use crate::color::Rgb;
use crate::geometry::shading_frame;
use crate::hsh::{rotation_between, RgbCoefficients, Rotation};
use crate::math::sampler::hash2;
use crate::math::{Frame, Sampler};
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::{RenderSettings, RotationMode};
use crate::stats::Counters;

/// Sampler domain of the overture's depth-2 probe rays.
pub const DOMAIN_PROBE: u32 = 0x7072_6f62;

/// How the radiance cache shades a material.
#[derive(Clone, Debug, Default, PartialEq, Eq, Copy, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingMode {
    /// All of f_r from the cache through its HSH table (Σ λ_i f_i(wo)).
    Table,
    /// Too sharp for the table but with a Lambertian part k(wo)·ρ/π
    /// ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part)) or, for BRDFs without an analytic one,
    /// a tabulated lower envelope c(θo) ([`super::envelope`]): that part from
    /// a 2-band record's irradiance, the remainder path traced (as the
    /// irradiance cache does).
    LambertianSplit,
    /// Path traced with BRDF sampling (continuations use depth-2 records).
    #[default]
    PathTraced,
}

/// How a material is shaded by the radiance cache.
#[derive(Clone, Debug, Default)]
pub struct MaterialShading {
    pub mode: ShadingMode,
    /// Its HSH table (mode `Table` only).
    pub table: Option<Arc<HshBrdfTable>>,
    /// A metal whose only texture is its base colour: the glTF BRDF is
    /// affine in baseColor b (gltf_pbr.rs), f = f|b=0 + b ⊙ (f|b=1 − f|b=0),
    /// so `table` is the projection of f|b=0 and this one of the
    /// difference, and a texel shades as ⟨λ, table⟩ + b ⊙ ⟨λ, base_table⟩.
    pub base_table: Option<Arc<HshBrdfTable>>,
    /// Bands of its records (0 when path traced, 2 for the split).
    pub bands: usize,
    /// Relative L2 projection error of f·cos at `bands` (at 10 when the table
    /// is not used; NaN when no table was baked).
    pub error: f64,
    /// Mode `LambertianSplit` without an analytic Lambertian part: the
    /// BRDF's tabulated lower envelope ([`super::envelope`]).
    pub envelope: Option<LambertianEnvelope>,
}

/// ⟨cos θ, H_0^0⟩ = √(π/2) and ⟨cos θ, H_1^0⟩ = √(π/6): cos θ lies in the
/// 2-band span, so E = ∫ L cos dω = c₀ λ₀ + c₂ λ₂ exactly.
pub const COS_PROJECTION: [f32; 2] = [1.253_314_1, 0.723_601_2];

/// Irradiance of a 2-band (or larger) coefficient set, clamped at 0.
#[inline]
pub fn irradiance<const N2: usize>(lambda: &RgbCoefficients<N2>) -> Rgb {
    let e =
        |c: &crate::hsh::Coefficients<N2>| COS_PROJECTION[0] * c.0[0] + COS_PROJECTION[1] * c.0[2];
    Rgb::new(
        e(&lambda.channels[0]),
        e(&lambda.channels[1]),
        e(&lambda.channels[2]),
    )
    .max(Rgb::ZERO)
}

/// One radiance record (coefficients in [`RadianceCache::data`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadianceRecord {
    pub p: Vec3,
    pub frame: Frame,
    /// Validity radius after all clamps and the glossy scale.
    pub radius: f32,
    /// ½ min hit distance of the gather (before clamps): the slot probe's
    /// bound (the slot probe, `overture::slot_probe`).
    pub geometric_radius: f32,
    pub pixel_footprint: f32,
    /// Offset of the record's 9·bands² (15·bands² with rotational
    /// gradients) floats in the arena.
    pub offset: u32,
    pub bands: u8,
    /// Path depth the record was gathered at (1 = camera-ray hit).
    pub depth: u8,
    pub pass: u16,
    pub pixel: [u16; 2],
    /// Tangent-plane distance to the nearest near-horizon occluder per
    /// azimuth sector (`hemisphere.rs`); a query farther than that in its sector
    /// lies past the occluder and is not served.
    pub horizon: [f32; HORIZON_SECTORS],
    /// Relative variance of its gather's mean
    /// ([`super::radiance_gather::RadianceGather::noise`]).
    pub noise: f32,
}

impl RadianceRecord {
    /// Whether `p` lies past a near-horizon occluder of this record, or more
    /// than half a pixel footprint behind its tangent plane (stricter than
    /// the metric's 5 % of R, which lets a ceiling 1 cm above a light
    /// fixture read the fixture's records).
    #[inline]
    pub fn occluded(&self, p: Vec3) -> bool {
        let d = p - self.p;
        if d.dot(self.frame.n) < -0.5 * self.pixel_footprint {
            return true;
        }
        let (x, y) = (d.dot(self.frame.t), d.dot(self.frame.b));
        let h = self.horizon[horizon_sector(x, y)];
        h.is_finite() && x * x + y * y > h * h
    }

    #[inline]
    fn n2(&self) -> usize {
        self.bands as usize * self.bands as usize
    }
}

/// Records, their coefficient arena and the index (read-only when rendering).
#[derive(Debug, Default)]
pub struct RadianceCache {
    pub records: Vec<RadianceRecord>,
    pub data: Vec<f32>,
    /// One index per record depth (`indices[d − 1]`): a query reads only the
    /// records of its own depth.
    pub indices: Vec<SphereIndex>,
    pub min_quality: f32,
    pub use_gradients: bool,
    /// Exact rotation or the first-order rotational-gradient update; with
    /// `Gradient` each record also stores ∂Λ/∂θ_x and ∂Λ/∂θ_y.
    pub rotation: RotationMode,
    /// Each record's gather cells, kept for a temporal cache
    /// ([`super::temporal`]); empty otherwise.
    pub strata: StoredStrata,
    /// Per record, whether a lookup (or an overture coverage query) read it
    /// since [`RadianceCache::start_use_marks`]; empty: not tracked.
    pub used: Vec<std::sync::atomic::AtomicBool>,
}

/// What one lookup interpolated.
#[derive(Clone, Copy, Debug)]
pub struct Interpolated<const N2: usize> {
    pub coefficients: RgbCoefficients<N2>,
    /// (Σw)² / Σw² of the contributing records: the factor by which the
    /// weighted mean of independent records has less variance than one.
    pub effective_records: f32,
    /// Σ w² σ² / (Σw)²: the relative variance the records' gather noise
    /// leaves in the interpolated mean (σ² each record's
    /// [`RadianceRecord::noise`]; independent records).
    pub noise: f32,
}

impl RadianceCache {
    /// Start tracking which records lookups read (one flag per record).
    pub fn start_use_marks(&mut self) {
        self.used.clear();
        self.used
            .resize_with(self.records.len(), std::sync::atomic::AtomicBool::default);
    }

    /// The flags since [`start_use_marks`](Self::start_use_marks) (false for
    /// records added since), tracking stopped.
    pub fn take_use_marks(&mut self) -> Vec<bool> {
        let mut used: Vec<bool> = self.used.drain(..).map(|u| u.into_inner()).collect();
        used.resize(self.records.len(), false);
        used
    }

    /// Track the records added since [`start_use_marks`](Self::start_use_marks)
    /// too (not read yet), keeping the others' flags.
    pub fn extend_use_marks(&mut self) {
        self.used
            .resize_with(self.records.len(), std::sync::atomic::AtomicBool::default);
    }

    /// Mark record `i` read (once: later readers only load the flag).
    #[inline]
    fn mark(&self, i: u32) {
        use std::sync::atomic::Ordering::Relaxed;
        if let Some(u) = self.used.get(i as usize) {
            if !u.load(Relaxed) {
                u.store(true, Relaxed);
            }
        }
    }

    pub fn rebuild_index(&mut self, min_quality: f32) {
        self.min_quality = min_quality;
        let depths = self.records.iter().map(|r| r.depth).max().unwrap_or(0) as usize;
        self.indices = (1..=depths)
            .map(|d| {
                let ids: Vec<u32> = (0..self.records.len() as u32)
                    .filter(|&i| self.records[i as usize].depth as usize == d)
                    .collect();
                let centers = ids.iter().map(|&i| self.records[i as usize].p).collect();
                let radii = ids
                    .iter()
                    .map(|&i| self.records[i as usize].radius / min_quality)
                    .collect();
                SphereIndex::build_with_ids(ids, centers, radii)
            })
            .collect();
    }

    /// Calls `f` for the indexed records of `depth` whose sphere holds `p`.
    #[inline]
    fn for_each_at<F: FnMut(u32, &RadianceRecord)>(&self, p: Vec3, depth: u8, mut f: F) {
        if let Some(index) = (depth as usize)
            .checked_sub(1)
            .and_then(|d| self.indices.get(d))
        {
            index.for_each_overlapping(p, 0.0, |i| f(i, &self.records[i as usize]));
        }
    }

    /// Floats per record per band² in the arena: Λ, ∂Λ/∂t, ∂Λ/∂b (× 3
    /// channels), plus ∂Λ/∂θ_x, ∂Λ/∂θ_y in gradient rotation mode.
    #[inline]
    pub fn blocks(rotation: RotationMode) -> usize {
        match rotation {
            RotationMode::Exact => 9,
            RotationMode::Gradient => 15,
        }
    }

    /// Extrapolated, truncated and rotated coefficients of record `r` in the
    /// query frame; `None` beyond the tilt table.
    #[inline]
    fn record_in_frame<const N2: usize>(
        &self,
        r: &RadianceRecord,
        p: Vec3,
        frame: &Frame,
    ) -> Option<RgbCoefficients<N2>> {
        let rn2 = r.n2();
        debug_assert!(N2 <= rn2);
        let base = r.offset as usize;
        let block = &self.data[base..base + Self::blocks(self.rotation) * rn2];
        let dp = p - r.p;
        let (dx, dy) = if self.use_gradients {
            (dp.dot(r.frame.t), dp.dot(r.frame.b))
        } else {
            (0.0, 0.0)
        };
        let mut c = RgbCoefficients::<N2>::default();
        for (ch, out) in c.channels.iter_mut().enumerate() {
            let l = &block[ch * rn2..ch * rn2 + N2];
            let gt = &block[(3 + ch) * rn2..(3 + ch) * rn2 + N2];
            let gb = &block[(6 + ch) * rn2..(6 + ch) * rn2 + N2];
            for i in 0..N2 {
                out.0[i] = l[i] + dx * gt[i] + dy * gb[i];
            }
        }
        match self.rotation {
            RotationMode::Exact => rotate_into(&c, &r.frame, frame),
            RotationMode::Gradient => {
                let (mut rx, mut ry) = (
                    RgbCoefficients::<N2>::default(),
                    RgbCoefficients::<N2>::default(),
                );
                for ch in 0..3 {
                    rx.channels[ch]
                        .0
                        .copy_from_slice(&block[(9 + ch) * rn2..(9 + ch) * rn2 + N2]);
                    ry.channels[ch]
                        .0
                        .copy_from_slice(&block[(12 + ch) * rn2..(12 + ch) * rn2 + N2]);
                }
                rotate_into_first_order(&c, &rx, &ry, &r.frame, frame)
            }
        }
    }

    /// Σ w_k Λ_k (query frame) and Σ w_k over the records valid at the query.
    #[inline]
    pub fn accumulate<const N2: usize>(
        &self,
        p: Vec3,
        frame: &Frame,
        depth: u8,
        metric: &Metric,
        mut on_record: impl FnMut(u32, f32),
    ) -> (RgbCoefficients<N2>, f32, f32, f32) {
        let bands = crate::hsh::bands_of(N2) as u8;
        let mut sum = RgbCoefficients::<N2>::default();
        let mut weight = 0.0f32;
        let mut weight_sq = 0.0f32;
        let mut noise = 0.0f32;
        let mut visit = |i: u32, r: &RadianceRecord| {
            if r.depth != depth || r.bands < bands || r.occluded(p) {
                return;
            }
            let Some(w) = metric.weight_sphere(r.p, r.frame.n, r.radius, p, frame.n) else {
                return;
            };
            if let Some(c) = self.record_in_frame::<N2>(r, p, frame) {
                for (s, c) in sum.channels.iter_mut().zip(c.channels.iter()) {
                    for (s, c) in s.0.iter_mut().zip(c.0.iter()) {
                        *s += w * c;
                    }
                }
                weight += w;
                weight_sq += w * w;
                noise += w * w * r.noise;
                on_record(i, w);
                self.mark(i);
            }
        };
        self.for_each_at(p, depth, &mut visit);
        (sum, weight, weight_sq, noise)
    }

    /// Interpolated incident radiance coefficients, or `None` on a miss.
    #[inline]
    pub fn lookup<const N2: usize>(
        &self,
        p: Vec3,
        frame: &Frame,
        depth: u8,
        metric: &Metric,
    ) -> Option<Interpolated<N2>> {
        self.lookup_observed(p, frame, depth, metric, |_, _| {})
    }

    /// [`Self::lookup`], telling `on_record(index, w)` each contributing
    /// record and its weight (before normalisation by Σw).
    #[inline]
    pub fn lookup_observed<const N2: usize>(
        &self,
        p: Vec3,
        frame: &Frame,
        depth: u8,
        metric: &Metric,
        on_record: impl FnMut(u32, f32),
    ) -> Option<Interpolated<N2>> {
        let (mut sum, weight, weight_sq, noise) =
            self.accumulate::<N2>(p, frame, depth, metric, on_record);
        if weight <= MIN_WEIGHT {
            return None;
        }
        let inv = 1.0 / weight;
        for c in &mut sum.channels {
            for v in &mut c.0 {
                *v *= inv;
            }
        }
        Some(Interpolated {
            coefficients: sum,
            effective_records: weight * weight / weight_sq,
            noise: noise / (weight * weight),
        })
    }

    /// Σ w_k of the records that would serve a query with `bands` bands at
    /// (p, n, depth), including not-yet-indexed `extra` records (overture),
    /// and the largest reach min(R_k, R_geom,k) − ‖p − p_k‖ among them.
    pub fn coverage(
        &self,
        p: Vec3,
        n: Vec3,
        depth: u8,
        bands: usize,
        metric: &Metric,
        extra: &[RadianceRecord],
    ) -> (f32, f32) {
        let (mut weight, mut reach) = (0.0, 0.0f32);
        let mut visit = |i: u32, r: &RadianceRecord| {
            if r.depth == depth && r.bands as usize >= bands && !r.occluded(p) {
                if let Some(w) = metric.weight_sphere(r.p, r.frame.n, r.radius, p, n) {
                    self.mark(i);
                    weight += w;
                    reach = reach.max(r.radius.min(r.geometric_radius) - (p - r.p).length());
                }
            }
        };
        self.for_each_at(p, depth, &mut visit);
        extra.iter().for_each(|r| visit(u32::MAX, r));
        (weight, reach)
    }

    /// Bytes of records, coefficients and index.
    pub fn memory_bytes(&self) -> usize {
        self.records.len() * std::mem::size_of::<RadianceRecord>()
            + self.data.len() * 4
            + self
                .indices
                .iter()
                .map(SphereIndex::memory_bytes)
                .sum::<usize>()
            + self.strata.memory_bytes()
    }

    /// Record count per band count (index = bands).
    pub fn records_per_bands(&self) -> [usize; 11] {
        let mut out = [0; 11];
        for r in &self.records {
            out[r.bands as usize] += 1;
        }
        out
    }
}

/// Coefficients `c` given in frame `from`, expressed in frame `to`: nothing
/// when the frames agree, the exact z-rotation when only the tangents differ
/// (flat surfaces), else z-rotations and the tabulated tilt; `None` beyond
/// the tilt table's range.
#[inline]
pub fn rotate_into<const N2: usize>(
    c: &RgbCoefficients<N2>,
    from: &Frame,
    to: &Frame,
) -> Option<RgbCoefficients<N2>> {
    const SAME: f32 = 1.0 - 1e-6;
    if from.n.dot(to.n) > SAME {
        let (x, y) = (from.t.dot(to.t), from.t.dot(to.b));
        if x > SAME {
            return Some(*c);
        }
        // A direction at azimuth φ in `from` is at φ + α in `to`, with
        // (cos α, sin α) = (x, y) up to normalisation.
        let inv = (x * x + y * y).sqrt().recip();
        let mut out = *c;
        crate::hsh::rotation::rotate_z_rgb_cs(&mut out, x * inv, y * inv);
        return Some(out);
    }
    Some(Rotation::new(rotation_between(from, to))?.apply_rgb(c))
}

/// `rotate_into` to first order in the tilt (`--rotation gradient`): with
/// θ = β·(n_from × n_to)/sin β in `from`'s local xy (the minimal rotation
/// taking n_from to n_to), `c + θ_x ∂c/∂θ_x + θ_y ∂c/∂θ_y` is the record in
/// the tilted frame (radiance_gather.rs, "Rotational gradient"); the exact
/// z-rotation then turns the tilted tangent onto `to.t`. `None` beyond the
/// tilt table's β_max, as for the exact rotation.
#[inline]
pub fn rotate_into_first_order<const N2: usize>(
    c: &RgbCoefficients<N2>,
    rot_x: &RgbCoefficients<N2>,
    rot_y: &RgbCoefficients<N2>,
    from: &Frame,
    to: &Frame,
) -> Option<RgbCoefficients<N2>> {
    let n = Vec3::new(to.n.dot(from.t), to.n.dot(from.b), to.n.dot(from.n));
    let sin_beta = n.x.hypot(n.y);
    let beta = sin_beta.atan2(n.z);
    if beta > crate::hsh::rotation::TILT_MAX_DEG.to_radians() as f32 + 1e-6 {
        return None;
    }
    // e_z × n = (−n_y, n_x, 0); β / sin β → 1 as β → 0.
    let scale = if sin_beta > 1e-7 {
        beta / sin_beta
    } else {
        1.0
    };
    let (tx, ty) = (-n.y * scale, n.x * scale);
    let mut out = *c;
    for ((o, gx), gy) in out
        .channels
        .iter_mut()
        .zip(rot_x.channels.iter())
        .zip(rot_y.channels.iter())
    {
        for ((o, x), y) in o.0.iter_mut().zip(gx.0.iter()).zip(gy.0.iter()) {
            *o += tx * x + ty * y;
        }
    }
    let tangent = glam::Quat::from_rotation_arc(from.n, to.n) * from.t;
    let (x, y) = (tangent.dot(to.t), tangent.dot(to.b));
    const SAME: f32 = 1.0 - 1e-6;
    if x <= SAME {
        // A direction at azimuth φ in the tilted frame is at φ + α in `to`.
        let inv = (x * x + y * y).sqrt().recip();
        crate::hsh::rotation::rotate_z_rgb_cs(&mut out, x * inv, y * inv);
    }
    Some(out)
}

/// What filling the cache cost: the irradiance cache's report (same fields).
pub type RadianceFillReport = FillReport;

/// Parameters of the fill that are not in [`RenderSettings`].
pub struct FillContext<'a> {
    pub scene: &'a Scene,
    pub camera: &'a PerspectiveCamera,
    pub settings: &'a RenderSettings,
    pub materials: &'a [MaterialShading],
    pub tables: &'a BoundaryTables,
    /// BRDF samples followed from non-cached camera hits to place depth-2 records.
    pub probes: u32,
    /// Keep new records' gather cells ([`RadianceCache::strata`]).
    pub keep_strata: bool,
}

/// Records one overture tile makes: headers and their coefficient data.
#[derive(Default)]
pub struct TileRecords {
    records: Vec<RadianceRecord>,
    data: Vec<f32>,
    strata: StoredStrata,
}

type Tile = PassTile<TileRecords>;

impl RadianceCache {
    /// Append `part`'s records and coefficients (a part file of a
    /// distributed pass), shifting their offsets as a tile's are; returns
    /// how many. Neither clamps nor re-indexes.
    pub fn append_part(&mut self, part: RadianceCache) -> usize {
        self.append(TileRecords {
            records: part.records,
            data: part.data,
            strata: part.strata,
        })
    }
}

impl OvertureRecords for RadianceCache {
    type Tile = TileRecords;
    fn record_count(&self) -> usize {
        self.records.len()
    }
    fn append(&mut self, mut tile: TileRecords) -> usize {
        let shift = self.data.len() as u32;
        for r in &mut tile.records {
            r.offset += shift;
        }
        let n = tile.records.len();
        self.records.extend(tile.records);
        self.data.extend(tile.data);
        self.strata.append(tile.strata);
        n
    }
    fn neighbour_clamp(&mut self, first_new: usize) -> u64 {
        let mut spheres: Vec<(Vec3, f32)> = self.records.iter().map(|r| (r.p, r.radius)).collect();
        let clamped = neighbour_clamp_spheres(&mut spheres, first_new);
        for (r, (_, radius)) in self.records.iter_mut().zip(spheres) {
            r.radius = radius;
        }
        clamped
    }
    fn rebuild_index(&mut self, min_quality: f32) {
        RadianceCache::rebuild_index(self, min_quality);
    }
}

/// Overture passes at coarse-to-fine pixel spacing (see `overture.rs`);
/// `estimate` is the radiance a gather ray brings.
pub fn fill_radiance<E>(ctx: &FillContext, estimate: &E) -> (RadianceCache, RadianceFillReport)
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    let c = &ctx.settings.cache;
    let cache = RadianceCache {
        use_gradients: c.use_gradients,
        rotation: ctx.settings.radiance.rotation,
        min_quality: c.quality * c.quality_adjustment,
        ..RadianceCache::default()
    };
    extend_radiance(ctx, estimate, cache, &PassPlan::all(ctx.settings))
}

/// The overture passes `plan` over `ctx`'s view starting from `cache` (a
/// cache file's records): sites its records cover are skipped as any covered
/// site is, new records are neighbour-clamped against all of them. With a
/// share ([`PassPlan::share`]) the returned cache holds only that share's
/// new records, unclamped (a part of a distributed pass).
pub fn extend_radiance<E>(
    ctx: &FillContext,
    estimate: &E,
    mut cache: RadianceCache,
    plan: &PassPlan,
) -> (RadianceCache, RadianceFillReport)
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    let settings = ctx.settings;
    let c = &settings.cache;
    let metric = Metric::new(c.metric, c.quality, settings.radiance.max_angle_degrees);
    let mut part = RadianceCache {
        use_gradients: cache.use_gradients,
        rotation: cache.rotation,
        min_quality: cache.min_quality,
        ..RadianceCache::default()
    };
    let report = run_passes(
        settings,
        &mut cache,
        plan,
        &mut part,
        |cache, pixel, strata, out| {
            visit_pixel(ctx, estimate, cache, &metric, pixel, strata, out);
        },
    );
    (if plan.share.is_some() { part } else { cache }, report)
}

/// Overture work at one pixel centre: the camera hit if it is cached, else up
/// to `probes` BRDF-sampled depth-2 hits.
fn visit_pixel<E>(
    ctx: &FillContext,
    estimate: &E,
    cache: &RadianceCache,
    metric: &Metric,
    (pass, x, y): (usize, usize, usize),
    strata: &mut Strata,
    out: &mut Tile,
) where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let scene = ctx.scene;
    let ray = ctx
        .camera
        .generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
    out.stats.counters.rays += 1;
    let Some(hit) = scene.intersect(&ray) else {
        return;
    };
    let material = &scene.materials[hit.material as usize];
    let (frame, ng) = shading_frame(&hit, material.double_sided);
    let pixel = (y * ctx.settings.width + x) as u32;
    let footprint = pixel_footprint(ctx.camera, x, y, hit.p, ng);
    let shading = &ctx.materials[hit.material as usize];
    if shading.mode != ShadingMode::PathTraced {
        let site = Site {
            p: hit.p,
            frame,
            ng,
            depth: 1,
            bands: shading.bands,
            footprint,
            key: hash2(pass as u32, pixel),
        };
        visit_site(
            ctx,
            estimate,
            cache,
            metric,
            &site,
            (pass, x, y),
            strata,
            out,
        );
        if shading.mode == ShadingMode::Table {
            return;
        }
    }
    if ctx.settings.max_depth < 3 {
        return;
    }
    // Not cached here: follow BRDF samples to the surfaces it reflects.
    let wo = frame.to_local(-ray.dir);
    let brdf = material.brdf_at_color(&scene.textures, hit.uv, hit.color);
    // Angle of one pixel at the image centre (for the depth-2 footprint).
    let pixel_angle = footprint / hit.t.max(1e-6);
    for probe in 0..ctx.probes {
        let mut sampler = Sampler::new(
            ctx.settings.seed,
            DOMAIN_PROBE,
            hash2(pass as u32, pixel),
            probe,
        );
        let u = sampler.next_4d();
        let Some(bs) = brdf.sample(wo, u[2], Vec2::new(u[0], u[1])) else {
            continue;
        };
        let r2 = crate::geometry::spawn_ray(hit.p, ng, frame.from_local(bs.wi));
        out.stats.counters.rays += 1;
        let Some(h2) = scene.intersect(&r2) else {
            continue;
        };
        let m2 = &scene.materials[h2.material as usize];
        let s2 = &ctx.materials[h2.material as usize];
        if s2.mode == ShadingMode::PathTraced {
            continue;
        }
        let (f2, ng2) = shading_frame(&h2, m2.double_sided);
        if f2.n.dot(r2.dir) >= 0.0 {
            continue;
        }
        let site = Site {
            p: h2.p,
            frame: f2,
            ng: ng2,
            depth: 2,
            bands: s2.bands,
            footprint: pixel_angle * (hit.t + h2.t),
            key: hash2(hash2(pass as u32, pixel), probe + 1),
        };
        visit_site(
            ctx,
            estimate,
            cache,
            metric,
            &site,
            (pass, x, y),
            strata,
            out,
        );
    }
}

/// The overture's slot probe at a site ([`super::overture::slot_probe`]).
fn slot_probe(ctx: &FillContext, site: &Site, reach: f32, counters: &mut Counters) -> bool {
    super::overture::slot_probe(
        ctx.scene,
        (ctx.settings.seed, site.key),
        (site.p, site.ng, &site.frame),
        reach,
        counters,
    )
}

struct Site {
    p: Vec3,
    frame: Frame,
    ng: Vec3,
    depth: u8,
    bands: usize,
    footprint: f32,
    key: u32,
}

impl Site {
    /// The gather query of a record at this site.
    fn query(&self, ctx: &FillContext) -> HemisphereQuery {
        HemisphereQuery {
            p: self.p,
            frame: self.frame,
            ng: self.ng,
            depth: u32::from(self.depth),
            strata: (ctx.tables.theta_strata, ctx.tables.phi_strata),
            seed: ctx.settings.seed,
            key: self.key,
        }
    }
}

/// Look up at a site; on a miss gather a record there.
#[allow(clippy::too_many_arguments)]
fn visit_site<E>(
    ctx: &FillContext,
    estimate: &E,
    cache: &RadianceCache,
    metric: &Metric,
    site: &Site,
    (pass, x, y): (usize, usize, usize),
    strata: &mut Strata,
    out: &mut Tile,
) where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    let (weight, reach) = cache.coverage(
        site.p,
        site.frame.n,
        site.depth,
        site.bands,
        metric,
        &out.new.records,
    );
    out.stats.lookups += 1;
    if weight > MIN_WEIGHT {
        if !slot_probe(ctx, site, reach, &mut out.stats.counters) {
            out.stats.hits += 1;
            return;
        }
        out.stats.slot_records += 1;
    }
    let query = site.query(ctx);
    let rotational = cache.rotation == RotationMode::Gradient;
    let record = crate::with_band_count!(site.bands, N2 => {
        let g = gather_radiance::<N2, E>(ctx.tables, &query, rotational, strata, estimate, &mut out.stats.counters);
        let (record, limited) = record_of(ctx.settings, cache.rotation, site, &g, (pass, x, y), &mut out.new.data);
        out.stats.gradient_limited += limited;
        record
    });
    if let Some(r) = record {
        out.stats.gather_rays += (ctx.tables.theta_strata * ctx.tables.phi_strata) as u64;
        out.new.records.push(r);
        if ctx.keep_strata {
            if out.new.strata.cells == 0 {
                out.new.strata.cells = strata.radiance().len();
            }
            let kept = StrataSite {
                frame: site.frame,
                ng: site.ng,
                key: site.key,
            };
            out.new
                .strata
                .push(kept, strata.radiance(), strata.distance());
        }
    }
}

/// The record of gather `g` at `site` (placed by overture pass `pass` at
/// pixel (x, y)): the validity radius (`radius.rs`, with the gradient limit
/// on each channel's λ₀, and the gradients scaled where the rule says), its
/// coefficient blocks appended to `data`; and how many channels the
/// gradient limit bound.
fn record_of<const N2: usize>(
    settings: &RenderSettings,
    rotation: RotationMode,
    site: &Site,
    g: &RadianceGather<N2>,
    (pass, x, y): (usize, usize, usize),
    data: &mut Vec<f32>,
) -> (RadianceRecord, u64) {
    let rule = RadiusRule::new(&settings.cache);
    let distances = (g.min_distance, g.harmonic_distance);
    let r = rule.radius(
        distances,
        |radius| g.limit_radius(radius),
        site.bands,
        site.footprint,
    );
    let (mut gt, mut gb) = (g.grad_t, g.grad_b);
    if let Some(scale) = r.gradient_scale {
        for ch in gt.channels.iter_mut().chain(gb.channels.iter_mut()) {
            for v in &mut ch.0 {
                *v *= scale;
            }
        }
    }
    let offset = data.len() as u32;
    let blocks = [&g.coefficients, &gt, &gb, &g.rot_x, &g.rot_y];
    for block in &blocks[..RadianceCache::blocks(rotation) / 3] {
        for ch in &block.channels {
            data.extend_from_slice(&ch.0);
        }
    }
    let record = RadianceRecord {
        p: site.p,
        frame: site.frame,
        radius: r.radius,
        geometric_radius: r.geometric,
        pixel_footprint: site.footprint,
        offset,
        bands: site.bands as u8,
        depth: site.depth,
        pass: pass as u16,
        pixel: [x as u16, y as u16],
        horizon: g.horizon,
        noise: g.noise,
    };
    (record, r.gradient_limited)
}

/// One frame's temporal update of `cache` (its records carried from the
/// previous frame, each with its cells): drop, re-trace and re-project as
/// [`super::temporal`] says, at refresh share `refresh`.
pub fn refresh_radiance<E>(
    ctx: &FillContext,
    estimate: &E,
    cache: &mut RadianceCache,
    motion: Option<&Motion>,
    refresh: f32,
    same_view: bool,
) -> TemporalReport
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32) + Sync,
{
    use rayon::prelude::*;
    let start = std::time::Instant::now();
    let cells = cache.strata.cells;
    let used = cache.take_use_marks();
    assert_eq!(
        cache.strata.len(),
        cache.records.len(),
        "every carried record keeps its cells"
    );
    let (mut report, keep) =
        TemporalReport::start(cache.records.iter().map(|r| (r.p, r.radius)), cells, motion);
    let Some(mut keep) = keep else {
        return report;
    };
    // Eviction counts frames of a moving camera only.
    if !same_view {
        for (k, fresh) in keep.iter_mut().zip(cache.strata.age_records(&used)) {
            report.records_evicted += usize::from(*k && !fresh);
            *k &= fresh;
        }
    }
    if keep.iter().any(|&k| !k) {
        cache.strata.retain(&keep);
        let mut data = Vec::with_capacity(cache.data.len());
        let mut records = Vec::with_capacity(cache.records.len());
        let blocks = RadianceCache::blocks(cache.rotation);
        for (r, &k) in cache.records.iter().zip(&keep) {
            if k {
                let n = blocks * r.n2();
                let mut r = *r;
                let from = r.offset as usize;
                r.offset = data.len() as u32;
                data.extend_from_slice(&cache.data[from..from + n]);
                records.push(r);
            }
        }
        cache.records = records;
        cache.data = data;
    }
    // 2–4. Re-trace cells and re-project, records in parallel (each writes
    // only its own cells and coefficients: the same for any thread count).
    let per_record = budget(refresh, cells);
    let rotation = cache.rotation;
    let blocks = RadianceCache::blocks(rotation);
    let strata = &mut cache.strata;
    let mut spans: Vec<(&mut RadianceRecord, &mut [f32])> = Vec::with_capacity(cache.records.len());
    {
        // Each record's coefficient span (offsets increase in record order).
        let mut rest: &mut [f32] = &mut cache.data;
        let mut at = 0usize;
        for r in cache.records.iter_mut() {
            let n = blocks * r.n2();
            let (_, tail) = rest.split_at_mut(r.offset as usize - at);
            let (span, tail) = tail.split_at_mut(n);
            at = r.offset as usize + n;
            rest = tail;
            spans.push((r, span));
        }
    }
    let results: Vec<(CellRefresh, bool, Counters)> = spans
        .into_par_iter()
        .zip(strata.sites.par_iter())
        .zip(strata.radiance.par_chunks_mut(cells))
        .zip(strata.distance.par_chunks_mut(cells))
        .zip(strata.age.par_chunks_mut(cells))
        .map_init(Vec::new, |order, (((((record, span), site), l), d), a)| {
            let mut counters = Counters::default();
            let site = Site {
                p: record.p,
                frame: record.frame,
                ng: site.ng,
                depth: record.depth,
                bands: record.bands as usize,
                footprint: record.pixel_footprint,
                key: site.key,
            };
            let q = site.query(ctx);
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
                let summary = super::hemisphere::summarize(&q, d);
                let placed = (
                    record.pass as usize,
                    record.pixel[0] as usize,
                    record.pixel[1] as usize,
                );
                let rotational = rotation == RotationMode::Gradient;
                let mut data = Vec::with_capacity(span.len());
                let new = crate::with_band_count!(site.bands, N2 => {
                    let g = project_strata::<N2>(ctx.tables, &summary, (l, d), rotational);
                    record_of(ctx.settings, rotation, &site, &g, placed, &mut data).0
                });
                if let Some(new) = new {
                    span.copy_from_slice(&data);
                    shrunk = new.radius < record.radius;
                    *record = RadianceRecord {
                        offset: record.offset,
                        radius: new.radius.min(record.radius),
                        geometric_radius: new.geometric_radius.min(record.geometric_radius),
                        ..new
                    };
                }
            }
            (done, shrunk, counters)
        })
        .collect();
    report.tally(results, cache.records.len());
    let min_quality = cache.min_quality;
    cache.rebuild_index(min_quality);
    cache.start_use_marks();
    report.seconds = start.elapsed().as_secs_f64();
    report
}

/// Shade a cached vertex: Σ λ_i f_i(wo), clamped at zero per channel; the
/// bool is true when a channel was clamped.
#[inline]
pub fn shade_clamped<const N2: usize>(
    table: &HshBrdfTable,
    wo: Vec3,
    incident: &RgbCoefficients<N2>,
) -> (Rgb, bool) {
    clamp_shaded(table.shade::<N2>(wo, incident))
}

/// [`shade_clamped`] of a base-colour-textured material
/// ([`MaterialShading::base_table`]) at a texel of base colour `base`.
#[inline]
pub fn shade_base_clamped<const N2: usize>(
    (table, base_table): (&HshBrdfTable, &HshBrdfTable),
    base: Rgb,
    wo: Vec3,
    incident: &RgbCoefficients<N2>,
) -> (Rgb, bool) {
    clamp_shaded(table.shade::<N2>(wo, incident) + base * base_table.shade::<N2>(wo, incident))
}

#[inline]
fn clamp_shaded(l: Rgb) -> (Rgb, bool) {
    let clamped = l.min_element() < 0.0;
    (l.max(Rgb::ZERO), clamped)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flat-surface fast path equals the general rotation.
    #[test]
    fn fast_z_rotation_matches_general_rotation() {
        let mut c = RgbCoefficients::<16>::default();
        for (ch, channel) in c.channels.iter_mut().enumerate() {
            for (i, v) in channel.0.iter_mut().enumerate() {
                *v = ((i * 7 + ch * 3) % 11) as f32 * 0.1 - 0.4;
            }
        }
        let from = Frame::from_normal(Vec3::new(0.3, -0.2, 0.93).normalize());
        for angle in [0.3f32, 2.0, -1.2] {
            let (s, co) = angle.sin_cos();
            let to = Frame {
                t: from.t * co + from.b * s,
                b: -from.t * s + from.b * co,
                n: from.n,
            };
            let fast = rotate_into(&c, &from, &to).unwrap();
            let general = Rotation::new(rotation_between(&from, &to))
                .unwrap()
                .apply_rgb(&c);
            for (a, b) in fast.channels.iter().zip(general.channels.iter()) {
                for (x, y) in a.0.iter().zip(b.0.iter()) {
                    assert!((x - y).abs() < 1e-5, "{x} vs {y} at angle {angle}");
                }
            }
        }
    }
}
