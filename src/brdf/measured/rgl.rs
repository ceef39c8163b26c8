//! Reader and evaluator for the RGL measured isotropic BRDFs (`.bsdf`,
//! `tensor_file` format) of Dupuy & Jakob 2018.
//!
//! # Reference
//! J. Dupuy, W. Jakob, "An Adaptive Parameterization for Efficient Material
//! Acquisition and Rendering", ACM Trans. Graph. 37(6) (SIGGRAPH Asia), 2018;
//! evaluation and sampling follow the paper's reference evaluator
//! `powitacq` (rgl-epfl/brdf-loader), re-derived here.
//!
//! # Model
//! Each file tabulates, per incidence elevation θ of the *parameterising*
//! direction, an RGB table over a unit square (u, v) that the visible-normal
//! (VNDF) warp maps to the half vector. Evaluation inverts the VNDF warp at the
//! half vector to find (u, v), interpolates the RGB table bilinearly (and
//! linearly between θ slices), and multiplies by D(h) / (4 σ(ω)) (the NDF and
//! the projected area σ, both tabulated). Sampling warps two uniforms by the
//! tabulated luminance (an importance map over (u, v)), then by the VNDF, and
//! reflects about the sampled half vector; its pdf is the product of both warp
//! densities divided by the Jacobian 2π² u_θ sin θh · 4 (ω·h) of the
//! (u_θ, u_φ) → half-vector → reflected-direction map.
//!
//! # Conventions (which direction is which)
//! - The parameterising direction (`wi` in `powitacq`) is the one towards the
//!   **viewer**: our `wo`. The other (`wo` in `powitacq`) is the light: our `wi`.
//! - The tabulated value includes the cosine of the light direction; [`RglBrdf::eval`]
//!   divides it by `wi.z` and returns f_r **without** the cosine, like every
//!   BRDF in [`crate::brdf`].
//! - Negative RGB entries (out-of-gamut spectra) are clipped at zero per
//!   channel, as `powitacq` does by default.
//! - The tabulation is not reciprocal: `eval(wo, wi) ≠ eval(wi, wo)` in general.
//! - `pdf` is per steradian of `wi`; `sample` returns the same `f` and `pdf` as
//!   `eval`/`pdf` (it calls them on the sampled direction).
//!
//! # Caveats
//! - Only isotropic files (one φi slice) are read; anisotropic ones are refused
//!   with [`MeasuredError::Anisotropic`].
//! - The model is taken as mirror-symmetric (y → −y,
//!   [`RglBrdf::is_mirror_symmetric`]), as an isotropic material is, and an
//!   HSH table projects it on half the φi range at φo = 0. The tabulation
//!   is symmetric only up to its noise: in the four files of the data folder
//!   f_r at a direction pair and at its mirror image differ by up to 1.7 %
//!   (at most 6e-4 of the file's peak value; 2·10⁵ pseudo-random pairs).
//! - The `valid` mask and the `jacobian` flag are read but not used: the
//!   reference evaluator ignores them as well.

use std::f32::consts::PI;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::error::MeasuredError;
use crate::brdf::BrdfSample;
use crate::color::Rgb;

/// Element types of a `tensor_file` field (codes 1..=11).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dtype {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F16,
    F32,
    F64,
}

impl Dtype {
    fn from_code(code: u8) -> Option<Dtype> {
        use Dtype::*;
        Some(match code {
            1 => U8,
            2 => I8,
            3 => U16,
            4 => I16,
            5 => U32,
            6 => I32,
            7 => U64,
            8 => I64,
            9 => F16,
            10 => F32,
            11 => F64,
            _ => return None,
        })
    }

    fn size(self) -> u64 {
        use Dtype::*;
        match self {
            U8 | I8 => 1,
            U16 | I16 | F16 => 2,
            U32 | I32 | F32 => 4,
            U64 | I64 | F64 => 8,
        }
    }

