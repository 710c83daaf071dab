//! `epicycle sweep`: a parameter study, one Parquet row per variant.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use epicycle_sweep::{Study, SweepError};

use crate::error::InputError;
use crate::options::Quiet;

/// The options of `epicycle sweep`.
#[derive(Args)]
pub(crate) struct SweepArgs {
    /// The study file (TOML): the base gearbox, the fields to vary and the analyses.
    study: PathBuf,
    /// The output folder (created if needed): the Parquet files, `_study.toml` and
    /// `_study.json`. A restarted study in the same folder skips the rows already written.
    #[arg(short = 'o', long = "output", default_value = "sweep")]
    output: PathBuf,
    /// Replace the rows of another study found in the output folder.
    #[arg(long)]
    force: bool,
    /// Check the study file and print what it would run (variants, files, columns with
    /// their units) without running it or writing anything.
    #[arg(long)]
    dry_run: bool,
    #[command(flatten)]
    quiet: Quiet,
}

/// A study error: exit 2 for the study file and for a folder of another study, 1 when
/// writing fails.
fn exit_code_of(e: SweepError, reading: bool) -> anyhow::Error {
    match e {
        SweepError::Io { .. } if !reading => anyhow::Error::new(e),
        _ => anyhow::Error::new(InputError(e.to_string())),
    }
}

/// Runs `epicycle sweep`.
pub(crate) fn exec(args: SweepArgs) -> Result<()> {
    let study = Study::load(&args.study).map_err(|e| exit_code_of(e, true))?;
    if args.dry_run {
        out!("{}", epicycle_sweep::manifest_json(&study));
        return Ok(());
    }
    let total = study.variants();
    let bar = args
        .quiet
        .bar(total, "{msg} [{bar:40}] {pos}/{len} ({eta})");
    bar.set_message(format!("{} variants", study.name));
    let summary = epicycle_sweep::run(&study, &args.output, args.force, &|done, _| {
        bar.set_position(done)
    })
    .map_err(|e| exit_code_of(e, false))?;
    bar.finish_and_clear();
    args.quiet.note(format_args!(
        "{}: {} variants ({} computed, {} already written), {} failed; {} Parquet file{} in {}",
        study.name,
        summary.variants,
        summary.computed,
        summary.skipped,
        summary.failed,
        summary.files,
        if summary.files == 1 { "" } else { "s" },
        args.output.display()
    ));
    Ok(())
}
