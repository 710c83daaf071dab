//! Operating conditions: the speed of the input member (the sun) and the limits an
//! analysis takes. A gearbox ([`crate::gearbox`]) is the physical system alone; the speed
//! it runs at is part of how it is studied ([`crate::settings`]).

use serde::Serialize;

use crate::error::FieldError;
use crate::gearbox::short_number;

/// The slowest sun speed an analysis takes, rpm (one turn in a thousand minutes): below it
/// the shaft and mesh frequencies underflow into meaningless orders.
pub const MIN_SUN_RPM: f64 = 1e-3;

/// The fastest sun speed an analysis takes, rpm: ten times the fastest gear trains (turbine
/// reduction gears run at up to about 1e5 rpm); beyond it the excitation frequencies
/// reach the overflow of double precision long before they mean anything.
pub const MAX_SUN_RPM: f64 = 1e6;

/// The rule of [`MIN_SUN_RPM`] and [`MAX_SUN_RPM`], for messages.
pub const SPEED_RULE: &str =
    "a sun speed must lie from 0.001 rpm to 1e6 rpm (ten times the fastest gear trains)";

/// `None` when `rpm` is a sun speed an analysis takes ([`MIN_SUN_RPM`] to [`MAX_SUN_RPM`]),
/// otherwise the error for field `path`.
pub fn speed_error(path: &str, rpm: f64) -> Option<FieldError> {
    (!(MIN_SUN_RPM..=MAX_SUN_RPM).contains(&rpm))
        .then(|| FieldError::new(path, format!("{} rpm", short_number(rpm)), SPEED_RULE))
}

/// The operating speed of the input member (the sun), rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Speed {
    /// One operating speed, rad/s.
    Constant {
        /// Sun speed, rad/s.
        sun: f64,
    },
    /// A speed range, rad/s.
    Range {
        /// Lowest sun speed, rad/s.
        min: f64,
        /// Highest sun speed, rad/s.
        max: f64,
    },
}

impl Speed {
    /// Checks the speed: positive within the limits, or a range `0 <= low < high` whose
    /// ends obey them (paths of the file's `[operating]` section).
    pub fn errors(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        let rpm = 60.0 / std::f64::consts::TAU;
        match *self {
            Speed::Constant { sun } => errors.extend(speed_error("operating.speed", sun * rpm)),
            Speed::Range { min, max }
                if !(min.is_finite() && max.is_finite() && min >= 0.0 && max > min) =>
            {
                errors.push(FieldError::new(
                    "operating.speed_range",
                    format!("[{} rpm, {} rpm]", min * rpm, max * rpm),
                    "must be [low, high] with 0 <= low < high",
                ))
            }
            Speed::Range { min, max } => {
                // The low end may be 0 (a run from standstill); both ends obey the limits.
                if min > 0.0 {
                    errors.extend(speed_error("operating.speed_range[0]", min * rpm));
                }
                errors.extend(speed_error("operating.speed_range[1]", max * rpm));
            }
        }
        errors
    }

    /// The sun speed the analyses take as representative, rpm: the constant speed, or the
    /// middle of the range.
    pub fn representative_rpm(&self) -> f64 {
        let rpm = 60.0 / std::f64::consts::TAU;
        match *self {
            Speed::Constant { sun } => sun * rpm,
            Speed::Range { min, max } => 0.5 * (min + max) * rpm,
        }
    }
}
