//! Analytic fits of the 100 MERL materials: the Shifted Gamma Distribution
//! model (SGD) and the ABC model, with their published parameter tables.
//!
//! # References
//! - M. M. Bagher, C. Soler, N. Holzschuch, "Accurate fitting of measured
//!   reflectances using a Shifted Gamma micro-facet distribution", Computer
//!   Graphics Forum 31(4) (EGSR), 2012.
//! - J. Löw, J. Kronander, A. Ynnerman, J. Unger, "BRDF Models for Accurate and
//!   Efficient Rendering of Glossy Surfaces", ACM Trans. Graph. 31(1), 2012.
//! - Parameter tables: J. Dupuy, `dj_brdf.h` (public domain), tables
//!   `sgd::s_data` and `abc::s_data`, as CSV in the data folder
//!   (`brdf/fits/merl_sgd_bagher2012.csv`, `merl_abc_low2012.csv`).
//!
//! # Model formulas (as given in the data folder's README)
//! With h = normalize(i + o), all in the local frame, per RGB channel:
//! - SGD: f = (ρD + ρS · F(i·h) · D(h) · G1(i) · G1(o) / (cos θi cos θo)) / π,
//!   D(h) = κ · exp(−a) / (π · a^p · cos⁴θh), a = α + tan²θh / α,
//!   F(c) = f0 − c·f1 + (1 − c)⁵ (1 − f0),
//!   G1(k) = clamp(1 + λ (1 − exp(c · max(0, θk − θ0)^k)), 0, 1).
//! - ABC: f = kD/π + F(i·h) · D(h) · G / (π cos θi cos θo),
//!   D(h) = A / (1 + B (1 − cos θh))^C,
//!   G = min(1, 2 cos θh cos θi / (i·h), 2 cos θh cos θo / (o·h)),
//!   F the unpolarised dielectric Fresnel factor with the given ior.
//!
//! # Conventions
//! Both models are reciprocal (symmetric in `wo`, `wi`), so the direction
//! naming does not matter; `eval` returns f_r **without** the cosine, zero when
//! either direction is at or below the surface.
//!
//! # Sampling
//! An even mixture ([`LOBE_PROBABILITY`] = ½) of the cosine hemisphere and a
//! half-vector lobe reflected about h (pdf p_h(h)/(4 wo·h)); the cosine half
//! keeps every direction sampled (pdf ≥ cos θi/(2π)) and covers the fits'
//! heavy tails:
//! - SGD: the Beckmann density D(h) cos θh of the peak's curvature: near
//!   θh = 0, ln D ≈ −tan²θh (1/α + p/α²) (a = α + tan²θh/α), i.e. a Beckmann
//!   width α_B² = α²/(α + p), from the green channel, clamped to [1e-3, 1].
//! - ABC: the ABC distribution itself, p_h ∝ (1 + B(1 − cos θh))^{−C} per
//!   steradian, sampled exactly by inverting its CDF in 1 − cos θh.
//!
//! # Caveats
//! The fits are smooth stand-ins for the measured data, not the data; their
//! errors (the `error_*` columns of the SGD table) are up to ~0.5 in the
//! authors' metric. Some materials' fits reflect slightly more than they
//! receive at grazing angles.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use super::error::MeasuredError;
use crate::brdf::cook_torrance::BeckmannDistribution;
use crate::brdf::microfacet::reflect;
use crate::brdf::BrdfSample;
use crate::color::Rgb;
use crate::math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use crate::math::INV_PI;

/// SGD fit of one material (Bagher et al. 2012); every parameter per RGB channel.
///
/// | field | meaning |
/// |---|---|
/// | `rho_d`, `rho_s` | diffuse and specular albedo scales |
/// | `alpha`, `p` | shifted-gamma distribution shape |
/// | `f0`, `f1` | Fresnel parameters |
/// | `kappa` | NDF normalisation |
/// | `lambda`, `c`, `k`, `theta0` | shadowing term G1 (θ0 in radians) |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sgd {
    pub rho_d: [f64; 3],
    pub rho_s: [f64; 3],
    pub alpha: [f64; 3],
    pub p: [f64; 3],
    pub f0: [f64; 3],
    pub f1: [f64; 3],
    pub kappa: [f64; 3],
    pub lambda: [f64; 3],
    pub c: [f64; 3],
    pub k: [f64; 3],
    pub theta0: [f64; 3],
}

