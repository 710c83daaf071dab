//! Lumped-parameter models as lists of energy terms.
//!
//! Every model is a list of kinetic and strain energy terms, each one half of a
//! coefficient times the square of a linear form in the coordinates:
//! `T = 1/2 sum m (a . q')^2`, `U = 1/2 sum k (e . q)^2`. Lagrange's equations of such
//! energies are `M q'' + K q = 0` with `M = sum m a a^T` and `K = sum k e e^T`; the one
//! generic [`assembly`] builds them, exact and symmetric by construction. A new model is a
//! new list of terms ([`paper`], [`planar`], [`torsional`]), not a new solver.

pub mod assembly;
pub mod equations;
pub mod paper;
pub mod planar;
pub mod torsional;

use serde::Serialize;

use crate::gearbox::Gearbox;
use crate::symbolic::{Monomial, Symbols};

pub use assembly::{Matrices, RotatingMatrices};

/// The lumped models epicycle offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The paper's model, eqs. (1) and (5), typos corrected: 2 + 3n DOF
    /// `[phi, psi, (theta_i, x_i, y_i)]`, pitch radii on the rotations.
    Paper,
    /// The paper's coordinates with base radii `r cos(alpha)` on the gear rotations, so the
    /// rigid-body mode has the kinematic ratio `phi/psi = 2 r_c / r_s`.
    PaperConsistent,
    /// Lin & Parker (1999): sun, ring and carrier translate and rotate, planets translate
    /// radially and tangentially and rotate: 3(N + 3) DOF.
    Planar,
    /// Rotations only (sun, carrier, planets), base radii: 2 + n DOF.
    Torsional,
}

impl ModelKind {
    /// All models, in the order documented.
    pub const ALL: [ModelKind; 4] = [
        ModelKind::Paper,
        ModelKind::PaperConsistent,
        ModelKind::Planar,
        ModelKind::Torsional,
    ];

    /// The name used in files and outputs (`paper`, `paper-consistent`, `planar`, `torsional`).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Paper => "paper",
            ModelKind::PaperConsistent => "paper-consistent",
            ModelKind::Planar => "planar",
            ModelKind::Torsional => "torsional",
        }
    }

    /// Parses a model name.
    pub fn from_name(name: &str) -> Option<ModelKind> {
        ModelKind::ALL.into_iter().find(|m| m.name() == name)
    }

    /// One-line description for outputs.
    pub fn description(self) -> &'static str {
        match self {
            ModelKind::Paper => "the paper's eqs. (1) and (5), typos corrected (pitch radii on rotations, ring fixed)",
            ModelKind::PaperConsistent => "the paper's coordinates with base radii on the rotations (kinematically consistent, ring fixed)",
            ModelKind::Planar => "Lin & Parker (1999) planar model: translations and rotations of every body",
            ModelKind::Torsional => "rotations of sun, carrier and planets only (base radii, ring fixed, rigid planet bearings)",
        }
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A part of the gearbox that owns kinetic or strain energy. Planets, bearings and
/// meshes are numbered from 0 in code and from 1 in outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// The sun gear (kinetic).
    Sun,
    /// The carrier (kinetic).
    Carrier,
    /// The ring gear (kinetic; planar model only).
    Ring,
    /// Planet i (kinetic: rotation and translation of its centre).
    Planet(usize),
    /// The bearing of planet i (strain).
    PlanetBearing(usize),
    /// The mesh of the sun with planet i (strain).
    SunPlanetMesh(usize),
    /// The mesh of the ring with planet i (strain).
    RingPlanetMesh(usize),
    /// The sun's support: bearing and torsional spring (strain; planar model).
    SunSupport,
    /// The ring's support (strain; planar model).
    RingSupport,
    /// The carrier's support (strain; planar model).
    CarrierSupport,
}

impl Component {
    /// Name for outputs, planets numbered from 1 (`planet 2`, `sun-planet mesh 1`).
    pub fn label(self) -> String {
        match self {
            Component::Sun => "sun".into(),
            Component::Carrier => "carrier".into(),
            Component::Ring => "ring".into(),
            Component::Planet(i) => format!("planet {}", i + 1),
            Component::PlanetBearing(i) => format!("planet bearing {}", i + 1),
            Component::SunPlanetMesh(i) => format!("sun-planet mesh {}", i + 1),
            Component::RingPlanetMesh(i) => format!("ring-planet mesh {}", i + 1),
            Component::SunSupport => "sun support".into(),
            Component::RingSupport => "ring support".into(),
            Component::CarrierSupport => "carrier support".into(),
        }
    }

