//! Runs the analyses, with the same library calls as the command-line tool's commands.

use epicycle_core::frequencies::{self, campbell, Characteristic};
use epicycle_core::loadsharing::{LoadFactorDistribution, Tolerances};
use epicycle_core::modal::rotating::{
    CriticalSpeeds, RotatingModes, RotatingSystem, RAD_S_PER_RPM, SEARCH_POINTS,
};
use epicycle_core::modal::{self, Modes};
use epicycle_core::model::equations::{self, Equations};
use epicycle_core::perturbation::{self, response::FrequencyResponse, ResonanceAnalysis};
use epicycle_core::response::{
    self, ContactOptions, ContactResponse, ForcedResponse, ResponseOptions,
};
use epicycle_core::signal::{self, Spectrum};
use epicycle_core::simulate::{self, Simulation, SimulationSettings};
use epicycle_core::stability::{self, map::StabilityMap};
use epicycle_core::stiffness::energy::damage::DamageWindow;
use epicycle_core::stiffness::energy::gearbox::{tooth_damage, PlanetFlank, ToothDefect};
use epicycle_core::stiffness::{Damage, DamagedGear, MeshVariation, Revolution};
use epicycle_core::{AnalysisError, AnalysisSettings, Gearbox, Model};
use epicycle_io::Loaded;

use crate::{Progress, ReportError, Settings};

/// A labelled spectral peak.
#[derive(Debug, Clone)]
pub struct Peak {
    /// Frequency, Hz.
    pub hz: f64,
    /// Amplitude, m/s².
    pub amplitude: f64,
    /// The characteristic frequency it matches: name and frequency, Hz.
    pub label: Option<(String, f64)>,
}

/// The results the report shows.
#[derive(Debug, Clone)]
pub struct Results {
    /// The gearbox.
    pub gearbox: Gearbox,
    /// The settings it was analysed under.
    pub settings: AnalysisSettings,
    /// Its consistency warnings.
    pub warnings: Vec<String>,
    /// Where it came from.
    pub source: String,
    /// The model that ran.
    pub model: Model,
    /// Modal analysis (`epicycle modes`).
    pub modes: Modes,
    /// Equations of motion (`epicycle equations`).
    pub equations: Equations,
    /// Mesh stiffness over one carrier revolution, healthy and damaged (`epicycle
    /// stiffness`), and the damage that was drawn.
    pub stiffness: Revolution,
    /// The damage of the stiffness figure, and whether it is the file's own.
    pub damage: (Damage, bool),
    /// Where the stiffness figure's damage comes from, in words.
    pub damage_origin: String,
    /// With the tooth geometry: the sun-planet mesh over a sun tooth's engagement from the
    /// potential-energy method, healthy and damaged, for a root crack and a spall (the
    /// defect in words and its window); empty without `[gears]`.
    pub tooth_damage: Vec<(String, DamageWindow)>,
    /// Possible and realised resonances (`epicycle resonances`).
    pub resonances: ResonanceAnalysis,
    /// First-order response per component (`epicycle resonances --response`).
    pub response: FrequencyResponse,
    /// Stability map (`epicycle stability`).
    pub stability: StabilityMap,
    /// Campbell diagram (`epicycle frequencies --campbell`).
    pub campbell: campbell::Campbell,
    /// Characteristic frequencies at the report's speed.
    pub characteristic: Vec<Characteristic>,
    /// Mesh frequency at the report's speed, Hz.
    pub mesh_hz: f64,
    /// The simulation settings that ran.
    pub simulation_settings: SimulationSettings,
    /// Simulation summary: samples, step, RMS (m/s²).
    pub simulation: SimulationSummary,
    /// Amplitude spectrum of the simulated signal (mean removed).
    pub spectrum: Spectrum,
    /// Its strongest peaks, labelled.
    pub peaks: Vec<Peak>,
    /// The modes against carrier speed and the critical speeds (none for the torsional
    /// model, which has no translation for a turning carrier to act on).
    pub carrier_sweep: Option<CarrierSweep>,
    /// The forced response under the simulation's torque over the stability map's speeds
    /// (`epicycle response`), or why it was left out.
    pub forced: Result<ForcedResponse, String>,
    /// The periodic orbits with tooth contact loss over the same speeds
    /// (`epicycle response --contact`), traced where the linear response loses contact at
    /// some speed (its result does not hold there) or the simulation asks for contact;
    /// `None` otherwise, and the reason where the continuation failed.
    pub contact: Option<Result<ContactResponse, String>>,
    /// Load sharing with manufacturing errors (`epicycle load-sharing`), or why it was
    /// left out.
    pub load_sharing: Result<LoadSharingSummary, String>,
    /// The fault families in the simulated signal ([`frequencies::fault_family`]): the
    /// simulated faults', and the file's damaged tooth's unless a simulated tooth fault
    /// replaces it.
    pub signal_families: Vec<&'static str>,
}

