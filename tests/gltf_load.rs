//! Integration tests of the glTF 2.0 loader (`radcache::scene::gltf`).
//!
//! 1. Real sample files from the third-party data folder
//!    (`tests/support/data.rs`; without it these tests skip, loudly). Expected
//!    values are read independently from each file's JSON with serde_json (and
//!    PNG texels with the `png` crate), not from the loader.
//! 2. The repository's default scene `scenes/cbox_glossy/cbox.gltf` against the
//!    numbers of `../shared/reference/README.md`.
//! 3. Small files written here into a unique temp folder: every kind of bad
//!    input must give an `Err` whose message names the file and the cause,
//!    never a panic; degenerate triangles are dropped and counted; negative
//!    scale keeps the outside the front face.

mod support;

use std::path::{Path, PathBuf};

use glam::{Quat, Vec2, Vec3, Vec4};
use radcache::scene::description::{PunctualLight, SceneDescription};
use radcache::scene::gltf::{load_gltf, LoadOptions};
use radcache::scene::texture::{TextureRef, Wrap};
use serde_json::{json, Value};

// ------------------------------------------------------------------ helpers

/// The sample file `gltf/<relative>` of the data folder for the test `test`,
/// or `None` (the test skips) when the folder is absent.
fn sample(test: &str, relative: &str) -> Option<PathBuf> {
    support::data::data_dir(&format!("gltf_load::{test}"))
        .map(|dir| dir.join("gltf").join(relative))
}

fn load(path: &Path) -> SceneDescription {
    match load_gltf(path, &LoadOptions::default()) {
        Ok(scene) => scene,
        Err(error) => panic!("{} should load: {error}", path.display()),
    }
}

/// The error message of a load that must fail; checks that it names the file.
fn load_error(path: &Path, options: &LoadOptions) -> String {
    match load_gltf(path, options) {
        Ok(_) => panic!("{} should not load", path.display()),
        Err(error) => {
            let message = error.to_string();
            assert!(
                message.contains(&path.display().to_string()),
                "message does not name the file: {message}"
            );
            assert!(
                !message.contains('\n'),
                "message is not one line: {message}"
            );
            message
        }
    }
}

fn assert_contains(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "expected {part:?} in: {message}");
    }
}

/// The JSON of a `.gltf` or `.glb` file, parsed here independently of the loader.
fn read_json(path: &Path) -> Value {
    let bytes = std::fs::read(path).unwrap();
    let text = if bytes.starts_with(b"glTF") {
        let length = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        assert_eq!(&bytes[16..20], b"JSON");
        &bytes[20..20 + length]
    } else {
        &bytes[..]
    };
    serde_json::from_slice(text).unwrap()
}

/// (primitive instances, triangles) of the default scene, counted from the JSON
/// (TRIANGLES mode only, which is all the samples use).
fn json_triangle_count(json: &Value) -> (usize, usize) {
    let scene = json["scene"].as_u64().unwrap_or(0) as usize;
    let mut stack: Vec<u64> = json["scenes"][scene]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap())
        .collect();
    let (mut primitives, mut triangles) = (0, 0);
    while let Some(node) = stack.pop() {
        let node = &json["nodes"][node as usize];
        if let Some(mesh) = node["mesh"].as_u64() {
            for primitive in json["meshes"][mesh as usize]["primitives"]
                .as_array()
                .unwrap()
            {
                assert_eq!(primitive["mode"].as_u64().unwrap_or(4), 4);
                let count = match primitive["indices"].as_u64() {
                    Some(accessor) => json["accessors"][accessor as usize]["count"]
                        .as_u64()
                        .unwrap(),
                    None => json["accessors"]
                        [primitive["attributes"]["POSITION"].as_u64().unwrap() as usize]["count"]
                        .as_u64()
                        .unwrap(),
                };
                primitives += 1;
                triangles += count as usize / 3;
            }
        }
        if let Some(children) = node["children"].as_array() {
            stack.extend(children.iter().map(|c| c.as_u64().unwrap()));
        }
    }
    (primitives, triangles)
}

fn vec(value: &Value) -> Vec<f32> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect()
}

fn close(a: f32, b: f32, tolerance: f32) -> bool {
    (a - b).abs() <= tolerance
}

fn face_normal(scene: &SceneDescription, triangle: usize) -> Vec3 {
    let [a, b, c] = scene.mesh.indices[triangle].map(|i| scene.mesh.positions[i as usize]);
    (b - a).cross(c - a).normalize()
}

/// Every stored triangle of a convex closed mesh faces away from `centre`, and
/// its vertex normals agree with its winding.
fn assert_outward(scene: &SceneDescription, centre: Vec3) {
    for (t, triangle) in scene.mesh.indices.iter().enumerate() {
        let n = face_normal(scene, t);
        let centroid = triangle
            .iter()
            .map(|&i| scene.mesh.positions[i as usize])
            .sum::<Vec3>()
            / 3.0;
        assert!(n.dot(centroid - centre) > 0.0, "triangle {t} faces inward");
        for &i in triangle {
            assert!(
                scene.mesh.normals[i as usize].dot(n) > 0.99,
                "triangle {t}: vertex normal disagrees with winding"
            );
        }
    }
}

