//! Pixels do not change by accident: every scene in `scenes/` × every integrator
//! (and the radiance cache's optional paths) rendered small through the CLI, each
//! image's decoded f32 pixels hashed (SHA-256 of their bits) and compared with
//! `tests/data/golden_images.txt`, recorded from `main` at c8d4fd8 before the
//! restructure of issue 21 moved any code.
//!
//! A hash mismatch means some pixel differs in some bit: a change that alters
//! pixels on purpose re-records the file and says so in its commit:
//!
//! ```text
//! RADCACHE_BLESS_GOLDEN=1 cargo test --release --test golden_images
//! ```
//!
//! The renders at one thread and at three threads must hash like the golden
//! two-thread render (same seed, same image, whatever the thread count).
//!
//! The scenes of [`DATA_SCENES`] read the third-party data folder
//! (`tests/support/data.rs`): without it their cases are skipped, loudly, and
//! the others still run.

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

const GOLDEN: &str = "tests/data/golden_images.txt";

/// Any EXR serves as an environment map: the Mitsuba reference of the default scene.
const ENV: &str = "tests/data/reference/cbox_gltf_mitsuba_8192spp.exr";

/// (case name, scene relative to the repository, extra CLI options).
const CASES: &[(&str, &str, &[&str])] = &[
    (
        "cbox-path",
        "scenes/cbox_glossy/cbox.gltf",
        &["--integrator", "path"],
    ),
    (
        "cbox-irradiance",
        "scenes/cbox_glossy/cbox.gltf",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "cbox-irradiance-ward",
        "scenes/cbox_glossy/cbox.gltf",
        &[
            "--integrator",
            "irradiance-cache",
            "--cache-metric",
            "ward",
            "--quality",
            "2",
        ],
    ),
    (
        "cbox-radiance",
        "scenes/cbox_glossy/cbox.gltf",
        &["--integrator", "radiance-cache"],
    ),
    // At 96 px: the width where a change to the closest-hit tie rule (a
    // later triangle whose t rounds to the best one's) showed, 48 px did not.
    (
        "cbox-radiance-96",
        "scenes/cbox_glossy/cbox.gltf",
        &["--integrator", "radiance-cache", "--width", "96"],
    ),
    (
        "cbox-radiance-auto-gradient",
        "scenes/cbox_glossy/cbox.gltf",
        &[
            "--integrator",
            "radiance-cache",
            "--vertex-samples",
            "auto",
            "--rotation",
            "gradient",
        ],
    ),
    (
        "cbox-radiance-bands4-nopilot",
        "scenes/cbox_glossy/cbox.gltf",
        &[
            "--integrator",
            "radiance-cache",
            "--bands",
            "4",
            "--pilot",
            "off",
            "--gather",
            "8",
        ],
    ),
    (
        "floor-path",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "path"],
    ),
    (
        "floor-irradiance",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "floor-radiance",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "radiance-cache"],
    ),
    (
        "floor-radiance-k4",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "radiance-cache", "--vertex-samples", "4"],
    ),
    (
        "mrs-path",
        "scenes/metal_rough_spheres/scene.toml",
        &["--integrator", "path"],
    ),
    (
        "mrs-irradiance",
        "scenes/metal_rough_spheres/scene.toml",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "mrs-radiance",
        "scenes/metal_rough_spheres/scene.toml",
        &["--integrator", "radiance-cache"],
    ),
    (
        "measured-path",
        "scenes/measured_materials/measured_materials.gltf",
        &["--integrator", "path"],
    ),
    (
        "measured-irradiance",
        "scenes/measured_materials/measured_materials.gltf",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "measured-radiance",
        "scenes/measured_materials/measured_materials.gltf",
        &["--integrator", "radiance-cache"],
    ),
    (
        "measured-toml-path",
        "scenes/measured_materials/scene.toml",
        &["--integrator", "path"],
    ),
    (
        "measured-toml-irradiance",
        "scenes/measured_materials/scene.toml",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "measured-toml-radiance",
        "scenes/measured_materials/scene.toml",
        &["--integrator", "radiance-cache"],
    ),
    (
        "spheres-path",
        "scenes/roughness_spheres/roughness_spheres.gltf",
        &["--integrator", "path"],
    ),
    (
        "spheres-irradiance",
        "scenes/roughness_spheres/roughness_spheres.gltf",
        &["--integrator", "irradiance-cache"],
    ),
    (
        "spheres-radiance",
        "scenes/roughness_spheres/roughness_spheres.gltf",
        &["--integrator", "radiance-cache"],
    ),
    (
        "floor-radiance-auto",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "radiance-cache", "--vertex-samples", "auto"],
    ),
    (
        "floor-path-env",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "path", "--env", ENV],
    ),
    (
        "floor-radiance-env",
        "scenes/glossy_floor/glossy_floor.gltf",
        &["--integrator", "radiance-cache", "--env", ENV],
    ),
    (
        "variant-radiance",
        "tests/data/reference/cbox_variant/cbox_metal.gltf",
        &["--integrator", "radiance-cache"],
    ),
];