/// What each kind of manufacturing error does to the planets' load sharing, and a Monte
/// Carlo over illustrative tolerances.
#[derive(Debug, Clone)]
pub struct LoadSharingSummary {
    /// Input torque, N m.
    pub torque: f64,
    /// Per error of [`LOAD_SHARING_ERROR`] alone: what it is, and the sun-planet and
    /// ring-planet load factors it gives (the worst over the rotation for a run-out).
    pub rows: Vec<(String, f64, f64)>,
    /// The Monte Carlo's tolerances.
    pub tolerances: Tolerances,
    /// Its distribution.
    pub distribution: LoadFactorDistribution,
}

/// The size of each error of the report's load-sharing table, m.
pub const LOAD_SHARING_ERROR: f64 = 10e-6;
/// Samples of the report's load-sharing Monte Carlo.
pub const LOAD_SHARING_SAMPLES: usize = 1000;

/// The modes against carrier speed (`epicycle modes --carrier-speed`), for models that
/// translate.
#[derive(Debug, Clone)]
pub struct CarrierSweep {
    /// Carrier speeds of the sweep, rpm, from 0.
    pub speeds_rpm: Vec<f64>,
    /// The modes at each.
    pub modes: Vec<RotatingModes>,
    /// The critical speeds, searched to 1.25 times the highest divergence boundary.
    pub critical: CriticalSpeeds,
    /// The report's sun-speed range as carrier speeds (ring fixed), rpm.
    pub operating_rpm: (f64, f64),
}

/// What the report says about the simulation run.
#[derive(Debug, Clone)]
pub struct SimulationSummary {
    /// Number of samples.
    pub samples: usize,
    /// Integration step, s.
    pub step_s: f64,
    /// RMS of the signal, m/s².
    pub rms: f64,
    /// Highest natural frequency of the model, Hz.
    pub highest_natural_hz: f64,
    /// With a planet-bearing clearance, how each planet's bearing fared (empty without).
    pub bearing_contact: Vec<simulate::BearingContact>,
}

fn analysis(what: &'static str) -> impl Fn(AnalysisError) -> ReportError {
    move |e| match e {
        AnalysisError::Invalid(i) => ReportError::Input(i.to_string()),
        source => ReportError::Analysis { what, source },
    }
}

