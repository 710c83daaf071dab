//! Diagnosis of a measured (or simulated) vibration signal of a planetary gearbox: which
//! of the predicted families stand out, and what that says of the sun, the planets, the
//! ring and the planet bearings.
//!
//! The steps, each a function of its own module:
//! 1. **Shaft angle** ([`speed`]): from a tachometer, a given exact speed, or estimated
//!    from the mesh family in the signal; the speed may vary.
//! 2. **Order tracking** ([`resample`]): the signal on the carrier's angle, `m` samples
//!    per mesh cycle, `m` chosen so that the angle grid is at least as fine as the time
//!    samples at the lowest speed (up to 256; a low-pass filter below the angular Nyquist
//!    otherwise).
//! 3. **Synchronous averages** ([`tsa`]): the carrier's, the sun's and each planet's
//!    (McFadden's planet separation), and their residual and difference signals.
//! 4. **Envelope** in the band the fast kurtogram picks ([`kurtogram`]), order-tracked.
//! 5. **Condition indicators** ([`indicators`]): RMS, kurtosis, crest factor, FM0, FM4,
//!    NA4, the sideband energy ratio, of each average.
//! 6. **Family levels** ([`families`]): every predicted line of the mesh, tooth-fault and
//!    bearing families in the order and envelope-order spectra, in dB above the local
//!    noise floor.
//! 7. **Verdict** per component, with the evidence and, given a baseline (the diagnosis of
//!    a healthy record of the same gearbox), the change from it.
//!
//! Frequencies are in Hz, speeds in rpm in the outputs, orders per carrier turn
//! ("carrier orders") unless named otherwise; the signal's unit is whatever the recording
//! holds (m/s^2 for epicycle's own simulations).

pub mod families;
pub mod indicators;
pub mod kurtogram;
pub mod resample;
pub mod speed;
pub mod tsa;

use serde::Serialize;
use thiserror::Error;

use crate::frequencies::{self, Kind};
use crate::gearbox::Gearbox;
use crate::geometry::kinematics::Kinematics;
use crate::signal::{self, SignalError, Window};
use crate::stiffness::Phasing;

use families::{FamilyLevel, OrderAxis};
use indicators::Indicators;
use kurtogram::Band;
use speed::{AngleTrack, EstimateSetup, SpeedError};

/// How the shaft angle is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedInput<'a> {
    /// A constant sun speed known exactly, Hz.
    Exact {
        /// Sun speed, Hz.
        sun_hz: f64,
    },
    /// Estimated from the signal, the sun speed searched in `[low_hz, high_hz]`.
    Estimate {
        /// Lowest sun speed searched, Hz.
        low_hz: f64,
        /// Highest, Hz.
        high_hz: f64,
    },
    /// A tachometer channel at the signal's sample rate.
    Tacho {
        /// The channel.
        signal: &'a [f64],
        /// Pulses per turn of its shaft.
        pulses_per_rev: f64,
        /// The shaft it is on.
        shaft: TachoShaft,
    },
}

/// The shaft a tachometer is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TachoShaft {
    /// The sun (input) shaft.
    Sun,
    /// The carrier (output) shaft.
    Carrier,
}

/// Settings of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnoseSettings {
    /// The mesh phasing the sideband rule and the families use (what the teeth do:
    /// [`Phasing::Geometry`]).
    pub phasing: Phasing,
    /// Mesh harmonics of the families and indicators.
    pub mesh_harmonics: usize,
}

impl Default for DiagnoseSettings {
    fn default() -> Self {
        DiagnoseSettings {
            phasing: Phasing::Geometry,
            mesh_harmonics: 3,
        }
    }
}

