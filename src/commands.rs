//! The commands behind the CLI: each parses nothing (clap did), validates its
//! inputs before doing expensive work, and returns a crate [`Error`] that names
//! the file and the cause.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::cli::{Cli, Command, CompareArgs, HshCommand, RenderArgs, RenderOptions};
use crate::compare;
use crate::error::Error;
use crate::image_io::{self, atomic_write};
use crate::integrators::render_with_report;
use crate::lights::environment::EnvironmentMap;
use crate::lights::Environment;
use crate::scene::{self, Scene, SceneOptions};
use crate::settings::RenderSettings;

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Render(args) => render_command(&args),
        Command::Compare(args) => compare_command(&args),
        Command::Bench(args) => crate::bench::bench_command(&args),
        Command::Hsh(HshCommand::Accuracy { bands, json }) => {
            let report =
                crate::hsh::accuracy_report(bands).map_err(|e| Error::Usage(e.to_string()))?;
            if json {
                println!("{}", report.to_json());
            } else {
                println!("{report}");
            }
            Ok(())
        }
        Command::Hsh(HshCommand::Bench) => {
            println!("{:#}", crate::hsh::benchmark());
            Ok(())
        }
    }
}

/// Refuse an output path whose extension is wrong or whose folder does not exist,
/// before any rendering time is spent.
fn check_output(path: &Path, extension: &str) -> Result<(), Error> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(extension));
    if !ok {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: format!("output must be a .{extension} file"),
        });
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: "the output folder does not exist".into(),
        });
    }
    Ok(())
}

/// A loaded scene plus the settings and camera resolved for it.
pub struct Prepared {
    pub scene: Scene,
    pub settings: RenderSettings,
    pub camera: crate::camera::PerspectiveCamera,
    pub load_seconds: f64,
}

/// Load the scene (and environment) and resolve the settings the options name.
pub fn prepare(scene_path: &Path, options: &RenderOptions) -> Result<Prepared, Error> {
    // Cheap option checks first (resolution, spp, depth, threads).
    let provisional = RenderSettings {
        width: options.width,
        height: options.height.unwrap_or(options.width),
        spp: options.spp,
        seed: options.seed,
        max_depth: options.max_depth,
        integrator: options.integrator,
        threads: options.threads,
        cache: crate::settings::CacheSettings {
            quality: options.quality,
            metric: options.cache_metric,
            ..crate::settings::CacheSettings::default()
        },
        ..RenderSettings::default()
    };
    provisional.validate().map_err(Error::Usage)?;

    let start = Instant::now();
    let environment = match &options.env {
        Some(path) => Some(Environment::Map(EnvironmentMap::new(image_io::read_exr(
            path,
        )?))),
        None => None,
    };
    let scene = scene::load(
        scene_path,
        &SceneOptions {
            allow_external_uris: options.allow_external_uris,
        },
        environment,
    )?;
    let load_seconds = start.elapsed().as_secs_f64();

    // Height from the camera's aspect ratio when not given.
    let mut settings = provisional;
    if options.height.is_none() {
        let camera = options
            .camera
            .and_then(|i| scene.cameras.get(i))
            .or(scene.cameras.first());
        if let Some(aspect) = camera
            .and_then(|c| c.aspect_ratio)
            .filter(|a| a.is_finite() && *a > 0.0)
        {
            settings.height = ((options.width as f32 / aspect).round() as usize).max(1);
        }
        settings.validate().map_err(Error::Usage)?;
    }
    let camera = scene.camera(options.camera, settings.width, settings.height)?;
    Ok(Prepared {
        scene,
        settings,
        camera,
        load_seconds,
    })
}

fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Error> {
    atomic_write(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    Ok(())
}

fn render_command(args: &RenderArgs) -> Result<(), Error> {
    check_output(&args.output, "exr")?;
    if let Some(p) = &args.png {
        check_output(p, "png")?;
    }
    if let Some(p) = &args.stats_json {
        check_output(p, "json")?;
    }
    if let Some(p) = &args.debug_records {
        check_output(p, "png")?;
    }
    if !args.exposure.is_finite() {
        return Err(Error::Usage(format!(
            "--exposure {}: must be finite",
            args.exposure
        )));
    }
    let total = Instant::now();
    let prepared = prepare(&args.scene, &args.options)?;
    let Prepared {
        scene,
        settings,
        camera,
        load_seconds,
    } = &prepared;
    if scene.default_environment && !args.quiet {
        eprintln!(
            "note: {} has no lights; lighting it with a uniform white environment (radiance {})",
            args.scene.display(),
            scene::DEFAULT_ENVIRONMENT_RADIANCE
        );
    }
    for m in scene.materials.iter().filter(|m| m.brdf_override.is_some()) {
        eprintln!(
            "warning: material '{}' asks for BRDF library entry '{}'; the BRDF library is not built yet, rendering its glTF material",
            m.name,
            m.brdf_override.as_deref().unwrap_or_default()
        );
    }

    let (out, cache_report) = render_with_report(scene, camera, settings, !args.quiet);

    // Outputs: EXR, then the optional preview and stats; each written atomically.
    image_io::write_exr(&args.output, &out.image)?;
    if let Some(p) = &args.png {
        image_io::write_png_preview(p, &out.image, args.exposure)?;
    }
    if let Some(p) = &args.debug_records {
        let records = cache_report
            .as_ref()
            .map(|r| r.cache.records.as_slice())
            .unwrap_or_default();
        let rgb = crate::cache::debug::record_view(&out.image, records, args.exposure);
        image_io::write_png_rgb8(p, out.image.width, out.image.height, &rgb)?;
    }
    let c = &out.counters;
    if c.nonfinite_samples > 0 {
        eprintln!(
            "warning: {} of {} path samples were NaN/Inf and were dropped (counted as zero)",
            c.nonfinite_samples, c.samples
        );
    }
    let seconds = total.elapsed().as_secs_f64();
    let mut stats = json!({
        "scene": args.scene.display().to_string(),
        "integrator": settings.integrator.name(),
        "width": settings.width,
        "height": settings.height,
        "samples_per_pixel": settings.spp,
        "max_depth": settings.max_depth,
        "seed": settings.seed,
        "threads": out.threads,
        "seconds": seconds,
        "seconds_load": load_seconds,
        "seconds_bvh": scene.bvh_seconds,
        "seconds_render": out.seconds,
        "rays": c.rays,
        "camera_rays": c.camera_rays,
        "shadow_rays": c.shadow_rays,
        "samples": c.samples,
        "samples_per_second": c.samples as f64 / out.seconds.max(1e-9),
        "rays_per_second": (c.rays + c.shadow_rays) as f64 / out.seconds.max(1e-9),
        "nonfinite_samples": c.nonfinite_samples,
        "russian_roulette_kills": c.russian_roulette_kills,
        "records": 0,
        "triangles": scene.mesh.indices.len(),
        "degenerate_triangles_skipped": scene.load_stats.degenerate_triangles_skipped,
        "lights": scene.lights.lights.len(),
        "mean_luminance": out.image.mean_luminance(),
    });
    if let (Some(report), Some(map)) = (&cache_report, stats.as_object_mut()) {
        if let serde_json::Value::Object(cache_stats) = report.to_json() {
            map.extend(cache_stats);
        }
        map.insert("quality".into(), json!(settings.cache.quality));
    }
    if let Some(p) = &args.stats_json {
        write_json(p, &stats)?;
    }
    if !args.quiet {
        eprintln!(
            "{}: {}x{} {} spp in {:.2} s ({:.2} M samples/s, {:.2} M rays/s) -> {}",
            args.scene.display(),
            settings.width,
            settings.height,
            settings.spp,
            out.seconds,
            c.samples as f64 / out.seconds.max(1e-9) * 1e-6,
            (c.rays + c.shadow_rays) as f64 / out.seconds.max(1e-9) * 1e-6,
            args.output.display()
        );
    }
    Ok(())
}

fn compare_command(args: &CompareArgs) -> Result<(), Error> {
    if let Some(p) = &args.heatmap {
        check_output(p, "png")?;
    }
    let test = image_io::read_exr(&args.test)?;
    let reference = image_io::read_exr(&args.reference)?;
    let metrics = compare::compare(&test, &reference)
        .map_err(|e| Error::compare(&args.test, &args.reference, e))?;
    if let Some(p) = &args.heatmap {
        let (w, h, rgb) = compare::heatmap(&test, &reference)
            .map_err(|e| Error::compare(&args.test, &args.reference, e))?;
        image_io::write_png_rgb8(p, w, h, &rgb)?;
    }
    if args.json {
        println!("{}", metrics.to_json());
    } else {
        println!(
            "{} vs {}\n{metrics}",
            args.test.display(),
            args.reference.display()
        );
    }
    Ok(())
}

/// The repository's default scene (README quick start, `bench` default).
pub fn default_scene_path() -> PathBuf {
    let local = PathBuf::from("scenes/cbox_glossy/cbox.gltf");
    if local.exists() {
        return local;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_glossy/cbox.gltf")
}