/// The distinct family names, in order of first appearance.
fn family_names(names: impl Iterator<Item = &'static str>) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for name in names {
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

pub fn run(loaded: &Loaded, s: &Settings, progress: Progress) -> Result<Results, ReportError> {
    let g = &loaded.gearbox;
    let a = &loaded.settings;
    progress("modes", 0.0);
    let model = Model::new(g, a.model);
    let modes = modal::analyse(&model).map_err(analysis("modal analysis"))?;
    let equations = equations::derive(&model);

    progress("mesh stiffness", 0.02);
    // The file's damage; else, with the tooth geometry, a 1 mm root crack on a sun tooth
    // (its window of the same stiffness loss); else 30 % of a sun tooth's stiffness.
    let illustrative_crack = epicycle_core::stiffness::energy::damage::RootCrack {
        depth: 1e-3,
        angle: 45f64.to_radians(),
        mouth: 0.5,
        width: 1.0,
    };
    let crack = g.gear_geometry.and_then(|gg| {
        epicycle_core::stiffness::energy::gearbox::crack_damage(
            g,
            &gg,
            DamagedGear::Sun,
            illustrative_crack,
        )
        .ok()
    });
    let (damage, own, damage_origin) = match (a.mesh_variation.damage, crack) {
        (Some(d), _) => (d, true, "the file's [mesh_variation.damage]".to_string()),
        (None, Some((d, _))) => (
            d,
            false,
            "an illustration: a 1 mm root crack at 45 deg on a sun tooth (mouth halfway up the fillet, through the face), turned by the potential-energy method of the file's [gears] into the window of the same stiffness loss; the file gives no damage, so the other analyses are healthy".to_string(),
        ),
        (None, None) => (
            Damage {
                gear: DamagedGear::Sun,
                depth: 0.3,
                extent: 1.0,
                ring_mesh: None,
                steps: None,
            },
            false,
            "an illustration: the file gives no damage, so the other analyses are healthy"
                .to_string(),
        ),
    };
    // The exact shape of a crack's and a spall's loss, in physical units.
    let tooth_damage: Vec<(String, DamageWindow)> = g
        .gear_geometry
        .map(|gg| {
            let defects = [
                (
                    "1 mm root crack at 45 deg (mouth halfway up the fillet, through the face)",
                    ToothDefect::Crack(illustrative_crack),
                ),
                (
                    "2 mm x 2 mm spall, 0.2 mm deep, at the pitch circle",
                    ToothDefect::Spall {
                        length: 2e-3,
                        width: 2e-3,
                        depth: 0.2e-3,
                        radius: None,
                        planet_flank: PlanetFlank::Sun,
                    },
                ),
            ];
            defects
                .into_iter()
                .filter_map(|(name, d)| {
                    let (_, mut w) = tooth_damage(g, &gg, DamagedGear::Sun, d).ok()?;
                    Some((name.to_string(), w.pop()?))
                })
                .collect()
        })
        .unwrap_or_default();
    let damaged = MeshVariation {
        damage: Some(damage),
        ..a.mesh_variation.clone()
    };
    let stiffness = damaged.revolution(g, a.speed, 20);

    // The resonance analysis and the stability map side by side: each has stretches that
    // keep one core busy (with a damaged tooth, the resonances' source trees and the
    // map's rows), so together they fill both.
    progress("resonances and stability map", 0.04);
    let (ns, ne) = s.grid;
    let speeds = linspace(s.stability_rpm.0, s.stability_rpm.1, ns);
    let epss = linspace(s.eps.0, s.eps.1, ne);
    let total = (ns * ne) as f64;
    let (resonance_part, stability) = rayon::join(
        || {
            perturbation::study::resonances(
                g,
                a,
                Some(perturbation::study::ResponseGrid::default()),
            )
        },
        || {
            stability::stability_map(g, a, &speeds, &epss, &|done| {
                progress("stability map", 0.08 + 0.5 * done as f64 / total)
            })
        },
    );
    let (resonances, response) = resonance_part.map_err(analysis("resonance analysis"))?;
    let response = response.expect("a response grid was asked for");
    let stability = stability.map_err(analysis("stability analysis"))?;

    progress("Campbell diagram", 0.58);
    let targets = campbell::targets_from_resonances(&resonances);
    // The families of the gearbox's own damaged tooth and of the simulated faults are
    // excitations too.
    let own_family = own.then_some(frequencies::tooth_family(damage.gear));
    let families = family_names(
        own_family
            .into_iter()
            .chain(s.faults.iter().map(frequencies::fault_family)),
    );
    // The simulated signal's: its faults', and the file's damaged tooth unless a simulated
    // tooth fault replaces it.
    let simulated_tooth = s
        .faults
        .iter()
        .any(|f| matches!(f, simulate::Fault::Tooth(_)));
    let signal_families: Vec<&'static str> = family_names(
        own_family
            .filter(|_| !simulated_tooth)
            .into_iter()
            .chain(s.faults.iter().map(frequencies::fault_family)),
    );
    let campbell = campbell::campbell_with_families(
        g,
        &a.mesh_variation.phasing,
        a.speed,
        &targets,
        s.range_rpm,
        s.harmonics,
        &families,
    )
    .map_err(|e| ReportError::Input(e.to_string()))?;
    let c = frequencies::characteristic(g, &a.mesh_variation.phasing, s.speed_rpm, 10, 3)
        .map_err(|e| ReportError::Input(e.to_string()))?;
    let mesh_hz = c.speeds.mesh_hz;

    progress("simulation", 0.6);
    let settings = s.simulation();
    let sim: Simulation =
        simulate::simulate(g, a, &settings, &|f| progress("simulation", 0.6 + 0.28 * f))
            .map_err(analysis("simulation"))?;
    let x = &sim.acceleration;
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let ac: Vec<f64> = x.iter().map(|v| v - mean).collect();
    // The simulation checked its signal finite; its spectrum can still overflow for a
    // signal near the top of double precision: an analysis failure, not bad input.
    let spectrum_failed = |cause: String| ReportError::Analysis {
        what: "simulation",
        source: AnalysisError::SimulationFailed { cause },
    };
    let spectrum = signal::amplitude_spectrum(&ac, settings.sample_rate, signal::Window::Hann)
        .map_err(|e| spectrum_failed(format!("spectrum: {e}")))?;
    if let Some(i) = spectrum.amplitude.iter().position(|a| !a.is_finite()) {
        return Err(spectrum_failed(format!(
            "bin {i} of the spectrum is {}: the signal is too large for it in double precision",
            spectrum.amplitude[i]
        )));
    }
    let list = frequencies::for_labelling(&c.frequencies, 5);
    let df = settings.sample_rate / x.len().max(1) as f64;
    // The lowest bins hold what is left of the static load after removing the mean.
    let peaks = signal::peaks(&spectrum, s.peaks + 2, 3.0 * df)
        .iter()
        .filter(|p| p.freq_hz > 1.5 * df)
        .take(s.peaks)
        .map(|p| Peak {
            hz: p.freq_hz,
            amplitude: p.amplitude,
            label: frequencies::label(p.freq_hz, &list, 0.25 * df).map(|l| (l.name.clone(), l.hz)),
        })
        .collect();
    let simulation = SimulationSummary {
        samples: x.len(),
        step_s: sim.step_s,
        rms: signal::rms(x),
        highest_natural_hz: sim.highest_natural_hz,
        bearing_contact: sim.bearing_contact.clone(),
    };

    progress("modes against carrier speed", 0.9);
    let carrier_sweep = carrier_sweep(&model, g, s).map_err(analysis("carrier-speed sweep"))?;
    progress("forced response", 0.95);
    let (forced, contact) = forced(g, a, s, &settings)?;
    let load_sharing = load_sharing(g, &model, settings.input_torque);

    Ok(Results {
        carrier_sweep,
        forced,
        contact,
        load_sharing,
        gearbox: g.clone(),
        settings: a.clone(),
        warnings: loaded.warnings.iter().map(|w| w.to_string()).collect(),
        source: loaded.source.clone(),
        model,
        modes,
        equations,
        stiffness,
        damage: (damage, own),
        signal_families,
        damage_origin,
        tooth_damage,
        resonances,
        response,
        stability,
        campbell,
        characteristic: c.frequencies,
        mesh_hz,
        simulation_settings: settings,
        simulation,
        spectrum,
        peaks,
    })
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1).max(1) as f64)
        .collect()
}

