//! Ray–scene intersection: the only module that knows obvhs.
//!
//! Compressed wide BVHs (CWBVH; Ylitie, Karras, Laine, "Efficient Incoherent
//! Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017) built by
//! obvhs' PLOC builder, traversed by loops written on obvhs' `traverse!`
//! macro with its node test. The ray–triangle test is the watertight test of
//! Woop, Benthin, Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1),
//! 2013 (obvhs' own Möller–Trumbore test lets rays slip through shared
//! edges of closed meshes), with the f64 fallback of its section 4 when an
//! edge function is exactly zero; its axis permutation is a type parameter.
//! The kernel is compiled for baseline x86-64 and for AVX2, picked at run
//! time (`intersect_for_cpu`); docs/decisions.md "Throughput" has what
//! was measured.
//!
//! Two levels (pbrt-v4's instancing, `BVHAggregate` over `TransformedPrimitive`):
//! one bottom-level BVH per stored mesh — the world-space mesh and every
//! shared object-space mesh, built in parallel — and, when there are
//! instances, a top-level BVH over the world-space bounds of each placement.
//! A top-level leaf transforms the ray into the mesh's object space (origin
//! and direction by the inverse affine map, the direction left unnormalised
//! so t is the same in both spaces) and traverses that mesh's BVH with the
//! ray's current tmax. A scene without instances has no top level: its rays
//! go straight to the world mesh's BVH, exactly as before instancing.
//!
//! Triangle ids: the world mesh's triangles are 0..n; placement i's are
//! `first_triangle(i) + local index`, in the order the caller gives them.

use std::time::Duration;

use glam::{Affine3A, UVec2, Vec3, Vec3A};
use obvhs::{cwbvh::CwBvh, ray::RayHit, triangle::Triangle, BvhBuildParams};

use crate::geometry::Ray;

/// Closest hit: triangle id (module doc), the placement it belongs to
/// ([`WORLD`] for the world mesh), t and barycentrics (b1, b2) of vertices 1
/// and 2 (vertex 0 has 1 − b1 − b2) in the mesh's own space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub triangle: u32,
    pub instance: u32,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

/// Per-ray constants of the watertight test (Woop et al. 2013, §3) for the
/// axis permutation (KX, KY, KZ): KZ the dominant axis of the direction, and
/// (KX, KY) the next two cyclically, swapped when dir[KZ] < 0 to keep the
/// winding. The permutation is a type parameter so the test reads fixed
/// lanes ([`with_watertight`] picks one of the six per ray).
#[derive(Clone, Copy)]
struct WatertightRay<const KX: usize, const KY: usize, const KZ: usize> {
    origin: Vec3A,
    sx: f32,
    sy: f32,
    sz: f32,
}

/// Run `$body` with `$wt` bound to the [`WatertightRay`] of the ray
/// (`$origin`, `$dir`), its axis permutation fixed at compile time.
macro_rules! with_watertight {
    ($origin:expr, $dir:expr, |$wt:ident| $body:expr) => {{
        let (origin, dir): (Vec3, Vec3) = ($origin, $dir);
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
        match (kz, dir[kz] < 0.0) {
            (0, false) => {
                let $wt = WatertightRay::<1, 2, 0>::new(origin, dir);
                $body
            }
            (0, true) => {
                let $wt = WatertightRay::<2, 1, 0>::new(origin, dir);
                $body
            }
            (1, false) => {
                let $wt = WatertightRay::<2, 0, 1>::new(origin, dir);
                $body
            }
            (1, true) => {
                let $wt = WatertightRay::<0, 2, 1>::new(origin, dir);
                $body
            }
            (_, false) => {
                let $wt = WatertightRay::<0, 1, 2>::new(origin, dir);
                $body
            }
            (_, true) => {
                let $wt = WatertightRay::<1, 0, 2>::new(origin, dir);
                $body
            }
        }
    }};
}

impl<const KX: usize, const KY: usize, const KZ: usize> WatertightRay<KX, KY, KZ> {
    #[inline(always)]
    fn new(origin: Vec3, dir: Vec3) -> Self {
        WatertightRay {
            origin: Vec3A::from(origin),
            sx: dir[KX] / dir[KZ],
            sy: dir[KY] / dir[KZ],
            sz: 1.0 / dir[KZ],
        }
    }

