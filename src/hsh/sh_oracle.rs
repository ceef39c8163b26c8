//! Full-sphere real spherical harmonics with an exact rotation: the
//! independent oracle that the HSH rotation is tested against (never used
//! for rendering: fitting SH to a hemisphere is ill-conditioned and needs
//! ≥ 3n SH bands for n HSH bands, ARCHITECTURE.md).
//!
//! # References
//! - J. Ivanic, K. Ruedenberg, "Rotation Matrices for Real Spherical
//!   Harmonics. Direct Determination by Recursion", J. Phys. Chem. 100(15),
//!   6342–6347, 1996, Tables 1 (u, v, w) and 2 (U, V, W and the helper P),
//!   with the "Additions and Corrections", J. Phys. Chem. A 102(45),
//!   9099–9100, 1998.
//!
//! # Conventions
//! Same frame, index `i = l² + l + m` and phase as the HSH
//! ([module header](super)): `Y_l^m = √2 K cos(mφ) P_l^m(cos θ)` (m > 0),
//! `K P_l^0`, `√2 K sin(|m|φ) P_l^|m|` (m < 0), with
//! `K = √((2l+1)/(4π) · (l−|m|)!/(l+|m|)!)` and the Condon–Shortley phase in
//! P_l^m. Ivanic–Ruedenberg's recursion is written for real harmonics
//! without that phase (band 1 ∝ (y, z, x)); with it, `Y_cs = (−1)^m Y`, so
//! the rotation block is conjugated: `D_cs[m][m'] = (−1)^{m+m'} D[m][m']`.
//! The rotation is active: `λ' = D(R) λ` are the coefficients of
//! `f(R⁻¹ ω)`. Heap-allocated (test tooling).

use glam::{DMat3, DVec3};
use std::f64::consts::PI;

use super::basis::eval_basis_f64;
use super::quadrature::{gauss_legendre, HemisphereQuadrature};
use super::MAX_COEFFICIENTS;

/// All `bands²` real SH values at a unit direction (any z), written to
/// `out[..bands²]`, by the normalised recurrence in cos θ with cos/sin(mφ)
/// from φ = atan2(y, x).
pub fn eval_sh(bands: usize, direction: DVec3, out: &mut [f64]) {
    assert!(out.len() >= bands * bands);
    let z = direction.z.clamp(-1.0, 1.0);
    let sin_theta = (1.0 - z * z).max(0.0).sqrt();
    let phi = direction.y.atan2(direction.x);
    // N_m^m = K_m^m P_m^m, N_0^0 = 1/√(4π), N_m^m = −√((2m+1)/(2m)) sin θ N_{m−1}^{m−1}.
    let mut n_mm = 1.0 / (4.0 * PI).sqrt();
    for m in 0..bands {
        if m > 0 {
            n_mm *= -((2 * m + 1) as f64 / (2 * m) as f64).sqrt() * sin_theta;
        }
        let (sin_m, cos_m) = (m as f64 * phi).sin_cos();
        let (mut prev, mut cur) = (0.0, n_mm);
        for l in m..bands {
            if l == m + 1 {
                (prev, cur) = (cur, ((2 * m + 3) as f64).sqrt() * z * cur);
            } else if l > m + 1 {
                let (lf, mf) = (l as f64, m as f64);
                let a = ((4.0 * lf * lf - 1.0) / (lf * lf - mf * mf)).sqrt();
                let b = ((2.0 * lf + 1.0) / (2.0 * lf - 3.0) * ((lf - 1.0) * (lf - 1.0) - mf * mf)
                    / (lf * lf - mf * mf))
                    .sqrt();
                (prev, cur) = (cur, a * z * cur - b * prev);
            }
            let centre = l * l + l;
            if m == 0 {
                out[centre] = cur;
            } else {
                out[centre + m] = std::f64::consts::SQRT_2 * cur * cos_m;
                out[centre - m] = std::f64::consts::SQRT_2 * cur * sin_m;
            }
        }
    }
}

/// Block-diagonal SH rotation: one (2l+1) × (2l+1) block per band, row-major,
/// indexed [m + l][m' + l].
#[derive(Clone, Debug)]
pub struct ShRotation {
    /// Band count.
    pub bands: usize,
    /// Blocks for l = 0..bands.
    pub blocks: Vec<Vec<f64>>,
}

/// Block entry [a][b] of band l (a, b ∈ −l..=l).
#[inline]
fn at(block: &[f64], l: i32, a: i32, b: i32) -> f64 {
    let size = (2 * l + 1) as usize;
    block[(a + l) as usize * size + (b + l) as usize]
}

