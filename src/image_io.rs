//! Image buffers and their files: OpenEXR (linear radiance) and PNG (previews, heat maps).
//!
//! References: OpenEXR file layout (Kainz, Bogart & Stanczyk, "Technical
//! Introduction to OpenEXR", ILM 2004–2013) as implemented by the `exr` crate;
//! PNG 1.2 (ISO/IEC 15948:2004) as implemented by the `png` crate; the sRGB
//! transfer function of IEC 61966-2-1 ([`crate::color::linear_to_srgb`]).
//!
//! Conventions:
//! - [`Image`] holds linear Rec.709 RGB ([`Rgb`], `f32`), row-major, rows from the
//!   top (`pixels[y * width + x]`, y = 0 is the top row), the same order as EXR
//!   scan lines and PNG rows.
//! - EXR is read from the first layer that has `R`, `G` and `B` channels; f16, f32
//!   and u32 samples are converted to f32, alpha and other channels are ignored.
//!   EXR is written as one layer of f32 `R`, `G`, `B`, ZIP (16-line) compressed.
//! - PNG previews are 8-bit sRGB: value × 2^exposure, clamped to [0, 1], sRGB
//!   encoded, rounded to the nearest of 255 levels ([`Image::to_srgb8`]).
//! - Every write is atomic ([`atomic_write`]): a temporary file `.NAME.tmp.PID.N`
//!   beside the target is written, flushed, synced and renamed over the target. On
//!   failure the temporary file is removed and the target is left as it was (absent
//!   if it did not exist). [`write_exr`] refuses NaN and infinite pixels: the
//!   renderer filters them out before, this is a last guard.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::color::{linear_to_srgb, luminance, Rgb};

/// Linear RGB image, row-major from the top row.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
}

/// Image read/write failure; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The EXR file could not be opened or decoded.
    #[error("{path}: cannot read EXR: {source}")]
    ReadExr {
        path: PathBuf,
        source: exr::error::Error,
    },
    /// No layer of the EXR file has all of the R, G and B channels.
    #[error("{path}: no EXR layer has R, G and B channels (channels found: {found})")]
    MissingChannels { path: PathBuf, found: String },
    /// Refused to write an image with a NaN or infinite sample.
    #[error("{path}: refusing to write non-finite pixel ({x}, {y}) = {value}")]
    NonFinite {
        path: PathBuf,
        x: usize,
        y: usize,
        value: Rgb,
    },
    /// The pixel buffer does not hold width × height pixels, or the size does not
    /// fit the file format.
    #[error("{path}: invalid image size: {message}")]
    InvalidSize { path: PathBuf, message: String },
    /// Creating, writing, syncing or renaming the file failed.
    #[error("{path}: cannot write: {source}")]
    Write { path: PathBuf, source: io::Error },
}

impl Image {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![Rgb::ZERO; width * height],
        }
    }

    /// An image whose pixel (x, y) is `f(x, y)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> Rgb) -> Self {
        let mut pixels = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                pixels.push(f(x, y));
            }
        }
        Self {
            width,
            height,
            pixels,
        }
    }

    /// Pixel (x, y); y = 0 is the top row. Panics outside the image.
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the image"
        );
        self.pixels[y * self.width + x]
    }

    /// Mean Rec.709 luminance ([`crate::color::luminance`] per pixel, summed in
    /// f64). NaN for an empty image.
    pub fn mean_luminance(&self) -> f64 {
        let sum: f64 = self.pixels.iter().map(|&p| f64::from(luminance(p))).sum();
        sum / self.pixels.len() as f64
    }

    /// The first pixel (in scan-line order) that has a NaN or infinite channel.
    pub fn first_non_finite(&self) -> Option<(usize, usize, Rgb)> {
        let index = self.pixels.iter().position(|p| !p.is_finite())?;
        Some((index % self.width, index / self.width, self.pixels[index]))
    }

    /// The `width` × `height` window whose top-left pixel is (x0, y0). Panics if
    /// the window does not lie inside the image.
    pub fn crop(&self, x0: usize, y0: usize, width: usize, height: usize) -> Image {
        assert!(
            x0 + width <= self.width && y0 + height <= self.height,
            "crop {width}×{height} at ({x0}, {y0}) outside a {}×{} image",
            self.width,
            self.height
        );
        Image::from_fn(width, height, |x, y| self.get(x0 + x, y0 + y))
    }

    /// Box-filtered reduction by an integer `factor`: each output pixel is the mean
    /// of a `factor` × `factor` block. Rows and columns that do not fill a whole
    /// block are dropped. Panics if `factor` is 0.
    pub fn downsample(&self, factor: usize) -> Image {
        assert!(factor > 0, "downsample factor must be positive");
        let scale = 1.0 / (factor * factor) as f32;
        Image::from_fn(self.width / factor, self.height / factor, |x, y| {
            let mut sum = Rgb::ZERO;
            for dy in 0..factor {
                for dx in 0..factor {
                    sum += self.get(x * factor + dx, y * factor + dy);
                }
            }
            sum * scale
        })
    }

    /// 8-bit sRGB, 3 bytes per pixel, rows from the top: each channel is multiplied
    /// by 2^`exposure_stops`, clamped to [0, 1], sRGB encoded and rounded to the
    /// nearest level. NaN becomes 0. This is the PNG preview's tone mapping.
    pub fn to_srgb8(&self, exposure_stops: f32) -> Vec<u8> {
        let scale = exposure_stops.exp2();
        let encode = |v: f32| (linear_to_srgb(v * scale) * 255.0 + 0.5) as u8;
        self.pixels
            .iter()
            .flat_map(|p| [encode(p.x), encode(p.y), encode(p.z)])
            .collect()
    }

    /// Check that the buffer holds `width × height` pixels, naming `path` if not.
    fn check_size(&self, path: &Path) -> Result<(), ImageError> {
        if self.pixels.len() == self.width * self.height {
            Ok(())
        } else {
            Err(ImageError::InvalidSize {
                path: path.to_path_buf(),
                message: format!(
                    "{} pixels in the buffer of a {}×{} image",
                    self.pixels.len(),
                    self.width,
                    self.height
                ),
            })
        }
    }
}