/// Basic consistency of any loaded scene: the world mesh, each shared mesh,
/// and the triangle count with every placement counted.
fn assert_consistent(scene: &SceneDescription) {
    let placed: usize = scene
        .instances
        .iter()
        .map(|i| scene.meshes[i.mesh as usize].indices.len())
        .sum();
    assert_eq!(scene.stats.triangles, scene.mesh.indices.len() + placed);
    assert_eq!(scene.stats.instances, scene.instances.len());
    for mesh in std::iter::once(&scene.mesh).chain(&scene.meshes) {
        assert_mesh_consistent(scene, mesh);
    }
}

fn assert_mesh_consistent(
    scene: &SceneDescription,
    mesh: &radcache::scene::description::TriangleMesh,
) {
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    assert_eq!(mesh.uvs.len(), mesh.positions.len());
    assert_eq!(mesh.material.len(), mesh.indices.len());
    assert!(mesh
        .indices
        .iter()
        .flatten()
        .all(|&i| (i as usize) < mesh.positions.len()));
    assert!(mesh
        .material
        .iter()
        .all(|&m| (m as usize) < scene.materials.len()));
    assert!(
        mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4),
        "normals are not unit"
    );
}

/// A unique scratch folder under the system temp dir, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir =
            std::env::temp_dir().join(format!("radcache-gltf-load-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn write(&self, relative: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join(relative);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    }

    fn write_json(&self, relative: &str, json: &Value) -> PathBuf {
        self.write(
            relative,
            serde_json::to_string_pretty(json).unwrap().as_bytes(),
        )
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A one-mesh glTF: buffer 0 = positions (f32 VEC3), then u32 indices if any.
/// Accessor 0 = POSITION, accessor 1 = indices; the buffer URI is `mesh.bin`.
fn mesh_gltf(positions: &[[f32; 3]], indices: Option<&[u32]>, mode: u32) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let positions_len = bin.len();
    let finite = positions.iter().filter(|p| p.iter().all(|v| v.is_finite()));
    let min: Vec<f32> = (0..3)
        .map(|k| finite.clone().map(|p| p[k]).fold(f32::INFINITY, f32::min))
        .collect();
    let max: Vec<f32> = (0..3)
        .map(|k| {
            finite
                .clone()
                .map(|p| p[k])
                .fold(f32::NEG_INFINITY, f32::max)
        })
        .collect();
    let mut accessors = vec![json!({
        "bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3", "min": min, "max": max
    })];
    let mut views = vec![json!({"buffer": 0, "byteOffset": 0, "byteLength": positions_len})];
    let mut primitive = json!({"attributes": {"POSITION": 0}, "mode": mode});
    if let Some(indices) = indices {
        bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
        views.push(
            json!({"buffer": 0, "byteOffset": positions_len, "byteLength": 4 * indices.len()}),
        );
        accessors.push(json!({"bufferView": 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}));
        primitive["indices"] = json!(1);
    }
    let json = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "probe", "primitives": [primitive]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": "mesh.bin", "byteLength": bin.len()}],
    });
    (json, bin)
}

/// A counter-clockwise (seen from +z) triangle in the z = 0 plane.
const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// A GLB container (glTF 2.0 §4.4) with the JSON padded by spaces and the BIN chunk by zeros.
fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = serde_json::to_vec(json).unwrap();
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// Standard base64 (RFC 4648 §4, with padding), for data: URIs.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

// ------------------------------------------------------------------ real samples

/// Box.glb: 12 triangles under a −90° X rotation (Z-up to Y-up matrix), material "Red".
#[test]
fn sample_box_glb() {
    let Some(path) = sample("sample_box_glb", "Box/glTF-Binary/Box.glb") else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(
        (scene.stats.primitives, scene.stats.triangles),
        json_triangle_count(&json)
    );
    assert_eq!(scene.stats.triangles, 12);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 0);
    assert_eq!(scene.materials.len(), 1);
    let red = &scene.materials[0];
    assert_eq!(red.name, json["materials"][0]["name"].as_str().unwrap());
    assert_eq!(
        red.base_color,
        Vec4::from_slice(&vec(
            &json["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"]
        ))
    );
    assert_eq!((red.metallic, red.roughness), (0.0, 1.0)); // metallicFactor 0, roughnessFactor default 1
                                                           // The unit cube stays a unit cube about the origin, and faces outward.
    let (lo, hi) = scene
        .mesh
        .positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    assert!(
        lo.abs_diff_eq(Vec3::splat(-0.5), 1e-6) && hi.abs_diff_eq(Vec3::splat(0.5), 1e-6),
        "{lo} {hi}"
    );
    assert_outward(&scene, Vec3::ZERO);
    assert!(scene.cameras.is_empty() && scene.lights.is_empty());
}