/// Why a signal cannot be diagnosed.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
pub enum DiagnoseError {
    /// Input problems, all of them.
    #[error("{}", .errors.join("\n"))]
    Invalid {
        /// One message per problem, each naming the field, the value and the rule.
        errors: Vec<String>,
    },
    /// The shaft angle could not be had.
    #[error(transparent)]
    Speed(#[from] SpeedError),
    /// A signal-processing step refused its input.
    #[error(transparent)]
    Signal(#[from] SignalError),
}

/// The speed the diagnosis ran at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedSummary {
    /// Where the angle came from: `exact`, `tacho` or `estimate`.
    pub source: String,
    /// How the angle was obtained.
    pub method: String,
    /// Lowest sun speed, rpm.
    pub sun_rpm_min: f64,
    /// Mean sun speed, rpm.
    pub sun_rpm_mean: f64,
    /// Highest sun speed, rpm.
    pub sun_rpm_max: f64,
    /// Mean carrier speed, Hz.
    pub carrier_hz: f64,
    /// Mean mesh frequency, Hz.
    pub mesh_hz: f64,
    /// The part of the record the angle covers, s.
    pub span_s: (f64, f64),
}

/// The indicators of one synchronous average.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AverageIndicators {
    /// `carrier`, `sun`, `planet 1`, ...
    pub average: String,
    /// Its mesh order (teeth per turn of the average).
    pub mesh_order: usize,
    /// The indicators.
    pub indicators: Indicators,
    /// Variance of its residual signal (what a later record's NA4 is normalised by).
    pub residual_variance: f64,
    /// For the carrier average: the gear averages whose share of it was taken out before
    /// its FM4 and NA4 ([`tsa::carrier_share`]), because they stand out themselves.
    pub leakage_removed: Vec<String>,
}

/// One piece of evidence for a component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evidence {
    /// What it is (`sun average FM4`, `sun fault family, order spectrum`).
    pub what: String,
    /// Its value (dB for a family level).
    pub value: f64,
    /// The threshold it is judged against.
    pub threshold: f64,
    /// The baseline's value, when a baseline was given.
    pub baseline: Option<f64>,
    /// Whether it stands out.
    pub stands_out: bool,
}

/// The verdict on one component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentVerdict {
    /// `sun`, `planets`, `ring`, `planet bearings`.
    pub component: String,
    /// `alarm` (some evidence stands out), `ok`, or `not assessed`.
    pub status: String,
    /// One line for people.
    pub summary: String,
    /// The evidence, strongest first.
    pub evidence: Vec<Evidence>,
}

/// Spectra of the diagnosis, for figures and CSV files.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Spectra {
    /// Hann amplitude spectrum of the record: (Hz, amplitude).
    pub spectrum: (Vec<f64>, Vec<f64>),
    /// Order spectrum over carrier orders: (order, amplitude).
    pub order: (Vec<f64>, Vec<f64>),
    /// Envelope order spectrum over carrier orders, in the kurtogram's band.
    pub envelope_order: (Vec<f64>, Vec<f64>),
    /// The synchronous averages.
    pub averages: Option<tsa::Averages>,
    /// The kurtogram.
    pub kurtogram: Option<kurtogram::Kurtogram>,
}

/// A diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// Gearbox name.
    pub gearbox: String,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// Samples in the record.
    pub samples: usize,
    /// Its duration, s.
    pub duration_s: f64,
    /// The speed.
    pub speed: SpeedSummary,
    /// Samples per mesh cycle of the angle grid.
    pub samples_per_mesh: usize,
    /// Carrier turns in the averages.
    pub carrier_turns: f64,
    /// Carrier angle (turns) at which planet 1 passes the sensor (from the record's zero).
    pub pass_phase: f64,
    /// Coverage of the planet and sun averages ([`tsa::Averages::coverage`]).
    pub coverage: f64,
    /// The envelope band the kurtogram chose.
    pub envelope_band: Band,
    /// RMS, kurtosis and crest factor of the raw record.
    pub raw: RawIndicators,
    /// Indicators of the averages.
    pub averages: Vec<AverageIndicators>,
    /// Family levels.
    pub families: Vec<FamilyLevel>,
    /// The verdict per component.
    pub verdict: Vec<ComponentVerdict>,
    /// Whether a baseline was compared against.
    pub baseline: bool,
    /// The spectra (for figures and files; not in JSON).
    #[serde(skip)]
    pub spectra: Spectra,
}

/// Indicators of the raw record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RawIndicators {
    /// RMS.
    pub rms: f64,
    /// Kurtosis (3 for Gaussian noise).
    pub kurtosis: f64,
    /// Crest factor.
    pub crest_factor: f64,
}

/// Least carrier turns for the averages.
pub const MIN_CARRIER_TURNS: f64 = 10.0;
/// Largest number of samples per mesh cycle.
const MAX_SAMPLES_PER_MESH: usize = 256;

