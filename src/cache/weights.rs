//! Error metrics and interpolation weights.
//!
//! # References
//! - Ward, Rubinstein, Clear, SIGGRAPH 1988 (split-sphere model: the error of
//!   using record i at (p, n) is ε_i = ‖p − p_i‖/R_i + sqrt(1 − n·n_i), weight 1/ε_i).
//! - E. Tabellion, A. Lamorlette, "An Approximate Global Illumination System for
//!   Computer Generated Films", SIGGRAPH 2004 (ε_i = max(‖p − p_i‖/R_i,
//!   sqrt(1 − n·n_i)/sqrt(1 − cos α_max)), weight 1 − κ ε_i: continuous, zero at
//!   the validity boundary, normals beyond α_max/κ excluded).
//!
//! Both use the quality κ the same way: a record is valid where κ ε_i < 1, so
//! its sphere of influence has radius R_i/κ. A record *in front of* p is
//! skipped (Ward's test d_i = (p − p_i)·(n + n_i)/2 < 0, with a tolerance of
//! [`BEHIND_TOLERANCE`]·R_i for curved surfaces and rounding).

use glam::Vec3;

use crate::settings::CacheMetric;

use super::irradiance::IrradianceRecord;

/// Tolerance of the behind test, as a fraction of R_i.
pub const BEHIND_TOLERANCE: f32 = 0.05;

/// A metric with its quality κ.
#[derive(Clone, Copy, Debug)]
pub struct Metric {
    pub kind: CacheMetric,
    pub quality: f32,
    /// 1 / sqrt(1 − cos α_max).
    inverse_normal_scale: f32,
}

impl Metric {
    pub fn new(kind: CacheMetric, quality: f32, max_angle_degrees: f32) -> Metric {
        let c = max_angle_degrees.to_radians().cos();
        Metric {
            kind,
            quality,
            inverse_normal_scale: 1.0 / (1.0 - c).max(1e-8).sqrt(),
        }
    }

    /// Weight of record `r` at (p, n), or `None` if the record is not valid there.
    #[inline]
    pub fn weight(&self, r: &IrradianceRecord, p: Vec3, n: Vec3) -> Option<f32> {
        self.weight_sphere(r.p, r.n, r.radius, p, n)
    }

    /// Weight at (p, n) of a record at `rp` with normal `rn` and radius `radius`.
    #[inline]
    pub fn weight_sphere(&self, rp: Vec3, rn: Vec3, radius: f32, p: Vec3, n: Vec3) -> Option<f32> {
        let dp = p - rp;
        let distance = dp.length() / radius;
        if self.quality * distance >= 1.0 {
            return None;
        }
        if dp.dot(n + rn) * 0.5 < -BEHIND_TOLERANCE * radius {
            return None;
        }
        let normal = (1.0 - n.dot(rn)).max(0.0).sqrt();
        match self.kind {
            CacheMetric::TabellionLamorlette => {
                let e = distance.max(normal * self.inverse_normal_scale);
                let w = 1.0 - self.quality * e;
                (w > 0.0).then_some(w)
            }
            CacheMetric::Ward => {
                let e = distance + normal;
                (self.quality * e < 1.0).then(|| 1.0 / e.max(1e-6))
            }
        }
    }
}
