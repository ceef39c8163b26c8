//! The lighting policy (`scene::lighting`): when the default environment is
//! added, the line a render prints, `--env none|uniform:…`, and every glTF
//! sample of the data folder rendered visibly at its defaults.

mod support;

use std::path::Path;

use glam::Vec3;
use radcache::color::Rgb;
use radcache::scene::description::{Material, PunctualLight};
use radcache::scene::lighting::EnvironmentSource;
use radcache::scene::lights::Environment;
use radcache::scene::Scene;
use support::cli::{radcache, stderr, temp_dir};
use support::scenes::{camera_at, description, lambert, push_flat, quad};

/// A 10 × 10 m grey floor (area 100 m²) and a 0.2 × 0.2 m emissive square
/// (0.04 m², facing down) of radiance `le` at y = 1, plus a point light if asked.
fn floor_with_lamp(le: f32, point_light: bool, environment: Option<Environment>) -> Scene {
    let mut desc = description(camera_at(Vec3::new(0.0, 1.0, 5.0), 40.0));
    desc.materials.push(lambert(Vec3::splat(0.5)));
    desc.materials.push(Material {
        emissive: Rgb::splat(le),
        ..lambert(Vec3::ZERO)
    });
    push_flat(&mut desc.mesh, &quad(0.0, 5.0, true), 0);
    push_flat(&mut desc.mesh, &quad(1.0, 0.1, false), 1);
    if point_light {
        desc.lights.push(PunctualLight::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            intensity: Rgb::splat(10.0),
            range: f32::INFINITY,
        });
    }
    Scene::from_description(Path::new("floor"), desc, environment)
}

/// Rule 3: a lamp of radiance 1 over 0.04 % of the surface area is decorative
/// (mean irradiance ratio 4e-4, far below the rule's 0.1): the default
/// environment is added and the line says why.
#[test]
fn decorative_emission_gets_the_default_environment() {
    let scene = floor_with_lamp(1.0, false, None);
    assert!(scene.default_environment);
    assert_eq!(scene.lighting.environment, EnvironmentSource::Default);
    assert!(scene.lights.environment.is_some());
    let line = scene.lighting.to_string();
    assert!(
        line.starts_with("lighting: 1 emissive material (2 triangles"),
        "{line}"
    );
    assert!(
        line.contains("default environment, uniform radiance 1"),
        "{line}"
    );
    assert!(line.contains("too weak"), "{line}");
}

/// Rule 2: an emitter brighter than 1 (emissive strength), a punctual light,
/// or emission over much of the surface area lights the scene alone.
#[test]
fn real_lights_keep_the_scene_as_authored() {
    for (what, scene) in [
        ("bright lamp", floor_with_lamp(5.0, false, None)),
        ("point light", floor_with_lamp(1.0, true, None)),
    ] {
        assert!(!scene.default_environment, "{what}");
        assert!(scene.lights.environment.is_none(), "{what}");
        assert!(
            scene.lighting.to_string().ends_with("; no environment"),
            "{what}"
        );
    }
    // A room glowing everywhere at radiance 0.5 (the closed furnace): ratio 0.5.
    let furnace = support::scenes::closed_sphere(0.7, 0.5);
    assert!(!furnace.default_environment);
}

/// Rule 1: a given environment replaces the default; a black one is none.
#[test]
fn given_environments_are_used_as_given() {
    let none = floor_with_lamp(1.0, false, Some(Environment::Uniform(Rgb::ZERO)));
    assert!(!none.default_environment);
    assert!(
        none.lights.environment.is_none(),
        "a black environment is dropped"
    );
    assert_eq!(none.lighting.environment, EnvironmentSource::None);
    let grey = floor_with_lamp(1.0, false, Some(Environment::Uniform(Rgb::splat(0.5))));
    assert_eq!(grey.lighting.environment, EnvironmentSource::Given);
    let line = grey.lighting.to_string();
    assert!(line.contains("+ uniform radiance 0.5 ("), "{line}");
    // Power shares: lamp π·0.04·1 against the environment's 4π²r²·0.5.
    let p = grey.lights.power();
    let share = p.environment / p.total();
    assert!(share > 0.99, "{share}");
}

