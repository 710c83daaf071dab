//! Cooley, C. G. and Parker, R. G. (2012), "Vibration properties of high-speed planetary
//! gears with gyroscopic effects", ASME J. Vibration and Acoustics 134(6): Table 1
//! parameters and Table 2 natural frequencies at zero carrier speed, N = 3, 4, 5, printed
//! to four significant figures as `omega / omega_0` with `omega_0 = sqrt(k_p / m_p)`.
//!
//! As for Lin & Parker 1999, the table is taken from a public re-implementation that copies
//! it (gfsReboucas/Drivetrain, `Lin_Parker_99.m`, `test_02`). A second, independent
//! parameter set for the planar model: different masses, supports on every central member
//! and a 20 deg pressure angle. Tolerance: one unit of the last printed digit. Measured: all
//! 39 distinct values lie within 0.54 units; three exceed half a unit (0.503, 0.506, 0.54),
//! i.e. they sit on a rounding boundary of the print (1.0455 printed 1.046).

use epicycle_core::modal::{self, ModeClass};
use epicycle_core::Model;

pub fn gearbox(n: usize) -> epicycle_core::Gearbox {
    let toml = format!(
        r#"
schema_version = 1
name = "Cooley & Parker (2012), N = {n}"
model = "planar"
pressure_angle = "20 deg"
module = "2 mm"

[sun]
teeth = 40
mass = "3.00 kg"
inertia_over_r2 = "1.75 kg"
bearing_stiffness = "20e6 N/m"
torsional_stiffness = "20e6 N/m"

[planet]
teeth = 50
mass = "1.86 kg"
inertia_over_r2 = "1.25 kg"

[ring]
teeth = 140
mass = "7.64 kg"
inertia_over_r2 = "8.09 kg"
bearing_stiffness = "100e6 N/m"
torsional_stiffness = "100e6 N/m"

[carrier]
mass = "12.00 kg"
inertia_over_r2 = "6.80 kg"
bearing_stiffness = "50e6 N/m"
torsional_stiffness = "100e6 N/m"

[planets]
count = {n}
bearing_stiffness = "10e6 N/m"

[mesh]
sun_planet = "100e6 N/m"
ring_planet = "100e6 N/m"
"#
    );
    epicycle_io::load_str(&toml, "cooley-parker")
        .unwrap()
        .gearbox
}

/// One row of the table: N, rotational, translational and planet values (dimensionless).
type Row = (usize, [f64; 6], [f64; 6], [f64; 3]);

/// `(N, rotational, translational, planet)` as printed (dimensionless).
const TABLE: [Row; 3] = [
    (
        3,
        [0.9296, 1.090, 1.358, 1.931, 5.566, 7.741],
        [0.7432, 1.018, 1.265, 1.487, 4.976, 6.282],
        [f64::NAN; 3],
    ),
    (
        4,
        [0.9077, 1.046, 1.317, 2.013, 5.809, 8.383],
        [0.7199, 1.001, 1.317, 1.481, 5.153, 6.488],
        [0.9617, 4.320, 5.672],
    ),
    (
        5,
        [0.8802, 1.019, 1.281, 2.090, 6.030, 8.986],
        [0.6992, 0.9863, 1.344, 1.496, 5.317, 6.693],
        [0.9617, 4.320, 5.672],
    ),
];

/// One unit of the last of four significant figures.
fn unit(v: f64) -> f64 {
    10f64.powf(v.abs().log10().floor() - 3.0)
}

#[test]
fn natural_frequencies_at_zero_carrier_speed() {
    for (n, rot, trans, planet) in TABLE {
        let g = gearbox(n);
        let w0 = (g.planet_bearing.radial / g.planet.mass).sqrt() / std::f64::consts::TAU;
        let modes = modal::analyse(&Model::new(&g, epicycle_core::ModelKind::Planar)).unwrap();
        assert_eq!(modes.rigid_body_modes, 0, "every central member is held");
        let of = |class: ModeClass| -> Vec<f64> {
            modes
                .groups
                .iter()
                .filter(|x| x.class == class)
                .map(|x| x.frequency_hz / w0)
                .collect()
        };
        let (r, t, p) = (
            of(ModeClass::Rotational),
            of(ModeClass::Translational),
            of(ModeClass::Planet),
        );
        assert_eq!(r.len(), 6, "N={n}");
        assert_eq!(t.len(), 6, "N={n}");
        assert_eq!(p.len(), if n > 3 { 3 } else { 0 }, "N={n}");
        for (published, computed) in rot
            .iter()
            .zip(&r)
            .chain(trans.iter().zip(&t))
            .chain(planet.iter().zip(&p))
        {
            assert!(
                (computed - published).abs() <= unit(*published),
                "N={n}: published {published}, computed {computed:.5}"
            );
        }
    }
}
