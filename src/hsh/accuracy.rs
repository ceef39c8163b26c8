//! `radcache hsh accuracy`: how accurate the HSH tools are, as figures a
//! researcher can quote.
//!
//! (a) **Orthonormality**: `max_ij |G_ij − δ_ij|` of the Gram matrix
//!     `G_ij = ∫_{Ω+} H_i H_j dω` per band count, by a rule that is exact for
//!     it (Gauss–Legendre in √cos θ, 32 nodes × 32 uniform φ: polynomial
//!     degree ≤ 63 in s, trigonometric degree < 32), so the figure is the
//!     round-off of the basis evaluation (f64 fast path; `max_error_f32` for
//!     the f32 fast path).
//! (b) **Projection error** of BRDF lobes × cos θi: relative L2 error
//!     `‖f − P_n f‖ / ‖f‖` over the hemisphere, with P_n the projection onto
//!     n bands, for
//!     - Phong: `f(ωi) = (e+2)/(2π) · max(0, r·ωi)^e · cos θi`, r the mirror
//!       direction of ωo = (sin θo, 0, cos θo), e ∈ {5, 10, 20, 50, 100};
//!     - GGX: `f(ωi) = f_r(ωo, ωi) cos θi = D(h) G1(ωo) G1(ωi) / (4 cos θo)`
//!       (Walter et al. 2007, eqs. 33–34, Smith G1 of GGX; Fresnel = 1; the
//!       height-uncorrelated G of the renderer's `brdf::microfacet`),
//!       α ∈ {0.1, …, 0.5};
//!     each at θo ∈ {0°, 45°, 70°}. Coefficients and the residual are both
//!     integrated with Gauss–Legendre in √cos θ, 96 nodes × 384 uniform φ
//!     (converged: against 384 × 1536 nodes no figure moves by more than
//!     2e-9 relative; the sharpest lobe, GGX α = 0.1 at θo = 70°, needs the
//!     384 φ nodes: with 192 it is off by 2e-4 relative; tested at 1e-6).
//! (c) **Rotation operator error**: for each listed tilt β, the spectral
//!     norm `‖T_table(β_p) − T_direct(β_p)‖₂` of the n-band operators at the
//!     probe angle β_p, the midpoint of the table interval [β_k, β_{k+1}] that
//!     holds β (where linear interpolation errs most), T_direct integrated
//!     afresh at β_p by [`TiltOperator::project`]. The exact tilt is a
//!     contraction, so this is the largest error of a rotated coefficient
//!     vector relative to its norm before rotation. `node_error` is the same
//!     norm at the node β_k against a quadrature of twice the order (storage
//!     and quadrature error of the table), `frobenius_error` the Frobenius
//!     norm at β_p.

use std::fmt;
use std::time::Instant;

use glam::DVec3;
use serde_json::{json, Value};

use super::basis::{eval_basis, eval_basis_f64};
use super::quadrature::HemisphereQuadrature;
use super::rotation::{
    block_sizes, tilt_interval, tilt_node, tilt_table, TiltOperator, TiltQuadrature, TILT_MAX_DEG,
    TILT_NODES,
};
use super::{HshError, MAX_BANDS, MAX_COEFFICIENTS};

/// Phong exponents of part (b).
pub const PHONG_EXPONENTS: [u32; 5] = [5, 10, 20, 50, 100];
/// GGX widths α of part (b).
pub const GGX_ALPHAS: [f64; 5] = [0.1, 0.2, 0.3, 0.4, 0.5];
/// Outgoing elevations θo (degrees) of part (b).
pub const THETA_O_DEG: [f64; 3] = [0.0, 45.0, 70.0];
/// Tilts (degrees) of part (c).
pub const TILT_DEG: [f64; 5] = [1.0, 5.0, 10.0, 20.0, 30.0];

/// The rule of part (b): Gauss–Legendre in √cos θ × uniform φ.
pub fn lobe_quadrature() -> HemisphereQuadrature {
    HemisphereQuadrature::gauss_legendre_sqrt_cos(96, 384)
}

