//! `radcache bench --scaling`: the large-scene table of docs/results.md §3.8,
//! re-measured by one command.
//!
//! Writes glTF scenes into a temporary folder — one 65,024-triangle UV sphere
//! mesh placed by K nodes on a grid (K = 1, 16, 64, 256), a floor and an
//! emissive ceiling quad; and one sphere of 16,773,120 unique triangles —
//! then renders each in a child process (`radcache render … --spp 16
//! --width 128 --height 128 --stats-json`, so peak memory is the child's
//! own) with `--instancing on` and `off` (`off` up to K = 64: flattening
//! K = 256 needs several GB), and prints build seconds, peak memory,
//! bytes per stored triangle and samples/s per run.

use std::f32::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{Mat3, Quat, Vec3};
use serde_json::{json, Value};

use crate::error::Error;

/// Rings and segments of the instanced sphere: 2 · 256 · 127 = 65,024 triangles.
const SPHERE: (u32, u32) = (128, 256);
/// Of the unique one: 2 · 2048 · 4095 = 16,773,120 triangles.
const BIG_SPHERE: (u32, u32) = (4096, 2048);

/// A unit UV sphere of `rings` latitude bands and `segments` longitudes: normals
/// (= positions) and counter-clockwise (outward) triangles.
fn uv_sphere(rings: u32, segments: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut normals = vec![Vec3::Y];
    for r in 1..rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..segments {
            let phi = 2.0 * PI * s as f32 / segments as f32;
            normals.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ));
        }
    }
    normals.push(-Vec3::Y);
    let south = normals.len() as u32 - 1;
    let at = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
    let mut tris = Vec::with_capacity(2 * (segments * (rings - 1)) as usize);
    for s in 0..segments {
        tris.push([0, at(1, s), at(1, s + 1)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    for s in 0..segments {
        tris.push([south, at(rings - 1, s + 1), at(rings - 1, s)]);
    }
    (normals, tris)
}

/// Binary buffer assembly: returns accessor indices as they are added.
struct Buffer {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    fn vec3(&mut self, v: &[Vec3], bounds: bool) -> usize {
        let offset = self.bin.len();
        for p in v {
            for c in p.to_array() {
                self.bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        let (lo, hi) = v
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), p| {
                (l.min(*p), h.max(*p))
            });
        self.push(
            offset,
            5126,
            v.len(),
            "VEC3",
            bounds.then(|| (lo.to_array(), hi.to_array())),
        )
    }

    fn indices(&mut self, t: &[[u32; 3]]) -> usize {
        let offset = self.bin.len();
        for i in t.iter().flatten() {
            self.bin.extend_from_slice(&i.to_le_bytes());
        }
        self.push(offset, 5125, 3 * t.len(), "SCALAR", None)
    }

    fn push(
        &mut self,
        offset: usize,
        component: u32,
        count: usize,
        kind: &str,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> usize {
        self.views.push(
            json!({"buffer": 0, "byteOffset": offset, "byteLength": self.bin.len() - offset}),
        );
        let mut a = json!({"bufferView": self.views.len() - 1, "componentType": component, "count": count, "type": kind});
        if let Some((lo, hi)) = bounds {
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }
}

/// Write the scaling scene with `k` placements of a sphere of (rings,
/// segments) into `dir`; returns the .gltf path.
pub fn write_scene(
    dir: &Path,
    name: &str,
    k: usize,
    (rings, segments): (u32, u32),
    radius: f32,
) -> Result<PathBuf, Error> {
    let mut b = Buffer {
        bin: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let (normals, tris) = uv_sphere(rings, segments);
    let positions: Vec<Vec3> = normals.iter().map(|n| *n * radius).collect();
    let sphere = (
        b.vec3(&positions, true),
        b.vec3(&normals, false),
        b.indices(&tris),
    );
    drop((positions, normals, tris));
    let side = (k as f32).sqrt().ceil() as usize;
    let spacing = 2.5 * radius;
    let span = side as f32 * spacing;
    let half = 0.5 * span + radius;
    let quad = |y: f32, h: f32, down: bool| -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![
            Vec3::new(-h, y, -h),
            Vec3::new(h, y, -h),
            Vec3::new(h, y, h),
            Vec3::new(-h, y, h),
        ];
        let t = if down {
            vec![[0, 1, 2], [0, 2, 3]]
        } else {
            vec![[0, 2, 1], [0, 3, 2]]
        };
        (p, t)
    };
    let (fp, ft) = quad(0.0, 2.0 * half, false);
    let floor = (
        b.vec3(&fp, true),
        b.vec3(&[Vec3::Y; 4], false),
        b.indices(&ft),
    );
    let (lp, lt) = quad(3.0 * half, 0.5 * half, true);
    let light = (
        b.vec3(&lp, true),
        b.vec3(&[-Vec3::Y; 4], false),
        b.indices(&lt),
    );
    let mesh = |(p, n, i): (usize, usize, usize), material: usize| json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]});
    let mut nodes = Vec::new();
    for i in 0..k {
        let (x, z) = ((i % side) as f32, (i / side) as f32);
        let t = [
            (x + 0.5) * spacing - 0.5 * span,
            radius,
            (z + 0.5) * spacing - 0.5 * span,
        ];
        nodes.push(json!({"mesh": 0, "translation": t}));
    }
    nodes.push(json!({"mesh": 1}));
    nodes.push(json!({"mesh": 2}));
    let eye = Vec3::new(0.0, 1.2 * half, 2.2 * half);
    // Camera looks down its −Z at the grid centre (glTF §3.10).
    let z = (eye - Vec3::new(0.0, 0.3 * radius, 0.0)).normalize();
    let x = Vec3::Y.cross(z).normalize();
    let rotation = Quat::from_mat3(&Mat3::from_cols(x, z.cross(x), z));
    nodes
        .push(json!({"camera": 0, "translation": eye.to_array(), "rotation": rotation.to_array()}));
    let bin_name = format!("{name}.bin");
    let doc = json!({
        "asset": {"version": "2.0", "generator": "radcache bench --scaling"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": [mesh(sphere, 0), mesh(floor, 1), mesh(light, 2)],
        "materials": [
            {"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.3, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.3}},
            {"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}},
            {"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}, "emissiveFactor": [1.0, 1.0, 1.0],
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 8.0}}}
        ],
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
        "buffers": [{"uri": bin_name, "byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    let io = |e: std::io::Error| {
        Error::Usage(format!("bench --scaling: writing {}: {e}", dir.display()))
    };
    std::fs::write(dir.join(&bin_name), &b.bin).map_err(io)?;
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, doc.to_string()).map_err(io)?;
    Ok(path)
}

/// Render `scene` in a child process; its stats JSON.
fn render_child(scene: &Path, instancing: &str, dir: &Path) -> Result<Value, Error> {
    let exe = std::env::current_exe().map_err(|e| Error::Usage(format!("bench --scaling: {e}")))?;
    let stats = dir.join("stats.json");
    let output = Command::new(exe)
        .arg("render")
        .arg(scene)
        .args([
            "--spp",
            "16",
            "--width",
            "128",
            "--height",
            "128",
            "--instancing",
            instancing,
        ])
        .arg("-o")
        .arg(dir.join("out.exr"))
        .arg("--stats-json")
        .arg(&stats)
        .output()
        .map_err(|e| Error::Usage(format!("bench --scaling: cannot start a render: {e}")))?;
    if !output.status.success() {
        return Err(Error::Usage(format!(
            "bench --scaling: the render of {} failed ({}): {}",
            scene.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let text = std::fs::read_to_string(&stats)
        .map_err(|e| Error::Usage(format!("bench --scaling: {e}")))?;
    serde_json::from_str(&text).map_err(|e| Error::Usage(format!("bench --scaling: stats: {e}")))
}

/// Run the table; prints one line per run (or JSON lines with `json`).
pub fn run(json_out: bool, unique: bool, keep: Option<&Path>) -> Result<(), Error> {
    let dir = keep.map_or_else(
        || std::env::temp_dir().join(format!("radcache-scaling-{}", std::process::id())),
        Path::to_path_buf,
    );
    std::fs::create_dir_all(&dir).map_err(|e| Error::Usage(format!("bench --scaling: {e}")))?;
    let mut runs: Vec<(String, usize, &str)> = Vec::new();
    for k in [1usize, 16, 64, 256] {
        for instancing in ["on", "off"] {
            if instancing == "off" && k > 64 {
                continue;
            }
            runs.push((format!("k{k}"), k, instancing));
        }
    }
    if !json_out {
        println!(
            "{:>10} {:>4} {:>10} {:>10} {:>7} {:>7} {:>8} {:>9} {:>9} {:>9}",
            "scene",
            "inst",
            "triangles",
            "stored",
            "load s",
            "bvh s",
            "peak MB",
            "B/stored",
            "samples/s",
            "rays/s"
        );
    }
    let mut written = std::collections::HashSet::new();
    let scenes: Vec<(String, PathBuf, &str)> = {
        let mut v = Vec::new();
        for (name, k, instancing) in &runs {
            if written.insert(name.clone()) {
                write_scene(&dir, name, *k, SPHERE, 0.5)?;
            }
            v.push((name.clone(), dir.join(format!("{name}.gltf")), *instancing));
        }
        if unique {
            v.push((
                "unique16m".into(),
                write_scene(&dir, "unique16m", 1, BIG_SPHERE, 2.0)?,
                "auto",
            ));
        }
        v
    };
    for (name, path, instancing) in scenes {
        let s = render_child(&path, instancing, &dir)?;
        let mem = &s["memory"];
        let per = mem["geometry_and_bvh_bytes_per_stored_triangle"]
            .as_f64()
            .unwrap_or(0.0);
        let peak = mem["peak_rss_bytes"].as_f64().unwrap_or(0.0) / 1e6;
        let row = json!({
            "scene": name, "instancing": instancing,
            "triangles": s["triangles"], "stored_triangles": s["stored_triangles"],
            "seconds_bvh": s["seconds_bvh"], "seconds_load": s["seconds_load"],
            "peak_rss_mb": peak, "bytes_per_stored_triangle": per,
            "memory": mem, "samples_per_second": s["samples_per_second"],
            "rays_per_second": s["rays_per_second"],
        });
        if json_out {
            println!("{row}");
        } else {
            println!(
                "{:>10} {:>4} {:>10} {:>10} {:>7.2} {:>7.2} {:>8.0} {:>9.1} {:>9.3e} {:>9.3e}",
                name,
                instancing,
                s["triangles"].as_u64().unwrap_or(0),
                s["stored_triangles"].as_u64().unwrap_or(0),
                s["seconds_load"].as_f64().unwrap_or(0.0),
                s["seconds_bvh"].as_f64().unwrap_or(0.0),
                peak,
                per,
                s["samples_per_second"].as_f64().unwrap_or(0.0),
                s["rays_per_second"].as_f64().unwrap_or(0.0)
            );
        }
    }
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(())
}
