//! Reader for the MERL isotropic BRDF binary format, with nearest-bin lookup
//! in Rusinkiewicz half/difference coordinates.
//!
//! # References
//! - W. Matusik, H. Pfister, M. Brand, L. McMillan, "A Data-Driven Reflectance
//!   Model", ACM Trans. Graph. 22(3) (SIGGRAPH), 2003; the format and the
//!   lookup follow the authors' reference reader `BRDFRead.cpp`.
//! - S. Rusinkiewicz, "A New Change of Variables for Efficient BRDF
//!   Representation", Eurographics Workshop on Rendering, 1998.
//!
//! # Format
//! Little-endian: three i32 dimensions (90, 90, 180 = θh, θd, φd), then
//! 3 × 90·90·180 f64 values (red block, green, blue), index
//! `φd + 180 (θd + 90 θh)`. Values are scaled by 1/1500, 1.15/1500, 1.66/1500
//! per channel; negative values mark missing samples.
//!
//! # Conventions
//! - Bins (as the reference reader): θh bin = ⌊√(θh / (π/2)) · 90⌋
//!   (non-linear, finer near the specular peak), θd bin = ⌊θd / (π/2) · 90⌋,
//!   φd bin = ⌊φd / π · 180⌋ after folding φd into [0, π) by reciprocity; each
//!   clamped to its range. Lookup is **nearest bin** (no interpolation).
//! - The value is f_r **without** the cosine and is reciprocal, so `wo`/`wi`
//!   naming does not matter. Missing samples evaluate to 0 (per channel).
//! - Sampling is cosine-weighted (pdf = cos θi / π), not importance sampling
//!   of the tabulated lobe.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use glam::{DVec3, Vec2, Vec3};

use super::error::MeasuredError;
use super::fits::{cosine_pdf, cosine_sample};
use crate::brdf::BrdfSample;
use crate::color::Rgb;

/// Resolution of the θh axis.
pub const THETA_H_BINS: usize = 90;
/// Resolution of the θd axis.
pub const THETA_D_BINS: usize = 90;
/// Resolution of the φd axis (over [0, π)).
pub const PHI_D_BINS: usize = 180;
/// Number of samples per channel.
pub const SAMPLES: usize = THETA_H_BINS * THETA_D_BINS * PHI_D_BINS;
/// Per-channel scale factors of the stored values (MERL reference reader).
pub const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];
/// Size in bytes of a well-formed file.
pub const FILE_SIZE: usize = 12 + 3 * SAMPLES * 8;

/// A measured MERL BRDF: 90 × 90 × 180 RGB samples (scaled, f32).
#[derive(Clone, Debug)]
pub struct MerlBrdf {
    /// Scaled RGB per bin; missing samples are stored as 0.
    values: Vec<[f32; 3]>,
}

/// Rusinkiewicz (1998) half/difference angles of a direction pair:
/// (θh, φh, θd, φd), φd in (−π, π].
pub fn half_diff_angles(wo: Vec3, wi: Vec3) -> (f64, f64, f64, f64) {
    let (o, i) = (wo.as_dvec3(), wi.as_dvec3());
    let h = (o + i).normalize();
    let theta_h = h.z.clamp(-1.0, 1.0).acos();
    let phi_h = h.y.atan2(h.x);
    // Difference vector: rotate wi by −φh about z, then by −θh about y.
    let d = rotate_y(rotate_z(i, -phi_h), -theta_h);
    let theta_d = d.z.clamp(-1.0, 1.0).acos();
    let phi_d = d.y.atan2(d.x);
    (theta_h, phi_h, theta_d, phi_d)
}

/// The direction pair (wo, wi) of Rusinkiewicz angles (inverse of
/// [`half_diff_angles`]; wo is the mirror of wi about the half vector).
pub fn directions_from_half_diff(
    theta_h: f64,
    phi_h: f64,
    theta_d: f64,
    phi_d: f64,
) -> (Vec3, Vec3) {
    let d = DVec3::new(
        theta_d.sin() * phi_d.cos(),
        theta_d.sin() * phi_d.sin(),
        theta_d.cos(),
    );
    let i = rotate_z(rotate_y(d, theta_h), phi_h);
    let h = DVec3::new(
        theta_h.sin() * phi_h.cos(),
        theta_h.sin() * phi_h.sin(),
        theta_h.cos(),
    );
    let o = 2.0 * i.dot(h) * h - i;
    (o.as_vec3(), i.as_vec3())
}

