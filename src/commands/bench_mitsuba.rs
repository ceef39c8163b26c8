//! `radcache bench --against-mitsuba [XML]`: radcache and Mitsuba 3 rendering
//! the same scene side by side in one run, so their ratio of samples per
//! second is measured under the same machine load.
//!
//! - Mitsuba: `render_mitsuba.py` of the reference tools (`RADCACHE_REFERENCE`,
//!   default the repository's `../shared/reference`) with its Python
//!   (`RADCACHE_MITSUBA_PYTHON`, default the venv `tools/setup.sh` makes). Its
//!   figure is the median render time with the kernel already compiled
//!   (the script's warm-up pass and scene loading excluded).
//! - radcache: `radcache render` as a child process at Mitsuba's resolution,
//!   timed as a whole process (loading, BVH build, render, EXR writing), the
//!   median over the same number of runs. The child gets the scene,
//!   `--integrator`, `--spp`, `--max-depth`, `--seed`, `--threads` and `--env`;
//!   other options keep their defaults.
//!
//! The XML is the scene's Mitsuba twin; for the default scene it is the
//! reference's `cbox_glossy/cbox_gltf.xml`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::{json, Value};

use super::bench::median;
use crate::cli::BenchArgs;
use crate::error::Error;

fn usage(message: String) -> Error {
    Error::Usage(message)
}

/// The reference folder (holding `tools/` and `cbox_glossy/`).
fn reference_dir() -> PathBuf {
    std::env::var_os("RADCACHE_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference"))
}

/// The Python that has Mitsuba 3 installed.
fn mitsuba_python() -> PathBuf {
    std::env::var_os("RADCACHE_MITSUBA_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let home = std::env::var_os("HOME").unwrap_or_default();
            PathBuf::from(home).join(".cache/radcache-reference-venv/bin/python")
        })
}

/// Run both renderers `runs` times each and report the ratio.
pub fn run(args: &BenchArgs, scene: &Path, xml: Option<&Path>) -> Result<(), Error> {
    let reference = reference_dir();
    let script = reference.join("tools/render_mitsuba.py");
    let python = mitsuba_python();
    let xml = match xml {
        Some(x) => x.to_path_buf(),
        None if scene.ends_with("scenes/cbox_glossy/cbox.gltf") => {
            reference.join("cbox_glossy/cbox_gltf.xml")
        }
        None => {
            return Err(usage(format!(
                "--against-mitsuba: {} is not the default scene; name its Mitsuba twin (--against-mitsuba FILE.xml)",
                scene.display()
            )))
        }
    };
    for (what, path) in [("Mitsuba scene", &xml), ("render_mitsuba.py", &script)] {
        if !path.exists() {
            return Err(usage(format!(
                "--against-mitsuba: {what} not found at {} (set RADCACHE_REFERENCE)",
                path.display()
            )));
        }
    }
    if !python.exists() {
        return Err(usage(format!(
            "--against-mitsuba: no Python with Mitsuba at {} (run {}/tools/setup.sh or set RADCACHE_MITSUBA_PYTHON)",
            python.display(),
            reference.display()
        )));
    }
    let o = &args.options;
    let runs = args.runs.max(1);
    let work =
        std::env::temp_dir().join(format!("radcache-against-mitsuba-{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(|e| Error::File {
        path: work.clone(),
        message: e.to_string(),
    })?;
    let result = side_by_side(args, scene, &xml, &script, &python, &work, runs);
    let _ = std::fs::remove_dir_all(&work);
    let (mitsuba, radcache_seconds, res) = result?;

    let pixels = (res.0 * res.1) as f64;
    let ours = pixels * o.spp as f64 / median(radcache_seconds.clone());
    let theirs = mitsuba["samples_per_s"].as_f64().unwrap_or(f64::NAN);
    let integrator = o.integrator.name();
    let report = json!({
        "scene": scene.display().to_string(),
        "mitsuba_scene": xml.display().to_string(),
        "width": res.0,
        "height": res.1,
        "spp": o.spp,
        "max_depth": o.max_depth,
        "runs": runs,
        "integrator": integrator,
        "radcache_seconds": radcache_seconds,
        "radcache_samples_per_second": ours,
        "mitsuba": mitsuba,
        "mitsuba_samples_per_second": theirs,
        "ratio": ours / theirs,
    });
    if args.json {
        println!("{report}");
    } else {
        println!(
            "{} vs {}: {}x{}, {} spp, max depth {}, median of {runs}\n  radcache {integrator:<16} {:6.3} s  {:7.3} M samples/s  (whole process)\n  Mitsuba {:<17} {:6.3} s  {:7.3} M samples/s  (render; warm-up {} s excluded)\n  ratio                    {:6.3}×",
            scene.display(),
            xml.display(),
            res.0,
            res.1,
            o.spp,
            o.max_depth,
            median(radcache_seconds),
            ours * 1e-6,
            mitsuba["variant"].as_str().unwrap_or("?"),
            mitsuba["median_s"].as_f64().unwrap_or(f64::NAN),
            theirs * 1e-6,
            mitsuba["warmup_s"],
            ours / theirs,
        );
    }
    Ok(())
}

/// Mitsuba's JSON record, radcache's wall seconds per run, the resolution.
#[allow(clippy::type_complexity)]
fn side_by_side(
    args: &BenchArgs,
    scene: &Path,
    xml: &Path,
    script: &Path,
    python: &Path,
    work: &Path,
    runs: usize,
) -> Result<(Value, Vec<f64>, (u64, u64)), Error> {
    let o = &args.options;
    let out = Command::new(python)
        .arg(script)
        .arg(xml)
        .args(["--spp", &o.spp.to_string()])
        .args(["--max-depth", &o.max_depth.to_string()])
        .args(["--runs", &runs.to_string()])
        .args(["--seed", &o.seed.to_string()])
        .arg("--out")
        .arg(work.join("mitsuba.exr"))
        .output()
        .map_err(|e| usage(format!("{}: {e}", python.display())))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mitsuba: Value = stdout
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l).ok())
        .filter(|_| out.status.success())
        .ok_or_else(|| {
            usage(format!(
                "{}: Mitsuba failed: {}",
                script.display(),
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            ))
        })?;
    let res = (
        mitsuba["res"][0].as_u64().unwrap_or(0),
        mitsuba["res"][1].as_u64().unwrap_or(0),
    );
    let exe = std::env::current_exe().map_err(|e| usage(format!("radcache executable: {e}")))?;
    let integrator = o.integrator.name();
    let mut seconds = Vec::with_capacity(runs);
    for _ in 0..runs {
        let mut cmd = Command::new(&exe);
        cmd.arg("render")
            .arg(scene)
            .args(["--integrator", integrator])
            .args(["--spp", &o.spp.to_string()])
            .args(["--width", &res.0.to_string()])
            .args(["--height", &res.1.to_string()])
            .args(["--max-depth", &o.max_depth.to_string()])
            .args(["--seed", &o.seed.to_string()])
            .arg("-o")
            .arg(work.join("radcache.exr"));
        if let Some(t) = o.threads {
            cmd.args(["--threads", &t.to_string()]);
        }
        if let Some(env) = &o.env {
            cmd.arg("--env").arg(env.to_string());
        }
        let t = Instant::now();
        let out = cmd
            .output()
            .map_err(|e| usage(format!("{}: {e}", exe.display())))?;
        seconds.push(t.elapsed().as_secs_f64());
        if !out.status.success() {
            return Err(usage(format!(
                "radcache render failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
    }
    Ok((mitsuba, seconds, res))
}
