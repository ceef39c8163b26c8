//! `radcache compare`: a test EXR against a reference EXR (the metrics of
//! [`crate::compare`]), printed as a table or JSON, and the optional LDR-FLIP
//! heat map.

use super::check_output;
use crate::cli::CompareArgs;
use crate::compare;
use crate::error::Error;
use crate::image_io;

/// Compare `args.test` against `args.reference`.
pub fn run(args: &CompareArgs) -> Result<(), Error> {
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
