//! [`Canvas`]: anti-aliased vector drawing (polylines, rectangles, text) in
//! floating-point display values, quantised to a [`Raster`] at the end.

use super::font::{glyph, ADVANCE, GLYPH_WIDTH};
use super::Raster;

/// An RGB canvas of display values in [0, 1] (blended linearly; rows from the
/// top). Drawing outside it is clipped.
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<[f32; 3]>,
}

impl Canvas {
    /// A `width` × `height` canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: [f32; 3]) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![background; width * height],
        }
    }

    /// Blend `colour` over pixel (x, y) with opacity `alpha` (clamped to 1;
    /// nothing at alpha ≤ 0 or outside the canvas).
    pub fn blend(&mut self, x: i64, y: i64, colour: [f32; 3], alpha: f32) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 || alpha <= 0.0 {
            return;
        }
        let p = &mut self.pixels[y as usize * self.width + x as usize];
        for c in 0..3 {
            p[c] += (colour[c] - p[c]) * alpha.min(1.0);
        }
    }

    /// An anti-aliased polyline of `width` pixels through `points` (pixel
    /// coordinates; coverage = max over segments, so joints are not doubled).
    pub fn stroke(&mut self, points: &[(f32, f32)], colour: [f32; 3], width: f32) {
        if points.len() < 2 || self.width == 0 || self.height == 0 {
            return;
        }
        let r = 0.5 * width;
        let pad = r + 1.0;
        let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for &(x, y) in points {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        let bx0 = ((x0 - pad).floor().max(0.0)) as usize;
        let by0 = ((y0 - pad).floor().max(0.0)) as usize;
        let bx1 = ((x1 + pad).ceil().max(0.0) as usize).min(self.width - 1);
        let by1 = ((y1 + pad).ceil().max(0.0) as usize).min(self.height - 1);
        if bx0 > bx1 || by0 > by1 {
            return;
        }
        let w = bx1 - bx0 + 1;
        let mut coverage = vec![0f32; w * (by1 - by0 + 1)];
        for s in points.windows(2) {
            let ((ax, ay), (bx, by)) = (s[0], s[1]);
            let sx0 = ((ax.min(bx) - pad).floor().max(bx0 as f32)) as usize;
            let sx1 = ((ax.max(bx) + pad).ceil().min(bx1 as f32)) as usize;
            let sy0 = ((ay.min(by) - pad).floor().max(by0 as f32)) as usize;
            let sy1 = ((ay.max(by) + pad).ceil().min(by1 as f32)) as usize;
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = (dx * dx + dy * dy).max(1e-12);
            for py in sy0..=sy1 {
                for px in sx0..=sx1 {
                    let (qx, qy) = (px as f32 + 0.5 - ax, py as f32 + 0.5 - ay);
                    let t = ((qx * dx + qy * dy) / len2).clamp(0.0, 1.0);
                    let (ex, ey) = (qx - t * dx, qy - t * dy);
                    let d = (ex * ex + ey * ey).sqrt();
                    let c = (r + 0.5 - d).clamp(0.0, 1.0);
                    let cell = &mut coverage[(py - by0) * w + (px - bx0)];
                    *cell = cell.max(c);
                }
            }
        }
        for (i, &c) in coverage.iter().enumerate() {
            if c > 0.0 {
                let (x, y) = (bx0 + i % w, by0 + i / w);
                self.blend(x as i64, y as i64, colour, c);
            }
        }
    }

    /// Fill the `w` × `h` rectangle with top-left corner (x, y) with `colour`.
    pub fn fill_rect(&mut self, x: usize, y: usize, w: usize, h: usize, colour: [f32; 3]) {
        for py in y..(y + h).min(self.height) {
            for px in x..(x + w).min(self.width) {
                self.pixels[py * self.width + px] = colour;
            }
        }
    }

    /// `text` in the 5×7 font ([`super::font`]) scaled by `scale`, top-left
    /// at (x, y); returns the x after the last character.
    pub fn text(
        &mut self,
        x: usize,
        y: usize,
        text: &str,
        scale: usize,
        colour: [f32; 3],
    ) -> usize {
        let mut cx = x;
        for ch in text.chars() {
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..GLYPH_WIDTH {
                    if bits & (0b10000 >> col) != 0 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.blend(
                                    (cx + col * scale + sx) as i64,
                                    (y + row * scale + sy) as i64,
                                    colour,
                                    1.0,
                                );
                            }
                        }
                    }
                }
            }
            cx += ADVANCE * scale;
        }
        cx
    }

    /// The canvas in 8 bits per channel (round to nearest, clamped to [0, 1]).
    pub fn to_raster(&self) -> Raster {
        let bytes = self
            .pixels
            .iter()
            .flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8))
            .collect();
        Raster::from_bytes(self.width, self.height, bytes)
    }
}
