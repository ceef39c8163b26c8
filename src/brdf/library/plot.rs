//! Polar plots of a library entry (`radcache brdf plot`): f·cos θi in the
//! plane of incidence (φo = 0) and its HSH reconstruction, one panel per θo.
//!
//! Drawn into an 8-bit sRGB buffer with anti-aliased strokes and a built-in
//! 5×7 bitmap font (upper-case letters, digits and a few symbols), so no font
//! or drawing crate is needed. Each panel is scaled to its own peak of the
//! BRDF curve; the peak value is printed in the panel.

use glam::Vec3;

use crate::brdf::hsh_table::HshBrdfTable;
use crate::brdf::AnyBrdf;
use crate::color::luminance;

/// θo of the panels, degrees.
pub const PANEL_THETA_O: [f32; 4] = [0.0, 30.0, 60.0, 75.0];

const WIDTH: usize = 1280;
const HEIGHT: usize = 780;
const TITLE_HEIGHT: usize = 70;
const PANEL_W: usize = 640;
const PANEL_H: usize = 355;
const RADIUS: f32 = 255.0;

const BACKGROUND: [f32; 3] = [1.0, 1.0, 1.0];
const GRID: [f32; 3] = [0.82, 0.83, 0.86];
const AXIS: [f32; 3] = [0.55, 0.56, 0.6];
const TEXT: [f32; 3] = [0.12, 0.12, 0.15];
const BRDF_LINE: [f32; 3] = [0.12, 0.35, 0.75];
const BRDF_FILL: [f32; 3] = [0.86, 0.91, 0.98];
const HSH_LINE: [f32; 3] = [0.93, 0.45, 0.05];
const VIEW: [f32; 3] = [0.2, 0.6, 0.25];

/// An RGB canvas (linear blend of display values, top row first).
struct Canvas {
    pixels: Vec<[f32; 3]>,
}

impl Canvas {
    fn new() -> Canvas {
        Canvas {
            pixels: vec![BACKGROUND; WIDTH * HEIGHT],
        }
    }

    fn blend(&mut self, x: i64, y: i64, colour: [f32; 3], alpha: f32) {
        if x < 0 || y < 0 || x >= WIDTH as i64 || y >= HEIGHT as i64 || alpha <= 0.0 {
            return;
        }
        let p = &mut self.pixels[y as usize * WIDTH + x as usize];
        for c in 0..3 {
            p[c] += (colour[c] - p[c]) * alpha.min(1.0);
        }
    }

    /// An anti-aliased polyline of `width` pixels (coverage = max over segments).
    fn stroke(&mut self, points: &[(f32, f32)], colour: [f32; 3], width: f32) {
        if points.len() < 2 {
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
        let bx1 = ((x1 + pad).ceil().max(0.0) as usize).min(WIDTH - 1);
        let by1 = ((y1 + pad).ceil().max(0.0) as usize).min(HEIGHT - 1);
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

    fn rect(&mut self, x: usize, y: usize, w: usize, h: usize, colour: [f32; 3]) {
        for py in y..(y + h).min(HEIGHT) {
            for px in x..(x + w).min(WIDTH) {
                self.pixels[py * WIDTH + px] = colour;
            }
        }
    }

    /// Text in the 5×7 font scaled by `scale`, top-left at (x, y); returns the end x.
    fn text(&mut self, x: usize, y: usize, text: &str, scale: usize, colour: [f32; 3]) -> usize {
        let mut cx = x;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (row, bits) in rows.iter().enumerate() {
                for col in 0..5 {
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
            cx += 6 * scale;
        }
        cx
    }

    fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8))
            .collect()
    }
}

/// Plot of `brdf` against `table` at the θo of [`PANEL_THETA_O`]: `title`
/// and `subtitle` head the picture. Returns (width, height, RGB8 bytes).
pub fn plot(
    title: &str,
    subtitle: &str,
    brdf: &AnyBrdf,
    table: &HshBrdfTable,
) -> (usize, usize, Vec<u8>) {
    let mut canvas = Canvas::new();
    // Title and legend.
    canvas.text(20, 14, title, 3, TEXT);
    canvas.text(20, 44, subtitle, 2, AXIS);
    let lx = WIDTH - 430;
    canvas.rect(lx, 18, 34, 6, BRDF_LINE);
    canvas.text(lx + 44, 14, "BRDF F COS THETA_I", 2, TEXT);
    canvas.rect(lx, 44, 34, 6, HSH_LINE);
    canvas.text(
        lx + 44,
        40,
        &format!("HSH RECONSTRUCTION, {} BANDS", table.bands()),
        2,
        TEXT,
    );
    for (k, &theta_deg) in PANEL_THETA_O.iter().enumerate() {
        let x0 = (k % 2) * PANEL_W;
        let y0 = TITLE_HEIGHT + (k / 2) * PANEL_H;
        panel(&mut canvas, x0, y0, theta_deg, brdf, table);
    }
    (WIDTH, HEIGHT, canvas.to_srgb8())
}

