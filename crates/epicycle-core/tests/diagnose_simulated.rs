//! The diagnosis of signals simulated by epicycle itself (the lumped model, the rectangular
//! mesh stiffness, the ring sensor with its planet-pass window), healthy and with a
//! damaged tooth (30 % of the mesh stiffness lost over the damaged tooth's mesh), at two
//! speeds with measurement noise at 20 dB SNR, and with the exact speed, a tachometer and
//! the tacholess estimate. Each damaged tooth is found on its component (the sun and
//! planet teeth by their families; the ring tooth, whose lines lie on whole carrier
//! orders, against a healthy baseline), and a healthy record raises no alarm, judged
//! alone or against another healthy record, whatever the speed source.

mod common;

use common::alarms;
use epicycle_core::diagnose::{self, DiagnoseSettings, Diagnosis, SpeedInput, TachoShaft};
use epicycle_core::gearbox::Gearbox;
use epicycle_core::simulate::{self, Fault, SimulationSettings, SpeedProfile};
use epicycle_core::stiffness::{Damage, DamagedGear};
use epicycle_core::AnalysisSettings;

/// The planet whose average stands out most (the first planet average in the planets'
/// evidence, strongest first), 1-based as the diagnosis names them.
fn named_planet(d: &Diagnosis) -> Option<usize> {
    d.verdict
        .iter()
        .find(|v| v.component == "planets")?
        .evidence
        .iter()
        .filter(|e| e.stands_out)
        .find_map(|e| {
            e.what
                .strip_prefix("planet ")?
                .split_once(" average NA4")?
                .0
                .parse()
                .ok()
        })
}

/// With the exact speed the record's zero angle is the simulation's, so the diagnosis's
/// numbering (planet 1 passes the sensor nearest the zero angle) is the simulation's: a
/// damaged planet `i` (from 0) must be named planet `i + 1` against a baseline. (A sun
/// tachometer's zero is its first pulse, which it cannot relate to the carrier: there the
/// numbering is only relative.)
fn named_right(d: &Diagnosis, how: &str, with_base: bool, gear: Option<DamagedGear>) -> bool {
    match gear {
        Some(DamagedGear::Planet(i)) if how == "exact" && with_base => {
            named_planet(d) == Some(i + 1)
        }
        _ => true,
    }
}

/// 8 s of the gearbox at 25.6 kHz under `speed`, measurement noise at `snr_db`, with a
/// damaged tooth on `gear` (30 % of the mesh stiffness lost) or healthy.
fn simulated(
    g: &Gearbox,
    speed: SpeedProfile,
    snr_db: f64,
    gear: Option<DamagedGear>,
    seed: u64,
) -> simulate::Simulation {
    let mut s = SimulationSettings::new(1500.0);
    s.speed = speed;
    s.duration = 8.0;
    s.sample_rate = 25_600.0;
    s.snr_db = Some(snr_db);
    s.seed = seed;
    s.faults = gear
        .into_iter()
        .map(|gear| {
            Fault::Tooth(Damage {
                gear,
                depth: 0.3,
                extent: 1.0,
                ring_mesh: None,
                steps: None,
            })
        })
        .collect();
    simulate::simulate(g, &AnalysisSettings::default(), &s, &|_| {}).unwrap()
}

/// At a constant `rpm`, 20 dB SNR.
fn run(g: &Gearbox, rpm: f64, gear: Option<DamagedGear>, seed: u64) -> simulate::Simulation {
    simulated(g, SpeedProfile::Constant { sun_rpm: rpm }, 20.0, gear, seed)
}

/// A once-per-sun-turn tachometer channel of a simulation.
fn tacho_of(sim: &simulate::Simulation) -> Vec<f64> {
    sim.sun_revolutions
        .iter()
        .map(|r| if r.rem_euclid(1.0) < 0.1 { 1.0 } else { 0.0 })
        .collect()
}