    fn name(self) -> &'static str {
        use Dtype::*;
        match self {
            U8 => "u8",
            I8 => "i8",
            U16 => "u16",
            I16 => "i16",
            U32 => "u32",
            I32 => "i32",
            U64 => "u64",
            I64 => "i64",
            F16 => "f16",
            F32 => "f32",
            F64 => "f64",
        }
    }
}

/// One field of a `tensor_file`: its type, shape and raw little-endian bytes.
#[derive(Debug)]
struct Field {
    name: String,
    dtype: Dtype,
    shape: Vec<u64>,
    bytes: Vec<u8>,
}

/// Cursor over the file bytes that reports truncation by name.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl Reader<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], MeasuredError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(MeasuredError::Truncated {
                path: self.path.to_path_buf(),
                what: format!(
                    "{what} at byte {} (file has {} bytes)",
                    self.pos,
                    self.bytes.len()
                ),
            });
        };
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn u8(&mut self, what: &str) -> Result<u8, MeasuredError> {
        Ok(self.take(1, what)?[0])
    }

    fn u16(&mut self, what: &str) -> Result<u16, MeasuredError> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, what: &str) -> Result<u32, MeasuredError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &str) -> Result<u64, MeasuredError> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
}

/// Parses the header and every field of a `tensor_file`.
fn parse_tensor_file(path: &Path, bytes: &[u8]) -> Result<Vec<Field>, MeasuredError> {
    let mut r = Reader {
        bytes,
        pos: 0,
        path,
    };
    // Magic, version, field count.
    let magic = r.take(12, "header (magic)")?;
    if magic != b"tensor_file\0" {
        return Err(MeasuredError::BadMagic {
            path: path.to_path_buf(),
            expected: "tensor_file",
        });
    }
    let (major, minor) = (r.u8("header (version)")?, r.u8("header (version)")?);
    if (major, minor) != (1, 0) {
        return Err(MeasuredError::Version {
            path: path.to_path_buf(),
            major,
            minor,
        });
    }
    let count = r.u32("header (field count)")?;
    // Field descriptors, each followed by a check that its data lies in the file.
    let mut fields = Vec::new();
    for index in 0..count {
        let what = format!("descriptor of field {index}");
        let name_len = r.u16(&what)? as usize;
        let raw = r.take(name_len, &what)?;
        // Names are identifiers (`theta_i`, `vndf`, ...): anything else is a
        // corrupt descriptor, and would garble the error messages naming it.
        if raw.len() > MAX_FIELD_NAME || !raw.iter().all(|b| b.is_ascii_graphic()) {
            return Err(MeasuredError::Truncated {
                path: path.to_path_buf(),
                what: format!(
                    "descriptor of field {index}: its {name_len}-byte name is not printable ASCII \
                     of at most {MAX_FIELD_NAME} bytes (a corrupt field table)"
                ),
            });
        }
        let name = String::from_utf8_lossy(raw).into_owned();
        let what = format!("descriptor of field `{name}`");
        let ndim = r.u16(&what)?;
        let code = r.u8(&what)?;
        let offset = r.u64(&what)?;
        let mut shape = Vec::with_capacity(ndim as usize);
        for _ in 0..ndim {
            shape.push(r.u64(&what)?);
        }
        let dtype = Dtype::from_code(code).ok_or_else(|| MeasuredError::UnknownDtype {
            path: path.to_path_buf(),
            field: name.clone(),
            code,
        })?;
        let len = shape
            .iter()
            .try_fold(dtype.size(), |a, &d| a.checked_mul(d))
            .and_then(|n| n.checked_add(offset).map(|end| (n, end)));
        let data = match len {
            Some((_, end)) if end <= bytes.len() as u64 => {
                bytes[offset as usize..end as usize].to_vec()
            }
            _ => {
                return Err(MeasuredError::Truncated {
                    path: path.to_path_buf(),
                    what: format!(
                        "data of field `{name}` (offset {offset}, shape {shape:?}, {}; file has {} bytes)",
                        dtype.name(),
                        bytes.len()
                    ),
                })
            }
        };
        fields.push(Field {
            name,
            dtype,
            shape,
            bytes: data,
        });
    }
    Ok(fields)
}