fn rotate_z(v: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn rotate_y(v: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// Bin indices (θh, θd, φd) of Rusinkiewicz angles, as the reference reader.
pub fn bin_of(theta_h: f64, theta_d: f64, phi_d: f64) -> (usize, usize, usize) {
    let th = if theta_h <= 0.0 {
        0
    } else {
        (((theta_h / FRAC_PI_2).sqrt() * THETA_H_BINS as f64) as usize).min(THETA_H_BINS - 1)
    };
    let td = ((theta_d.max(0.0) / FRAC_PI_2 * THETA_D_BINS as f64) as usize).min(THETA_D_BINS - 1);
    let phi = if phi_d < 0.0 { phi_d + PI } else { phi_d };
    let pd = ((phi.max(0.0) / PI * PHI_D_BINS as f64) as usize).min(PHI_D_BINS - 1);
    (th, td, pd)
}

/// Linear index of a bin in the file's blocks.
pub fn bin_index(theta_h_bin: usize, theta_d_bin: usize, phi_d_bin: usize) -> usize {
    phi_d_bin + PHI_D_BINS * (theta_d_bin + THETA_D_BINS * theta_h_bin)
}

impl MerlBrdf {
    /// Reads a MERL `.binary` file. Errors name the file: I/O, dimensions other
    /// than 90 × 90 × 180, truncated (or oversized) data.
    pub fn load(path: impl AsRef<Path>) -> Result<MerlBrdf, MeasuredError> {
        let path = path.as_ref();
        // Every MERL file has the same size: refuse any other before reading it.
        let bytes = crate::limits::read_bounded(path, FILE_SIZE as u64)
            .map_err(|e| MeasuredError::io(path, e))?;
        MerlBrdf::from_bytes(path, &bytes)
    }

    /// Parses the bytes of a MERL file; `path` only names it in errors.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<MerlBrdf, MeasuredError> {
        // Dimensions.
        if bytes.len() < 12 {
            return Err(MeasuredError::Truncated {
                path: path.to_path_buf(),
                what: format!("header (12 bytes of dimensions; file has {})", bytes.len()),
            });
        }
        let dim = |k: usize| {
            i32::from_le_bytes([
                bytes[4 * k],
                bytes[4 * k + 1],
                bytes[4 * k + 2],
                bytes[4 * k + 3],
            ])
        };
        let dims = [dim(0), dim(1), dim(2)];
        if dims != [THETA_H_BINS as i32, THETA_D_BINS as i32, PHI_D_BINS as i32] {
            return Err(MeasuredError::MerlDimensions {
                path: path.to_path_buf(),
                dims,
            });
        }
        // Data: three f64 blocks, exactly.
        if bytes.len() != FILE_SIZE {
            return Err(MeasuredError::Truncated {
                path: path.to_path_buf(),
                what: format!("data: {} bytes, expected {FILE_SIZE}", bytes.len()),
            });
        }
        let value = |channel: usize, i: usize| {
            let at = 12 + 8 * (channel * SAMPLES + i);
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[at..at + 8]);
            let v = f64::from_le_bytes(b) * SCALE[channel];
            if v.is_finite() && v > 0.0 {
                v as f32
            } else {
                0.0
            }
        };
        let values = (0..SAMPLES)
            .map(|i| [value(0, i), value(1, i), value(2, i)])
            .collect();
        Ok(MerlBrdf { values })
    }

    /// Writes `f(θh, θd, φd)` (f_r without cosine, at the bin centres) as a MERL
    /// file: the inverse of [`load`](Self::load), for tests and conversions.
    /// Bin centres: θh = ((i + ½)/90)² π/2, θd = (j + ½)/90 · π/2, φd = (k + ½)/180 · π.
    pub fn write_tabulated(
        path: impl AsRef<Path>,
        f: impl Fn(f64, f64, f64) -> [f64; 3],
    ) -> Result<(), MeasuredError> {
        let path = path.as_ref();
        let mut blocks = vec![vec![0f64; SAMPLES]; 3];
        for th in 0..THETA_H_BINS {
            let t = (th as f64 + 0.5) / THETA_H_BINS as f64;
            let theta_h = t * t * FRAC_PI_2;
            for td in 0..THETA_D_BINS {
                let theta_d = (td as f64 + 0.5) / THETA_D_BINS as f64 * FRAC_PI_2;
                for pd in 0..PHI_D_BINS {
                    let phi_d = (pd as f64 + 0.5) / PHI_D_BINS as f64 * PI;
                    let v = f(theta_h, theta_d, phi_d);
                    let i = bin_index(th, td, pd);
                    for c in 0..3 {
                        blocks[c][i] = v[c] / SCALE[c];
                    }
                }
            }
        }
        let mut bytes = Vec::with_capacity(FILE_SIZE);
        for d in [THETA_H_BINS, THETA_D_BINS, PHI_D_BINS] {
            bytes.extend_from_slice(&(d as i32).to_le_bytes());
        }
        for v in blocks.iter().flatten() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(path, bytes).map_err(|e| MeasuredError::io(path, e))
    }

    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part)): none, measured data have no
    /// analytic diffuse term.
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](crate::brdf::AnyBrdf::is_isotropic)): isotropic by format
    /// (θh, θd, φd only).
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](crate::brdf::AnyBrdf::is_mirror_symmetric)): taken as symmetric, like
    /// the RGL tables (the mirror maps φd to π − φd, another bin of the same
    /// table; the tests' synthetic tables are symmetric).
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r **without** the cosine, nearest bin; zero below the surface or
    /// where the sample is missing.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let (theta_h, _, theta_d, phi_d) = half_diff_angles(wo, wi);
        let (th, td, pd) = bin_of(theta_h, theta_d, phi_d);
        Rgb::from_array(self.values[bin_index(th, td, pd)])
    }

    /// `(eval, pdf)` in one call (the [`AnyBrdf`](crate::brdf::AnyBrdf) interface).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// Leaks the loaded table to `'static` so that it can be held by the
    /// `Copy` enum [`AnyBrdf`](crate::brdf::AnyBrdf) without reference
    /// counting or lifetimes. Call once per loaded file: the memory lives
    /// until the process exits, which for a CLI run is what a loaded
    /// material does anyway.
    pub fn leak(self) -> &'static Self {
        Box::leak(Box::new(self))
    }

    /// Cosine-hemisphere density, per steradian of `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        cosine_pdf(wo, wi)
    }

    /// Cosine-weighted sample; `f = eval`, `pdf = pdf`; `None` when `wo.z ≤ 0`.
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        cosine_sample(wo, u, |wi| self.eval(wo, wi))
    }
}
