//! The diagnosis against signals of known truth written here from a closed-form model
//! independent of epicycle's simulator: the mesh vibration of each planet, amplitude-
//! modulated by its pass of the sensor (a Gaussian window in its angle) and phased as its
//! teeth make it (`Z_r psi_p / 2 pi` mesh cycles), with an impulsive fault train of
//! decaying resonances, in Gaussian noise (McFadden & Smith 1985; Feng & Zuo 2012).
//! Constant speed, a speed drifting by +-10 %, and a run-up; with a tachometer and
//! without.

use std::f64::consts::TAU;

mod common;

use common::alarms;
use epicycle_core::diagnose::{self, DiagnoseSettings, SpeedInput, TachoShaft};
use epicycle_core::gearbox::Gearbox;

/// A small deterministic generator (SplitMix64 and Box-Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        (-2.0 * u1.ln()).sqrt() * (TAU * self.uniform()).cos()
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    Sun,
    Planet(usize),
    Ring,
}

#[derive(Clone, Copy)]
enum Profile {
    Constant,
    /// Sinusoidal drift of +-10 % over the record.
    Drift,
    /// A linear run-up from 0.7 to 1.3 times the nominal speed.
    RunUp,
}

struct Record {
    x: Vec<f64>,
    tacho: Vec<f64>,
    sun_revs: Vec<f64>,
}

/// The closed-form ring-sensor signal of gearbox `g` at nominal sun speed `sun_hz`.
fn record(
    g: &Gearbox,
    sun_hz: f64,
    fs: f64,
    duration: f64,
    profile: Profile,
    fault: Fault,
    (snr_db, seed): (f64, u64),
) -> Record {
    let (zs, zp, zr) = (
        f64::from(g.sun.teeth),
        f64::from(g.planet.teeth),
        f64::from(g.ring.teeth),
    );
    let c = zs / (zs + zr);
    let n = g.planet_count();
    let len = (duration * fs) as usize;
    let revs = |t: f64| -> f64 {
        match profile {
            Profile::Constant => sun_hz * t,
            // f(t) = f0 (1 + 0.1 sin(2 pi t / T)).
            Profile::Drift => {
                sun_hz * (t + 0.1 * duration / TAU * (1.0 - (TAU * t / duration).cos()))
            }
            // f(t) = f0 (0.7 + 0.6 t / T).
            Profile::RunUp => sun_hz * (0.7 * t + 0.3 * t * t / duration),
        }
    };
    let sun_revs: Vec<f64> = (0..len).map(|i| revs(i as f64 / fs)).collect();
    let sigma = 1.0 / (4.0 * n as f64); // window width, turns
    let window = |u: f64| {
        let v = u - u.round();
        (-0.5 * (v / sigma).powi(2)).exp()
    };
    let amps = [1.0, 0.5, 0.25];
    let mut x = vec![0.0; len];
    for (i, xi) in x.iter_mut().enumerate() {
        let theta = sun_revs[i] * c;
        for psi in &g.planet_angles {
            let pos = theta + psi / TAU;
            let w = window(pos);
            let mesh = zr * pos;
            let mut v = 0.0;
            for (h, a) in amps.iter().enumerate() {
                v += a * (TAU * (h + 1) as f64 * mesh + 0.3 * h as f64).cos();
            }
            *xi += w * v;
        }
    }
    // The fault's impacts: a 4 kHz resonance decaying in 0.4 ms, struck when the damaged
    // tooth meets a mesh, heard through the window of the planet that carries it.
    let mut events: Vec<(f64, f64)> = Vec::new(); // (sample position, weight)
    let mut prev: Vec<f64> = vec![f64::NAN; 2 * n];
    for (i, revs) in sun_revs.iter().enumerate() {
        let theta = revs * c;
        for (p, psi) in g.planet_angles.iter().enumerate() {
            let pos = theta + psi / TAU;
            // The phase whose whole crossings are the impacts, and the window of the impact.
            let (phase, w) = match fault {
                Fault::None => continue,
                // The damaged sun tooth (at 0.3 of tooth 0) meets planet p.
                Fault::Sun => ((zr * theta - zs * psi / TAU - 0.3) / zs, window(pos)),
                // Planet q's damaged tooth meets the ring (and half a turn later the sun).
                Fault::Planet(q) if q == p => ((zr * pos - 0.3) / zp * 2.0, window(pos)),
                Fault::Planet(_) => continue,
                // The ring tooth at 40 deg from the sensor meets planet p.
                Fault::Ring => (pos - 40.0 / 360.0, window(40.0 / 360.0)),
            };
            let k = p;
            if prev[k].is_finite() && phase.floor() > prev[k].floor() {
                let frac = (phase.floor() - prev[k]) / (phase - prev[k]);
                events.push(((i - 1) as f64 + frac, w));
            }
            prev[k] = phase;
        }
    }
    let (fr, tau) = (4000.0, 4e-4);
    for (pos, w) in &events {
        let start = pos.ceil() as usize;
        let end = (start + (12.0 * tau * fs) as usize).min(len);
        for (j, xj) in x.iter_mut().enumerate().take(end).skip(start) {
            let dt = (j as f64 - pos) / fs;
            *xj += 2.0 * w * (-dt / tau).exp() * (TAU * fr * dt).sin();
        }
    }
    let power = x.iter().map(|v| v * v).sum::<f64>() / len as f64;
    let noise = (power / 10f64.powf(snr_db / 10.0)).sqrt();
    let mut rng = Noise(seed);
    for v in x.iter_mut() {
        *v += noise * rng.gaussian();
    }
    // One pulse per sun turn, 10 % duty.
    let tacho = sun_revs
        .iter()
        .map(|r| if r.rem_euclid(1.0) < 0.1 { 5.0 } else { 0.0 })
        .collect();
    Record { x, tacho, sun_revs }
}