    /// Returns (t, b0, b1, b2) for a hit with 0 < t < tmax.
    #[inline(always)]
    fn intersect(&self, v: &[Vec3A; 3], tmax: f32) -> Option<(f32, f32, f32, f32)> {
        let (kx, ky, kz) = (KX, KY, KZ);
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

/// Triangles in their own space, as positions and index triples.
#[derive(Clone, Copy)]
pub struct MeshRef<'a> {
    pub positions: &'a [Vec3],
    pub indices: &'a [[u32; 3]],
}

/// One placement of a mesh for [`Accel::build_instanced`].
#[derive(Clone, Copy, Debug)]
pub struct InstanceRef {
    /// Index into the `meshes` passed alongside.
    pub mesh: u32,
    pub world_from_object: Affine3A,
}

/// Marks the world mesh in [`TriangleHit::instance`].
pub const WORLD: u32 = u32::MAX;

/// One mesh's BVH, triangle vertices in BVH primitive order.
struct Blas {
    bvh: CwBvh,
    /// Vertices in BVH primitive order (index = obvhs primitive id); 16-byte
    /// aligned so the per-triangle subtractions use SIMD.
    vertices: Vec<[Vec3A; 3]>,
}

impl Blas {
    /// BVH over the triangles `subset` of `mesh` (all when `None`); primitive
    /// ids map back to indices into `mesh.indices`.
    fn build(mesh: MeshRef, subset: Option<&[u32]>, core: &mut Duration) -> Blas {
        let corner = |i: u32| Vec3A::from(mesh.positions[i as usize]);
        let triangle = |t: usize| {
            let [a, b, c] = mesh.indices[t];
            Triangle {
                v0: corner(a),
                v1: corner(b),
                v2: corner(c),
            }
        };
        let tris: Vec<Triangle> = match subset {
            Some(ids) => ids.iter().map(|&t| triangle(t as usize)).collect(),
            None => (0..mesh.indices.len()).map(triangle).collect(),
        };
        let mut bvh = if tris.is_empty() {
            CwBvh::default()
        } else {
            let params = if subset.is_some() { BUILD_PIECE } else { BUILD };
            obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, params, core)
        };
        drop(tris);
        if let Some(ids) = subset {
            for i in &mut bvh.primitive_indices {
                *i = ids[*i as usize];
            }
        }
        let vertices = bvh
            .primitive_indices
            .iter()
            .map(|&i| mesh.indices[i as usize].map(corner))
            .collect();
        Blas { bvh, vertices }
    }

    /// One BVH for a mesh of at most [`PIECE_TRIANGLES`] triangles; above,
    /// BVHs over consecutive runs of the triangles in Morton order of their
    /// centroids (spatially compact pieces under a top level, built in
    /// parallel on rayon's pool). Each BVH is built by obvhs' serial PLOC: its
    /// `parallel` feature builds a different tree than the serial code
    /// (docs/decisions.md "BVH build"), while pieces are fixed by the sort
    /// (keys tie-broken by index) whatever the thread count.
    fn pieces(mesh: MeshRef) -> Vec<Vec<u32>> {
        use rayon::prelude::*;
        let n = mesh.indices.len();
        if n <= PIECE_TRIANGLES {
            return Vec::new();
        }
        let centroid =
            |t: &[u32; 3]| t.iter().map(|&i| mesh.positions[i as usize]).sum::<Vec3>() / 3.0;
        let (lo, hi) = mesh
            .indices
            .par_iter()
            .map(|t| (centroid(t), centroid(t)))
            .reduce(
                || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let scale = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE)).recip() * 1023.0;
        let mut keyed: Vec<(u32, u32)> = mesh
            .indices
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                let q = ((centroid(t) - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(1023.0));
                (morton3(q.x as u32, q.y as u32, q.z as u32), i as u32)
            })
            .collect();
        keyed.par_sort_unstable();
        let count = n.div_ceil(PIECE_TRIANGLES);
        let size = n.div_ceil(count);
        keyed
            .chunks(size)
            .map(|c| c.iter().map(|&(_, i)| i).collect())
            .collect()
    }

    /// Closest hit with 0 < t < tmax: (t, b1, b2, caller's triangle index).
    #[inline(always)]
    fn closest(&self, origin: Vec3, dir: Vec3, tmax: f32) -> Option<(f32, f32, f32, u32)> {
        if self.vertices.is_empty() {
            return None;
        }
        let mut best = None;
        // obvhs' own closest-hit loop, with the winner's barycentrics kept
        // (its `ray_traverse` returns t alone).
        with_watertight!(origin, dir, |wt| {
            let mut ray = box_ray(origin, dir, tmax);
            let mut state = self.bvh.new_traversal(ray.direction);
            let mut node;
            obvhs::traverse!(
                self.bvh,
                node,
                state,
                node.intersect_ray(&ray, state.oct_inv4),
                {
                    let id = state.primitive_id as usize;
                    // Both the scaled range test and t < tmax, as obvhs'
                    // `ray_traverse` applies them: a later triangle whose
                    // divided t rounds to the current best does not win.
                    if let Some((t, _, b1, b2)) = wt.intersect(&self.vertices[id], ray.tmax) {
                        if t < ray.tmax {
                            ray.tmax = t;
                            best = Some((t, b1, b2, id));
                        }
                    }
                }
            );
        });
        best.map(|(t, b1, b2, id)| (t, b1, b2, self.bvh.primitive_indices[id]))
    }

    /// True if anything lies along the ray with 0 < t < tmax.
    #[inline(always)]
    fn occluded(&self, origin: Vec3, dir: Vec3, tmax: f32) -> bool {
        if self.vertices.is_empty() {
            return false;
        }
        let mut hit = false;
        with_watertight!(origin, dir, |wt| {
            let ray = box_ray(origin, dir, tmax);
            let mut state = self.bvh.new_traversal(ray.direction);
            let mut node;
            'traversal: {
                obvhs::traverse!(
                    self.bvh,
                    node,
                    state,
                    node.intersect_ray(&ray, state.oct_inv4),
                    {
                        if wt
                            .intersect(&self.vertices[state.primitive_id as usize], tmax)
                            .is_some()
                        {
                            hit = true;
                            break 'traversal;
                        }
                    }
                );
            }
        });
        hit
    }

    fn bytes(&self) -> usize {
        self.bvh.nodes.len() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
            + self.bvh.primitive_indices.len() * 4
            + self.vertices.len() * std::mem::size_of::<[Vec3A; 3]>()
    }
}

