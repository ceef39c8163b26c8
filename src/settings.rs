//! Render settings and their defaults — the one place each default lives; the
//! CLI help and the README quote these constants.

/// Default image width in pixels (the reference scenes are 256 × 256).
pub const DEFAULT_WIDTH: usize = 256;
/// Default samples per pixel.
pub const DEFAULT_SPP: u32 = 64;
/// Default maximum path depth, counted like Mitsuba 3: the number of path
/// segments including the camera ray, so 8 = camera ray + at most 7 bounces
/// (1 = directly visible emitters only, 2 = direct lighting).
pub const DEFAULT_MAX_DEPTH: u32 = 8;
/// Path depth (in segments) from which Russian roulette may end paths
/// (Mitsuba 3's `rr_depth` default).
pub const DEFAULT_RR_DEPTH: u32 = 5;
/// Default seed.
pub const DEFAULT_SEED: u64 = 0;
/// Largest accepted image side in pixels.
pub const MAX_RESOLUTION: usize = 16_384;
/// Largest accepted pixel count (8192²: about 1.6 GB of mean + variance images).
pub const MAX_PIXELS: usize = 8192 * 8192;
/// Largest accepted samples per pixel.
pub const MAX_SPP: u32 = 1 << 24;
/// Largest accepted max depth.
pub const MAX_DEPTH_LIMIT: u32 = 1024;
/// Side of the square render tiles in pixels.
pub const TILE_SIZE: usize = 16;

// Irradiance cache (`--integrator irradiance-cache`; see `cache` for the equations).

/// Cache quality κ: a record is used at p while κ·max(‖p−p_i‖/R_i, normal term) < 1
/// (Tabellion & Lamorlette 2004); larger κ = smaller effective radii, more records.
pub const DEFAULT_CACHE_QUALITY: f32 = 1.0;
/// Post-overture quality adjustment: the final (read-only) pass uses κ × this,
/// widening every record so the jittered pixel samples between overture
/// pixel centres still find records (Mitsuba 0.6 `qualityAdjustment`).
pub const DEFAULT_CACHE_QUALITY_ADJUSTMENT: f32 = 0.7;
/// Smallest validity radius, in pixel footprints at the record.
pub const DEFAULT_CACHE_MIN_RADIUS_PIXELS: f32 = 1.5;
/// Largest validity radius, in pixel footprints at the record.
pub const DEFAULT_CACHE_MAX_RADIUS_PIXELS: f32 = 20.0;
/// Gather strata in θ (M); the gather shoots M × N rays.
pub const DEFAULT_CACHE_GATHER_THETA: u32 = 16;
/// Gather strata in φ (N = π M is the usual choice).
pub const DEFAULT_CACHE_GATHER_PHI: u32 = 48;
/// Normal cutoff α_max of the Tabellion–Lamorlette metric, in degrees
/// (irradiance cache: a record's irradiance is not rotated, so its normal
/// tolerance is the metric's).
pub const DEFAULT_CACHE_MAX_ANGLE_DEGREES: f32 = 10.0;
/// α_max of the radiance cache: its records are rotated into the query frame
/// (z-rotation + tilt table to 45°), so they tolerate more normal deviation
/// than irradiance records; the limit left is the hemisphere wedge the
/// record never saw. 25° instead of 10° keeps the error and saves time on
/// the curved scenes, leaves flat scenes unchanged, and 35° is no better
/// (`docs/decisions.md`, "Interpolation and records").
pub const DEFAULT_RADIANCE_MAX_ANGLE_DEGREES: f32 = 25.0;
/// Overture pixel spacings, coarse to fine; the last one is followed by the
/// read-only final pass.
pub const DEFAULT_CACHE_OVERTURE_SPACINGS: [u32; 4] = [8, 4, 2, 1];

// Radiance cache (`--integrator radiance-cache`; see `cache::radiance`). It
// shares the irradiance cache's quality, radii, metric and overture settings.

