//! BRDFs pre-projected into hemispherical harmonics: the tables that let the
//! radiance cache shade with one dot product (ARCHITECTURE.md, "BRDF
//! pre-projection"; Křivánek et al., TVCG 2005, §4; Gautron et al. 2004, §4).
//!
//! For outgoing `wo` the table holds, per colour channel,
//! `f_i(wo) = ∫_Ω+ f_r(wo, wi) cos θi H_i(wi) dωi`, so that for incident
//! radiance with HSH coefficients λ (same local frame)
//! `L_o(wo) = ∫ L f_r cos dωi = Σ_i λ_i f_i(wo)` up to the band limit.
//!
//! # Layout
//! - **Isotropic** BRDFs (f invariant under a common rotation of wo, wi about
//!   z, as the model declares: [`AnyBrdf::is_isotropic`]): `f_i(θo)` at
//!   φo = 0 on `THETA_BINS` nodes θo_k = k·(π/2)/K, k = 0..K−1 (0° to
//!   88.6°), linearly interpolated and held constant beyond the last node. A
//!   query at azimuth φo rotates the table's vector about z by +φo
//!   (exact): ⟨Rz(−φo)λ, f⟩ = ⟨λ, Rz(φo) f⟩ because z-rotations are
//!   orthogonal on the hemisphere. When the BRDF is also mirror-symmetric
//!   ([`AnyBrdf::is_mirror_symmetric`]) the projection at φo = 0 uses half
//!   the φi nodes (f is even in φi there).
//! - **Anisotropic** BRDFs: `f_i(θo, φo)` on K × `PHI_BINS` nodes (φo
//!   periodic), bilinear; no rotation.
//!
//! # Quadrature
//! Product rule over the incident hemisphere: Gauss–Legendre in μ = cos θi
//! on [0, 1] and the periodic trapezoid rule in φi (spectrally accurate for
//! smooth periodic integrands). [`QUADRATURE_DEFAULT`] resolves lobes down to
//! GGX α ≈ 0.05; the unit tests check it against a rule with twice the nodes
//! in each variable. Exactly Lambertian BRDFs use a small rule that is exact
//! for them (f cos H_i is a polynomial of degree ≤ 10 in μ times cos mφ).
//! A render's bake ([`HshBrdfTable::bake_reported`]) takes the coarsest of
//! two cheaper rules that matches the default one on six check nodes to a
//! tenth of the n-band truncation residual: rough lobes cost 1/16.
//!
//! # Band selection
//! The relative L2 truncation error of f·cos at n bands, over wi and wo,
//! follows from Parseval on the hemisphere:
//! `e_n² = ∫ (‖g_wo‖² − Σ_{i<n²} f_i(wo)²) cos θo dωo / ∫ ‖g_wo‖² cos θo dωo` with
//! `g_wo(wi) = f_r cos θi`. The viewing directions are weighted by projected
//! solid angle cos θo dωo: the density with which the pixels of a view see a
//! surface element is ∝ its projected area cos θo, so grazing views, where
//! every lobe narrows (the forward peak's width ∝ α cos θo), count as rarely
//! as they are seen. [`BandReport::chosen`] is the smallest n ≤ 10
//! with `e_n ≤ tolerance` (default 5 %), or `None`: "not cacheable" (the
//! radiance cache path-traces such surfaces).
//!
//! # File format (`.hsh`, little-endian, version [`FORMAT_VERSION`])
//! `b"RCHSHTB\0"`, u32 version, u32 bands, u32 theta bins, u32 phi bins
//! (1 = isotropic), 32-byte source hash, 10 × f64 band errors, u64 payload
//! length in f32s, payload `[node][channel][coefficient]` f32, then a u64
//! FNV-1a hash of everything before it. [`HshBrdfTable::read`] refuses a file
//! whose version, source hash, sizes, checksum or values do not match.

use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::brdf::AnyBrdf;
use crate::color::Rgb;
use crate::hsh::basis::eval_recurrence;
use crate::hsh::quadrature::gauss_legendre;
use crate::hsh::rotation::rotate_z;
use crate::hsh::{RgbCoefficients, MAX_BANDS, MAX_COEFFICIENTS};

/// Version of the `.hsh` file layout; bump on any change of layout or math.
pub const FORMAT_VERSION: u32 = 4;
/// θo nodes of a table (ARCHITECTURE.md asks ≥ 32).
pub const THETA_BINS: usize = 64;
/// φo nodes of an anisotropic table.
pub const PHI_BINS: usize = 32;
/// Default relative L2 tolerance of band selection (issue 4).
pub const DEFAULT_TOLERANCE: f64 = 0.05;

const MAGIC: &[u8; 8] = b"RCHSHTB\0";

/// Node counts (μ, φ) of the incident-hemisphere product rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quadrature {
    pub mu: usize,
    pub phi: usize,
}

/// The rule tables are baked with (see the module doc).
pub const QUADRATURE_DEFAULT: Quadrature = Quadrature { mu: 128, phi: 256 };
/// Exact for Lambertian f·cos·H_i up to 10 bands.
const QUADRATURE_LAMBERTIAN: Quadrature = Quadrature { mu: 8, phi: 24 };

/// Errors reading or writing a table.
#[derive(Debug, thiserror::Error)]
pub enum HshTableError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a radcache HSH table ({reason})")]
    Corrupt { path: PathBuf, reason: String },
    #[error("{path}: table format version {found}, this radcache reads version {FORMAT_VERSION}; rebake it")]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: stale table — its source changed since it was baked; rebake it")]
    Stale { path: PathBuf },
}

/// Relative L2 truncation error per band count and the chosen band count.
#[derive(Clone, Debug, PartialEq)]
pub struct BandReport {
    /// (bands, relative L2 error) for bands = 1..=10.
    pub errors: Vec<(usize, f64)>,
    /// Smallest band count meeting the tolerance; `None` = not cacheable.
    pub chosen: Option<usize>,
    pub tolerance: f64,
}

impl BandReport {
    fn from_errors(errors: [f64; MAX_BANDS], tolerance: f64) -> BandReport {
        let errors: Vec<(usize, f64)> = (1..=MAX_BANDS).zip(errors).collect();
        let chosen = errors
            .iter()
            .find(|(_, e)| *e <= tolerance)
            .map(|(n, _)| (*n).max(2));
        BandReport {
            errors,
            chosen,
            tolerance,
        }
    }

    /// Error at `bands` (1..=10).
    pub fn error(&self, bands: usize) -> f64 {
        self.errors[bands.clamp(1, MAX_BANDS) - 1].1
    }
}

/// A baked table (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct HshBrdfTable {
    bands: usize,
    theta_bins: usize,
    /// 1 for isotropic tables.
    phi_bins: usize,
    /// Relative L2 errors for 1..=10 bands (from the bake's 10-band projection).
    errors: [f64; MAX_BANDS],
    /// `[node][channel][coefficient]`, node = θ index · phi_bins + φ index.
    data: Vec<f32>,
}

