//! Hemisphere gather of a radiance record: HSH coefficients of the incident
//! indirect radiance and their translational gradients.
//!
//! # References
//! - J. Křivánek, P. Gautron, K. Bouatouch, S. Pattanaik, "Improved Radiance
//!   Gradient Computation", SCCG 2005: the Ward–Heckbert cell-boundary model
//!   generalised from cos θ to any basis function.
//! - G. J. Ward, P. S. Heckbert, "Irradiance Gradients", EGWR 1992.
//!
//! # Strata and projection
//! The irradiance cache's M × N cosine-stratified cells (row j has sin²θ ∈
//! [j/M, (j+1)/M), column k has φ ∈ [2πk/N, 2π(k+1)/N)), one ray per cell
//! jittered uniformly in projected solid angle, and the *cell-constant*
//! projection `λ_i = Σ_jk L_jk ∫_cell H_i dω` with exact cell integrals
//! (ARCHITECTURE.md: "exact cell solid angles"). The weights are bounded up to
//! the horizon (unlike H_i/pdf of cosine-weighted samples); for the cos θ
//! combination that Lambertian shading reads, the estimate *is* the
//! irradiance cache's π/(MN) Σ L (the same low variance); for other H_i it
//! carries the cell-constant model's O(cell size) error, the same model the
//! gradients use.
//!
//! # Translational gradient (cell-constant model)
//! Moving the record by δ (local xy) moves a boundary of constant θ at θ_j by
//! δθ = (δ·u(φ)) cos θ_j / r and one of constant φ at φ_k by
//! δφ = (δ·v(φ_k)) / (r sin θ), with u = (cos φ, sin φ), v = (−sin φ, cos φ)
//! and r the smaller hit distance of the two cells (the sign convention of
//! [`super::irradiance`], checked there by finite differences). The solid angle
//! swept, weighted by H_i on the boundary, times the radiance difference
//! across it:
//! `∇λ_i = Σ_k Σ_{j≥1} A_ijk (L_jk − L_{j−1,k}) / r
//!       + Σ_k Σ_j B_ijk (L_jk − L_{j,k−1}) / r`, with
//! `A_ijk = sin θ_j cos θ_j ∫_{φ_k}^{φ_k+1} H_i(θ_j, φ) u(φ) dφ` and
//! `B_ijk = v(φ_k) ∫_{θ_j}^{θ_j+1} H_i(θ, φ_k) dθ`.
//! With H_i → cos θ these are exactly the Ward–Heckbert irradiance terms of
//! [`super::irradiance`] (tested). [`BoundaryTables`] holds A and B for one grid,
//! integrated by Gauss–Legendre once per render.
//!
//! # Rotational gradient (cell-constant model)
//! Tilting the record frame by a small rotation θ·a (a ⊥ n, record-local;
//! the frame's axes turn by R = exp(θ\[a\]×)) changes
//! `λ_i(θ) = ∫_{(R⁻¹ω)_z > 0} L(ω) H_i(R⁻¹ω) dω` by an interior term
//! `∫ L ∇H_i·v dω`, v = −a × ω, and a horizon term (the hemisphere gains
//! directions on one side and loses them on the other). For cell-constant L
//! the divergence theorem (v is a rotation field, div v = 0) turns each
//! cell's `∫_cell ∇H_i·v dω` into edge integrals of H_i, and the horizon
//! edges cancel the horizon term exactly (radiance taken continuous across
//! the horizon, the bottom row extended), leaving a sum over interior edges
//! like the translational one, without 1/r:
//! `∂λ_i/∂θ_a = Σ_k Σ_{j≥1} a·C_ijk (L_{j−1,k} − L_jk)
//!            + Σ_k Σ_j a·D_ijk (L_{j,k−1} − L_jk)`, with
//! `C_ijk = sin θ_j ∫_{φ_k}^{φ_k+1} H_i(θ_j, φ) (sin φ, −cos φ) dφ`
//! (v·e_θ = a_x sin φ − a_y cos φ) and
//! `D_ijk = (cos φ_k, sin φ_k) ∫_{θ_j}^{θ_j+1} H_i(θ, φ_k) cos θ dθ`
//! (v·e_φ = cos θ (a_x cos φ + a_y sin φ)). With H_i → cos θ this is the
//! irradiance cache's rotational gradient Σ L_jk ∫_cell (n × ω) dω
//! (tested); against finite differences of exactly projected smooth
//! radiance it converges like the cell size (tested). These are the
//! first-order alternative to the exact rotation (`--rotation gradient`,
//! [`super::radiance`]).

use glam::Vec2;

use super::hemisphere::{
    gather_strata, GatherRay, HemisphereQuery, Strata, StrataSummary, HORIZON_SECTORS,
};
use crate::color::{luminance, Rgb};
use crate::hsh::quadrature::gauss_legendre;
use crate::hsh::{RgbCoefficients, MAX_BANDS, MAX_COEFFICIENTS};
use crate::math::Sampler;
use crate::stats::Counters;