/// The rule of part (a), exact for the Gram matrix of ≤ 10 bands.
pub fn gram_quadrature() -> HemisphereQuadrature {
    HemisphereQuadrature::gauss_legendre_sqrt_cos(32, 32)
}

/// Normalised Phong lobe × cos θi, `(e+2)/(2π) max(0, r·ωi)^e cos θi`, r the
/// mirror direction of ωo at elevation `theta_o` (radians) in the xz-plane.
pub fn phong_lobe(exponent: f64, theta_o: f64) -> impl Fn(DVec3) -> f64 {
    let r = DVec3::new(-theta_o.sin(), 0.0, theta_o.cos());
    let norm = (exponent + 2.0) / (2.0 * std::f64::consts::PI);
    move |wi: DVec3| norm * r.dot(wi).max(0.0).powf(exponent) * wi.z.max(0.0)
}

/// GGX lobe × cos θi, `D(h) G1(ωo) G1(ωi) / (4 cos θo)` with F = 1, for ωo at
/// elevation `theta_o` (radians) in the xz-plane, f64.
pub fn ggx_lobe(alpha: f64, theta_o: f64) -> impl Fn(DVec3) -> f64 {
    let wo = DVec3::new(theta_o.sin(), 0.0, theta_o.cos());
    let a2 = alpha * alpha;
    // G1 = 2 cos θ / (cos θ + √(cos²θ + α² sin²θ)) (Walter et al. 2007, eq. 34).
    let g1 = move |v: DVec3| {
        let c = v.z.max(0.0);
        2.0 * c / (c + (c * c + a2 * (v.x * v.x + v.y * v.y)).sqrt())
    };
    let g1_o = g1(wo);
    move |wi: DVec3| {
        if wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        // D = 1 / (π α² ((h_x² + h_y²)/α² + h_z²)²) (eq. 33, cancellation-free form).
        let q = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
        let d = 1.0 / (std::f64::consts::PI * a2 * q * q);
        d * g1_o * g1(wi) / (4.0 * wo.z)
    }
}

/// Relative L2 truncation errors `‖f − P_n f‖ / ‖f‖` for n = 0..=10 (entry n)
/// with coefficients and residuals integrated by `quadrature`.
pub fn truncation_errors(
    quadrature: &HemisphereQuadrature,
    f: impl Fn(DVec3) -> f64,
) -> [f64; MAX_BANDS + 1] {
    let values: Vec<f64> = quadrature.nodes.iter().map(|&(d, _)| f(d)).collect();
    // Coefficients of all 10 bands (those of n bands are the leading n²).
    let mut lambda = [0.0f64; MAX_COEFFICIENTS];
    for (&(d, w), &v) in quadrature.nodes.iter().zip(&values) {
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(d);
        for (c, b) in lambda.iter_mut().zip(h.iter()) {
            *c += w * v * b;
        }
    }
    // Residual of each truncation, band by band.
    let mut residual = [0.0f64; MAX_BANDS + 1];
    let mut norm = 0.0;
    for (&(d, w), &v) in quadrature.nodes.iter().zip(&values) {
        let h = eval_basis_f64::<MAX_COEFFICIENTS>(d);
        norm += w * v * v;
        let mut reconstruction = 0.0;
        residual[0] += w * v * v;
        for l in 0..MAX_BANDS {
            for i in l * l..(l + 1) * (l + 1) {
                reconstruction += lambda[i] * h[i];
            }
            residual[l + 1] += w * (v - reconstruction) * (v - reconstruction);
        }
    }
    residual.map(|r| (r / norm).sqrt())
}

