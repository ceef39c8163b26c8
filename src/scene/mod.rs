//! Scenes: loaders (glTF 2.0) produce a [`description::SceneDescription`]; the
//! renderer-ready [`Scene`] adds the acceleration structure, the lights and the
//! scene bounds, and answers ray queries with full [`SurfaceHit`]s.

pub mod animation;
pub mod camera;
pub mod description;
pub mod error;
pub mod fingerprint;
pub mod gltf;
mod gltf_features;
pub mod lighting;
pub mod lights;
pub mod material;
pub mod normal_map;
pub mod texture;
pub mod toml_scene;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{Affine3A, Mat3, Mat3A, Vec2, Vec3, Vec3A, Vec4};

use crate::accel::{Accel, InstanceRef, MeshRef};
use crate::color::Rgb;
use crate::geometry::{Ray, SurfaceHit};
use crate::math::Frame;
use crate::scene::camera::PerspectiveCamera;
use crate::scene::lights::{EmitterTriangle, Environment, LightSet};

use animation::AnimationSelection;
use description::{AnimationInfo, Camera, LoadStats, Material, SceneDescription, TriangleMesh};
use error::SceneError;
use texture::Texture;

/// Radiance of the default environment of a scene without any light.
pub const DEFAULT_ENVIRONMENT_RADIANCE: f32 = 1.0;

/// Where the BRDF library and the data folder are (the global `--brdfs` /
/// `--data`); `None` falls back to the environment, then the defaults of
/// [`crate::brdf::library`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LibraryLocation {
    pub brdfs: Option<PathBuf>,
    pub data: Option<PathBuf>,
}

/// How to load a scene.
#[derive(Clone, Debug, Default)]
pub struct SceneOptions {
    /// Allow glTF buffer/image URIs outside the scene file's folder.
    pub allow_external_uris: bool,
    /// BRDF library used by material bindings.
    pub library: LibraryLocation,
    /// Also attach the bound entries' HSH tables (read, or baked and saved
    /// when absent or stale); the radiance cache needs them.
    pub load_tables: bool,
    /// Time in seconds at which glTF node animations are evaluated (§3.11).
    pub time: f32,
    /// Which glTF animations apply.
    pub animation: AnimationSelection,
    /// Shared meshes: kept shared or copied.
    pub instancing: Instancing,
}

/// Whether meshes that several nodes share stay shared (a two-level BVH,
/// `accel.rs`) or are copied into the world mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Instancing {
    /// Copy when every placement together has at most [`FLATTEN_LIMIT`]
    /// triangles (one level traces as fast there, and the copies are small:
    /// docs/results.md §3.8).
    #[default]
    Auto,
    /// Keep every shared mesh shared.
    Always,
    /// Copy every placement into the world mesh.
    Never,
}

/// [`Instancing::Auto`]'s bound on the triangles of all placements together.
pub const FLATTEN_LIMIT: usize = 1 << 20;

/// `--instancing off` refuses to copy more placed triangles than this (≈ 16 GB
/// of world-space copies): a small file can place a mesh millions of times.
pub const MAX_FLATTENED_TRIANGLES: usize = 1 << 28;

/// A placement of a shared mesh, with what shading needs of its transform.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    /// Index into [`Scene::meshes`].
    pub mesh: u32,
    pub world_from_object: Affine3A,
    /// Cofactor of the linear part times sign(det): normals to world space
    /// (the inverse transpose up to a positive factor), keeping the
    /// counter-clockwise face normal on the front side under mirroring.
    pub normal_matrix: Mat3A,
    /// Id of the placement's first triangle (`accel.rs` module doc).
    pub first_triangle: u32,
}

/// What [`Scene::memory`] reports.
#[derive(Clone, Copy, Debug)]
pub struct SceneMemory {
    pub geometry: usize,
    pub bvh: usize,
    pub textures: usize,
    /// Triangles stored (a shared mesh once).
    pub stored_triangles: usize,
}

