//! Procedural test scenes built directly as `SceneDescription`s (no loader).

use std::path::Path;

use glam::{Affine3A, Quat, Vec2, Vec3, Vec4};
use radcache::color::Rgb;
pub use radcache::scene::description::Camera;
use radcache::scene::description::{Material, PunctualLight, SceneDescription, TriangleMesh};
use radcache::scene::Scene;

/// Unit icosphere triangles (CCW seen from outside), `levels` subdivisions.
pub fn icosphere(levels: u32) -> Vec<[Vec3; 3]> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[Vec3; 3]> = f.iter().map(|i| [v[i[0]], v[i[1]], v[i[2]]]).collect();
    for _ in 0..levels {
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let (ab, bc, ca) = (
                (a + b).normalize(),
                (b + c).normalize(),
                (c + a).normalize(),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    tris
}

/// Append triangles with flat normals (face normal per vertex) and one material.
pub fn push_flat(mesh: &mut TriangleMesh, tris: &[[Vec3; 3]], material: u32) {
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        let base = mesh.positions.len() as u32;
        for p in t {
            mesh.positions.push(*p);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::ZERO);
        }
        mesh.indices.push([base, base + 1, base + 2]);
        mesh.material.push(material);
    }
}

/// A pure Lambertian glTF material (metallic 0, specularFactor 0).
pub fn lambert(albedo: Vec3) -> Material {
    Material {
        name: "lambert".into(),
        base_color: albedo.extend(1.0),
        metallic: 0.0,
        roughness: 1.0,
        specular_factor: 0.0,
        ..Material::default()
    }
}

/// A camera at `position` looking down −Z with vertical fov `yfov_degrees`.
pub fn camera_at(position: Vec3, yfov_degrees: f32) -> Camera {
    Camera {
        world_from_camera: Affine3A::from_translation(position),
        yfov: yfov_degrees.to_radians(),
        aspect_ratio: None,
    }
}

/// An empty description with the given camera.
pub fn description(camera: Camera) -> SceneDescription {
    SceneDescription {
        cameras: vec![camera],
        ..SceneDescription::default()
    }
}

/// Base colour helper.
pub fn rgba(c: Vec3) -> Vec4 {
    c.extend(1.0)
}

pub fn quad(y: f32, half: f32, up: bool) -> Vec<[Vec3; 3]> {
    let (a, b, c, d) = (
        Vec3::new(-half, y, -half),
        Vec3::new(-half, y, half),
        Vec3::new(half, y, half),
        Vec3::new(half, y, -half),
    );
    if up {
        vec![[a, b, c], [a, c, d]]
    } else {
        vec![[a, c, b], [a, d, c]]
    }
}

/// A large ground at y = 0 under a floating double-sided square at y = 1 whose
/// underside a point light at (0, 0.5, 0) lights: the ground's indirect
/// irradiance is the square's reflected light, varying across its shadow edge.
pub fn occluder_scene() -> Scene {
    let mut desc = description(camera_at(Vec3::new(0.0, 0.5, 4.0), 40.0));
    desc.materials.push(lambert(Vec3::splat(0.5)));
    desc.materials.push(Material {
        double_sided: true,
        ..lambert(Vec3::new(0.8, 0.6, 0.4))
    });
    push_flat(&mut desc.mesh, &quad(0.0, 10.0, true), 0);
    push_flat(&mut desc.mesh, &quad(1.0, 0.5, true), 1);
    desc.lights.push(PunctualLight::Point {
        position: Vec3::new(0.0, 0.5, 0.0),
        intensity: Rgb::splat(4.0),
        range: f32::INFINITY,
    });
    Scene::from_description(Path::new("occluder"), desc, None)
}

/// The inside of a closed sphere of radius 3 whose inner surface has albedo
/// ρ and emits Le, seen from its centre: a path of at most D segments
/// gathers Le (1 − ρ^D)/(1 − ρ) at every pixel.
pub fn closed_sphere(rho: f32, le: f32) -> Scene {
    let mut desc = description(camera_at(Vec3::ZERO, 60.0));
    desc.materials.push(Material {
        emissive: Rgb::splat(le),
        ..lambert(Vec3::splat(rho))
    });
    // Flip winding so the front face (CCW) faces the centre.
    let tris: Vec<[Vec3; 3]> = icosphere(3)
        .iter()
        .map(|t| [t[0] * 3.0, t[2] * 3.0, t[1] * 3.0])
        .collect();
    push_flat(&mut desc.mesh, &tris, 0);
    Scene::from_description(Path::new("closed-furnace"), desc, None)
}

/// A glTF file (JSON and its `inst.bin` buffer) with one triangle mesh used
/// by two nodes and by a third node through `EXT_mesh_gpu_instancing` (two copies).
pub fn gpu_instancing_gltf(required: bool, rotation_count: usize) -> (String, Vec<u8>) {
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let t_offset = bin.len();
    for v in [0.0f32, 0.0, -5.0, 10.0, 0.0, -5.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let r_offset = bin.len();
    let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    for _ in 0..rotation_count {
        for v in q.to_array() {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let s_offset = bin.len();
    for v in [1.0f32, 1.0, 1.0, 2.0, 3.0, 1.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let uri = "inst.bin";
    let required = if required {
        r#""extensionsRequired": ["EXT_mesh_gpu_instancing"],"#
    } else {
        ""
    };
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["EXT_mesh_gpu_instancing"], {required}
        "scene": 0, "scenes": [{{"nodes": [0, 1, 2]}}],
        "nodes": [
          {{"mesh": 0}},
          {{"mesh": 0, "translation": [0, 0, -2], "scale": [-1, 1, 1]}},
          {{"mesh": 0, "translation": [0, 1, 0], "extensions": {{"EXT_mesh_gpu_instancing":
              {{"attributes": {{"TRANSLATION": 1, "ROTATION": 2, "SCALE": 3}}}}}}}}
        ],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "buffers": [{{"byteLength": {len}, "uri": "{uri}"}}],
        "bufferViews": [
          {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
          {{"buffer": 0, "byteOffset": {t_offset}, "byteLength": 24}},
          {{"buffer": 0, "byteOffset": {r_offset}, "byteLength": {r_len}}},
          {{"buffer": 0, "byteOffset": {s_offset}, "byteLength": 24}}
        ],
        "accessors": [
          {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
          {{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"}},
          {{"bufferView": 2, "componentType": 5126, "count": {rotation_count}, "type": "VEC4"}},
          {{"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}}
        ]}}"#,
        len = bin.len(),
        r_len = 16 * rotation_count,
    );
    (json, bin)
}
