//! Named render counters (pbrt-v4 `STAT_COUNTER` style), kept per tile and
//! merged in tile order, so totals are deterministic.

use serde::Serialize;

/// Counters of one render (or one tile of it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Closest-hit rays: camera rays plus every bounce ray.
    pub rays: u64,
    /// Camera rays (one per pixel sample).
    pub camera_rays: u64,
    /// Occlusion (shadow) rays for next-event estimation.
    pub shadow_rays: u64,
    /// Camera paths traced (pixels × spp).
    pub samples: u64,
    /// Path samples whose radiance was NaN or infinite; dropped from the image.
    pub nonfinite_samples: u64,
    /// Paths ended by Russian roulette.
    pub russian_roulette_kills: u64,
}

impl Counters {
    /// Add another set of counters into this one.
    pub fn merge(&mut self, o: &Counters) {
        self.rays += o.rays;
        self.camera_rays += o.camera_rays;
        self.shadow_rays += o.shadow_rays;
        self.samples += o.samples;
        self.nonfinite_samples += o.nonfinite_samples;
        self.russian_roulette_kills += o.russian_roulette_kills;
    }
}

/// The process's peak resident set size in bytes (Linux `VmHWM` in
/// `/proc/self/status`); `None` where the kernel does not say.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
