//! The fuzz targets: for each reader, its seed files and its entry point.
//!
//! Seeds come from the repository (scenes, BRDF descriptors), from files
//! made here (a GLB packed from a repository scene, a textured quad, small
//! EXRs in every compression, a MERL file, a baked HSH table) and, when
//! present, from the data folder (glTF samples, RGL files, fit CSVs).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glam::{Vec2, Vec3};
use radcache::brdf::library::Library;
use radcache::brdf::measured::fits;
use radcache::brdf::measured::merl::MerlBrdf;
use radcache::brdf::measured::rgl::RglBrdf;
use radcache::brdf::AnyBrdf;

use crate::mutate;
use crate::support::Pcg32;

/// How a clean mutant ended.
#[derive(Debug)]
pub enum Outcome {
    /// Read (and rendered) without error.
    Loaded,
    /// Refused with a clean one-line error naming a file.
    Refused,
}

/// How a seed's file is mutated.
#[derive(Clone, Copy)]
enum Format {
    Json,
    Glb,
    /// A glTF `.bin` buffer: 32-bit words, then bytes.
    Buffer,
    Png,
    Toml,
    Csv,
    /// A binary file whose first `n` bytes are its header.
    Header(usize),
    /// A header-first binary file with an FNV-1a trailer (`.hsh` tables).
    Checksummed(usize),
    /// A cache file (`.rcache`: JSON metadata, SHA-256 trailer).
    Rcache,
}

/// The real entry point a target drives.
#[derive(Clone, Copy)]
enum Entry {
    /// `radcache render SCENE` (4 px wide, 1 spp, one thread, path tracer),
    /// `SCENE` being the seed's first file; `env` adds `--env env.exr`.
    Render {
        env: bool,
    },
    /// `radcache compare test.exr ref.exr --heatmap heat.png`.
    Compare,
    Rgl,
    Merl,
    SgdCsv,
    AbcCsv,
    /// Every descriptor of `brdfs/` opened, its BRDF built and evaluated.
    Descriptor,
    /// Every baked table of `brdfs/baked/` read.
    Table,
    /// `radcache render cbox.gltf --cache-in cache.rcache` with the seed's
    /// settings (`CACHE_ARGS` and its integrator), then `radcache cache info`.
    CacheIn,
}

/// The settings cache seeds are filled with (and mutants rendered at).
const CACHE_ARGS: [&str; 8] = [
    "--width",
    "12",
    "--spp",
    "1",
    "--threads",
    "1",
    "--gather",
    "4",
];

/// One seed: files staged in the work folder, one of which is mutated.
#[derive(Clone)]
pub struct Seed {
    label: String,
    files: Vec<(String, Vec<u8>)>,
    mutated: usize,
}

pub struct Target {
    pub name: &'static str,
    /// Memory a mutant may use per byte of its input (see `main.rs`).
    pub expansion: usize,
    pub bounded_mutants: u64,
    format: Format,
    entry: Entry,
    make_seeds: fn() -> Vec<Seed>,
    seeds: OnceLock<Vec<Seed>>,
}

/// One input: files to stage, one of them mutated.
pub struct Mutant {
    seed_label: String,
    files: Vec<(String, Vec<u8>)>,
    mutated: usize,
    operations: usize,
}

impl Mutant {
    /// Writes the files into `dir`; returns their total size.
    pub fn stage(&self, dir: &Path) -> usize {
        let mut total = 0;
        for (name, bytes) in &self.files {
            let path = dir.join(name);
            std::fs::create_dir_all(path.parent().expect("parent")).expect("stage folder");
            std::fs::write(&path, bytes).expect("stage file");
            total += bytes.len();
        }
        total
    }

    pub fn describe(&self) -> String {
        format!(
            "{} {}, {} mutations",
            self.seed_label,
            self.mutated_file(),
            self.operations
        )
    }

    pub fn mutated_file(&self) -> &str {
        &self.files[self.mutated].0
    }

    pub fn seed_label(&self) -> &str {
        &self.seed_label
    }

