//! `epicycle load-sharing`: the planets' quasi-static loads with pin position errors, the
//! mesh load factor, and its distribution over a tolerance.

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_core::loadsharing::{monte_carlo, PinError, StaticSystem};
use epicycle_core::Model;
use epicycle_io::output::Provenance;
use epicycle_io::units;
use serde_json::json;

use crate::error::{InputError, Problems};
use crate::options::{Input, TableFormat};
use crate::parse::{parse_count, parse_usize, parse_value};

/// Most Monte Carlo samples the flag takes.
const MAX_SAMPLES: usize = 1_000_000;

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

/// Parses `PLANET:tangential=..,radial=..` (planets from 1).
fn pin_error(text: &str, planets: usize) -> Result<PinError> {
    let rule = "the form is PLANET:tangential=20um,radial=-5um (planets from 1)";
    let Some((p, rest)) = text.split_once(':') else {
        bail!(InputError(format!("--pin-error {text}: {rule}")));
    };
    let planet = match p.trim().parse::<usize>() {
        Ok(k) if k >= 1 && k <= planets => k - 1,
        _ => bail!(InputError(format!(
            "--pin-error {text}: the planet must be 1 to {planets}"
        ))),
    };
    let mut e = PinError {
        planet,
        radial: 0.0,
        tangential: 0.0,
    };
    for part in rest.split(',') {
        let Some((k, v)) = part.split_once('=') else {
            bail!(InputError(format!("--pin-error {text}: {rule}")));
        };
        let value = parse_value("pin-error", v.trim(), units::Kind::Length)?;
        if value.abs() > 1e-2 {
            bail!(InputError(format!(
                "--pin-error {text}: a pin error must be at most 10 mm"
            )));
        }
        match k.trim() {
            "tangential" => e.tangential = value,
            "radial" => e.radial = value,
            other => bail!(InputError(format!(
                "--pin-error {text}: unknown direction '{other}' ({rule})"
            ))),
        }
    }
    Ok(e)
}

/// Runs `epicycle load-sharing`.
pub(crate) fn exec(args: LoadSharingArgs) -> Result<()> {
    let mut pr = Problems::default();
    let torque = match &args.torque {
        Some(t) => pr
            .take(parse_value("torque", t, units::Kind::Torque))
            .and_then(|v| {
                if v > 0.0 && v <= 1e9 {
                    Some(v)
                } else {
                    pr.push(format!(
                        "--torque {t}: the torque must be positive and at most 1e9 N m"
                    ));
                    None
                }
            }),
        None => Some(100.0),
    };
    let tolerance = args.tolerance.as_deref().and_then(|t| {
        let v = pr.take(parse_value("tolerance", t, units::Kind::Length))?;
        if (0.0..=2e-2).contains(&v) {
            Some(v)
        } else {
            pr.push(format!(
                "--tolerance {t}: the tolerance must be between 0 and 20 mm"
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
        .filter_map(|t| pr.take(pin_error(t, model.planets)))
        .collect();
    pr.finish("pin errors", false)?;
    let torque = torque.expect("checked");
    let sys = StaticSystem::new(&loaded.gearbox, &model).context("load sharing failed")?;
    let s = sys.solve_with(torque, &errors);
    let dist = tolerance.map(|t| monte_carlo(&sys, torque, t, samples, seed));
    let p = Provenance::new(&loaded.gearbox.name, &loaded.source, &model);
    let text = args.format.render(
        || {
            let mut o = format!(
                "epicycle {} - quasi-static load sharing with pin position errors\ngearbox: {} ({})\nmodel:   {} - {}\n",
                env!("CARGO_PKG_VERSION"),
                p.gearbox,
                p.source,
                p.model,
                p.model_description
            );
            o.push_str(&format!(
                "torque {torque} N m on the sun, balanced by the carrier; linear meshes (no contact loss), mean stiffness\n"
            ));
            let list: Vec<String> = errors
                .iter()
                .map(|e| {
                    format!(
                        "planet {}: tangential {:.1} um, radial {:.1} um",
                        e.planet + 1,
                        e.tangential * 1e6,
                        e.radial * 1e6
                    )
                })
                .collect();
            o.push_str(&format!(
                "pin errors: {}\n\n",
                if list.is_empty() { "none".into() } else { list.join("; ") }
            ));
            o.push_str(&format!(
                "{:>6}  {:>16}  {:>17}\n",
                "planet", "sun-planet (N)", "ring-planet (N)"
            ));
            for (i, (a, b)) in s.sun_planet.iter().zip(&s.ring_planet).enumerate() {
                o.push_str(&format!("{:>6}  {a:>16.2}  {b:>17.2}\n", i + 1));
            }
            o.push_str(&format!(
                "\nmesh load factor K_gamma (max / mean): sun-planet {:.4}, ring-planet {:.4}\n",
                s.k_gamma, s.k_gamma_ring
            ));
            if !s.contact_loss.is_empty() {
                o.push_str(&format!(
                    "CONTACT LOSS: {} pulled into tension; real teeth separate there and this linear result does not hold\n",
                    s.contact_loss.join(", ")
                ));
            }
            if let Some(d) = &dist {
                o.push_str(&format!(
                    "\nMonte Carlo: {} samples (seed {}), each pin's centre uniformly in a circle of diameter {:.1} um:\n  K_gamma mean {:.4}, median {:.4}, 95 % {:.4}, 99 % {:.4}, max {:.4}; samples with contact loss: {}\n",
                    d.samples, d.seed, d.tolerance * 1e6, d.mean, d.p50, d.p95, d.p99, d.max, d.contact_loss_samples
                ));
            }
            o
        },
        || {
            json!({
                "epicycle_version": env!("CARGO_PKG_VERSION"),
                "gearbox": p.gearbox,
                "source": p.source,
                "model": p.model,
                "model_description": p.model_description,
                "torque_n_m": torque,
                "pin_errors_m": errors,
                "sun_planet_load_n": s.sun_planet,
                "ring_planet_load_n": s.ring_planet,
                "k_gamma": s.k_gamma,
                "k_gamma_ring": s.k_gamma_ring,
                "contact_loss": s.contact_loss,
                "monte_carlo": dist.as_ref().map(|d| json!({
                    "tolerance_m": d.tolerance,
                    "samples": d.samples,
                    "seed": d.seed,
                    "mean": d.mean,
                    "p50": d.p50,
                    "p95": d.p95,
                    "p99": d.p99,
                    "max": d.max,
                    "contact_loss_samples": d.contact_loss_samples,
                })),
            })
        },
        || {
            let mut o = p.csv_header("load sharing");
            o.push_str(&format!("# torque {torque} N m; K_gamma {} (sun-planet), {} (ring-planet)\n", s.k_gamma, s.k_gamma_ring));
            o.push_str("planet,sun_planet_load_n,ring_planet_load_n\n");
            for (i, (a, b)) in s.sun_planet.iter().zip(&s.ring_planet).enumerate() {
                o.push_str(&format!("{},{a},{b}\n", i + 1));
            }
            o
        },
    )?;
    out!("{text}");
    Ok(())
}
