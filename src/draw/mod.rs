//! Raster drawing shared by every picture radcache writes besides renders:
//! the polar plots of `brdf plot` (`brdf::library::plot`), the side-by-side
//! panels of `validate --png` (`validate.rs`) and the record-placement view
//! of `render --debug-records` (`cache::debug`). Callers decide what to draw;
//! this module owns how.
//!
//! - [`Canvas`]: anti-aliased polylines, filled rectangles and text in
//!   floating-point display values, quantised to a [`Raster`] at the end.
//! - [`Raster`]: 8-bit RGB pixels — aliased points and circle outlines,
//!   pasting, and [`grid`] compositing of equal-sized panels.
//! - [`font`]: the built-in 5×7 bitmap font, so no font or drawing crate is
//!   needed.
//!
//! Colours are display values (sRGB-encoded, as written to the PNG); nothing
//! here tone-maps (renders become display values through
//! [`crate::image_io::Image::to_srgb8`]). Heat maps are FLIP's own colour map
//! (`compare.rs`). This module imports nothing else from the crate.

mod canvas;
pub mod font;
mod raster;

pub use canvas::Canvas;
pub use raster::{grid, Raster};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_places_panels_row_by_row_with_gaps() {
        let tiles: Vec<Raster> = (0..5u8).map(|k| Raster::new(2, 1, [k; 3])).collect();
        let out = grid(&tiles, 3, 1, [9; 3]);
        assert_eq!((out.width(), out.height()), (8, 3));
        let (_, _, bytes) = out.into_parts();
        let row = |y: usize| -> Vec<u8> { (0..8).map(|x| bytes[3 * (y * 8 + x)]).collect() };
        assert_eq!(row(0), [0, 0, 9, 1, 1, 9, 2, 2]);
        assert_eq!(row(1), [9; 8]);
        assert_eq!(row(2), [3, 3, 9, 4, 4, 9, 9, 9]);
    }

    #[test]
    fn drawing_is_clipped_to_the_picture() {
        let mut raster = Raster::new(4, 4, [0; 3]);
        raster.circle(0.0, 0.0, 10.0, [255; 3]);
        raster.put(-1, 2, [255; 3]);
        raster.paste(3, 3, &Raster::new(5, 5, [7; 3]));
        let (_, _, bytes) = raster.into_parts();
        assert_eq!(bytes.iter().filter(|&&b| b == 7).count(), 3);
        let mut canvas = Canvas::new(3, 2, [1.0; 3]);
        canvas.stroke(&[(-5.0, 1.0), (9.0, 1.0)], [0.0; 3], 1.0);
        canvas.text(2, 0, "W", 1, [0.0; 3]);
        canvas.fill_rect(1, 1, 10, 10, [0.5; 3]);
        let (w, h, bytes) = canvas.to_raster().into_parts();
        assert_eq!((w, h, bytes.len()), (3, 2, 18));
    }
}
