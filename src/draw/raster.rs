//! [`Raster`]: an 8-bit RGB picture (what the PNG writer takes), with
//! aliased pixel plotting, circle outlines and panel compositing ([`grid`]).

use std::f32::consts::PI;

/// An 8-bit RGB picture, rows from the top, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    width: usize,
    height: usize,
    bytes: Vec<u8>,
}

impl Raster {
    /// A `width` × `height` picture filled with `colour`.
    pub fn new(width: usize, height: usize, colour: [u8; 3]) -> Raster {
        Raster {
            width,
            height,
            bytes: colour.repeat(width * height),
        }
    }

    /// The picture whose RGB bytes are `bytes` (rows from the top).
    ///
    /// # Panics
    /// If `bytes` does not hold 3 × `width` × `height` values.
    pub fn from_bytes(width: usize, height: usize, bytes: Vec<u8>) -> Raster {
        assert_eq!(
            bytes.len(),
            3 * width * height,
            "{width}×{height} RGB raster from {} bytes",
            bytes.len()
        );
        Raster {
            width,
            height,
            bytes,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// (width, height, RGB bytes), as [`crate::image_io::write_png_rgb8`] takes them.
    pub fn into_parts(self) -> (usize, usize, Vec<u8>) {
        (self.width, self.height, self.bytes)
    }

    /// Set pixel (x, y) to `colour`; nothing outside the picture.
    pub fn put(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.bytes[i..i + 3].copy_from_slice(&colour);
        }
    }

    /// A one-pixel circle outline of `radius` about (cx, cy) (pixel
    /// coordinates): about one point per pixel of circumference (8 to 4096),
    /// each put at the pixel containing it.
    pub fn circle(&mut self, cx: f32, cy: f32, radius: f32, colour: [u8; 3]) {
        let steps = ((2.0 * PI * radius).ceil() as usize).clamp(8, 4096);
        for s in 0..steps {
            let a = 2.0 * PI * s as f32 / steps as f32;
            self.put(
                (cx + radius * a.cos()).floor() as i64,
                (cy + radius * a.sin()).floor() as i64,
                colour,
            );
        }
    }

    /// Copy `tile` into this picture with its top-left corner at (x, y),
    /// clipped to this picture.
    pub fn paste(&mut self, x: usize, y: usize, tile: &Raster) {
        if x >= self.width {
            return;
        }
        let w = tile.width.min(self.width - x);
        for row in 0..tile.height.min(self.height.saturating_sub(y)) {
            let dst = 3 * ((y + row) * self.width + x);
            let src = 3 * row * tile.width;
            self.bytes[dst..dst + 3 * w].copy_from_slice(&tile.bytes[src..src + 3 * w]);
        }
    }
}

/// Panels side by side: `tiles` (all the size of the first) in rows of
/// `columns`, left to right and top to bottom, `gap` pixels of `background`
/// between them (none around). An empty list gives an empty picture.
pub fn grid(tiles: &[Raster], columns: usize, gap: usize, background: [u8; 3]) -> Raster {
    let (Some(first), true) = (tiles.first(), columns > 0) else {
        return Raster::new(0, 0, background);
    };
    let (w, h) = (first.width, first.height);
    let rows = tiles.len().div_ceil(columns);
    let columns = columns.min(tiles.len());
    let mut out = Raster::new(
        columns * w + (columns - 1) * gap,
        rows * h + (rows - 1) * gap,
        background,
    );
    for (k, tile) in tiles.iter().enumerate() {
        out.paste((k % columns) * (w + gap), (k / columns) * (h + gap), tile);
    }
    out
}
