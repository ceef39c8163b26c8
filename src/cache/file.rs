//! Cache files (`.rcache`): a filled irradiance or radiance cache on disk,
//! so that a later render, another process or another machine starts from
//! it (`--cache-in`, `--cache-out`, `radcache cache fill / info`).
//!
//! # Format (version 1, little-endian)
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 8 | magic `RADCACHE` |
//! | 8 | 4 | format version |
//! | 12 | 1 + 3 | kind (1 irradiance, 2 radiance), reserved zeros |
//! | 16 | 4 | length M of the metadata |
//! | 20 | 8 | record count R |
//! | 28 | 4 | bytes per record B (the record layout's size) |
//! | 32 | 8 | coefficient floats F (radiance arena; 0 for irradiance) |
//! | 40 | M | metadata, JSON ([`CacheMeta`]: scene and settings fingerprints, materials, views) |
//! | 40 + M | R·B | records, fixed layout ([`RADIANCE_RECORD_BYTES`], [`IRRADIANCE_RECORD_BYTES`]) |
//! | … | 4F | coefficient arena (f32) |
//! | end − 32 | 32 | SHA-256 of everything before it |
//!
//! Records are fixed-size binary rows decoded in one pass over one read of
//! the file; the sphere index is rebuilt on load (it is a function of the
//! records and the final quality). Writing is atomic (a temporary file
//! renamed over the target).
//!
//! # Refusals
//! A file is checked, in this order, for: the magic (not a cache file), the
//! version, its length against the header (truncated or trailing bytes),
//! the checksum (corrupt), the record layout (another build's records), the
//! metadata, and every record (finite values, radius > 0, band count and
//! depth in range, coefficients inside the arena, orthonormal frames). The
//! scene and settings are compared by the caller ([`CacheMeta::check`]).
//! Each refusal is one line naming the file; nothing is half-loaded.

use std::path::Path;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::hemisphere::HORIZON_SECTORS;
use super::irradiance::{IrradianceCache, IrradianceRecord};
use super::radiance::{RadianceCache, RadianceRecord, ShadingMode};
use crate::math::Frame;
use crate::settings::{RenderSettings, RotationMode, VertexSamples};

/// First bytes of every cache file.
pub const MAGIC: [u8; 8] = *b"RADCACHE";
/// The format version this build reads and writes.
pub const VERSION: u32 = 1;
/// Bytes of the fixed header.
const HEADER_BYTES: usize = 40;
/// Bytes of the trailing checksum.
const CHECKSUM_BYTES: usize = 32;
/// Largest cache file read: the whole file is read at once, and a 1024²
/// radiance cache of 6-band records is tens of MB.
pub const MAX_CACHE_FILE_BYTES: u64 = 4 << 30;
/// Largest metadata block (a few KB in practice).
const MAX_META_BYTES: usize = 16 << 20;

/// p, t, b, n, radius, geometric radius, footprint (15 f32), offset (u32),
/// bands, depth (u8), pass (u16), pixel (2 u16), horizon (8 f32), noise.
pub const RADIANCE_RECORD_BYTES: usize = 15 * 4 + 4 + 4 + 4 + HORIZON_SECTORS * 4 + 4;
/// p, n, E, ∇_t E (3 vectors), ∇_r E (3 vectors), radius, geometric radius,
/// footprint (30 f32), pixel (2 u16), pass (u16), reserved (u16).
pub const IRRADIANCE_RECORD_BYTES: usize = 30 * 4 + 4 + 4;

/// Which cache a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CacheKind {
    Irradiance,
    Radiance,
}

impl CacheKind {
    fn code(self) -> u8 {
        match self {
            CacheKind::Irradiance => 1,
            CacheKind::Radiance => 2,
        }
    }

    fn record_bytes(self) -> usize {
        match self {
            CacheKind::Irradiance => IRRADIANCE_RECORD_BYTES,
            CacheKind::Radiance => RADIANCE_RECORD_BYTES,
        }
    }

    /// The integrator that makes and reads this kind.
    pub fn integrator(self) -> &'static str {
        match self {
            CacheKind::Irradiance => "irradiance-cache",
            CacheKind::Radiance => "radiance-cache",
        }
    }
}

