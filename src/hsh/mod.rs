//! Hemispherical harmonics (HSH): basis, projection, reconstruction and
//! rotation between the local frames of radiance-cache records.
//!
//! # References
//! - P. Gautron, J. Křivánek, S. Pattanaik, K. Bouatouch, "A Novel Hemispherical
//!   Basis for Accurate and Efficient Rendering", Eurographics Symposium on
//!   Rendering (EGSR) 2004, §3: the basis H_l^m built from shifted associated
//!   Legendre functions, its normalisation K_l^m, projection and
//!   reconstruction.
//! - J. Křivánek, P. Gautron, S. Pattanaik, K. Bouatouch, "Radiance Caching
//!   for Efficient Global Illumination Computation", IEEE TVCG 11(5), 2005:
//!   HSH records moved between frames by a rotation Rz·Ry·Rz whose tilt part
//!   is precomputed (they linearise it in β; here it is tabulated exactly).
//! - J. Ivanic, K. Ruedenberg, "Rotation Matrices for Real Spherical Harmonics.
//!   Direct Determination by Recursion", J. Phys. Chem. 100(15), 1996, Tables
//!   1–2, with the "Additions and Corrections", J. Phys. Chem. A 102(45), 1998:
//!   the exact SH rotation of the test oracle ([`sh_oracle`]).
//! - R. Green, "Spherical Harmonic Lighting: The Gritty Details", GDC 2003:
//!   the associated Legendre recurrence (P_m^m, P_{m+1}^m, P_l^m) used by
//!   [`basis::eval_recurrence`].
//! - P.-P. Sloan, "Efficient Spherical Harmonic Evaluation", JCGT 2(2), 2013:
//!   the trigonometry-free Cartesian evaluation that the fast path adapts to
//!   the shifted argument.
//! - W. H. Press, S. A. Teukolsky, W. T. Vetterling, B. P. Flannery,
//!   "Numerical Recipes", 3rd ed., Cambridge University Press 2007, §4.6:
//!   Gauss–Legendre nodes by Newton's method on P_N ([`quadrature`]).
//!
//! # Conventions
//! - **Frame.** Local shading frame, z = normal; directions point away from
//!   the surface; θ ∈ [0, π/2] from +z, φ from +x towards +y.
//! - **Index.** Band `l` = 0..n−1, order `m` = −l..l, index `i = l² + l + m`
//!   ([`index`], [`band_and_order`]); `n` bands = n² coefficients per colour
//!   channel ([`Coefficients`]).
//! - **Basis.** Shifted associated Legendre `P̃_l^m(cos θ) = P_l^m(2 cos θ − 1)`,
//!   `K_l^m = sqrt((2l+1)/(2π) · (l−|m|)!/(l+|m|)!)` (2π: hemisphere),
//!   `H_l^m = √2 K cos(mφ) P̃_l^m` (m > 0), `K P̃_l^0` (m = 0),
//!   `√2 K sin(|m|φ) P̃_l^|m|` (m < 0); orthonormal over the hemisphere.
//! - **Phase.** The Condon–Shortley phase (−1)^m is **included** in P_l^m
//!   (P_1^1(x) = −√(1−x²), as in Gautron et al. 2004 via Green 2003, and as in
//!   scipy's `lpmv`). So H_1^1 is negative for φ = 0. The same phase is used by
//!   the basis, the tilt tables, the SH oracle (whose rotation is computed
//!   without the phase and conjugated by diag((−1)^m)) and must be used by the
//!   BRDF tables ([`basis`] is the only evaluator: use it).
//! - **Rotation** ([`rotation`]): *active* rotation of the function,
//!   `(R f)(ω) = f(R⁻¹ ω)`, with `R = Rz(α)·Ry(β)·Rz(γ)` (ZYZ Euler angles,
//!   right-handed, counter-clockwise for positive angles seen from the axis
//!   tip). `Ry(β)` takes +z towards +x. For two frames, R is the rotation that
//!   expresses a direction given in the *source* frame's local coordinates in
//!   the *target* frame's local coordinates, so rotating a record's
//!   coefficients by R gives the coefficients of the same radiance in the
//!   target frame; β ∈ [0, π] is the angle between the two normals.
//! - **Storage.** [`Coefficients<N2>`] holds `N2 = n²` f32 values on the stack
//!   (n = 1..=10, checked at compile time); the aliases [`Hsh2`]..[`Hsh10`] name
//!   the supported band counts. A run-time band count is mapped to a type once,
//!   at the top, with [`with_band_count!`](crate::with_band_count). The f64
//!   tools (quadrature, tables, reports, tests) use slices of length ≥ n².
//!
//! # Caveats
//! - Below the horizon the basis is not defined: evaluators clamp cos θ to
//!   [0, 1]; the tilt tables treat radiance from below the source horizon as
//!   zero (the "zero-extended" basis).
//! - A tilt is not closed on the hemisphere: rotated coefficients lose the
//!   lune that comes from below the old horizon and truncation mixes bands, so
//!   rotation is exact only up to the band limit (see
//!   [`accuracy::accuracy_report`] for measured figures).
//! - Truncated peaky lobes ring and go negative: clamp shaded radiance at 0.
//! - Section numbers of the papers are cited; equation numbers were not
//!   checked against the published PDFs and are left out.