/// Gather strata in θ (M, cosine-stratified as the irradiance cache's); the
/// radiance gather shoots M × N rays.
pub const DEFAULT_RADIANCE_GATHER_THETA: u32 = DEFAULT_CACHE_GATHER_THETA;
/// Gather strata in φ (N).
pub const DEFAULT_RADIANCE_GATHER_PHI: u32 = DEFAULT_CACHE_GATHER_PHI;
/// Relative L2 tolerance of an unbound glTF material's HSH projection in the
/// radiance cache: 10 %, twice the BRDF library's default (issue 4: 5 %; library
/// entries keep their own). The relative L2 error of f·cos weighs a weak
/// dielectric coat's narrow peak far above the few per cent of the light it
/// reflects: a glTF dielectric floor of roughness 0.55 is 8.7 % off at 10 bands,
/// and caching it at 8 lowers the glossier Cornell variant's error × time
/// without a loss on the validate scenes (figures, and a metal floor near the
/// threshold: `docs/decisions.md`, "Band tolerance").
pub const DEFAULT_RADIANCE_TOLERANCE: f64 = 0.10;

/// Radiance cache: light samples and BRDF continuations per camera-path
/// vertex whose BRDF the cache does not serve (integrators/radiance_cache/mod.rs,
/// "Vertex samples"). Of k = 1, 2 and 4, k = 2 has the lowest error × time
/// on three of the five validate scenes and stays close to k = 4 on the two
/// sphere scenes, where k = 4 wins (`docs/decisions.md`, "Trajectory
/// splitting").
pub const DEFAULT_RADIANCE_VERTEX_SAMPLES: u32 = 2;
/// Largest per-material k the vertex-sample pilot may choose
/// (`integrators::radiance_cache::vertex_sample_pilot`): beyond it the 1/k variance term is small next to
/// the camera sample's own on every scene measured.
pub const MAX_RADIANCE_VERTEX_SAMPLES: u32 = 16;

/// Estimates per camera-path vertex the radiance cache does not serve
/// (integrators/radiance_cache/mod.rs, "Vertex samples").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexSamples {
    /// Per material, from the vertex-sample pilot (`integrators::radiance_cache::vertex_sample_pilot`).
    Auto,
    /// The same k for every material.
    Fixed(u32),
}

impl VertexSamples {
    /// The fixed k, or [`DEFAULT_RADIANCE_VERTEX_SAMPLES`] for `Auto` (the
    /// band pilot's k, and the k of materials the vertex-sample pilot saw too
    /// rarely to measure).
    pub fn fixed_or_default(self) -> u32 {
        match self {
            VertexSamples::Auto => DEFAULT_RADIANCE_VERTEX_SAMPLES,
            VertexSamples::Fixed(k) => k,
        }
    }
}

impl std::str::FromStr for VertexSamples {
    type Err = String;
    fn from_str(s: &str) -> Result<VertexSamples, String> {
        if s == "auto" {
            return Ok(VertexSamples::Auto);
        }
        match s.parse::<u32>() {
            Ok(k) if (1..=64).contains(&k) => Ok(VertexSamples::Fixed(k)),
            _ => Err(format!(
                "expected `auto` or an integer in 1..=64, got `{s}`"
            )),
        }
    }
}
/// Emission rays per pixel sample at emitter-edge pixels (`render.rs`,
/// "Emitter edges"); chosen on the default scene, where 16 lowers the error
/// no further (`docs/decisions.md`, "Light sampling and direct light").
pub const DEFAULT_EMITTER_SAMPLES: u32 = 8;
/// Upper bound of `--emitter-samples`.
pub const MAX_EMITTER_SAMPLES: u32 = 256;
/// BRDF samples the overture follows from a non-cached camera hit to place
/// depth-2 records on the surfaces it reflects. 1 has the lowest error × time
/// of 0, 1, 2, 4 and 8 on the scenes measured (the last overture pass probes
/// every pixel, so one probe each covers what the final pass reflects; misses
/// are path traced), and 0 (no depth-2 records) loses most
/// (`docs/decisions.md`, "Interpolation and records").
pub const DEFAULT_RADIANCE_PROBES: u32 = 1;

/// How the radiance cache brings a record's coefficients into a query frame
/// whose normal differs (`cache/radiance.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RotationMode {
    /// Exact z-rotations and the tabulated tilt operator (radiance below the
    /// record's horizon taken as zero).
    #[default]
    Exact,
    /// First-order update with the record's rotational gradients, then the
    /// exact z-rotation (radiance continued across the horizon).
    Gradient,
}

