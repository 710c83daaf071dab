//! Typed errors of the core crate.

use serde::Serialize;
use thiserror::Error;

/// One rule broken by one field: where, what was given, and what the rule is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FieldError {
    /// Dotted path of the field, as in the gearbox file (`planet.mass`).
    pub path: String,
    /// The offending value, as given (with its unit where it has one).
    pub value: String,
    /// The rule the value breaks.
    pub rule: String,
}

impl FieldError {
    /// A new field error.
    pub fn new(path: impl Into<String>, value: impl Into<String>, rule: impl Into<String>) -> Self {
        FieldError {
            path: path.into(),
            value: value.into(),
            rule: rule.into(),
        }
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}, got {}", self.path, self.rule, self.value)
    }
}

/// A gearbox that breaks one or more rules; every violation is listed.
#[derive(Debug, Clone, PartialEq, Eq, Error, Serialize)]
pub struct InvalidGearbox {
    /// All violations found.
    pub errors: Vec<FieldError>,
}

impl std::fmt::Display for InvalidGearbox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.errors.len();
        write!(
            f,
            "{n} error{} in the gearbox:",
            if n == 1 { "" } else { "s" }
        )?;
        for e in &self.errors {
            write!(f, "\n  - {e}")?;
        }
        Ok(())
    }
}

/// Failures of the numerical analyses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// The gearbox breaks validation rules.
    #[error(transparent)]
    Invalid(#[from] InvalidGearbox),
    /// The mass matrix is not positive definite (a zero or negative mass or inertia).
    #[error("the mass matrix is not positive definite (pivot {pivot}): every mass and inertia must be positive")]
    MassNotPositiveDefinite {
        /// Index of the failing Cholesky pivot (a coordinate index).
        pivot: usize,
    },
    /// The symmetric eigen solver did not converge.
    #[error("the symmetric eigen solver did not converge for a {size}x{size} problem")]
    EigenNoConvergence {
        /// Problem size.
        size: usize,
    },
    /// The numbers are valid one by one but their combination cannot be resolved in
    /// double precision: a self-check of the result failed, or a result is not finite.
    /// The message says which check and where the extreme values are.
    #[error("ill-conditioned: {0}")]
    IllConditioned(String),
    /// A matrix contained NaN or infinite entries.
    #[error("the {matrix} matrix has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which matrix.
        matrix: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A simulation left the range where its linear model holds, or a number in it
    /// overflowed; the message names the cause.
    #[error("the simulation failed: {cause}")]
    SimulationFailed {
        /// What went wrong, with the values that show it.
        cause: String,
    },
}

/// The message of a caught panic (`std::panic::catch_unwind`'s payload), when it carries
/// one: a front end that turns a bug into an error for its user (the Python package, a
/// parameter study's row) reports it.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
}