/// Boundary integrals A (θ boundaries) and B (φ boundaries) of one M × N
/// grid for the basis functions of `bands` bands (module doc), local xy
/// vectors, the rotational C, D and horizon E terms, and the cell integrals
/// ∫_cell H_i dω. Coefficient-major (`[i][edge or cell]`): a record of n
/// bands reads n² contiguous rows, not a 100-wide row per edge.
#[derive(Clone, Debug)]
pub struct BoundaryTables {
    pub theta_strata: usize,
    pub phi_strata: usize,
    /// Band count the tables hold (records of more bands cannot use them).
    pub bands: usize,
    /// `[i · MN + j · N + k]` = ∫_cell H_i dω.
    pub cells: Vec<f32>,
    /// A: `[i · (M−1)N + (j − 1) · N + k]` for j = 1..M−1.
    pub theta: Vec<Vec2>,
    /// B: `[i · MN + j · N + k]`, boundary at φ_k between columns k−1 and k.
    pub phi: Vec<Vec2>,
    /// Rotational C (θ boundaries), indexed as `theta`.
    pub theta_rot: Vec<Vec2>,
    /// Rotational D (φ boundaries), indexed as `phi`.
    pub phi_rot: Vec<Vec2>,
    /// Horizon edge E of column k, `[i · N + k]`:
    /// `∫_{φ_k}^{φ_k+1} H_i(π/2, φ) (−sin φ, cos φ) dφ`.
    pub horizon_rot: Vec<Vec2>,
    /// Extrapolation factor of the horizon radiance from the last two rows'
    /// centres (module doc).
    pub horizon_slope: f32,
}

impl BoundaryTables {
    /// Tables of `bands` bands for edges `theta_edges` (M+1 values, θ
    /// increasing) and N equal φ columns, with basis values from
    /// `basis(θ, φ, out)` (out has 100 entries, the first `bands²` are used;
    /// tests pass cos θ to recover Ward–Heckbert).
    pub fn with_basis(
        theta_edges: &[f64],
        phi_strata: usize,
        bands: usize,
        basis: impl FnMut(f64, f64, &mut [f64; MAX_COEFFICIENTS]),
    ) -> BoundaryTables {
        Self::build(theta_edges, phi_strata, bands, basis, None)
    }

