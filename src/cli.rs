//! Command-line definitions (clap); defaults come from [`crate::settings`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::scene::lights::environment::SunSkySpec;
use crate::settings;
use crate::settings::IntegratorKind;

/// radcache: glossy global illumination by HSH radiance caching, validated
/// against a reference path tracer.
#[derive(Debug, Parser)]
#[command(name = "radcache", version, about, propagate_version = true)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every command takes.
#[derive(Debug, Args)]
pub struct GlobalArgs {
    /// The BRDF library folder (default: ./brdfs, then the repository's brdfs/).
    #[arg(long, global = true, env = "RADCACHE_BRDFS", value_name = "DIR")]
    pub brdfs: Option<PathBuf>,
    /// Folder of third-party data (measured BRDFs, glTF samples; default: the
    /// repository's ../shared/data); never committed.
    #[arg(long, global = true, env = "RADCACHE_DATA", value_name = "DIR")]
    pub data: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to EXR (and optionally a PNG preview, the record-placement
    /// view and stats JSON).
    Render(RenderArgs),
    /// Compare a test EXR against a reference EXR: RMSE, relMSE, mean luminance, LDR-FLIP.
    Compare(CompareArgs),
    /// Measure BVH build time, ray throughput and the samples/s of a full render
    /// (with --integrator, default path) on a scene.
    Bench(BenchArgs),
    /// Hemispherical harmonics: accuracy report and micro-benchmarks.
    #[command(subcommand)]
    Hsh(HshCommand),
    // BRDF library (issue 4).
    /// The BRDF library (brdfs/): list, show, add, bake and plot entries.
    #[command(subcommand)]
    Brdf(BrdfCommand),
    /// Cache files: fill one without rendering, or show what one holds.
    #[command(subcommand)]
    Cache(CacheCommand),
    /// Path tracer at increasing spp and the cache integrators vs a reference:
    /// time, relMSE, RMSE, LDR-FLIP and the equal-error speed-up.
    Validate(ValidateArgs),
    /// Join the EXRs of `render --crop` / `--tile` parts into the full image.
    Assemble(AssembleArgs),
}

#[derive(Debug, Args)]
pub struct AssembleArgs {
    /// Output EXR: the full image.
    pub output: PathBuf,
    /// The parts (EXRs of one image's windows, covering it exactly once).
    #[arg(required = true, value_name = "PART.exr")]
    pub parts: Vec<PathBuf>,
}

// ---------------------------------------------------------------- validate

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Scene file (.gltf, .glb or a .toml render description).
    pub scene: PathBuf,
    /// Reference EXR (default: a path-traced one at --reference-spp).
    #[arg(long, value_name = "REF.exr")]
    pub reference: Option<PathBuf>,
    /// spp of the path-traced reference when --reference is not given.
    #[arg(long, default_value_t = crate::validate::DEFAULT_REFERENCE_SPP)]
    pub reference_spp: u32,
    /// Path-tracer spp of the comparison runs (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = crate::validate::DEFAULT_PATH_SPP)]
    pub path_spp: Vec<u32>,
    /// Cache integrators to measure (comma-separated), each at --spp.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [IntegratorKind::IrradianceCache, IntegratorKind::RadianceCache])]
    pub caches: Vec<IntegratorKind>,
    /// Render every run at N seeds (--seed, --seed + 1, …) and report each
    /// metric's median over them, the mean time, and the relMSE per seed.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seeds: u32,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Side-by-side PNG: reference, path tracer at about the cache's time, the
    /// first cache, and below the last two their LDR-FLIP heat maps against the reference.
    #[arg(long, value_name = "OUT.png")]
    pub png: Option<PathBuf>,
    /// Exposure of the PNG panels in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Validate an animation: frames FIRST..LAST at t = frame / fps, each run against
    /// a per-frame reference (path-traced, or --reference with a run of # for the frame
    /// number), with flicker; the caches both temporal and fresh per frame.
    #[arg(long, value_name = "FIRST..LAST", conflicts_with_all = ["png", "seeds"])]
    pub frames: Option<String>,
    /// Frames per second of --frames.
    #[arg(long, value_name = "F", default_value_t = 24.0, requires = "frames")]
    pub fps: f64,
    /// The temporal runs' refresh share (as `render --refresh`).
    #[arg(long, value_name = "SHARE", default_value_t = 0.1, value_parser = parse_share, requires = "frames")]
    pub refresh: f32,
}