    pub fn extension(&self) -> &str {
        Path::new(self.mutated_file())
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("bin")
    }
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The data folder, when there is one (`support::data`: without it the
/// seeds made from its files are skipped, loudly, unless `CI` or
/// `RADCACHE_DATA` is set).
pub fn data_dir() -> Option<PathBuf> {
    static DIR: OnceLock<Option<PathBuf>> = OnceLock::new();
    DIR.get_or_init(|| {
        crate::support::data::data_dir(
            "fuzz seeds from the data folder (glTF samples, RGL files, fit CSVs)",
        )
    })
    .clone()
}

/// The data folder, or an empty folder standing for its absence.
fn data_dir_or_empty() -> PathBuf {
    data_dir().unwrap_or_else(|| {
        let empty = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-no-data");
        std::fs::create_dir_all(&empty).expect("empty data folder");
        empty
    })
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("seed {}: {e}", path.display()))
}

/// A seed of every file of `folder` (not recursing), mutating `mutated`.
fn folder_seed(label: &str, folder: &Path, mutated: &str, skip: &[&str]) -> Seed {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(folder)
        .unwrap_or_else(|e| panic!("seed folder {}: {e}", folder.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            !skip.iter().any(|s| name.ends_with(s))
        })
        .map(|p| {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .expect("name")
                .to_string();
            let bytes = read(&p);
            (name, bytes)
        })
        .collect();
    files.sort();
    let mutated = files
        .iter()
        .position(|(n, _)| n == mutated)
        .unwrap_or_else(|| panic!("{mutated} not in {}", folder.display()));
    Seed {
        label: label.to_string(),
        files,
        mutated,
    }
}

impl Seed {
    /// Puts the file named `name` first (the scene a render reads).
    fn scene_first(mut self, name: &str) -> Seed {
        if let Some(i) = self.files.iter().position(|(n, _)| n == name) {
            let mutated_name = self.files[self.mutated].0.clone();
            let file = self.files.remove(i);
            self.files.insert(0, file);
            self.mutated = self
                .files
                .iter()
                .position(|(n, _)| *n == mutated_name)
                .expect("mutated file");
        }
        self
    }
}

/// The repository's glTF scenes small enough to load in milliseconds.
const SCENES: [(&str, &str); 3] = [
    ("glossy_floor", "glossy_floor"),
    ("roughness_spheres", "roughness_spheres"),
    ("cbox", "cbox_glossy"),
];

fn scene_seeds(mutate_bin: bool) -> Vec<Seed> {
    SCENES
        .iter()
        .map(|(stem, folder)| {
            let gltf = format!("{stem}.gltf");
            let file = if mutate_bin {
                format!("{stem}.bin")
            } else {
                gltf.clone()
            };
            folder_seed(stem, &repo().join("scenes").join(folder), &file, &[".png"])
                .scene_first(&gltf)
        })
        .collect()
}

fn gltf_json_seeds() -> Vec<Seed> {
    let mut seeds = scene_seeds(false);
    if let Some(data) = data_dir() {
        for (label, folder, file) in [
            ("cameras", "gltf/Cameras/glTF", "Cameras.gltf"),
            (
                "texture_transform",
                "gltf/TextureTransformTest/glTF",
                "TextureTransformTest.gltf",
            ),
        ] {
            seeds.push(folder_seed(label, &data.join(folder), file, &[]).scene_first(file));
        }
    }
    seeds.push(textured_quad_seed("quad_json", "png", false));
    // Shared meshes and EXT_mesh_gpu_instancing (required).
    let (json, bin) = crate::support::scenes::gpu_instancing_gltf(true, 2);
    seeds.push(Seed {
        label: "gpu_instancing".into(),
        files: vec![
            ("inst.gltf".into(), json.into_bytes()),
            ("inst.bin".into(), bin),
        ],
        mutated: 0,
    });
    seeds
}

/// A GLB packed from a `.gltf` + `.bin` pair (its one buffer made the
/// binary chunk).
fn pack_glb(gltf: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json: serde_json::Value = serde_json::from_slice(gltf).expect("scene JSON");
    json["buffers"] = serde_json::json!([{ "byteLength": bin.len() }]);
    mutate::build_glb(&serde_json::to_vec(&json).expect("JSON"), Some(bin))
}

/// Render descriptions: the repository's `measured_materials` (its entries'
/// data is in the data folder) and one made here over `glossy_floor` with
/// analytic library entries and every light type.
fn scene_toml_seeds() -> Vec<Seed> {
    let measured = folder_seed(
        "measured_materials",
        &repo().join("scenes/measured_materials"),
        "scene.toml",
        &[".png"],
    )
    .scene_first("scene.toml");
    let floor = repo().join("scenes/glossy_floor");
    let toml = r#"gltf = "glossy_floor.gltf"
camera = 0

[materials]
"floor_glossy_metal" = "gold-ggx"
"white" = "matte-white"
"2" = "ward-aniso"

[[lights]]
type = "point"
position = [0.0, 1.5, 0.0]
intensity = [2.0, 2.0, 2.0]

[[lights]]
type = "directional"
direction = [0.3, -1.0, 0.2]
irradiance = [1.0, 1.0, 1.0]

[[lights]]
type = "quad"
corner = [-0.5, 1.9, -0.5]
edge_u = [1.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
radiance = [4.0, 4.0, 4.0]

[[lights]]
type = "environment"
radiance = [0.1, 0.1, 0.1]
"#;
    let made = Seed {
        label: "glossy_floor".into(),
        files: vec![
            ("scene.toml".into(), toml.as_bytes().to_vec()),
            (
                "glossy_floor.gltf".into(),
                read(&floor.join("glossy_floor.gltf")),
            ),
            (
                "glossy_floor.bin".into(),
                read(&floor.join("glossy_floor.bin")),
            ),
        ],
        mutated: 0,
    };
    // The same with a sun and sky (every key) as its environment.
    let sunsky = toml.replace(
        "type = \"environment\"\nradiance = [0.1, 0.1, 0.1]",
        "type = \"sunsky\"\nelevation = 30.0\nazimuth = 45.0\nturbidity = 3.0\nalbedo = [0.1, 0.2, 0.3]\n\
         sun_scale = 1.0\nsky_scale = 1.0\naperture = 0.5358",
    );
    assert_ne!(sunsky, toml);
    let mut made_sunsky = Seed {
        label: "glossy_floor_sunsky".into(),
        ..made.clone()
    };
    made_sunsky.files[0].1 = sunsky.into_bytes();
    vec![measured, made, made_sunsky]
}

fn glb_seeds() -> Vec<Seed> {
    let mut seeds = Vec::new();
    for (stem, folder) in SCENES.iter().take(2) {
        let dir = repo().join("scenes").join(folder);
        let glb = pack_glb(
            &read(&dir.join(format!("{stem}.gltf"))),
            &read(&dir.join(format!("{stem}.bin"))),
        );
        seeds.push(Seed {
            label: stem.to_string(),
            files: vec![(format!("{stem}.glb"), glb)],
            mutated: 0,
        });
    }
    if let Some(data) = data_dir() {
        for (label, file) in [
            ("box", "gltf/Box/glTF-Binary/Box.glb"),
            ("cornell", "gltf/CornellBox/CornellBox.glb"),
            (
                "emissive",
                "gltf/EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb",
            ),
            (
                "normal_tangent",
                "gltf/NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
            ),
            // TANGENT given (the other one's tangents are generated).
            (
                "normal_tangent_mirror",
                "gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
            ),
            (
                "box_animated",
                "gltf/BoxAnimated/glTF-Binary/BoxAnimated.glb",
            ),
            (
                "interpolation",
                "gltf/InterpolationTest/glTF-Binary/InterpolationTest.glb",
            ),
        ] {
            seeds.push(Seed {
                label: label.into(),
                files: vec![(format!("{label}.glb"), read(&data.join(file)))],
                mutated: 0,
            });
        }
    }
    seeds
}

/// A unit quad with UVs whose material samples `tex.EXT` as base colour,
/// metallic-roughness and emission, and a camera looking at it.
fn textured_quad_seed(label: &str, extension: &str, mutate_texture: bool) -> Seed {
    let positions: [f32; 12] = [-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.];
    let uvs: [f32; 8] = [0., 1., 1., 1., 1., 0., 0., 0.];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin = Vec::new();
    bin.extend(positions.iter().flat_map(|v| v.to_le_bytes()));
    bin.extend(uvs.iter().flat_map(|v| v.to_le_bytes()));
    bin.extend(indices.iter().flat_map(|v| v.to_le_bytes()));
    let mime = if extension == "png" {
        "image/png"
    } else {
        "image/jpeg"
    };
    let gltf = serde_json::json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        "nodes": [
            { "mesh": 0 },
            { "camera": 0, "translation": [0.0, 0.0, 3.0] }
        ],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.8, "znear": 0.01, "aspectRatio": 1.0 } }],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "TEXCOORD_0": 1 },
            "indices": 2,
            "material": 0
        }] }],
        "materials": [{
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": 0 },
                "metallicRoughnessTexture": { "index": 0 }
            },
            "emissiveTexture": { "index": 0 },
            "emissiveFactor": [1.0, 1.0, 1.0]
        }],
        "textures": [{ "source": 0, "sampler": 0 }],
        "samplers": [{ "magFilter": 9728, "wrapS": 33648, "wrapT": 10497 }],
        "images": [{ "uri": format!("tex.{extension}"), "mimeType": mime }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
              "min": [-1.0, -1.0, 0.0], "max": [1.0, 1.0, 0.0] },
            { "bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2" },
            { "bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 32 },
            { "buffer": 0, "byteOffset": 80, "byteLength": 12 }
        ],
        "buffers": [{ "uri": "quad.bin", "byteLength": bin.len() }]
    });
    let texture = match extension {
        "png" => small_png(),
        _ => read(&repo().join("tests/data/fuzz/seeds/texture.jpg")),
    };
    Seed {
        label: label.into(),
        files: vec![
            (
                "quad.gltf".into(),
                serde_json::to_vec_pretty(&gltf).expect("JSON"),
            ),
            ("quad.bin".into(), bin),
            (format!("tex.{extension}"), texture),
        ],
        mutated: if mutate_texture { 2 } else { 0 },
    }
}

