//! Gearboxes shared by the core's integration tests.
#![allow(dead_code)]

use epicycle_core::gearbox::*;
use epicycle_core::{AnalysisSettings, ModelKind};

/// A gearbox with the settings it is studied under, as a gearbox file holds them: the
/// tests change either part through one value. It dereferences to the gearbox, so `&case`
/// passes where a `&Gearbox` is asked for and `case.sun` reads the gearbox's sun; the
/// settings are `case.a`.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The physical gearbox.
    pub g: Gearbox,
    /// Model, speed, mesh variation and perturbation settings.
    pub a: AnalysisSettings,
}

impl Case {
    /// `g` under the default settings with model `model`.
    pub fn new(g: Gearbox, model: ModelKind) -> Case {
        Case {
            g,
            a: AnalysisSettings::with_model(model),
        }
    }

    /// Checks the gearbox and its settings together (every rule a gearbox file obeys;
    /// `Gearbox::validate` checks the gearbox alone).
    pub fn validate(&self) -> Result<(), epicycle_core::InvalidGearbox> {
        self.a.validate(&self.g)
    }

    /// The same with a smooth three-harmonic Fourier mesh stiffness, for the simulated
    /// spectra that the planets' sums are judged on: the integrator samples a rectangular
    /// waveform's switching instants on its step grid, a jitter that differs from planet to
    /// planet and leaves lines the planets would otherwise cancel.
    pub fn with_smooth_stiffness(mut self) -> Case {
        self.a.mesh_variation.waveform = epicycle_core::stiffness::Waveform::Fourier {
            coefficients: vec![(1.0, 0.0), (0.5, 0.2), (0.3, -0.1)],
        };
        self.a.mesh_variation.harmonics = 3;
        self
    }

    /// The lumped model the settings name.
    pub fn model(&self) -> epicycle_core::Model {
        epicycle_core::Model::new(&self.g, self.a.model)
    }
}

impl std::ops::Deref for Case {
    type Target = Gearbox;
    fn deref(&self) -> &Gearbox {
        &self.g
    }
}

impl std::ops::DerefMut for Case {
    fn deref_mut(&mut self) -> &mut Gearbox {
        &mut self.g
    }
}

/// The paper's Table 1 as printed with every mesh in phase: the idealisation the paper
/// implies (its 23/73 teeth on three planets mesh in sequence, the default phasing), under
/// which the tests that reproduce its tongues and the in-phase symmetry were written.
pub fn paper_in_phase() -> Case {
    let mut c = paper();
    c.a.mesh_variation.phasing = epicycle_core::stiffness::Phasing::InPhase;
    c
}

/// The paper's Table 1 as printed (inertias read as kg m^2), with the paper model.
pub fn paper() -> Case {
    Case::new(Gearbox::paper_table1(), ModelKind::Paper)
}

/// The gear sets the planetary rules are checked on: the paper's (Z_s 23, Z_r 73, three
/// planets: sequential phasing) and Lin & Parker's 40 / 140 with three (sequential), four
/// and five planets (Z_s and Z_r multiples of the planet count: in phase by their teeth).
pub fn rule_gear_sets() -> Vec<Case> {
    vec![paper(), lin_parker(3), lin_parker(4), lin_parker(5)]
}

/// Lin & Parker (1999), Table 1, `planets` equally spaced planets (the planar model), on
/// the gear set of `examples/lin_parker_1999_n5.toml` (module 2 mm, Z = 40 / 50 / 140).
pub fn lin_parker(planets: usize) -> Case {
    let module = 2e-3;
    let alpha = 24.6f64.to_radians();
    let pitch = |teeth: u32| module * f64::from(teeth) / 2.0;
    let (r_s, r_p, r_r) = (pitch(40), pitch(50), pitch(140));
    let r_c = r_s + r_p;
    let base = |r: f64| r * alpha.cos();
    let gear = |teeth, r, mass, i_over_r2: f64| Gear {
        teeth,
        pitch_radius: r,
        mass,
        inertia: i_over_r2 * base(r).powi(2),
    };
    let bearing = 1e8;
    let g = Gearbox {
        name: format!("Lin & Parker, {planets} planets"),
        sun: gear(40, r_s, 0.4, 0.39),
        planet: gear(50, r_p, 0.66, 0.61),
        ring: gear(140, r_r, 2.35, 3.00),
        carrier: Carrier {
            radius: r_c,
            mass: Some(5.43),
            inertia: 6.29 * r_c * r_c,
        },
        planet_angles: Gearbox::equally_spaced(planets),
        pressure_angle: alpha,
        tooth: ToothForm::default(),
        sun_planet_mesh: MeshStiffness::direct(5e8),
        ring_planet_mesh: MeshStiffness::direct(5e8),
        planet_bearing: PlanetBearing {
            radial: bearing,
            tangential: bearing,
        },
        bearing_geometry: None,
        gear_geometry: None,
        sun_support: Support {
            translational: bearing,
            torsional: 0.0,
        },
        ring_support: Support {
            translational: bearing,
            torsional: 1e9 * base(r_r).powi(2),
        },
        carrier_support: Support {
            translational: bearing,
            torsional: 0.0,
        },
        damping_ratio: 0.01,
    };
    Case::new(g, ModelKind::Planar)
}

/// The paper model at `eps` and damping `zeta` with its strongest realisable principal
/// tongue of mesh order 1 below 1 kHz: the gearbox, that tongue's mesh frequency (Hz)
/// and its Floquet growth rate (1/s).
pub fn strongest_principal_tongue(eps: f64, zeta: f64) -> (Case, f64, f64) {
    use epicycle_core::perturbation::{self, CombinationKind, Coupling};
    use epicycle_core::stability::ParametricSystem;
    use epicycle_core::Model;
    let mut g = paper_in_phase();
    g.a.mesh_variation.amplitude = eps;
    g.damping_ratio = zeta;
    let model = Model::new(&g, g.a.model);
    let p = perturbation::prepare(&g, &g.a.mesh_variation, &model).unwrap();
    let c = Coupling::new(&p, &model, g.damping_ratio, g.a.perturbation.zeroth_order);
    let r = perturbation::analyse_prepared(&g, &g.a, &model, &p, &c);
    let sys = ParametricSystem::new(&c, p.schedule.clone());
    let x = r
        .resonances
        .iter()
        .filter(|x| {
            x.kind == CombinationKind::Principal
                && x.harmonic == 1
                && x.realisable
                && x.excitation_hz < 1000.0
        })
        .max_by(|a, b| {
            sys.floquet(a.mesh_hz)
                .growth_rate
                .total_cmp(&sys.floquet(b.mesh_hz).growth_rate)
        })
        .unwrap();
    let lambda = sys.floquet(x.mesh_hz).growth_rate;
    (g, x.mesh_hz, lambda)
}

/// The components a diagnosis alarms, each with its summary.
pub fn alarms(d: &epicycle_core::diagnose::Diagnosis) -> Vec<String> {
    d.verdict
        .iter()
        .filter(|v| v.status == "alarm")
        .map(|v| format!("{}: {}", v.component, v.summary))
        .collect()
}