// ---------------------------------------------------------------- BRDF library

/// `radcache brdf …`: the library is `--brdfs DIR` (env RADCACHE_BRDFS, else
/// ./brdfs, else the repository's brdfs/), data files come from `--data DIR`.
#[derive(Debug, Subcommand)]
pub enum BrdfCommand {
    /// Every entry: name, model, HSH band count (the descriptor's, else the
    /// smallest meeting its tolerance, or "not cacheable"), the relative L2
    /// projection error there, and whether its table is baked.
    List {
        /// Print one JSON array instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// One entry: parameters, directional albedo at θo = 0°…80°, projection error per band count.
    Show {
        /// Library entry name.
        name: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Add a measured file (.bsdf RGL, .binary MERL): write its descriptor
    /// (with the file's sha256), copy or reference the data, bake its table.
    Add {
        /// The measured file.
        file: PathBuf,
        /// Entry name (default: from the file name).
        #[arg(long)]
        name: Option<String>,
    },
    /// Bake the HSH table of one entry (or all) into baked/NAME.hsh of the library folder.
    Bake {
        /// Library entry name.
        #[arg(required_unless_present = "all", conflicts_with = "all")]
        name: Option<String>,
        /// Bake every entry.
        #[arg(long)]
        all: bool,
        /// Band count (1..=10; default: the descriptor's, else the smallest meeting
        /// the tolerance, else 10 for a not-cacheable entry).
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=10))]
        bands: Option<u8>,
    },
    /// Polar plots (plane of incidence) of the luminance of f·cos θi and of its
    /// HSH reconstruction at θo = 0°, 30°, 60°, 75° (bakes the table if it is not baked).
    Plot {
        /// Library entry name.
        name: String,
        /// Output PNG.
        #[arg(short, long, value_name = "OUT.png")]
        output: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub enum HshCommand {
    /// Orthonormality, lobe projection and tilt-rotation errors per band count.
    Accuracy {
        /// Report one band count only (2..=10); default: all.
        #[arg(long)]
        bands: Option<usize>,
        /// Print one JSON object instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// ns per basis evaluation, gather projection, record rotation and BRDF-table
    /// lookup, plus bake and tilt-table build times (JSON).
    Bench,
}

/// Options that decide the rendered pixels.
#[derive(Debug, Args, Clone)]
pub struct RenderOptions {
    /// Integrator.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Path)]
    pub integrator: IntegratorKind,
    /// Samples per pixel.
    #[arg(long, default_value_t = settings::DEFAULT_SPP)]
    pub spp: u32,
    /// Image width in pixels.
    #[arg(long, default_value_t = settings::DEFAULT_WIDTH)]
    pub width: usize,
    /// Image height in pixels (default: width / the camera's aspect ratio, or the width).
    #[arg(long)]
    pub height: Option<usize>,
    /// Maximum path depth in segments, camera ray included (8 = at most 7 bounces), as in Mitsuba 3.
    #[arg(long, default_value_t = settings::DEFAULT_MAX_DEPTH)]
    pub max_depth: u32,
    /// Random seed; the same seed gives the same image for any thread count.
    #[arg(long, default_value_t = settings::DEFAULT_SEED)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Index of the glTF perspective camera to render (default: the .toml render
    /// description's camera, else the first; a camera framing the scene when
    /// there is none).
    #[arg(long)]
    pub camera: Option<usize>,
    /// The environment: `none`, `uniform:V` or `uniform:R,G,B` (radiance),
    /// `sunsky:KEY=VALUE,…` (Hosek–Wilkie sun and sky as Mitsuba 3's `sunsky`;
    /// keys elevation, azimuth or direction=x:y:z, turbidity, albedo, sun_scale,
    /// sky_scale, aperture), or an equirectangular EXR map. Replaces a scene
    /// .toml's environment and the default one (README, "Lighting").
    #[arg(long, value_name = "ENV", value_parser = parse_env)]
    pub env: Option<EnvArg>,
    /// Allow glTF buffer and image URIs outside the scene's folder.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Refuse a scene that uses a glTF feature radcache does not render as
    /// meant (each one otherwise a `warning:` line).
    #[arg(long)]
    pub strict: bool,
    /// Both caches: quality κ of the interpolation metric — a record serves points
    /// where κ × its error is below 1, so larger κ means smaller supports R/κ and
    /// more records (the final pass uses 0.7 κ).
    #[arg(long, value_name = "κ", default_value_t = settings::DEFAULT_CACHE_QUALITY)]
    pub quality: f32,
    /// Both caches: smallest support R/κ of a record, in pixel footprints at the
    /// record (a cap on record density; Tabellion & Lamorlette 2004).
    #[arg(long, value_name = "PX", default_value_t = settings::DEFAULT_CACHE_MIN_RADIUS_PIXELS)]
    pub min_radius_pixels: f32,
    /// Both caches: largest record radius R, in pixel footprints at the record
    /// (radiance cache: divided by sqrt(n/2) for a record of n bands).
    #[arg(long, value_name = "PX", default_value_t = settings::DEFAULT_CACHE_MAX_RADIUS_PIXELS)]
    pub max_radius_pixels: f32,
    /// Both caches: normal cutoff α_max of the tabellion-lamorlette metric, in
    /// degrees (default: 10 for the irradiance cache, 25 for the radiance cache,
    /// whose records are rotated into the query frame); the ward metric has none.
    #[arg(long, value_name = "DEG")]
    pub max_angle: Option<f32>,
    /// Both caches: gather strata per record, M in θ × 3M in φ (default 16 × 48 = 768
    /// rays; N ≈ πM keeps the strata square).
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(1..=147))]
    pub gather: Option<u32>,
    /// Both caches: the error metric that weights records in interpolation and
    /// decides where the overture places new ones.
    #[arg(long, value_enum, default_value_t = settings::CacheMetric::TabellionLamorlette)]
    pub cache_metric: settings::CacheMetric,
    /// Radiance cache: force every untextured material (and base-colour-textured metal) to N HSH bands (2..=10;
    /// default: a BRDF-library entry's baked count, else per material the smallest
    /// count within --tolerance).
    #[arg(long, value_name = "N")]
    pub bands: Option<usize>,
    /// Radiance cache: relative L2 projection error a glTF material's band count
    /// must meet (BRDF-library entries keep their own tolerance).
    #[arg(long, default_value_t = settings::DEFAULT_RADIANCE_TOLERANCE)]
    pub tolerance: f64,
    /// Radiance cache: the band pilot — measure, for materials beyond --tolerance,
    /// whether n-band records would err less than path tracing them (on), or
    /// decide by --tolerance alone (off).
    #[arg(long, value_name = "on|off", default_value = "on", value_parser = parse_on_off,
          action = clap::ArgAction::Set)]
    pub pilot: bool,
    /// Radiance cache: how records are rotated into a tilted query frame.
    #[arg(long, value_enum, default_value_t = settings::RotationMode::Exact)]
    pub rotation: settings::RotationMode,
    /// Radiance cache: estimates (light sample + BRDF continuation) per camera-path
    /// vertex the cache does not serve (path-traced materials, specular remainders):
    /// K (1..=64) for every material, or `auto`: k per material from a splitting
    /// pilot that maximises the pixel variance's efficiency (it wins where pixel
    /// variance dominates the error, loses where the noise of the records its
    /// continuations read does; see docs/results.md §5.2).
    #[arg(long, value_name = "K|auto", default_value = "2")]
    pub vertex_samples: settings::VertexSamples,
    /// Camera rays per pixel sample that estimate the directly seen emission at
    /// pixels on the edge of an emitting surface (an area light's border); 1 turns
    /// it off. Any integrator.
    #[arg(long, value_name = "M", default_value_t = settings::DEFAULT_EMITTER_SAMPLES,
          value_parser = clap::value_parser!(u32).range(1..=settings::MAX_EMITTER_SAMPLES as i64))]
    pub emitter_samples: u32,
    /// Scene time in seconds at which the glTF animations are evaluated (a still).
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub time: f32,
    /// Which glTF animations play: a name, an index, or `all` (every animation at once).
    #[arg(long, value_name = "NAME|INDEX|all", default_value = "all")]
    pub animation: String,
    /// Meshes that several nodes share: `on` keeps them shared (a two-level
    /// BVH), `off` copies every placement into world space, `auto` copies
    /// when all placements together have at most 2²⁰ triangles.
    #[arg(long, value_enum, default_value_t = InstancingArg::Auto)]
    pub instancing: InstancingArg,
    /// BRDF library and data folders: the global `--brdfs` / `--data`, filled in by `commands::run`.
    #[arg(skip)]
    pub library: crate::scene::LibraryLocation,
}

