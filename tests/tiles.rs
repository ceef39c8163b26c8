//! Pixel windows: `render --tile` / `--crop` parts of the default scene,
//! joined by `radcache assemble`, give the full render's pixels bit for bit
//! (any thread count, a crop border through the area light's silhouette);
//! bad specs and bad part sets fail with one line, exit 1 and no output.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;

use support::cli::{radcache, repo, stderr, temp_dir};

use radcache::image_io::{read_exr, read_exr_window, Image};
use radcache::integrators::render_with;
use radcache::render::{emitter_edge_pixels, emitter_edge_pixels_in};
use radcache::scene::{self, SceneOptions};
use radcache::settings::{PixelWindow, RenderSettings};
use radcache::transport::primary_surface_emission;

const SCENE: &str = "scenes/cbox_glossy/cbox.gltf";

/// Renders the default scene at 32 × 32, 4 spp, to `out` with `extra` options.
fn render(out: &Path, extra: &[&str]) -> Output {
    let scene = repo(SCENE);
    let mut args = vec![
        "render",
        scene.as_str(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "4",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    radcache(&args)
}

fn ok(o: &Output) {
    assert!(o.status.success(), "radcache failed: {}", stderr(o));
}

/// Exit status 1, one `error:` line mentioning `needle`, no `out` left behind.
fn assert_fails(o: &Output, needle: &str, out: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "one line expected: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains(needle),
        "stderr should mention {needle:?}: {err}"
    );
    assert!(!out.exists(), "{} left behind", out.display());
}

/// The f32 bits of every pixel.
fn bits(image: &Image) -> Vec<[u32; 3]> {
    image
        .pixels
        .iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn tiles_and_crops_assemble_to_the_full_render() {
    let dir = temp_dir("tiles-assemble");
    let full = dir.join("full.exr");
    ok(&render(&full, &["--threads", "2"]));
    let full_image = read_exr(&full).unwrap();

    // Three bands (32 rows: 0..10, 10..21, 21..32), one thread each.
    let bands: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("band{i}.exr"))).collect();
    for (i, band) in bands.iter().enumerate() {
        let spec = format!("{}/3", i + 1);
        ok(&render(band, &["--tile", &spec, "--threads", "1"]));
    }
    let w = read_exr_window(&bands[1]).unwrap();
    assert_eq!((w.origin, w.display_size), ((0, 10), (32, 32)));
    assert_eq!((w.image.width, w.image.height), (32, 11));
    let joined = dir.join("joined.exr");
    let mut args = vec!["assemble", s(&joined)];
    args.extend(bands.iter().map(|b| s(b)));
    ok(&radcache(&args));
    assert_eq!(bits(&read_exr(&joined).unwrap()), bits(&full_image));
    // Same pixels through the same writer: the same file.
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(&full).unwrap()
    );

    // A crop on odd coordinates and the rest of the image around it, in
    // parts listed out of order; the crop at 1 and at 2 threads.
    let crop = PixelWindow {
        x0: 5,
        y0: 7,
        x1: 19,
        y1: 23,
    };
    let pieces = [
        (crop, "1"),
        (
            PixelWindow {
                y1: 7,
                ..PixelWindow::full(32, 32)
            },
            "2",
        ),
        (
            PixelWindow {
                x1: 5,
                y0: 7,
                y1: 23,
                ..PixelWindow::full(32, 32)
            },
            "2",
        ),
        (
            PixelWindow {
                x0: 19,
                y0: 7,
                y1: 23,
                ..PixelWindow::full(32, 32)
            },
            "1",
        ),
        (
            PixelWindow {
                y0: 23,
                ..PixelWindow::full(32, 32)
            },
            "2",
        ),
    ];
    let mut paths = Vec::new();
    for (k, (win, threads)) in pieces.iter().enumerate().rev() {
        let path = dir.join(format!("piece{k}.exr"));
        ok(&render(
            &path,
            &["--crop", &win.to_string(), "--threads", threads],
        ));
        paths.push(path);
    }
    let crop2 = dir.join("crop2.exr");
    ok(&render(&crop2, &["--crop", "5,7,19,23", "--threads", "2"]));
    let c1 = read_exr(&paths[4]).unwrap();
    assert_eq!((c1.width, c1.height), (14, 16));
    assert_eq!(bits(&c1), bits(&read_exr(&crop2).unwrap()));
    assert_eq!(bits(&c1), bits(&full_image.crop(5, 7, 14, 16)));
    let joined2 = dir.join("joined2.exr");
    let mut args = vec!["assemble", s(&joined2)];
    args.extend(paths.iter().map(|p| s(p)));
    ok(&radcache(&args));
    assert_eq!(bits(&read_exr(&joined2).unwrap()), bits(&full_image));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn crop_png_and_stats_hold_the_window() {
    let dir = temp_dir("tiles-png");
    let (exr, png, json) = (dir.join("c.exr"), dir.join("c.png"), dir.join("c.json"));
    ok(&render(
        &exr,
        &[
            "--crop",
            "3,4,10,9",
            "--png",
            s(&png),
            "--stats-json",
            s(&json),
        ],
    ));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let info = decoder.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (7, 5));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["crop"], serde_json::json!([3, 4, 10, 9]));
    assert_eq!(stats["width"], 32);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Crop borders through the light's silhouette: the windowed emitter-edge