    /// [`with_basis`](Self::with_basis), with the cell integrals given
    /// (`cells`, same layout) or computed by the tensor Gauss rule.
    fn build(
        theta_edges: &[f64],
        phi_strata: usize,
        bands: usize,
        mut basis: impl FnMut(f64, f64, &mut [f64; MAX_COEFFICIENTS]),
        cells: Option<Vec<f32>>,
    ) -> BoundaryTables {
        assert!((1..=MAX_BANDS).contains(&bands));
        let n2 = bands * bands;
        let m = theta_edges.len() - 1;
        let n = phi_strata;
        let rule = gauss_legendre(12);
        let tau = std::f64::consts::TAU;
        let phi_edge = |k: usize| tau * k as f64 / n as f64;
        let mut h = [0.0f64; MAX_COEFFICIENTS];
        let rows = m.saturating_sub(1) * n;
        let mut theta = vec![Vec2::ZERO; n2 * rows];
        let mut theta_rot = vec![Vec2::ZERO; n2 * rows];
        for (e, &t) in theta_edges[1..m].iter().enumerate() {
            let (s, c) = t.sin_cos();
            for k in 0..n {
                let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
                // ∫ H_i(θ_j, φ) (cos φ, sin φ) dφ.
                let mut acc = [[0.0f64; 2]; MAX_COEFFICIENTS];
                for &(x, w) in &rule {
                    let phi = p0 + 0.5 * (x + 1.0) * (p1 - p0);
                    let w = 0.5 * w * (p1 - p0);
                    basis(t, phi, &mut h);
                    for (a, hi) in acc[..n2].iter_mut().zip(&h) {
                        a[0] += w * hi * phi.cos();
                        a[1] += w * hi * phi.sin();
                    }
                }
                for (i, a) in acc[..n2].iter().enumerate() {
                    let at = i * rows + e * n + k;
                    theta[at] = Vec2::new((s * c * a[0]) as f32, (s * c * a[1]) as f32);
                    theta_rot[at] = Vec2::new((s * a[1]) as f32, (-s * a[0]) as f32);
                }
            }
        }
        let mn = m * n;
        let mut phi = vec![Vec2::ZERO; n2 * mn];
        let mut phi_rot = vec![Vec2::ZERO; n2 * mn];
        for j in 0..m {
            let (t0, t1) = (theta_edges[j], theta_edges[j + 1]);
            for k in 0..n {
                let pk = phi_edge(k);
                let v = (-pk.sin(), pk.cos());
                // ∫ H_i(θ, φ_k) dθ and ∫ H_i(θ, φ_k) cos θ dθ.
                let mut acc = [[0.0f64; 2]; MAX_COEFFICIENTS];
                for &(x, w) in &rule {
                    let t = t0 + 0.5 * (x + 1.0) * (t1 - t0);
                    let w = 0.5 * w * (t1 - t0);
                    basis(t, pk, &mut h);
                    for (a, hi) in acc[..n2].iter_mut().zip(&h) {
                        a[0] += w * hi;
                        a[1] += w * hi * t.cos();
                    }
                }
                for (i, a) in acc[..n2].iter().enumerate() {
                    let at = i * mn + j * n + k;
                    phi[at] = Vec2::new((a[0] * v.0) as f32, (a[0] * v.1) as f32);
                    phi_rot[at] = Vec2::new((a[1] * pk.cos()) as f32, (a[1] * pk.sin()) as f32);
                }
            }
        }
        let mut horizon_rot = vec![Vec2::ZERO; n2 * n];
        let top = theta_edges[m];
        for k in 0..n {
            let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
            let mut acc = [[0.0f64; 2]; MAX_COEFFICIENTS];
            for &(x, w) in &rule {
                let phi = p0 + 0.5 * (x + 1.0) * (p1 - p0);
                let w = 0.5 * w * (p1 - p0);
                basis(top, phi, &mut h);
                for (a, hi) in acc[..n2].iter_mut().zip(&h) {
                    a[0] -= w * hi * phi.sin();
                    a[1] += w * hi * phi.cos();
                }
            }
            for (i, a) in acc[..n2].iter().enumerate() {
                horizon_rot[i * n + k] = Vec2::new(a[0] as f32, a[1] as f32);
            }
        }
        // L(θ_top) ≈ L_{M−1} + s (L_{M−1} − L_{M−2}), linear in θ through the
        // rows' centres in projected solid angle (where the gather's jittered
        // rays average: sin²θ_c = mean of the edges' sin²θ).
        let horizon_slope = if m >= 2 {
            let mid = |j: usize| {
                let s2 = 0.5 * (theta_edges[j].sin().powi(2) + theta_edges[j + 1].sin().powi(2));
                s2.sqrt().asin()
            };
            ((top - mid(m - 1)) / (mid(m - 1) - mid(m - 2))) as f32
        } else {
            0.0
        };
        let cells = cells.unwrap_or_else(|| {
            let mut cells = vec![0.0f32; n2 * mn];
            for j in 0..m {
                let (t0, t1) = (theta_edges[j], theta_edges[j + 1]);
                for k in 0..n {
                    let (p0, p1) = (phi_edge(k), phi_edge(k + 1));
                    let mut acc = [0.0f64; MAX_COEFFICIENTS];
                    for &(x, wx) in &rule {
                        let t = t0 + 0.5 * (x + 1.0) * (t1 - t0);
                        for &(y, wy) in &rule {
                            let phi = p0 + 0.5 * (y + 1.0) * (p1 - p0);
                            // dω = sin θ dθ dφ.
                            let w = 0.25 * wx * wy * (t1 - t0) * (p1 - p0) * t.sin();
                            basis(t, phi, &mut h);
                            for (a, hi) in acc[..n2].iter_mut().zip(&h) {
                                *a += w * hi;
                            }
                        }
                    }
                    for (i, a) in acc[..n2].iter().enumerate() {
                        cells[i * mn + j * n + k] = *a as f32;
                    }
                }
            }
            cells
        });
        BoundaryTables {
            theta_strata: m,
            phi_strata: n,
            bands,
            cells,
            theta,
            phi,
            theta_rot,
            phi_rot,
            horizon_rot,
            horizon_slope,
        }
    }

    /// Tables of the cosine-stratified M × N grid with the HSH basis of
    /// `bands` bands.
    pub fn hsh(theta_strata: usize, phi_strata: usize, bands: usize) -> BoundaryTables {
        let edges: Vec<f64> = (0..=theta_strata)
            .map(|j| {
                (j as f64 / theta_strata as f64)
                    .clamp(0.0, 1.0)
                    .sqrt()
                    .asin()
            })
            .collect();
        let cells = hsh_cells(&edges, phi_strata, bands);
        BoundaryTables::build(
            &edges,
            phi_strata,
            bands,
            |t, p, out| {
                let (s, c) = t.sin_cos();
                crate::hsh::basis::eval_recurrence(bands, s * p.cos(), s * p.sin(), c, out);
            },
            Some(cells),
        )
    }

    /// `λ_i = Σ_cells L_cell ∫_cell H_i dω` for the leading `n2` coefficients.
    pub fn project(&self, n2: usize, radiance: &[Rgb], out: &mut [[f32; MAX_COEFFICIENTS]; 3]) {
        let mn = self.theta_strata * self.phi_strata;
        assert!(n2 <= self.bands * self.bands && radiance.len() == mn);
        for i in 0..n2 {
            let row = &self.cells[i * mn..(i + 1) * mn];
            let mut sum = [0.0f32; 3];
            for (l, c) in radiance.iter().zip(row) {
                for (s, v) in sum.iter_mut().zip([l.x, l.y, l.z]) {
                    *s += v * c;
                }
            }
            for (o, s) in out.iter_mut().zip(sum) {
                o[i] = s;
            }
        }
    }

