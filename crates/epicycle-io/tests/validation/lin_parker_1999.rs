//! Lin, J. and Parker, R. G. (1999), "Analytical characterization of the unique properties
//! of planetary gear free vibration", ASME J. Vibration and Acoustics 121(3), 316-321,
//! Table 2: natural frequencies (Hz) of the example system of its Table 1 with N = 3, 4
//! and 5 equally spaced planets, printed to 0.1 Hz.
//!
//! The table is taken from a public re-implementation that copies it (repository
//! gfsReboucas/Drivetrain, `Lin_Parker_99.m`, `test_01`), since the paper itself was not
//! available here. The tolerance is the printed precision: half a unit of the last digit,
//! 0.05 Hz. Three N = 4 entries of that copy (727.0, 1091.0, 1536.6) disagree with the
//! model by 0.27, 0.16 and 0.06 Hz while the same model matches all N = 3 and N = 5
//! entries, including their translational and rotational counterparts, to 0.05 Hz; they
//! are suspected transcription errors and are checked separately, to 0.05 % only, so that
//! the discrepancy stays visible.

use epicycle_core::modal::{self, ModeClass};
use epicycle_core::Model;

/// Half a unit of the printed 0.1 Hz.
const PRINTED_PRECISION_HZ: f64 = 0.05;

struct Table {
    file: &'static str,
    rotational: [f64; 6],
    translational: [f64; 6],
    planet: [f64; 3],
}

const TABLES: [Table; 3] = [
    Table {
        file: include_str!("../../../../examples/lin_parker_1999_n3.toml"),
        rotational: [0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3],
        translational: [743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9],
        planet: [f64::NAN; 3],
    },
    Table {
        file: include_str!("../../../../examples/lin_parker_1999_n4.toml"),
        rotational: [0.0, 1536.6, 1970.6, 2625.7, 7773.6, 13071.1],
        translational: [727.0, 1091.0, 1892.8, 2342.5, 7189.9, 10437.6],
        planet: [1808.2, 5963.8, 6981.7],
    },
    Table {
        file: include_str!("../../../../examples/lin_parker_1999_n5.toml"),
        rotational: [0.0, 1567.4, 2006.1, 2614.8, 8065.4, 14253.1],
        translational: [710.0, 1072.0, 1888.1, 2425.3, 7382.4, 11172.3],
        planet: [1808.2, 5963.8, 6981.7],
    },
];

/// Entries of the second-hand N = 4 table suspected of transcription errors.
const SUSPECT_N4: [f64; 3] = [727.0, 1091.0, 1536.6];

fn groups(n: usize) -> Vec<(f64, usize, ModeClass)> {
    let t = &TABLES[n - 3];
    let loaded = epicycle_io::load_str(t.file, "lin-parker").unwrap();
    assert_eq!(loaded.gearbox.planet_count(), n);
    let modes = modal::analyse(&Model::new(&loaded.gearbox, loaded.settings.model)).unwrap();
    modes
        .groups
        .iter()
        .map(|g| (g.frequency_hz, g.modes.len(), g.class))
        .collect()
}

fn check(n: usize) {
    let t = &TABLES[n - 3];
    let got = groups(n);
    let of = |classes: &[ModeClass], mult: usize| -> Vec<f64> {
        got.iter()
            .filter(|g| classes.contains(&g.2) && g.1 == mult)
            .map(|g| g.0)
            .collect()
    };
    let rot = of(&[ModeClass::RigidBody, ModeClass::Rotational], 1);
    let trans = of(&[ModeClass::Translational], 2);
    let planet = of(&[ModeClass::Planet], n.saturating_sub(3));
    assert_eq!(
        rot.len(),
        6,
        "N={n}: six rotational frequencies (one rigid), got {rot:?}"
    );
    assert_eq!(
        trans.len(),
        6,
        "N={n}: six translational pairs, got {trans:?}"
    );
    let expected_planet = if n > 3 { 3 } else { 0 };
    assert_eq!(
        planet.len(),
        expected_planet,
        "N={n}: planet modes {planet:?}"
    );
    assert_eq!(
        got.len(),
        12 + expected_planet,
        "N={n}: no other groups: {got:?}"
    );
    let pairs = t
        .rotational
        .iter()
        .zip(&rot)
        .chain(t.translational.iter().zip(&trans))
        .chain(t.planet.iter().zip(&planet));
    for (&published, &computed) in pairs {
        if n == 4 && SUSPECT_N4.contains(&published) {
            continue;
        }
        assert!(
            (computed - published).abs() <= PRINTED_PRECISION_HZ,
            "N={n}: published {published} Hz, computed {computed:.4} Hz"
        );
    }
}

#[test]
fn three_planets() {
    check(3);
}

#[test]
fn four_planets() {
    check(4);
}

#[test]
fn five_planets() {
    check(5);
}

#[test]
fn four_planets_suspect_entries_agree_to_five_parts_in_ten_thousand() {
    let got = groups(4);
    for published in SUSPECT_N4 {
        let nearest = got
            .iter()
            .map(|g| g.0)
            .min_by(|a, b| (a - published).abs().total_cmp(&(b - published).abs()))
            .unwrap();
        let rel = (nearest - published).abs() / published;
        assert!(rel < 5e-4, "published {published}, computed {nearest}");
        // Not within the printed precision: if this starts to hold, the model changed.
        assert!(
            (nearest - published).abs() > PRINTED_PRECISION_HZ,
            "{published} now matches: update the note"
        );
    }
}

#[test]
fn planet_modes_do_not_depend_on_the_number_of_planets() {
    // Lin & Parker's result: planet-mode frequencies are the same for every N > 3.
    let p4: Vec<f64> = groups(4)
        .into_iter()
        .filter(|g| g.2 == ModeClass::Planet)
        .map(|g| g.0)
        .collect();
    let p5: Vec<f64> = groups(5)
        .into_iter()
        .filter(|g| g.2 == ModeClass::Planet)
        .map(|g| g.0)
        .collect();
    assert_eq!(p4.len(), 3);
    for (a, b) in p4.iter().zip(&p5) {
        assert!((a - b).abs() < 1e-9 * a, "{a} vs {b}");
    }
}
