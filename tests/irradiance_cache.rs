//! The irradiance cache: gradients against finite differences, convergence to
//! the path tracer, determinism across thread counts, neighbour clamping.
//! The Cornell box tests read the bevy Cornell box from the third-party data
//! folder (`tests/support/data.rs`) and skip, loudly, without it.

mod support;

use support::scenes;

use std::path::Path;

use glam::{Quat, Vec3};
use radcache::cache::hemisphere::{HemisphereQuery, Strata};
use radcache::cache::irradiance::{gather_irradiance, neighbour_clamp, IrradianceGather as Gather};
use radcache::cache::{IrradianceCache, IrradianceRecord, Metric};
use radcache::color::Rgb;
use radcache::compare::compare;
use radcache::integrators::gather_estimator;
use radcache::integrators::{render_with, render_with_report};
use radcache::math::Frame;
use radcache::scene::description::{Material, PunctualLight};
use radcache::scene::{Scene, SceneOptions};
use radcache::settings::IntegratorKind;
use radcache::settings::{CacheMetric, CacheSettings, RenderSettings};
use radcache::stats::Counters;
use radcache::transport::PathParams;

/// The data folder's bevy Cornell box for the test `test`, or `None` (the
/// test skips) when the data folder is absent.
fn cornell_box(test: &str) -> Option<Scene> {
    let data = support::data::data_dir(&format!("irradiance_cache::{test}"))?;
    let path = data.join("gltf/CornellBox/CornellBox.glb");
    assert!(
        path.exists(),
        "{} not found: set RADCACHE_DATA to the shared data folder",
        path.display()
    );
    Some(radcache::scene::load(&path, &SceneOptions::default(), None).unwrap())
}

/// One-bounce gather (max depth 3: camera, gather ray, NEE at its hit) at p
/// with normal n; M×N strata, keyed by `key`.
fn gather_at(scene: &Scene, p: Vec3, n: Vec3, m: u32, key: u32) -> Gather {
    gather_deep(scene, p, n, m, key, 3)
}

/// Gather with the given max path depth.
fn gather_deep(scene: &Scene, p: Vec3, n: Vec3, m: u32, key: u32, max_depth: u32) -> Gather {
    let query = HemisphereQuery {
        p,
        frame: Frame::from_normal(n),
        ng: Vec3::Y,
        depth: 1,
        strata: (m as usize, 3 * m as usize),
        seed: 0,
        key,
    };
    let params = PathParams {
        max_depth,
        rr_depth: 5,
    };
    gather_irradiance(
        &query,
        &mut Strata::default(),
        &gather_estimator(scene, params),
        &mut Counters::default(),
    )
}

/// Ward–Heckbert translational and rotational gradients agree with central
/// differences of re-gathered irradiance. Both sides are averaged over 4
/// jitter keys; the same key is used at p ± h, so the finite difference sees
/// the same stratification (its noise is the square edge crossing cells).
/// Tolerance 6 % of the gradient norm (measured: ≤ 3 %): the gradient is a first-order model of
/// cell-constant radiance (error O(1/M) with M = 48 rows) and the central
/// difference with h = 0.04 (4 % of the occluder distance) has O(h²)
/// truncation; measured agreement is reported on failure.
#[test]
fn gradients_match_finite_differences() {
    let scene = scenes::occluder_scene();
    let (m, keys) = (48u32, [1u32, 2, 3, 4]);
    let mean = |f: &dyn Fn(u32) -> Rgb| keys.iter().map(|&k| f(k)).sum::<Rgb>() / keys.len() as f32;
    for p in [Vec3::new(0.7, 0.0, 0.2), Vec3::new(0.3, 0.0, -0.6)] {
        let grads: Vec<Gather> = keys
            .iter()
            .map(|&k| gather_at(&scene, p, Vec3::Y, m, k))
            .collect();
        let grad_t = |c: usize| grads.iter().map(|g| g.grad_t[c]).sum::<Vec3>() / keys.len() as f32;
        let grad_r = |c: usize| grads.iter().map(|g| g.grad_r[c]).sum::<Vec3>() / keys.len() as f32;
        assert!(grads[0].irradiance.max_element() > 0.1);

        // Translation along x and z.
        let h = 0.04;
        for axis in [Vec3::X, Vec3::Z] {
            let e = |s: f32| mean(&|k| gather_at(&scene, p + axis * s, Vec3::Y, m, k).irradiance);
            let fd = (e(h) - e(-h)) / (2.0 * h);
            for c in 0..3 {
                let analytic = grad_t(c).dot(axis);
                let scale = grad_t(c).length().max(1e-3);
                assert!(
                    (analytic - fd[c]).abs() < 0.06 * scale,
                    "translational p {p} axis {axis} ch {c}: analytic {analytic} fd {} (|∇| {scale})",
                    fd[c]
                );
            }
        }
        // Rotation of the normal about x and z.
        let delta = 0.04;
        for axis in [Vec3::X, Vec3::Z] {
            let e = |a: f32| {
                let n = Quat::from_axis_angle(axis, a) * Vec3::Y;
                mean(&|k| gather_at(&scene, p, n, m, k).irradiance)
            };
            let fd = (e(delta) - e(-delta)) / (2.0 * delta);
            for c in 0..3 {
                let analytic = grad_r(c).dot(axis);
                let scale = grad_r(c).length().max(1e-3);
                assert!(
                    (analytic - fd[c]).abs() < 0.06 * scale,
                    "rotational p {p} axis {axis} ch {c}: analytic {analytic} fd {} (|∇| {scale})",
                    fd[c]
                );
            }
        }
    }
}

