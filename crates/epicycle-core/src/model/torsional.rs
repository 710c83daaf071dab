//! Rotations only: sun, carrier and planets, `[phi, psi, theta_1..theta_n]`, 2 + n DOF.
//!
//! The consistent paper model with rigid planet bearings (`x_i = y_i = 0`): mesh
//! deflections along the line of action with base radii,
//! `d_sp,i = r_c cos(alpha) psi + r_p cos(alpha) theta_i - r_s cos(alpha) phi` and
//! `d_rp,i = -r_c cos(alpha) psi + r_p cos(alpha) theta_i`; the planets' mass moves with the
//! carrier (`m_p r_c^2 psi'^2`).

use super::paper::{push_central_rotations, push_planet_rotation, sun_and_carrier, PaperSymbols};
use super::{coord, Component, CoordinateKind, EnergyKind, Model, ModelKind, TermBuilder};
use crate::gearbox::Gearbox;

/// Builds the torsional model.
pub fn build(g: &Gearbox) -> Model {
    let n = g.planet_count();
    let p = PaperSymbols::new(g);
    let (phi, psi) = (0, 1);
    let theta = |i: usize| 2 + i;
    let mut coordinates = sun_and_carrier(g);
    for i in 0..n {
        let k = i + 1;
        coordinates.push(coord(
            &format!("theta_{k}"),
            &format!("\\theta_{{{k}}}"),
            CoordinateKind::Angle,
            Component::Planet(i),
            true,
            g.planet.pitch_radius,
        ));
    }
    let rbs = p.r_s.mul(&p.cos);
    let rbp = p.r_p.mul(&p.cos);
    let rcc = p.r_c.mul(&p.cos);
    let mut b = TermBuilder::new(&p.symbols);
    use EnergyKind::{Kinetic, Strain};
    push_central_rotations(&mut b, &p, phi, psi);
    for i in 0..n {
        let k = i + 1;
        push_planet_rotation(&mut b, &p, i, theta(i));
        b.push(
            Kinetic,
            p.m_p.clone(),
            vec![(psi, p.r_c.clone())],
            Component::Planet(i),
            format!("planet {k} carried by the carrier, r_c psi'"),
        );
    }
    for i in 0..n {
        let k = i + 1;
        b.push(
            Strain,
            p.k_sp.clone(),
            vec![
                (psi, rcc.clone()),
                (theta(i), rbp.clone()),
                (phi, rbs.scale(-1.0)),
            ],
            Component::SunPlanetMesh(i),
            format!("sun-planet mesh deflection d_sp,{k}"),
        );
        b.push(
            Strain,
            p.k_rp.clone(),
            vec![(psi, rcc.scale(-1.0)), (theta(i), rbp.clone())],
            Component::RingPlanetMesh(i),
            format!("ring-planet mesh deflection d_rp,{k}"),
        );
    }
    let terms = b.terms;
    Model {
        kind: ModelKind::Torsional,
        coordinates,
        symbols: p.symbols,
        terms,
        axis_rotation: vec![1.0; 2 + n],
        planets: n,
        translations: Vec::new(),
    }
}