/// The fields of one file, looked up by name with typed checks.
struct Fields<'a> {
    path: &'a Path,
    fields: Vec<Field>,
}

impl Fields<'_> {
    fn get(&self, name: &'static str) -> Result<&Field, MeasuredError> {
        self.fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| MeasuredError::MissingField {
                path: self.path.to_path_buf(),
                field: name,
            })
    }

    fn typed(
        &self,
        name: &'static str,
        dtype: Dtype,
        ndim: usize,
    ) -> Result<&Field, MeasuredError> {
        let f = self.get(name)?;
        if f.dtype != dtype {
            return Err(MeasuredError::WrongDtype {
                path: self.path.to_path_buf(),
                field: name,
                expected: dtype.name(),
                found: f.dtype.name(),
            });
        }
        if f.shape.len() != ndim {
            return Err(self.shape_error(name, format!("{ndim} dimensions"), &f.shape));
        }
        Ok(f)
    }

    /// A field of f32 values with `ndim` dimensions, as (shape, values).
    fn f32s(&self, name: &'static str, ndim: usize) -> Result<(Vec<u64>, Vec<f32>), MeasuredError> {
        let f = self.typed(name, Dtype::F32, ndim)?;
        let values = f
            .bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        Ok((f.shape.clone(), values))
    }

    fn shape_error(&self, field: &'static str, expected: String, found: &[u64]) -> MeasuredError {
        MeasuredError::WrongShape {
            path: self.path.to_path_buf(),
            field,
            expected,
            found: found.to_vec(),
        }
    }
}

/// Index of the interval `[values[i], values[i+1]]` holding `x` and the linear
/// weight of `values[i+1]`; a single value gives `(0, 0)`.
#[derive(Clone, Copy, Debug)]
struct ParamWeight {
    index: usize,
    w1: f32,
}

/// Largest `i` in `[0, size − 2]` with `pred(i)` true (0 if none), by bisection
/// over a monotone predicate (as `powitacq`'s `find_interval`).
fn find_interval(size: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut first, mut len) = (1usize, size as isize - 2);
    while len > 0 {
        let half = (len as usize) >> 1;
        let middle = first + half;
        if pred(middle) {
            first = middle + 1;
            len -= half as isize + 1;
        } else {
            len = half as isize;
        }
    }
    (first - 1).min(size.saturating_sub(2))
}

/// Piecewise-bilinear 2D function on [0,1]² (`nx` × `ny` vertices, x
/// contiguous), with slices along one parameter (θ) interpolated linearly; as a
/// warp it also holds the marginal (rows) and conditional (columns) CDFs
/// (Dupuy & Jakob 2018 §5; `powitacq`'s `Marginal2D`).
#[derive(Clone, Debug)]
struct Warp2D {
    nx: usize,
    ny: usize,
    params: Vec<f32>,
    /// Vertex values per slice; normalised per slice when the CDFs exist.
    data: Vec<f32>,
    /// `ny` entries per slice; empty for an interpolant without warp.
    marginal_cdf: Vec<f32>,
    /// `nx · ny` entries per slice; empty for an interpolant without warp.
    conditional_cdf: Vec<f32>,
    /// Factor from `data` to the density on [0,1]²: (nx−1)(ny−1) for a warp, 1 otherwise.
    scale: f32,
}

impl Warp2D {
    /// Interpolant only: `eval` returns the bilinear interpolation of `data`.
    fn interpolant(nx: usize, ny: usize, params: Vec<f32>, data: Vec<f32>) -> Warp2D {
        debug_assert_eq!(data.len(), nx * ny * params.len());
        Warp2D {
            nx,
            ny,
            params,
            data,
            marginal_cdf: Vec::new(),
            conditional_cdf: Vec::new(),
            scale: 1.0,
        }
    }