/// A scene ready to render.
pub struct Scene {
    pub path: PathBuf,
    /// World-space triangles (ids 0..n).
    pub mesh: TriangleMesh,
    /// Shared meshes in object space.
    pub meshes: Vec<TriangleMesh>,
    /// Placements of [`Scene::meshes`].
    pub instances: Vec<Instance>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub cameras: Vec<Camera>,
    pub lights: LightSet,
    pub accel: Accel,
    /// Bounding sphere of the geometry.
    pub center: Vec3,
    pub radius: f32,
    pub load_stats: LoadStats,
    /// Seconds spent building the BVH.
    pub bvh_seconds: f64,
    /// True when the default uniform environment was added (`lighting` module).
    pub default_environment: bool,
    /// What lights the scene (the line a render prints).
    pub lighting: lighting::Lighting,
    /// The file's features radcache does not render as meant (a warning each).
    pub unsupported: Vec<String>,
    /// Camera used when none is asked for (a scene `.toml`'s `camera`).
    pub default_camera: Option<usize>,
    /// The glTF file's animations.
    pub animation: AnimationInfo,
}

/// Load a scene file (`.gltf` / `.glb`, or a `.toml` render description
/// naming a glTF file) and prepare it for rendering; materials bound to BRDF
/// library entries (glTF extras `"radcache_brdf"`, the `.toml`'s
/// `[materials]`) get their library BRDF. `environment` (a black one for
/// none) replaces a `.toml` environment and the default one; without any,
/// the policy of [`lighting`] decides whether the scene gets a uniform
/// environment of radiance [`DEFAULT_ENVIRONMENT_RADIANCE`].
pub fn load(
    path: &Path,
    options: &SceneOptions,
    environment: Option<Environment>,
) -> Result<Scene, SceneError> {
    let extension = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
    };
    // A render description names the glTF file.
    let render = match extension(path).as_deref() {
        Some("toml") => {
            let data_dir = crate::brdf::library::resolve_data_dir(options.library.data.as_deref());
            Some(toml_scene::read(path, &data_dir)?)
        }
        Some("gltf") | Some("glb") => None,
        _ => {
            return Err(SceneError::Invalid {
                path: path.to_path_buf(),
                message: "unsupported scene file type (expected .gltf, .glb or .toml)".into(),
            })
        }
    };
    let gltf_path = render.as_ref().map_or(path, |r| r.gltf.as_path());
    if !matches!(extension(gltf_path).as_deref(), Some("gltf") | Some("glb")) {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "`gltf` = {}: expected a .gltf or .glb file",
                gltf_path.display()
            ),
        });
    }
    let mut desc = gltf::load_gltf(
        gltf_path,
        &gltf::LoadOptions {
            allow_external_uris: options.allow_external_uris,
            time: options.time,
            animation: options.animation.clone(),
        },
    )
    .map_err(|error| match error {
        // A glTF file a render description names but that cannot be read:
        // say which description names it.
        SceneError::Read { path: gltf, cause } if render.is_some() => SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!("`gltf` = {}: cannot read the file: {cause}", gltf.display()),
        },
        error => error,
    })?;
    // Extra lights, then library bindings.
    let toml_environment = render
        .as_ref()
        .and_then(|r| toml_scene::add_lights(&mut desc, &r.lights));
    bind_materials(path, &mut desc, render.as_ref(), options)?;
    if desc.stats.triangles > u32::MAX as usize {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "{} triangles with every instance counted: more than 2³² − 1",
                desc.stats.triangles
            ),
        });
    }
    let placed = desc.stats.triangles.saturating_sub(desc.mesh.indices.len());
    if options.instancing == Instancing::Never && placed > MAX_FLATTENED_TRIANGLES {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "--instancing off would copy {placed} placed triangles into world space \
                 (more than {MAX_FLATTENED_TRIANGLES}); use --instancing auto or on"
            ),
        });
    }
    if desc.mesh.indices.is_empty() && desc.instances.is_empty() {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: "scene has no triangles to render".into(),
        });
    }
    let default_camera = render.as_ref().and_then(|r| r.camera);
    if let Some(i) = default_camera.filter(|&i| i >= desc.cameras.len()) {
        return Err(SceneError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "`camera` = {i}: the glTF has {} perspective camera(s)",
                desc.cameras.len()
            ),
        });
    }
    let environment = environment.or(toml_environment);
    let mut scene = Scene::from_description_with(path, desc, environment, options.instancing);
    scene.default_camera = default_camera;
    Ok(scene)
}

