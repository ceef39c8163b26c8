//! Rotation of HSH coefficient vectors between local frames: exact rotation
//! about z and a tabulated, exactly integrated tilt operator.
//!
//! # Convention
//! *Active* rotation of the function: `(R f)(ω) = f(R⁻¹ ω)`, and on
//! coefficients `λ' = M(R) λ` with `M(R)_ij = ∫_{Ω+} H_i(ω) · H̄_j(R⁻¹ ω) dω`,
//! H̄_j the basis extended by zero below the horizon (radiance from below the
//! old horizon is unknown and taken as zero). `R = Rz(α)·Ry(β)·Rz(γ)` (ZYZ
//! Euler angles, [`EulerZyz`]); since `M(R₁R₂) = M(R₁)M(R₂)` for the
//! z-rotations, the coefficients are turned by γ about z, tilted by β, then
//! turned by α: `M = Z(α)·T(β)·Z(γ)`. `Ry(β)` takes +z towards +x: after the
//! tilt the old normal is at θ = β, φ = 0. β ∈ [0, π] is the angle between
//! the normals; a negative β is mapped to (α + π, −β, γ − π).
//!
//! For two frames ([`rotation_between`]) R takes a direction in the source
//! frame's local coordinates to the target frame's local coordinates,
//! `R v = to.to_local(from.from_local(v))`, so rotating a record's
//! coefficients by R gives the same radiance expressed in the target frame.
//!
//! # Rotation about z
//! Exact: per band, each pair (λ_{l,m}, λ_{l,−m}), m > 0, turns by mα:
//! `λ'_{l,m} = λ_{l,m} cos mα − λ_{l,−m} sin mα`,
//! `λ'_{l,−m} = λ_{l,m} sin mα + λ_{l,−m} cos mα`
//! (from cos(m(φ−α)) and sin(m(φ−α))).
//!
//! # Tilt
//! `T(β)` is not closed on the hemisphere and mixes bands, so it is
//! tabulated: [`TiltTable`] holds T(β) exactly integrated at the
//! [`TILT_NODES`] angles β_k = β_max (a s + (1 − a) s²), s = k / K,
//! K = [`TILT_INTERVALS`] = 90, a = [`TILT_GRID_LINEAR`] = ¼, from 0 to
//! β_max = [`TILT_MAX_DEG`] = 45° ([`tilt_node`]): steps of 0.125° at β = 0
//! growing to 0.875° at 45°, all finer than 1°. T(β) is interpolated linearly
//! in β between the nodes. The grid is dense near 0 because T(β) is only C¹
//! there: the odd-m basis functions vanish like (cos θ)^{m/2} at the horizon,
//! so T(β) carries terms in β^{k/2} (e.g. β^{3/2}) whose second derivative
//! blows up at β = 0 (measured: the interpolation error of uniform 1° steps
//! grows roughly like β^{−1/2} towards 0); with this grid it is a fraction
//! of a per cent everywhere for n ≤ 10 (spectral norm; figures in
//! `docs/results.md` §7, from [`accuracy`](super::accuracy)). The operator of n < 10 bands is
//! the leading block of the 10-band one (the entries T_ij do not depend on
//! the truncation). Ry preserves the reflection y → −y, under which the m ≥ 0
//! ("cos") functions are even and the m < 0 ("sin") functions odd, so T(β)
//! is block diagonal: a 55 × 55 block on the m ≥ 0 coefficients and a 45 × 45
//! block on the m < 0 ones, stored in f32 (round-off 6e-8, far below the
//! interpolation error; 1.8 MB in all). Built once, lazily ([`tilt_table`], a
//! `OnceLock`; on scoped std threads, not rayon, so that a first call from
//! inside a rayon task cannot re-enter itself), shared read-only. Rotations
//! with β > 45° are refused ([`Rotation::new`] returns `None`) so the cache
//! can skip such records.
//!
//! ## Quadrature of T(β)
//! With the y axis as pole, ω = (sin ψ sin χ, cos ψ, sin ψ cos χ): then
//! `z = sin ψ cos χ` and the source-frame height `z' = (Ry(β)⁻¹ω)_z =
//! sin ψ cos(χ − β)`, so the overlap {z > 0, z' > 0} of the two hemispheres
//! is the rectangle χ ∈ (β − π/2, π/2) × ψ ∈ (0, π) and the source direction
//! is simply χ' = χ − β. The integrand is smooth inside, with (distance)^{m/2}
//! endpoint singularities on both horizons (odd m, see
//! [`basis`](super::basis)) and at the poles ±y. They are removed by the
//! substitutions χ = β/2 + (π − β)/2 · sin(πτ/2) (τ ∈ [−1, 1]) and
//! ψ = (π/2) s² on ψ ∈ [0, π/2] (the integrand is even in y), after which
//! Gauss–Legendre in (τ, s) converges exponentially. With the default
//! [`TiltQuadrature::DEFAULT`] (40 × 56 nodes) the entries agree with a rule
//! of twice the order to ≤ 2e-12 for n ≤ 10, i.e. to round-off (tested), and
//! with an independent brute-force quadrature in the target frame's (z, φ)
//! to 4e-11 (tested at β = 20°, n = 6).