    /// Warp: each slice normalised to unit integral over [0,1]², with CDFs
    /// built in cell units (trapezoid rule, exact for bilinear data).
    fn warp(nx: usize, ny: usize, params: Vec<f32>, mut data: Vec<f32>) -> Warp2D {
        let n = nx * ny;
        let mut marginal_cdf = vec![0.0f32; ny * params.len()];
        let mut conditional_cdf = vec![0.0f32; n * params.len()];
        for slice in 0..params.len() {
            let d = &mut data[slice * n..(slice + 1) * n];
            let cc = &mut conditional_cdf[slice * n..(slice + 1) * n];
            let mc = &mut marginal_cdf[slice * ny..(slice + 1) * ny];
            // Conditional CDF of each row.
            for y in 0..ny {
                let mut sum = 0.0f64;
                for x in 0..nx - 1 {
                    let i = y * nx + x;
                    sum += 0.5 * (d[i] as f64 + d[i + 1] as f64);
                    cc[i + 1] = sum as f32;
                }
            }
            // Marginal CDF over rows.
            let mut sum = 0.0f64;
            for y in 0..ny - 1 {
                sum += 0.5 * (cc[(y + 1) * nx - 1] as f64 + cc[(y + 2) * nx - 1] as f64);
                mc[y + 1] = sum as f32;
            }
            // Normalise the slice (an all-zero slice stays zero).
            let norm = if sum > 0.0 { (1.0 / sum) as f32 } else { 0.0 };
            cc.iter_mut()
                .chain(mc.iter_mut())
                .chain(d.iter_mut())
                .for_each(|v| *v *= norm);
        }
        Warp2D {
            nx,
            ny,
            params,
            data,
            marginal_cdf,
            conditional_cdf,
            scale: ((nx - 1) * (ny - 1)) as f32,
        }
    }

    fn param_weight(&self, p: f32) -> ParamWeight {
        if self.params.len() == 1 {
            return ParamWeight { index: 0, w1: 0.0 };
        }
        let index = find_interval(self.params.len(), |i| self.params[i] <= p);
        let (p0, p1) = (self.params[index], self.params[index + 1]);
        ParamWeight {
            index,
            w1: ((p - p0) / (p1 - p0)).clamp(0.0, 1.0),
        }
    }

    /// `table[i]` of the slice, interpolated between the two neighbouring slices.
    #[inline]
    fn lookup(table: &[f32], slice_len: usize, i: usize, pw: ParamWeight) -> f32 {
        let v0 = table[pw.index * slice_len + i];
        if pw.w1 == 0.0 {
            v0
        } else {
            (1.0 - pw.w1) * v0 + pw.w1 * table[(pw.index + 1) * slice_len + i]
        }
    }

    /// Cell containing `p` ∈ [0,1]² and the position inside it.
    fn cell(&self, p: Vec2) -> (usize, usize, Vec2) {
        let s = p * Vec2::new((self.nx - 1) as f32, (self.ny - 1) as f32);
        let x = (s.x.max(0.0) as usize).min(self.nx - 2);
        let y = (s.y.max(0.0) as usize).min(self.ny - 2);
        (x, y, s - Vec2::new(x as f32, y as f32))
    }

    /// Density (warp) or interpolated value (interpolant) at `p` ∈ [0,1]².
    fn eval(&self, p: Vec2, pw: ParamWeight) -> f32 {
        let (x, y, w) = self.cell(p);
        let n = self.nx * self.ny;
        let i = x + y * self.nx;
        let v = |k| Self::lookup(&self.data, n, k, pw);
        let (v00, v10, v01, v11) = (v(i), v(i + 1), v(i + self.nx), v(i + self.nx + 1));
        let c0 = (1.0 - w.y) * v00 + w.y * v01;
        let c1 = (1.0 - w.y) * v10 + w.y * v11;
        ((1.0 - w.x) * c0 + w.x * c1) * self.scale
    }

