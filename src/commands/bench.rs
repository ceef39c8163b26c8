//! `radcache bench`: throughput of the ray kernel and of a full render on a
//! scene (default: the glossy Cornell box), reported as medians over runs.
//!
//! - BVH build seconds.
//! - Primary-plus-bounce rays/s: one camera ray per pixel and, from each hit, one
//!   cosine-distributed bounce ray (closest hit), all threads.
//! - Path samples/s: a full render with `--integrator` (default `path`) at the
//!   given spp and max depth (pixels × spp / render seconds), the figure
//!   Mitsuba's `render_mitsuba.py` reports as samples_per_s.

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec2;
use rayon::prelude::*;
use serde_json::json;

use super::prepare::prepare;
use crate::cli::BenchArgs;
use crate::error::Error;
use crate::geometry::spawn_ray;
use crate::integrators::render_with;
use crate::math::sampling::sample_cosine_hemisphere;
use crate::math::Sampler;

/// The repository's default scene (`docs/results.md`, "Scenes and
/// references"): `scenes/cbox_glossy/cbox.gltf` under the current folder,
/// else under the crate's.
fn default_scene_path() -> PathBuf {
    let local = PathBuf::from("scenes/cbox_glossy/cbox.gltf");
    if local.exists() {
        return local;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_glossy/cbox.gltf")
}

fn median(mut v: Vec<f64>) -> f64 {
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

    // Primary + one bounce ray per pixel.
    let (w, h) = (settings.width, settings.height);
    let mut ray_rates = Vec::new();
    for run in 0..runs {
        let t = Instant::now();
        let rays: u64 = pool.install(|| {
            (0..h)
                .into_par_iter()
                .map(|y| {
                    let mut n = 0u64;
                    for x in 0..w {
                        let mut s =
                            Sampler::new(settings.seed + run as u64, 7, (y * w + x) as u32, 0);
                        let ray = camera.generate_ray(Vec2::new(x as f32, y as f32) + s.next_2d());
                        n += 1;
                        if let Some(hit) = scene.intersect(&ray) {
                            let d = hit
                                .shading
                                .from_local(sample_cosine_hemisphere(s.next_2d()));
                            let bounce = spawn_ray(
                                hit.p,
                                hit.ng,
                                if d.dot(hit.ng) * ray.dir.dot(hit.ng) > 0.0 {
                                    -d
                                } else {
                                    d
                                },
                            );
                            n += 1;
                            std::hint::black_box(scene.intersect(&bounce));
                        }
                    }
                    n
                })
                .sum()
        });
        ray_rates.push(rays as f64 / t.elapsed().as_secs_f64());
    }

    // Full path tracer.
    let mut path_rates = Vec::new();
    let mut path_seconds = Vec::new();
    for _ in 0..runs {
        let out = render_with(scene, camera, settings, false);
        path_rates.push(out.counters.samples as f64 / out.seconds);
        path_seconds.push(out.seconds);
    }
    let result = json!({
        "scene": scene_path.display().to_string(),
        "width": w,
        "height": h,
        "spp": settings.spp,
        "max_depth": settings.max_depth,
        "threads": pool.current_num_threads(),
        "triangles": scene.triangle_count(),
        "bvh_build_seconds": bvh_seconds,
        "primary_bounce_rays_per_second": median(ray_rates),
        "path_samples_per_second": median(path_rates),
        "path_render_seconds": median(path_seconds),
        "runs": runs,
    });
    if args.json {
        println!("{result}");
    } else {
        println!(
            "{}: {} triangles, {}x{}, {} threads\n  BVH build              {:8.3} ms\n  primary+bounce rays/s  {:8.3} M\n  path samples/s         {:8.3} M  ({} spp, max depth {}, {:.2} s)",
            scene_path.display(),
            result["triangles"],
            w,
            h,
            result["threads"],
            bvh_seconds * 1e3,
            result["primary_bounce_rays_per_second"].as_f64().unwrap_or(0.0) * 1e-6,
            result["path_samples_per_second"].as_f64().unwrap_or(0.0) * 1e-6,
            settings.spp,
            settings.max_depth,
            result["path_render_seconds"].as_f64().unwrap_or(0.0),
        );
    }
    Ok(())
}
