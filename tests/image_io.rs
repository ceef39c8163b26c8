//! EXR and PNG files: round trips, the repository's reference renders, atomic
//! writes that leave nothing behind on failure, and the PNG preview's sRGB values.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use radcache::color::Rgb;
use radcache::image_io::{
    atomic_write, read_exr, write_exr, write_png_preview, write_png_rgb8, Image, ImageError,
};

fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// A fresh, empty directory for one test (under Cargo's per-target tmp folder).
fn scratch_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("image_io")
        .join(test);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn exr_round_trip_is_bit_exact() {
    let dir = scratch_dir("round_trip");
    let path = dir.join("round_trip.exr");
    // Non-square, so that a transposition shows; awkward values: negative, -0,
    // subnormal, tiny, huge, and values with full mantissas.
    let specials = [
        -0.0f32,
        1.0e-40,
        -3.5,
        6.0e-8,
        1.0e30,
        f32::MAX,
        0.1,
        1.0 / 3.0,
    ];
    let image = Image::from_fn(37, 19, |x, y| {
        let i = y * 37 + x;
        Rgb::new(
            specials[i % specials.len()],
            (i as f32 * 0.618_034).sin() * 100.0,
            (x as f32 + 0.5) / (y as f32 + 1.5),
        )
    });
    write_exr(&path, &image).unwrap();
    let back = read_exr(&path).unwrap();
    assert_eq!((back.width, back.height), (37, 19));
    for (i, (a, b)) in image.pixels.iter().zip(&back.pixels).enumerate() {
        for c in 0..3 {
            assert_eq!(
                a[c].to_bits(),
                b[c].to_bits(),
                "pixel {i} channel {c}: {a} vs {b}"
            );
        }
    }
    assert_eq!(
        entries(&dir),
        ["round_trip.exr"],
        "no temporary file is left"
    );
}

#[test]
fn reads_the_reference_renders() {
    let golden: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(repo_path("tests/data/compare_golden.json")).unwrap(),
    )
    .unwrap();
    let case = &golden["cases"][0];

    // Mitsuba: one RGB f32 layer, PIZ compressed.
    let mitsuba = read_exr(&repo_path(
        "tests/data/reference/cbox_gltf_mitsuba_8192spp.exr",
    ))
    .unwrap();
    assert_eq!((mitsuba.width, mitsuba.height), (256, 256));
    let mean = mitsuba.mean_luminance();
    assert!(mean.is_finite() && mean > 0.0);
    let expected = case["mean_lum_ref"].as_f64().unwrap();
    // compare.py's numpy f32 mean vs our f64 sum: agree to ~1e-7 (tests/compare.rs).
    assert!(
        (mean / expected - 1.0).abs() < 1e-6,
        "{mean} vs compare.py {expected}"
    );

    // Cycles: RGBA f32, ZIP compressed; alpha ignored.
    let cycles = read_exr(&repo_path(
        "tests/data/reference/cbox_gltf_cycles_1024spp.exr",
    ))
    .unwrap();
    assert_eq!((cycles.width, cycles.height), (256, 256));
    let expected = case["mean_lum_test"].as_f64().unwrap();
    assert!((cycles.mean_luminance() / expected - 1.0).abs() < 1e-6);
}

/// Write an EXR with R, G, B channels of one sample type with the exr crate.
fn write_typed_exr(path: &Path, channels: exr::prelude::AnyChannels<exr::prelude::FlatSamples>) {
    use exr::prelude::{Encoding, Layer, LayerAttributes, WritableImage};
    let layer = Layer::new(
        (3, 2),
        LayerAttributes::default(),
        Encoding::UNCOMPRESSED,
        channels,
    );
    exr::image::Image::from_layer(layer)
        .write()
        .to_file(path)
        .unwrap();
}

#[test]
fn reads_f16_and_u32_samples() {
    use exr::prelude::{f16, AnyChannel, AnyChannels, FlatSamples};
    let dir = scratch_dir("sample_types");
    let values = [0.0f32, 0.5, 1.0, 2.0, 4.0, 1024.0];

    let half_path = dir.join("half.exr");
    let half =
        |scale: f32| FlatSamples::F16(values.iter().map(|&v| f16::from_f32(v * scale)).collect());
    write_typed_exr(
        &half_path,
        AnyChannels::sort(
            vec![
                AnyChannel::new("R", half(1.0)),
                AnyChannel::new("G", half(2.0)),
                AnyChannel::new("B", half(0.25)),
            ]
            .into(),
        ),
    );
    let image = read_exr(&half_path).unwrap();
    assert_eq!((image.width, image.height), (3, 2));
    for (i, p) in image.pixels.iter().enumerate() {
        assert_eq!(
            *p,
            Rgb::new(values[i], values[i] * 2.0, values[i] * 0.25),
            "f16 pixel {i}"
        );
    }

    let uint_path = dir.join("uint.exr");
    let uint = |offset: u32| FlatSamples::U32((0..6).map(|i| i * 1000 + offset).collect());
    write_typed_exr(
        &uint_path,
        AnyChannels::sort(
            vec![
                AnyChannel::new("R", uint(0)),
                AnyChannel::new("G", uint(1)),
                AnyChannel::new("B", uint(2)),
                AnyChannel::new("A", uint(3)),
            ]
            .into(),
        ),
    );
    let image = read_exr(&uint_path).unwrap();
    for (i, p) in image.pixels.iter().enumerate() {
        let base = i as f32 * 1000.0;
        assert_eq!(*p, Rgb::new(base, base + 1.0, base + 2.0), "u32 pixel {i}");
    }
}

