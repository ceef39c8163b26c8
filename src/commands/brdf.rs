//! `radcache brdf …`: the BRDF library's commands — list, show, bake, plot
//! and add entries. The library ([`crate::brdf::library`]) does the work;
//! these functions open it, print what it reports, and write the plot.

use std::path::Path;

use serde_json::json;

use super::check_output;
use crate::brdf::hsh_table::{BandReport, DEFAULT_TOLERANCE};
use crate::brdf::library::{self as brdf_library, admin, Entry, Library, LibraryError};
use crate::cli::BrdfCommand;
use crate::color::Rgb;
use crate::error::Error;
use crate::image_io;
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
                    if baked.table.is_tabulated_in_theta_only() {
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

/// `brdf add FILE`: a new entry for a measured file, baked
/// ([`brdf_library::admin::add`]).
fn add(location: &LibraryLocation, file: &Path, name: Option<&str>) -> Result<(), Error> {
    let library = open_library(location)?;
    let added = admin::add(&library, file, name).map_err(library_error)?;
    let baked = &added.baked;
    println!(
        "added {} ({}): {} -> {}; {}{}",
        added.name,
        added.model.name(),
        added.data,
        added.descriptor.display(),
        if baked.cacheable {
            format!(
                "{} bands, error {:.2} %",
                baked.bands,
                100.0 * baked.report.error(baked.bands)
            )
        } else {
            "not cacheable".to_string()
        },
        if added.copied {
            " (data copied into the data folder)"
        } else {
            ""
        }
    );
    Ok(())
}
