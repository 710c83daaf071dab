//! The paper's case study (Table 1 as printed, paper model, 3 planets).
//!
//! The paper's own Table 2 (240, 326, 1083, 1680, 6688, 6302 Hz) cannot be reproduced from
//! its Table 1 (see docs/validation.md); the reference here is the project's own
//! reconstruction of the literal reading, computed independently when the method was
//! written down and quoted to the precision it was printed at (docs/fe.md lists the same
//! figures), and the pinned values below guard against regressions.
//!
//! Regenerate the pinned values with:
//! `cargo run -q -- modes --format csv | cut -d, -f1-3`

use epicycle_core::modal::{self, ModeClass};
use epicycle_core::Model;

fn modes() -> modal::Modes {
    let loaded = epicycle_io::examples::default_gearbox();
    modal::analyse(&Model::new(&loaded.gearbox, loaded.settings.model)).unwrap()
}

/// `(frequency Hz, multiplicity)` as `epicycle modes` printed them at the commit that
/// pinned them.
const PINNED: [(f64, usize); 8] = [
    (0.0, 1),
    (65.520131, 2),
    (76.817653, 1),
    (125.139480, 1),
    (3778.204850, 2),
    (3778.220253, 1),
    (4051.141865, 2),
    (4056.820116, 1),
];

#[test]
fn pinned_frequencies() {
    let m = modes();
    assert_eq!(m.groups.len(), PINNED.len());
    for (g, (f, mult)) in m.groups.iter().zip(PINNED) {
        assert!(
            (g.frequency_hz - f).abs() <= 1e-6 * f.max(1.0),
            "{} vs pinned {f}",
            g.frequency_hz
        );
        assert_eq!(g.modes.len(), mult, "multiplicity at {f} Hz");
    }
}

#[test]
fn literal_reading_values_at_their_quoted_precision() {
    // "about 0, 65.5 (x2), 76.8, 125.1, 3778 (x3), 4051 (x2), 4057 Hz"
    let quoted: [(f64, f64); 11] = [
        (0.0, 0.05),
        (65.5, 0.05),
        (65.5, 0.05),
        (76.8, 0.05),
        (125.1, 0.05),
        (3778.0, 0.5),
        (3778.0, 0.5),
        (3778.0, 0.5),
        (4051.0, 0.5),
        (4051.0, 0.5),
        (4057.0, 0.5),
    ];
    let m = modes();
    assert_eq!(m.modes.len(), 11, "2 + 3n DOF with n = 3");
    for (mode, (f, tol)) in m.modes.iter().zip(quoted) {
        assert!(
            (mode.frequency_hz - f).abs() <= tol,
            "mode {}: {} Hz vs {f}",
            mode.number,
            mode.frequency_hz
        );
    }
}

#[test]
fn one_rigid_mode_low_band_of_rotations_and_high_band_of_bearings() {
    // The paper: "one of the modal frequencies is equal to zero"; low band = gear
    // rotations, high band = bearing translations.
    let m = modes();
    assert_eq!(m.rigid_body_modes, 1);
    let classes: Vec<ModeClass> = m.modes.iter().map(|x| x.class).collect();
    assert_eq!(classes[0], ModeClass::RigidBody);
    assert!(classes[1..5].iter().all(|&c| c == ModeClass::LowBand));
    assert!(classes[5..].iter().all(|&c| c == ModeClass::HighBand));
}

#[test]
fn rigid_mode_ratio_of_the_printed_model() {
    // The rigid mode (docs/models.md): phi/psi = 2 r_c cos(alpha) / r_s (3.77 with Table 1).
    let m = modes();
    let a = &m.modes[0].shape;
    let g = epicycle_io::examples::default_gearbox().gearbox;
    let expected = 2.0 * g.carrier.radius * g.pressure_angle.cos() / g.sun.pitch_radius;
    assert!((a[0] / a[1] - expected).abs() < 1e-9 * expected);
    assert!((expected - 3.77).abs() < 0.005);
}

#[test]
fn the_built_in_example_file_and_the_core_constructor_describe_one_gearbox() {
    let file = epicycle_io::examples::default_gearbox().gearbox;
    let core = epicycle_core::Gearbox::paper_table1();
    assert_eq!(file, core);
}

/// The `paper-consistent` column of docs/validation.md's table, `(frequency Hz, multiplicity)`.
/// Regenerate: `cargo run -q -- modes --model paper-consistent --format csv | cut -d, -f1-3`.
const PINNED_CONSISTENT: [(f64, usize); 8] = [
    (0.0, 1),
    (61.568809, 2),
    (74.228765, 1),
    (120.254910, 1),
    (3778.203294, 2),
    (3778.216894, 1),
    (4051.141865, 2),
    (4056.809156, 1),
];

fn assert_groups(label: &str, m: &modal::Modes, pinned: &[(f64, usize)]) {
    assert_eq!(m.groups.len(), pinned.len(), "{label}");
    for (g, &(f, mult)) in m.groups.iter().zip(pinned) {
        assert!(
            (g.frequency_hz - f).abs() <= 1e-6 * f.max(1.0),
            "{label}: {} vs pinned {f}",
            g.frequency_hz
        );
        assert_eq!(g.modes.len(), mult, "{label}: multiplicity at {f} Hz");
    }
}

