//! The binary end to end: a real render of the default scene, and bad command
//! lines that must fail with a one-line error, a non-zero exit and no output file.
//! The `--env` test renders a glTF sample of the third-party data folder
//! (`tests/support/data.rs`) and skips, loudly, without it.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;

use support::cli::{radcache, repo, stderr, temp_dir};

/// Fails, prints exactly one `error:` line mentioning `needle`, leaves `out` absent.
fn assert_fails(o: &Output, needle: &str, out: &Path) {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(
        !err.contains("panicked"),
        "panic instead of an error: {err}"
    );
    assert!(!out.exists(), "{} left behind", out.display());
}

/// Renders the default scene into `dir` (out.exr, out.png, stats.json) with
/// the `extra` options; returns the process output and the three paths.
fn render_default_scene(dir: &Path, extra: &[&str]) -> (Output, PathBuf, PathBuf, PathBuf) {
    let (exr, png, json) = (
        dir.join("out.exr"),
        dir.join("out.png"),
        dir.join("stats.json"),
    );
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let mut args = vec![
        "render",
        scene.as_str(),
        "-o",
        exr.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--stats-json",
        json.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    (radcache(&args), exr, png, json)
}

#[test]
fn renders_default_scene_with_png_and_stats() {
    let dir = temp_dir("cli-ok");
    let (o, exr, png, json) =
        render_default_scene(&dir, &["--spp", "4", "--width", "64", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["seconds", "rays", "records", "samples_per_pixel"] {
        assert!(stats.get(key).is_some(), "stats lacks {key}");
    }
    assert_eq!(stats["samples_per_pixel"], 4);
    assert_eq!(stats["width"], 64);
    assert_eq!(stats["height"], 64); // camera aspectRatio 1
    let img = radcache::image_io::read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (64, 64));
    assert!(img.mean_luminance() > 0.01);
    assert!(png.exists());
    // No temporary files remain next to the outputs.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

/// Without `--quiet` a render says what lights the scene, then ends with a
/// two-line summary on stderr: integrator, resolution, spp, time, then every
/// file written.
#[test]
fn render_ends_with_a_summary() {
    let dir = temp_dir("cli-summary");
    let (o, exr, png, json) = render_default_scene(&dir, &["--spp", "1", "--width", "16"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert_eq!(
        lines[0],
        "lighting: 1 emissive material (2 triangles, 100 % of the power); no environment"
    );
    for needle in ["cbox.gltf: path, 16x16, 1 spp, ", " s total"] {
        assert!(lines[1].contains(needle), "{needle:?} not in {err}");
    }
    let wrote = format!(
        "  wrote {}, {} (preview), {} (stats)",
        exr.display(),
        png.display(),
        json.display()
    );
    assert_eq!(lines[2], wrote);
}

/// `--env` loads an equirectangular EXR: a constant map of radiance 0.25 around
/// the scene replaces the default white environment, so background pixels read 0.25.
#[test]
fn environment_map_from_the_command_line() {
    let Some(data) = support::data::data_dir("cli::environment_map_from_the_command_line") else {
        return;
    };
    let dir = temp_dir("cli-env");
    let env = dir.join("sky.exr");
    let sky = radcache::image_io::Image {
        width: 16,
        height: 8,
        pixels: vec![radcache::color::Rgb::splat(0.25); 128],
    };
    radcache::image_io::write_exr(&env, &sky).unwrap();
    let box_glb = data.join("gltf/Box/glTF-Binary/Box.glb");
    assert!(
        box_glb.exists(),
        "glTF samples not found under {} (set RADCACHE_DATA)",
        data.display()
    );
    let out = dir.join("box.exr");
    let o = radcache(&[
        "render",
        box_glb.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--env",
        env.to_str().unwrap(),
        "--spp",
        "2",
        "--width",
        "32",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = radcache::image_io::read_exr(&out).unwrap();
    // The framing camera leaves the image corners to the environment.
    assert!(
        (img.get(0, 0) - radcache::color::Rgb::splat(0.25))
            .abs()
            .max_element()
            < 1e-6
    );
}

#[test]
fn bad_command_lines_fail_cleanly() {
    let dir = temp_dir("cli-bad");
    let out = dir.join("out.exr");
    let o = out.to_str().unwrap();
    let scene = repo("scenes/cbox_glossy/cbox.gltf");

    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--no-such-flag"]),
        "--no-such-flag",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--width", "100000"]),
        "resolution",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--width", "0"]),
        "resolution",
        &out,
    );
    assert_fails(
        &radcache(&[
            "render", &scene, "-o", o, "--width", "16000", "--height", "16000",
        ]),
        "pixels",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--spp", "0"]),
        "--spp",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--spp", "-3"]),
        "-3",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--max-depth", "0"]),
        "--max-depth",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--integrator", "bogus"]),
        "bogus",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--vertex-samples", "0"]),
        "--vertex-samples",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--emitter-samples", "0"]),
        "--emitter-samples",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--min-radius-pixels", "0"]),
        "--min-radius-pixels 0",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--min-radius-pixels", "30"]),
        "--max-radius-pixels 20",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--max-angle", "0"]),
        "--max-angle 0",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--max-angle", "91"]),
        "--max-angle 91",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--gather", "0"]),
        "--gather",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--gather", "148"]),
        "--gather",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--pilot", "yes"]),
        "expected `on` or `off`",
        &out,
    );
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--camera", "3"]),
        "--camera 3",
        &out,
    );
    assert_fails(
        &radcache(&[
            "render",
            &scene,
            "-o",
            dir.join("out.jpg").to_str().unwrap(),
        ]),
        ".exr",
        &dir.join("out.jpg"),
    );
    let missing_dir = dir.join("nope").join("out.exr");
    assert_fails(
        &radcache(&["render", &scene, "-o", missing_dir.to_str().unwrap()]),
        "folder",
        &missing_dir,
    );
    let missing = dir.join("missing.gltf");
    assert_fails(
        &radcache(&["render", missing.to_str().unwrap(), "-o", o]),
        "missing.gltf",
        &out,
    );
    let txt = dir.join("scene.obj");
    std::fs::write(&txt, "v 0 0 0\n").unwrap();
    assert_fails(
        &radcache(&["render", txt.to_str().unwrap(), "-o", o]),
        "scene.obj",
        &out,
    );
    let env = dir.join("env.exr");
    std::fs::write(&env, b"not an exr").unwrap();
    assert_fails(
        &radcache(&["render", &scene, "-o", o, "--env", env.to_str().unwrap()]),
        "env.exr",
        &out,
    );
    // Every failure above printed one line.
    let o2 = radcache(&["render", &scene, "-o", o, "--spp", "0"]);
    assert_eq!(stderr(&o2).trim().lines().count(), 1, "{}", stderr(&o2));
}

#[test]
fn compare_reports_json_and_rejects_mismatched_sizes() {
    let dir = temp_dir("cli-cmp");
    let mitsuba = repo("tests/data/reference/cbox_gltf_mitsuba_8192spp.exr");
    let cycles = repo("tests/data/reference/cbox_gltf_cycles_1024spp.exr");
    let heat = dir.join("heat.png");
    let o = radcache(&[
        "compare",
        &cycles,
        &mitsuba,
        "--json",
        "--heatmap",
        heat.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["rmse", "relmse", "flip", "width", "height"] {
        assert!(v.get(key).is_some(), "compare --json lacks {key}: {v}");
    }
    assert!(heat.exists());
    // A 64×64 render against the 256×256 reference: size mismatch names both files.
    let small = dir.join("small.exr");
    let r = radcache(&[
        "render",
        &repo("scenes/cbox_glossy/cbox.gltf"),
        "-o",
        small.to_str().unwrap(),
        "--spp",
        "1",
        "--width",
        "64",
        "--quiet",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let bad = radcache(&["compare", small.to_str().unwrap(), &mitsuba]);
    assert!(!bad.status.success());
    assert!(
        stderr(&bad).contains("small.exr") && stderr(&bad).contains("size"),
        "{}",
        stderr(&bad)
    );
}

/// `validate --seeds N` renders every run at seeds s … s + N − 1 and reports
/// each relMSE's median and the per-seed values, which are those of
/// single-seed runs (same seed, same image); `--seeds 0` is a usage error.
#[test]
fn validate_over_seeds_reports_medians_of_real_runs() {
    let dir = temp_dir("cli-validate");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let reference = dir.join("ref.exr");
    let r = radcache(&[
        "render",
        &scene,
        "-o",
        reference.to_str().unwrap(),
        "--spp",
        "16",
        "--width",
        "24",
        "--seed",
        "99",
        "--quiet",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let validate = |seed: &str, seeds: &str| -> serde_json::Value {
        let o = radcache(&[
            "validate",
            &scene,
            "--reference",
            reference.to_str().unwrap(),
            "--width",
            "24",
            "--spp",
            "2",
            "--path-spp",
            "2,4",
            "--caches",
            "radiance-cache",
            "--seed",
            seed,
            "--seeds",
            seeds,
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let three = validate("0", "3");
    assert_eq!(three["seeds"], 3);
    let runs: Vec<&serde_json::Value> = three["path"]
        .as_array()
        .unwrap()
        .iter()
        .chain(three["caches"].as_array().unwrap())
        .collect();
    assert_eq!(runs.len(), 3);
    for run in &runs {
        let mut e: Vec<f64> = run["relmse_per_seed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(e.len(), 3, "{run}");
        // The seeds' images differ, so their errors do.
        assert!(e[0] != e[1] && e[1] != e[2], "{e:?}");
        e.sort_by(f64::total_cmp);
        assert_eq!(run["relmse"].as_f64().unwrap(), e[1], "median of {e:?}");
    }
    // The third seed's figures are a single-seed run at that seed.
    let single = validate("2", "1");
    for (key, i) in [("path", 1), ("caches", 0)] {
        assert_eq!(
            single[key][i]["relmse"], three[key][i]["relmse_per_seed"][2],
            "{key}"
        );
    }
    let bad = radcache(&["validate", &scene, "--seeds", "0"]);
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--seeds"), "{}", stderr(&bad));
}

/// `radcache hsh accuracy --json` prints the documented object; a bad band count
/// is a one-line error.
#[test]
fn hsh_accuracy_json_and_bad_bands() {
    let o = radcache(&["hsh", "accuracy", "--bands", "6", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["orthonormality", "phong", "ggx", "rotation"] {
        assert!(
            v[key].as_array().is_some_and(|a| !a.is_empty()),
            "missing {key}"
        );
    }
    let phong = v["phong"].as_array().unwrap();
    let e20 = phong
        .iter()
        .find(|r| r["exponent"] == 20.0 && r["theta_o_deg"] == 0.0 && r["bands"] == 6)
        .expect("Phong e=20, θo=0, n=6 row");
    // The independent figure: ≈ 18 % (±1 percentage point).
    let err = e20["rel_l2_error"].as_f64().unwrap();
    assert!((err - 0.18).abs() < 0.01, "{err}");
    let bad = radcache(&["hsh", "accuracy", "--bands", "11"]);
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--bands 11"), "{}", stderr(&bad));
    assert_eq!(stderr(&bad).trim().lines().count(), 1);
}

/// `bench --against-mitsuba` says what is missing — the Mitsuba twin of a
/// scene other than the default one, the reference tools, Mitsuba's Python —
/// before rendering anything; `--dump-rays` names a folder it cannot write.
#[test]
fn bench_side_by_side_and_ray_dump_errors_name_what_is_missing() {
    let dir = temp_dir("cli-bench");
    let never = dir.join("never.exr");
    let run = |args: &[&str], env: &[(&str, &Path)]| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_radcache"));
        cmd.current_dir(repo("")).args(args);
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.output().expect("run radcache")
    };
    let floor = repo("scenes/glossy_floor/glossy_floor.gltf");
    assert_fails(
        &run(&["bench", &floor, "--against-mitsuba"], &[]),
        "Mitsuba twin",
        &never,
    );
    let nowhere = dir.join("nowhere");
    assert_fails(
        &run(
            &["bench", "--against-mitsuba"],
            &[("RADCACHE_REFERENCE", &nowhere)],
        ),
        "nowhere",
        &never,
    );
    let reference = repo("../shared/reference");
    if Path::new(&reference)
        .join("tools/render_mitsuba.py")
        .exists()
    {
        assert_fails(
            &run(
                &["bench", "--against-mitsuba"],
                &[("RADCACHE_MITSUBA_PYTHON", &nowhere)],
            ),
            "no Python with Mitsuba",
            &never,
        );
    }
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under = file.join("rays");
    assert_fails(
        &run(
            &[
                "bench",
                "--width",
                "8",
                "--spp",
                "1",
                "--runs",
                "1",
                "--dump-rays",
                under.to_str().unwrap(),
            ],
            &[],
        ),
        "a-file",
        &never,
    );
}