/// ABC fit of one material (Löw et al. 2012).
///
/// | field | meaning |
/// |---|---|
/// | `kd` | diffuse reflectance per channel |
/// | `a` | specular amplitude A per channel |
/// | `b`, `c` | ABC distribution shape |
/// | `ior` | index of refraction of the Fresnel factor |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Abc {
    pub kd: [f64; 3],
    pub a: [f64; 3],
    pub b: f64,
    pub c: f64,
    pub ior: f64,
}

/// Unpolarised Fresnel reflectance of a dielectric of relative index `eta` at
/// incidence cosine `c` (exact form, e.g. Cook & Torrance 1982).
fn fresnel_dielectric(c: f64, eta: f64) -> f64 {
    let g2 = eta * eta - 1.0 + c * c;
    if g2 < 0.0 {
        return 1.0;
    }
    let g = g2.sqrt();
    let a = (g - c) / (g + c);
    let b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    0.5 * a * a * (1.0 + b * b)
}

/// Half vector and the cosines a microfacet fit needs, or `None` below the surface.
fn geometry(wo: Vec3, wi: Vec3) -> Option<(f64, f64, f64, f64, f64)> {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return None;
    }
    let (o, i) = (wo.as_dvec3(), wi.as_dvec3());
    let h = (o + i).normalize();
    Some((i.z, o.z, h.z, i.dot(h), o.dot(h)))
}

impl Sgd {
    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part)): none. The specular term of
    /// the fit can be negative, so ρD/π is not a lower bound of f_r.
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](crate::brdf::AnyBrdf::is_isotropic)): f_r depends on the
    /// directions only through cosines and dot products (the half vector's):
    /// isotropic.
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](crate::brdf::AnyBrdf::is_mirror_symmetric)): the same cosines and dot
    /// products are unchanged by it: symmetric.
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r **without** the cosine (f64 evaluation, reciprocal).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let Some((cos_i, cos_o, cos_h, ih, _)) = geometry(wo, wi) else {
            return Rgb::ZERO;
        };
        let theta_i = cos_i.clamp(-1.0, 1.0).acos();
        let theta_o = cos_o.clamp(-1.0, 1.0).acos();
        let tan2_h = (1.0 - cos_h * cos_h).max(0.0) / (cos_h * cos_h);
        let f = |ch: usize| -> f32 {
            let alpha = self.alpha[ch];
            let a = alpha + tan2_h / alpha;
            let d = self.kappa[ch] * (-a).exp()
                / (std::f64::consts::PI * a.powf(self.p[ch]) * cos_h.powi(4));
            let fresnel = self.f0[ch] - ih * self.f1[ch] + (1.0 - ih).powi(5) * (1.0 - self.f0[ch]);
            let g1 = |theta: f64| {
                let x = (theta - self.theta0[ch]).max(0.0).powf(self.k[ch]);
                (1.0 + self.lambda[ch] * (1.0 - (self.c[ch] * x).exp())).clamp(0.0, 1.0)
            };
            let spec = self.rho_s[ch] * fresnel * d * g1(theta_i) * g1(theta_o) / (cos_i * cos_o);
            let value = (self.rho_d[ch] + spec) / std::f64::consts::PI;
            if value.is_finite() {
                value.max(0.0) as f32
            } else {
                0.0
            }
        };
        Rgb::new(f(0), f(1), f(2))
    }

    /// `(eval, pdf)` in one call (the [`AnyBrdf`](crate::brdf::AnyBrdf) interface).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// The sampling lobe: Beckmann of width α_B² = α²/(α + p) (module doc).
    fn lobe(&self) -> BeckmannDistribution {
        let (alpha, p) = (self.alpha[1], self.p[1]);
        let width = (alpha * alpha / (alpha + p)).sqrt();
        let width = if width.is_finite() { width } else { 1.0 };
        BeckmannDistribution::new((width as f32).clamp(1e-3, 1.0))
    }

    /// Mixture density of [`sample`](Self::sample) (module doc), per steradian of `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let lobe = self.lobe();
        mixture_pdf(wo, wi, |h| lobe.d(h) * h.z)
    }

    /// Mixture sample: `u_lobe` < ½ picks the Beckmann lobe, else the cosine
    /// hemisphere; `f = eval`, `pdf = pdf`; `None` when `wo.z ≤ 0` or `wi` is below.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        let lobe = self.lobe();
        mixture_sample(
            wo,
            u_lobe,
            u,
            |u| lobe.sample(u),
            |wi| (self.eval(wo, wi), self.pdf(wo, wi)),
        )
    }
}