use glam::{DMat3, DVec3};
use std::f64::consts::PI;
use std::sync::OnceLock;

use super::basis::eval_basis_f64;
use super::quadrature::gauss_legendre;
use super::{Coefficients, RgbCoefficients, MAX_BANDS, MAX_COEFFICIENTS};
use crate::math::Frame;

/// Largest tabulated tilt β_max in degrees; larger tilts are refused.
pub const TILT_MAX_DEG: f64 = 45.0;
/// Intervals K of the tilt grid.
pub const TILT_INTERVALS: usize = 90;
/// Table nodes: K + 1.
pub const TILT_NODES: usize = TILT_INTERVALS + 1;
/// Linear share a of the grid β_k = β_max (a s + (1 − a) s²), s = k/K.
pub const TILT_GRID_LINEAR: f64 = 0.25;

/// Tilt β_k of table node `k` ≤ K, radians.
#[inline]
pub fn tilt_node(k: usize) -> f64 {
    let s = k as f64 / TILT_INTERVALS as f64;
    TILT_MAX_DEG.to_radians() * (TILT_GRID_LINEAR * s + (1.0 - TILT_GRID_LINEAR) * s * s)
}

/// Table interval k (β_k ≤ β ≤ β_{k+1}) and fraction t ∈ [0, 1] with
/// β = β_k + t (β_{k+1} − β_k); `None` for β beyond β_max (+1e-6 rad of
/// slack), negative or not finite.
#[inline]
pub fn tilt_interval(beta: f64) -> Option<(usize, f32)> {
    let max = TILT_MAX_DEG.to_radians();
    if !(0.0..=max + 1e-6).contains(&beta) {
        return None;
    }
    // Invert β/β_max = a s + (1 − a) s² for s ∈ [0, 1].
    let (a, b) = (TILT_GRID_LINEAR, beta.min(max) / max);
    let s = (-a + (a * a + 4.0 * (1.0 - a) * b).sqrt()) / (2.0 * (1.0 - a));
    let mut k = ((s * TILT_INTERVALS as f64).floor() as usize).min(TILT_INTERVALS - 1);
    // Guard the floor against round-off at the nodes.
    if beta < tilt_node(k) && k > 0 {
        k -= 1;
    } else if k + 1 < TILT_INTERVALS && beta >= tilt_node(k + 1) {
        k += 1;
    }
    let (lo, hi) = (tilt_node(k), tilt_node(k + 1));
    let t = ((beta.min(max) - lo) / (hi - lo)).clamp(0.0, 1.0);
    Some((k, t as f32))
}
/// Size of the m ≥ 0 block at 10 bands: n(n+1)/2.
const EVEN_SIZE: usize = MAX_BANDS * (MAX_BANDS + 1) / 2;
/// Size of the m < 0 block at 10 bands: n(n−1)/2.
const ODD_SIZE: usize = MAX_BANDS * (MAX_BANDS - 1) / 2;

/// Coefficient indices of the m ≥ 0 block, l-major, m = 0..l: the first
/// n(n+1)/2 are those of n bands.
pub const EVEN_INDICES: [usize; EVEN_SIZE] = block_indices::<EVEN_SIZE>(true);
/// Coefficient indices of the m < 0 block, l-major, m = −1..−l.
pub const ODD_INDICES: [usize; ODD_SIZE] = block_indices::<ODD_SIZE>(false);

const fn block_indices<const K: usize>(even: bool) -> [usize; K] {
    let mut out = [0; K];
    let mut k = 0;
    let mut l = 0;
    while l < MAX_BANDS {
        let mut a = 0;
        while a <= l {
            if even {
                out[k] = l * l + l + a;
                k += 1;
            } else if a > 0 {
                out[k] = l * l + l - a;
                k += 1;
            }
            a += 1;
        }
        l += 1;
    }
    out
}

/// (m ≥ 0 block size, m < 0 block size) for n bands.
#[inline]
pub const fn block_sizes(bands: usize) -> (usize, usize) {
    (
        bands * (bands + 1) / 2,
        bands * (bands.saturating_sub(1)) / 2,
    )
}

