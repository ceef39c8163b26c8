//! Image I/O (placeholder interface; the image helper replaces this file).
use std::path::{Path, PathBuf};

use crate::color::Rgb;

/// Linear RGB image, row-major from the top row.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
}

/// Image read/write failure, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
}

pub fn read_exr(path: &Path) -> Result<Image, ImageError> {
    Err(ImageError::Io { path: path.to_path_buf(), message: "EXR reading not built yet".into() })
}

pub fn write_exr(path: &Path, _image: &Image) -> Result<(), ImageError> {
    Err(ImageError::Io { path: path.to_path_buf(), message: "EXR writing not built yet".into() })
}

pub fn write_png_preview(path: &Path, _image: &Image, _exposure_stops: f32) -> Result<(), ImageError> {
    Err(ImageError::Io { path: path.to_path_buf(), message: "PNG writing not built yet".into() })
}