/// The input checks that need no processing, all at once.
fn check_input(
    g: &Gearbox,
    x: &[f64],
    fs: f64,
    speed: &SpeedInput,
    kin: &Kinematics,
) -> Result<(), DiagnoseError> {
    let mut errors = Vec::new();
    if !(fs.is_finite() && fs > 0.0) {
        errors.push(format!(
            "sample-rate: must be positive and finite, got {fs} Hz"
        ));
    }
    if x.is_empty() {
        errors.push("signal: the record has no samples".into());
    } else if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        errors.push(format!(
            "signal: sample {i} is {v}: every sample must be finite"
        ));
    } else {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        let scale = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if var.is_nan() || var <= (1e-12 * scale).powi(2) || var == 0.0 {
            errors.push(format!(
                "signal: the channel is silent (constant at {mean}): nothing to diagnose"
            ));
        }
    }
    let (low, high) = match *speed {
        SpeedInput::Exact { sun_hz } => (sun_hz, sun_hz),
        SpeedInput::Estimate { low_hz, high_hz } => (low_hz, high_hz),
        SpeedInput::Tacho { .. } => (f64::NAN, f64::NAN),
    };
    if !matches!(speed, SpeedInput::Tacho { .. }) {
        if !(low.is_finite() && high.is_finite() && low > 0.0 && low <= high) {
            errors.push(format!(
                "speed: must be positive and finite (a range low..high with low <= high), got {} to {} rpm",
                low * 60.0,
                high * 60.0
            ));
        } else if fs.is_finite() && fs > 0.0 {
            let fm = high * kin.mesh_per_sun;
            if fs < 2.0 * fm {
                errors.push(format!(
                    "sample-rate: {fs} Hz is below twice the mesh frequency ({fm:.2} Hz at {:.1} rpm): the mesh vibration is not sampled",
                    high * 60.0
                ));
            }
            let duration = x.len() as f64 / fs;
            let turns = duration * low * kin.carrier_per_sun;
            if !x.is_empty() && turns < MIN_CARRIER_TURNS {
                errors.push(format!(
                    "signal: the record is too short: {duration:.4} s holds {turns:.2} carrier turns at {:.1} rpm, and the averages need at least {MIN_CARRIER_TURNS} ({:.4} s)",
                    low * 60.0,
                    MIN_CARRIER_TURNS / (low * kin.carrier_per_sun)
                ));
            }
        }
    }
    if let Err(e) = g.validate() {
        errors.push(e.to_string());
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(DiagnoseError::Invalid { errors })
    }
}

/// What the tacholess estimate needs of `g`: its kinematics and the carrier orders of the
/// ring sensor's mesh family (3 harmonics, `n` carrier orders each side) that `phasing`
/// lets through.
pub fn estimate_setup(g: &Gearbox, phasing: &Phasing) -> EstimateSetup {
    let kin = Kinematics::of(g);
    EstimateSetup {
        mesh_per_sun: kin.mesh_per_sun,
        carrier_per_sun: kin.carrier_per_sun,
        ring_teeth: g.ring.teeth,
        present_orders: crate::stiffness::phasing::ring_mesh_family(
            g,
            phasing,
            3,
            g.planet_count(),
        )
        .into_iter()
        .filter(|l| l.present)
        .map(|l| (l.carrier_order, l.planet_sum))
        .collect(),
        line_spacing: if crate::stiffness::phasing::equally_spaced(g) {
            g.planet_count() as f64
        } else {
            1.0
        },
    }
}

