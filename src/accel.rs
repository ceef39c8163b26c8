//! Ray–scene intersection: the only module that knows obvhs.
//!
//! A compressed wide BVH (CWBVH; Ylitie, Karras, Laine, "Efficient Incoherent Ray
//! Traversal on GPUs Through Compressed Wide BVHs", HPG 2017) built by obvhs'
//! PLOC builder, traversed with obvhs' generic closures. The ray–triangle test in
//! the callback is the watertight test of Woop, Benthin, Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1), 2013 (obvhs' own Möller–Trumbore test
//! lets rays slip through shared edges of closed meshes), with the f64 fallback
//! of its section 4 when an edge function is exactly zero.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::{cwbvh::CwBvh, ray::RayHit, triangle::Triangle, BvhBuildParams};

use crate::geometry::Ray;

/// Closest hit: triangle index (into the caller's list), t and barycentrics
/// (b1, b2) of vertices 1 and 2 (vertex 0 has 1 − b1 − b2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub triangle: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

/// Per-ray constants of the watertight test (Woop et al. 2013, §3).
#[derive(Clone, Copy)]
struct WatertightRay {
    origin: Vec3A,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

impl WatertightRay {
    #[inline]
    fn new(origin: Vec3, dir: Vec3) -> WatertightRay {
        let origin = Vec3A::from(origin);
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swap to preserve winding direction of the triangles.
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        WatertightRay {
            origin,
            kx,
            ky,
            kz,
            sx: dir[kx] / dir[kz],
            sy: dir[ky] / dir[kz],
            sz: 1.0 / dir[kz],
        }
    }

