//! Library administration: adding an entry for a measured file ([`add`],
//! `radcache brdf add`). The model comes from the file's extension (`.bsdf`
//! RGL, `.binary` MERL) and the file must parse; the entry name is given or
//! made from the file name ([`default_entry_name`], checked by
//! [`check_entry_name`]); the data stay where they are inside the data folder
//! or are copied into it ([`place_data`]); the descriptor names the data by
//! path and SHA-256 ([`descriptor_text`]); then the table is baked. When the
//! bake fails, the descriptor and any copied data are removed again.
//!
//! Errors are [`LibraryError`]s naming the file: the measured file, the
//! descriptor or the data-folder copy.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{hex, sha256, Baked, Library, LibraryError, Model};
use crate::brdf::measured::{MerlBrdf, RglBrdf};
use crate::image_io::{atomic_write, ImageError};

/// Where [`place_data`] copies data files that lie outside the data folder,
/// relative to it.
pub const ADDED_DATA_DIR: &str = "brdf/added";

/// The licence line of an added descriptor, for its author to fill in.
const UNKNOWN_LICENCE: &str = "unknown: state the data's licence here";

/// What [`add`] wrote.
#[derive(Debug)]
pub struct Added {
    pub name: String,
    pub model: Model,
    /// The descriptor file written.
    pub descriptor: PathBuf,
    /// The descriptor's `[source] file`: relative to the data folder, or absolute.
    pub data: String,
    /// True when the data file was copied into the data folder.
    pub copied: bool,
    /// The baked table and its band report.
    pub baked: Baked,
}

/// The measured model a data file's extension names.
pub fn model_for_file(file: &Path) -> Result<Model, LibraryError> {
    let extension = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("bsdf") => Ok(Model::Rgl),
        Some("binary") => Ok(Model::Merl),
        _ => Err(LibraryError::Library {
            path: file.to_path_buf(),
            message: "expected an RGL .bsdf or a MERL .binary file".into(),
        }),
    }
}

/// `<model>-<file stem>`, lower case, with '_' and ' ' turned into '-'.
pub fn default_entry_name(file: &Path, model: Model) -> String {
    let stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("entry")
        .to_ascii_lowercase()
        .replace(['_', ' '], "-");
    format!("{}-{stem}", model.name())
}

/// An entry name is non-empty lower-case letters, digits, '-' and '_'.
pub fn check_entry_name(library: &Library, name: &str) -> Result<(), LibraryError> {
    let valid = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
    if valid {
        Ok(())
    } else {
        Err(LibraryError::Library {
            path: library.dir().to_path_buf(),
            message: format!("entry name {name:?}: use lower-case letters, digits, '-' and '_'"),
        })
    }
}

/// The descriptor of an added entry: name, model, provenance (the file added
/// and, for RGL, its own description), a licence placeholder, and the source
/// `data` with its SHA-256 `sha256` (hex).
pub fn descriptor_text(
    name: &str,
    model: Model,
    file: &Path,
    description: &str,
    data: &str,
    sha256: &str,
) -> String {
    let provenance = format!(
        "Added with `radcache brdf add` from {}{}",
        file.display(),
        if description.is_empty() {
            String::new()
        } else {
            format!(" (\"{description}\")")
        }
    );
    format!(
        "name = {name:?}\nmodel = {:?}\nprovenance = {provenance:?}\nlicence = {UNKNOWN_LICENCE:?}\n\n[source]\nfile = {data:?}\nsha256 = {sha256:?}\n",
        model.name(),
    )
}