/// Cameras.gltf: one perspective camera (yfov 0.7, aspect 1) at (0.5, 0.5, 3), one
/// orthographic camera skipped; the square has no NORMAL, so flat normals = the
/// node rotation applied to +z (the square is CCW seen from +z).
#[test]
fn sample_cameras_gltf() {
    let Some(path) = sample("sample_cameras_gltf", "Cameras/glTF/Cameras.gltf") else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(
        (scene.stats.primitives, scene.stats.triangles),
        json_triangle_count(&json)
    );
    assert_eq!(scene.stats.triangles, 2);
    assert_eq!(scene.cameras.len(), 1);
    assert_eq!(scene.stats.orthographic_cameras_skipped, 1);
    let camera = &scene.cameras[0];
    let perspective = &json["cameras"][0]["perspective"];
    assert_eq!(camera.yfov, perspective["yfov"].as_f64().unwrap() as f32);
    assert_eq!(
        camera.aspect_ratio,
        Some(perspective["aspectRatio"].as_f64().unwrap() as f32)
    );
    let translation = Vec3::from_slice(&vec(&json["nodes"][1]["translation"]));
    assert_eq!(
        Vec3::from(camera.world_from_camera.translation),
        translation
    );
    assert!(Vec3::from(camera.world_from_camera.matrix3.z_axis).abs_diff_eq(Vec3::Z, 1e-6));
    // Flat normals: 3 vertices of their own per triangle, normal = q · +z (q normalised).
    assert_eq!(scene.mesh.positions.len(), 6);
    let q = Quat::from_slice(&vec(&json["nodes"][0]["rotation"])).normalize();
    let expected = q * Vec3::Z;
    for n in &scene.mesh.normals {
        assert!(n.abs_diff_eq(expected, 1e-5), "{n} vs {expected}");
    }
    // The default material is appended once for the material-less primitive.
    assert_eq!(scene.materials.len(), 1);
    assert_eq!(scene.materials[0].name, "default");
}

/// CornellBox.glb (bevy): 6 primitives, 36 triangles, the light's material has
/// emissive (1, 1, 1) × KHR_materials_emissive_strength 100.
#[test]
fn sample_cornell_box_glb() {
    let Some(path) = sample("sample_cornell_box_glb", "CornellBox/CornellBox.glb") else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(
        (scene.stats.primitives, scene.stats.triangles),
        json_triangle_count(&json)
    );
    assert_eq!(scene.stats.triangles, 36);
    assert_eq!(
        scene.materials.len(),
        json["materials"].as_array().unwrap().len()
    );
    let light = &scene.materials[0];
    assert_eq!(light.name, "Emitter_Light_temp");
    assert_eq!(light.emissive, Vec3::splat(100.0));
    assert!(light.double_sided);
    for (material, expected) in scene
        .materials
        .iter()
        .zip(json["materials"].as_array().unwrap())
    {
        let pbr = &expected["pbrMetallicRoughness"];
        assert_eq!(
            material.base_color,
            Vec4::from_slice(&vec(&pbr["baseColorFactor"]))
        );
        assert_eq!(
            material.roughness,
            pbr["roughnessFactor"].as_f64().unwrap() as f32
        );
        assert_eq!(
            material.metallic,
            pbr["metallicFactor"].as_f64().unwrap() as f32
        );
    }
    // The light quad (node "Light", 2 triangles) sits at the node's height.
    let light_triangles: Vec<usize> = (0..scene.mesh.indices.len())
        .filter(|&t| scene.mesh.material[t] == 0)
        .collect();
    assert_eq!(light_triangles.len(), 2);
    let light_y = json["nodes"][0]["translation"][1].as_f64().unwrap() as f32;
    for t in light_triangles {
        for i in scene.mesh.indices[t] {
            assert!(
                close(scene.mesh.positions[i as usize].y, light_y, 1.0),
                "light vertex off its node height"
            );
        }
    }
}

/// EmissiveStrengthTest.glb: emissive = emissiveFactor × emissiveStrength (1 when
/// absent) for every material, read from the JSON; one baseColor texture.
#[test]
fn sample_emissive_strength_glb() {
    let Some(path) = sample(
        "sample_emissive_strength_glb",
        "EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb",
    ) else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(
        (scene.stats.primitives, scene.stats.triangles),
        json_triangle_count(&json)
    );
    let materials = json["materials"].as_array().unwrap();
    assert_eq!(scene.materials.len(), materials.len());
    let mut strengths = Vec::new();
    for (material, expected) in scene.materials.iter().zip(materials) {
        assert_eq!(material.name, expected["name"].as_str().unwrap());
        let factor = expected
            .get("emissiveFactor")
            .map_or(Vec3::ZERO, |f| Vec3::from_slice(&vec(f)));
        let strength = expected["extensions"]["KHR_materials_emissive_strength"]
            ["emissiveStrength"]
            .as_f64()
            .unwrap_or(1.0);
        strengths.push(strength);
        assert!(
            material
                .emissive
                .abs_diff_eq(factor * strength as f32, 1e-6),
            "{}: {}",
            material.name,
            material.emissive
        );
    }
    assert_eq!(strengths, [4.0, 1.0, 2.0, 1.0, 8.0, 16.0]);
    // "FlatBackdrop" samples texture 0 in sRGB; nothing else has a texture.
    assert_eq!(scene.textures.len(), 1);
    assert_eq!(
        scene.materials[1].base_color_texture.map(|t| t.texture),
        Some(0)
    );
}

