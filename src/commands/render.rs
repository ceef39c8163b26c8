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
use crate::integrators::{cache_file, render_with_report, CacheReport};
use crate::scene;
use crate::settings::PixelWindow;

/// Render `args.scene` to `args.output` (and the optional outputs), or the
/// frames of `--frames` (`sequence.rs`); unless `--quiet`, end with a
/// two-line summary on stderr.
pub fn run(args: &RenderArgs) -> Result<(), Error> {
    if let Some(address) = &args.tev {
        crate::display::connect(address).map_err(Error::Usage)?;
    }
    match &args.frames {
        Some(spec) => super::sequence::run(args, spec),
        None => render_one(args, false, None).map(|_| ()),
    }
}

/// What a temporal sequence carries from one frame's render to the next
/// (`sequence.rs`, `cache/temporal.rs`).
pub struct Carry {
    pub refresh: f32,
    state: Option<Carried>,
}

/// The previous frame's cache and what decides how the next frame reuses it.
struct Carried {
    appearance: String,
    triangles: Vec<[glam::Vec3; 3]>,
    view: crate::cache::file::View,
    input: cache_file::CacheInput,
}

impl Carry {
    pub fn new(refresh: f32) -> Carry {
        Carry {
            refresh,
            state: None,
        }
    }
}

/// The scene's triangles as vertex triples (the motion test's input).
fn triangles(scene: &scene::Scene) -> Vec<[glam::Vec3; 3]> {
    (0..scene.triangle_count() as u32)
        .map(|t| scene.world_triangle(t))
        .collect()
}

/// What frame `scene` starts from given the carry: the previous frame's
/// cache when its appearance (everything but the vertex positions) is this
/// frame's and it is this integrator's, refreshed for the motion since
/// (`cache/temporal.rs`), else a fresh cache; and the temporal step (a
/// fresh cache keeps its records' cells from its first frame on).
pub fn from_carry(
    carry: &mut Carry,
    scene: &scene::Scene,
    camera: &scene::camera::PerspectiveCamera,
    settings: &crate::settings::RenderSettings,
) -> (
    Option<cache_file::CacheInput>,
    Option<crate::integrators::TemporalStep>,
) {
    use crate::integrators::TemporalStep;
    let radiance = settings.integrator == crate::settings::IntegratorKind::RadianceCache;
    let fresh = TemporalStep {
        motion: None,
        refresh: carry.refresh,
        same_view: false,
    };
    let Some(state) = carry.state.take() else {
        return (None, Some(fresh));
    };
    if state.appearance != crate::scene::fingerprint::appearance_hash(scene)
        || state.triangles.len() != scene.triangle_count()
    {
        return (None, Some(fresh));
    }
    let same_kind = matches!(
        (&state.input, radiance),
        (cache_file::CacheInput::Radiance(_), true)
            | (cache_file::CacheInput::Irradiance(..), false)
    );
    if !same_kind {
        return (None, Some(fresh));
    }
    let now = triangles(scene);
    let step = TemporalStep {
        motion: crate::cache::temporal::Motion::between(&state.triangles, &now),
        refresh: carry.refresh,
        same_view: state.view == cache_file::view_of(camera, settings),
    };
    (Some(state.input), Some(step))
}

/// Keep this frame's cache (taken out of its report) for the next frame.
pub fn into_carry(
    carry: &mut Carry,
    report: CacheReport,
    scene: &scene::Scene,
    camera: &scene::camera::PerspectiveCamera,
    settings: &crate::settings::RenderSettings,
) {
    use crate::integrators::radiance_cache::RadianceInput;
    let input = match report {
        CacheReport::Irradiance(r) => cache_file::CacheInput::Irradiance(r.cache, r.fill_rays),
        CacheReport::Radiance(r) => {
            let r = *r;
            cache_file::CacheInput::Radiance(RadianceInput {
                vertex_samples: Some(r.materials.iter().map(|(_, m)| m.vertex_samples).collect()),
                cache: r.cache,
                materials: r.shading,
                bake_seconds: 0.0,
                fill_rays: r.fill_rays,
            })
        }
    };
    carry.state = Some(Carried {
        appearance: crate::scene::fingerprint::appearance_hash(scene),
        triangles: triangles(scene),
        view: cache_file::view_of(camera, settings),
        input,
    });
}