#[test]
fn simulated_tooth_damage_is_found_and_health_is_quiet() {
    let g = Gearbox::paper_table1();
    let settings = DiagnoseSettings::default();
    let mut failures = Vec::new();
    let mut refused = 0;
    for rpm in [1200.0, 1800.0] {
        let healthy = run(&g, rpm, None, 5);
        let fs = healthy.sample_rate;
        let healthy_tacho = tacho_of(&healthy);
        // The baseline of each speed source, diagnosed with that same source.
        fn speeds(tacho: &[f64], rpm: f64) -> Vec<(&'static str, SpeedInput<'_>)> {
            vec![
                ("exact", SpeedInput::Exact { sun_hz: rpm / 60.0 }),
                (
                    "tacho",
                    SpeedInput::Tacho {
                        signal: tacho,
                        pulses_per_rev: 1.0,
                        shaft: TachoShaft::Sun,
                    },
                ),
                (
                    "estimate",
                    SpeedInput::Estimate {
                        low_hz: 0.8 * rpm / 60.0,
                        high_hz: 1.2 * rpm / 60.0,
                    },
                ),
            ]
        }
        let bases: Vec<Diagnosis> = speeds(&healthy_tacho, rpm)
            .into_iter()
            .map(|(_, sp)| {
                diagnose::diagnose(&g, &healthy.acceleration, fs, sp, &settings, None).unwrap()
            })
            .collect();
        for (gear, component) in [
            (None, None),
            (Some(DamagedGear::Sun), Some("sun")),
            (Some(DamagedGear::Planet(1)), Some("planets")),
            (Some(DamagedGear::Ring), Some("ring")),
        ] {
            let sim = run(&g, rpm, gear, 9);
            let tacho = tacho_of(&sim);
            for (k, (how, sp)) in speeds(&tacho, rpm).into_iter().enumerate() {
                let base = &bases[k];
                for with_base in [false, true] {
                    let d = match diagnose::diagnose(
                        &g,
                        &sim.acceleration,
                        fs,
                        sp,
                        &settings,
                        with_base.then_some(base),
                    ) {
                        Ok(d) => d,
                        // A damaged sun or planet tooth spreads the mesh family into its
                        // own sidebands, which can align with the estimate's harmonic
                        // comb at another speed: the estimate then refuses (and says to
                        // give a tachometer) rather than guess. Health must be estimated.
                        Err(diagnose::DiagnoseError::Speed(e))
                            if how == "estimate" && gear.is_some() =>
                        {
                            eprintln!("{rpm} rpm {gear:?} estimate refused: {e}");
                            refused += 1;
                            continue;
                        }
                        Err(e) => panic!("{rpm} rpm {gear:?} {how}: {e}"),
                    };
                    let a = alarms(&d);
                    eprintln!("{rpm} rpm {gear:?} {how} baseline {with_base}: {a:?}");
                    // The ring tooth is found only against the baseline.
                    let expect = match component {
                        Some("ring") if !with_base => None,
                        c => c,
                    };
                    // The damaged component must be among the alarms. A healthy record
                    // must raise none, whatever the speed source, with or without a
                    // baseline. (Beside the damaged one, other components can be flagged
                    // on these signals: they are printed above.)
                    let ok = match expect {
                        None if gear.is_none() => a.is_empty(),
                        None => true,
                        Some(c) => d
                            .verdict
                            .iter()
                            .any(|v| v.component == c && v.status == "alarm"),
                    };
                    if !ok || !named_right(&d, how, with_base, gear) {
                        failures.push(format!(
                            "{rpm} rpm {gear:?} {how} baseline {with_base}: {a:?}"
                        ));
                    }
                }
            }
        }
    }
    eprintln!("tacholess estimates refused on damaged records: {refused} of 12");
    assert!(failures.is_empty(), "{failures:#?}");
    // Since the estimate filters what its coarse angle grid would alias, the damaged sun
    // at 1800 rpm is estimated (and found); the other damaged records still refuse
    // (docs/diagnose.md). Fewer refusals are welcome, more are a regression.
    assert!(
        refused <= 10,
        "{refused} of 12 damaged records refused the estimate"
    );
}