/// Radiance-cache parameters (defaults above).
#[derive(Clone, Debug, PartialEq)]
pub struct RadianceSettings {
    pub gather_theta: u32,
    pub gather_phi: u32,
    pub tolerance: f64,
    /// Force every untextured material to this band count (2..=10).
    pub bands: Option<usize>,
    pub probes: u32,
    pub rotation: RotationMode,
    /// Estimates per camera-path vertex the cache does not serve.
    pub vertex_samples: VertexSamples,
    /// α_max of the interpolation metric (the irradiance cache's is
    /// `CacheSettings::max_angle_degrees`).
    pub max_angle_degrees: f32,
    /// Let the band pilot (`integrators::radiance_cache::band_pilot`) cache materials the tolerance
    /// rejects where the scene shows it errs less than path tracing them.
    pub pilot: bool,
}

impl Default for RadianceSettings {
    fn default() -> RadianceSettings {
        RadianceSettings {
            gather_theta: DEFAULT_RADIANCE_GATHER_THETA,
            gather_phi: DEFAULT_RADIANCE_GATHER_PHI,
            tolerance: DEFAULT_RADIANCE_TOLERANCE,
            bands: None,
            probes: DEFAULT_RADIANCE_PROBES,
            rotation: RotationMode::Exact,
            vertex_samples: VertexSamples::Fixed(DEFAULT_RADIANCE_VERTEX_SAMPLES),
            max_angle_degrees: DEFAULT_RADIANCE_MAX_ANGLE_DEGREES,
            pilot: true,
        }
    }
}

/// Which error metric weights the cache records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CacheMetric {
    /// Tabellion & Lamorlette 2004: continuous weights with a normal cutoff α_max.
    #[default]
    TabellionLamorlette,
    /// Ward et al. 1988 split-sphere weight 1/ε.
    Ward,
}

/// Cache parameters (defaults above): the irradiance cache's, and the radiance
/// cache's too except its gather strata and α_max ([`RadianceSettings`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CacheSettings {
    pub quality: f32,
    pub quality_adjustment: f32,
    pub min_radius_pixels: f32,
    pub max_radius_pixels: f32,
    pub gather_theta: u32,
    pub gather_phi: u32,
    pub max_angle_degrees: f32,
    pub overture_spacings: Vec<u32>,
    pub metric: CacheMetric,
    /// Validity radius from the harmonic mean of hit distances instead of the minimum.
    pub harmonic_radius: bool,
    /// Gradient limiting R ≤ E/‖∇E‖.
    pub gradient_limiting: bool,
    /// Neighbour clamping R_i ≤ R_j + ‖p_i − p_j‖.
    pub neighbour_clamping: bool,
    /// Use the gradients in interpolation.
    pub use_gradients: bool,
}

impl Default for CacheSettings {
    fn default() -> CacheSettings {
        CacheSettings {
            quality: DEFAULT_CACHE_QUALITY,
            quality_adjustment: DEFAULT_CACHE_QUALITY_ADJUSTMENT,
            min_radius_pixels: DEFAULT_CACHE_MIN_RADIUS_PIXELS,
            max_radius_pixels: DEFAULT_CACHE_MAX_RADIUS_PIXELS,
            gather_theta: DEFAULT_CACHE_GATHER_THETA,
            gather_phi: DEFAULT_CACHE_GATHER_PHI,
            max_angle_degrees: DEFAULT_CACHE_MAX_ANGLE_DEGREES,
            overture_spacings: DEFAULT_CACHE_OVERTURE_SPACINGS.to_vec(),
            metric: CacheMetric::TabellionLamorlette,
            harmonic_radius: false,
            gradient_limiting: true,
            neighbour_clamping: true,
            use_gradients: true,
        }
    }
}

/// Everything that decides a render's pixels (besides the scene).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: usize,
    pub height: usize,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: u32,
    pub rr_depth: u32,
    pub integrator: IntegratorKind,
    /// Worker threads (None: all cores). Never changes the image.
    pub threads: Option<usize>,
    /// Cache parameters shared by the irradiance and radiance caches.
    pub cache: CacheSettings,
    /// Radiance-cache parameters (`--integrator radiance-cache`).
    pub radiance: RadianceSettings,
    /// Camera rays per pixel sample estimating the directly seen emission at
    /// pixels on an emitter's edge (`render.rs`, "Emitter edges"); 1: off.
    pub emitter_samples: u32,
    /// Render only these pixels (None: the whole image); each pixel keeps the
    /// value it has in the whole image's render.
    pub crop: Option<PixelWindow>,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            width: DEFAULT_WIDTH,
            height: DEFAULT_WIDTH,
            spp: DEFAULT_SPP,
            seed: DEFAULT_SEED,
            max_depth: DEFAULT_MAX_DEPTH,
            rr_depth: DEFAULT_RR_DEPTH,
            integrator: IntegratorKind::Path,
            threads: None,
            cache: CacheSettings::default(),
            radiance: RadianceSettings::default(),
            emitter_samples: DEFAULT_EMITTER_SAMPLES,
            crop: None,
        }
    }
}

