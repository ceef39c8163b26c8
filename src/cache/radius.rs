//! The validity radius of a new record — one rule for both caches, used by
//! the overture's fill and by the band pilot's prediction of it.
//!
//! # References
//! - G. J. Ward, F. M. Rubinstein, R. D. Clear, SIGGRAPH 1988: R from the
//!   gather's hit distances.
//! - G. J. Ward, P. S. Heckbert, EGWR 1992: gradient limiting.
//! - J. Křivánek, K. Bouatouch, S. Pattanaik, J. Žára, "Making Radiance and
//!   Irradiance Caching Practical: Adaptive Caching and Neighbor Clamping",
//!   EGSR 2006: the radius clamped to a pixel-footprint range, gradients
//!   scaled down where the floor raised R; neighbour clamping (applied at
//!   merge, `overture.rs`).
//!
//! # The rule, in order
//! 1. R = ½ · min hit distance of gather rays ≤ 80° from the normal (or the
//!    harmonic mean of those distances, `CacheSettings::harmonic_radius`):
//!    the *geometric* radius, which the slot probe also reads;
//! 2. gradient limiting: R ≤ λ₀ / ‖∇_t λ₀‖ per channel (λ₀ = E for the
//!    irradiance cache, the DC coefficient for the radiance cache), so the
//!    first-order extrapolation cannot go negative within R;
//! 3. glossy scale: R / s(n) with s(n) = max(1, √(n/2)) for n-band records
//!    (`glossy_radius_scale`; 1 for the irradiance cache);
//! 4. pixel-footprint clamp on the support R/κ: R ≥ κ · R_min-pixels ·
//!    footprint (if raised, the gradients are scaled by R_old / R_new) and
//!    R ≤ max(R_max-pixels · footprint / s(n), floor) — the floor wins, so a
//!    record never covers less than the floor's share of the image and
//!    pixel-centre sites leave no gaps at any κ.

use crate::settings::CacheSettings;

/// Glossy tightening of n-band records: R / √(n/2), so sharper lobes
/// interpolate over proportionally smaller regions (1 at n ≤ 2).
pub fn glossy_radius_scale(bands: usize) -> f32 {
    (bands as f32 / 2.0).sqrt().max(1.0)
}

/// The radius rule's settings.
#[derive(Clone, Copy, Debug)]
pub struct RadiusRule {
    pub harmonic: bool,
    pub gradient_limiting: bool,
    /// Cache quality κ the overture's metric uses.
    pub quality: f32,
    pub min_radius_pixels: f32,
    pub max_radius_pixels: f32,
}

/// A new record's radius, and what made it.
#[derive(Clone, Copy, Debug)]
pub struct ValidityRadius {
    pub radius: f32,
    /// Step 1's radius, before any clamp.
    pub geometric: f32,
    /// Factor on the translational gradients when the floor raised R.
    pub gradient_scale: Option<f32>,
    /// Channels whose gradient limited R (step 2).
    pub gradient_limited: u64,
}

impl RadiusRule {
    pub fn new(c: &CacheSettings) -> RadiusRule {
        RadiusRule {
            harmonic: c.harmonic_radius,
            gradient_limiting: c.gradient_limiting,
            quality: c.quality,
            min_radius_pixels: c.min_radius_pixels,
            max_radius_pixels: c.max_radius_pixels,
        }
    }

    /// Step 1 from the gather's minimum and harmonic-mean hit distances.
    #[inline]
    pub fn geometric(&self, min_distance: f32, harmonic_distance: f32) -> f32 {
        if self.harmonic {
            harmonic_distance
        } else {
            0.5 * min_distance
        }
    }

    /// Steps 1–2: `limit` shrinks the radius to the gradient bound of each
    /// channel and returns how many channels did (skipped when gradient
    /// limiting is off). Returns (geometric, limited).
    #[inline]
    pub fn limited(
        &self,
        (min_distance, harmonic_distance): (f32, f32),
        limit: impl FnOnce(&mut f32) -> u64,
    ) -> (f32, f32, u64) {
        let geometric = self.geometric(min_distance, harmonic_distance);
        let mut radius = geometric;
        let limited = if self.gradient_limiting {
            limit(&mut radius)
        } else {
            0
        };
        (geometric, radius, limited)
    }