/// Resolves the library bindings of the materials: glTF extras first, then
/// the `.toml`'s `[materials]` (which wins). Opens the library only when a
/// binding exists; an unknown entry is an error naming `path` and the entry.
fn bind_materials(
    path: &Path,
    desc: &mut SceneDescription,
    render: Option<&toml_scene::RenderDescription>,
    options: &SceneOptions,
) -> Result<(), SceneError> {
    use crate::brdf::library::{resolve_data_dir, resolve_library_dir, Library};
    let mut bindings: Vec<(usize, String)> = desc
        .materials
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.brdf_override.clone().map(|n| (i, n)))
        .collect();
    if let Some(r) = render {
        for (key, entry) in &r.materials {
            for i in toml_scene::material_indices(path, &desc.materials, key)? {
                bindings.retain(|(j, _)| *j != i);
                bindings.push((i, entry.clone()));
            }
        }
    }
    if bindings.is_empty() {
        return Ok(());
    }
    let invalid = |message: String| SceneError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let library = Library::open(
        &resolve_library_dir(options.library.brdfs.as_deref()),
        &resolve_data_dir(options.library.data.as_deref()),
    )
    .map_err(|e| invalid(format!("BRDF library: {e}")))?;
    let mut tables = std::collections::HashMap::new();
    for (i, name) in bindings {
        let material = &mut desc.materials[i];
        let context = |e: crate::brdf::library::LibraryError| {
            invalid(format!(
                "material {i} {:?} is bound to BRDF library entry `{name}`: {e}",
                material.name
            ))
        };
        let entry = library.entry(&name).map_err(context)?;
        let brdf = entry.brdf().map_err(context)?;
        if options.load_tables && !tables.contains_key(&name) {
            let (table, _) = library.table(entry).map_err(context)?;
            let cacheable = entry.is_cacheable(&table);
            tables.insert(name.clone(), cacheable.then_some(table));
        }
        material.bound_brdf = Some(brdf);
        material.bound_table = tables.get(&name).cloned().flatten();
        material.bound_name = Some(name);
    }
    Ok(())
}

impl Scene {
    /// Build the acceleration structure and lights for a loaded description.
    pub fn from_description(
        path: &Path,
        desc: SceneDescription,
        environment: Option<Environment>,
    ) -> Scene {
        Scene::from_description_with(path, desc, environment, Instancing::Auto)
    }

