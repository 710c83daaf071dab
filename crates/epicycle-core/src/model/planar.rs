//! The planar model of Lin & Parker (1999), 3(N + 3) DOF.
//!
//! Coordinates, in Lin & Parker's order:
//! `[x_c, y_c, u_c, x_r, y_r, u_r, x_s, y_s, u_s, (zeta_n, eta_n, u_n) for n = 1..N]`.
//! Sun, ring and carrier translate (`x`, `y`, fixed frame) and rotate (`u = r theta`, with
//! `r` the base radius of a gear and the centre distance `r_c` for the carrier); planet n
//! translates radially (`zeta_n`) and tangentially (`eta_n`) in the carrier frame and
//! rotates (`u_n = r_p theta_n`). All coordinates are lengths, m.
//!
//! Planet n sits at `psi_n`; `psi_sn = psi_n - alpha_s`, `psi_rn = psi_n + alpha_r`, with
//! `alpha_s`, `alpha_r` the meshes' operating pressure angles
//! ([`crate::geometry::operating`]: both the generating `alpha` for standard gears, each
//! pair's own with the profile shifts of `[gears]`). Strain energy `1/2 k d^2` of the
//! deflections (compression positive):
//! - sun mesh `d_sn = -x_s sin psi_sn + y_s cos psi_sn + u_s - zeta_n sin alpha_s - eta_n cos alpha_s + u_n`
//! - ring mesh `d_rn = -x_r sin psi_rn + y_r cos psi_rn + u_r + zeta_n sin alpha_r - eta_n cos alpha_r - u_n`
//! - planet bearing, radial `x_c cos psi_n + y_c sin psi_n - zeta_n`, tangential
//!   `-x_c sin psi_n + y_c cos psi_n + u_c - eta_n`
//! - central members: bearings on `x`, `y`; torsional springs on `u` (`k_theta / r^2`).
//!
//! Kinetic energy `1/2 (m x'^2 + m y'^2 + (I / r^2) u'^2)` per body: M is diagonal. The
//! gyroscopic and centripetal terms of a rotating carrier are not included (Lin & Parker's
//! free-vibration analysis at zero carrier speed).

use super::{
    coord, Component, CoordinateKind, EnergyKind, Model, ModelKind, TermBuilder, Translation,
};
use crate::gearbox::Gearbox;
use crate::symbolic::{Monomial, Symbols};