impl Abc {
    /// Normalisation N = ∫₀¹ (1 + B x)^{−C} dx of the ABC half-vector density.
    fn lobe_norm(&self) -> f64 {
        let (b, c) = (self.b, self.c);
        if (1.0 - c).abs() < 1e-6 {
            (1.0 + b).ln() / b
        } else {
            ((1.0 + b).powf(1.0 - c) - 1.0) / (b * (1.0 - c))
        }
    }

    /// Density (1 + B (1 − cos θh))^{−C}/(2π N) per steradian of h.
    fn lobe_pdf(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let h = h.as_dvec3();
        // 1 − cos θh = sin²θh/(1 + cos θh), free of cancellation.
        let x = (h.x * h.x + h.y * h.y) / (1.0 + h.z);
        let p = (1.0 + self.b * x).powf(-self.c) / (2.0 * std::f64::consts::PI * self.lobe_norm());
        if p.is_finite() {
            p as f32
        } else {
            0.0
        }
    }

    /// Half vector from [`lobe_pdf`](Self::lobe_pdf): x = 1 − cos θh by the
    /// inverse CDF (1 + B x)^{1−C} = 1 + u₁ ((1 + B)^{1−C} − 1), φh = 2π u₂.
    fn sample_lobe(&self, u: Vec2) -> Vec3 {
        let (b, c, u1) = (self.b, self.c, u.x as f64);
        let x = if (1.0 - c).abs() < 1e-6 {
            ((1.0 + b).powf(u1) - 1.0) / b
        } else {
            let e = 1.0 - c;
            ((1.0 + u1 * ((1.0 + b).powf(e) - 1.0)).powf(1.0 / e) - 1.0) / b
        };
        let x = if x.is_finite() {
            x.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (cos, sin) = (1.0 - x, (x * (2.0 - x)).max(0.0).sqrt());
        let (sp, cp) = (2.0 * std::f64::consts::PI * u.y as f64).sin_cos();
        glam::DVec3::new(sin * cp, sin * sp, cos).as_vec3()
    }

    /// The Lambertian part of f_r for `wo` above the surface ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part)):
    /// kD/π, kD clamped at 0 per channel (f = kD/π plus a non-negative
    /// specular term, Löw et al. 2012), never all of f_r; `None` when kD ≤ 0.
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        let kd = Rgb::from_array(self.kd.map(|k| k as f32)).max(Rgb::ZERO);
        (kd.max_element() > 0.0).then_some((kd * INV_PI, false))
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](crate::brdf::AnyBrdf::is_isotropic)): f_r depends on the
    /// directions only through cosines and dot products (the half vector's):
    /// isotropic.
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](crate::brdf::AnyBrdf::is_mirror_symmetric)): the same cosines and dot
    /// products are unchanged by it: symmetric.
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r **without** the cosine (f64 evaluation, reciprocal).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let Some((cos_i, cos_o, cos_h, ih, oh)) = geometry(wo, wi) else {
            return Rgb::ZERO;
        };
        let g = 1f64
            .min(2.0 * cos_h * cos_i / ih)
            .min(2.0 * cos_h * cos_o / oh);
        let fresnel = fresnel_dielectric(ih, self.ior);
        let shape = (1.0 + self.b * (1.0 - cos_h)).powf(self.c);
        let f = |ch: usize| -> f32 {
            let d = self.a[ch] / shape;
            let value = self.kd[ch] / std::f64::consts::PI
                + fresnel * d * g / (std::f64::consts::PI * cos_i * cos_o);
            if value.is_finite() {
                value.max(0.0) as f32
            } else {
                0.0
            }
        };
        Rgb::new(f(0), f(1), f(2))
    }

    /// `(eval, pdf)` in one call (the [`AnyBrdf`](crate::brdf::AnyBrdf) interface).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// Mixture density of [`sample`](Self::sample) (module doc), per steradian of `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        mixture_pdf(wo, wi, |h| self.lobe_pdf(h))
    }

    /// Mixture sample: `u_lobe` < ½ picks the ABC lobe, else the cosine
    /// hemisphere; `f = eval`, `pdf = pdf`; `None` when `wo.z ≤ 0` or `wi` is below.
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        mixture_sample(
            wo,
            u_lobe,
            u,
            |u| self.sample_lobe(u),
            |wi| (self.eval(wo, wi), self.pdf(wo, wi)),
        )
    }
}

