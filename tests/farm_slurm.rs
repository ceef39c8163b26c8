//! Farm rendering on Slurm (farm/slurm/, issue 24): one cache fill job, a job
//! array of 3 row-band jobs and an assemble job must give the image that a
//! single `radcache render` gives, bit for bit.
//!
//! Needs a running Slurm cluster whose nodes see this machine's /tmp (the
//! local one of `farm/slurm/start-local-cluster.sh`). Without `sbatch` on PATH
//! the end-to-end test prints one `SKIPPED:` line and passes, unless
//! `RADCACHE_REQUIRE_SLURM=1` (as in CI), where it fails. The tests of
//! submit.sh's refusals need no Slurm.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The render options of the farm and of the single-process render.
const OPTIONS: [&str; 6] = [
    "--integrator",
    "radiance-cache",
    "--width",
    "48",
    "--spp",
    "4",
];

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A fresh folder under the temporary directory (/tmp: on the local cluster
/// slurmd runs as root on this host and writes there).
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radcache-farm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `program` in one of the folders of PATH.
fn on_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

fn require_slurm() -> bool {
    std::env::var("RADCACHE_REQUIRE_SLURM").is_ok_and(|v| !v.is_empty() && v != "0")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Every job log of a farm output folder, for a failure message.
fn job_logs(outdir: &Path) -> String {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(outdir.join("logs"))
        .map(|dir| dir.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    logs.sort();
    let mut all = String::new();
    for log in logs {
        let body = std::fs::read_to_string(&log).unwrap_or_else(|e| format!("(unreadable: {e})"));
        all += &format!("----- {} -----\n{body}\n", log.display());
    }
    if all.is_empty() {
        all = format!("(no job logs in {}/logs)\n", outdir.display());
    }
    all
}

/// submit.sh run by the bash found on PATH, with `path` as the script's PATH
/// (None: this process's).
fn submit(args: &[&str], path: Option<&Path>) -> Output {
    let bash = on_path("bash").unwrap_or_else(|| PathBuf::from("/bin/bash"));
    let mut cmd = Command::new(bash);
    cmd.arg(repo("farm/slurm/submit.sh")).args(args);
    cmd.env("RADCACHE_BIN", env!("CARGO_BIN_EXE_radcache"));
    if let Some(path) = path {
        cmd.env("PATH", path);
    }
    cmd.output().expect("run farm/slurm/submit.sh")
}

#[test]
fn farm_render_is_bit_identical_to_the_single_process_render() {
    if let Some(dir) = farm_matches_one_process("bits", &[]) {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The same with the fill distributed: each overture pass as a job array of
/// two shares and a merge job; the farm's cache file is also the one
/// `radcache cache fill` writes in one process, byte for byte.
#[test]
fn distributed_fill_farm_is_bit_identical_to_one_process() {
    if let Some(dir) = farm_matches_one_process("shares", &["--fill-shares", "2"]) {
        let scene = repo("scenes/cbox_glossy/cbox.gltf");
        let single = dir.join("single.rcache");
        let out = Command::new(env!("CARGO_BIN_EXE_radcache"))
            .args(["cache", "fill", scene.to_str().unwrap(), "-o"])
            .arg(&single)
            .args(OPTIONS)
            .output()
            .expect("run radcache cache fill");
        assert!(out.status.success(), "cache fill: {}", text(&out.stderr));
        assert!(
            std::fs::read(&single).unwrap()
                == std::fs::read(dir.join("farm/cache.rcache")).unwrap(),
            "the farm's distributed fill wrote another cache file than one process\njob logs:\n{}",
            job_logs(&dir.join("farm"))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// submit.sh with `extra` options, 3 tiles, then the pixels against one
/// process's render; returns the work folder (None: skipped, no Slurm).
fn farm_matches_one_process(name: &str, extra: &[&str]) -> Option<PathBuf> {
    if on_path("sbatch").is_none() {
        assert!(
            !require_slurm(),
            "RADCACHE_REQUIRE_SLURM is set but sbatch is not on PATH \
             (farm/slurm/start-local-cluster.sh starts a local cluster)"
        );
        eprintln!(
            "SKIPPED: farm_slurm: sbatch not on PATH (start a cluster with \
             farm/slurm/start-local-cluster.sh; RADCACHE_REQUIRE_SLURM=1 makes this a failure)"
        );
        return None;
    }
    let dir = temp_dir(name);
    let farm = dir.join("farm");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let scene = scene.to_str().unwrap();

    let mut args = vec![
        scene,
        farm.to_str().unwrap(),
        "--tiles",
        "3",
        "--wait",
        "--timeout",
        "600",
    ];
    args.extend(extra);
    args.push("--");
    args.extend(OPTIONS);
    let out = submit(&args, None);
    assert!(
        out.status.success(),
        "submit.sh failed ({}):\nstdout:\n{}\nstderr:\n{}\njob logs:\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr),
        job_logs(&farm)
    );

    let full = dir.join("full.exr");
    let single = Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args(["render", scene, "-o", full.to_str().unwrap()])
        .args(OPTIONS)
        .output()
        .expect("run radcache render");
    assert!(
        single.status.success(),
        "single-process render failed: {}",
        text(&single.stderr)
    );

    let farmed = radcache::image_io::read_exr(&farm.join("image.exr"))
        .unwrap_or_else(|e| panic!("{e}\njob logs:\n{}", job_logs(&farm)));
    let reference = radcache::image_io::read_exr(&full).unwrap();
    assert_eq!(
        (farmed.width, farmed.height),
        (reference.width, reference.height),
        "image size; job logs:\n{}",
        job_logs(&farm)
    );
    let bits = |c: radcache::color::Rgb| c.to_array().map(f32::to_bits);
    let differing: Vec<usize> = (0..reference.pixels.len())
        .filter(|&i| bits(farmed.pixels[i]) != bits(reference.pixels[i]))
        .collect();
    if let Some(&first) = differing.first() {
        let (x, y) = (first % reference.width, first / reference.width);
        panic!(
            "{} of {} pixels differ from the single-process render; first ({x}, {y}): \
             farm {:?}, single {:?}\njob logs:\n{}",
            differing.len(),
            reference.pixels.len(),
            farmed.pixels[first],
            reference.pixels[first],
            job_logs(&farm)
        );
    }
    Some(dir)
}

/// `--frames`: a job array of whole frames of the animated Cornell box, each
/// bit-identical to `radcache render --frames F..F` in one process.
#[test]
fn farm_frames_match_one_process() {
    if on_path("sbatch").is_none() {
        assert!(
            !require_slurm(),
            "RADCACHE_REQUIRE_SLURM is set but sbatch is not on PATH"
        );
        eprintln!("SKIPPED: farm_slurm frames: sbatch not on PATH");
        return;
    }
    let dir = temp_dir("frames");
    let farm = dir.join("farm");
    let scene = repo("scenes/cbox_animated/cbox_animated.gltf");
    let scene = scene.to_str().unwrap();
    let options = [
        "--integrator",
        "radiance-cache",
        "--width",
        "32",
        "--spp",
        "2",
    ];
    let mut args = vec![
        scene,
        farm.to_str().unwrap(),
        "--frames",
        "0..2",
        "--wait",
        "--timeout",
        "600",
        "--",
    ];
    args.extend(options);
    let out = submit(&args, None);
    assert!(
        out.status.success(),
        "submit.sh --frames failed:\n{}\n{}\njob logs:\n{}",
        text(&out.stdout),
        text(&out.stderr),
        job_logs(&farm)
    );
    for frame in 0..=2 {
        let single = dir.join(format!("single_{frame}.exr"));
        let range = format!("{frame}..{frame}");
        let run = Command::new(env!("CARGO_BIN_EXE_radcache"))
            .args([
                "render",
                scene,
                "--frames",
                &range,
                "-o",
                single.to_str().unwrap(),
            ])
            .args(options)
            .output()
            .expect("run radcache render");
        assert!(run.status.success(), "{}", text(&run.stderr));
        let farmed = farm.join(format!("frame_{frame:04}.exr"));
        assert!(
            std::fs::read(&single).unwrap() == std::fs::read(&farmed).unwrap_or_default(),
            "frame {frame} from the farm differs from one process's\njob logs:\n{}",
            job_logs(&farm)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// With a PATH that has no sbatch, submit.sh says so in one line and exits 1.
#[test]
fn submit_without_slurm_says_it_is_not_installed() {
    let dir = temp_dir("no-slurm");
    let empty_path = dir.join("bin");
    std::fs::create_dir_all(&empty_path).unwrap();
    let outdir = dir.join("out");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let out = submit(
        &[
            scene.to_str().unwrap(),
            outdir.to_str().unwrap(),
            "--tiles",
            "2",
        ],
        Some(&empty_path),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("Slurm is not installed (sbatch not found"),
        "stderr: {err}"
    );
    assert_eq!(err.lines().count(), 1, "one error line: {err}");
    assert!(!outdir.exists(), "{} created", outdir.display());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Refusals that come before any Slurm command: frames with tiles, a bad
/// frame range, a bad tile count, options that submit.sh sets itself.
#[test]
fn submit_refuses_bad_arguments() {
    let dir = temp_dir("bad-args");
    let outdir = dir.join("out");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let (scene, outdir_s) = (scene.to_str().unwrap(), outdir.to_str().unwrap());
    let cases: [(&[&str], &str); 5] = [
        (
            &[scene, outdir_s, "--tiles", "2", "--frames", "1..10"],
            "leave out --tiles",
        ),
        (
            &[scene, outdir_s, "--frames", "5..2"],
            "FIRST must be <= LAST",
        ),
        (
            &[scene, outdir_s, "--tiles", "0"],
            "--tiles must be an integer >= 1",
        ),
        (&[scene, outdir_s], "--tiles N is required"),
        (
            &[scene, outdir_s, "--tiles", "2", "--", "--tile", "1/2"],
            "set by submit.sh",
        ),
    ];
    for (args, needle) in cases {
        let out = submit(args, Some(&dir));
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?} should say {needle:?}: {err}"
        );
        assert!(!outdir.exists(), "{args:?} created {}", outdir.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