    /// Σ_e d_e · table[i · edges + e] into `out[ch][i]` for i < n2.
    fn contract(
        table: &[Vec2],
        edges: usize,
        n2: usize,
        d: &[Rgb],
        out: &mut [[Vec2; MAX_COEFFICIENTS]; 3],
    ) {
        debug_assert_eq!(d.len(), edges);
        for i in 0..n2 {
            let row = &table[i * edges..(i + 1) * edges];
            let mut sum = [Vec2::ZERO; 3];
            for (dl, a) in d.iter().zip(row) {
                sum[0] += dl.x * *a;
                sum[1] += dl.y * *a;
                sum[2] += dl.z * *a;
            }
            for (o, s) in out.iter_mut().zip(sum) {
                o[i] += s;
            }
        }
    }

    /// ∇λ_i (local xy, per channel, leading `n2` coefficients) from
    /// cell-constant radiance `radiance[j·N + k]` and hit distances.
    pub fn gradient(
        &self,
        n2: usize,
        radiance: &[Rgb],
        distance: &[f32],
        out: &mut [[Vec2; MAX_COEFFICIENTS]; 3],
    ) {
        let (m, n) = (self.theta_strata, self.phi_strata);
        assert!(n2 <= self.bands * self.bands);
        for o in out.iter_mut() {
            o[..n2].fill(Vec2::ZERO);
        }
        let at = |j: usize, k: usize| j * n + k;
        // (L_a − L_b) / r per boundary; 0 for a distant (r = ∞) boundary.
        let step = |a: usize, b: usize| {
            let r = distance[a].min(distance[b]);
            if r.is_finite() {
                (radiance[a] - radiance[b]) / r.max(1e-6)
            } else {
                Rgb::ZERO
            }
        };
        let mut d = Vec::with_capacity(m * n);
        for j in 1..m {
            for k in 0..n {
                d.push(step(at(j, k), at(j - 1, k)));
            }
        }
        Self::contract(&self.theta, (m - 1) * n, n2, &d, out);
        if n > 1 {
            d.clear();
            for j in 0..m {
                for k in 0..n {
                    d.push(step(at(j, k), at(j, (k + n - 1) % n)));
                }
            }
            Self::contract(&self.phi, m * n, n2, &d, out);
        }
    }

    /// ∂λ_i/∂θ_x and ∂λ_i/∂θ_y (x and y of the result: tilts about the
    /// record-local x and y axes, per channel, leading `n2` coefficients)
    /// from cell-constant radiance `radiance[j·N + k]` (module doc).
    pub fn rotation_gradient(
        &self,
        n2: usize,
        radiance: &[Rgb],
        out: &mut [[Vec2; MAX_COEFFICIENTS]; 3],
    ) {
        let (m, n) = (self.theta_strata, self.phi_strata);
        assert!(n2 <= self.bands * self.bands);
        for o in out.iter_mut() {
            o[..n2].fill(Vec2::ZERO);
        }
        let at = |j: usize, k: usize| j * n + k;
        let mut d = Vec::with_capacity(m * n);
        for j in 1..m {
            for k in 0..n {
                d.push(radiance[at(j - 1, k)] - radiance[at(j, k)]);
            }
        }
        Self::contract(&self.theta_rot, (m - 1) * n, n2, &d, out);
        if m >= 2 {
            // Horizon: radiance extrapolated past the bottom row.
            d.clear();
            for k in 0..n {
                d.push((radiance[at(m - 1, k)] - radiance[at(m - 2, k)]) * self.horizon_slope);
            }
            Self::contract(&self.horizon_rot, n, n2, &d, out);
        }
        if n > 1 {
            d.clear();
            for j in 0..m {
                for k in 0..n {
                    d.push(radiance[at(j, (k + n - 1) % n)] - radiance[at(j, k)]);
                }
            }
            Self::contract(&self.phi_rot, m * n, n2, &d, out);
        }
    }
}