    /// [`Scene::from_description`] with a choice of [`Instancing`].
    pub fn from_description_with(
        path: &Path,
        desc: SceneDescription,
        environment: Option<Environment>,
        instancing: Instancing,
    ) -> Scene {
        let SceneDescription {
            mut mesh,
            mut meshes,
            mut instances,
            materials,
            textures,
            lights: punctual,
            cameras,
            stats,
            animation,
            unsupported,
        } = desc;
        let placed: usize = instances
            .iter()
            .map(|i| meshes[i.mesh as usize].indices.len())
            .sum();
        let flatten = match instancing {
            Instancing::Auto => placed <= FLATTEN_LIMIT,
            Instancing::Always => false,
            Instancing::Never => true,
        };
        if flatten {
            for i in instances.drain(..) {
                append_transformed(&mut mesh, &meshes[i.mesh as usize], &i.world_from_object);
            }
            meshes.clear();
        }
        let mut first = mesh.indices.len() as u32;
        let instances: Vec<Instance> = instances
            .into_iter()
            .map(|i| {
                let placed = Instance {
                    mesh: i.mesh,
                    world_from_object: i.world_from_object,
                    normal_matrix: Mat3A::from(normal_matrix(i.world_from_object.matrix3.into())),
                    first_triangle: first,
                };
                first += meshes[i.mesh as usize].indices.len() as u32;
                placed
            })
            .collect();
        let start = Instant::now();
        let accel = build_accel(&mesh, &meshes, &instances);
        let bvh_seconds = start.elapsed().as_secs_f64();

        let bounds = |m: &TriangleMesh, xf: &Affine3A| {
            m.positions.iter().fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), p| {
                    let p = xf.transform_point3(*p);
                    (lo.min(p), hi.max(p))
                },
            )
        };
        let (lo, hi) = instances
            .iter()
            .fold(bounds(&mesh, &Affine3A::IDENTITY), |(lo, hi), i| {
                let (a, b) = bounds(&meshes[i.mesh as usize], &i.world_from_object);
                (lo.min(a), hi.max(b))
            });
        let (center, radius) = if lo.x <= hi.x {
            (0.5 * (lo + hi), 0.5 * (hi - lo).length())
        } else {
            (Vec3::ZERO, 1.0)
        };

        let emitters = emitter_triangles(&mesh, &meshes, &instances, &materials);
        let emitting: std::collections::BTreeSet<u32> =
            emitters.iter().map(|e| e.material).collect();
        let bright_emitter = emitting
            .iter()
            .any(|&k| materials[k as usize].emissive.max_element() > 1.0);
        let given = environment.is_some();
        let mut lights = LightSet::new(
            emitters,
            &materials,
            &textures,
            &punctual,
            environment,
            radius,
        );
        let default_environment = !given
            && !lighting::lights_suffice(
                punctual.len(),
                bright_emitter,
                lights.power().triangles,
                || surface_area(&mesh, &meshes, &instances),
            );
        if default_environment {
            lights.add_environment(
                Environment::Uniform(Rgb::splat(DEFAULT_ENVIRONMENT_RADIANCE)),
                radius,
            );
        }
        let lighting = lighting::Lighting::new(
            &lights,
            emitting.len(),
            bright_emitter,
            if given {
                lighting::EnvironmentSource::Given
            } else if default_environment {
                lighting::EnvironmentSource::Default
            } else {
                lighting::EnvironmentSource::None
            },
        );
        Scene {
            path: path.to_path_buf(),
            mesh,
            meshes,
            instances,
            materials,
            textures,
            cameras,
            lights,
            accel,
            center,
            radius,
            load_stats: stats,
            bvh_seconds,
            default_environment,
            lighting,
            unsupported,
            default_camera: None,
            animation,
        }
    }

    /// The render camera: glTF camera `index` (default: [`Scene::default_camera`],
    /// else the first), or a camera framing the scene bounds when the scene has none.
    pub fn camera(
        &self,
        index: Option<usize>,
        width: usize,
        height: usize,
    ) -> Result<PerspectiveCamera, SceneError> {
        match (index.or(self.default_camera), self.cameras.first()) {
            (None, None) => Ok(PerspectiveCamera::framing(
                self.center,
                self.radius,
                width,
                height,
            )),
            (None, Some(c)) => Ok(PerspectiveCamera::new(c, width, height)),
            (Some(i), _) => match self.cameras.get(i) {
                Some(c) => Ok(PerspectiveCamera::new(c, width, height)),
                None => Err(SceneError::Invalid {
                    path: self.path.clone(),
                    message: format!(
                        "--camera {i}: the scene has {} perspective camera(s)",
                        self.cameras.len()
                    ),
                }),
            },
        }
    }

    /// Bytes held by the scene's geometry (the world mesh and the shared
    /// meshes: positions, normals, UVs, indices, material ids; placements),
    /// its BVHs and its textures.
    pub fn memory(&self) -> SceneMemory {
        let mesh_bytes = |m: &TriangleMesh| {
            m.positions.len() * std::mem::size_of::<Vec3>()
                + m.normals.len() * std::mem::size_of::<Vec3>()
                + m.uvs.len() * std::mem::size_of::<Vec2>()
                + m.indices.len() * std::mem::size_of::<[u32; 3]>()
                + m.material.len() * std::mem::size_of::<u32>()
        };
        SceneMemory {
            geometry: mesh_bytes(&self.mesh)
                + self.meshes.iter().map(mesh_bytes).sum::<usize>()
                + self.instances.len() * std::mem::size_of::<Instance>(),
            bvh: self.accel.bytes(),
            textures: self
                .textures
                .iter()
                .map(|t| t.texels.len() * std::mem::size_of::<glam::Vec4>())
                .sum(),
            stored_triangles: self.mesh.indices.len()
                + self.meshes.iter().map(|m| m.indices.len()).sum::<usize>(),
        }
    }

    /// A fresh build of this scene's acceleration structure (benchmarks).
    pub fn rebuild_accel(&self) -> Accel {
        build_accel(&self.mesh, &self.meshes, &self.instances)
    }

    /// Total triangles, every placement counted (ids are 0..this).
    pub fn triangle_count(&self) -> usize {
        self.accel.len()
    }

    /// The mesh, its placement (`None`: the world mesh) and the local index
    /// of triangle `id`.
    #[inline]
    fn locate(&self, id: u32, instance: u32) -> (&TriangleMesh, Option<&Instance>, usize) {
        match self.instances.get(instance as usize) {
            Some(i) => (
                &self.meshes[i.mesh as usize],
                Some(i),
                (id - i.first_triangle) as usize,
            ),
            None => (&self.mesh, None, id as usize),
        }
    }

    /// The placement that triangle `id` belongs to ([`crate::accel::WORLD`] for the world mesh).
    pub fn instance_of_triangle(&self, id: u32) -> u32 {
        if (id as usize) < self.mesh.indices.len() {
            return crate::accel::WORLD;
        }
        // Placements are in increasing `first_triangle` order.
        (self.instances.partition_point(|i| i.first_triangle <= id) - 1) as u32
    }

    /// World-space vertices of triangle `id` (counter-clockwise = front).
    pub fn world_triangle(&self, id: u32) -> [Vec3; 3] {
        let (mesh, inst, local) = self.locate(id, self.instance_of_triangle(id));
        let p = mesh.indices[local].map(|k| mesh.positions[k as usize]);
        match inst {
            None => p,
            Some(i) => {
                let [a, b, c] = p.map(|v| i.world_from_object.transform_point3(v));
                // A mirroring placement reverses the winding (gltf.rs module doc).
                if i.normal_matrix.determinant() < 0.0 {
                    [a, c, b]
                } else {
                    [a, b, c]
                }
            }
        }
    }

    /// Closest surface hit along `ray`.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let h = self.accel.intersect(ray)?;
        let (mesh, inst, local) = self.locate(h.triangle, h.instance);
        let idx = mesh.indices[local];
        let (i0, i1, i2) = (idx[0] as usize, idx[1] as usize, idx[2] as usize);
        let b0 = 1.0 - h.b1 - h.b2;
        let (p0, p1, p2) = (mesh.positions[i0], mesh.positions[i1], mesh.positions[i2]);
        let p = p0 * b0 + p1 * h.b1 + p2 * h.b2;
        let ns = mesh.normals[i0] * b0 + mesh.normals[i1] * h.b1 + mesh.normals[i2] * h.b2;
        let uv = mesh.uvs[i0] * b0 + mesh.uvs[i1] * h.b1 + mesh.uvs[i2] * h.b2;
        let color = if mesh.colors.is_empty() {
            Vec3::ONE
        } else {
            mesh.colors[i0] * b0 + mesh.colors[i1] * h.b1 + mesh.colors[i2] * h.b2
        };
        let (p, ng, ns, edge) = match inst {
            None => {
                let ng = (p1 - p0).cross(p2 - p0).normalize();
                (p, ng, ns, p1 - p0)
            }
            // Object space to world: points by the placement, normals by its
            // normal matrix (`Instance::normal_matrix`).
            Some(i) => {
                let n = Vec3::from(i.normal_matrix * Vec3A::from((p1 - p0).cross(p2 - p0)));
                (
                    i.world_from_object.transform_point3(p),
                    n.normalize(),
                    Vec3::from(i.normal_matrix * Vec3A::from(ns)),
                    i.world_from_object.transform_vector3(p1 - p0),
                )
            }
        };
        let ns = ns.try_normalize().unwrap_or(ng);
        let material = mesh.material[local];
        let mut shading = Frame::from_normal_tangent(ns, edge);
        if !mesh.tangents.is_empty() {
            let hit = (local, material, h.b1, h.b2);
            if let Some(mapped) = self.mapped_frame(mesh, inst, hit, ns, ng, uv, ray) {
                shading = mapped;
            }
        }
        Some(SurfaceHit {
            p,
            ng,
            shading,
            uv,
            color,
            t: h.t,
            triangle: h.triangle,
            material,
            front_face: ray.dir.dot(ng) < 0.0,
        })
    }

    /// The normal-mapped shading frame of a hit on triangle `local` of `mesh`
    /// (`normal_map` module doc), if its material has a normal map and the
    /// triangle a tangent frame.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn mapped_frame(
        &self,
        mesh: &TriangleMesh,
        inst: Option<&Instance>,
        (local, material, b1, b2): (usize, u32, f32, f32),
        ns: Vec3,
        ng: Vec3,
        uv: Vec2,
        ray: &Ray,
    ) -> Option<Frame> {
        let m = &self.materials[material as usize];
        let texture = m.normal_texture.as_ref()?;
        let [t0, t1, t2] = mesh.tangents[local];
        let mut tangent = (t0 * (1.0 - b1 - b2) + t1 * b1 + t2 * b2).truncate();
        let mut w = if t0.w < 0.0 { -1.0 } else { 1.0 };
        if let Some(i) = inst {
            tangent = i.world_from_object.transform_vector3(tangent);
            if i.normal_matrix.determinant() < 0.0 {
                w = -w;
            }
        }
        let texel = texture.sample(&self.textures, uv).truncate();
        let n = normal_map::mapped_normal(ns, tangent, w, texel, m.normal_scale)?;
        let n = normal_map::corrected(n, ns, ng, -ray.dir);
        Some(Frame::from_normal_tangent(n, tangent))
    }

    /// True if anything blocks `ray` before its `tmax`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }
}

