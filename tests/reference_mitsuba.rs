//! The path tracer against the independent truth: Mitsuba 3.9.1's 8192-spp
//! render of the default scene (`tests/data/reference/`, provenance in
//! `tests/data/reference/PROVENANCE.md`).
//!
//! Bounds come from Mitsuba's own error at equal spp against the same reference
//! (shared/reference/README.md, "Noise floor"): at 64 spp Mitsuba's `path` with
//! an independent sampler has relMSE 0.00462 and mean-luminance ratio 1.0009. An
//! unbiased renderer with the same model must do as well up to sampler
//! differences (ours is Owen-scrambled Sobol, which only lowers variance); a
//! wrong BRDF, light or depth convention adds a bias that shows up as extra
//! relMSE, a shifted mean, or a shifted mean over one object's pixels.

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

#[test]
fn default_scene_matches_mitsuba_at_64_spp() {
    let reference = read_exr(&repo("tests/data/reference/cbox_gltf_mitsuba_8192spp.exr")).unwrap();
    let scene = scene::load(
        &repo("scenes/cbox_glossy/cbox.gltf"),
        &SceneOptions::default(),
        None,
    )
    .unwrap();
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
    eprintln!("radcache 64 spp vs Mitsuba 8192 spp: {m}");

    // The relMSE an unbiased render would have given its own per-pixel variance:
    // E[(t − r)²] = Var[t] + bias² (+ the reference's own variance, 1/128 of
    // Mitsuba's 64-spp variance, neglected).
    let predicted: f64 = out
        .variance
        .pixels
        .iter()
        .zip(&reference.pixels)
        .flat_map(|(v, r)| (0..3).map(move |c| v[c] as f64 / ((r[c] as f64).powi(2) + 0.01)))
        .sum::<f64>()
        / (3 * reference.pixels.len()) as f64;
    eprintln!("relMSE predicted from the render's own variance: {predicted:.6}");

    // Mitsuba at 64 spp: relMSE 0.00462. We allow 10 % above it for the run-to-run
    // fluctuation of the statistic (dominated by rare bright paths; measured
    // spread over seeds 0..4 in the closing note of the foundation issue).
    assert!(
        m.relmse < 0.00462 * 1.10,
        "relMSE {} above Mitsuba's own 64-spp noise floor",
        m.relmse
    );
    // Mean luminance: Mitsuba's own 64-spp ratio is 1.0009; the bound is 1 %.
    assert!(
        (m.lum_ratio - 1.0).abs() < 0.01,
        "mean luminance ratio {}",
        m.lum_ratio
    );

    // Per-object means over interior crops (pixel boxes well inside each object in
    // the 256×256 view): each crop holds ≥ 400 pixels × 64 spp, so the noise of its
    // mean is ≲ 0.5 %; 2 % catches a wrong lobe on one material.
    let regions = [
        ("gold sphere", 150, 182, 28, 24),
        ("plastic box front", 78, 120, 40, 80),
        ("back wall", 140, 40, 56, 50),
        ("floor", 60, 232, 80, 14),
        ("red wall", 10, 60, 20, 120),
        ("green wall", 224, 60, 20, 120),
    ];
    for (name, x0, y0, w, h) in regions {
        let (a, b) = (
            mean_lum(&out.image, x0, y0, w, h),
            mean_lum(&reference, x0, y0, w, h),
        );
        eprintln!(
            "{name:18} radcache {a:.5}  mitsuba {b:.5}  ratio {:.4}",
            a / b
        );
        assert!(
            (a / b - 1.0).abs() < 0.02,
            "{name}: mean luminance ratio {}",
            a / b
        );
    }
}