#[test]
fn missing_rgb_channels_are_an_error_naming_the_file() {
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples};
    let dir = scratch_dir("missing_channels");
    let path = dir.join("luma_only.exr");
    write_typed_exr(
        &path,
        AnyChannels::sort(vec![AnyChannel::new("Y", FlatSamples::F32(vec![0.5; 6]))].into()),
    );
    let error = read_exr(&path).unwrap_err();
    assert!(
        matches!(error, ImageError::MissingChannels { .. }),
        "{error:?}"
    );
    let message = error.to_string();
    assert!(
        message.contains("luma_only.exr") && message.contains('Y'),
        "{message}"
    );

    let missing = dir.join("does_not_exist.exr");
    let message = read_exr(&missing).unwrap_err().to_string();
    assert!(message.contains("does_not_exist.exr"), "{message}");
}

#[test]
fn write_into_a_missing_directory_fails_naming_the_path() {
    let dir = scratch_dir("missing_dir");
    let path = dir.join("no_such_dir").join("out.exr");
    let error = write_exr(&path, &Image::new(4, 4)).unwrap_err();
    assert!(matches!(error, ImageError::Write { .. }), "{error:?}");
    assert!(
        error.to_string().contains(&path.display().to_string()),
        "{error}"
    );
    assert!(!path.exists());
    assert!(
        entries(&dir).is_empty(),
        "nothing created: {:?}",
        entries(&dir)
    );

    let png = dir.join("no_such_dir").join("out.png");
    let error = write_png_preview(&png, &Image::new(4, 4), 0.0).unwrap_err();
    assert!(
        error.to_string().contains(&png.display().to_string()),
        "{error}"
    );
}

#[test]
fn non_finite_pixels_are_refused_and_leave_nothing() {
    let dir = scratch_dir("non_finite");
    for (name, bad) in [
        ("nan.exr", f32::NAN),
        ("inf.exr", f32::INFINITY),
        ("ninf.exr", f32::NEG_INFINITY),
    ] {
        let mut image = Image::new(5, 4);
        image.pixels[2 * 5 + 3] = Rgb::new(0.5, bad, 0.5);
        let path = dir.join(name);
        let error = write_exr(&path, &image).unwrap_err();
        match &error {
            ImageError::NonFinite { x, y, .. } => assert_eq!((*x, *y), (3, 2)),
            other => panic!("expected NonFinite, got {other:?}"),
        }
        assert!(error.to_string().contains(name), "{error}");
    }
    assert!(
        entries(&dir).is_empty(),
        "no target and no temporary file: {:?}",
        entries(&dir)
    );
}

#[test]
fn failed_atomic_write_keeps_the_old_file_and_removes_the_temporary() {
    let dir = scratch_dir("atomic");
    let path = dir.join("stats.json");
    atomic_write(&path, |w| w.write_all(b"{\"old\": true}")).unwrap();
    let error = atomic_write(&path, |w| {
        w.write_all(b"{\"partial\": ")?;
        Err(io::Error::other("simulated failure"))
    })
    .unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("stats.json") && message.contains("simulated failure"),
        "{message}"
    );
    assert_eq!(fs::read_to_string(&path).unwrap(), "{\"old\": true}");
    assert_eq!(entries(&dir), ["stats.json"]);

    // A writer that fails on a fresh target leaves no target either.
    let fresh = dir.join("fresh.json");
    assert!(atomic_write(&fresh, |_| Err(io::Error::other("no"))).is_err());
    assert_eq!(entries(&dir), ["stats.json"]);
}

