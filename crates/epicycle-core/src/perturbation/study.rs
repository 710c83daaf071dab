//! The resonance analysis as the command-line tool, the report and the Python package run
//! it: the gearbox checked for what the amplitudes need, the analysis and (optionally) its
//! frequency response on a grid, and every number of both checked finite before it leaves.

use super::response::{self, FrequencyResponse};
use super::{analyse_prepared, analyse_prepared_with_more, prepare, Coupling, ResonanceAnalysis};
use crate::error::{AnalysisError, FieldError, InvalidGearbox};
use crate::gearbox::Gearbox;
use crate::geometry::Kinematics;
use crate::model::Model;
use crate::settings::AnalysisSettings;
use crate::stiffness::MeshVariation;

/// The smallest damping ratio the resonance amplitudes take. Undamped, the amplitude at
/// each resonance is infinite; with a ratio `zeta` the amplitude's denominator
/// `omega^2 - nu^2 + 2 i zeta omega nu` keeps about `-log10(eps / zeta)` digits at the
/// peak, so below 1e-6 (ten digits) rounding, not damping, decides the amplitudes and the
/// realised sets built on them.
pub const MIN_DAMPING_RATIO: f64 = 1e-6;

/// The rule of [`MIN_DAMPING_RATIO`], for messages.
pub const DAMPING_RULE: &str = "the resonance amplitudes need a damping ratio of at least 1e-6 (undamped, the amplitude at a resonance is infinite, and below 1e-6 rounding decides it); the stability map takes 0";

/// The highest mesh frequency a response grid may reach, Hz: a sun at 1e6 rpm
/// ([`crate::operating::MAX_SUN_RPM`]) with 10,000 teeth meshes at about 1.7e8 Hz.
pub const MAX_RESPONSE_HZ: f64 = 1e9;

/// The most base harmonics (`mesh_variation.harmonics` times the damaged gear's tooth
/// count) a resonance analysis or a stability map takes. Every base harmonic brings a
/// harmonic of candidates and its coupling blocks, so the work grows with its square for
/// the dense parts; 2000 is, for example, a damaged gear of 400 teeth at the default 5
/// harmonics.
pub const MAX_BASE_HARMONICS: usize = 2000;

/// The error of a damaged gear whose base harmonics exceed [`MAX_BASE_HARMONICS`].
pub fn base_harmonics_error(g: &Gearbox, variation: &MeshVariation) -> Option<FieldError> {
    let q = variation.damage_period(g) as usize;
    let h = variation.harmonics.saturating_mul(q);
    (q > 1 && h > MAX_BASE_HARMONICS).then(|| {
        FieldError::new(
            "mesh_variation.damage",
            format!(
                "a damaged tooth on a gear of {q} teeth with {} harmonics: {h} base harmonics",
                variation.harmonics
            ),
            format!(
                "the resonance analysis and the stability map take at most {MAX_BASE_HARMONICS} base harmonics (harmonics x the damaged gear's teeth); lower mesh_variation.harmonics to at most {}, or analyse the damage on the simulation alone",
                (MAX_BASE_HARMONICS / q).max(1)
            ),
        )
    })
}

/// The frequency-response grid: `points` mesh frequencies evenly spaced up to `max_hz`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ResponseGrid {
    /// Highest mesh frequency, Hz; `None`: 1.1 times the highest realisable resonance
    /// ([`ResonanceAnalysis::response_max_hz`]).
    pub max_hz: Option<f64>,
    /// Number of points; `None`: the gearbox's `perturbation.grid_points`.
    pub points: Option<usize>,
}

/// The errors of the settings the amplitudes need (the damping ratio) and of the grid.
fn errors(g: &Gearbox, s: &AnalysisSettings, grid: Option<ResponseGrid>) -> Vec<FieldError> {
    let mut errors: Vec<FieldError> = base_harmonics_error(g, &s.mesh_variation)
        .into_iter()
        .collect();
    if g.damping_ratio < MIN_DAMPING_RATIO {
        errors.push(FieldError::new(
            "damping_ratio",
            format!("{}", g.damping_ratio),
            DAMPING_RULE,
        ));
    }
    let ResponseGrid { max_hz, points } = grid.unwrap_or_default();
    if let Some(h) = max_hz {
        if !(h > 0.0 && h <= MAX_RESPONSE_HZ) {
            errors.push(FieldError::new(
                "response.max_hz",
                format!("{h} Hz"),
                "must be positive and at most 1e9 Hz",
            ));
        }
    }
    if let Some(p) = points {
        if !(1..=1_000_000).contains(&p) {
            errors.push(FieldError::new(
                "response.points",
                p.to_string(),
                "must be from 1 to 1,000,000",
            ));
        }
    }
    errors
}

/// Runs the resonance analysis of `g` under settings `s` and, when `grid` is given, its
/// frequency response.
///
/// # Errors
/// [`AnalysisError::Invalid`] for a gearbox that breaks its rules, a damping ratio below
/// [`MIN_DAMPING_RATIO`] or a grid out of range (all at once); the modal analysis's errors;
/// [`AnalysisError::IllConditioned`] when a number of either result is not finite.
pub fn resonances(
    g: &Gearbox,
    s: &AnalysisSettings,
    grid: Option<ResponseGrid>,
) -> Result<(ResonanceAnalysis, Option<FrequencyResponse>), AnalysisError> {
    let mut all = match s.validate(g) {
        Ok(()) => Vec::new(),
        Err(e) => e.errors,
    };
    all.extend(errors(g, s, grid));
    if !all.is_empty() {
        return Err(InvalidGearbox { errors: all }.into());
    }
    let model = Model::new(g, s.model);
    let prepared = prepare(g, &s.mesh_variation, &model)?;
    let coupling = Coupling::new(
        &prepared,
        &model,
        g.damping_ratio,
        s.perturbation.zeroth_order,
    );
    let (r, response) = match grid {
        None => (analyse_prepared(g, s, &model, &prepared, &coupling), None),
        Some(grid) => {
            // The grid's amplitudes in the same evaluation as the candidates' (with a
            // damaged tooth, the poles' multipole sum is most of the work, and the grid
            // adds a few targets to it).
            let points = grid.points.unwrap_or(s.perturbation.grid_points);
            let (r, mesh_hz, amplitudes) =
                analyse_prepared_with_more(g, s, &model, &prepared, &coupling, |top| {
                    response::grid_hz(grid.max_hz.unwrap_or(top), points)
                });
            let resp =
                response::from_amplitudes(&coupling, &Kinematics::of(g), mesh_hz, amplitudes);
            (r, Some(resp))
        }
    };
    crate::finite::check("the resonance analysis", &r)?;
    if let Some(resp) = &response {
        crate::finite::check("the frequency response", resp)?;
    }
    Ok((r, response))
}
