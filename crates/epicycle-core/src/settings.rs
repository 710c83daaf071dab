//! The settings a gearbox is studied under: the lumped model, the operating speed, the
//! time-varying mesh stiffness and the perturbation analysis.
//!
//! A [`Gearbox`] is the physical system alone (gears, carrier, bearings, supports, meshes'
//! mean stiffness, damping). What an analysis assumes about it sits here, in
//! [`AnalysisSettings`]; the gearbox file keeps both in their sections (`[model]`,
//! `[operating]`, `[mesh_variation]`, `[perturbation]`), and `epicycle-io` reads them into
//! the two values. The module sits above the gearbox, the model and the mesh-stiffness
//! modules and below the analyses that take it.

use serde::Serialize;

use crate::error::{FieldError, InvalidGearbox};
use crate::gearbox::Gearbox;
use crate::model::ModelKind;
pub use crate::operating::Speed;
use crate::stiffness::MeshVariation;

/// How the zeroth-order modal amplitudes `C_k` are chosen (the paper gives none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ZerothOrder {
    /// Every elastic mode carries the same energy, 1 J: `|C_k| = sqrt(2) / omega_k`.
    EqualEnergy,
    /// Every elastic mode has modal amplitude 1 (kg^½ m).
    EqualAmplitude,
}

impl ZerothOrder {
    /// Name in files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            ZerothOrder::EqualEnergy => "equal-energy",
            ZerothOrder::EqualAmplitude => "equal-amplitude",
        }
    }
}

/// Settings of the perturbation analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerturbationSettings {
    /// Zeroth-order modal amplitudes.
    pub zeroth_order: ZerothOrder,
    /// A resonance is realised for a component when its amplitude is at least this
    /// fraction of the component's largest (the paper: 0.8).
    pub threshold: f64,
    /// Points of the frequency-response grid (the paper: 1200).
    pub grid_points: usize,
}

impl Default for PerturbationSettings {
    fn default() -> Self {
        PerturbationSettings {
            zeroth_order: ZerothOrder::EqualEnergy,
            threshold: 0.8,
            grid_points: 1200,
        }
    }
}

impl PerturbationSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut e = Vec::new();
        if !(self.threshold > 0.0 && self.threshold <= 1.0) {
            e.push(FieldError::new(
                "perturbation.threshold",
                format!("{}", self.threshold),
                "must lie in (0, 1]",
            ));
        }
        if !(10..=1_000_000).contains(&self.grid_points) {
            e.push(FieldError::new(
                "perturbation.grid_points",
                self.grid_points.to_string(),
                "must lie in [10, 1000000]",
            ));
        }
        e
    }
}

/// How a gearbox is studied: the model, the operating speed, the mesh variation and the
/// perturbation settings. The default is the paper's: the paper model, no speed, the
/// rectangular waveform with eps = 1e-3 in phase, equal-energy amplitudes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisSettings {
    /// Which lumped model the gearbox is analysed with.
    pub model: ModelKind,
    /// Operating speed of the sun, when known.
    pub speed: Option<Speed>,
    /// Time-varying mesh stiffness settings.
    pub mesh_variation: MeshVariation,
    /// Settings of the perturbation analysis.
    pub perturbation: PerturbationSettings,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            model: ModelKind::Paper,
            speed: None,
            mesh_variation: MeshVariation::default(),
            perturbation: PerturbationSettings::default(),
        }
    }
}

impl AnalysisSettings {
    /// The default settings with another model.
    pub fn with_model(model: ModelKind) -> Self {
        AnalysisSettings {
            model,
            ..AnalysisSettings::default()
        }
    }

    /// Every violation of the settings' rules for gearbox `g`: the operating speed and the
    /// model's needs; then, when `g` and those hold, the mesh variation's rules (they use
    /// the gear geometry) and the perturbation settings'.
    pub fn errors(&self, g: &Gearbox) -> Vec<FieldError> {
        let mut errors = self.speed.map(|s| s.errors()).unwrap_or_default();
        if self.model == ModelKind::Planar && g.carrier.mass.is_none() {
            errors.push(FieldError::new(
                "carrier.mass",
                "missing",
                "the planar model needs the carrier's mass",
            ));
        }
        if errors.is_empty() && g.errors().is_empty() {
            errors.extend(self.mesh_variation.validate(g));
            errors.extend(self.perturbation.validate());
        }
        errors
    }

    /// Checks gearbox `g` and these settings together, every violation at once: the
    /// gearbox's rules ([`Gearbox::validate`]) first, then the settings'.
    pub fn validate(&self, g: &Gearbox) -> Result<(), InvalidGearbox> {
        let mut errors = g.errors();
        errors.extend(self.errors(g));
        if errors.is_empty() {
            Ok(())
        } else {
            Err(InvalidGearbox { errors })
        }
    }
}