/// Meshes above this many triangles are split into pieces ([`Blas::pieces`]).
const PIECE_TRIANGLES: usize = 1 << 20;

/// 30-bit Morton code of three 10-bit coordinates.
fn morton3(x: u32, y: u32, z: u32) -> u32 {
    let spread = |mut v: u32| {
        v &= 0x3ff;
        v = (v | (v << 16)) & 0x0300_00ff;
        v = (v | (v << 8)) & 0x0300_f00f;
        v = (v | (v << 4)) & 0x030c_30c3;
        (v | (v << 2)) & 0x0924_9249
    };
    spread(x) << 2 | spread(y) << 1 | spread(z)
}

/// A top-level leaf: a placement of a bottom-level BVH.
struct Entry {
    /// Index into `Accel::blas`.
    blas: u32,
    /// Placement index, or [`WORLD`].
    instance: u32,
    first_triangle: u32,
    object_from_world: Affine3A,
}

/// BVH build quality (obvhs presets, chosen by measurement: docs/decisions.md
/// "BVH build"): medium for whole meshes and the top level, fast for the
/// pieces of meshes above [`PIECE_TRIANGLES`] (build time is what grows there).
const BUILD: BvhBuildParams = BvhBuildParams::medium_build();
const BUILD_PIECE: BvhBuildParams = BvhBuildParams::fast_build();

/// The scene's acceleration structure.
pub struct Accel {
    /// Bottom-level BVHs: the world mesh's piece(s) first, then each shared
    /// mesh's, in mesh order.
    blas: Vec<Blas>,
    /// Top level over the world mesh and the placements, in its primitive
    /// order; `None` without placements.
    tlas: Option<(CwBvh, Vec<Entry>)>,
    triangles: usize,
}