/// Diagnoses the record `x` (sample rate `fs`, Hz) of a sensor on the ring of `g`.
/// `baseline`, the diagnosis of a healthy record of the same gearbox with the same
/// settings, turns the verdict into a comparison.
///
/// # Errors
/// Every input problem at once (a bad sample rate, a silent or non-finite channel, a
/// record too short for [`MIN_CARRIER_TURNS`] carrier turns, a sample rate below twice
/// the mesh frequency), a tachometer without usable pulses, a speed that cannot be
/// estimated, and the signal steps' refusals.
pub fn diagnose(
    g: &Gearbox,
    x: &[f64],
    fs: f64,
    speed: SpeedInput,
    settings: &DiagnoseSettings,
    baseline: Option<&Diagnosis>,
) -> Result<Diagnosis, DiagnoseError> {
    let kin = Kinematics::of(g);
    check_input(g, x, fs, &speed, &kin)?;
    let (zs, zp, zr) = (g.sun.teeth, g.planet.teeth, g.ring.teeth);
    let n = g.planet_count();
    // 1. The angle.
    let track: AngleTrack = match speed {
        SpeedInput::Exact { sun_hz } => AngleTrack::constant(sun_hz, fs, x.len()),
        SpeedInput::Estimate { low_hz, high_hz } => {
            let setup = estimate_setup(g, &settings.phasing);
            speed::estimate_angle(x, fs, &setup, low_hz, high_hz)?
        }
        SpeedInput::Tacho {
            signal,
            pulses_per_rev,
            shaft,
        } => {
            if signal.len() != x.len() {
                return Err(DiagnoseError::Invalid {
                    errors: vec![format!(
                        "tacho: the channel has {} samples and the signal {}: they must be recorded together",
                        signal.len(),
                        x.len()
                    )],
                });
            }
            let per = match shaft {
                TachoShaft::Sun => 1.0,
                TachoShaft::Carrier => 1.0 / kin.carrier_per_sun,
            };
            speed::tacho_angle(signal, fs, pulses_per_rev, per)?
        }
    };
    let (rpm_lo, rpm_mean, rpm_hi) = track.rpm_range(fs, 1.0 / kin.carrier_per_sun);
    let sun_hz = rpm_mean / 60.0;
    let fc = sun_hz * kin.carrier_per_sun;
    let fm = sun_hz * kin.mesh_per_sun;
    let xs = &x[track.start..track.start + track.sun_revs.len()];
    let turns =
        (track.sun_revs[track.sun_revs.len() - 1] - track.sun_revs[0]) * kin.carrier_per_sun;
    let mut errors = Vec::new();
    if fs < 2.0 * rpm_hi / 60.0 * kin.mesh_per_sun {
        errors.push(format!(
            "sample-rate: {fs} Hz is below twice the mesh frequency ({:.2} Hz at the highest speed, {rpm_hi:.1} rpm)",
            rpm_hi / 60.0 * kin.mesh_per_sun
        ));
    }
    if turns < MIN_CARRIER_TURNS {
        errors.push(format!(
            "signal: the record covers {turns:.2} carrier turns ({}), and the averages need at least {MIN_CARRIER_TURNS}",
            track.method
        ));
    }
    if !errors.is_empty() {
        return Err(DiagnoseError::Invalid { errors });
    }
    // 2. The angle grid: at least as fine as the time samples at the lowest speed.
    let fm_lo = (rpm_lo / 60.0 * kin.mesh_per_sun).max(1e-9);
    let mut m = ((fs / fm_lo).ceil() as usize).clamp(8, MAX_SAMPLES_PER_MESH);
    m += m % 2;
    let spr = zr as usize * m;
    let carrier_revs: Vec<f64> = track
        .sun_revs
        .iter()
        .map(|r| r * kin.carrier_per_sun)
        .collect();
    // The grid is at least as fine as the time samples where m f_m >= fs; below that
    // the content above its Nyquist is filtered out first.
    let cut = 0.45 * m as f64 * fm_lo;
    let filtered;
    let input: &[f64] = if (m as f64) * fm_lo < fs {
        filtered = signal::low_pass(xs, fs, cut)?;
        &filtered
    } else {
        xs
    };
    let grid = resample::to_angle(input, &carrier_revs, spr);
    // 3. Averages.
    let layout = tsa::Layout {
        sun: zs,
        planet: zp,
        ring: zr,
        planet_angles: g.planet_angles.clone(),
    };
    // 4. Envelope in the kurtogram's band. Bands narrower than twice the highest mesh
    // frequency are not searched: one that narrow holds at most one mesh harmonic, and
    // under a varying speed that harmonic's passage through it reads as a transient.
    let rest = xs;
    let fm_hi = rpm_hi / 60.0 * kin.mesh_per_sun;
    let mut level = kurtogram::default_max_level(rest.len());
    while level > 1 && 0.5 * fs / 2f64.powi(level as i32) < 2.0 * fm_hi {
        level -= 1;
    }
    // The envelope's chain (kurtogram, envelope, its order spectrum) and the averages'
    // and spectra's run side by side: each is a few transforms of millions of points,
    // sequential inside. Each chain plans its own transforms (a planner is not shared
    // between threads), reusing them within the chain.
    let envelope_chain = || -> Result<_, DiagnoseError> {
        let kg = kurtogram::fast_kurtogram(rest, fs, level)?;
        let df = fs / rest.len() as f64;
        let band = kg.best;
        let (b_lo, b_hi) = (
            band.low_hz.max(2.0 * df),
            band.high_hz.min(0.5 * fs - 2.0 * df),
        );
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let env = signal::envelope_planned(rest, fs, Some((b_lo, b_hi)), &mut planner)?;
        let env_mean = env.iter().sum::<f64>() / env.len() as f64;
        let env: Vec<f64> = env.iter().map(|e| e - env_mean).collect();
        let env_grid = resample::to_angle(&env, &carrier_revs, spr);
        let env_order = signal::amplitude_spectrum_planned(
            &env_grid.values,
            spr as f64,
            Window::Hann,
            &mut planner,
        )?;
        Ok((kg, band, env_order))
    };
    let spectra_chain = || -> Result<_, DiagnoseError> {
        let av = tsa::averages(&grid, &layout, m);
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let spectrum = signal::amplitude_spectrum_planned(xs, fs, Window::Hann, &mut planner)?;
        let order = signal::amplitude_spectrum_planned(
            &grid.values,
            spr as f64,
            Window::Hann,
            &mut planner,
        )?;
        Ok((av, spectrum, order))
    };
    let (envelope_part, spectra_part) = rayon::join(envelope_chain, spectra_chain);
    let (kg, band, env_order) = envelope_part?;
    let (av, spectrum, order) = spectra_part?;
    let order_axis = OrderAxis {
        resolution: order.freq_hz.get(1).copied().unwrap_or(1.0),
        amplitude: &order.amplitude,
    };
    let env_axis = OrderAxis {
        resolution: env_order.freq_hz.get(1).copied().unwrap_or(1.0),
        amplitude: &env_order.amplitude,
    };
    // 5. Indicators.
    let h = settings.mesh_harmonics.max(1);
    let base_var = |name: &str| {
        baseline.and_then(|b| {
            b.averages
                .iter()
                .find(|a| a.average == name)
                .map(|a| a.residual_variance)
        })
    };
    let mut gears = vec![gear_indicators(
        "sun",
        &av.sun,
        zs as usize,
        h,
        base_var("sun"),
    )?];
    for (p, avg) in av.planets.iter().enumerate() {
        let name = format!("planet {}", p + 1);
        let bv = base_var(&name);
        gears.push(gear_indicators(&name, avg, zp as usize, h, bv)?);
    }
    // The gear averages that stand out against the baseline, and their share of the
    // carrier average.
    let strongest = gears
        .iter()
        .map(|a| a.indicators.fm4 - 3.0)
        .fold(0.0f64, f64::max);
    let mut share = vec![0.0; av.carrier.len()];
    let mut explained = Vec::new();
    for (k, a) in gears.iter().enumerate() {
        let t = kurtosis_threshold(a.mesh_order * m);
        let rose = baseline
            .and_then(|b| b.averages.iter().find(|x| x.average == a.average))
            .is_some_and(|b| a.indicators.fm4 - b.indicators.fm4 >= t - 3.0);
        if !(rose && a.indicators.fm4 >= t && a.indicators.fm4 - 3.0 >= LEAKAGE_SHARE * strongest) {
            continue;
        }
        let (avg, gear) = if k == 0 {
            (&av.sun, tsa::Gear::Sun)
        } else {
            (&av.planets[k - 1], tsa::Gear::Planet(k - 1))
        };
        let all = all_harmonics(avg.len(), a.mesh_order).min(h);
        let diff = indicators::regular_parts(avg, a.mesh_order, all, 1)?.difference;
        let c = tsa::carrier_share(&grid, &layout, m, av.pass_phase, &diff, gear);
        share.iter_mut().zip(&c).for_each(|(s, v)| *s += v);
        explained.push(a.average.clone());
    }
    let mut averages = vec![ring_indicators(
        &av.carrier,
        &share,
        zr as usize,
        n,
        h,
        base_var("carrier"),
    )?];
    averages[0].leakage_removed = explained;
    averages.extend(gears);
    // 6. Families.
    let lines = frequencies::family_lines(g, &settings.phasing, sun_hz, h);
    let mut families = Vec::new();
    let mesh_lines: Vec<families::Line> =
        crate::stiffness::phasing::ring_mesh_family(g, &settings.phasing, h, n)
            .into_iter()
            .filter(|l| l.present)
            .map(|l| {
                let name = match l.offset {
                    0 => format!("mesh x{}", l.harmonic),
                    k if k < 0 => format!("mesh x{} - {} fc", l.harmonic, -k),
                    k => format!("mesh x{} + {k} fc", l.harmonic),
                };
                (name, l.carrier_order as f64, l.carrier_order as f64 * fc)
            })
            .collect();
    families.push(families::whole_order_level(
        "mesh",
        "order",
        order_axis,
        &mesh_lines,
    ));
    let is_bearing = |fam: &str| !["sun fault", "planet fault", "ring fault"].contains(&fam);
    let mut names: Vec<String> = Vec::new();
    for l in &lines {
        let fam = l.line.name.split(':').next().unwrap_or("").to_string();
        if l.line.kind == Kind::FaultFamily && !names.contains(&fam) {
            names.push(fam);
        }
    }
    for (spectrum, axis, envelope) in [
        ("order", order_axis, false),
        ("envelope order", env_axis, true),
    ] {
        let list: Vec<(String, Vec<families::Line>)> = names
            .iter()
            .filter(|fam| envelope || !is_bearing(fam))
            .map(|fam| {
                let bearing = is_bearing(fam);
                let lines = lines
                    .iter()
                    .filter(|l| l.line.name.split(':').next() == Some(fam.as_str()))
                    .filter(|l| bearing || ((l.index[0] == 0) == envelope))
                    .map(|l| (l.line.name.clone(), l.line.hz / fc, l.line.hz))
                    .collect();
                (fam.clone(), lines)
            })
            .collect();
        families.extend(families::family_levels(spectrum, axis, &list));
    }
    let raw = RawIndicators {
        rms: indicators::rms(xs),
        kurtosis: indicators::kurtosis(xs),
        crest_factor: indicators::crest_factor(xs),
    };
    let mut d = Diagnosis {
        gearbox: g.name.clone(),
        sample_rate: fs,
        samples: x.len(),
        duration_s: x.len() as f64 / fs,
        speed: SpeedSummary {
            source: match speed {
                SpeedInput::Exact { .. } => "exact",
                SpeedInput::Tacho { .. } => "tacho",
                SpeedInput::Estimate { .. } => "estimate",
            }
            .to_string(),
            method: track.method.clone(),
            sun_rpm_min: rpm_lo,
            sun_rpm_mean: rpm_mean,
            sun_rpm_max: rpm_hi,
            carrier_hz: fc,
            mesh_hz: fm,
            span_s: (
                track.start as f64 / fs,
                (track.start + track.sun_revs.len()) as f64 / fs,
            ),
        },
        samples_per_mesh: m,
        carrier_turns: av.carrier_turns,
        pass_phase: av.pass_phase,
        coverage: av.coverage,
        envelope_band: band,
        raw,
        averages,
        families,
        verdict: Vec::new(),
        baseline: baseline.is_some(),
        spectra: Spectra::default(),
    };
    d.verdict = verdict(g, &d, baseline);
    d.spectra = Spectra {
        spectrum: (spectrum.freq_hz, spectrum.amplitude),
        order: (order.freq_hz, order.amplitude),
        envelope_order: (env_order.freq_hz, env_order.amplitude),
        averages: Some(av),
        kurtogram: Some(kg),
    };
    Ok(d)
}

