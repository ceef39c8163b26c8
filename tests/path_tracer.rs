//! The reference path tracer against closed forms (punctual and environment
//! lights, emitter edges), and determinism; the furnaces every integrator
//! shares are in `integrators.rs`.

mod support;

use support::scenes;

use std::path::Path;

use glam::Vec3;
use radcache::color::Rgb;
use radcache::image_io::Image;
use radcache::integrators::render_with;
use radcache::scene::description::PunctualLight;
use radcache::scene::lights::environment::EnvironmentMap;
use radcache::scene::lights::Environment;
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

// The white furnace and the closed emitting sphere run on every integrator
// from one table: `tests/integrators.rs`.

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

/// A large upward-facing diffuse square at y = 0 seen from straight above.
fn ground_scene(
    albedo: f32,
    lights: Vec<PunctualLight>,
    env: Option<Environment>,
) -> (Scene, RenderSettings) {
    let mut desc = scenes::description(scenes::Camera {
        // Looking down −Y: rotate the camera's −Z onto −Y.
        world_from_camera: glam::Affine3A::from_rotation_translation(
            glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            Vec3::new(0.0, 4.0, 0.0),
        ),
        yfov: 60f32.to_radians(),
        aspect_ratio: None,
    });
    desc.materials.push(scenes::lambert(Vec3::splat(albedo)));
    let s = 50.0;
    let ground = [
        [
            Vec3::new(-s, 0.0, -s),
            Vec3::new(-s, 0.0, s),
            Vec3::new(s, 0.0, s),
        ],
        [
            Vec3::new(-s, 0.0, -s),
            Vec3::new(s, 0.0, s),
            Vec3::new(s, 0.0, -s),
        ],
    ];
    scenes::push_flat(&mut desc.mesh, &ground, 0);
    desc.lights = lights;
    (
        Scene::from_description(Path::new("ground"), desc, env),
        settings(32, 16, 8),
    )
}

