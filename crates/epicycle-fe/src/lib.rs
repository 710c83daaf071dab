//! # epicycle-fe
//!
//! Finite-element modal analysis of a planetary gearbox with real tools, and its comparison
//! with epicycle's lumped models (the paper's Sections C to E, Tables 4 to 6).
//!
//! The pipeline ([`pipeline::run`]):
//! 1. [`layout`]: a consistent solid gear set from the gearbox file (every change listed).
//! 2. [`profile`]: involute outlines, external gears with the rack-generated trochoidal
//!    root fillet.
//! 3. [`gmsh`]: a `.geo` script (OpenCASCADE kernel), meshed by the `gmsh` program into
//!    tetrahedra (C3D10 by default), finer at the tooth contacts.
//! 4. [`calculix`]: a CalculiX deck: structural steel (paper Table 4); ring fixed in all
//!    DOF on its outer surface; sun bore held radially and axially (free to turn); planets
//!    held axially; carrier bore held radially and axially (free to turn); bonded tooth
//!    contacts and pin-bore contacts as `*TIE`s; `*FREQUENCY`. Then `ccx`, and its `.dat`
//!    and `.frd` read back.
//! 5. [`compare`]: each FE mode reduced to rigid-body motions of the bodies (least-squares
//!    fit), mapped to the planar lumped model's coordinates, and matched to the lumped modes
//!    of a model built from the same geometry by the mass-weighted modal assurance
//!    criterion (MAC).
//!
//! Besides the modes: [`ring_modes`] (the ring alone on its bolts) and [`mesh_stiffness`]
//! (the static sun-planet mesh stiffness of a 2D plane-stress model with real contact,
//! against the potential-energy method).
//!
//! Conventions: SI units (m, kg, s, Pa, Hz); the shaft axis is `z`, the gears lie in
//! `-b/2 <= z <= b/2`; angles counter-clockwise about `+z`; planet `i` sits at its angle
//! `psi_i` from `+x`. Lumped coordinates are those of the planar model (Lin & Parker):
//! translations in the fixed frame for sun, ring and carrier, radial/tangential in the
//! carrier frame for planets, rotations as `u = r theta` (base radii for gears, the centre
//! distance for the carrier).
//!
//! No I/O happens outside [`pipeline`], [`gmsh::run`] and [`calculix::run`], which work in
//! the output folder the caller names and leave every file there.

pub mod calculix;
pub mod compare;
pub mod gmsh;
pub mod layout;
pub mod mesh;
pub mod mesh_stiffness;
pub mod pipeline;
pub mod profile;
pub mod ring_modes;

pub use layout::{Bond, ContactModel, FeGeometry, FeSettings, Material};

/// Why the FE analysis failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeError {
    /// An external program is not installed.
    #[error("`{program}` not found on PATH: install the Debian package `{package}` (apt-get install {package})")]
    MissingProgram {
        /// Program name.
        program: String,
        /// Debian package.
        package: String,
    },
    /// An external program failed.
    #[error("{program} failed: {message}")]
    Tool {
        /// Program name.
        program: String,
        /// What it said.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{0}")]
    Io(String),
    /// Results could not be read.
    #[error("cannot read the CalculiX results: {0}")]
    Results(String),
    /// The solid model cannot be built.
    #[error("{0}")]
    Geometry(String),
    /// The settings are invalid (every problem, each with field, value and rule).
    #[error("invalid FE settings:\n{}", .0.iter().map(|(f, v, r)| format!("  {f} = {v}: {r}")).collect::<Vec<_>>().join("\n"))]
    Settings(Vec<(String, String, String)>),
    /// The lumped model from the FE geometry could not be analysed.
    #[error("lumped model: {0}")]
    Lumped(String),
}

impl From<profile::ProfileError> for FeError {
    fn from(e: profile::ProfileError) -> Self {
        FeError::Geometry(e.to_string())
    }
}

impl From<layout::LayoutError> for FeError {
    fn from(e: layout::LayoutError) -> Self {
        FeError::Geometry(e.to_string())
    }
}

impl From<mesh::MeshError> for FeError {
    fn from(e: mesh::MeshError) -> Self {
        FeError::Results(e.to_string())
    }
}