/// `max_ij |G_ij − δ_ij|` over the leading n² × n² block, for n = 0..=10
/// (entry n), in f64 (`single = false`) or with the f32 fast path.
pub fn gram_errors(quadrature: &HemisphereQuadrature, single: bool) -> [f64; MAX_BANDS + 1] {
    let mut gram = vec![0.0f64; MAX_COEFFICIENTS * MAX_COEFFICIENTS];
    for &(d, w) in &quadrature.nodes {
        let h: [f64; MAX_COEFFICIENTS] = if single {
            eval_basis::<MAX_COEFFICIENTS>(d.as_vec3()).map(|v| v as f64)
        } else {
            eval_basis_f64::<MAX_COEFFICIENTS>(d)
        };
        for i in 0..MAX_COEFFICIENTS {
            let wi = w * h[i];
            let row = &mut gram[i * MAX_COEFFICIENTS..(i + 1) * MAX_COEFFICIENTS];
            for (g, b) in row.iter_mut().zip(h.iter()) {
                *g += wi * b;
            }
        }
    }
    let mut out = [0.0f64; MAX_BANDS + 1];
    for (n, o) in out.iter_mut().enumerate() {
        let n2 = n * n;
        for i in 0..n2 {
            for j in 0..n2 {
                let expected = if i == j { 1.0 } else { 0.0 };
                *o = o.max((gram[i * MAX_COEFFICIENTS + j] - expected).abs());
            }
        }
    }
    out
}

/// Largest singular value of the k × k row-major matrix `a` (cyclic Jacobi
/// on AᵀA, Golub & Van Loan, "Matrix Computations", 4th ed., §8.5).
pub fn spectral_norm(a: &[f64], k: usize) -> f64 {
    if k == 0 {
        return 0.0;
    }
    let mut s = vec![0.0f64; k * k];
    for i in 0..k {
        for j in 0..k {
            s[i * k + j] = (0..k).map(|r| a[r * k + i] * a[r * k + j]).sum();
        }
    }
    for _sweep in 0..100 {
        let off: f64 = (0..k)
            .flat_map(|i| (0..k).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| s[i * k + j] * s[i * k + j])
            .sum();
        let diag: f64 = (0..k).map(|i| s[i * k + i] * s[i * k + i]).sum();
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = s[p * k + q];
                if apq == 0.0 {
                    continue;
                }
                // Rotation that zeroes s[p][q] (GVL Algorithm 8.5.1).
                let tau = (s[q * k + q] - s[p * k + p]) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let t = if tau == 0.0 { 1.0 } else { t };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let sn = t * c;
                for r in 0..k {
                    let (x, y) = (s[r * k + p], s[r * k + q]);
                    s[r * k + p] = c * x - sn * y;
                    s[r * k + q] = sn * x + c * y;
                }
                for r in 0..k {
                    let (x, y) = (s[p * k + r], s[q * k + r]);
                    s[p * k + r] = c * x - sn * y;
                    s[q * k + r] = sn * x + c * y;
                }
            }
        }
    }
    (0..k)
        .map(|i| s[i * k + i])
        .fold(0.0f64, f64::max)
        .max(0.0)
        .sqrt()
}

/// Spectral and Frobenius norms of `a − b` (block diagonal: the larger block norm).
pub fn operator_distance(a: &TiltOperator, b: &TiltOperator) -> (f64, f64) {
    assert_eq!(a.bands, b.bands);
    let (ne, no) = block_sizes(a.bands);
    let diff = |x: &[f64], y: &[f64]| -> Vec<f64> { x.iter().zip(y).map(|(p, q)| p - q).collect() };
    let (de, d_o) = (diff(&a.even, &b.even), diff(&a.odd, &b.odd));
    let spectral = spectral_norm(&de, ne).max(spectral_norm(&d_o, no));
    let frobenius = de.iter().chain(&d_o).map(|v| v * v).sum::<f64>().sqrt();
    (spectral, frobenius)
}

/// One row of part (a).
#[derive(Clone, Debug, PartialEq)]
pub struct OrthonormalityRow {
    pub bands: usize,
    /// max |G − I| with the f64 fast path.
    pub max_error: f64,
    /// max |G − I| with the f32 fast path.
    pub max_error_f32: f64,
}

/// One Phong row of part (b).
#[derive(Clone, Debug, PartialEq)]
pub struct PhongRow {
    pub exponent: u32,
    pub theta_o_deg: f64,
    pub bands: usize,
    pub rel_l2_error: f64,
}

/// One GGX row of part (b).
#[derive(Clone, Debug, PartialEq)]
pub struct GgxRow {
    pub alpha: f64,
    pub theta_o_deg: f64,
    pub bands: usize,
    pub rel_l2_error: f64,
}

