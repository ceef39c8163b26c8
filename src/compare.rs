//! Image metrics (RMSE, relMSE, mean luminance, LDR-FLIP) and error heat maps.
//!
//! References:
//! - P. Andersson, J. Nilsson, T. Akenine-Möller, M. Oskarsson, K. Åström and
//!   M. D. Fairchild, "FLIP: A Difference Evaluator for Alternating Images",
//!   Proc. ACM Comput. Graph. Interact. Tech. 3(2), 2020 (LDR-FLIP), computed by
//!   NVIDIA's C++ code through the `nv-flip` crate.
//! - P. Andersson et al., "Visualizing and Communicating Errors in Rendered
//!   Images", Ray Tracing Gems II, ch. 19, 2021 (HDR-FLIP, *not* computed here).
//! - `shared/reference/tools/compare.py`, the independent tool these numbers must
//!   agree with; `tests/compare.rs` checks them against its output
//!   (`tests/data/compare_golden.json`).
//!
//! Definitions (identical to compare.py; sums in f64 over f32 data):
//! - RMSE = sqrt(mean((t − r)²)) over all pixels and the three RGB channels.
//! - relMSE = mean((t − r)² / (r² + 0.01)) over all pixels and channels.
//! - mean luminance = mean of Rec.709 luminance ([`Image::mean_luminance`]);
//!   `lum_ratio` = test / reference.
//!
//! Naming caveat — FLIP: compare.py reports **HDR-FLIP** (flip-evaluator on the
//! linear images: exposure bracketing of an ACES tone map, then the max over
//! exposures of LDR-FLIP). `nv-flip` only exposes **LDR-FLIP** on 8-bit sRGB
//! images, so radcache reports that, under the name `flip_ldr`, on both images
//! tone-mapped exactly as the PNG preview at exposure 0 ([`Image::to_srgb8`]:
//! clamp to [0, 1], sRGB, 8 bits), at 67 pixels per degree (the default of both
//! tools). The two numbers measure different things and are not interchangeable:
//! LDR-FLIP sees one exposure only, so it ignores differences above 1.0 (the
//! light, bright highlights) and misses dark-region errors that HDR-FLIP's brighter
//! exposures reveal. On the golden pairs LDR-FLIP is 0.3–0.6 × HDR-FLIP (Cycles vs
//! Mitsuba 0.0162 vs 0.0333; reference + 0.01: 0.142 vs 0.503). nv-flip agrees with
//! flip-evaluator's LDR-FLIP on the same 8-bit images to 3e-6. The JSON key `flip`
//! carries the LDR value too. Cost: one FLIP evaluation is single-threaded C++
//! (its time: `docs/results.md` §3.4); [`compare`] and [`heatmap`] each run one.

use std::fmt;

use crate::image_io::Image;

/// The ε in relMSE's denominator (r² + ε), as in compare.py.
pub const RELMSE_EPSILON: f64 = 0.01;

/// Error metrics of a test image against a reference image.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// sqrt(mean((t − r)²)) over pixels and RGB channels.
    pub rmse: f64,
    /// mean((t − r)² / (r² + 0.01)) over pixels and RGB channels.
    pub relmse: f64,
    /// Mean Rec.709 luminance of the test image.
    pub mean_lum_test: f64,
    /// Mean Rec.709 luminance of the reference image.
    pub mean_lum_ref: f64,
    /// `mean_lum_test / mean_lum_ref`.
    pub lum_ratio: f64,
    /// Mean LDR-FLIP (8-bit sRGB at exposure 0, 67 ppd); `None` if not computed.
    /// Not HDR-FLIP: see the module documentation.
    pub flip: Option<f64>,
    pub width: usize,
    pub height: usize,
}

/// A comparison that cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("image size mismatch: test is {test_width}×{test_height}, reference is {ref_width}×{ref_height}")]
    SizeMismatch {
        test_width: usize,
        test_height: usize,
        ref_width: usize,
        ref_height: usize,
    },
    #[error("{test} test frames for {reference} reference frames")]
    FrameCount { test: usize, reference: usize },
    #[error("cannot compare empty ({width}×{height}) images")]
    Empty { width: usize, height: usize },
    #[error("{which} image: {pixels} pixels in the buffer of a {width}×{height} image")]
    BadBuffer {
        which: &'static str,
        pixels: usize,
        width: usize,
        height: usize,
    },
}

/// Per-pixel LDR-FLIP error map (values in [0, 1], rows from the top).
#[derive(Clone, Debug, PartialEq)]
pub struct FlipMap {
    pub width: usize,
    pub height: usize,
    pub errors: Vec<f32>,
}

