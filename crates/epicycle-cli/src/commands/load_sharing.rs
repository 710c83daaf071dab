//! `epicycle load-sharing`: the planets' quasi-static loads with pin position errors, the
//! mesh load factor, and its distribution over a tolerance.

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_core::loadsharing::{monte_carlo, PinError, StaticSystem, MAX_SAMPLES, MAX_TOLERANCE};
use epicycle_core::Model;
use epicycle_io::output::load_sharing::{
    load_sharing_csv, load_sharing_json, load_sharing_table, LoadSharingRun,
};
use epicycle_io::output::Provenance;
use epicycle_io::units;

use crate::error::{InputError, Problems};
use crate::options::{Input, TableFormat};
use crate::parse::{parse_count, parse_usize, parse_value, torque_flag};

/// The options of `epicycle load-sharing`.
#[derive(Args)]
pub(crate) struct LoadSharingArgs {
    #[command(flatten)]
    input: Input,
    #[command(flatten)]
    format: TableFormat,
    /// Input torque on the sun (default 100 N m).
    #[arg(long, allow_hyphen_values = true)]
    torque: Option<String>,
    /// A planet's pin position error, `PLANET:tangential=20um,radial=-5um` (planets from 1;
    /// tangential positive in the sense the carrier angle grows, radial outward); repeat
    /// for several planets.
    #[arg(long = "pin-error", allow_hyphen_values = true)]
    pin_errors: Vec<String>,
    /// Also the distribution of K_gamma over random pin errors: each pin's centre
    /// uniformly in a circle of this diameter (a true-position tolerance, e.g. 20um).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<String>,
    /// Monte Carlo samples with --tolerance (default 2000).
    #[arg(long, allow_hyphen_values = true)]
    samples: Option<String>,
    /// Seed of the Monte Carlo samples (default 1).
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<String>,
}

/// Runs `epicycle load-sharing`.
pub(crate) fn exec(args: LoadSharingArgs) -> Result<()> {
    let mut pr = Problems::default();
    let torque = torque_flag(&mut pr, args.torque.as_deref());
    let tolerance = args.tolerance.as_deref().and_then(|t| {
        let v = pr.take(parse_value("tolerance", t, units::Kind::Length))?;
        if (0.0..=MAX_TOLERANCE).contains(&v) {
            Some(v)
        } else {
            pr.push(format!(
                "--tolerance {t}: the tolerance must be between 0 and {} mm",
                MAX_TOLERANCE * 1e3
            ));
            None
        }
    });
    let samples = match &args.samples {
        Some(t) => pr.take(parse_usize("samples", t, 1, MAX_SAMPLES)),
        None => Some(2000),
    };
    let seed = match &args.seed {
        Some(t) => pr.take(parse_count("seed", t, 0, u64::MAX)),
        None => Some(1),
    };
    pr.finish("flags", false)?;
    let (samples, seed) = (samples.expect("checked"), seed.expect("checked"));
    let loaded = args.input.load()?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    if model.translations.is_empty() {
        bail!(InputError(format!(
            "the {} model has no planet translations, so a pin error has nothing to act on: run --model planar (or paper)",
            model.kind
        )));
    }
    let mut pr = Problems::default();
    let errors: Vec<PinError> = args
        .pin_errors
        .iter()
        .filter_map(|t| {
            pr.take(
                epicycle_io::pin_errors::parse(t, model.planets)
                    .map_err(|e| InputError(format!("--pin-error {e}")).into()),
            )
        })
        .collect();
    pr.finish("pin errors", false)?;
    let torque = torque.expect("checked");
    let sys = StaticSystem::new(&loaded.gearbox, &model).context("load sharing failed")?;
    let s = sys.solve_with(torque, &errors);
    let dist = tolerance.map(|t| monte_carlo(&sys, torque, t, samples, seed));
    let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
    let run = LoadSharingRun {
        torque,
        errors: &errors,
        result: &s,
        distribution: dist.as_ref(),
    };
    let text = args.format.render(
        || load_sharing_table(&p, &run),
        || load_sharing_json(&p, &run),
        || load_sharing_csv(&p, &run),
    )?;
    out!("{text}");
    Ok(())
}
