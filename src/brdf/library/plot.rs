//! Polar plots of a library entry (`radcache brdf plot`): f·cos θi in the
//! plane of incidence (φo = 0) and its HSH reconstruction, one panel per θo.
//!
//! Drawn on a [`Canvas`] (anti-aliased strokes, the built-in 5×7 font of
//! [`crate::draw`]). Each panel is scaled to its own peak of the BRDF curve;
//! the peak value is printed in the panel.

use glam::Vec3;

use crate::brdf::hsh_table::HshBrdfTable;
use crate::brdf::AnyBrdf;
use crate::color::luminance;
use crate::draw::Canvas;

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

/// Plot of `brdf` against `table` at the θo of [`PANEL_THETA_O`]: `title`
/// and `subtitle` head the picture. Returns (width, height, RGB8 bytes).
pub fn plot(
    title: &str,
    subtitle: &str,
    brdf: &AnyBrdf,
    table: &HshBrdfTable,
) -> (usize, usize, Vec<u8>) {
    let mut canvas = Canvas::new(WIDTH, HEIGHT, BACKGROUND);
    // Title and legend.
    canvas.text(20, 14, title, 3, TEXT);
    canvas.text(20, 44, subtitle, 2, AXIS);
    let lx = WIDTH - 430;
    canvas.fill_rect(lx, 18, 34, 6, BRDF_LINE);
    canvas.text(lx + 44, 14, "BRDF F COS THETA_I", 2, TEXT);
    canvas.fill_rect(lx, 44, 34, 6, HSH_LINE);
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
    canvas.to_raster().into_parts()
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