impl FlipMap {
    /// Mean error (summed in f64): the FLIP authors' recommended single number.
    pub fn mean(&self) -> f64 {
        let sum: f64 = self.errors.iter().map(|&e| f64::from(e)).sum();
        sum / self.errors.len() as f64
    }

    /// The map in FLIP's magma colour LUT (256 entries, index = round(255 · error)),
    /// 8-bit RGB rows from the top.
    pub fn to_magma_rgb8(&self) -> Vec<u8> {
        let map =
            nv_flip::FlipImageFloat::with_data(self.width as u32, self.height as u32, &self.errors);
        map.apply_color_lut(&nv_flip::magma_lut()).to_vec()
    }
}

/// Temporal flicker of a test sequence against its reference sequence (issue
/// 23): mean over frames t ≥ 1, pixels and channels of
/// ((I_t − I_{t−1}) − (R_t − R_{t−1}))² / (R_t² + 0.01) — the frame-to-frame
/// change the reference does not have, relative as relMSE is. With `box` > 1
/// every frame is first averaged over `box` × `box` pixel blocks
/// ([`Image::downsample`]): the low-frequency flicker a viewer sees. Fewer
/// than two frames have no flicker (0).
pub fn flicker(
    tests: &[Image],
    references: &[Image],
    box_size: usize,
) -> Result<f64, CompareError> {
    if tests.len() != references.len() {
        return Err(CompareError::FrameCount {
            test: tests.len(),
            reference: references.len(),
        });
    }
    for (t, r) in tests.iter().zip(references) {
        check_pair(t, r)?;
    }
    let prepare = |frames: &[Image]| -> Vec<Image> {
        frames
            .iter()
            .map(|f| {
                if box_size > 1 {
                    f.downsample(box_size)
                } else {
                    f.clone()
                }
            })
            .collect()
    };
    let (tests, references) = (prepare(tests), prepare(references));
    let (mut sum, mut count) = (0.0f64, 0usize);
    for k in 1..tests.len() {
        let pixels = tests[k]
            .pixels
            .iter()
            .zip(&tests[k - 1].pixels)
            .zip(references[k].pixels.iter().zip(&references[k - 1].pixels));
        for ((t1, t0), (r1, r0)) in pixels {
            for c in 0..3 {
                let (t1, t0, r1, r0) = (
                    f64::from(t1[c]),
                    f64::from(t0[c]),
                    f64::from(r1[c]),
                    f64::from(r0[c]),
                );
                let d = (t1 - t0) - (r1 - r0);
                sum += d * d / (r1 * r1 + RELMSE_EPSILON);
                count += 1;
            }
        }
    }
    Ok(if count == 0 { 0.0 } else { sum / count as f64 })
}

/// Compare `test` against `reference`: RMSE, relMSE, mean luminances and LDR-FLIP.
pub fn compare(test: &Image, reference: &Image) -> Result<Metrics, CompareError> {
    check_pair(test, reference)?;

    // Squared and relative squared error, summed in f64 over pixels and channels.
    let mut squared_sum = 0.0f64;
    let mut relative_sum = 0.0f64;
    for (t, r) in test.pixels.iter().zip(&reference.pixels) {
        for (tc, rc) in t.to_array().into_iter().zip(r.to_array()) {
            let (tc, rc) = (f64::from(tc), f64::from(rc));
            let d2 = (tc - rc) * (tc - rc);
            squared_sum += d2;
            relative_sum += d2 / (rc * rc + RELMSE_EPSILON);
        }
    }
    let samples = (test.pixels.len() * 3) as f64;

    // Mean luminance of each image and their ratio.
    let mean_lum_test = test.mean_luminance();
    let mean_lum_ref = reference.mean_luminance();

    Ok(Metrics {
        rmse: (squared_sum / samples).sqrt(),
        relmse: relative_sum / samples,
        mean_lum_test,
        mean_lum_ref,
        lum_ratio: mean_lum_test / mean_lum_ref,
        flip: Some(flip_ldr(test, reference)?.mean()),
        width: test.width,
        height: test.height,
    })
}