impl RenderSettings {
    /// Check ranges; the message names the offending option.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0
            || self.height == 0
            || self.width > MAX_RESOLUTION
            || self.height > MAX_RESOLUTION
        {
            return Err(format!(
                "resolution {}x{} out of range: each side must be 1..={MAX_RESOLUTION}",
                self.width, self.height
            ));
        }
        if self.width * self.height > MAX_PIXELS {
            return Err(format!(
                "resolution {}x{} out of range: at most {MAX_PIXELS} pixels",
                self.width, self.height
            ));
        }
        if self.spp == 0 || self.spp > MAX_SPP {
            return Err(format!("--spp {} out of range 1..={MAX_SPP}", self.spp));
        }
        if self.max_depth == 0 || self.max_depth > MAX_DEPTH_LIMIT {
            return Err(format!(
                "--max-depth {} out of range 1..={MAX_DEPTH_LIMIT}",
                self.max_depth
            ));
        }
        if self.emitter_samples == 0 || self.emitter_samples > MAX_EMITTER_SAMPLES {
            return Err(format!(
                "--emitter-samples {} out of range 1..={MAX_EMITTER_SAMPLES}",
                self.emitter_samples
            ));
        }
        if self.threads == Some(0) || self.threads.is_some_and(|t| t > 1024) {
            return Err("--threads must be 1..=1024".to_string());
        }
        let c = &self.cache;
        if !(c.quality.is_finite() && c.quality > 0.0) {
            return Err(format!("--quality {} must be > 0", c.quality));
        }
        if !(c.quality_adjustment > 0.0 && c.quality_adjustment <= 1.0) {
            return Err("cache quality adjustment must be in (0, 1]".to_string());
        }
        if !(c.min_radius_pixels.is_finite()
            && c.min_radius_pixels > 0.0
            && c.min_radius_pixels <= c.max_radius_pixels)
        {
            return Err(format!(
                "--min-radius-pixels {} and --max-radius-pixels {} must satisfy 0 < min <= max",
                c.min_radius_pixels, c.max_radius_pixels
            ));
        }
        if c.gather_theta == 0 || c.gather_phi == 0 || c.gather_theta * c.gather_phi > 1 << 16 {
            return Err("cache gather M x N must be 1..=65536 rays".to_string());
        }
        for (name, a) in [
            ("irradiance", c.max_angle_degrees),
            ("radiance", self.radiance.max_angle_degrees),
        ] {
            if !(a > 0.0 && a <= 90.0) {
                return Err(format!(
                    "--max-angle {a} ({name} cache) must be in (0, 90] degrees"
                ));
            }
        }
        let r = &self.radiance;
        if r.bands.is_some_and(|b| !(2..=10).contains(&b)) {
            return Err(format!(
                "--bands {} out of range 2..=10",
                r.bands.unwrap_or(0)
            ));
        }
        if r.gather_theta == 0 || r.gather_phi == 0 || r.gather_theta * r.gather_phi > 1 << 16 {
            return Err("radiance gather M x N must be 1..=65536 rays".to_string());
        }
        if !(r.tolerance.is_finite() && r.tolerance > 0.0) {
            return Err(format!("--tolerance {} must be > 0", r.tolerance));
        }
        if c.overture_spacings.is_empty() || c.overture_spacings.contains(&0) {
            return Err("cache overture spacings must be non-empty and >= 1".to_string());
        }
        if let Some(crop) = &self.crop {
            crop.check_inside(self.width, self.height)?;
        }
        Ok(())
    }

    /// The pixels a render covers: the crop, else the whole image.
    pub fn window(&self) -> PixelWindow {
        self.crop
            .unwrap_or_else(|| PixelWindow::full(self.width, self.height))
    }
}