/// How the radiance cache shaded one material when the file was made: the
/// records' band counts follow from it, so a reader must shade the same way.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialChoice {
    pub name: String,
    pub mode: ShadingMode,
    pub bands: usize,
    /// Estimates per camera-path vertex (the vertex-sample pilot's k).
    pub vertex_samples: u32,
    /// SHA-256 (hex) of its HSH table(s), empty when path traced.
    pub table_hash: String,
}

/// A camera view the cache was filled for (its overture ran over it).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct View {
    /// [`crate::scene::fingerprint::camera_hash`].
    pub camera: String,
    pub width: usize,
    pub height: usize,
}

/// The metadata block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CacheMeta {
    pub kind: CacheKind,
    /// `radcache VERSION` that wrote it.
    pub made_by: String,
    /// The scene file it was made from (informational).
    pub scene: String,
    /// [`crate::scene::fingerprint::scene_hash`].
    pub scene_hash: String,
    /// The settings that decide the records, as (flag, value): a reader's
    /// must be equal ([`settings_key`]).
    pub settings: Vec<(String, String)>,
    /// Settings that do not change the records (seed, spp, threads): informational.
    pub made_with: Vec<(String, String)>,
    /// Quality the index is built for (κ × the quality adjustment).
    pub min_quality: f32,
    /// Radiance cache: one per scene material.
    pub materials: Vec<MaterialChoice>,
    /// Views whose overture the records complete, in the order they were added.
    pub views: Vec<View>,
    /// A fill in progress: the view and how many of its overture passes are
    /// merged (all of them: only the vertex-sample pilot is left); `None`
    /// when every view's fill is complete.
    pub progress: Option<Progress>,
    /// Set in a part file: the records one process made in one share of a
    /// distributed pass, to be merged by `radcache cache merge`.
    pub part: Option<Part>,
    /// Rays and shadow rays spent filling so far (band pilot and overture):
    /// the vertex-sample pilot weighs its choice against them.
    pub fill_rays: u64,
}

/// An unfinished fill (module doc of `integrators::cache_file`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Progress {
    pub view: View,
    pub passes_done: usize,
    /// Overture passes in all (the settings' spacings).
    pub passes: usize,
}

/// What a part file is a part of.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// The overture pass (index into the spacings).
    pub pass: usize,
    /// Share i of n of the pass's tiles (1-based).
    pub share: (usize, usize),
    /// Checksum (hex) of the file the pass started from.
    pub base: String,
}

/// The records of either cache.
#[derive(Debug)]
pub enum Payload {
    Irradiance(IrradianceCache),
    Radiance(RadianceCache),
}

/// A cache file in memory.
#[derive(Debug)]
pub struct CacheFile {
    pub meta: CacheMeta,
    pub payload: Payload,
    /// The SHA-256 trailer (hex) of the bytes it was read from (empty for a
    /// file not read from disk).
    pub checksum: String,
}

