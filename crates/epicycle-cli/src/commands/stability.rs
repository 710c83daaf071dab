//! `epicycle stability`: the Floquet stability map on a grid of sun speed and eps.

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_core::{stability, Model};
use epicycle_io::output::{dynamics, Provenance};

use crate::error::{InputError, Problems};
use crate::options::{DataFormatArg, Input, OutputFile, Quiet};
use crate::parse::{beyond_limits, eps_range, parse_grid, speed_range, TO_RPM};

/// The options of `epicycle stability`.
#[derive(Args)]
pub(crate) struct StabilityArgs {
    #[command(flatten)]
    input: Input,
    /// Sun speed range, e.g. 100rpm..6000rpm.
    #[arg(long, default_value = "100rpm..6000rpm", allow_hyphen_values = true)]
    speed: String,
    /// Range of eps (relative mesh stiffness variation), e.g. 0..0.3.
    #[arg(long, default_value = "0..0.3", allow_hyphen_values = true)]
    eps: String,
    /// Grid size, speeds x eps values.
    #[arg(long, default_value = "200x200", allow_hyphen_values = true)]
    grid: String,
    #[command(flatten)]
    format: DataFormatArg,
    #[command(flatten)]
    quiet: Quiet,
    #[command(flatten)]
    out: OutputFile,
}

/// The grid of a map: sun speeds (rpm) and values of eps.
struct Grid {
    speeds: Vec<f64>,
    eps: Vec<f64>,
}

impl StabilityArgs {
    /// The grid the options give, every problem of them reported at once.
    fn grid(&self) -> Result<Grid> {
        let mut pr = Problems::default();
        let range = match speed_range("speed", &self.speed) {
            Ok((lo, _)) if lo <= 0.0 => {
                pr.push(format!(
                    "--speed {}: sun speeds must be positive",
                    self.speed
                ));
                None
            }
            Ok((lo, hi)) => match beyond_limits("speed", &self.speed, lo) {
                Some(e) => {
                    pr.push(e.to_string());
                    None
                }
                None => Some((lo, hi)),
            },
            other => pr.take(other),
        };
        let eps = pr.take(eps_range(&self.eps));
        let grid = pr.take(parse_grid(&self.grid));
        pr.push_some(self.out.problem());
        pr.finish("stability options", false)?;
        // Every value is there: a missing one was reported above.
        let (Some((lo, hi)), Some((elo, ehi)), Some((ns, ne))) = (range, eps, grid) else {
            bail!(InputError("--speed, --eps, --grid: missing".into()));
        };
        Ok(Grid {
            speeds: linspace(lo * TO_RPM, hi * TO_RPM, ns),
            eps: linspace(elo, ehi, ne),
        })
    }
}

/// `n` evenly spaced values from `lo` to `hi`.
fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Runs `epicycle stability`.
pub(crate) fn exec(args: StabilityArgs) -> Result<()> {
    let loaded = args.input.load()?;
    let g = &loaded.gearbox;
    let a = &loaded.settings;
    let grid = args.grid()?;
    let points = grid.speeds.len() * grid.eps.len();
    let bar = args
        .quiet
        .bar(points as u64, "{msg} [{bar:40}] {pos}/{len} ({eta})");
    bar.set_message("Floquet map");
    let map = stability::stability_map(g, a, &grid.speeds, &grid.eps, &|done| {
        bar.set_position(done as u64)
    })
    .context("stability analysis failed")?;
    bar.finish_and_clear();
    let model = Model::new(g, a.model);
    let p = Provenance::new(&g.name, &loaded.source, &model);
    let text = args.format.render(
        || dynamics::stability_csv(&p, &map),
        || dynamics::stability_json(&p, &map),
    )?;
    args.out.write(&text)?;
    // The map's own verdict: a neutral point (undamped, spectral radius 1 within rounding)
    // is not unstable.
    let unstable = map.unstable_count();
    args.quiet.note(format_args!(
        "{unstable} of {points} grid points unstable (Floquet); Floquet and perturbation agree at {:.1}% of the points",
        100.0 * map.agreement()
    ));
    Ok(())
}