/// Speeds of the forced response.
const FORCED_POINTS: usize = 400;

/// The forced response over the stability map's speed range under the simulation's torque
/// (100 N m when the simulation runs unloaded) and transmission error, with the default
/// harmonics; left out, with the reason, for a damaged tooth (its long base period makes
/// the balance too large for a report). Where the linear response loses contact at some
/// speed, or the simulation asks for contact or a planet-bearing clearance, also the
/// periodic orbits with contact loss (and the simulation's backlash and clearance) over
/// the same range.
#[allow(clippy::type_complexity)]
fn forced(
    g: &Gearbox,
    a: &AnalysisSettings,
    s: &Settings,
    sim: &SimulationSettings,
) -> Result<
    (
        Result<ForcedResponse, String>,
        Option<Result<ContactResponse, String>>,
    ),
    ReportError,
> {
    let q = a.mesh_variation.damage_period(g);
    if q > 1 {
        return Ok((
            Err(format!(
                "The damaged tooth makes the base period {q} mesh periods long, and the balance \
                 {q} times larger per harmonic: too large for the report. Run `epicycle response` \
                 with few harmonics (docs/forced-response.md)."
            )),
            None,
        ));
    }
    let torque = if sim.input_torque > 0.0 {
        sim.input_torque
    } else {
        100.0
    };
    let mut o = ResponseOptions {
        torque,
        transmission_error: sim.transmission_error.clone(),
        ..ResponseOptions::new(linspace(
            s.stability_rpm.0,
            s.stability_rpm.1,
            FORCED_POINTS,
        ))
    };
    // The balance keeps every harmonic of the simulation's transmission error (the
    // simulation integrates them all).
    o.harmonics = o.harmonics.max(sim.transmission_error.highest_harmonic());
    let linear =
        response::forced_response(g, a, &o, &|_| {}).map_err(analysis("forced response"))?;
    let asked = sim.contact.is_some() || sim.bearing_clearance.is_some();
    let contact = (asked || linear.contact_loss.iter().any(|x| *x)).then(|| {
        let c = ContactOptions {
            backlash: sim.contact.and_then(|c| c.backlash),
            bearing_clearance: sim.bearing_clearance,
            ..ContactOptions::default()
        };
        response::contact_response(g, a, &o, &c).map_err(|e| e.to_string())
    });
    Ok((Ok(linear), contact))
}