/// The same gearbox at 0 dB SNR (noise as strong as the signal), at a constant 1500 rpm
/// and in a run-up from 1200 to 1800 rpm over the record.
fn noisy(
    g: &Gearbox,
    speed: SpeedProfile,
    gear: Option<DamagedGear>,
    seed: u64,
) -> simulate::Simulation {
    simulated(g, speed, 0.0, gear, seed)
}

#[test]
fn faults_are_found_at_0_db_snr_and_in_a_run_up() {
    let g = Gearbox::paper_table1();
    let settings = DiagnoseSettings::default();
    fn speeds(tacho: &[f64], constant: bool) -> Vec<(&'static str, SpeedInput<'_>)> {
        let mut v = vec![
            (
                "tacho",
                SpeedInput::Tacho {
                    signal: tacho,
                    pulses_per_rev: 1.0,
                    shaft: TachoShaft::Sun,
                },
            ),
            (
                "estimate",
                SpeedInput::Estimate {
                    low_hz: 18.0,
                    high_hz: 32.0,
                },
            ),
        ];
        if constant {
            v.insert(0, ("exact", SpeedInput::Exact { sun_hz: 25.0 }));
        }
        v
    }
    let mut failures = Vec::new();
    for (profile, speed) in [
        ("1500 rpm", SpeedProfile::Constant { sun_rpm: 1500.0 }),
        (
            "run-up",
            SpeedProfile::RunUp {
                from_rpm: 1200.0,
                to_rpm: 1800.0,
            },
        ),
    ] {
        let constant = matches!(speed, SpeedProfile::Constant { .. });
        let healthy = noisy(&g, speed, None, 5);
        let fs = healthy.sample_rate;
        let healthy_tacho = tacho_of(&healthy);
        let bases: Vec<Diagnosis> = speeds(&healthy_tacho, constant)
            .into_iter()
            .map(|(_, sp)| {
                diagnose::diagnose(&g, &healthy.acceleration, fs, sp, &settings, None).unwrap()
            })
            .collect();
        for (gear, component) in [
            (None, None),
            (Some(DamagedGear::Sun), Some("sun")),
            (Some(DamagedGear::Planet(1)), Some("planets")),
            (Some(DamagedGear::Ring), Some("ring")),
        ] {
            let sim = noisy(&g, speed, gear, 9);
            let tacho = tacho_of(&sim);
            for (k, (how, sp)) in speeds(&tacho, constant).into_iter().enumerate() {
                for with_base in [false, true] {
                    let d = match diagnose::diagnose(
                        &g,
                        &sim.acceleration,
                        fs,
                        sp,
                        &settings,
                        with_base.then_some(&bases[k]),
                    ) {
                        Ok(d) => d,
                        // The estimate refuses damaged records (as at 20 dB).
                        Err(diagnose::DiagnoseError::Speed(_))
                            if how == "estimate" && gear.is_some() =>
                        {
                            continue
                        }
                        Err(e) => panic!("{profile} {gear:?} {how}: {e}"),
                    };
                    let a = alarms(&d);
                    eprintln!("0 dB {profile} {gear:?} {how} baseline {with_base}: {a:?}");
                    let ok = match component {
                        // Health: quiet, whatever the speed source.
                        None => a.is_empty(),
                        // The ring tooth is found against the baseline only.
                        Some("ring") if !with_base => true,
                        Some(c) => d
                            .verdict
                            .iter()
                            .any(|v| v.component == c && v.status == "alarm"),
                    };
                    if !ok || !named_right(&d, how, with_base, gear) {
                        failures.push(format!(
                            "{profile} {gear:?} {how} baseline {with_base}: {a:?}"
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
