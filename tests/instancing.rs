//! Instancing (`accel.rs` two-level BVH, `scene/mod.rs` placements) against
//! independent truth:
//!
//! 1. Ray for ray, a scene whose shared meshes stay shared must answer like
//!    the same scene copied into world space (`--instancing off`, which
//!    transforms the vertices once): same triangle ids, materials and sides,
//!    t and normals equal to float rounding; under non-uniform and negative
//!    scale the geometric normal of a closed mesh points out of it (a
//!    closed-form check that needs neither path).
//! 2. The glTF loader: nodes that share a mesh store it once;
//!    `EXT_mesh_gpu_instancing` places the copies at the T·R·S the extension
//!    defines (vertices computed here by hand), also when the extension is
//!    *required*; malformed instancing data is an error naming the file.
//! 3. The BVH answers the same rays identically whatever the thread count
//!    (the parallel PLOC build and the parallel piece builds).

mod support;

use glam::{Affine3A, Quat, Vec3};
use radcache::geometry::Ray;
use radcache::scene::description::{MeshInstance, SceneDescription, TriangleMesh};
use radcache::scene::{self, Instancing, Scene, SceneOptions};
use support::{scenes, Pcg32};

/// A description with one shared icosphere (unit radius) placed under
/// several transforms (non-uniform, mirroring, rotated), a floor in world
/// space and an emissive quad (a shared mesh placed twice).
fn shared_description() -> SceneDescription {
    let mut desc = scenes::description(scenes::camera_at(Vec3::new(0.0, 1.0, 8.0), 50.0));
    desc.materials = vec![
        scenes::lambert(Vec3::splat(0.5)),
        scenes::lambert(Vec3::new(0.8, 0.4, 0.2)),
        radcache::scene::description::Material {
            emissive: radcache::color::Rgb::splat(4.0),
            ..scenes::lambert(Vec3::ZERO)
        },
    ];
    scenes::push_flat(&mut desc.mesh, &scenes::quad(0.0, 10.0, true), 0);
    let mut sphere = TriangleMesh::default();
    scenes::push_flat(&mut sphere, &scenes::icosphere(3), 1);
    let mut lamp = TriangleMesh::default();
    scenes::push_flat(&mut lamp, &scenes::quad(0.0, 0.5, false), 2);
    desc.meshes = vec![sphere, lamp];
    let place = |mesh, s: Vec3, r: Quat, t: Vec3| MeshInstance {
        mesh,
        world_from_object: Affine3A::from_scale_rotation_translation(s, r, t),
    };
    desc.instances = vec![
        place(0, Vec3::ONE, Quat::IDENTITY, Vec3::new(-3.0, 1.0, 0.0)),
        place(
            0,
            Vec3::new(2.0, 0.5, 1.0),
            Quat::from_rotation_y(0.7),
            Vec3::new(0.0, 1.0, 0.0),
        ),
        // Mirroring: negative determinant.
        place(
            0,
            Vec3::new(-1.0, 1.5, 0.8),
            Quat::from_rotation_z(0.3),
            Vec3::new(3.0, 1.5, -1.0),
        ),
        place(1, Vec3::ONE, Quat::IDENTITY, Vec3::new(-2.0, 4.0, 0.0)),
        place(
            1,
            Vec3::new(1.0, -1.0, 1.0),
            Quat::IDENTITY,
            Vec3::new(2.0, 4.0, 0.0),
        ),
    ];
    desc
}

fn build(instancing: Instancing) -> Scene {
    Scene::from_description_with(
        std::path::Path::new("shared.gltf"),
        shared_description(),
        None,
        instancing,
    )
}

/// Rays from random points around the scene toward random points inside it.
fn random_rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Pcg32::new(seed, 1);
    let mut point = |r: f32| {
        Vec3::new(
            rng.next_f32() - 0.5,
            rng.next_f32() * 0.5,
            rng.next_f32() - 0.5,
        ) * 2.0
            * r
    };
    (0..n)
        .map(|_| {
            let from = point(12.0) + Vec3::Y * 2.0;
            let to = point(4.0);
            Ray::new(from, (to - from).normalize())
        })
        .collect()
}

