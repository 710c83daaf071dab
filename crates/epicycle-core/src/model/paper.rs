//! The paper's model (eqs. 1 and 5) and its kinematically consistent variant.
//!
//! Coordinates `[phi, psi, (theta_i, x_i, y_i) for i = 1..n]`: sun angle, carrier angle,
//! planet angle, and the tangential (`x`) and radial (`y`) displacement of planet i's
//! centre on its bearing, relative to its place on the carrier.
//!
//! Kinetic energy, eq. (1):
//! `T = 1/2 [I_s phi'^2 + I_c psi'^2 + sum_i (I_p theta_i'^2 + m_p ((r_c psi' + x_i')^2 + y_i'^2))]`.
//!
//! Mesh deflections, positive when the teeth are compressed, eq. (5) with the typos of
//! eqs. (2) and (3) corrected (`r_s phi`, not `r_s theta`; `+x` in the ring mesh):
//! - sun-planet `d_sp,i = (r_c psi + x_i) cos(alpha) + r_p theta_i - r_s phi + y_i sin(alpha)`
//! - ring-planet `d_rp,i = -(r_c psi + x_i) cos(alpha) + r_p theta_i + y_i sin(alpha)`
//!
//! The consistent variant replaces `r_p theta_i` and `r_s phi` by the base-radius
//! projections `r_p cos(alpha) theta_i` and `r_s cos(alpha) phi`, as Lin & Parker do, so a
//! rigid rotation carries no mesh deflection with the kinematic ratio
//! `phi/psi = 2 r_c / r_s` (the paper's form gives `2 r_c cos(alpha) / r_s`).

use super::{coord, Component, CoordinateKind, EnergyKind, Model, ModelKind, TermBuilder};
use crate::gearbox::Gearbox;
use crate::symbolic::{Monomial, Symbols};

/// Symbols shared by the paper-type models (also used by the torsional model).
pub(crate) struct PaperSymbols {
    pub symbols: Symbols,
    pub i_s: Monomial,
    pub i_c: Monomial,
    pub i_p: Monomial,
    pub m_p: Monomial,
    pub r_s: Monomial,
    pub r_p: Monomial,
    pub r_c: Monomial,
    pub cos: Monomial,
    pub sin: Monomial,
    pub k_sp: Monomial,
    pub k_rp: Monomial,
    pub k_bx: Monomial,
    pub k_by: Monomial,
}

impl PaperSymbols {
    pub fn new(g: &Gearbox) -> Self {
        let mut s = Symbols::default();
        // One symbol K_t when both meshes are equally stiff, as in the paper.
        let (k_sp, k_rp) = if g.sun_planet_mesh.value == g.ring_planet_mesh.value {
            let k = s.add("K_t", "K_t", g.sun_planet_mesh.value);
            (k.clone(), k)
        } else {
            (
                s.add("k_sp", "k_{sp}", g.sun_planet_mesh.value),
                s.add("k_rp", "k_{rp}", g.ring_planet_mesh.value),
            )
        };
        let (k_bx, k_by) = if g.planet_bearing.radial == g.planet_bearing.tangential {
            let k = s.add("K_b", "K_b", g.planet_bearing.radial);
            (k.clone(), k)
        } else {
            (
                s.add("K_bx", "K_{bx}", g.planet_bearing.tangential),
                s.add("K_by", "K_{by}", g.planet_bearing.radial),
            )
        };
        let i_s = s.add("I_s", "I_s", g.sun.inertia);
        let i_c = s.add("I_c", "I_c", g.carrier.inertia);
        let i_p = s.add("I_p", "I_p", g.planet.inertia);
        let m_p = s.add("m_p", "m_p", g.planet.mass);
        let r_s = s.add("r_s", "r_s", g.sun.pitch_radius);
        let r_p = s.add("r_p", "r_p", g.planet.pitch_radius);
        let r_c = s.add("r_c", "r_c", g.carrier.radius);
        let cos = s.add_function("cos", "alpha", "\\alpha", g.pressure_angle.cos());
        let sin = s.add_function("sin", "alpha", "\\alpha", g.pressure_angle.sin());
        PaperSymbols {
            symbols: s,
            i_s,
            i_c,
            i_p,
            m_p,
            r_s,
            r_p,
            r_c,
            cos,
            sin,
            k_sp,
            k_rp,
            k_bx,
            k_by,
        }
    }
}

/// The kinetic energy terms of the sun's and the carrier's rotations (paper and torsional
/// models).
pub(crate) fn push_central_rotations(
    b: &mut TermBuilder,
    p: &PaperSymbols,
    phi: usize,
    psi: usize,
) {
    let one = Monomial::number(1.0);
    b.push(
        EnergyKind::Kinetic,
        p.i_s.clone(),
        vec![(phi, one.clone())],
        Component::Sun,
        "sun rotation",
    );
    b.push(
        EnergyKind::Kinetic,
        p.i_c.clone(),
        vec![(psi, one)],
        Component::Carrier,
        "carrier rotation",
    );
}

