//! Normal maps (glTF `normalTexture`, TANGENT or MikkTSpace; `scene::normal_map`):
//! a plane with a constant normal map shades like the same plane whose vertex
//! normals carry that normal, through the glTF loader with and without TANGENT
//! and with mirrored UVs; MikkTSpace tangents reproduce the TANGENTs Blender
//! wrote into NormalTangentMirrorTest.

mod support;

use std::path::{Path, PathBuf};

use glam::Vec3;
use radcache::geometry::Ray;
use radcache::scene::gltf::{load_gltf, LoadOptions};
use radcache::scene::{Scene, SceneOptions};
use support::cli::temp_dir;

/// The mapped normal every test plane carries: tangent-space m (unit), seen
/// through tangent +X, bitangent −Z (= n × t), normal +Y.
fn tangent_space_normal() -> Vec3 {
    Vec3::new(0.3, 0.2, 0.9).normalize()
}

fn world_normal(m: Vec3) -> Vec3 {
    Vec3::new(m.x, m.z, -m.y)
}

/// 8-bit texel of unit tangent-space normal `m` (the encoding, rounded).
fn texel(m: Vec3) -> [u8; 3] {
    (m * 0.5 + Vec3::splat(0.5))
        .to_array()
        .map(|v| (v * 255.0).round() as u8)
}

/// The normal the texel decodes to (what the renderer reads back).
fn decoded(t: [u8; 3]) -> Vec3 {
    Vec3::from_array(t.map(|v| f32::from(v) / 255.0 * 2.0 - 1.0)).normalize()
}

/// A 4 × 4 m quad at y = 0 as glTF: `normal` per vertex, u along `u_sign`·X
/// and v along +Z, optional TANGENT, optional 1 × 1 normal texture `map`.
/// A metal (roughness 0.3) so that the normal shows, a point light above,
/// a camera looking straight down from 4 m.
fn plane_gltf(
    dir: &Path,
    name: &str,
    normal: Vec3,
    u_sign: f32,
    tangent: Option<[f32; 4]>,
    map: Option<[u8; 3]>,
) -> PathBuf {
    plane_gltf_coloured(dir, name, normal, u_sign, tangent, map, None, [1.0; 3])
}

/// [`plane_gltf`] with COLOR_0 `color` at every vertex and baseColorFactor `base`.
#[allow(clippy::too_many_arguments)]
fn plane_gltf_coloured(
    dir: &Path,
    name: &str,
    normal: Vec3,
    u_sign: f32,
    tangent: Option<[f32; 4]>,
    map: Option<[u8; 3]>,
    color: Option<[f32; 3]>,
    base: [f32; 3],
) -> PathBuf {
    let positions = [
        [-2.0f32, 0.0, -2.0],
        [2.0, 0.0, -2.0],
        [2.0, 0.0, 2.0],
        [-2.0, 0.0, 2.0],
    ];
    let uv = |x: f32, z: f32| [0.5 + u_sign * x / 4.0, 0.5 + z / 4.0];
    let uvs: Vec<[f32; 2]> = positions.iter().map(|p| uv(p[0], p[2])).collect();
    // Counter-clockwise seen from +Y: (0, 2, 1), (0, 3, 2).
    let indices: [u16; 6] = [0, 2, 1, 0, 3, 2];
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: Vec<u8>| {
        let offset = bin.len();
        bin.extend_from_slice(&bytes);
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        views.push(
            serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}),
        );
        views.len() - 1
    };
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let pos = push(f32s(&positions.concat()));
    let nrm = push(f32s(&[normal.to_array(); 4].concat()));
    let tex = push(f32s(&uvs.concat()));
    let idx = push(indices.iter().flat_map(|i| i.to_le_bytes()).collect());
    let tan = tangent.map(|t| push(f32s(&[t; 4].concat())));
    let col = color.map(|c| push(f32s(&[c; 4].concat())));
    let mut accessors = vec![
        serde_json::json!({"bufferView": pos, "componentType": 5126, "count": 4, "type": "VEC3",
                           "min": [-2.0, 0.0, -2.0], "max": [2.0, 0.0, 2.0]}),
        serde_json::json!({"bufferView": nrm, "componentType": 5126, "count": 4, "type": "VEC3"}),
        serde_json::json!({"bufferView": tex, "componentType": 5126, "count": 4, "type": "VEC2"}),
        serde_json::json!({"bufferView": idx, "componentType": 5123, "count": 6, "type": "SCALAR"}),
    ];
    let mut attributes = serde_json::json!({"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2});
    if let Some(v) = tan {
        accessors.push(
            serde_json::json!({"bufferView": v, "componentType": 5126, "count": 4, "type": "VEC4"}),
        );
        attributes["TANGENT"] = serde_json::json!(accessors.len() - 1);
    }
    if let Some(v) = col {
        accessors.push(
            serde_json::json!({"bufferView": v, "componentType": 5126, "count": 4, "type": "VEC3"}),
        );
        attributes["COLOR_0"] = serde_json::json!(accessors.len() - 1);
    }
    let mut material = serde_json::json!({"pbrMetallicRoughness": {"metallicFactor": 1.0, "roughnessFactor": 0.3,
        "baseColorFactor": [base[0], base[1], base[2], 1.0]}});
    let mut root = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 20.0}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "translation": [0.0, 4.0, 0.0], "rotation": [-0.70710677, 0.0, 0.0, 0.70710677]},
            {"translation": [1.0, 2.0, -1.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01, "aspectRatio": 1.0}}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": 3, "material": 0}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": format!("{name}.bin"), "byteLength": bin.len()}],
    });
    if let Some(t) = map {
        let png = dir.join(format!("{name}.png"));
        let mut encoder = png::Encoder::new(std::fs::File::create(&png).unwrap(), 1, 1);
        encoder.set_color(png::ColorType::Rgb);
        encoder
            .write_header()
            .unwrap()
            .write_image_data(&t)
            .unwrap();
        root["images"] = serde_json::json!([{"uri": format!("{name}.png")}]);
        root["textures"] = serde_json::json!([{"source": 0}]);
        material["normalTexture"] = serde_json::json!({"index": 0});
    }
    root["materials"] = serde_json::json!([material]);
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec_pretty(&root).unwrap()).unwrap();
    path
}