impl ShRotation {
    /// The exact rotation matrices of the active rotation `r` for `bands`
    /// bands by the Ivanic–Ruedenberg recursion (see the module doc).
    pub fn ivanic_ruedenberg(r: &DMat3, bands: usize) -> ShRotation {
        let e = |i: usize, j: usize| r.col(j)[i];
        // Band 1 without the phase: real SH ∝ (y, z, x) for m = −1, 0, 1.
        let axis = |m: i32| [1usize, 2, 0][(m + 1) as usize];
        let mut r1 = vec![0.0; 9];
        for a in -1..=1 {
            for b in -1..=1 {
                r1[((a + 1) * 3 + b + 1) as usize] = e(axis(a), axis(b));
            }
        }
        let mut blocks: Vec<Vec<f64>> = vec![vec![1.0]];
        if bands > 1 {
            blocks.push(r1.clone());
        }
        for l in 2..bands as i32 {
            let prev = &blocks[(l - 1) as usize];
            let size = (2 * l + 1) as usize;
            let mut block = vec![0.0; size * size];
            // Ivanic–Ruedenberg Table 2, helper P (with the 1998 correction).
            let p = |i: i32, a: i32, b: i32| -> f64 {
                let r1 = |x: i32, y: i32| r1[((x + 1) * 3 + y + 1) as usize];
                if b == l {
                    r1(i, 1) * at(prev, l - 1, a, l - 1) - r1(i, -1) * at(prev, l - 1, a, -l + 1)
                } else if b == -l {
                    r1(i, 1) * at(prev, l - 1, a, -l + 1) + r1(i, -1) * at(prev, l - 1, a, l - 1)
                } else {
                    r1(i, 0) * at(prev, l - 1, a, b)
                }
            };
            for m in -l..=l {
                for n in -l..=l {
                    // Table 1: u, v, w.
                    let d = if m == 0 { 1.0 } else { 0.0 };
                    let denominator = if n.abs() == l {
                        (2 * l * (2 * l - 1)) as f64
                    } else {
                        ((l + n) * (l - n)) as f64
                    };
                    let am = m.abs();
                    let u = (((l + m) * (l - m)) as f64 / denominator).sqrt();
                    let v = 0.5
                        * ((1.0 + d) * ((l + am - 1) * (l + am)) as f64 / denominator).sqrt()
                        * (1.0 - 2.0 * d);
                    let w =
                        -0.5 * (((l - am - 1) * (l - am)) as f64 / denominator).sqrt() * (1.0 - d);
                    // Table 2: U, V, W (terms with zero coefficient skipped:
                    // they would index outside band l − 1).
                    let mut value = 0.0;
                    if u != 0.0 {
                        value += u * p(0, m, n);
                    }
                    if v != 0.0 {
                        let big_v = if m == 0 {
                            p(1, 1, n) + p(-1, -1, n)
                        } else if m > 0 {
                            let delta: f64 = if m == 1 { 1.0 } else { 0.0 };
                            p(1, m - 1, n) * (1.0 + delta).sqrt() - p(-1, -m + 1, n) * (1.0 - delta)
                        } else {
                            let delta: f64 = if m == -1 { 1.0 } else { 0.0 };
                            p(1, m + 1, n) * (1.0 - delta) + p(-1, -m - 1, n) * (1.0 + delta).sqrt()
                        };
                        value += v * big_v;
                    }
                    if w != 0.0 {
                        let big_w = if m > 0 {
                            p(1, m + 1, n) + p(-1, -m - 1, n)
                        } else {
                            p(1, m - 1, n) - p(-1, -m + 1, n)
                        };
                        value += w * big_w;
                    }
                    block[(m + l) as usize * size + (n + l) as usize] = value;
                }
            }
            blocks.push(block);
        }
        // Condon–Shortley conjugation.
        for (l, block) in blocks.iter_mut().enumerate() {
            let size = 2 * l + 1;
            for a in 0..size {
                for b in 0..size {
                    if (a + b) % 2 == 1 {
                        block[a * size + b] = -block[a * size + b];
                    }
                }
            }
        }
        blocks.truncate(bands.max(1));
        ShRotation { bands, blocks }
    }

    /// The same matrices by direct re-projection,
    /// `D_ij = ∫_{S²} Y_i(ω) Y_j(R⁻¹ω) dω`, with a product Gauss rule that is
    /// exact for the band-limited integrand (an independent check of
    /// [`ShRotation::ivanic_ruedenberg`]).
    pub fn by_reprojection(r: &DMat3, bands: usize) -> ShRotation {
        let n2 = bands * bands;
        let rule = gauss_legendre(bands + 1);
        let n_phi = 2 * bands + 1;
        let inverse = r.transpose();
        let mut blocks: Vec<Vec<f64>> = (0..bands).map(|l| vec![0.0; (2 * l + 1).pow(2)]).collect();
        let (mut y, mut y_rot) = (vec![0.0; n2], vec![0.0; n2]);
        for &(z, wz) in &rule {
            let s = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..n_phi {
                let phi = 2.0 * PI * (j as f64 + 0.5) / n_phi as f64;
                let d = DVec3::new(s * phi.cos(), s * phi.sin(), z);
                let w = wz * 2.0 * PI / n_phi as f64;
                eval_sh(bands, d, &mut y);
                eval_sh(bands, inverse * d, &mut y_rot);
                for (l, block) in blocks.iter_mut().enumerate() {
                    let size = 2 * l + 1;
                    let centre = l * l;
                    for a in 0..size {
                        for b in 0..size {
                            block[a * size + b] += w * y[centre + a] * y_rot[centre + b];
                        }
                    }
                }
            }
        }
        ShRotation { bands, blocks }
    }