/// A 16 × 16 RGBA gradient.
fn small_png() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, 16, 16);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("PNG header");
        let pixels: Vec<u8> = (0..16 * 16)
            .flat_map(|i| [(i % 16 * 16) as u8, (i / 16 * 16) as u8, 128, 255])
            .collect();
        writer.write_image_data(&pixels).expect("PNG data");
    }
    out
}

fn png_seeds() -> Vec<Seed> {
    let mut seeds = vec![textured_quad_seed("quad_png", "png", true)];
    if let Some(data) = data_dir() {
        let dir = data.join("gltf/TextureTransformTest/glTF");
        for png in ["UV.png", "Arrow.png"] {
            let mut seed = textured_quad_seed(
                &format!("quad_{}", png.trim_end_matches(".png")),
                "png",
                true,
            );
            seed.files[2].1 = read(&dir.join(png));
            seeds.push(seed);
        }
    }
    seeds
}

/// Baseline and progressive JPEGs (32 × 32, made with Pillow for these tests).
fn jpeg_seeds() -> Vec<Seed> {
    let mut progressive = textured_quad_seed("quad_progressive", "jpg", true);
    progressive.files[2].1 = read(&repo().join("tests/data/fuzz/seeds/texture-progressive.jpg"));
    vec![textured_quad_seed("quad_jpeg", "jpg", true), progressive]
}