/// The load factor of each kind of error alone ([`LOAD_SHARING_ERROR`] on planet 1, or the
/// sun's or the ring's run-out where the model translates them) and a Monte Carlo over
/// illustrative tolerances (20 um true position, 20 um radial run-out of every gear the
/// model translates, a 40 um tooth-thickness band; seed 1), at `torque` (100 N m when the
/// simulation runs unloaded). Left out, with the reason, for a model without planet
/// translations.
fn load_sharing(g: &Gearbox, model: &Model, torque: f64) -> Result<LoadSharingSummary, String> {
    use epicycle_core::loadsharing::{
        monte_carlo_with, Gear, ManufacturingErrors, PinError, Runout, StaticSystem, ThicknessError,
    };
    if model.translations.is_empty() {
        return Err(format!(
            "The {} model has no planet translations, so pin errors, run-out and tooth              thickness have nothing to act on: run the report with the planar or a paper              model for this section.",
            model.kind
        ));
    }
    let torque = if torque > 0.0 { torque } else { 100.0 };
    let sys = StaticSystem::new(g, model).map_err(|e| format!("Load sharing failed: {e}"))?;
    let e = LOAD_SHARING_ERROR;
    let um = e * 1e6;
    let none = ManufacturingErrors::default;
    let pin = |radial: f64, tangential: f64| ManufacturingErrors {
        pins: vec![PinError {
            planet: 0,
            radial,
            tangential,
        }],
        ..none()
    };
    let runout = |gear: Gear| ManufacturingErrors {
        runout: vec![Runout {
            gear,
            eccentricity: e,
            angle: 0.0,
        }],
        ..none()
    };
    let mut cases = vec![
        (
            format!("planet 1's pin {um:.0} um off tangentially"),
            pin(0.0, e),
        ),
        (
            format!("planet 1's pin {um:.0} um off radially"),
            pin(e, 0.0),
        ),
        (
            format!("planet 1's teeth {um:.0} um thinner"),
            ManufacturingErrors {
                thickness: vec![ThicknessError {
                    planet: 0,
                    deviation: -e,
                }],
                ..none()
            },
        ),
        (
            format!("planet 1 eccentric by {um:.0} um (worst over the rotation)"),
            runout(Gear::Planet(0)),
        ),
    ];
    let mut tolerances = Tolerances {
        position: 20e-6,
        runout_planets: 20e-6,
        thickness: 40e-6,
        ..Tolerances::default()
    };
    for (gear, name) in [(Gear::Sun, "sun"), (Gear::Ring, "ring")] {
        let errors = runout(gear);
        if sys.unsupported(&errors).is_empty() {
            cases.push((
                format!("the {name} eccentric by {um:.0} um (worst over the rotation)"),
                errors,
            ));
            match gear {
                Gear::Sun => tolerances.runout_sun = 20e-6,
                _ => tolerances.runout_ring = 20e-6,
            }
        }
    }
    let mut rows = Vec::new();
    for (label, errors) in cases {
        let r = sys
            .solve_errors(torque, &errors)
            .map_err(|e| format!("Load sharing failed: {e}"))?;
        rows.push((label, r.k_gamma, r.k_gamma_ring));
    }
    let distribution = monte_carlo_with(&sys, torque, &tolerances, LOAD_SHARING_SAMPLES, 1)
        .map_err(|e| format!("Load sharing failed: {e}"))?;
    Ok(LoadSharingSummary {
        torque,
        rows,
        tolerances,
        distribution,
    })
}

