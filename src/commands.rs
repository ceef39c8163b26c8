//! The commands behind the CLI: each parses nothing (clap did), validates its
//! inputs before doing expensive work, and returns a crate [`Error`] that names
//! the file and the cause.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::color::Rgb;

use crate::cli::{BrdfCommand, Cli, Command, CompareArgs, HshCommand, RenderArgs, RenderOptions};
use crate::compare;
use crate::error::Error;
use crate::image_io::{self, atomic_write};
use crate::integrators::render_with_report;
use crate::lights::environment::EnvironmentMap;
use crate::lights::Environment;
use crate::scene::{self, LibraryLocation, Scene, SceneOptions};
use crate::settings::RenderSettings;

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), Error> {
    // The global --brdfs / --data reach scene loading through the render options.
    let location = LibraryLocation {
        brdfs: cli.global.brdfs.clone(),
        data: cli.global.data.clone(),
    };
    match cli.command {
        Command::Render(mut args) => {
            args.options.library = location;
            render_command(&args)
        }
        Command::Compare(args) => compare_command(&args),
        Command::Validate(mut args) => {
            args.options.library = location;
            validate_command(&args)
        }
        Command::Bench(mut args) => {
            args.options.library = location;
            crate::bench::bench_command(&args)
        }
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
        Command::Brdf(command) => brdf_command(&command, &location),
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
    // `--gather M`: M strata in θ, 3M in φ; else the cache's default.
    let strata = |default: u32, per_m: u32| options.gather.map_or(default, |m| per_m * m);
    let provisional = RenderSettings {
        width: options.width,
        height: options.height.unwrap_or(options.width),
        spp: options.spp,
        seed: options.seed,
        max_depth: options.max_depth,
        integrator: options.integrator,
        threads: options.threads,
        emitter_samples: options.emitter_samples,
        cache: crate::settings::CacheSettings {
            quality: options.quality,
            metric: options.cache_metric,
            min_radius_pixels: options.min_radius_pixels,
            max_radius_pixels: options.max_radius_pixels,
            max_angle_degrees: options
                .max_angle
                .unwrap_or(crate::settings::DEFAULT_CACHE_MAX_ANGLE_DEGREES),
            gather_theta: strata(crate::settings::DEFAULT_CACHE_GATHER_THETA, 1),
            gather_phi: strata(crate::settings::DEFAULT_CACHE_GATHER_PHI, 3),
            ..crate::settings::CacheSettings::default()
        },
        radiance: crate::settings::RadianceSettings {
            bands: options.bands,
            tolerance: options.tolerance,
            rotation: options.rotation,
            vertex_samples: options.vertex_samples,
            pilot: options.pilot,
            max_angle_degrees: options
                .max_angle
                .unwrap_or(crate::settings::DEFAULT_RADIANCE_MAX_ANGLE_DEGREES),
            gather_theta: strata(crate::settings::DEFAULT_RADIANCE_GATHER_THETA, 1),
            gather_phi: strata(crate::settings::DEFAULT_RADIANCE_GATHER_PHI, 3),
            ..crate::settings::RadianceSettings::default()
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
            library: options.library.clone(),
            // Only the radiance cache reads the bound materials' HSH tables.
            load_tables: matches!(
                options.integrator,
                crate::integrators::IntegratorKind::RadianceCache
            ),
        },
        environment,
    )?;
    let load_seconds = start.elapsed().as_secs_f64();

    // Height from the camera's aspect ratio when not given.
    let mut settings = provisional;
    if options.height.is_none() {
        let camera = options
            .camera
            .or(scene.default_camera)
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

    let (out, cache_report) = render_with_report(scene, camera, settings, !args.quiet);

    // Outputs: EXR, then the optional preview and stats; each written atomically.
    image_io::write_exr(&args.output, &out.image)?;
    if let Some(p) = &args.png {
        image_io::write_png_preview(p, &out.image, args.exposure)?;
    }
    if let Some(p) = &args.debug_records {
        let marks = cache_report.as_ref().map(|r| r.marks()).unwrap_or_default();
        let rgb = crate::cache::debug::record_view(&out.image, &marks, args.exposure);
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

// ---------------------------------------------------------------- BRDF library

use crate::brdf::hsh_table::BandReport;
use crate::brdf::library::{self as brdf_library, Entry, Library, LibraryError};

/// θo of `brdf show`'s albedo table, degrees.
const ALBEDO_THETA_O: [u32; 9] = [0, 10, 20, 30, 40, 50, 60, 70, 80];
/// `brdf show`: n × n stratified BRDF samples per θo.
const ALBEDO_SAMPLES: u32 = 256;

fn library_error(e: LibraryError) -> Error {
    Error::Usage(e.to_string())
}

fn open_library(location: &LibraryLocation) -> Result<Library, Error> {
    Library::open(
        &brdf_library::resolve_library_dir(location.brdfs.as_deref()),
        &brdf_library::resolve_data_dir(location.data.as_deref()),
    )
    .map_err(library_error)
}

fn brdf_command(command: &BrdfCommand, location: &LibraryLocation) -> Result<(), Error> {
    match command {
        BrdfCommand::List { json } => brdf_list(&open_library(location)?, *json),
        BrdfCommand::Show { name, json } => brdf_show(&open_library(location)?, name, *json),
        BrdfCommand::Bake { name, all, bands } => brdf_bake(
            &open_library(location)?,
            name.as_deref(),
            *all,
            bands.map(usize::from),
        ),
        BrdfCommand::Plot { name, output } => brdf_plot(&open_library(location)?, name, output),
        BrdfCommand::Add { file, name } => brdf_add(location, file, name.as_deref()),
    }
}

/// "6 bands, 3.2 %" or "not cacheable (10 bands: 23 %)".
fn bands_summary(report: &BandReport, bands: Option<usize>) -> (String, String) {
    match bands {
        Some(n) => (n.to_string(), format!("{:.2} %", 100.0 * report.error(n))),
        None => (
            "not cacheable".into(),
            format!("{:.2} % at 10", 100.0 * report.error(10)),
        ),
    }
}

fn brdf_list(library: &Library, json: bool) -> Result<(), Error> {
    let mut rows = Vec::new();
    for entry in library.entries() {
        let row = match library.band_report(entry) {
            Ok((report, bands, baked)) => json!({
                "name": entry.name(),
                "model": entry.model().name(),
                "bands": bands,
                "cacheable": bands.is_some(),
                "error": bands.map_or(report.error(10), |n| report.error(n)),
                "tolerance": report.tolerance,
                "baked": baked,
            }),
            Err(e) => json!({
                "name": entry.name(),
                "model": entry.model().name(),
                "problem": e.to_string(),
            }),
        };
        rows.push(row);
    }
    if json {
        println!("{}", serde_json::Value::Array(rows));
        return Ok(());
    }
    println!(
        "{:<28} {:<18} {:>14} {:>14}  table",
        "name", "model", "bands", "error"
    );
    for row in &rows {
        let name = row["name"].as_str().unwrap_or_default();
        let model = row["model"].as_str().unwrap_or_default();
        if let Some(problem) = row["problem"].as_str() {
            println!("{name:<28} {model:<18} unavailable: {problem}");
            continue;
        }
        let error = 100.0 * row["error"].as_f64().unwrap_or(f64::NAN);
        let (bands, error) = match row["bands"].as_u64() {
            Some(n) => (n.to_string(), format!("{error:.2} %")),
            None => ("not cacheable".to_string(), format!("{error:.1} % @10")),
        };
        let table = if row["baked"].as_bool() == Some(true) {
            "baked"
        } else {
            "not baked"
        };
        println!("{name:<28} {model:<18} {bands:>14} {error:>14}  {table}");
    }
    Ok(())
}

fn parameters_json(entry: &Entry) -> serde_json::Value {
    entry
        .descriptor
        .parameters
        .as_ref()
        .and_then(|p| serde_json::to_value(p).ok())
        .unwrap_or_else(|| json!({}))
}

fn brdf_show(library: &Library, name: &str, json: bool) -> Result<(), Error> {
    let entry = library.entry(name).map_err(library_error)?;
    let brdf = entry.brdf().map_err(library_error)?;
    // Albedo by importance-sampled, stratified Monte Carlo (error stated as 1σ).
    let albedo: Vec<(u32, Rgb, Rgb)> = ALBEDO_THETA_O
        .iter()
        .map(|&t| {
            let (mean, sigma) =
                brdf_library::directional_albedo(&brdf, (t as f32).to_radians(), ALBEDO_SAMPLES);
            (t, mean, sigma)
        })
        .collect();
    let (report, bands, baked) = library.band_report(entry).map_err(library_error)?;
    let method = format!(
        "directional albedo: {0}×{0} stratified samples of the BRDF's own sampling per θo; \
         ± is one standard error",
        ALBEDO_SAMPLES
    );
    if json {
        let value = json!({
            "name": entry.name(),
            "model": entry.model().name(),
            "descriptor": entry.path.display().to_string(),
            "provenance": entry.descriptor.provenance,
            "licence": entry.descriptor.licence,
            "parameters": parameters_json(entry),
            "source": entry.descriptor.source.as_ref().map(|s| json!({
                "file": entry.data_path().map(|p| p.display().to_string()),
                "merl_name": s.merl_name,
                "sha256": s.sha256,
            })),
            "albedo": albedo.iter().map(|(t, m, _)| json!([t, m.x, m.y, m.z])).collect::<Vec<_>>(),
            "albedo_std_error": albedo.iter().map(|(t, _, s)| json!([t, s.x, s.y, s.z])).collect::<Vec<_>>(),
            "albedo_method": method,
            "bands": bands,
            "cacheable": bands.is_some(),
            "tolerance": report.tolerance,
            "projection_error": report.errors.iter().map(|(n, e)| json!([n, e])).collect::<Vec<_>>(),
            "baked": baked,
            "table": library.table_path(entry.name()).display().to_string(),
        });
        println!("{value}");
        return Ok(());
    }
    println!("{} ({})", entry.name(), entry.model().name());
    println!("  descriptor: {}", entry.path.display());
    println!("  provenance: {}", entry.descriptor.provenance);
    println!("  licence:    {}", entry.descriptor.licence);
    if let Some(parameters) = &entry.descriptor.parameters {
        for (key, value) in parameters {
            println!("  {key} = {value}");
        }
    }
    if let (Some(path), Some(sha)) = (entry.data_path(), entry.data_sha256()) {
        println!("  data: {} (sha256 {sha}, verified)", path.display());
    }
    println!("\n  {method}");
    println!("  {:>6} {:>18} {:>18} {:>18}", "θo", "r", "g", "b");
    for (t, m, s) in &albedo {
        println!(
            "  {:>5}° {:>9.4} ± {:<6.4} {:>9.4} ± {:<6.4} {:>9.4} ± {:<6.4}",
            t, m.x, s.x, m.y, s.y, m.z, s.z
        );
    }
    let (chosen, error) = bands_summary(&report, bands);
    println!(
        "\n  HSH projection of f·cos θi (relative L2 error over wi and wo; tolerance {:.1} %): bands {chosen} ({error}){}",
        100.0 * report.tolerance,
        if baked { "" } else { ", table not baked" }
    );
    for (n, e) in &report.errors {
        let mark = if Some(*n) == bands { "  <- chosen" } else { "" };
        println!("  {n:>4} bands {:>9.3} %{mark}", 100.0 * e);
    }
    Ok(())
}

fn brdf_bake(
    library: &Library,
    name: Option<&str>,
    all: bool,
    bands: Option<usize>,
) -> Result<(), Error> {
    let entries: Vec<&Entry> = match (name, all) {
        (Some(name), false) => vec![library.entry(name).map_err(library_error)?],
        _ => library.entries().iter().collect(),
    };
    let mut failures = Vec::new();
    for entry in &entries {
        match library.bake_and_write(entry, bands) {
            Ok(baked) => {
                let (chosen, error) = if baked.cacheable {
                    (
                        format!("{} bands", baked.bands),
                        format!("{:.2} %", 100.0 * baked.report.error(baked.bands)),
                    )
                } else {
                    (
                        "not cacheable".to_string(),
                        format!("{:.1} % at 10 bands", 100.0 * baked.report.error(10)),
                    )
                };
                println!(
                    "{}: {chosen}, error {error}, {} table, {:.1} KiB, {:.2} s -> {}",
                    entry.name(),
                    if baked.table.is_tabulated_in_theta_only() {
                        "isotropic"
                    } else {
                        "anisotropic"
                    },
                    baked.table.size_bytes() as f64 / 1024.0,
                    baked.seconds,
                    library.table_path(entry.name()).display()
                );
            }
            Err(e) if all => {
                eprintln!("warning: {}: not baked: {e}", entry.name());
                failures.push(e.to_string());
            }
            Err(e) => return Err(library_error(e)),
        }
    }
    if let Some(first) = failures.first() {
        return Err(Error::Usage(format!(
            "brdf bake --all: {} of {} entries failed (first: {first})",
            failures.len(),
            entries.len()
        )));
    }
    Ok(())
}

fn brdf_plot(library: &Library, name: &str, output: &Path) -> Result<(), Error> {
    check_output(output, "png")?;
    let entry = library.entry(name).map_err(library_error)?;
    let brdf = entry.brdf().map_err(library_error)?;
    let (table, _) = library.table(entry).map_err(library_error)?;
    let report = table.band_report(entry.tolerance(crate::brdf::hsh_table::DEFAULT_TOLERANCE));
    let title = format!("{}  ({})", entry.name(), entry.model().name());
    let subtitle = format!(
        "PHI_O = 0 PLANE. {} BANDS: L2 ERROR {:.2} %{}",
        table.bands(),
        100.0 * report.error(table.bands()),
        if entry.is_cacheable(&table) {
            ""
        } else {
            " (NOT CACHEABLE)"
        }
    );
    let (w, h, rgb) = brdf_library::plot::plot(&title, &subtitle, &brdf, &table);
    image_io::write_png_rgb8(output, w, h, &rgb)?;
    Ok(())
}

fn brdf_add(location: &LibraryLocation, file: &Path, name: Option<&str>) -> Result<(), Error> {
    use crate::brdf::measured::{MerlBrdf, RglBrdf};
    let dir = brdf_library::resolve_library_dir(location.brdfs.as_deref());
    let data_dir = brdf_library::resolve_data_dir(location.data.as_deref());
    let library = Library::open(&dir, &data_dir).map_err(library_error)?;
    let file_error = |message: String| Error::File {
        path: file.to_path_buf(),
        message,
    };
    // The model from the extension; the file must parse.
    let extension = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (model, description) = match extension.as_deref() {
        Some("bsdf") => {
            let b = RglBrdf::load(file).map_err(|e| Error::Usage(e.to_string()))?;
            ("rgl", b.description().trim().to_string())
        }
        Some("binary") => {
            MerlBrdf::load(file).map_err(|e| Error::Usage(e.to_string()))?;
            ("merl", String::new())
        }
        _ => {
            return Err(file_error(
                "expected an RGL .bsdf or a MERL .binary file".into(),
            ))
        }
    };
    let bytes = std::fs::read(file).map_err(|e| file_error(format!("cannot read: {e}")))?;
    let sha = brdf_library::hex(&brdf_library::sha256(&bytes));
    // The entry name: given, else from the file name.
    let name = match name {
        Some(n) => n.to_string(),
        None => {
            let stem = file
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("entry")
                .to_ascii_lowercase()
                .replace(['_', ' '], "-");
            format!("{model}-{stem}")
        }
    };
    let valid = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
    if !valid {
        return Err(Error::Usage(format!(
            "--name {name:?}: use lower-case letters, digits, '-' and '_'"
        )));
    }
    let descriptor_path = dir.join(format!("{name}.toml"));
    if library.entry(&name).is_ok() || descriptor_path.exists() {
        return Err(Error::File {
            path: descriptor_path,
            message: format!("entry `{name}` already exists"),
        });
    }
    // Data: referenced where it lies inside the data folder, else copied into it.
    let (data_ref, copied) = place_data(file, &data_dir, &bytes)?;
    let text = format!(
        "name = {name:?}\nmodel = {model:?}\nprovenance = {:?}\nlicence = {:?}\n\n[source]\nfile = {:?}\nsha256 = {sha:?}\n",
        format!(
            "Added with `radcache brdf add` from {}{}",
            file.display(),
            if description.is_empty() {
                String::new()
            } else {
                format!(" (\"{description}\")")
            }
        ),
        "unknown: state the data's licence here",
        data_ref,
    );
    atomic_write(&descriptor_path, |w| w.write_all(text.as_bytes()))?;
    // Bake; on failure remove what was written.
    let baked = Library::open(&dir, &data_dir).and_then(|l| {
        let entry = l.entry(&name)?.clone();
        l.bake_and_write(&entry, None)
    });
    match baked {
        Ok(b) => {
            println!(
                "added {name} ({model}): {} -> {}; {}{}",
                data_ref,
                descriptor_path.display(),
                if b.cacheable {
                    format!(
                        "{} bands, error {:.2} %",
                        b.bands,
                        100.0 * b.report.error(b.bands)
                    )
                } else {
                    "not cacheable".to_string()
                },
                if copied {
                    " (data copied into the data folder)"
                } else {
                    ""
                }
            );
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&descriptor_path);
            if copied {
                let _ = std::fs::remove_file(data_dir.join(&data_ref));
            }
            Err(library_error(e))
        }
    }
}

/// The descriptor's `file` for `file`: its path relative to the data folder
/// when it lies inside it; else a copy in `<data>/brdf/added/` (relative);
/// else, when the data folder is not writable, its absolute path.
fn place_data(file: &Path, data_dir: &Path, bytes: &[u8]) -> Result<(String, bool), Error> {
    let absolute = std::fs::canonicalize(file).map_err(|e| Error::File {
        path: file.to_path_buf(),
        message: format!("cannot resolve: {e}"),
    })?;
    if let Ok(data) = std::fs::canonicalize(data_dir) {
        if let Ok(relative) = absolute.strip_prefix(&data) {
            return Ok((relative.display().to_string(), false));
        }
    }
    let file_name = absolute
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "data".into());
    let relative = format!("brdf/added/{file_name}");
    let target = data_dir.join(&relative);
    if target.exists() {
        return Err(Error::File {
            path: target,
            message: "a different file of that name is already in the data folder".into(),
        });
    }
    // A data folder without write bits (a shared, read-only copy) is never
    // written, even by a user whom the permissions would not stop.
    let writable = |p: &Path| std::fs::metadata(p).is_ok_and(|m| !m.permissions().readonly());
    let brdf_dir = data_dir.join("brdf");
    let may_write = writable(data_dir) && (!brdf_dir.exists() || writable(&brdf_dir));
    let copied = may_write
        .then(|| std::fs::create_dir_all(data_dir.join("brdf/added")).ok())
        .flatten()
        .and_then(|()| atomic_write(&target, |w| w.write_all(bytes)).ok());
    match copied {
        Some(()) => Ok((relative, true)),
        None => Ok((absolute.display().to_string(), false)),
    }
}

// ---------------------------------------------------------------- validate

fn validate_command(args: &crate::cli::ValidateArgs) -> Result<(), Error> {
    if let Some(p) = &args.png {
        check_output(p, "png")?;
    }
    if args.path_spp.is_empty() || args.path_spp.contains(&0) {
        return Err(Error::Usage(
            "--path-spp needs one or more counts >= 1".into(),
        ));
    }
    if !(1..=crate::validate::MAX_SEEDS).contains(&args.seeds) {
        return Err(Error::Usage(format!(
            "--seeds {} out of range 1..={}",
            args.seeds,
            crate::validate::MAX_SEEDS
        )));
    }
    if args
        .caches
        .contains(&crate::integrators::IntegratorKind::Path)
    {
        return Err(Error::Usage("--caches takes cache integrators only".into()));
    }
    let prepared = prepare(&args.scene, &args.options)?;
    let Prepared {
        scene,
        settings,
        camera,
        ..
    } = &prepared;
    let reference = match &args.reference {
        Some(path) => {
            let image = image_io::read_exr(path)?;
            if (image.width, image.height) != (settings.width, settings.height) {
                return Err(Error::Usage(format!(
                    "{}: reference is {}x{}, the render is {}x{} (use --width/--height)",
                    path.display(),
                    image.width,
                    image.height,
                    settings.width,
                    settings.height
                )));
            }
            Some((image, path.display().to_string()))
        }
        None => None,
    };
    let v = crate::validate::validate(
        scene,
        camera,
        settings,
        reference,
        args.reference_spp,
        &args.path_spp,
        &args.caches,
        args.seeds,
    );
    if let Some(p) = &args.png {
        if let Some((w, h, rgb)) = v.side_by_side(args.exposure) {
            image_io::write_png_rgb8(p, w, h, &rgb)?;
        }
    }
    if args.json {
        println!("{}", v.to_json());
    } else {
        print!("{v}");
    }
    Ok(())
}
