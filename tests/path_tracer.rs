//! The reference path tracer against closed forms (furnaces), and determinism.

#[path = "support/scenes.rs"]
mod scenes;

use std::path::Path;

use glam::Vec3;
use radcache::color::Rgb;
use radcache::integrators::render_with;
use radcache::lights::Environment;
use radcache::scene::description::Material;
use radcache::scene::Scene;
use radcache::settings::RenderSettings;

fn settings(width: usize, spp: u32, max_depth: u32) -> RenderSettings {
    RenderSettings {
        width,
        height: width,
        spp,
        max_depth,
        ..RenderSettings::default()
    }
}

/// Convex diffuse object in a uniform environment: every surface point sees
/// only the environment, so L_o = ρ · L_env exactly (irradiance π L, BRDF ρ/π),
/// and every background pixel sees L_env.
#[test]
fn white_furnace_convex_sphere() {
    let albedo = Vec3::new(0.8, 0.5, 0.2);
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 0.0, 4.0), 40.0));
    desc.materials.push(scenes::lambert(albedo));
    scenes::push_flat(&mut desc.mesh, &scenes::icosphere(3), 0);
    let env = Environment::Uniform(Rgb::splat(1.0));
    let scene = Scene::from_description(Path::new("furnace"), desc, Some(env));
    let s = settings(48, 64, 8);
    let camera = scene.camera(None, s.width, s.height).unwrap();
    let out = render_with(&scene, &camera, &s, false);
    // Classify pixels by their centre ray.
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for y in 0..s.height {
        for x in 0..s.width {
            let px = out.image.pixels[y * s.width + x];
            let centre = camera.generate_ray(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            // Skip silhouette pixels (partly covered) by requiring all four corners to agree.
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].map(|(dx, dy)| {
                scene
                    .intersect(&camera.generate_ray(glam::Vec2::new(x as f32 + dx, y as f32 + dy)))
                    .is_some()
            });
            let hit = scene.intersect(&centre).is_some();
            if corners.iter().all(|&c| c == hit) {
                if hit {
                    on.push(px)
                } else {
                    off.push(px)
                }
            }
        }
    }
    assert!(on.len() > 300 && off.len() > 300);
    for px in &off {
        // Background sees the environment directly: exactly 1.
        assert!((*px - Rgb::ONE).abs().max_element() < 1e-6, "{px}");
    }
    let mean: Rgb = on.iter().copied().sum::<Rgb>() / on.len() as f32;
    // Per-pixel MC error at 64 spp with NEE+MIS is a few %; over >300 pixels the
    // mean's standard error is < 0.3 %. 1 % relative bound ≈ 3σ.
    for c in 0..3 {
        assert!(
            (mean[c] / albedo[c] - 1.0).abs() < 0.01,
            "channel {c}: {} vs {}",
            mean[c],
            albedo[c]
        );
    }
}

/// Inside a closed sphere whose inner surface has albedo ρ and emits Le, a path
/// of at most D segments gathers L = Le · Σ_{k<D} ρ^k = Le (1 − ρ^D)/(1 − ρ) — the
/// same for every pixel. Tests emitter MIS, NEE by power over 1280 triangle
/// lights, the depth convention and unbiased Russian roulette.
#[test]
fn closed_sphere_furnace_matches_geometric_series() {
    let (rho, le) = (0.7f32, 0.5f32);
    for max_depth in [1u32, 2, 8] {
        let mut desc = scenes::description(scenes::camera_at(Vec3::ZERO, 60.0));
        desc.materials.push(Material {
            emissive: Rgb::splat(le),
            ..scenes::lambert(Vec3::splat(rho))
        });
        // Flip winding so the front face (CCW) faces the centre.
        let tris: Vec<[Vec3; 3]> = scenes::icosphere(3)
            .iter()
            .map(|t| [t[0] * 3.0, t[2] * 3.0, t[1] * 3.0])
            .collect();
        scenes::push_flat(&mut desc.mesh, &tris, 0);
        let scene = Scene::from_description(Path::new("closed-furnace"), desc, None);
        let s = settings(24, 128, max_depth);
        let camera = scene.camera(None, s.width, s.height).unwrap();
        let out = render_with(&scene, &camera, &s, false);
        let expected = le * (1.0 - rho.powi(max_depth as i32)) / (1.0 - rho);
        let mean = out.image.mean_luminance() as f32;
        // 576 pixels × 128 spp; the measured per-sample relative std is < 50 %, so
        // the image mean has σ < 0.2 %: 1 % is a 5σ bound. Depth 1 is exact.
        assert!(
            (mean / expected - 1.0).abs() < 0.01,
            "max_depth {max_depth}: {mean} vs {expected}"
        );
        assert_eq!(out.counters.nonfinite_samples, 0);
    }
}

/// Same seed → bit-identical image for 1 and 2 threads; another seed differs.
#[test]
fn same_seed_same_image_for_any_thread_count() {
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 0.0, 4.0), 40.0));
    desc.materials.push(scenes::lambert(Vec3::splat(0.5)));
    scenes::push_flat(&mut desc.mesh, &scenes::icosphere(2), 0);
    let ground: Vec<[Vec3; 3]> = vec![
        [
            Vec3::new(-3.0, -1.0, 3.0),
            Vec3::new(3.0, -1.0, 3.0),
            Vec3::new(3.0, -1.0, -3.0),
        ],
        [
            Vec3::new(-3.0, -1.0, 3.0),
            Vec3::new(3.0, -1.0, -3.0),
            Vec3::new(-3.0, -1.0, -3.0),
        ],
    ];
    scenes::push_flat(&mut desc.mesh, &ground, 0);
    let scene = Scene::from_description(
        Path::new("determinism"),
        desc,
        Some(Environment::Uniform(Rgb::ONE)),
    );
    let mut s = settings(40, 8, 8);
    let camera = scene.camera(None, s.width, s.height).unwrap();
    s.threads = Some(1);
    let a = render_with(&scene, &camera, &s, false);
    s.threads = Some(2);
    let b = render_with(&scene, &camera, &s, false);
    assert_eq!(a.image.pixels, b.image.pixels);
    assert_eq!(a.counters, b.counters);
    s.seed = 1;
    let c = render_with(&scene, &camera, &s, false);
    assert_ne!(a.image.pixels, c.image.pixels);
}
