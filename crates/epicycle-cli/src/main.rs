//! `epicycle`: the command-line tool. Argument parsing and dispatch only: each command
//! is a module of [`commands`], the option groups they share are in [`options`], and the
//! work is done by `epicycle-core` and `epicycle-io`.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[macro_use]
mod emit;
mod commands;
mod error;
mod options;
mod parse;

use error::InputError;

/// Dynamics of planetary gearboxes: lumped models from Lagrange's equations, modes and
/// resonances. Without a FILE, commands use the built-in example `paper` (the paper's
/// case study, Table 1).
#[derive(Parser)]
#[command(name = "epicycle", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// The subcommands, in the order `epicycle --help` lists them.
#[derive(Subcommand)]
enum Command {
    /// Natural frequencies and modes: frequency, multiplicity, class, energy shares,
    /// participation about the shaft axis.
    Modes(commands::modes::ModesArgs),
    /// Validates a gearbox file: every error at once, then the consistency warnings.
    Check(commands::check::CheckArgs),
    /// Prints the equations of motion derived from the model's energy terms.
    Equations(commands::equations::EquationsArgs),
    /// Mesh stiffness k(t) of every mesh over one carrier revolution, healthy and damaged
    /// (the paper's Fig. 6), with the contact ratios and the mesh frequency.
    Stiffness(commands::stiffness::StiffnessArgs),
    /// Possible and realised resonances of the time-varying mesh stiffness per component
    /// (perturbation method; the analogue of the paper's Table 3 and Fig. 5).
    Resonances(commands::resonances::ResonancesArgs),
    /// Stability map: Floquet spectral radius and growth rate on a grid of sun speed and
    /// eps, with the first-order perturbation prediction on the same grid.
    Stability(commands::stability::StabilityArgs),
    /// Characteristic frequencies (shafts, mesh and harmonics, planet pass, tooth-fault and
    /// bearing-defect frequencies, sidebands) at a sun speed, and the vulnerability table:
    /// where the excitations meet natural and realised resonance frequencies (Campbell data).
    Frequencies(commands::frequencies::FrequenciesArgs),
    /// Quasi-static load sharing among the planets with pin position errors: each planet's
    /// mesh loads, the mesh load factor K_gamma, and its distribution over a tolerance.
    LoadSharing(commands::load_sharing::LoadSharingArgs),
    /// Forced response under load across a speed range, by harmonic balance: dynamic mesh
    /// forces and factors, transmission errors and bearing forces per speed, with the
    /// peaks labelled by mode and excitation order and the Floquet-unstable speeds marked.
    Response(commands::response::ResponseArgs),
    /// Simulates the accelerometer signal on the ring housing, healthy or faulty; writes
    /// the time series (CSV, WAV), spectra, envelope and order spectra and a spectrogram
    /// into a folder, and lists the strongest peaks with the frequency each matches.
    Simulate(commands::simulate::SimulateArgs),
    /// Diagnoses a recorded (or simulated) signal: order tracking, synchronous averages
    /// of the sun, planets and carrier, envelope in the kurtogram's band, condition
    /// indicators, the predicted families' levels, and a verdict per component.
    Diagnose(commands::diagnose::DiagnoseArgs),
    /// Finite-element modal analysis with Gmsh and CalculiX (packages `gmsh`,
    /// `calculix-ccx`), compared with the lumped models: the analogue of the paper's Tables
    /// 5 and 6. Every generated file (geometry script, mesh, deck, results) stays in the
    /// output folder.
    Fe(commands::fe::FeArgs),
    /// A parameter study: a base gearbox, fields varied on grids, lists or Monte Carlo
    /// distributions, and analyses run on every variant in parallel; one Apache Parquet
    /// row per variant with its inputs, outputs, status and provenance. Restartable.
    Sweep(commands::sweep::SweepArgs),
    /// One self-contained HTML report of every analysis (gearbox, equations, modes with
    /// mode-shape pictures, energy, mesh stiffness, resonances, responses, stability map,
    /// Campbell diagram, simulated spectrum, FE comparison), each figure also as SVG and PNG.
    Report(commands::report::ReportArgs),
    /// Writes a built-in example gearbox file (commented TOML) to standard output; without
    /// a name, lists them.
    Example(commands::example::ExampleArgs),
}

/// Runs the command.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes(args) => commands::modes::exec(args),
        Command::Check(args) => commands::check::exec(args),
        Command::Equations(args) => commands::equations::exec(args),
        Command::Stiffness(args) => commands::stiffness::exec(args),
        Command::Resonances(args) => commands::resonances::exec(args),
        Command::Stability(args) => commands::stability::exec(args),
        Command::Frequencies(args) => commands::frequencies::exec(args),
        Command::LoadSharing(args) => commands::load_sharing::exec(args),
        Command::Response(args) => commands::response::exec(args),
        Command::Simulate(args) => commands::simulate::exec(args),
        Command::Diagnose(args) => commands::diagnose::exec(args),
        Command::Fe(args) => commands::fe::exec(args),
        Command::Sweep(args) => commands::sweep::exec(args),
        Command::Report(args) => commands::report::exec(args),
        Command::Example(args) => commands::example::exec(args),
    }
}

/// Exit code 0 on success, 2 for bad input ([`InputError`]), 1 for any other error.
fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