/// Small EXRs of every compression the exr crate writes, f16 and f32.
fn exr_files() -> Vec<(String, Vec<u8>)> {
    use exr::prelude::*;
    let mut files = Vec::new();
    for (name, compression) in [
        ("uncompressed", Compression::Uncompressed),
        ("rle", Compression::RLE),
        ("zips", Compression::ZIP1),
        ("zip", Compression::ZIP16),
        ("piz", Compression::PIZ),
        ("pxr24", Compression::PXR24),
        ("b44", Compression::B44),
    ] {
        for half in [false, true] {
            let (w, h) = (24, 12);
            let value = |x: usize, y: usize, c: usize| (x + 2 * y + 7 * c) as f32 / 40.0;
            let channels = |c: usize| {
                if half {
                    FlatSamples::F16(
                        (0..w * h)
                            .map(|i| f16::from_f32(value(i % w, i / w, c)))
                            .collect(),
                    )
                } else {
                    FlatSamples::F32((0..w * h).map(|i| value(i % w, i / w, c)).collect())
                }
            };
            let list = AnyChannels::sort(
                vec![
                    AnyChannel::new("R", channels(0)),
                    AnyChannel::new("G", channels(1)),
                    AnyChannel::new("B", channels(2)),
                ]
                .into(),
            );
            let layer = Layer::new(
                (w, h),
                LayerAttributes::named("fuzz"),
                Encoding {
                    compression,
                    ..Encoding::default()
                },
                list,
            );
            let mut bytes = Vec::new();
            Image::from_layer(layer)
                .write()
                .to_buffered(std::io::Cursor::new(&mut bytes))
                .expect("EXR seed");
            files.push((format!("{name}{}", if half { "_half" } else { "" }), bytes));
        }
    }
    files
}

fn env_exr_seeds() -> Vec<Seed> {
    let floor = repo().join("scenes/glossy_floor");
    exr_files()
        .into_iter()
        .map(|(label, bytes)| Seed {
            label,
            files: vec![
                (
                    "glossy_floor.gltf".into(),
                    read(&floor.join("glossy_floor.gltf")),
                ),
                (
                    "glossy_floor.bin".into(),
                    read(&floor.join("glossy_floor.bin")),
                ),
                ("env.exr".into(), bytes),
            ],
            mutated: 2,
        })
        .collect()
}

fn compare_exr_seeds() -> Vec<Seed> {
    let mut seeds: Vec<Seed> = exr_files()
        .into_iter()
        .map(|(label, bytes)| Seed {
            label,
            files: vec![
                ("test.exr".into(), bytes.clone()),
                ("ref.exr".into(), bytes),
            ],
            mutated: 0,
        })
        .collect();
    // A real render (the Cycles reference of the default scene, ZIP f32).
    let reference = read(&repo().join("tests/data/reference/cbox_gltf_cycles_1024spp.exr"));
    seeds.push(Seed {
        label: "cycles".into(),
        files: vec![
            ("test.exr".into(), reference.clone()),
            ("ref.exr".into(), reference),
        ],
        mutated: 0,
    });
    seeds
}

fn rgl_seeds() -> Vec<Seed> {
    let Some(data) = data_dir() else {
        return Vec::new();
    };
    [
        "paper_white_rgb",
        "satin_rosaline_rgb",
        "cc_ibiza_sunset_rgb",
        "colodur_napoli_4f_rgb",
    ]
    .iter()
    .map(|stem| Seed {
        label: stem.to_string(),
        files: vec![(
            "brdf.bsdf".into(),
            read(&data.join(format!("brdf/rgl/{stem}.bsdf"))),
        )],
        mutated: 0,
    })
    .collect()
}