/// One still: the render, its outputs and its stats (also returned);
/// `require_animation`: refuse a scene without animations before rendering;
/// `carry`: a frame of a temporal sequence (the cache comes from and goes
/// to it).
pub fn render_one(
    args: &RenderArgs,
    require_animation: bool,
    mut carry: Option<&mut Carry>,
) -> Result<serde_json::Value, Error> {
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
    if let Some(p) = &args.cache_out {
        check_output(p, "rcache")?;
    }
    let cached = args.cache_in.is_some() || args.cache_out.is_some() || carry.is_some();
    if cached && cache_file::kind_of(args.options.integrator).is_none() {
        return Err(Error::Usage(
            "--cache-in / --cache-out need a cache integrator (--integrator radiance-cache or irradiance-cache)".into(),
        ));
    }
    if !args.exposure.is_finite() {
        return Err(Error::Usage(format!(
            "--exposure {}: must be finite",
            args.exposure
        )));
    }
    // Spec syntax before the scene loads; the image bounds once its size is known.
    let crop = args
        .crop
        .as_deref()
        .map(PixelWindow::parse_crop)
        .transpose()
        .map_err(Error::Usage)?;
    let tile = args
        .tile
        .as_deref()
        .map(PixelWindow::parse_tile)
        .transpose()
        .map_err(Error::Usage)?;
    let total = Instant::now();
    let mut prepared = prepare(&args.scene, &args.options)?;
    let (w, h) = (prepared.settings.width, prepared.settings.height);
    prepared.settings.crop = match tile {
        Some((i, n)) => Some(PixelWindow::tile(i, n, w, h).map_err(Error::Usage)?),
        None => crop,
    };
    prepared.settings.validate().map_err(Error::Usage)?;
    let is_cache = cache_file::kind_of(prepared.settings.integrator).is_some();
    let image_name = args
        .output
        .file_name()
        .unwrap_or_default()
        .to_string_lossy();
    crate::display::begin(&image_name, w, h, is_cache);
    let Prepared {
        scene,
        settings,
        camera,
        load_seconds,
    } = &prepared;
    if require_animation && scene.animation.count == 0 {
        return Err(Error::File {
            path: args.scene.clone(),
            message: "has no animations: --frames needs one (render a still without --frames)"
                .into(),
        });
    }
    if !args.quiet {
        for feature in &scene.unsupported {
            eprintln!("warning: {}: {feature}", args.scene.display());
        }
        eprintln!("{}", scene.lighting);
    }

    let loaded = match &args.cache_in {
        Some(path) => Some(cache_file::load(path, scene, camera, settings)?),
        None => None,
    };
    let loaded_stats = loaded
        .as_ref()
        .map(|l| (l.records, l.passes_done, l.seconds));
    let passes_done = loaded.as_ref().map_or(0, |l| l.passes_done);
    let plan = cache_file::plan(settings, passes_done, cache_file::FillScope::Complete)
        .map_err(Error::Usage)?;
    let (previous, mut input) = match loaded {
        Some(l) => (Some(l.meta), Some(l.input)),
        None => (None, None),
    };
    let mut temporal = None;
    let mut carried = false;
    if let Some(c) = carry.as_deref_mut() {
        (input, temporal) = from_carry(c, scene, camera, settings);
        carried = input.is_some();
    }
    let (out, mut cache_report) = if cached {
        let (out, report) = cache_file::run_cached(
            scene,
            camera,
            settings,
            !args.quiet,
            input,
            &plan,
            true,
            temporal,
        );
        (
            out.ok_or_else(|| Error::Usage("the final pass did not run".into()))?,
            Some(report),
        )
    } else {
        render_with_report(scene, camera, settings, !args.quiet)
    };

    // Outputs: EXR, then the optional preview and stats; each written atomically.
    let window = out.window;
    image_io::write_exr_window(&args.output, &out.image, (window.x0, window.y0), (w, h))?;
    if let Some(p) = &args.png {
        image_io::write_png_preview(p, &out.image, args.exposure)?;
    }
    if args.debug_records.is_some() || (is_cache && crate::display::active()) {
        let marks = cache_report.as_ref().map(|r| r.marks()).unwrap_or_default();
        let rgb = record_view(&out.image, &marks, args.exposure);
        let (iw, ih) = (out.image.width, out.image.height);
        crate::display::overlay(window.x0, window.y0, iw, ih, &rgb);
        if let Some(p) = &args.debug_records {
            image_io::write_png_rgb8(p, iw, ih, &rgb)?;
        }
    }
    let c = &out.counters;
    if c.nonfinite_samples > 0 {
        eprintln!(
            "warning: {} of {} path samples were NaN/Inf and were dropped (counted as zero)",
            c.nonfinite_samples, c.samples
        );
    }
    let seconds = total.elapsed().as_secs_f64();
    let memory = scene.memory();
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
        "triangles": scene.triangle_count(),
        "stored_triangles": memory.stored_triangles,
        "instances": scene.instances.len(),
        "memory": {
            "geometry_bytes": memory.geometry,
            "bvh_bytes": memory.bvh,
            "texture_bytes": memory.textures,
            "geometry_and_bvh_bytes_per_stored_triangle":
                (memory.geometry + memory.bvh) as f64 / memory.stored_triangles.max(1) as f64,
            "peak_rss_bytes": crate::stats::peak_rss_bytes(),
        },
        "degenerate_triangles_skipped": scene.load_stats.degenerate_triangles_skipped,
        "lights": scene.lights.lights.len(),
        "lighting": scene.lighting.to_string(),
        "default_environment": scene.default_environment,
        "unsupported": scene.unsupported,
        "mean_luminance": out.image.mean_luminance(),
    });
    if let (Some(crop), Some(map)) = (settings.crop, stats.as_object_mut()) {
        map.insert("crop".into(), json!([crop.x0, crop.y0, crop.x1, crop.y1]));
    }
    if let (Some(report), Some(map)) = (&cache_report, stats.as_object_mut()) {
        if let serde_json::Value::Object(cache_stats) = report.to_json() {
            map.extend(cache_stats);
        }
        map.insert("quality".into(), json!(settings.cache.quality));
    }
    if let (Some(map), Some((records, complete, seconds))) = (stats.as_object_mut(), loaded_stats) {
        map.insert("cache_in_records".into(), json!(records));
        map.insert("cache_in_passes_done".into(), json!(complete));
        map.insert("seconds_cache_load".into(), json!(seconds));
    }
    if let (Some(path), Some(report)) = (&args.cache_out, &mut cache_report) {
        let start = Instant::now();
        let file = cache_file::file_of(
            report,
            scene,
            camera,
            settings,
            previous.as_ref(),
            &plan,
            "",
        );
        crate::cache::file::write(path, &file)?;
        if let Some(map) = stats.as_object_mut() {
            map.insert(
                "seconds_cache_write".into(),
                json!(start.elapsed().as_secs_f64()),
            );
        }
    }
    if let (Some(map), Some(_)) = (stats.as_object_mut(), &carry) {
        map.insert("temporal_carried".into(), json!(carried));
    }
    if let (Some(c), Some(report)) = (carry, cache_report) {
        into_carry(c, report, scene, camera, settings);
    }
    if let Some(p) = &args.stats_json {
        write_json(p, &stats)?;
    }
    if !args.quiet {
        // The summary: what was rendered, how long it took, what was written.
        let crop = settings
            .crop
            .map(|c| format!(" (crop {c})"))
            .unwrap_or_default();
        eprintln!(
            "{}: {}, {}x{}{crop}, {} spp, {:.2} s total (render {:.2} s, {:.2} M samples/s)",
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
    Ok(stats)
}

/// The files a successful render has written, each with what it is.
fn written(args: &RenderArgs) -> Vec<String> {
    let optional = [
        (&args.png, "preview"),
        (&args.debug_records, "record view"),
        (&args.stats_json, "stats"),
        (&args.cache_out, "cache"),
    ];
    std::iter::once(args.output.display().to_string())
        .chain(
            optional.iter().filter_map(|(path, what)| {
                path.as_ref().map(|p| format!("{} ({what})", p.display()))
            }),
        )
        .collect()
}