/// MetalRoughSpheresNoTextures.glb: every material's factors match the JSON, and
/// every JSON triangle is either loaded or counted as degenerate. The 196
/// degenerate ones are the spheres' pole triangles (two vertices at the same
/// position); counted independently with a Python script over the same
/// world-space float32 positions and the same test (repeated index, or
/// ‖e₁×e₂‖² ≤ 10⁻¹⁴‖e₁‖²‖e₂‖²).
#[test]
fn sample_metal_rough_spheres_glb() {
    let Some(path) = sample(
        "sample_metal_rough_spheres_glb",
        "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
    ) else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    let (primitives, triangles) = json_triangle_count(&json);
    assert_eq!(scene.stats.primitives, primitives);
    assert_eq!(
        scene.stats.triangles + scene.stats.degenerate_triangles_skipped,
        triangles
    );
    assert_eq!(triangles, 1_040_409);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 196);
    // The four label meshes ("Metal", "Non-metal", "Smooth", "Rough") have no
    // material: one default material is appended, once.
    let materials = json["materials"].as_array().unwrap();
    let any_without_material = json["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|mesh| mesh["primitives"].as_array().unwrap())
        .any(|primitive| primitive.get("material").is_none());
    assert!(any_without_material);
    assert_eq!(scene.materials.len(), materials.len() + 1);
    assert_eq!(scene.materials[materials.len()].name, "default");
    for (material, expected) in scene.materials.iter().zip(materials) {
        let pbr = &expected["pbrMetallicRoughness"];
        assert_eq!(material.name, expected["name"].as_str().unwrap());
        assert_eq!(
            material.base_color,
            Vec4::from_slice(&vec(&pbr["baseColorFactor"]))
        );
        assert_eq!(
            material.metallic,
            pbr["metallicFactor"].as_f64().unwrap_or(1.0) as f32
        );
        assert_eq!(
            material.roughness,
            pbr["roughnessFactor"].as_f64().unwrap_or(1.0) as f32
        );
        assert_eq!(
            material.double_sided,
            expected["doubleSided"].as_bool().unwrap_or(false)
        );
    }
}

/// TextureTransformTest.gltf: every material's KHR_texture_transform (from the
/// JSON) reaches its TextureRef; clamp samplers; texels are the PNG's sRGB
/// values decoded to linear (alpha linear), checked against the `png` crate.
#[test]
fn sample_texture_transform_gltf() {
    let Some(path) = sample(
        "sample_texture_transform_gltf",
        "TextureTransformTest/glTF/TextureTransformTest.gltf",
    ) else {
        return;
    };
    let json = read_json(&path);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(
        (scene.stats.primitives, scene.stats.triangles),
        json_triangle_count(&json)
    );
    let materials = json["materials"].as_array().unwrap();
    assert_eq!(scene.materials.len(), materials.len());
    let mut transformed = 0;
    for (material, expected) in scene.materials.iter().zip(materials) {
        let info = &expected["pbrMetallicRoughness"]["baseColorTexture"];
        let reference = material
            .base_color_texture
            .expect("every material has a baseColor texture");
        let texture = info["index"].as_u64().unwrap() as u32;
        let transform = &info["extensions"]["KHR_texture_transform"];
        let offset = transform
            .get("offset")
            .map_or(Vec2::ZERO, |v| Vec2::from_slice(&vec(v)));
        let rotation = transform["rotation"].as_f64().unwrap_or(0.0) as f32;
        let scale = transform
            .get("scale")
            .map_or(Vec2::ONE, |v| Vec2::from_slice(&vec(v)));
        transformed += usize::from(transform.is_object());
        // Each glTF texture is used once, in sRGB, in material order: the ids follow.
        assert_eq!(reference.texture, texture);
        assert_eq!(
            reference,
            TextureRef::with_transform(texture, 0, offset, rotation, scale),
            "{}",
            material.name
        );
    }
    assert_eq!(transformed, 6);
    let all = scene
        .materials
        .iter()
        .find(|m| m.name == "All")
        .unwrap()
        .base_color_texture
        .unwrap();
    let expected_all =
        TextureRef::with_transform(1, 0, Vec2::new(-0.2, -0.1), 0.3, Vec2::splat(1.5));
    assert_eq!(all, expected_all);

    assert_eq!(scene.textures.len(), 5);
    for (i, texture) in scene.textures.iter().enumerate() {
        let has_clamp_sampler = json["textures"][i].get("sampler").is_some();
        let wrap = if has_clamp_sampler {
            Wrap::ClampToEdge
        } else {
            Wrap::Repeat
        };
        assert_eq!(
            (texture.wrap_s, texture.wrap_t, texture.nearest),
            (wrap, wrap, false),
            "texture {i}"
        );
    }
    // Arrow.png (texture 1): 8-bit RGBA, decoded independently.
    let png_bytes = std::fs::read(path.with_file_name("Arrow.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
        .read_info()
        .unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Rgba, png::BitDepth::Eight)
    );
    let arrow = &scene.textures[1];
    assert_eq!(
        (arrow.width, arrow.height),
        (info.width as usize, info.height as usize)
    );
    let srgb = |v: u8| radcache::color::srgb_to_linear(v as f32 / 255.0);
    for (texel, rgba) in arrow.texels.iter().zip(pixels.chunks_exact(4)) {
        let expected = Vec4::new(
            srgb(rgba[0]),
            srgb(rgba[1]),
            srgb(rgba[2]),
            rgba[3] as f32 / 255.0,
        );
        assert!(texel.abs_diff_eq(expected, 1e-6), "{texel} vs {expected}");
    }
}

