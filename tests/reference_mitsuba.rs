//! The path tracer against the independent truth: Mitsuba 3.9.1's 8192-spp
//! render of the default scene and its 4096-spp render of a glossier variant
//! (`tests/data/reference/`, provenance in `tests/data/reference/PROVENANCE.md`).
//!
//! Bounds come from Mitsuba's own error at equal spp against the same reference
//! (shared/reference/README.md, "Noise floor"): at 64 spp Mitsuba's `path` with
//! an independent sampler has relMSE 0.00462 and mean-luminance ratio 1.0009. An
//! unbiased renderer with the same model must do as well up to sampler
//! differences (ours is Owen-scrambled Sobol, which only lowers variance); a
//! wrong BRDF, light or depth convention adds a bias that shows up as extra
//! relMSE, a shifted mean, or a shifted mean over one object's pixels.

mod support;

use std::path::PathBuf;

use radcache::compare::compare;
use radcache::image_io::{read_exr, Image};
use radcache::integrators::render_with;
use radcache::scene::{self, SceneOptions};
use radcache::settings::RenderSettings;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn mean_lum(img: &Image, x0: usize, y0: usize, w: usize, h: usize) -> f64 {
    img.crop(x0, y0, w, h).mean_luminance()
}

/// Interior crops (x0, y0, w, h) of the 256×256 view of the default scene's
/// geometry (shared by the variant): each holds ≥ 400 pixels × 64 spp, so the
/// noise of its mean is ≲ 0.5 %; 2 % catches a wrong lobe on one material.
const REGIONS: [(&str, usize, usize, usize, usize); 6] = [
    ("sphere", 150, 182, 28, 24),
    ("box front", 78, 120, 40, 80),
    ("back wall", 140, 40, 56, 50),
    ("floor", 60, 232, 80, 14),
    ("red wall", 10, 60, 20, 120),
    ("green wall", 224, 60, 20, 120),
];

/// Renders `scene` with the path tracer at 256×256, 64 spp, and checks it against
/// the Mitsuba image `reference`: relMSE below `relmse_bound` (Mitsuba's own
/// 64-spp error against the same reference, with the margin the caller derives),
/// mean luminance within 1 % and each of [`REGIONS`] within 2 %.
fn check_against_mitsuba(scene_path: &str, reference: &str, relmse_bound: f64) {
    let reference = read_exr(&repo(reference)).unwrap();
    let scene = scene::load(&repo(scene_path), &SceneOptions::default(), None).unwrap();
    let settings = RenderSettings {
        width: 256,
        height: 256,
        spp: 64,
        max_depth: 8,
        ..RenderSettings::default()
    };
    let camera = scene.camera(None, 256, 256).unwrap();
    let out = render_with(&scene, &camera, &settings, false);
    let m = compare(&out.image, &reference).unwrap();
    eprintln!("{scene_path}: radcache 64 spp vs Mitsuba: {m}");

    // The relMSE an unbiased render would have given its own per-pixel variance:
    // E[(t − r)²] = Var[t] + bias² (+ the reference's own variance, neglected).
    let predicted: f64 = out
        .variance
        .pixels
        .iter()
        .zip(&reference.pixels)
        .flat_map(|(v, r)| (0..3).map(move |c| v[c] as f64 / ((r[c] as f64).powi(2) + 0.01)))
        .sum::<f64>()
        / (3 * reference.pixels.len()) as f64;
    eprintln!("relMSE predicted from the render's own variance: {predicted:.6}");

    assert!(
        m.relmse < relmse_bound,
        "relMSE {} above Mitsuba's own 64-spp noise floor {relmse_bound}",
        m.relmse
    );
    // Mean luminance: Mitsuba's own 64-spp ratios are within 0.15 %; the bound is 1 %.
    assert!(
        (m.lum_ratio - 1.0).abs() < 0.01,
        "mean luminance ratio {}",
        m.lum_ratio
    );
    for (name, x0, y0, w, h) in REGIONS {
        let (a, b) = (
            mean_lum(&out.image, x0, y0, w, h),
            mean_lum(&reference, x0, y0, w, h),
        );
        eprintln!(
            "{name:12} radcache {a:.5}  mitsuba {b:.5}  ratio {:.4}",
            a / b
        );
        assert!(
            (a / b - 1.0).abs() < 0.02,
            "{name}: mean luminance ratio {}",
            a / b
        );
    }
}