/// Read the first layer of an EXR file that has R, G and B channels (f16, f32 or
/// u32 samples, converted to f32). Alpha and other channels are ignored.
///
/// The image returned holds the layer's data window only: for a file whose
/// data window is not its display window (a `--crop` or `--tile` render) that
/// is the window's pixels, not the full image; [`read_exr_window`] also tells
/// where the window lies.
pub fn read_exr(path: &Path) -> Result<Image, ImageError> {
    Ok(read_rgb_layer(path)?.0)
}

/// An EXR layer's pixels and where they lie in the file's display window.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrWindow {
    /// The data window's pixels.
    pub image: Image,
    /// Top-left pixel of the data window, relative to the display window's.
    pub origin: (usize, usize),
    /// Size (width, height) of the display window.
    pub display_size: (usize, usize),
}

/// [`read_exr`], also returning the data window's place in the display
/// window. Refuses a data window that reaches outside the display window.
pub fn read_exr_window(path: &Path) -> Result<ExrWindow, ImageError> {
    let (image, display, data) = read_rgb_layer(path)?;
    // In i64: the i32 positions and sizes cannot overflow there.
    let (dx, dy) = (
        i64::from(data.0) - i64::from(display.position.x()),
        i64::from(data.1) - i64::from(display.position.y()),
    );
    let (dw, dh) = (display.size.width(), display.size.height());
    let inside = dx >= 0
        && dy >= 0
        && dx + image.width as i64 <= dw as i64
        && dy + image.height as i64 <= dh as i64;
    if !inside {
        return Err(ImageError::InvalidSize {
            path: path.to_path_buf(),
            message: format!(
                "the {}×{} data window at ({}, {}) reaches outside the {dw}×{dh} display window at ({}, {})",
                image.width,
                image.height,
                data.0,
                data.1,
                display.position.x(),
                display.position.y()
            ),
        });
    }
    Ok(ExrWindow {
        image,
        origin: (dx as usize, dy as usize),
        display_size: (dw, dh),
    })
}