    /// Inverse of [`sample`](Self::sample): the uniform point that the warp maps
    /// to `p`, and the warp's density at `p`.
    fn invert(&self, p: Vec2, pw: ParamWeight) -> (Vec2, f32) {
        let (nx, n) = (self.nx, self.nx * self.ny);
        let (x, y, w) = self.cell(p);
        let i = x + y * nx;
        let v = |k| Self::lookup(&self.data, n, k, pw);
        let cc = |k| Self::lookup(&self.conditional_cdf, n, k, pw);
        // Invert the column: conditional CDF of the interpolated row.
        let (v00, v10, v01, v11) = (v(i), v(i + 1), v(i + nx), v(i + nx + 1));
        let c0 = (1.0 - w.y) * v00 + w.y * v01;
        let c1 = (1.0 - w.y) * v10 + w.y * v11;
        let pdf = (1.0 - w.x) * c0 + w.x * c1;
        let mut sx = w.x * (c0 + 0.5 * w.x * (c1 - c0));
        sx += (1.0 - w.y) * cc(i) + w.y * cc(i + nx);
        let row = y * nx;
        let (r0, r1) = (cc(row + nx - 1), cc(row + 2 * nx - 1));
        let total = (1.0 - w.y) * r0 + w.y * r1;
        sx = if total > 0.0 { sx / total } else { 0.0 };
        // Invert the row: marginal CDF.
        let mut sy = w.y * (r0 + 0.5 * w.y * (r1 - r0));
        sy += Self::lookup(&self.marginal_cdf, self.ny, y, pw);
        (Vec2::new(sx, sy), pdf * self.scale)
    }

    /// Warps a uniform point of [0,1)² to the tabulated density; returns the
    /// point and its density.
    fn sample(&self, u: Vec2, pw: ParamWeight) -> (Vec2, f32) {
        const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;
        let mut s = u.clamp(
            Vec2::splat(1.0 - ONE_MINUS_EPSILON),
            Vec2::splat(ONE_MINUS_EPSILON),
        );
        let (nx, ny, n) = (self.nx, self.ny, self.nx * self.ny);
        let mc = |k| Self::lookup(&self.marginal_cdf, ny, k, pw);
        let cc = |k| Self::lookup(&self.conditional_cdf, n, k, pw);
        // Row: invert the piecewise-quadratic marginal CDF.
        let row = find_interval(ny, |k| mc(k) < s.y);
        s.y -= mc(row);
        let offset = row * nx;
        let (r0, r1) = (cc(offset + nx - 1), cc(offset + 2 * nx - 1));
        s.y = solve_linear_density(r0, r1, s.y);
        // Column: invert the conditional CDF of the interpolated row.
        s.x *= (1.0 - s.y) * r0 + s.y * r1;
        let conditional = |k| (1.0 - s.y) * cc(offset + k) + s.y * cc(offset + nx + k);
        let col = find_interval(nx, |k| conditional(k) < s.x);
        s.x -= conditional(col);
        let i = offset + col;
        let v = |k| Self::lookup(&self.data, n, k, pw);
        let c0 = (1.0 - s.y) * v(i) + s.y * v(i + nx);
        let c1 = (1.0 - s.y) * v(i + 1) + s.y * v(i + nx + 1);
        s.x = solve_linear_density(c0, c1, s.x);
        let p =
            (Vec2::new(col as f32, row as f32) + s) / Vec2::new((nx - 1) as f32, (ny - 1) as f32);
        (p, ((1.0 - s.x) * c0 + s.x * c1) * self.scale)
    }
}