/// The planet modes of the paper models, `sqrt((k_b + 2 k cos^2 alpha) / m_p)` (see
/// `crates/epicycle-core/tests/closed_form.rs`): the pair at 4051.14 Hz, which neither
/// the inertias nor the radii on the rotations move.
fn planet_mode_hz(g: &epicycle_core::Gearbox) -> f64 {
    let k = g.sun_planet_mesh.value;
    let c = g.pressure_angle.cos();
    ((g.planet_bearing.radial + 2.0 * k * c * c) / g.planet.mass).sqrt() / std::f64::consts::TAU
}

#[test]
fn paper_consistent_column() {
    let g = epicycle_io::examples::default_gearbox().gearbox;
    let model = Model::new(&g, epicycle_core::ModelKind::PaperConsistent);
    let m = modal::analyse(&model).unwrap();
    assert_groups("paper-consistent", &m, &PINNED_CONSISTENT);
    // The column of docs/validation.md at its two decimals.
    let printed = [
        0.0, 61.57, 74.23, 120.25, 3778.20, 3778.22, 4051.14, 4056.81,
    ];
    for (grp, p) in m.groups.iter().zip(printed) {
        assert!(
            (grp.frequency_hz - p).abs() <= 0.005,
            "{} vs {p}",
            grp.frequency_hz
        );
    }
    // Independent check: base radii on the rotations are the printed model with the angles
    // rescaled, phi' = phi cos(alpha), theta' = theta cos(alpha): the paper model with the
    // sun and planet inertias divided by cos^2(alpha) has the same frequencies.
    let mut scaled = g.clone();
    let c2 = g.pressure_angle.cos().powi(2);
    scaled.sun.inertia /= c2;
    scaled.planet.inertia /= c2;
    let p = modal::analyse(&Model::new(&scaled, epicycle_core::ModelKind::Paper)).unwrap();
    for (a, b) in m.modes.iter().zip(&p.modes) {
        assert!(
            (a.frequency_hz - b.frequency_hz).abs() <= 1e-9 * b.frequency_hz.max(1.0),
            "{} vs {}",
            a.frequency_hz,
            b.frequency_hz
        );
    }
    // And the planet-mode pair is the closed form.
    let f = planet_mode_hz(&g);
    assert!((m.groups[6].frequency_hz - f).abs() < 1e-9 * f, "{f}");
    assert!((modes().groups[6].frequency_hz - f).abs() < 1e-9 * f, "{f}");
}

/// docs/validation.md's "Reading them as I/r^2 instead (`inertia_over_r2`)" frequencies.
/// Regenerate: in `epicycle example paper > g.toml`, replace each `inertia = "X kg m^2"`
/// by `inertia_over_r2 = "X kg"`, then `cargo run -q -- modes g.toml --format csv`.
const PINNED_INERTIA_OVER_R2: [f64; 11] = [
    0.0,
    2165.847533,
    2973.286329,
    2973.286329,
    3726.791772,
    3852.209261,
    3852.209261,
    4051.141865,
    4051.141865,
    5293.025654,
    6394.691990,
];

#[test]
fn table_1_inertias_read_as_i_over_r_squared() {
    let text = epicycle_io::examples::find("paper").unwrap().toml;
    let mut edited = String::new();
    let mut replaced = 0;
    for line in text.lines() {
        match line
            .strip_prefix("inertia = \"")
            .and_then(|v| v.strip_suffix(" kg m^2\""))
        {
            Some(v) => {
                edited.push_str(&format!("inertia_over_r2 = \"{v} kg\"\n"));
                replaced += 1;
            }
            None => {
                edited.push_str(line);
                edited.push('\n');
            }
        }
    }
    assert_eq!(replaced, 4, "sun, planet, ring and carrier inertias");
    let loaded = epicycle_io::schema::load_str(&edited, "edited").unwrap();
    let g = loaded.gearbox;
    let m = modal::analyse(&Model::new(&g, loaded.settings.model)).unwrap();
    assert_eq!(m.modes.len(), PINNED_INERTIA_OVER_R2.len());
    for (mode, f) in m.modes.iter().zip(PINNED_INERTIA_OVER_R2) {
        assert!(
            (mode.frequency_hz - f).abs() <= 1e-6 * f.max(1.0),
            "{} vs pinned {f}",
            mode.frequency_hz
        );
    }
    // docs/validation.md's list at its printed precision (whole Hz).
    let printed = [
        0.0, 2166.0, 2973.0, 2973.0, 3727.0, 3852.0, 3852.0, 4051.0, 4051.0, 5293.0, 6395.0,
    ];
    for (mode, p) in m.modes.iter().zip(printed) {
        assert!(
            (mode.frequency_hz - p).abs() <= 0.5,
            "{} vs {p}",
            mode.frequency_hz
        );
    }
    // Independent checks: I = (I/r^2) r_b^2 with the base radius r_b = r cos(alpha) for
    // the gears, the carrier radius for the carrier ...
    let table1 = epicycle_io::examples::default_gearbox().gearbox;
    let rb2 = |r: f64| (r * g.pressure_angle.cos()).powi(2);
    assert!((g.sun.inertia - table1.sun.inertia * rb2(g.sun.pitch_radius)).abs() < 1e-15);
    assert!((g.planet.inertia - table1.planet.inertia * rb2(g.planet.pitch_radius)).abs() < 1e-15);
    assert!((g.carrier.inertia - table1.carrier.inertia * g.carrier.radius.powi(2)).abs() < 1e-15);
    // ... and the planet-mode pair is the closed form, as in the literal reading.
    let f = planet_mode_hz(&g);
    assert!((m.modes[7].frequency_hz - f).abs() < 1e-9 * f, "{f}");
}
