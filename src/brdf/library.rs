//! The BRDF library: one TOML descriptor per entry in `brdfs/NAME.toml`, read
//! into [`AnyBrdf`] values; measured and fitted sources are found by checksum
//! in the data folder, never committed.
//!
//! # Descriptor schema (see `brdfs/README.md` for every model's parameters)
//! ```toml
//! name = "gold-ggx"            # must equal the file stem
//! model = "ggx-conductor"      # a Model name (Model::ALL)
//! provenance = "..."           # who made it, from what
//! licence = "..."
//! bands = 8                    # optional: HSH band count override (1..=10)
//! tolerance = 0.05             # optional: band-selection tolerance (relative L2)
//! [parameters]                 # model-specific; unknown or missing keys are errors
//! f0 = [1.0, 0.78, 0.34]       # a colour is [r, g, b] or one number
//! alpha = 0.2
//! [source]                     # measured (rgl, merl) and fitted (sgd-fit, abc-fit) models only
//! file = "brdf/rgl/paper_white_rgb.bsdf"   # relative to the data folder (or absolute)
//! merl_name = "gold-metallic-paint"        # fits only; `file` then defaults to the fit CSV
//! sha256 = "..."               # of the file: a mismatch is an error
//! ```
//!
//! # Location
//! The library folder is `--brdfs DIR` / `RADCACHE_BRDFS`, else `./brdfs`,
//! else the repository's `brdfs/` ([`resolve_library_dir`]). The data folder is
//! `--data DIR` / `RADCACHE_DATA`, else `<repository>/../shared/data`
//! ([`resolve_data_dir`]). Baked HSH tables live in `brdfs/baked/` (build
//! artefacts, git-ignored).
//!
//! # Errors
//! Every [`LibraryError`] names the descriptor (with the line for syntax and
//! schema errors) and, for data problems, the expected data path.

pub mod admin;
pub mod plot;

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use glam::{Vec2, Vec3};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use super::hsh_table::{self, BandReport, HshBrdfTable, HshTableError};
use super::measured::{fits, MeasuredError, MerlBrdf, RglBrdf};
use super::{
    AnyBrdf, AshikhminShirley, BlinnPhong, CookTorrance, GgxConductor, GgxPlastic, GltfPbr,
    Lafortune, LafortuneLobe, Lambertian, ModifiedPhong, Ward,
};
use crate::color::Rgb;
use crate::math::sampler::hash2;

/// Environment variable naming the library folder.
pub const BRDFS_ENV: &str = "RADCACHE_BRDFS";
/// Environment variable naming the data folder.
pub const DATA_ENV: &str = "RADCACHE_DATA";
/// Sub-folder of the library holding baked tables and band reports.
pub const BAKED_DIR: &str = "baked";
/// Version of the source hash recipe (bumped when it or the table format changes).
pub const SOURCE_HASH_VERSION: u32 = 1;

/// The library folder: `explicit` (from `--brdfs` or `RADCACHE_BRDFS`), else
/// `./brdfs` when it is a folder, else the repository's `brdfs/`.
pub fn resolve_library_dir(explicit: Option<&Path>) -> PathBuf {
    if let Some(dir) = explicit {
        return dir.to_path_buf();
    }
    if let Some(dir) = std::env::var_os(BRDFS_ENV).filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    let local = PathBuf::from("brdfs");
    if local.is_dir() {
        return local;
    }
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/brdfs"))
}

/// The data folder: `explicit` (from `--data` or `RADCACHE_DATA`), else
/// `<repository>/../shared/data`.
pub fn resolve_data_dir(explicit: Option<&Path>) -> PathBuf {
    match explicit {
        Some(dir) => dir.to_path_buf(),
        None => fits::data_dir(),
    }
}

/// The data folder for unit tests, with the integration tests' semantics: the
/// very helper of `tests/support/data.rs` (`data_dir(what)` is `None`, after
/// one loud `SKIPPED` line, only when the folder is absent and neither
/// `RADCACHE_DATA` nor `CI` is set).
#[cfg(test)]
#[doc(hidden)]
#[path = "../../tests/support/data.rs"]
pub mod test_data;

