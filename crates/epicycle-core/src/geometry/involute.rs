//! Involute spur-gear geometry: tip radii and the transverse contact ratio of the
//! sun-planet (external) and ring-planet (internal) meshes.
//!
//! For standard gears at the standard centre distance, with `r_b = r cos(alpha)`, tip
//! radii `r_a = r + h_a m` (external) and `r_a = r - h_a m` (internal ring), and base
//! pitch `p_b = pi m cos(alpha)`, the length of the path of contact is
//! - external pair: `g = sqrt(r_a1^2 - r_b1^2) + sqrt(r_a2^2 - r_b2^2) - a sin(alpha)`, `a = r_1 + r_2`;
//! - internal pair (planet 1 in ring 2): `g = sqrt(r_a1^2 - r_b1^2) - sqrt(r_a2^2 - r_b2^2) + a sin(alpha)`, `a = r_2 - r_1`;
//!
//! and the contact ratio is `g / p_b`. The module of a mesh is the mean of its two gears'
//! modules `2 r / Z` (they are equal for a consistent gear set).

use serde::Serialize;

use crate::gearbox::Gearbox;
pub use crate::gearbox::ToothForm;

/// Contact ratios of the two meshes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactRatios {
    /// Sun-planet transverse contact ratio.
    pub sun_planet: f64,
    /// Ring-planet transverse contact ratio.
    pub ring_planet: f64,
    /// Module used for the sun-planet mesh, m.
    pub sun_planet_module: f64,
    /// Module used for the ring-planet mesh, m.
    pub ring_planet_module: f64,
}

/// External pair contact ratio.
pub fn external(r1: f64, r2: f64, m: f64, alpha: f64, tooth: ToothForm) -> f64 {
    let (rb1, rb2) = (r1 * alpha.cos(), r2 * alpha.cos());
    let (ra1, ra2) = (r1 + tooth.addendum * m, r2 + tooth.addendum * m);
    let g =
        (ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - (r1 + r2) * alpha.sin();
    g / (std::f64::consts::PI * m * alpha.cos())
}

/// Internal pair contact ratio: an external gear of pitch radius `r1` inside a ring of
/// pitch radius `r2`.
pub fn internal(r1: f64, r2: f64, m: f64, alpha: f64, tooth: ToothForm) -> f64 {
    let (rb1, rb2) = (r1 * alpha.cos(), r2 * alpha.cos());
    let (ra1, ra2) = (r1 + tooth.addendum * m, r2 - tooth.addendum * m);
    let inner = (ra2 * ra2 - rb2 * rb2).max(0.0).sqrt();
    let g = (ra1 * ra1 - rb1 * rb1).sqrt() - inner + (r2 - r1) * alpha.sin();
    g / (std::f64::consts::PI * m * alpha.cos())
}

/// Contact ratios of the gearbox's sun-planet and ring-planet meshes.
pub fn contact_ratios(g: &Gearbox) -> ContactRatios {
    let tooth = g.tooth;
    let msp = 0.5 * (g.sun.module() + g.planet.module());
    let mrp = 0.5 * (g.ring.module() + g.planet.module());
    ContactRatios {
        sun_planet: external(
            g.sun.pitch_radius,
            g.planet.pitch_radius,
            msp,
            g.pressure_angle,
            tooth,
        ),
        ring_planet: internal(
            g.planet.pitch_radius,
            g.ring.pitch_radius,
            mrp,
            g.pressure_angle,
            tooth,
        ),
        sun_planet_module: msp,
        ring_planet_module: mrp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_pair_matches_textbook_value() {
        // 20 deg, module 1, 20 and 40 teeth, h_a = 1: eps = 1.6344 (hand computation from
        // the path-of-contact formula).
        let eps = external(10.0, 20.0, 1.0, 20f64.to_radians(), ToothForm::default());
        let (rb1, rb2) = (
            10.0 * 20f64.to_radians().cos(),
            20.0 * 20f64.to_radians().cos(),
        );
        let g = (11.0f64.powi(2) - rb1 * rb1).sqrt() + (21.0f64.powi(2) - rb2 * rb2).sqrt()
            - 30.0 * 20f64.to_radians().sin();
        assert!((eps - g / (std::f64::consts::PI * 20f64.to_radians().cos())).abs() < 1e-12);
        assert!((eps - 1.6344).abs() < 1e-3, "{eps}");
    }

    #[test]
    fn internal_mesh_has_a_larger_contact_ratio_than_external() {
        let t = ToothForm::default();
        let a = 20f64.to_radians();
        let ext = external(25.0, 50.0, 1.0, a, t);
        let int = internal(25.0, 100.0, 1.0, a, t);
        assert!(int > ext && ext > 1.0, "{ext} {int}");
    }
}