// ------------------------------------------------------------------ default scene

/// scenes/cbox_glossy/cbox.gltf against ../shared/reference/README.md.
#[test]
fn default_scene_cbox_glossy() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cbox_glossy/cbox.gltf");
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(scene.stats.triangles, 20_504);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 0);
    assert_eq!(scene.cameras.len(), 1);
    let camera = &scene.cameras[0];
    assert_eq!(
        Vec3::from(camera.world_from_camera.translation),
        Vec3::new(0.0, 0.0, 3.9)
    );
    assert!(close(camera.yfov, 0.68605, 1e-5), "yfov {}", camera.yfov);
    assert!(close(camera.yfov.to_degrees(), 39.3077, 1e-3));
    assert!(
        glam::Mat3::from(camera.world_from_camera.matrix3).abs_diff_eq(glam::Mat3::IDENTITY, 1e-6)
    );

    let material = |name: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    let light = material("light");
    let expected = Vec3::new(18.387, 13.9873, 6.75357);
    for k in 0..3 {
        assert!(
            close(light.emissive[k] / expected[k], 1.0, 1e-3),
            "light emissive {}",
            light.emissive
        );
    }
    for (name, base) in [
        ("white", Vec3::new(0.885809, 0.698859, 0.666422)),
        ("red", Vec3::new(0.570068, 0.0430135, 0.0443706)),
        ("green", Vec3::new(0.105421, 0.37798, 0.076425)),
    ] {
        let wall = material(name);
        assert_eq!(wall.specular_factor, 0.0, "{name}");
        assert_eq!((wall.metallic, wall.roughness), (0.0, 1.0), "{name}");
        assert!(wall.base_color.truncate().abs_diff_eq(base, 1e-6), "{name}");
    }
    let gold = material("gold");
    assert_eq!(gold.metallic, 1.0);
    assert!(close(gold.roughness, 0.316228, 1e-6));
    assert!(gold
        .base_color
        .truncate()
        .abs_diff_eq(Vec3::new(0.966679, 0.802011, 0.324121), 1e-6));
    assert_eq!(gold.specular_factor, 1.0); // no KHR_materials_specular: the default
    let plastic = material("plastic");
    assert_eq!((plastic.metallic, plastic.ior), (0.0, 1.5));
    assert!(close(plastic.roughness, 0.447214, 1e-6));

    // The light quad: y = 0.99, x ∈ [−0.23, 0.23], z ∈ [−0.18, 0.20], facing down (CCW front).
    let light_index = scene
        .materials
        .iter()
        .position(|m| m.name == "light")
        .unwrap() as u32;
    let quad: Vec<usize> = (0..scene.mesh.indices.len())
        .filter(|&t| scene.mesh.material[t] == light_index)
        .collect();
    assert_eq!(quad.len(), 2);
    for t in quad {
        assert!(face_normal(&scene, t).abs_diff_eq(Vec3::NEG_Y, 1e-6));
        for i in scene.mesh.indices[t] {
            let p = scene.mesh.positions[i as usize];
            assert!(
                close(p.y, 0.99, 1e-6) && close(p.x.abs(), 0.23, 1e-6),
                "{p}"
            );
            assert!(close(p.z, -0.18, 1e-6) || close(p.z, 0.20, 1e-6), "{p}");
        }
    }
    // The gold sphere: 20,480 triangles of the gold material around its centre, facing out.
    let gold_index = scene
        .materials
        .iter()
        .position(|m| m.name == "gold")
        .unwrap() as u32;
    let sphere: Vec<usize> = (0..scene.mesh.indices.len())
        .filter(|&t| scene.mesh.material[t] == gold_index)
        .collect();
    assert_eq!(sphere.len(), 20_480);
    let centre = Vec3::new(0.335, -0.7, 0.38);
    for t in sphere {
        let p = scene.mesh.positions[scene.mesh.indices[t][0] as usize];
        assert!(close((p - centre).length(), 0.3, 1e-4));
        assert!(
            face_normal(&scene, t).dot(p - centre) > 0.0,
            "sphere triangle {t} faces inward"
        );
    }
}

// ------------------------------------------------------------------ bad input

#[test]
fn truncated_glb_is_an_error() {
    let scratch = Scratch::new("truncated");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    json["buffers"][0].as_object_mut().unwrap().remove("uri");
    let bytes = glb(&json, &bin);
    let whole = scratch.write("whole.glb", &bytes);
    assert_eq!(load(&whole).stats.triangles, 1);
    for (name, length) in [("short.glb", bytes.len() - 10), ("header.glb", 8)] {
        let path = scratch.write(name, &bytes[..length]);
        let message = load_error(&path, &LoadOptions::default());
        assert_contains(&message, &["truncated GLB"]);
    }
}

#[test]
fn malformed_json_is_an_error() {
    let scratch = Scratch::new("malformed");
    let path = scratch.write(
        "bad.gltf",
        br#"{ "asset": { "version": "2.0" }, "nodes": [ "#,
    );
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["malformed JSON", "line"]);
}

#[test]
fn missing_bin_is_an_error() {
    let scratch = Scratch::new("missing");
    let (json, _) = mesh_gltf(&TRIANGLE, None, 4);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["buffer 0", "mesh.bin", "cannot be read"]);
}