/// ZYZ Euler angles (radians) of `R = Rz(α)·Ry(β)·Rz(γ)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EulerZyz {
    /// Last rotation about the (target) z axis.
    pub alpha: f32,
    /// Tilt about y, the angle between the normals, in [0, π].
    pub beta: f32,
    /// First rotation about the (source) z axis.
    pub gamma: f32,
}

impl EulerZyz {
    /// The rotation matrix Rz(α)·Ry(β)·Rz(γ).
    pub fn matrix(&self) -> DMat3 {
        DMat3::from_rotation_z(self.alpha as f64)
            * DMat3::from_rotation_y(self.beta as f64)
            * DMat3::from_rotation_z(self.gamma as f64)
    }

    /// Euler angles of a rotation matrix (column-major glam `DMat3`),
    /// β = atan2(√(R_xz² + R_yz²), R_zz) ∈ [0, π].
    ///
    /// α + γ is taken from the upper 2 × 2 block, `(1 + cos β)(cos, sin)(α+γ)
    /// = (R_xx + R_yy, R_yx − R_xy)`, which stays well conditioned as β → 0,
    /// and α from the z column, `sin β (cos α, sin α) = (R_xz, R_yz)`; so the
    /// noise of α at tiny β (ε / sin β) is cancelled by γ = (α+γ) − α and the
    /// composite rotation stays accurate to ε. For β > 120° γ comes from the
    /// z row, `sin β (−cos γ, sin γ) = (R_zx, R_zy)`.
    pub fn from_matrix(r: &DMat3) -> EulerZyz {
        // glam: r.col(j)[i] = R_ij.
        let e = |i: usize, j: usize| r.col(j)[i];
        let (rxz, ryz, rzz) = (e(0, 2), e(1, 2), e(2, 2));
        let sin_beta = (rxz * rxz + ryz * ryz).sqrt();
        let beta = sin_beta.atan2(rzz);
        let sum = (e(1, 0) - e(0, 1)).atan2(e(0, 0) + e(1, 1));
        let difference = (-(e(1, 0) + e(0, 1))).atan2(-(e(0, 0) - e(1, 1)));
        let (alpha, gamma) = if sin_beta > 1e-12 {
            let alpha = ryz.atan2(rxz);
            let gamma = if rzz > -0.5 {
                sum - alpha
            } else {
                e(2, 1).atan2(-e(2, 0))
            };
            (alpha, gamma)
        } else if rzz > 0.0 {
            (sum, 0.0)
        } else {
            (difference, 0.0)
        };
        EulerZyz {
            alpha: alpha as f32,
            beta: beta as f32,
            gamma: gamma as f32,
        }
    }
}

/// Euler angles of the rotation that takes directions in `from`'s local
/// coordinates to `to`'s local coordinates: `R_ij = to_i · from_j` for the
/// axes (t, b, n), computed in f64. Rotating a record's coefficients (stored
/// in `from`) by these angles expresses its radiance in `to`; β is the angle
/// between the normals.
pub fn rotation_between(from: &Frame, to: &Frame) -> EulerZyz {
    let to_local = |v: glam::Vec3| {
        let v = v.as_dvec3();
        DVec3::new(
            v.dot(to.t.as_dvec3()),
            v.dot(to.b.as_dvec3()),
            v.dot(to.n.as_dvec3()),
        )
    };
    let r = DMat3::from_cols(to_local(from.t), to_local(from.b), to_local(from.n));
    EulerZyz::from_matrix(&r)
}

/// (cos mα, sin mα) for m = 0..10, by complex multiplication in f64.
#[inline]
fn multiple_angles(alpha: f64) -> [(f64, f64); MAX_BANDS] {
    let (s, c) = alpha.sin_cos();
    let mut out = [(1.0, 0.0); MAX_BANDS];
    for m in 1..MAX_BANDS {
        let (cp, sp) = out[m - 1];
        out[m] = (cp * c - sp * s, cp * s + sp * c);
    }
    out
}

/// (cos mα, sin mα) of [`multiple_angles`] rounded to f32.
#[inline]
fn multiple_angles_f32(alpha: f64) -> [(f32, f32); MAX_BANDS] {
    multiple_angles(alpha).map(|(c, s)| (c as f32, s as f32))
}

#[inline]
fn rotate_z_pairs(bands: usize, c: &mut [f32], angles: &[(f32, f32); MAX_BANDS]) {
    for l in 1..bands {
        let centre = l * l + l;
        for (m, &(cm, sm)) in angles.iter().enumerate().take(l + 1).skip(1) {
            let (p, q) = (c[centre + m], c[centre - m]);
            c[centre + m] = p * cm - q * sm;
            c[centre - m] = p * sm + q * cm;
        }
    }
}