/// The settings that decide a cache's records, as (flag, value) pairs in a
/// fixed order; values are `Debug` strings (exact for floats).
pub fn settings_key(settings: &RenderSettings, kind: CacheKind) -> Vec<(String, String)> {
    let c = &settings.cache;
    let r = &settings.radiance;
    let mut key: Vec<(&str, String)> = vec![
        ("--max-depth", format!("{}", settings.max_depth)),
        ("rr depth", format!("{}", settings.rr_depth)),
        ("--quality", format!("{:?}", c.quality)),
        ("quality adjustment", format!("{:?}", c.quality_adjustment)),
        ("--min-radius-pixels", format!("{:?}", c.min_radius_pixels)),
        ("--max-radius-pixels", format!("{:?}", c.max_radius_pixels)),
        ("--cache-metric", value_name(&c.metric)),
        ("overture spacings", format!("{:?}", c.overture_spacings)),
        ("harmonic radius", format!("{}", c.harmonic_radius)),
        ("gradient limiting", format!("{}", c.gradient_limiting)),
        ("neighbour clamping", format!("{}", c.neighbour_clamping)),
        ("gradients", format!("{}", c.use_gradients)),
    ];
    match kind {
        CacheKind::Irradiance => key.extend([
            ("--gather", format!("{}x{}", c.gather_theta, c.gather_phi)),
            ("--max-angle", format!("{:?}", c.max_angle_degrees)),
        ]),
        CacheKind::Radiance => key.extend([
            ("--gather", format!("{}x{}", r.gather_theta, r.gather_phi)),
            ("--max-angle", format!("{:?}", r.max_angle_degrees)),
            ("--tolerance", format!("{:?}", r.tolerance)),
            ("--bands", r.bands.map_or("auto".into(), |b| b.to_string())),
            ("--pilot", if r.pilot { "on" } else { "off" }.into()),
            ("probes", format!("{}", r.probes)),
            ("--rotation", value_name(&r.rotation)),
            (
                "--vertex-samples",
                match r.vertex_samples {
                    VertexSamples::Auto => "auto".into(),
                    VertexSamples::Fixed(k) => k.to_string(),
                },
            ),
        ]),
    }
    key.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// A clap value's command-line spelling.
fn value_name(v: &impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
}

/// The settings a cache file notes but does not require.
pub fn made_with(settings: &RenderSettings) -> Vec<(String, String)> {
    [
        ("--seed", settings.seed.to_string()),
        ("--spp", settings.spp.to_string()),
        ("--emitter-samples", settings.emitter_samples.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

impl CacheMeta {
    /// Whether this file can serve a render of a scene with fingerprint
    /// `scene_hash` at `settings` with integrator kind `kind`; the error says
    /// what differs.
    pub fn check(
        &self,
        kind: CacheKind,
        scene_hash: &str,
        settings: &RenderSettings,
    ) -> Result<(), String> {
        if self.kind != kind {
            return Err(format!(
                "holds a {} cache; this render uses --integrator {}",
                self.kind.integrator(),
                kind.integrator()
            ));
        }
        if self.scene_hash != scene_hash {
            return Err(format!(
                "made for another scene (scene hash {}…, this scene's {}…: geometry, materials, textures or lights differ)",
                &self.scene_hash[..self.scene_hash.len().min(12)],
                &scene_hash[..scene_hash.len().min(12)]
            ));
        }
        let ours = settings_key(settings, kind);
        for (flag, value) in &ours {
            match self.settings.iter().find(|(f, _)| f == flag) {
                Some((_, v)) if v == value => {}
                Some((_, v)) => {
                    return Err(format!(
                        "made with other settings: {flag} {v} in the file, {value} in this render"
                    ))
                }
                None => return Err(format!("made with other settings: {flag} is not recorded")),
            }
        }
        if self.settings.len() != ours.len() {
            return Err(
                "made with other settings: the file records settings this radcache does not know"
                    .into(),
            );
        }
        Ok(())
    }
}

/// Why a cache file was refused.
#[derive(Debug, thiserror::Error)]
pub enum CacheFileError {
    #[error("{path}: cannot read the cache file: {source}")]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Invalid {
        path: std::path::PathBuf,
        message: String,
    },
    #[error(transparent)]
    Write(#[from] crate::image_io::ImageError),
}

/// Encode `file` into bytes (header, metadata, records, arena, checksum).
pub fn encode(file: &CacheFile) -> Vec<u8> {
    let meta = serde_json::to_vec(&file.meta).unwrap_or_default();
    let (kind, count, floats) = match &file.payload {
        Payload::Irradiance(c) => (CacheKind::Irradiance, c.records.len(), 0),
        Payload::Radiance(c) => (CacheKind::Radiance, c.records.len(), c.data.len()),
    };
    let mut out = Vec::with_capacity(
        HEADER_BYTES + meta.len() + count * kind.record_bytes() + floats * 4 + CHECKSUM_BYTES,
    );
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&[kind.code(), 0, 0, 0]);
    out.extend_from_slice(&(meta.len() as u32).to_le_bytes());
    out.extend_from_slice(&(count as u64).to_le_bytes());
    out.extend_from_slice(&(kind.record_bytes() as u32).to_le_bytes());
    out.extend_from_slice(&(floats as u64).to_le_bytes());
    out.extend_from_slice(&meta);
    let mut w = Writer(&mut out);
    match &file.payload {
        Payload::Irradiance(c) => c.records.iter().for_each(|r| w.irradiance(r)),
        Payload::Radiance(c) => {
            c.records.iter().for_each(|r| w.radiance(r));
            c.data.iter().for_each(|&v| w.f32(v));
        }
    }
    let checksum = crate::brdf::library::sha256(&out);
    out.extend_from_slice(&checksum);
    out
}

/// Write `file` to `path` atomically.
pub fn write(path: &Path, file: &CacheFile) -> Result<(), CacheFileError> {
    let bytes = encode(file);
    crate::image_io::atomic_write(path, |w| std::io::Write::write_all(w, &bytes))?;
    Ok(())
}

/// Read and check a cache file (module doc, "Refusals"); the index is rebuilt.
pub fn read(path: &Path) -> Result<CacheFile, CacheFileError> {
    let bytes = crate::limits::read_bounded(path, MAX_CACHE_FILE_BYTES).map_err(|source| {
        CacheFileError::Read {
            path: path.to_path_buf(),
            source,
        }
    })?;
    decode(&bytes).map_err(|message| CacheFileError::Invalid {
        path: path.to_path_buf(),
        message,
    })
}

/// [`read`] on bytes in memory.
pub fn decode(bytes: &[u8]) -> Result<CacheFile, String> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err("not a radcache cache file (no RADCACHE magic)".into());
    }
    if bytes.len() < HEADER_BYTES + CHECKSUM_BYTES {
        return Err(format!(
            "truncated: {} bytes, shorter than a cache file's header",
            bytes.len()
        ));
    }
    let mut header = Reader::new(&bytes[MAGIC.len()..HEADER_BYTES]);
    let version = header.u32();
    if version != VERSION {
        return Err(format!(
            "cache format version {version}; this radcache reads version {VERSION} (re-fill the cache)"
        ));
    }
    let kind = match header.u8() {
        1 => CacheKind::Irradiance,
        2 => CacheKind::Radiance,
        k => return Err(format!("unknown cache kind {k}")),
    };
    header.skip(3);
    let meta_len = header.u32() as u64;
    let count = header.u64();
    let record_bytes = header.u32() as u64;
    let floats = header.u64();
    let expected = [
        meta_len,
        count.saturating_mul(record_bytes),
        floats.saturating_mul(4),
    ]
    .iter()
    .try_fold((HEADER_BYTES + CHECKSUM_BYTES) as u64, |a, &b| {
        a.checked_add(b)
    });
    let actual = bytes.len() as u64;
    match expected {
        Some(e) if e == actual => {}
        Some(e) if e > actual => {
            return Err(format!("truncated: {actual} bytes, its header says {e}"))
        }
        Some(e) => {
            return Err(format!(
                "{} bytes after the end its header gives ({e})",
                actual - e
            ))
        }
        None => return Err("truncated: its header gives an impossible length".into()),
    }
    let (body, checksum) = bytes.split_at(bytes.len() - CHECKSUM_BYTES);
    if crate::brdf::library::sha256(body)[..] != checksum[..] {
        return Err("corrupt: checksum mismatch".into());
    }
    if record_bytes != kind.record_bytes() as u64 {
        return Err(format!(
            "record layout of {record_bytes} bytes; this radcache's {} records are {} bytes",
            kind.integrator(),
            kind.record_bytes()
        ));
    }
    if kind == CacheKind::Irradiance && floats != 0 {
        return Err("an irradiance cache with a coefficient arena".into());
    }
    let meta_len = meta_len as usize;
    if meta_len > MAX_META_BYTES {
        return Err(format!(
            "metadata of {meta_len} bytes (at most {MAX_META_BYTES})"
        ));
    }
    let meta_bytes = &body[HEADER_BYTES..HEADER_BYTES + meta_len];
    let meta: CacheMeta =
        serde_json::from_slice(meta_bytes).map_err(|e| format!("metadata: {e}"))?;
    if meta.kind != kind {
        return Err("metadata and header disagree on the cache kind".into());
    }
    if let Some(part) = &meta.part {
        let (i, n) = part.share;
        if !(1..=n).contains(&i) {
            return Err(format!("metadata: part share {i}/{n}"));
        }
    }
    if !(meta.min_quality.is_finite() && meta.min_quality > 0.0) {
        return Err(format!(
            "metadata: min_quality {} must be > 0",
            meta.min_quality
        ));
    }
    let mut records = Reader::new(&body[HEADER_BYTES + meta_len..]);
    let count = count as usize;
    let payload = match kind {
        CacheKind::Irradiance => {
            let mut out = Vec::with_capacity(count);
            for i in 0..count {
                let r = records.irradiance();
                check_irradiance(&r).map_err(|e| format!("record {i}: {e}"))?;
                out.push(r);
            }
            let use_gradients = settings_value(&meta, "gradients")? == "true";
            let mut cache = IrradianceCache {
                records: out,
                use_gradients,
                ..IrradianceCache::default()
            };
            cache.rebuild_index(meta.min_quality);
            Payload::Irradiance(cache)
        }
        CacheKind::Radiance => {
            let rotation = match settings_value(&meta, "--rotation")? {
                "exact" => RotationMode::Exact,
                "gradient" => RotationMode::Gradient,
                other => return Err(format!("metadata: unknown rotation mode {other}")),
            };
            let use_gradients = settings_value(&meta, "gradients")? == "true";
            let mut out = Vec::with_capacity(count);
            for _ in 0..count {
                out.push(records.radiance());
            }
            let data: Vec<f32> = (0..floats).map(|_| records.f32()).collect();
            if let Some(i) = data.iter().position(|v| !v.is_finite()) {
                return Err(format!("coefficient {i} is not finite"));
            }
            let blocks = RadianceCache::blocks(rotation);
            for (i, r) in out.iter().enumerate() {
                check_radiance(r, blocks, data.len()).map_err(|e| format!("record {i}: {e}"))?;
            }
            let mut cache = RadianceCache {
                records: out,
                data,
                use_gradients,
                rotation,
                ..RadianceCache::default()
            };
            cache.rebuild_index(meta.min_quality);
            Payload::Radiance(cache)
        }
    };
    Ok(CacheFile {
        meta,
        payload,
        checksum: crate::brdf::library::hex(checksum),
    })
}

/// A setting's recorded value.
fn settings_value<'a>(meta: &'a CacheMeta, flag: &str) -> Result<&'a str, String> {
    meta.settings
        .iter()
        .find(|(f, _)| f == flag)
        .map(|(_, v)| v.as_str())
        .ok_or_else(|| format!("metadata: setting `{flag}` missing"))
}