/// A MERL file (90 × 90 × 180 bins, three f64 channels) of a smooth
/// synthetic BRDF: made here, since the data folder holds no MERL file.
fn merl_seeds() -> Vec<Seed> {
    let (th, td, pd) = (90usize, 90usize, 180usize);
    let n = th * td * pd;
    let mut bytes = Vec::with_capacity(12 + 24 * n);
    for d in [th, td, pd] {
        bytes.extend_from_slice(&(d as i32).to_le_bytes());
    }
    for c in 0..3 {
        for i in 0..n {
            let theta_h = (i / (td * pd)) as f64 / th as f64;
            let v = 0.02 * (c + 1) as f64 + 5.0 * (-30.0 * theta_h * theta_h).exp();
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    vec![Seed {
        label: "synthetic".into(),
        files: vec![("brdf.binary".into(), bytes)],
        mutated: 0,
    }]
}

fn csv_seeds(file: &str) -> Vec<Seed> {
    let Some(data) = data_dir() else {
        return Vec::new();
    };
    vec![Seed {
        label: file.trim_end_matches(".csv").into(),
        files: vec![("fit.csv".into(), read(&data.join("brdf/fits").join(file)))],
        mutated: 0,
    }]
}

fn descriptor_seeds() -> Vec<Seed> {
    let dir = repo().join("brdfs");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("brdfs/")
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|name| Seed {
            label: name.trim_end_matches(".toml").into(),
            files: vec![(format!("brdfs/{name}"), read(&dir.join(name)))],
            mutated: 0,
        })
        .collect()
}

/// A table baked here from the repository's `matte-white` and `phong-e20`
/// descriptors (the tables of `brdfs/baked/` are build artefacts).
fn table_seeds() -> Vec<Seed> {
    let mut seeds = Vec::new();
    for name in ["matte-white", "phong-e20"] {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-bake-{name}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("bake folder");
        let descriptor = read(&repo().join("brdfs").join(format!("{name}.toml")));
        std::fs::write(dir.join(format!("{name}.toml")), &descriptor).expect("descriptor");
        let library = Library::open(&dir, &data_dir_or_empty()).expect("library");
        let entry = library.entry(name).expect("entry").clone();
        library.bake_and_write(&entry, None).expect("bake");
        let table = read(&library.table_path(name));
        seeds.push(Seed {
            label: name.into(),
            files: vec![
                (format!("brdfs/{name}.toml"), descriptor),
                (format!("brdfs/baked/{name}.hsh"), table),
            ],
            mutated: 1,
        });
    }
    seeds
}

/// Cache files of both caches on the Cornell box, filled at `CACHE_ARGS`;
/// the seed's first line names its integrator.
fn rcache_seeds() -> Vec<Seed> {
    let scene = repo().join("scenes/cbox_glossy");
    let mut seeds = Vec::new();
    for integrator in ["radiance-cache", "irradiance-cache"] {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-rcache-{integrator}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("cache seed folder");
        let out = dir.join("cache.rcache");
        let mut args: Vec<String> = ["radcache", "cache", "fill"].map(String::from).to_vec();
        args.push(path_string(&scene.join("cbox.gltf")));
        args.extend(["-q", "--integrator", integrator, "-o"].map(String::from));
        args.push(path_string(&out));
        args.extend(CACHE_ARGS.map(String::from));
        use clap::Parser;
        let cli = radcache::cli::Cli::try_parse_from(args).expect("cache fill arguments");
        radcache::commands::run(cli).expect("cache fill of a seed");
        seeds.push(Seed {
            label: integrator.into(),
            files: vec![
                ("cbox.gltf".into(), read(&scene.join("cbox.gltf"))),
                ("cbox.bin".into(), read(&scene.join("cbox.bin"))),
                ("cache.rcache".into(), read(&out)),
                ("integrator".into(), integrator.as_bytes().to_vec()),
            ],
            mutated: 2,
        });
    }
    seeds
}

/// Memory per byte of a textured scene: the loader's own ceiling
/// (`MAX_PIXELS_PER_ENCODED_BYTE` pixels per byte, each decoded to at most
/// 16 bytes and converted to a 16-byte f32 RGBA texel).
const TEXTURE_EXPANSION: usize = 32 * radcache::scene::gltf::MAX_PIXELS_PER_ENCODED_BYTE as usize;

pub fn all() -> Vec<Target> {
    let target = |name, format, entry, expansion, bounded_mutants, make_seeds| Target {
        name,
        expansion,
        bounded_mutants,
        format,
        entry,
        make_seeds,
        seeds: OnceLock::new(),
    };
    let render = Entry::Render { env: false };
    vec![
        // Bounded mutant counts: ≈ 45 s on two cores in all (each target's
        // time is printed on its line; docs/results.md §3.5).
        target("gltf-json", Format::Json, render, 64, 1500, gltf_json_seeds),
        target("gltf-bin", Format::Buffer, render, 64, 800, || {
            scene_seeds(true)
        }),
        target("glb", Format::Glb, render, 64, 1000, glb_seeds),
        target(
            "scene-toml",
            Format::Toml,
            render,
            64,
            800,
            scene_toml_seeds,
        ),
        target(
            "png",
            Format::Png,
            render,
            TEXTURE_EXPANSION,
            800,
            png_seeds,
        ),
        target(
            "jpeg",
            Format::Header(200),
            render,
            TEXTURE_EXPANSION,
            600,
            jpeg_seeds,
        ),
        target(
            "exr-env",
            Format::Header(400),
            Entry::Render { env: true },
            64,
            800,
            env_exr_seeds,
        ),
        target(
            "exr-compare",
            Format::Header(400),
            Entry::Compare,
            64,
            800,
            compare_exr_seeds,
        ),
        target("rgl", Format::Header(512), Entry::Rgl, 16, 1000, rgl_seeds),
        target("merl", Format::Header(12), Entry::Merl, 4, 150, merl_seeds),
        target("sgd-csv", Format::Csv, Entry::SgdCsv, 64, 800, || {
            csv_seeds("merl_sgd_bagher2012.csv")
        }),
        target("abc-csv", Format::Csv, Entry::AbcCsv, 64, 800, || {
            csv_seeds("merl_abc_low2012.csv")
        }),
        target(
            "descriptor",
            Format::Toml,
            Entry::Descriptor,
            64,
            1500,
            descriptor_seeds,
        ),
        target(
            "hsh-table",
            Format::Checksummed(144),
            Entry::Table,
            64,
            1000,
            table_seeds,
        ),
        target(
            "rcache",
            Format::Rcache,
            Entry::CacheIn,
            64,
            300,
            rcache_seeds,
        ),
    ]
}

impl Target {
    /// True when every seed of the target is in the (absent) data folder.
    pub fn has_no_seeds(&self) -> bool {
        self.seeds().is_empty()
    }

    fn seeds(&self) -> &[Seed] {
        self.seeds.get_or_init(self.make_seeds)
    }

    /// Mutant `seed`: a seed file and 1–4 stacked mutations, from `seed` alone.
    pub fn mutant(&self, seed: u64) -> Mutant {
        let stream = self
            .name
            .bytes()
            .fold(17u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64));
        let mut rng = Pcg32::new(seed, stream);
        let seeds = self.seeds();
        if seeds.is_empty() {
            return Mutant {
                seed_label: "none".into(),
                files: vec![("empty".into(), Vec::new())],
                mutated: 0,
                operations: 0,
            };
        }
        let source = &seeds[mutate::below(&mut rng, seeds.len())];
        let mut files = source.files.clone();
        let operations = 1 + [0, 0, 0, 1, 1, 2, 3][mutate::below(&mut rng, 7)];
        let data = &mut files[source.mutated].1;
        for _ in 0..operations {
            match self.format {
                Format::Json => mutate::json(&mut rng, data),
                Format::Glb => mutate::glb(&mut rng, data),
                Format::Buffer => {
                    if rng.next_f32() < 0.8 {
                        mutate::words(&mut rng, data)
                    } else {
                        mutate::bytes(&mut rng, data)
                    }
                }
                Format::Png => mutate::png(&mut rng, data),
                Format::Toml => mutate::toml(&mut rng, data),
                Format::Csv => mutate::csv(&mut rng, data),
                Format::Header(n) => mutate::header_biased(&mut rng, data, n),
                Format::Checksummed(n) => mutate::checksummed(&mut rng, data, n),
                Format::Rcache => mutate::rcache(&mut rng, data),
            }
        }
        Mutant {
            seed_label: source.label.clone(),
            files,
            mutated: source.mutated,
            operations,
        }
    }

    /// The regression inputs of this target, `tests/data/fuzz/<name>/`.
    pub fn regressions(&self) -> Vec<PathBuf> {
        let dir = repo().join("tests/data/fuzz").join(self.name);
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|d| d.filter_map(Result::ok).map(|e| e.path()).collect())
            .unwrap_or_default();
        files.sort();
        // Without the data folder, inputs of its seeds cannot be staged.
        let seeds = self.seeds();
        files.retain(|f| {
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let label = name.split('.').next().unwrap_or("");
            seeds.iter().any(|s| s.label == label) || data_dir().is_some()
        });
        files
    }

    /// A regression input `<seed>.<n>-<what>.<ext>` in place of its seed's
    /// mutated file; a `.patch` changes the seed's file instead (inputs
    /// derived from the data folder's files, which are not committed).
    pub fn regression_mutant(&self, path: &Path) -> Mutant {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let label = name.split('.').next().unwrap_or("");
        let seeds = self.seeds();
        let source = seeds.iter().find(|s| s.label == label).unwrap_or_else(|| {
            panic!(
                "{}: no seed {label:?} of target {}",
                path.display(),
                self.name
            )
        });
        let mut files = source.files.clone();
        let file = &mut files[source.mutated].1;
        if path.extension().is_some_and(|e| e == "patch") {
            let text = String::from_utf8(read(path)).expect("UTF-8 patch");
            *file = apply_patch(file, &text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        } else {
            *file = read(path);
        }
        Mutant {
            seed_label: source.label.clone(),
            files,
            mutated: source.mutated,
            operations: 0,
        }
    }

    /// Runs the entry point on the staged files in `work` (staged from a
    /// seed of this target: a render reads its first file).
    pub fn run(&self, work: &Path, mutant: &Mutant) -> Result<Outcome, String> {
        let data = data_dir_or_empty();
        match self.entry {
            Entry::Render { env } => {
                let out = work.join("out.exr");
                let mut args = vec![
                    "render".to_string(),
                    path_string(&work.join(&mutant.files[0].0)),
                ];
                args.extend(["--width", "4", "--spp", "1", "--threads", "1"].map(String::from));
                args.extend([
                    "-o".into(),
                    path_string(&out),
                    "--data".into(),
                    path_string(&data),
                    "--brdfs".into(),
                    path_string(&repo().join("brdfs")),
                ]);
                if env {
                    args.extend(["--env".into(), path_string(&work.join("env.exr"))]);
                }
                cli(&args, work, &out, || {
                    let image = radcache::image_io::read_exr(&out)
                        .map_err(|e| format!("reading the output: {e}"))?;
                    if image.pixels.iter().any(|p| !p.is_finite()) {
                        return Err("a non-finite pixel in the output".into());
                    }
                    Ok(())
                })
            }
            Entry::Compare => {
                let heat = work.join("heat.png");
                let args = vec![
                    "compare".to_string(),
                    path_string(&work.join("test.exr")),
                    path_string(&work.join("ref.exr")),
                    "--json".into(),
                    "--heatmap".into(),
                    path_string(&heat),
                ];
                cli(&args, work, &heat, || Ok(()))
            }
            Entry::Rgl => match clean(work, RglBrdf::load(work.join("brdf.bsdf")))? {
                Some(b) => check_model(|o, i| b.eval(o, i), |o, l, u| b.sample(o, l, u)),
                None => Ok(Outcome::Refused),
            },
            Entry::Merl => match clean(work, MerlBrdf::load(work.join("brdf.binary")))? {
                Some(b) => check_model(|o, i| b.eval(o, i), |o, l, u| b.sample(o, l, u)),
                None => Ok(Outcome::Refused),
            },
            Entry::SgdCsv => check_fits(
                work,
                fits::load_sgd_table(work.join("fit.csv")),
                AnyBrdf::Sgd,
            ),
            Entry::AbcCsv => check_fits(
                work,
                fits::load_abc_table(work.join("fit.csv")),
                AnyBrdf::Abc,
            ),
            Entry::Descriptor => {
                let Some(library) = clean(work, Library::open(&work.join("brdfs"), &data))? else {
                    return Ok(Outcome::Refused);
                };
                for entry in library.entries() {
                    match clean(work, entry.brdf())? {
                        Some(brdf) => {
                            check_brdf(&brdf)?;
                        }
                        None => return Ok(Outcome::Refused),
                    }
                }
                Ok(Outcome::Loaded)
            }
            Entry::CacheIn => {
                let out = work.join("out.exr");
                let integrator = mutant
                    .files
                    .get(3)
                    .map(|(_, b)| String::from_utf8_lossy(b).into_owned())
                    .unwrap_or_default();
                let cache = path_string(&work.join("cache.rcache"));
                let mut args = vec![
                    "render".to_string(),
                    path_string(&work.join("cbox.gltf")),
                    "--integrator".into(),
                    integrator,
                    "--cache-in".into(),
                    cache.clone(),
                    "-o".into(),
                    path_string(&out),
                ];
                args.extend(CACHE_ARGS.map(String::from));
                let outcome = cli(&args, work, &out, || {
                    let image = radcache::image_io::read_exr(&out)
                        .map_err(|e| format!("reading the output: {e}"))?;
                    if image.pixels.iter().any(|p| !p.is_finite()) {
                        return Err("a non-finite pixel in the output".into());
                    }
                    Ok(())
                })?;
                // `cache info`'s reader: the same checks without the scene's.
                clean(work, radcache::cache::file::read(Path::new(&cache)))?;
                Ok(outcome)
            }
            Entry::Table => {
                let Some(library) = clean(work, Library::open(&work.join("brdfs"), &data))? else {
                    return Ok(Outcome::Refused);
                };
                for entry in library.entries() {
                    if clean(work, library.read_table(entry))?.is_none() {
                        return Ok(Outcome::Refused);
                    }
                }
                Ok(Outcome::Loaded)
            }
        }
    }
}