/// Probability of the half-vector lobe in the fits' mixture samplers.
pub const LOBE_PROBABILITY: f32 = 0.5;

/// LOBE_PROBABILITY · p_h(h)/(4 wo·h) + (1 − LOBE_PROBABILITY) · cos θi/π,
/// h the half vector; zero when either direction is below the surface.
fn mixture_pdf(wo: Vec3, wi: Vec3, half_pdf: impl Fn(Vec3) -> f32) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let sum = wo + wi;
    let length = sum.length();
    // wo·h = |wo + wi|/2.
    let lobe = half_pdf(sum / length) / (2.0 * length);
    LOBE_PROBABILITY * lobe + (1.0 - LOBE_PROBABILITY) * cosine_hemisphere_pdf(wi)
}

/// Lobe (half vector reflected) if `u_lobe` < [`LOBE_PROBABILITY`], else the
/// cosine hemisphere; `f` and `pdf` from `eval_pdf` at the returned direction.
fn mixture_sample(
    wo: Vec3,
    u_lobe: f32,
    u: Vec2,
    sample_half: impl Fn(Vec2) -> Vec3,
    eval_pdf: impl Fn(Vec3) -> (Rgb, f32),
) -> Option<BrdfSample> {
    if wo.z <= 0.0 {
        return None;
    }
    let wi = if u_lobe < LOBE_PROBABILITY {
        let h = sample_half(u);
        if wo.dot(h) <= 0.0 {
            return None;
        }
        reflect(wo, h).normalize()
    } else {
        sample_cosine_hemisphere(u)
    };
    if wi.z <= 0.0 || !wi.is_finite() {
        return None;
    }
    let (f, pdf) = eval_pdf(wi);
    (pdf > 0.0).then_some(BrdfSample { wi, f, pdf })
}

/// Cosine-hemisphere pdf of `wi`, zero when either direction is below the surface.
pub(super) fn cosine_pdf(wo: Vec3, wi: Vec3) -> f32 {
    if wo.z <= 0.0 {
        0.0
    } else {
        cosine_hemisphere_pdf(wi)
    }
}

/// Cosine-weighted sample of `wi` with `f = eval(wi)`.
pub(super) fn cosine_sample(wo: Vec3, u: Vec2, eval: impl Fn(Vec3) -> Rgb) -> Option<BrdfSample> {
    if wo.z <= 0.0 {
        return None;
    }
    let wi = sample_cosine_hemisphere(u);
    let pdf = cosine_hemisphere_pdf(wi);
    (wi.z > 0.0 && pdf > 0.0).then(|| BrdfSample {
        wi,
        f: eval(wi),
        pdf,
    })
}

/// A table of fitted materials read from one CSV file, in file order.
#[derive(Clone, Debug)]
pub struct FitTable<T> {
    path: PathBuf,
    entries: Vec<(String, T)>,
}

impl<T: Copy> FitTable<T> {
    /// Material names in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(n, _)| n.as_str())
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the table holds no material.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The fit of the material `name` (MERL name, e.g. "gold-metallic-paint").
    pub fn get(&self, name: &str) -> Result<T, MeasuredError> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, t)| t)
            .ok_or_else(|| MeasuredError::UnknownMaterial {
                path: self.path.clone(),
                name: name.to_string(),
            })
    }
}