/// A rectangle of pixels: x in [x0, x1), y in [y0, y1) of the full image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelWindow {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl PixelWindow {
    /// The whole `width` × `height` image.
    pub fn full(width: usize, height: usize) -> PixelWindow {
        PixelWindow {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns covered (0 if empty).
    pub fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows covered (0 if empty).
    pub fn height(&self) -> usize {
        self.y1.saturating_sub(self.y0)
    }

    /// Whether pixel (x, y) lies in the window.
    pub fn contains(&self, x: usize, y: usize) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// The common pixels of two windows, if any.
    pub fn intersect(&self, other: &PixelWindow) -> Option<PixelWindow> {
        let w = PixelWindow {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (w.x0 < w.x1 && w.y0 < w.y1).then_some(w)
    }

    /// This window grown by `n` pixels on every side, clipped to a
    /// `width` × `height` image.
    pub fn grown(&self, n: usize, width: usize, height: usize) -> PixelWindow {
        PixelWindow {
            x0: self.x0.saturating_sub(n),
            y0: self.y0.saturating_sub(n),
            x1: self.x1.saturating_add(n).min(width),
            y1: self.y1.saturating_add(n).min(height),
        }
    }

    /// Refuse an empty window or one reaching outside a `width` × `height` image.
    pub fn check_inside(&self, width: usize, height: usize) -> Result<(), String> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 {
            return Err(format!("--crop {self}: empty (needs X0 < X1 and Y0 < Y1)"));
        }
        if self.x1 > width || self.y1 > height {
            return Err(format!(
                "--crop {self}: outside the {width}x{height} image (needs X1 <= {width}, Y1 <= {height})"
            ));
        }
        Ok(())
    }

    /// Parse `X0,Y0,X1,Y1` (`--crop`); checked against the image later.
    pub fn parse_crop(spec: &str) -> Result<PixelWindow, String> {
        let bad = || format!("--crop {spec:?}: expected X0,Y0,X1,Y1 (four integers >= 0)");
        let v: Vec<usize> = spec
            .split(',')
            .map(|s| s.trim().parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        match v[..] {
            [x0, y0, x1, y1] => Ok(PixelWindow { x0, y0, x1, y1 }),
            _ => Err(bad()),
        }
    }

    /// Parse `--tile I/N` (1 <= I <= N); [`PixelWindow::tile`] makes the window.
    pub fn parse_tile(spec: &str) -> Result<(usize, usize), String> {
        let parsed = spec.split_once('/').and_then(|(i, n)| {
            Some((
                i.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((i, n)) if 1 <= i && i <= n => Ok((i, n)),
            Some(_) => Err(format!("--tile {spec}: needs 1 <= I <= N")),
            None => Err(format!(
                "--tile {spec:?}: expected I/N, two integers with 1 <= I <= N"
            )),
        }
    }

    /// The I-th of N bands of rows of a `width` × `height` image (`--tile I/N`):
    /// rows [floor((I−1)·H/N), floor(I·H/N)), all columns. Needs 1 <= I <= N <= H.
    pub fn tile(i: usize, n: usize, width: usize, height: usize) -> Result<PixelWindow, String> {
        if i == 0 || i > n {
            return Err(format!("--tile {i}/{n}: needs 1 <= I <= N"));
        }
        if n > height {
            return Err(format!(
                "--tile {i}/{n}: N must be at most the image height {height}"
            ));
        }
        // In u128: no overflow whatever the sizes.
        let row = |k: usize| (k as u128 * height as u128 / n as u128) as usize;
        Ok(PixelWindow {
            x0: 0,
            y0: row(i - 1),
            x1: width,
            y1: row(i),
        })
    }
}

impl std::fmt::Display for PixelWindow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// The integrators selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Reference path tracer: next-event estimation with MIS, Russian roulette.
    #[default]
    Path,
    /// Irradiance cache with Ward–Heckbert gradients (diffuse indirect from records).
    IrradianceCache,
    /// HSH radiance cache: glossy and diffuse indirect light from rotated, interpolated records.
    RadianceCache,
}

impl IntegratorKind {
    /// CLI name.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Path => "path",
            IntegratorKind::IrradianceCache => "irradiance-cache",
            IntegratorKind::RadianceCache => "radiance-cache",
        }
    }
}
