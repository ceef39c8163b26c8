//! `radcache compare`: a test EXR against a reference EXR (the metrics of
//! [`crate::compare`]), printed as a table or JSON, and the optional LDR-FLIP
//! heat map.

use super::check_output;
use crate::cli::CompareArgs;
use crate::compare;
use crate::error::Error;
use crate::image_io;

/// Compare `args.test` against `args.reference` (or their frames).
pub fn run(args: &CompareArgs) -> Result<(), Error> {
    if let Some(spec) = &args.frames {
        return sequence(args, spec);
    }
    if let Some(p) = &args.heatmap {
        check_output(p, "png")?;
    }
    let test = image_io::read_exr(&args.test)?;
    let reference = image_io::read_exr(&args.reference)?;
    let metrics = compare::compare(&test, &reference)
        .map_err(|e| Error::compare(&args.test, &args.reference, e))?;
    if let Some(p) = &args.heatmap {
        let (w, h, rgb) = compare::heatmap(&test, &reference)
            .map_err(|e| Error::compare(&args.test, &args.reference, e))?;
        image_io::write_png_rgb8(p, w, h, &rgb)?;
    }
    if args.json {
        println!("{}", metrics.to_json());
    } else {
        println!(
            "{} vs {}\n{metrics}",
            args.test.display(),
            args.reference.display()
        );
    }
    Ok(())
}

/// Block size of the low-pass flicker (`flicker_lowpass`, issue 23).
const FLICKER_BOX: usize = 8;

/// `compare --frames`: per-frame relMSE, flicker and low-pass flicker.
fn sequence(args: &CompareArgs, spec: &str) -> Result<(), Error> {
    use super::sequence::{frame_path, parse_frames};
    let (first, last) = parse_frames(spec).map_err(Error::Usage)?;
    let name = |pattern: &std::path::Path, f: u32| -> Result<std::path::PathBuf, Error> {
        frame_path(pattern, f)
            .map_err(Error::Usage)?
            .ok_or_else(|| {
                Error::Usage(format!(
                    "{}: --frames needs a run of # in the name for the frame number",
                    pattern.display()
                ))
            })
    };
    let (mut tests, mut refs, mut per_frame) = (Vec::new(), Vec::new(), Vec::new());
    for f in first..=last {
        let (t, r) = (name(&args.test, f)?, name(&args.reference, f)?);
        let (ti, ri) = (image_io::read_exr(&t)?, image_io::read_exr(&r)?);
        let m = compare::compare(&ti, &ri).map_err(|e| Error::compare(&t, &r, e))?;
        per_frame.push((f, m.relmse));
        tests.push(ti);
        refs.push(ri);
    }
    let err = |e| Error::compare(&args.test, &args.reference, e);
    let flicker = compare::flicker(&tests, &refs, 1).map_err(err)?;
    let lowpass = compare::flicker(&tests, &refs, FLICKER_BOX).map_err(err)?;
    let mean = per_frame.iter().map(|(_, m)| m).sum::<f64>() / per_frame.len() as f64;
    if args.json {
        let frames: Vec<_> = per_frame
            .iter()
            .map(|(f, m)| serde_json::json!({ "frame": f, "relmse": m }))
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "frames": frames,
                "mean_relmse": mean,
                "flicker": flicker,
                "flicker_lowpass": lowpass,
            })
        );
    } else {
        println!(
            "{} vs {}, frames {first}..{last}",
            args.test.display(),
            args.reference.display()
        );
        for (f, m) in &per_frame {
            println!("  frame {f:>5}  relMSE {m:.4e}");
        }
        println!("  mean relMSE       {mean:.4e}");
        println!("  flicker           {flicker:.4e}");
        println!("  flicker_lowpass   {lowpass:.4e}  ({FLICKER_BOX} x {FLICKER_BOX} blocks)");
    }
    Ok(())
}