#[test]
fn shared_meshes_answer_rays_like_their_world_space_copies() {
    let shared = build(Instancing::Always);
    let copied = build(Instancing::Never);
    assert_eq!(shared.instances.len(), 5);
    assert!(copied.instances.is_empty());
    assert_eq!(shared.triangle_count(), copied.triangle_count());
    assert_eq!(shared.lights.lights.len(), copied.lights.lights.len());
    // The copies' vertices are the placements' (ids in the same order).
    for id in (0..shared.triangle_count() as u32).step_by(7) {
        let (a, b) = (shared.world_triangle(id), copied.world_triangle(id));
        for k in 0..3 {
            // f32 transform of coordinates ≤ ~5: a few ulps.
            assert!(
                a[k].abs_diff_eq(b[k], 1e-5),
                "triangle {id}: {a:?} vs {b:?}"
            );
        }
    }
    let rays = random_rays(20_000, 7);
    let (mut hits, mut differ) = (0, 0);
    for ray in &rays {
        let (a, b) = (shared.intersect(ray), copied.intersect(ray));
        assert_eq!(shared.occluded(ray), copied.occluded(ray));
        // Occlusion agrees with the closest hit.
        assert_eq!(shared.occluded(ray), a.is_some());
        match (a, b) {
            (Some(a), Some(b)) => {
                hits += 1;
                if a.triangle != b.triangle {
                    // A ray through a shared edge may pick either neighbour
                    // after rounding: the hit point must still agree.
                    differ += 1;
                    assert!((a.p - b.p).length() < 1e-4, "{a:?} vs {b:?}");
                    continue;
                }
                assert_eq!(a.material, b.material);
                assert_eq!(
                    a.front_face, b.front_face,
                    "side of triangle {}",
                    a.triangle
                );
                // Relative t: the object-space ray carries a few ulps of transform error.
                assert!(
                    (a.t - b.t).abs() <= 1e-5 * a.t.max(1.0),
                    "t {} vs {}",
                    a.t,
                    b.t
                );
                assert!(a.ng.abs_diff_eq(b.ng, 1e-4), "ng {} vs {}", a.ng, b.ng);
                assert!(
                    a.shading.n.abs_diff_eq(b.shading.n, 1e-3),
                    "ns {} vs {}",
                    a.shading.n,
                    b.shading.n
                );
            }
            (None, None) => {}
            (a, b) => panic!("one scene hit, the other missed: {a:?} / {b:?}"),
        }
    }
    assert!(
        hits > rays.len() / 4,
        "the test rays must mostly hit ({hits})"
    );
    // Edge ties are rare: a handful per 20,000 rays.
    assert!(
        differ * 1000 < hits,
        "{differ} of {hits} hits on different triangles"
    );
}

#[test]
fn normals_point_out_of_closed_meshes_under_any_placement() {
    let scene = build(Instancing::Always);
    // Rays from far outside toward each sphere's centre hit its outside.
    for (i, inst) in scene.instances.iter().enumerate().take(3) {
        let centre = inst.world_from_object.transform_point3(Vec3::ZERO);
        let mut rng = Pcg32::new(11, i as u64);
        for _ in 0..500 {
            let dir = loop {
                let v = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
                if v.length_squared() > 0.01 && v.length_squared() <= 1.0 && v.y < 0.5 {
                    break v.normalize();
                }
            };
            let ray = Ray::new(centre - 30.0 * dir, dir);
            let hit = scene.intersect(&ray).expect("the sphere is in the way");
            if hit.material != 1 {
                continue; // another sphere or the floor in front
            }
            assert!(hit.front_face, "placement {i}: hit the inside");
            assert!(
                hit.ng.dot(hit.p - centre) > 0.0,
                "placement {i}: ng points in"
            );
            assert!(hit.shading.n.dot(hit.ng) > 0.5, "placement {i}: ns off ng");
        }
    }
}