/// Add `file` (a measured RGL or MERL file) to `library` as entry `name`
/// (default: [`default_entry_name`]) and bake its table (module doc).
pub fn add(library: &Library, file: &Path, name: Option<&str>) -> Result<Added, LibraryError> {
    let model = model_for_file(file)?;
    let name = name.map_or_else(|| default_entry_name(file, model), str::to_string);
    check_entry_name(library, &name)?;
    let descriptor = library.dir().join(format!("{name}.toml"));
    if library.entry(&name).is_ok() || descriptor.exists() {
        return Err(LibraryError::Library {
            path: descriptor,
            message: format!("entry `{name}` already exists"),
        });
    }
    // The file must parse as its model.
    let measured_error = |source| LibraryError::Measured {
        descriptor: descriptor.clone(),
        source,
    };
    let description = match model {
        Model::Rgl => RglBrdf::load(file)
            .map_err(measured_error)?
            .description()
            .trim()
            .to_string(),
        // Model::Merl, the only other model `model_for_file` returns.
        _ => {
            MerlBrdf::load(file).map_err(measured_error)?;
            String::new()
        }
    };
    let bytes = crate::limits::read_bounded(file, crate::limits::MAX_MEASURED_FILE_BYTES).map_err(
        |source| LibraryError::Io {
            path: file.to_path_buf(),
            source,
        },
    )?;
    let (data, copied) = place_data(file, library.data_dir(), &bytes)?;
    let text = descriptor_text(
        &name,
        model,
        file,
        &description,
        &data,
        &hex(&sha256(&bytes)),
    );
    let baked = write_file(&descriptor, text.as_bytes()).and_then(|()| {
        let reopened = Library::open(library.dir(), library.data_dir())?;
        let entry = reopened.entry(&name)?;
        reopened.bake_and_write(entry, None)
    });
    match baked {
        Ok(baked) => Ok(Added {
            name,
            model,
            descriptor,
            data,
            copied,
            baked,
        }),
        Err(e) => {
            // Undo what was written; the error that stopped the add is what counts.
            let _ = std::fs::remove_file(&descriptor);
            if copied {
                let _ = std::fs::remove_file(library.data_dir().join(&data));
            }
            Err(e)
        }
    }
}

/// The descriptor's `file` for `file`: its path relative to the data folder
/// when it lies inside it (not copied); else a copy in `<data>/brdf/added/`
/// (relative; copied); else, when the data folder is not writable, its
/// absolute path. Returns (the path, whether it was copied).
pub fn place_data(
    file: &Path,
    data_dir: &Path,
    bytes: &[u8],
) -> Result<(String, bool), LibraryError> {
    let absolute = std::fs::canonicalize(file).map_err(|e| LibraryError::Library {
        path: file.to_path_buf(),
        message: format!("cannot resolve: {e}"),
    })?;
    if let Ok(data) = std::fs::canonicalize(data_dir) {
        if let Ok(relative) = absolute.strip_prefix(&data) {
            return Ok((relative.display().to_string(), false));
        }
    }
    let file_name = absolute
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "data".into());
    let relative = format!("{ADDED_DATA_DIR}/{file_name}");
    let target = data_dir.join(&relative);
    if target.exists() {
        return Err(LibraryError::Library {
            path: target,
            message: "a different file of that name is already in the data folder".into(),
        });
    }
    // A data folder without write bits (a shared, read-only copy) is never
    // written, even by a user whom the permissions would not stop.
    let writable = |p: &Path| std::fs::metadata(p).is_ok_and(|m| !m.permissions().readonly());
    let brdf_dir = data_dir.join("brdf");
    let may_write = writable(data_dir) && (!brdf_dir.exists() || writable(&brdf_dir));
    let copied = may_write
        .then(|| std::fs::create_dir_all(data_dir.join(ADDED_DATA_DIR)).ok())
        .flatten()
        .and_then(|()| write_file(&target, bytes).ok());
    match copied {
        Some(()) => Ok((relative, true)),
        None => Ok((absolute.display().to_string(), false)),
    }
}

/// Write `bytes` to `path` atomically.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), LibraryError> {
    atomic_write(path, |w| w.write_all(bytes)).map_err(|e| LibraryError::Library {
        path: path.to_path_buf(),
        message: match e {
            ImageError::Write { source, .. } => format!("cannot write: {source}"),
            other => other.to_string(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_and_default_name_from_the_file_name() {
        let rgl = Path::new("/data/Paper_White rgb.BSDF");
        assert_eq!(model_for_file(rgl).ok(), Some(Model::Rgl));
        assert_eq!(default_entry_name(rgl, Model::Rgl), "rgl-paper-white-rgb");
        let merl = Path::new("gold_paint.binary");
        assert_eq!(model_for_file(merl).ok(), Some(Model::Merl));
        assert_eq!(default_entry_name(merl, Model::Merl), "merl-gold-paint");
        let error = model_for_file(Path::new("notes.txt")).unwrap_err();
        assert!(
            error.to_string().starts_with("notes.txt: expected"),
            "{error}"
        );
    }

    #[test]
    fn descriptor_names_the_data_and_its_checksum() {
        let text = descriptor_text(
            "half-grey",
            Model::Merl,
            Path::new("/tmp/half.binary"),
            "",
            "brdf/added/half.binary",
            "ab12",
        );
        assert!(
            text.starts_with("name = \"half-grey\"\nmodel = \"merl\"\n"),
            "{text}"
        );
        assert!(text.contains("\n[source]\nfile = \"brdf/added/half.binary\"\nsha256 = \"ab12\"\n"));
        assert!(text.contains("from /tmp/half.binary\"\n"), "{text}");
    }
}