#[derive(Debug, Args, Clone)]
pub struct RenderArgs {
    /// Scene file (.gltf or .glb, or a .toml render description binding BRDF library entries).
    pub scene: PathBuf,
    /// Output EXR (linear RGB, f32).
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: PathBuf,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Also write an 8-bit sRGB PNG preview (× 2^exposure, clamped to 1).
    #[arg(long, value_name = "PREVIEW.png")]
    pub png: Option<PathBuf>,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write render statistics as JSON.
    #[arg(long, value_name = "STATS.json")]
    pub stats_json: Option<PathBuf>,
    /// Cache integrators: write the record-placement view (PNG): the image dimmed,
    /// each record's radius R (a circle) and centre coloured by overture pass
    /// (radiance cache: the records at camera hits; path tracer: no records).
    #[arg(long, value_name = "OUT.png", conflicts_with_all = ["crop", "tile"])]
    pub debug_records: Option<PathBuf>,
    /// Stream the image to a running tev viewer while it renders (default
    /// address 127.0.0.1:14158), tile by tile; the caches add their record view.
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1,
          default_missing_value = crate::display::DEFAULT_ADDRESS)]
    pub tev: Option<String>,
    /// Render frames FIRST to LAST (inclusive) of the glTF animations at t = frame / fps;
    /// a run of `#` in the output names is the zero-padded frame number.
    #[arg(long, value_name = "FIRST..LAST", conflicts_with_all = ["time", "cache_in", "cache_out"])]
    pub frames: Option<String>,
    /// Frames per second of --frames.
    #[arg(long, value_name = "F", default_value_t = 24.0, requires = "frames")]
    pub fps: f64,
    /// Cache integrators with --frames: carry the cache from frame to frame. Each
    /// record keeps its gather; records that moving geometry reaches are dropped,
    /// cells whose rays meet it re-traced, then the oldest --refresh share of cells.
    #[arg(long, value_name = "on|off", default_value = "on", value_parser = parse_on_off,
          action = clap::ArgAction::Set)]
    pub temporal: bool,
    /// Share of each carried radiance record's gather cells re-traced per frame,
    /// oldest first (0 to 1; Tawara et al. 2004).
    #[arg(long, value_name = "SHARE", default_value_t = 0.1, value_parser = parse_share)]
    pub refresh: f32,
    /// Render only pixels x in [X0, X1), y in [Y0, Y1); each keeps its value in
    /// the full render, and the EXR's data window is the crop (`radcache assemble`).
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub crop: Option<String>,
    /// Render the I-th of N bands of rows: rows [floor((I-1)·H/N), floor(I·H/N)).
    #[arg(long, value_name = "I/N", conflicts_with = "crop")]
    pub tile: Option<String>,
    /// Cache integrators: start from this cache file (`radcache cache fill`, or
    /// an earlier render's --cache-out); records are added only where it lacks
    /// coverage for this view. Refused if made for another scene or settings.
    #[arg(long, value_name = "FILE.rcache")]
    pub cache_in: Option<PathBuf>,
    /// Cache integrators: write the cache after the render (with --cache-in: the union).
    #[arg(long, value_name = "FILE.rcache")]
    pub cache_out: Option<PathBuf>,
    /// No progress bar, notes or summary on stderr (warnings still print).
    #[arg(short, long)]
    pub quiet: bool,
}