/// Incident-direction product rule (μ rings × φ nodes), with the basis
/// factored as H_lm(μ, φ) = A_lm(μ) · T_m(φ), T_m = cos mφ (m ≥ 0) or
/// sin |m|φ (m < 0): per ring the φ sum reduces to the Fourier sums
/// Σ_k g_k T_m(φ_k) (m ≤ 9), then λ_lm += w_μ A_lm(μ) · (that sum). The same
/// quadrature as summing g·H_i over every node, at 20 instead of 100
/// multiply-adds per node and channel, from a small table (tested against
/// the direct sum).
struct Rule {
    /// `[ring · φ count + k]`.
    directions: Vec<DVec3>,
    /// Gauss–Legendre weight of each ring (dμ).
    ring_weights: Vec<f64>,
    /// Uniform φ weight 2π / N_φ.
    phi_weight: f64,
    /// `[ring][MAX_COEFFICIENTS]`: A_lm(μ).
    legendre: Vec<f64>,
    /// `[k][m]`: (cos mφ_k, sin mφ_k), m < MAX_BANDS.
    trig: Vec<[(f64, f64); MAX_BANDS]>,
    phi_count: usize,
}

/// m of coefficient i = l² + l + m.
fn order_of(i: usize) -> i64 {
    let l = (i as f64).sqrt() as usize;
    i as i64 - (l * l + l) as i64
}

impl Rule {
    fn new(q: Quadrature) -> Rule {
        let mu_rule = gauss_legendre(q.mu);
        let phis: Vec<f64> = (0..q.phi)
            .map(|k| 2.0 * PI * (k as f64 + 0.5) / q.phi as f64)
            .collect();
        let mut rule = Rule {
            directions: Vec::with_capacity(q.mu * q.phi),
            ring_weights: Vec::with_capacity(q.mu),
            phi_weight: 2.0 * PI / q.phi as f64,
            legendre: vec![0.0; q.mu * MAX_COEFFICIENTS],
            trig: phis
                .iter()
                .map(|&phi| {
                    std::array::from_fn(|m| ((m as f64 * phi).cos(), (m as f64 * phi).sin()))
                })
                .collect(),
            phi_count: q.phi,
        };
        let mut h = [0.0f64; MAX_COEFFICIENTS];
        for (r, &(x, w)) in mu_rule.iter().enumerate() {
            // μ = (x + 1)/2 on [0, 1]; dω = dμ dφ.
            let mu = 0.5 * (x + 1.0);
            let s = (1.0 - mu * mu).max(0.0).sqrt();
            for &phi in &phis {
                rule.directions
                    .push(DVec3::new(s * phi.cos(), s * phi.sin(), mu));
            }
            rule.ring_weights.push(0.5 * w);
            // A_lm(μ) = H_lm at an azimuth where T_m = 1: φ = 0 for m ≥ 0,
            // φ = π / (2|m|) for m < 0.
            let a = &mut rule.legendre[r * MAX_COEFFICIENTS..(r + 1) * MAX_COEFFICIENTS];
            for m in 0..MAX_BANDS as i64 {
                let phi = if m == 0 { 0.0 } else { 0.5 * PI / m as f64 };
                eval_recurrence(MAX_BANDS, s * phi.cos(), s * phi.sin(), mu, &mut h);
                for (i, v) in h.iter().enumerate() {
                    let mi = order_of(i);
                    if (m == 0 && mi >= 0) || (m > 0 && mi == -m) {
                        a[i] = *v;
                    }
                }
            }
        }
        rule
    }
}

/// f_i(wo) for all 100 coefficients and ‖f cos‖² per channel. `even`: f is
/// even in φi (wo in the xz-plane, an isotropic mirror-symmetric BRDF), so
/// only the nodes with φ < π are evaluated, their cosine sums doubled and
/// the sine sums (odd in φ) zero — the same quadrature, half the work (the
/// nodes φ_k = 2π(k + ½)/N pair as φ and 2π − φ).
/// Coefficients beyond `bands` bands are left zero (a bake at n bands needs
/// only Fourier orders |m| < n; the kept coefficients are bit-identical).
fn project_at(
    brdf: &AnyBrdf,
    wo: Vec3,
    rule: &Rule,
    even: bool,
    bands: usize,
) -> ([[f64; MAX_COEFFICIENTS]; 3], [f64; 3]) {
    let mut c = [[0.0f64; MAX_COEFFICIENTS]; 3];
    let mut norm2 = [0.0f64; 3];
    let orders: [i64; MAX_COEFFICIENTS] = std::array::from_fn(order_of);
    for (r, &w_mu) in rule.ring_weights.iter().enumerate() {
        // Per channel: Σ_k g_k (cos mφ_k, sin mφ_k) · w_φ.
        let mut fourier = [[(0.0f64, 0.0f64); MAX_BANDS]; 3];
        let ring = &rule.directions[r * rule.phi_count..(r + 1) * rule.phi_count];
        let (nodes, multiplicity) = if even && rule.phi_count % 2 == 0 {
            (rule.phi_count / 2, 2.0)
        } else {
            (rule.phi_count, 1.0)
        };
        let mut any = false;
        for (d, trig) in ring[..nodes].iter().zip(&rule.trig) {
            let f = brdf.eval(wo, d.as_vec3());
            if f == Rgb::ZERO {
                continue;
            }
            any = true;
            for ch in 0..3 {
                let g = f64::from(f[ch]) * d.z * rule.phi_weight * multiplicity;
                if g == 0.0 {
                    continue;
                }
                norm2[ch] += w_mu * g * g / (rule.phi_weight * multiplicity);
                for (acc, &(cm, sm)) in fourier[ch][..bands].iter_mut().zip(trig) {
                    acc.0 += g * cm;
                    acc.1 += g * sm;
                }
            }
        }
        if !any {
            continue;
        }
        if nodes < rule.phi_count {
            for channel in &mut fourier {
                for f in channel.iter_mut() {
                    f.1 = 0.0;
                }
            }
        }
        let a = &rule.legendre[r * MAX_COEFFICIENTS..(r + 1) * MAX_COEFFICIENTS];
        for ch in 0..3 {
            for ((ci, &ai), &m) in c[ch][..bands * bands].iter_mut().zip(a).zip(&orders) {
                let f = fourier[ch][m.unsigned_abs() as usize];
                *ci += w_mu * ai * if m >= 0 { f.0 } else { f.1 };
            }
        }
    }
    (c, norm2)
}

/// f_i(wo) of a BRDF at single outgoing directions, all 10 bands, on the
/// default incident quadrature (the radiance cache's band pilot,
/// `cache::pilot`).
pub struct PointProjector {
    rule: Rule,
}

impl Default for PointProjector {
    fn default() -> PointProjector {
        PointProjector {
            rule: Rule::new(QUADRATURE_DEFAULT),
        }
    }
}

impl PointProjector {
    /// The 100 coefficients of f·cos at `wo` per channel. `even`: `wo` lies in
    /// the xz-plane (φo = 0) and the BRDF is isotropic and mirror-symmetric
    /// ([`AnyBrdf::is_isotropic`], [`AnyBrdf::is_mirror_symmetric`]), so half
    /// the nodes do.
    pub fn project(&self, brdf: &AnyBrdf, wo: Vec3, even: bool) -> [[f64; MAX_COEFFICIENTS]; 3] {
        project_at(brdf, wo, &self.rule, even, MAX_BANDS).0
    }
}

/// Whether the BRDF is exactly Lambertian (the small exact rule applies).
fn is_lambertian(brdf: &AnyBrdf) -> bool {
    match brdf {
        AnyBrdf::Lambertian(_) => true,
        AnyBrdf::GltfPbr(b) => b.metallic() == 0.0 && b.specular_factor() == 0.0,
        _ => false,
    }
}

fn theta_node(k: usize, bins: usize) -> f64 {
    k as f64 * 0.5 * PI / bins as f64
}

fn phi_node(k: usize, bins: usize) -> f64 {
    2.0 * PI * k as f64 / bins as f64
}