/// An attribute naming an accessor that does not exist is an error naming
/// the field; the gltf crate's own validation panicked on it (issue 22).
#[test]
fn out_of_range_attribute_accessor_is_an_error() {
    let scratch = Scratch::new("bad-accessor");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    scratch.write("mesh.bin", &bin);
    json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 999.into();
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "meshes[0].primitives[0].attributes.POSITION",
            "accessor 999",
        ],
    );
    json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 0.into();
    json["meshes"][0]["primitives"][0]["indices"] = 7.into();
    let path = scratch.write_json("indices.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["meshes[0].primitives[0].indices", "accessor 7"]);
}

/// A buffer whose declared byteLength is shorter than its views is an error
/// (the glTF validator's BUFFER_VIEW_TOO_LONG), even when the file behind it
/// holds the bytes (issue 22).
#[test]
fn views_beyond_the_declared_byte_length_are_an_error() {
    let scratch = Scratch::new("short-byte-length");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    scratch.write("mesh.bin", &bin);
    json["buffers"][0]["byteLength"] = 16.into();
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &["buffer view", "lie outside buffer 0", "byteLength 16"],
    );
}

#[test]
fn buffer_shorter_than_byte_length_is_an_error() {
    let scratch = Scratch::new("short-buffer");
    let (json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    scratch.write("mesh.bin", &bin[..bin.len() - 4]);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "buffer 0",
            &format!("has {} bytes", bin.len() - 4),
            &format!("byteLength is {}", bin.len()),
        ],
    );
}

#[test]
fn accessor_out_of_bounds_is_an_error() {
    let scratch = Scratch::new("accessor-bounds");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    // Three VEC3 floats (36 bytes) starting 12 bytes into a 36-byte view.
    json["accessors"][0]["byteOffset"] = json!(12);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "mesh 0 \"probe\" primitive 0",
            "POSITION accessor 0",
            "12..48",
            "out of bounds",
        ],
    );

    // A buffer view beyond its buffer.
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    json["bufferViews"][1]["byteLength"] = json!(400);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("view.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["buffer view 1", "outside buffer 0"]);
}

#[test]
fn uris_outside_the_folder_are_refused_unless_allowed() {
    let scratch = Scratch::new("uris");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, None, 4);
    let outside = scratch.write("outside.bin", &bin);
    let allow = LoadOptions {
        allow_external_uris: true,
        ..LoadOptions::default()
    };
    let absolute = outside.to_str().unwrap().to_string();
    for (name, uri, reason) in [
        ("parent.gltf", "../outside.bin", "escapes the scene folder"),
        (
            "encoded.gltf",
            "%2E%2E/outside.bin",
            "escapes the scene folder",
        ),
        ("absolute.gltf", absolute.as_str(), "absolute path"),
    ] {
        json["buffers"][0]["uri"] = json!(uri);
        let path = scratch.write_json(&format!("scene/{name}"), &json);
        let message = load_error(&path, &LoadOptions::default());
        assert_contains(
            &message,
            &["buffer 0", &format!("{uri:?}"), "refused", reason],
        );
        assert_eq!(
            load_gltf(&path, &allow).unwrap().stats.triangles,
            1,
            "{uri} with allow_external_uris"
        );
    }
    // Image URIs are checked too, before any file is opened.
    json["buffers"][0]["uri"] = json!("inside.bin");
    scratch.write("scene/inside.bin", &bin);
    json["images"] = json!([{"uri": "../../secret.png"}]);
    let path = scratch.write_json("scene/image.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["image 0", "../../secret.png", "refused"]);
    // And other schemes are refused whatever the options.
    json["images"] = json!([{"uri": "https://example.com/a.png"}]);
    let path = scratch.write_json("scene/http.gltf", &json);
    assert_contains(
        &load_error(&path, &allow),
        &["image 0", "unsupported URI scheme"],
    );
}

#[test]
fn data_uri_buffers_load() {
    let scratch = Scratch::new("data-uri");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    json["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64(&bin)
    ));
    let path = scratch.write_json("scene.gltf", &json);
    let scene = load(&path);
    assert_eq!(scene.stats.triangles, 1);
    assert_eq!(scene.mesh.positions, vec![Vec3::ZERO, Vec3::X, Vec3::Y]);
}

#[test]
fn nan_vertex_is_an_error() {
    let scratch = Scratch::new("nan");
    let (json, bin) = mesh_gltf(
        &[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]],
        Some(&[0, 1, 2]),
        4,
    );
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "mesh 0 \"probe\" primitive 0",
            "POSITION of vertex 1",
            "not finite",
        ],
    );
}

#[test]
fn index_out_of_range_is_an_error() {
    let scratch = Scratch::new("index-range");
    let (json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 5]), 4);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "mesh 0 \"probe\" primitive 0",
            "index 5",
            "out of range",
            "3 vertices",
        ],
    );
}

#[test]
fn lines_primitive_is_an_error() {
    let scratch = Scratch::new("lines");
    let (json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 1, 2]), 1);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(
        &message,
        &[
            "mesh 0 \"probe\" primitive 0",
            "unsupported primitive mode LINES",
        ],
    );
}

