//! The whole diagnosis of a 60 s record at 51.2 kHz (3,072,000 samples): epicycle's
//! simulated paper gearbox at 1500 rpm with a damaged sun tooth and 20 dB of noise,
//! diagnosed with the exact speed and with a tachometer. Best of `RUNS` after a warm-up;
//! the target is under a second. (The numpy/scipy counterpart of the same pipeline is not
//! written yet: see docs/diagnose.md.)

use std::time::Instant;

use epicycle_core::diagnose::{self, DiagnoseSettings, SpeedInput, TachoShaft};
use epicycle_core::simulate::{self, Fault, SimulationSettings};
use epicycle_core::stiffness::{Damage, DamagedGear};
use epicycle_core::{AnalysisSettings, Gearbox};

const RUNS: usize = 3;

fn main() {
    let g = Gearbox::paper_table1();
    let mut s = SimulationSettings::new(1500.0);
    s.duration = 60.0;
    s.snr_db = Some(20.0);
    s.faults = vec![Fault::Tooth(Damage {
        gear: DamagedGear::Sun,
        depth: 0.3,
        extent: 1.0,
        ring_mesh: None,
        steps: None,
    })];
    let sim = simulate::simulate(&g, &AnalysisSettings::default(), &s, &|_| {}).unwrap();
    let fs = sim.sample_rate;
    let tacho: Vec<f64> = sim
        .sun_revolutions
        .iter()
        .map(|r| if r.rem_euclid(1.0) < 0.1 { 1.0 } else { 0.0 })
        .collect();
    let settings = DiagnoseSettings::default();
    for (name, speed) in [
        ("exact speed", SpeedInput::Exact { sun_hz: 25.0 }),
        (
            "tachometer",
            SpeedInput::Tacho {
                signal: &tacho,
                pulses_per_rev: 1.0,
                shaft: TachoShaft::Sun,
            },
        ),
    ] {
        let mut best = f64::INFINITY;
        let mut verdict = String::new();
        for _ in 0..=RUNS {
            let t = Instant::now();
            let d = diagnose::diagnose(&g, &sim.acceleration, fs, speed, &settings, None).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            verdict = d
                .verdict
                .iter()
                .map(|v| format!("{} {}", v.component, v.status))
                .collect::<Vec<_>>()
                .join(", ");
        }
        println!(
            "diagnose, {} samples, {name}: best {best:.3} s ({verdict})",
            sim.acceleration.len()
        );
    }
}