/// A gathered record before radius clamping.
#[derive(Clone, Debug)]
pub struct RadianceGather<const N2: usize> {
    pub coefficients: RgbCoefficients<N2>,
    /// ∂λ/∂t and ∂λ/∂b per channel (local x and y of the record frame).
    pub grad_t: RgbCoefficients<N2>,
    pub grad_b: RgbCoefficients<N2>,
    /// ∂λ/∂θ_x and ∂λ/∂θ_y per channel: tilts of the frame about its local
    /// x and y axes (module doc, "Rotational gradient"); zero unless the
    /// query asked for them.
    pub rot_x: RgbCoefficients<N2>,
    pub rot_y: RgbCoefficients<N2>,
    /// ½ of this is the validity radius (rays ≤ 80° from the normal).
    pub min_distance: f32,
    pub harmonic_distance: f32,
    /// Per azimuth sector, the smallest tangent-plane distance t·sin θ of the
    /// near-horizon rays (θ > [`HORIZON_THETA_DEGREES`](super::hemisphere::HORIZON_THETA_DEGREES); those beyond 80° do
    /// not bound the radius): an occluder beside the record (e.g. a light
    /// fixture 1 cm below a ceiling) that a lookup must not reach past
    /// ([`super::radiance::RadianceRecord::horizon`]). Queries past it lie
    /// behind geometry, so the test never rejects a point the record could
    /// see, except on concave surfaces that curve up into the test's band.
    pub horizon: [f32; HORIZON_SECTORS],
    /// Relative variance of the gather's irradiance-like mean (luminance of
    /// (1/K) Σ L_k over the cosine strata): `Σ_k σ_k² / (Σ_k L_k)²` with
    /// each stratum's variance from its φ neighbours in the ring,
    /// σ_k² ≈ (L_k − (L_k−1 + L_k+1)/2)² / 1.5 (the second difference of
    /// three independent samples has variance 1.5 σ², and a linear trend
    /// across the three cancels; curvature of the incident field does not,
    /// so this leans high).
    pub noise: f32,
}

impl<const N2: usize> RadianceGather<N2> {
    /// Gradient limiting on the DC coefficient λ₀ of each channel: `radius`
    /// shrinks to λ₀ / |∇λ₀| where that is smaller (the record's first-order
    /// extrapolation then cannot drive λ₀ negative). Returns how many
    /// channels limited it.
    pub fn limit_radius(&self, radius: &mut f32) -> u64 {
        let mut limited = 0;
        for ch in 0..3 {
            let l0 = self.coefficients.channels[ch].0[0];
            let norm =
                Vec2::new(self.grad_t.channels[ch].0[0], self.grad_b.channels[ch].0[0]).length();
            if norm > 0.0 && l0 / norm < *radius {
                *radius = (l0 / norm).max(0.0);
                limited += 1;
            }
        }
        limited
    }
}

/// ∫_cell H_i dω of the HSH basis by separation: H_l^m(θ, φ) = A_l^m(θ) ·
/// cos mφ (m ≥ 0) or sin |m|φ (m < 0), so each cell integral is the θ
/// integral of A (the 12-point Gauss rule of the edges, in sin θ dθ) times the
/// exact φ integral of the harmonic. A_l^m is read off the basis at φ = 0
/// (m ≥ 0) and φ = π/(2|m|) (m < 0). Equal to the tensor rule of
/// [`BoundaryTables::with_basis`] (tested), ~50× cheaper at 10 bands.
fn hsh_cells(theta_edges: &[f64], n: usize, bands: usize) -> Vec<f32> {
    let n2 = bands * bands;
    let m = theta_edges.len() - 1;
    let mn = m * n;
    let rule = gauss_legendre(12);
    let tau = std::f64::consts::TAU;
    let orders: Vec<i32> = (0..n2).map(|i| crate::hsh::band_and_order(i).1).collect();
    let mut h = [0.0f64; MAX_COEFFICIENTS];
    let mut cells = vec![0.0f32; n2 * mn];
    for j in 0..m {
        let (t0, t1) = (theta_edges[j], theta_edges[j + 1]);
        // Row integrals ∫ A_i(θ) sin θ dθ.
        let mut row = [0.0f64; MAX_COEFFICIENTS];
        for &(x, w) in &rule {
            let t = t0 + 0.5 * (x + 1.0) * (t1 - t0);
            let w = 0.5 * w * (t1 - t0) * t.sin();
            let (s, c) = t.sin_cos();
            for q in 0..bands {
                let phi = if q == 0 { 0.0 } else { 0.25 * tau / q as f64 };
                crate::hsh::basis::eval_recurrence(bands, s * phi.cos(), s * phi.sin(), c, &mut h);
                for (i, (r, &o)) in row[..n2].iter_mut().zip(&orders).enumerate() {
                    if (q == 0 && o >= 0) || (q > 0 && o == -(q as i32)) {
                        *r += w * h[i];
                    }
                }
            }
        }
        for k in 0..n {
            let (p0, p1) = (tau * k as f64 / n as f64, tau * (k + 1) as f64 / n as f64);
            for (i, &o) in orders.iter().enumerate() {
                let q = f64::from(o.unsigned_abs());
                let phi_integral = match o.cmp(&0) {
                    std::cmp::Ordering::Equal => p1 - p0,
                    std::cmp::Ordering::Greater => ((q * p1).sin() - (q * p0).sin()) / q,
                    std::cmp::Ordering::Less => ((q * p0).cos() - (q * p1).cos()) / q,
                };
                cells[i * mn + j * n + k] = (row[i] * phi_integral) as f32;
            }
        }
    }
    cells
}

