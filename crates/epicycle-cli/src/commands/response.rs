//! `epicycle response`: the forced response under load across a speed range, by harmonic
//! balance: dynamic mesh forces and factors, transmission errors, bearing forces, and the
//! peaks labelled with their mode and excitation order.

use anyhow::{bail, Context, Result};
use clap::Args;
use epicycle_core::response::{
    contact_option_errors, contact_response, forced_response, option_errors, ContactOptions,
    ResponseOptions, DEFAULT_HARMONICS, MAX_HARMONICS, MAX_POINTS,
};
use epicycle_core::Model;
use epicycle_io::output::response::{
    contact_csv, contact_json, contact_table, response_csv, response_json, response_table,
};
use epicycle_io::output::Provenance;

use crate::error::{InputError, Problems};
use crate::options::{Input, OutFormat, OutputFile, Quiet, TableFormat};
use crate::parse::{
    backlash_flag, bearing_clearance_flag, parse_usize, speed_range, torque_flag,
    transmission_error_flag, TO_RPM,
};

/// The options of `epicycle response`.
#[derive(Args)]
pub(crate) struct ResponseArgs {
    #[command(flatten)]
    input: Input,
    /// Sun speed range, e.g. 100rpm..6000rpm.
    #[arg(long, default_value = "100rpm..6000rpm", allow_hyphen_values = true)]
    speed: String,
    /// Number of speeds, evenly spaced over the range (default 1000).
    #[arg(long, allow_hyphen_values = true)]
    points: Option<String>,
    /// Input torque on the sun (default 100 N m), balanced by the carrier.
    #[arg(long, allow_hyphen_values = true)]
    torque: Option<String>,
    /// Mesh-frequency harmonics kept by the balance (default 12; a stiffness that jumps
    /// needs them to reach the highest natural frequency, which the output checks).
    #[arg(long, allow_hyphen_values = true)]
    harmonics: Option<String>,
    /// Skip the Floquet stability of each speed (with --contact: of the orbits).
    #[arg(long)]
    no_stability: bool,
    /// Nonlinear contact: a mesh carries force only in compression. Traces the periodic
    /// orbits over the speed range by arclength continuation, with the folds where an up-
    /// or a down-sweep jumps, and their Floquet stability (--points is not used).
    #[arg(long)]
    contact: bool,
    /// Unloaded transmission error, each mesh in its own mesh phase (a displacement
    /// excitation beside the stiffness variation): of every mesh, the peak at the mesh
    /// frequency (e.g. 2um) or the peaks at mesh harmonics 1, 2, ... (2um,0.5um); or,
    /// repeated, of each kind of mesh (sun-planet:2um, ring-planet:3um,1um); and beside
    /// either a planet's own (planet-2:4um, planet-2/ring-planet:4um).
    #[arg(long, allow_hyphen_values = true)]
    transmission_error: Vec<String>,
    /// With --contact: the back flanks meet after this separation (e.g. 50um); without it
    /// they never do.
    #[arg(long, allow_hyphen_values = true)]
    backlash: Option<String>,
    /// With --contact: the radial clearance of every planet bearing (e.g. 20um): the
    /// planet's centre moves freely that far from its pin's centre (half the bearing's
    /// diametral internal clearance) before the bearing carries load. Not with the
    /// torsional model.
    #[arg(long, allow_hyphen_values = true)]
    bearing_clearance: Option<String>,
    #[command(flatten)]
    format: TableFormat,
    #[command(flatten)]
    quiet: Quiet,
    #[command(flatten)]
    out: OutputFile,
}

/// Runs `epicycle response`.
pub(crate) fn exec(args: ResponseArgs) -> Result<()> {
    let mut pr = Problems::default();
    let range = match speed_range("speed", &args.speed) {
        Ok((lo, _)) if lo <= 0.0 => {
            pr.push(format!(
                "--speed {}: sun speeds must be positive",
                args.speed
            ));
            None
        }
        other => pr.take(other),
    };
    let points = match &args.points {
        Some(t) => pr.take(parse_usize("points", t, 2, MAX_POINTS)),
        None => Some(1000),
    };
    let torque = torque_flag(&mut pr, args.torque.as_deref());
    let harmonics = match &args.harmonics {
        Some(t) => pr.take(parse_usize("harmonics", t, 1, MAX_HARMONICS)),
        None => Some(DEFAULT_HARMONICS),
    };
    let backlash = backlash_flag(&mut pr, args.contact, args.backlash.as_deref());
    let bearing_clearance =
        bearing_clearance_flag(&mut pr, args.contact, args.bearing_clearance.as_deref());
    let transmission_error = transmission_error_flag(&mut pr, &args.transmission_error);
    pr.push_some(args.out.problem());
    pr.finish("response options", false)?;
    let transmission_error = transmission_error.expect("checked");
    let backlash = backlash.expect("checked");
    let bearing_clearance = bearing_clearance.expect("checked");
    let (Some((lo, hi)), Some(points), Some(torque), Some(harmonics)) =
        (range, points, torque, harmonics)
    else {
        unreachable!("a missing option was reported above");
    };
    let (lo, hi) = (lo * TO_RPM, hi * TO_RPM);
    let speeds: Vec<f64> = (0..points)
        .map(|i| lo + (hi - lo) * i as f64 / (points - 1) as f64)
        .collect();
    let loaded = args.input.load()?;
    let g = &loaded.gearbox;
    let a = &loaded.settings;
    let options = ResponseOptions {
        sun_rpm: speeds,
        torque,
        harmonics,
        stability: !args.no_stability,
        transmission_error,
    };
    let contact = ContactOptions {
        backlash,
        bearing_clearance,
        floquet_every: if args.no_stability {
            0
        } else {
            ContactOptions::default().floquet_every
        },
        ..ContactOptions::default()
    };
    // The rules that need the gearbox (the base period of a damaged tooth, the backlash
    // against the module), as flag errors.
    let mut errors = option_errors(g, a, &options);
    if args.contact {
        errors.extend(contact_option_errors(g, a, &options, &contact));
    }
    if !errors.is_empty() {
        let lines: Vec<String> = errors
            .iter()
            .map(|e| format!("--{} {}: {}", e.path.replace('_', "-"), e.value, e.rule))
            .collect();
        bail!(InputError(lines.join("\n")));
    }
    let model = Model::new(g, a.model);
    let p = Provenance::new(&g.name, &loaded.source, &model);
    if args.contact {
        let r = contact_response(g, a, &options, &contact).context("contact response failed")?;
        let text = args.format.render(
            || contact_table(&p, &r),
            || contact_json(&p, &r),
            || contact_csv(&p, &r),
        )?;
        return args.out.write(&text);
    }
    let bar = args
        .quiet
        .bar(points as u64, "{msg} [{bar:40}] {pos}/{len} ({eta})");
    bar.set_message("harmonic balance");
    let r = forced_response(g, a, &options, &|done| bar.set_position(done as u64))
        .context("forced response failed")?;
    bar.finish_and_clear();
    let text = args.format.render(
        || response_table(&p, &r),
        || response_json(&p, &r),
        || response_csv(&p, &r),
    )?;
    args.out.write(&text)?;
    // The table says it itself; the data formats carry it per speed (`resolved`).
    if !matches!(args.format.format, OutFormat::Table) {
        if let Some(note) = epicycle_io::output::response::unresolved_note(&r) {
            args.quiet.note(format_args!("note: {note}"));
        }
    }
    Ok(())
}
