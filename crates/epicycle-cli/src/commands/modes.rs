//! `epicycle modes`: natural frequencies and modes.

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_core::modal::rotating::{self, MAX_CARRIER_RPM, RAD_S_PER_RPM};
use epicycle_core::{modal, Model};
use epicycle_io::output::{self, Provenance};
use epicycle_io::units;

use crate::error::{InputError, Problems};
use crate::options::{Input, TableFormat};
use crate::parse::parse_value;

/// The options of `epicycle modes`.
#[derive(Args)]
pub(crate) struct ModesArgs {
    #[command(flatten)]
    input: Input,
    #[command(flatten)]
    format: TableFormat,
    /// Modes at this carrier speed (e.g. 3000rpm), in the frame that turns with the carrier,
    /// with the Coriolis and centripetal terms, and the critical speeds (divergence and
    /// flutter) of the gearbox. Either sense of rotation gives the same result.
    #[arg(long, allow_hyphen_values = true)]
    carrier_speed: Option<String>,
    /// With --carrier-speed: search the critical speeds up to this carrier speed (default
    /// 1.25 times the highest divergence boundary).
    #[arg(long, allow_hyphen_values = true, requires = "carrier_speed")]
    critical_up_to: Option<String>,
}

/// A carrier speed flag in rad/s: finite, not negative, at most [`MAX_CARRIER_RPM`].
fn carrier_speed(flag: &str, text: &str, positive: bool) -> Result<f64, anyhow::Error> {
    let v = parse_value(flag, text, units::Kind::Speed)?;
    if v < 0.0 || (positive && v == 0.0) {
        bail!(InputError(format!(
            "--{flag} {text}: the carrier speed must be {} (either sense of rotation gives the same modes: give its size)",
            if positive { "positive" } else { "zero or positive" }
        )));
    }
    if v / RAD_S_PER_RPM > MAX_CARRIER_RPM {
        bail!(InputError(format!(
            "--{flag} {text}: carrier speeds must be at most {MAX_CARRIER_RPM:e} rpm"
        )));
    }
    Ok(v)
}

/// Runs `epicycle modes`.
pub(crate) fn exec(args: ModesArgs) -> Result<()> {
    // Every flag error at once, before the file is read.
    let mut pr = Problems::default();
    let speed = args
        .carrier_speed
        .as_deref()
        .and_then(|t| pr.take(carrier_speed("carrier-speed", t, false)));
    let up_to = args
        .critical_up_to
        .as_deref()
        .and_then(|t| pr.take(carrier_speed("critical-up-to", t, true)));
    pr.finish("flags", false)?;
    let loaded = args.input.load()?;
    let model = Model::new(&loaded.gearbox, loaded.settings.model);
    if let Some(w) = speed {
        let study = rotating::carrier_speed_study(&model, w, up_to, rotating::SEARCH_POINTS)
            .context("modal analysis at carrier speed failed")?;
        let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
        let text = args.format.render(
            || output::rotating_table(&p, &study, &loaded.warnings),
            || output::rotating_json(&p, &study, &loaded.warnings),
            || output::rotating_csv(&p, &study),
        )?;
        out!("{text}");
        return Ok(());
    }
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
