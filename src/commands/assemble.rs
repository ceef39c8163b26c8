//! `radcache assemble OUT.exr PARTS…`: the EXRs of `render --crop` / `--tile`
//! windows of one image joined into the full image. The parts must share one
//! display window and cover it exactly once (no overlap, no gap); their f32
//! pixels are copied unchanged and the result written atomically.

use std::path::{Path, PathBuf};

use super::check_output;
use crate::cli::AssembleArgs;
use crate::error::Error;
use crate::image_io::{self, ExrWindow, Image, MAX_EXR_PIXELS, MAX_EXR_SIDE};
use crate::settings::PixelWindow;

/// Read the parts, check their windows, write the full image.
pub fn run(args: &AssembleArgs) -> Result<(), Error> {
    check_output(&args.output, "exr")?;
    let mut parts: Vec<(PathBuf, ExrWindow)> = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        let part = image_io::read_exr_window(path)?;
        if let Some((first, f)) = parts.first() {
            if f.display_size != part.display_size {
                return Err(Error::Usage(format!(
                    "{} is a window of a {}x{} image, {} of a {}x{} one",
                    first.display(),
                    f.display_size.0,
                    f.display_size.1,
                    path.display(),
                    part.display_size.0,
                    part.display_size.1
                )));
            }
        }
        parts.push((path.clone(), part));
    }
    let Some((_, first)) = parts.first() else {
        return Err(Error::Usage("assemble needs at least one part".into()));
    };
    let (w, h) = first.display_size;
    if w > MAX_EXR_SIDE || h > MAX_EXR_SIDE || w.saturating_mul(h) > MAX_EXR_PIXELS {
        return Err(Error::Usage(format!(
            "the parts' {w}x{h} display window is beyond the {MAX_EXR_SIDE}-pixel side \
             and {MAX_EXR_PIXELS}-pixel limits"
        )));
    }
    let windows: Vec<PixelWindow> = parts.iter().map(|(_, p)| window_of(p)).collect();
    check_coverage(&args.parts, &windows, w, h)?;

    let mut full = Image::new(w, h);
    for ((_, part), win) in parts.iter().zip(&windows) {
        for y in 0..win.height() {
            let row = &part.image.pixels[y * win.width()..(y + 1) * win.width()];
            let start = (win.y0 + y) * w + win.x0;
            full.pixels[start..start + win.width()].copy_from_slice(row);
        }
    }
    image_io::write_exr(&args.output, &full)?;
    Ok(())
}

/// The full-image pixels a part holds.
fn window_of(part: &ExrWindow) -> PixelWindow {
    PixelWindow {
        x0: part.origin.0,
        y0: part.origin.1,
        x1: part.origin.0 + part.image.width,
        y1: part.origin.1 + part.image.height,
    }
}

/// Refuse overlapping windows (naming both parts and the common pixels) and a
/// gap (naming its first pixel in scan-line order).
fn check_coverage(
    paths: &[PathBuf],
    windows: &[PixelWindow],
    w: usize,
    h: usize,
) -> Result<(), Error> {
    let name = |i: usize| {
        paths
            .get(i)
            .map_or(Path::new("?"), |p| p.as_path())
            .display()
    };
    for (i, a) in windows.iter().enumerate() {
        for (j, b) in windows.iter().enumerate().skip(i + 1) {
            if let Some(c) = a.intersect(b) {
                return Err(Error::Usage(format!(
                    "{} and {} overlap: pixels x {}..{}, rows {}..{}",
                    name(i),
                    name(j),
                    c.x0,
                    c.x1,
                    c.y0,
                    c.y1
                )));
            }
        }
    }
    // Without overlaps, a gap exists iff the areas fall short of the image's.
    let covered: usize = windows.iter().map(|v| v.width() * v.height()).sum();
    if covered == w * h {
        return Ok(());
    }
    for y in 0..h {
        let mut spans: Vec<(usize, usize)> = windows
            .iter()
            .filter(|v| (v.y0..v.y1).contains(&y))
            .map(|v| (v.x0, v.x1))
            .collect();
        spans.sort_unstable();
        let mut x = 0;
        for (x0, x1) in spans {
            if x0 > x {
                break;
            }
            x = x1;
        }
        if x < w {
            return Err(Error::Usage(format!(
                "the parts leave a gap: no part covers pixel ({x}, {y}) of the {w}x{h} image"
            )));
        }
    }
    Ok(())
}