/// Reads a CSV whose header must be `header`; each row yields a name and the
/// f64 values of the other columns (in header order), or an error naming the
/// file and line.
fn read_csv<T>(
    path: &Path,
    header: &[&str],
    name_columns: usize,
    build: impl Fn(&[f64]) -> T,
) -> Result<FitTable<T>, MeasuredError> {
    let text = crate::limits::read_text_bounded(path, crate::limits::MAX_TEXT_FILE_BYTES)
        .map_err(|e| MeasuredError::io(path, e))?;
    let csv_error = |line: usize, message: String| MeasuredError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    // Header.
    let found: Vec<&str> = match lines.next() {
        Some((_, l)) => l.split(',').map(str::trim).collect(),
        None => return Err(csv_error(1, "empty file (no header)".into())),
    };
    if found != header {
        return Err(csv_error(
            1,
            format!("header {found:?}, expected {header:?}"),
        ));
    }
    // Rows.
    let mut entries = Vec::new();
    for (line, text) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = text.split(',').map(str::trim).collect();
        if cells.len() != header.len() {
            return Err(csv_error(
                line,
                format!("{} columns, expected {}", cells.len(), header.len()),
            ));
        }
        let values = cells[name_columns..]
            .iter()
            .zip(&header[name_columns..])
            .map(|(c, h)| {
                // Finite as the f32 the models store (1e39 parses as an f64).
                c.parse::<f64>()
                    .ok()
                    .filter(|v| (*v as f32).is_finite())
                    .ok_or_else(|| {
                        csv_error(
                            line,
                            format!("column `{h}`: `{c}` is not a finite number in f32 range"),
                        )
                    })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if cells[0].is_empty() {
            return Err(csv_error(line, "empty material name".into()));
        }
        entries.push((cells[0].to_string(), build(&values)));
    }
    Ok(FitTable {
        path: path.to_path_buf(),
        entries,
    })
}

const SGD_HEADER: [&str; 38] = [
    "name",
    "other_name",
    "rhoD_r",
    "rhoD_g",
    "rhoD_b",
    "rhoS_r",
    "rhoS_g",
    "rhoS_b",
    "alpha_r",
    "alpha_g",
    "alpha_b",
    "p_r",
    "p_g",
    "p_b",
    "f0_r",
    "f0_g",
    "f0_b",
    "f1_r",
    "f1_g",
    "f1_b",
    "kap_r",
    "kap_g",
    "kap_b",
    "lambda_r",
    "lambda_g",
    "lambda_b",
    "c_r",
    "c_g",
    "c_b",
    "k_r",
    "k_g",
    "k_b",
    "theta0_r",
    "theta0_g",
    "theta0_b",
    "error_r",
    "error_g",
    "error_b",
];

const ABC_HEADER: [&str; 10] = [
    "name", "kD_r", "kD_g", "kD_b", "A_r", "A_g", "A_b", "B", "C", "ior",
];

/// Reads the SGD table (`merl_sgd_bagher2012.csv`).
pub fn load_sgd_table(path: impl AsRef<Path>) -> Result<FitTable<Sgd>, MeasuredError> {
    read_csv(path.as_ref(), &SGD_HEADER, 2, |v| {
        let rgb = |i: usize| [v[i], v[i + 1], v[i + 2]];
        Sgd {
            rho_d: rgb(0),
            rho_s: rgb(3),
            alpha: rgb(6),
            p: rgb(9),
            f0: rgb(12),
            f1: rgb(15),
            kappa: rgb(18),
            lambda: rgb(21),
            c: rgb(24),
            k: rgb(27),
            theta0: rgb(30),
        }
    })
}

/// Reads the ABC table (`merl_abc_low2012.csv`).
pub fn load_abc_table(path: impl AsRef<Path>) -> Result<FitTable<Abc>, MeasuredError> {
    read_csv(path.as_ref(), &ABC_HEADER, 1, |v| Abc {
        kd: [v[0], v[1], v[2]],
        a: [v[3], v[4], v[5]],
        b: v[6],
        c: v[7],
        ior: v[8],
    })
}

/// The data folder: `$RADCACHE_DATA`, else `<crate>/../shared/data`.
pub fn data_dir() -> PathBuf {
    std::env::var_os("RADCACHE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"))
}

/// Path of the SGD table in the data folder.
pub fn sgd_table_path() -> PathBuf {
    data_dir().join("brdf/fits/merl_sgd_bagher2012.csv")
}

/// Path of the ABC table in the data folder.
pub fn abc_table_path() -> PathBuf {
    data_dir().join("brdf/fits/merl_abc_low2012.csv")
}

/// The SGD fit of MERL material `name`, from the data folder's table.
pub fn sgd(name: &str) -> Result<Sgd, MeasuredError> {
    load_sgd_table(sgd_table_path())?.get(name)
}

/// The ABC fit of MERL material `name`, from the data folder's table.
pub fn abc(name: &str) -> Result<Abc, MeasuredError> {
    load_abc_table(abc_table_path())?.get(name)
}

/// The MERL material names of the SGD table (file order).
pub fn names() -> Result<Vec<String>, MeasuredError> {
    Ok(load_sgd_table(sgd_table_path())?
        .names()
        .map(str::to_string)
        .collect())
}
