//! `radcache brdf …`: the BRDF library's commands — list, show, bake, plot
//! and add entries. The library ([`crate::brdf::library`]) does the work;
//! these functions open it, print what it reports, and write the plot.

use std::io::Write;
use std::path::Path;

use serde_json::json;

use super::check_output;
use crate::brdf::hsh_table::{BandReport, DEFAULT_TOLERANCE};
use crate::brdf::library::{self as brdf_library, Entry, Library, LibraryError};
use crate::brdf::measured::{MerlBrdf, RglBrdf};
use crate::cli::BrdfCommand;
use crate::color::Rgb;
use crate::error::Error;
use crate::image_io::{self, atomic_write};
use crate::scene::LibraryLocation;

/// θo of `brdf show`'s albedo table, degrees.
const ALBEDO_THETA_O: [u32; 9] = [0, 10, 20, 30, 40, 50, 60, 70, 80];
/// `brdf show`: n × n stratified BRDF samples per θo.
const ALBEDO_SAMPLES: u32 = 256;

fn library_error(e: LibraryError) -> Error {
    Error::Usage(e.to_string())
}

fn open_library(location: &LibraryLocation) -> Result<Library, Error> {
    Library::open(
        &brdf_library::resolve_library_dir(location.brdfs.as_deref()),
        &brdf_library::resolve_data_dir(location.data.as_deref()),
    )
    .map_err(library_error)
}

/// Run one `brdf` subcommand on the library `location` names.
pub fn run(command: &BrdfCommand, location: &LibraryLocation) -> Result<(), Error> {
    match command {
        BrdfCommand::List { json } => list(&open_library(location)?, *json),
        BrdfCommand::Show { name, json } => show(&open_library(location)?, name, *json),
        BrdfCommand::Bake { name, all, bands } => bake(
            &open_library(location)?,
            name.as_deref(),
            *all,
            bands.map(usize::from),
        ),
        BrdfCommand::Plot { name, output } => plot(&open_library(location)?, name, output),
        BrdfCommand::Add { file, name } => add(location, file, name.as_deref()),
    }
}

/// "6 bands, 3.2 %" or "not cacheable (10 bands: 23 %)".
fn bands_summary(report: &BandReport, bands: Option<usize>) -> (String, String) {
    match bands {
        Some(n) => (n.to_string(), format!("{:.2} %", 100.0 * report.error(n))),
        None => (
            "not cacheable".into(),
            format!("{:.2} % at 10", 100.0 * report.error(10)),
        ),
    }
}

/// `brdf list`: every entry's model, band count, error and table state.
fn list(library: &Library, json: bool) -> Result<(), Error> {
    let mut rows = Vec::new();
    for entry in library.entries() {
        let row = match library.band_report(entry) {
            Ok((report, bands, baked)) => json!({
                "name": entry.name(),
                "model": entry.model().name(),
                "bands": bands,
                "cacheable": bands.is_some(),
                "error": bands.map_or(report.error(10), |n| report.error(n)),
                "tolerance": report.tolerance,
                "baked": baked,
            }),
            Err(e) => json!({
                "name": entry.name(),
                "model": entry.model().name(),
                "problem": e.to_string(),
            }),
        };
        rows.push(row);
    }
    if json {
        println!("{}", serde_json::Value::Array(rows));
        return Ok(());
    }
    println!(
        "{:<28} {:<18} {:>14} {:>14}  table",
        "name", "model", "bands", "error"
    );
    for row in &rows {
        let name = row["name"].as_str().unwrap_or_default();
        let model = row["model"].as_str().unwrap_or_default();
        if let Some(problem) = row["problem"].as_str() {
            println!("{name:<28} {model:<18} unavailable: {problem}");
            continue;
        }
        let error = 100.0 * row["error"].as_f64().unwrap_or(f64::NAN);
        let (bands, error) = match row["bands"].as_u64() {
            Some(n) => (n.to_string(), format!("{error:.2} %")),
            None => ("not cacheable".to_string(), format!("{error:.1} % @10")),
        };
        let table = if row["baked"].as_bool() == Some(true) {
            "baked"
        } else {
            "not baked"
        };
        println!("{name:<28} {model:<18} {bands:>14} {error:>14}  {table}");
    }
    Ok(())
}

fn parameters_json(entry: &Entry) -> serde_json::Value {
    entry
        .descriptor
        .parameters
        .as_ref()
        .and_then(|p| serde_json::to_value(p).ok())
        .unwrap_or_else(|| json!({}))
}