/// A regression patch: `prefix N`, `suffix M` and `bytes HEX` lines (`#`
/// comments): the seed's first N and last M bytes around HEX.
fn apply_patch(seed: &[u8], text: &str) -> Result<Vec<u8>, String> {
    let (mut prefix, mut suffix, mut middle) = (None, None, None);
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        match line.split_once(' ') {
            Some(("prefix", n)) => prefix = n.trim().parse::<usize>().ok(),
            Some(("suffix", n)) => suffix = n.trim().parse::<usize>().ok(),
            Some(("bytes", hex)) => {
                let hex = hex.trim();
                middle = (0..hex.len() / 2)
                    .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).ok())
                    .collect::<Option<Vec<u8>>>();
            }
            _ => {}
        }
    }
    let (Some(prefix), Some(suffix)) = (prefix, suffix) else {
        return Err("needs `prefix N` and `suffix M` lines".into());
    };
    if prefix + suffix > seed.len() {
        return Err(format!(
            "prefix + suffix exceed the seed's {} bytes",
            seed.len()
        ));
    }
    let mut out = seed[..prefix].to_vec();
    out.extend(middle.unwrap_or_default());
    out.extend_from_slice(&seed[seed.len() - suffix..]);
    Ok(out)
}

fn path_string(path: &Path) -> String {
    path.to_str().expect("UTF-8 work path").to_string()
}

