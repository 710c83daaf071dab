//! The whole diagnosis of a 60 s record at 51.2 kHz (3,072,000 samples): epicycle's
//! simulated paper gearbox at 1500 rpm with a damaged sun tooth and 20 dB of noise,
//! diagnosed with the exact speed and with a tachometer. Best of `RUNS` after a warm-up;
//! the target is under a second.
//!
//! **numpy/scipy.** `benches/diagnose_numpy.py` runs the same pipeline with a tachometer
//! on the same record (pulses, monotone cubic angle, Catmull-Rom resampling on the carrier
//! angle, carrier/sun/planet averages with McFadden's windows, the FFT filter-bank fast
//! kurtogram, the envelope in its best band, the three Hann spectra, FM0/FM4), best of
//! `RUNS`, in the same run; the ratio is printed. Cross-check: both pick the same
//! kurtogram band, and the order spectrum's amplitude at the first mesh order agrees to
//! `ORDER_AGREEMENT` (the resampling is the same formula; the two spectra differ only by
//! rounding and the Hann window's). Without python3, numpy or scipy the Rust numbers are
//! still printed (exit 0); a disagreement exits with 1.
//!
//! Run with `cargo bench -p epicycle-core --bench diagnose`.

mod common;

use std::time::Instant;

use serde_json::json;

use epicycle_core::diagnose::{self, DiagnoseSettings, SpeedInput, TachoShaft};
use epicycle_core::geometry::Kinematics;
use epicycle_core::simulate::{self, Fault, SimulationSettings};
use epicycle_core::stiffness::{Damage, DamagedGear};
use epicycle_core::{AnalysisSettings, Gearbox};

const RUNS: usize = 3;
/// Relative agreement of the order spectrum at the first mesh order, Rust against numpy.
const ORDER_AGREEMENT: f64 = 1e-6;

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
    let mut rust_tacho = None;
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
        let mut last = None;
        for _ in 0..=RUNS {
            let t = Instant::now();
            let d = diagnose::diagnose(&g, &sim.acceleration, fs, speed, &settings, None).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            last = Some(d);
        }
        let d = last.expect("at least one run");
        let verdict = d
            .verdict
            .iter()
            .map(|v| format!("{} {}", v.component, v.status))
            .collect::<Vec<_>>()
            .join(", ");
        println!(
            "diagnose, {} samples, {name}: best {best:.3} s ({verdict})",
            sim.acceleration.len()
        );
        if name == "tachometer" {
            rust_tacho = Some((best, d));
        }
    }
    let (rust_s, d) = rust_tacho.expect("the tachometer run");
    std::process::exit(compare_numpy(&g, &sim.acceleration, &tacho, fs, rust_s, &d));
}

/// The numpy/scipy pipeline on the same record: prints the ratio and the cross-check;
/// returns the exit code (1 on a disagreement).
fn compare_numpy(
    g: &Gearbox,
    x: &[f64],
    tacho: &[f64],
    fs: f64,
    rust_s: f64,
    d: &diagnose::Diagnosis,
) -> i32 {
    let dir = std::env::temp_dir();
    let write = |name: &str, v: &[f64]| {
        let path = dir.join(format!("epicycle-bench-{}-{name}.f64", std::process::id()));
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        std::fs::write(&path, bytes).expect("a temporary file");
        path
    };
    let (signal_path, tacho_path) = (write("signal", x), write("tacho", tacho));
    let kin = Kinematics::of(g);
    let kg = d.spectra.kurtogram.as_ref().expect("the kurtogram");
    let level = kg.levels.last().map(|l| l.bands.ilog2()).unwrap_or(0);
    let input = json!({
        "signal": signal_path,
        "tacho": tacho_path,
        "fs": fs,
        "pulses_per_rev": 1.0,
        "sun_per_shaft": 1.0,
        "teeth": [g.sun.teeth, g.planet.teeth, g.ring.teeth],
        "planet_angles": g.planet_angles,
        "carrier_per_sun": kin.carrier_per_sun,
        "mesh_per_sun": kin.mesh_per_sun,
        "samples_per_mesh": d.samples_per_mesh,
        "level": level,
        "mesh_harmonics": DiagnoseSettings::default().mesh_harmonics,
        "runs": RUNS,
    });
    let out = common::run_python("diagnose_numpy.py", &input);
    let _ = std::fs::remove_file(&signal_path);
    let _ = std::fs::remove_file(&tacho_path);
    let v = match out {
        Ok(v) => v,
        Err(e) => {
            println!("numpy/scipy reference NOT measured: {e}");
            return 0;
        }
    };
    let py_s = v["seconds"].as_f64().unwrap_or(f64::NAN);
    println!(
        "numpy/scipy (python {}, numpy {}, scipy {}), the same pipeline with the tachometer: \
         best {py_s:.3} s; epicycle {:.1}x faster",
        v["python"].as_str().unwrap_or("?"),
        v["numpy"].as_str().unwrap_or("?"),
        v["scipy"].as_str().unwrap_or("?"),
        py_s / rust_s
    );
    // Cross-check: the same band, the same order line.
    let band = common::f64s(&v["band"]);
    let rb = &d.envelope_band;
    let same_band = band.len() == 3
        && (band[0] - rb.level).abs() < 1e-9
        && (band[1] - rb.low_hz).abs() <= 1e-9 * rb.high_hz
        && (band[2] - rb.high_hz).abs() <= 1e-9 * rb.high_hz;
    let (orders, amps) = &d.spectra.order;
    let res = orders.get(1).copied().unwrap_or(1.0);
    let bin = (f64::from(g.ring.teeth) / res).round() as usize;
    let rust_line = amps.get(bin).copied().unwrap_or(f64::NAN);
    let py_line = v["mesh_order_amplitude"].as_f64().unwrap_or(f64::NAN);
    let agree = ((rust_line - py_line) / rust_line).abs();
    println!(
        "cross-check: kurtogram band Rust level {:.3} {:.1}..{:.1} Hz, numpy level {:.3} \
         {:.1}..{:.1} Hz ({}); order spectrum at the first mesh order Rust {rust_line:.6e}, \
         numpy {py_line:.6e} (relative difference {agree:.1e}, at most {ORDER_AGREEMENT:.0e})",
        rb.level,
        rb.low_hz,
        rb.high_hz,
        band.first().copied().unwrap_or(f64::NAN),
        band.get(1).copied().unwrap_or(f64::NAN),
        band.get(2).copied().unwrap_or(f64::NAN),
        if same_band { "the same" } else { "DIFFERENT" }
    );
    if same_band && agree <= ORDER_AGREEMENT {
        0
    } else {
        println!("the two pipelines disagree");
        1
    }
}