/// One good triangle, then a repeated index, three collinear points and two
/// coincident positions: three are dropped and counted.
#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let scratch = Scratch::new("degenerate");
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 0.0, 0.0], // collinear with 0 and 1
        [0.0, 1.0, 0.0], // same position as 2
    ];
    let (json, bin) = mesh_gltf(&positions, Some(&[0, 1, 2, 0, 0, 1, 0, 1, 3, 1, 2, 4]), 4);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let scene = load(&path);
    assert_eq!(scene.stats.triangles, 1);
    assert_eq!(scene.stats.degenerate_triangles_skipped, 3);
    assert_eq!(scene.mesh.indices.len(), 1);
}

/// Strips and fans become lists with the spec's winding: a quad in z = 0 that
/// is counter-clockwise from +z gives triangles facing +z either way. Both
/// primitives lack a material: one default material is appended once.
#[test]
fn strips_and_fans_keep_the_winding() {
    let scratch = Scratch::new("strip-fan");
    let strip = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let (mut json, bin) = mesh_gltf(&strip, Some(&[0, 1, 2, 3]), 5);
    // Second primitive: a fan over the same positions, (0, 1, 3, 2) around vertex 0.
    let mut bin = bin;
    let offset = bin.len();
    bin.extend([0u32, 1, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    json["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": 16}));
    json["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 2, "componentType": 5125, "count": 4, "type": "SCALAR"}));
    json["meshes"][0]["primitives"]
        .as_array_mut()
        .unwrap()
        .push(json!({"attributes": {"POSITION": 0}, "indices": 2, "mode": 6}));
    json["buffers"][0]["byteLength"] = json!(bin.len());
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let scene = load(&path);
    assert_consistent(&scene);
    assert_eq!(scene.stats.primitives, 2);
    assert_eq!(scene.stats.triangles, 4);
    for t in 0..4 {
        assert!(
            face_normal(&scene, t).abs_diff_eq(Vec3::Z, 1e-6),
            "triangle {t}"
        );
    }
    assert_eq!(scene.materials.len(), 1);
    assert!(scene.mesh.material.iter().all(|&m| m == 0));
}

/// A tetrahedron wound counter-clockwise from outside, under a node with scale
/// (−1, 1, 1) (determinant −1), with and without NORMAL: every stored triangle
/// still faces away from the centre, and normals agree with the winding.
#[test]
fn negative_scale_flips_the_winding() {
    let scratch = Scratch::new("mirror");
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let faces = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    let centre_local = Vec3::splat(0.25);
    let (mut json, bin) = mesh_gltf(&positions, Some(&faces), 4);
    scratch.write("mesh.bin", &bin);
    // Unmirrored: the file itself is wound outward.
    let path = scratch.write_json("plain.gltf", &json);
    assert_outward(&load(&path), centre_local);
    json["nodes"][0]["scale"] = json!([-1.0, 1.0, 1.0]);
    json["nodes"][0]["translation"] = json!([3.0, 0.0, 0.0]);
    let centre = Vec3::new(3.0 - 0.25, 0.25, 0.25);
    let path = scratch.write_json("mirror.gltf", &json);
    let flat = load(&path);
    assert_consistent(&flat);
    assert_outward(&flat, centre);

    // With smooth NORMALs (pointing away from the centre): transformed by the inverse transpose.
    let mut bin = bin;
    let offset = bin.len();
    let normals: Vec<Vec3> = positions
        .iter()
        .map(|&p| (Vec3::from(p) - centre_local).normalize())
        .collect();
    bin.extend(
        normals
            .iter()
            .flat_map(|n| n.to_array())
            .flat_map(|v| v.to_le_bytes()),
    );
    json["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": 48}));
    json["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3"}));
    json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2);
    json["buffers"][0]["byteLength"] = json!(bin.len());
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("mirror-normals.gltf", &json);
    let smooth = load(&path);
    assert_consistent(&smooth);
    for (t, triangle) in smooth.mesh.indices.iter().enumerate() {
        let n = face_normal(&smooth, t);
        let centroid = triangle
            .iter()
            .map(|&i| smooth.mesh.positions[i as usize])
            .sum::<Vec3>()
            / 3.0;
        assert!(n.dot(centroid - centre) > 0.0, "triangle {t} faces inward");
        for &i in triangle {
            let p = smooth.mesh.positions[i as usize];
            assert!(
                smooth.mesh.normals[i as usize].abs_diff_eq((p - centre).normalize(), 1e-5),
                "vertex {i}"
            );
        }
    }
}

