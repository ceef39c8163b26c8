//! `radcache bench`: throughput of the ray kernel and of a full render on a
//! scene (default: the glossy Cornell box), reported as medians over runs.
//!
//! - BVH build seconds.
//! - The ray kernel's rays/s on fixed ray sets ([`RaySets`]): closest hit
//!   (camera and first-bounce rays) and shadow rays separately, on one thread
//!   (per core) and on all.
//! - Samples/s of a full render with `--integrator` (default `path`) at the
//!   given spp and max depth (pixels × spp / render seconds), the figure
//!   Mitsuba's `render_mitsuba.py` reports as samples_per_s, with the
//!   render's own closest-hit and shadow rays per second; for a cache
//!   integrator also its phases (the `seconds_*` fields of its stats).
//! - `--against-mitsuba`: the same render side by side with Mitsuba 3
//!   (`bench_mitsuba.rs`).

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec2;
use rayon::prelude::*;
use serde_json::json;

use super::prepare::prepare;
use crate::cli::BenchArgs;
use crate::error::Error;
use crate::geometry::{spawn_ray, Ray};
use crate::integrators::render_with_report;
use crate::math::sampling::sample_cosine_hemisphere;
use crate::math::Sampler;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::Scene;
use crate::settings::RenderSettings;

/// The repository's default scene (`docs/results.md`, "Scenes and
/// references"): `scenes/cbox_glossy/cbox.gltf` under the current folder,
/// else under the crate's.
pub(super) fn default_scene_path() -> PathBuf {
    let local = PathBuf::from("scenes/cbox_glossy/cbox.gltf");
    if local.exists() {
        return local;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_glossy/cbox.gltf")
}

pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Run the benchmark.
pub fn run(args: &BenchArgs) -> Result<(), Error> {
    let scene_path = args.scene.clone().unwrap_or_else(default_scene_path);
    let prepared = prepare(&scene_path, &args.options)?;
    let (scene, settings, camera) = (&prepared.scene, &prepared.settings, &prepared.camera);
    let runs = args.runs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads.unwrap_or_else(rayon::current_num_threads))
        .build()
        .map_err(|e| Error::Usage(format!("cannot start worker threads: {e}")))?;

    // BVH build.
    let bvh_seconds = median(
        (0..runs)
            .map(|_| {
                let t = Instant::now();
                let _ = pool.install(|| scene.rebuild_accel());
                t.elapsed().as_secs_f64()
            })
            .collect(),
    );

    // The ray kernel on fixed ray sets (closest hit, shadow), per core and
    // on all threads.
    let (w, h) = (settings.width, settings.height);
    let sets = RaySets::new(scene, camera, settings);
    if let Some(dir) = &args.dump_rays {
        sets.dump(scene, dir)?;
    }
    let rate = |threads: usize, rays: &[Ray], shadow: bool| -> Result<f64, Error> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::Usage(format!("cannot start worker threads: {e}")))?;
        Ok(median(
            (0..runs)
                .map(|_| {
                    pool.install(|| {
                        if shadow {
                            rays_per_second(rays, |r| scene.occluded(r))
                        } else {
                            rays_per_second(rays, |r| scene.accel.intersect(r).is_some())
                        }
                    })
                })
                .collect(),
        ))
    };
    let threads = pool.current_num_threads();
    let closest_core = rate(1, &sets.closest, false)?;
    let closest_all = rate(threads, &sets.closest, false)?;
    let shadow_core = rate(1, &sets.shadow, true)?;
    let shadow_all = rate(threads, &sets.shadow, true)?;

    // A full render with `--integrator`, and a cache's phases (the median
    // run's `seconds_*` fields of its stats).
    let mut renders = Vec::new();
    for _ in 0..runs {
        let (out, report) = render_with_report(scene, camera, settings, false);
        let mut phases = serde_json::Map::new();
        if let Some(serde_json::Value::Object(fields)) = report.map(|r| r.to_json()) {
            phases.extend(
                fields
                    .into_iter()
                    .filter(|(k, v)| k.starts_with("seconds_") && v.is_number()),
            );
        }
        renders.push((
            out.seconds,
            out.counters.samples as f64 / out.seconds,
            phases,
            // The render's own rays (a cache's gathers included) per second.
            (
                out.counters.rays as f64 / out.seconds,
                out.counters.shadow_rays as f64 / out.seconds,
            ),
        ));
    }
    renders.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (render_seconds, render_rate, phases, (render_closest, render_shadow)) =
        renders.swap_remove(renders.len() / 2);
    let integrator = settings.integrator.name();
    let result = json!({
        "scene": scene_path.display().to_string(),
        "width": w,
        "height": h,
        "spp": settings.spp,
        "max_depth": settings.max_depth,
        "threads": pool.current_num_threads(),
        "triangles": scene.triangle_count(),
        "bvh_build_seconds": bvh_seconds,
        "closest_rays": sets.closest.len(),
        "shadow_rays": sets.shadow.len(),
        "closest_rays_per_second": closest_all,
        "closest_rays_per_second_per_core": closest_core,
        "shadow_rays_per_second": shadow_all,
        "shadow_rays_per_second_per_core": shadow_core,
        "integrator": integrator,
        "samples_per_second": render_rate,
        "render_closest_rays_per_second": render_closest,
        "render_shadow_rays_per_second": render_shadow,
        "render_seconds": render_seconds,
        "phases": phases,
        "runs": runs,
    });
    if args.json {
        println!("{result}");
    } else {
        println!(
            "{}: {} triangles, {}x{}, {} threads\n  BVH build              {:8.3} ms\n  closest-hit rays/s     {:8.3} M  ({:.3} M per core)\n  shadow rays/s          {:8.3} M  ({:.3} M per core)\n  {:<22} {:8.3} M samples/s  ({} spp, max depth {}, {:.2} s; {:.2} M closest-hit + {:.2} M shadow rays/s)",
            scene_path.display(),
            result["triangles"],
            w,
            h,
            result["threads"],
            bvh_seconds * 1e3,
            closest_all * 1e-6,
            closest_core * 1e-6,
            shadow_all * 1e-6,
            shadow_core * 1e-6,
            integrator,
            render_rate * 1e-6,
            settings.spp,
            settings.max_depth,
            render_seconds,
            render_closest * 1e-6,
            render_shadow * 1e-6,
        );
        for (phase, seconds) in &phases {
            println!(
                "    {:<20} {:8.3} s",
                phase.trim_start_matches("seconds_"),
                seconds.as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(())
}

/// The kernel benchmark's rays, generated once: per pixel a jittered camera
/// ray and, from its hit, a cosine-distributed bounce ray (`closest`, the
/// rays of a path's first two segments), and from every camera-ray hit a
/// shadow ray to a sampled light point (`shadow`, next-event estimation's
/// rays). Embree's `rtcIntersect1` / `rtcOccluded1` figures are for rays
/// like these.
struct RaySets {
    closest: Vec<Ray>,
    shadow: Vec<Ray>,
}

impl RaySets {
    fn new(scene: &Scene, camera: &PerspectiveCamera, settings: &RenderSettings) -> RaySets {
        let (w, h) = (settings.width, settings.height);
        let per_pixel: Vec<(Ray, Option<Ray>, Option<Ray>)> = (0..(w * h) as u32)
            .into_par_iter()
            .map(|i| {
                let mut s = Sampler::new(settings.seed, 7, i, 0);
                let px = Vec2::new((i % w as u32) as f32, (i / w as u32) as f32);
                let ray = camera.generate_ray(px + s.next_2d());
                let Some(hit) = scene.intersect(&ray) else {
                    return (ray, None, None);
                };
                let (u_bounce, u_light) = (s.next_2d(), s.next_4d());
                let d = hit.shading.from_local(sample_cosine_hemisphere(u_bounce));
                let toward = if d.dot(hit.ng) * ray.dir.dot(hit.ng) > 0.0 {
                    -d
                } else {
                    d
                };
                let bounce = spawn_ray(hit.p, hit.ng, toward);
                let ng = if ray.dir.dot(hit.ng) > 0.0 {
                    -hit.ng
                } else {
                    hit.ng
                };
                let shadow = scene
                    .lights
                    .sample(
                        hit.p,
                        ng,
                        &scene.materials,
                        &scene.textures,
                        u_light[2],
                        Vec2::new(u_light[0], u_light[1]),
                    )
                    .map(|ls| ls.shadow_ray);
                (ray, Some(bounce), shadow)
            })
            .collect();
        let mut sets = RaySets {
            closest: Vec::with_capacity(2 * per_pixel.len()),
            shadow: Vec::with_capacity(per_pixel.len()),
        };
        for (camera_ray, bounce, shadow) in per_pixel {
            sets.closest.push(camera_ray);
            sets.closest.extend(bounce);
            sets.shadow.extend(shadow);
        }
        sets
    }
}

impl RaySets {
    /// `triangles.f32` (9 floats per world-space triangle), `closest.f32`
    /// and `shadow.f32` (origin, direction, tmax: 7 floats per ray), raw
    /// little-endian.
    fn dump(&self, scene: &Scene, dir: &std::path::Path) -> Result<(), Error> {
        let write = |name: &str, floats: Vec<f32>| -> Result<(), Error> {
            let path = dir.join(name);
            let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
            std::fs::write(&path, bytes).map_err(|e| Error::File {
                path: path.clone(),
                message: e.to_string(),
            })
        };
        std::fs::create_dir_all(dir).map_err(|e| Error::File {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let triangles = (0..scene.triangle_count() as u32)
            .flat_map(|t| scene.world_triangle(t))
            .flat_map(|v| v.to_array())
            .collect();
        write("triangles.f32", triangles)?;
        let rays = |set: &[Ray]| {
            set.iter()
                .flat_map(|r| {
                    let (o, d) = (r.origin, r.dir);
                    [o.x, o.y, o.z, d.x, d.y, d.z, r.tmax]
                })
                .collect()
        };
        write("closest.f32", rays(&self.closest))?;
        write("shadow.f32", rays(&self.shadow))
    }
}

/// Rays per second of `trace` over `rays` on the current pool, repeating
/// the set until at least 0.3 s have passed (one pass of a 256² set takes
/// tens of milliseconds, too short to time against thread start-up).
fn rays_per_second<F: Fn(&Ray) -> bool + Sync>(rays: &[Ray], trace: F) -> f64 {
    if rays.is_empty() {
        return 0.0;
    }
    let t = Instant::now();
    let mut traced = 0usize;
    while traced == 0 || t.elapsed().as_secs_f64() < 0.3 {
        let hits = rays
            .par_chunks(1024)
            .map(|c| c.iter().filter(|r| trace(r)).count())
            .sum::<usize>();
        std::hint::black_box(hits);
        traced += rays.len();
    }
    traced as f64 / t.elapsed().as_secs_f64()
}