    /// A key without spaces for JSON and CSV (`planet_bearing_2`).
    pub fn key(self) -> String {
        self.label().replace([' ', '-'], "_")
    }

    /// True for the sun-planet and ring-planet meshes, the terms whose stiffness varies.
    pub fn is_mesh(self) -> bool {
        matches!(
            self,
            Component::SunPlanetMesh(_) | Component::RingPlanetMesh(_)
        )
    }
}

/// Whether a coordinate is an angle or a length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CoordinateKind {
    /// An angle, rad.
    Angle,
    /// A displacement, m (in the planar model also the rotation coordinates `u = r theta`).
    Length,
}

/// One generalized coordinate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coordinate {
    /// Plain-text name (`phi`, `x_1`).
    pub name: String,
    /// LaTeX name (`\phi`, `x_{1}`).
    pub latex: String,
    /// Angle or length.
    pub kind: CoordinateKind,
    /// The body it belongs to ([`Component::Sun`], [`Component::Planet`], ...).
    pub body: Component,
    /// True for the rotation of a body (including the planar model's `u`).
    pub rotation: bool,
    /// For display of a body's motion: the radius that turns the coordinate into a
    /// displacement, m (`r_s` for `phi`; 1 for lengths).
    pub radius: f64,
}

impl Coordinate {
    /// Unit of the coordinate (`rad` or `m`).
    pub fn unit(&self) -> &'static str {
        match self.kind {
            CoordinateKind::Angle => "rad",
            CoordinateKind::Length => "m",
        }
    }
}

/// Kinetic or strain energy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyKind {
    /// `1/2 m (a . q')^2`.
    Kinetic,
    /// `1/2 k (e . q)^2`.
    Strain,
}

/// One energy term: `1/2 coefficient (sum_j form_j q_j)^2`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyTerm {
    /// Kinetic or strain.
    pub kind: EnergyKind,
    /// The mass, inertia or stiffness in front of the square.
    pub coefficient: Monomial,
    /// The linear form: `(coordinate index, coefficient)`.
    pub form: Vec<(usize, Monomial)>,
    /// The part of the gearbox that owns the energy.
    pub component: Component,
    /// A short description (`sun-planet mesh deflection d_sp,1`).
    pub label: String,
}

/// A lumped model: coordinates, parameters and energy terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Model {
    /// Which model this is.
    pub kind: ModelKind,
    /// Generalized coordinates, in order.
    pub coordinates: Vec<Coordinate>,
    /// Parameters the coefficients are written in.
    pub symbols: Symbols,
    /// Kinetic and strain energy terms.
    pub terms: Vec<EnergyTerm>,
    /// Displacement of every coordinate under a unit rigid rotation (1 rad) of the whole
    /// gearbox about the shaft axis: the influence vector of the participation factors.
    pub axis_rotation: Vec<f64>,
    /// Number of planets.
    pub planets: usize,
    /// The bodies that translate in the plane, in the carrier's frame: what a turning
    /// carrier acts on ([`crate::modal::rotating`]). Empty for the torsional model.
    pub translations: Vec<Translation>,
}

/// A body's in-plane translation, as the rotating carrier frame sees it.
///
/// `radial` and `tangential` are the linear forms of the body centre's displacement in that
/// frame, absolute (not relative to the carrier), along two axes that are right-handed about
/// the shaft (the tangential axis is the radial one turned by +90 deg, the sense in which
/// the carrier angle grows); for a central body they are its `x` and `y`. Carrier rotation
/// `Omega` adds the Coriolis force `2 m Omega (a_t a_r^T - a_r a_t^T) q'` from them.
///
/// `centripetal` are the forms the centripetal softening `-m Omega^2` acts on: the same as
/// the absolute ones for a central body; for a planet, its displacement relative to its
/// pin on the carrier (its bearing's deflection). The planet's centrifugal load is carried
/// by its bearing, and a rigid turn of the whole gearbox deflects no bearing, so it stays a
/// zero-frequency motion at every speed (on absolute planet coordinates it would not).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Translation {
    /// The body.
    pub body: Component,
    /// Its mass.
    pub mass: Monomial,
    /// Radial (central body: `x`) displacement, absolute.
    pub radial: Vec<(usize, Monomial)>,
    /// Tangential (central body: `y`) displacement, absolute.
    pub tangential: Vec<(usize, Monomial)>,
    /// Radial and tangential forms of the centripetal term.
    pub centripetal: [Vec<(usize, Monomial)>; 2],
}

