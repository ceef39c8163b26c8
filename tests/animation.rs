//! glTF 2.0 node animations in the loader (`radcache::scene::animation`).
//!
//! 1. Sample files of the data folder (`tests/support/data.rs`; without it
//!    these tests skip, loudly): poses computed by hand from the key values in
//!    the files' JSON with the formulas of glTF 2.0 §3.11 and Appendix C, in
//!    the comments; the local vertex positions come from the gltf crate's own
//!    reader, and each node's loaded vertices must equal its expected world
//!    matrix times them.
//! 2. Small files written into a temp folder: bad samplers and an unknown
//!    animation name give a one-line error naming the file, never a panic.

mod support;

use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec3};
use radcache::scene::animation::AnimationSelection;
use radcache::scene::description::SceneDescription;
use radcache::scene::gltf::{load_gltf, LoadOptions};
use serde_json::{json, Value};

// ------------------------------------------------------------------ helpers

fn sample(test: &str, relative: &str) -> Option<PathBuf> {
    support::data::data_dir(&format!("animation::{test}"))
        .map(|dir| dir.join("gltf").join(relative))
}

fn load_at(path: &Path, time: f32, animation: AnimationSelection) -> SceneDescription {
    let options = LoadOptions {
        time,
        animation,
        ..LoadOptions::default()
    };
    load_gltf(path, &options).unwrap_or_else(|e| panic!("{} should load: {e}", path.display()))
}

/// Per mesh node in the loader's traversal order (depth first, file order):
/// its index and its local POSITIONs, read with the gltf crate's importer.
fn local_vertices(path: &Path) -> Vec<(usize, Vec<Vec3>)> {
    let (document, buffers, _) = gltf::import(path).unwrap();
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .unwrap();
    let mut stack: Vec<gltf::Node> = scene.nodes().collect::<Vec<_>>();
    stack.reverse();
    let mut out = Vec::new();
    while let Some(node) = stack.pop() {
        if let Some(mesh) = node.mesh() {
            let mut positions = Vec::new();
            for primitive in mesh.primitives() {
                let reader = primitive.reader(|b| Some(&buffers[b.index()].0[..]));
                positions.extend(reader.read_positions().unwrap().map(Vec3::from));
            }
            out.push((node.index(), positions));
        }
        let mut children: Vec<gltf::Node> = node.children().collect();
        children.reverse();
        stack.extend(children);
    }
    out
}

/// Check that node `node`'s loaded vertices are `world` × its local ones.
fn assert_pose(
    scene: &SceneDescription,
    locals: &[(usize, Vec<Vec3>)],
    node: usize,
    world: Mat4,
    what: &str,
) {
    let mut start = 0;
    for (index, local) in locals {
        if *index == node {
            let loaded = &scene.mesh.positions[start..start + local.len()];
            for (p, l) in loaded.iter().zip(local) {
                let expected = world.transform_point3(*l);
                assert!(
                    (*p - expected).length() <= 1e-4 * expected.length().max(1.0),
                    "{what}: node {node}: vertex {p} expected {expected}"
                );
            }
            return;
        }
        start += local.len();
    }
    panic!("{what}: node {node} has no mesh");
}

/// T·R·S.
fn trs(t: Vec3, r: Quat, s: Vec3) -> Mat4 {
    Mat4::from_scale_rotation_translation(s, r, t)
}

/// Rotation about +z by `degrees`.
fn about_z(degrees: f32) -> Quat {
    Quat::from_rotation_z(degrees.to_radians())
}

// ------------------------------------------------------------- BoxAnimated

