//! `epicycle check`: validates a gearbox file.

use anyhow::Result;
use clap::Args;
use epicycle_core::Model;

use crate::options::Input;

/// The options of `epicycle check`.
#[derive(Args)]
pub(crate) struct CheckArgs {
    #[command(flatten)]
    input: Input,
}

/// Runs `epicycle check`: the errors are the loader's; this prints the model and the
/// consistency warnings.
pub(crate) fn exec(args: CheckArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    outln!(
        "{}: valid gearbox '{}' ({} planets, model {}, {} DOF)",
        loaded.source,
        loaded.gearbox.name,
        loaded.gearbox.planet_count(),
        model.kind,
        model.dof()
    );
    if loaded.warnings.is_empty() {
        outln!("no consistency warnings");
    } else {
        outln!(
            "{} consistency warning{}:",
            loaded.warnings.len(),
            if loaded.warnings.len() == 1 { "" } else { "s" }
        );
        for w in &loaded.warnings {
            outln!("  - {w}");
        }
    }
    Ok(())
}