/// Shading normals of `scene` along a grid of rays from the camera onto the
/// plane. The camera looks straight down, so every mirror direction stays
/// well above the horizon and the fringe correction (`normal_map::corrected`,
/// tested in its unit tests) leaves the mapped normal alone.
fn shading_normals(scene: &Scene) -> Vec<Vec3> {
    let origin = Vec3::new(0.0, 4.0, 0.0);
    let mut out = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            let target = Vec3::new(-1.6 + 0.4 * i as f32, 0.0, -1.6 + 0.4 * j as f32);
            let ray = Ray::new(origin, (target - origin).normalize());
            out.push(scene.intersect(&ray).expect("the plane").shading.n);
        }
    }
    out
}

/// A constant normal map equals vertex normals carrying the mapped normal:
/// the frames agree to rounding (bound: the 8-bit texel is decoded exactly
/// as [`decoded`], so only f32 rounding of the TBN product remains, ≲ 1e-6),
/// and the rendered images agree (same sampler streams; relMSE ≤ 1e-6 leaves
/// room for a path that diverges on a rounding difference).
#[test]
fn constant_normal_map_shades_like_vertex_normals() {
    let dir = temp_dir("normal-maps");
    let m = tangent_space_normal();
    let t = texel(m);
    let expected = world_normal(decoded(t));
    let reference = plane_gltf(&dir, "vertex", expected, 1.0, None, None);
    let mirrored_texel = texel(Vec3::new(-decoded(t).x, decoded(t).y, decoded(t).z));
    let cases = [
        (
            "tangent",
            plane_gltf(
                &dir,
                "tangent",
                Vec3::Y,
                1.0,
                Some([1.0, 0.0, 0.0, 1.0]),
                Some(t),
            ),
        ),
        // MikkTSpace: u along +X, v along +Z (down the image): tangent +X, and
        // the bitangent up the image is −Z, as the TANGENT case.
        (
            "mikktspace",
            plane_gltf(&dir, "mikk", Vec3::Y, 1.0, None, Some(t)),
        ),
        // Mirrored u: tangent −X with w = −1 keeps the bitangent; the
        // mirrored texture's x flips with it, giving the same world normal.
        (
            "mirrored tangent",
            plane_gltf(
                &dir,
                "mirror",
                Vec3::Y,
                -1.0,
                Some([-1.0, 0.0, 0.0, -1.0]),
                Some(mirrored_texel),
            ),
        ),
        (
            "mirrored mikktspace",
            plane_gltf(
                &dir,
                "mirror-mikk",
                Vec3::Y,
                -1.0,
                None,
                Some(mirrored_texel),
            ),
        ),
    ];
    let options = SceneOptions::default();
    let plain = radcache::scene::load(&reference, &options, None).unwrap();
    let want = shading_normals(&plain);
    assert!(want.iter().all(|n| (*n - expected).length() < 1e-6));
    for (what, path) in &cases {
        let scene = radcache::scene::load(path, &options, None).unwrap();
        let got = shading_normals(&scene);
        for (a, b) in got.iter().zip(&want) {
            assert!(
                (*a - *b).length() < 1e-5,
                "{what}: mapped {a} against vertex normal {b}"
            );
        }
        let settings = radcache::settings::RenderSettings {
            width: 24,
            height: 24,
            spp: 8,
            ..Default::default()
        };
        let render = |s: &Scene| {
            let camera = s.camera(None, 24, 24).unwrap();
            radcache::integrators::render_with(s, &camera, &settings, false).image
        };
        let m = radcache::compare::compare(&render(&scene), &render(&plain)).unwrap();
        assert!(m.relmse <= 1e-6, "{what}: {m}");
    }
}