/// One row of part (c).
#[derive(Clone, Debug, PartialEq)]
pub struct RotationRow {
    pub bands: usize,
    /// The listed tilt β (degrees).
    pub tilt_deg: f64,
    /// Where the interpolated table is compared: the midpoint of the table
    /// interval that holds β (degrees).
    pub probe_deg: f64,
    /// That table interval [β_k, β_{k+1}] (degrees).
    pub interval_deg: (f64, f64),
    /// Spectral norm of the interpolation error at the probe.
    pub operator_error: f64,
    /// Frobenius norm of the interpolation error at the probe.
    pub frobenius_error: f64,
    /// Spectral norm of (stored table at β_k − double-order re-projection at β_k).
    pub node_error: f64,
}

/// The accuracy report (see the module doc); print with `Display`, or
/// [`AccuracyReport::to_json`].
#[derive(Clone, Debug, PartialEq)]
pub struct AccuracyReport {
    pub orthonormality: Vec<OrthonormalityRow>,
    pub phong: Vec<PhongRow>,
    pub ggx: Vec<GgxRow>,
    pub rotation: Vec<RotationRow>,
    /// Wall-clock seconds to compute the report (including the table build
    /// if it was not built before).
    pub seconds: f64,
}

/// Compute the report. `bands = None`: n = 2..=10 for (a) and 3..=10 for (b)
/// and (c); `Some(n)`: that band count only (2 ≤ n ≤ 10, else
/// [`HshError::BandsOutOfRange`]). About a second in release builds.
pub fn accuracy_report(bands: Option<usize>) -> Result<AccuracyReport, HshError> {
    let start = Instant::now();
    let (ortho_bands, other_bands): (Vec<usize>, Vec<usize>) = match bands {
        None => ((2..=MAX_BANDS).collect(), (3..=MAX_BANDS).collect()),
        Some(n) if (2..=MAX_BANDS).contains(&n) => (vec![n], vec![n]),
        Some(n) => return Err(HshError::BandsOutOfRange(n)),
    };

    // (a) Orthonormality.
    let gram_rule = gram_quadrature();
    let (g64, g32) = (
        gram_errors(&gram_rule, false),
        gram_errors(&gram_rule, true),
    );
    let orthonormality = ortho_bands
        .iter()
        .map(|&n| OrthonormalityRow {
            bands: n,
            max_error: g64[n],
            max_error_f32: g32[n],
        })
        .collect();

    // (b) Lobe truncation errors.
    let rule = lobe_quadrature();
    let mut phong = Vec::new();
    let mut ggx = Vec::new();
    for &theta_o_deg in &THETA_O_DEG {
        let theta_o = theta_o_deg.to_radians();
        for &exponent in &PHONG_EXPONENTS {
            let errors = truncation_errors(&rule, phong_lobe(exponent as f64, theta_o));
            phong.extend(other_bands.iter().map(|&n| PhongRow {
                exponent,
                theta_o_deg,
                bands: n,
                rel_l2_error: errors[n],
            }));
        }
        for &alpha in &GGX_ALPHAS {
            let errors = truncation_errors(&rule, ggx_lobe(alpha, theta_o));
            ggx.extend(other_bands.iter().map(|&n| GgxRow {
                alpha,
                theta_o_deg,
                bands: n,
                rel_l2_error: errors[n],
            }));
        }
    }
    phong.sort_by(|a, b| {
        (a.exponent, a.theta_o_deg.to_bits(), a.bands).cmp(&(
            b.exponent,
            b.theta_o_deg.to_bits(),
            b.bands,
        ))
    });
    ggx.sort_by(|a, b| {
        (a.alpha.to_bits(), a.theta_o_deg.to_bits(), a.bands).cmp(&(
            b.alpha.to_bits(),
            b.theta_o_deg.to_bits(),
            b.bands,
        ))
    });

    // (c) Tilt table against direct re-projection.
    let table = tilt_table();
    let largest = *other_bands.iter().max().unwrap_or(&MAX_BANDS);
    let fine = TiltQuadrature {
        psi_count: 2 * table.quadrature().psi_count,
        chi_count: 2 * table.quadrature().chi_count,
    };
    let mut rotation = Vec::new();
    for &tilt_deg in &TILT_DEG {
        // The table interval that holds the tilt, and its midpoint.
        let (node, _) = tilt_interval(tilt_deg.to_radians()).expect("report tilts are tabulated");
        let interval = (tilt_node(node), tilt_node(node + 1));
        let probe = 0.5 * (interval.0 + interval.1);
        let direct = TiltOperator::project(largest, probe, table.quadrature());
        let reference = TiltOperator::project(largest, interval.0, fine);
        for &n in &other_bands {
            let interpolated = table
                .interpolated(n, probe)
                .expect("report tilts are tabulated");
            let (operator_error, frobenius_error) =
                operator_distance(&interpolated, &direct.truncate(n));
            let (node_error, _) =
                operator_distance(&table.at_node(n, node), &reference.truncate(n));
            rotation.push(RotationRow {
                bands: n,
                tilt_deg,
                probe_deg: probe.to_degrees(),
                interval_deg: (interval.0.to_degrees(), interval.1.to_degrees()),
                operator_error,
                frobenius_error,
                node_error,
            });
        }
    }
    rotation.sort_by_key(|r| (r.bands, r.tilt_deg.to_bits()));

    Ok(AccuracyReport {
        orthonormality,
        phong,
        ggx,
        rotation,
        seconds: start.elapsed().as_secs_f64(),
    })
}