/// `--env none` turns every light but the file's off; `--env uniform:…`
/// lights a lightless file; malformed values are one-line usage errors.
#[test]
fn env_flag_forms() {
    let dir = temp_dir("lighting-env");
    let scene = support::cli::repo("scenes/cbox_glossy/cbox.gltf");
    let out = dir.join("x.exr");
    let run = |env: &str| {
        radcache(&[
            "render",
            &scene,
            "--integrator",
            "path",
            "--spp",
            "1",
            "--width",
            "16",
            "-o",
            out.to_str().unwrap(),
            "--env",
            env,
        ])
    };
    let o = run("none");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "lighting: 1 emissive material (2 triangles, 100 % of the power); no environment"
        ),
        "{}",
        stderr(&o)
    );
    let o = run("uniform:0.5,0.25,1");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("+ uniform radiance (0.5, 0.25, 1)"),
        "{}",
        stderr(&o)
    );
    for bad in [
        "uniform:",
        "uniform:1,2",
        "uniform:-1",
        "uniform:nan",
        "uniform:a,b,c",
    ] {
        let o = run(bad);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--env"), "{bad}: {}", stderr(&o));
        assert!(!out.exists() || std::fs::remove_file(&out).is_ok());
    }
    let o = run("sunsky:elevation=30,azimuth=180,turbidity=4,albedo=0.1:0.2:0.3");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("+ sun and sky (Hosek–Wilkie; sun elevation 30.0°, turbidity 4)"),
        "{}",
        stderr(&o)
    );
    for (bad, says) in [
        ("sunsky:turbidity=20", "turbidity = 20 is outside [1, 10]"),
        ("sunsky:foo=1", "unknown key `foo`"),
        ("sunsky:elevation", "expected KEY=VALUE"),
        ("sunsky:elevation=95", "elevation must be in"),
        ("sunsky:direction=0:1:0,azimuth=3", "not both"),
        ("sunsky:direction=0:0:0", "direction"),
        ("sunsky:albedo=2", "albedo"),
    ] {
        let o = run(bad);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{bad}: {}", stderr(&o));
    }
    let o = run("/nonexistent/sky.exr");
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("/nonexistent/sky.exr"),
        "{}",
        stderr(&o)
    );
}

/// A scene `.toml` light `type = "sunsky"` is the scene's environment (and
/// `--env` replaces it); two environments, or a bad key, are errors naming
/// the file.
#[test]
fn toml_sunsky_lights() {
    let dir = temp_dir("lighting-toml");
    let gltf = support::cli::repo("scenes/cbox_glossy/cbox.gltf");
    let write = |name: &str, lights: &str| {
        let p = dir.join(name);
        std::fs::write(&p, format!("gltf = {gltf:?}\n{lights}")).unwrap();
        p
    };
    let options = radcache::scene::SceneOptions::default();
    let good = write(
        "sun.toml",
        "[[lights]]\ntype = \"sunsky\"\nelevation = 10\nazimuth = 90\nturbidity = 2\n",
    );
    let scene = radcache::scene::load(&good, &options, None).unwrap();
    let Some(Environment::SunSky(sky)) = &scene.lights.environment else {
        panic!("no sun and sky: {}", scene.lighting);
    };
    assert!(
        (sky.sun_direction() - Vec3::new(10f32.to_radians().cos(), 10f32.to_radians().sin(), 0.0))
            .length()
            < 1e-6
    );
    assert_eq!(scene.lighting.environment, EnvironmentSource::Given);
    let replaced =
        radcache::scene::load(&good, &options, Some(Environment::Uniform(Rgb::ONE))).unwrap();
    assert!(matches!(
        replaced.lights.environment,
        Some(Environment::Uniform(_))
    ));
    for (name, lights, says) in [
        (
            "two.toml",
            "[[lights]]\ntype = \"sunsky\"\n[[lights]]\ntype = \"environment\"\nradiance = 1\n",
            "2 environments",
        ),
        (
            "key.toml",
            "[[lights]]\ntype = \"sunsky\"\nheight = 3\n",
            "height",
        ),
        (
            "range.toml",
            "[[lights]]\ntype = \"sunsky\"\nturbidity = 0.5\n",
            "turbidity",
        ),
    ] {
        let path = write(name, lights);
        let e = radcache::scene::load(&path, &options, None)
            .err()
            .expect(name)
            .to_string();
        assert!(e.contains(name) && e.contains(says), "{name}: {e}");
    }
}