fn finite3(v: Vec3) -> bool {
    v.is_finite()
}

fn check_frame(f: &Frame) -> Result<(), String> {
    // Unit and orthogonal to f32 rounding of a Gram–Schmidt frame (1e-3 is
    // far above it and far below any real error).
    let unit = |v: Vec3| (v.length() - 1.0).abs() < 1e-3;
    let ok = [f.t, f.b, f.n].iter().all(|&v| finite3(v) && unit(v))
        && f.t.dot(f.b).abs() < 1e-3
        && f.t.dot(f.n).abs() < 1e-3
        && f.b.dot(f.n).abs() < 1e-3;
    if ok {
        Ok(())
    } else {
        Err("frame is not orthonormal".into())
    }
}

fn check_radii(radius: f32, geometric: f32, footprint: f32) -> Result<(), String> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(format!("radius {radius} must be finite and > 0"));
    }
    // The geometric radius is ½ the nearest hit: +inf when nothing was hit.
    if geometric.is_nan() || geometric < 0.0 || !(footprint.is_finite() && footprint >= 0.0) {
        return Err("bad geometric radius or pixel footprint".into());
    }
    Ok(())
}

fn check_radiance(r: &RadianceRecord, blocks: usize, floats: usize) -> Result<(), String> {
    if !finite3(r.p) {
        return Err("position is not finite".into());
    }
    check_frame(&r.frame)?;
    check_radii(r.radius, r.geometric_radius, r.pixel_footprint)?;
    if !(1..=crate::hsh::MAX_BANDS as u8).contains(&r.bands) {
        return Err(format!("{} bands (1..={})", r.bands, crate::hsh::MAX_BANDS));
    }
    if !(1..=2).contains(&r.depth) {
        return Err(format!(
            "depth {} (records are gathered at depth 1 or 2)",
            r.depth
        ));
    }
    let n2 = r.bands as usize * r.bands as usize;
    if r.offset as usize + blocks * n2 > floats {
        return Err("coefficients outside the arena".into());
    }
    if r.horizon.iter().any(|h| h.is_nan() || *h < 0.0) || !(r.noise.is_finite() && r.noise >= 0.0)
    {
        return Err("bad horizon distances or noise".into());
    }
    Ok(())
}