/// A library, descriptor or data-file problem; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A folder or descriptor cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A descriptor is not valid TOML or breaks the schema (`line` is 1-based, 0 if unknown).
    #[error("{}{}: {message}", path.display(), line_suffix(*line))]
    Descriptor {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The data file a descriptor names is absent, unreadable or has another checksum.
    #[error("{}: data file {}: {problem}", descriptor.display(), data.display())]
    Data {
        descriptor: PathBuf,
        data: PathBuf,
        problem: String,
    },
    /// The data file is present and matches its checksum but does not parse.
    #[error("{}: {source}", descriptor.display())]
    Measured {
        descriptor: PathBuf,
        #[source]
        source: MeasuredError,
    },
    /// No entry of that name.
    #[error("{}: no BRDF library entry named `{name}` (entries: {known})", dir.display())]
    UnknownEntry {
        dir: PathBuf,
        name: String,
        known: String,
    },
    /// A baked table cannot be read or written (the message names the table file).
    #[error("{}: {source}", descriptor.display())]
    Table {
        descriptor: PathBuf,
        #[source]
        source: HshTableError,
    },
    /// A problem with the library as a whole (missing folder, duplicate names).
    #[error("{}: {message}", path.display())]
    Library { path: PathBuf, message: String },
}

fn line_suffix(line: usize) -> String {
    if line > 0 {
        format!(":{line}")
    } else {
        String::new()
    }
}

// ------------------------------------------------------------------ schema

/// A colour parameter: `[r, g, b]` or one number for grey.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Colour(pub Rgb);