/// Rotate the coefficients about z by `alpha` (active, exact).
pub fn rotate_z<const N2: usize>(coefficients: &mut Coefficients<N2>, alpha: f32) {
    let angles = multiple_angles_f32(alpha as f64);
    rotate_z_pairs(Coefficients::<N2>::BANDS, &mut coefficients.0, &angles);
}

/// Rotate the three channels about z by the angle α with (cos α, sin α) =
/// (`cos`, `sin`) (a unit vector; no trigonometry): the multiple angles by
/// complex multiplication up to the band count, shared by the channels.
#[inline]
pub fn rotate_z_rgb_cs<const N2: usize>(c: &mut RgbCoefficients<N2>, cos: f32, sin: f32) {
    let bands = Coefficients::<N2>::BANDS;
    let mut angles = [(1.0f32, 0.0f32); MAX_BANDS];
    for m in 1..bands {
        let (cp, sp) = angles[m - 1];
        angles[m] = (cp * cos - sp * sin, cp * sin + sp * cos);
    }
    for ch in &mut c.channels {
        rotate_z_pairs(bands, &mut ch.0, &angles);
    }
}

/// Rotate `coefficients[..bands²]` about z by `alpha` in f64 (active, exact).
pub fn rotate_z_f64(bands: usize, coefficients: &mut [f64], alpha: f64) {
    let angles = multiple_angles(alpha);
    for l in 1..bands {
        let centre = l * l + l;
        for (m, &(cm, sm)) in angles.iter().enumerate().take(l + 1).skip(1) {
            let (p, q) = (coefficients[centre + m], coefficients[centre - m]);
            coefficients[centre + m] = p * cm - q * sm;
            coefficients[centre - m] = p * sm + q * cm;
        }
    }
}

/// Node counts of the tilt quadrature (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TiltQuadrature {
    /// Gauss–Legendre nodes in s (ψ = (π/2) s², half of the ψ range).
    pub psi_count: usize,
    /// Gauss–Legendre nodes in τ (χ over the overlap of the hemispheres).
    pub chi_count: usize,
}

impl TiltQuadrature {
    /// The order used for the table: converged to round-off (≤ 2e-12) for 10 bands.
    pub const DEFAULT: TiltQuadrature = TiltQuadrature {
        psi_count: 40,
        chi_count: 56,
    };
}

/// The tilt operator T(β) of `bands` bands in f64: its two blocks (row-major,
/// rows = target coefficients, columns = source coefficients).
#[derive(Clone, Debug, PartialEq)]
pub struct TiltOperator {
    /// Band count.
    pub bands: usize,
    /// m ≥ 0 block over [`EVEN_INDICES`]`[..n(n+1)/2]`.
    pub even: Vec<f64>,
    /// m < 0 block over [`ODD_INDICES`]`[..n(n−1)/2]`.
    pub odd: Vec<f64>,
}

impl TiltOperator {
    /// Direct re-projection: `T(β)_ij = ∫_{Ω+} H_i(ω) H̄_j(Ry(β)⁻¹ω) dω` by the
    /// quadrature of the module doc, for 0 ≤ β < π.
    pub fn project(bands: usize, beta: f64, quadrature: TiltQuadrature) -> TiltOperator {
        assert!((1..=MAX_BANDS).contains(&bands) && (0.0..PI).contains(&beta));
        let (ne, no) = block_sizes(bands);
        let mut even = vec![0.0; ne * ne];
        let mut odd = vec![0.0; no * no];
        let psi_rule = gauss_legendre(quadrature.psi_count);
        let chi_rule = gauss_legendre(quadrature.chi_count);
        let (centre, half) = (0.5 * beta, 0.5 * (PI - beta));
        let mut a_even = [0.0f64; EVEN_SIZE];
        let mut a_odd = [0.0f64; ODD_SIZE];
        for &(xs, ws) in &psi_rule {
            // ψ = (π/2) s², s = (xs + 1)/2; dψ = π s ds; × 2 for y < 0.
            let s = 0.5 * (xs + 1.0);
            let psi = 0.5 * PI * s * s;
            let (sin_psi, cos_psi) = psi.sin_cos();
            let weight_psi = 2.0 * 0.5 * ws * PI * s * sin_psi;
            for &(xt, wt) in &chi_rule {
                // χ = centre + half sin(πτ/2); dχ = half (π/2) cos(πτ/2) dτ.
                let (sin_tau, cos_tau) = (0.5 * PI * xt).sin_cos();
                let chi = centre + half * sin_tau;
                let weight = weight_psi * wt * half * 0.5 * PI * cos_tau;
                let (sc, cc) = chi.sin_cos();
                let (ss, cs) = (chi - beta).sin_cos();
                let target = DVec3::new(sin_psi * sc, cos_psi, sin_psi * cc);
                let source = DVec3::new(sin_psi * ss, cos_psi, sin_psi * cs);
                let h_target = eval_basis_f64::<MAX_COEFFICIENTS>(target);
                let h_source = eval_basis_f64::<MAX_COEFFICIENTS>(source);
                for p in 0..ne {
                    a_even[p] = h_source[EVEN_INDICES[p]];
                }
                for p in 0..no {
                    a_odd[p] = h_source[ODD_INDICES[p]];
                }
                for p in 0..ne {
                    let wp = weight * h_target[EVEN_INDICES[p]];
                    let row = &mut even[p * ne..(p + 1) * ne];
                    for (e, a) in row.iter_mut().zip(&a_even[..ne]) {
                        *e += wp * a;
                    }
                }
                for p in 0..no {
                    let wp = weight * h_target[ODD_INDICES[p]];
                    let row = &mut odd[p * no..(p + 1) * no];
                    for (e, a) in row.iter_mut().zip(&a_odd[..no]) {
                        *e += wp * a;
                    }
                }
            }
        }
        TiltOperator { bands, even, odd }
    }