fn check_irradiance(r: &IrradianceRecord) -> Result<(), String> {
    let vectors = [r.p, r.n]
        .iter()
        .chain(&r.grad_t)
        .chain(&r.grad_r)
        .all(|v| finite3(*v));
    if !vectors || !r.irradiance.is_finite() {
        return Err("a value is not finite".into());
    }
    if (r.n.length() - 1.0).abs() > 1e-3 {
        return Err("normal is not unit".into());
    }
    check_radii(r.radius, r.geometric_radius, r.pixel_footprint)
}

/// Little-endian writer of record fields.
struct Writer<'a>(&'a mut Vec<u8>);

impl Writer<'_> {
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: Vec3) {
        v.to_array().into_iter().for_each(|x| self.f32(x));
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn radiance(&mut self, r: &RadianceRecord) {
        for v in [r.p, r.frame.t, r.frame.b, r.frame.n] {
            self.vec3(v);
        }
        for v in [r.radius, r.geometric_radius, r.pixel_footprint] {
            self.f32(v);
        }
        self.0.extend_from_slice(&r.offset.to_le_bytes());
        self.0.extend_from_slice(&[r.bands, r.depth]);
        self.u16(r.pass);
        self.u16(r.pixel[0]);
        self.u16(r.pixel[1]);
        r.horizon.iter().for_each(|&h| self.f32(h));
        self.f32(r.noise);
    }
    fn irradiance(&mut self, r: &IrradianceRecord) {
        self.vec3(r.p);
        self.vec3(r.n);
        self.vec3(r.irradiance);
        r.grad_t.iter().chain(&r.grad_r).for_each(|&g| self.vec3(g));
        for v in [r.radius, r.geometric_radius, r.pixel_footprint] {
            self.f32(v);
        }
        self.u16(r.pixel[0]);
        self.u16(r.pixel[1]);
        self.u16(r.pass);
        self.u16(0);
    }
}