/// `brdf show NAME`: descriptor, parameters, directional albedo and the
/// projection error per band count.
fn show(library: &Library, name: &str, json: bool) -> Result<(), Error> {
    let entry = library.entry(name).map_err(library_error)?;
    let brdf = entry.brdf().map_err(library_error)?;
    // Albedo by importance-sampled, stratified Monte Carlo (error stated as 1σ).
    let albedo: Vec<(u32, Rgb, Rgb)> = ALBEDO_THETA_O
        .iter()
        .map(|&t| {
            let (mean, sigma) =
                brdf_library::directional_albedo(&brdf, (t as f32).to_radians(), ALBEDO_SAMPLES);
            (t, mean, sigma)
        })
        .collect();
    let (report, bands, baked) = library.band_report(entry).map_err(library_error)?;
    let method = format!(
        "directional albedo: {0}×{0} stratified samples of the BRDF's own sampling per θo; \
         ± is one standard error",
        ALBEDO_SAMPLES
    );
    if json {
        let value = json!({
            "name": entry.name(),
            "model": entry.model().name(),
            "descriptor": entry.path.display().to_string(),
            "provenance": entry.descriptor.provenance,
            "licence": entry.descriptor.licence,
            "parameters": parameters_json(entry),
            "source": entry.descriptor.source.as_ref().map(|s| json!({
                "file": entry.data_path().map(|p| p.display().to_string()),
                "merl_name": s.merl_name,
                "sha256": s.sha256,
            })),
            "albedo": albedo.iter().map(|(t, m, _)| json!([t, m.x, m.y, m.z])).collect::<Vec<_>>(),
            "albedo_std_error": albedo.iter().map(|(t, _, s)| json!([t, s.x, s.y, s.z])).collect::<Vec<_>>(),
            "albedo_method": method,
            "bands": bands,
            "cacheable": bands.is_some(),
            "tolerance": report.tolerance,
            "projection_error": report.errors.iter().map(|(n, e)| json!([n, e])).collect::<Vec<_>>(),
            "baked": baked,
            "table": library.table_path(entry.name()).display().to_string(),
        });
        println!("{value}");
        return Ok(());
    }
    println!("{} ({})", entry.name(), entry.model().name());
    println!("  descriptor: {}", entry.path.display());
    println!("  provenance: {}", entry.descriptor.provenance);
    println!("  licence:    {}", entry.descriptor.licence);
    if let Some(parameters) = &entry.descriptor.parameters {
        for (key, value) in parameters {
            println!("  {key} = {value}");
        }
    }
    if let (Some(path), Some(sha)) = (entry.data_path(), entry.data_sha256()) {
        println!("  data: {} (sha256 {sha}, verified)", path.display());
    }
    println!("\n  {method}");
    println!("  {:>6} {:>18} {:>18} {:>18}", "θo", "r", "g", "b");
    for (t, m, s) in &albedo {
        println!(
            "  {:>5}° {:>9.4} ± {:<6.4} {:>9.4} ± {:<6.4} {:>9.4} ± {:<6.4}",
            t, m.x, s.x, m.y, s.y, m.z, s.z
        );
    }
    let (chosen, error) = bands_summary(&report, bands);
    println!(
        "\n  HSH projection of f·cos θi (relative L2 error over wi and wo; tolerance {:.1} %): bands {chosen} ({error}){}",
        100.0 * report.tolerance,
        if baked { "" } else { ", table not baked" }
    );
    for (n, e) in &report.errors {
        let mark = if Some(*n) == bands { "  <- chosen" } else { "" };
        println!("  {n:>4} bands {:>9.3} %{mark}", 100.0 * e);
    }
    Ok(())
}

/// `brdf bake NAME | --all`: bake and write the tables; with `--all`, every
/// entry is tried and the failures are counted.
fn bake(
    library: &Library,
    name: Option<&str>,
    all: bool,
    bands: Option<usize>,
) -> Result<(), Error> {
    let entries: Vec<&Entry> = match (name, all) {
        (Some(name), false) => vec![library.entry(name).map_err(library_error)?],
        _ => library.entries().iter().collect(),
    };
    let mut failures = Vec::new();
    for entry in &entries {
        match library.bake_and_write(entry, bands) {
            Ok(baked) => {
                let (chosen, error) = if baked.cacheable {
                    (
                        format!("{} bands", baked.bands),
                        format!("{:.2} %", 100.0 * baked.report.error(baked.bands)),
                    )
                } else {
                    (
                        "not cacheable".to_string(),
                        format!("{:.1} % at 10 bands", 100.0 * baked.report.error(10)),
                    )
                };
                println!(
                    "{}: {chosen}, error {error}, {} table, {:.1} KiB, {:.2} s -> {}",
                    entry.name(),
                    if baked.table.is_isotropic() {
                        "isotropic"
                    } else {
                        "anisotropic"
                    },
                    baked.table.size_bytes() as f64 / 1024.0,
                    baked.seconds,
                    library.table_path(entry.name()).display()
                );
            }
            Err(e) if all => {
                eprintln!("warning: {}: not baked: {e}", entry.name());
                failures.push(e.to_string());
            }
            Err(e) => return Err(library_error(e)),
        }
    }
    if let Some(first) = failures.first() {
        return Err(Error::Usage(format!(
            "brdf bake --all: {} of {} entries failed (first: {first})",
            failures.len(),
            entries.len()
        )));
    }
    Ok(())
}

