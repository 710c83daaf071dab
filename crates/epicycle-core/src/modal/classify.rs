//! Mode classes.
//!
//! - Planar model (Lin & Parker 1999): *rotational* modes (central members only rotate,
//!   multiplicity 1), *translational* modes (central members only translate, multiplicity
//!   2) and *planet* modes (central members at rest, multiplicity N - 3), for equally
//!   spaced planets. Anything else is *mixed*.
//! - Torsional model: *rotational* (sun or carrier moves) and *planet* (they are at rest).
//! - Paper models: the *low band* of gear rotations and the *high band* of planet-bearing
//!   translations, told apart by where the strain energy is: in the meshes or in the
//!   bearings.
//!
//! A class is decided for a whole group of equal frequencies, because inside a repeated
//! group the solver's basis is arbitrary.

use faer::Mat;
use serde::Serialize;

use crate::model::{Component, EnergyKind, Model, ModelKind};

/// The class of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeClass {
    /// Zero frequency: motion without deformation.
    RigidBody,
    /// Central members rotate, do not translate.
    Rotational,
    /// Central members translate, do not rotate.
    Translational,
    /// Central members at rest; only planets move.
    Planet,
    /// None of the above (e.g. unequally spaced planets).
    Mixed,
    /// Paper models: strain energy mostly in the meshes (gear rotations).
    LowBand,
    /// Paper models: strain energy mostly in the planet bearings (bearing translations).
    HighBand,
}

impl ModeClass {
    /// The name used in outputs (`rigid-body`, `low-band`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ModeClass::RigidBody => "rigid-body",
            ModeClass::Rotational => "rotational",
            ModeClass::Translational => "translational",
            ModeClass::Planet => "planet",
            ModeClass::Mixed => "mixed",
            ModeClass::LowBand => "low-band",
            ModeClass::HighBand => "high-band",
        }
    }
}

/// Fractions below this count as "at rest".
const AT_REST: f64 = 1e-8;

pub(crate) struct Classifier {
    /// Coordinates of central members that translate.
    central_translation: Vec<usize>,
    /// Coordinates of central members that rotate.
    central_rotation: Vec<usize>,
    /// Every coordinate.
    all: Vec<usize>,
    mass: Mat<f64>,
}

impl Classifier {
    pub fn new(model: &Model, mass: &Mat<f64>) -> Self {
        let central =
            |c: Component| matches!(c, Component::Sun | Component::Carrier | Component::Ring);
        let mut central_translation = Vec::new();
        let mut central_rotation = Vec::new();
        for (i, c) in model.coordinates.iter().enumerate() {
            if central(c.body) {
                if c.rotation {
                    central_rotation.push(i);
                } else {
                    central_translation.push(i);
                }
            }
        }
        Classifier {
            central_translation,
            central_rotation,
            all: (0..model.dof()).collect(),
            mass: mass.clone(),
        }
    }

    /// `a_S^T M_SS a_S` over a coordinate set S.
    fn kinetic(&self, a: &[f64], set: &[usize]) -> f64 {
        let mut part = 0.0;
        for &i in set {
            for &j in set {
                part += a[i] * self.mass[(i, j)] * a[j];
            }
        }
        part
    }

    /// Kinetic-energy-like fraction of a coordinate set S over a group of shapes, pooled:
    /// `sum_a a_S^T M_SS a_S / sum_a a^T M a` (for M-normalised shapes, the mean of their
    /// fractions; for the real and imaginary parts of a complex shape, its Hermitian one).
    fn fraction(&self, shapes: &[Vec<f64>], group: &[usize], set: &[usize]) -> f64 {
        let total: f64 = group
            .iter()
            .map(|&a| self.kinetic(&shapes[a], &self.all))
            .sum();
        let part: f64 = group.iter().map(|&a| self.kinetic(&shapes[a], set)).sum();
        if total > 0.0 {
            (part / total).abs()
        } else {
            0.0
        }
    }

    pub fn classify(
        &self,
        shapes: &[Vec<f64>],
        group: &[usize],
        rigid: bool,
        model: &Model,
    ) -> (ModeClass, String) {
        let mult = group.len();
        if rigid {
            return (
                ModeClass::RigidBody,
                format!(
                    "rigid-body motion (multiplicity {mult}): the gearbox turns without deforming"
                ),
            );
        }
        let trans = self.fraction(shapes, group, &self.central_translation);
        let rot = self.fraction(shapes, group, &self.central_rotation);
        let central_at_rest = trans < AT_REST && rot < AT_REST;
        match model.kind {
            ModelKind::Planar => {
                if central_at_rest {
                    (
                        ModeClass::Planet,
                        "planet mode: sun, ring and carrier at rest, planets move".into(),
                    )
                } else if trans < AT_REST {
                    (
                        ModeClass::Rotational,
                        "rotational mode: central members rotate, none translates".into(),
                    )
                } else if rot < AT_REST {
                    (
                        ModeClass::Translational,
                        "translational mode: central members translate, none rotates".into(),
                    )
                } else {
                    (
                        ModeClass::Mixed,
                        "mixed mode: central members both rotate and translate".into(),
                    )
                }
            }
            ModelKind::Torsional => {
                if central_at_rest {
                    (
                        ModeClass::Planet,
                        "planet mode: sun and carrier at rest, planets rotate".into(),
                    )
                } else {
                    (
                        ModeClass::Rotational,
                        "rotational mode: sun, carrier and planets rotate".into(),
                    )
                }
            }
            ModelKind::Paper | ModelKind::PaperConsistent => {
                let bearing = bearing_strain_fraction(model, shapes, group);
                let rest = if central_at_rest {
                    "; sun and carrier at rest"
                } else {
                    ""
                };
                if bearing < 0.5 {
                    (
                        ModeClass::LowBand,
                        format!(
                            "low band: gear rotations, {:.0}% of strain energy in the meshes{rest}",
                            100.0 * (1.0 - bearing)
                        ),
                    )
                } else {
                    (
                        ModeClass::HighBand,
                        format!("high band: planet-bearing translations, {:.0}% of strain energy in the bearings{rest}", 100.0 * bearing),
                    )
                }
            }
        }
    }
}

/// Fraction of the strain energy stored in the planet bearings, pooled over a group of
/// shapes as [`Classifier::fraction`] pools the kinetic one.
fn bearing_strain_fraction(model: &Model, shapes: &[Vec<f64>], group: &[usize]) -> f64 {
    let mut bearing = 0.0;
    let mut total = 0.0;
    for t in model.terms.iter().filter(|t| t.kind == EnergyKind::Strain) {
        let c = t.coefficient.eval(&model.symbols);
        let form = model.numeric_form(t);
        for &a in group {
            let v: f64 = form.iter().map(|&(j, x)| x * shapes[a][j]).sum();
            total += c * v * v;
            if matches!(t.component, Component::PlanetBearing(_)) {
                bearing += c * v * v;
            }
        }
    }
    if total > 0.0 {
        bearing / total
    } else {
        0.0
    }
}