/// Project `brdf` at every table node with `quadrature`; returns the 10-band
/// coefficients per node and channel, ‖g‖² per node and channel.
fn project_nodes(
    brdf: &AnyBrdf,
    thetas: &[f64],
    phi_bins: usize,
    quadrature: Quadrature,
    bands: usize,
) -> Vec<([[f64; MAX_COEFFICIENTS]; 3], [f64; 3])> {
    let q = if is_lambertian(brdf) {
        QUADRATURE_LAMBERTIAN
    } else {
        quadrature
    };
    let rule = Rule::new(q);
    // φo = 0 for isotropic tables: wo in the xz-plane.
    let even = phi_bins == 1 && brdf.is_mirror_symmetric();
    (0..thetas.len() * phi_bins)
        .into_par_iter()
        .map(|node| {
            let (t, p) = (thetas[node / phi_bins], phi_node(node % phi_bins, phi_bins));
            let wo = DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()).as_vec3();
            project_at(brdf, wo, &rule, even, bands)
        })
        .collect()
}

/// θo nodes and weights of the band-selection integral over cos θo dωo:
/// Gauss–Legendre in s = cos²θo on [0, 1] (cos θo dωo = ½ ds dφ).
fn error_nodes() -> (Vec<f64>, Vec<f64>) {
    gauss_legendre(ERROR_THETA_NODES)
        .into_iter()
        .map(|(x, w)| ((0.5 * (x + 1.0)).sqrt().acos(), w))
        .unzip()
}

/// θo nodes of the band-selection integral.
const ERROR_THETA_NODES: usize = 16;

/// Relative L2 errors for 1..=10 bands from node projections (module doc),
/// θo node k weighted by `weights[k]`.
fn truncation_errors(
    nodes: &[([[f64; MAX_COEFFICIENTS]; 3], [f64; 3])],
    weights: &[f64],
    phi_bins: usize,
) -> [f64; MAX_BANDS] {
    let mut residual = [0.0f64; MAX_BANDS];
    let mut total = 0.0f64;
    for (node, (c, norm2)) in nodes.iter().enumerate() {
        let w = weights[node / phi_bins];
        for ch in 0..3 {
            total += w * norm2[ch];
            let mut captured = 0.0;
            let mut i = 0;
            for (n, r) in residual.iter_mut().enumerate() {
                while i < (n + 1) * (n + 1) {
                    captured += c[ch][i] * c[ch][i];
                    i += 1;
                }
                *r += w * (norm2[ch] - captured).max(0.0);
            }
        }
    }
    if total <= 0.0 {
        return [0.0; MAX_BANDS];
    }
    residual.map(|r| (r / total).sqrt())
}

/// Relative L2 truncation errors of f·cos at one outgoing direction `wo`,
/// for 1..=10 bands, per channel (default quadrature; for tests and reports).
pub fn truncation_errors_at(brdf: &AnyBrdf, wo: Vec3) -> [[f64; MAX_BANDS]; 3] {
    let rule = Rule::new(QUADRATURE_DEFAULT);
    let (c, norm2) = project_at(brdf, wo, &rule, false, MAX_BANDS);
    let mut out = [[0.0; MAX_BANDS]; 3];
    for ((o, coefficients), &total) in out.iter_mut().zip(&c).zip(&norm2) {
        let mut captured = 0.0;
        for (n, e) in o.iter_mut().enumerate() {
            captured += coefficients[n * n..(n + 1) * (n + 1)]
                .iter()
                .map(|v| v * v)
                .sum::<f64>();
            *e = if total > 0.0 {
                ((total - captured).max(0.0) / total).sqrt()
            } else {
                0.0
            };
        }
    }
    out
}

/// Truncation errors and the band choice for `brdf` at `tolerance`.
pub fn band_report(brdf: &AnyBrdf, tolerance: f64) -> BandReport {
    BandReport::from_errors(band_errors(brdf, QUADRATURE_DEFAULT), tolerance)
}

fn band_errors(brdf: &AnyBrdf, quadrature: Quadrature) -> [f64; MAX_BANDS] {
    let phi_bins = if brdf.is_isotropic() { 1 } else { PHI_BINS };
    let (thetas, weights) = error_nodes();
    let nodes = project_nodes(brdf, &thetas, phi_bins, quadrature, MAX_BANDS);
    truncation_errors(&nodes, &weights, phi_bins)
}

/// Cheaper incident rules a render-time bake may use, coarsest first
/// ([`HshBrdfTable::bake_reported`]).
pub const COARSE_QUADRATURES: [Quadrature; 2] = [
    Quadrature { mu: 32, phi: 64 },
    Quadrature { mu: 64, phi: 128 },
];

/// Table θo nodes on which a coarse rule is checked: normal, 22.5°, 45°,
/// 67.5° and the last two (near grazing the forward peak is narrowest).
fn check_thetas() -> Vec<f64> {
    [0, 16, 32, 48, THETA_BINS - 2, THETA_BINS - 1]
        .map(|k| theta_node(k, THETA_BINS))
        .to_vec()
}

/// The coarsest rule of [`COARSE_QUADRATURES`] that integrates `brdf`'s
/// `bands`-band coefficients at the check nodes to within a tenth of the
/// truncation residual ‖g − P_n g‖ (or 1e-5 ‖g‖) of the default rule;
/// else the default. Exactly Lambertian BRDFs use their exact small rule
/// whatever is asked ([`project_nodes`]).
fn sufficient_quadrature(brdf: &AnyBrdf, bands: usize) -> Quadrature {
    if is_lambertian(brdf) {
        return QUADRATURE_DEFAULT;
    }
    let phi_bins = if brdf.is_isotropic() { 1 } else { PHI_BINS };
    let thetas = check_thetas();
    let reference = project_nodes(brdf, &thetas, phi_bins, QUADRATURE_DEFAULT, bands);
    let n2 = bands * bands;
    COARSE_QUADRATURES
        .into_iter()
        .find(|&q| {
            let coarse = project_nodes(brdf, &thetas, phi_bins, q, bands);
            coarse.iter().zip(&reference).all(|((a, _), (c, norm2))| {
                (0..3).all(|ch| {
                    let diff: f64 = (0..n2).map(|i| (a[ch][i] - c[ch][i]).powi(2)).sum();
                    let captured: f64 = c[ch][..n2].iter().map(|v| v * v).sum();
                    let residual = (norm2[ch] - captured).max(0.0).sqrt();
                    diff.sqrt() <= (0.1 * residual).max(1e-5 * norm2[ch].sqrt())
                })
            })
        })
        .unwrap_or(QUADRATURE_DEFAULT)
}

fn table_thetas() -> Vec<f64> {
    (0..THETA_BINS).map(|k| theta_node(k, THETA_BINS)).collect()
}

impl HshBrdfTable {
    /// Bake `brdf` with `bands` (1..=10) bands on the default grids.
    ///
    /// # Panics
    /// If `bands` is 0 or above 10.
    pub fn bake(brdf: &AnyBrdf, bands: usize) -> HshBrdfTable {
        Self::bake_with(brdf, bands, QUADRATURE_DEFAULT)
    }

