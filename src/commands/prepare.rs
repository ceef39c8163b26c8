//! Scene and settings preparation shared by `render`, `validate` and `bench`:
//! the render options checked, the scene (and environment map) loaded, the
//! image height taken from the camera's aspect ratio when not given, and the
//! camera resolved.

use std::path::Path;
use std::time::Instant;

use crate::cli::{EnvArg, RenderOptions};
use crate::color::Rgb;
use crate::error::Error;
use crate::image_io;
use crate::scene::animation::AnimationSelection;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::lights::environment::{EnvironmentMap, SunSkySpec};
use crate::scene::lights::Environment;
use crate::scene::{self, Scene, SceneOptions};
use crate::settings::IntegratorKind;
use crate::settings::{self, CacheSettings, RadianceSettings, RenderSettings};

/// A loaded scene plus the settings and camera resolved for it.
pub struct Prepared {
    pub scene: Scene,
    pub settings: RenderSettings,
    pub camera: PerspectiveCamera,
    /// Seconds spent loading the scene and the environment map.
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
        cache: CacheSettings {
            quality: options.quality,
            metric: options.cache_metric,
            min_radius_pixels: options.min_radius_pixels,
            max_radius_pixels: options.max_radius_pixels,
            max_angle_degrees: options
                .max_angle
                .unwrap_or(settings::DEFAULT_CACHE_MAX_ANGLE_DEGREES),
            gather_theta: strata(settings::DEFAULT_CACHE_GATHER_THETA, 1),
            gather_phi: strata(settings::DEFAULT_CACHE_GATHER_PHI, 3),
            ..CacheSettings::default()
        },
        radiance: RadianceSettings {
            bands: options.bands,
            tolerance: options.tolerance,
            rotation: options.rotation,
            vertex_samples: options.vertex_samples,
            pilot: options.pilot,
            max_angle_degrees: options
                .max_angle
                .unwrap_or(settings::DEFAULT_RADIANCE_MAX_ANGLE_DEGREES),
            gather_theta: strata(settings::DEFAULT_RADIANCE_GATHER_THETA, 1),
            gather_phi: strata(settings::DEFAULT_RADIANCE_GATHER_PHI, 3),
            ..RadianceSettings::default()
        },
        ..RenderSettings::default()
    };
    provisional.validate().map_err(Error::Usage)?;

    if !options.time.is_finite() {
        return Err(Error::Usage(format!(
            "--time {}: must be finite",
            options.time
        )));
    }
    let animation = match options.animation.as_str() {
        "all" => AnimationSelection::All,
        s => match s.parse::<usize>() {
            Ok(i) => AnimationSelection::Index(i),
            Err(_) => AnimationSelection::Name(s.to_string()),
        },
    };
    let start = Instant::now();
    let environment = match &options.env {
        Some(EnvArg::File(path)) => Some(Environment::Map(EnvironmentMap::new(
            image_io::read_exr(path)?,
        ))),
        // A black environment is none (`LightSet::add_environment`).
        Some(EnvArg::None) => Some(Environment::Uniform(Rgb::ZERO)),
        Some(EnvArg::Uniform(rgb)) => Some(Environment::Uniform(Rgb::from_array(*rgb))),
        Some(EnvArg::SunSky(spec)) => Some(Environment::SunSky(
            SunSkySpec::parse(spec)
                .and_then(|s| s.build())
                .map_err(|e| Error::Usage(format!("--env sunsky:{spec}: {e}")))?,
        )),
        None => None,
    };
    let scene = scene::load(
        scene_path,
        &SceneOptions {
            allow_external_uris: options.allow_external_uris,
            library: options.library.clone(),
            // Only the radiance cache reads the bound materials' HSH tables.
            load_tables: matches!(options.integrator, IntegratorKind::RadianceCache),
            time: options.time,
            animation,
            instancing: options.instancing.into(),
        },
        environment,
    )?;
    if options.strict && !scene.unsupported.is_empty() {
        return Err(Error::File {
            path: scene_path.to_path_buf(),
            message: format!(
                "--strict: uses what radcache does not support: {}",
                scene.unsupported.join("; ")
            ),
        });
    }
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
            // f32 as before (the same heights); an extreme ratio overflows to ∞.
            let height = (options.width as f32 / aspect).round().max(1.0);
            if height > settings::MAX_RESOLUTION as f32 {
                return Err(Error::File {
                    path: scene_path.to_path_buf(),
                    message: format!(
                        "the camera's aspectRatio {aspect} makes a {}-pixel-wide image {height} \
                         pixels high, beyond the {}-pixel limit (give --height)",
                        options.width,
                        settings::MAX_RESOLUTION
                    ),
                });
            }
            settings.height = height as usize;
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