/// Gathers a radiance record at `q` (its strata must be the tables'):
/// the M × N rays through `estimate`, projected onto the HSH basis with
/// their translational (and, if `rotational`, rotational) gradients.
pub fn gather_radiance<const N2: usize, E>(
    tables: &BoundaryTables,
    q: &HemisphereQuery,
    rotational: bool,
    strata: &mut Strata,
    estimate: &E,
    counters: &mut Counters,
) -> RadianceGather<N2>
where
    E: Fn(&GatherRay, &mut Sampler, &mut Counters) -> (Rgb, f32),
{
    debug_assert_eq!(q.strata, (tables.theta_strata, tables.phi_strata));
    let summary = gather_strata(q, strata, estimate, counters);
    project_strata(
        tables,
        &summary,
        (strata.radiance(), strata.distance()),
        rotational,
    )
}

/// The record of gathered cells (radiance and first-hit distance per cell,
/// `j · N + k`) with their distance statistics: HSH projection, gradients
/// and the gather's noise (module doc). A temporal cache calls it again on
/// a record's partly re-traced cells (`temporal.rs`).
pub fn project_strata<const N2: usize>(
    tables: &BoundaryTables,
    summary: &StrataSummary,
    (radiance, distance): (&[Rgb], &[f32]),
    rotational: bool,
) -> RadianceGather<N2> {
    let n = tables.phi_strata;
    let mut sums = RgbCoefficients::<N2>::default();
    let mut projected = [[0.0f32; MAX_COEFFICIENTS]; 3];
    tables.project(N2, radiance, &mut projected);
    for (s, p) in sums.channels.iter_mut().zip(&projected) {
        s.0.copy_from_slice(&p[..N2]);
    }
    let mut g = [[Vec2::ZERO; MAX_COEFFICIENTS]; 3];
    tables.gradient(N2, radiance, distance, &mut g);
    let mut grad_t = RgbCoefficients::<N2>::default();
    let mut grad_b = RgbCoefficients::<N2>::default();
    for ((gt, gb), gc) in grad_t
        .channels
        .iter_mut()
        .zip(grad_b.channels.iter_mut())
        .zip(&g)
    {
        for ((t, b), v) in gt.0.iter_mut().zip(gb.0.iter_mut()).zip(gc) {
            (*t, *b) = (v.x, v.y);
        }
    }
    let mut rot_x = RgbCoefficients::<N2>::default();
    let mut rot_y = RgbCoefficients::<N2>::default();
    if rotational {
        tables.rotation_gradient(N2, radiance, &mut g);
    } else {
        g = [[Vec2::ZERO; MAX_COEFFICIENTS]; 3];
    }
    for ((rx, ry), gc) in rot_x
        .channels
        .iter_mut()
        .zip(rot_y.channels.iter_mut())
        .zip(&g)
    {
        for ((x, y), v) in rx.0.iter_mut().zip(ry.0.iter_mut()).zip(gc) {
            (*x, *y) = (v.x, v.y);
        }
    }
    let (mut pairs, mut total) = (0.0f64, 0.0f64);
    for row in radiance.chunks(n) {
        let lum = |k: usize| f64::from(luminance(row[k % row.len()]));
        for k in 0..row.len() {
            let curvature = lum(k + 1) - 0.5 * (lum(k) + lum(k + 2));
            pairs += curvature * curvature / 1.5;
        }
        total += row.iter().map(|&l| f64::from(luminance(l))).sum::<f64>();
    }
    let noise = if total > 0.0 {
        (pairs / (total * total)) as f32
    } else {
        0.0
    };
    RadianceGather {
        noise,
        coefficients: sums,
        grad_t,
        grad_b,
        rot_x,
        rot_y,
        min_distance: summary.min_distance,
        horizon: summary.horizon,
        harmonic_distance: summary.harmonic_distance,
    }
}

#[cfg(test)]
mod tests {
    /// The separable HSH cell integrals equal the tensor Gauss rule's.
    #[test]
    fn separable_cells_match_tensor_rule() {
        let (m, n, bands) = (8usize, 24usize, MAX_BANDS);
        let fast = BoundaryTables::hsh(m, n, bands);
        let edges: Vec<f64> = (0..=m)
            .map(|j| (j as f64 / m as f64).sqrt().asin())
            .collect();
        let slow = BoundaryTables::with_basis(&edges, n, bands, |t, p, out| {
            let (s, c) = t.sin_cos();
            crate::hsh::basis::eval_recurrence(bands, s * p.cos(), s * p.sin(), c, out);
        });
        let scale = slow.cells.iter().fold(0.0f32, |a, v| a.max(v.abs()));
        for (i, (a, b)) in fast.cells.iter().zip(&slow.cells).enumerate() {
            assert!((a - b).abs() <= 1e-5 * scale, "cell {i}: {a} vs {b}");
        }
    }

    use super::*;