    /// [`bake`](Self::bake) reusing the band errors of `report`
    /// ([`band_report`] of the same BRDF: they are what the bake would
    /// compute), so choosing a band count and baking projects the error
    /// nodes once.
    ///
    /// The incident rule is the coarsest of [`COARSE_QUADRATURES`] (else the
    /// default) whose coefficients at the check nodes (six θo nodes from normal to grazing)
    /// differ from the default rule's by at most a tenth of the n-band
    /// truncation residual there (or 1e-5 ‖g‖), the bound the unit tests
    /// hold the default rule to against a rule twice as fine: the table's
    /// truncation, not its integration, still limits its accuracy, and a
    /// rough lobe is integrated at 1/16 of the cost. (The BRDF library's
    /// tables on disk keep the default rule: [`bake`](Self::bake).)
    pub fn bake_reported(brdf: &AnyBrdf, bands: usize, report: &BandReport) -> HshBrdfTable {
        let errors: [f64; MAX_BANDS] = std::array::from_fn(|k| report.errors[k].1);
        let quadrature = sufficient_quadrature(brdf, bands);
        Self::bake_inner(brdf, bands, quadrature, errors)
    }

    /// [`bake`](Self::bake) with an explicit incident quadrature (tests).
    pub fn bake_with(brdf: &AnyBrdf, bands: usize, quadrature: Quadrature) -> HshBrdfTable {
        Self::bake_inner(brdf, bands, quadrature, band_errors(brdf, quadrature))
    }

    fn bake_inner(
        brdf: &AnyBrdf,
        bands: usize,
        quadrature: Quadrature,
        errors: [f64; MAX_BANDS],
    ) -> HshBrdfTable {
        assert!(
            (1..=MAX_BANDS).contains(&bands),
            "bands {bands} not in 1..=10"
        );
        let phi_bins = if brdf.is_isotropic() { 1 } else { PHI_BINS };
        let nodes = project_nodes(brdf, &table_thetas(), phi_bins, quadrature, bands);
        let n2 = bands * bands;
        let mut data = Vec::with_capacity(nodes.len() * 3 * n2);
        for (c, _) in &nodes {
            for channel in c {
                data.extend(channel[..n2].iter().map(|&v| v as f32));
            }
        }
        HshBrdfTable {
            bands,
            theta_bins: THETA_BINS,
            phi_bins,
            errors,
            data,
        }
    }

    pub fn bands(&self) -> usize {
        self.bands
    }

    /// The table of f − g from the tables of f (`self`) and g (projection
    /// is linear); its band errors are `self`'s.
    ///
    /// # Panics
    /// If the two tables' layouts differ.
    pub fn difference(&self, other: &HshBrdfTable) -> HshBrdfTable {
        assert_eq!(
            (self.bands, self.theta_bins, self.phi_bins),
            (other.bands, other.theta_bins, other.phi_bins),
            "tables of different layouts"
        );
        HshBrdfTable {
            data: self
                .data
                .iter()
                .zip(&other.data)
                .map(|(a, b)| a - b)
                .collect(),
            ..self.clone()
        }
    }

    /// The same table with its leading `bands` bands (HSH is hierarchical:
    /// truncating the coefficients is the lower-band projection).
    pub fn truncated(&self, bands: usize) -> HshBrdfTable {
        let bands = bands.clamp(1, self.bands);
        let (n2_old, n2) = (self.bands * self.bands, bands * bands);
        let data = self
            .data
            .chunks_exact(n2_old)
            .flat_map(|c| c[..n2].iter().copied())
            .collect();
        HshBrdfTable {
            bands,
            data,
            ..self.clone()
        }
    }

    /// True when the table holds θo nodes only (an isotropic BRDF; a query
    /// rotates the coefficients to its φo), false when it also has φo bins.
    pub fn is_tabulated_in_theta_only(&self) -> bool {
        self.phi_bins == 1
    }

    /// Band report of the bake (errors from its 10-band projection).
    pub fn band_report(&self, tolerance: f64) -> BandReport {
        BandReport::from_errors(self.errors, tolerance)
    }

    /// SHA-256 of the table's layout and coefficients (cache files record it).
    pub fn fingerprint(&self) -> [u8; 32] {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for n in [self.bands, self.theta_bins, self.phi_bins] {
            h.update((n as u64).to_le_bytes());
        }
        for v in &self.data {
            h.update(v.to_le_bytes());
        }
        h.finalize().into()
    }

    /// Bytes of coefficient data.
    pub fn size_bytes(&self) -> usize {
        self.data.len() * std::mem::size_of::<f32>()
    }

    /// Interpolated f_i at the table's local wo parametrisation, leading `N2`
    /// coefficients; for isotropic tables at φo = 0 (no rotation).
    #[inline]
    fn interpolate<const N2: usize>(&self, wo: Vec3) -> RgbCoefficients<N2> {
        debug_assert!(N2 <= self.bands * self.bands);
        let n2 = self.bands * self.bands;
        let theta = wo.z.clamp(-1.0, 1.0).acos();
        let x = (theta / (0.5 * std::f32::consts::PI)) * self.theta_bins as f32;
        let x = x.clamp(0.0, (self.theta_bins - 1) as f32);
        let k0 = (x as usize).min(self.theta_bins - 1);
        let k1 = (k0 + 1).min(self.theta_bins - 1);
        let tx = x - k0 as f32;
        let mut out = RgbCoefficients::<N2>::default();
        let mut add = |node: usize, w: f32| {
            if w == 0.0 {
                return;
            }
            let base = node * 3 * n2;
            for (ch, channel) in out.channels.iter_mut().enumerate() {
                let src = &self.data[base + ch * n2..base + ch * n2 + N2];
                for (o, s) in channel.0.iter_mut().zip(src) {
                    *o += w * s;
                }
            }
        };
        if self.phi_bins == 1 {
            add(k0, 1.0 - tx);
            add(k1, tx);
        } else {
            let phi = wo.y.atan2(wo.x).rem_euclid(2.0 * std::f32::consts::PI);
            let y = phi / (2.0 * std::f32::consts::PI) * self.phi_bins as f32;
            let j0 = (y as usize) % self.phi_bins;
            let j1 = (j0 + 1) % self.phi_bins;
            let ty = y - y.floor();
            let pb = self.phi_bins;
            add(k0 * pb + j0, (1.0 - tx) * (1.0 - ty));
            add(k0 * pb + j1, (1.0 - tx) * ty);
            add(k1 * pb + j0, tx * (1.0 - ty));
            add(k1 * pb + j1, tx * ty);
        }
        out
    }

    /// f_i(wo) in the local frame of `wo` (z-rotated for isotropic tables),
    /// leading `N2` coefficients (N2 ≤ bands²).
    #[inline]
    pub fn coefficients<const N2: usize>(&self, wo: Vec3) -> RgbCoefficients<N2> {
        let mut f = self.interpolate::<N2>(wo);
        if self.phi_bins == 1 && (wo.x != 0.0 || wo.y != 0.0) {
            let phi = wo.y.atan2(wo.x);
            for c in &mut f.channels {
                rotate_z(c, phi);
            }
        }
        f
    }

    /// Outgoing radiance Σ_i λ_i f_i(wo) for incident coefficients `incident`
    /// in the same local frame (not clamped; the caller clamps at 0).
    #[inline]
    pub fn shade<const N2: usize>(&self, wo: Vec3, incident: &RgbCoefficients<N2>) -> Rgb {
        let f = self.coefficients::<N2>(wo);
        let mut out = [0.0f32; 3];
        for (o, (a, b)) in out
            .iter_mut()
            .zip(f.channels.iter().zip(incident.channels.iter()))
        {
            *o = a.0.iter().zip(b.0.iter()).map(|(x, y)| x * y).sum();
        }
        Rgb::from_array(out)
    }

