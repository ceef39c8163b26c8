//! Analytic scenes × every integrator (pbrt-v4's `integrators_test.cpp`
//! pattern): each scene has a closed-form expected pixel value, and every
//! integrator in [`INTEGRATORS`] must reproduce it. A new integrator joins
//! the table and inherits every check.

mod support;

use std::path::Path;

use glam::{Vec2, Vec3};
use radcache::color::Rgb;
use radcache::integrators::render_with;
use radcache::scene::lights::Environment;
use radcache::scene::Scene;
use radcache::settings::{IntegratorKind, RenderSettings};
use support::scenes;

/// Every integrator the CLI offers.
const INTEGRATORS: [IntegratorKind; 3] = [
    IntegratorKind::Path,
    IntegratorKind::IrradianceCache,
    IntegratorKind::RadianceCache,
];

/// Pixel → expected radiance, or `None` to skip the pixel (silhouettes).
type Expected = Box<dyn Fn(&Scene, usize, usize) -> Option<Rgb>>;

/// One analytic scene: the scene, its settings, which pixels to read and
/// the value they must have.
struct Case {
    name: &'static str,
    scene: Scene,
    width: usize,
    spp: u32,
    max_depth: u32,
    expected: Expected,
}

/// A diffuse convex sphere of albedo ρ in a uniform environment of radiance
/// 1: every surface point sees only the environment, so L_o = ρ exactly
/// (irradiance π, BRDF ρ/π), and the background is 1.
fn white_furnace() -> Case {
    let albedo = Vec3::new(0.8, 0.5, 0.2);
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 0.0, 4.0), 40.0));
    desc.materials.push(scenes::lambert(albedo));
    scenes::push_flat(&mut desc.mesh, &scenes::icosphere(3), 0);
    let env = Environment::Uniform(Rgb::splat(1.0));
    let scene = Scene::from_description(Path::new("furnace"), desc, Some(env));
    let width = 48;
    Case {
        name: "white furnace",
        scene,
        width,
        spp: 64,
        max_depth: 8,
        expected: Box::new(move |scene, x, y| {
            // Only pixels whose four corners agree (no silhouette).
            let camera = scene.camera(None, width, width).ok()?;
            let hits = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].map(|(dx, dy)| {
                let ray = camera.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy));
                scene.intersect(&ray).is_some()
            });
            if hits.iter().all(|&h| h) {
                Some(albedo)
            } else if hits.iter().all(|&h| !h) {
                Some(Rgb::ONE)
            } else {
                None
            }
        }),
    }
}

/// Inside a closed sphere whose inner surface has albedo ρ and emits Le, a
/// path of at most D segments gathers L = Le (1 − ρ^D)/(1 − ρ) at every
/// pixel (depth convention, emitter MIS, NEE, Russian roulette; for the
/// caches also the depth budget of their gathers).
fn closed_sphere(max_depth: u32) -> Case {
    let (rho, le) = (0.7f32, 0.5f32);
    let scene = scenes::closed_sphere(rho, le);
    let expected = le * (1.0 - rho.powi(max_depth as i32)) / (1.0 - rho);
    Case {
        name: "closed sphere",
        scene,
        width: 24,
        spp: 128,
        max_depth,
        expected: Box::new(move |_, _, _| Some(Rgb::splat(expected))),
    }
}

/// The mean over a case's read pixels of rendered / expected − 1, per
/// channel, and how many pixels were read.
fn relative_error(case: &Case, integrator: IntegratorKind) -> ([f32; 3], usize) {
    let settings = RenderSettings {
        width: case.width,
        height: case.width,
        spp: case.spp,
        max_depth: case.max_depth,
        integrator,
        ..RenderSettings::default()
    };
    let camera = case
        .scene
        .camera(None, settings.width, settings.height)
        .expect("camera");
    let out = render_with(&case.scene, &camera, &settings, false);
    assert_eq!(out.counters.nonfinite_samples, 0, "{}", case.name);
    let (mut sum, mut count) = ([0.0f64; 3], 0usize);
    for y in 0..settings.height {
        for x in 0..settings.width {
            let Some(e) = (case.expected)(&case.scene, x, y) else {
                continue;
            };
            let px = out.image.pixels[y * settings.width + x];
            for c in 0..3 {
                sum[c] += f64::from(px[c] / e[c]);
            }
            count += 1;
        }
    }
    (sum.map(|s| (s / count as f64 - 1.0) as f32), count)
}

/// Every integrator reproduces every analytic scene's closed form.
///
/// Tolerance: the image mean's relative error must stay below 1 %. For the
/// path tracer that is ≥ 3σ of its pixel noise (per-sample relative std
/// < 50 % in both scenes; > 300 pixels × 64 spp and 576 × 128: σ of the
/// mean < 0.3 % and < 0.2 %). The caches' records are noisy gathers frozen
/// into the image, which the pixel noise does not average; the fields they
/// interpolate here are constant, so interpolation adds no bias. Measured
/// over seeds 0–3 (this test with the seed varied): worst |error| 0.06 %
/// (path), 0.17 % (irradiance cache), 0.20 % (radiance cache). What the
/// bound catches: a cache gather one bounce short at D = 8 loses
/// ρ⁷(1 − ρ)/(1 − ρ⁸) = 2.6 %, an environment counted twice 100 %. Depth
/// 1 (emission only) is exact for all (bound 1e-5).
#[test]
fn analytic_scenes_on_every_integrator() {
    let cases = [
        white_furnace(),
        closed_sphere(1),
        closed_sphere(2),
        closed_sphere(8),
    ];
    let mut failures = Vec::new();
    for case in &cases {
        for integrator in INTEGRATORS {
            let (error, pixels) = relative_error(case, integrator);
            assert!(pixels > 200, "{}: only {pixels} pixels read", case.name);
            let worst = error.iter().fold(0.0f32, |m, e| m.max(e.abs()));
            eprintln!(
                "{} (max depth {}), {}: relative error {error:?} over {pixels} pixels",
                case.name,
                case.max_depth,
                integrator.name()
            );
            let bound = if case.max_depth == 1 { 1e-5 } else { 0.01 };
            if worst >= bound {
                failures.push(format!(
                    "{} (max depth {}) on {}: relative error {error:?}",
                    case.name,
                    case.max_depth,
                    integrator.name()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