/// The mesh harmonics below the Nyquist order of an average of `len` samples: every one
/// is part of its regular signal (a rectangular mesh stiffness has many).
fn all_harmonics(len: usize, mesh_order: usize) -> usize {
    (len / 2 / mesh_order.max(1)).max(1)
}

/// The indicators of a sun or planet average (Stewart's regular signal: every mesh
/// harmonic, the shaft orders, the first-order sidebands).
fn gear_indicators(
    name: &str,
    avg: &[f64],
    mesh_order: usize,
    harmonics: usize,
    baseline_variance: Option<f64>,
) -> Result<AverageIndicators, DiagnoseError> {
    let harmonics = all_harmonics(avg.len(), mesh_order).min(harmonics);
    let ind = indicators::indicators(avg, mesh_order, harmonics, baseline_variance)
        .map_err(DiagnoseError::from)?;
    let reg = indicators::regular_parts(avg, mesh_order, harmonics, 1)?;
    Ok(AverageIndicators {
        average: name.to_string(),
        mesh_order,
        indicators: ind,
        residual_variance: variance(&reg.residual),
        leakage_removed: Vec::new(),
    })
}

/// The carrier average's indicators, for the ring: its regular signal is the whole mesh
/// family heard through the planets' passes (orders `h Z_r + k`, `|k| <= 3 n`) and the
/// passes themselves (orders up to `3 n`); FM4 and NA4 are read on what remains.
fn ring_indicators(
    avg: &[f64],
    share: &[f64],
    zr: usize,
    n: usize,
    harmonics: usize,
    baseline_variance: Option<f64>,
) -> Result<AverageIndicators, DiagnoseError> {
    let harmonics = all_harmonics(avg.len(), zr).min(harmonics);
    let span = 3 * n;
    let regular = |o: usize| {
        o <= span
            || (1..=harmonics).any(|h| (o as i64 - (h * zr) as i64).unsigned_abs() as usize <= span)
    };
    let own: Vec<f64> = avg.iter().zip(share).map(|(a, s)| a - s).collect();
    let residual = tsa::without_orders(&own, regular);
    // FM0 and the sideband energy ratio need the mesh harmonics themselves, which the
    // planets' phasing can cancel at a ring sensor: then they are 0 (see the docs).
    let ind = Indicators {
        rms: indicators::rms(avg),
        kurtosis: indicators::kurtosis(avg),
        crest_factor: indicators::crest_factor(avg),
        fm0: indicators::fm0(avg, zr, harmonics).unwrap_or(0.0),
        fm4: indicators::fm4(&residual),
        na4: indicators::na4(&residual, baseline_variance)?,
        ser: indicators::sideband_energy_ratio(avg, zr, 6, 1).unwrap_or(0.0),
    };
    Ok(AverageIndicators {
        average: "carrier".into(),
        mesh_order: zr,
        indicators: ind,
        residual_variance: variance(&residual),
        leakage_removed: Vec::new(),
    })
}