    /// Reconstructed f_r(wo, wi)·cos θi from the table (for plots and tests).
    pub fn reconstruct(&self, wo: Vec3, wi: Vec3) -> Rgb {
        crate::with_band_count!(self.bands, N2 => {
            let f = self.coefficients::<N2>(wo);
            f.eval(wi)
        })
        .unwrap_or_else(|| {
            // One band: the constant H_0^0 = 1/√(2π).
            let f = self.interpolate::<1>(wo);
            let h = (0.5 / std::f32::consts::PI).sqrt();
            Rgb::new(f.channels[0].0[0], f.channels[1].0[0], f.channels[2].0[0]) * h
        })
    }

    /// Write the table atomically (temporary file + rename) to `path`.
    pub fn write(&self, path: &Path, source_hash: &[u8; 32]) -> Result<(), HshTableError> {
        let mut bytes = Vec::with_capacity(96 + self.data.len() * 4);
        bytes.extend_from_slice(MAGIC);
        for v in [
            FORMAT_VERSION,
            self.bands as u32,
            self.theta_bins as u32,
            self.phi_bins as u32,
        ] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(source_hash);
        for e in self.errors {
            bytes.extend_from_slice(&e.to_le_bytes());
        }
        bytes.extend_from_slice(&(self.data.len() as u64).to_le_bytes());
        for v in &self.data {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let check = fnv1a(&bytes);
        bytes.extend_from_slice(&check.to_le_bytes());
        crate::image_io::atomic_write(path, |w| w.write_all(&bytes)).map_err(|e| {
            HshTableError::Io {
                path: path.to_path_buf(),
                source: std::io::Error::other(e.to_string()),
            }
        })
    }

    /// Read a table, refusing it unless it was baked from `expected_source_hash`
    /// with this format version and is intact.
    pub fn read(
        path: &Path,
        expected_source_hash: &[u8; 32],
    ) -> Result<HshBrdfTable, HshTableError> {
        let bytes = crate::limits::read_bounded(path, crate::limits::MAX_TABLE_FILE_BYTES)
            .map_err(|source| HshTableError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Self::from_bytes(path, &bytes, expected_source_hash)
    }

    fn from_bytes(
        path: &Path,
        bytes: &[u8],
        expected_source_hash: &[u8; 32],
    ) -> Result<HshBrdfTable, HshTableError> {
        let corrupt = |reason: &str| HshTableError::Corrupt {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        };
        const HEADER: usize = 8 + 16 + 32 + 80 + 8;
        if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
            return Err(corrupt("bad magic or truncated header"));
        }
        let u32_at = |o: usize| u32::from_le_bytes(le_bytes(&bytes[o..]));
        let version = u32_at(8);
        if version != FORMAT_VERSION {
            return Err(HshTableError::Version {
                path: path.to_path_buf(),
                found: version,
            });
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(le_bytes(tail)) {
            return Err(corrupt("checksum mismatch (truncated or modified)"));
        }
        let (bands, theta_bins, phi_bins) = (
            u32_at(12) as usize,
            u32_at(16) as usize,
            u32_at(20) as usize,
        );
        if !(1..=MAX_BANDS).contains(&bands)
            || !(2..=4096).contains(&theta_bins)
            || !(1..=4096).contains(&phi_bins)
        {
            return Err(corrupt("band count or grid out of range"));
        }
        if &bytes[24..56] != expected_source_hash {
            return Err(HshTableError::Stale {
                path: path.to_path_buf(),
            });
        }
        let mut errors = [0.0f64; MAX_BANDS];
        for (i, e) in errors.iter_mut().enumerate() {
            let o = 56 + 8 * i;
            *e = f64::from_le_bytes(le_bytes(&bytes[o..]));
        }
        let len = u64::from_le_bytes(le_bytes(&bytes[136..])) as usize;
        if len != theta_bins * phi_bins * 3 * bands * bands || body.len() != HEADER + 4 * len {
            return Err(corrupt("payload size does not match the header"));
        }
        let data: Vec<f32> = body[HEADER..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(le_bytes(c)))
            .collect();
        if data.iter().any(|v| !v.is_finite()) || errors.iter().any(|e| !e.is_finite()) {
            return Err(corrupt("non-finite values"));
        }
        Ok(HshBrdfTable {
            bands,
            theta_bins,
            phi_bins,
            errors,
            data,
        })
    }
}

/// The first N bytes of `b` as an array (the caller has checked the length
/// against the header; missing bytes would read as zero, never panic).
fn le_bytes<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut out = [0u8; N];
    for (o, v) in out.iter_mut().zip(b) {
        *o = *v;
    }
    out
}

/// 64-bit FNV-1a (integrity check of the file, not a cryptographic hash).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {

