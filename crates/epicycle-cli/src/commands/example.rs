//! `epicycle example`: the built-in example gearbox files.

use anyhow::Result;
use clap::Args;
use epicycle_io::examples;

use crate::options::unknown_example;

/// The options of `epicycle example`.
#[derive(Args)]
pub(crate) struct ExampleArgs {
    /// Example name (`paper`, `lin-parker-3`, `lin-parker-4`, `lin-parker-5`).
    #[arg(allow_hyphen_values = true)]
    name: Option<String>,
}

/// Runs `epicycle example`: the named example's TOML, or the list of them.
pub(crate) fn exec(args: ExampleArgs) -> Result<()> {
    match args.name {
        None => {
            outln!("built-in examples (epicycle example NAME > gearbox.toml):");
            for e in &examples::EXAMPLES {
                outln!("  {:<14} {}", e.name, e.description);
            }
        }
        Some(n) => match examples::find(&n) {
            Some(e) => out!("{}", e.toml),
            None => return Err(unknown_example(&n).into()),
        },
    }
    Ok(())
}
