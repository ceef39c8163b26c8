//! Spatial index over record spheres: a bounding volume hierarchy of the
//! spheres' boxes (median split on the widest axis, ≤ [`LEAF_SIZE`] records
//! per leaf), built once per overture pass and then only read — any number of
//! threads query it through `&`, without locks, and a query allocates nothing
//! (fixed traversal stack).
//!
//! A record's sphere has radius R_i / κ_min, κ_min the smallest quality that
//! will query it, so every record that can have a positive weight is found.

use glam::Vec3;

/// Records per leaf.
pub const LEAF_SIZE: usize = 4;
/// Traversal stack depth (the tree has ≤ 2·n/LEAF_SIZE nodes, depth ≤ ~40 for
/// any realistic n: median splits halve the count).
const STACK: usize = 64;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first index into `order`; inner: index of the left child (right = left + 1).
    first: u32,
    /// Leaf: record count (> 0); inner: 0.
    count: u32,
}

/// BVH over spheres (centre, radius), each with an id. After the build the
/// spheres are stored in leaf order, so a leaf's spheres are contiguous.
#[derive(Clone, Debug, Default)]
pub struct SphereIndex {
    nodes: Vec<Node>,
    order: Vec<u32>,
    centers: Vec<Vec3>,
    radii: Vec<f32>,
}

impl SphereIndex {
    /// Build over the spheres, ids 0..n (deterministic: ties broken by index).
    pub fn build(centers: Vec<Vec3>, radii: Vec<f32>) -> SphereIndex {
        let ids = (0..centers.len() as u32).collect();
        Self::build_with_ids(ids, centers, radii)
    }

    /// Build over the spheres; queries report `ids[i]` for sphere i.
    pub fn build_with_ids(ids: Vec<u32>, centers: Vec<Vec3>, radii: Vec<f32>) -> SphereIndex {
        debug_assert_eq!(centers.len(), radii.len());
        debug_assert_eq!(centers.len(), ids.len());
        let mut index = SphereIndex {
            nodes: Vec::new(),
            order: (0..centers.len() as u32).collect(),
            centers,
            radii,
        };
        if !index.centers.is_empty() {
            index.nodes.push(Node {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
                first: 0,
                count: 0,
            });
            index.split(0, 0, index.order.len());
        }
        // Leaf order: `order[k]` becomes the id of the k-th stored sphere.
        let centers = index
            .order
            .iter()
            .map(|&i| index.centers[i as usize])
            .collect();
        let radii = index
            .order
            .iter()
            .map(|&i| index.radii[i as usize])
            .collect();
        index.order = index.order.iter().map(|&i| ids[i as usize]).collect();
        index.centers = centers;
        index.radii = radii;
        index
    }

    fn split(&mut self, node: usize, lo: usize, hi: usize) {
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (mut cmin, mut cmax) = (min, max);
        for &i in &self.order[lo..hi] {
            let (c, r) = (self.centers[i as usize], self.radii[i as usize]);
            min = min.min(c - Vec3::splat(r));
            max = max.max(c + Vec3::splat(r));
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
        self.nodes[node].min = min;
        self.nodes[node].max = max;
        if hi - lo <= LEAF_SIZE {
            self.nodes[node].first = lo as u32;
            self.nodes[node].count = (hi - lo) as u32;
            return;
        }
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = (lo + hi) / 2;
        let centers = &self.centers;
        self.order[lo..hi].sort_unstable_by(|&a, &b| {
            centers[a as usize][axis]
                .total_cmp(&centers[b as usize][axis])
                .then(a.cmp(&b))
        });
        let left = self.nodes.len();
        let blank = self.nodes[node];
        self.nodes.push(blank);
        self.nodes.push(blank);
        self.nodes[node].first = left as u32;
        self.nodes[node].count = 0;
        self.split(left, lo, mid);
        self.split(left + 1, mid, hi);
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// True without spheres.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.order.len() * 4
            + self.centers.len() * 12
            + self.radii.len() * 4
    }

    /// Calls `f(i)` for every sphere i that overlaps the ball (p, radius), in a
    /// deterministic order (radius 0: spheres containing p).
    #[inline]
    pub fn for_each_overlapping<F: FnMut(u32)>(&self, p: Vec3, radius: f32, mut f: F) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; STACK];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let lo = node.min - Vec3::splat(radius);
            let hi = node.max + Vec3::splat(radius);
            if p.cmplt(lo).any() || p.cmpgt(hi).any() {
                continue;
            }
            if node.count > 0 {
                let range = node.first as usize..(node.first + node.count) as usize;
                for ((&id, &c), &r) in self.order[range.clone()]
                    .iter()
                    .zip(&self.centers[range.clone()])
                    .zip(&self.radii[range])
                {
                    let r = r + radius;
                    if (c - p).length_squared() < r * r {
                        f(id);
                    }
                }
            } else if top + 2 <= STACK {
                stack[top] = node.first + 1;
                stack[top + 1] = node.first;
                top += 2;
            } else {
                debug_assert!(false, "sphere index deeper than {STACK}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Index queries agree with brute force on a pseudo-random set.
    #[test]
    fn matches_brute_force() {
        let mut state = 1u32;
        let mut next = || {
            state = crate::math::sampler::hash_u32(state);
            state as f32 / u32::MAX as f32
        };
        let centers: Vec<Vec3> = (0..500)
            .map(|_| Vec3::new(next(), next(), next()) * 10.0)
            .collect();
        let radii: Vec<f32> = (0..500).map(|_| 0.1 + next()).collect();
        let index = SphereIndex::build(centers.clone(), radii.clone());
        for _ in 0..200 {
            let p = Vec3::new(next(), next(), next()) * 10.0;
            let q = next() * 0.5;
            let mut got = Vec::new();
            index.for_each_overlapping(p, q, |i| got.push(i));
            got.sort_unstable();
            let want: Vec<u32> = (0..500u32)
                .filter(|&i| (centers[i as usize] - p).length() < radii[i as usize] + q)
                .collect();
            assert_eq!(got, want);
        }
    }
}
