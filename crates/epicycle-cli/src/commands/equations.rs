//! `epicycle equations`: the equations of motion from the model's energy terms.

use anyhow::Result;
use clap::{Args, ValueEnum};
use epicycle_core::model::equations::{self, Equations};
use epicycle_core::Model;
use epicycle_io::Loaded;

use crate::options::Input;

/// The formats of `epicycle equations`.
#[derive(Clone, Copy, ValueEnum)]
enum EqFormat {
    Text,
    Latex,
    Json,
}

/// The options of `epicycle equations`.
#[derive(Args)]
pub(crate) struct EquationsArgs {
    #[command(flatten)]
    input: Input,
    /// Output format: plain text, LaTeX (an align environment) or JSON.
    #[arg(long, value_enum, default_value_t = EqFormat::Text)]
    format: EqFormat,
}

/// Runs `epicycle equations`.
pub(crate) fn exec(args: EquationsArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    let eq = equations::derive(&model);
    match args.format {
        EqFormat::Json => outln!("{}", serde_json::to_string_pretty(&eq)?),
        EqFormat::Latex => out!("{}", latex(&eq, &model, &loaded)),
        EqFormat::Text => out!("{}", text(&eq, &model, &loaded)),
    }
    Ok(())
}

/// The equations as a LaTeX align environment, under a comment naming the model.
fn latex(eq: &Equations, model: &Model, loaded: &Loaded) -> String {
    let mut o = format!(
        "% epicycle {}: equations of motion of model '{}' ({}), from {}\n",
        env!("CARGO_PKG_VERSION"),
        model.kind,
        model.kind.description(),
        loaded.source
    );
    o.push_str("\\begin{align}\n");
    let n = eq.latex.len();
    for (i, l) in eq.latex.iter().enumerate() {
        o.push_str(&format!("  {l}{}\n", if i + 1 < n { " \\\\" } else { "" }));
    }
    o.push_str("\\end{align}\n");
    o
}

/// The equations as plain text: coordinates, parameters, energies, deflections, and
/// Lagrange's equations.
fn text(eq: &Equations, model: &Model, loaded: &Loaded) -> String {
    let mut o = String::new();
    o.push_str(&format!(
        "epicycle {} - equations of motion\n",
        env!("CARGO_PKG_VERSION")
    ));
    o.push_str(&format!(
        "gearbox: {} ({})\n",
        loaded.gearbox.name, loaded.source
    ));
    o.push_str(&format!(
        "model:   {} - {}\n\n",
        model.kind,
        model.kind.description()
    ));
    o.push_str(&format!(
        "coordinates ({} DOF): {}\n",
        eq.coordinates.len(),
        eq.coordinates.join(", ")
    ));
    o.push_str("parameters (SI):\n");
    for (name, v) in &eq.parameters {
        o.push_str(&format!("  {name:<14} = {v:.6e}\n"));
    }
    let lists = [
        ("\nkinetic energy T = sum of:\n", &eq.kinetic),
        ("\nstrain energy U = sum of:\n", &eq.strain),
        (
            "\nmesh deflections (positive when the teeth are compressed):\n",
            &eq.deflections,
        ),
        (
            "\nLagrange's equations d/dt(dT/dq') + dU/dq = 0, one per coordinate [q]:\n",
            &eq.text,
        ),
    ];
    for (title, lines) in lists {
        o.push_str(title);
        for l in lines {
            o.push_str(&format!("  {l}\n"));
        }
    }
    if !eq.notes.is_empty() {
        o.push_str("\nnotes:\n");
        for n in &eq.notes {
            o.push_str(&format!("  {n}\n"));
        }
    }
    o
}