/// Little-endian reader over bytes whose length the caller has checked.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Reader<'a> {
        Reader { bytes, at: 0 }
    }
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        // Lengths are checked against the header before any read; a short
        // read leaves zeros, which record validation then refuses.
        if let Some(s) = self.bytes.get(self.at..self.at + N) {
            out.copy_from_slice(s);
        }
        self.at += N;
        out
    }
    fn skip(&mut self, n: usize) {
        self.at += n;
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32())
    }
    fn radiance(&mut self) -> RadianceRecord {
        let p = self.vec3();
        let frame = Frame {
            t: self.vec3(),
            b: self.vec3(),
            n: self.vec3(),
        };
        let (radius, geometric_radius, pixel_footprint) = (self.f32(), self.f32(), self.f32());
        let offset = self.u32();
        let (bands, depth) = (self.u8(), self.u8());
        let pass = self.u16();
        let pixel = [self.u16(), self.u16()];
        let mut horizon = [0.0; HORIZON_SECTORS];
        horizon.iter_mut().for_each(|h| *h = self.f32());
        RadianceRecord {
            p,
            frame,
            radius,
            geometric_radius,
            pixel_footprint,
            offset,
            bands,
            depth,
            pass,
            pixel,
            horizon,
            noise: self.f32(),
        }
    }
    fn irradiance(&mut self) -> IrradianceRecord {
        let p = self.vec3();
        let n = self.vec3();
        let e = self.vec3();
        let grad_t = [self.vec3(), self.vec3(), self.vec3()];
        let grad_r = [self.vec3(), self.vec3(), self.vec3()];
        let (radius, geometric_radius, pixel_footprint) = (self.f32(), self.f32(), self.f32());
        let pixel = [self.u16(), self.u16()];
        let pass = self.u16();
        self.skip(2);
        IrradianceRecord {
            p,
            n,
            irradiance: e,
            grad_t,
            grad_r,
            radius,
            geometric_radius,
            pixel_footprint,
            pixel,
            pass,
        }
    }
}