/// t ∈ [0,1] with ∫₀ᵗ ((1−s)a + s b) ds = `target` (the inverse of the CDF of a
/// linear density with end values `a`, `b`).
#[inline]
fn solve_linear_density(a: f32, b: f32, target: f32) -> f32 {
    let t = if (a - b).abs() < 1e-4 * (a + b) {
        2.0 * target / (a + b)
    } else {
        (a - (a * a - 2.0 * target * (a - b)).max(0.0).sqrt()) / (a - b)
    };
    if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[inline]
fn theta_to_u(theta: f32) -> f32 {
    (theta * (2.0 / PI)).max(0.0).sqrt()
}

#[inline]
fn phi_to_u(phi: f32) -> f32 {
    (phi + PI) / (2.0 * PI)
}

/// A measured isotropic RGB BRDF from the RGL database (Dupuy & Jakob 2018).
///
/// | field (file) | shape | role |
/// |---|---|---|
/// | `theta_i` | n_θ | elevations of the viewer direction of the slices (radians) |
/// | `ndf`, `sigma` | 2 × n | microfacet NDF D and projected area σ over (u_θ, u_φ) |
/// | `vndf` | 1 × n_θ × n × n | visible-normal warp per slice |
/// | `luminance` | 1 × n_θ × m × m | luminance importance map over the warped square |
/// | `rgb` | 1 × n_θ × 3 × m × m | RGB values over the warped square, cosine of the light included |
///
/// Loaded with [`RglBrdf::load`]; evaluated in the local frame (see the module docs).
#[derive(Clone, Debug)]
pub struct RglBrdf {
    description: String,
    ndf: Warp2D,
    sigma: Warp2D,
    vndf: Warp2D,
    luminance: Warp2D,
    rgb: [Warp2D; 3],
}

/// Longest field name accepted in a tensor file (the format's own names
/// have at most 11 bytes).
const MAX_FIELD_NAME: usize = 64;

impl RglBrdf {
    /// Reads an RGL `.bsdf` file (RGB version).
    ///
    /// Errors name the file and the problem: I/O failure, bad magic or
    /// version, truncated header, descriptor or data, unknown dtype, missing
    /// field, wrong dtype or shape, anisotropic file.
    pub fn load(path: impl AsRef<Path>) -> Result<RglBrdf, MeasuredError> {
        let path = path.as_ref();
        let bytes = crate::limits::read_bounded(path, crate::limits::MAX_MEASURED_FILE_BYTES)
            .map_err(|e| MeasuredError::io(path, e))?;
        RglBrdf::from_bytes(path, &bytes)
    }

    /// Parses the bytes of a `.bsdf` file; `path` only names it in errors.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<RglBrdf, MeasuredError> {
        let f = Fields {
            path,
            fields: parse_tensor_file(path, bytes)?,
        };
        // Parameters: one φ slice (isotropic), n_θ θ slices.
        let (_, phi) = f.f32s("phi_i", 1)?;
        if phi.len() != 1 {
            return Err(MeasuredError::Anisotropic {
                path: path.to_path_buf(),
                count: phi.len() as u64,
            });
        }
        let (_, theta) = f.f32s("theta_i", 1)?;
        if theta.is_empty() || theta.windows(2).any(|w| w[0] >= w[1]) {
            return Err(f.shape_error(
                "theta_i",
                "a non-empty increasing list".into(),
                &[theta.len() as u64],
            ));
        }
        let n_theta = theta.len() as u64;
        // Tables without parameters: NDF and projected area.
        let plain = |name: &'static str| -> Result<Warp2D, MeasuredError> {
            let (shape, data) = f.f32s(name, 2)?;
            if shape[0] < 2 || shape[1] < 2 {
                return Err(f.shape_error(name, "[ny ≥ 2, nx ≥ 2]".into(), &shape));
            }
            Ok(Warp2D::interpolant(
                shape[1] as usize,
                shape[0] as usize,
                vec![0.0],
                data,
            ))
        };
        let (ndf, sigma) = (plain("ndf")?, plain("sigma")?);
        // Tables per θ slice: VNDF and luminance warps.
        let sliced = |name: &'static str| -> Result<(usize, usize, Vec<f32>), MeasuredError> {
            let (shape, data) = f.f32s(name, 4)?;
            if shape[0] != 1 || shape[1] != n_theta || shape[2] < 2 || shape[3] < 2 {
                return Err(f.shape_error(name, format!("[1, {n_theta}, ny ≥ 2, nx ≥ 2]"), &shape));
            }
            Ok((shape[3] as usize, shape[2] as usize, data))
        };
        let (nx, ny, data) = sliced("vndf")?;
        let vndf = Warp2D::warp(nx, ny, theta.clone(), data);
        let (mx, my, data) = sliced("luminance")?;
        let luminance = Warp2D::warp(mx, my, theta.clone(), data);
        // RGB per θ slice and channel, on the luminance grid.
        let (shape, data) = f.f32s("rgb", 5)?;
        if shape != [1, n_theta, 3, my as u64, mx as u64] {
            return Err(f.shape_error(
                "rgb",
                format!("[1, {n_theta}, 3, {my}, {mx}] (as luminance)"),
                &shape,
            ));
        }
        let m = mx * my;
        let rgb = [0, 1, 2].map(|c| {
            let channel = (0..theta.len())
                .flat_map(|t| data[(t * 3 + c) * m..(t * 3 + c + 1) * m].iter().copied())
                .collect();
            Warp2D::interpolant(mx, my, theta.clone(), channel)
        });
        // Description (optional text) and the jacobian flag (checked, unused).
        let description = f
            .get("description")
            .map(|d| String::from_utf8_lossy(&d.bytes).into_owned())
            .unwrap_or_default();
        f.typed("jacobian", Dtype::U8, 1)?;
        Ok(RglBrdf {
            description,
            ndf,
            sigma,
            vndf,
            luminance,
            rgb,
        })
    }

    /// Leaks the loaded table to `'static` so that it can be held by the
    /// `Copy` enum [`AnyBrdf`](crate::brdf::AnyBrdf) without reference
    /// counting or lifetimes. Call once per loaded file: the memory lives
    /// until the process exits, which for a CLI run is what a loaded
    /// material does anyway.
    pub fn leak(self) -> &'static Self {
        Box::leak(Box::new(self))
    }

    /// `(eval, pdf)` in one call (the [`AnyBrdf`](crate::brdf::AnyBrdf) interface).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        (self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// The file's `description` field (e.g. "White A4 paper (160 gsm)").
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The reference value f_r · cos θ(light) for viewer `wo` and light `wi`,
    /// with its VNDF-warp coordinates; `None` below the surface.
    fn eval_cos(&self, wo: Vec3, wi: Vec3) -> Option<Rgb> {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return None;
        }
        let h = (wo + wi).normalize();
        // Spherical coordinates → unit square (u_θ, u_φ); φ of h relative to wo.
        let theta_o = wo.z.clamp(-1.0, 1.0).acos();
        let phi_o = wo.y.atan2(wo.x);
        let theta_h = h.z.clamp(-1.0, 1.0).acos();
        let phi_h = h.y.atan2(h.x);
        let u_o = Vec2::new(theta_to_u(theta_o), phi_to_u(phi_o));
        let mut u_h = Vec2::new(theta_to_u(theta_h), phi_to_u(phi_h - phi_o));
        u_h.y -= u_h.y.floor();
        // Invert the VNDF warp, interpolate RGB, scale by D / (4σ).
        let pw_v = self.vndf.param_weight(theta_o);
        let (s, _) = self.vndf.invert(u_h, pw_v);
        let pw_c = self.rgb[0].param_weight(theta_o);
        let rgb = Rgb::new(
            self.rgb[0].eval(s, pw_c),
            self.rgb[1].eval(s, pw_c),
            self.rgb[2].eval(s, pw_c),
        )
        .max(Rgb::ZERO);
        let p0 = ParamWeight { index: 0, w1: 0.0 };
        let sigma = self.sigma.eval(u_o, p0);
        if sigma <= 0.0 {
            return Some(Rgb::ZERO);
        }
        Some(rgb * (self.ndf.eval(u_h, p0) / (4.0 * sigma)))
    }

    /// The Lambertian part of f_r ([`AnyBrdf::lambertian_part`](crate::brdf::AnyBrdf::lambertian_part)): none, measured data have no
    /// analytic diffuse term.
    pub fn lambertian_part(&self, _wo: Vec3) -> Option<(Rgb, bool)> {
        None
    }

    /// Isotropy ([`AnyBrdf::is_isotropic`](crate::brdf::AnyBrdf::is_isotropic)): isotropic, the only
    /// files read (one φ slice): f_r depends on θo, θh and φh − φo.
    pub fn is_isotropic(&self) -> bool {
        true
    }

    /// Mirror symmetry y → −y ([`AnyBrdf::is_mirror_symmetric`](crate::brdf::AnyBrdf::is_mirror_symmetric)): taken as symmetric (module
    /// doc, caveats: the tabulation is, up to its noise).
    pub fn is_mirror_symmetric(&self) -> bool {
        true
    }

    /// f_r(wo, wi) **without** the cosine (local frame; `wo` towards the viewer,
    /// `wi` towards the light; zero below the surface).
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        match self.eval_cos(wo, wi) {
            Some(f) => {
                let f = f / wi.z;
                if f.is_finite() {
                    // A negative sample (a corrupt file) is no reflectance.
                    f.max(Rgb::ZERO)
                } else {
                    Rgb::ZERO
                }
            }
            None => Rgb::ZERO,
        }
    }

    /// Density of [`sample`](Self::sample) per steradian of `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        let theta_o = wo.z.clamp(-1.0, 1.0).acos();
        let phi_o = wo.y.atan2(wo.x);
        let theta_h = h.z.clamp(-1.0, 1.0).acos();
        let mut u_h = Vec2::new(theta_to_u(theta_h), phi_to_u(h.y.atan2(h.x) - phi_o));
        u_h.y -= u_h.y.floor();
        let (s, vndf_pdf) = self.vndf.invert(u_h, self.vndf.param_weight(theta_o));
        let lum_pdf = self.luminance.eval(s, self.luminance.param_weight(theta_o));
        let sin_theta_h = (1.0 - h.z * h.z).max(0.0).sqrt();
        let jacobian = (2.0 * PI * PI * u_h.x * sin_theta_h).max(1e-6) * 4.0 * wo.dot(h);
        let pdf = vndf_pdf * lum_pdf / jacobian;
        if pdf.is_finite() {
            pdf.max(0.0)
        } else {
            0.0
        }
    }

    /// Importance-samples the light direction `wi` for viewer `wo`: luminance
    /// warp, then VNDF warp to a half vector, then reflection. `u_lobe` is
    /// unused. Returns `f = eval(wo, wi)` and `pdf = pdf(wo, wi)`; `None` when
    /// `wo.z ≤ 0`, the reflected direction is below the surface, or the pdf is 0.
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BrdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let theta_o = wo.z.clamp(-1.0, 1.0).acos();
        let phi_o = wo.y.atan2(wo.x);
        let (s, _) = self
            .luminance
            .sample(Vec2::new(u.y, u.x), self.luminance.param_weight(theta_o));
        let (u_h, _) = self.vndf.sample(s, self.vndf.param_weight(theta_o));
        let theta_h = u_h.x * u_h.x * (PI / 2.0);
        let phi_h = (2.0 * u_h.y - 1.0) * PI + phi_o;
        let (sin_t, cos_t) = theta_h.sin_cos();
        let (sin_p, cos_p) = phi_h.sin_cos();
        let h = Vec3::new(cos_p * sin_t, sin_p * sin_t, cos_t);
        let wi = (2.0 * wo.dot(h) * h - wo).normalize();
        if wi.z <= 0.0 || !wi.is_finite() {
            return None;
        }
        let pdf = self.pdf(wo, wi);
        (pdf > 0.0).then(|| BrdfSample {
            wi,
            f: self.eval(wo, wi),
            pdf,
        })
    }
}