#[test]
fn emissive_placements_are_lights_with_their_world_area() {
    let scene = build(Instancing::Always);
    // Two lamp placements of a 1 × 1 quad (2 triangles each), one mirrored:
    // 4 triangle lights, each of area 0.5.
    let lights: Vec<_> = scene
        .lights
        .lights
        .iter()
        .filter_map(|l| match l {
            radcache::scene::lights::Light::Triangle(t) => Some(t),
            _ => None,
        })
        .collect();
    assert_eq!(lights.len(), 4);
    for t in lights {
        assert!((t.area - 0.5).abs() < 1e-5, "area {}", t.area);
        // The mirrored placement (y → −y) turns the emitting side up.
        let up = scene.instance_of_triangle(t.triangle) == 4;
        let want = if up { Vec3::Y } else { -Vec3::Y };
        assert!(t.n.abs_diff_eq(want, 1e-5), "light normal {}", t.n);
        assert!(scene.lights.triangle_light(t.triangle).is_some());
    }
}

/// Every triangle of `scene` at the hand-computed world vertices (f32
/// transforms of coordinates ≤ 10: a few ulps, 1e-5).
fn assert_world_triangles(scene: &Scene, expect: &[[Vec3; 3]], label: &str) {
    for (id, want) in expect.iter().enumerate() {
        let got = scene.world_triangle(id as u32);
        for k in 0..3 {
            assert!(
                got[k].abs_diff_eq(want[k], 1e-5),
                "{label} triangle {id}: {got:?}, want {want:?}"
            );
        }
    }
}

fn load_text(
    name: &str,
    (text, bin): &(String, Vec<u8>),
    instancing: Instancing,
) -> Result<Scene, String> {
    let dir = support::cli::temp_dir(name.trim_end_matches(".gltf"));
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    std::fs::write(dir.join("inst.bin"), bin).unwrap();
    scene::load(
        &path,
        &SceneOptions {
            instancing,
            ..SceneOptions::default()
        },
        None,
    )
    .map_err(|e| e.to_string())
}

#[test]
fn gltf_shared_meshes_and_gpu_instancing_follow_the_spec() {
    for required in [false, true] {
        let scene = load_text(
            "inst.gltf",
            &scenes::gpu_instancing_gltf(required, 2),
            Instancing::Always,
        )
        .unwrap_or_else(|e| panic!("required = {required}: {e}"));
        // Stored once, placed four times (two nodes, two GPU instances).
        assert_eq!(scene.meshes.len(), 1);
        assert_eq!(scene.mesh.indices.len(), 0);
        assert_eq!(scene.instances.len(), 4);
        assert_eq!(scene.triangle_count(), 4);
        // By hand: node 1 mirrors x then moves to z = −2 (winding reversed to
        // keep the front face); GPU copy k is node(T = (0,1,0)) · T_k · R_z(90°) · S_k.
        let expect = [
            [Vec3::ZERO, Vec3::X, Vec3::Y],
            [
                Vec3::new(0.0, 0.0, -2.0),
                Vec3::new(0.0, 1.0, -2.0),
                Vec3::new(-1.0, 0.0, -2.0),
            ],
            // S = 1, R_z(90°): x → y, y → −x; then + (0, 0, −5) + (0, 1, 0).
            [
                Vec3::new(0.0, 1.0, -5.0),
                Vec3::new(0.0, 2.0, -5.0),
                Vec3::new(-1.0, 1.0, -5.0),
            ],
            // S = (2, 3, 1): x·2 → y·2, y·3 → −x·3; then + (10, 0, −5) + (0, 1, 0).
            [
                Vec3::new(10.0, 1.0, -5.0),
                Vec3::new(10.0, 3.0, -5.0),
                Vec3::new(7.0, 1.0, -5.0),
            ],
        ];
        assert_world_triangles(&scene, &expect, "shared");
        // A ray down −Z through the mirrored copy sees its front (CCW from +Z after mirroring).
        let hit = scene
            .intersect(&Ray::new(Vec3::new(-0.2, 0.2, 1.0), -Vec3::Z))
            .expect("hits the mirrored copy");
        assert_eq!(hit.triangle, 1);
        assert!(
            hit.front_face && hit.ng.abs_diff_eq(Vec3::Z, 1e-6),
            "{hit:?}"
        );
        // Copied instead, the same four triangles.
        let flat = load_text(
            "inst.gltf",
            &scenes::gpu_instancing_gltf(required, 2),
            Instancing::Never,
        )
        .unwrap();
        assert!(flat.instances.is_empty());
        assert_world_triangles(&flat, &expect, "flattened");
    }
}