    /// The identity operator (β = 0) of `bands` bands.
    pub fn identity(bands: usize) -> TiltOperator {
        let (ne, no) = block_sizes(bands);
        let eye = |k: usize| {
            let mut v = vec![0.0; k * k];
            for i in 0..k {
                v[i * k + i] = 1.0;
            }
            v
        };
        TiltOperator {
            bands,
            even: eye(ne),
            odd: eye(no),
        }
    }

    /// The leading block of `bands` ≤ self.bands bands.
    pub fn truncate(&self, bands: usize) -> TiltOperator {
        assert!(bands <= self.bands);
        let (ne0, no0) = block_sizes(self.bands);
        let (ne, no) = block_sizes(bands);
        let take = |m: &[f64], k0: usize, k: usize| {
            (0..k)
                .flat_map(|i| m[i * k0..i * k0 + k].iter().copied())
                .collect()
        };
        TiltOperator {
            bands,
            even: take(&self.even, ne0, ne),
            odd: take(&self.odd, no0, no),
        }
    }

    /// Entry T_ij over the full n² index range (0 across the blocks).
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        let (ne, no) = block_sizes(self.bands);
        let find = |list: &[usize], v: usize| list.iter().position(|&x| x == v);
        match (
            find(&EVEN_INDICES[..ne], i),
            find(&EVEN_INDICES[..ne], j),
            find(&ODD_INDICES[..no], i),
            find(&ODD_INDICES[..no], j),
        ) {
            (Some(p), Some(q), _, _) => self.even[p * ne + q],
            (_, _, Some(p), Some(q)) => self.odd[p * no + q],
            _ => 0.0,
        }
    }

    /// The dense n² × n² matrix, row-major.
    pub fn dense(&self) -> Vec<f64> {
        let n2 = self.bands * self.bands;
        let mut out = vec![0.0; n2 * n2];
        let (ne, no) = block_sizes(self.bands);
        for p in 0..ne {
            for q in 0..ne {
                out[EVEN_INDICES[p] * n2 + EVEN_INDICES[q]] = self.even[p * ne + q];
            }
        }
        for p in 0..no {
            for q in 0..no {
                out[ODD_INDICES[p] * n2 + ODD_INDICES[q]] = self.odd[p * no + q];
            }
        }
        out
    }

    /// `y[..n²] = T x[..n²]`.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let (ne, no) = block_sizes(self.bands);
        for p in 0..ne {
            y[EVEN_INDICES[p]] = (0..ne)
                .map(|q| self.even[p * ne + q] * x[EVEN_INDICES[q]])
                .sum();
        }
        for p in 0..no {
            y[ODD_INDICES[p]] = (0..no)
                .map(|q| self.odd[p * no + q] * x[ODD_INDICES[q]])
                .sum();
        }
    }
}

/// T(β_k) at the [`TILT_NODES`] grid angles ([`tilt_node`]), 10 bands, f32.
#[derive(Clone, Debug)]
pub struct TiltTable {
    /// m ≥ 0 blocks, 55 × 55 each, column-major, node after node.
    even: Vec<f32>,
    /// m < 0 blocks, 45 × 45 each, column-major.
    odd: Vec<f32>,
    /// The quadrature the entries were integrated with.
    quadrature: TiltQuadrature,
}