/// MikkTSpace as the loader runs it on glTF UVs reproduces the TANGENT
/// attribute Blender's exporter wrote into NormalTangentMirrorTest (every
/// sphere of it mirrored some way): the same bitangent sign and direction.
#[test]
fn mikktspace_reproduces_the_files_own_tangents() {
    let Some(data) = support::data::data_dir("mikktspace_reproduces_the_files_own_tangents") else {
        return;
    };
    let file = data.join("gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let options = LoadOptions::default();
    let given = load_gltf(&file, &options).unwrap();
    // The same file with TANGENT taken out of its primitives.
    let bytes = std::fs::read(&file).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    for mesh in json["meshes"].as_array_mut().unwrap() {
        for p in mesh["primitives"].as_array_mut().unwrap() {
            assert!(p["attributes"]
                .as_object_mut()
                .unwrap()
                .remove("TANGENT")
                .is_some());
        }
    }
    let mut text = serde_json::to_vec(&json).unwrap();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let rest = &bytes[20 + json_len..];
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((12 + 8 + text.len() + rest.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(rest);
    let dir = temp_dir("normal-maps-mikk");
    let stripped = dir.join("no_tangents.glb");
    std::fs::write(&stripped, glb).unwrap();
    let generated = load_gltf(&stripped, &options).unwrap();

    let (a, b) = (&given.mesh.tangents, &generated.mesh.tangents);
    assert!(
        !a.is_empty() && a.len() == b.len(),
        "{} vs {} triangles",
        a.len(),
        b.len()
    );
    let (mut corners, mut same_sign, mut aligned) = (0usize, 0usize, 0usize);
    for (ta, tb) in a.iter().zip(b) {
        for (x, y) in ta.iter().zip(tb) {
            corners += 1;
            same_sign += usize::from(x.w.signum() == y.w.signum());
            aligned += usize::from(x.truncate().dot(y.truncate()) > 0.95);
        }
    }
    // Exporters weld and smooth tangents slightly differently at seams; the
    // sign (the convention this checks) must agree essentially everywhere.
    eprintln!("{corners} corners: same sign {same_sign}, direction within 18° {aligned}");
    assert!(
        same_sign as f64 >= 0.99 * corners as f64,
        "bitangent sign: {same_sign} of {corners}"
    );
    assert!(
        aligned as f64 >= 0.95 * corners as f64,
        "tangent direction: {aligned} of {corners}"
    );
}

/// COLOR_0 multiplies the base colour (glTF 2.0 §3.7.2.1): a plane whose
/// vertices carry colour c under a white base renders like the plane whose
/// baseColorFactor is c in the path tracer; the radiance cache serves it too
/// (as a textured material).
#[test]
fn vertex_colours_multiply_the_base_colour() {
    let dir = temp_dir("vertex-colours");
    let c = [0.8, 0.3, 0.1];
    let coloured = plane_gltf_coloured(
        &dir,
        "coloured",
        Vec3::Y,
        1.0,
        None,
        None,
        Some(c),
        [1.0; 3],
    );
    let factor = plane_gltf_coloured(&dir, "factor", Vec3::Y, 1.0, None, None, None, c);
    let options = SceneOptions::default();
    let a = radcache::scene::load(&coloured, &options, None).unwrap();
    let b = radcache::scene::load(&factor, &options, None).unwrap();
    assert!(a.materials[0].vertex_colors && !b.materials[0].vertex_colors);
    assert!(a.unsupported.is_empty(), "{:?}", a.unsupported);
    for integrator in [
        radcache::settings::IntegratorKind::Path,
        radcache::settings::IntegratorKind::RadianceCache,
    ] {
        let settings = radcache::settings::RenderSettings {
            width: 24,
            height: 24,
            spp: 8,
            integrator,
            ..Default::default()
        };
        let render = |s: &Scene| {
            let camera = s.camera(None, 24, 24).unwrap();
            radcache::integrators::render_with(s, &camera, &settings, false).image
        };
        let (ia, ib) = (render(&a), render(&b));
        if integrator == radcache::settings::IntegratorKind::Path {
            // Interpolating a constant colour rounds (c·b0 + c·b1 + c·b2 ≠ c in
            // f32): 1e-7 relative, relMSE ≪ 1e-6 unless a path diverges.
            let m = radcache::compare::compare(&ia, &ib).unwrap();
            assert!(m.relmse <= 1e-6, "path tracer: {m}");
        } else {
            // Different shading modes (the coloured metal is path traced past
            // the camera vertex, the plain one cached): equal up to noise.
            let m = radcache::compare::compare(&ia, &ib).unwrap();
            assert!((m.lum_ratio - 1.0).abs() < 0.05, "radiance cache: {m}");
        }
    }
}