    /// The half-range projection of mirror-symmetric isotropic BRDFs at
    /// φo = 0 equals the full one (the f32 BRDF values at φ and −φ differ by
    /// rounding only: 1e-6 relative). Anisotropic Ward (axis-aligned lobes)
    /// is mirror-symmetric but not isotropic: its tables keep all φo bins
    /// and the full range.
    #[test]
    fn half_range_projection_equals_full_range() {
        use crate::brdf::{GgxConductor, ModifiedPhong, Ward};
        let rule = Rule::new(Quadrature { mu: 24, phi: 48 });
        let brdfs: [AnyBrdf; 2] = [
            ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.5), 20.0).into(),
            GgxConductor::new(Rgb::new(0.9, 0.6, 0.3), 0.3).into(),
        ];
        for brdf in &brdfs {
            assert!(brdf.is_isotropic() && brdf.is_mirror_symmetric());
            let wo = Vec3::new(0.6, 0.0, 0.8);
            let (full, n_full) = project_at(brdf, wo, &rule, false, MAX_BANDS);
            let (half, n_half) = project_at(brdf, wo, &rule, true, MAX_BANDS);
            for ch in 0..3 {
                let scale = full[ch].iter().map(|v| v * v).sum::<f64>().sqrt();
                for i in 0..MAX_COEFFICIENTS {
                    assert!(
                        (full[ch][i] - half[ch][i]).abs() <= 1e-6 * scale,
                        "coefficient {i}"
                    );
                }
                assert!((n_full[ch] - n_half[ch]).abs() <= 1e-6 * n_full[ch]);
            }
        }
        let ward: AnyBrdf = Ward::new(Rgb::splat(0.1), Rgb::splat(0.4), 0.15, 0.4).into();
        assert!(ward.is_mirror_symmetric() && !ward.is_isotropic());
    }

    /// The ring-factored projection equals the direct sum Σ_nodes w g H_i
    /// (the same quadrature) to round-off, for an isotropic and an
    /// anisotropic BRDF at an oblique wo.
    #[test]
    fn factored_projection_equals_direct_sum() {
        use crate::brdf::{ModifiedPhong, Ward};
        let q = Quadrature { mu: 24, phi: 48 };
        let rule = Rule::new(q);
        let mu_rule = gauss_legendre(q.mu);
        let brdfs: [AnyBrdf; 2] = [
            ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.5), 20.0).into(),
            Ward::new(Rgb::splat(0.1), Rgb::splat(0.4), 0.15, 0.4).into(),
        ];
        let wo = Vec3::new(0.5, 0.2, 0.84).normalize();
        for brdf in &brdfs {
            let (c, norm2) = project_at(brdf, wo, &rule, false, MAX_BANDS);
            let mut direct = [[0.0f64; MAX_COEFFICIENTS]; 3];
            let mut direct_norm = [0.0f64; 3];
            let mut h = [0.0f64; MAX_COEFFICIENTS];
            for &(x, w) in &mu_rule {
                let mu = 0.5 * (x + 1.0);
                let s = (1.0 - mu * mu).sqrt();
                for k in 0..q.phi {
                    let phi = 2.0 * PI * (k as f64 + 0.5) / q.phi as f64;
                    let d = DVec3::new(s * phi.cos(), s * phi.sin(), mu);
                    let weight = 0.5 * w * 2.0 * PI / q.phi as f64;
                    eval_recurrence(MAX_BANDS, d.x, d.y, d.z, &mut h);
                    let f = brdf.eval(wo, d.as_vec3());
                    for ch in 0..3 {
                        let g = f64::from(f[ch]) * d.z;
                        direct_norm[ch] += weight * g * g;
                        for (o, hi) in direct[ch].iter_mut().zip(&h) {
                            *o += weight * g * hi;
                        }
                    }
                }
            }
            for ch in 0..3 {
                let scale = direct[ch].iter().map(|v| v * v).sum::<f64>().sqrt();
                for i in 0..MAX_COEFFICIENTS {
                    assert!(
                        (c[ch][i] - direct[ch][i]).abs() < 1e-12 * scale.max(1.0),
                        "coefficient {i}: factored {} direct {}",
                        c[ch][i],
                        direct[ch][i]
                    );
                }
                assert!((norm2[ch] - direct_norm[ch]).abs() < 1e-12 * direct_norm[ch].max(1.0));
            }
        }
    }
    use super::*;
    use crate::brdf::{GgxConductor, Lambertian, ModifiedPhong};

    fn lambert() -> AnyBrdf {
        Lambertian::new(Rgb::new(0.8, 0.5, 0.2)).into()
    }

    /// A bake at n bands projects only the orders it keeps; its values must be
    /// the leading n² coefficients of the 10-band bake, bit for bit (each
    /// coefficient's sums run in the same order either way).
    #[test]
    fn fewer_bands_bake_the_leading_coefficients() {
        use crate::brdf::GgxConductor;
        let b: AnyBrdf = GgxConductor::new(Rgb::new(0.9, 0.6, 0.3), 0.4).into();
        let full = HshBrdfTable::bake_with(&b, 10, Quadrature { mu: 24, phi: 48 });
        for n in [2usize, 3, 7] {
            let t = HshBrdfTable::bake_with(&b, n, Quadrature { mu: 24, phi: 48 });
            let leading: Vec<f32> = full
                .data
                .chunks(MAX_COEFFICIENTS)
                .flat_map(|c| c[..n * n].iter().copied())
                .collect();
            assert_eq!(t.data, leading, "{n} bands");
        }
    }

    #[test]
    fn lambertian_table_is_exact_at_two_bands() {
        let t = HshBrdfTable::bake(&lambert(), 4);
        let r = t.band_report(DEFAULT_TOLERANCE);
        // cos θ = (H_0^0 + H_1^0)·const: in the 2-band span exactly.
        assert!(r.error(2) < 1e-6, "{r:?}");
        assert!(r.error(1) > 0.1);
        assert_eq!(r.chosen, Some(2));
        // Uniform unit radiance: λ_0 = √(2π), others 0 → L_o = albedo.
        let mut l = RgbCoefficients::<16>::default();
        for c in &mut l.channels {
            c.0[0] = (2.0 * std::f32::consts::PI).sqrt();
        }
        for theta in [0.0f32, 0.5, 1.2] {
            let wo = Vec3::new(theta.sin() * 0.6, theta.sin() * 0.8, theta.cos());
            let lo = t.shade(wo, &l);
            assert!(
                (lo - Rgb::new(0.8, 0.5, 0.2)).abs().max_element() < 1e-5,
                "{lo}"
            );
        }
    }

    /// A render-time bake's coarse rule meets, at every table node (not only
    /// the six it is checked on), the bound it is chosen by: the change from
    /// the default rule is ≤ 1/10 of the n-band truncation residual (or
    /// 1e-5 ‖g‖), i.e. it moves the table's error by ≤ 0.5 %. Rough lobes
    /// must pick a coarse rule (else this checks nothing) and sharp ones
    /// the default.
    #[test]
    fn render_bake_rule_is_sufficient_at_every_node() {
        use crate::brdf::{GgxPlastic, GltfPbr, Ward};
        // (BRDF, bands, whether it must get a coarse rule: None = either).
        let cases: Vec<(AnyBrdf, usize, Option<bool>)> = vec![
            (
                GgxConductor::new(Rgb::new(0.9, 0.6, 0.3), 1.0).into(),
                3,
                Some(true),
            ),
            (
                GgxConductor::new(Rgb::splat(0.9), 0.45).into(),
                6,
                Some(true),
            ),
            (GgxConductor::new(Rgb::splat(0.9), 0.25).into(), 10, None),
            (
                GgxConductor::new(Rgb::splat(0.9), 0.05).into(),
                10,
                Some(false),
            ),
            (
                ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.7), 8.0).into(),
                6,
                Some(true),
            ),
            (
                GgxPlastic::new(Rgb::new(0.5, 0.1, 0.1), 1.5, 0.5)
                    .unwrap()
                    .into(),
                5,
                None,
            ),
            (
                GltfPbr::new(Rgb::new(0.6, 0.44, 0.01), 1.0, 0.83, 1.5, 1.0, Rgb::ONE).into(),
                4,
                None,
            ),
            (
                Ward::new(Rgb::splat(0.1), Rgb::splat(0.4), 0.3, 0.6).into(),
                4,
                None,
            ),
        ];
        for (brdf, bands, coarse) in &cases {
            let q = sufficient_quadrature(brdf, *bands);
            eprintln!("{brdf:?} at {bands} bands: {q:?}");
            if let Some(coarse) = coarse {
                assert_eq!(*coarse, q != QUADRATURE_DEFAULT, "{brdf:?}: {q:?}");
            }
            let phi_bins = if brdf.is_isotropic() { 1 } else { PHI_BINS };
            let thetas = table_thetas();
            let reference = project_nodes(brdf, &thetas, phi_bins, QUADRATURE_DEFAULT, *bands);
            let adaptive = project_nodes(brdf, &thetas, phi_bins, q, *bands);
            let n2 = bands * bands;
            for (node, ((a, _), (c, norm2))) in adaptive.iter().zip(&reference).enumerate() {
                for ch in 0..3 {
                    let diff: f64 = (0..n2).map(|i| (a[ch][i] - c[ch][i]).powi(2)).sum();
                    let captured: f64 = c[ch][..n2].iter().map(|v| v * v).sum();
                    let residual = (norm2[ch] - captured).max(0.0).sqrt();
                    let bound = (0.1 * residual).max(1e-5 * norm2[ch].sqrt());
                    assert!(
                        diff.sqrt() <= bound,
                        "{brdf:?} node {node}: change {} > {bound}",
                        diff.sqrt()
                    );
                }
            }
        }
    }

    #[test]
    fn quadrature_error_is_below_truncation_error() {
        // "The table, not the integration, limits accuracy": per θo node, the
        // L2 change of the 10-band coefficients when the nodes are doubled in
        // both variables is < 10 % of the 10-band truncation residual
        // ‖g − P₁₀ g‖ (or < 1e-5 of ‖g‖ where the residual is tiny). Near
        // grazing the forward peak narrows like α·cos θo and the quadrature
        // error grows, but the truncation residual grows faster.
        for b in [
            AnyBrdf::from(GgxConductor::new(Rgb::splat(0.9), 0.1)),
            AnyBrdf::from(GgxConductor::new(Rgb::splat(0.9), 0.3)),
            AnyBrdf::from(ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.7), 50.0)),
        ] {
            let thetas: Vec<f64> = (0..32).map(|k| theta_node(k, 32)).collect();
            let coarse = project_nodes(&b, &thetas, 1, QUADRATURE_DEFAULT, MAX_BANDS);
            let fine = project_nodes(&b, &thetas, 1, Quadrature { mu: 256, phi: 512 }, MAX_BANDS);
            for (k, ((a, _), (c, n2))) in coarse.iter().zip(&fine).enumerate() {
                for ch in 0..3 {
                    let diff: f64 = a[ch].iter().zip(&c[ch]).map(|(x, y)| (x - y).powi(2)).sum();
                    let captured: f64 = c[ch].iter().map(|v| v * v).sum();
                    let residual = (n2[ch] - captured).max(0.0).sqrt();
                    let bound = (0.1 * residual).max(1e-5 * n2[ch].sqrt());
                    assert!(
                        diff.sqrt() <= bound,
                        "{b:?} node {k}: quadrature change {} > bound {bound} (residual {residual})",
                        diff.sqrt()
                    );
                }
            }
        }
    }

    #[test]
    fn file_round_trip_and_refusals() {
        let b: AnyBrdf = ModifiedPhong::new(Rgb::splat(0.2), Rgb::splat(0.5), 20.0).into();
        let t = HshBrdfTable::bake(&b, 6);
        let dir = std::env::temp_dir().join(format!("radcache-hsh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("phong.hsh");
        let hash = [7u8; 32];
        t.write(&path, &hash).unwrap();
        assert_eq!(HshBrdfTable::read(&path, &hash).unwrap(), t);
        assert!(matches!(
            HshBrdfTable::read(&path, &[8u8; 32]),
            Err(HshTableError::Stale { .. })
        ));
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[200] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        assert!(matches!(
            HshBrdfTable::read(&path, &hash),
            Err(HshTableError::Corrupt { .. })
        ));
        std::fs::write(&path, &bytes[..100]).unwrap();
        assert!(matches!(
            HshBrdfTable::read(&path, &hash),
            Err(HshTableError::Corrupt { .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A xorshift32 stream of numbers in [0, 1] (Marsaglia 2003) for the
    /// fixed direction sets of the probes.
    fn xorshift(mut state: u32) -> impl FnMut() -> f32 {
        move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        }
    }

    /// The probe that decided a table's φo bins before the models declared
    /// their isotropy: f invariant under rotating wo and wi together about
    /// z, checked at fixed pseudo-random direction pairs to 1e-4 relative.
    fn probe_isotropic(brdf: &AnyBrdf) -> bool {
        let dir = |a: f32, b: f32| {
            let z = 0.1 + 0.85 * a;
            let r = (1.0 - z * z).sqrt();
            let phi = 2.0 * std::f32::consts::PI * b;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        };
        let rotate = |v: Vec3, a: f32| {
            let (s, c) = a.sin_cos();
            Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
        };
        let mut next = xorshift(0x9e37_79b9u32);
        for _ in 0..24 {
            let wo = dir(next(), next());
            let wi = dir(next(), next());
            let a = 6.0 * next();
            let f0 = brdf.eval(wo, wi);
            let f1 = brdf.eval(rotate(wo, a), rotate(wi, a));
            let scale = f0.max_element().max(f1.max_element()).max(1e-6);
            if (f0 - f1).abs().max_element() > 1e-4 * scale {
                return false;
            }
        }
        true
    }

    /// The probe that decided the half-range projection: f(wo, wi) =
    /// f(wo', wi') under y → −y at fixed pseudo-random direction pairs, to
    /// 1e-4 relative.
    fn probe_mirror_symmetric(brdf: &AnyBrdf) -> bool {
        let mut next = xorshift(0x85eb_ca6bu32);
        let dir = |a: f32, b: f32| {
            let z = 0.1 + 0.85 * a;
            let r = (1.0 - z * z).sqrt();
            let phi = 2.0 * std::f32::consts::PI * b;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        };
        let mirror = |v: Vec3| Vec3::new(v.x, -v.y, v.z);
        (0..24).all(|_| {
            let (wo, wi) = (dir(next(), next()), dir(next(), next()));
            let (f0, f1) = (brdf.eval(wo, wi), brdf.eval(mirror(wo), mirror(wi)));
            let scale = f0.max_element().max(f1.max_element()).max(1e-6);
            (f0 - f1).abs().max_element() <= 1e-4 * scale
        })
    }

    /// Models built here for [`declared_symmetries_equal_the_probes`]: each
    /// family, anisotropic parameters, and anisotropic parameters whose
    /// anisotropic lobe is zero (isotropic after all).
    fn constructed_models(data: Option<&std::path::Path>) -> Vec<(String, AnyBrdf)> {
        use crate::brdf::{
            AshikhminShirley, BlinnPhong, CookTorrance, GgxPlastic, GltfPbr, Lafortune,
            LafortuneLobe, Ward,
        };
        let lobe = |c: [f32; 3], n: f32, rho: f32| {
            LafortuneLobe::new(Vec3::from(c), n, Rgb::splat(rho)).unwrap()
        };
        let mut models: Vec<(String, AnyBrdf)> = vec![
            ("lambertian".into(), lambert()),
            (
                "conductor α=0.05".into(),
                GgxConductor::new(Rgb::splat(0.9), 0.05).into(),
            ),
            (
                "conductor α=0.6".into(),
                GgxConductor::new(Rgb::new(0.9, 0.6, 0.3), 0.6).into(),
            ),
            (
                "phong e=200".into(),
                ModifiedPhong::new(Rgb::splat(0.1), Rgb::splat(0.8), 200.0).into(),
            ),
            (
                "phong kd only".into(),
                ModifiedPhong::new(Rgb::splat(0.5), Rgb::ZERO, 10.0).into(),
            ),
            (
                "blinn-phong".into(),
                BlinnPhong::new(Rgb::splat(0.2), Rgb::splat(0.5), 40.0).into(),
            ),
            (
                "ward isotropic".into(),
                Ward::isotropic(Rgb::splat(0.2), Rgb::splat(0.5), 0.1).into(),
            ),
            (
                "ward anisotropic".into(),
                Ward::new(Rgb::splat(0.1), Rgb::splat(0.4), 0.15, 0.4).into(),
            ),
            (
                "ward anisotropic α, ks = 0".into(),
                Ward::new(Rgb::splat(0.5), Rgb::ZERO, 0.1, 0.5).into(),
            ),
            (
                "cook-torrance".into(),
                CookTorrance::new(Rgb::splat(0.3), Rgb::splat(0.04), 0.2)
                    .unwrap()
                    .into(),
            ),
            (
                "plastic".into(),
                GgxPlastic::new(Rgb::new(0.5, 0.1, 0.1), 1.5, 0.1)
                    .unwrap()
                    .into(),
            ),
            ("lafortune default".into(), Lafortune::default().into()),
            (
                "lafortune anisotropic".into(),
                Lafortune::new(Rgb::splat(0.1), &[lobe([-1.0, -0.4, 1.0], 40.0, 4.0)])
                    .unwrap()
                    .into(),
            ),
            (
                "lafortune anisotropic lobe, ρ = 0".into(),
                Lafortune::new(
                    Rgb::splat(0.3),
                    &[
                        lobe([-1.0, -1.0, 1.0], 20.0, 2.0),
                        lobe([-1.0, 0.2, 1.0], 10.0, 0.0),
                    ],
                )
                .unwrap()
                .into(),
            ),
            (
                "lafortune retro".into(),
                Lafortune::new(Rgb::ZERO, &[lobe([0.9, 0.9, 1.0], 8.0, 1.5)])
                    .unwrap()
                    .into(),
            ),
            (
                "ashikhmin-shirley isotropic".into(),
                AshikhminShirley::new(Rgb::splat(0.3), Rgb::splat(0.5), 80.0, 80.0)
                    .unwrap()
                    .into(),
            ),
            (
                "ashikhmin-shirley anisotropic".into(),
                AshikhminShirley::new(Rgb::splat(0.3), Rgb::splat(0.5), 10.0, 300.0)
                    .unwrap()
                    .into(),
            ),
            (
                "ashikhmin-shirley anisotropic, Rs = 0".into(),
                AshikhminShirley::new(Rgb::ZERO, Rgb::splat(0.5), 10.0, 300.0)
                    .unwrap()
                    .into(),
            ),
        ];
        for (metallic, roughness, specular) in [
            (0.0, 0.5, 1.0),
            (1.0, 0.3, 1.0),
            (0.0, 1.0, 0.0),
            (0.3, 0.05, 0.5),
        ] {
            models.push((
                format!("gltf m={metallic} r={roughness} s={specular}"),
                GltfPbr::new(
                    Rgb::new(0.6, 0.4, 0.2),
                    metallic,
                    roughness,
                    1.5,
                    specular,
                    Rgb::ONE,
                )
                .into(),
            ));
        }
        if data.is_some() {
            use crate::brdf::measured::{fits, merl, MerlBrdf};
            for name in ["gold-metallic-paint", "white-diffuse-bball"] {
                models.push((format!("sgd {name}"), fits::sgd(name).unwrap().into()));
                models.push((format!("abc {name}"), fits::abc(name).unwrap().into()));
            }
            // A MERL table synthesised from an SGD fit (no MERL file is in the data folder).
            let fit = fits::sgd("gold-metallic-paint").unwrap();
            let dir =
                std::env::temp_dir().join(format!("radcache-symmetry-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join("gold.binary");
            MerlBrdf::write_tabulated(&path, |th, td, pd| {
                let (wo, wi) = merl::directions_from_half_diff(th, 0.3, td, pd);
                let f = fit.eval(wo, wi);
                [f.x as f64, f.y as f64, f.z as f64]
            })
            .unwrap();
            let table = MerlBrdf::load(&path).unwrap().leak();
            std::fs::remove_dir_all(&dir).ok();
            models.push(("merl synthesised".into(), table.into()));
        }
        models
    }

    /// The BRDFs of the library entries (`brdfs/*.toml`; measured ones only
    /// with the data folder `data`) and of every material of the shipped
    /// scenes (`scenes/`, the golden-image variant; those reading the data
    /// folder only with it), at uv 0 and on a 32 × 32 uv grid for textured
    /// materials, with the black and white base colours a textured table takes.
    fn library_and_scene_models(data: Option<&std::path::Path>) -> Vec<(String, AnyBrdf)> {
        use crate::brdf::library::{test_data, Library, LibraryError};
        let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let location = data.map_or_else(test_data::location, std::path::Path::to_path_buf);
        let library = Library::open(&root.join("brdfs"), &location).unwrap();
        let mut models = Vec::new();
        for entry in library.entries() {
            match entry.brdf() {
                Ok(b) => models.push((format!("library {}", entry.name()), b)),
                Err(LibraryError::Data { data: file, .. }) if data.is_none() && !file.exists() => {
                    println!("note: {} skipped: no {}", entry.name(), file.display());
                }
                Err(e) => panic!("{}: {e}", entry.name()),
            }
        }
        let mut scenes: Vec<std::path::PathBuf> = Vec::new();
        for dir in std::fs::read_dir(root.join("scenes")).unwrap() {
            let dir = dir.unwrap().path();
            if !dir.is_dir() {
                continue;
            }
            for file in std::fs::read_dir(&dir).unwrap() {
                let file = file.unwrap().path();
                if file.extension().is_some_and(|e| e == "gltf" || e == "toml") {
                    scenes.push(file);
                }
            }
        }
        scenes.push(root.join("tests/data/reference/cbox_variant/cbox_metal.gltf"));
        scenes.sort();
        let options = crate::scene::SceneOptions {
            library: crate::scene::LibraryLocation {
                brdfs: Some(root.join("brdfs")),
                data: Some(location),
            },
            ..Default::default()
        };
        for path in scenes {
            let scene = match crate::scene::load(&path, &options, None) {
                Ok(scene) => scene,
                // Without the data folder, the scenes reading it do not load.
                Err(e) if data.is_none() => {
                    println!("note: {} skipped: {e}", path.display());
                    continue;
                }
                Err(e) => panic!("{}: {e}", path.display()),
            };
            for m in &scene.materials {
                let name = format!("{} {}", path.display(), m.name);
                models.push((name.clone(), m.brdf_at(&scene.textures, glam::Vec2::ZERO)));
                if m.base_color_texture.is_none() {
                    continue;
                }
                for k in 0..32 * 32 {
                    let uv = (glam::Vec2::new((k % 32) as f32, (k / 32) as f32) + 0.5) / 32.0;
                    models.push((format!("{name} uv {uv}"), m.brdf_at(&scene.textures, uv)));
                }
                for base in [Rgb::ZERO, Rgb::ONE] {
                    let mut plain = m.clone();
                    plain.base_color_texture = None;
                    plain.base_color = base.extend(m.base_color.w);
                    models.push((
                        format!("{name} base {base}"),
                        plain.brdf_at(&scene.textures, glam::Vec2::ZERO),
                    ));
                }
            }
        }
        models
    }

    /// The symmetries the models declare ([`AnyBrdf::is_isotropic`],
    /// [`AnyBrdf::is_mirror_symmetric`]) choose a table's φo bins and its
    /// half-range projection. They replaced the numerical probes above;
    /// the probes stay here as the independent check: on the library's
    /// entries, the shipped scenes' materials and the constructed models,
    /// declared and probed answers agree, so tables are baked as the probes
    /// baked them. The anisotropic models must be seen as such (else the
    /// comparison checks nothing).
    #[test]
    fn declared_symmetries_equal_the_probes() {
        // Without the data folder: the analytic models and scenes only.
        let data = crate::brdf::library::test_data::data_dir(
            "brdf::hsh_table::tests::declared_symmetries_equal_the_probes (measured models and scenes only)",
        );
        let mut models = constructed_models(data.as_deref());
        models.extend(library_and_scene_models(data.as_deref()));
        let mut failures = Vec::new();
        let mut anisotropic = 0;
        for (name, brdf) in &models {
            let (iso, probe_iso) = (brdf.is_isotropic(), probe_isotropic(brdf));
            let (mirror, probe_mirror) = (brdf.is_mirror_symmetric(), probe_mirror_symmetric(brdf));
            anisotropic += usize::from(!probe_iso);
            if iso != probe_iso || mirror != probe_mirror {
                failures.push(format!(
                    "{name}: declared isotropic {iso}, mirror-symmetric {mirror}; probed {probe_iso}, {probe_mirror}"
                ));
            }
        }
        println!("{} models, {anisotropic} anisotropic", models.len());
        assert!(anisotropic >= 5, "only {anisotropic} anisotropic models");
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }
}