impl AccuracyReport {
    /// The report as one JSON object:
    /// `{"orthonormality": [{"bands", "max_error", …}], "phong": [{"exponent",
    /// "theta_o_deg", "bands", "rel_l2_error"}], "ggx": [{"alpha",
    /// "theta_o_deg", "bands", "rel_l2_error"}], "rotation": [{"bands",
    /// "tilt_deg", "operator_error", …}], …}` (extra keys: per-row details,
    /// `"method"` describing each part, `"seconds"`).
    pub fn to_json(&self) -> Value {
        let table = tilt_table().quadrature();
        let lobe = lobe_quadrature();
        let gram = gram_quadrature();
        json!({
            "orthonormality": self.orthonormality.iter().map(|r| json!({
                "bands": r.bands, "max_error": r.max_error, "max_error_f32": r.max_error_f32,
            })).collect::<Vec<_>>(),
            "phong": self.phong.iter().map(|r| json!({
                "exponent": r.exponent, "theta_o_deg": r.theta_o_deg, "bands": r.bands,
                "rel_l2_error": r.rel_l2_error,
            })).collect::<Vec<_>>(),
            "ggx": self.ggx.iter().map(|r| json!({
                "alpha": r.alpha, "theta_o_deg": r.theta_o_deg, "bands": r.bands,
                "rel_l2_error": r.rel_l2_error,
            })).collect::<Vec<_>>(),
            "rotation": self.rotation.iter().map(|r| json!({
                "bands": r.bands, "tilt_deg": r.tilt_deg, "operator_error": r.operator_error,
                "probe_deg": r.probe_deg, "interval_deg": [r.interval_deg.0, r.interval_deg.1],
                "frobenius_error": r.frobenius_error,
                "node_error": r.node_error,
            })).collect::<Vec<_>>(),
            "method": {
                "orthonormality": format!(
                    "max |G - I|, Gram matrix by Gauss-Legendre in sqrt(cos theta) x uniform phi, {} x {} nodes (exact)",
                    gram.polar_count, gram.azimuth_count),
                "projection": format!(
                    "relative L2 error ||f - P_n f|| / ||f|| over the hemisphere, Gauss-Legendre in sqrt(cos theta) x uniform phi, {} x {} nodes; phong = (e+2)/(2 pi) max(0, r.wi)^e cos(theta_i); ggx = D G1(wo) G1(wi) / (4 cos theta_o), F = 1",
                    lobe.polar_count, lobe.azimuth_count),
                "rotation": format!(
                    "spectral norm of (linearly interpolated tilt table - direct re-projection) at probe_deg, the midpoint of the table interval interval_deg that holds tilt_deg; table of {} nodes from 0 to {} deg (steps 0.125 deg at 0 to 0.875 deg at the top), quadrature {} x {} (psi x chi); node_error: table at the interval's lower node vs a quadrature of twice the order",
                    TILT_NODES, TILT_MAX_DEG, table.psi_count, table.chi_count),
            },
            "seconds": self.seconds,
        })
    }
}

