//! A diagnosis as text, JSON and CSV files.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use epicycle_core::diagnose::Diagnosis;

use super::{csv_field, Provenance};

/// The diagnosis as JSON, with what produced it and the recording's name.
pub fn json(p: &Provenance, source: &str, d: &Diagnosis) -> serde_json::Value {
    serde_json::json!({
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "gearbox": p.gearbox,
        "gearbox_source": p.source,
        "recording": source,
        "diagnosis": d,
    })
}

fn header(p: &Provenance, kind: &str, source: &str) -> String {
    let h = p.csv_header(kind);
    format!("{}; recording: {}\n", h.trim_end(), source)
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6e}")
    } else {
        String::new()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_default()
}

/// The verdict as CSV: one row per piece of evidence.
pub fn verdict_csv(p: &Provenance, source: &str, d: &Diagnosis) -> String {
    let mut s = header(p, "diagnosis verdict", source);
    s.push_str("component,status,evidence,value,threshold,baseline,stands_out\n");
    for v in &d.verdict {
        if v.evidence.is_empty() {
            let _ = writeln!(
                s,
                "{},{},,,,,",
                csv_field(&v.component),
                csv_field(&v.status)
            );
        }
        for e in &v.evidence {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{}",
                csv_field(&v.component),
                csv_field(&v.status),
                csv_field(&e.what),
                num(e.value),
                num(e.threshold),
                opt(e.baseline),
                e.stands_out
            );
        }
    }
    s
}

/// Every family line's level as CSV.
pub fn families_csv(p: &Provenance, source: &str, d: &Diagnosis) -> String {
    let mut s = header(p, "diagnosis family levels", source);
    s.push_str("family,spectrum,family_level_db,line,carrier_order,hz,amplitude,floor,level_db\n");
    for f in &d.families {
        for l in &f.lines {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.6},{:.6},{},{},{:.3}",
                csv_field(&f.family),
                csv_field(&f.spectrum),
                opt(f.level_db),
                csv_field(&l.name),
                l.carrier_order,
                l.hz,
                num(l.amplitude),
                num(l.floor),
                l.db
            );
        }
    }
    s
}

/// The condition indicators of the averages as CSV.
pub fn indicators_csv(p: &Provenance, source: &str, d: &Diagnosis) -> String {
    let mut s = header(p, "diagnosis condition indicators", source);
    s.push_str("average,mesh_order,rms,kurtosis,crest_factor,fm0,fm4,na4,sideband_energy_ratio\n");
    let _ = writeln!(
        s,
        "raw record,,{},{},{},,,,",
        num(d.raw.rms),
        num(d.raw.kurtosis),
        num(d.raw.crest_factor)
    );
    for a in &d.averages {
        let i = &a.indicators;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            csv_field(&a.average),
            a.mesh_order,
            num(i.rms),
            num(i.kurtosis),
            num(i.crest_factor),
            num(i.fm0),
            num(i.fm4),
            num(i.na4),
            num(i.ser)
        );
    }
    s
}

fn write_xy<W: Write + ?Sized>(
    w: &mut W,
    head: &str,
    cols: &str,
    x: &[f64],
    y: &[f64],
) -> io::Result<()> {
    w.write_all(head.as_bytes())?;
    writeln!(w, "{cols}")?;
    for (a, b) in x.iter().zip(y) {
        writeln!(w, "{a:.6},{b:.6e}")?;
    }
    Ok(())
}