/// `brdf plot NAME -o OUT.png`: the entry's polar plots.
fn plot(library: &Library, name: &str, output: &Path) -> Result<(), Error> {
    check_output(output, "png")?;
    let entry = library.entry(name).map_err(library_error)?;
    let brdf = entry.brdf().map_err(library_error)?;
    let (table, _) = library.table(entry).map_err(library_error)?;
    let report = table.band_report(entry.tolerance(DEFAULT_TOLERANCE));
    let title = format!("{}  ({})", entry.name(), entry.model().name());
    let subtitle = format!(
        "PHI_O = 0 PLANE. {} BANDS: L2 ERROR {:.2} %{}",
        table.bands(),
        100.0 * report.error(table.bands()),
        if entry.is_cacheable(&table) {
            ""
        } else {
            " (NOT CACHEABLE)"
        }
    );
    let (w, h, rgb) = brdf_library::plot::plot(&title, &subtitle, &brdf, &table);
    image_io::write_png_rgb8(output, w, h, &rgb)?;
    Ok(())
}

/// `brdf add FILE`: a new entry for a measured file, baked.
fn add(location: &LibraryLocation, file: &Path, name: Option<&str>) -> Result<(), Error> {
    let dir = brdf_library::resolve_library_dir(location.brdfs.as_deref());
    let data_dir = brdf_library::resolve_data_dir(location.data.as_deref());
    let library = Library::open(&dir, &data_dir).map_err(library_error)?;
    let file_error = |message: String| Error::File {
        path: file.to_path_buf(),
        message,
    };
    // The model from the extension; the file must parse.
    let extension = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let (model, description) = match extension.as_deref() {
        Some("bsdf") => {
            let b = RglBrdf::load(file).map_err(|e| Error::Usage(e.to_string()))?;
            ("rgl", b.description().trim().to_string())
        }
        Some("binary") => {
            MerlBrdf::load(file).map_err(|e| Error::Usage(e.to_string()))?;
            ("merl", String::new())
        }
        _ => {
            return Err(file_error(
                "expected an RGL .bsdf or a MERL .binary file".into(),
            ))
        }
    };
    let bytes = std::fs::read(file).map_err(|e| file_error(format!("cannot read: {e}")))?;
    let sha = brdf_library::hex(&brdf_library::sha256(&bytes));
    // The entry name: given, else from the file name.
    let name = match name {
        Some(n) => n.to_string(),
        None => {
            let stem = file
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("entry")
                .to_ascii_lowercase()
                .replace(['_', ' '], "-");
            format!("{model}-{stem}")
        }
    };
    let valid = !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
    if !valid {
        return Err(Error::Usage(format!(
            "--name {name:?}: use lower-case letters, digits, '-' and '_'"
        )));
    }
    let descriptor_path = dir.join(format!("{name}.toml"));
    if library.entry(&name).is_ok() || descriptor_path.exists() {
        return Err(Error::File {
            path: descriptor_path,
            message: format!("entry `{name}` already exists"),
        });
    }
    // Data: referenced where it lies inside the data folder, else copied into it.
    let (data_ref, copied) = place_data(file, &data_dir, &bytes)?;
    let text = format!(
        "name = {name:?}\nmodel = {model:?}\nprovenance = {:?}\nlicence = {:?}\n\n[source]\nfile = {:?}\nsha256 = {sha:?}\n",
        format!(
            "Added with `radcache brdf add` from {}{}",
            file.display(),
            if description.is_empty() {
                String::new()
            } else {
                format!(" (\"{description}\")")
            }
        ),
        "unknown: state the data's licence here",
        data_ref,
    );
    atomic_write(&descriptor_path, |w| w.write_all(text.as_bytes()))?;
    // Bake; on failure remove what was written.
    let baked = Library::open(&dir, &data_dir).and_then(|l| {
        let entry = l.entry(&name)?.clone();
        l.bake_and_write(&entry, None)
    });
    match baked {
        Ok(b) => {
            println!(
                "added {name} ({model}): {} -> {}; {}{}",
                data_ref,
                descriptor_path.display(),
                if b.cacheable {
                    format!(
                        "{} bands, error {:.2} %",
                        b.bands,
                        100.0 * b.report.error(b.bands)
                    )
                } else {
                    "not cacheable".to_string()
                },
                if copied {
                    " (data copied into the data folder)"
                } else {
                    ""
                }
            );
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&descriptor_path);
            if copied {
                let _ = std::fs::remove_file(data_dir.join(&data_ref));
            }
            Err(library_error(e))
        }
    }
}

/// The descriptor's `file` for `file`: its path relative to the data folder
/// when it lies inside it; else a copy in `<data>/brdf/added/` (relative);
/// else, when the data folder is not writable, its absolute path.
fn place_data(file: &Path, data_dir: &Path, bytes: &[u8]) -> Result<(String, bool), Error> {
    let absolute = std::fs::canonicalize(file).map_err(|e| Error::File {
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
    let relative = format!("brdf/added/{file_name}");
    let target = data_dir.join(&relative);
    if target.exists() {
        return Err(Error::File {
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
        .then(|| std::fs::create_dir_all(data_dir.join("brdf/added")).ok())
        .flatten()
        .and_then(|()| atomic_write(&target, |w| w.write_all(bytes)).ok());
    match copied {
        Some(()) => Ok((relative, true)),
        None => Ok((absolute.display().to_string(), false)),
    }
}
