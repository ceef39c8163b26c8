//! Math infrastructure: orthonormal frames, sampling warps, discrete
//! distributions and the deterministic per-pixel sample streams.
//!
//! Conventions: glam types throughout; angles in radians; pdfs per steradian
//! unless the name says otherwise (`_area`, `_discrete`). Warps come in trios
//! `sample_x` / `x_pdf` / `invert_x` where an inverse is useful.

pub mod distribution;
pub mod frame;
pub mod sampler;
pub mod sampling;

pub use distribution::{Distribution1D, Distribution2D};
pub use frame::Frame;
pub use sampler::Sampler;

/// π/4, π/2, 1/π and 1/(2π) as f32.
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
/// 1 / (2π).
pub const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
/// 1 / (4π).
pub const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Veach's power heuristic with β = 2 (Veach 1997, eq. 9.13), for one sample of
/// each of two strategies with pdfs `a` (the one taken) and `b`.
#[inline]
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2.is_infinite() {
        return 1.0;
    }
    if a2 + b2 == 0.0 {
        0.0
    } else {
        a2 / (a2 + b2)
    }
}