    /// `D x` for `x` of length bands².
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.bands * self.bands];
        for (l, block) in self.blocks.iter().enumerate() {
            let size = 2 * l + 1;
            let centre = l * l;
            for a in 0..size {
                out[centre + a] = (0..size).map(|b| block[a * size + b] * x[centre + b]).sum();
            }
        }
        out
    }
}

/// A hemisphere rule accurate for products of SH of `sh_bands` bands and
/// HSH of `hsh_bands` bands (Gauss–Legendre in √cos θ, which makes the HSH
/// factor (cos θ)^{m/2} polynomial; exact up to round-off).
pub fn oracle_quadrature(sh_bands: usize, hsh_bands: usize) -> HemisphereQuadrature {
    HemisphereQuadrature::gauss_legendre_sqrt_cos(
        sh_bands + hsh_bands + 8,
        2 * (sh_bands + hsh_bands) + 2,
    )
}

/// SH coefficients (`sh_bands` bands) of the HSH reconstruction of
/// `hsh[..hsh_bands²]` extended by zero below the horizon.
pub fn hsh_to_sh(hsh_bands: usize, hsh: &[f64], sh_bands: usize) -> Vec<f64> {
    let quadrature = oracle_quadrature(sh_bands, hsh_bands);
    let mut out = vec![0.0; sh_bands * sh_bands];
    let mut y = vec![0.0; sh_bands * sh_bands];
    for &(d, w) in &quadrature.nodes {
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(d);
        let f: f64 = hsh[..hsh_bands * hsh_bands]
            .iter()
            .zip(h.iter())
            .map(|(c, b)| c * b)
            .sum();
        eval_sh(sh_bands, d, &mut y);
        for (o, yk) in out.iter_mut().zip(&y) {
            *o += w * f * yk;
        }
    }
    out
}

/// HSH coefficients (`hsh_bands` bands) of the SH function `sh` restricted
/// to the upper hemisphere.
pub fn sh_to_hsh(sh_bands: usize, sh: &[f64], hsh_bands: usize) -> Vec<f64> {
    let quadrature = oracle_quadrature(sh_bands, hsh_bands);
    let n2 = hsh_bands * hsh_bands;
    let mut out = vec![0.0; n2];
    let mut y = vec![0.0; sh_bands * sh_bands];
    for &(d, w) in &quadrature.nodes {
        eval_sh(sh_bands, d, &mut y);
        let g: f64 = sh.iter().zip(&y).map(|(c, b)| c * b).sum();
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(d);
        for (o, b) in out.iter_mut().zip(h.iter()) {
            *o += w * g * b;
        }
    }
    out
}

/// The oracle rotation of HSH coefficients: HSH → SH (`sh_bands` bands) →
/// exact SH rotation by `r` (active) → HSH. Converges to the exact
/// zero-extended tilt as `sh_bands` grows, slowly unless the reconstruction
/// nearly vanishes at the horizon (the zero extension is discontinuous).
pub fn rotate_hsh_via_sh(hsh_bands: usize, hsh: &[f64], r: &DMat3, sh_bands: usize) -> Vec<f64> {
    let sh = hsh_to_sh(hsh_bands, hsh, sh_bands);
    let rotated = ShRotation::ivanic_ruedenberg(r, sh_bands).apply(&sh);
    sh_to_hsh(sh_bands, &rotated, hsh_bands)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsh_sh_oracle_orthonormal() {
        // Full-sphere Gauss product rule, exact for degree ≤ 2·5 products.
        let bands = 6;
        let rule = gauss_legendre(bands + 1);
        let n_phi = 2 * bands + 1;
        let n2 = bands * bands;
        let mut gram = vec![0.0; n2 * n2];
        let mut y = vec![0.0; n2];
        for &(z, wz) in &rule {
            let s = (1.0 - z * z).sqrt();
            for j in 0..n_phi {
                let phi = 2.0 * PI * (j as f64 + 0.5) / n_phi as f64;
                eval_sh(bands, DVec3::new(s * phi.cos(), s * phi.sin(), z), &mut y);
                for a in 0..n2 {
                    for b in 0..n2 {
                        gram[a * n2 + b] += wz * 2.0 * PI / n_phi as f64 * y[a] * y[b];
                    }
                }
            }
        }
        for a in 0..n2 {
            for b in 0..n2 {
                let expected = if a == b { 1.0 } else { 0.0 };
                // Exact rule: round-off only.
                assert!((gram[a * n2 + b] - expected).abs() < 1e-12);
            }
        }
    }
}