/// Carrier speeds of the sweep's figure.
const SWEEP_POINTS: usize = 161;

/// The modes from rest to past the first critical speed (1.15 times the first instability's
/// onset, or the first divergence boundary, and at least 1.1 times the top of the operating
/// range).
fn carrier_sweep(
    model: &Model,
    g: &Gearbox,
    s: &Settings,
) -> Result<Option<CarrierSweep>, AnalysisError> {
    if model.translations.is_empty() {
        return Ok(None);
    }
    let sys = RotatingSystem::new(model)?;
    let critical = sys.critical_speeds(None, SEARCH_POINTS)?;
    let ratio = g.carrier_to_sun_ratio();
    let operating_rpm = (s.range_rpm.0 * ratio, s.range_rpm.1 * ratio);
    // Past the first instability (or, when the search finds none, the first divergence
    // boundary), and past the operating range.
    let first = critical.instabilities.first().map(|u| u.from).or_else(|| {
        critical
            .divergence_boundaries
            .iter()
            .copied()
            .find(|w| *w > 0.0)
    });
    let top = first
        .filter(|w| *w > 0.0)
        .map_or(critical.swept_to, |w| 1.15 * w)
        .max(1.1 * operating_rpm.1 * RAD_S_PER_RPM);
    let speeds: Vec<f64> = (0..SWEEP_POINTS)
        .map(|i| top * i as f64 / (SWEEP_POINTS - 1) as f64)
        .collect();
    let modes = sys.sweep(&speeds)?;
    Ok(Some(CarrierSweep {
        speeds_rpm: speeds.iter().map(|w| w / RAD_S_PER_RPM).collect(),
        modes,
        critical,
        operating_rpm,
    }))
}
