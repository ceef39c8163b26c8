//! Render settings and their defaults — the one place each default lives; the
//! CLI help and the README quote these constants.

use crate::integrators::IntegratorKind;

/// Default image width in pixels (the reference scenes are 256 × 256).
pub const DEFAULT_WIDTH: usize = 256;
/// Default samples per pixel.
pub const DEFAULT_SPP: u32 = 64;
/// Default maximum path depth, counted like Mitsuba 3: the number of path
/// segments including the camera ray, so 8 = camera ray + at most 7 bounces
/// (1 = directly visible emitters only, 2 = direct lighting).
pub const DEFAULT_MAX_DEPTH: u32 = 8;
/// Path depth (in segments) from which Russian roulette may end paths
/// (Mitsuba 3's `rr_depth` default).
pub const DEFAULT_RR_DEPTH: u32 = 5;
/// Default seed.
pub const DEFAULT_SEED: u64 = 0;
/// Largest accepted image side in pixels.
pub const MAX_RESOLUTION: usize = 16_384;
/// Largest accepted samples per pixel.
pub const MAX_SPP: u32 = 1 << 24;
/// Largest accepted max depth.
pub const MAX_DEPTH_LIMIT: u32 = 1024;
/// Side of the square render tiles in pixels.
pub const TILE_SIZE: usize = 16;

/// Everything that decides a render's pixels (besides the scene).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: usize,
    pub height: usize,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: u32,
    pub rr_depth: u32,
    pub integrator: IntegratorKind,
    /// Worker threads (None: all cores). Never changes the image.
    pub threads: Option<usize>,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            width: DEFAULT_WIDTH,
            height: DEFAULT_WIDTH,
            spp: DEFAULT_SPP,
            seed: DEFAULT_SEED,
            max_depth: DEFAULT_MAX_DEPTH,
            rr_depth: DEFAULT_RR_DEPTH,
            integrator: IntegratorKind::Path,
            threads: None,
        }
    }
}

impl RenderSettings {
    /// Check ranges; the message names the offending option.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0
            || self.height == 0
            || self.width > MAX_RESOLUTION
            || self.height > MAX_RESOLUTION
        {
            return Err(format!(
                "resolution {}x{} out of range: each side must be 1..={MAX_RESOLUTION}",
                self.width, self.height
            ));
        }
        if self.spp == 0 || self.spp > MAX_SPP {
            return Err(format!("--spp {} out of range 1..={MAX_SPP}", self.spp));
        }
        if self.max_depth == 0 || self.max_depth > MAX_DEPTH_LIMIT {
            return Err(format!(
                "--max-depth {} out of range 1..={MAX_DEPTH_LIMIT}",
                self.max_depth
            ));
        }
        if self.threads == Some(0) || self.threads.is_some_and(|t| t > 1024) {
            return Err("--threads must be 1..=1024".to_string());
        }
        Ok(())
    }
}
