//! The BRDF library (`brdfs/`): every descriptor loads and its BRDF passes a
//! white-furnace and a reciprocity check (new entries are picked up
//! automatically); bad descriptors and data name the file; scene TOML
//! bindings reach the renderer; stale tables are refused and rebuilt; the
//! `radcache brdf` commands end to end.
//!
//! Measured and fitted entries read their data from the third-party data
//! folder (`tests/support/data.rs`); without it they are skipped with one
//! `SKIPPED` line per test (the analytic entries still run).

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{Vec2, Vec3};
use radcache::brdf::hsh_table::HshBrdfTable;
use radcache::brdf::library::{directional_albedo, Library, LibraryError, Model, TableStatus};
use radcache::brdf::AnyBrdf;
use radcache::scene::{self, LibraryLocation, SceneOptions};

use support::chi2::{direction, sidak, Chi2Test, HemisphereGrid};
use support::Pcg32;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The data folder's path, present or not: the libraries opened with it in
/// tests that read no data file (analytic entries only).
fn data_location() -> PathBuf {
    support::data::location()
}

fn library() -> Library {
    Library::open(&repo("brdfs"), &data_location()).expect("the repository's brdfs/ opens")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radcache-brdflib-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Whether the data folder is there for the test `test` (else its measured
/// entries skip, after one `SKIPPED` line).
fn have_data(test: &str) -> bool {
    support::data::data_dir(&format!("brdf_library::{test} (measured entries only)")).is_some()
}

/// The BRDF of an entry, or `None` (with a note) when its data file is absent
/// and so is the data folder (`have_data` false); with the data folder, any
/// error fails the test.
fn brdf_or_skip(entry: &radcache::brdf::library::Entry, have_data: bool) -> Option<AnyBrdf> {
    match entry.brdf() {
        Ok(b) => Some(b),
        Err(LibraryError::Data { data, problem, .. }) if !have_data && !data.exists() => {
            println!(
                "note: skipping {}: data file {} {problem}",
                entry.name(),
                data.display()
            );
            None
        }
        Err(e) => panic!("{}: {e}", entry.name()),
    }
}

/// Allowed white-furnace excess over 1 per model at `theta_deg`, beyond 4σ
/// of the estimate; `None` = not asserted there. Published properties, not
/// slack: Blinn–Phong's approximate (e+8)/(8π) normalisation gains up to
/// 7.5 % (src/brdf/blinn_phong.rs); the glTF Appendix B dielectric reflects up
/// to 1.10 at α = 0.2, θo = 80° (src/brdf/gltf_pbr.rs). Measured data and the
/// MERL fits are checked up to θo = 60° only: at grazing angles the fits
/// "reflect more than they receive" (src/brdf/measured/fits.rs; SGD
/// white-paint: 1.10 at 70°, 1.83 at 80°) and the RGL vinyl satin_rosaline
/// measures 1.11 at 80° (0.78 at 60°). Everything else: 1 %.
fn energy_tolerance(model: Model, theta_deg: f32) -> Option<f32> {
    match model {
        Model::Rgl | Model::Merl | Model::Sgd | Model::Abc if theta_deg > 60.0 => None,
        Model::BlinnPhong => Some(0.08),
        Model::GltfPbr => Some(0.10),
        _ => Some(0.01),
    }
}

/// The descriptor names of the list of models (`brdf_models!`) are
/// distinct and each parses to its own model.
#[test]
fn every_model_name_parses_to_its_model() {
    let names: std::collections::BTreeSet<&str> = Model::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(names.len(), Model::ALL.len(), "duplicate names");
    for &model in Model::ALL {
        let parsed: Model = toml::Value::String(model.name().to_string())
            .try_into()
            .unwrap_or_else(|e| panic!("{}: {e}", model.name()));
        assert_eq!(parsed, model);
    }
}

#[test]
fn every_entry_loads_conserves_energy_and_is_reciprocal() {
    let have_data = have_data("every_entry_loads_conserves_energy_and_is_reciprocal");
    let library = library();
    assert!(library.entries().len() >= 14, "starter library too small");
    let mut checked = 0;
    for entry in library.entries() {
        let Some(brdf) = brdf_or_skip(entry, have_data) else {
            continue;
        };
        assert_eq!(
            brdf.model(),
            entry.model(),
            "{}: the descriptor's model builds another variant",
            entry.name()
        );
        // White furnace: directional albedo ≤ 1 + tolerance (64² stratified samples).
        for theta_deg in [0.0f32, 30.0, 60.0, 80.0] {
            let (mean, sigma) = directional_albedo(&brdf, theta_deg.to_radians(), 64);
            for c in 0..3 {
                assert!(mean[c] >= 0.0 && mean[c].is_finite(), "{}", entry.name());
            }
            let Some(tolerance) = energy_tolerance(entry.model(), theta_deg) else {
                continue;
            };
            let bound = 1.0 + tolerance;
            for c in 0..3 {
                assert!(
                    mean[c] - 4.0 * sigma[c] <= bound,
                    "{}: albedo {} ± {} at θo = {theta_deg}° exceeds {bound}",
                    entry.name(),
                    mean,
                    sigma
                );
            }
        }
        // Reciprocity f(wo, wi) = f(wi, wo) on a fixed set of direction pairs.
        if entry.model().is_reciprocal() {
            for k in 0..64u32 {
                let dir = |a: u32, b: u32| {
                    let u = Vec2::new(
                        ((a * 7919 + b * 104729) % 1000) as f32 / 1000.0,
                        ((a * 6007 + b * 15485863) % 997) as f32 / 997.0,
                    );
                    let z = 0.05 + 0.95 * u.x;
                    let r = (1.0 - z * z).sqrt();
                    let phi = std::f32::consts::TAU * u.y;
                    Vec3::new(r * phi.cos(), r * phi.sin(), z)
                };
                let (wo, wi) = (dir(k, 1), dir(k, 2));
                let (a, b) = (brdf.eval(wo, wi), brdf.eval(wi, wo));
                // f32 evaluation along two operation orders: 1e-3 relative.
                let scale = a.max(b).max_element().max(1e-3);
                assert!(
                    (a - b).abs().max_element() <= 1e-3 * scale,
                    "{}: f(wo, wi) = {a} but f(wi, wo) = {b} (wo {wo}, wi {wi})",
                    entry.name()
                );
            }
        }
        checked += 1;
    }
    println!("{checked} of {} entries checked", library.entries().len());
}

/// The sampling battery over every entry: `sample` returns the `f` and `pdf`
/// that `eval` and `pdf` give for its direction, and its directions follow
/// `pdf` (chi-square through the shared harness of tests/common/chi2.rs).
#[test]
fn every_entry_samples_its_pdf() {
    let have_data = have_data("every_entry_samples_its_pdf");
    let library = library();
    let entries: Vec<_> = library
        .entries()
        .iter()
        .filter_map(|e| brdf_or_skip(e, have_data).map(|b| (e.name().to_string(), e.model(), b)))
        .collect();
    const THETA_O: [f64; 2] = [30.0, 65.0];
    let significance = sidak(0.01, entries.len() * THETA_O.len());
    let mut failures = Vec::new();
    for (k, (name, model, brdf)) in entries.iter().enumerate() {
        for (t, theta_deg) in THETA_O.iter().enumerate() {
            let wo = direction(theta_deg.to_radians(), 0.4);
            // eval/pdf/sample agreement: f32 evaluation of the same
            // expressions along another path, 1e-3 relative.
            let mut rng = Pcg32::new(11, k as u64);
            for _ in 0..256 {
                let u_lobe = rng.next_f32();
                let Some(s) = brdf.sample(wo, u_lobe, rng.next_vec2()) else {
                    continue;
                };
                let (f, pdf) = (brdf.eval(wo, s.wi), brdf.pdf(wo, s.wi));
                let f_ok =
                    (f - s.f).abs().max_element() <= 1e-3 * f.max(s.f).max_element().max(1e-4);
                let pdf_ok = (pdf - s.pdf).abs() <= 1e-3 * pdf.max(s.pdf).max(1e-4);
                if !(f_ok && pdf_ok) {
                    failures.push(format!(
                        "{name} θo={theta_deg}°: sample f {} pdf {} vs eval {f} pdf {pdf}",
                        s.f, s.pdf
                    ));
                    break;
                }
            }
            // Chi-square: 2·10⁵ draws on 32 × 64 cells (a 5 % pdf error in
            // the lobe cells of the sharpest entries is well resolved). RGL
            // pdfs cost 2–20 s of quadrature per test here; the RGL sampler is
            // chi-square tested on the same files in tests/brdf_measured.rs.
            if *model == Model::Rgl {
                continue;
            }
            let test = Chi2Test {
                grid: HemisphereGrid {
                    theta_bins: 32,
                    phi_bins: 64,
                },
                samples: 200_000,
                seed: 1000 + 8 * k as u64 + t as u64,
            };
            let start = std::time::Instant::now();
            let outcome = test.run(
                |rng| {
                    let u_lobe = rng.next_f32();
                    brdf.sample(wo, u_lobe, rng.next_vec2()).map(|s| s.wi)
                },
                |wi| brdf.pdf(wo, wi) as f64,
            );
            let label = format!(
                "{name} θo={theta_deg}° ({:.2} s): {}",
                start.elapsed().as_secs_f64(),
                outcome.summary()
            );
            println!("{label}");
            if !outcome.accepts(significance) {
                failures.push(format!("rejected at p < {significance:.2e}: {label}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Analytic albedos the library must reproduce: Lambert ρ exactly, and
/// normalised Phong kd + ks at normal incidence (its energy-conservation equality).
#[test]
fn analytic_albedos_match_closed_forms() {
    let library = library();
    let lambert = library.entry("matte-white").unwrap().brdf().unwrap();
    let (mean, _) = directional_albedo(&lambert, 0.3, 32);
    assert!(
        (mean - Vec3::splat(0.8)).abs().max_element() < 1e-5,
        "{mean}"
    );
    // The same by adaptive quadrature (tests/common/chi2.rs, 1e-8 per cell).
    let wo = direction(0.3, 0.0);
    let grid = HemisphereGrid {
        theta_bins: 8,
        phi_bins: 16,
    };
    let quadrature = grid.integrate_total(|wi| (lambert.eval(wo, wi).x * wi.z) as f64, 1e-8);
    assert!((quadrature - 0.8).abs() < 1e-5, "{quadrature}");
    let phong = library.entry("phong-e20").unwrap().brdf().unwrap();
    let (mean, sigma) = directional_albedo(&phong, 0.0, 256);
    for c in 0..3 {
        assert!(
            (mean[c] - 0.9).abs() <= 4.0 * sigma[c] + 1e-4,
            "{mean} ± {sigma}"
        );
    }
}

// ------------------------------------------------------------ bad descriptors

/// A library folder holding one descriptor `NAME.toml` with `text`.
fn one_entry_library(test: &str, name: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(test);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn open_error(test: &str, name: &str, text: &str) -> (String, PathBuf) {
    let (dir, path) = one_entry_library(test, name, text);
    match Library::open(&dir, &data_location()) {
        Ok(_) => panic!("{test}: descriptor accepted:\n{text}"),
        Err(e) => (e.to_string(), path),
    }
}

const PHONG: &str = "name = \"p\"\nmodel = \"phong\"\nprovenance = \"test\"\nlicence = \"test\"\n\n[parameters]\nkd = 0.2\nks = 0.3\nexponent = 10.0\n";

#[test]
fn bad_descriptors_name_file_and_key() {
    // The valid base descriptor opens.
    let (dir, _) = one_entry_library("ok", "p", PHONG);
    Library::open(&dir, &data_location()).expect("valid descriptor");
    let cases: [(&str, String, &str); 9] = [
        (
            "unknown-key",
            PHONG.replace("licence", "colour = 1\nlicence"),
            "colour",
        ),
        (
            "unknown-param",
            PHONG.replace("exponent = 10.0", "exponent = 10.0\nroughness = 0.5"),
            "roughness",
        ),
        (
            "missing-param",
            PHONG.replace("exponent = 10.0\n", ""),
            "exponent",
        ),
        ("nan-param", PHONG.replace("10.0", "nan"), "exponent"),
        ("range", PHONG.replace("ks = 0.3", "ks = 1.5"), "ks"),
        ("model", PHONG.replace("\"phong\"", "\"phongo\""), "phongo"),
        (
            "name",
            PHONG.replace("name = \"p\"", "name = \"q\""),
            "name",
        ),
        ("syntax", PHONG.replace("kd = 0.2", "kd = [0.2,"), "p.toml"),
        (
            "source-on-analytic",
            format!("{PHONG}\n[source]\nfile = \"x\"\nsha256 = \"00\"\n"),
            "source",
        ),
    ];
    for (test, text, needle) in cases {
        let (message, path) = open_error(test, "p", &text);
        assert!(
            message.contains(&path.display().to_string()),
            "{test}: error does not name the file: {message}"
        );
        assert!(
            message.contains(needle),
            "{test}: error does not name `{needle}`: {message}"
        );
        assert!(!message.contains('\n'), "{test}: not one line: {message}");
    }
}

fn rgl_descriptor(file: &str, sha: &str) -> String {
    format!(
        "name = \"m\"\nmodel = \"rgl\"\nprovenance = \"test\"\nlicence = \"test\"\n\n[source]\nfile = \"{file}\"\nsha256 = \"{sha}\"\n"
    )
}

#[test]
fn bad_data_files_name_descriptor_and_data_path() {
    let data = temp_dir("data");
    std::fs::write(data.join("present.bsdf"), b"not a tensor file").unwrap();
    let sha_of_present =
        radcache::brdf::library::hex(&radcache::brdf::library::sha256(b"not a tensor file"));
    let zero = "0".repeat(64);
    let cases = [
        ("absent", rgl_descriptor("absent.bsdf", &zero), "absent"),
        (
            "checksum",
            rgl_descriptor("present.bsdf", &zero),
            "checksum mismatch",
        ),
        (
            "corrupt",
            rgl_descriptor("present.bsdf", &sha_of_present),
            "bad magic",
        ),
    ];
    for (test, text, needle) in cases {
        let (dir, path) = one_entry_library(test, "m", &text);
        let library = Library::open(&dir, &data).expect("descriptor itself is valid");
        let message = library.entry("m").unwrap().brdf().unwrap_err().to_string();
        assert!(
            message.contains(&path.display().to_string()),
            "{test}: {message}"
        );
        assert!(
            message.contains("present.bsdf") || message.contains("absent.bsdf"),
            "{test}: {message}"
        );
        assert!(message.contains(needle), "{test}: {message}");
    }
    // A malformed checksum is a descriptor error.
    let (message, _) = open_error("short-sha", "m", &rgl_descriptor("x.bsdf", "abc"));
    assert!(message.contains("sha256"), "{message}");
    // Unknown entry names list the known ones.
    let message = library().entry("no-such-entry").unwrap_err().to_string();
    assert!(
        message.contains("no-such-entry") && message.contains("gold-ggx"),
        "{message}"
    );
}

// ------------------------------------------------------------ tables

#[test]
fn stale_and_corrupt_tables_are_refused_and_rebuilt() {
    let (dir, path) = one_entry_library("stale", "p", PHONG);
    let library = Library::open(&dir, &data_location()).unwrap();
    let entry = library.entry("p").unwrap();
    // First use bakes and writes.
    let (table, status) = library.table(entry).unwrap();
    assert!(matches!(status, TableStatus::Rebuilt { .. }), "{status:?}");
    assert!(library.table_path("p").exists());
    let (again, status) = library.table(entry).unwrap();
    assert_eq!(status, TableStatus::Fresh);
    assert_eq!(*table, *again);
    // Changing the descriptor makes the baked table stale: refused, rebuilt.
    std::fs::write(&path, PHONG.replace("exponent = 10.0", "exponent = 12.0")).unwrap();
    let library = Library::open(&dir, &data_location()).unwrap();
    let entry = library.entry("p").unwrap();
    let refused = library.read_table(entry).unwrap_err().to_string();
    assert!(
        refused.contains("stale") && refused.contains("p.hsh"),
        "{refused}"
    );
    let (_, status) = library.table(entry).unwrap();
    assert!(
        matches!(status, TableStatus::Rebuilt { ref reason } if reason.contains("stale")),
        "{status:?}"
    );
    // A truncated file is refused, then rebuilt.
    let table_path = library.table_path("p");
    let bytes = std::fs::read(&table_path).unwrap();
    std::fs::write(&table_path, &bytes[..bytes.len() / 2]).unwrap();
    assert!(library.read_table(entry).is_err());
    let (_, status) = library.table(entry).unwrap();
    assert!(matches!(status, TableStatus::Rebuilt { .. }), "{status:?}");
    assert_eq!(
        library.read_table(entry).unwrap().bands(),
        library.bake(entry, None).unwrap().bands
    );
}

#[test]
fn bake_honours_band_overrides() {
    let (dir, _) = one_entry_library(
        "bands",
        "p",
        &PHONG.replace("licence = \"test\"", "licence = \"test\"\nbands = 4"),
    );
    let library = Library::open(&dir, &data_location()).unwrap();
    let entry = library.entry("p").unwrap();
    assert_eq!(library.bake(entry, None).unwrap().bands, 4);
    let baked = library.bake(entry, Some(3)).unwrap();
    assert_eq!((baked.bands, baked.table.bands()), (3, 3));
    assert!(baked.cacheable);
    // The table reconstructs f·cos near the lobe (sanity of the wiring, 3 bands: coarse).
    let table: HshBrdfTable = baked.table;
    let wo = Vec3::new(0.0, 0.0, 1.0);
    assert!(table.reconstruct(wo, wo).max_element() > 0.0);
}

// ------------------------------------------------------------ scenes

fn write_scene(test: &str, text: &str) -> PathBuf {
    let dir = temp_dir(test);
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn options() -> SceneOptions {
    SceneOptions {
        library: LibraryLocation {
            brdfs: Some(repo("brdfs")),
            data: Some(data_location()),
        },
        ..SceneOptions::default()
    }
}

#[test]
fn scene_toml_binds_materials_and_adds_lights() {
    let gltf = repo("scenes/cbox_glossy/cbox.gltf");
    let plain = scene::load(&gltf, &SceneOptions::default(), None).unwrap();
    let first = plain.materials[0].name.clone();
    let text = format!(
        "gltf = {:?}\ncamera = 0\n\n[materials]\n{first:?} = \"gold-ggx\"\n\"1\" = \"phong-e20\"\n\n\
         [[lights]]\ntype = \"quad\"\ncorner = [0.0, 1.0, 0.0]\nedge_u = [0.1, 0.0, 0.0]\nedge_v = [0.0, 0.0, 0.1]\nradiance = [2.0, 2.0, 2.0]\n\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 0.5, 0.0]\nintensity = 1.0\n",
        gltf.display().to_string()
    );
    let path = write_scene("bind", &text);
    let scene = scene::load(&path, &options(), None).unwrap();
    let library = library();
    let gold = library.entry("gold-ggx").unwrap().brdf().unwrap();
    let phong = library.entry("phong-e20").unwrap().brdf().unwrap();
    // Bound materials shade with the library BRDF, everywhere on the surface.
    for (i, m) in scene
        .materials
        .iter()
        .enumerate()
        .take(plain.materials.len())
    {
        let expected = if m.name == first {
            Some((gold, "gold-ggx"))
        } else if i == 1 {
            Some((phong, "phong-e20"))
        } else {
            None
        };
        match expected {
            Some((b, name)) => {
                assert_eq!(m.bound_name.as_deref(), Some(name));
                assert_eq!(m.brdf_at(&scene.textures, Vec2::new(0.3, 0.7)), b);
            }
            None => assert!(m.bound_brdf.is_none()),
        }
    }
    // Tables are attached only when asked for (and only for cacheable entries).
    assert!(scene.materials.iter().all(|m| m.bound_table.is_none()));
    // The quad adds two one-sided emissive triangles facing edge_u × edge_v (−y).
    assert_eq!(scene.mesh.indices.len(), plain.mesh.indices.len() + 2);
    let quad = scene.materials.last().unwrap();
    assert_eq!(quad.emissive, Vec3::splat(2.0));
    let n = *scene.mesh.normals.last().unwrap();
    assert!((n - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6, "{n}");
    assert_eq!(scene.lights.lights.len(), plain.lights.lights.len() + 3);
    assert_eq!(scene.default_camera, Some(0));
}

/// A bound material renders with the bound BRDF: binding every non-emissive
/// material of the default scene to a black Lambertian leaves only the
/// directly seen emitters (which keep their emission).
#[test]
fn bound_material_renders_with_the_bound_brdf() {
    let gltf = repo("scenes/cbox_glossy/cbox.gltf");
    let plain = scene::load(&gltf, &SceneOptions::default(), None).unwrap();
    let (lib, _) = one_entry_library(
        "render-lib",
        "black",
        "name = \"black\"\nmodel = \"lambertian\"\nprovenance = \"test\"\nlicence = \"test\"\n[parameters]\nalbedo = 0.0\n",
    );
    let mut text = format!("gltf = {:?}\n[materials]\n", gltf.display().to_string());
    for (i, m) in plain.materials.iter().enumerate() {
        if m.emissive.max_element() == 0.0 {
            text.push_str(&format!("\"{i}\" = \"black\"\n"));
        }
    }
    let path = write_scene("render", &text);
    let bound = scene::load(
        &path,
        &SceneOptions {
            library: LibraryLocation {
                brdfs: Some(lib),
                data: None,
            },
            ..SceneOptions::default()
        },
        None,
    )
    .unwrap();
    let settings = radcache::settings::RenderSettings {
        width: 32,
        height: 32,
        spp: 4,
        ..radcache::settings::RenderSettings::default()
    };
    let mean = |scene: &radcache::scene::Scene, max_depth: u32| {
        let camera = scene.camera(None, 32, 32).unwrap();
        let settings = radcache::settings::RenderSettings {
            max_depth,
            ..settings.clone()
        };
        radcache::integrators::render_with(scene, &camera, &settings, false)
            .image
            .mean_luminance()
    };
    let (lit, black) = (mean(&plain, 8), mean(&bound, 8));
    // Black surfaces reflect nothing: exactly the emitters-only image
    // (max depth 1, same camera samples), and far darker than the lit room.
    let emitters = mean(&plain, 1);
    assert!(
        (black - emitters).abs() <= 1e-6 * emitters,
        "bound {black} vs emitters {emitters}"
    );
    assert!(black < 0.7 * lit, "bound {black} vs glTF {lit}");
}

/// glTF `extras.radcache_brdf` bindings resolve through the library; an
/// unknown entry is an error naming the scene and the entry.
#[test]
fn gltf_extras_bind_library_entries() {
    let dir = temp_dir("extras");
    std::fs::copy(repo("scenes/cbox_glossy/cbox.bin"), dir.join("cbox.bin")).unwrap();
    let mut gltf: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo("scenes/cbox_glossy/cbox.gltf")).unwrap(),
    )
    .unwrap();
    let path = dir.join("cbox.gltf");
    for (entry, ok) in [("phong-e20", true), ("no-such-entry", false)] {
        gltf["materials"][0]["extras"] = serde_json::json!({ "radcache_brdf": entry });
        std::fs::write(&path, gltf.to_string()).unwrap();
        match scene::load(&path, &options(), None) {
            Ok(scene) if ok => {
                let m = &scene.materials[0];
                assert_eq!(m.bound_name.as_deref(), Some(entry));
                let expected = library().entry(entry).unwrap().brdf().unwrap();
                assert_eq!(m.brdf_at(&scene.textures, Vec2::ZERO), expected);
            }
            Err(e) if !ok => {
                let message = e.to_string();
                assert!(message.contains(&path.display().to_string()), "{message}");
                assert!(message.contains(entry), "{message}");
            }
            Ok(_) => panic!("unknown entry accepted"),
            Err(e) => panic!("{e}"),
        }
    }
}

#[test]
fn scene_toml_attaches_tables_when_asked() {
    let gltf = repo("scenes/cbox_glossy/cbox.gltf");
    let (dir, _) = one_entry_library("tables-lib", "p", PHONG);
    let text = format!(
        "gltf = {:?}\n[materials]\n\"0\" = \"p\"\n",
        gltf.display().to_string()
    );
    let path = write_scene("tables", &text);
    let options = SceneOptions {
        library: LibraryLocation {
            brdfs: Some(dir.clone()),
            data: None,
        },
        load_tables: true,
        ..SceneOptions::default()
    };
    let scene = scene::load(&path, &options, None).unwrap();
    let table = scene.materials[0]
        .bound_table
        .as_ref()
        .expect("cacheable entry gets its table");
    assert!(table.bands() >= 2);
    assert!(
        dir.join("baked/p.hsh").exists(),
        "first use writes the table"
    );
}

#[test]
fn scene_toml_errors_name_the_scene_file() {
    let gltf = repo("scenes/cbox_glossy/cbox.gltf").display().to_string();
    let cases = [
        ("entry", format!("gltf = {gltf:?}\n[materials]\n\"0\" = \"no-such-brdf\"\n"), "no-such-brdf"),
        ("material", format!("gltf = {gltf:?}\n[materials]\n\"NoSuchMaterial\" = \"gold-ggx\"\n"), "NoSuchMaterial"),
        ("index", format!("gltf = {gltf:?}\n[materials]\n\"999\" = \"gold-ggx\"\n"), "999"),
        ("key", format!("gltf = {gltf:?}\nexposure = 2\n"), "exposure"),
        ("light", format!("gltf = {gltf:?}\n[[lights]]\ntype = \"spot\"\n"), "spot"),
        ("light-key", format!("gltf = {gltf:?}\n[[lights]]\ntype = \"point\"\nposition = [0,0,0]\nintensity = 1\nrange = 3\n"), "range"),
        ("quad", format!("gltf = {gltf:?}\n[[lights]]\ntype = \"quad\"\ncorner = [0,0,0]\nedge_u = [1,0,0]\nedge_v = [2,0,0]\nradiance = 1\n"), "parallel"),
        ("camera", format!("gltf = {gltf:?}\ncamera = 7\n"), "camera"),
        ("gltf", "gltf = \"missing.gltf\"\n".to_string(), "missing.gltf"),
    ];
    for (test, text, needle) in cases {
        let path = write_scene(&format!("bad-{test}"), &text);
        let message = match scene::load(&path, &options(), None) {
            Ok(_) => panic!("{test}: accepted"),
            Err(e) => e.to_string(),
        };
        let names_file = message.contains(&path.display().to_string()) || test == "gltf";
        assert!(names_file, "{test}: does not name the scene: {message}");
        assert!(
            message.contains(needle),
            "{test}: does not name `{needle}`: {message}"
        );
    }
}

// ------------------------------------------------------------ CLI

fn radcache(args: &[&str], brdfs: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args(args)
        .env("RADCACHE_BRDFS", brdfs)
        .output()
        .expect("run radcache")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A library folder with copies of some repository descriptors.
fn library_copy(test: &str, names: &[&str]) -> PathBuf {
    let dir = temp_dir(test);
    for name in names {
        std::fs::copy(
            repo(&format!("brdfs/{name}.toml")),
            dir.join(format!("{name}.toml")),
        )
        .unwrap();
    }
    dir
}

#[test]
fn cli_list_show_bake_plot() {
    let dir = library_copy("cli", &["phong-e8", "matte-white", "gold-ggx"]);
    // list: every entry, with bands or "not cacheable".
    let o = radcache(&["brdf", "list"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for name in ["phong-e8", "matte-white", "gold-ggx"] {
        assert!(text.contains(name), "{text}");
    }
    assert!(text.contains("not cacheable"), "{text}");
    // show --json: one object with the contract's keys.
    let o = radcache(&["brdf", "show", "phong-e8", "--json"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["name"], "phong-e8");
    assert_eq!(v["model"], "phong");
    let albedo = v["albedo"].as_array().unwrap();
    assert_eq!(albedo.len(), 9);
    assert_eq!(albedo[0].as_array().unwrap().len(), 4);
    // θo = 0: kd + ks = 0.9, 0.8, 0.7 (normalised Phong's equality), ±4σ.
    let sigma = &v["albedo_std_error"][0];
    for (c, expected) in [0.9, 0.8, 0.7].iter().enumerate() {
        let got = albedo[0][c + 1].as_f64().unwrap();
        let s = sigma[c + 1].as_f64().unwrap();
        assert!(
            (got - expected).abs() <= 4.0 * s + 1e-4,
            "{got} vs {expected}"
        );
    }
    assert!(v["bands"].as_u64().is_some());
    assert_eq!(v["projection_error"].as_array().unwrap().len(), 10);
    // bake writes the table; list then reports it baked.
    let o = radcache(&["brdf", "bake", "phong-e8", "--bands", "5"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("5 bands"), "{}", stdout(&o));
    assert!(dir.join("baked/phong-e8.hsh").exists());
    let o = radcache(&["brdf", "list", "--json"], &dir);
    let rows: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let row = rows
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "phong-e8")
        .unwrap();
    assert_eq!(row["baked"], true);
    // plot: a PNG of the stated size.
    let png = dir.join("lobe.png");
    let o = radcache(
        &["brdf", "plot", "phong-e8", "-o", png.to_str().unwrap()],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert!(reader.info().width >= 800 && reader.info().height >= 500);
}

/// Fails, one `error:` line mentioning `needle`, no panic, `out` absent.
fn assert_fails(o: &Output, needle: &str, out: Option<&Path>) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure; stderr: {err}");
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "{err}"
    );
    if let Some(out) = out {
        assert!(!out.exists(), "{} left behind", out.display());
    }
}

#[test]
fn cli_bad_input() {
    let dir = library_copy("cli-bad", &["phong-e8"]);
    let png = dir.join("out.png");
    let p = png.to_str().unwrap();
    assert_fails(&radcache(&["brdf", "show", "nope"], &dir), "nope", None);
    assert_fails(
        &radcache(&["brdf", "plot", "nope", "-o", p], &dir),
        "nope",
        Some(&png),
    );
    let jpg = dir.join("out.jpg");
    assert_fails(
        &radcache(
            &["brdf", "plot", "phong-e8", "-o", jpg.to_str().unwrap()],
            &dir,
        ),
        ".png",
        Some(&jpg),
    );
    assert_fails(
        &radcache(&["brdf", "bake", "phong-e8", "--bands", "11"], &dir),
        "11",
        None,
    );
    assert_fails(&radcache(&["brdf", "bake"], &dir), "NAME", None);
    assert_fails(
        &radcache(&["brdf", "add", "/no/such/file.bsdf"], &dir),
        "file.bsdf",
        None,
    );
    let text = dir.join("x.txt");
    std::fs::write(&text, "hello").unwrap();
    assert_fails(
        &radcache(&["brdf", "add", text.to_str().unwrap()], &dir),
        "x.txt",
        None,
    );
    // A corrupt descriptor breaks every command with its name.
    std::fs::write(dir.join("broken.toml"), "name = \"broken\"\nmodel = 3\n").unwrap();
    assert_fails(&radcache(&["brdf", "list"], &dir), "broken.toml", None);
    assert_fails(
        &radcache(&["brdf", "plot", "phong-e8", "-o", p], &dir),
        "broken.toml",
        Some(&png),
    );
    // A missing library folder.
    assert_fails(
        &radcache(&["brdf", "list"], &dir.join("nowhere")),
        "nowhere",
        None,
    );
}

/// `brdf add` on a MERL file synthesised from an analytic lobe: descriptor
/// with checksum, data copied into the data folder, table baked.
#[test]
fn cli_add_merl_file() {
    let dir = library_copy("add", &[]);
    let data = temp_dir("add-data");
    let source = temp_dir("add-source").join("lambert_half.binary");
    radcache::brdf::measured::MerlBrdf::write_tabulated(&source, |_, _, _| {
        [0.5 / std::f64::consts::PI; 3]
    })
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args([
            "brdf",
            "add",
            source.to_str().unwrap(),
            "--name",
            "half-grey",
        ])
        .env("RADCACHE_BRDFS", &dir)
        .env("RADCACHE_DATA", &data)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("half-grey.toml").exists());
    assert!(data.join("brdf/added/lambert_half.binary").exists());
    assert!(dir.join("baked/half-grey.hsh").exists());
    let library = Library::open(&dir, &data).unwrap();
    let brdf = library.entry("half-grey").unwrap().brdf().unwrap();
    let (mean, _) = directional_albedo(&brdf, 0.2, 64);
    assert!(
        (mean - Vec3::splat(0.5)).abs().max_element() < 0.01,
        "{mean}"
    );
    // Adding it again is refused.
    let o = Command::new(env!("CARGO_BIN_EXE_radcache"))
        .args([
            "brdf",
            "add",
            source.to_str().unwrap(),
            "--name",
            "half-grey",
        ])
        .env("RADCACHE_BRDFS", &dir)
        .env("RADCACHE_DATA", &data)
        .output()
        .unwrap();
    assert_fails(&o, "already exists", None);
}