/// The first RGB layer's pixels, the display window and the layer's position.
fn read_rgb_layer(
    path: &Path,
) -> Result<(Image, exr::meta::attribute::IntegerBounds, (i32, i32)), ImageError> {
    use exr::prelude::{read, MetaData, ReadChannels, ReadLayers, ReadSpecificChannel, Text, Vec2};

    let read_error = |source| ImageError::ReadExr {
        path: path.to_path_buf(),
        source,
    };

    // Look at the headers first so that a missing channel gets a useful message.
    // A panic inside the exr crate is an error naming the file (limits.rs).
    let panicked = |message: String| {
        read_error(exr::error::Error::Invalid(
            format!("the exr crate panicked: {message}").into(),
        ))
    };
    let meta = crate::limits::contain_panic(|| MetaData::read_from_file(path, false))
        .map_err(panicked)?
        .map_err(read_error)?;
    let has_rgb = meta.headers.iter().any(|header| {
        ["R", "G", "B"].iter().all(|name| {
            header
                .channels
                .find_index_of_channel(&Text::from(*name))
                .is_some()
        })
    });
    check_exr_size(path, &meta)?;
    if !has_rgb {
        let found: Vec<String> = meta
            .headers
            .iter()
            .flat_map(|header| header.channels.list.iter().map(|c| c.name.to_string()))
            .collect();
        return Err(ImageError::MissingChannels {
            path: path.to_path_buf(),
            found: found.join(", "),
        });
    }

    let exr_image = crate::limits::contain_panic(|| {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .specific_channels()
            .required("R")
            .required("G")
            .required("B")
            .collect_pixels(
                |size: Vec2<usize>, _channels| Image::new(size.width(), size.height()),
                |image: &mut Image, position: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                    let width = image.width;
                    image.pixels[position.y() * width + position.x()] = Rgb::new(r, g, b);
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
    })
    .map_err(panicked)?
    .map_err(read_error)?;
    let display = exr_image.attributes.display_window;
    let data = exr_image.layer_data.attributes.layer_position;
    Ok((
        exr_image.layer_data.channel_data.pixels,
        display,
        (data.x(), data.y()),
    ))
}

/// Largest EXR layer radcache reads (environment maps, `compare` inputs):
/// the render's own limits, so an image that could never be rendered or
/// compared is refused before its pixels are allocated.
pub const MAX_EXR_SIDE: usize = crate::settings::MAX_RESOLUTION;
/// Largest EXR layer in pixels (see [`MAX_EXR_SIDE`]).
pub const MAX_EXR_PIXELS: usize = crate::settings::MAX_PIXELS;

/// The most a file of each EXR compression can expand: its raw pixel bytes
/// over its compressed bytes (`None`: no bound is known, the pixel ceiling
/// alone applies). Uncompressed 1; RLE 64 (a run of 128 bytes in 2);
/// deflate, the last stage of ZIP, ZIPS and PXR24, at most 1032:1 (RFC 1951:
/// a 258-byte match in two bits at best); PIZ's Huffman stage with its
/// run-length code, 255 repeats of a code in about two bytes, under the same
/// 1032; B44/B44A at least 3 bytes per 4 × 4 block of 2-byte samples.
fn max_expansion(compression: exr::compression::Compression) -> Option<u64> {
    use exr::compression::Compression as C;
    match compression {
        C::Uncompressed => Some(1),
        C::RLE => Some(64),
        C::ZIP1 | C::ZIP16 | C::PXR24 | C::PIZ => Some(1032),
        C::B44 | C::B44A => Some(11),
        _ => None,
    }
}

/// Refuses a header whose layer exceeds the size ceilings, or whose raw
/// pixel bytes a file of this length could not hold at its compression's
/// largest expansion — before anything is allocated for it.
fn check_exr_size(path: &Path, meta: &exr::meta::MetaData) -> Result<(), ImageError> {
    let invalid = |message: String| ImageError::InvalidSize {
        path: path.to_path_buf(),
        message,
    };
    let file_len = std::fs::metadata(path).map_or(0, |m| m.len());
    for header in &meta.headers {
        let (w, h) = (header.layer_size.width(), header.layer_size.height());
        if w > MAX_EXR_SIDE || h > MAX_EXR_SIDE || w.saturating_mul(h) > MAX_EXR_PIXELS {
            return Err(invalid(format!(
                "the header declares {w}×{h} pixels, beyond the {MAX_EXR_SIDE}-pixel side \
                 and {MAX_EXR_PIXELS}-pixel limits"
            )));
        }
        let raw = (w as u64)
            .saturating_mul(h as u64)
            .saturating_mul(header.channels.bytes_per_pixel as u64);
        if let Some(ratio) = max_expansion(header.compression) {
            if raw > file_len.saturating_mul(ratio) {
                return Err(invalid(format!(
                    "the header declares {w}×{h} pixels ({raw} bytes), more than a \
                     {file_len}-byte file can hold at {:?}'s largest expansion ({ratio}:1)",
                    header.compression
                )));
            }
        }
    }
    Ok(())
}

/// Write `image` as a linear f32 RGB EXR (ZIP compression), atomically. Refuses
/// images with NaN or infinite samples.
pub fn write_exr(path: &Path, image: &Image) -> Result<(), ImageError> {
    write_exr_window(path, image, (0, 0), (image.width, image.height))
}

/// [`write_exr`] of a window of a larger image: `image` holds the pixels whose
/// top-left one is `origin` of a `full_size` (width, height) image; the file's
/// data window is that window and its display window the full image (a full
/// image writes exactly the bytes of [`write_exr`]). Refuses a window that
/// does not lie inside the full image.
pub fn write_exr_window(
    path: &Path,
    image: &Image,
    origin: (usize, usize),
    full_size: (usize, usize),
) -> Result<(), ImageError> {
    use exr::prelude::{
        Encoding, ImageAttributes, IntegerBounds, Layer, LayerAttributes, SpecificChannels, Vec2,
        WritableImage,
    };

    image.check_size(path)?;
    let invalid = |message: String| ImageError::InvalidSize {
        path: path.to_path_buf(),
        message,
    };
    if image.width == 0 || image.height == 0 {
        return Err(invalid("EXR needs at least one pixel".into()));
    }
    let fits = |o: usize, n: usize, full: usize| {
        o.checked_add(n).is_some_and(|end| end <= full) && i32::try_from(full).is_ok()
    };
    if !fits(origin.0, image.width, full_size.0) || !fits(origin.1, image.height, full_size.1) {
        return Err(invalid(format!(
            "a {}×{} window at ({}, {}) does not fit a {}×{} image",
            image.width, image.height, origin.0, origin.1, full_size.0, full_size.1
        )));
    }
    if let Some((x, y, value)) = image.first_non_finite() {
        return Err(ImageError::NonFinite {
            path: path.to_path_buf(),
            x: origin.0 + x,
            y: origin.1 + y,
            value,
        });
    }

    let channels = SpecificChannels::rgb(|position: Vec2<usize>| {
        let p = image.pixels[position.y() * image.width + position.x()];
        (p.x, p.y, p.z)
    });
    // Both fit i32: they are at most the full size, checked above.
    let position = Vec2(origin.0 as i32, origin.1 as i32);
    let layer = Layer::new(
        (image.width, image.height),
        LayerAttributes {
            layer_position: position,
            ..LayerAttributes::default()
        },
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    let display = IntegerBounds::new(Vec2(0, 0), Vec2(full_size.0, full_size.1));
    let exr_image = exr::image::Image::new(ImageAttributes::new(display), layer);
    atomic_write(path, |writer| {
        exr_image.write().to_buffered(writer).map_err(|e| match e {
            exr::error::Error::Io(io_error) => io_error,
            other => io::Error::other(other),
        })
    })
}

/// Write an 8-bit sRGB PNG preview of `image` multiplied by 2^`exposure_stops`
/// (see [`Image::to_srgb8`]), atomically.
pub fn write_png_preview(
    path: &Path,
    image: &Image,
    exposure_stops: f32,
) -> Result<(), ImageError> {
    image.check_size(path)?;
    write_png_rgb8(
        path,
        image.width,
        image.height,
        &image.to_srgb8(exposure_stops),
    )
}

/// Write 8-bit RGB bytes (3 per pixel, rows from the top, already sRGB encoded:
/// previews, heat maps) as a PNG tagged sRGB, atomically.
pub fn write_png_rgb8(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> Result<(), ImageError> {
    let invalid = |message: String| ImageError::InvalidSize {
        path: path.to_path_buf(),
        message,
    };
    if rgb.len() != width * height * 3 {
        return Err(invalid(format!(
            "{} bytes for a {width}×{height} RGB image (expected {})",
            rgb.len(),
            width * height * 3
        )));
    }
    let (Ok(png_width), Ok(png_height)) = (u32::try_from(width), u32::try_from(height)) else {
        return Err(invalid(format!("{width}×{height} is too large for PNG")));
    };
    if width == 0 || height == 0 {
        return Err(invalid("PNG needs at least one pixel".into()));
    }
    atomic_write(path, |writer| {
        let mut encoder = png::Encoder::new(writer, png_width, png_height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut png_writer = encoder.write_header()?;
        png_writer.write_image_data(rgb)?;
        png_writer.finish()?;
        Ok(())
    })
}

/// Distinguishes temporary files of concurrent writes from one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Write a file atomically: `write` fills a temporary file `.NAME.tmp.PID.N` in
/// the target's directory, which is then flushed, synced to disk and renamed over
/// `path`. If `write` or any step fails, the temporary file is removed, the
/// target is left untouched, and the error names `path`.
///
/// The writer is seekable because EXR needs it; any `io::Write` user (JSON, text)
/// can ignore that, e.g. `atomic_write(p, |w| serde_json::to_writer(w, &v).map_err(Into::into))`.
pub fn atomic_write<F>(path: &Path, write: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let write_error = |source| ImageError::Write {
        path: path.to_path_buf(),
        source,
    };
    let Some(file_name) = path.file_name() else {
        return Err(write_error(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path names no file",
        )));
    };
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let temp_path = directory.join(format!(
        ".{}.tmp.{}.{}",
        file_name.to_string_lossy(),
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));

    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp_path)
        .map_err(write_error)?;
    let result = fill_and_sync(file, write).and_then(|()| fs::rename(&temp_path, path));
    if let Err(error) = result {
        // The write already failed; a failure to clean up cannot be reported better.
        let _ = fs::remove_file(&temp_path);
        return Err(write_error(error));
    }
    // Make the rename itself durable (best effort: not every platform can open a
    // directory for syncing).
    if let Ok(dir) = File::open(directory) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// Run `write` on a buffered `file`, then flush and fsync it.
fn fill_and_sync<F>(file: File, write: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    writer.flush()?;
    let file = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()
}