impl Translation {
    /// A central body's translation `(x, y)` at coordinates `(x, x + 1)`.
    pub(crate) fn central(body: Component, mass: Monomial, x: usize) -> Self {
        let one = || vec![(x, Monomial::number(1.0))];
        let other = || vec![(x + 1, Monomial::number(1.0))];
        Translation {
            body,
            mass,
            radial: one(),
            tangential: other(),
            centripetal: [one(), other()],
        }
    }
}

impl Model {
    /// Builds the lumped model `kind` of a gearbox.
    pub fn new(gearbox: &Gearbox, kind: ModelKind) -> Model {
        match kind {
            ModelKind::Paper => paper::build(gearbox, false),
            ModelKind::PaperConsistent => paper::build(gearbox, true),
            ModelKind::Planar => planar::build(gearbox),
            ModelKind::Torsional => torsional::build(gearbox),
        }
    }

    /// The name of coordinate `i` (`"?"` past the last), for messages.
    pub fn coordinate_name(&self, i: usize) -> &str {
        self.coordinates.get(i).map_or("?", |c| c.name.as_str())
    }

    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.coordinates.len()
    }

    /// M, K0 and the mesh part Kv of K0.
    pub fn matrices(&self) -> Matrices {
        assembly::assemble(self)
    }

    /// The gyroscopic and centripetal matrices of a turning carrier, per unit speed.
    pub fn rotating_matrices(&self) -> RotatingMatrices {
        assembly::assemble_rotating(self)
    }

    /// [`Model::matrices`], refused as [`crate::error::AnalysisError::IllConditioned`] when
    /// an entry overflows (values valid one by one whose sum or product exceeds double
    /// precision), naming the matrix, the coordinates and the extreme energy terms.
    pub fn checked_matrices(&self) -> Result<Matrices, crate::error::AnalysisError> {
        let m = self.matrices();
        for (name, a) in [
            ("mass", &m.mass),
            ("stiffness", &m.stiffness),
            ("mesh stiffness", &m.mesh_stiffness),
        ] {
            for j in 0..a.ncols() {
                for i in 0..a.nrows() {
                    let v = a[(i, j)];
                    if !v.is_finite() {
                        return Err(crate::error::AnalysisError::IllConditioned(format!(
                            "the {name} matrix's entry ({}, {}) is {v}: the values overflow double precision. {}",
                            self.coordinate_name(i),
                            self.coordinate_name(j),
                            self.scale_spread()
                        )));
                    }
                }
            }
        }
        Ok(m)
    }

    /// Where the extreme energy coefficients lie, for the ill-conditioning message: each term's
    /// coefficient per unit displacement (`c sum_j (a_j / r_j)^2`, rotations referred to their
    /// radius), the smallest and largest of the kinetic terms (kg) and of the strain terms (N/m).
    pub(crate) fn scale_spread(&self) -> String {
        let extremes = |kind: EnergyKind| {
            let mut lo: Option<(f64, &str)> = None;
            let mut hi: Option<(f64, &str)> = None;
            for t in self.terms.iter().filter(|t| t.kind == kind) {
                let c = t.coefficient.eval(&self.symbols);
                let weight: f64 = self
                    .numeric_form(t)
                    .iter()
                    .map(|&(j, a)| (a / self.coordinates[j].radius).powi(2))
                    .sum();
                // An overflowing coefficient is the extreme one: keep it as inf.
                let v = c * weight;
                if v.is_nan() || v <= 0.0 {
                    continue;
                }
                if lo.is_none_or(|(x, _)| v < x) {
                    lo = Some((v, &t.label));
                }
                if hi.is_none_or(|(x, _)| v > x) {
                    hi = Some((v, &t.label));
                }
            }
            match (lo, hi) {
                (Some((l, a)), Some((h, b))) => {
                    format!(
                        "from {l:.3e} ({a}) to {h:.3e} ({b}), a ratio of {:.1e}",
                        h / l
                    )
                }
                _ => "with no positive finite value".into(),
            }
        };
        format!(
            "Per unit displacement the kinetic terms range {} kg and the strain terms {} N/m; values this far apart or this extreme leave double precision no digits for the modes: check the gearbox's masses, inertias and stiffnesses",
            extremes(EnergyKind::Kinetic),
            extremes(EnergyKind::Strain)
        )
    }

    /// The numerical linear form of a term.
    pub fn numeric_form(&self, term: &EnergyTerm) -> Vec<(usize, f64)> {
        self.numeric(&term.form)
    }

    /// Each bearing's translational springs, grouped by its component in term order: per
    /// spring its stiffness (N/m) and its deflection as a linear form of the coordinates.
    /// The strain terms that are not meshes, less the torsional springs (forms on rotations
    /// only, which carry a torque rather than a bearing force).
    #[allow(clippy::type_complexity)]
    pub fn bearing_springs(&self) -> Vec<(Component, Vec<(f64, Vec<(usize, f64)>)>)> {
        let mut bearings: Vec<(Component, Vec<(f64, Vec<(usize, f64)>)>)> = Vec::new();
        for t in &self.terms {
            if t.kind != EnergyKind::Strain || t.component.is_mesh() {
                continue;
            }
            let form = self.numeric_form(t);
            if form.iter().all(|&(i, _)| self.coordinates[i].rotation) {
                continue;
            }
            let k = t.coefficient.eval(&self.symbols);
            match bearings.iter_mut().find(|(c, _)| *c == t.component) {
                Some((_, springs)) => springs.push((k, form)),
                None => bearings.push((t.component, vec![(k, form)])),
            }
        }
        bearings
    }

    /// A linear form's numbers.
    pub fn numeric(&self, form: &[(usize, Monomial)]) -> Vec<(usize, f64)> {
        form.iter()
            .map(|(j, c)| (*j, c.eval(&self.symbols)))
            .collect()
    }

    /// The number of rigid-body modes the model has by its structure: the dimension of the
    /// null space of `K = sum k e e^T`, which for positive coefficients is the nullity of the
    /// matrix whose rows are the strain terms' linear forms `e`.
    ///
    /// The forms hold only geometry (radii, `cos` and `sin` of angles), so their rank is
    /// well defined whatever the stiffness values: a modal analysis that finds a different
    /// number of zero frequencies could not resolve the stiffnesses and masses in double
    /// precision. Rows and columns are scaled to unit norm before the rank is taken
    /// (singular values below `1e-9` of the largest count as zero), so a coordinate's unit
    /// (rad or m) does not matter.
    pub fn structural_rigid_body_modes(&self) -> usize {
        let n = self.dof();
        let rows: Vec<Vec<f64>> = self
            .terms
            .iter()
            .filter(|t| t.kind == EnergyKind::Strain)
            .map(|t| {
                let mut row = vec![0.0; n];
                for (j, a) in self.numeric_form(t) {
                    row[j] += a;
                }
                let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt();
                if norm > 0.0 && norm.is_finite() {
                    row.iter_mut().for_each(|x| *x /= norm);
                }
                row
            })
            .collect();
        if rows.is_empty() {
            return n;
        }
        let column_norm: Vec<f64> = (0..n)
            .map(|j| rows.iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt())
            .collect();
        let e = faer::Mat::<f64>::from_fn(rows.len(), n, |i, j| {
            if column_norm[j] > 0.0 {
                rows[i][j] / column_norm[j]
            } else {
                0.0
            }
        });
        let Ok(sv) = e.singular_values() else {
            return n;
        };
        let top = sv.iter().cloned().fold(0.0, f64::max);
        let rank = sv.iter().filter(|&&s| s > 1e-9 * top).count();
        n - rank
    }

    /// Components that own energy in this model, in a stable order.
    pub fn components(&self) -> Vec<Component> {
        let mut c: Vec<Component> = self.terms.iter().map(|t| t.component).collect();
        c.sort();
        c.dedup();
        c
    }
}