    /// Step 4's floor at a pixel footprint.
    #[inline]
    pub fn floor(&self, footprint: f32) -> f32 {
        self.quality * self.min_radius_pixels * footprint
    }

    /// Step 4's ceiling at a pixel footprint and glossy scale (never below
    /// the floor).
    #[inline]
    pub fn ceiling(&self, footprint: f32, glossy_scale: f32) -> f32 {
        (self.max_radius_pixels * footprint / glossy_scale).max(self.floor(footprint))
    }

    /// The whole rule for a record with `bands` bands (0: the irradiance
    /// cache, no glossy scale) at a pixel footprint.
    pub fn radius(
        &self,
        distances: (f32, f32),
        limit: impl FnOnce(&mut f32) -> u64,
        bands: usize,
        footprint: f32,
    ) -> ValidityRadius {
        let (geometric, mut radius, gradient_limited) = self.limited(distances, limit);
        let scale = glossy_radius_scale(bands);
        radius /= scale;
        let r_min = self.floor(footprint);
        let mut gradient_scale = None;
        if radius < r_min {
            gradient_scale = Some((radius / r_min).max(0.0));
            radius = r_min;
        }
        ValidityRadius {
            radius: radius.min(self.ceiling(footprint, scale)),
            geometric,
            gradient_scale,
            gradient_limited,
        }
    }

    /// How far a lookup extrapolates an n-band record gathered with
    /// gradient-limited radius `limited`, on average: half its radius after
    /// the glossy scale and the ceiling. Below the floor the rule raises R
    /// but scales the gradients down by the same factor, so the extrapolated
    /// change is that of the unraised radius (the band pilot's offset).
    pub fn mean_extrapolation(&self, limited: f32, bands: usize, footprint: f32) -> f32 {
        let scale = glossy_radius_scale(bands);
        0.5 * (limited / scale).min(self.ceiling(footprint, scale))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule() -> RadiusRule {
        RadiusRule {
            harmonic: false,
            gradient_limiting: true,
            quality: 1.0,
            min_radius_pixels: 1.5,
            max_radius_pixels: 20.0,
        }
    }

    /// Each step of the rule on hand-computed cases.
    #[test]
    fn steps_apply_in_order() {
        let r = rule();
        // ½ min distance, no limit, inside the clamp range (footprint 0.01:
        // floor 0.015, ceiling 0.2).
        let v = r.radius((0.2, 1.0), |_| 0, 0, 0.01);
        assert_eq!((v.radius, v.geometric, v.gradient_scale), (0.1, 0.1, None));
        assert_eq!(r.mean_extrapolation(0.1, 0, 0.01), 0.05);
        // The gradient bound shrinks it, then the floor raises it and scales
        // the gradients by 0.005 / 0.015.
        let v = r.radius(
            (0.2, 1.0),
            |radius| {
                *radius = 0.005;
                1
            },
            0,
            0.01,
        );
        assert!((v.radius - 0.015).abs() < 1e-6, "{}", v.radius);
        assert!((v.gradient_scale.unwrap() - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(v.gradient_limited, 1);
        // 8 bands: the glossy scale √4 = 2 halves R and the ceiling.
        // (Products of f32 footprints round: compare to 1e-6.)
        let v = r.radius((0.6, 1.0), |_| 0, 8, 0.01);
        assert!((v.radius - 0.1).abs() < 1e-6, "{}", v.radius);
        // The ceiling never undercuts the floor (κ = 20: floor 0.3 > 0.2).
        let high = RadiusRule { quality: 20.0, ..r };
        let v = high.radius((10.0, 1.0), |_| 0, 0, 0.01);
        assert!((v.radius - 0.3).abs() < 1e-6, "{}", v.radius);
    }
}
