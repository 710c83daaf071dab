//! `epicycle modes`: natural frequencies and modes.

use anyhow::{Context, Result};
use clap::Args;
use epicycle_core::{modal, Model};
use epicycle_io::output::{self, Provenance};

use crate::options::{Input, TableFormat};

/// The options of `epicycle modes`.
#[derive(Args)]
pub(crate) struct ModesArgs {
    #[command(flatten)]
    input: Input,
    #[command(flatten)]
    format: TableFormat,
}

/// Runs `epicycle modes`.
pub(crate) fn exec(args: ModesArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    let modes = modal::analyse(&model).context("modal analysis failed")?;
    let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
    let text = args.format.render(
        || output::modes_table(&p, &modes, &loaded.warnings),
        || output::modes_json(&p, &modes, &loaded.warnings),
        || output::modes_csv(&p, &modes),
    )?;
    out!("{text}");
    Ok(())
}