impl TiltTable {
    /// Integrate every table entry (all 91 angles, 10 bands) with
    /// `quadrature`, on up to `std::thread::available_parallelism` scoped
    /// threads. Takes a fraction of a second in release builds.
    pub fn build(quadrature: TiltQuadrature) -> TiltTable {
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .clamp(1, TILT_NODES);
        let mut operators: Vec<Option<TiltOperator>> = vec![None; TILT_NODES];
        std::thread::scope(|scope| {
            // Interleaved nodes: the cost of a node does not depend on β.
            let mut slots: Vec<Vec<(usize, &mut Option<TiltOperator>)>> =
                (0..threads).map(|_| Vec::new()).collect();
            for (k, op) in operators.iter_mut().enumerate() {
                slots[k % threads].push((k, op));
            }
            for slot in slots {
                scope.spawn(move || {
                    for (k, op) in slot {
                        *op = Some(if k == 0 {
                            TiltOperator::identity(MAX_BANDS)
                        } else {
                            TiltOperator::project(MAX_BANDS, tilt_node(k), quadrature)
                        });
                    }
                });
            }
        });
        let mut even = Vec::with_capacity(TILT_NODES * EVEN_SIZE * EVEN_SIZE);
        let mut odd = Vec::with_capacity(TILT_NODES * ODD_SIZE * ODD_SIZE);
        // Column-major (transposed) storage: the rotation runs column by column.
        fn transposed(m: &[f64], k: usize) -> impl Iterator<Item = f32> + '_ {
            (0..k * k).map(move |c| m[(c % k) * k + c / k] as f32)
        }
        for op in operators.into_iter().flatten() {
            even.extend(transposed(&op.even, EVEN_SIZE));
            odd.extend(transposed(&op.odd, ODD_SIZE));
        }
        TiltTable {
            even,
            odd,
            quadrature,
        }
    }

    /// The quadrature the entries were integrated with.
    pub fn quadrature(&self) -> TiltQuadrature {
        self.quadrature
    }

    /// Largest tabulated tilt in radians.
    pub fn beta_max(&self) -> f64 {
        TILT_MAX_DEG.to_radians()
    }

    fn even_block(&self, node: usize) -> &[f32] {
        &self.even[node * EVEN_SIZE * EVEN_SIZE..(node + 1) * EVEN_SIZE * EVEN_SIZE]
    }

    fn odd_block(&self, node: usize) -> &[f32] {
        &self.odd[node * ODD_SIZE * ODD_SIZE..(node + 1) * ODD_SIZE * ODD_SIZE]
    }

    /// The stored operator at table node `node` (β = [`tilt_node`]), widened
    /// to f64.
    pub fn at_node(&self, bands: usize, node: usize) -> TiltOperator {
        assert!(node < TILT_NODES);
        if node == TILT_INTERVALS {
            self.lerp(bands, node - 1, 1.0)
        } else {
            self.lerp(bands, node, 0.0)
        }
    }

    /// The linearly interpolated operator at tilt `beta` (radians) for
    /// `bands` bands, in f64; `None` beyond β_max.
    pub fn interpolated(&self, bands: usize, beta: f64) -> Option<TiltOperator> {
        let (node, t) = tilt_interval(beta)?;
        Some(self.lerp(bands, node, t as f64))
    }

    fn lerp(&self, bands: usize, step: usize, t: f64) -> TiltOperator {
        let (ne, no) = block_sizes(bands);
        let blend = |a: &[f32], b: &[f32], stride: usize, k: usize| -> Vec<f64> {
            let mut out = Vec::with_capacity(k * k);
            for i in 0..k {
                for j in 0..k {
                    // Column-major storage: entry (i, j) at j · stride + i.
                    let (x, y) = (a[j * stride + i] as f64, b[j * stride + i] as f64);
                    out.push(x + t * (y - x));
                }
            }
            out
        };
        TiltOperator {
            bands,
            even: blend(
                self.even_block(step),
                self.even_block(step + 1),
                EVEN_SIZE,
                ne,
            ),
            odd: blend(self.odd_block(step), self.odd_block(step + 1), ODD_SIZE, no),
        }
    }
}

/// The shared tilt table, built on first use (see the module doc).
pub fn tilt_table() -> &'static TiltTable {
    static TABLE: OnceLock<TiltTable> = OnceLock::new();
    TABLE.get_or_init(|| TiltTable::build(TiltQuadrature::DEFAULT))
}

/// Below this tilt (radians) the tilt step is skipped (T = I to within f32).
const NO_TILT: f64 = 1e-7;