    /// Returns (t, b0, b1, b2) for a hit with 0 < t < tmax.
    #[inline]
    fn intersect(&self, v: &[Vec3A; 3], tmax: f32) -> Option<(f32, f32, f32, f32)> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = v[0] - self.origin;
        let b = v[1] - self.origin;
        let c = v[2] - self.origin;
        // Shear and scale the vertices (eq. 6).
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        // Scaled barycentric edge functions (eq. 7).
        let mut u = cx * by - cy * bx;
        let mut vv = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // Exactly-zero edge: recompute in double precision (§4).
        if u == 0.0 || vv == 0.0 || w == 0.0 {
            u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
            vv = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
            w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
        }
        if (u < 0.0 || vv < 0.0 || w < 0.0) && (u > 0.0 || vv > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + vv + w;
        if det == 0.0 {
            return None;
        }
        // Scaled hit distance, sign-aware range test (eq. 8–9).
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = u * az + vv * bz + w * cz;
        let det_sign = det.to_bits() & 0x8000_0000;
        let t_signed = f32::from_bits(t_scaled.to_bits() ^ det_sign);
        let det_abs = det.abs();
        if t_signed <= 0.0 || t_signed >= tmax * det_abs {
            return None;
        }
        let inv = 1.0 / det;
        Some((t_scaled * inv, u * inv, vv * inv, w * inv))
    }
}

/// The scene's acceleration structure over world-space triangles.
pub struct Accel {
    bvh: CwBvh,
    /// Triangle vertices in BVH primitive order (index = obvhs primitive id);
    /// 16-byte aligned so the per-triangle subtractions use SIMD.
    vertices: Vec<[Vec3A; 3]>,
    /// BVH primitive id → caller's triangle index.
    original_index: Vec<u32>,
}

impl Accel {
    /// Build over triangles given as vertex triples. Returns the structure and the
    /// builder's core build time.
    pub fn build(triangles: &[[Vec3; 3]]) -> (Accel, Duration) {
        let tris: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: Vec3A::from(t[0]),
                v1: Vec3A::from(t[1]),
                v2: Vec3A::from(t[2]),
            })
            .collect();
        let mut core = Duration::default();
        let bvh = if tris.is_empty() {
            CwBvh::default()
        } else {
            obvhs::cwbvh::builder::build_cwbvh_from_tris(
                &tris,
                BvhBuildParams::medium_build(),
                &mut core,
            )
        };
        let original_index: Vec<u32> = bvh.primitive_indices.clone();
        let vertices = original_index
            .iter()
            .map(|&i| triangles[i as usize].map(Vec3A::from))
            .collect();
        (
            Accel {
                bvh,
                vertices,
                original_index,
            },
            core,
        )
    }

    /// Closest hit along `ray` with 0 < t < ray.tmax.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<TriangleHit> {
        if self.vertices.is_empty() {
            return None;
        }
        let wt = WatertightRay::new(ray.origin, ray.dir);
        let bray = obvhs::ray::Ray::new(ray.origin.into(), ray.dir.into(), 0.0, ray.tmax);
        let mut hit = RayHit::none();
        let found = self.bvh.ray_traverse(bray, &mut hit, |r, id| {
            match wt.intersect(&self.vertices[id], r.tmax) {
                Some((t, ..)) => t,
                None => f32::INFINITY,
            }
        });
        if !found {
            return None;
        }
        let id = hit.primitive_id as usize;
        // Recompute barycentrics of the winner only.
        let (t, _, b1, b2) = wt.intersect(&self.vertices[id], ray.tmax)?;
        Some(TriangleHit {
            triangle: self.original_index[id],
            t,
            b1,
            b2,
        })
    }

    /// True if anything lies along `ray` with 0 < t < ray.tmax.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.vertices.is_empty() {
            return false;
        }
        let wt = WatertightRay::new(ray.origin, ray.dir);
        let bray = obvhs::ray::Ray::new(ray.origin.into(), ray.dir.into(), 0.0, ray.tmax);
        !self.bvh.ray_traverse_miss(bray, |r, id| {
            match wt.intersect(&self.vertices[id], r.tmax) {
                Some((t, ..)) => t,
                None => f32::INFINITY,
            }
        })
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing the diagonal of the unit square: rays aimed at points
    /// of the shared edge hit at least one of them (watertightness of the triangle
    /// test, Woop et al. 2013 §3), directly and through the BVH. The end points are
    /// corners of the square, where a ray rounded by one ulp may rightly miss.
    #[test]
    fn shared_edge_is_watertight() {
        let q = [
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
            ],
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
        ];
        let (accel, _) = Accel::build(&q);
        let n = 1000;
        for origin in [
            Vec3::new(0.3, -0.2, 1.0),
            Vec3::new(-2.0, 3.0, -0.7),
            Vec3::new(0.5, 0.5, 1e3),
        ] {
            for i in 1..n {
                let s = i as f32 / n as f32;
                let p = Vec3::new(s, s, 0.0);
                let dir = (p - origin).normalize();
                let wt = WatertightRay::new(origin, dir);
                let hits = q
                    .iter()
                    .filter(|t| wt.intersect(&t.map(Vec3A::from), f32::INFINITY).is_some())
                    .count();
                assert!(
                    hits >= 1,
                    "slipped between the triangles at {p} from {origin}"
                );
                let ray = Ray::new(origin, dir);
                let hit = accel
                    .intersect(&ray)
                    .unwrap_or_else(|| panic!("BVH missed {p}"));
                // f32 ray evaluation at distance ≤ 1e3: ~1e-4 absolute.
                assert!((ray.at(hit.t) - p).length() < 1e-3 * origin.length().max(1.0));
                assert!(accel.occluded(&ray));
            }
        }
    }

    #[test]
    fn closest_hit_and_barycentrics() {
        let tris = [
            [
                Vec3::new(-1.0, -1.0, -2.0),
                Vec3::new(1.0, -1.0, -2.0),
                Vec3::new(0.0, 1.0, -2.0),
            ],
            [
                Vec3::new(-1.0, -1.0, -1.0),
                Vec3::new(1.0, -1.0, -1.0),
                Vec3::new(0.0, 1.0, -1.0),
            ],
        ];
        let (accel, _) = Accel::build(&tris);
        let ray = Ray::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -1.0));
        let hit = accel.intersect(&ray).expect("hit");
        assert_eq!(hit.triangle, 1);
        assert!((hit.t - 1.0).abs() < 1e-6);
        // Point (0, 0) = b0 v0 + b1 v1 + b2 v2 with b2 = 0.5, b1 = 0.25.
        assert!(
            (hit.b1 - 0.25).abs() < 1e-6 && (hit.b2 - 0.5).abs() < 1e-6,
            "{hit:?}"
        );
        let short = Ray { tmax: 0.5, ..ray };
        assert!(accel.intersect(&short).is_none() && !accel.occluded(&short));
    }
}