impl Accel {
    /// Build over world-space triangles given as vertex triples. Returns the
    /// structure and the builder's core build time.
    pub fn build(triangles: &[[Vec3; 3]]) -> (Accel, Duration) {
        let positions: Vec<Vec3> = triangles.iter().flatten().copied().collect();
        let indices: Vec<[u32; 3]> = (0..triangles.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        Accel::build_instanced(
            MeshRef {
                positions: &positions,
                indices: &indices,
            },
            &[],
            &[],
        )
    }

    /// Build over a world-space mesh plus placements of object-space meshes
    /// (module doc for the triangle ids). Returns the structure and the
    /// builders' summed core build time.
    pub fn build_instanced(
        world: MeshRef,
        meshes: &[MeshRef],
        instances: &[InstanceRef],
    ) -> (Accel, Duration) {
        use rayon::prelude::*;
        let all: Vec<MeshRef> = std::iter::once(world)
            .chain(meshes.iter().copied())
            .collect();
        // Jobs: (mesh, piece) — a whole mesh, or its Morton-ordered pieces.
        let splits: Vec<Vec<Vec<u32>>> = all.iter().map(|&m| Blas::pieces(m)).collect();
        let mut jobs: Vec<(usize, Option<&[u32]>)> = Vec::new();
        let mut pieces: Vec<std::ops::Range<u32>> = Vec::with_capacity(all.len());
        for (m, split) in splits.iter().enumerate() {
            let start = jobs.len() as u32;
            if split.is_empty() {
                jobs.push((m, None));
            } else {
                jobs.extend(split.iter().map(|ids| (m, Some(ids.as_slice()))));
            }
            pieces.push(start..jobs.len() as u32);
        }
        let built: Vec<(Blas, Duration)> = jobs
            .par_iter()
            .map(|&(m, subset)| {
                let mut core = Duration::default();
                (Blas::build(all[m], subset, &mut core), core)
            })
            .collect();
        drop(splits);
        let core = built.iter().map(|(_, d)| *d).sum();
        let blas: Vec<Blas> = built.into_iter().map(|(b, _)| b).collect();
        let mut triangles = world.indices.len();
        let flat = instances.is_empty() && pieces[0].len() == 1;
        let tlas = (!flat).then(|| {
            let mut entries = Vec::with_capacity(instances.len() + pieces[0].len());
            let mut bounds = Vec::with_capacity(instances.len() + pieces[0].len());
            if !world.indices.is_empty() {
                for b in pieces[0].clone() {
                    entries.push(Entry {
                        blas: b,
                        instance: WORLD,
                        first_triangle: 0,
                        object_from_world: Affine3A::IDENTITY,
                    });
                    bounds.push(blas[b as usize].bvh.total_aabb);
                }
            }
            for (i, inst) in instances.iter().enumerate() {
                let count = meshes[inst.mesh as usize].indices.len();
                if count > 0 {
                    for b in pieces[inst.mesh as usize + 1].clone() {
                        entries.push(Entry {
                            blas: b,
                            instance: i as u32,
                            first_triangle: triangles as u32,
                            object_from_world: inst.world_from_object.inverse(),
                        });
                        bounds.push(transformed_bounds(
                            &blas[b as usize].bvh.total_aabb,
                            &inst.world_from_object,
                        ));
                    }
                }
                triangles += count;
            }
            let mut top_core = Duration::default();
            let bvh = obvhs::cwbvh::builder::build_cwbvh(&bounds, BUILD, &mut top_core);
            let mut slots: Vec<Option<Entry>> = entries.into_iter().map(Some).collect();
            let ordered = bvh
                .primitive_indices
                .iter()
                .map(|&i| slots[i as usize].take().expect("each placement once"))
                .collect();
            (bvh, ordered)
        });
        (
            Accel {
                blas,
                tlas,
                triangles,
            },
            core,
        )
    }

    /// Closest hit along `ray` with 0 < t < ray.tmax.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<TriangleHit> {
        intersect_for_cpu(self, ray)
    }