#[test]
fn box_animated_poses() {
    let Some(path) = sample(
        "box_animated_poses",
        "BoxAnimated/glTF-Binary/BoxAnimated.glb",
    ) else {
        return;
    };
    // JSON: scene nodes [3, 0]; node 0 (rotation −identity) → node 1 → node 2
    // (mesh 0, rotation −identity); node 3: mesh 1, static.
    // Channel 0: node 2 rotation LINEAR, keys 1.25 → (0,0,0,−1), 2.5 → (1,0,0,4.49e−11).
    // Channel 1: node 0 translation LINEAR, keys 0 → 0, 1.25 → (0,2.52,0),
    // 2.5 → (0,2.52,0), 3.70833 → 0.
    let locals = local_vertices(&path);
    let cases = [
        // t = 0.625: translation s = 0.5 → y = 1.26; rotation before its first
        // key → (0,0,0,−1), the identity.
        (0.625, Vec3::new(0.0, 1.26, 0.0), Quat::IDENTITY),
        // t = 1.875: translation between equal keys → y = 2.52; rotation s = 0.5,
        // dot = −4.49e−11 < 0 so q1 flips to (−1,0,0,−4.49e−11), θ = π/2:
        // (sin(π/4)·q0 + sin(π/4)·q1')/sin(π/2) = (−0.7071,0,0,−0.7071) ≡ +90° about x.
        (
            1.875,
            Vec3::new(0.0, 2.52, 0.0),
            Quat::from_rotation_x(90f32.to_radians()),
        ),
        // t = 3: translation s = (3 − 2.5)/1.20833 = 0.413794, y = 2.52·(1 − s)
        // = 1.477238; rotation after its last key → (1,0,0,~0), 180° about x.
        (
            3.0,
            Vec3::new(0.0, 1.477238, 0.0),
            Quat::from_rotation_x(180f32.to_radians()),
        ),
        // t = 10: both clamped to their last keys.
        (10.0, Vec3::ZERO, Quat::from_rotation_x(180f32.to_radians())),
    ];
    for (t, translation, rotation) in cases {
        let scene = load_at(&path, t, AnimationSelection::All);
        let world =
            trs(translation, Quat::IDENTITY, Vec3::ONE) * trs(Vec3::ZERO, rotation, Vec3::ONE);
        assert_pose(&scene, &locals, 2, world, &format!("t = {t}"));
        assert_pose(&scene, &locals, 3, Mat4::IDENTITY, &format!("t = {t}"));
    }
    let info = load_at(&path, 0.0, AnimationSelection::All).animation;
    assert_eq!(info.count, 1);
    assert!((info.duration - 3.708_33).abs() < 1e-4);
    assert_eq!(info.skipped_morph_channels, 0);
}

// -------------------------------------------------------- InterpolationTest

/// The hand-computed value of a cube's animated path.
enum Pose {
    Scale(f32),
    Rotation(Quat),
    Translation(Vec3),
}