/// A prepared rotation Z(α)·T(β)·Z(γ): the multiple angles and the table
/// interval, reusable for all channels and records with the same frames.
#[derive(Clone, Copy, Debug)]
pub struct Rotation {
    alpha: [(f32, f32); MAX_BANDS],
    gamma: [(f32, f32); MAX_BANDS],
    /// (table interval, fraction) or `None` for no tilt.
    tilt: Option<(usize, f32)>,
    table: &'static TiltTable,
}

impl Rotation {
    /// Prepare the rotation of `angles`; `None` if β is beyond the table's
    /// β_max ([`TILT_MAX_DEG`]) or an angle is not finite. Builds the shared
    /// table on first use.
    pub fn new(angles: EulerZyz) -> Option<Rotation> {
        let (mut alpha, mut beta, mut gamma) =
            (angles.alpha as f64, angles.beta as f64, angles.gamma as f64);
        if !(alpha.is_finite() && beta.is_finite() && gamma.is_finite()) {
            return None;
        }
        if beta < 0.0 {
            // Ry(−β) = Rz(π) Ry(β) Rz(−π).
            (alpha, beta, gamma) = (alpha + PI, -beta, gamma - PI);
        }
        let tilt = if beta < NO_TILT {
            None
        } else {
            Some(tilt_interval(beta)?)
        };
        Some(Rotation {
            alpha: multiple_angles_f32(alpha),
            gamma: multiple_angles_f32(gamma),
            tilt,
            table: tilt_table(),
        })
    }

    /// Rotate one channel.
    pub fn apply<const N2: usize>(&self, coefficients: &Coefficients<N2>) -> Coefficients<N2> {
        let mut out = [coefficients.0];
        self.apply_channels(&mut out);
        Coefficients(out[0])
    }

    /// Rotate the three channels of a record.
    pub fn apply_rgb<const N2: usize>(
        &self,
        coefficients: &RgbCoefficients<N2>,
    ) -> RgbCoefficients<N2> {
        let [r, g, b] = coefficients.channels;
        let mut out = [r.0, g.0, b.0];
        self.apply_channels(&mut out);
        RgbCoefficients {
            channels: out.map(Coefficients),
        }
    }

    fn apply_channels<const C: usize, const N2: usize>(&self, channels: &mut [[f32; N2]; C]) {
        let bands = Coefficients::<N2>::BANDS;
        for c in channels.iter_mut() {
            rotate_z_pairs(bands, c, &self.gamma);
        }
        if let Some((step, t)) = self.tilt {
            let (ne, no) = block_sizes(bands);
            tilt_block(
                self.table.even_block(step),
                self.table.even_block(step + 1),
                EVEN_SIZE,
                &EVEN_INDICES[..ne],
                t,
                channels,
            );
            tilt_block(
                self.table.odd_block(step),
                self.table.odd_block(step + 1),
                ODD_SIZE,
                &ODD_INDICES[..no],
                t,
                channels,
            );
        }
        for c in channels.iter_mut() {
            rotate_z_pairs(bands, c, &self.alpha);
        }
    }
}

/// `x[indices] ← ((1−t) A + t B) x[indices]` for each channel, A and B the
/// leading k × k blocks (column-major, column stride `stride`) of two table
/// nodes. Column by column (`y += (A + t(B − A))_{·q} x_q`): the inner loop
/// updates independent outputs instead of carrying one long sum (faster
/// than row-by-row dot products: `docs/results.md` §3.2).
#[inline]
fn tilt_block<const C: usize, const N2: usize>(
    a: &[f32],
    b: &[f32],
    stride: usize,
    indices: &[usize],
    t: f32,
    channels: &mut [[f32; N2]; C],
) {
    let k = indices.len();
    let mut x = [[0.0f32; EVEN_SIZE]; C];
    for (xc, c) in x.iter_mut().zip(channels.iter()) {
        for (q, &i) in indices.iter().enumerate() {
            xc[q] = c[i];
        }
    }
    let mut y = [[0.0f32; EVEN_SIZE]; C];
    for q in 0..k {
        let col_a = &a[q * stride..q * stride + k];
        let col_b = &b[q * stride..q * stride + k];
        let xq: [f32; C] = std::array::from_fn(|c| x[c][q]);
        for p in 0..k {
            let m = col_a[p] + t * (col_b[p] - col_a[p]);
            for c in 0..C {
                y[c][p] += m * xq[c];
            }
        }
    }
    for (c, yc) in channels.iter_mut().zip(y.iter()) {
        for (p, &i) in indices.iter().enumerate() {
            c[i] = yc[p];
        }
    }
}

