//! `radcache::compare` against the independent tool `shared/reference/tools/compare.py`
//! and against closed-form cases.
//!
//! Golden values: `tests/data/compare_golden.json`, made by
//! `tests/data/make_compare_golden.sh` (compare.py's `compare()` in full precision,
//! numpy 1.26.4 / OpenEXR 3.5.3 / flip-evaluator 1.7). Both tools read the same f32
//! samples and sum squared errors in f64; compare.py computes luminance in f32 and
//! averages it with numpy's f32 pairwise sum, radcache sums f32 luminance in f64,
//! so 1e-6 relative is a bound with margin (measured: ≤ 1.2e-7 for luminance,
//! ≤ 4e-13 for RMSE and relMSE).
//!
//! FLIP is only reported: radcache computes LDR-FLIP (nv-flip, 8-bit sRGB at
//! exposure 0), compare.py HDR-FLIP; different quantities. The golden file also
//! holds flip-evaluator's LDR-FLIP of the same 8-bit pair, which nv-flip (an older
//! copy of the same NVIDIA code) is checked against loosely.

use std::path::{Path, PathBuf};

use radcache::color::Rgb;
use radcache::compare::{compare, flip_ldr, heatmap, CompareError};
use radcache::image_io::{read_exr, Image};
use serde_json::Value;

/// compare.py sums in f64 like radcache; mean luminance differs only by f32
/// summation order in numpy (see the module doc).
const GOLDEN_RELATIVE_TOLERANCE: f64 = 1e-6;

/// nv-flip against flip-evaluator 1.7 on the same 8-bit images: same algorithm,
/// different code versions and f32 rounding; measured difference ≤ 3e-6.
const LDR_FLIP_ABSOLUTE_TOLERANCE: f64 = 1e-4;

fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn golden() -> Value {
    let path = repo_path("tests/data/compare_golden.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn number(case: &Value, key: &str) -> f64 {
    case[key]
        .as_f64()
        .unwrap_or_else(|| panic!("golden case {} has no number {key}", case["name"]))
}

/// Assert agreement within `tolerance` (relative) and return the relative error.
fn assert_relative(actual: f64, expected: f64, tolerance: f64, what: &str) -> f64 {
    let error = (actual - expected).abs() / expected.abs();
    assert!(
        error <= tolerance,
        "{what}: radcache {actual:.12e}, compare.py {expected:.12e}, relative error {error:.2e} > {tolerance:.0e}"
    );
    error
}

/// The test image of a golden case: a file, or the reference changed by the same
/// f32 operation the generating script used.
fn golden_test_image(case: &Value, reference: &Image) -> Image {
    let synthetic = &case["synthetic"];
    if synthetic.is_null() {
        let path = case["test"]
            .as_str()
            .expect("golden case names its test file");
        return read_exr(&repo_path(path)).unwrap_or_else(|e| panic!("{e}"));
    }
    let value = number(synthetic, "value") as f32;
    let op = synthetic["op"].as_str().expect("synthetic case has an op");
    let pixels = reference
        .pixels
        .iter()
        .map(|&p| match op {
            "multiply" => p * value,
            "add" => p + Rgb::splat(value),
            other => panic!("unknown synthetic op {other}"),
        })
        .collect();
    Image {
        pixels,
        ..reference.clone()
    }
}

#[test]
fn metrics_match_compare_py_golden_values() {
    let golden = golden();
    let cases = golden["cases"].as_array().expect("golden has cases");
    assert!(cases.len() >= 3);
    for case in cases {
        let name = case["name"].as_str().unwrap_or("?");
        let reference_path = repo_path(case["reference"].as_str().expect("reference path"));
        let reference = read_exr(&reference_path).unwrap_or_else(|e| panic!("{e}"));
        let test = golden_test_image(case, &reference);
        let metrics = compare(&test, &reference).unwrap_or_else(|e| panic!("{name}: {e}"));

        assert_eq!(metrics.width as f64, number(case, "width"), "{name}");
        assert_eq!(metrics.height as f64, number(case, "height"), "{name}");
        let mut agreement = Vec::new();
        for (actual, key) in [
            (metrics.rmse, "rmse"),
            (metrics.relmse, "rel_mse"),
            (metrics.mean_lum_test, "mean_lum_test"),
            (metrics.mean_lum_ref, "mean_lum_ref"),
            (metrics.lum_ratio, "lum_ratio"),
        ] {
            let expected = number(case, key);
            let error = assert_relative(
                actual,
                expected,
                GOLDEN_RELATIVE_TOLERANCE,
                &format!("{name} {key}"),
            );
            agreement.push(format!("{key} {actual:.9} (rel. err. {error:.1e})"));
        }
        println!("{name}: {}", agreement.join(", "));

        let flip = metrics.flip.expect("nv-flip computes LDR-FLIP");
        let flip_evaluator_ldr = number(case, "ldr_flip_flip_evaluator");
        println!(
            "{name}: LDR-FLIP radcache/nv-flip {flip:.6}, flip-evaluator LDR {flip_evaluator_ldr:.6}, \
             compare.py HDR-FLIP {:.6} (not comparable)",
            number(case, "hdr_flip")
        );
        assert!(
            (flip - flip_evaluator_ldr).abs() <= LDR_FLIP_ABSOLUTE_TOLERANCE,
            "{name}: nv-flip LDR-FLIP {flip} vs flip-evaluator {flip_evaluator_ldr}"
        );
    }
}

/// A small image with exactly representable values k/64 in [0, 1].
fn dyadic_image(width: usize, height: usize) -> Image {
    Image::from_fn(width, height, |x, y| {
        let k = ((x * 7 + y * 13) % 65) as f32;
        Rgb::new(k / 64.0, (64.0 - k) / 64.0, ((k * 3.0) % 65.0) / 64.0)
    })
}

#[test]
fn identical_images_have_zero_error() {
    let image = dyadic_image(32, 24);
    let metrics = compare(&image, &image).unwrap();
    assert_eq!(metrics.rmse, 0.0);
    assert_eq!(metrics.relmse, 0.0);
    assert_eq!(metrics.lum_ratio, 1.0);
    assert_eq!(metrics.flip, Some(0.0));
    assert_eq!((metrics.width, metrics.height), (32, 24));
}

#[test]
fn constant_offset_gives_rmse_equal_to_the_offset() {
    // k/64 + 1/8 is exact in f32, so every difference is exactly 1/8 and
    // sqrt(mean(1/64)) = 1/8 exactly.
    let reference = dyadic_image(16, 16);
    let offset = 0.125;
    let test = Image {
        pixels: reference
            .pixels
            .iter()
            .map(|&p| p + Rgb::splat(offset))
            .collect(),
        ..reference.clone()
    };
    let metrics = compare(&test, &reference).unwrap();
    assert_eq!(metrics.rmse, f64::from(offset));
}

#[test]
fn relmse_of_a_single_pixel_is_closed_form() {
    // r = (0, 1, 0.5), t = (0.125, 1, 0.5): (1/64) / (0 + 0.01) / 3 channels.
    let reference = Image::from_fn(1, 1, |_, _| Rgb::new(0.0, 1.0, 0.5));
    let test = Image::from_fn(1, 1, |_, _| Rgb::new(0.125, 1.0, 0.5));
    let metrics = compare(&test, &reference).unwrap();
    assert!(
        (metrics.relmse - 1.5625 / 3.0).abs() < 1e-15,
        "{}",
        metrics.relmse
    );
    assert!((metrics.rmse - (1.0f64 / 64.0 / 3.0).sqrt()).abs() < 1e-15);
}

#[test]
fn doubling_the_image_doubles_the_mean_luminance() {
    // Scaling by 2 is exact in f32, and so is luminance of the scaled pixel.
    let reference = dyadic_image(20, 10);
    let test = Image {
        pixels: reference.pixels.iter().map(|&p| p * 2.0).collect(),
        ..reference.clone()
    };
    let metrics = compare(&test, &reference).unwrap();
    assert_eq!(metrics.lum_ratio, 2.0);
    assert_eq!(metrics.mean_lum_test, 2.0 * reference.mean_luminance());
}

#[test]
fn size_mismatch_is_an_error_naming_both_sizes() {
    let test = Image::new(4, 3);
    let reference = Image::new(3, 4);
    let error = compare(&test, &reference).unwrap_err();
    assert!(
        matches!(error, CompareError::SizeMismatch { .. }),
        "{error:?}"
    );
    let message = error.to_string();
    assert!(
        message.contains("4×3") && message.contains("3×4"),
        "{message}"
    );
    assert!(heatmap(&test, &reference).is_err());
    assert!(flip_ldr(&test, &reference).is_err());
}

#[test]
fn empty_images_are_an_error() {
    let empty = Image::new(0, 0);
    assert!(matches!(
        compare(&empty, &empty),
        Err(CompareError::Empty { .. })
    ));
}

#[test]
fn heatmap_is_flat_for_identical_images_and_varies_for_a_real_pair() {
    let reference = read_exr(&repo_path(
        "tests/data/reference/cbox_gltf_mitsuba_8192spp.exr",
    ))
    .unwrap();
    let cycles = read_exr(&repo_path(
        "tests/data/reference/cbox_gltf_cycles_1024spp.exr",
    ))
    .unwrap();

    let (width, height, same) = heatmap(&reference, &reference).unwrap();
    assert_eq!((width, height, same.len()), (256, 256, 256 * 256 * 3));
    assert!(
        same.chunks(3).all(|p| p == &same[..3]),
        "identical images: one colour"
    );

    let (_, _, different) = heatmap(&cycles, &reference).unwrap();
    assert_eq!(different.len(), 256 * 256 * 3);
    assert!(
        different.chunks(3).any(|p| p != &same[..3]),
        "Cycles vs Mitsuba shows some error"
    );
}

#[test]
fn json_and_display_carry_the_contract_fields() {
    let reference = dyadic_image(8, 8);
    let test = Image {
        pixels: reference.pixels.iter().map(|&p| p * 0.5).collect(),
        ..reference.clone()
    };
    let metrics = compare(&test, &reference).unwrap();
    let json = metrics.to_json();
    for key in [
        "rmse",
        "relmse",
        "flip",
        "flip_ldr",
        "mean_lum_test",
        "mean_lum_ref",
        "lum_ratio",
        "width",
        "height",
    ] {
        assert!(json.get(key).is_some(), "missing {key} in {json}");
    }
    assert_eq!(json["rmse"].as_f64(), Some(metrics.rmse));
    assert_eq!(json["flip"], json["flip_ldr"]);
    assert_eq!(json["width"].as_u64(), Some(8));
    let text = metrics.to_string();
    assert!(
        text.contains("RMSE") && text.contains("relMSE") && text.contains("LDR-FLIP"),
        "{text}"
    );
}
