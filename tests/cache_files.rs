//! Cache files (`.rcache`): a render from a filled file is bit-identical to
//! one process's render, files round-trip exactly, a second view extends a
//! file, and every kind of bad file is refused with one line naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use radcache::cache::file::{self, Payload};

fn radcache(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args(args)
        .output()
        .expect("run radcache")
}

fn repo(path: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(path)
        .display()
        .to_string()
}

fn work(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cache-files-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("work folder");
    dir
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn ok(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Small renders: the Cornell box at 40 px, 2 spp, a coarse gather.
const OPTIONS: [&str; 6] = ["--width", "40", "--spp", "2", "--gather", "6"];

fn options(integrator: &str) -> Vec<&str> {
    let mut v = vec!["--integrator", integrator, "-q"];
    v.extend(OPTIONS);
    v
}

/// Render once in one process; fill a file, render from it (at 1 and 2
/// threads): the EXRs are the same bytes, and the render's --cache-out
/// equals the fill's file (the fill runs exactly the render's filling phases).
#[test]
fn render_from_a_filled_file_is_bit_identical() {
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    for integrator in ["radiance-cache", "irradiance-cache"] {
        let dir = work(integrator);
        let (full, out_cache) = (dir.join("full.exr"), dir.join("render.rcache"));
        let mut args = vec!["render", &scene, "-o"];
        let full_s = s(&full);
        let out_cache_s = s(&out_cache);
        args.extend([full_s.as_str(), "--cache-out", &out_cache_s]);
        args.extend(options(integrator));
        ok(&radcache(&args), "single-process render");

        let filled = s(&dir.join("filled.rcache"));
        let mut args = vec!["cache", "fill", &scene, "-o", &filled];
        args.extend(options(integrator));
        ok(&radcache(&args), "cache fill");
        assert!(
            std::fs::read(&out_cache).expect("render's cache")
                == std::fs::read(&filled).expect("filled cache"),
            "{integrator}: render --cache-out and cache fill wrote different files"
        );
        for threads in ["1", "2"] {
            let from = s(&dir.join(format!("from-{threads}.exr")));
            let mut args = vec!["render", &scene, "-o", &from, "--cache-in", &filled];
            args.extend(["--threads", threads]);
            args.extend(options(integrator));
            ok(&radcache(&args), "render --cache-in");
            assert_eq!(
                std::fs::read(&full).expect("full"),
                std::fs::read(&from).expect("from file"),
                "{integrator}: the render from the file differs from one process's ({threads} threads)"
            );
        }
    }
}

/// Encode → decode gives the same records, coefficients and metadata; the
/// index is rebuilt for the same quality.
#[test]
fn files_round_trip_exactly() {
    let dir = work("round-trip");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let path = s(&dir.join("c.rcache"));
    let mut args = vec!["cache", "fill", &scene, "-o", &path];
    args.extend(options("radiance-cache"));
    ok(&radcache(&args), "cache fill");
    let f = file::read(Path::new(&path)).expect("read");
    let again = file::decode(&file::encode(&f)).expect("decode");
    assert_eq!(f.meta, again.meta);
    match (&f.payload, &again.payload) {
        (Payload::Radiance(a), Payload::Radiance(b)) => {
            assert!(!a.records.is_empty());
            assert_eq!(a.records, b.records);
            assert_eq!(
                a.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(a.indices.len(), b.indices.len());
        }
        _ => panic!("not a radiance cache"),
    }
}

/// A second camera (`--camera 1` on a copy of the scene with another view)
/// extends the first view's file: the union keeps every first-view record,
/// lists both views, and adds fewer records than filling the second view
/// from nothing (its coverage is partly there).
#[test]
fn a_second_view_extends_the_file() {
    let dir = work("fly-through");
    let src = PathBuf::from(repo("scenes/cbox_glossy"));
    let mut gltf: serde_json::Value =
        serde_json::from_slice(&std::fs::read(src.join("cbox.gltf")).expect("gltf")).expect("json");
    // A second camera node: 0.4 m to the right, turned 6° towards the centre.
    let (half, axis) = (3f64.to_radians(), [0.0, 1.0, 0.0]);
    gltf["nodes"].as_array_mut().expect("nodes").push(serde_json::json!({
        "name": "camera2", "camera": 0, "translation": [0.4, 0.0, 3.9],
        "rotation": [axis[0] * half.sin(), axis[1] * half.sin(), axis[2] * half.sin(), half.cos()]
    }));
    let count = gltf["nodes"].as_array().map_or(0, Vec::len);
    gltf["scenes"][0]["nodes"]
        .as_array_mut()
        .expect("scene nodes")
        .push(serde_json::json!(count - 1));
    std::fs::write(
        dir.join("cbox.gltf"),
        serde_json::to_vec(&gltf).expect("gltf"),
    )
    .expect("write");
    std::fs::copy(src.join("cbox.bin"), dir.join("cbox.bin")).expect("bin");
    let scene = s(&dir.join("cbox.gltf"));

    let fill = |camera: &str, cache_in: Option<&str>, out: &str| {
        let mut args = vec!["cache", "fill", &scene, "-o", out, "--camera", camera];
        if let Some(c) = cache_in {
            args.extend(["--cache-in", c]);
        }
        args.extend(options("radiance-cache"));
        ok(&radcache(&args), "cache fill");
        file::read(Path::new(out)).expect("read")
    };
    let records = |f: &file::CacheFile| match &f.payload {
        Payload::Radiance(c) => c.records.clone(),
        Payload::Irradiance(_) => panic!("not a radiance cache"),
    };
    let first = fill("0", None, &s(&dir.join("first.rcache")));
    let alone = fill("1", None, &s(&dir.join("alone.rcache")));
    let union = fill(
        "1",
        Some(&s(&dir.join("first.rcache"))),
        &s(&dir.join("union.rcache")),
    );
    assert_eq!(union.meta.views.len(), 2, "{:?}", union.meta.views);
    let (a, u, b) = (records(&first), records(&union), records(&alone));
    for (i, r) in a.iter().enumerate() {
        // Neighbour clamping may shrink a first-view record's radius; the rest is kept.
        let v = &u[i];
        assert!(
            v.p == r.p && v.offset == r.offset && v.radius <= r.radius,
            "first-view record {i} changed"
        );
    }
    let added = u.len() - a.len();
    assert!(added > 0, "the second view added no records");
    assert!(
        added < b.len(),
        "the second view added {added} records to the first view's, as many as alone ({})",
        b.len()
    );
}

/// Each bad file is refused with exit 1, one line naming the file and what
/// is wrong with it, and no output image.
#[test]
fn bad_files_are_refused() {
    let dir = work("bad");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let good = dir.join("good.rcache");
    let mut args = vec!["cache", "fill", &scene, "-o"];
    let good_s = s(&good);
    args.push(&good_s);
    args.extend(options("radiance-cache"));
    ok(&radcache(&args), "cache fill");
    let bytes = std::fs::read(&good).expect("good");
    let f = file::read(&good).expect("read");

    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", bytes[..bytes.len() / 2].to_vec(), "truncated"),
        ("short", bytes[..20].to_vec(), "truncated"),
        ("empty", Vec::new(), "not a radcache cache file"),
        (
            "not-a-cache",
            b"P6\n1 1\n255\n...".to_vec(),
            "not a radcache cache file",
        ),
        (
            "trailing",
            [bytes.clone(), vec![0; 3]].concat(),
            "after the end",
        ),
    ];
    let mut flipped = bytes.clone();
    let at = bytes.len() * 3 / 4;
    flipped[at] ^= 0x10;
    cases.push(("bit-flip", flipped, "checksum mismatch"));
    let mut version = bytes.clone();
    version[8] = 9;
    cases.push(("version", version, "version 9"));
    // Structural edits behind a valid checksum: the checks after it.
    let mut other_layout = file::read(&good).expect("read");
    other_layout.meta.materials[0].bands = 5;
    cases.push((
        "band-layout",
        file::encode(&other_layout),
        "band layout differs",
    ));
    let mut other_scene = file::read(&good).expect("read");
    other_scene.meta.scene_hash = "0".repeat(64);
    cases.push(("scene", file::encode(&other_scene), "another scene"));
    let mut nan = file::read(&good).expect("read");
    if let Payload::Radiance(c) = &mut nan.payload {
        c.records[0].radius = f32::NAN;
    }
    cases.push(("nan-record", file::encode(&nan), "record 0: radius"));
    drop(f);

    for (name, content, expected) in &cases {
        let path = dir.join(format!("{name}.rcache"));
        std::fs::write(&path, content).expect("write case");
        let out_path = dir.join(format!("{name}.exr"));
        let (p, o) = (s(&path), s(&out_path));
        let mut args = vec!["render", &scene, "-o", &o, "--cache-in", &p];
        args.extend(options("radiance-cache"));
        let out = radcache(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(&p) && err.contains(expected), "{name}: {err}");
        assert!(!out_path.exists(), "{name}: an output was left");
    }

    // Settings and integrator that differ from the file's.
    for (extra, expected) in [
        (
            vec!["--max-depth", "5"],
            "--max-depth 8 in the file, 5 in this render",
        ),
        (vec!["--quality", "2"], "--quality"),
        (vec!["--rotation", "gradient"], "--rotation"),
    ] {
        let o = s(&dir.join("settings.exr"));
        let mut args = vec!["render", &scene, "-o", &o, "--cache-in", &good_s];
        args.extend(options("radiance-cache"));
        args.extend(extra);
        let out = radcache(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(expected), "{err}");
    }
    let o = s(&dir.join("kind.exr"));
    let mut args = vec!["render", &scene, "-o", &o, "--cache-in", &good_s];
    args.extend(options("irradiance-cache"));
    let err = String::from_utf8_lossy(&radcache(&args).stderr).into_owned();
    assert!(err.contains("holds a radiance-cache cache"), "{err}");
    let args = ["render", &scene, "-o", &o, "--cache-in", &good_s, "-q"];
    let err = String::from_utf8_lossy(&radcache(&args).stderr).into_owned();
    assert!(err.contains("need a cache integrator"), "{err}");
}

/// `cache info` names the format version, the scene hash, the records per
/// depth and band count, and the settings.
#[test]
fn cache_info_reports_the_file() {
    let dir = work("info");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let path = s(&dir.join("c.rcache"));
    let mut args = vec!["cache", "fill", &scene, "-o", &path];
    args.extend(options("radiance-cache"));
    ok(&radcache(&args), "cache fill");
    let out = radcache(&["cache", "info", &path, "--json"]);
    ok(&out, "cache info");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let f = file::read(Path::new(&path)).expect("read");
    assert_eq!(v["format_version"], file::VERSION);
    assert_eq!(v["scene_hash"], f.meta.scene_hash.as_str());
    let per = v["records_per_depth_and_bands"]
        .as_object()
        .expect("per depth");
    let total: u64 = per
        .values()
        .flat_map(|d| d.as_object().into_iter().flat_map(|m| m.values()))
        .filter_map(|n| n.as_u64())
        .sum();
    assert_eq!(total, v["records"].as_u64().expect("records"));
    assert_eq!(v["settings"]["--max-depth"], "8");
    let text = radcache(&["cache", "info", &path]);
    ok(&text, "cache info");
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("format version 1") && text.contains("depth 1:"),
        "{text}"
    );
}

/// Distributed filling: `--passes 0`, then per overture pass N `--share`
/// parts merged by `cache merge` (given out of order), then the finishing
/// `cache fill`, write the same bytes as one `cache fill`; and the image
/// rendered as row bands from it and assembled is the single-process one.
#[test]
fn distributed_fill_and_tiles_match_one_process() {
    for integrator in ["radiance-cache", "irradiance-cache"] {
        let dir = work(&format!("distributed-{integrator}"));
        let scene = repo("scenes/cbox_glossy/cbox.gltf");
        let opts = options(integrator);
        let run = |args: &[&str], what: &str| {
            let mut a: Vec<&str> = args.to_vec();
            a.extend(&opts);
            ok(&radcache(&a), what);
        };
        let path = |name: &str| s(&dir.join(name));
        run(
            &["cache", "fill", &scene, "-o", &path("single.rcache")],
            "fill",
        );
        run(
            &[
                "cache",
                "fill",
                &scene,
                "-o",
                &path("d0.rcache"),
                "--passes",
                "0",
            ],
            "fill --passes 0",
        );
        let passes = radcache::settings::DEFAULT_CACHE_OVERTURE_SPACINGS.len();
        for k in 0..passes {
            let base = path(&format!("d{k}.rcache"));
            let parts: Vec<String> = (1..=3)
                .map(|i| path(&format!("d{k}.p{i}.rcache")))
                .collect();
            for (i, part) in parts.iter().enumerate() {
                let share = format!("{}/3", i + 1);
                run(
                    &[
                        "cache",
                        "fill",
                        &scene,
                        "--cache-in",
                        &base,
                        "--share",
                        &share,
                        "-o",
                        part,
                    ],
                    "fill --share",
                );
            }
            let next = path(&format!("d{}.rcache", k + 1));
            let merge = [
                "cache", "merge", &base, &parts[2], &parts[0], &parts[1], "-o", &next,
            ];
            ok(&radcache(&merge), "cache merge");
        }
        let last = path(&format!("d{passes}.rcache"));
        let done = path("distributed.rcache");
        run(
            &["cache", "fill", &scene, "--cache-in", &last, "-o", &done],
            "finishing fill",
        );
        assert!(
            std::fs::read(dir.join("single.rcache")).expect("single")
                == std::fs::read(&done).expect("distributed"),
            "{integrator}: the distributed fill's file differs from one process's"
        );

        let full = path("full.exr");
        run(&["render", &scene, "-o", &full], "single-process render");
        let tiles: Vec<String> = (1..=4).map(|i| path(&format!("tile{i}.exr"))).collect();
        for (i, t) in tiles.iter().enumerate() {
            let tile = format!("{}/4", i + 1);
            run(
                &[
                    "render",
                    &scene,
                    "-o",
                    t,
                    "--cache-in",
                    &done,
                    "--tile",
                    &tile,
                ],
                "tile render",
            );
        }
        let assembled = path("assembled.exr");
        let mut args = vec!["assemble", assembled.as_str()];
        args.extend(tiles.iter().map(String::as_str));
        ok(&radcache(&args), "assemble");
        assert!(
            std::fs::read(&full).expect("full") == std::fs::read(&assembled).expect("assembled"),
            "{integrator}: tiles from the cache file differ from the single-process render"
        );
    }
}

/// Merging refuses a missing share, a share given twice, a part of another
/// base, and a part used as a render's cache.
#[test]
fn bad_merges_are_refused() {
    let dir = work("bad-merge");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let opts = options("radiance-cache");
    let path = |name: &str| s(&dir.join(name));
    let run = |args: &[&str]| {
        let mut a: Vec<&str> = args.to_vec();
        a.extend(&opts);
        radcache(&a)
    };
    ok(
        &run(&[
            "cache",
            "fill",
            &scene,
            "-o",
            &path("b0.rcache"),
            "--passes",
            "0",
        ]),
        "init",
    );
    ok(
        &run(&[
            "cache",
            "fill",
            &scene,
            "-o",
            &path("b1.rcache"),
            "--passes",
            "1",
        ]),
        "one pass",
    );
    for i in 1..=2 {
        let share = format!("{i}/2");
        let out = path(&format!("p{i}.rcache"));
        let args = [
            "cache",
            "fill",
            &scene,
            "--cache-in",
            &path("b0.rcache"),
            "--share",
            &share,
            "-o",
            &out,
        ];
        ok(&run(&args), "share");
    }
    let merged = path("merged.rcache");
    let cases: [(Vec<String>, &str); 3] = [
        (
            vec![path("b0.rcache"), path("p1.rcache")],
            "share 2/2 is missing",
        ),
        (
            vec![path("b0.rcache"), path("p1.rcache"), path("p1.rcache")],
            "given twice",
        ),
        (
            vec![path("b1.rcache"), path("p1.rcache"), path("p2.rcache")],
            "another base",
        ),
    ];
    for (files, expected) in &cases {
        let mut args = vec!["cache", "merge"];
        args.extend(files.iter().map(String::as_str));
        args.extend(["-o", merged.as_str()]);
        let out = radcache(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(expected) && err.trim().lines().count() == 1,
            "{err}"
        );
        assert!(!dir.join("merged.rcache").exists());
    }
    let o = path("x.exr");
    let out = run(&["render", &scene, "-o", &o, "--cache-in", &path("p1.rcache")]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("merge the parts"));
    // One pass of the two-part merge equals one process's first pass.
    let good = [
        "cache",
        "merge",
        &path("b0.rcache"),
        &path("p2.rcache"),
        &path("p1.rcache"),
        "-o",
        &merged,
    ];
    ok(&radcache(&good), "merge");
    assert!(
        std::fs::read(&merged).expect("merged")
            == std::fs::read(dir.join("b1.rcache")).expect("one pass"),
        "a merged pass differs from one process's pass"
    );
}