/// The kinetic energy term of planet `i`'s rotation about its own centre, coordinate
/// `theta`.
pub(crate) fn push_planet_rotation(b: &mut TermBuilder, p: &PaperSymbols, i: usize, theta: usize) {
    b.push(
        EnergyKind::Kinetic,
        p.i_p.clone(),
        vec![(theta, Monomial::number(1.0))],
        Component::Planet(i),
        format!("planet {} rotation", i + 1),
    );
}

/// The sun and carrier angles `[phi, psi]`, the first two coordinates of the paper-type
/// models.
pub(crate) fn sun_and_carrier(g: &Gearbox) -> Vec<super::Coordinate> {
    vec![
        coord(
            "phi",
            "\\phi",
            CoordinateKind::Angle,
            Component::Sun,
            true,
            g.sun.pitch_radius,
        ),
        coord(
            "psi",
            "\\psi",
            CoordinateKind::Angle,
            Component::Carrier,
            true,
            g.carrier.radius,
        ),
    ]
}

/// Builds the paper model (`consistent = false`) or its consistent variant.
pub fn build(g: &Gearbox, consistent: bool) -> Model {
    let n = g.planet_count();
    let p = PaperSymbols::new(g);
    let (phi, psi) = (0, 1);
    let theta = |i: usize| 2 + 3 * i;
    let x = |i: usize| 3 + 3 * i;
    let y = |i: usize| 4 + 3 * i;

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
        coordinates.push(coord(
            &format!("x_{k}"),
            &format!("x_{{{k}}}"),
            CoordinateKind::Length,
            Component::Planet(i),
            false,
            1.0,
        ));
        coordinates.push(coord(
            &format!("y_{k}"),
            &format!("y_{{{k}}}"),
            CoordinateKind::Length,
            Component::Planet(i),
            false,
            1.0,
        ));
    }

    // Rotation lever arms: pitch radii as printed, base radii when consistent.
    let (lever_s, lever_p) = if consistent {
        (p.r_s.mul(&p.cos), p.r_p.mul(&p.cos))
    } else {
        (p.r_s.clone(), p.r_p.clone())
    };
    let one = Monomial::number(1.0);
    let mut b = TermBuilder::new(&p.symbols);
    use EnergyKind::{Kinetic, Strain};
    push_central_rotations(&mut b, &p, phi, psi);
    for i in 0..n {
        let k = i + 1;
        push_planet_rotation(&mut b, &p, i, theta(i));
        b.push(
            Kinetic,
            p.m_p.clone(),
            vec![(psi, p.r_c.clone()), (x(i), one.clone())],
            Component::Planet(i),
            format!("planet {k} tangential velocity r_c psi' + x_{k}'"),
        );
        b.push(
            Kinetic,
            p.m_p.clone(),
            vec![(y(i), one.clone())],
            Component::Planet(i),
            format!("planet {k} radial velocity y_{k}'"),
        );
    }
    for i in 0..n {
        let k = i + 1;
        b.push(
            Strain,
            p.k_sp.clone(),
            vec![
                (psi, p.r_c.mul(&p.cos)),
                (x(i), p.cos.clone()),
                (theta(i), lever_p.clone()),
                (phi, lever_s.scale(-1.0)),
                (y(i), p.sin.clone()),
            ],
            Component::SunPlanetMesh(i),
            format!("sun-planet mesh deflection d_sp,{k}"),
        );
        b.push(
            Strain,
            p.k_rp.clone(),
            vec![
                (psi, p.r_c.mul(&p.cos).scale(-1.0)),
                (x(i), p.cos.scale(-1.0)),
                (theta(i), lever_p.clone()),
                (y(i), p.sin.clone()),
            ],
            Component::RingPlanetMesh(i),
            format!("ring-planet mesh deflection d_rp,{k}"),
        );
        b.push(
            Strain,
            p.k_bx.clone(),
            vec![(x(i), one.clone())],
            Component::PlanetBearing(i),
            format!("planet bearing {k}, tangential"),
        );
        b.push(
            Strain,
            p.k_by.clone(),
            vec![(y(i), one.clone())],
            Component::PlanetBearing(i),
            format!("planet bearing {k}, radial"),
        );
    }
    let terms = b.terms;

    // A unit rotation of the whole gearbox: every body turns 1 rad; the planet centres
    // follow the carrier (x = y = 0).
    let mut axis_rotation = vec![1.0, 1.0];
    for _ in 0..n {
        axis_rotation.extend([1.0, 0.0, 0.0]);
    }
    // The planet centre's absolute displacement in the carrier frame is `y_i` radially and
    // `r_c psi + x_i` tangentially; its bearing deflection (the centripetal term's) is
    // `(y_i, x_i)`.
    let unit = |j: usize| vec![(j, Monomial::number(1.0))];
    let translations = (0..n)
        .map(|i| super::Translation {
            body: Component::Planet(i),
            mass: p.m_p.clone(),
            radial: unit(y(i)),
            tangential: vec![(psi, p.r_c.clone()), (x(i), Monomial::number(1.0))],
            centripetal: [unit(y(i)), unit(x(i))],
        })
        .collect();
    Model {
        kind: if consistent {
            ModelKind::PaperConsistent
        } else {
            ModelKind::Paper
        },
        coordinates,
        symbols: p.symbols,
        terms,
        axis_rotation,
        planets: n,
        translations,
    }
}
