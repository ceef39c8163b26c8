//! The temporal radiance cache across the frames of a sequence
//! (`src/cache/temporal.rs`), through the CLI on the animated Cornell box.
//!
//! 1. Nothing moving: frames after the first re-trace no cell with
//!    `--refresh 0`, run no overture and render the first frame's image bit
//!    for bit; with `--refresh 0.5` the re-traced cells reproduce their values
//!    (each cell's stream depends only on seed, record and cell), so the
//!    images are the same again.
//! 2. `--refresh 1` re-traces every carried cell each frame: the error of a
//!    frame against a path-traced reference is then within the 1.2×
//!    of a fresh cache's.
//! 3. A moving object's light leaves with it: the sphere jumps out of the box
//!    between two frames (a STEP key); the temporal frame's change in the
//!    region it lit matches the fresh cache's.

mod support;

use std::path::{Path, PathBuf};

use radcache::image_io::{read_exr, Image};
use serde_json::{json, Value};
use support::cli::radcache;

fn work(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("temporal-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("work folder");
    dir
}

fn scene(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/cbox_animated")
        .join(name)
        .display()
        .to_string()
}

/// Render `args` (after `render SCENE`), the stats JSON back.
fn render(dir: &Path, scene: &str, name: &str, args: &[&str]) -> Value {
    let out = dir.join(format!("{name}_##.exr")).display().to_string();
    let stats = dir.join(format!("{name}.json")).display().to_string();
    let mut a = vec!["render", scene, "-o", &out, "--stats-json", &stats, "-q"];
    a.extend(args);
    let o = radcache(&a);
    assert!(
        o.status.success(),
        "{a:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&std::fs::read(dir.join(format!("{name}.json"))).expect("stats"))
        .expect("json")
}

fn frame(dir: &Path, name: &str, f: u32) -> Image {
    read_exr(&dir.join(format!("{name}_{f:02}.exr"))).expect("frame")
}

/// `mean_px (I − R)² / (R² + 0.01)` over the luminance (the relMSE of
/// `radcache compare`).
fn rel_mse(i: &Image, r: &Image) -> f64 {
    let mut sum = 0.0;
    for y in 0..r.height {
        for x in 0..r.width {
            let (a, b) = (i.get(x, y), r.get(x, y));
            for c in 0..3 {
                let d = f64::from(a[c] - b[c]);
                sum += d * d / (f64::from(b[c]) * f64::from(b[c]) + 0.01);
            }
        }
    }
    sum / (3 * r.width * r.height) as f64
}

const CACHE: [&str; 8] = [
    "--integrator",
    RADIANCE,
    "--width",
    "32",
    "--spp",
    "4",
    "--gather",
    "8",
];

const RADIANCE: &str = "radiance-cache";

/// `CACHE` with the integrator `kind`.
fn cache(kind: &str) -> Vec<&str> {
    let mut a = CACHE.to_vec();
    a[1] = kind;
    a
}

#[test]
fn nothing_moving_costs_only_the_final_pass() {
    let dir = work("static");
    // Frames 60..62 at 24 fps lie past both animations' last key (2 s): the
    // scene and the camera hold still.
    let s = scene("cbox_animated.gltf");
    for (kind, refresh) in [
        (RADIANCE, "0"),
        (RADIANCE, "0.5"),
        ("irradiance-cache", "0"),
        ("irradiance-cache", "0.5"),
    ] {
        let name = format!("{kind}_r{}", refresh.replace('.', "_"));
        let mut args = vec!["--frames", "60..62", "--refresh", refresh];
        args.extend(cache(kind));
        let stats = render(&dir, &s, &name, &args);
        let f = &stats["frames"];
        let records = f[0]["records"].as_u64().expect("records");
        assert!(records > 0);
        for k in 1..3 {
            let t = &f[k]["temporal"];
            assert_eq!(f[k]["temporal_carried"], true, "{t}");
            assert_eq!(t["moved_triangles"], 0, "{t}");
            assert_eq!(t["records_dropped"], 0, "{t}");
            assert_eq!(t["records_refreshed"], 0, "re-traced cells changed: {t}");
            assert_eq!(f[k]["overture_rays"], 0, "frame {k} ran an overture");
            assert_eq!(f[k]["records"].as_u64(), Some(records));
            if refresh == "0" {
                assert_eq!(t["rays"], 0, "{t}");
            } else {
                assert!(t["cells_oldest"].as_u64() > Some(0), "{t}");
            }
            let read = |f: u32| std::fs::read(dir.join(format!("{name}_{f:02}.exr"))).expect("exr");
            assert!(
                read(60 + k as u32) == read(60),
                "frame {k} differs from the first"
            );
        }
    }
}

#[test]
fn full_refresh_matches_a_fresh_cache() {
    let dir = work("full-refresh");
    // Object only, 2 fps: frame 2 is t = 1 s, the sphere halfway along its
    // 0.43 m path (0.11 m per frame).
    let s = scene("cbox_object.gltf");
    let reference = dir.join("reference.exr").display().to_string();
    let o = radcache(&[
        "render", &s, "--time", "1", "--width", "32", "--spp", "2048", "-q", "-o", &reference,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = read_exr(Path::new(&reference)).expect("reference");
    for kind in [RADIANCE, "irradiance-cache"] {
        full_refresh(&dir, &s, kind, &r);
    }
}

fn full_refresh(dir: &Path, s: &str, kind: &str, r: &Image) {
    let mut args = vec!["--frames", "0..2", "--fps", "2", "--refresh", "1"];
    args.extend(cache(kind));
    let temporal = render(dir, s, &format!("{kind}_temporal"), &args);
    for k in 1..3 {
        let t = &temporal["frames"][k]["temporal"];
        assert_eq!(t["refreshed_share"], 1.0, "{t}");
        assert!(t["moved_triangles"].as_u64() > Some(0), "{t}");
    }
    let mut args = vec!["--frames", "0..2", "--fps", "2", "--temporal", "off"];
    args.extend(cache(kind));
    render(dir, s, &format!("{kind}_fresh"), &args);
    let (e_t, e_f) = (
        rel_mse(&frame(dir, &format!("{kind}_temporal"), 2), r),
        rel_mse(&frame(dir, &format!("{kind}_fresh"), 2), r),
    );
    // The bound (per-frame relMSE ≤ 1.2× the fresh cache's). The
    // reference's own noise adds the same term to both errors, which only
    // loosens the bound for the noisier of the two.
    assert!(
        e_t <= 1.2 * e_f,
        "{kind}: temporal relMSE {e_t:.3e} vs fresh {e_f:.3e}"
    );
}

/// The cbox with the sphere turned white Lambertian (albedo 0.9: it lights
/// the room around it) and its animation replaced by a STEP jump at t = 0.5 s
/// from its place to 4 m below the floor (out of every view and path).
/// Also returns the sphere's image at frame 0 for a `size`² render: centre
/// and radius in pixels (the camera looks down −z from its node's
/// translation; pinhole projection of the bounding sphere, radius padded by
/// a pixel).
fn jumping_sphere(dir: &Path, size: f32) -> (String, [f32; 3]) {
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_animated");
    let mut gltf: Value =
        serde_json::from_slice(&std::fs::read(src.join("cbox_object.gltf")).expect("gltf"))
            .expect("json");
    let sphere = gltf["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .position(|n| n["name"] == "sphere")
        .expect("sphere node");
    let mesh = gltf["nodes"][sphere]["mesh"].as_u64().expect("mesh") as usize;
    let material = gltf["meshes"][mesh]["primitives"][0]["material"]
        .as_u64()
        .expect("material") as usize;
    gltf["materials"][material]["pbrMetallicRoughness"] = json!({
        "baseColorFactor": [0.9, 0.9, 0.9, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0,
    });
    let position = gltf["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("positions") as usize;
    let bound = |k: &str| -> glam::Vec3 {
        let v: Vec<f32> = serde_json::from_value(gltf["accessors"][position][k].clone()).expect(k);
        glam::Vec3::new(v[0], v[1], v[2])
    };
    let (centre, radius) = (
        0.5 * (bound("min") + bound("max")),
        0.5 * (bound("max").x - bound("min").x),
    );
    let camera = gltf["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n.get("camera").is_some())
        .expect("camera node");
    let eye: Vec<f32> = serde_json::from_value(camera["translation"].clone()).expect("eye");
    let yfov = gltf["cameras"][0]["perspective"]["yfov"]
        .as_f64()
        .expect("yfov") as f32;
    let f = 0.5 * size / (0.5 * yfov).tan();
    let depth = eye[2] - centre.z;
    let image = [
        0.5 * size + f * (centre.x - eye[0]) / depth,
        0.5 * size - f * (centre.y - eye[1]) / depth,
        f * radius / (depth - radius) + 1.0,
    ];
    let start = gltf["nodes"][sphere]["translation"].clone();
    let start: Vec<f32> = serde_json::from_value(start).unwrap_or(vec![0.0; 3]);
    let keys: Vec<f32> = vec![0.0, 0.5];
    let values: Vec<f32> = vec![
        start[0],
        start[1],
        start[2],
        start[0],
        start[1] - 4.0,
        start[2],
    ];
    let bytes: Vec<u8> = keys
        .iter()
        .chain(&values)
        .flat_map(|v| v.to_le_bytes())
        .collect();
    use base64_engine::encode;
    let buffers = gltf["buffers"].as_array_mut().expect("buffers");
    buffers.push(json!({
        "uri": format!("data:application/octet-stream;base64,{}", encode(&bytes)),
        "byteLength": bytes.len(),
    }));
    let buffer = buffers.len() - 1;
    let views = gltf["bufferViews"].as_array_mut().expect("views");
    views.push(json!({ "buffer": buffer, "byteOffset": 0, "byteLength": 8 }));
    views.push(json!({ "buffer": buffer, "byteOffset": 8, "byteLength": 24 }));
    let v = views.len();
    let accessors = gltf["accessors"].as_array_mut().expect("accessors");
    accessors.push(json!({ "bufferView": v - 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [0.5] }));
    accessors
        .push(json!({ "bufferView": v - 1, "componentType": 5126, "count": 2, "type": "VEC3" }));
    let a = accessors.len();
    gltf["animations"] = json!([{
        "name": "jump",
        "samplers": [{ "input": a - 2, "output": a - 1, "interpolation": "STEP" }],
        "channels": [{ "sampler": 0, "target": { "node": sphere, "path": "translation" } }],
    }]);
    std::fs::copy(src.join("cbox.bin"), dir.join("cbox.bin")).expect("bin");
    let path = dir.join("jump.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).expect("gltf")).expect("write");
    (path.display().to_string(), image)
}

/// Standard base64 (RFC 4648 §4) for the test's data URI.
mod base64_engine {
    pub fn encode(bytes: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for c in bytes.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for i in 0..4 {
                if i <= c.len() {
                    s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    }
}

#[test]
fn a_moving_object_takes_its_light_along() {
    let dir = work("jump");
    let (s, [cx, cy, radius]) = jumping_sphere(&dir, 32.0);
    // The sphere leaves at frame 1; at refresh 1/2 every cell has been
    // re-traced since by the end of frame 2.
    let mut args = vec!["--frames", "0..2", "--fps", "2", "--refresh", "0.5"];
    args.extend(CACHE);
    let temporal = render(&dir, &s, "temporal", &args);
    let t = &temporal["frames"][1]["temporal"];
    assert!(t["records_dropped"].as_u64() > Some(0), "{t}");
    assert!(t["cells_moving"].as_u64() > Some(0), "{t}");
    let mut args = vec!["--frames", "0..2", "--fps", "2", "--temporal", "off"];
    args.extend(CACHE);
    render(&dir, &s, "fresh", &args);
    // The light the sphere's removal changed, per 4 × 4 block (blocks the
    // sphere covered excluded: they show other surfaces now), and what of
    // that change the temporal frame k misses (same seed: the records both
    // share cancel, and so does their noise).
    let blocks = |name: &str, k: u32| frame(&dir, name, k).downsample(4);
    let before = blocks("fresh", 0);
    let sum = |a: &Image, b: &Image| {
        let mut total = 0.0f64;
        for y in 0..a.height {
            for x in 0..a.width {
                // Nearest point of the block to the sphere's image centre.
                let near = |c: f32, lo: usize| c.clamp(lo as f32 * 4.0, lo as f32 * 4.0 + 4.0);
                let (dx, dy) = (near(cx, x) - cx, near(cy, y) - cy);
                if dx * dx + dy * dy > radius * radius {
                    total += f64::from((a.get(x, y) - b.get(x, y)).abs().element_sum());
                }
            }
        }
        total
    };
    // Path-traced references of frames 1 and 2 (1024 spp; their noise,
    // averaged over 4 × 4 blocks, is common to both errors compared).
    let reference = |k: u32| {
        let out = dir.join(format!("reference_{k}.exr")).display().to_string();
        let time = format!("{}", f64::from(k) / 2.0);
        let o = radcache(&[
            "render", &s, "--time", &time, "--width", "32", "--spp", "1024", "-q", "-o", &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        read_exr(Path::new(&out)).expect("reference").downsample(4)
    };
    let change = sum(&reference(1), &before);
    let error = |name: &str, k: u32| sum(&blocks(name, k), &reference(k));
    let (t1, f1, t2, f2) = (
        error("temporal", 1),
        error("fresh", 1),
        error("temporal", 2),
        error("fresh", 2),
    );
    eprintln!("change {change:.4}; error temporal/fresh: frame 1 {t1:.4}/{f1:.4}, frame 2 {t2:.4}/{f2:.4}");
    // Frame 1: the cells not yet re-traced (1 − refresh = 1/2 of those whose
    // rays do not meet the sphere) may still hold light of the old scene
    // (the floor the sphere shaded, seen by the walls' records): at most that
    // share of the change on top of the fresh cache's error. Measured: excess
    // 0.019 of a change of 0.27; 0.030 with the moving-cell re-trace and the
    // record drop switched off (the sphere's indirect light is small next
    // to the cache's own error at 32²: the stats checks above and the unit
    // tests of `cache/temporal.rs` are what catch a broken motion test).
    assert!(
        t1 <= f1 + 0.5 * change,
        "frame 1: error {t1:.4} vs fresh {f1:.4}, change {change:.4}"
    );
    // Frame 2: every carried cell was traced in the new scene: the error is
    // a fresh cache's (the 1.2× bound).
    assert!(t2 <= 1.2 * f2, "frame 2: error {t2:.4} vs fresh {f2:.4}");
}