#[test]
fn malformed_gpu_instancing_is_an_error_naming_the_file() {
    let text = scenes::gpu_instancing_gltf(false, 1); // ROTATION has 1 element, the others 2
    let err = match load_text("bad_inst.gltf", &text, Instancing::Auto) {
        Ok(_) => panic!("mismatched instance attribute counts loaded"),
        Err(e) => e,
    };
    assert!(
        err.contains("bad_inst.gltf") && err.contains("EXT_mesh_gpu_instancing"),
        "{err}"
    );
    let (json, bin) = scenes::gpu_instancing_gltf(false, 2);
    let text = (json.replace(r#""ROTATION": 2"#, r#""ROTATION": 9"#), bin);
    let err = load_text("bad_inst2.gltf", &text, Instancing::Auto)
        .err()
        .expect("bad accessor index");
    assert!(
        err.contains("bad_inst2.gltf") && err.contains("accessor 9"),
        "{err}"
    );
}

#[test]
fn the_bvh_answers_alike_whatever_the_thread_count() {
    // 1.3 M triangles: above obvhs' parallel PLOC thresholds and above
    // accel.rs' piece size, so both parallel paths run.
    let dir = support::cli::temp_dir("instancing_threads");
    let path =
        radcache::commands::bench_scaling::write_scene(&dir, "big", 1, (640, 1024), 2.0).unwrap();
    let load = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| scene::load(&path, &SceneOptions::default(), None).unwrap())
    };
    let (one, two) = (load(1), load(2));
    assert!(one.triangle_count() > 1 << 20);
    let mut rng = Pcg32::new(3, 3);
    for _ in 0..20_000 {
        let to = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
        let from = Vec3::new(rng.next_f32() - 0.5, 1.0, rng.next_f32() - 0.5) * 20.0;
        let ray = Ray::new(from, (to - from).normalize());
        let (a, b) = (one.intersect(&ray), two.intersect(&ray));
        assert_eq!(
            a.map(|h| (h.triangle, h.t.to_bits())),
            b.map(|h| (h.triangle, h.t.to_bits()))
        );
    }
}

#[test]
fn copying_beyond_the_limit_is_refused_before_any_allocation() {
    // 257 placements of a 1,046,528-triangle sphere: 2.7e8 placed triangles,
    // above `scene::MAX_FLATTENED_TRIANGLES`, from a 25 MB file.
    let dir = support::cli::temp_dir("instancing_limit");
    let path = radcache::commands::bench_scaling::write_scene(&dir, "many", 257, (512, 1024), 0.5)
        .unwrap();
    let err = match scene::load(
        &path,
        &SceneOptions {
            instancing: Instancing::Never,
            ..SceneOptions::default()
        },
        None,
    ) {
        Ok(_) => panic!("copied 2.7e8 triangles"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("many.gltf") && err.contains("--instancing"),
        "{err}"
    );
    const _: () = assert!(257 * 1_046_528 > scene::MAX_FLATTENED_TRIANGLES);
}