impl fmt::Display for AccuracyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bands: Vec<usize> = {
            let mut b: Vec<usize> = self.phong.iter().map(|r| r.bands).collect();
            b.sort_unstable();
            b.dedup();
            b
        };
        writeln!(f, "HSH accuracy (Gautron et al. 2004 basis; radcache::hsh)")?;
        writeln!(f)?;
        writeln!(
            f,
            "(a) Orthonormality over the hemisphere: max |Gram - I| (exact quadrature)"
        )?;
        writeln!(f, "  bands   f64 fast path   f32 fast path")?;
        for r in &self.orthonormality {
            writeln!(
                f,
                "  {:>5}   {:>13.2e}   {:>13.2e}",
                r.bands, r.max_error, r.max_error_f32
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "(b) Relative L2 projection error ||f - P_n f|| / ||f|| (percent) of lobe x cos(theta_i)"
        )?;
        let header = |f: &mut fmt::Formatter<'_>, label: &str| -> fmt::Result {
            write!(f, "  {label:<18}")?;
            for n in &bands {
                write!(f, " {:>7}", format!("n={n}"))?;
            }
            writeln!(f)
        };
        header(f, "Phong e, theta_o")?;
        for &e in &PHONG_EXPONENTS {
            for &t in &THETA_O_DEG {
                let rows: Vec<&PhongRow> = self
                    .phong
                    .iter()
                    .filter(|r| r.exponent == e && r.theta_o_deg == t)
                    .collect();
                if rows.is_empty() {
                    continue;
                }
                write!(f, "  {:<18}", format!("e={e:<4} {t:>3}°"))?;
                for r in rows {
                    write!(f, " {:>7.3}", 100.0 * r.rel_l2_error)?;
                }
                writeln!(f)?;
            }
        }
        header(f, "GGX alpha, theta_o")?;
        for &a in &GGX_ALPHAS {
            for &t in &THETA_O_DEG {
                let rows: Vec<&GgxRow> = self
                    .ggx
                    .iter()
                    .filter(|r| r.alpha == a && r.theta_o_deg == t)
                    .collect();
                if rows.is_empty() {
                    continue;
                }
                write!(f, "  {:<18}", format!("a={a:<4} {t:>3}°"))?;
                for r in rows {
                    write!(f, " {:>7.3}", 100.0 * r.rel_l2_error)?;
                }
                writeln!(f)?;
            }
        }
        writeln!(f)?;
        writeln!(
            f,
            "(c) Tilt operator error (percent, spectral norm): interpolated table vs direct re-projection"
        )?;
        writeln!(
            f,
            "    at the midpoint of the table interval holding each tilt"
        )?;
        let tilts: Vec<f64> = TILT_DEG.to_vec();
        write!(f, "  {:<18}", "bands")?;
        for t in &tilts {
            write!(f, " {:>7}", format!("{t}°"))?;
        }
        writeln!(f, "   table-at-node error (max)")?;
        let mut rotation_bands: Vec<usize> = self.rotation.iter().map(|r| r.bands).collect();
        rotation_bands.dedup();
        for n in rotation_bands {
            write!(f, "  {n:<18}")?;
            let mut node = 0.0f64;
            for t in &tilts {
                if let Some(r) = self
                    .rotation
                    .iter()
                    .find(|r| r.bands == n && r.tilt_deg == *t)
                {
                    write!(f, " {:>7.4}", 100.0 * r.operator_error)?;
                    node = node.max(r.node_error);
                }
            }
            writeln!(f, "   {node:.1e}")?;
        }
        writeln!(f)?;
        writeln!(f, "computed in {:.2} s", self.seconds)
    }
}