/// Cofactor of `linear` times sign(det): the normal matrix (the inverse
/// transpose up to a positive factor), defined for singular matrices too.
/// The acceleration structure over a world mesh and placements.
fn build_accel(mesh: &TriangleMesh, meshes: &[TriangleMesh], instances: &[Instance]) -> Accel {
    let object: Vec<MeshRef> = meshes.iter().map(mesh_ref).collect();
    let placements: Vec<InstanceRef> = instances
        .iter()
        .map(|i| InstanceRef {
            mesh: i.mesh,
            world_from_object: i.world_from_object,
        })
        .collect();
    Accel::build_instanced(mesh_ref(mesh), &object, &placements).0
}

fn mesh_ref(m: &TriangleMesh) -> MeshRef<'_> {
    MeshRef {
        positions: &m.positions,
        indices: &m.indices,
    }
}

pub(crate) fn normal_matrix(linear: Mat3) -> Mat3 {
    let cofactor = Mat3::from_cols(
        linear.y_axis.cross(linear.z_axis),
        linear.z_axis.cross(linear.x_axis),
        linear.x_axis.cross(linear.y_axis),
    );
    cofactor * linear.determinant().signum()
}

/// Append `object` placed by `world` to the world mesh: the computation the
/// glTF loader does for a mesh used once (positions by `world`, normals by its
/// normal matrix, winding reversed under mirroring).
fn append_transformed(mesh: &mut TriangleMesh, object: &TriangleMesh, world: &Affine3A) {
    let linear = Mat3::from(world.matrix3);
    let normals = normal_matrix(linear);
    let flip = linear.determinant() < 0.0;
    let base = mesh.positions.len() as u32;
    mesh.positions
        .extend(object.positions.iter().map(|&p| world.transform_point3(p)));
    mesh.normals.extend(
        object
            .normals
            .iter()
            .map(|&n| (normals * n).normalize_or_zero()),
    );
    mesh.uvs.extend_from_slice(&object.uvs);
    if !object.colors.is_empty() {
        mesh.colors.resize(base as usize, Vec3::ONE);
        mesh.colors.extend_from_slice(&object.colors);
    } else if !mesh.colors.is_empty() {
        mesh.colors.resize(mesh.positions.len(), Vec3::ONE);
    }
    mesh.indices.extend(object.indices.iter().map(|&[a, b, c]| {
        let t = [base + a, base + b, base + c];
        if flip {
            [t[0], t[2], t[1]]
        } else {
            t
        }
    }));
    mesh.material.extend_from_slice(&object.material);
    // Corner tangents: by the linear part, w flipped by a mirror (gltf.rs).
    let added = object.indices.len();
    if !object.tangents.is_empty() {
        mesh.tangents
            .resize(mesh.indices.len() - added, [Vec4::ZERO; 3]);
        let to_world = |t: Vec4| {
            let xyz = (linear * t.truncate()).normalize_or_zero();
            xyz.extend(if flip { -t.w } else { t.w })
        };
        mesh.tangents
            .extend(object.tangents.iter().map(|&[a, b, c]| {
                let t = [a, b, c].map(to_world);
                if flip {
                    [t[0], t[2], t[1]]
                } else {
                    t
                }
            }));
    } else if !mesh.tangents.is_empty() {
        mesh.tangents.resize(mesh.indices.len(), [Vec4::ZERO; 3]);
    }
}