/// pre-pass decides as the full one, where a pre-pass over the crop alone
/// would not, and the cropped render matches the full render.
#[test]
fn crop_border_through_the_light_silhouette_matches() {
    let scene = scene::load(Path::new(&repo(SCENE)), &SceneOptions::default(), None).unwrap();
    let (w, h) = (32, 32);
    let camera = scene.camera(None, w, h).unwrap();
    let sees: Vec<bool> = (0..w * h)
        .map(|i| {
            let p = glam::Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            primary_surface_emission(&scene, &camera.generate_ray(p)).max_element() > 0.0
        })
        .collect();
    let lit: Vec<usize> = (0..w * h).filter(|&i| sees[i]).collect();
    assert!(!lit.is_empty(), "the light is not seen at 32 x 32");
    let (ly0, ly1) = (lit[0] / w, lit[lit.len() - 1] / w);
    let lx0 = lit.iter().map(|i| i % w).min().unwrap();
    let lx1 = lit.iter().map(|i| i % w).max().unwrap();
    assert!(ly0 >= 1 && ly1 + 2 < h && lx0 >= 1 && lx1 + 2 < w);
    let crops = [
        // Top row just below the light: the lit row above is outside.
        PixelWindow {
            x0: lx0 - 1,
            y0: ly1 + 1,
            x1: w - 3,
            y1: h - 5,
        },
        // Left column just right of the light.
        PixelWindow {
            x0: lx1 + 1,
            y0: ly0 - 1,
            x1: w,
            y1: ly1 + 3,
        },
        // Borders through the light.
        PixelWindow {
            x0: (lx0 + lx1).div_ceil(2),
            y0: ly0,
            x1: w - 1,
            y1: ly1 + 2,
        },
    ];
    let full_edges = emitter_edge_pixels(&scene, &camera, w, h);
    for (k, crop) in crops.into_iter().enumerate() {
        let windowed = emitter_edge_pixels_in(&scene, &camera, w, h, crop);
        let mut expected = Vec::new();
        let mut border_cases = 0;
        for y in crop.y0..crop.y1 {
            for x in crop.x0..crop.x1 {
                expected.push(full_edges[y * w + x]);
                // Would a pre-pass over the crop alone decide otherwise?
                let (mut any, mut all) = (false, true);
                for yy in y.saturating_sub(1).max(crop.y0)..(y + 2).min(crop.y1) {
                    for xx in x.saturating_sub(1).max(crop.x0)..(x + 2).min(crop.x1) {
                        any |= sees[yy * w + xx];
                        all &= sees[yy * w + xx];
                    }
                }
                border_cases += usize::from((any && !all) != full_edges[y * w + x]);
            }
        }
        assert_eq!(windowed, expected, "crop {crop}");
        // The first two crops put lit pixels just outside their border.
        assert!(
            k == 2 || border_cases > 0,
            "the crop {crop} does not test the border"
        );
    }

    let settings = RenderSettings {
        width: w,
        height: h,
        spp: 4,
        ..RenderSettings::default()
    };
    let full = render_with(&scene, &camera, &settings, false);
    for (crop, threads) in crops.iter().flat_map(|&c| [(c, 1), (c, 2)]) {
        let cropped = render_with(
            &scene,
            &camera,
            &RenderSettings {
                crop: Some(crop),
                threads: Some(threads),
                ..settings.clone()
            },
            false,
        );
        assert_eq!(cropped.window, crop);
        let expected = full
            .image
            .crop(crop.x0, crop.y0, crop.width(), crop.height());
        assert_eq!(
            bits(&cropped.image),
            bits(&expected),
            "{crop}, {threads} threads"
        );
        let var = full
            .variance
            .crop(crop.x0, crop.y0, crop.width(), crop.height());
        assert_eq!(bits(&cropped.variance), bits(&var));
    }
}