    /// With H → cos θ on the cosine-stratified grid the generalised boundary
    /// terms must equal the Ward–Heckbert terms of `irradiance.rs` (its formula
    /// restated here independently), for random cell radiance and distances.
    #[test]
    fn cos_basis_reduces_to_ward_heckbert() {
        let (m, n) = (6usize, 10usize);
        let (edges, tables) = cos_tables(m, n);
        let mut rnd = lcg(12345);
        let radiance: Vec<Rgb> = (0..m * n).map(|_| Rgb::new(rnd(), rnd(), rnd())).collect();
        let distance: Vec<f32> = (0..m * n).map(|_| 0.5 + 3.0 * rnd()).collect();
        let mut g = [[Vec2::ZERO; MAX_COEFFICIENTS]; 3];
        tables.gradient(1, &radiance, &distance, &mut g);

        // Ward–Heckbert (Ward & Heckbert 1992; irradiance.rs), in f64.
        let te = |j: usize| edges[j];
        let pe = |k: usize| std::f64::consts::TAU * k as f64 / n as f64;
        let mut wh = [[0.0f64; 2]; 3];
        for k in 0..n {
            let (p0, p1) = (pe(k), pe(k + 1));
            let u_k = [p1.sin() - p0.sin(), p0.cos() - p1.cos()];
            for j in 1..m {
                let r = distance[(j - 1) * n + k].min(distance[j * n + k]) as f64;
                let c = te(j).sin() * te(j).cos().powi(2) / r;
                let dl = radiance[j * n + k] - radiance[(j - 1) * n + k];
                for ch in 0..3 {
                    wh[ch][0] += c * dl[ch] as f64 * u_k[0];
                    wh[ch][1] += c * dl[ch] as f64 * u_k[1];
                }
            }
            let km = (k + n - 1) % n;
            let v_k = [-p0.sin(), p0.cos()];
            for j in 0..m {
                let r = distance[j * n + km].min(distance[j * n + k]) as f64;
                let c = (te(j + 1).sin() - te(j).sin()) / r;
                let dl = radiance[j * n + k] - radiance[j * n + km];
                for ch in 0..3 {
                    wh[ch][0] += c * dl[ch] as f64 * v_k[0];
                    wh[ch][1] += c * dl[ch] as f64 * v_k[1];
                }
            }
        }
        assert_dc_matches(&g, &wh);
    }

    /// Cosine-stratified M × N edges and tables with the basis H_0 → cos θ.
    fn cos_tables(m: usize, n: usize) -> (Vec<f64>, BoundaryTables) {
        let edges: Vec<f64> = (0..=m)
            .map(|j| ((j as f64 / m as f64).sqrt()).asin())
            .collect();
        let tables = BoundaryTables::with_basis(&edges, n, 1, |t, _, out| {
            out.fill(0.0);
            out[0] = t.cos();
        });
        (edges, tables)
    }