fn variance(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n
}

/// The kurtosis above which an average's FM4 or NA4 stands out: six standard deviations
/// of the kurtosis of `len` samples of Gaussian noise above its mean of 3
/// (`sqrt(24 / len)`), and at least 3.5.
pub fn kurtosis_threshold(len: usize) -> f64 {
    (3.0 + 6.0 * (24.0 / len.max(1) as f64).sqrt()).max(3.5)
}

/// The share of the strongest average's kurtosis excess below which another average's
/// excess is taken as the leakage of that fault.
pub const LEAKAGE_SHARE: f64 = 0.25;

/// The verdict of a diagnosis (module documentation).
fn verdict(g: &Gearbox, d: &Diagnosis, baseline: Option<&Diagnosis>) -> Vec<ComponentVerdict> {
    let family = |name: &str, spectrum: &str| {
        d.families
            .iter()
            .find(|f| f.family == name && f.spectrum == spectrum)
    };
    let family_evidence = |name: &str, spectrum: &str| -> Option<Evidence> {
        let f = family(name, spectrum)?;
        let level = f.level_db?;
        let base = baseline.and_then(|b| {
            b.families
                .iter()
                .find(|x| x.family == name && x.spectrum == spectrum)
                .and_then(|x| x.level_db)
        });
        let stands_out =
            level >= families::FAMILY_DB && base.is_none_or(|b| level - b >= families::FAMILY_DB);
        Some(Evidence {
            what: format!(
                "{name} family, {spectrum} spectrum ({} lines, {} at least 6 dB)",
                f.lines.len(),
                f.lines_above
            ),
            value: level,
            threshold: base.map_or(families::FAMILY_DB, |b| b + families::FAMILY_DB),
            baseline: base,
            stands_out,
        })
    };
    // The strongest kurtosis excess of any average: a localized fault leaks into the other
    // averages (a finite number of turns does not average a train that is not synchronous
    // with them out), so an average's FM4 counts only if its excess is at least
    // LEAKAGE_SHARE of the strongest one's.
    let strongest = d
        .averages
        .iter()
        .map(|a| a.indicators.fm4 - 3.0)
        .fold(0.0f64, f64::max);
    let strongest_na4 = d
        .averages
        .iter()
        .map(|a| a.indicators.na4 - 3.0)
        .fold(0.0f64, f64::max);
    let average_evidence = |avg: &str| -> Vec<Evidence> {
        let Some(a) = d.averages.iter().find(|a| a.average == avg) else {
            return Vec::new();
        };
        let len = match avg {
            "carrier" => g.ring.teeth,
            "sun" => g.sun.teeth,
            _ => g.planet.teeth,
        } as usize
            * d.samples_per_mesh;
        let t = kurtosis_threshold(len);
        let base = baseline.and_then(|b| b.averages.iter().find(|x| x.average == avg));
        // Without a baseline the averages' kurtosis is reported, not judged: the
        // deterministic remainder of a healthy planetary set (mesh harmonics and pass
        // sidebands beyond the regular signal) is itself far from Gaussian, so no fixed
        // threshold separates it from damage. Against a baseline it stands out when it is
        // above the threshold and has risen above the baseline's by more than the
        // threshold's margin over 3.
        // A tacholess angle is good to a few hundredths of a mesh cycle, which moves the
        // residual's variance from record to record by more than damage does: the
        // averages are then reported, not judged.
        let exact_angle = d.speed.source != "estimate";
        let judged = |v: f64, b: Option<f64>, strongest: f64| {
            exact_angle
                && b.is_some_and(|b| {
                    v >= t && v - b >= t - 3.0 && v - 3.0 >= LEAKAGE_SHARE * strongest
                })
        };
        let fm4_base = base.map(|b| b.indicators.fm4);
        let mut out = vec![Evidence {
            what: format!(
                "{avg} average FM4 (kurtosis of the difference signal{})",
                if !exact_angle {
                    "; not judged with a tacholess angle"
                } else if base.is_some() {
                    ""
                } else {
                    "; judged only against a baseline"
                }
            ),
            value: a.indicators.fm4,
            threshold: fm4_base.map_or(t, |b| t.max(b + t - 3.0)),
            baseline: fm4_base,
            stands_out: judged(a.indicators.fm4, fm4_base, strongest),
        }];
        if let Some(b) = base {
            out.push(Evidence {
                what: format!("{avg} average NA4 (residual kurtosis over the baseline's variance)"),
                value: a.indicators.na4,
                threshold: t.max(b.indicators.na4 + t - 3.0),
                baseline: Some(b.indicators.na4),
                stands_out: judged(a.indicators.na4, Some(b.indicators.na4), strongest_na4),
            });
        }
        out
    };
    let finish = |component: &str, mut evidence: Vec<Evidence>| -> ComponentVerdict {
        evidence.sort_by(|a, b| {
            b.stands_out
                .cmp(&a.stands_out)
                .then((b.value / b.threshold).total_cmp(&(a.value / a.threshold)))
        });
        let out: Vec<&Evidence> = evidence.iter().filter(|e| e.stands_out).collect();
        let (status, summary) = if evidence.is_empty() {
            (
                "not assessed".to_string(),
                "no evidence could be read".to_string(),
            )
        } else if out.is_empty() {
            ("ok".to_string(), "nothing stands out".to_string())
        } else {
            (
                "alarm".to_string(),
                format!(
                    "stands out: {}",
                    out.iter()
                        .map(|e| e.what.split(" (").next().unwrap_or("").to_string())
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
            )
        };
        ComponentVerdict {
            component: component.to_string(),
            status,
            summary,
            evidence,
        }
    };
    let mut out = Vec::new();
    let mut sun = average_evidence("sun");
    sun.extend(family_evidence("sun fault", "order"));
    sun.extend(family_evidence("sun fault", "envelope order"));
    out.push(finish("sun", sun));
    let mut planets = Vec::new();
    for p in 0..g.planet_count() {
        planets.extend(average_evidence(&format!("planet {}", p + 1)));
    }
    planets.extend(family_evidence("planet fault", "order"));
    planets.extend(family_evidence("planet fault", "envelope order"));
    out.push(finish("planets", planets));
    let mut ring = average_evidence("carrier");
    ring.extend(family_evidence("ring fault", "envelope order"));
    out.push(finish("ring", ring));
    if g.bearing_geometry.is_some() {
        let mut b = Vec::new();
        for fam in [
            "outer race fault",
            "inner race fault",
            "rolling element fault",
        ] {
            b.extend(family_evidence(fam, "envelope order"));
        }
        out.push(finish("planet bearings", b));
    } else {
        out.push(ComponentVerdict {
            component: "planet bearings".into(),
            status: "not assessed".into(),
            summary: "the gearbox gives no [planets.bearing] geometry, so no defect frequencies"
                .into(),
            evidence: Vec::new(),
        });
    }
    out
}