/// Builds terms tidily: every model module uses it.
pub(crate) struct TermBuilder<'a> {
    pub symbols: &'a Symbols,
    pub terms: Vec<EnergyTerm>,
}

impl<'a> TermBuilder<'a> {
    pub fn new(symbols: &'a Symbols) -> Self {
        TermBuilder {
            symbols,
            terms: Vec::new(),
        }
    }

    /// Adds a term unless its coefficient evaluates to zero (a spring that is absent).
    pub fn push(
        &mut self,
        kind: EnergyKind,
        coefficient: Monomial,
        form: Vec<(usize, Monomial)>,
        component: Component,
        label: impl Into<String>,
    ) {
        if coefficient.eval(self.symbols) == 0.0 {
            return;
        }
        let form = form
            .into_iter()
            .filter(|(_, c)| c.eval(self.symbols) != 0.0)
            .collect();
        self.terms.push(EnergyTerm {
            kind,
            coefficient,
            form,
            component,
            label: label.into(),
        });
    }
}

/// A coordinate constructor used by the model modules.
pub(crate) fn coord(
    name: &str,
    latex: &str,
    kind: CoordinateKind,
    body: Component,
    rotation: bool,
    radius: f64,
) -> Coordinate {
    Coordinate {
        name: name.into(),
        latex: latex.into(),
        kind,
        body,
        rotation,
        radius,
    }
}