impl<'de> Deserialize<'de> for Colour {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Colour, D::Error> {
        struct ColourVisitor;
        impl<'de> Visitor<'de> for ColourVisitor {
            type Value = Colour;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour: [r, g, b] or one number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Colour, E> {
                Ok(Colour(Rgb::splat(v as f32)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Colour, E> {
                Ok(Colour(Rgb::splat(v as f32)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Colour, E> {
                Ok(Colour(Rgb::splat(v as f32)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Colour, A::Error> {
                let mut c = [0f32; 3];
                for (i, slot) in c.iter_mut().enumerate() {
                    let v: f64 = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                    *slot = v as f32;
                }
                if seq.next_element::<f64>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Colour(Rgb::from_array(c)))
            }
        }
        deserializer.deserialize_any(ColourVisitor)
    }
}

/// The `model` key: the list of models of [`crate::brdf`], where its
/// variants and names are generated with [`AnyBrdf`]'s.
pub use super::Model;

impl Model {
    /// True for models whose data come from a file of the data folder.
    pub fn has_source(self) -> bool {
        matches!(self, Model::Rgl | Model::Merl | Model::Sgd | Model::Abc)
    }

    /// False for models whose tabulation is not reciprocal (RGL: the data
    /// are parameterised by the viewer direction, see `measured/rgl.rs`).
    pub fn is_reciprocal(self) -> bool {
        !matches!(self, Model::Rgl)
    }
}

/// `[source]`: the data file of a measured or fitted entry.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Source {
    /// Path relative to the data folder (or absolute).
    pub file: Option<String>,
    /// MERL material name (`sgd-fit`, `abc-fit`).
    pub merl_name: Option<String>,
    /// SHA-256 of the file, 64 hex digits.
    pub sha256: String,
}

/// One descriptor file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Descriptor {
    pub name: String,
    pub model: Model,
    #[serde(default)]
    pub parameters: Option<toml::Table>,
    pub source: Option<Source>,
    pub provenance: String,
    pub licence: String,
    /// HSH band count override (1..=10).
    pub bands: Option<usize>,
    /// Band-selection tolerance (relative L2 error), in (0, 1).
    pub tolerance: Option<f64>,
}

/// Only the `[parameters]` table, typed; everything else is ignored here.
#[derive(Deserialize)]
struct ParametersOnly<T> {
    parameters: Option<T>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LambertianParams {
    albedo: Colour,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LobeParams {
    kd: Colour,
    ks: Colour,
    exponent: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WardParams {
    kd: Colour,
    ks: Colour,
    alpha: Option<f64>,
    alpha_x: Option<f64>,
    alpha_y: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConductorParams {
    f0: Colour,
    alpha: f64,
}

fn one() -> f64 {
    1.0
}
fn glass_ior() -> f64 {
    1.5
}
fn white() -> Colour {
    Colour(Rgb::ONE)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GltfPbrParams {
    base_color: Colour,
    metallic: f64,
    roughness: f64,
    #[serde(default = "glass_ior")]
    ior: f64,
    #[serde(default = "one")]
    specular_factor: f64,
    #[serde(default = "white")]
    specular_color: Colour,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CookTorranceParams {
    kd: Colour,
    f0: Colour,
    alpha: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GgxPlasticParams {
    rho: Colour,
    #[serde(default = "glass_ior")]
    eta: f64,
    alpha: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LafortuneLobeParams {
    c: [f64; 3],
    exponent: f64,
    rho: Colour,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LafortuneParams {
    kd: Colour,
    lobes: Vec<LafortuneLobeParams>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AshikhminShirleyParams {
    rs: Colour,
    rd: Colour,
    nu: f64,
    nv: f64,
}

/// What a descriptor resolves to before any data file is read.
#[derive(Clone, Debug)]
enum Spec {
    Analytic(Box<AnyBrdf>),
    Rgl(PathBuf),
    Merl(PathBuf),
    Sgd(PathBuf, String),
    Abc(PathBuf, String),
}

// ------------------------------------------------------------------ parsing

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A TOML/serde error as one line naming the descriptor and the line.
fn toml_error(path: &Path, text: &str, e: &toml::de::Error, context: &str) -> LibraryError {
    LibraryError::Descriptor {
        path: path.to_path_buf(),
        line: e.span().map_or(0, |s| line_of(text, s.start)),
        message: format!("{context}{}", e.message().trim().replace('\n', " ")),
    }
}

/// Parameter checks after typing: finite and in range.
struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn error(&self, message: String) -> LibraryError {
        LibraryError::Descriptor {
            path: self.path.to_path_buf(),
            line: 0,
            message,
        }
    }

    /// A model constructor's own rejection (its message names the parameter).
    fn model_error(&self, message: String) -> LibraryError {
        self.error(format!("[parameters]: {message}"))
    }

    fn number(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f32, LibraryError> {
        if !v.is_finite() {
            return Err(self.error(format!("[parameters] `{key}` = {v} is not a finite number")));
        }
        if v < lo || v > hi {
            return Err(self.error(format!(
                "[parameters] `{key}` = {v} is outside [{lo}, {hi}]"
            )));
        }
        Ok(v as f32)
    }

    fn colour(&self, key: &str, c: Colour, hi: f32) -> Result<Rgb, LibraryError> {
        for v in c.0.to_array() {
            if !v.is_finite() {
                return Err(self.error(format!("[parameters] `{key}` has a non-finite value {v}")));
            }
            if !(0.0..=hi).contains(&v) {
                return Err(self.error(format!("[parameters] `{key}` has {v} outside [0, {hi}]")));
            }
        }
        Ok(c.0)
    }
}

/// Largest exponent accepted for Phong-like lobes (the models clamp at 1e4 or so).
const MAX_EXPONENT: f64 = 1.0e5;

impl Descriptor {
    /// Parses and validates a descriptor; `path` names it in errors.
    fn parse(path: &Path, text: &str) -> Result<(Descriptor, Spec), LibraryError> {
        let d: Descriptor = toml::from_str(text).map_err(|e| toml_error(path, text, &e, ""))?;
        let check = Checker { path };
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if d.name != stem {
            return Err(check.error(format!(
                "`name` = {:?} must equal the file name {stem:?}",
                d.name
            )));
        }
        if let Some(b) = d.bands {
            if !(1..=10).contains(&b) {
                return Err(check.error(format!("`bands` = {b} is outside 1..=10")));
            }
        }
        if let Some(t) = d.tolerance {
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                return Err(check.error(format!("`tolerance` = {t} must be in (0, 1)")));
            }
        }
        let spec = d.spec(path, text, &check)?;
        Ok((d, spec))
    }

    /// The typed `[parameters]` table, or an error naming the descriptor.
    fn parameters<T: for<'de> Deserialize<'de>>(
        &self,
        path: &Path,
        text: &str,
    ) -> Result<T, LibraryError> {
        let typed: ParametersOnly<T> =
            toml::from_str(text).map_err(|e| toml_error(path, text, &e, "[parameters]: "))?;
        typed.parameters.ok_or_else(|| LibraryError::Descriptor {
            path: path.to_path_buf(),
            line: 0,
            message: format!("model `{}` needs a [parameters] table", self.model.name()),
        })
    }

    fn spec(&self, path: &Path, text: &str, check: &Checker) -> Result<Spec, LibraryError> {
        // Source presence matches the model.
        match (&self.source, self.model.has_source()) {
            (Some(_), false) => {
                return Err(check.error(format!(
                    "model `{}` is analytic and takes no [source]",
                    self.model.name()
                )))
            }
            (None, true) => {
                return Err(check.error(format!(
                    "model `{}` needs a [source] table (file, sha256)",
                    self.model.name()
                )))
            }
            _ => {}
        }
        if self.model.has_source() && self.parameters.as_ref().is_some_and(|p| !p.is_empty()) {
            return Err(check.error(format!(
                "model `{}` takes no [parameters] (its data come from [source])",
                self.model.name()
            )));
        }
        // One arm per model: its `[parameters]` schema (keys, ranges, the
        // constructor's own checks), or its data file (crate::brdf, "One
        // list of models").
        let brdf: AnyBrdf = match self.model {
            Model::Lambertian => {
                let p: LambertianParams = self.parameters(path, text)?;
                Lambertian::new(check.colour("albedo", p.albedo, 1.0)?).into()
            }
            Model::ModifiedPhong | Model::BlinnPhong => {
                let p: LobeParams = self.parameters(path, text)?;
                let kd = check.colour("kd", p.kd, 1.0)?;
                let ks = check.colour("ks", p.ks, 1.0)?;
                let e = check.number("exponent", p.exponent, 0.0, MAX_EXPONENT)?;
                if self.model == Model::ModifiedPhong {
                    ModifiedPhong::new(kd, ks, e).into()
                } else {
                    BlinnPhong::new(kd, ks, e).into()
                }
            }
            Model::Ward => {
                let p: WardParams = self.parameters(path, text)?;
                let kd = check.colour("kd", p.kd, 1.0)?;
                let ks = check.colour("ks", p.ks, 1.0)?;
                let (ax, ay) = match (p.alpha, p.alpha_x, p.alpha_y) {
                    (Some(a), None, None) => (a, a),
                    (None, Some(x), Some(y)) => (x, y),
                    _ => return Err(check.error(
                        "[parameters]: ward needs either `alpha` or both `alpha_x` and `alpha_y`"
                            .into(),
                    )),
                };
                let ax = check.number("alpha_x", ax, 1e-3, 1.0)?;
                let ay = check.number("alpha_y", ay, 1e-3, 1.0)?;
                Ward::new(kd, ks, ax, ay).into()
            }
            Model::Conductor => {
                let p: ConductorParams = self.parameters(path, text)?;
                GgxConductor::new(
                    check.colour("f0", p.f0, 1.0)?,
                    check.number("alpha", p.alpha, 1e-4, 1.0)?,
                )
                .into()
            }
            Model::GltfPbr => {
                let p: GltfPbrParams = self.parameters(path, text)?;
                GltfPbr::new(
                    check.colour("base_color", p.base_color, 1.0)?,
                    check.number("metallic", p.metallic, 0.0, 1.0)?,
                    check.number("roughness", p.roughness, 0.0, 1.0)?,
                    check.number("ior", p.ior, 1.0, 4.0)?,
                    check.number("specular_factor", p.specular_factor, 0.0, 1.0)?,
                    check.colour("specular_color", p.specular_color, 10.0)?,
                )
                .into()
            }
            Model::CookTorrance => {
                let p: CookTorranceParams = self.parameters(path, text)?;
                let b = CookTorrance::new(
                    check.colour("kd", p.kd, 1.0)?,
                    check.colour("f0", p.f0, 1.0)?,
                    check.number("alpha", p.alpha, 0.0, 1.0)?,
                );
                AnyBrdf::CookTorrance(b.map_err(|e| check.model_error(e))?)
            }
            Model::GgxPlastic => {
                let p: GgxPlasticParams = self.parameters(path, text)?;
                let b = GgxPlastic::new(
                    check.colour("rho", p.rho, 1.0)?,
                    check.number("eta", p.eta, 1.0, 4.0)?,
                    check.number("alpha", p.alpha, 0.0, 1.0)?,
                );
                AnyBrdf::GgxPlastic(b.map_err(|e| check.model_error(e))?)
            }
            Model::Lafortune => {
                let p: LafortuneParams = self.parameters(path, text)?;
                let mut lobes = Vec::with_capacity(p.lobes.len());
                for (k, lobe) in p.lobes.iter().enumerate() {
                    let c = lobe.c.map(|v| v as f32);
                    let key = format!("lobes[{k}]");
                    for v in lobe.c {
                        check.number(&format!("{key}.c"), v, -1.0, 1.0)?;
                    }
                    let exponent = check.number(
                        &format!("{key}.exponent"),
                        lobe.exponent,
                        0.0,
                        MAX_EXPONENT,
                    )?;
                    let rho = check.colour(&format!("{key}.rho"), lobe.rho, f32::MAX)?;
                    lobes.push(
                        LafortuneLobe::new(Vec3::from_array(c), exponent, rho)
                            .map_err(|e| check.model_error(format!("{key}: {e}")))?,
                    );
                }
                let kd = check.colour("kd", p.kd, 1.0)?;
                AnyBrdf::Lafortune(Lafortune::new(kd, &lobes).map_err(|e| check.model_error(e))?)
            }
            Model::AshikhminShirley => {
                let p: AshikhminShirleyParams = self.parameters(path, text)?;
                let b = AshikhminShirley::new(
                    check.colour("rs", p.rs, 1.0)?,
                    check.colour("rd", p.rd, 1.0)?,
                    check.number("nu", p.nu, 0.0, MAX_EXPONENT)?,
                    check.number("nv", p.nv, 0.0, MAX_EXPONENT)?,
                );
                AnyBrdf::AshikhminShirley(b.map_err(|e| check.model_error(e))?)
            }
            Model::Rgl | Model::Merl | Model::Sgd | Model::Abc => {
                return self.measured_spec(check);
            }
        };
        Ok(Spec::Analytic(Box::new(brdf)))
    }

    fn measured_spec(&self, check: &Checker) -> Result<Spec, LibraryError> {
        let Some(source) = &self.source else {
            return Err(check.error("missing [source]".into()));
        };
        let hex_ok =
            source.sha256.len() == 64 && source.sha256.bytes().all(|b| b.is_ascii_hexdigit());
        if !hex_ok {
            return Err(check.error(format!(
                "[source] `sha256` = {:?} is not 64 hex digits",
                source.sha256
            )));
        }
        let is_fit = matches!(self.model, Model::Sgd | Model::Abc);
        let default_file = match self.model {
            Model::Sgd => Some("brdf/fits/merl_sgd_bagher2012.csv"),
            Model::Abc => Some("brdf/fits/merl_abc_low2012.csv"),
            _ => None,
        };
        let file = match (&source.file, default_file) {
            (Some(f), _) => PathBuf::from(f),
            (None, Some(f)) => PathBuf::from(f),
            (None, None) => {
                return Err(check.error(format!(
                    "[source]: model `{}` needs `file`",
                    self.model.name()
                )))
            }
        };
        let merl_name = match (&source.merl_name, is_fit) {
            (Some(n), true) => n.clone(),
            (None, true) => {
                return Err(check.error(format!(
                    "[source]: model `{}` needs `merl_name`",
                    self.model.name()
                )))
            }
            (Some(_), false) => {
                return Err(check.error(format!(
                    "[source]: `merl_name` is only for sgd-fit and abc-fit, not `{}`",
                    self.model.name()
                )))
            }
            (None, false) => String::new(),
        };
        Ok(match self.model {
            Model::Rgl => Spec::Rgl(file),
            Model::Merl => Spec::Merl(file),
            Model::Sgd => Spec::Sgd(file, merl_name),
            _ => Spec::Abc(file, merl_name),
        })
    }
}

// ------------------------------------------------------------------ entries

/// One library entry: its descriptor and how to build its BRDF.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The descriptor file.
    pub path: PathBuf,
    pub descriptor: Descriptor,
    spec: Spec,
    /// The descriptor's bytes (part of the table source hash).
    bytes: Vec<u8>,
    data_dir: PathBuf,
}

/// SHA-256 of bytes.
pub fn sha256(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A measured file loaded once per process (path and checksum), leaked to `'static`.
#[derive(Clone, Copy)]
enum Loaded {
    Rgl(&'static RglBrdf),
    Merl(&'static MerlBrdf),
    Csv,
}

fn loaded_files() -> &'static Mutex<HashMap<(PathBuf, String), Loaded>> {
    static FILES: OnceLock<Mutex<HashMap<(PathBuf, String), Loaded>>> = OnceLock::new();
    FILES.get_or_init(|| Mutex::new(HashMap::new()))
}

impl Entry {
    /// The entry name.
    pub fn name(&self) -> &str {
        &self.descriptor.name
    }

    /// The model.
    pub fn model(&self) -> Model {
        self.descriptor.model
    }

    /// The data file in the data folder (measured and fitted entries).
    pub fn data_path(&self) -> Option<PathBuf> {
        let file = match &self.spec {
            Spec::Analytic(_) => return None,
            Spec::Rgl(f) | Spec::Merl(f) | Spec::Sgd(f, _) | Spec::Abc(f, _) => f,
        };
        Some(if file.is_absolute() {
            file.clone()
        } else {
            self.data_dir.join(file)
        })
    }

    /// The declared SHA-256 of the data file, if any.
    pub fn data_sha256(&self) -> Option<&str> {
        self.descriptor.source.as_ref().map(|s| s.sha256.as_str())
    }

    /// True when `table`'s report (at this entry's tolerance) or the
    /// descriptor's `bands` gives a band count: the radiance cache may use it.
    pub fn is_cacheable(&self, table: &HshBrdfTable) -> bool {
        self.descriptor.bands.is_some()
            || table
                .band_report(self.tolerance(hsh_table::DEFAULT_TOLERANCE))
                .chosen
                .is_some()
    }

    /// The band-selection tolerance (descriptor, else the default).
    pub fn tolerance(&self, default: f64) -> f64 {
        self.descriptor.tolerance.unwrap_or(default)
    }

    /// SHA-256 of (descriptor bytes ‖ data checksum ‖ recipe version ‖
    /// `table_version`): what a baked table must have been made from.
    pub fn source_hash(&self, table_version: u32) -> [u8; 32] {
        let mut h = Sha256::new();
        h.update(&self.bytes);
        h.update(self.data_sha256().unwrap_or("").as_bytes());
        h.update(SOURCE_HASH_VERSION.to_le_bytes());
        h.update(table_version.to_le_bytes());
        h.finalize().into()
    }

    fn data_error(&self, data: &Path, problem: String) -> LibraryError {
        LibraryError::Data {
            descriptor: self.path.clone(),
            data: data.to_path_buf(),
            problem,
        }
    }

    /// Reads the data file once per process and checks its checksum.
    fn load_data(&self) -> Result<Loaded, LibraryError> {
        let (Some(data), Some(expected)) = (self.data_path(), self.data_sha256()) else {
            return Ok(Loaded::Csv);
        };
        let key = (data.clone(), expected.to_ascii_lowercase());
        if let Some(l) = loaded_files()
            .lock()
            .ok()
            .and_then(|m| m.get(&key).copied())
        {
            return Ok(l);
        }
        let bytes = match crate::limits::read_bounded(&data, crate::limits::MAX_MEASURED_FILE_BYTES) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(self.data_error(
                    &data,
                    "absent: put the file there, or point --data / RADCACHE_DATA at the folder holding it"
                        .into(),
                ))
            }
            Err(e) => return Err(self.data_error(&data, format!("cannot read: {e}"))),
        };
        let found = hex(&sha256(&bytes));
        if found != key.1 {
            return Err(self.data_error(
                &data,
                format!(
                    "checksum mismatch: sha256 {found}, descriptor expects {}",
                    key.1
                ),
            ));
        }
        let measured = |source| LibraryError::Measured {
            descriptor: self.path.clone(),
            source,
        };
        let loaded = match &self.spec {
            Spec::Rgl(_) => {
                Loaded::Rgl(RglBrdf::from_bytes(&data, &bytes).map_err(measured)?.leak())
            }
            Spec::Merl(_) => Loaded::Merl(
                MerlBrdf::from_bytes(&data, &bytes)
                    .map_err(measured)?
                    .leak(),
            ),
            _ => Loaded::Csv,
        };
        if let Ok(mut m) = loaded_files().lock() {
            m.insert(key, loaded);
        }
        Ok(loaded)
    }

    /// The BRDF: analytic ones directly; measured ones after checking the data
    /// file (absent or another checksum is an error naming descriptor and
    /// file); each measured file is read once per process.
    pub fn brdf(&self) -> Result<AnyBrdf, LibraryError> {
        let measured = |source| LibraryError::Measured {
            descriptor: self.path.clone(),
            source,
        };
        match &self.spec {
            Spec::Analytic(b) => Ok(**b),
            Spec::Rgl(_) | Spec::Merl(_) => match self.load_data()? {
                Loaded::Rgl(b) => Ok(AnyBrdf::Rgl(b)),
                Loaded::Merl(b) => Ok(AnyBrdf::Merl(b)),
                Loaded::Csv => unreachable_spec(&self.path),
            },
            Spec::Sgd(_, name) => {
                self.load_data()?;
                let data = self.data_path().unwrap_or_default();
                let fit = fits::load_sgd_table(&data)
                    .and_then(|t| t.get(name))
                    .map_err(measured)?;
                Ok(AnyBrdf::Sgd(fit))
            }
            Spec::Abc(_, name) => {
                self.load_data()?;
                let data = self.data_path().unwrap_or_default();
                let fit = fits::load_abc_table(&data)
                    .and_then(|t| t.get(name))
                    .map_err(measured)?;
                Ok(AnyBrdf::Abc(fit))
            }
        }
    }
}

// ------------------------------------------------------------------ library

/// The entries of one library folder, sorted by name.
#[derive(Clone, Debug)]
pub struct Library {
    dir: PathBuf,
    data_dir: PathBuf,
    entries: Vec<Entry>,
}

impl Library {
    /// Reads and validates every `*.toml` of `dir`; data files are only read
    /// when an entry's BRDF is asked for. Any bad descriptor is an error.
    pub fn open(dir: &Path, data_dir: &Path) -> Result<Library, LibraryError> {
        let io = |source| LibraryError::Io {
            path: dir.to_path_buf(),
            source,
        };
        if !dir.is_dir() {
            return Err(LibraryError::Library {
                path: dir.to_path_buf(),
                message: "the BRDF library folder does not exist (set --brdfs or RADCACHE_BRDFS)"
                    .into(),
            });
        }
        let mut paths = Vec::new();
        for item in std::fs::read_dir(dir).map_err(io)? {
            let path = item.map_err(io)?.path();
            if path.extension().is_some_and(|e| e == "toml") && path.is_file() {
                paths.push(path);
            }
        }
        paths.sort();
        let mut entries: Vec<Entry> = Vec::with_capacity(paths.len());
        let mut seen: BTreeMap<String, PathBuf> = BTreeMap::new();
        for path in paths {
            let entry = Library::read_entry(&path, data_dir)?;
            if let Some(first) = seen.insert(entry.name().to_string(), path.clone()) {
                return Err(LibraryError::Library {
                    path,
                    message: format!(
                        "entry `{}` is also defined by {}",
                        entry.name(),
                        first.display()
                    ),
                });
            }
            entries.push(entry);
        }
        entries.sort_by(|a, b| a.name().cmp(b.name()));
        Ok(Library {
            dir: dir.to_path_buf(),
            data_dir: data_dir.to_path_buf(),
            entries,
        })
    }

    /// Reads one descriptor file.
    pub fn read_entry(path: &Path, data_dir: &Path) -> Result<Entry, LibraryError> {
        let bytes = crate::limits::read_bounded(path, crate::limits::MAX_TEXT_FILE_BYTES).map_err(
            |source| LibraryError::Io {
                path: path.to_path_buf(),
                source,
            },
        )?;
        let text = std::str::from_utf8(&bytes).map_err(|e| LibraryError::Descriptor {
            path: path.to_path_buf(),
            line: 0,
            message: format!("not UTF-8 text: {e}"),
        })?;
        let (descriptor, spec) = Descriptor::parse(path, text)?;
        Ok(Entry {
            path: path.to_path_buf(),
            descriptor,
            spec,
            bytes,
            data_dir: data_dir.to_path_buf(),
        })
    }

    /// The library folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The data folder.
    pub fn data_dir(&self) -> &Path {
        &self.data_dir
    }

    /// All entries, sorted by name.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The entry `name`, or an error listing the known names.
    pub fn entry(&self, name: &str) -> Result<&Entry, LibraryError> {
        self.entries
            .iter()
            .find(|e| e.name() == name)
            .ok_or_else(|| LibraryError::UnknownEntry {
                dir: self.dir.clone(),
                name: name.to_string(),
                known: self
                    .entries
                    .iter()
                    .map(|e| e.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Where the baked table of `name` lives.
    pub fn table_path(&self, name: &str) -> PathBuf {
        self.dir.join(BAKED_DIR).join(format!("{name}.hsh"))
    }

    /// Where the band report of `name` lives.
    pub fn report_path(&self, name: &str) -> PathBuf {
        self.dir.join(BAKED_DIR).join(format!("{name}.bands.json"))
    }
}

// ------------------------------------------------------------------ tables

/// How [`Library::table`] obtained a table.
#[derive(Clone, Debug, PartialEq)]
pub enum TableStatus {
    /// Read from `brdfs/baked/`, source hash matching.
    Fresh,
    /// Baked now and written; `reason` says why the file was not used.
    Rebuilt { reason: String },
    /// Baked now but the file could not be written (kept in memory only).
    Unsaved { reason: String, write_error: String },
}

/// The result of baking one entry.
#[derive(Clone, Debug)]
pub struct Baked {
    pub table: HshBrdfTable,
    /// Truncation errors per band count and the choice at the entry's tolerance.
    pub report: BandReport,
    /// The band count of the table.
    pub bands: usize,
    /// True when the entry is cacheable (a band count ≤ 10 meets the tolerance, or `bands` is set).
    pub cacheable: bool,
    pub seconds: f64,
}

impl Library {
    /// The entry's band count and report: `bands` (explicit), else the
    /// descriptor's `bands`, else the report's choice; `None` = not cacheable.
    fn chosen_bands(entry: &Entry, explicit: Option<usize>, report: &BandReport) -> Option<usize> {
        explicit.or(entry.descriptor.bands).or(report.chosen)
    }

    /// Bakes `entry` in memory: `bands` (1..=10) when given, else the
    /// descriptor's `bands`, else the smallest band count meeting the
    /// tolerance; a not-cacheable entry is baked at 10 bands (for plots).
    pub fn bake(&self, entry: &Entry, bands: Option<usize>) -> Result<Baked, LibraryError> {
        let start = Instant::now();
        let brdf = entry.brdf()?;
        let tolerance = entry.tolerance(hsh_table::DEFAULT_TOLERANCE);
        let fixed = bands.or(entry.descriptor.bands);
        let n = match fixed {
            Some(n) => n,
            None => hsh_table::band_report(&brdf, tolerance)
                .chosen
                .unwrap_or(10),
        }
        .clamp(1, 10);
        let table = HshBrdfTable::bake(&brdf, n);
        let report = table.band_report(tolerance);
        let cacheable = Library::chosen_bands(entry, bands, &report).is_some();
        Ok(Baked {
            table,
            report,
            bands: n,
            cacheable,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Bakes `entry` and writes `brdfs/baked/NAME.hsh` atomically.
    pub fn bake_and_write(
        &self,
        entry: &Entry,
        bands: Option<usize>,
    ) -> Result<Baked, LibraryError> {
        let baked = self.bake(entry, bands)?;
        self.write_table(entry, &baked.table)?;
        Ok(baked)
    }

    fn write_table(&self, entry: &Entry, table: &HshBrdfTable) -> Result<(), LibraryError> {
        let path = self.table_path(entry.name());
        let table_error = |source| LibraryError::Table {
            descriptor: entry.path.clone(),
            source,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| {
                table_error(HshTableError::Io {
                    path: dir.to_path_buf(),
                    source: e,
                })
            })?;
        }
        table
            .write(&path, &entry.source_hash(hsh_table::FORMAT_VERSION))
            .map_err(table_error)
    }

    /// The baked table of `entry` if `brdfs/baked/NAME.hsh` exists and was
    /// made from the current descriptor and data; `Err` with the reason
    /// (absent, stale, corrupt, other version) otherwise.
    pub fn read_table(&self, entry: &Entry) -> Result<HshBrdfTable, LibraryError> {
        HshBrdfTable::read(
            &self.table_path(entry.name()),
            &entry.source_hash(hsh_table::FORMAT_VERSION),
        )
        .map_err(|source| LibraryError::Table {
            descriptor: entry.path.clone(),
            source,
        })
    }

    /// The table of `entry`: the baked file when fresh, else baked now (and
    /// written when the library folder is writable). Stale or corrupt files
    /// are never used.
    pub fn table(&self, entry: &Entry) -> Result<(Arc<HshBrdfTable>, TableStatus), LibraryError> {
        let reason = match self.read_table(entry) {
            Ok(table) => return Ok((Arc::new(table), TableStatus::Fresh)),
            Err(LibraryError::Table {
                source: HshTableError::Io { source, .. },
                ..
            }) if source.kind() == std::io::ErrorKind::NotFound => "not baked yet".to_string(),
            Err(e) => e.to_string(),
        };
        let baked = self.bake(entry, None)?;
        let status = match self.write_table(entry, &baked.table) {
            Ok(()) => TableStatus::Rebuilt { reason },
            Err(e) => TableStatus::Unsaved {
                reason,
                write_error: e.to_string(),
            },
        };
        Ok((Arc::new(baked.table), status))
    }

    /// Band report and band count of `entry`: from its fresh baked table
    /// when there is one (`true`), else projected now (`false`; nothing written).
    pub fn band_report(
        &self,
        entry: &Entry,
    ) -> Result<(BandReport, Option<usize>, bool), LibraryError> {
        let tolerance = entry.tolerance(hsh_table::DEFAULT_TOLERANCE);
        let (report, baked) = match self.read_table(entry) {
            Ok(table) => (table.band_report(tolerance), true),
            Err(_) => (hsh_table::band_report(&entry.brdf()?, tolerance), false),
        };
        let bands = Library::chosen_bands(entry, None, &report);
        Ok((report, bands, baked))
    }
}

// ------------------------------------------------------------------ albedo

/// Directional albedo ρ(θo) = ∫ f cos θi dωi estimated with `n × n`
/// stratified samples of the BRDF's own importance sampling (jittered,
/// deterministic). Returns the mean and its standard error (1σ) per channel.
pub fn directional_albedo(brdf: &AnyBrdf, theta_o: f32, n: u32) -> (Rgb, Rgb) {
    let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
    let unit = |h: u32| (h >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
    let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
    for j in 0..n {
        for i in 0..n {
            let k = j * n + i;
            let u = Vec2::new(
                (i as f32 + unit(hash2(k, 1))) / n as f32,
                (j as f32 + unit(hash2(k, 2))) / n as f32,
            )
            .min(Vec2::splat(1.0 - f32::EPSILON));
            let u_lobe = unit(hash2(k, 3));
            let w = brdf
                .sample(wo, u_lobe, u)
                .map_or(glam::DVec3::ZERO, |s| (s.f * s.wi.z / s.pdf).as_dvec3());
            let w = if w.is_finite() { w } else { glam::DVec3::ZERO };
            sum += w;
            sum2 += w * w;
        }
    }
    let count = f64::from(n) * f64::from(n);
    let mean = sum / count;
    let var = (sum2 / count - mean * mean).max(glam::DVec3::ZERO);
    // Stratification makes the plain standard error an upper bound.
    (
        mean.as_vec3(),
        (var / (count - 1.0).max(1.0)).sqrt().as_vec3(),
    )
}

// ------------------------------------------------------------------ variants

fn unreachable_spec(path: &Path) -> Result<AnyBrdf, LibraryError> {
    Err(LibraryError::Library {
        path: path.to_path_buf(),
        message: "internal: measured entry without data".into(),
    })
}
