//! Record-placement view (Mitsuba 0.6 `irrcache` debug mode): the rendered
//! image, dimmed, with every record's validity circle (radius R / footprint,
//! in pixels, as seen at the record) and a bright centre dot, coloured by the
//! overture pass that created it (coarse = red … fine = blue). Where the dots
//! crowd is where the gathers — the cache's cost — went.

use crate::draw::Raster;
use crate::image_io::Image;

/// One record as the view draws it.
#[derive(Clone, Copy, Debug)]
pub struct RecordMark {
    /// Pixel whose overture sample created the record, and the pass.
    pub pixel: [u16; 2],
    pub pass: u16,
    /// Validity radius in pixels at the record.
    pub radius_pixels: f32,
}

/// Colours of passes 0, 1, 2, 3, 4+ (sRGB 8-bit).
const PASS_COLOURS: [[u8; 3]; 5] = [
    [255, 64, 64],
    [255, 192, 0],
    [64, 220, 64],
    [64, 160, 255],
    [200, 100, 255],
];

/// 8-bit sRGB RGB bytes (rows from the top) of the placement view over `image`.
pub fn record_view(image: &Image, records: &[RecordMark], exposure_stops: f32) -> Vec<u8> {
    let (w, h) = (image.width, image.height);
    let dimmed = image.to_srgb8(exposure_stops).into_iter().map(|v| v / 3);
    let mut view = Raster::from_bytes(w, h, dimmed.collect());
    for r in records {
        let colour = PASS_COLOURS[(r.pass as usize).min(PASS_COLOURS.len() - 1)];
        let (cx, cy) = (r.pixel[0] as f32 + 0.5, r.pixel[1] as f32 + 0.5);
        let radius = r.radius_pixels.min((w + h) as f32);
        view.circle(cx, cy, radius, colour.map(|c| c / 2));
        view.put(cx as i64, cy as i64, colour);
    }
    view.into_parts().2
}