/// `radcache cache …`.
#[derive(Debug, Subcommand)]
pub enum CacheCommand {
    /// Run only the filling passes of a cache integrator (band pilot, overture,
    /// vertex-sample pilot) and write the cache file; `radcache render
    /// --cache-in` then renders from it, in one process or as tiles on many.
    Fill(Box<CacheFillArgs>),
    /// Merge the part files of one distributed overture pass (`cache fill
    /// --share I/N`, all N of them) into the file the pass started from, as one
    /// process would have: records appended in tile order, then neighbour-clamped.
    Merge {
        /// The file the pass started from.
        base: PathBuf,
        /// The N part files (any order).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The merged cache file.
        #[arg(short, long, value_name = "FILE.rcache")]
        output: PathBuf,
    },
    /// What a cache file holds: format version, scene hash, records per depth
    /// and band count, memory, the settings and views it was made with.
    Info {
        /// The cache file.
        file: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
pub struct CacheFillArgs {
    /// Scene file (.gltf, .glb or a .toml render description).
    pub scene: PathBuf,
    /// The cache file to write.
    #[arg(short, long, value_name = "FILE.rcache")]
    pub output: PathBuf,
    /// Continue from this cache file instead of starting empty: its unfinished
    /// fill of this view, or its records when extending them for another view.
    #[arg(long, value_name = "FILE.rcache")]
    pub cache_in: Option<PathBuf>,
    /// Run at most K further overture passes (0: only the band pilot); the file
    /// then records the unfinished fill.
    #[arg(long, value_name = "K", conflicts_with = "share")]
    pub passes: Option<usize>,
    /// Distributed filling: run the next overture pass over the I-th of N runs of
    /// its 16×16 tiles only, and write those records as a part file for
    /// `radcache cache merge` (needs --cache-in).
    #[arg(long, value_name = "I/N")]
    pub share: Option<String>,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Write fill statistics as JSON.
    #[arg(long, value_name = "STATS.json")]
    pub stats_json: Option<PathBuf>,
    /// No progress bar, notes or summary on stderr (warnings still print).
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The image under test (EXR).
    pub test: PathBuf,
    /// The reference image (EXR).
    pub reference: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the per-pixel LDR-FLIP error as a heat map (PNG, FLIP's magma colour map).
    #[arg(long, value_name = "OUT.png", conflicts_with = "frames")]
    pub heatmap: Option<PathBuf>,
    /// Compare sequences: TEST and REFERENCE name frames by a run of `#`; prints
    /// each frame's relMSE, and the flicker (frame-to-frame change the reference
    /// lacks) at full resolution and over 8 × 8 blocks.
    #[arg(long, value_name = "FIRST..LAST")]
    pub frames: Option<String>,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scene file (default: scenes/cbox_glossy/cbox.gltf here, else the repository's).
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Instead: radcache (`render` in a child process, whole process timed)
    /// and Mitsuba 3 (`render_mitsuba.py` of the reference tools) on the same
    /// scene side by side, and the ratio of their samples per second. XML is
    /// the scene's Mitsuba twin (default: the reference's for the default
    /// scene); `commands/bench_mitsuba.rs`.
    #[arg(long, value_name = "XML", num_args = 0..=1)]
    pub against_mitsuba: Option<Option<PathBuf>>,
    /// Also write the kernel benchmark's rays and the world-space triangles to
    /// DIR as raw little-endian f32 (`benches/embree/` traces the same rays
    /// with Embree).
    #[arg(long, value_name = "DIR")]
    pub dump_rays: Option<PathBuf>,
    /// Instead: the large-scene table (generated instanced sphere grids, each
    /// rendered in a child process; `commands/bench_scaling.rs`).
    #[arg(long)]
    pub scaling: bool,
    /// With `--scaling`: also a 16.8 M-triangle unique mesh (writes ≈ 400 MB).
    #[arg(long, requires = "scaling")]
    pub unique: bool,
    /// With `--scaling`: write the scenes into DIR and keep them (default: a
    /// temporary folder, removed afterwards).
    #[arg(long, value_name = "DIR", requires = "scaling")]
    pub scaling_dir: Option<PathBuf>,
}

/// `--instancing` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum InstancingArg {
    Auto,
    On,
    Off,
}

impl From<InstancingArg> for crate::scene::Instancing {
    fn from(a: InstancingArg) -> Self {
        match a {
            InstancingArg::Auto => crate::scene::Instancing::Auto,
            InstancingArg::On => crate::scene::Instancing::Always,
            InstancingArg::Off => crate::scene::Instancing::Never,
        }
    }
}

/// `on` / `off` switches.
/// `--env`: an environment named on the command line.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvArg {
    /// `none`: no environment at all.
    None,
    /// `uniform:R,G,B` (or `uniform:V`): radiance from every direction.
    Uniform([f32; 3]),
    /// An equirectangular EXR map (a path; `./none` for a file named `none`).
    File(PathBuf),
    /// `sunsky[:KEY=VALUE,…]`: the Hosek–Wilkie sun and sky (the spec, checked).
    SunSky(String),
}

impl std::fmt::Display for EnvArg {
    /// The argument as given (forwarded to child processes).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvArg::None => write!(f, "none"),
            EnvArg::Uniform([r, g, b]) => write!(f, "uniform:{r},{g},{b}"),
            EnvArg::File(p) => write!(f, "{}", p.display()),
            EnvArg::SunSky(spec) => write!(f, "sunsky:{spec}"),
        }
    }
}