/// Rotate one channel by `angles`; `None` beyond the tilt table's β_max.
pub fn rotate<const N2: usize>(
    coefficients: &Coefficients<N2>,
    angles: EulerZyz,
) -> Option<Coefficients<N2>> {
    Some(Rotation::new(angles)?.apply(coefficients))
}

/// Rotate the three channels of a record by `angles`; `None` beyond β_max.
pub fn rotate_rgb<const N2: usize>(
    coefficients: &RgbCoefficients<N2>,
    angles: EulerZyz,
) -> Option<RgbCoefficients<N2>> {
    Some(Rotation::new(angles)?.apply_rgb(coefficients))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsh_block_indices_partition() {
        let mut seen = [false; MAX_COEFFICIENTS];
        for &i in EVEN_INDICES.iter().chain(ODD_INDICES.iter()) {
            assert!(!seen[i]);
            seen[i] = true;
        }
        assert!(seen.iter().all(|&s| s));
        for n in 1..=MAX_BANDS {
            let (ne, no) = block_sizes(n);
            assert!(EVEN_INDICES[..ne].iter().all(|&i| i < n * n));
            assert!(ODD_INDICES[..no].iter().all(|&i| i < n * n));
            assert_eq!(ne + no, n * n);
        }
    }

    #[test]
    fn hsh_euler_round_trip() {
        let cases = [
            (0.3, 0.2, -1.1),
            (-2.9, 1.4, 0.7),
            (1.0, 1e-9, 0.5),
            (0.4, 0.0, 0.0),
            (0.2, 3.0, -0.6),
            (0.9, std::f32::consts::PI, 0.0),
        ];
        for (a, b, g) in cases {
            let e = EulerZyz {
                alpha: a,
                beta: b,
                gamma: g,
            };
            let m = e.matrix();
            let back = EulerZyz::from_matrix(&m).matrix();
            // f32 angles: matrices agree to a few f32 ulps.
            assert!(
                (back - m).abs().to_cols_array().iter().all(|&d| d < 1e-6),
                "{e:?}"
            );
        }
    }

    #[test]
    fn hsh_rotation_between_maps_frames() {
        let from = Frame::from_normal(glam::Vec3::new(0.2, -0.3, 0.93).normalize());
        let to = Frame::from_normal_tangent(
            glam::Vec3::new(0.25, -0.2, 0.95).normalize(),
            glam::Vec3::new(0.3, 1.0, 0.0),
        );
        let r = rotation_between(&from, &to).matrix();
        let v = glam::DVec3::new(0.3, 0.5, 0.81).normalize();
        let expected = to.to_local(from.from_local(v.as_vec3())).as_dvec3();
        assert!((r * v - expected).length() < 1e-6);
        let beta = rotation_between(&from, &to).beta as f64;
        assert!((beta.cos() - from.n.dot(to.n) as f64).abs() < 1e-6);
    }

    #[test]
    fn hsh_z_rotation_pairs() {
        // H_1^1 ∝ cos φ rotated by 90° is ∝ cos(φ − 90°) = sin φ, i.e. H_1^{−1}.
        let mut c = Coefficients::<4>::zero();
        c.0[3] = 1.0;
        rotate_z(&mut c, std::f32::consts::FRAC_PI_2);
        assert!((c.0[1] - 1.0).abs() < 1e-7 && c.0[3].abs() < 1e-7);
    }

    #[test]
    fn hsh_tilt_interval_bounds() {
        assert_eq!(tilt_interval(0.0), Some((0, 0.0)));
        let (k, t) = tilt_interval(TILT_MAX_DEG.to_radians()).unwrap();
        assert_eq!(k, TILT_INTERVALS - 1);
        assert!((t - 1.0).abs() < 1e-6);
        assert!(tilt_interval(0.8).is_none());
        assert!(tilt_interval(-0.1).is_none());
        assert!(tilt_interval(f64::NAN).is_none());
        // Steps: 0.125° at 0, 0.875° at the top; nodes increase.
        assert!((tilt_node(1).to_degrees() - 45.0 * (0.25 / 90.0 + 0.75 / 8100.0)).abs() < 1e-12);
        let top = (tilt_node(TILT_INTERVALS) - tilt_node(TILT_INTERVALS - 1)).to_degrees();
        assert!(top < 0.88 && (tilt_node(TILT_INTERVALS).to_degrees() - 45.0).abs() < 1e-12);
        for k in 0..TILT_INTERVALS {
            let (lo, hi) = (tilt_node(k), tilt_node(k + 1));
            assert_eq!(tilt_interval(lo).unwrap().0, k);
            let (km, tm) = tilt_interval(0.5 * (lo + hi)).unwrap();
            assert_eq!(km, k);
            assert!((tm - 0.5).abs() < 1e-5);
        }
    }
}
