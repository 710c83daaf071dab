//! # epicycle-core
//!
//! Lumped-parameter dynamics of single-stage planetary gearboxes: models built from
//! Lagrange's equations of energy terms, natural frequencies and modes. This crate does
//! no I/O; reading gearbox files, units and output formats live in `epicycle-io`.
//!
//! ## Conventions
//!
//! - **Units.** SI everywhere inside: m, kg, kg m², N/m, N m/rad, rad, rad/s. Natural
//!   frequencies are reported in Hz (`frequency_hz = omega / 2 pi`); eigenvalues are
//!   `omega^2` in rad²/s².
//! - **Degrees of freedom** (the order of every vector and matrix):
//!   - `paper`, `paper-consistent`: `[phi, psi, theta_1, x_1, y_1, ..., theta_n, x_n, y_n]`:
//!     sun angle, carrier angle, then per planet its angle, the tangential (`x`) and radial
//!     (`y`) displacement of its centre on its bearing (2 + 3n DOF).
//!   - `torsional`: `[phi, psi, theta_1, ..., theta_n]` (2 + n DOF).
//!   - `planar` (Lin & Parker 1999): `[x_c, y_c, u_c, x_r, y_r, u_r, x_s, y_s, u_s,
//!     zeta_1, eta_1, u_1, ...]`, carrier, ring, sun, then planets; `u = r theta` with the
//!     base radius (centre distance for the carrier), all in m (3(N + 3) DOF).
//! - **Mesh deflection sign.** A mesh deflection is positive when the teeth are pressed
//!   together along the line of action (the spring is compressed); the sun-planet
//!   deflection of the paper model is
//!   `d_sp,i = (r_c psi + x_i) cos(alpha) + r_p theta_i - r_s phi + y_i sin(alpha)`.
//!   See [`model::paper`] and [`model::planar`] for every deflection.
//! - **Normalisation.** Mode shapes are M-orthonormal: `Phi^T M Phi = I`,
//!   `Phi^T K Phi = diag(omega^2)`; each mode's largest entry is positive.
//! - **Participation** about the shaft axis: `Gamma = a^T M r` with `r` the unit rigid
//!   rotation of the whole gearbox (every body 1 rad); effective-mass ratio
//!   `Gamma^2 / r^T M r` (they add up to 1 over all modes).
//! - **Frame.** Every model's coordinates are those of the frame that turns with the
//!   carrier. With the carrier at rest that frame is inertial; a turning carrier adds the
//!   Coriolis and centripetal terms of [`modal::rotating`] (frequencies then as seen from
//!   the carrier; carrier speeds in rad/s inside, either sense of rotation alike).
//!
//! ## Layers
//!
//! A [`Gearbox`] is the physical system alone. How it is studied (the lumped model, the
//! operating speed, the mesh variation, the perturbation settings) is an
//! [`AnalysisSettings`]; the analyses take both. Modules import downward only: `error`,
//! `finite`, `gearbox` and `operating` at the bottom; `geometry`; `model` and
//! `stiffness`; `settings`; then the analyses (`modal`, `perturbation`, `stability`,
//! `simulate`, `response`, `frequencies`, `signal`, `symbolic`).
//!
//! ## Example
//!
//! ```
//! use epicycle_core::{gearbox::Gearbox, model::{Model, ModelKind}, modal};
//!
//! // The paper's Table 1; any field can be changed.
//! let mut gearbox = Gearbox::paper_table1();
//! gearbox.planet_angles = Gearbox::equally_spaced(3);
//! gearbox.sun.pitch_radius = 0.02285; // m
//! gearbox.validate().unwrap();
//! let modes = modal::analyse(&Model::new(&gearbox, ModelKind::Paper)).unwrap();
//! assert_eq!(modes.modes.len(), 11);
//! assert_eq!(modes.rigid_body_modes, 1);
//! assert!(modes.checks.orthonormality_error < 1e-10);
//! ```

#![warn(missing_docs)]

pub mod diagnose;
pub mod error;
pub mod finite;
pub mod frequencies;
pub mod gearbox;
pub mod geometry;
pub mod loadsharing;
pub mod modal;
pub mod model;
pub mod operating;
pub mod perturbation;
pub mod response;
pub mod settings;
pub mod signal;
pub mod simulate;
pub mod stability;
pub mod stiffness;
pub mod symbolic;

pub use error::{AnalysisError, FieldError, InvalidGearbox};
pub use gearbox::Gearbox;
pub use model::{Model, ModelKind};
pub use settings::AnalysisSettings;