fn ic_settings(width: usize, spp: u32, quality: f32) -> RenderSettings {
    RenderSettings {
        width,
        height: width,
        spp,
        integrator: IntegratorKind::IrradianceCache,
        cache: CacheSettings {
            quality,
            ..CacheSettings::default()
        },
        ..RenderSettings::default()
    }
}

/// On the real (bevy) Cornell box the cache converges to the path tracer as κ
/// tightens: relMSE against a 1024-spp path-traced reference at 64 × 64 falls
/// monotonically over κ = 0.1, 0.3, 1 and ends below 0.004. Measured (this
/// machine): 0.039, 0.0037, 0.0015; the floor is the pixel noise of 256 spp of
/// direct light (≈ 0.0015) plus the reference's own (≈ 0.0009), so 0.004 is
/// about twice what an exact cache would score. The mean luminance at κ = 1
/// is within 1 % of the reference (measured 0.1 %).
#[test]
fn converges_to_path_tracer_on_cornell_box() {
    let Some(scene) = cornell_box("converges_to_path_tracer_on_cornell_box") else {
        return;
    };
    let width = 64;
    let reference_settings = RenderSettings {
        width,
        height: width,
        spp: 1024,
        ..RenderSettings::default()
    };
    let camera = scene.camera(None, width, width).unwrap();
    let reference = render_with(&scene, &camera, &reference_settings, false).image;
    let mut previous = f64::INFINITY;
    for quality in [0.1f32, 0.3, 1.0] {
        let out = render_with(&scene, &camera, &ic_settings(width, 256, quality), false);
        let m = compare(&out.image, &reference).unwrap();
        eprintln!(
            "κ = {quality}: relMSE {:.5}, luminance ratio {:.4}",
            m.relmse, m.lum_ratio
        );
        assert!(m.relmse < previous, "relMSE did not fall at κ = {quality}");
        previous = m.relmse;
        if quality == 1.0 {
            assert!(m.relmse < 0.004, "relMSE {}", m.relmse);
            assert!(
                (m.lum_ratio - 1.0).abs() < 0.01,
                "luminance ratio {}",
                m.lum_ratio
            );
        }
    }
}

/// Inside a closed emitting sphere (albedo ρ, emission Le) every pixel is
/// Le (1 − ρ^D)/(1 − ρ) for max depth D: the cache (direct by NEE, indirect
/// from records, D − 1 segments per gather path) must give it too. The
/// indirect irradiance is constant, so interpolation is exact and κ changes
/// only the record count; the error is gather and pixel noise: 576 pixels ×
/// 32 spp keep the mean within 0.3 %, so 1 % is a safe bound; relMSE against the
/// closed form stays below 0.002 (measured 8e-4, 3e-4, 3e-5 for κ = 0.5, 1, 2).
/// Every vertex is exactly Lambertian and there is no environment, so the
/// paths end at the cached vertex and the light sample alone carries the
/// direct light (`transport::BrdfStrategy::None`); an MIS weight left on it would
/// lose the BRDF ray's share (measured: mean −11 %).
#[test]
fn closed_sphere_furnace_matches_geometric_series() {
    let (rho, le) = (0.7f32, 0.5f32);
    let scene = scenes::closed_sphere(rho, le);
    let camera = scene.camera(None, 24, 24).unwrap();
    let expected = le * (1.0 - rho.powi(8)) / (1.0 - rho);
    let exact = radcache::image_io::Image::from_fn(24, 24, |_, _| Rgb::splat(expected));
    for quality in [0.5f32, 1.0, 2.0] {
        let (out, report) =
            render_with_report(&scene, &camera, &ic_settings(24, 32, quality), false);
        let report = report.and_then(|r| r.into_irradiance()).unwrap();
        let mean = out.image.mean_luminance() as f32;
        let m = compare(&out.image, &exact).unwrap();
        eprintln!(
            "κ = {quality}: {} records, mean {mean} vs {expected}, relMSE {:.2e}",
            report.cache.records.len(),
            m.relmse
        );
        assert!(report.lookups > 0 && report.hits as f64 > 0.99 * report.lookups as f64);
        assert!(
            (mean / expected - 1.0).abs() < 0.01,
            "κ {quality}: {mean} vs {expected}"
        );
        assert!(m.relmse < 0.002, "κ {quality}: relMSE {}", m.relmse);
    }
}

