//! Simulated signals and their spectra as CSV and WAV, written to any `Write` (the command
//! line streams them to files, so the text is never held in memory whole).

use std::io::{self, Write};

use epicycle_core::signal::{OrderSpectrum, Psd, Spectrogram, Spectrum};
use epicycle_core::simulate::{BearingContact, Simulation};

use super::{csv_field, Provenance};

fn header(kind: &str, p: &Provenance, extra: &str) -> String {
    let mut h = p.csv_header(kind);
    if !extra.is_empty() {
        h.insert_str(h.len() - 1, &format!("; {extra}"));
    }
    h
}

/// Writes the time series as CSV: time, sun speed, acceleration (noisy and clean),
/// ring-planet mesh forces, and the further sensors' accelerations.
pub fn write_signal_csv<W: Write + ?Sized>(
    w: &mut W,
    p: &Provenance,
    sim: &Simulation,
    settings: &str,
) -> io::Result<()> {
    w.write_all(header("simulated signal", p, settings).as_bytes())?;
    let mut cols = vec![
        "time_s".to_string(),
        "sun_rpm".into(),
        "sun_revolutions".into(),
        "acceleration_m_per_s2".into(),
        "acceleration_clean_m_per_s2".into(),
    ];
    cols.extend(
        (0..sim.ring_mesh_force.len()).map(|i| format!("ring_mesh_force_planet_{}_N", i + 1)),
    );
    cols.extend(
        (0..sim.extra_sensors.len()).map(|i| format!("acceleration_sensor_{}_m_per_s2", i + 2)),
    );
    writeln!(w, "{}", cols.join(","))?;
    for i in 0..sim.time_s.len() {
        write!(
            w,
            "{:.8},{:.4},{:.8},{:.6e},{:.6e}",
            sim.time_s[i],
            sim.sun_rpm[i],
            sim.sun_revolutions[i],
            sim.acceleration[i],
            sim.acceleration_clean[i]
        )?;
        for f in &sim.ring_mesh_force {
            write!(w, ",{:.6e}", f[i])?;
        }
        for a in &sim.extra_sensors {
            write!(w, ",{:.6e}", a[i])?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// The largest sample rate a WAV header holds, Hz: its byte rate (4 bytes per sample) is
/// a 32-bit field.
pub const MAX_WAV_SAMPLE_RATE: f64 = (u32::MAX / 4) as f64;

/// The most samples a WAV file holds: its data size is a 32-bit field.
pub const MAX_WAV_SAMPLES: usize = (u32::MAX as usize - 36) / 4;

/// Why a signal of `samples` samples at `sample_rate` cannot be a WAV file, if it cannot:
/// the header holds a whole number of Hz up to [`MAX_WAV_SAMPLE_RATE`] and at most
/// [`MAX_WAV_SAMPLES`] samples.
pub fn wav_problem(sample_rate: f64, samples: usize) -> Option<String> {
    if !(sample_rate.is_finite()
        && sample_rate >= 1.0
        && (sample_rate - sample_rate.round()).abs() <= 1e-9)
    {
        Some(format!(
            "a WAV file needs a whole number of Hz (at least 1), got {sample_rate} Hz"
        ))
    } else if sample_rate.round() > MAX_WAV_SAMPLE_RATE {
        Some(format!(
            "a WAV header holds at most {MAX_WAV_SAMPLE_RATE} Hz, got {sample_rate} Hz"
        ))
    } else if samples > MAX_WAV_SAMPLES {
        Some(format!(
            "a WAV file holds at most {MAX_WAV_SAMPLES} samples, got {samples}"
        ))
    } else {
        None
    }
}

/// Writes a mono 32-bit float WAV of `x` scaled to a peak of 0.9; returns the full scale
/// (the value that maps to 1.0), in the unit of `x`. The mean is removed first, so the
/// static load does not become a DC offset.
///
/// # Errors
/// [`io::ErrorKind::InvalidInput`] when the header cannot hold the rate or the length
/// ([`wav_problem`]), or the error of the writer.
pub fn write_wav_f32<W: Write + ?Sized>(w: &mut W, x: &[f64], sample_rate: f64) -> io::Result<f64> {
    if let Some(why) = wav_problem(sample_rate, x.len()) {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, why));
    }
    // Both fit a u32, checked above.
    let rate = sample_rate.round() as u32;
    let data_len = (x.len() * 4) as u32;
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let peak = x.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
    let full_scale = if peak > 0.0 { peak / 0.9 } else { 1.0 };
    let mut b = Vec::with_capacity(44);
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data_len).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&3u16.to_le_bytes()); // IEEE float
    b.extend_from_slice(&1u16.to_le_bytes()); // mono
    b.extend_from_slice(&rate.to_le_bytes());
    b.extend_from_slice(&(rate * 4).to_le_bytes());
    b.extend_from_slice(&4u16.to_le_bytes());
    b.extend_from_slice(&32u16.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&data_len.to_le_bytes());
    w.write_all(&b)?;
    for v in x {
        w.write_all(&(((v - mean) / full_scale) as f32).to_le_bytes())?;
    }
    Ok(full_scale)
}

