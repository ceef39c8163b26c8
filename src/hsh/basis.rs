//! Evaluation of all HSH basis functions H_i(ω), i < n², at one direction.
//!
//! Two independent evaluators (Gautron et al. 2004, §3; conventions in the
//! [module header](super)):
//! - [`eval_basis_fast`] (and its wrappers [`eval_basis`], [`eval_basis_f64`]):
//!   the fast path. Band count fixed at compile time (the loops unroll),
//!   no trigonometry and one square root: with t = 2 cos θ − 1,
//!   √(1 − t²) = 2√(z(1−z)), and `w = √(z/(1+z))·(x + i y)` has modulus
//!   √(z(1−z)) and argument φ, so `cos(mφ)·(1−t²)^{m/2} = 2^m Re(w^m)` (the
//!   Cartesian form of Sloan 2013, §2, shifted). The Legendre part runs the
//!   normalised three-term recurrence
//!   `N_l^m = a_l^m t N_{l−1}^m − b_l^m N_{l−2}^m`,
//!   `a = √((4l²−1)/(l²−m²))`, `b = √((2l+1)/(2l−3) · ((l−1)²−m²)/(l²−m²))`,
//!   `N_{m+1}^m = √(2m+3) t N_m^m`, whose coefficients are `const` tables.
//! - [`eval_recurrence`]: the general textbook recurrence on unnormalised
//!   P_l^m (Green 2003, "Evaluating Legendre polynomials": P_m^m =
//!   (−1)^m (2m−1)!! (1−t²)^{m/2}, P_{m+1}^m = t (2m+1) P_m^m,
//!   (l−m) P_l^m = t (2l−1) P_{l−1}^m − (l+m−1) P_{l−2}^m), then K_l^m from
//!   factorial ratios and cos/sin(mφ) from φ = atan2(y, x). Run-time band
//!   count; the reference the fast path is tested against.
//!
//! Both are generic over [`Real`] (f32 and f64) and allocate nothing.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use glam::{DVec3, Vec3};

use super::{Coefficients, MAX_BANDS};

/// The floating-point types the evaluators run in: f32 (renderer) and f64
/// (tables, quadrature, reports).
pub trait Real:
    Copy
    + PartialOrd
    + Debug
    + Default
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Conversion (rounding to nearest for f32).
    fn from_f64(v: f64) -> Self;
    /// Widening conversion.
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// (sin, cos).
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x).
    fn atan2(self, x: Self) -> Self;
}

macro_rules! impl_real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                <$t>::sin_cos(self)
            }
            #[inline(always)]
            fn atan2(self, x: Self) -> Self {
                <$t>::atan2(self, x)
            }
        }
    };
}
impl_real!(f32);
impl_real!(f64);

/// cos θ clamped to [0, 1] (NaN → 0): the basis is defined on the upper
/// hemisphere only.
#[inline(always)]
fn clamp_unit<R: Real>(z: R) -> R {
    if z > R::ONE {
        R::ONE
    } else if z >= R::ZERO {
        z
    } else {
        R::ZERO
    }
}

/// √x by Newton's method from above, usable in `const` tables; exact to
/// within one ulp of `f64::sqrt` (tested).
pub(crate) const fn sqrt_const(x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let mut r = if x > 1.0 { x } else { 1.0 };
    let mut i = 0;
    while i < 200 {
        let next = 0.5 * (r + x / r);
        if next >= r {
            break;
        }
        r = next;
        i += 1;
    }
    r
}

/// Recurrence coefficients of the fast path (see the module doc).
struct FastTable {
    /// a_l^m, l ≥ m + 1.
    a: [[f64; MAX_BANDS]; MAX_BANDS],
    /// b_l^m, l ≥ m + 2.
    b: [[f64; MAX_BANDS]; MAX_BANDS],
    /// N_m^m / (1−t²)^{m/2} · 2^m, times √2 for m > 0 (the real-basis factor).
    diag: [f64; MAX_BANDS],
}

const fn fast_table() -> FastTable {
    let mut a = [[0.0; MAX_BANDS]; MAX_BANDS];
    let mut b = [[0.0; MAX_BANDS]; MAX_BANDS];
    let mut diag = [0.0; MAX_BANDS];
    // N_0^0 = K_0^0 = 1/√(2π); N_m^m = −2 √((2m+1)/(2m)) N_{m−1}^{m−1} (the
    // factor 2 is the 2^m of √(1−t²) = 2√(z(1−z)), the sign the
    // Condon–Shortley phase of (−1)^m (2m−1)!!).
    let mut c = 1.0 / sqrt_const(2.0 * std::f64::consts::PI);
    let mut m = 0;
    while m < MAX_BANDS {
        if m > 0 {
            let mf = m as f64;
            c *= -2.0 * sqrt_const((2.0 * mf + 1.0) / (2.0 * mf));
        }
        diag[m] = if m > 0 {
            c * std::f64::consts::SQRT_2
        } else {
            c
        };
        let mut l = m + 1;
        while l < MAX_BANDS {
            let (lf, mf) = (l as f64, m as f64);
            a[l][m] = sqrt_const((4.0 * lf * lf - 1.0) / (lf * lf - mf * mf));
            if l >= m + 2 {
                b[l][m] = sqrt_const(
                    (2.0 * lf + 1.0) / (2.0 * lf - 3.0) * ((lf - 1.0) * (lf - 1.0) - mf * mf)
                        / (lf * lf - mf * mf),
                );
            }
            l += 1;
        }
        m += 1;
    }
    FastTable { a, b, diag }
}