#[test]
fn default_scene_matches_mitsuba_at_64_spp() {
    // Mitsuba at 64 spp: relMSE 0.00462. We allow 10 % above it for the run-to-run
    // fluctuation of the statistic (dominated by rare bright paths; measured
    // spread over seeds 0..4 in the closing note of the foundation issue).
    check_against_mitsuba(
        "scenes/cbox_glossy/cbox.gltf",
        "tests/data/reference/cbox_gltf_mitsuba_8192spp.exr",
        0.00462 * 1.10,
    );
}

/// The glossy variant: the floor is a glTF dielectric (Lambertian base + GGX
/// α = 0.30 coat), the back wall a rough metal (α = 0.49), the box and the
/// sphere at α = 0.09 and 0.36 — the glTF BRDF's interreflections, which the
/// default scene's Lambertian walls do not exercise.
#[test]
fn glossy_variant_matches_mitsuba_at_64_spp() {
    // Mitsuba at 64 spp against its 4096-spp reference (seeds 1, 2, 3; PROVENANCE.md):
    // relMSE 0.00356 / 0.00287 / 0.00319; the bound is the largest. It already holds
    // the reference's own noise (1/64 of Mitsuba's 64-spp variance).
    check_against_mitsuba(
        "tests/data/reference/cbox_variant/cbox_variant.gltf",
        "tests/data/reference/cbox_variant/cbox_variant_mitsuba_4096spp.exr",
        0.00356,
    );
}

/// The default scene also lit by the Hosek–Wilkie sun and sky (sun 25° above
/// the horizon behind the camera, shining in through the open front; turbidity
/// 3, albedo 0.3): Mitsuba 3's `sunsky` against radcache's model of it, the sun
/// through next-event estimation and MIS, the sky through the opening.
#[test]
fn sun_and_sky_match_mitsuba_at_64_spp() {
    // Mitsuba at 64 spp against its 8192-spp reference (seeds 1, 2, 3;
    // PROVENANCE.md): relMSE 0.0182 / 0.0174 / 0.0178; the bound is the smallest.
    check_against_mitsuba(
        "tests/data/reference/cbox_sunsky/scene.toml",
        "tests/data/reference/cbox_sunsky/cbox_sunsky_mitsuba_8192spp.exr",
        0.0174,
    );
}

/// The caches under sun and sky, at the CLI's defaults: the sun is direct
/// light at the shading point (next-event estimation), never in a record —
/// a record that held it would smear its shadows and bias the mean.
#[test]
fn caches_handle_the_sun_as_direct_light() {
    let reference = read_exr(&repo(
        "tests/data/reference/cbox_sunsky/cbox_sunsky_mitsuba_8192spp.exr",
    ))
    .unwrap();
    let dir = support::cli::temp_dir("sunsky-caches");
    for integrator in ["radiance-cache", "irradiance-cache"] {
        let out = dir.join(format!("{integrator}.exr"));
        let o = support::cli::radcache(&[
            "render",
            repo("tests/data/reference/cbox_sunsky/scene.toml")
                .to_str()
                .unwrap(),
            "--integrator",
            integrator,
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", support::cli::stderr(&o));
        let m = compare(&read_exr(&out).unwrap(), &reference).unwrap();
        eprintln!("{integrator} (64 spp) vs Mitsuba: {m}");
        // Measured 6.4e-4 (radiance) and 1.7e-3 (irradiance cache) at the defaults; the bound is a quarter of the path tracer's 64-spp noise
        // floor here (0.0174): a cache that lost or doubled the sun, or blurred
        // its shadow edges through records, lands far above it.
        assert!(m.relmse < 0.0174 / 4.0, "{integrator}: relMSE {}", m.relmse);
        // The issue's ±1 % in mean luminance (measured −0.21 % and −0.19 %).
        assert!(
            (m.lum_ratio - 1.0).abs() < 0.01,
            "{integrator}: ratio {}",
            m.lum_ratio
        );
        for (name, x0, y0, w, h) in REGIONS {
            let r = mean_lum(&read_exr(&out).unwrap(), x0, y0, w, h)
                / mean_lum(&reference, x0, y0, w, h);
            assert!((r - 1.0).abs() < 0.02, "{integrator} {name}: ratio {r}");
        }
    }
}