#[test]
fn bad_tiles_and_crops_fail_cleanly() {
    let dir = temp_dir("tiles-bad");
    let out = dir.join("out.exr");
    for (spec, needle) in [
        (["--tile", "5/4"], "--tile 5/4"),
        (["--tile", "0/2"], "--tile 0/2"),
        (["--tile", "a/b"], "--tile \"a/b\""),
        (["--tile", "1/33"], "image height 32"),
        (["--crop", "0,0,33,8"], "outside the 32x32 image"),
        (["--crop", "4,4,4,9"], "empty"),
        (["--crop", "9,4,3,9"], "empty"),
        (["--crop", "1,2,3"], "X0,Y0,X1,Y1"),
    ] {
        assert_fails(&render(&out, &spec), needle, &out);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn assemble_refuses_overlaps_gaps_and_mixed_sizes() {
    let dir = temp_dir("tiles-assemble-bad");
    let part = |name: &str, extra: &[&str]| {
        let p = dir.join(name);
        ok(&render(&p, extra));
        p
    };
    let top = part("top.exr", &["--crop", "0,0,32,12"]);
    let over = part("over.exr", &["--crop", "0,10,32,32"]);
    let low = part("low.exr", &["--crop", "0,12,32,32"]);
    let holed = part("holed.exr", &["--crop", "0,12,31,32"]);
    let small = dir.join("small.exr");
    ok(&radcache(&[
        "render",
        &repo(SCENE),
        "-o",
        s(&small),
        "--width",
        "16",
        "--height",
        "16",
        "--spp",
        "1",
        "--quiet",
        "--crop",
        "0,12,16,16",
    ]));
    let out = dir.join("out.exr");
    let assemble = |parts: &[&PathBuf]| {
        let mut args = vec!["assemble", s(&out)];
        args.extend(parts.iter().map(|p| s(p)));
        radcache(&args)
    };
    let o = assemble(&[&top, &over]);
    assert_fails(&o, "overlap: pixels x 0..32, rows 10..12", &out);
    assert!(stderr(&o).contains("top.exr") && stderr(&o).contains("over.exr"));
    assert_fails(&assemble(&[&top, &holed]), "pixel (31, 12)", &out);
    assert_fails(&assemble(&[&low]), "pixel (0, 0)", &out);
    assert_fails(&assemble(&[&top, &small]), "16x16", &out);
    ok(&assemble(&[&low, &top]));
    let _ = std::fs::remove_dir_all(&dir);
}