/// Per-pixel LDR-FLIP of `test` against `reference`, both tone-mapped like the PNG
/// preview at exposure 0, at 67 pixels per degree.
pub fn flip_ldr(test: &Image, reference: &Image) -> Result<FlipMap, CompareError> {
    check_pair(test, reference)?;
    let (width, height) = (test.width as u32, test.height as u32);
    let reference_srgb = nv_flip::FlipImageRgb8::with_data(width, height, &reference.to_srgb8(0.0));
    let test_srgb = nv_flip::FlipImageRgb8::with_data(width, height, &test.to_srgb8(0.0));
    let errors = nv_flip::flip(
        reference_srgb,
        test_srgb,
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    Ok(FlipMap {
        width: test.width,
        height: test.height,
        errors: errors.to_vec(),
    })
}

/// False-colour heat map of the per-pixel error: the LDR-FLIP error map in FLIP's
/// magma colour map (black = 0, no visible difference; pale yellow = 1, maximal
/// difference; linear in the FLIP value). Returns (width, height, 8-bit RGB rows
/// from the top), ready for [`crate::image_io::write_png_rgb8`].
pub fn heatmap(test: &Image, reference: &Image) -> Result<(usize, usize, Vec<u8>), CompareError> {
    let map = flip_ldr(test, reference)?;
    Ok((map.width, map.height, map.to_magma_rgb8()))
}

impl Metrics {
    /// One JSON object: `rmse`, `relmse`, `flip` (= `flip_ldr`, or null),
    /// `flip_ldr`, `flip_kind`, `mean_lum_test`, `mean_lum_ref`, `lum_ratio`,
    /// `width`, `height`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "rmse": self.rmse,
            "relmse": self.relmse,
            "flip": self.flip,
            "flip_ldr": self.flip,
            "flip_kind": "LDR-FLIP of 8-bit sRGB images at exposure 0, 67 ppd (not HDR-FLIP)",
            "mean_lum_test": self.mean_lum_test,
            "mean_lum_ref": self.mean_lum_ref,
            "lum_ratio": self.lum_ratio,
            "width": self.width,
            "height": self.height,
        })
    }
}

impl fmt::Display for Metrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let g = |v: f64| significant(v, 6);
        writeln!(f, "{}×{} pixels", self.width, self.height)?;
        writeln!(f, "  RMSE      {}", g(self.rmse))?;
        writeln!(f, "  relMSE    {}", g(self.relmse))?;
        writeln!(
            f,
            "  mean lum  test {}  ref {}  ratio {:.5}",
            g(self.mean_lum_test),
            g(self.mean_lum_ref),
            self.lum_ratio
        )?;
        match self.flip {
            Some(flip) => write!(
                f,
                "  LDR-FLIP  {}  (8-bit sRGB at exposure 0; not HDR-FLIP)",
                g(flip)
            ),
            None => write!(f, "  LDR-FLIP  not computed"),
        }
    }
}

/// `value` with `digits` significant digits in fixed notation (like C's `%g`
/// for the magnitudes of image errors, without switching to exponents).
fn significant(value: f64, digits: i32) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let decimals = (digits - 1 - value.abs().log10().floor() as i32).clamp(0, 15);
    format!("{value:.*}", decimals as usize)
}

/// Both images are well formed, non-empty and of the same size.
fn check_pair(test: &Image, reference: &Image) -> Result<(), CompareError> {
    for (which, image) in [("test", test), ("reference", reference)] {
        if image.pixels.len() != image.width * image.height {
            return Err(CompareError::BadBuffer {
                which,
                pixels: image.pixels.len(),
                width: image.width,
                height: image.height,
            });
        }
    }
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(CompareError::SizeMismatch {
            test_width: test.width,
            test_height: test.height,
            ref_width: reference.width,
            ref_height: reference.height,
        });
    }
    if test.pixels.is_empty() {
        return Err(CompareError::Empty {
            width: test.width,
            height: test.height,
        });
    }
    Ok(())
}

#[cfg(test)]
mod flicker_tests {
    use super::*;
    use crate::color::Rgb;

    /// A test sequence that changes as its reference does has no flicker; one
    /// whose frame 1 is off by δ everywhere has δ² / (r² + 0.01) per change
    /// (two changes of three frames: frames 0→1 and 1→2).
    #[test]
    fn flicker_counts_only_changes_the_reference_lacks() {
        let image = |v: f32| Image::from_fn(16, 16, |_, _| Rgb::splat(v));
        let refs = [image(0.5), image(0.6), image(0.7)];
        let same = [image(0.5), image(0.6), image(0.7)];
        assert_eq!(flicker(&same, &refs, 1).unwrap(), 0.0);
        let off = [image(0.5), image(0.65), image(0.7)];
        // Changes vs the reference: +0.05 (at r = 0.6), −0.05 (at r = 0.7).
        let expected = (0.0025 / (0.36 + 0.01) + 0.0025 / (0.49 + 0.01)) / 2.0;
        let got = flicker(&off, &refs, 1).unwrap();
        assert!((got - expected).abs() < 1e-6, "{got} vs {expected}");
        // A constant offset over 8 × 8 blocks is the same after block averaging.
        let low = flicker(&off, &refs, 8).unwrap();
        assert!((low - expected).abs() < 1e-6, "{low} vs {expected}");
        assert!(flicker(&off[..2], &refs, 1).is_err());
    }
}
