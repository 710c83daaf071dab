//! `epicycle fe`: the finite-element modal analysis with Gmsh and CalculiX.

use std::path::Path;

use anyhow::Result;
use epicycle_fe::pipeline;
use epicycle_fe::FeSettings;

/// Runs the FE analysis into `dir` (checked by the caller: a folder, empty or `--force`)
/// and prints the tables (or JSON).
pub fn run(
    gearbox: &epicycle_core::Gearbox,
    settings: &FeSettings,
    dir: &Path,
    json: bool,
    quiet: bool,
) -> Result<()> {
    let progress = |msg: &str| {
        if !quiet {
            eprintln!("fe: {msg}");
        }
    };
    let report = pipeline::run(gearbox, settings, dir, &progress).map_err(|e| match e {
        // Settings the pipeline refuses (a mesh too fine) are bad input.
        epicycle_fe::FeError::Settings(_) => anyhow::Error::new(crate::InputError(e.to_string())),
        other => anyhow::Error::new(other),
    })?;
    let json_text = serde_json::to_string_pretty(&report)?;
    std::fs::write(dir.join("fe.json"), &json_text)?;
    let table = report.table(&gearbox.name);
    std::fs::write(dir.join("fe.txt"), &table)?;
    if json {
        crate::emit(&json_text);
        crate::emit("\n");
    } else {
        crate::emit(&table);
    }
    if !quiet {
        eprintln!("fe: every file is in {}", dir.display());
    }
    Ok(())
}
