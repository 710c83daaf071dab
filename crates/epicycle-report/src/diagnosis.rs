//! The figures of a diagnosis ([`epicycle_core::diagnose`]): the order and envelope-order
//! spectra with the predicted families marked, the synchronous averages, the kurtogram.

use epicycle_core::diagnose::families::FAMILY_DB;
use epicycle_core::diagnose::Diagnosis;

use crate::plot::{Heatmap, Label, Mark, Plot, Series, XyPlot};

/// At most this many points per spectrum curve (block maxima, so no line is lost).
const POINTS: usize = 4000;

/// `(x, y)` from `x` and `y` in `[x0, x1]`, thinned to at most [`POINTS`] by block maxima.
fn thinned(x: &[f64], y: &[f64], x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let idx: Vec<usize> = (0..x.len().min(y.len()))
        .filter(|&i| x[i] >= x0 && x[i] <= x1 && y[i] > 0.0 && y[i].is_finite())
        .collect();
    let block = idx.len().div_ceil(POINTS).max(1);
    idx.chunks(block)
        .map(|c| {
            let &best = c
                .iter()
                .max_by(|a, b| y[**a].total_cmp(&y[**b]))
                .unwrap_or(&c[0]);
            (x[best], y[best])
        })
        .collect()
}

/// The named figures of `d`: `order_spectrum`, `envelope_order_spectrum`, `averages`,
/// `kurtogram` (those whose data the diagnosis holds).
pub fn figures(d: &Diagnosis) -> Vec<(String, Plot)> {
    let mut out = Vec::new();
    let s = &d.spectra;
    let zr = d
        .averages
        .iter()
        .find(|a| a.average == "carrier")
        .map(|a| a.mesh_order as f64)
        .unwrap_or(1.0);
    let harmonics = d
        .families
        .iter()
        .find(|f| f.family == "mesh")
        .map(|f| {
            f.lines
                .iter()
                .map(|l| (l.carrier_order / zr).round())
                .fold(1.0, f64::max)
        })
        .unwrap_or(3.0);
    let marks = |spectrum: &str, x1: f64| -> Vec<Series> {
        let mut v = Vec::new();
        for (k, f) in d
            .families
            .iter()
            .filter(|f| f.spectrum == spectrum)
            .enumerate()
        {
            let pts: Vec<(f64, f64)> = f
                .lines
                .iter()
                .filter(|l| l.db >= FAMILY_DB && l.carrier_order <= x1 && l.amplitude > 0.0)
                .map(|l| (l.carrier_order, l.amplitude))
                .collect();
            if !pts.is_empty() {
                v.push(Series {
                    name: format!("{} ({} lines >= {FAMILY_DB} dB)", f.family, pts.len()),
                    points: pts,
                    colour: 1 + k % 9,
                    mark: if f.family == "mesh" {
                        Mark::Dot
                    } else {
                        Mark::Cross
                    },
                });
            }
        }
        v
    };
    // A spectrum over carrier orders up to `x1`, log amplitude, with its families' marks.
    let spectrum_plot =
        |spectrum: &str, data: &(Vec<f64>, Vec<f64>), x1: f64, title: String, y: &str| {
            let mut series = vec![Series {
                name: format!("{spectrum} spectrum"),
                points: thinned(&data.0, &data.1, 0.0, x1),
                colour: 0,
                mark: Mark::Line,
            }];
            series.extend(marks(spectrum, x1));
            let mut p = XyPlot::linear(title, "carrier order", y, series);
            p.log_y = true;
            Plot::Xy(p)
        };
    if !s.order.0.is_empty() {
        let title = format!(
            "Order spectrum per carrier turn ({:.1} carrier turns, sun {:.0} rpm mean)",
            d.carrier_turns, d.speed.sun_rpm_mean
        );
        let x1 = (harmonics + 0.5) * zr;
        out.push((
            "order_spectrum".to_string(),
            spectrum_plot("order", &s.order, x1, title, "amplitude"),
        ));
    }
    if !s.envelope_order.0.is_empty() {
        let top = d
            .families
            .iter()
            .filter(|f| f.spectrum == "envelope order")
            .flat_map(|f| f.lines.iter().map(|l| l.carrier_order))
            .fold(10.0, f64::max)
            .min(zr);
        let title = format!(
            "Envelope order spectrum, band {:.0} to {:.0} Hz (fast kurtogram)",
            d.envelope_band.low_hz, d.envelope_band.high_hz
        );
        out.push((
            "envelope_order_spectrum".to_string(),
            spectrum_plot(
                "envelope order",
                &s.envelope_order,
                1.05 * top,
                title,
                "envelope amplitude",
            ),
        ));
    }
    if let Some(av) = &s.averages {
        let m = av.samples_per_mesh as f64;
        let mut all: Vec<(String, &Vec<f64>)> = vec![("sun".into(), &av.sun)];
        for (i, pl) in av.planets.iter().enumerate() {
            all.push((format!("planet {}", i + 1), pl));
        }
        all.push(("carrier (ring)".into(), &av.carrier));
        // Each average offset below the one before, on a common scale.
        let span = all
            .iter()
            .flat_map(|(_, v)| v.iter())
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let mut series = Vec::new();
        let mut labels = Vec::new();
        for (k, (name, v)) in all.iter().enumerate() {
            let off = -(k as f64) * 2.2 * span;
            series.push(Series {
                name: name.clone(),
                points: v
                    .iter()
                    .enumerate()
                    .map(|(j, x)| (j as f64 / m, x + off))
                    .collect(),
                colour: k % 10,
                mark: Mark::Line,
            });
            labels.push(Label {
                at: (0.0, off + span),
                text: name.clone(),
            });
        }
        let mut p = XyPlot::linear(
            "Synchronous averages (one turn each; sun and planets by planet separation)",
            "mesh cycles",
            "signal (offset per average)",
            series,
        );
        p.labels = labels;
        out.push(("averages".to_string(), Plot::Xy(p)));
    }
    if let Some(k) = &s.kurtogram {
        let cols = k.levels.iter().map(|l| l.bands).max().unwrap_or(1);
        let nyq = 0.5 * k.fs;
        let x: Vec<f64> = (0..cols)
            .map(|i| (i as f64 + 0.5) * nyq / cols as f64)
            .collect();
        let y: Vec<f64> = (0..k.levels.len()).map(|i| i as f64).collect();
        let values: Vec<Vec<f64>> = k
            .levels
            .iter()
            .map(|l| {
                (0..cols)
                    .map(|i| {
                        let b = (i * l.bands / cols).min(l.bands - 1);
                        l.kurtosis[b].max(1e-6)
                    })
                    .collect()
            })
            .collect();
        let marks = k
            .levels
            .iter()
            .map(|l| {
                (0..cols)
                    .map(|i| {
                        let f = (i as f64 + 0.5) * nyq / cols as f64;
                        l.level == k.best.level && f >= k.best.low_hz && f <= k.best.high_hz
                    })
                    .collect()
            })
            .collect();
        out.push((
            "kurtogram".to_string(),
            Plot::Heat(Heatmap {
                title: format!(
                    "Fast kurtogram: best band {:.0} to {:.0} Hz, kurtosis {:.2} (rows: levels {})",
                    k.best.low_hz,
                    k.best.high_hz,
                    k.best.kurtosis,
                    k.levels
                        .iter()
                        .map(|l| format!("{:.1}", l.level))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                x_label: "frequency, Hz".into(),
                y_label: "level (row)".into(),
                x,
                y,
                values,
                marks,
                value_label: "spectral kurtosis".into(),
            }),
        ));
    }
    out
}