/// The one-line message `radcache` prints for `error` (main.rs: the error
/// and its sources, each once).
fn message(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !message.contains(&text) {
            message.push_str(&format!(": {text}"));
        }
        source = s.source();
    }
    message
}

/// A reader's result: its value, `None` for a clean refusal (one line that
/// names a file of the work or data folder), or the failure.
fn clean<T, E: std::error::Error>(work: &Path, result: Result<T, E>) -> Result<Option<T>, String> {
    match result {
        Ok(value) => Ok(Some(value)),
        Err(error) => {
            let text = message(&error);
            if text.contains('\n') {
                return Err(format!("a multi-line error: {text:?}"));
            }
            let work = path_string(work);
            let data = path_string(&data_dir_or_empty());
            if !text.contains(&work) && !text.contains(&data) {
                return Err(format!("an error naming no input file: {text:?}"));
            }
            if std::env::var_os("RADCACHE_FUZZ_VERBOSE").is_some() {
                println!("refused: {text}");
            }
            Ok(None)
        }
    }
}

/// Runs `radcache ARGS` in this process; on success `check` the output, on
/// error require that `output` does not exist and no temporary file is left.
fn cli(
    args: &[String],
    work: &Path,
    output: &Path,
    check: impl FnOnce() -> Result<(), String>,
) -> Result<Outcome, String> {
    use clap::Parser;
    let parsed = radcache::cli::Cli::try_parse_from(
        std::iter::once("radcache".to_string()).chain(args.iter().cloned()),
    )
    .map_err(|e| format!("the harness's command line does not parse: {e}"))?;
    let result = radcache::commands::run(parsed);
    let ok = result.is_ok();
    let outcome = clean(work, result)?;
    if ok {
        check()?;
        return Ok(Outcome::Loaded);
    }
    if output.exists() {
        return Err(format!("{} exists after an error", output.display()));
    }
    let leftovers: Vec<String> = std::fs::read_dir(work)
        .map(|d| {
            d.filter_map(Result::ok)
                .filter_map(|e| e.file_name().into_string().ok())
                .filter(|n| n.contains(".tmp") || n.starts_with(".out") || n.starts_with(".heat"))
                .collect()
        })
        .unwrap_or_default();
    if !leftovers.is_empty() {
        return Err(format!(
            "temporary files left after an error: {leftovers:?}"
        ));
    }
    debug_assert!(outcome.is_none());
    Ok(Outcome::Refused)
}