    /// A fixed pseudo-random stream in [0, 1) (LCG).
    fn lcg(mut state: u32) -> impl FnMut() -> f32 {
        move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        }
    }

    /// Coefficient 0 of `g` (per channel, xy) equals `expected` to 1e-4 of
    /// its scale: f32 tables and sums (~1e-6 relative); Gauss–Legendre with
    /// 12 nodes is exact to 1e-12 for these smooth integrands.
    fn assert_dc_matches(g: &[[Vec2; MAX_COEFFICIENTS]; 3], expected: &[[f64; 2]; 3]) {
        for ch in 0..3 {
            let (a, b) = (g[ch][0], expected[ch]);
            let scale = b[0].abs().max(b[1].abs()).max(1e-3);
            assert!(
                ((a.x as f64 - b[0]).abs() / scale) < 1e-4
                    && ((a.y as f64 - b[1]).abs() / scale) < 1e-4,
                "channel {ch}: tables {a} vs closed form {b:?}"
            );
        }
    }

    /// With H → cos θ the rotational edge terms equal the irradiance cache's
    /// rotational gradient Σ L_jk ∫_cell (n × ω) dω (`irradiance.rs`, closed
    /// form restated here), for random cell radiance.
    #[test]
    fn cos_basis_rotation_reduces_to_irradiance_rotational_gradient() {
        let (m, n) = (6usize, 10usize);
        let (edges, tables) = cos_tables(m, n);
        let mut rnd = lcg(777);
        let radiance: Vec<Rgb> = (0..m * n).map(|_| Rgb::new(rnd(), rnd(), rnd())).collect();
        let mut g = [[Vec2::ZERO; MAX_COEFFICIENTS]; 3];
        tables.rotation_gradient(1, &radiance, &mut g);
        let tau = std::f64::consts::TAU;
        let mut expected = [[0.0f64; 2]; 3];
        for j in 0..m {
            let (t0, t1) = (edges[j], edges[j + 1]);
            // ∫ sin²θ dθ.
            let s2 = 0.5 * (t1 - t0) - 0.25 * ((2.0 * t1).sin() - (2.0 * t0).sin());
            for k in 0..n {
                let (p0, p1) = (tau * k as f64 / n as f64, tau * (k + 1) as f64 / n as f64);
                let v = [s2 * (p1.cos() - p0.cos()), s2 * (p1.sin() - p0.sin())];
                for ch in 0..3 {
                    let l = radiance[j * n + k][ch] as f64;
                    expected[ch][0] += l * v[0];
                    expected[ch][1] += l * v[1];
                }
            }
        }
        assert_dc_matches(&g, &expected);
    }

    /// The rotational gradient of cell-constant radiance against central
    /// differences of the exact projection of a smooth radiance field
    /// (non-zero at the horizon, so the gained/lost lune matters) over the
    /// tilted hemisphere, 6 bands. The model's error is set by the bottom
    /// row, whose height in θ is ~1/√M on the cosine-stratified grid and
    /// where the m = 0 functions vary fastest: it must fall at least like
    /// M^(−1/2) (per doubling of M and N: ≤ 0.75 ≈ 1/√2 + pre-asymptotic
    /// slack; measured 0.55–0.72), and the first 3 bands (9 coefficients,
    /// what diffuse and moderately glossy records read) must be within 5 %
    /// on the 32 × 96 grid (measured ≈ 2–3 %).
    #[test]
    fn rotation_gradient_converges_to_finite_differences() {
        use crate::hsh::basis::eval_basis_f64;
        use crate::hsh::quadrature::HemisphereQuadrature;
        use glam::{DQuat, DVec3};
        const N2: usize = 36;
        let radiance_at =
            |w: DVec3| 1.0 + 0.8 * w.x + 0.5 * w.y * w.y + 0.6 * w.x * w.z - 0.3 * w.y;
        let quadrature = HemisphereQuadrature::gauss_legendre_sqrt_cos(96, 192);
        // λ_i(θ) = ∫_{u_z>0} L(R u) H_i(u) du, R = exp(θ [a]×).
        let project = |axis: DVec3, theta: f64| {
            let r = DQuat::from_axis_angle(axis, theta);
            let mut out = [0.0f64; N2];
            for &(u, w) in &quadrature.nodes {
                let l = w * radiance_at(r * u);
                for (o, hi) in out.iter_mut().zip(eval_basis_f64::<N2>(u)) {
                    *o += l * hi;
                }
            }
            out
        };
        let h = 1e-3;
        let mut errors = Vec::new();
        for (m, n) in [(16usize, 48usize), (32, 96), (64, 192)] {
            let tables = BoundaryTables::hsh(m, n, 6);
            // Cell means of L (4 × 4 Gauss–Legendre in sin²θ and φ).
            let rule = gauss_legendre(4);
            let mut cells = Vec::with_capacity(m * n);
            for j in 0..m {
                for k in 0..n {
                    let mut acc = 0.0;
                    for &(x, wx) in &rule {
                        let s2 = (j as f64 + 0.5 * (x + 1.0)) / m as f64;
                        for &(y, wy) in &rule {
                            let phi =
                                std::f64::consts::TAU * (k as f64 + 0.5 * (y + 1.0)) / n as f64;
                            let st = s2.sqrt();
                            let w = DVec3::new(st * phi.cos(), st * phi.sin(), (1.0 - s2).sqrt());
                            acc += 0.25 * wx * wy * radiance_at(w);
                        }
                    }
                    cells.push(Rgb::splat(acc as f32));
                }
            }
            let mut g = [[Vec2::ZERO; MAX_COEFFICIENTS]; 3];
            tables.rotation_gradient(N2, &cells, &mut g);
            let mut worst = 0.0f64;
            for (axis, pick) in [(DVec3::X, 0usize), (DVec3::Y, 1)] {
                let (plus, minus) = (project(axis, h), project(axis, -h));
                let (mut diff, mut norm) = (0.0f64, 0.0f64);
                for i in 0..N2 {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    let est = if pick == 0 { g[0][i].x } else { g[0][i].y } as f64;
                    diff += (est - fd).powi(2);
                    norm += fd * fd;
                }
                assert!(norm.sqrt() > 0.1, "degenerate test: no rotational gradient");
                let rel = (diff / norm).sqrt();
                let (mut diff9, mut norm9) = (0.0f64, 0.0f64);
                for i in 0..9 {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    let est = if pick == 0 { g[0][i].x } else { g[0][i].y } as f64;
                    diff9 += (est - fd).powi(2);
                    norm9 += fd * fd;
                }
                let rel9 = (diff9 / norm9).sqrt();
                eprintln!("{m}×{n} axis {axis}: relative error {rel:.4}, 3 bands {rel9:.4}");
                if m == 32 {
                    assert!(rel9 < 0.05, "{m}×{n} axis {axis}: 3-band error {rel9}");
                }
                worst = worst.max(rel);
            }
            errors.push(worst);
        }
        for w in errors.windows(2) {
            assert!(w[1] < 0.75 * w[0], "slower than M^(-1/2): {errors:?}");
        }
    }
}