const FAST: FastTable = fast_table();

/// All n² = N2 basis values at the direction (x, y, z) (unit length, local
/// frame; z clamped to [0, 1]): the fast path.
#[inline]
pub fn eval_basis_fast<R: Real, const N2: usize>(x: R, y: R, z: R) -> [R; N2] {
    let n = Coefficients::<N2>::BANDS;
    let mut out = [R::ZERO; N2];
    let z = clamp_unit(z);
    let t = R::from_f64(2.0) * z - R::ONE;
    // w = √(z/(1+z)) (x + i y): |w| = √(z(1−z)), arg w = φ.
    let q = (z / (R::ONE + z)).sqrt();
    let (wr, wi) = (q * x, q * y);
    // (cr, ci) = w^m.
    let (mut cr, mut ci) = (R::ONE, R::ZERO);
    for m in 0..n {
        // p = N_l^m (times √2 for m > 0), p_prev = N_{l−1}^m.
        let (mut p_prev, mut p) = (R::ZERO, R::from_f64(FAST.diag[m]));
        for l in m..n {
            if l > m {
                // b_l^m = 0 for l = m + 1, where p_prev = 0 as well.
                (p_prev, p) = (
                    p,
                    R::from_f64(FAST.a[l][m]) * t * p - R::from_f64(FAST.b[l][m]) * p_prev,
                );
            }
            let centre = l * l + l;
            if m == 0 {
                out[centre] = p;
            } else {
                out[centre + m] = p * cr;
                out[centre - m] = p * ci;
            }
        }
        (cr, ci) = (cr * wr - ci * wi, cr * wi + ci * wr);
    }
    out
}

/// All basis values in f32 at a unit direction of the local frame (fast path).
#[inline]
pub fn eval_basis<const N2: usize>(direction: Vec3) -> [f32; N2] {
    eval_basis_fast::<f32, N2>(direction.x, direction.y, direction.z)
}

/// All basis values in f64 at a unit direction of the local frame (fast path).
#[inline]
pub fn eval_basis_f64<const N2: usize>(direction: DVec3) -> [f64; N2] {
    eval_basis_fast::<f64, N2>(direction.x, direction.y, direction.z)
}

/// The basis extended by zero below the horizon (z < 0): the functions the
/// tilt operator acts on (ARCHITECTURE.md, "Rotation").
#[inline]
pub fn eval_basis_zero_extended_f64<const N2: usize>(direction: DVec3) -> [f64; N2] {
    if direction.z < 0.0 {
        [0.0; N2]
    } else {
        eval_basis_f64::<N2>(direction)
    }
}

/// Normalisation `K_l^m = √((2l+1)/(2π) · (l−|m|)!/(l+|m|)!)` (Gautron et al.
/// 2004, §3), without the √2 of the real basis.
pub fn normalization(l: usize, m: i32) -> f64 {
    let m = m.unsigned_abs() as usize;
    debug_assert!(m <= l);
    // (l−m)!/(l+m)! = 1 / ((l−m+1) · … · (l+m)).
    let ratio = ((l - m + 1)..=(l + m)).fold(1.0f64, |r, k| r / k as f64);
    ((2 * l + 1) as f64 / (2.0 * std::f64::consts::PI) * ratio).sqrt()
}

/// All `bands²` basis values at the direction (x, y, z) by the general
/// recurrence (see the module doc), written to `out[..bands²]`.
///
/// # Panics
/// If `bands` > [`MAX_BANDS`] or `out` is shorter than bands².
pub fn eval_recurrence<R: Real>(bands: usize, x: R, y: R, z: R, out: &mut [R]) {
    assert!(bands <= MAX_BANDS && out.len() >= bands * bands);
    let z = clamp_unit(z);
    let t = R::from_f64(2.0) * z - R::ONE;
    let st = ((R::ONE - t) * (R::ONE + t)).sqrt();
    let phi = y.atan2(x);
    let sqrt2 = R::from_f64(std::f64::consts::SQRT_2);
    // P_m^m = (−1)^m (2m−1)!! (1−t²)^{m/2}, updated from m−1 to m.
    let mut p_mm = R::ONE;
    for m in 0..bands {
        if m > 0 {
            p_mm = -(R::from_f64((2 * m - 1) as f64)) * st * p_mm;
        }
        let (sin_m, cos_m) = (R::from_f64(m as f64) * phi).sin_cos();
        let (mut p_prev, mut p) = (R::ZERO, p_mm);
        for l in m..bands {
            if l == m + 1 {
                (p_prev, p) = (p, t * R::from_f64((2 * m + 1) as f64) * p);
            } else if l > m + 1 {
                let next = (t * R::from_f64((2 * l - 1) as f64) * p
                    - R::from_f64((l + m - 1) as f64) * p_prev)
                    / R::from_f64((l - m) as f64);
                (p_prev, p) = (p, next);
            }
            let k = R::from_f64(normalization(l, m as i32));
            let centre = l * l + l;
            if m == 0 {
                out[centre] = k * p;
            } else {
                out[centre + m] = sqrt2 * k * p * cos_m;
                out[centre - m] = sqrt2 * k * p * sin_m;
            }
        }
    }
}