/// World-space triangles whose material emits, with their ids.
/// One-sided area of every triangle in world space, instances counted.
fn surface_area(mesh: &TriangleMesh, meshes: &[TriangleMesh], instances: &[Instance]) -> f32 {
    let area = |m: &TriangleMesh, xf: &Affine3A| -> f64 {
        m.indices
            .iter()
            .map(|idx| {
                let [a, b, c] = idx.map(|k| xf.transform_point3(m.positions[k as usize]));
                0.5 * f64::from((b - a).cross(c - a).length())
            })
            .sum()
    };
    let placed: f64 = instances
        .iter()
        .map(|i| area(&meshes[i.mesh as usize], &i.world_from_object))
        .sum();
    (area(mesh, &Affine3A::IDENTITY) + placed) as f32
}

fn emitter_triangles(
    mesh: &TriangleMesh,
    meshes: &[TriangleMesh],
    instances: &[Instance],
    materials: &[Material],
) -> Vec<EmitterTriangle> {
    let emits = |k: u32| materials[k as usize].emissive.max_element() > 0.0;
    let mut out = Vec::new();
    let mut add = |m: &TriangleMesh, first: u32, place: Option<&Instance>| {
        for (t, idx) in m.indices.iter().enumerate() {
            if !emits(m.material[t]) {
                continue;
            }
            let mut p = idx.map(|k| m.positions[k as usize]);
            let mut uvs: [Vec2; 3] = idx.map(|k| m.uvs[k as usize]);
            if let Some(i) = place {
                p = p.map(|v| i.world_from_object.transform_point3(v));
                if i.normal_matrix.determinant() < 0.0 {
                    p.swap(1, 2);
                    uvs.swap(1, 2);
                }
            }
            out.push(EmitterTriangle {
                triangle: first + t as u32,
                vertices: p,
                uvs,
                material: m.material[t],
            });
        }
    };
    add(mesh, 0, None);
    for i in instances {
        add(&meshes[i.mesh as usize], i.first_triangle, Some(i));
    }
    out
}