/// More malformed files, each an error naming the object and the cause.
#[test]
fn other_bad_input_is_an_error() {
    let scratch = Scratch::new("other");
    let (base, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    scratch.write("mesh.bin", &bin);
    let strict = LoadOptions::default();
    let case = |name: &str, edit: &dyn Fn(&mut Value), parts: &[&str]| {
        let mut json = base.clone();
        edit(&mut json);
        let path = scratch.write_json(name, &json);
        assert_contains(&load_error(&path, &strict), parts);
    };
    case(
        "cycle.gltf",
        &|j| j["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]),
        &["node 0", "reached twice"],
    );
    case(
        "required.gltf",
        &|j| j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]),
        &[
            "requires the extension KHR_draco_mesh_compression",
            "extensionsRequired",
        ],
    );
    case(
        "count0.gltf",
        &|j| j["accessors"][1]["count"] = json!(0),
        &["indices accessor 1", "count 0"],
    );
    case(
        "quaternion.gltf",
        &|j| j["nodes"][0]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]),
        &["node 0", "quaternion"],
    );
    case(
        "int-positions.gltf",
        &|j| j["accessors"][0]["componentType"] = json!(5123),
        &["POSITION accessor 0", "radcache reads"],
    );
    case(
        "missing-image.gltf",
        &|j| {
            j["images"] = json!([{"uri": "nowhere.png"}]);
            j["textures"] = json!([{"source": 0}]);
            j["materials"] =
                json!([{"name": "m", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
            j["meshes"][0]["primitives"][0]["material"] = json!(0);
        },
        &[
            "image 0",
            "material 0 \"m\"",
            "nowhere.png",
            "cannot be read",
        ],
    );
    case(
        "brdf-extras.gltf",
        &|j| {
            j["materials"] = json!([{"name": "m", "extras": {"radcache_brdf": 3}}]);
            j["meshes"][0]["primitives"][0]["material"] = json!(0);
        },
        &["material 0 \"m\"", "radcache_brdf must be a string"],
    );
    // A GLB whose header declares less than its own 12 bytes.
    let mut header = b"glTF".to_vec();
    header.extend_from_slice(&2u32.to_le_bytes());
    header.extend_from_slice(&4u32.to_le_bytes());
    let path = scratch.write("tiny.glb", &header);
    assert_contains(&load_error(&path, &strict), &["malformed GLB container"]);
}

/// Material extensions and extras reach the Material: KHR_materials_specular,
/// KHR_materials_ior, emissive strength and `extras.radcache_brdf`.
#[test]
fn material_extensions_and_brdf_override() {
    let scratch = Scratch::new("material");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, Some(&[0, 1, 2]), 4);
    json["materials"] = json!([{
        "name": "coated",
        "doubleSided": true,
        "emissiveFactor": [0.5, 0.25, 1.0],
        "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.3, 0.4], "metallicFactor": 0.25, "roughnessFactor": 0.5},
        "extensions": {
            "KHR_materials_emissive_strength": {"emissiveStrength": 4.0},
            "KHR_materials_specular": {"specularFactor": 0.3, "specularColorFactor": [0.9, 0.8, 0.7]},
            "KHR_materials_ior": {"ior": 1.33}
        },
        "extras": {"radcache_brdf": "rgl/paper_white", "other": 1}
    }]);
    json["extensionsUsed"] = json!([
        "KHR_materials_emissive_strength",
        "KHR_materials_specular",
        "KHR_materials_ior"
    ]);
    json["meshes"][0]["primitives"][0]["material"] = json!(0);
    scratch.write("mesh.bin", &bin);
    let path = scratch.write_json("scene.gltf", &json);
    let scene = load(&path);
    assert_eq!(scene.materials.len(), 1);
    let m = &scene.materials[0];
    assert_eq!(m.name, "coated");
    assert!(m.double_sided);
    assert_eq!(m.base_color, Vec4::new(0.1, 0.2, 0.3, 0.4));
    assert_eq!((m.metallic, m.roughness), (0.25, 0.5));
    assert_eq!(m.emissive, Vec3::new(2.0, 1.0, 4.0));
    assert_eq!(
        (m.specular_factor, m.specular_color),
        (0.3, Vec3::new(0.9, 0.8, 0.7))
    );
    assert_eq!(m.ior, 1.33);
    assert_eq!(m.brdf_override.as_deref(), Some("rgl/paper_white"));
}

/// KHR_lights_punctual `range`: read for point and spot lights (absent = ∞);
/// zero or negative is an error naming the light.
#[test]
fn light_range_is_read_and_checked() {
    let scratch = Scratch::new("light-range");
    let (mut json, bin) = mesh_gltf(&TRIANGLE, None, 4);
    scratch.write("mesh.bin", &bin);
    json["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual"]);
    json["extensions"] = serde_json::json!({"KHR_lights_punctual": {"lights": [
        {"type": "point", "range": 2.5},
        {"type": "spot", "range": 4.0, "spot": {}},
        {"type": "point"}
    ]}});
    let nodes = json["nodes"].as_array_mut().unwrap();
    for i in 0..3 {
        nodes.push(serde_json::json!({"extensions": {"KHR_lights_punctual": {"light": i}}}));
    }
    let count = nodes.len();
    json["scenes"] = serde_json::json!([{"nodes": (0..count).collect::<Vec<_>>()}]);
    let path = scratch.write_json("scene.gltf", &json);
    let scene = load_gltf(&path, &LoadOptions::default()).expect("loads");
    let ranges: Vec<f32> = scene
        .lights
        .iter()
        .map(|l| match *l {
            PunctualLight::Point { range, .. } | PunctualLight::Spot { range, .. } => range,
            PunctualLight::Directional { .. } => panic!("no directional light here"),
        })
        .collect();
    assert_eq!(ranges, vec![2.5, 4.0, f32::INFINITY]);
    json["extensions"]["KHR_lights_punctual"]["lights"][0]["range"] = serde_json::json!(0.0);
    let path = scratch.write_json("zero.gltf", &json);
    let message = load_error(&path, &LoadOptions::default());
    assert_contains(&message, &["zero.gltf", "light 0", "range 0"]);
}