/// Samples per panel curve: θ from −90° to 90° in 0.25° steps.
const CURVE_SAMPLES: usize = 721;

fn panel(
    canvas: &mut Canvas,
    x0: usize,
    y0: usize,
    theta_o_deg: f32,
    brdf: &AnyBrdf,
    table: &HshBrdfTable,
) {
    let cx = x0 as f32 + 0.5 * PANEL_W as f32;
    let cy = (y0 + PANEL_H - 38) as f32;
    let theta_o = theta_o_deg.to_radians();
    let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
    // Curves: t is the signed angle of wi from the normal, +x side positive.
    let angles: Vec<f32> = (0..CURVE_SAMPLES)
        .map(|i| (-90.0 + 180.0 * i as f32 / (CURVE_SAMPLES - 1) as f32).to_radians())
        .collect();
    let direction = |t: f32| Vec3::new(t.sin(), 0.0, t.cos().max(1e-4)).normalize();
    let measured: Vec<f32> = angles
        .iter()
        .map(|&t| {
            let wi = direction(t);
            let v = luminance(brdf.eval(wo, wi) * wi.z);
            if v.is_finite() {
                v.max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let reconstructed: Vec<f32> = angles
        .iter()
        .map(|&t| {
            let v = luminance(table.reconstruct(wo, direction(t)));
            if v.is_finite() {
                v.max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let peak = measured.iter().fold(0f32, |a, &b| a.max(b));
    let scale = if peak > 0.0 { RADIUS / peak } else { 0.0 };
    let point = |t: f32, r: f32| (cx + r * t.sin(), cy - r * t.cos());
    // Filled BRDF lobe (star-shaped about the centre).
    for py in (cy - 1.2 * RADIUS).max(0.0) as usize..=cy as usize {
        for px in (cx - RADIUS * 1.2).max(0.0) as usize..((cx + RADIUS * 1.2) as usize).min(WIDTH) {
            let (dx, dy) = (px as f32 + 0.5 - cx, cy - (py as f32 + 0.5));
            if dy < 0.0 {
                continue;
            }
            let t = dx.atan2(dy);
            let f = (t.to_degrees() + 90.0) / 180.0 * (CURVE_SAMPLES - 1) as f32;
            let i = (f as usize).min(CURVE_SAMPLES - 2);
            let w = f - i as f32;
            let r = (measured[i] * (1.0 - w) + measured[i + 1] * w) * scale;
            if (dx * dx + dy * dy).sqrt() <= r {
                canvas.blend(px as i64, py as i64, BRDF_FILL, 1.0);
            }
        }
    }
    // Grid: quarter circles and 30° spokes.
    for q in 1..=4 {
        let r = RADIUS * q as f32 / 4.0;
        let arc: Vec<(f32, f32)> = angles.iter().step_by(4).map(|&t| point(t, r)).collect();
        canvas.stroke(&arc, GRID, 1.0);
    }
    for k in -3i32..=3 {
        let t = (30.0 * k as f32).to_radians();
        canvas.stroke(&[point(t, 0.0), point(t, RADIUS)], GRID, 1.0);
    }
    canvas.stroke(
        &[(cx - RADIUS - 12.0, cy), (cx + RADIUS + 12.0, cy)],
        AXIS,
        1.5,
    );
    // Viewer direction wo.
    canvas.stroke(
        &[point(theta_o, 0.0), point(theta_o, RADIUS * 1.12)],
        VIEW,
        2.0,
    );
    // Curves, clipped to the panel.
    let limit = RADIUS * 1.15;
    let curve = |values: &[f32]| -> Vec<(f32, f32)> {
        angles
            .iter()
            .zip(values)
            .map(|(&t, &v)| point(t, (v * scale).min(limit)))
            .collect()
    };
    canvas.stroke(&curve(&measured), BRDF_LINE, 3.0);
    canvas.stroke(&curve(&reconstructed), HSH_LINE, 2.0);
    // Labels.
    canvas.text(
        x0 + 24,
        y0 + 12,
        &format!("THETA_O = {theta_o_deg:.0}°"),
        2,
        TEXT,
    );
    canvas.text(x0 + 24, y0 + 34, &format!("PEAK {peak:.3} /SR"), 2, AXIS);
    let (vx, vy) = point(theta_o, RADIUS * 1.12);
    canvas.text(
        (vx + 6.0) as usize,
        (vy - 6.0).max(0.0) as usize,
        "WO",
        2,
        VIEW,
    );
    canvas.text((cx - 8.0) as usize, (cy + 10.0) as usize, "N", 2, AXIS);
}

/// 5×7 glyph rows (bit 4 = leftmost column); unknown characters are blank.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '°' => [0x0C, 0x12, 0x12, 0x0C, 0x00, 0x00, 0x00],
        '<' => [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02],
        '>' => [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08],
        _ => [0; 7],
    }
}