pub mod accuracy;
pub mod basis;
pub mod projection;
pub mod quadrature;
pub mod rotation;
pub mod sh_oracle;

pub use accuracy::{accuracy_report, AccuracyReport};
pub use projection::{project, project_strata, stratum_direction, StrataProjector};
pub use rotation::{rotate, rotate_rgb, rotation_between, EulerZyz, Rotation};

use crate::color::Rgb;
use glam::Vec3;

/// Largest supported band count (n² = 100 coefficients per channel).
pub const MAX_BANDS: usize = 10;
/// Coefficients per channel at [`MAX_BANDS`].
pub const MAX_COEFFICIENTS: usize = MAX_BANDS * MAX_BANDS;

/// Errors of the HSH tools.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HshError {
    /// A band count outside the supported range.
    #[error("--bands {0}: the HSH tools support 2..=10 bands")]
    BandsOutOfRange(usize),
}

/// Index `i = l² + l + m` of band `l`, order `m` (|m| ≤ l).
#[inline]
pub const fn index(l: usize, m: i32) -> usize {
    debug_assert!(m.unsigned_abs() as usize <= l);
    (l * l + l).wrapping_add_signed(m as isize)
}

/// Inverse of [`index`]: `(l, m)` of coefficient `i`.
#[inline]
pub const fn band_and_order(i: usize) -> (usize, i32) {
    let l = isqrt(i);
    (l, i as i32 - (l * l + l) as i32)
}

/// ⌊√v⌋ for small integers (const).
const fn isqrt(v: usize) -> usize {
    let mut l = 0;
    while (l + 1) * (l + 1) <= v {
        l += 1;
    }
    l
}

/// Band count `n` of `n2 = n²` coefficients; fails (at compile time when used
/// in a constant) unless `n2` is a perfect square with 1 ≤ n ≤ [`MAX_BANDS`].
pub const fn bands_of(n2: usize) -> usize {
    let n = isqrt(n2);
    assert!(
        n * n == n2 && n >= 1 && n <= MAX_BANDS,
        "HSH coefficient count must be n² with 1 <= n <= 10"
    );
    n
}

/// One channel of HSH coefficients for `n = √N2` bands, on the stack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients<const N2: usize>(pub [f32; N2]);

/// 2 bands (4 coefficients).
pub type Hsh2 = Coefficients<4>;
/// 3 bands (9 coefficients).
pub type Hsh3 = Coefficients<9>;
/// 4 bands (16 coefficients).
pub type Hsh4 = Coefficients<16>;
/// 5 bands (25 coefficients).
pub type Hsh5 = Coefficients<25>;
/// 6 bands (36 coefficients).
pub type Hsh6 = Coefficients<36>;
/// 7 bands (49 coefficients).
pub type Hsh7 = Coefficients<49>;
/// 8 bands (64 coefficients).
pub type Hsh8 = Coefficients<64>;
/// 9 bands (81 coefficients).
pub type Hsh9 = Coefficients<81>;
/// 10 bands (100 coefficients).
pub type Hsh10 = Coefficients<100>;