/// Writes `x` as a numpy `.npy` file (format 1.0, little-endian float64, shape `(n,)`),
/// in the unit of `x`: what `numpy.load` reads. Written here because the format is a
/// 128-byte-aligned header and the raw values, less code than a crate's interface.
///
/// # Errors
/// The error of the writer.
pub fn write_npy_f64<W: Write + ?Sized>(w: &mut W, x: &[f64]) -> io::Result<()> {
    let dict = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({},), }}",
        x.len()
    );
    // Magic (6 bytes), version (2), header length (2), then the header padded with
    // spaces and ended by a newline so that the data start on a multiple of 64 bytes.
    let unpadded = 10 + dict.len() + 1;
    let header_len = dict.len() + 1 + (64 - unpadded % 64) % 64;
    let mut b = Vec::with_capacity(10 + header_len + 8 * x.len());
    b.extend_from_slice(b"\x93NUMPY\x01\x00");
    b.extend_from_slice(&(header_len as u16).to_le_bytes());
    b.extend_from_slice(dict.as_bytes());
    b.resize(10 + header_len - 1, b' ');
    b.push(b'\n');
    for v in x {
        b.extend_from_slice(&v.to_le_bytes());
    }
    w.write_all(&b)
}

/// Writes an amplitude spectrum as CSV.
pub fn write_spectrum_csv<W: Write + ?Sized>(
    w: &mut W,
    p: &Provenance,
    what: &str,
    s: &Spectrum,
    unit: &str,
) -> io::Result<()> {
    w.write_all(header(what, p, "").as_bytes())?;
    writeln!(w, "freq_hz,amplitude_{unit}")?;
    for (f, a) in s.freq_hz.iter().zip(&s.amplitude) {
        writeln!(w, "{f:.6},{a:.6e}")?;
    }
    Ok(())
}

/// Writes a power spectral density as CSV.
pub fn write_psd_csv<W: Write + ?Sized>(
    w: &mut W,
    p: &Provenance,
    s: &Psd,
    unit: &str,
) -> io::Result<()> {
    w.write_all(header("Welch power spectral density", p, "").as_bytes())?;
    writeln!(w, "freq_hz,psd_{unit}2_per_hz")?;
    for (f, a) in s.freq_hz.iter().zip(&s.psd) {
        writeln!(w, "{f:.6},{a:.6e}")?;
    }
    Ok(())
}

/// Writes an order spectrum as CSV (orders of the sun shaft).
pub fn write_order_csv<W: Write + ?Sized>(
    w: &mut W,
    p: &Provenance,
    s: &OrderSpectrum,
    unit: &str,
) -> io::Result<()> {
    w.write_all(header("order spectrum (orders of the sun shaft)", p, "").as_bytes())?;
    writeln!(w, "order,amplitude_{unit}")?;
    for (f, a) in s.order.iter().zip(&s.amplitude) {
        writeln!(w, "{f:.6},{a:.6e}")?;
    }
    Ok(())
}

/// Writes a spectrogram as CSV in long format.
pub fn write_spectrogram_csv<W: Write + ?Sized>(
    w: &mut W,
    p: &Provenance,
    s: &Spectrogram,
    unit: &str,
) -> io::Result<()> {
    w.write_all(header("spectrogram (Hann)", p, "").as_bytes())?;
    writeln!(w, "time_s,freq_hz,amplitude_{unit}")?;
    for (t, row) in s.time_s.iter().zip(&s.amplitude) {
        for (f, a) in s.freq_hz.iter().zip(row) {
            writeln!(w, "{t:.6},{f:.3},{a:.4e}")?;
        }
    }
    Ok(())
}

/// A labelled peak of a spectrum.
#[derive(Debug, Clone)]
pub struct LabelledPeak {
    /// Frequency, Hz (or order).
    pub at: f64,
    /// Amplitude.
    pub amplitude: f64,
    /// The characteristic frequency it matches, with its value, if any.
    pub label: Option<(String, f64)>,
}