/// Scenes reading the data folder (a `data:` glTF, measured library entries).
const DATA_SCENES: &[&str] = &[
    "scenes/metal_rough_spheres/scene.toml",
    "scenes/measured_materials/measured_materials.gltf",
    "scenes/measured_materials/scene.toml",
];

/// Cases also rendered at one and at three threads.
const THREAD_CASES: &[&str] = &[
    "cbox-path",
    "cbox-irradiance",
    "cbox-radiance-auto-gradient",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Renders one case at 48 px wide (unless its options give `--width`), 4 spp, seed 3 with the data folder `data`
/// and returns the SHA-256 of its pixels' f32 bits (RGB, row-major,
/// little-endian).
fn render_hash(name: &str, scene: &str, extra: &[&str], threads: u32, data: &Path) -> String {
    let out = std::env::temp_dir().join(format!(
        "radcache-golden-{}-{name}-t{threads}.exr",
        std::process::id()
    ));
    let status = Command::new(env!("CARGO_BIN_EXE_radcache"))
        .current_dir(root())
        .arg("render")
        .arg(scene)
        .arg("-o")
        .arg(&out)
        .args(if extra.contains(&"--width") {
            &[][..]
        } else {
            &["--width", "48"][..]
        })
        .args(["--spp", "4", "--seed", "3", "--quiet"])
        .args(["--threads", &threads.to_string()])
        .arg("--data")
        .arg(data)
        .args(extra)
        .status()
        .expect("run radcache");
    assert!(status.success(), "{name}: render failed");
    let hash = pixel_hash(&out);
    std::fs::remove_file(&out).ok();
    hash
}

fn pixel_hash(path: &Path) -> String {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                vec![[0f32; 3]; resolution.width() * resolution.height()],
            )
        },
        |(width, pixels): &mut (usize, Vec<[f32; 3]>),
         position,
         (r, g, b, _a): (f32, f32, f32, f32)| {
            pixels[position.y() * *width + position.x()] = [r, g, b];
        },
    )
    .expect("read EXR");
    let size = image.layer_data.size;
    let mut hasher = Sha256::new();
    hasher.update((size.width() as u32).to_le_bytes());
    hasher.update((size.height() as u32).to_le_bytes());
    for pixel in &image.layer_data.channel_data.pixels.1 {
        for c in pixel {
            hasher.update(c.to_bits().to_le_bytes());
        }
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn read_golden() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(root().join(GOLDEN)).expect("read golden file");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (name, hash) = l.split_once(' ').expect("`name hash` lines");
            (name.to_string(), hash.trim().to_string())
        })
        .collect()
}

#[test]
fn every_scene_and_integrator_renders_its_golden_pixels() {
    let data = support::data::data_dir(
        "golden_images::every_scene_and_integrator_renders_its_golden_pixels (the metal_rough_spheres and measured_materials cases only)",
    );
    let bless = std::env::var_os("RADCACHE_BLESS_GOLDEN").is_some();
    assert!(
        data.is_some() || !bless,
        "re-recording every case needs the data folder"
    );
    let data_path = data.clone().unwrap_or_else(support::data::location);
    let hashes: Vec<(String, String)> = CASES
        .iter()
        .filter(|(_, scene, _)| data.is_some() || !DATA_SCENES.contains(scene))
        .map(|(name, scene, extra)| {
            let hash = render_hash(name, scene, extra, 2, &data_path);
            (name.to_string(), hash)
        })
        .collect();
    if bless {
        let mut text = String::from(
            "# SHA-256 of the f32 pixels of tests/golden_images.rs' cases (48 px wide, 4 spp, seed 3).\n",
        );
        for (name, hash) in &hashes {
            text.push_str(&format!("{name} {hash}\n"));
        }
        std::fs::write(root().join(GOLDEN), text).expect("write golden file");
        return;
    }
    let golden = read_golden();
    assert_eq!(
        golden.len(),
        CASES.len(),
        "golden file lists every case once"
    );
    let changed: Vec<&str> = hashes
        .iter()
        .filter(|(name, hash)| golden.get(name) != Some(hash))
        .map(|(name, _)| name.as_str())
        .collect();
    assert!(changed.is_empty(), "pixels changed in: {changed:?}");

    for name in THREAD_CASES {
        let (_, scene, extra) = CASES.iter().find(|c| c.0 == *name).expect("case");
        for threads in [1, 3] {
            assert_eq!(
                render_hash(name, scene, extra, threads, &data_path),
                golden[*name],
                "{name} at {threads} thread(s) differs from the two-thread golden image"
            );
        }
    }
}
