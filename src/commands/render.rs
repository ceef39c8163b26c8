//! `radcache render`: one render of a scene to EXR, with the optional PNG
//! preview, record-placement view and stats JSON, each written atomically,
//! then (unless `--quiet`) a summary on stderr: integrator, resolution, spp,
//! time, and the files written.

use std::time::Instant;

use serde_json::json;

use super::prepare::{prepare, Prepared};
use super::{check_output, write_json};
use crate::cache::debug::record_view;
use crate::cli::RenderArgs;
use crate::error::Error;
use crate::image_io;
use crate::integrators::render_with_report;
use crate::scene;

/// Render `args.scene` to `args.output` (and the optional outputs); unless
/// `--quiet`, end with a two-line summary on stderr.
pub fn run(args: &RenderArgs) -> Result<(), Error> {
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

    let (out, cache_report) = render_with_report(scene, camera, settings, !args.quiet);

    // Outputs: EXR, then the optional preview and stats; each written atomically.
    image_io::write_exr(&args.output, &out.image)?;
    if let Some(p) = &args.png {
        image_io::write_png_preview(p, &out.image, args.exposure)?;
    }
    if let Some(p) = &args.debug_records {
        let marks = cache_report.as_ref().map(|r| r.marks()).unwrap_or_default();
        let rgb = record_view(&out.image, &marks, args.exposure);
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
        // The summary: what was rendered, how long it took, what was written.
        eprintln!(
            "{}: {}, {}x{}, {} spp, {:.2} s total (render {:.2} s, {:.2} M samples/s)",
            args.scene.display(),
            settings.integrator.name(),
            settings.width,
            settings.height,
            settings.spp,
            seconds,
            out.seconds,
            c.samples as f64 / out.seconds.max(1e-9) * 1e-6,
        );
        eprintln!("  wrote {}", written(args).join(", "));
    }
    Ok(())
}

/// The files a successful render has written, each with what it is.
fn written(args: &RenderArgs) -> Vec<String> {
    let optional = [
        (&args.png, "preview"),
        (&args.debug_records, "record view"),
        (&args.stats_json, "stats"),
    ];
    std::iter::once(args.output.display().to_string())
        .chain(
            optional.iter().filter_map(|(path, what)| {
                path.as_ref().map(|p| format!("{} ({what})", p.display()))
            }),
        )
        .collect()
}
