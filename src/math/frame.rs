//! Orthonormal frames.

use glam::Vec3;

/// An orthonormal basis (t, b, n); `n` is the local +z axis.
///
/// Local shading convention (ARCHITECTURE.md): z = shading normal, `wo` and `wi`
/// point away from the surface, world-space vectors carry a `_world` suffix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub t: Vec3,
    pub b: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// Frame around a unit normal, by the branchless construction of Duff et al.,
    /// "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017, listing 3.
    #[inline]
    pub fn from_normal(n: Vec3) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let t = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let bt = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { t, b: bt, n }
    }

    /// Frame with normal `n` whose tangent is `tangent` made orthogonal to `n`
    /// (Gram–Schmidt); falls back to [`Frame::from_normal`] when degenerate.
    #[inline]
    pub fn from_normal_tangent(n: Vec3, tangent: Vec3) -> Frame {
        let t = tangent - n * n.dot(tangent);
        let len2 = t.length_squared();
        if len2.is_nan() || len2 <= 1e-12 {
            return Frame::from_normal(n);
        }
        let t = t / len2.sqrt();
        Frame {
            t,
            b: n.cross(t),
            n,
        }
    }

    /// World → local.
    #[inline]
    pub fn to_local(&self, v_world: Vec3) -> Vec3 {
        Vec3::new(
            v_world.dot(self.t),
            v_world.dot(self.b),
            v_world.dot(self.n),
        )
    }

    /// Local → world.
    #[inline]
    pub fn from_local(&self, v: Vec3) -> Vec3 {
        self.t * v.x + self.b * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthonormal_and_round_trip() {
        let normals = [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::new(1e-7, 1e-7, -1.0).normalize(),
        ];
        for n in normals {
            let f = Frame::from_normal(n);
            // f32 arithmetic on unit vectors: errors of a few ulps.
            assert!((f.t.length() - 1.0).abs() < 1e-5);
            assert!((f.b.length() - 1.0).abs() < 1e-5);
            assert!(f.t.dot(f.b).abs() < 1e-5 && f.t.dot(f.n).abs() < 1e-5);
            // Right-handed: t × b = n.
            assert!((f.t.cross(f.b) - n).length() < 1e-5);
            let v = Vec3::new(0.2, 0.7, -0.4);
            assert!((f.from_local(f.to_local(v)) - v).length() < 1e-5);
        }
    }
}