/// Ground point seen through the centre of pixel (x, y).
fn ground_point(scene: &Scene, s: &RenderSettings, x: usize, y: usize) -> Vec3 {
    let camera = scene.camera(None, s.width, s.height).unwrap();
    let ray = camera.generate_ray(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
    ray.at(-ray.origin.y / ray.dir.y)
}

/// Render with the scene's own camera at the settings' size.
fn render_own_camera(scene: &Scene, s: &RenderSettings) -> radcache::render::RenderOutput {
    render_with(
        scene,
        &scene.camera(None, s.width, s.height).unwrap(),
        s,
        false,
    )
}

/// Point, spot and directional lights over a Lambertian plane: L = ρ/π · E with
/// E = I cos θ / d² (point, spot inside its inner cone, 0 outside the outer
/// cone) or E_⊥ cos θ (directional). The plane cannot see itself, so deeper
/// bounces add nothing and the only noise is the pixel-area average.
#[test]
fn punctual_lights_match_inverse_square_law() {
    let rho = 0.6f32;
    let light_pos = Vec3::new(0.3, 2.0, -0.2);
    let intensity = Rgb::new(5.0, 3.0, 1.0);
    type Irradiance = Box<dyn Fn(Vec3) -> Rgb>;
    let cases: Vec<(PunctualLight, Irradiance)> = vec![
        (
            PunctualLight::Point {
                position: light_pos,
                intensity,
                range: f32::INFINITY,
            },
            Box::new(move |p: Vec3| {
                let d = light_pos - p;
                intensity * (d.y / d.length()) / d.length_squared()
            }),
        ),
        (
            PunctualLight::Directional {
                direction: Vec3::new(0.6, -0.8, 0.0),
                irradiance: Rgb::new(2.0, 1.0, 0.5),
            },
            Box::new(|_p: Vec3| Rgb::new(2.0, 1.0, 0.5) * 0.8),
        ),
    ];
    for (light, irradiance) in cases {
        let (scene, s) = ground_scene(rho, vec![light], None);
        let out = render_own_camera(&scene, &s);
        for (x, y) in [(16, 16), (3, 5), (28, 20), (10, 30)] {
            let expected =
                irradiance(ground_point(&scene, &s, x, y)) * (rho / std::f32::consts::PI);
            let got = out.image.pixels[y * s.width + x];
            // Pixel-box average of a smooth field vs its centre value: < 0.5 %
            // here (second-order in the pixel footprint); 1 % bound.
            for c in 0..3 {
                assert!(
                    (got[c] / expected[c] - 1.0).abs() < 0.01,
                    "{light:?} px ({x},{y}) ch {c}: {got} vs {expected}"
                );
            }
        }
    }
    // Spot: full intensity inside the inner cone, dark outside the outer cone.
    let spot = PunctualLight::Spot {
        position: Vec3::new(0.0, 2.0, 0.0),
        direction: Vec3::NEG_Y,
        intensity: Rgb::splat(4.0),
        cos_inner: 20f32.to_radians().cos(),
        cos_outer: 30f32.to_radians().cos(),
        range: f32::INFINITY,
    };
    let (scene, s) = ground_scene(rho, vec![spot], None);
    let out = render_own_camera(&scene, &s);
    for y in 0..s.height {
        for x in 0..s.width {
            let p = ground_point(&scene, &s, x, y);
            let d = Vec3::new(0.0, 2.0, 0.0) - p;
            let cos_axis = d.y / d.length();
            let got = out.image.pixels[y * s.width + x].x;
            if cos_axis > 18f32.to_radians().cos() {
                let expected = 4.0 * cos_axis / d.length_squared() * rho / std::f32::consts::PI;
                assert!(
                    (got / expected - 1.0).abs() < 0.01,
                    "spot inner px ({x},{y}): {got} vs {expected}"
                );
            } else if cos_axis < 32f32.to_radians().cos() {
                assert_eq!(got, 0.0, "spot outer px ({x},{y})");
            }
        }
    }
}

/// A point light with KHR_lights_punctual `range` over the Lambertian plane:
/// E = I cos θ / d² · max(min(1 − (d/range)⁴, 1), 0), the extension's
/// recommended window, and exactly 0 beyond the range.
#[test]
fn point_light_range_windows_the_inverse_square_law() {
    let rho = 0.6f32;
    let position = Vec3::new(0.0, 2.0, 0.0);
    let range = 3.0f32;
    let light = PunctualLight::Point {
        position,
        intensity: Rgb::splat(5.0),
        range,
    };
    let (scene, s) = ground_scene(rho, vec![light], None);
    let out = render_own_camera(&scene, &s);
    let (mut inside, mut beyond) = (0, 0);
    for y in 0..s.height {
        for x in 0..s.width {
            let d = position - ground_point(&scene, &s, x, y);
            let window = (1.0 - (d.length() / range).powi(4)).clamp(0.0, 1.0);
            let got = out.image.pixels[y * s.width + x].x;
            if window > 0.3 {
                inside += 1;
                let expected = 5.0 * (d.y / d.length()) / d.length_squared() * window * rho
                    / std::f32::consts::PI;
                // Pixel-box average against the centre value; the window's
                // curvature adds to the second-order footprint error: 2 %.
                assert!(
                    (got / expected - 1.0).abs() < 0.02,
                    "px ({x},{y}) at {:.3} m: {got} vs {expected}",
                    d.length()
                );
            } else if d.length() > 1.05 * range {
                beyond += 1;
                assert_eq!(got, 0.0, "px ({x},{y}) beyond the range");
            }
        }
    }
    assert!(
        inside > 50 && beyond > 50,
        "inside {inside}, beyond {beyond}"
    );
}

/// An equirectangular sky whose rows hold max(cos θ, 0): the irradiance on an
/// upward plane is E = Σ_rows L_row · π (sin²θ_b − sin²θ_a) (exact for the
/// piecewise-constant map), so L_o = ρ E / π. Exercises map importance sampling,
/// the direction convention (rows from +Y) and MIS with the BRDF.
#[test]
fn environment_map_lights_a_plane_by_its_irradiance() {
    let (w, h) = (64usize, 32usize);
    let row_value = |row: usize| -> f32 {
        let theta = std::f32::consts::PI * (row as f32 + 0.5) / h as f32;
        theta.cos().max(0.0)
    };
    let pixels = (0..w * h).map(|i| Rgb::splat(row_value(i / w))).collect();
    let map = EnvironmentMap::new(Image {
        width: w,
        height: h,
        pixels,
    });
    let mut e = 0.0f64;
    for row in 0..h {
        let (a, b) = (
            row as f64 * std::f64::consts::PI / h as f64,
            (row + 1) as f64 * std::f64::consts::PI / h as f64,
        );
        e += row_value(row) as f64 * std::f64::consts::PI * (b.sin().powi(2) - a.sin().powi(2));
    }
    let rho = 0.5;
    let expected = (rho as f64 * e / std::f64::consts::PI) as f32;
    let (scene, mut s) = ground_scene(rho, vec![], Some(Environment::Map(map)));
    s.spp = 256;
    let out = render_own_camera(&scene, &s);
    let mean = out.image.mean_luminance() as f32;
    // 1024 pixels × 256 spp of a smooth integrand: σ of the mean ≪ 0.1 %; 0.5 % bound.
    assert!(
        (mean / expected - 1.0).abs() < 0.005,
        "{mean} vs {expected}"
    );
}

/// Pixels on an emitter's silhouette (`render.rs`, "Emitter edges"): with M
/// emission rays per sample the directly seen emission is estimated from N·M
/// positions, without bias, and nothing changes elsewhere. Truth: the
/// coverage integral by a 64 × 64 midpoint grid per pixel (its error, a few
/// grid cells along the edge, is < 0.1 % of Le per pixel).
#[test]
fn emitter_edge_samples_lower_silhouette_error() {
    let le = 10.0;
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 0.0, 4.0), 40.0));
    let mut light = scenes::lambert(Vec3::ZERO);
    light.emissive = Vec3::splat(le);
    desc.materials.push(light);
    scenes::push_flat(&mut desc.mesh, &scenes::icosphere(3), 0);
    let scene = Scene::from_description(Path::new("emitter-edge"), desc, None);
    // Depth 1: the image is the directly seen emission alone.
    let plain = RenderSettings {
        emitter_samples: 1,
        ..settings(32, 16, 1)
    };
    let split = RenderSettings {
        emitter_samples: 8,
        ..plain.clone()
    };
    let camera = scene.camera(None, 32, 32).unwrap();
    let a = render_with(&scene, &camera, &plain, false).image;
    let b = render_with(&scene, &camera, &split, false).image;
    // The extra rays keep the image independent of the thread count.
    let one_thread = RenderSettings {
        threads: Some(1),
        ..split.clone()
    };
    assert_eq!(
        render_with(&scene, &camera, &one_thread, false)
            .image
            .pixels,
        b.pixels
    );
    let edges = radcache::render::emitter_edge_pixels(&scene, &camera, 32, 32);
    let n = edges.iter().filter(|&&e| e).count();
    assert!(n >= 40, "{n} edge pixels");

    let (mut err_a, mut err_b, mut sum_diff, mut sum_ref) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (i, &edge) in edges.iter().enumerate() {
        if !edge {
            // Same seeds, no control variate: bit-identical.
            assert_eq!(a.pixels[i], b.pixels[i], "pixel {i} changed off the edge");
            continue;
        }
        let (x, y) = ((i % 32) as f32, (i / 32) as f32);
        let mut truth = 0.0f64;
        for gy in 0..64 {
            for gx in 0..64 {
                let p = glam::Vec2::new(x + (gx as f32 + 0.5) / 64.0, y + (gy as f32 + 0.5) / 64.0);
                let ray = camera.generate_ray(p);
                truth += f64::from(radcache::transport::primary_surface_emission(&scene, &ray)[0]);
            }
        }
        truth /= 4096.0;
        err_a += (f64::from(a.pixels[i][0]) - truth).powi(2);
        err_b += (f64::from(b.pixels[i][0]) - truth).powi(2);
        sum_diff += f64::from(b.pixels[i][0]) - truth;
        sum_ref += truth;
    }
    eprintln!(
        "edge pixels {n}: squared error {err_a:.4} -> {err_b:.4}, bias {:.3} %",
        100.0 * sum_diff / sum_ref
    );
    // N·M = 128 positions instead of 16: for independent samples the squared
    // error falls 8×; M/2 = 4× leaves room for the plain estimate's own Sobol
    // stratification, which the extra positions improve on less.
    assert!(
        err_b < err_a / 4.0,
        "edge error {err_b:.4} vs plain {err_a:.4}"
    );
    // Unbiased: per pixel σ ≤ Le·0.5/√128 (independent samples), so the sum
    // over n ≥ 40 pixels has σ ≤ 0.044·Le·√n against Σ truth ≈ 0.5·n·Le:
    // relative σ ≤ 1.4 %; 4 % ≈ 3σ. A missing `− Le(x)` would be +100 %.
    assert!(
        (sum_diff / sum_ref).abs() < 0.04,
        "edge pixels' sum off by {:.2} %",
        100.0 * sum_diff / sum_ref
    );
}