/// A fit table's first materials, each built and checked.
fn check_fits<T: Copy>(
    work: &Path,
    table: Result<fits::FitTable<T>, radcache::brdf::measured::MeasuredError>,
    brdf: impl Fn(T) -> AnyBrdf,
) -> Result<Outcome, String> {
    let Some(table) = clean(work, table)? else {
        return Ok(Outcome::Refused);
    };
    for name in table.names().take(8) {
        let fit = table
            .get(name)
            .map_err(|e| format!("a listed name is missing: {e}"))?;
        check_brdf(&brdf(fit))?;
    }
    Ok(Outcome::Loaded)
}

fn check_brdf(brdf: &AnyBrdf) -> Result<Outcome, String> {
    check_model(|o, i| brdf.eval(o, i), |o, l, u| brdf.sample(o, l, u))
}

/// A BRDF's values and samples at a few direction pairs (local frame,
/// z = normal) must be finite and non-negative.
fn check_model(
    eval: impl Fn(Vec3, Vec3) -> radcache::color::Rgb,
    sample: impl Fn(Vec3, f32, Vec2) -> Option<radcache::brdf::BrdfSample>,
) -> Result<Outcome, String> {
    let dirs = [
        Vec3::Z,
        Vec3::new(0.6, 0.0, 0.8),
        Vec3::new(-0.3, 0.5, 0.81).normalize(),
        Vec3::new(0.99, 0.1, 0.02).normalize(),
    ];
    let finite = |c: radcache::color::Rgb| c.is_finite() && c.min_element() >= 0.0;
    for wo in dirs {
        for wi in dirs {
            let f = eval(wo, wi);
            if !finite(f) {
                return Err(format!("eval({wo}, {wi}) = {f:?}"));
            }
        }
        for u in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.7, 0.9),
            Vec2::new(0.999, 0.001),
        ] {
            if let Some(s) = sample(wo, 0.5, u) {
                if !(finite(s.f) && s.pdf.is_finite() && s.pdf > 0.0 && s.wi.is_finite()) {
                    return Err(format!(
                        "sample(wo {wo}, u {u}) = {:?} {:?} {}",
                        s.wi, s.f, s.pdf
                    ));
                }
            }
        }
    }
    Ok(Outcome::Loaded)
}
