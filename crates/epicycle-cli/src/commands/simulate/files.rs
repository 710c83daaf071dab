//! The files of a simulation (streamed, never held whole in memory) and the summary it
//! prints.

use std::path::Path;

use anyhow::{Context, Result};
use epicycle_core::simulate::{
    analysis::SignalAnalyses, Simulation, SimulationSettings, SpeedProfile,
};
use epicycle_core::{frequencies, signal, Model};
use epicycle_io::output::{signals, Provenance};
use epicycle_io::Loaded;

use crate::error::InputError;
use crate::options::Quiet;

/// The unit of the acceleration in the files.
const UNIT: &str = "m_per_s2";

/// A finished simulation and its analyses (checked finite), to be written.
pub(super) struct Run<'a> {
    /// The gearbox and where it came from.
    pub(super) loaded: &'a Loaded,
    /// The settings it ran with.
    pub(super) settings: &'a SimulationSettings,
    /// The simulated signal.
    pub(super) sim: &'a Simulation,
    /// Its spectra, envelope, spectrogram and (of a run-up) order spectrum.
    pub(super) analyses: &'a SignalAnalyses,
}

/// Writes one file of `dir` through a buffer; `T` is what the writer returns.
fn write<T>(
    dir: &Path,
    name: &str,
    body: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<T>,
) -> Result<T> {
    use std::io::Write;
    let path = dir.join(name);
    let f =
        std::fs::File::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let out = body(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(out)
}

impl Run<'_> {
    /// Writes the files into `dir` and prints the summary and the `count` strongest peaks.
    pub(super) fn write(&self, dir: &Path, count: usize, quiet: &Quiet) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let g = &self.loaded.gearbox;
        let a = &self.loaded.settings;
        let model = Model::new(g, a.model);
        let p = Provenance::new(&g.name, &self.loaded.source, &model);
        let desc = self.description();
        let (mut files, full_scale) = self.write_signals(dir, &p, &desc)?;
        let (peaks_table, peaks_csv) = match &self.analyses.order {
            Some(ord) => {
                write(dir, "order_spectrum.csv", |w| {
                    signals::write_order_csv(w, &p, ord, UNIT)
                })?;
                files.push("order_spectrum.csv");
                self.order_peaks(ord, count)?
            }
            None => self.spectrum_peaks(count)?,
        };
        write(dir, "peaks.csv", |w| w.write_all(peaks_csv.as_bytes()))?;
        files.push("peaks.csv");
        let summary = self.summary(&model, full_scale, &files)?;
        write(dir, "summary.json", |w| w.write_all(summary.as_bytes()))?;
        files.push("summary.json");
        self.print(&model, &desc, full_scale, &peaks_table);
        quiet.note(format_args!(
            "wrote {} files to {}: {}",
            files.len(),
            dir.display(),
            files.join(", ")
        ));
        Ok(())
    }

    /// One line of the settings: speed, torque, duration, damping, faults, noise.
    fn description(&self) -> String {
        let s = self.settings;
        let faults: Vec<String> = s.faults.iter().map(|f| f.describe()).collect();
        format!(
            "speed {}; torque {} N m; duration {} s at {} Hz; damping {:?} (ratio {}); faults: {}; snr: {}",
            match s.speed {
                SpeedProfile::Constant { sun_rpm } => format!("{sun_rpm:.1} rpm (sun)"),
                SpeedProfile::RunUp { from_rpm, to_rpm } => format!("run-up {from_rpm:.1} to {to_rpm:.1} rpm (sun)"),
            },
            s.input_torque,
            s.duration,
            s.sample_rate,
            s.damping,
            self.loaded.gearbox.damping_ratio,
            if faults.is_empty() { "none".into() } else { faults.join(" + ") },
            s.snr_db.map(|s| format!("{s} dB")).unwrap_or_else(|| "no noise".into())
        )
    }

    /// Writes the signal (CSV, WAV) and its spectra; the files written and the WAV's full
    /// scale.
    fn write_signals(
        &self,
        dir: &Path,
        p: &Provenance,
        desc: &str,
    ) -> Result<(Vec<&'static str>, f64)> {
        let (sim, a) = (self.sim, self.analyses);
        write(dir, "signal.csv", |w| {
            signals::write_signal_csv(w, p, sim, desc)
        })?;
        let full_scale = write(dir, "signal.wav", |w| {
            signals::write_wav_f32(w, &sim.acceleration, self.settings.sample_rate)
        })?;
        write(dir, "spectrum.csv", |w| {
            signals::write_spectrum_csv(w, p, "amplitude spectrum (Hann)", &a.spectrum, UNIT)
        })?;
        write(dir, "welch.csv", |w| {
            signals::write_psd_csv(w, p, &a.welch, UNIT)
        })?;
        write(dir, "envelope_spectrum.csv", |w| {
            signals::write_spectrum_csv(w, p, "envelope spectrum", &a.envelope, UNIT)
        })?;
        write(dir, "spectrogram.csv", |w| {
            signals::write_spectrogram_csv(w, p, &a.spectrogram, UNIT)
        })?;
        let files = vec![
            "signal.csv",
            "signal.wav",
            "spectrum.csv",
            "welch.csv",
            "envelope_spectrum.csv",
            "spectrogram.csv",
        ];
        Ok((files, full_scale))
    }

    /// The strongest peaks of the order spectrum, labelled with the characteristic orders
    /// (frequencies per sun revolution): the table and the CSV.
    fn order_peaks(&self, ord: &signal::OrderSpectrum, count: usize) -> Result<(String, String)> {
        let spectrum = signal::Spectrum {
            freq_hz: ord.order.clone(),
            amplitude: ord.amplitude.clone(),
        };
        let step = ord.order.get(1).copied().unwrap_or(1.0);
        let labelled = self.labelled_peaks(&spectrum, 60.0, count, step, |l| l.order)?;
        Ok(signals::peaks_text(&labelled, "order", UNIT))
    }

    /// The strongest peaks of the amplitude spectrum, labelled with the characteristic
    /// frequencies at the highest speed: the table and the CSV.
    fn spectrum_peaks(&self, count: usize) -> Result<(String, String)> {
        let rpm = self.settings.speed.max_rpm();
        // The refined peak frequencies are within a few hundredths of a bin (Hann).
        let df = self.settings.sample_rate / self.sim.acceleration.len() as f64;
        let labelled = self.labelled_peaks(&self.analyses.spectrum, rpm, count, df, |l| l.hz)?;
        Ok(signals::peaks_text(&labelled, "freq (Hz)", UNIT))
    }

    /// The `count` strongest peaks of `spectrum` (bins of width `step`), each labelled with
    /// the characteristic frequency at sun speed `rpm` it matches, at the value `at` gives.
    fn labelled_peaks(
        &self,
        spectrum: &signal::Spectrum,
        rpm: f64,
        count: usize,
        step: f64,
        at: impl Fn(&frequencies::Characteristic) -> f64,
    ) -> Result<Vec<signals::LabelledPeak>> {
        let c = frequencies::characteristic(
            &self.loaded.gearbox,
            &self.loaded.settings.mesh_variation.phasing,
            rpm,
            10,
            3,
        )
        .map_err(|e| InputError(e.to_string()))?;
        let list = frequencies::for_labelling(&c.frequencies, 5);
        let found = signal::peaks(spectrum, count, 3.0 * step);
        Ok(found
            .iter()
            .map(|pk| signals::LabelledPeak {
                at: pk.freq_hz,
                amplitude: pk.amplitude,
                label: frequencies::label(pk.freq_hz, &list, 0.25 * step)
                    .map(|l| (l.name.clone(), at(l))),
            })
            .collect())
    }

    /// `summary.json`: the settings, the run's numbers and the files.
    fn summary(&self, model: &Model, full_scale: f64, files: &[&str]) -> Result<String> {
        let (g, sim, x) = (&self.loaded.gearbox, self.sim, &self.sim.acceleration);
        let summary = serde_json::json!({
            "epicycle_version": env!("CARGO_PKG_VERSION"),
            "gearbox": g.name,
            "source": self.loaded.source,
            "model": model.kind.name(),
            "settings": self.settings,
            "mesh_variation": self.loaded.settings.mesh_variation,
            "sun_ring_phase": self.loaded.settings.mesh_variation.phasing.sun_ring(&self.loaded.gearbox),
            "damping_ratio": g.damping_ratio,
            "samples": x.len(),
            "integration_step_s": sim.step_s,
            "highest_natural_hz": sim.highest_natural_hz,
            "static_sun_mesh_deflection_m": sim.static_sun_mesh_deflection_m,
            "sensor": self.settings.sensor_path(g),
            "bearing_impacts": sim.impacts_s.len(),
            "wav_full_scale_m_per_s2": full_scale,
            "rms_m_per_s2": signal::rms(x),
            "separation": sim.separation,
            "bearing_contact": sim.bearing_contact,
            "files": files,
        });
        Ok(format!("{}\n", serde_json::to_string_pretty(&summary)?))
    }

    /// Prints what was simulated and the strongest peaks.
    fn print(&self, model: &Model, desc: &str, full_scale: f64, peaks_table: &str) {
        let (g, sim) = (&self.loaded.gearbox, self.sim);
        outln!(
            "epicycle {} - simulated accelerometer signal on the ring housing",
            env!("CARGO_PKG_VERSION")
        );
        outln!(
            "gearbox: {} ({})\nmodel:   {} - {}",
            g.name,
            self.loaded.source,
            model.kind,
            model.kind.description()
        );
        outln!("{desc}");
        outln!("sensor: {}", self.settings.sensor_path(g));
        outln!("{} samples, integration step {:.3e} s; static sun-planet mesh deflection {:.3e} m; WAV full scale {:.4e} m/s^2", sim.acceleration.len(), sim.step_s, sim.static_sun_mesh_deflection_m, full_scale);
        if let Some(c) = self.settings.contact {
            let apart: Vec<String> = sim
                .separation
                .iter()
                .filter(|s| s.losses + s.back_contacts > 0)
                .map(|s| {
                    format!(
                        "{} apart {:.4} s of {:.3} s, {} losses{}",
                        s.mesh,
                        s.separated_s,
                        self.settings.duration,
                        s.losses,
                        if s.back_contacts > 0 {
                            format!(", {} back-flank contacts", s.back_contacts)
                        } else {
                            String::new()
                        }
                    )
                })
                .collect();
            outln!(
                "contact loss{}: {}",
                c.backlash
                    .map(|b| format!(" (backlash {:.1} um)", b * 1e6))
                    .unwrap_or_default(),
                if apart.is_empty() {
                    "every mesh stayed in contact".to_string()
                } else {
                    apart.join("; ")
                }
            );
        }
        if let Some(c) = self.settings.bearing_clearance {
            outln!(
                "{}",
                epicycle_io::output::signals::bearing_contact_line(c, &sim.bearing_contact)
            );
        }
        outln!(
            "\nstrongest peaks ({}):\n{peaks_table}",
            if self.analyses.order.is_some() {
                "order spectrum, orders of the sun shaft"
            } else {
                "amplitude spectrum"
            }
        );
    }
}