fn parse_env(s: &str) -> Result<EnvArg, String> {
    if s == "none" {
        return Ok(EnvArg::None);
    }
    if let Some(rest) = s.strip_prefix("uniform:") {
        let values = rest
            .split(',')
            .map(|v| v.trim().parse::<f32>())
            .collect::<Result<Vec<f32>, _>>()
            .map_err(|_| format!("`{rest}`: expected uniform:V or uniform:R,G,B (numbers)"))?;
        let rgb = match values[..] {
            [v] => [v; 3],
            [r, g, b] => [r, g, b],
            _ => {
                return Err(format!(
                    "`{rest}`: expected 1 or 3 values, got {}",
                    values.len()
                ))
            }
        };
        if rgb.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(format!("`{rest}`: radiance must be finite and ≥ 0"));
        }
        return Ok(EnvArg::Uniform(rgb));
    }
    if let Some(spec) = s.strip_prefix("sunsky:").or((s == "sunsky").then_some("")) {
        SunSkySpec::parse(spec)?.build()?;
        return Ok(EnvArg::SunSky(spec.to_string()));
    }
    if s.is_empty() {
        return Err("expected none, uniform:R,G,B, sunsky:… or an EXR file".into());
    }
    Ok(EnvArg::File(PathBuf::from(s)))
}

fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("expected `on` or `off`, got `{s}`")),
    }
}

/// A share in [0, 1].
fn parse_share(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a share from 0 to 1, got `{s}`")),
    }
}