impl<const N2: usize> Default for Coefficients<N2> {
    fn default() -> Self {
        Coefficients([0.0; N2])
    }
}

impl<const N2: usize> Coefficients<N2> {
    /// Band count n (N2 = n²); a compile-time error for unsupported N2.
    pub const BANDS: usize = bands_of(N2);

    /// All coefficients zero.
    #[inline]
    pub fn zero() -> Self {
        Coefficients([0.0; N2])
    }

    /// Reconstruction `Σ_i λ_i H_i(ω)` at a unit direction of the upper
    /// hemisphere (local frame); cos θ is clamped to [0, 1].
    #[inline]
    pub fn eval(&self, direction: Vec3) -> f32 {
        let h = basis::eval_basis::<N2>(direction);
        self.0.iter().zip(h.iter()).map(|(c, b)| c * b).sum()
    }
}

/// Three channels (linear Rec.709 RGB) of HSH coefficients: one radiance record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RgbCoefficients<const N2: usize> {
    /// Red, green, blue coefficient vectors.
    pub channels: [Coefficients<N2>; 3],
}

impl<const N2: usize> Default for RgbCoefficients<N2> {
    fn default() -> Self {
        RgbCoefficients {
            channels: [Coefficients::zero(); 3],
        }
    }
}

impl<const N2: usize> RgbCoefficients<N2> {
    /// Band count n (N2 = n²).
    pub const BANDS: usize = bands_of(N2);

    /// Reconstructed RGB radiance at a unit direction of the upper hemisphere.
    #[inline]
    pub fn eval(&self, direction: Vec3) -> Rgb {
        let h = basis::eval_basis::<N2>(direction);
        let mut out = [0.0f32; 3];
        for (o, c) in out.iter_mut().zip(self.channels.iter()) {
            *o = c.0.iter().zip(h.iter()).map(|(c, b)| c * b).sum();
        }
        Rgb::from_array(out)
    }
}

/// Map a run-time band count to its coefficient count as a `const` and
/// evaluate an expression generic over it, once, at the top of a computation
/// (ARCHITECTURE.md: "dispatch happens once").
///
/// `with_band_count!(n, N2 => expr)` evaluates `Some(expr)` with a `const N2:
/// usize = n²` in scope for n in 2..=10, and `None` otherwise.
///
/// ```
/// use radcache::hsh::Coefficients;
/// let bands = 6;
/// let count = radcache::with_band_count!(bands, N2 => Coefficients::<N2>::BANDS);
/// assert_eq!(count, Some(6));
/// ```
#[macro_export]
macro_rules! with_band_count {
    ($bands:expr, $n2:ident => $body:expr) => {
        match $bands {
            2 => {
                const $n2: usize = 4;
                Some($body)
            }
            3 => {
                const $n2: usize = 9;
                Some($body)
            }
            4 => {
                const $n2: usize = 16;
                Some($body)
            }
            5 => {
                const $n2: usize = 25;
                Some($body)
            }
            6 => {
                const $n2: usize = 36;
                Some($body)
            }
            7 => {
                const $n2: usize = 49;
                Some($body)
            }
            8 => {
                const $n2: usize = 64;
                Some($body)
            }
            9 => {
                const $n2: usize = 81;
                Some($body)
            }
            10 => {
                const $n2: usize = 100;
                Some($body)
            }
            _ => None,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsh_index_round_trip() {
        let mut i = 0;
        for l in 0..MAX_BANDS {
            for m in -(l as i32)..=(l as i32) {
                assert_eq!(index(l, m), i);
                assert_eq!(band_and_order(i), (l, m));
                i += 1;
            }
        }
        assert_eq!(i, MAX_COEFFICIENTS);
        assert_eq!(bands_of(36), 6);
        assert_eq!(Hsh10::BANDS, 10);
    }

    #[test]
    fn hsh_band_dispatch() {
        for n in 2..=10 {
            assert_eq!(with_band_count!(n, N2 => N2), Some(n * n));
        }
        assert_eq!(with_band_count!(11usize, N2 => N2), None);
    }
}