/// Every glTF sample of the data folder at its defaults, at a tiny size:
/// either it renders and is not black (mean luminance > 0.02, the issue's
/// "almost black"), or it requires an extension radcache lacks and says so;
/// each prints the lighting line and a warning per unsupported feature.
#[test]
fn every_sample_asset_renders_visibly() {
    let Some(data) = support::data::data_dir("every_sample_asset_renders_visibly") else {
        return;
    };
    let mut files: Vec<_> = walk(&data.join("gltf"))
        .into_iter()
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{} glTF samples", files.len());
    let dir = temp_dir("lighting-samples");
    // Features the samples are known to use (data folder README): each must
    // be named in a warning line.
    let expected_warnings = [("Cameras.gltf", "orthographic camera")];
    for file in &files {
        let name = file.file_name().unwrap().to_str().unwrap();
        let stats = dir.join(format!("{name}.json"));
        let o = radcache(&[
            "render",
            file.to_str().unwrap(),
            "--integrator",
            "path",
            "--spp",
            "4",
            "--width",
            "32",
            "-o",
            dir.join(format!("{name}.exr")).to_str().unwrap(),
            "--stats-json",
            stats.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        if !o.status.success() {
            assert!(
                err.contains("requires the extension")
                    && err.contains(name)
                    && err.lines().count() == 1,
                "{name}: failed without naming a required extension: {err}"
            );
            continue;
        }
        assert_eq!(err.matches("lighting: ").count(), 1, "{name}: {err}");
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        let mean = json["mean_luminance"].as_f64().unwrap();
        assert!(
            mean > 0.02,
            "{name}: mean luminance {mean} (almost black)\n{err}"
        );
        // The policy's choice where the data folder's README says what a file has:
        // the bevy box and the emissive-strength spheres are lit by their
        // emitters (strength > 1); the files without lights get the default.
        let default_env = json["default_environment"].as_bool().unwrap();
        match name {
            "CornellBox.glb" | "EmissiveStrengthTest.glb" => assert!(!default_env, "{name}: {err}"),
            "MetalRoughSpheresNoTextures.glb" | "Box.glb" => assert!(default_env, "{name}: {err}"),
            _ => {}
        }
        let warnings = json["unsupported"].as_array().unwrap();
        assert_eq!(
            err.matches("warning: ").count(),
            warnings.len(),
            "{name}: {err}"
        );
        for (file, feature) in expected_warnings {
            if name == file {
                assert!(
                    warnings
                        .iter()
                        .any(|w| w.as_str().unwrap().contains(feature)),
                    "{name}: {err}"
                );
            }
        }
        // --strict turns the warnings into one error naming the file.
        let strict = radcache(&[
            "render",
            file.to_str().unwrap(),
            "--integrator",
            "path",
            "--spp",
            "1",
            "--width",
            "8",
            "-o",
            dir.join("strict.exr").to_str().unwrap(),
            "--strict",
        ]);
        assert_eq!(
            strict.status.success(),
            warnings.is_empty(),
            "{name}: {}",
            stderr(&strict)
        );
        if !warnings.is_empty() {
            let e = stderr(&strict);
            assert!(
                e.contains("--strict") && e.contains(name) && e.lines().count() == 1,
                "{e}"
            );
        }
    }
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
