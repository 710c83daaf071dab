//! The stability map: Floquet spectral radius and growth rate on a grid of sun speed and
//! `eps`, with the perturbation prediction on the same grid. Grid points are computed in
//! parallel; a callback reports progress (the core prints nothing).

use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::{ParametricSystem, Prediction, SegmentSweep, SweepScratch};
use crate::error::AnalysisError;
use crate::gearbox::Gearbox;
use crate::geometry::Kinematics;
use crate::perturbation::{self, Coupling};
use crate::Model;

/// Floquet and perturbation results on a grid.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityMap {
    /// Model that ran.
    pub model: String,
    /// Waveform of the mesh stiffness variation.
    pub waveform: String,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// Sun speeds, rpm (columns).
    pub sun_rpm: Vec<f64>,
    /// Mesh frequencies at those speeds, Hz.
    pub mesh_hz: Vec<f64>,
    /// `eps` values (rows).
    pub eps: Vec<f64>,
    /// `spectral_radius[row][col]`.
    pub spectral_radius: Vec<Vec<f64>>,
    /// Floquet growth rate `ln(rho) / T`, 1/s.
    pub growth_rate: Vec<Vec<f64>>,
    /// First-order perturbation prediction of the growth rate, 1/s.
    pub perturbation_growth_rate: Vec<Vec<f64>>,
}

impl StabilityMap {
    /// Fraction of grid points where Floquet and perturbation agree on stable/unstable.
    pub fn agreement(&self) -> f64 {
        let mut same = 0usize;
        let mut all = 0usize;
        for (a, b) in self.growth_rate.iter().zip(&self.perturbation_growth_rate) {
            for (x, y) in a.iter().zip(b) {
                all += 1;
                if (*x > 0.0) == (*y > 0.0) {
                    same += 1;
                }
            }
        }
        same as f64 / all.max(1) as f64
    }
}

/// How the map is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapOptions {
    /// Split each row's system into its independent parts
    /// ([`ParametricSystem::split`]) and take the largest of their spectral radii; false
    /// computes the full monodromy at every point (the reference for the split).
    pub split: bool,
}

impl Default for MapOptions {
    fn default() -> Self {
        MapOptions { split: true }
    }
}

/// Computes the map on `speeds x eps_values`; `progress` is called with the number of
/// points done after each point.
pub fn stability_map(
    g: &Gearbox,
    speeds_rpm: &[f64],
    eps_values: &[f64],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<StabilityMap, AnalysisError> {
    stability_map_with(g, speeds_rpm, eps_values, MapOptions::default(), progress)
}

/// One row's Floquet data: the independent parts, each with its sweep when it has one.
struct Row {
    system: ParametricSystem,
    prediction: Prediction,
    parts: Vec<(ParametricSystem, Option<SegmentSweep>)>,
}

/// [`stability_map`] with options.
pub fn stability_map_with(
    g: &Gearbox,
    speeds_rpm: &[f64],
    eps_values: &[f64],
    options: MapOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<StabilityMap, AnalysisError> {
    g.validate()?;
    if let Some(e) = speeds_rpm
        .iter()
        .find_map(|&s| crate::gearbox::speed_error("speed", s))
    {
        return Err(crate::error::InvalidGearbox { errors: vec![e] }.into());
    }
    if let Some(bad) = eps_values
        .iter()
        .find(|e| !(e.is_finite() && (0.0..1.0).contains(*e)))
    {
        return Err(crate::error::InvalidGearbox {
            errors: vec![crate::error::FieldError::new(
                "eps",
                format!("{bad}"),
                "must lie in [0, 1)",
            )],
        }
        .into());
    }
    let model = Model::new(g);
    let prepared = perturbation::prepare(g, &model)?;
    let kin = Kinematics::of(g);
    let mesh_hz: Vec<f64> = speeds_rpm.iter().map(|&r| kin.mesh_hz(r)).collect();
    // Rows in parallel: each sets up its coupling, prediction, parts and sweeps.
    let rows: Vec<Row> = eps_values
        .par_iter()
        .map(|&eps| {
            let mut gi = g.clone();
            gi.mesh_variation.amplitude = eps;
            let mut p = prepared.clone();
            p.schedule = gi.mesh_variation.schedule(&gi);
            let coupling = Coupling::new(&p, &model, g.damping_ratio, g.perturbation.zeroth_order);
            let mut system = ParametricSystem::new(&coupling, p.schedule.clone());
            // The modes are those of the file's mean stiffness: keep its reference means.
            system.reference = (0..prepared.schedule.meshes.len())
                .map(|m| prepared.schedule.mean(m))
                .collect();
            let parts = if options.split {
                system.split().into_iter().map(|part| part.system).collect()
            } else {
                vec![system.clone()]
            };
            let parts = parts
                .into_iter()
                .map(|s| {
                    let sweep = s.segment_sweep();
                    (s, sweep)
                })
                .collect();
            let prediction = system.relevant_combinations(&Prediction::new(&coupling));
            Row {
                system,
                prediction,
                parts,
            }
        })
        .collect();
    let done = AtomicUsize::new(0);
    let cols = mesh_hz.len();
    let results: Vec<(f64, f64, f64)> = (0..rows.len() * cols)
        .into_par_iter()
        .map_init(SweepScratch::default, |scratch, k| {
            let (r, c) = (k / cols, k % cols);
            let row = &rows[r];
            let rho = row
                .parts
                .iter()
                .map(|(part, sweep)| match sweep {
                    Some(s) => part.spectral_radius_swept(s, mesh_hz[c], scratch),
                    None => part.floquet(mesh_hz[c]).spectral_radius,
                })
                // The largest, and NaN if any part failed.
                .fold(0.0, |a: f64, b: f64| {
                    if a.is_nan() || b.is_nan() {
                        f64::NAN
                    } else {
                        a.max(b)
                    }
                });
            let f = row.system.floquet_from_radius(rho, mesh_hz[c]);
            let pg = row.system.perturbation_growth(mesh_hz[c], &row.prediction);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            (f.spectral_radius, f.growth_rate, pg)
        })
        .collect();
    let grid = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<Vec<f64>> {
        results
            .chunks(cols)
            .map(|row| row.iter().map(pick).collect())
            .collect()
    };
    Ok(StabilityMap {
        model: model.kind.name().into(),
        waveform: g.mesh_variation.waveform.name().into(),
        damping_ratio: g.damping_ratio,
        sun_rpm: speeds_rpm.to_vec(),
        mesh_hz,
        eps: eps_values.to_vec(),
        spectral_radius: grid(|x| x.0),
        growth_rate: grid(|x| x.1),
        perturbation_growth_rate: grid(|x| x.2),
    })
}