/// One cube of InterpolationTest at one time: node, animation name, pose.
type Cube = (usize, &'static str, Pose);

#[test]
fn interpolation_test_poses() {
    let Some(path) = sample(
        "interpolation_test_poses",
        "InterpolationTest/glTF-Binary/InterpolationTest.glb",
    ) else {
        return;
    };
    let locals = local_vertices(&path);
    let (document, _, _) = gltf::import(&path).unwrap();
    let rest = |node: usize| {
        let (t, r, s) = document.nodes().nth(node).unwrap().transform().decomposed();
        (
            Vec3::from(t),
            Quat::from_array(r).normalize(),
            Vec3::from(s),
        )
    };
    // Key times (JSON): scale keys 0.041667, 0.416667, 0.875, 1.25, 1.666667;
    // rotation keys 0, 0.416667, 0.875, 1.25, 1.708333; step translation keys
    // 0, 0.458333, 0.833333, 1.291667, 1.708333; the other translations
    // 0, 0.416667, 0.833333, 1.25, 1.666667. Values: scale 1, .5, 1, .5, 1;
    // rotation −0°, −45°, −90°, −135°, −180° about z; step translation
    // y = 6.665, 10, 6, 10, 6; cubic y = 6.640, 10, 6, 10, 6 (x = 3.30518);
    // linear y = 6.621, 10, 6, 10, 6 (x = −3.29758). CUBICSPLINE tangents are
    // 0 for scale and translation, so p = h00·v_k + h01·v_{k+1},
    // h00 = 2s³−3s²+1, h01 = −2s³+3s².
    let cases: [(f32, [Cube; 9]); 3] = [
        (
            0.5,
            [
                // STEP: 0.416667 ≤ 0.5 < 0.875 → key 1 = 0.5.
                (0, "Step Scale", Pose::Scale(0.5)),
                // s = 0.083333/0.458333 = 0.181818: 0.5 + 0.181818·0.5 = 0.590909.
                (3, "Linear Scale", Pose::Scale(0.590909)),
                // h00 = 0.912847, h01 = 0.087153: 0.456424 + 0.087153 = 0.543576.
                (4, "CubicSpline Scale", Pose::Scale(0.543576)),
                // key 1: −45° about z.
                (5, "Step Rotation", Pose::Rotation(about_z(-45.0))),
                // Hermite on (z, w), s = 0.181818, Δ = 0.458333, h10 = 0.121713,
                // h11 = −0.027047; v1 = (−0.382683, 0.923880), b1 = (−0.047891,
                // 0.998853), v2 = (−0.707107, 0.707107), a2 = (−0.035464, 0.999371):
                // z = −0.349331 − 0.002672 − 0.061627 + 0.000440 = −0.413190,
                // w = 0.843361 + 0.055721 + 0.061627 − 0.012389 = 0.948319;
                // normalised (÷ 1.034425): (0, 0, −0.399439, 0.916760).
                (
                    6,
                    "CubicSpline Rotation",
                    Pose::Rotation(Quat::from_xyzw(0.0, 0.0, -0.399439, 0.916760)),
                ),
                // slerp of −45° and −90° (θ = 22.5° between the quaternions) at s
                // = 0.181818: half-angle 22.5° + 0.181818·22.5° = 26.5909°,
                // q = (0, 0, −0.447617, 0.894225).
                (
                    7,
                    "Linear Rotation",
                    Pose::Rotation(Quat::from_xyzw(0.0, 0.0, -0.447617, 0.894225)),
                ),
                // 0.458333 ≤ 0.5 → key 1: y = 10.
                (
                    8,
                    "Step Translation",
                    Pose::Translation(Vec3::new(0.0, 10.0, 0.0)),
                ),
                // s = 0.083333/0.416667 = 0.2, h00 = 0.896, h01 = 0.104:
                // y = 8.96 + 0.624 = 9.584.
                (
                    9,
                    "CubicSpline Translation",
                    Pose::Translation(Vec3::new(3.305_18, 9.584, 0.0)),
                ),
                // s = 0.2: y = 10 + 0.2·(6 − 10) = 9.2.
                (
                    10,
                    "Linear Translation",
                    Pose::Translation(Vec3::new(-3.297_58, 9.2, 0.0)),
                ),
            ],
        ),
        (
            1.0,
            [
                // 0.875 ≤ 1 < 1.25 → key 2 = 1.
                (0, "Step Scale", Pose::Scale(1.0)),
                // s = 0.125/0.375 = 1/3: 1 − (1/3)·0.5 = 0.833333.
                (3, "Linear Scale", Pose::Scale(0.833333)),
                // h00 = 20/27 = 0.740741, h01 = 7/27: 0.740741 + 0.129630 = 0.870370.
                (4, "CubicSpline Scale", Pose::Scale(0.870370)),
                // key 2: −90° about z.
                (5, "Step Rotation", Pose::Rotation(about_z(-90.0))),
                // s = 1/3, Δ = 0.375, h10 = 0.148148, h11 = −0.074074; v2, b2 =
                // (−0.035464, 0.999371), v3 = (−0.923880, 0.382683), a3 = (−0.050319,
                // 0.998733): z = −0.523783 − 0.001970 − 0.239524 + 0.001398 =
                // −0.763880, w = 0.523783 + 0.055521 + 0.099214 − 0.027743 = 0.650775;
                // normalised (÷ 1.003504): (0, 0, −0.761212, 0.648503).
                (
                    6,
                    "CubicSpline Rotation",
                    Pose::Rotation(Quat::from_xyzw(0.0, 0.0, -0.761212, 0.648503)),
                ),
                // slerp of −90° and −135° at s = 1/3: −105°.
                (7, "Linear Rotation", Pose::Rotation(about_z(-105.0))),
                // 0.833333 ≤ 1 < 1.291667 → key 2: y = 6.
                (
                    8,
                    "Step Translation",
                    Pose::Translation(Vec3::new(0.0, 6.0, 0.0)),
                ),
                // s = 0.166667/0.416667 = 0.4, h00 = 0.648, h01 = 0.352:
                // y = 0.648·6 + 0.352·10 = 7.408.
                (
                    9,
                    "CubicSpline Translation",
                    Pose::Translation(Vec3::new(3.305_18, 7.408, 0.0)),
                ),
                // s = 0.4: y = 6 + 0.4·4 = 7.6.
                (
                    10,
                    "Linear Translation",
                    Pose::Translation(Vec3::new(-3.297_58, 7.6, 0.0)),
                ),
            ],
        ),
        (
            // After every last key: the last values.
            5.0,
            [
                (0, "Step Scale", Pose::Scale(1.0)),
                (3, "Linear Scale", Pose::Scale(1.0)),
                (4, "CubicSpline Scale", Pose::Scale(1.0)),
                (5, "Step Rotation", Pose::Rotation(about_z(-180.0))),
                (6, "CubicSpline Rotation", Pose::Rotation(about_z(-180.0))),
                (7, "Linear Rotation", Pose::Rotation(about_z(-180.0))),
                (
                    8,
                    "Step Translation",
                    Pose::Translation(Vec3::new(0.0, 6.0, 0.0)),
                ),
                (
                    9,
                    "CubicSpline Translation",
                    Pose::Translation(Vec3::new(3.305_18, 6.0, 0.0)),
                ),
                (
                    10,
                    "Linear Translation",
                    Pose::Translation(Vec3::new(-3.297_58, 6.0, 0.0)),
                ),
            ],
        ),
    ];
    for (t, cubes) in cases {
        let all = load_at(&path, t, AnimationSelection::All);
        for (node, name, pose) in cubes {
            let (mut translation, mut rotation, mut scale) = rest(node);
            match pose {
                Pose::Scale(s) => scale = Vec3::splat(s),
                Pose::Rotation(r) => rotation = r,
                Pose::Translation(v) => translation = v,
            }
            let world = trs(translation, rotation, scale);
            let what = format!("t = {t} {name}");
            assert_pose(&all, &locals, node, world, &what);
            // Alone, by name: the same pose.
            let alone = load_at(&path, t, AnimationSelection::Name(name.into()));
            assert_pose(&alone, &locals, node, world, &format!("{what} alone"));
        }
    }
    // One animation selected: the other cubes stay at rest.
    let only = load_at(&path, 1.0, AnimationSelection::Index(0));
    let (t, r, s) = rest(10);
    assert_pose(&only, &locals, 10, trs(t, r, s), "index 0: node 10 at rest");
    let info = only.animation;
    assert_eq!(info.count, 9);
    assert_eq!(info.names[0], "Step Scale");
    assert!(
        (info.duration - 1.666_666_6).abs() < 1e-6,
        "{}",
        info.duration
    );
    let all = load_at(&path, 0.0, AnimationSelection::All).animation;
    assert!(
        (all.duration - 1.708_333_4).abs() < 1e-6,
        "{}",
        all.duration
    );
}

// ------------------------------------------------------------ bad input

struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir =
            std::env::temp_dir().join(format!("radcache-animation-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A one-triangle file whose node 0 has a translation sampler with `times`,
/// `outputs` (VEC3) and `interpolation`; the buffer is `anim.bin` next to it.
fn animated_file(
    scratch: &Scratch,
    times: &[f32],
    outputs: &[[f32; 3]],
    interpolation: &str,
) -> PathBuf {
    let triangle = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let floats: Vec<f32> = triangle
        .iter()
        .flatten()
        .chain(times)
        .chain(outputs.iter().flatten())
        .copied()
        .collect();
    let bin: Vec<u8> = floats.iter().flat_map(|v| v.to_le_bytes()).collect();
    let (times_at, outputs_at) = (36, 36 + 4 * times.len());
    let json: Value = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": times.len(), "type": "SCALAR",
             "min": [times.iter().copied().fold(f32::INFINITY, f32::min)],
             "max": [times.iter().copied().fold(f32::NEG_INFINITY, f32::max)]},
            {"bufferView": 2, "componentType": 5126, "count": outputs.len(), "type": "VEC3"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": times_at, "byteLength": 4 * times.len()},
            {"buffer": 0, "byteOffset": outputs_at, "byteLength": 12 * outputs.len()}
        ],
        "buffers": [{"uri": "anim.bin", "byteLength": bin.len()}],
        "animations": [{
            "name": "slide",
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
            "samplers": [{"input": 1, "output": 2, "interpolation": interpolation}]
        }]
    });
    std::fs::write(scratch.0.join("anim.bin"), &bin).unwrap();
    let path = scratch.0.join("anim.gltf");
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    path
}