#[test]
fn png_preview_decodes_to_the_expected_srgb_values() {
    let dir = scratch_dir("png");
    // Linear value -> 8-bit sRGB (IEC 61966-2-1): 0.5 -> 0.735357 -> 188,
    // 0.18 -> 0.461356 -> 118, 0.002 -> 0.02584 -> 7 (linear segment), >= 1 -> 255.
    let linear = [0.0f32, 0.5, 0.18, 0.002, 1.0, 7.5, -1.0, 0.25];
    let expected_exposure_0 = [0u8, 188, 118, 7, 255, 255, 0, 137];
    let image = Image::from_fn(4, 2, |x, y| {
        let v = linear[y * 4 + x];
        Rgb::new(v, 0.5 * v, 0.0)
    });
    let path = dir.join("preview.png");
    write_png_preview(&path, &image, 0.0).unwrap();
    let (width, height, rgb, srgb_tagged) = decode_png(&path);
    assert_eq!((width, height), (4, 2));
    assert!(srgb_tagged, "the PNG carries an sRGB chunk");
    for (i, &expected) in expected_exposure_0.iter().enumerate() {
        assert_eq!(
            rgb[3 * i],
            expected,
            "red of pixel {i} (linear {})",
            linear[i]
        );
        assert_eq!(rgb[3 * i + 2], 0, "blue of pixel {i}");
    }
    // Green = 0.5 × red: one stop down, the same as exposure -1 on red.
    let darker = dir.join("darker.png");
    write_png_preview(&darker, &image, -1.0).unwrap();
    let (_, _, rgb_darker, _) = decode_png(&darker);
    for i in 0..8 {
        assert_eq!(rgb_darker[3 * i], rgb[3 * i + 1], "pixel {i}");
    }
    assert_eq!(entries(&dir), ["darker.png", "preview.png"]);
}

#[test]
fn png_rgb8_writes_the_given_bytes_and_rejects_a_wrong_length() {
    let dir = scratch_dir("png_rgb8");
    let bytes: Vec<u8> = (0..3 * 5 * 3).map(|i| (i * 17 % 256) as u8).collect();
    let path = dir.join("heat.png");
    write_png_rgb8(&path, 5, 3, &bytes).unwrap();
    let (width, height, rgb, _) = decode_png(&path);
    assert_eq!((width, height), (5, 3));
    assert_eq!(rgb, bytes);

    let bad = dir.join("bad.png");
    let error = write_png_rgb8(&bad, 5, 3, &bytes[1..]).unwrap_err();
    assert!(error.to_string().contains("bad.png"), "{error}");
    assert_eq!(entries(&dir), ["heat.png"]);
}

#[test]
fn crop_downsample_and_mean_luminance() {
    let image = Image::from_fn(4, 4, |x, y| Rgb::splat((y * 4 + x) as f32));
    let crop = image.crop(1, 2, 2, 2);
    assert_eq!(crop.pixels, [9.0, 10.0, 13.0, 14.0].map(Rgb::splat));
    let small = image.downsample(2);
    assert_eq!((small.width, small.height), (2, 2));
    // Mean of {0, 1, 4, 5} = 2.5, and so on.
    assert_eq!(small.pixels, [2.5, 4.5, 10.5, 12.5].map(Rgb::splat));
    // Grey: luminance = value (weights sum to 1 within f32 rounding).
    assert!((image.mean_luminance() - 7.5).abs() < 1e-5);
}

/// Decode an 8-bit RGB PNG: (width, height, bytes, has an sRGB chunk).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>, bool) {
    let file = io::BufReader::new(fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buffer.truncate(info.buffer_size());
    let srgb = reader.info().srgb.is_some();
    (info.width, info.height, buffer, srgb)
}

/// A 4 × 4 EXR written by radcache whose dataWindow is then set to `max`
/// (inclusive corner): the header's sizes are all that changes.
fn exr_with_data_window(dir: &Path, name: &str, max: (i32, i32)) -> PathBuf {
    let path = dir.join(name);
    let image = Image {
        width: 4,
        height: 4,
        pixels: vec![Rgb::splat(0.5); 16],
    };
    write_exr(&path, &image).unwrap();
    let mut bytes = fs::read(&path).unwrap();
    let key = b"dataWindow\0box2i\0";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("dataWindow attribute")
        + key.len()
        + 4;
    bytes[at + 8..at + 12].copy_from_slice(&max.0.to_le_bytes());
    bytes[at + 12..at + 16].copy_from_slice(&max.1.to_le_bytes());
    fs::write(&path, bytes).unwrap();
    path
}

/// A corrupted header declaring a huge image is refused before its pixels
/// are allocated (issue 22: a 60001² window made the reader allocate 43 GB
/// and abort): beyond the side ceiling, and within it but beyond what the
/// file's bytes can hold at its compression's largest expansion.
#[test]
fn exr_headers_declaring_more_than_the_file_holds_are_refused() {
    let dir = scratch_dir("huge_header");
    let huge = exr_with_data_window(&dir, "huge.exr", (60_000, 60_000));
    let message = read_exr(&huge).unwrap_err().to_string();
    assert!(
        message.contains("huge.exr") && message.contains("60001×60001"),
        "{message}"
    );
    let large = exr_with_data_window(&dir, "large.exr", (3999, 3999));
    let message = read_exr(&large).unwrap_err().to_string();
    assert!(
        message.contains("large.exr") && message.contains("largest expansion"),
        "{message}"
    );
}
