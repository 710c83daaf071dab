//! Quasi-static load sharing among the planets with planet pin position errors.
//!
//! A pin displaced by `e` (radial `e_r` outward, tangential `e_t` in the sense the carrier
//! angle grows) moves the place the planet's bearing pulls it to: the bearing's energy
//! becomes `1/2 k (c . q - e)^2`, `c` the planet's displacement relative to its pin
//! (the forms of [`crate::model::Translation::centripetal`]), so the error adds the
//! generalized force `k e c`. With the input torque on the sun and the balancing torque on
//! the carrier, the static deflection is solved in the elastic subspace (the rigid-body
//! motion carries no load: a pin error deflects nothing in a rigid turn), and each mesh's
//! load is its stiffness times its deflection.
//!
//! The mesh load factor is `K_gamma = max_i W_i / mean_i W_i` over the planets' sun-planet
//! (and, apart, ring-planet) mesh loads, as ISO 6336-1 defines it. The model is linear:
//! every mesh must stay in contact (a positive load); a mesh pulled into tension is
//! reported, since real teeth would separate there and the result no longer holds.
//!
//! Monte Carlo: each pin's centre falls uniformly in a circle of diameter `tolerance`
//! (a true-position tolerance), independently, from a seeded generator.

use serde::Serialize;

use crate::error::AnalysisError;
use crate::gearbox::Gearbox;
use crate::modal;
use crate::model::{Component, Model, ModelKind};
use crate::simulate::{balanced_torque_load, elastic_deflection};

/// The largest input torque the load-sharing inputs take, N m.
pub const MAX_TORQUE: f64 = 1e9;
/// The largest true-position tolerance the Monte Carlo takes, m.
pub const MAX_TOLERANCE: f64 = 2e-2;
/// The most Monte Carlo samples the inputs take.
pub const MAX_SAMPLES: usize = 1_000_000;

/// One planet's pin position error, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PinError {
    /// Planet index, from 0.
    pub planet: usize,
    /// Radial error, outward positive, m.
    pub radial: f64,
    /// Tangential error, positive in the sense the carrier angle grows, m.
    pub tangential: f64,
}

/// The planets' loads under a torque with pin errors.
#[derive(Debug, Clone, Serialize)]
pub struct LoadSharing {
    /// The model.
    pub model: ModelKind,
    /// Input torque on the sun, N m.
    pub torque: f64,
    /// Sun-planet mesh loads (along the line of action), per planet, N.
    pub sun_planet: Vec<f64>,
    /// Ring-planet mesh loads, per planet, N.
    pub ring_planet: Vec<f64>,
    /// Sun-planet mesh load factor `max / mean`.
    pub k_gamma: f64,
    /// Ring-planet mesh load factor `max / mean`.
    pub k_gamma_ring: f64,
    /// The meshes pulled into tension (their teeth would separate): the linear result
    /// does not hold when this is not empty.
    pub contact_loss: Vec<String>,
}

/// A linear form: `(coordinate, coefficient)`.
type Form = Vec<(usize, f64)>;

/// The static system of a model: its modes, the torque's load and the meshes.
pub struct StaticSystem {
    kind: ModelKind,
    /// The modes (the static deflection is solved on the elastic ones).
    modes: modal::Modes,
    /// Load of a unit sun torque with the balancing carrier torque, sign chosen so that it
    /// presses the teeth together.
    unit_load: Vec<f64>,
    /// Per planet: `(k_r, c_r, k_t, c_t)`.
    pins: Vec<(f64, Form, f64, Form)>,
    /// Per planet: sun-planet and ring-planet `(k, form)`.
    sun_meshes: Vec<(f64, Vec<(usize, f64)>)>,
    ring_meshes: Vec<(f64, Vec<(usize, f64)>)>,
    /// The signs that make each mesh kind's load positive in compression under the
    /// torque (the models' deflection conventions differ).
    signs: (f64, f64),
}

impl StaticSystem {
    /// The static system of `model` (built from `g`): needs planet translations (the
    /// planar or a paper model).
    pub fn new(g: &Gearbox, model: &Model) -> Result<Self, AnalysisError> {
        let planets = model.planets;
        if model
            .translations
            .iter()
            .filter(|t| matches!(t.body, Component::Planet(_)))
            .count()
            != planets
        {
            return Err(AnalysisError::IllConditioned(format!(
                "the {} model has no planet translations, so a pin error has nothing to act on: use the planar or a paper model",
                model.kind
            )));
        }
        let modes = modal::analyse(model)?;
        let mut unit_load = balanced_torque_load(model, &modes);
        let form_of = |c: Component| -> Option<(f64, Vec<(usize, f64)>)> {
            model
                .terms
                .iter()
                .find(|t| t.component == c)
                .map(|t| (t.coefficient.eval(&model.symbols), model.numeric_form(t)))
        };
        let mut sun_meshes = Vec::new();
        let mut ring_meshes = Vec::new();
        for i in 0..planets {
            let missing = || {
                AnalysisError::IllConditioned(format!(
                    "planet {} has no sun-planet or ring-planet mesh term",
                    i + 1
                ))
            };
            sun_meshes.push(form_of(Component::SunPlanetMesh(i)).ok_or_else(missing)?);
            ring_meshes.push(form_of(Component::RingPlanetMesh(i)).ok_or_else(missing)?);
        }
        let pins = model
            .translations
            .iter()
            .filter(|t| matches!(t.body, Component::Planet(_)))
            .map(|t| {
                (
                    g.planet_bearing.radial,
                    model.numeric(&t.centripetal[0]),
                    g.planet_bearing.tangential,
                    model.numeric(&t.centripetal[1]),
                )
            })
            .collect();
        let mut sys = StaticSystem {
            kind: model.kind,
            modes,
            unit_load: unit_load.clone(),
            pins,
            sun_meshes,
            ring_meshes,
            signs: (1.0, 1.0),
        };
        // The sense of the torque that presses the sun-planet teeth together, and the
        // sign of the ring-planet deflection that it makes.
        let x = sys.solve(&unit_load);
        let (s, r) = sys.loads(&x);
        let total: f64 = s.iter().sum();
        if !(total.is_finite() && total != 0.0 && r.iter().all(|v| v.is_finite())) {
            return Err(AnalysisError::IllConditioned(format!(
                "the static mesh loads of a unit torque are not finite or sum to zero (sun-planet {s:?}). {}",
                model.scale_spread()
            )));
        }
        if total < 0.0 {
            unit_load.iter_mut().for_each(|f| *f = -*f);
            sys.unit_load = unit_load;
        }
        let same = (s.iter().sum::<f64>() >= 0.0) == (r.iter().sum::<f64>() >= 0.0);
        sys.signs = (1.0, if same { 1.0 } else { -1.0 });
        Ok(sys)
    }

