//! The time integrator and the simulated vibration signature against their references:
//! closed forms, energy conservation, Floquet growth rates, and the characteristic
//! frequencies of the faults.

mod common;
use common::Case;

use epicycle_core::frequencies;
use epicycle_core::gearbox::BearingGeometry;
use epicycle_core::geometry::Kinematics;
use epicycle_core::signal::{self, Spectrum, Window};
use epicycle_core::simulate::{self, BearingLocation, Fault, Newmark, SimulationSettings};
use epicycle_core::stiffness::{Damage, DamagedGear};
use epicycle_core::Model;

const TAU: f64 = std::f64::consts::TAU;

/// Single-sided amplitude of the line at `f`: a Hann-windowed DFT at one frequency, mean
/// removed (the window keeps the strong planet-pass lines from leaking across the band).
fn line(x: &[f64], fs: f64, f: f64) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let (mut re, mut im, mut wsum) = (0.0, 0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (TAU * i as f64 / n).cos();
        let th = TAU * f * i as f64 / fs;
        re += w * (v - mean) * th.cos();
        im += w * (v - mean) * th.sin();
        wsum += w;
    }
    2.0 * re.hypot(im) / wsum
}

/// The Hann amplitude spectrum of `x` with its mean removed, as `epicycle simulate`
/// computes it.
fn spectrum(x: &[f64], fs: f64) -> Spectrum {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let ac: Vec<f64> = x.iter().map(|v| v - mean).collect();
    signal::amplitude_spectrum(&ac, fs, Window::Hann).unwrap()
}

/// The line at `f` in `s` (the largest bin within one bin of `f`) and its local floor: the
/// median of the 16 bins 3 to 10 bins away on either side (outside the Hann main lobe,
/// two bins on each side). The median ignores the odd other line among them.
fn line_and_floor(s: &Spectrum, f: f64) -> (f64, f64) {
    let df = s.freq_hz[1] - s.freq_hz[0];
    let k = (f / df).round() as usize;
    assert!(
        k > 10,
        "{f} Hz is too close to 0 for a floor at {df} Hz resolution"
    );
    let line = s.amplitude[k - 1..=k + 1]
        .iter()
        .fold(0.0, |a: f64, &b| a.max(b));
    let mut around: Vec<f64> = (3..=10)
        .flat_map(|d| [k - d, k + d])
        .map(|i| s.amplitude[i])
        .collect();
    around.sort_by(f64::total_cmp);
    (line, around[around.len() / 2])
}

/// How far a fault's line must stand above its local floor in the faulty spectrum: 20 dB.
const ABOVE_FLOOR: f64 = 10.0;

/// Asserts that the faulty spectrum has a line at `f` standing `ABOVE_FLOOR` times above
/// its own local floor, and 30 times above the healthy spectrum's level there.
fn fault_line(label: &str, healthy: &Spectrum, faulty: &Spectrum, f: f64) {
    let (line, floor) = line_and_floor(faulty, f);
    let (h_line, h_floor) = line_and_floor(healthy, f);
    println!(
        "{label} at {f:.2} Hz: faulty {line:.3e} over its floor {floor:.3e} ({:.0}x); healthy \
         {h_line:.3e} over {h_floor:.3e} ({:.1}x)",
        line / floor,
        h_line / h_floor
    );
    assert!(
        line > ABOVE_FLOOR * floor,
        "{label} at {f:.2} Hz: {line:e} is not {ABOVE_FLOOR} times its local floor {floor:e}"
    );
    assert!(
        line > 30.0 * h_line,
        "{label} at {f:.2} Hz: faulty {line:e}, healthy {h_line:e}"
    );
}

#[test]
fn harmonic_forcing_reaches_the_closed_form_amplitude() {
    // x'' + 2 z w x' + w^2 x = (F/m) cos(W t): steady amplitude (F/m) / |w^2 - W^2 + 2 i z w W|,
    // reproduced to the scheme's O((w h)^2) accuracy.
    let (m, k, z): (f64, f64, f64) = (1.5, 6.0e5, 0.05);
    let w = (k / m).sqrt();
    let c = 2.0 * z * w * m;
    let big_w = 0.8 * w;
    let h = 0.02 / w;
    let mut nm = Newmark::new(&[m], &[c], 1, h);
    nm.init(&[0.0], &[0.0], &[k], &[1.0]).unwrap();
    let steps = (400.0 / (z * w) / h) as usize;
    let mut peak: f64 = 0.0;
    for s in 1..=steps {
        let t = s as f64 * h;
        nm.step(&[k], false, &[(big_w * t).cos()]).unwrap();
        if s > steps - (TAU / big_w / h) as usize * 3 {
            peak = peak.max(nm.x[0].abs());
        }
    }
    let exact = 1.0 / m / ((w * w - big_w * big_w).powi(2) + (2.0 * z * w * big_w).powi(2)).sqrt();
    assert!((peak - exact).abs() < 2e-3 * exact, "{peak} vs {exact}");
}

