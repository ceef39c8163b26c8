//! Per-pixel accumulation with a 1-pixel box filter: the mean of the pixel's
//! samples and the variance of that mean (for statistical tests and
//! convergence reports).

use glam::DVec3;

use crate::color::Rgb;

/// Running sums of one pixel's samples, in f64.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelAccumulator {
    sum: DVec3,
    sum_sq: DVec3,
    count: u32,
}

impl PixelAccumulator {
    /// Add one finite sample.
    #[inline]
    pub fn add(&mut self, v: Rgb) {
        let v = v.as_dvec3();
        self.sum += v;
        self.sum_sq += v * v;
        self.count += 1;
    }

    /// Count a sample that was dropped (non-finite) as a zero: the estimator
    /// stays the mean over all spp (pbrt-v4 zeroes such samples likewise).
    #[inline]
    pub fn add_zero(&mut self) {
        self.count += 1;
    }

    /// Mean of the samples.
    #[inline]
    pub fn mean(&self) -> Rgb {
        if self.count == 0 {
            return Rgb::ZERO;
        }
        (self.sum / self.count as f64).as_vec3()
    }

    /// Unbiased estimate of the variance of the mean, per channel.
    #[inline]
    pub fn variance_of_mean(&self) -> Rgb {
        if self.count < 2 {
            return Rgb::ZERO;
        }
        let n = self.count as f64;
        let mean = self.sum / n;
        let var = ((self.sum_sq - mean * mean * n) / (n - 1.0)).max(DVec3::ZERO);
        (var / n).as_vec3()
    }
}
