//! Rays, surface hits and robust ray offsetting.
//!
//! Conventions: world-space vectors; a [`SurfaceHit`]'s geometric normal `ng`
//! follows the triangle's counter-clockwise winding (the glTF front face), and
//! `front_face` says whether the ray arrived from that side. The shading frame's
//! normal is the interpolated vertex normal, flipped to the geometric side the
//! ray came from only for double-sided materials (done by the integrator).

use glam::{Vec2, Vec3};

use crate::math::Frame;

/// A ray with unit direction; valid hits have 0 < t < `tmax`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    pub tmax: f32,
}

impl Ray {
    /// Ray of unbounded length.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray {
            origin,
            dir,
            tmax: f32::INFINITY,
        }
    }

    /// Point at parameter t.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Everything the integrators need at a ray–surface intersection.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Hit point (world).
    pub p: Vec3,
    /// Unit geometric normal from the CCW winding (world).
    pub ng: Vec3,
    /// Shading frame around the interpolated vertex normal (world).
    pub shading: Frame,
    pub uv: Vec2,
    /// Interpolated COLOR_0 (1 without), multiplying the base colour.
    pub color: Vec3,
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index into the scene's triangle list.
    pub triangle: u32,
    pub material: u32,
    /// True when the ray hit the CCW (front) side: dot(ray.dir, ng) < 0.
    pub front_face: bool,
}

/// Offset a ray origin off a surface so the new ray cannot re-hit it: Wächter &
/// Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray
/// Tracing Gems (2019), ch. 6, listing 1. `n` is the geometric normal oriented
/// toward the side the new ray leaves from (flipped here to face `dir`).
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, dir: Vec3) -> Vec3 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let n = if ng.dot(dir) < 0.0 { -ng } else { ng };
    let offset_int = |pc: f32, nc: f32| -> f32 {
        let of = (INT_SCALE * nc) as i32;
        let bits = pc.to_bits() as i32;
        f32::from_bits((if pc < 0.0 { bits - of } else { bits + of }) as u32)
    };
    let pi = Vec3::new(
        offset_int(p.x, n.x),
        offset_int(p.y, n.y),
        offset_int(p.z, n.z),
    );
    Vec3::new(
        if p.x.abs() < ORIGIN {
            p.x + FLOAT_SCALE * n.x
        } else {
            pi.x
        },
        if p.y.abs() < ORIGIN {
            p.y + FLOAT_SCALE * n.y
        } else {
            pi.y
        },
        if p.z.abs() < ORIGIN {
            p.z + FLOAT_SCALE * n.z
        } else {
            pi.z
        },
    )
}

/// A ray leaving surface point `p` (geometric normal `ng`) in unit direction `dir`.
#[inline]
pub fn spawn_ray(p: Vec3, ng: Vec3, dir: Vec3) -> Ray {
    Ray::new(offset_ray_origin(p, ng, dir), dir)
}

/// A shadow ray from surface point `p` (normal `ng`) toward `target`, which lies
/// on a surface with normal `ng_target` (or `None` for a point light); both ends
/// are offset, and the ray stops just short of the target.
#[inline]
pub fn spawn_ray_to(p: Vec3, ng: Vec3, target: Vec3, ng_target: Option<Vec3>) -> Ray {
    let origin = offset_ray_origin(p, ng, target - p);
    let end = match ng_target {
        Some(n) => offset_ray_origin(target, n, origin - target),
        None => target,
    };
    let d = end - origin;
    let dist = d.length();
    // Stop 1e-4 (relative) short: pbrt-v4's ShadowEpsilon convention.
    Ray {
        origin,
        dir: d / dist,
        tmax: dist * (1.0 - 1e-4),
    }
}

/// Shading frame and geometric normal of a hit, flipped toward the incoming ray
/// for double-sided materials (the path tracer's rule).
#[inline]
pub fn shading_frame(hit: &SurfaceHit, double_sided: bool) -> (Frame, Vec3) {
    if double_sided && !hit.front_face {
        let f = hit.shading;
        (
            Frame {
                t: f.t,
                b: -f.b,
                n: -f.n,
            },
            -hit.ng,
        )
    } else {
        (hit.shading, hit.ng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_to_the_requested_side() {
        for p in [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(10.0, -3.0, 1000.0),
            Vec3::new(-0.01, 5.0, -1e4),
        ] {
            let n = Vec3::new(0.0, 0.0, 1.0);
            let up = offset_ray_origin(p, n, n);
            let down = offset_ray_origin(p, n, -n);
            assert!(up.z > p.z && down.z < p.z, "{p} {up} {down}");
            assert_eq!(up.x, p.x);
        }
    }
}