#[test]
fn energy_is_conserved_without_damping() {
    // Constant stiffness, no damping: Newmark's average acceleration conserves
    // 1/2 v M v + 1/2 x K x exactly (to rounding) on the full paper model.
    let g = common::paper();
    let model = Model::new(&g, g.a.model);
    let mats = model.matrices();
    let n = model.dof();
    let dense = |a: &faer::Mat<f64>| (0..n * n).map(|k| a[(k / n, k % n)]).collect::<Vec<f64>>();
    let (m, k) = (dense(&mats.mass), dense(&mats.stiffness));
    let mut nm = Newmark::new(&m, &vec![0.0; n * n], n, 1.0 / 51_200.0);
    let x0: Vec<f64> = (0..n).map(|i| 1e-5 * ((i * 7 % 5) as f64 - 2.0)).collect();
    let zero = vec![0.0; n];
    nm.init(&x0, &zero, &k, &zero).unwrap();
    let quad = |a: &[f64], x: &[f64]| -> f64 {
        (0..n)
            .map(|i| x[i] * (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>())
            .sum()
    };
    let energy = |nm: &Newmark| 0.5 * quad(&m, &nm.v) + 0.5 * quad(&k, &nm.x);
    let e0 = energy(&nm);
    for _ in 0..20_000 {
        nm.step(&k, false, &zero).unwrap();
    }
    assert!(
        (energy(&nm) - e0).abs() < 1e-10 * e0,
        "{} vs {e0}",
        energy(&nm)
    );
}

#[test]
fn simulation_reproduces_a_floquet_growth_rate() {
    // The paper model's strongest principal tongue at eps = 0.05, damping 0.001: Floquet
    // predicts exponential growth; the simulated response's envelope grows at that rate.
    let (g, mesh_hz, lambda) = common::strongest_principal_tongue(0.05, 0.001);
    assert!(lambda > 1.0, "unstable case expected, growth {lambda}");
    let rpm = Kinematics::of(&g).sun_rpm(mesh_hz);
    let mut s = SimulationSettings::new(rpm);
    s.duration = 1.15;
    s.sample_rate = 20_000.0;
    s.steps_per_sample = 2;
    s.keep_coordinates = true;
    let sim = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
    // Peak |sun angle - its static value| in two late windows.
    let phi = &sim.coordinates.as_ref().unwrap()[0];
    let base = phi[0];
    let window = |t0: f64, t1: f64| {
        let (a, b) = ((t0 * s.sample_rate) as usize, (t1 * s.sample_rate) as usize);
        phi[a..b]
            .iter()
            .map(|v| (v - base).abs())
            .fold(0.0, f64::max)
    };
    let (t1, t2) = (0.6, 1.0);
    let measured = (window(t2, t2 + 0.1) / window(t1, t1 + 0.1)).ln() / (t2 - t1);
    eprintln!("simulated growth {measured} vs Floquet {lambda}");
    assert!(
        (measured - lambda).abs() < 0.05 * lambda,
        "simulated growth {measured} vs Floquet {lambda}"
    );
}

fn spectrum_lines(g: &Case, s: &SimulationSettings) -> (Vec<f64>, f64) {
    let sim = simulate::simulate(g, &g.a, s, &|_| {}).unwrap();
    // Drop the first 0.1 s (start transient).
    let skip = (0.1 * s.sample_rate) as usize;
    (sim.acceleration[skip..].to_vec(), s.sample_rate)
}

/// Time the fault tests leave out: the start transient rings in the low-band modes, which
/// decay as `exp(-zeta omega t)`, with time constant 0.24 s at 65.5 Hz and zeta = 0.01; 1 s
/// leaves 1.5 % of it. Within the first second its ringing fills the spectrum around the
/// fault lines (their local floor is then 5 to 50 times higher).
const TRANSIENT_S: f64 = 1.0;

/// Duration of the fault tests' runs: 4 s after the transient, 0.25 Hz resolution, which
/// parts the fault lines from the planet-pass sidebands around them.
const FAULT_RUN_S: f64 = 5.0;

/// The signal of a fault test's run after [`TRANSIENT_S`].
fn steady(g: &Case, s: &SimulationSettings) -> (Vec<f64>, f64) {
    let sim = simulate::simulate(g, &g.a, s, &|_| {}).unwrap();
    after_transient(&sim, s.sample_rate)
}

fn after_transient(sim: &simulate::Simulation, fs: f64) -> (Vec<f64>, f64) {
    let skip = (TRANSIENT_S * fs) as usize;
    (sim.acceleration[skip..].to_vec(), fs)
}

#[test]
fn in_phase_mesh_frequency_with_planet_pass_sidebands() {
    // In phase (the idealisation), the mesh frequency itself reaches the ring sensor with
    // planet-pass sidebands; the teeth's own sequential phasing suppresses it
    // (tests/sideband_rule.rs).
    let g = common::paper_in_phase();
    let rpm = 1500.0;
    let kin = Kinematics::of(&g);
    let mut s = SimulationSettings::new(rpm);
    s.duration = 1.1;
    let (x, fs) = spectrum_lines(&g, &s);
    let fm = kin.mesh_hz(rpm);
    let fpp = 3.0 * rpm / 60.0 * kin.carrier_per_sun;
    let noise = line(&x, fs, 1.37 * fm);
    for f in [fm, fm - fpp, fm + fpp, 2.0 * fm] {
        assert!(
            line(&x, fs, f) > 100.0 * noise,
            "{f:.2} Hz: {} vs background {noise}",
            line(&x, fs, f)
        );
    }
}

#[test]
fn sun_tooth_fault_frequency_appears_only_with_the_fault() {
    // A sun tooth meets the three planets n f_mesh / Z_s times a second: the signal gains
    // lines at multiples of it (around the mesh harmonics).
    let g = common::paper();
    let rpm = 1500.0;
    let kin = Kinematics::of(&g);
    let f_sun_fault = 3.0 * kin.mesh_hz(rpm) / f64::from(g.sun.teeth);
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    s.faults.push(Fault::Tooth(Damage {
        gear: DamagedGear::Sun,
        depth: 0.5,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    }));
    let (faulty, _) = steady(&g, &s);
    let (healthy, faulty) = (spectrum(&healthy, fs), spectrum(&faulty, fs));
    for k in [1.0, 2.0] {
        fault_line(
            &format!("{k} x sun fault frequency"),
            &healthy,
            &faulty,
            k * f_sun_fault,
        );
    }
}

#[test]
fn outer_race_defect_shows_in_the_envelope_only_with_the_fault() {
    let mut g = common::paper();
    g.bearing_geometry = Some(BearingGeometry {
        rollers: 10,
        roller_diameter: 0.006,
        pitch_diameter: 0.03,
        contact_angle: 0.0,
    });
    let rpm = 1500.0;
    let kin = Kinematics::of(&g);
    let fr = rpm / 60.0 * kin.planet_relative_per_sun;
    let (order, _) = BearingLocation::OuterRace.orders(&g.bearing_geometry.unwrap());
    let bpfo = order * fr;
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    s.faults.push(Fault::Bearing {
        planet: 0,
        location: BearingLocation::OuterRace,
        force: 500.0,
        slip: 0.0,
    });
    let (faulty, _) = steady(&g, &s);
    fault_line(
        "BPFO (envelope)",
        &envelope(&healthy, fs),
        &envelope(&faulty, fs),
        bpfo,
    );
}

/// The band the bearing tests demodulate: above the mesh harmonics that carry most of the
/// healthy signal's energy (5 x 437 Hz at 1500 rpm) and around the paper model's bearing
/// modes (3778 to 4057 Hz), which the impacts excite.
const ENVELOPE_BAND: (f64, f64) = (3000.0, 5000.0);

/// The product's envelope spectrum of `x` in [`ENVELOPE_BAND`].
fn envelope(x: &[f64], fs: f64) -> Spectrum {
    signal::envelope_spectrum(x, fs, Some(ENVELOPE_BAND)).unwrap()
}

#[test]
fn bad_inputs_are_refused_with_the_rule() {
    let g = common::paper();
    let err = |s: &SimulationSettings| {
        simulate::simulate(&g, &g.a, s, &|_| {})
            .unwrap_err()
            .to_string()
    };
    let mut s = SimulationSettings::new(1500.0);
    s.duration = -1.0;
    assert!(
        err(&s).contains("duration: must be positive"),
        "{}",
        err(&s)
    );
    let mut s = SimulationSettings::new(1500.0);
    s.sample_rate = 5000.0;
    assert!(
        err(&s).contains("at least twice the highest natural frequency"),
        "{}",
        err(&s)
    );
    let mut s = SimulationSettings::new(1500.0);
    s.faults.push(Fault::Tooth(Damage {
        gear: DamagedGear::Planet(4),
        depth: 0.3,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    }));
    assert!(err(&s).contains("planet-tooth on planet 5"), "{}", err(&s));
    let mut s = SimulationSettings::new(1500.0);
    s.faults.push(Fault::Bearing {
        planet: 0,
        location: BearingLocation::InnerRace,
        force: 100.0,
        slip: 0.0,
    });
    assert!(
        err(&s).contains("needs the bearing geometry"),
        "{}",
        err(&s)
    );
    let s = SimulationSettings::new(-3.0);
    assert!(err(&s).contains("speed: must be positive"), "{}", err(&s));
}

#[test]
fn planet_tooth_fault_frequency_appears_only_with_the_fault() {
    // A planet tooth meets the sun and the ring once each per planet revolution relative to
    // the carrier: sidebands f_mesh +- f_mesh / Z_p around the mesh frequency (away from
    // the strong low-frequency planet-pass lines). Z_p = 30 here so that f_mesh / Z_p stands
    // clear of the planet pass n f_c; the paper's 24 teeth put them 0.25 Hz apart.
    let mut g = common::paper();
    g.planet.teeth = 30;
    let rpm = 1500.0;
    let kin = Kinematics::of(&g);
    let f_pf = kin.mesh_hz(rpm) / f64::from(g.planet.teeth);
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    s.faults.push(Fault::Tooth(Damage {
        gear: DamagedGear::Planet(1),
        depth: 0.5,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    }));
    let (faulty, _) = steady(&g, &s);
    let fm = kin.mesh_hz(rpm);
    let (healthy, faulty) = (spectrum(&healthy, fs), spectrum(&faulty, fs));
    for f in [fm - f_pf, fm + f_pf] {
        fault_line("mesh +- planet fault frequency", &healthy, &faulty, f);
    }
}

#[test]
fn ring_tooth_fault_raises_the_planet_pass_harmonics() {
    // A ring tooth meets the n planets at n f_c, the planet-pass frequency itself: the fault
    // shows as planet-pass harmonics far above the smooth planet-pass modulation's.
    let g = common::paper();
    let rpm = 1500.0;
    let f_rf = 3.0 * rpm / 60.0 * Kinematics::of(&g).carrier_per_sun;
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    s.faults.push(Fault::Tooth(Damage {
        gear: DamagedGear::Ring,
        depth: 0.5,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    }));
    let (faulty, _) = steady(&g, &s);
    let (healthy, faulty) = (spectrum(&healthy, fs), spectrum(&faulty, fs));
    for k in [8.0, 10.0] {
        fault_line(
            &format!("{k} x ring fault frequency"),
            &healthy,
            &faulty,
            k * f_rf,
        );
    }
}

#[test]
fn inner_race_and_rolling_element_defects_show_only_with_the_fault() {
    let mut g = common::paper();
    g.bearing_geometry = Some(BearingGeometry {
        rollers: 10,
        roller_diameter: 0.006,
        pitch_diameter: 0.03,
        contact_angle: 0.0,
    });
    let rpm = 1500.0;
    let fr = rpm / 60.0 * Kinematics::of(&g).planet_relative_per_sun;
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    for location in [BearingLocation::InnerRace, BearingLocation::RollingElement] {
        let (order, _) = location.orders(&g.bearing_geometry.unwrap());
        let f = order * fr;
        let mut s2 = s.clone();
        s2.faults.push(Fault::Bearing {
            planet: 1,
            location,
            force: 500.0,
            slip: 0.0,
        });
        let (faulty, _) = steady(&g, &s2);
        fault_line(
            &format!("{location:?} (envelope)"),
            &envelope(&healthy, fs),
            &envelope(&faulty, fs),
            f,
        );
    }
}

#[test]
fn outer_race_defect_with_random_slip() {
    // The random-slip path (the file and command-line default, slip = 0.01): each interval
    // between impacts is (1 + slip u) / BPFO with u uniform in [-1, 1], drawn from the
    // seeded generator; the envelope still shows BPFO.
    let mut g = common::paper();
    g.bearing_geometry = Some(BearingGeometry {
        rollers: 10,
        roller_diameter: 0.006,
        pitch_diameter: 0.03,
        contact_angle: 0.0,
    });
    let rpm = 1500.0;
    let fr = rpm / 60.0 * Kinematics::of(&g).planet_relative_per_sun;
    let (order, _) = BearingLocation::OuterRace.orders(&g.bearing_geometry.unwrap());
    let bpfo = order * fr;
    let slip = 0.01;
    let mut s = SimulationSettings::new(rpm);
    s.duration = FAULT_RUN_S;
    let (healthy, fs) = steady(&g, &s);
    s.faults.push(Fault::Bearing {
        planet: 0,
        location: BearingLocation::OuterRace,
        force: 500.0,
        slip,
    });
    let sim = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
    // The impact intervals: within the slip (plus one integration step, the resolution of
    // the impact times), spread as a uniform distribution, averaging 1 / BPFO.
    let t = &sim.impacts_s;
    let expected_impacts = (FAULT_RUN_S * bpfo).floor();
    assert!(
        (t.len() as f64 - expected_impacts).abs() <= 1.0,
        "{} impacts in {FAULT_RUN_S} s at {bpfo:.2} Hz",
        t.len()
    );
    let dt: Vec<f64> = t.windows(2).map(|w| (w[1] - w[0]) * bpfo).collect();
    let n = dt.len() as f64;
    let mean = dt.iter().sum::<f64>() / n;
    let sd = (dt.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt();
    let step = sim.step_s * bpfo;
    for d in &dt {
        assert!((d - 1.0).abs() <= slip + step, "interval {d} periods");
    }
    // The mean of n uniform +-slip draws is 1 within 4 standard errors (slip / sqrt(3 n)),
    // plus the impact times' rounding to the step, which telescopes (2 steps over n); their
    // spread is slip / sqrt(3), within a tenth for ~360 draws (the estimate's own relative
    // error is 2.5 % here, the rounding to the step adds 2 %).
    assert!(
        (mean - 1.0).abs() < 4.0 * slip / (3.0 * n).sqrt() + 2.0 * step / n,
        "mean interval {mean} periods"
    );
    let expected = slip / 3f64.sqrt();
    assert!(
        (sd - expected).abs() < 0.1 * expected,
        "spread {sd} vs {expected} periods"
    );
    let (faulty, _) = after_transient(&sim, fs);
    fault_line(
        "BPFO with slip (envelope)",
        &envelope(&healthy, fs),
        &envelope(&faulty, fs),
        bpfo,
    );
}

/// The strongest peaks of `epicycle simulate --speed 1500rpm --fault sun-tooth:depth=0.3`
/// (Table 1, 1 s at 51.2 kHz, the defaults): `(frequency Hz at the printed 0.01 Hz, label)`,
/// strongest first. Regenerate: that command (it prints the list). Since the sensor takes
/// the mesh forces less their static part, the planet-pass line (the static load passing
/// the sensor, 436 m/s^2 before) and its second harmonic are no longer among them.
const SUN_TOOTH_PEAKS: [(f64, Option<&str>); 15] = [
    (82.03, Some("sun tooth fault + sun shaft")),
    (64.07, Some("sun fault: 4 fs' - 2 fc")),
    (114.07, Some("sun tooth fault x2")),
    (32.03, Some("sun tooth fault - sun shaft")),
    (25.00, Some("sun shaft")),
    (89.09, Some("sun fault: 5 fs' - 1 fc")),
    (50.01, Some("sun shaft x2")),
    (7.03, Some("ring tooth fault - sun shaft")),
    (107.03, Some("sun fault: 5 fs' + 2 fc")),
    (96.12, Some("sun fault: 6 fs' - 3 fc")),
    (132.03, Some("sun fault: 6 fs' + 3 fc")),
    (71.56, None),
    (56.94, Some("sun tooth fault")),
    (139.06, Some("sun fault: 7 fs' + 1 fc")),
    (100.00, Some("sun shaft x4")),
];

#[test]
fn sun_tooth_fault_peak_list() {
    // What `epicycle simulate` does: the Hann spectrum of the signal less its mean, the 15
    // strongest peaks at least 3 bins apart, each labelled with the characteristic
    // frequency (or harmonic, or fault-shaft combination) within a quarter bin.
    let g = common::paper();
    let rpm = 1500.0;
    let mut s = SimulationSettings::new(rpm);
    s.faults.push(Fault::Tooth(Damage {
        gear: DamagedGear::Sun,
        depth: 0.3,
        extent: 1.0,
        ring_mesh: None,

        steps: None,
    }));
    let sim = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
    let spec = spectrum(&sim.acceleration, s.sample_rate);
    let df = spec.freq_hz[1];
    let c = frequencies::characteristic(&g, &g.a.mesh_variation.phasing, rpm, 10, 3).unwrap();
    let list = frequencies::for_labelling(&c.frequencies, 5);
    let found = signal::peaks(&spec, 15, 3.0 * df);
    let got: Vec<(f64, Option<&frequencies::Characteristic>)> = found
        .iter()
        .map(|p| (p.freq_hz, frequencies::label(p.freq_hz, &list, 0.25 * df)))
        .collect();
    for (k, ((f, l), (pf, pl))) in got.iter().zip(SUN_TOOTH_PEAKS).enumerate() {
        assert!(
            (f - pf).abs() < 0.005 + 1e-9,
            "peak {}: {f:.3} Hz vs pinned {pf}: {got:?}",
            k + 1
        );
        assert_eq!(
            l.map(|c| c.name.as_str()),
            pl,
            "peak {} at {f:.2} Hz",
            k + 1
        );
    }
    assert_eq!(got.len(), SUN_TOOTH_PEAKS.len());

    // Independent check from the kinematics: sun shaft f_s = rpm / 60, ring tooth fault
    // n f_c, sun tooth fault n f_mesh / Z_s; each labelled peak lies within a quarter bin
    // of its combination.
    let kin = Kinematics::of(&g);
    let fs_hz = rpm / 60.0;
    let fstf = 3.0 * kin.mesh_hz(rpm) / f64::from(g.sun.teeth);
    let fring = 3.0 * fs_hz * kin.carrier_per_sun; // a ring tooth meets the 3 planets
    for (name, want) in [
        ("sun tooth fault + sun shaft", fstf + fs_hz),
        ("sun tooth fault x2", 2.0 * fstf),
        ("sun tooth fault - sun shaft", fstf - fs_hz),
        ("sun shaft", fs_hz),
        ("sun shaft x2", 2.0 * fs_hz),
        ("ring tooth fault - sun shaft", (fring - fs_hz).abs()),
        ("sun tooth fault", fstf),
    ] {
        let (f, _) = got
            .iter()
            .find(|(_, l)| l.map(|c| c.name.as_str()) == Some(name))
            .unwrap_or_else(|| panic!("{name} not among the peaks"));
        assert!(
            (f - want).abs() <= 0.25 * df,
            "{name}: peak {f:.3} Hz vs kinematics {want:.3} Hz"
        );
    }
    // Each sun-tooth family label (Feng & Zuo's family with the planets' sum) is a line
    // the rule passes, j f_s' + k f_c with f_s' = f_s - f_c, within a quarter bin.
    let (fsr, fc) = (
        fs_hz * (1.0 - kin.carrier_per_sun),
        fs_hz * kin.carrier_per_sun,
    );
    for (j, k) in [(4i32, -2i32), (5, -1), (5, 2), (6, -3), (6, 3), (7, 1)] {
        let name = format!(
            "sun fault: {j} fs' {} {} fc",
            if k < 0 { '-' } else { '+' },
            k.abs()
        );
        let (f, l) = got
            .iter()
            .find(|(_, l)| l.map(|c| c.name.as_str()) == Some(name.as_str()))
            .unwrap_or_else(|| panic!("{name} not among the peaks"));
        assert_eq!(l.unwrap().present, Some(true), "{name}");
        assert_eq!((k - j).rem_euclid(3), 0, "{name}: the rule for h = 0");
        let want = f64::from(j) * fsr + f64::from(k) * fc;
        assert!(
            (f - want).abs() <= 0.25 * df,
            "{name}: peak {f:.3} Hz vs {want:.3} Hz"
        );
    }
}

#[test]
fn a_housing_mode_shapes_the_spectrum_as_its_transfer_function() {
    // The same run through the ring's mass and through one housing mode: the windowed force
    // is the same, so at every line of the spectrum the ratio of the two is the mode's
    // acceleration per unit force times the ring mass, m_ring w^2 / (m |w_r^2 - w^2 +
    // 2 i zeta w_r w|). The sample rate (about 43 kHz, whole carrier periods, every line on
    // a bin) keeps the first-order hold's interpolation error, about (w h)^2 / 12, below
    // 0.3 % at the three mesh harmonics.
    let g = common::paper();
    let kin = Kinematics::of(&g);
    let rpm = 1500.0;
    let f_c = rpm / 60.0 * kin.carrier_per_sun;
    let mut s = SimulationSettings::new(rpm);
    s.duration = 12.0 / f_c;
    s.sample_rate = (43_000.0 / f_c).ceil() * f_c;
    let mode = simulate::housing::HousingMode {
        frequency_hz: 900.0,
        damping: 0.05,
        mass: 3.0,
    };
    let run = |s: &SimulationSettings| {
        let sim = simulate::simulate(&g, &g.a, s, &|_| {}).unwrap();
        signal::amplitude_spectrum(&sim.acceleration, s.sample_rate, Window::Hann).unwrap()
    };
    let ring = run(&s);
    s.housing = vec![mode];
    let housed = run(&s);
    let df = ring.freq_hz[1];
    let c = frequencies::characteristic(&g, &g.a.mesh_variation.phasing, rpm, 3, 3).unwrap();
    let mut checked = 0;
    for line in c
        .frequencies
        .iter()
        .filter(|x| x.present == Some(true) && x.kind == frequencies::Kind::MeshFamily)
    {
        let bin = (line.hz / df).round() as usize;
        let (w, wr) = (
            std::f64::consts::TAU * line.hz,
            std::f64::consts::TAU * mode.frequency_hz,
        );
        let h = w * w
            / mode.mass
            / ((wr * wr - w * w).powi(2) + (2.0 * mode.damping * wr * w).powi(2)).sqrt();
        let want = g.ring.mass * h;
        let got = housed.amplitude[bin] / ring.amplitude[bin];
        assert!(
            (got - want).abs() < 3e-3 * want,
            "{} at {:.2} Hz: ratio {got} vs {want}",
            line.name,
            line.hz
        );
        checked += 1;
    }
    assert!(checked >= 6, "{checked} lines");
}

#[test]
fn ring_modes_shaped_as_the_window_are_the_housing_mode() {
    // The ring-modes path with one mode whose mesh gain is the Gaussian window about the
    // sensor (times -c) and whose sensor gain is a constant s0 drives the mode with the
    // windowed force times c and reads it times s0: the housing path's mode of effective
    // mass 1 / (c s0), sample by sample, up to the linear interpolation of the gains
    // between 3600 samples a turn (about 1e-6 of the window).
    let g = common::paper();
    let mut s = SimulationSettings::new(1500.0);
    s.duration = 0.2;
    let (c, s0) = (0.5, 2.0 / 3.0);
    let mode = simulate::housing::HousingMode {
        frequency_hz: 900.0,
        damping: 0.05,
        mass: 1.0 / (c * s0),
    };
    let width = s.window_width(&g);
    let samples = 3600;
    let theta = |j: usize| std::f64::consts::TAU * j as f64 / samples as f64;
    let ring = simulate::housing::RingModes {
        source: "a test's window-shaped mode".into(),
        samples,
        modes: vec![simulate::housing::RingMode {
            frequency_hz: mode.frequency_hz,
            damping: mode.damping,
            mesh: (0..samples)
                .map(|j| -c * s.sensor_window.weight(theta(j), width))
                .collect(),
            sensor: vec![s0; samples],
        }],
    };
    let mut housed = s.clone();
    housed.housing = vec![mode];
    let a = simulate::simulate(&g, &g.a, &housed, &|_| {}).unwrap();
    let mut through_ring = s.clone();
    through_ring.ring_modes = Some(std::sync::Arc::new(ring));
    let b = simulate::simulate(&g, &g.a, &through_ring, &|_| {}).unwrap();
    let scale = signal::rms(&a.acceleration);
    assert!(scale > 0.0);
    let worst = a
        .acceleration
        .iter()
        .zip(&b.acceleration)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-4 * scale, "worst {worst} against rms {scale}");
    let path = through_ring.sensor_path(&g);
    assert!(
        path.contains("ring's elastic modes (1 of 1 modes"),
        "{path}"
    );
    // Both paths at once, and ring modes that are not usable, are refused by field.
    let mut both = through_ring.clone();
    both.housing = housed.housing.clone();
    let err = simulate::check(&g, &g.a, &both).unwrap_err().to_string();
    assert!(err.contains("not both"), "{err}");
    let mut bad = through_ring.clone();
    let mut r = (**bad.ring_modes.as_ref().unwrap()).clone();
    r.modes[0].sensor.pop();
    r.modes[0].damping = 1.5;
    bad.ring_modes = Some(std::sync::Arc::new(r));
    let err = simulate::check(&g, &g.a, &bad).unwrap_err().to_string();
    assert!(
        err.contains("housing.modes[0].sensor") && err.contains("housing.modes[0].damping"),
        "{err}"
    );
}

#[test]
fn further_sensors_record_what_a_sensor_there_would() {
    // Each further sensor is the main sensor moved: its series equals a run with the main
    // sensor at its angle. And a sensor's angle only turns each line's phase (planet i's
    // path carries exp(j k (psi_i + 2 pi f_c t - alpha)) at carrier harmonic k), so every
    // line of the spectrum has the same amplitude at every sensor, once the start from
    // rest (heard differently at each sensor) has died out: the spectra are of the last 12
    // carrier periods after 18 (3 s). The stiffness is a smooth Fourier waveform: the
    // integrator samples a rectangular one's switching instants on its step grid, a jitter
    // that differs from planet to planet (tests/sideband_rule.rs).
    let g = common::paper().with_smooth_stiffness();
    let kin = Kinematics::of(&g);
    let rpm = 1500.0;
    let f_c = rpm / 60.0 * kin.carrier_per_sun;
    let mut s = SimulationSettings::new(rpm);
    s.duration = 30.0 / f_c;
    let per_period = (20_000.0 / f_c).ceil();
    s.sample_rate = per_period * f_c;
    let skip = (18.0 * per_period) as usize;
    s.extra_sensor_angles = vec![73f64.to_radians(), 200f64.to_radians()];
    let all = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
    assert_eq!(all.extra_sensors.len(), 2);
    let spectrum_of = |x: &[f64]| {
        signal::amplitude_spectrum(&x[skip..], s.sample_rate, Window::Hann)
            .unwrap()
            .amplitude
    };
    let main = spectrum_of(&all.acceleration);
    let c = frequencies::characteristic(&g, &g.a.mesh_variation.phasing, rpm, 3, 3).unwrap();
    let df = s.sample_rate / (all.acceleration.len() - skip) as f64;
    for (j, &angle) in s.extra_sensor_angles.iter().enumerate() {
        let mut alone = s.clone();
        alone.extra_sensor_angles.clear();
        alone.sensor_angle = angle;
        let one = simulate::simulate(&g, &g.a, &alone, &|_| {}).unwrap();
        let scale = one.acceleration.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in all.extra_sensors[j].iter().zip(&one.acceleration) {
            assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
        }
        let other = spectrum_of(&all.extra_sensors[j]);
        // Lines to 1e-6 of themselves or of the strongest (what is left of the start).
        let strongest = main.iter().fold(0.0f64, |m, v| m.max(*v));
        for line in c
            .frequencies
            .iter()
            .filter(|x| x.present == Some(true) && x.kind == frequencies::Kind::MeshFamily)
        {
            let bin = (line.hz / df).round() as usize;
            assert!(
                (other[bin] - main[bin]).abs() <= 1e-6 * (main[bin] + strongest),
                "{} at sensor {}: {} vs {}",
                line.name,
                j + 2,
                other[bin],
                main[bin]
            );
        }
    }
}

/// Each planet's bearing deflection `(tangential, radial)` at every kept sample of `sim`.
fn bearing_deflections(model: &Model, sim: &simulate::Simulation, planet: usize) -> Vec<[f64; 2]> {
    use epicycle_core::model::Component;
    let coords = sim.coordinates.as_ref().expect("coordinates kept");
    let forms: Vec<Vec<(usize, f64)>> = model
        .bearing_springs()
        .into_iter()
        .find(|(c, _)| *c == Component::PlanetBearing(planet))
        .map(|(_, springs)| springs.into_iter().map(|(_, f)| f).collect())
        .unwrap_or_default();
    assert_eq!(forms.len(), 2);
    let along = |f: &[(usize, f64)], k: usize| f.iter().map(|&(j, w)| w * coords[j][k]).sum();
    (0..sim.time_s.len())
        .map(|k| [along(&forms[0], k), along(&forms[1], k)])
        .collect()
}

/// Closed form of the planet-bearing clearance at rest: without stiffness variation the
/// static load holds, and on equally spaced identical planets each carries its share
/// whatever its bearing. So the mesh deflections and bearing forces are those without
/// clearance, and each planet sits the clearance further along its bearing force
/// (`|d| = |d_lin| + c`, the same direction), and the run stays there. On the paper's gear
/// set and Lin & Parker's with three and four planets.
#[test]
fn bearing_clearance_presses_each_planet_its_clearance_further_and_holds_it_there() {
    for mut g in [
        common::paper(),
        common::lin_parker(3),
        common::lin_parker(4),
    ] {
        g.a.mesh_variation.amplitude = 0.0;
        let model = g.model();
        let mut s = SimulationSettings::new(1500.0);
        s.duration = 0.01;
        s.keep_coordinates = true;
        let linear = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
        for c in [5e-6, 20e-6, 100e-6] {
            s.bearing_clearance = Some(c);
            let sim = simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap();
            let (xl, xc) = (
                linear.coordinates.as_ref().unwrap(),
                sim.coordinates.as_ref().unwrap(),
            );
            let scale = xc.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
            let still = xc
                .iter()
                .flat_map(|x| x.iter().map(move |v| (v - x[0]).abs()))
                .fold(0.0, f64::max);
            assert!(still < 1e-9 * scale, "{}: moved {still:e}", g.name);
            let mesh = |sim: &simulate::Simulation| sim.ring_mesh_force.clone();
            for (a, b) in mesh(&linear).iter().zip(&mesh(&sim)) {
                assert!(
                    (a[0] - b[0]).abs() < 1e-9 * a[0].abs(),
                    "{}: ring mesh force",
                    g.name
                );
            }
            assert!(xl.len() == xc.len());
            for i in 0..g.planet_count() {
                let (dl, dc) = (
                    bearing_deflections(&model, &linear, i)[0],
                    bearing_deflections(&model, &sim, i)[0],
                );
                let (rl, rc) = (dl[0].hypot(dl[1]), dc[0].hypot(dc[1]));
                assert!(
                    (rc - (rl + c)).abs() < 1e-9 * rc,
                    "{} planet {i}: {rc} against {rl} + {c}",
                    g.name
                );
                assert!(
                    (dl[0] * dc[1] - dl[1] * dc[0]).abs() < 1e-9 * rl * rc,
                    "{} planet {i}: turned",
                    g.name
                );
                let b = &sim.bearing_contact[i];
                assert_eq!((b.free_s, b.lift_offs), (0.0, 0), "{}", g.name);
                let k = g.planet_bearing.radial;
                assert_eq!(k, g.planet_bearing.tangential, "isotropic bearings");
                assert!(
                    (b.max_force_n - k * rl).abs() < 1e-9 * k * rl,
                    "{} planet {i}: {} N against {} N",
                    g.name,
                    b.max_force_n,
                    k * rl
                );
            }
        }
    }
}

/// With no torque the planets start free within their clearance, and an unloaded
/// transmission error with contact loss makes them rattle between pin and teeth: an
/// impact-driven motion with no periodic solution to compare against. The integrator must
/// still converge as its step shrinks: over the first 20 ms, the coordinates at 1, 2, 4
/// and 8 steps a sample approach each other, each halving of the step reducing the
/// difference.
#[test]
fn a_rattling_planet_converges_with_the_step() {
    let g = common::paper();
    let mut s = SimulationSettings::new(1000.0);
    s.duration = 0.02;
    s.input_torque = 0.0;
    s.keep_coordinates = true;
    s.contact = Some(epicycle_core::response::nonlinear::Contact { backlash: None });
    s.transmission_error.sun_planet = vec![5e-6];
    s.transmission_error.ring_planet = vec![5e-6];
    s.bearing_clearance = Some(20e-6);
    let runs: Vec<simulate::Simulation> = [1, 2, 4, 8]
        .iter()
        .map(|&steps| {
            s.steps_per_sample = steps;
            simulate::simulate(&g, &g.a, &s, &|_| {}).unwrap()
        })
        .collect();
    let diff = |a: &simulate::Simulation, b: &simulate::Simulation| {
        let (xa, xb) = (
            a.coordinates.as_ref().unwrap(),
            b.coordinates.as_ref().unwrap(),
        );
        xa.iter()
            .zip(xb)
            .flat_map(|(p, q)| p.iter().zip(q).map(|(u, v)| (u - v).abs()))
            .fold(0.0, f64::max)
    };
    let d: Vec<f64> = runs.windows(2).map(|w| diff(&w[0], &w[1])).collect();
    for r in &runs {
        let lifts: usize = r.bearing_contact.iter().map(|b| b.lift_offs).sum();
        let free: f64 = r.bearing_contact.iter().map(|b| b.free_s).sum();
        println!(
            "lift-offs {lifts}, free {free:.5} s, losses {}",
            r.separation.iter().map(|m| m.losses).sum::<usize>()
        );
    }
    let size = runs[3]
        .coordinates
        .as_ref()
        .unwrap()
        .iter()
        .flat_map(|x| x.iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    println!("differences between step counts: {d:?}, of coordinates up to {size:e}");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
}

/// A planet-bearing clearance that is not positive, exceeds the smallest module, or is
/// asked of the torsional model (no planet bearings) is refused, naming the setting.
#[test]
fn a_bad_bearing_clearance_is_refused_with_the_rule() {
    let paper = common::paper();
    let mut torsional = common::paper();
    torsional.a.model = epicycle_core::ModelKind::Torsional;
    for (g, c, rule) in [
        (&paper, -1e-6, "must be positive"),
        (&paper, 0.0, "must be positive"),
        (&paper, f64::NAN, "must be positive"),
        (&paper, 0.1, "at most the smallest module"),
        (&torsional, 20e-6, "no planet bearings"),
    ] {
        let mut s = SimulationSettings::new(1500.0);
        s.bearing_clearance = Some(c);
        let e = simulate::check(g, &g.a, &s).unwrap_err().to_string();
        assert!(
            e.contains("bearing_clearance") && e.contains(rule),
            "{c}: {e}"
        );
    }
}