/// Builds the planar model.
pub fn build(g: &Gearbox) -> Model {
    let n = g.planet_count();
    let alpha = g.pressure_angle;
    let mut s = Symbols::default();
    let bodies = [
        (
            "c",
            Component::Carrier,
            g.carrier.mass.unwrap_or(f64::NAN),
            g.carrier.inertia,
            g.carrier.radius,
            g.carrier_support,
            "carrier",
        ),
        (
            "r",
            Component::Ring,
            g.ring.mass,
            g.ring.inertia,
            g.ring.base_radius(alpha),
            g.ring_support,
            "ring",
        ),
        (
            "s",
            Component::Sun,
            g.sun.mass,
            g.sun.inertia,
            g.sun.base_radius(alpha),
            g.sun_support,
            "sun",
        ),
    ];
    let mut coordinates = Vec::new();
    struct Central {
        m: Monomial,
        i: Monomial,
        r: Monomial,
        k: Monomial,
        kt: Monomial,
    }
    let mut central = Vec::new();
    for (tag, body, m, i, r, sup, _) in &bodies {
        let rname = if *tag == "c" {
            "r_c".to_string()
        } else {
            format!("r_b{tag}")
        };
        let rlatex = if *tag == "c" {
            "r_c".to_string()
        } else {
            format!("r_{{b{tag}}}")
        };
        central.push(Central {
            m: s.add(&format!("m_{tag}"), &format!("m_{tag}"), *m),
            i: s.add(&format!("I_{tag}"), &format!("I_{tag}"), *i),
            r: s.add(&rname, &rlatex, *r),
            k: s.add(&format!("k_{tag}"), &format!("k_{tag}"), sup.translational),
            kt: s.add(
                &format!("k_{tag}theta"),
                &format!("k_{{{tag}\\theta}}"),
                sup.torsional,
            ),
        });
        coordinates.push(coord(
            &format!("x_{tag}"),
            &format!("x_{tag}"),
            CoordinateKind::Length,
            *body,
            false,
            1.0,
        ));
        coordinates.push(coord(
            &format!("y_{tag}"),
            &format!("y_{tag}"),
            CoordinateKind::Length,
            *body,
            false,
            1.0,
        ));
        coordinates.push(coord(
            &format!("u_{tag}"),
            &format!("u_{tag}"),
            CoordinateKind::Length,
            *body,
            true,
            1.0,
        ));
    }
    let m_p = s.add("m_p", "m_p", g.planet.mass);
    let i_p = s.add("I_p", "I_p", g.planet.inertia);
    let r_p = s.add("r_bp", "r_{bp}", g.planet.base_radius(alpha));
    let k_sp = s.add("k_sp", "k_{sp}", g.sun_planet_mesh.value);
    let k_rp = s.add("k_rp", "k_{rp}", g.ring_planet_mesh.value);
    let (k_pr, k_pt) = if g.planet_bearing.radial == g.planet_bearing.tangential {
        let k = s.add("k_p", "k_p", g.planet_bearing.radial);
        (k.clone(), k)
    } else {
        (
            s.add("k_pr", "k_{pr}", g.planet_bearing.radial),
            s.add("k_pt", "k_{pt}", g.planet_bearing.tangential),
        )
    };
    // The lines of action lie at the meshes' operating pressure angles: the generating one
    // for standard gears, each pair's own with profile shifts (`[gears]`). One symbol
    // `alpha` when they are equal, `alpha_s` and `alpha_r` when they differ.
    let op = crate::geometry::operating(g);
    let (alpha_s, alpha_r) = (op.sun_planet.pressure_angle, op.ring_planet.pressure_angle);
    let (sin_s, cos_s, sin_r, cos_r) = if alpha_s == alpha_r {
        let sin_a = s.add_function("sin", "alpha", "\\alpha", alpha_s.sin());
        let cos_a = s.add_function("cos", "alpha", "\\alpha", alpha_s.cos());
        (sin_a.clone(), cos_a.clone(), sin_a, cos_a)
    } else {
        (
            s.add_function("sin", "alpha_s", "\\alpha_s", alpha_s.sin()),
            s.add_function("cos", "alpha_s", "\\alpha_s", alpha_s.cos()),
            s.add_function("sin", "alpha_r", "\\alpha_r", alpha_r.sin()),
            s.add_function("cos", "alpha_r", "\\alpha_r", alpha_r.cos()),
        )
    };
    struct Trig {
        sin: Monomial,
        cos: Monomial,
    }
    fn trig(s: &mut Symbols, text: String, latex: String, angle: f64) -> Trig {
        Trig {
            sin: s.add_function("sin", &text, &latex, angle.sin()),
            cos: s.add_function("cos", &text, &latex, angle.cos()),
        }
    }
    let mut planet_trig = Vec::new();
    for (i, &psi) in g.planet_angles.iter().enumerate() {
        let k = i + 1;
        let p = trig(&mut s, format!("psi_{k}"), format!("\\psi_{{{k}}}"), psi);
        let ps = trig(
            &mut s,
            format!("psi_s{k}"),
            format!("\\psi_{{s{k}}}"),
            psi - alpha_s,
        );
        let pr = trig(
            &mut s,
            format!("psi_r{k}"),
            format!("\\psi_{{r{k}}}"),
            psi + alpha_r,
        );
        planet_trig.push((p, ps, pr));
    }
    for i in 0..n {
        let k = i + 1;
        coordinates.push(coord(
            &format!("zeta_{k}"),
            &format!("\\zeta_{{{k}}}"),
            CoordinateKind::Length,
            Component::Planet(i),
            false,
            1.0,
        ));
        coordinates.push(coord(
            &format!("eta_{k}"),
            &format!("\\eta_{{{k}}}"),
            CoordinateKind::Length,
            Component::Planet(i),
            false,
            1.0,
        ));
        coordinates.push(coord(
            &format!("u_{k}"),
            &format!("u_{{{k}}}"),
            CoordinateKind::Length,
            Component::Planet(i),
            true,
            1.0,
        ));
    }
    let (xc, yc, uc, xr, yr, ur, xs, ys, us) = (0, 1, 2, 3, 4, 5, 6, 7, 8);
    let zeta = |i: usize| 9 + 3 * i;
    let eta = |i: usize| 10 + 3 * i;
    let u = |i: usize| 11 + 3 * i;
    let one = Monomial::number(1.0);
    let neg = |m: &Monomial| m.scale(-1.0);

    let mut b = TermBuilder::new(&s);
    use EnergyKind::{Kinetic, Strain};
    let support = [
        Component::CarrierSupport,
        Component::RingSupport,
        Component::SunSupport,
    ];
    for (j, (c, body)) in central.iter().zip(bodies.iter()).enumerate() {
        let name = body.6;
        let base = 3 * j;
        b.push(
            Kinetic,
            c.m.clone(),
            vec![(base, one.clone())],
            body.1,
            format!("{name} translation x"),
        );
        b.push(
            Kinetic,
            c.m.clone(),
            vec![(base + 1, one.clone())],
            body.1,
            format!("{name} translation y"),
        );
        b.push(
            Kinetic,
            c.i.mul(&c.r.pow(-2)),
            vec![(base + 2, one.clone())],
            body.1,
            format!("{name} rotation"),
        );
        b.push(
            Strain,
            c.k.clone(),
            vec![(base, one.clone())],
            support[j],
            format!("{name} bearing x"),
        );
        b.push(
            Strain,
            c.k.clone(),
            vec![(base + 1, one.clone())],
            support[j],
            format!("{name} bearing y"),
        );
        b.push(
            Strain,
            c.kt.mul(&c.r.pow(-2)),
            vec![(base + 2, one.clone())],
            support[j],
            format!("{name} torsional support"),
        );
    }
    for i in 0..n {
        let k = i + 1;
        let pl = Component::Planet(i);
        b.push(
            Kinetic,
            m_p.clone(),
            vec![(zeta(i), one.clone())],
            pl,
            format!("planet {k} radial"),
        );
        b.push(
            Kinetic,
            m_p.clone(),
            vec![(eta(i), one.clone())],
            pl,
            format!("planet {k} tangential"),
        );
        b.push(
            Kinetic,
            i_p.mul(&r_p.pow(-2)),
            vec![(u(i), one.clone())],
            pl,
            format!("planet {k} rotation"),
        );
    }
    for (i, (p, ps, pr)) in planet_trig.iter().enumerate() {
        let k = i + 1;
        b.push(
            Strain,
            k_sp.clone(),
            vec![
                (xs, neg(&ps.sin)),
                (ys, ps.cos.clone()),
                (us, one.clone()),
                (zeta(i), neg(&sin_s)),
                (eta(i), neg(&cos_s)),
                (u(i), one.clone()),
            ],
            Component::SunPlanetMesh(i),
            format!("sun-planet mesh deflection d_s{k}"),
        );
        b.push(
            Strain,
            k_rp.clone(),
            vec![
                (xr, neg(&pr.sin)),
                (yr, pr.cos.clone()),
                (ur, one.clone()),
                (zeta(i), sin_r.clone()),
                (eta(i), neg(&cos_r)),
                (u(i), neg(&one)),
            ],
            Component::RingPlanetMesh(i),
            format!("ring-planet mesh deflection d_r{k}"),
        );
        b.push(
            Strain,
            k_pr.clone(),
            vec![
                (xc, p.cos.clone()),
                (yc, p.sin.clone()),
                (zeta(i), neg(&one)),
            ],
            Component::PlanetBearing(i),
            format!("planet bearing {k}, radial"),
        );
        b.push(
            Strain,
            k_pt.clone(),
            vec![
                (xc, neg(&p.sin)),
                (yc, p.cos.clone()),
                (uc, one.clone()),
                (eta(i), neg(&one)),
            ],
            Component::PlanetBearing(i),
            format!("planet bearing {k}, tangential"),
        );
    }
    let terms = b.terms;
    let mut axis_rotation = vec![0.0; 9 + 3 * n];
    axis_rotation[uc] = g.carrier.radius;
    axis_rotation[ur] = g.ring.base_radius(alpha);
    axis_rotation[us] = g.sun.base_radius(alpha);
    for i in 0..n {
        axis_rotation[eta(i)] = g.carrier.radius;
        axis_rotation[u(i)] = g.planet.base_radius(alpha);
    }
    // Central bodies: `(x, y)`. Planets: `(zeta, eta)` absolute; the centripetal term on
    // the planet's displacement relative to its pin, the negated forms of its bearing
    // deflections above.
    let mut translations: Vec<Translation> = central
        .iter()
        .zip(bodies.iter())
        .enumerate()
        .map(|(j, (c, body))| Translation::central(body.1, c.m.clone(), 3 * j))
        .collect();
    for (i, (p, _, _)) in planet_trig.iter().enumerate() {
        translations.push(Translation {
            body: Component::Planet(i),
            mass: m_p.clone(),
            radial: vec![(zeta(i), one.clone())],
            tangential: vec![(eta(i), one.clone())],
            centripetal: [
                vec![(zeta(i), one.clone()), (xc, neg(&p.cos)), (yc, neg(&p.sin))],
                vec![
                    (eta(i), one.clone()),
                    (xc, p.sin.clone()),
                    (yc, neg(&p.cos)),
                    (uc, neg(&one)),
                ],
            ],
        });
    }
    Model {
        kind: ModelKind::Planar,
        coordinates,
        symbols: s,
        terms,
        axis_rotation,
        planets: n,
        translations,
    }
}