    /// True if anything lies along `ray` with 0 < t < ray.tmax.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        occluded_for_cpu(self, ray)
    }

    #[inline(always)]
    fn intersect_impl(&self, ray: &Ray) -> Option<TriangleHit> {
        let Some((top, entries)) = &self.tlas else {
            let (t, b1, b2, triangle) = self.blas[0].closest(ray.origin, ray.dir, ray.tmax)?;
            return Some(TriangleHit {
                triangle,
                instance: WORLD,
                t,
                b1,
                b2,
            });
        };
        let mut best = None;
        let bray = box_ray(ray.origin, ray.dir, ray.tmax);
        let mut top_hit = RayHit::none();
        top.ray_traverse(bray, &mut top_hit, |r, id| {
            let e = &entries[id];
            let (o, d) = to_object(e, ray);
            match self.blas[e.blas as usize].closest(o, d, r.tmax) {
                Some((t, b1, b2, local)) => {
                    best = Some(TriangleHit {
                        triangle: e.first_triangle + local,
                        instance: e.instance,
                        t,
                        b1,
                        b2,
                    });
                    t
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    #[inline(always)]
    fn occluded_impl(&self, ray: &Ray) -> bool {
        let Some((top, entries)) = &self.tlas else {
            return self.blas[0].occluded(ray.origin, ray.dir, ray.tmax);
        };
        let bray = box_ray(ray.origin, ray.dir, ray.tmax);
        !top.ray_traverse_miss(bray, |r, id| {
            let e = &entries[id];
            let (o, d) = to_object(e, ray);
            if self.blas[e.blas as usize].occluded(o, d, r.tmax) {
                0.0
            } else {
                f32::INFINITY
            }
        })
    }

    /// Number of triangles (every placement counted).
    pub fn len(&self) -> usize {
        self.triangles
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles == 0
    }

    /// Bytes held: bottom-level BVHs (nodes, primitive indices, the vertex
    /// copies the triangle test reads) and the top level.
    pub fn bytes(&self) -> usize {
        let top = self.tlas.as_ref().map_or(0, |(bvh, entries)| {
            bvh.nodes.len() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
                + bvh.primitive_indices.len() * 4
                + entries.len() * std::mem::size_of::<Entry>()
        });
        self.blas.iter().map(Blas::bytes).sum::<usize>() + top
    }
}

/// [`Accel::intersect`] compiled for the baseline CPU and for x86-64 with
/// AVX2 and FMA, chosen once at run time (the `multiversion` crate): the
/// traversal, obvhs' node test and the triangle test are inlined into each
/// copy, so a binary built for any x86-64 uses the wider instructions where
/// the CPU has them. The arithmetic is the same IEEE operations in both
/// (no contraction into FMA), so images do not depend on the CPU.
#[multiversion::multiversion(targets("x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"))]
fn intersect_for_cpu(accel: &Accel, ray: &Ray) -> Option<TriangleHit> {
    accel.intersect_impl(ray)
}

/// [`Accel::occluded`], multiversioned like [`intersect_for_cpu`].
#[multiversion::multiversion(targets("x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"))]
fn occluded_for_cpu(accel: &Accel, ray: &Ray) -> bool {
    accel.occluded_impl(ray)
}

/// obvhs' ray for the box tests. A −0.0 direction component becomes +0.0:
/// obvhs takes the slab order from `d < 0` but the reciprocal's sign from
/// the zero's sign, so a −0.0 component (e.g. `-Vec3::Z`) missed every box
/// the origin lies inside along that axis.
#[inline]
fn box_ray(origin: Vec3, dir: Vec3, tmax: f32) -> obvhs::ray::Ray {
    obvhs::ray::Ray::new(origin.into(), Vec3A::from(dir) + Vec3A::ZERO, 0.0, tmax)
}

/// The ray in a placement's object space (unnormalised direction: same t).
#[inline]
fn to_object(e: &Entry, ray: &Ray) -> (Vec3, Vec3) {
    if e.instance == WORLD {
        (ray.origin, ray.dir)
    } else {
        (
            e.object_from_world.transform_point3(ray.origin),
            e.object_from_world.transform_vector3(ray.dir),
        )
    }
}

/// World bounds of an object-space box under `m` (its eight corners).
fn transformed_bounds(b: &obvhs::aabb::Aabb, m: &Affine3A) -> obvhs::aabb::Aabb {
    let mut out = obvhs::aabb::Aabb::empty();
    for i in 0..8 {
        let corner = Vec3A::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        out.extend(m.transform_point3a(corner));
    }
    out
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
                let hits = q
                    .iter()
                    .filter(|t| {
                        with_watertight!(origin, dir, |wt| wt
                            .intersect(&t.map(Vec3A::from), f32::INFINITY)
                            .is_some())
                    })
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

    /// Axis-aligned rays with −0.0 components (`-Vec3::Z`) against a flat
    /// triangle (a zero-thickness box): found by the instancing tests.
    #[test]
    fn negative_zero_directions_hit() {
        let tri = [[Vec3::ZERO, Vec3::X, Vec3::Y]];
        let (accel, _) = Accel::build(&tri);
        for dir in [
            -Vec3::Z,
            Vec3::new(-0.0, -0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ] {
            let ray = Ray::new(Vec3::new(0.2, 0.2, -dir.z), dir);
            let hit = accel
                .intersect(&ray)
                .unwrap_or_else(|| panic!("missed along {dir:?}"));
            assert!((hit.t - 1.0).abs() < 1e-6);
            assert!(accel.occluded(&ray));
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