fn gear_sets() -> Vec<(&'static str, Gearbox)> {
    let paper = Gearbox::paper_table1();
    let mut lp = Gearbox::paper_table1();
    lp.name = "40/50/140, 4 planets".into();
    lp.sun.teeth = 40;
    lp.planet.teeth = 50;
    lp.ring.teeth = 140;
    lp.planet_angles = Gearbox::equally_spaced(4);
    let mut odd = Gearbox::paper_table1();
    odd.name = "31/20/71, 3 planets".into();
    odd.sun.teeth = 31;
    odd.planet.teeth = 20;
    odd.ring.teeth = 71;
    vec![("paper", paper), ("40/50/140", lp), ("31/20/71", odd)]
}

fn status<'a>(d: &'a diagnose::Diagnosis, component: &str) -> &'a str {
    &d.verdict
        .iter()
        .find(|v| v.component == component)
        .unwrap()
        .status
}

#[test]
fn constant_speed_faults_are_found_on_their_component_and_health_raises_no_alarm() {
    let fs = 20_000.0;
    let settings = DiagnoseSettings::default();
    let exact = SpeedInput::Exact { sun_hz: 25.0 };
    let mut failures = Vec::new();
    for (name, g) in gear_sets() {
        // The baseline: a healthy record with other noise.
        let h = record(
            &g,
            25.0,
            fs,
            12.0,
            Profile::Constant,
            Fault::None,
            (10.0, 99),
        );
        let base = diagnose::diagnose(&g, &h.x, fs, exact, &settings, None).unwrap();
        for fault in [Fault::None, Fault::Sun, Fault::Planet(1), Fault::Ring] {
            let r = record(&g, 25.0, fs, 12.0, Profile::Constant, fault, (10.0, 7));
            for with_base in [false, true] {
                let d =
                    diagnose::diagnose(&g, &r.x, fs, exact, &settings, with_base.then_some(&base))
                        .unwrap();
                // Without a baseline the ring is judged by nothing (its fault lines lie on
                // whole carrier orders, and the averages' kurtosis needs a baseline).
                let expect = match (fault, with_base) {
                    (Fault::None, _) | (Fault::Ring, false) => None,
                    (Fault::Sun, _) => Some("sun"),
                    (Fault::Planet(_), _) => Some("planets"),
                    (Fault::Ring, true) => Some("ring"),
                };
                let a = alarms(&d);
                let fm4: Vec<String> = d
                    .averages
                    .iter()
                    .map(|v| format!("{} {:.1}", v.average, v.indicators.fm4))
                    .collect();
                let fam: Vec<String> = d
                    .families
                    .iter()
                    .filter_map(|f| {
                        f.level_db
                            .map(|l| format!("{}[{}] {l:.1}", f.family, f.spectrum))
                    })
                    .collect();
                eprintln!(
                    "{name} {fault:?} baseline {with_base}: {a:?}\n   FM4 {fm4:?}\n   dB {fam:?}"
                );
                let ok = match expect {
                    None => a.is_empty(),
                    Some(c) => status(&d, c) == "alarm" && a.len() == 1,
                };
                if !ok {
                    failures.push(format!("{name} {fault:?} baseline {with_base}: {a:?}"));
                }
                // Planet 2 (index 1) is the one named.
                if let (Fault::Planet(_), true) = (fault, with_base) {
                    let v = d.verdict.iter().find(|v| v.component == "planets").unwrap();
                    if !v.summary.contains("planet 2 average") {
                        failures.push(format!(
                            "{name}: the damaged planet is not named: {}",
                            v.summary
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The largest and the RMS difference of an angle track from the truth, in mesh cycles,
/// after removing their mean offset.
fn angle_error(g: &Gearbox, a_start: usize, a: &[f64], truth: &[f64]) -> (f64, f64) {
    let zm =
        f64::from(g.ring.teeth) * f64::from(g.sun.teeth) / f64::from(g.sun.teeth + g.ring.teeth);
    let d: Vec<f64> = a
        .iter()
        .enumerate()
        .map(|(i, v)| (v - truth[a_start + i]) * zm)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let rms = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    (d.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max), rms)
}

#[test]
fn a_drifting_speed_and_a_run_up_are_tracked_with_and_without_a_tachometer() {
    let fs = 20_000.0;
    let mut failures = Vec::new();
    for (name, g) in gear_sets().into_iter().take(2) {
        for profile in [Profile::Drift, Profile::RunUp] {
            let pname = match profile {
                Profile::Drift => "drift",
                Profile::RunUp => "run-up",
                Profile::Constant => "constant",
            };
            let r = record(&g, 25.0, fs, 12.0, profile, Fault::Sun, (10.0, 11));
            // The angles themselves, against the truth.
            let tacho = diagnose::speed::tacho_angle(&r.tacho, fs, 1.0, 1.0).unwrap();
            let setup = diagnose::estimate_setup(&g, &DiagnoseSettings::default().phasing);
            let est = diagnose::speed::estimate_angle(&r.x, fs, &setup, 15.0, 35.0).unwrap();
            let (et, ee) = (
                angle_error(&g, tacho.start, &tacho.sun_revs, &r.sun_revs),
                angle_error(&g, est.start, &est.sun_revs, &r.sun_revs),
            );
            eprintln!("{name} {pname}: angle error (max, RMS) tacho {et:.4?}, estimate {ee:.4?} mesh cycles");
            // The averages' buckets are a tooth apart: the angle must stay within a small
            // fraction of a mesh cycle, 0.03 RMS and 0.15 at worst.
            if !(et.0 < 0.15 && ee.0 < 0.15 && et.1 < 0.03 && ee.1 < 0.03) {
                failures.push(format!(
                    "{name} {pname}: angle error tacho {et:?}, estimate {ee:?} mesh cycles"
                ));
            }
            for (how, speed) in [
                (
                    "tacho",
                    SpeedInput::Tacho {
                        signal: &r.tacho,
                        pulses_per_rev: 1.0,
                        shaft: TachoShaft::Sun,
                    },
                ),
                (
                    "estimate",
                    SpeedInput::Estimate {
                        low_hz: 15.0,
                        high_hz: 35.0,
                    },
                ),
            ] {
                let d = diagnose::diagnose(&g, &r.x, fs, speed, &DiagnoseSettings::default(), None)
                    .unwrap();
                let a = alarms(&d);
                eprintln!("   {how}: {a:?}");
                for f in d
                    .families
                    .iter()
                    .filter(|f| f.family == "planet fault" || f.family == "sun fault")
                {
                    let t: Vec<String> = f
                        .lines
                        .iter()
                        .take(4)
                        .map(|l| format!("{} @{:.3} {:.1}dB", l.name, l.carrier_order, l.db))
                        .collect();
                    eprintln!(
                        "      {} [{}] {:?}: {t:?}",
                        f.family, f.spectrum, f.level_db
                    );
                }
                eprintln!("      band {:?}", d.envelope_band);
                if !(status(&d, "sun") == "alarm" && a.len() == 1) {
                    failures.push(format!("{name} {pname} {how}: {a:?}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn order_tracking_recovers_the_mesh_line_that_a_drifting_speed_smears() {
    let fs = 20_000.0;
    let (_, g) = gear_sets().remove(0);
    let peak = |profile| {
        let r = record(&g, 25.0, fs, 12.0, profile, Fault::None, (10.0, 3));
        let d = diagnose::diagnose(
            &g,
            &r.x,
            fs,
            SpeedInput::Tacho {
                signal: &r.tacho,
                pulses_per_rev: 1.0,
                shaft: TachoShaft::Sun,
            },
            &DiagnoseSettings::default(),
            None,
        )
        .unwrap();
        let s = &d.spectra;
        let max_in = |x: &[f64], y: &[f64], lo: f64, hi: f64| {
            x.iter()
                .zip(y)
                .filter(|(f, _)| **f >= lo && **f <= hi)
                .map(|(_, a)| *a)
                .fold(0.0, f64::max)
        };
        // The strongest mesh-family line near f_m in the plain spectrum (a band of +-15 %),
        // and near Z_r in the order spectrum.
        let fm = d.speed.mesh_hz;
        let zr = f64::from(g.ring.teeth);
        (
            max_in(&s.spectrum.0, &s.spectrum.1, 0.85 * fm, 1.15 * fm),
            max_in(&s.order.0, &s.order.1, zr - 4.5, zr + 4.5),
        )
    };
    let (plain_c, order_c) = peak(Profile::Constant);
    let (plain_d, order_d) = peak(Profile::Drift);
    eprintln!("constant: spectrum {plain_c:.4}, order {order_c:.4}; drift: spectrum {plain_d:.4}, order {order_d:.4}");
    assert!(
        order_d > 0.9 * order_c,
        "order tracking lost the line: {order_d} vs {order_c}"
    );
    assert!(
        plain_d < 0.2 * plain_c,
        "the plain spectrum did not smear: {plain_d} vs {plain_c}"
    );
}

#[test]
fn bad_records_are_refused_with_every_reason_at_once() {
    let g = Gearbox::paper_table1();
    let s = DiagnoseSettings::default();
    let exact = SpeedInput::Exact { sun_hz: 25.0 };
    let msg = |x: &[f64], fs: f64, sp: SpeedInput| {
        diagnose::diagnose(&g, x, fs, sp, &s, None)
            .unwrap_err()
            .to_string()
    };
    // Silent and too short, together.
    let m = msg(&vec![0.5; 2000], 20_000.0, exact);
    assert!(m.contains("silent") && m.contains("too short"), "{m}");
    // Below twice the mesh frequency (437 Hz at 1500 rpm).
    let r = record(
        &g,
        25.0,
        800.0,
        4.0,
        Profile::Constant,
        Fault::None,
        (10.0, 1),
    );
    let m = msg(&r.x, 800.0, exact);
    assert!(m.contains("below twice the mesh frequency"), "{m}");
    // A non-finite sample.
    let mut x = vec![1.0; 30_000];
    x[17] = f64::NAN;
    let m = msg(&x, 20_000.0, exact);
    assert!(m.contains("sample 17"), "{m}");
    // A tacho without pulses.
    let r = record(
        &g,
        25.0,
        20_000.0,
        3.0,
        Profile::Constant,
        Fault::None,
        (10.0, 1),
    );
    let flat = vec![1.0; r.x.len()];
    let m = msg(
        &r.x,
        20_000.0,
        SpeedInput::Tacho {
            signal: &flat,
            pulses_per_rev: 1.0,
            shaft: TachoShaft::Sun,
        },
    );
    assert!(
        m.contains("tacho") && m.contains("no pulses") || m.contains("constant"),
        "{m}"
    );
    // Noise alone: the tacholess estimate refuses rather than guessing.
    let mut n = Noise(5);
    let noise: Vec<f64> = (0..240_000).map(|_| n.gaussian()).collect();
    let m = msg(
        &noise,
        20_000.0,
        SpeedInput::Estimate {
            low_hz: 20.0,
            high_hz: 30.0,
        },
    );
    assert!(m.contains("mesh family is not found"), "{m}");
}