/// The labelled peaks as a table and as CSV.
pub fn peaks_text(peaks: &[LabelledPeak], axis: &str, unit: &str) -> (String, String) {
    let mut t = format!(
        "{:>4}  {:>12}  {:>14}  {}\n",
        "#",
        axis,
        format!("amp ({unit})"),
        "matches"
    );
    let mut c = format!(
        "rank,{},amplitude_{unit},label,label_value\n",
        axis.replace(' ', "_").replace(['(', ')'], "")
    );
    for (i, p) in peaks.iter().enumerate() {
        let (name, value) = match &p.label {
            Some((n, v)) => (format!("{n} ({v:.2})"), format!("{v:.6}")),
            None => ("-".into(), String::new()),
        };
        t.push_str(&format!(
            "{:>4}  {:>12.2}  {:>14.4e}  {}\n",
            i + 1,
            p.at,
            p.amplitude,
            name
        ));
        c.push_str(&format!(
            "{},{:.6},{:.6e},{},{}\n",
            i + 1,
            p.at,
            p.amplitude,
            csv_field(p.label.as_ref().map(|l| l.0.as_str()).unwrap_or("")),
            value
        ));
    }
    (t, c)
}

/// What the planets did in a run with a planet-bearing clearance of `clearance` m, in one
/// line: per planet whether it stayed on its pin or how long it was off it and how often it
/// lifted off, and its largest bearing force (`epicycle simulate`'s printout and the
/// report's simulation).
pub fn bearing_contact_line(clearance: f64, bearings: &[BearingContact]) -> String {
    let each: Vec<String> = bearings
        .iter()
        .map(|b| {
            if b.lift_offs == 0 {
                format!(
                    "{} on its pin throughout, force up to {:.0} N",
                    b.planet, b.max_force_n
                )
            } else {
                format!(
                    "{} off its pin {:.4} s ({} lift-offs), force up to {:.0} N",
                    b.planet, b.free_s, b.lift_offs, b.max_force_n
                )
            }
        })
        .collect();
    format!(
        "planet-bearing clearance {:.1} um: {}",
        clearance * 1e6,
        each.join("; ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wav_header_is_a_float_mono_riff() {
        let mut b = Vec::new();
        let fs = write_wav_f32(&mut b, &[0.0, 1.0, -1.0, 0.5], 51200.0).unwrap();
        assert_eq!(&b[0..4], b"RIFF");
        assert_eq!(&b[8..16], b"WAVEfmt ");
        assert_eq!(u16::from_le_bytes([b[20], b[21]]), 3);
        assert_eq!(u32::from_le_bytes([b[24], b[25], b[26], b[27]]), 51200);
        assert_eq!(b.len(), 44 + 16);
        // Mean 0.125 removed; the peak |-1 - 0.125| = 1.125 maps to -0.9.
        assert!((fs - 1.125 / 0.9).abs() < 1e-12);
        let sample = |k: usize| {
            f64::from(f32::from_le_bytes([
                b[44 + 4 * k],
                b[45 + 4 * k],
                b[46 + 4 * k],
                b[47 + 4 * k],
            ]))
        };
        assert!((sample(2) + 0.9).abs() < 1e-6);
        assert!((sample(0) + 0.125 / fs).abs() < 1e-6);
    }

    #[test]
    fn a_rate_the_header_cannot_hold_is_refused_not_wrapped() {
        let x = [0.0, 1.0];
        // The largest rate: its byte rate is exactly the largest 32-bit multiple of 4.
        let mut b = Vec::new();
        write_wav_f32(&mut b, &x, MAX_WAV_SAMPLE_RATE).unwrap();
        let byte_rate = u32::from_le_bytes([b[28], b[29], b[30], b[31]]);
        assert_eq!(f64::from(byte_rate), 4.0 * MAX_WAV_SAMPLE_RATE);
        for fs in [
            MAX_WAV_SAMPLE_RATE + 1.0,
            4294967296.0,
            1e30,
            f64::INFINITY,
            f64::NAN,
            0.0,
            -51200.0,
            51200.5,
        ] {
            let mut b = Vec::new();
            let e = write_wav_f32(&mut b, &x, fs).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{fs}");
            assert!(b.is_empty(), "nothing written for {fs}");
            assert!(wav_problem(fs, 2).is_some());
        }
        assert!(wav_problem(51200.0, MAX_WAV_SAMPLES + 1)
            .unwrap()
            .contains("at most"));
    }
}