/// Same seed, 1 and 2 threads: bit-identical EXR files and counters.
#[test]
fn same_seed_same_exr_for_any_thread_count() {
    let Some(scene) = cornell_box("same_seed_same_exr_for_any_thread_count") else {
        return;
    };
    let mut s = ic_settings(48, 4, 1.0);
    let camera = scene.camera(None, s.width, s.height).unwrap();
    let dir = std::env::temp_dir().join(format!("radcache-ic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    let mut outputs = Vec::new();
    for threads in [1usize, 2] {
        s.threads = Some(threads);
        let (out, report) = render_with_report(&scene, &camera, &s, false);
        let path = dir.join(format!("ic-{threads}.exr"));
        radcache::image_io::write_exr(&path, &out.image).unwrap();
        files.push(std::fs::read(&path).unwrap());
        outputs.push((
            out.counters,
            report
                .and_then(|r| r.into_irradiance())
                .unwrap()
                .cache
                .records,
        ));
    }
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(
        files[0], files[1],
        "EXR files differ between 1 and 2 threads"
    );
    assert_eq!(outputs[0], outputs[1]);
}

/// A ground lit by a sun from +x, and a wall in the plane x = 0 standing on it:
/// the ground's indirect light is bright in front of the lit face (x > 0) and
/// dark behind the wall (x < 0).
fn wall_scene() -> Scene {
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 1.0, 5.0), 40.0));
    desc.materials.push(scenes::lambert(Vec3::splat(0.5)));
    desc.materials.push(Material {
        double_sided: true,
        ..scenes::lambert(Vec3::splat(0.8))
    });
    scenes::push_flat(&mut desc.mesh, &scenes::quad(0.0, 10.0, true), 0);
    let (a, b, c, d) = (
        Vec3::new(0.0, 0.0, -2.0),
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::new(0.0, 1.0, 2.0),
        Vec3::new(0.0, 1.0, -2.0),
    );
    scenes::push_flat(&mut desc.mesh, &[[a, b, c], [a, c, d]], 1);
    desc.lights.push(PunctualLight::Directional {
        direction: Vec3::new(-1.0, -1.0, 0.0).normalize(),
        irradiance: Rgb::splat(3.0),
    });
    Scene::from_description(Path::new("wall"), desc, None)
}

/// Neighbour clamping removes a planted leak. Records on the ground along a
/// line across the wall get their radius ½ · min hit distance (≈ half their
/// distance to the wall); one record in front of the lit face is planted with
/// R = 1, as if its gather rays had all missed the wall, so its sphere reaches
/// behind the wall. At a point behind the wall the lookup then returns light
/// from the lit side (measured: +258 % vs a fresh 48 × 144 gather; bound > 50 %);
/// neighbour clamping shrinks the planted radius to R_j + ‖p_i − p_j‖ of its
/// neighbours and the lookup agrees with the fresh gather (bound 15 %: the
/// remaining error is gather noise and interpolation; measured 0.4 %).
#[test]
fn neighbour_clamping_removes_planted_leak() {
    let scene = wall_scene();
    let m = 24;
    let record_at = |x: f32, key: u32| {
        let p = Vec3::new(x, 0.0, 0.0);
        let g = gather_deep(&scene, p, Vec3::Y, m, key, 8);
        IrradianceRecord {
            p,
            n: Vec3::Y,
            irradiance: g.irradiance,
            grad_t: g.grad_t,
            grad_r: g.grad_r,
            radius: 0.5 * g.min_distance,
            geometric_radius: 0.5 * g.min_distance,
            pixel_footprint: 0.01,
            pixel: [0, 0],
            pass: 0,
        }
    };
    let mut records: Vec<IrradianceRecord> = (1..=6)
        .flat_map(|i| [-0.1 * i as f32, 0.1 * i as f32])
        .enumerate()
        .map(|(k, x)| record_at(x, k as u32 + 10))
        .collect();
    let mut planted = record_at(0.15, 99);
    planted.radius = 1.0;
    records.push(planted);

    let query = Vec3::new(-0.25, 0.0, 0.0);
    let truth = gather_deep(&scene, query, Vec3::Y, 48, 7, 8).irradiance;
    let metric = Metric::new(CacheMetric::TabellionLamorlette, 1.0, 10.0);
    let lookup = |records: Vec<IrradianceRecord>| {
        let mut cache = IrradianceCache {
            records,
            use_gradients: true,
            ..IrradianceCache::default()
        };
        cache.rebuild_index(1.0);
        cache
            .lookup(query, Vec3::Y, &metric)
            .expect("a record covers the query")
    };
    let error = |e: Rgb| ((e - truth).abs() / truth).max_element();

    let leaked = lookup(records.clone());
    eprintln!(
        "truth {truth}, without clamping {leaked} ({:+.0} %)",
        100.0 * error(leaked)
    );
    assert!(error(leaked) > 0.5, "no leak planted: {leaked} vs {truth}");

    let shrunk = neighbour_clamp(&mut records, 0);
    let clamped = lookup(records.clone());
    eprintln!(
        "with clamping ({shrunk} radii shrunk) {clamped} ({:+.0} %)",
        100.0 * error(clamped)
    );
    assert!(records.last().unwrap().radius < 0.2);
    assert!(error(clamped) < 0.15, "leak remains: {clamped} vs {truth}");
}