    /// The static deflection under `load`, in the elastic subspace.
    fn solve(&self, load: &[f64]) -> Vec<f64> {
        elastic_deflection(&self.modes, load)
    }

    /// Sun-planet and ring-planet mesh loads of a deflection, N.
    fn loads(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let w = |(k, form): &(f64, Vec<(usize, f64)>)| {
            k * form.iter().map(|&(j, a)| a * x[j]).sum::<f64>()
        };
        (
            self.sun_meshes
                .iter()
                .map(|m| self.signs.0 * w(m))
                .collect(),
            self.ring_meshes
                .iter()
                .map(|m| self.signs.1 * w(m))
                .collect(),
        )
    }

    /// The loads under `torque` (N m on the sun, its size: the sense is the one that drives
    /// the gearbox) with the pin errors `errors`.
    pub fn solve_with(&self, torque: f64, errors: &[PinError]) -> LoadSharing {
        let mut load: Vec<f64> = self.unit_load.iter().map(|f| torque.abs() * f).collect();
        for e in errors {
            let (kr, cr, kt, ct) = &self.pins[e.planet];
            for &(j, a) in cr {
                load[j] += kr * e.radial * a;
            }
            for &(j, a) in ct {
                load[j] += kt * e.tangential * a;
            }
        }
        let x = self.solve(&load);
        let (sun_planet, ring_planet) = self.loads(&x);
        let factor = |w: &[f64]| {
            let mean = w.iter().sum::<f64>() / w.len() as f64;
            w.iter().cloned().fold(f64::NEG_INFINITY, f64::max) / mean
        };
        let mut contact_loss = Vec::new();
        for (i, (s, r)) in sun_planet.iter().zip(&ring_planet).enumerate() {
            if *s <= 0.0 {
                contact_loss.push(format!("sun-planet mesh {}", i + 1));
            }
            if *r <= 0.0 {
                contact_loss.push(format!("ring-planet mesh {}", i + 1));
            }
        }
        LoadSharing {
            model: self.kind,
            torque: torque.abs(),
            k_gamma: factor(&sun_planet),
            k_gamma_ring: factor(&ring_planet),
            sun_planet,
            ring_planet,
            contact_loss,
        }
    }

    /// Number of planets.
    pub fn planets(&self) -> usize {
        self.pins.len()
    }
}

/// The distribution of the mesh load factor over random pin errors.
#[derive(Debug, Clone, Serialize)]
pub struct LoadFactorDistribution {
    /// True-position tolerance: each pin's centre uniformly in a circle of this diameter, m.
    pub tolerance: f64,
    /// Number of samples.
    pub samples: usize,
    /// The generator's seed.
    pub seed: u64,
    /// Sun-planet `K_gamma` of every sample, ascending.
    pub k_gamma: Vec<f64>,
    /// Mean.
    pub mean: f64,
    /// Median, 95th and 99th percentiles and the largest.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Samples in which a mesh lost contact (their `K_gamma` is that of the linear model).
    pub contact_loss_samples: usize,
}

/// `K_gamma` over `samples` random sets of pin errors within `tolerance` (m), seeded.
pub fn monte_carlo(
    sys: &StaticSystem,
    torque: f64,
    tolerance: f64,
    samples: usize,
    seed: u64,
) -> LoadFactorDistribution {
    let mut rng = crate::simulate::rng::Rng::new(seed);
    let mut k = Vec::with_capacity(samples);
    let mut lost = 0;
    for _ in 0..samples {
        let errors: Vec<PinError> = (0..sys.planets())
            .map(|planet| {
                // Uniform in the disc of radius tolerance / 2.
                let r = 0.5 * tolerance * rng.uniform().sqrt();
                let a = std::f64::consts::TAU * rng.uniform();
                PinError {
                    planet,
                    radial: r * a.cos(),
                    tangential: r * a.sin(),
                }
            })
            .collect();
        let s = sys.solve_with(torque, &errors);
        if !s.contact_loss.is_empty() {
            lost += 1;
        }
        k.push(s.k_gamma);
    }
    k.sort_by(f64::total_cmp);
    let q = |p: f64| -> f64 {
        if k.is_empty() {
            return f64::NAN;
        }
        k[((p * (k.len() - 1) as f64).round() as usize).min(k.len() - 1)]
    };
    LoadFactorDistribution {
        tolerance,
        samples,
        seed,
        mean: k.iter().sum::<f64>() / k.len().max(1) as f64,
        p50: q(0.5),
        p95: q(0.95),
        p99: q(0.99),
        max: k.last().copied().unwrap_or(f64::NAN),
        k_gamma: k,
        contact_loss_samples: lost,
    }
}