/// Reconstruction `Σ_{i < bands²} λ_i H_i(ω)` in f64 at a unit direction.
pub fn reconstruct_f64(bands: usize, coefficients: &[f64], direction: DVec3) -> f64 {
    let h = eval_basis_f64::<{ MAX_BANDS * MAX_BANDS }>(direction);
    coefficients[..bands * bands]
        .iter()
        .zip(h.iter())
        .map(|(c, b)| c * b)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hsh::MAX_COEFFICIENTS;

    fn directions() -> Vec<DVec3> {
        let mut v = vec![DVec3::Z, DVec3::X, DVec3::Y, -DVec3::X];
        for i in 0..17 {
            for j in 0..13 {
                let z = (i as f64 + 0.37) / 17.0;
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.11) / 13.0;
                let r = (1.0 - z * z).sqrt();
                v.push(DVec3::new(r * phi.cos(), r * phi.sin(), z));
            }
        }
        v
    }

    #[test]
    fn hsh_sqrt_const_matches_std() {
        for v in [0.5, 1.0, 2.0, 3.0, 7.5, 123.0, 399.0, 1e-3] {
            let (a, b) = (sqrt_const(v), v.sqrt());
            // Newton from above stops at the first non-decrease: ≤ 1 ulp.
            assert!((a - b).abs() <= f64::EPSILON * b, "{v}: {a} vs {b}");
        }
    }

    #[test]
    fn hsh_fast_path_equals_recurrence() {
        let mut rec = [0.0f64; MAX_COEFFICIENTS];
        let mut rec32 = [0.0f32; MAX_COEFFICIENTS];
        for d in directions() {
            let fast = eval_basis_f64::<MAX_COEFFICIENTS>(d);
            eval_recurrence(10, d.x, d.y, d.z, &mut rec);
            let f = d.as_vec3();
            let fast32 = eval_basis::<MAX_COEFFICIENTS>(f);
            eval_recurrence(10, f.x, f.y, f.z, &mut rec32);
            for i in 0..MAX_COEFFICIENTS {
                // f64: both recurrences are stable for l < 10; round-off ~1e-14.
                assert!((fast[i] - rec[i]).abs() < 1e-12, "{d} {i}");
                // f32: ~10 ulps of values up to ~6 in magnitude.
                assert!((fast32[i] - fast[i] as f32).abs() < 2e-5, "{d} {i}");
                assert!((rec32[i] - fast[i] as f32).abs() < 2e-5, "{d} {i}");
            }
            // A smaller band count gives the leading entries.
            let small = eval_basis_f64::<36>(d);
            assert_eq!(&small[..], &fast[..36]);
        }
    }

    #[test]
    fn hsh_low_bands_closed_form() {
        // H_0^0 = 1/√(2π); H_1^0 = √(3/(2π)) (2z−1);
        // H_1^1 = −√2 √(3/(4π)) · 2√(z(1−z)) cos φ (Condon–Shortley phase).
        let d = DVec3::new(0.6 * 0.8, 0.6 * 0.6, 0.8);
        let h = eval_basis_f64::<4>(d);
        let pi = std::f64::consts::PI;
        assert!((h[0] - 1.0 / (2.0 * pi).sqrt()).abs() < 1e-15);
        assert!((h[2] - (3.0 / (2.0 * pi)).sqrt() * 0.6).abs() < 1e-15);
        let radial = 2.0 * (0.8f64 * 0.2).sqrt();
        let k11 = std::f64::consts::SQRT_2 * (3.0 / (4.0 * pi)).sqrt();
        assert!((h[3] + k11 * radial * 0.8).abs() < 1e-15);
        assert!((h[1] + k11 * radial * 0.6).abs() < 1e-15);
    }

    #[test]
    fn hsh_zero_extension_and_clamp() {
        let below = DVec3::new(0.6, 0.0, -0.8);
        assert!(eval_basis_zero_extended_f64::<9>(below)
            .iter()
            .all(|&v| v == 0.0));
        // The plain evaluator clamps z to 0: equal to the horizon value.
        let horizon = eval_basis_f64::<9>(DVec3::new(0.6, 0.0, 0.0));
        assert_eq!(eval_basis_f64::<9>(below), horizon);
    }
}