/// The one-line error of a load that must fail, checked to name the file
/// and to contain every part.
fn load_error(path: &Path, animation: AnimationSelection, parts: &[&str]) {
    let options = LoadOptions {
        animation,
        ..LoadOptions::default()
    };
    let message = match load_gltf(path, &options) {
        Ok(_) => panic!("{} should not load", path.display()),
        Err(error) => error.to_string(),
    };
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(!message.contains('\n'), "{message}");
    for part in parts {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
}

#[test]
fn good_synthetic_file_loads() {
    let scratch = Scratch::new("good");
    let path = animated_file(
        &scratch,
        &[0.0, 2.0],
        &[[0.0; 3], [2.0, 0.0, 0.0]],
        "LINEAR",
    );
    // s = 0.5: translation (1, 0, 0).
    let scene = load_at(&path, 1.0, AnimationSelection::Name("slide".into()));
    assert_eq!(scene.mesh.positions[1], Vec3::new(2.0, 0.0, 0.0));
}

#[test]
fn non_increasing_key_times_are_refused() {
    let scratch = Scratch::new("times");
    let path = animated_file(&scratch, &[0.0, 1.0, 1.0], &[[0.0; 3]; 3], "LINEAR");
    load_error(
        &path,
        AnimationSelection::All,
        &[
            "animation 0 \"slide\" sampler 0",
            "non-increasing key times at key 2",
        ],
    );
}

#[test]
fn cubic_spline_output_count_is_checked() {
    let scratch = Scratch::new("cubic");
    // 2 keys need 6 outputs, the file has 4.
    let path = animated_file(&scratch, &[0.0, 1.0], &[[0.0; 3]; 4], "CUBICSPLINE");
    load_error(
        &path,
        AnimationSelection::All,
        &["animation 0 \"slide\" sampler 0", "4 outputs for 2 keys"],
    );
}

#[test]
fn unknown_animation_is_refused() {
    let scratch = Scratch::new("unknown");
    let path = animated_file(&scratch, &[0.0, 1.0], &[[0.0; 3]; 2], "STEP");
    load_error(
        &path,
        AnimationSelection::Name("walk".into()),
        &["no animation named \"walk\"", "\"slide\""],
    );
    load_error(
        &path,
        AnimationSelection::Index(3),
        &["animation 3 does not exist (the file has 1)"],
    );
}

/// The synthetic file's JSON, changed by `edit` and written back.
fn edit_json(path: &Path, edit: impl FnOnce(&mut Value)) {
    let mut json: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    edit(&mut json);
    std::fs::write(path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
}

#[test]
fn a_node_with_a_matrix_cannot_be_animated() {
    let scratch = Scratch::new("matrix");
    let path = animated_file(&scratch, &[0.0, 1.0], &[[0.0; 3]; 2], "LINEAR");
    edit_json(&path, |json| {
        json["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    });
    load_error(
        &path,
        AnimationSelection::All,
        &[
            "animation 0 \"slide\" sampler 0",
            "targets node 0 which has a matrix",
        ],
    );
}

#[test]
fn morph_weight_channels_are_skipped_and_counted() {
    let scratch = Scratch::new("weights");
    let path = animated_file(&scratch, &[0.0, 1.0], &[[0.0; 3]; 2], "LINEAR");
    edit_json(&path, |json| {
        json["animations"][0]["channels"][0]["target"]["path"] = json!("weights");
    });
    let scene = load_at(&path, 0.5, AnimationSelection::All);
    assert_eq!(scene.animation.skipped_morph_channels, 1);
    assert_eq!(scene.animation.count, 1);
    assert_eq!(scene.animation.duration, 0.0);
    assert_eq!(scene.mesh.positions[1], Vec3::new(1.0, 0.0, 0.0));
}

// ------------------------------------------------------------------ sequences (CLI)

fn radcache(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args(args)
        .output()
        .expect("run radcache")
}

fn work(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("animation-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("work folder");
    dir
}

/// Frame 24 of `cbox_animated.gltf` at 24 fps (t = 1 s, halfway through both
/// 2-second LINEAR animations) renders bit-identically to a static copy whose
/// nodes carry the halfway transforms — sphere (−0.175, 0, 0.125), camera
/// (0.1, 0.025, 3.9), exact halves of the f32 keys — and no animations; and
/// `--time 1` gives the same file as that frame.
#[test]
fn a_frame_equals_the_static_scene_at_its_pose() {
    let dir = work("static-pose");
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_animated");
    let mut gltf: Value =
        serde_json::from_slice(&std::fs::read(src.join("cbox_animated.gltf")).expect("gltf"))
            .expect("json");
    let obj = gltf.as_object_mut().expect("object");
    obj.remove("animations");
    for node in gltf["nodes"].as_array_mut().expect("nodes") {
        match node["name"].as_str() {
            Some("sphere") => node["translation"] = json!([-0.175, 0.0, 0.125]),
            Some("camera") => node["translation"] = json!([0.1, 0.025, 3.9]),
            _ => {}
        }
    }
    std::fs::write(
        dir.join("static.gltf"),
        serde_json::to_vec(&gltf).expect("gltf"),
    )
    .expect("write");
    std::fs::copy(src.join("cbox.bin"), dir.join("cbox.bin")).expect("bin");
    let opts = ["--width", "24", "--spp", "2", "-q"];
    let s = |p: PathBuf| p.display().to_string();
    let animated = s(src.join("cbox_animated.gltf"));
    let (frame, still, fixed) = (
        s(dir.join("frame_##.exr")),
        s(dir.join("still.exr")),
        s(dir.join("static.exr")),
    );
    for args in [
        vec!["render", &animated, "--frames", "24..24", "-o", &frame],
        vec!["render", &animated, "--time", "1", "-o", &still],
        vec!["render", &s(dir.join("static.gltf")), "-o", &fixed],
    ] {
        let mut a = args.clone();
        a.extend(opts);
        let out = radcache(&a);
        assert!(
            out.status.success(),
            "{a:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let read = |name: &str| std::fs::read(dir.join(name)).expect(name);
    assert!(
        read("frame_24.exr") == read("static.exr"),
        "frame 24 differs from the static pose"
    );
    assert!(
        read("still.exr") == read("static.exr"),
        "--time 1 differs from the static pose"
    );
}

/// `--frames`: one EXR per frame named by its `#` run, one stats JSON with
/// every frame and the totals; refusals before any work.
#[test]
fn frame_sequences_name_their_outputs_and_refuse_bad_input() {
    let dir = work("sequence");
    let scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_animated/cbox_animated.gltf");
    let scene = scene.display().to_string();
    let out_name = dir.join("f_###.exr").display().to_string();
    let stats = dir.join("seq.json").display().to_string();
    let args = [
        "render",
        &scene,
        "--frames",
        "3..5",
        "--fps",
        "12",
        "-o",
        &out_name,
        "--stats-json",
        &stats,
        "--width",
        "16",
        "--spp",
        "1",
        "-q",
    ];
    let out = radcache(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in 3..=5 {
        assert!(dir.join(format!("f_{f:03}.exr")).exists(), "frame {f}");
    }
    let v: Value =
        serde_json::from_slice(&std::fs::read(dir.join("seq.json")).expect("stats")).expect("json");
    assert_eq!(v["totals"]["frames"], 3);
    assert_eq!(v["frames"][1]["frame"], 4);
    assert!((v["frames"][1]["time"].as_f64().unwrap_or(0.0) - 4.0 / 12.0).abs() < 1e-6);
    // `compare --frames` of a sequence against itself: no error, no flicker.
    let out = radcache(&[
        "compare", &out_name, &out_name, "--frames", "3..5", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c: Value = serde_json::from_slice(&out.stdout).expect("compare json");
    assert_eq!(
        (c["flicker"].as_f64(), c["mean_relmse"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    assert_eq!(c["frames"].as_array().map(Vec::len), Some(3));

    let plain = dir.join("plain.exr").display().to_string();
    let still_scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_glossy/cbox.gltf");
    let still_scene = still_scene.display().to_string();
    let cases: [(Vec<&str>, &str); 5] = [
        (
            vec!["render", &scene, "--frames", "0..2", "-o", &plain],
            "run of #",
        ),
        (
            vec!["render", &scene, "--frames", "2..1", "-o", &out_name],
            "FIRST must be <= LAST",
        ),
        (
            vec![
                "render", &scene, "--frames", "0..1", "-o", &out_name, "--fps", "0",
            ],
            "--fps",
        ),
        (
            vec!["render", &still_scene, "--frames", "0..1", "-o", &out_name],
            "has no animations",
        ),
        (
            vec![
                "render",
                &scene,
                "--frames",
                "0..1",
                "-o",
                &out_name,
                "--animation",
                "nope",
            ],
            "no animation named",
        ),
    ];
    for (args, expected) in cases {
        let out = radcache(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(expected) && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
        assert!(!dir.join("plain.exr").exists() && !dir.join("f_000.exr").exists());
    }
}

/// `--temporal on` carries the cache from frame to frame (every frame after
/// the first starts from the previous records; while only the camera moves
/// none is dropped, while the sphere moves those it reaches are); frame 0,
/// and every frame with `--temporal off`, equal the frame rendered alone,
/// bit for bit.
#[test]
fn temporal_cache_carries_across_camera_only_frames() {
    let dir = work("temporal");
    let scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_animated/cbox_animated.gltf");
    let scene = scene.display().to_string();
    let opts = [
        "--integrator",
        "radiance-cache",
        "--width",
        "24",
        "--spp",
        "1",
        "--gather",
        "4",
        "-q",
    ];
    let run = |animation: &str, temporal: &str, frames: &str, name: &str| -> Value {
        let out = dir.join(format!("{name}_#.exr")).display().to_string();
        let stats = dir.join(format!("{name}.json")).display().to_string();
        let mut args = vec![
            "render",
            &scene,
            "--frames",
            frames,
            "--animation",
            animation,
            "--temporal",
            temporal,
            "-o",
            &out,
            "--stats-json",
            &stats,
        ];
        args.extend(opts);
        let o = radcache(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&std::fs::read(dir.join(format!("{name}.json"))).expect("stats"))
            .expect("json")
    };
    let on = run("camera", "on", "0..3", "on");
    let reuse: Vec<bool> = (0..4)
        .map(|i| on["frames"][i]["temporal_carried"] == true)
        .collect();
    assert_eq!(reuse, [false, true, true, true]);
    let records: Vec<u64> = (0..4)
        .map(|i| on["frames"][i]["records"].as_u64().unwrap_or(0))
        .collect();
    assert!(
        records.windows(2).all(|w| w[1] >= w[0]),
        "records {records:?}"
    );
    assert!((1..4).all(|i| on["frames"][i]["temporal"]["records_dropped"] == 0));
    let moving = run("all", "on", "0..2", "moving");
    assert!((1..3).all(|i| moving["frames"][i]["temporal_carried"] == true));
    let dropped: u64 = (1..3)
        .map(|i| {
            moving["frames"][i]["temporal"]["records_dropped"]
                .as_u64()
                .unwrap_or(0)
        })
        .sum();
    assert!(dropped > 0, "{moving}");
    run("camera", "off", "0..3", "off");
    for f in 0..4 {
        run("camera", "off", &format!("{f}..{f}"), &format!("alone{f}"));
        let read = |name: String| std::fs::read(dir.join(name)).expect("frame");
        assert!(
            read(format!("off_{f}.exr")) == read(format!("alone{f}_{f}.exr")),
            "frame {f}"
        );
    }
    let read = |name: &str| std::fs::read(dir.join(name)).expect("frame");
    assert!(read("on_0.exr") == read("alone0_0.exr"));
    assert!(
        read("on_1.exr") != read("alone1_1.exr"),
        "frame 1 did not use the carried cache"
    );
    assert!(!std::fs::read_dir(&dir).expect("dir").any(|e| e
        .map(|e| e
            .file_name()
            .to_string_lossy()
            .starts_with(".radcache-temporal"))
        .unwrap_or(false)));
}