/// Writes every file of a diagnosis into `dir` (which exists) and returns their names:
/// `diagnosis.json`, `verdict.csv`, `families.csv`, `indicators.csv`, `spectrum.csv`,
/// `order_spectrum.csv`, `envelope_order_spectrum.csv`, `averages.csv`.
pub fn write_all(
    dir: &Path,
    p: &Provenance,
    source: &str,
    d: &Diagnosis,
) -> io::Result<Vec<String>> {
    let file =
        |name: &str, body: &dyn Fn(&mut dyn Write) -> io::Result<()>| -> io::Result<String> {
            let f = std::fs::File::create(dir.join(name))?;
            let mut w = io::BufWriter::new(f);
            body(&mut w)?;
            w.flush()?;
            Ok(name.to_string())
        };
    let mut out = Vec::new();
    let text = serde_json::to_string_pretty(&json(p, source, d)).map_err(io::Error::other)? + "\n";
    out.push(file("diagnosis.json", &|w| w.write_all(text.as_bytes()))?);
    out.push(file("verdict.csv", &|w| {
        w.write_all(verdict_csv(p, source, d).as_bytes())
    })?);
    out.push(file("families.csv", &|w| {
        w.write_all(families_csv(p, source, d).as_bytes())
    })?);
    out.push(file("indicators.csv", &|w| {
        w.write_all(indicators_csv(p, source, d).as_bytes())
    })?);
    let s = &d.spectra;
    out.push(file("spectrum.csv", &|w| {
        write_xy(
            w,
            &header(p, "diagnosis amplitude spectrum (Hann)", source),
            "frequency_hz,amplitude",
            &s.spectrum.0,
            &s.spectrum.1,
        )
    })?);
    out.push(file("order_spectrum.csv", &|w| {
        write_xy(
            w,
            &header(
                p,
                "diagnosis order spectrum (Hann, per carrier turn)",
                source,
            ),
            "carrier_order,amplitude",
            &s.order.0,
            &s.order.1,
        )
    })?);
    out.push(file("envelope_order_spectrum.csv", &|w| {
        write_xy(
            w,
            &header(
                p,
                &format!(
                    "diagnosis envelope order spectrum (band {:.1} to {:.1} Hz, per carrier turn)",
                    d.envelope_band.low_hz, d.envelope_band.high_hz
                ),
                source,
            ),
            "carrier_order,amplitude",
            &s.envelope_order.0,
            &s.envelope_order.1,
        )
    })?);
    if let Some(av) = &s.averages {
        out.push(file("averages.csv", &|w| {
            w.write_all(
                header(p, "diagnosis synchronous averages (one turn each)", source).as_bytes(),
            )?;
            writeln!(w, "average,sample,mesh_cycle,value")?;
            let m = av.samples_per_mesh as f64;
            let mut all: Vec<(String, &Vec<f64>)> =
                vec![("carrier".into(), &av.carrier), ("sun".into(), &av.sun)];
            for (i, pl) in av.planets.iter().enumerate() {
                all.push((format!("planet {}", i + 1), pl));
            }
            for (name, v) in all {
                for (j, x) in v.iter().enumerate() {
                    writeln!(w, "{},{j},{:.6},{:.6e}", csv_field(&name), j as f64 / m, x)?;
                }
            }
            Ok(())
        })?);
    }
    Ok(out)
}

/// The verdict as a text table, with the speed and the strongest evidence.
pub fn verdict_table(p: &Provenance, source: &str, d: &Diagnosis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Diagnosis of {source}");
    let _ = writeln!(s, "gearbox: {} ({})", p.gearbox, p.source);
    let sp = &d.speed;
    let _ = writeln!(
        s,
        "record: {:.3} s at {} Hz; speed: {}; mesh frequency {:.2} Hz, carrier {:.4} Hz",
        d.duration_s, d.sample_rate, sp.method, sp.mesh_hz, sp.carrier_hz
    );
    let _ = writeln!(
        s,
        "averages: {:.1} carrier turns, {} samples per mesh cycle, planet 1 passes the sensor at carrier angle {:.3} turn, coverage {:.2}; envelope band {:.0} to {:.0} Hz (kurtogram level {}, kurtosis {:.2})",
        d.carrier_turns,
        d.samples_per_mesh,
        d.pass_phase,
        d.coverage,
        d.envelope_band.low_hz,
        d.envelope_band.high_hz,
        d.envelope_band.level,
        d.envelope_band.kurtosis
    );
    if d.baseline {
        let _ = writeln!(s, "compared with the baseline recording");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{:<16} {:<13} evidence", "component", "status");
    for v in &d.verdict {
        let _ = writeln!(s, "{:<16} {:<13} {}", v.component, v.status, v.summary);
        for e in v.evidence.iter().take(4) {
            let _ = writeln!(
                s,
                "{:<30} {}{:>9.2} (threshold {:.2}{}) {}",
                "",
                if e.stands_out { "* " } else { "  " },
                e.value,
                e.threshold,
                e.baseline
                    .map(|b| format!(", baseline {b:.2}"))
                    .unwrap_or_default(),
                e.what
            );
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "family levels above the local noise floor (dB; 6 dB stands out):"
    );
    for f in &d.families {
        let _ = writeln!(
            s,
            "  {:<24} {:<16} {:>8}  ({} lines, {} at least 6 dB, {} on whole carrier orders left out)",
            f.family,
            f.spectrum,
            f.level_db.map(|v| format!("{v:.1}")).unwrap_or_else(|| "-".into()),
            f.lines.len(),
            f.lines_above,
            f.left_out
        );
    }
    s
}
