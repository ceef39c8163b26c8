//! `radcache validate`: the options checked, the scene prepared and the
//! reference read, then [`crate::validate::validate`] drives the renders; the
//! result is printed as a table or JSON and drawn side by side (`--png`).
//! With `--frames` an animation is validated frame by frame
//! (`validate_frames.rs`).

use super::check_output;
use super::prepare::{prepare, Prepared};
use crate::cli::ValidateArgs;
use crate::error::Error;
use crate::image_io;
use crate::settings::IntegratorKind;
use crate::validate::{validate, MAX_SEEDS};

/// Validate the caches on `args.scene` against a reference.
pub fn run(args: &ValidateArgs) -> Result<(), Error> {
    if let Some(p) = &args.png {
        check_output(p, "png")?;
    }
    if args.path_spp.is_empty() || args.path_spp.contains(&0) {
        return Err(Error::Usage(
            "--path-spp needs one or more counts >= 1".into(),
        ));
    }
    if !(1..=MAX_SEEDS).contains(&args.seeds) {
        return Err(Error::Usage(format!(
            "--seeds {} out of range 1..={}",
            args.seeds, MAX_SEEDS
        )));
    }
    if args.caches.contains(&IntegratorKind::Path) {
        return Err(Error::Usage("--caches takes cache integrators only".into()));
    }
    if let Some(spec) = &args.frames {
        return super::validate_frames::run(args, spec);
    }
    let prepared = prepare(&args.scene, &args.options)?;
    let Prepared {
        scene,
        settings,
        camera,
        ..
    } = &prepared;
    let reference = match &args.reference {
        Some(path) => {
            let image = image_io::read_exr(path)?;
            if (image.width, image.height) != (settings.width, settings.height) {
                return Err(Error::Usage(format!(
                    "{}: reference is {}x{}, the render is {}x{} (use --width/--height)",
                    path.display(),
                    image.width,
                    image.height,
                    settings.width,
                    settings.height
                )));
            }
            Some((image, path.display().to_string()))
        }
        None => None,
    };
    let v = validate(
        scene,
        camera,
        settings,
        reference,
        args.reference_spp,
        &args.path_spp,
        &args.caches,
        args.seeds,
    );
    if let Some(p) = &args.png {
        if let Some((w, h, rgb)) = v.side_by_side(args.exposure) {
            image_io::write_png_rgb8(p, w, h, &rgb)?;
        }
    }
    if args.json {
        println!("{}", v.to_json());
    } else {
        print!("{v}");
    }
    Ok(())
}
