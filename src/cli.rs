//! Command-line definitions (clap); defaults come from [`crate::settings`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::integrators::IntegratorKind;
use crate::settings;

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
    /// Folder of third-party data (measured BRDFs, glTF samples); never committed.
    #[arg(long, global = true, env = "RADCACHE_DATA", value_name = "DIR")]
    pub data: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to EXR (and optionally a PNG preview and stats JSON).
    Render(RenderArgs),
    /// Compare a test EXR against a reference EXR: RMSE, relMSE, mean luminance, FLIP.
    Compare(CompareArgs),
    /// Measure ray and path-sample throughput on a scene.
    Bench(BenchArgs),
    /// Hemispherical harmonics: accuracy report and micro-benchmarks.
    #[command(subcommand)]
    Hsh(HshCommand),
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
    /// ns per basis evaluation, gather projection and record rotation (JSON).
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
    /// Index of the glTF perspective camera to render (default: the first; a
    /// camera framing the scene when there is none).
    #[arg(long)]
    pub camera: Option<usize>,
    /// Equirectangular environment map (EXR) lighting the scene, importance-sampled.
    #[arg(long, value_name = "FILE.exr")]
    pub env: Option<PathBuf>,
    /// Allow glTF buffer and image URIs outside the scene's folder.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Irradiance-cache quality κ (larger: smaller record radii, more records).
    #[arg(long, value_name = "κ", default_value_t = settings::DEFAULT_CACHE_QUALITY)]
    pub quality: f32,
    /// Irradiance-cache error metric.
    #[arg(long, value_enum, default_value_t = settings::CacheMetric::TabellionLamorlette)]
    pub cache_metric: settings::CacheMetric,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (.gltf or .glb).
    pub scene: PathBuf,
    /// Output EXR (linear RGB, f32).
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: PathBuf,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Also write a tone-mapped sRGB PNG preview.
    #[arg(long, value_name = "PREVIEW.png")]
    pub png: Option<PathBuf>,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write render statistics as JSON.
    #[arg(long, value_name = "STATS.json")]
    pub stats_json: Option<PathBuf>,
    /// Irradiance cache: write the record-placement view (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub debug_records: Option<PathBuf>,
    /// No progress bar and no summary on stderr.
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
    /// Write a false-colour error heat map (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub heatmap: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scene file (default: the repository's scenes/cbox_glossy/cbox.gltf).
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Repetitions of each measurement (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}
