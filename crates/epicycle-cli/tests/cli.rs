//! Tests of the `epicycle` binary: outputs of every command, and bad inputs (each exits
//! non-zero with a message on stderr that starts with "error:", never a panic).

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

const PAPER: &str = include_str!("../../../examples/paper.toml");

mod common;
use common::{epicycle, ok};

/// Runs a command that must fail cleanly; returns its stderr (which starts with `error:`).
#[track_caller]
fn fails(args: &[&str]) -> String {
    common::fails_cleanly(args, true)
}

/// A file in the temporary directory, removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, contents: &[u8]) -> TempFile {
        // Unique per process and per call: the tests of this file run in parallel.
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!(
            "epicycle-cli-test-{}-{k}-{name}",
            std::process::id()
        ));
        std::fs::write(&path, contents).expect("temp file written");
        TempFile(path)
    }

    fn arg(&self) -> &str {
        self.0.to_str().expect("UTF-8 temp path")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

// ---------------------------------------------------------------------------------------
// modes
// ---------------------------------------------------------------------------------------

#[test]
fn modes_of_the_default_example_names_the_model() {
    let out = ok(&["modes"]);
    assert!(out.contains("built-in example 'paper'"), "{out}");
    assert!(
        out.contains("model:   paper - the paper's eqs. (1) and (5)"),
        "{out}"
    );
    assert!(out.contains("DOF: 11"), "{out}");
    assert!(out.contains("rigid-body"), "{out}");
    assert!(out.contains("consistency warnings: 6"), "{out}");
}

#[test]
fn modes_with_another_model() {
    let out = ok(&["modes", "--model", "torsional"]);
    assert!(out.contains("model:   torsional"), "{out}");
    assert!(out.contains("DOF: 5"), "{out}");
}

#[test]
fn modes_of_a_built_in_example() {
    let out = ok(&["modes", "--example", "lin-parker-4"]);
    assert!(out.contains("model:   planar"), "{out}");
    assert!(out.contains("DOF: 21"), "{out}");
}

#[test]
fn modes_json_parses() {
    let out = ok(&["modes", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("modes --format json is JSON");
    assert_eq!(v["model"].as_str(), Some("paper"), "{v}");
    let modes = v["modes"].as_array().expect("a modes array");
    assert_eq!(modes.len(), 11);
    for m in modes {
        assert!(
            m["frequency_hz"].as_f64().is_some_and(f64::is_finite),
            "{m}"
        );
        assert!(m["class"].as_str().is_some_and(|c| !c.is_empty()), "{m}");
    }
    assert_eq!(modes[0]["class"].as_str(), Some("rigid-body"));
    assert!(modes[0]["frequency_hz"].as_f64().unwrap().abs() < 1e-3);
    let f: Vec<f64> = modes
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(
        f.windows(2).all(|w| w[0] <= w[1]),
        "frequencies ascending: {f:?}"
    );
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(6));
}

#[test]
fn modes_csv_has_a_header_with_units_and_one_row_per_mode() {
    let out = ok(&["modes", "--format", "csv"]);
    let mut lines = out.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header[0], "mode");
    let col = header
        .iter()
        .position(|h| *h == "frequency_hz")
        .expect("a frequency_hz column");
    assert!(header.contains(&"class"), "{header:?}");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 11, "{out}");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "row {}: {row:?}", i + 1);
        assert_eq!(row[0], (i + 1).to_string());
        let f: f64 = row[col].parse().expect("a frequency");
        assert!(f.is_finite() && f >= 0.0);
    }
    let f_last: f64 = rows[10][col].parse().unwrap();
    assert!(f_last > 1000.0, "{f_last}");
}

#[test]
fn modes_at_a_carrier_speed_with_the_critical_speeds() {
    let out = ok(&[
        "modes",
        "--example",
        "lin-parker-3",
        "--carrier-speed",
        "3000rpm",
    ]);
    assert!(
        out.contains("modes at carrier speed 3000 rpm (carrier frame"),
        "{out}"
    );
    assert!(out.contains("stable at this speed"), "{out}");
    assert!(out.contains("unstable: flutter from"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "modes",
        "--example",
        "lin-parker-5",
        "--carrier-speed",
        "100000rpm",
        "--format",
        "json",
    ]))
    .unwrap();
    assert_eq!(v["frame"].as_str(), Some("carrier"));
    assert_eq!(v["modes"].as_array().unwrap().len(), 24);
    // 100,000 rpm lies in the flutter range that the search finds.
    assert_eq!(v["stable"].as_bool(), Some(false), "{v}");
    let ranges = v["critical_speeds"]["unstable_ranges"].as_array().unwrap();
    let first = &ranges[0];
    assert_eq!(first["kind"].as_str(), Some("flutter"));
    let (from, to) = (
        first["from_rpm"].as_f64().unwrap(),
        first["to_rpm"].as_f64().unwrap(),
    );
    assert!(from < 1e5 && to > 1e5, "{first}");
    assert!(v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m["motion"] == "flutter" && m["growth_rate_per_s"].as_f64().unwrap() > 0.0));
    // The torsional model has nothing for a carrier speed to act on.
    let out = ok(&[
        "modes",
        "--model",
        "torsional",
        "--carrier-speed",
        "3000rpm",
    ]);
    assert!(out.contains("this model has no translations"), "{out}");
    assert!(out.contains("unstable ranges: none"), "{out}");
}

#[test]
fn load_sharing_with_a_pin_error_and_a_tolerance() {
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "load-sharing",
        "--example",
        "lin-parker-4",
        "--torque",
        "500Nm",
        "--pin-error",
        "1:tangential=30um",
        "--tolerance",
        "20um",
        "--samples",
        "500",
        "--format",
        "json",
    ]))
    .unwrap();
    let loads: Vec<f64> = v["sun_planet_load_n"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(loads.len(), 4);
    let k = v["k_gamma"].as_f64().unwrap();
    let mean = loads.iter().sum::<f64>() / 4.0;
    assert!((k - loads.iter().cloned().fold(0.0, f64::max) / mean).abs() < 1e-12);
    assert!(k > 1.0);
    let mc = &v["monte_carlo"];
    assert_eq!(mc["samples"].as_u64(), Some(500));
    assert!(mc["p95"].as_f64().unwrap() >= mc["p50"].as_f64().unwrap());
    // Beside it, the published value for four planets and the share above it.
    assert_eq!(mc["application"]["k_gamma"].as_f64(), Some(1.2));
    assert_eq!(mc["application"]["planets"].as_u64(), Some(4));
    let above = mc["application"]["exceeded_by"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&above));
    assert!(mc["application"]["source"]
        .as_str()
        .unwrap()
        .contains("ABS"));
    // No errors: equal shares; the table says the model and the torque.
    let out = ok(&["load-sharing", "--torque", "100Nm"]);
    assert!(
        out.contains("K_gamma (max / mean): sun-planet 1.0000"),
        "{out}"
    );
    assert!(out.contains("torque 100 N m on the sun"), "{out}");
    // Bad flags together; a model without planet translations refused.
    let err = fails(&[
        "load-sharing",
        "--torque",
        "-5Nm",
        "--tolerance",
        "1m",
        "--samples",
        "0",
    ]);
    assert!(
        err.contains("--torque -5Nm")
            && err.contains("--tolerance 1m")
            && err.contains("--samples 0"),
        "{err}"
    );
    let err = fails(&["load-sharing", "--pin-error", "9:tangential=3um"]);
    assert!(err.contains("the planet must be 1 to 3"), "{err}");
    let err = fails(&["load-sharing", "--model", "torsional"]);
    assert!(err.contains("no planet translations"), "{err}");
}

#[test]
fn load_sharing_with_runout_and_tooth_thickness() {
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "load-sharing",
        "--example",
        "lin-parker-4",
        "--torque",
        "500Nm",
        "--runout",
        "sun:eccentricity=10um,angle=30deg",
        "--runout",
        "2:runout=20um",
        "--tooth-thickness",
        "3:-15um",
        "--runout-tolerance",
        "sun=20um,planets=10um",
        "--thickness-tolerance",
        "30um",
        "--samples",
        "100",
        "--format",
        "json",
    ]))
    .unwrap();
    let rot = &v["rotation"];
    // The sun back after 2 carrier turns (140 / 40 = 3.5), a planet after 5 (2.8): 10.
    assert_eq!(
        rot["period_carrier_revolutions"].as_u64(),
        Some(10),
        "{rot}"
    );
    let k = v["k_gamma"].as_f64().unwrap();
    let curve: Vec<f64> = rot["curve"]["k_gamma"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(curve.iter().all(|c| *c <= k + 1e-12) && rot["k_gamma_min"].as_f64().unwrap() < k);
    assert_eq!(v["runout"][0]["gear"], "sun");
    assert!((v["runout"][0]["angle_deg"].as_f64().unwrap() - 30.0).abs() < 1e-9);
    assert!((v["runout"][1]["eccentricity_m"].as_f64().unwrap() - 10e-6).abs() < 1e-15);
    assert_eq!(v["tooth_thickness_m"][0]["planet"], 3);
    let mc = &v["monte_carlo"];
    assert_eq!(mc["samples"].as_u64(), Some(100));
    assert!((mc["runout_tolerance_m"]["planets"].as_f64().unwrap() - 10e-6).abs() < 1e-15);
    assert!((mc["thickness_tolerance_m"].as_f64().unwrap() - 30e-6).abs() < 1e-15);
    assert!(mc["mean"].as_f64().unwrap() > 1.0);
    // The table says where the worst position is.
    let out = ok(&[
        "load-sharing",
        "--example",
        "lin-parker-3",
        "--runout",
        "ring:eccentricity=5um",
    ]);
    assert!(out.contains("after 1 carrier revolution;"), "{out}");
    assert!(
        out.contains("over the rotation: sun-planet K_gamma"),
        "{out}"
    );
    // Bad specs together, each with its rule; a run-out the model cannot apply refused.
    let err = fails(&[
        "load-sharing",
        "--runout",
        "moon:eccentricity=1um",
        "--runout",
        "sun:angle=3deg",
        "--tooth-thickness",
        "2:1kg",
        "--runout-tolerance",
        "planet=3um",
        "--thickness-tolerance",
        "-1um",
    ]);
    for part in [
        "--runout 'moon:eccentricity=1um': the gear must be sun, ring or a planet 1 to 3",
        "--runout 'sun:angle=3deg': no eccentricity or run-out",
        "--tooth-thickness '2:1kg'",
        "--runout-tolerance 'planet=3um': unknown gear 'planet'",
        "--thickness-tolerance '-1um': a tolerance is at least 0",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    let err = fails(&["load-sharing", "--runout", "sun:eccentricity=10um"]);
    assert!(err.contains("does not translate the sun"), "{err}");
}

#[test]
fn forced_response_over_a_speed_range() {
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "response",
        "--example",
        "lin-parker-3",
        "--speed",
        "1000rpm..4000rpm",
        "--points",
        "40",
        "--torque",
        "200Nm",
        "--format",
        "json",
    ]))
    .unwrap();
    let r = &v["response"];
    let meshes = r["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 6);
    assert_eq!(r["sun_rpm"].as_array().unwrap().len(), 40);
    assert_eq!(r["unstable"].as_array().unwrap().len(), 40);
    // The mean quasi-static mesh forces are the quasi-static load sharing's (another
    // module: the static solution at the mean stiffness), equal on equally spaced planets.
    let shares: serde_json::Value = serde_json::from_str(&ok(&[
        "load-sharing",
        "--example",
        "lin-parker-3",
        "--torque",
        "200Nm",
        "--format",
        "json",
    ]))
    .unwrap();
    let sun = shares["sun_planet_load_n"][0].as_f64().unwrap();
    for m in &meshes[..3] {
        let w = m["static_force_n"].as_f64().unwrap();
        assert!((w - sun).abs() < 1e-6 * sun, "{w} {sun}");
        for k in m["dynamic_factor"].as_array().unwrap() {
            assert!(k.as_f64().unwrap() >= 1.0);
        }
    }
    // CSV: a row per speed; the table names the settings.
    let csv = ok(&[
        "response",
        "--points",
        "25",
        "--format",
        "csv",
        "--no-stability",
    ]);
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 26, "{csv}");
    assert!(rows[0].starts_with(
        "sun_rpm,mesh_hz,truncation,resolved,contact_loss,sun_planet_mesh_1_max_force_n"
    ));
    let table = ok(&["response", "--points", "50"]);
    assert!(
        table.contains("torque 100 N m on the sun; rectangular waveform"),
        "{table}"
    );
    assert!(
        table.contains("peaks of the largest dynamic factor"),
        "{table}"
    );
    // Bad flags together.
    let err = fails(&[
        "response",
        "--speed",
        "0rpm..100rpm",
        "--points",
        "1",
        "--harmonics",
        "0",
        "--torque",
        "-5Nm",
    ]);
    for flag in ["--speed", "--points 1", "--harmonics 0", "--torque -5Nm"] {
        assert!(err.contains(flag), "{flag}: {err}");
    }
    // A damaged tooth makes the base period long: too many harmonics for it are refused
    // with the rule and the most it takes.
    let text =
        ok(&["example", "paper"]) + "\n[mesh_variation.damage]\ngear = \"ring\"\ndepth = 0.3\n";
    let path = std::env::temp_dir().join(format!("epicycle-response-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let err = fails(&["response", path.to_str().unwrap(), "--points", "2"]);
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("unknowns at each speed") && err.contains("keep at most 2 harmonics"),
        "{err}"
    );
}

#[test]
fn contact_response_folds_and_jumps() {
    let text = ok(&["example", "paper"])
        .replace("# [mesh_variation]", "[mesh_variation]")
        .replace("# eps = 1e-3", "eps = 0.2")
        .replace("damping_ratio = 0.01", "damping_ratio = 0.02");
    let text = text.replacen("# waveform = \"rectangular\"", "waveform = \"cosine\" #", 1);
    let path = std::env::temp_dir().join(format!("epicycle-contact-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "response",
        path.to_str().unwrap(),
        "--contact",
        "--speed",
        "180rpm..260rpm",
        "--format",
        "json",
    ]))
    .unwrap();
    let r = &v["contact_response"];
    let folds = r["folds"].as_array().unwrap();
    assert_eq!(folds.len(), 2, "{folds:?}");
    // Softening: the up-sweep jumps at the higher speed, the down-sweep at the lower.
    assert_eq!(folds[0]["sweep"], "up-sweep");
    assert_eq!(folds[1]["sweep"], "down-sweep");
    assert!(folds[0]["sun_rpm"].as_f64().unwrap() > folds[1]["sun_rpm"].as_f64().unwrap());
    let separated: Vec<f64> = r["separated"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(separated.iter().any(|&s| s > 0.3));
    let table = ok(&[
        "response",
        path.to_str().unwrap(),
        "--contact",
        "--speed",
        "180rpm..260rpm",
    ]);
    assert!(
        table.contains("the up-sweep jumps here") && table.contains("UNSTABLE"),
        "{table}"
    );
    let err = fails(&["response", "--backlash", "50um"]);
    assert!(err.contains("backlash needs --contact"), "{err}");
    // The contact analysis takes an unloaded transmission error into its contact law.
    let te = ok(&[
        "response",
        path.to_str().unwrap(),
        "--contact",
        "--speed",
        "180rpm..200rpm",
        "--transmission-error",
        "1um",
        "--no-stability",
    ]);
    assert!(
        te.contains("unloaded transmission error 1.000 um (peak) at the mesh frequency"),
        "{te}"
    );
    let err = fails(&["response", "--contact", "--transmission-error", "-1um"]);
    assert!(err.contains("--transmission-error -1e-6 m"), "{err}");
    let out = ok(&["response", "--transmission-error", "2um", "--points", "20"]);
    assert!(
        out.contains("unloaded transmission error 2.000 um"),
        "{out}"
    );
    // Peaks at mesh harmonics 1, 2, 3; one above the harmonics kept is refused.
    let out = ok(&[
        "response",
        "--transmission-error",
        "2um,0.5um,0.2um",
        "--points",
        "20",
    ]);
    assert!(
        out.contains("2.000, 0.500, 0.200 um (peaks) at mesh harmonics 1, 2, 3"),
        "{out}"
    );
    let err = fails(&[
        "response",
        "--transmission-error",
        "2um,0.5um,0.2um",
        "--harmonics",
        "2",
    ]);
    assert!(
        err.contains("--transmission-error[3]") && err.contains("above the 2 mesh harmonics kept"),
        "{err}"
    );
    let err = fails(&[
        "response",
        path.to_str().unwrap(),
        "--contact",
        "--backlash",
        "-1um",
    ]);
    assert!(err.contains("--backlash -1um"), "{err}");
    // Planet-bearing clearance: in the table's settings and columns; refused without
    // --contact, for the torsional model (no planet bearings) and beyond the module.
    let out = ok(&[
        "response",
        path.to_str().unwrap(),
        "--contact",
        "--speed",
        "190rpm..195rpm",
        "--bearing-clearance",
        "20um",
        "--no-stability",
    ]);
    assert!(
        out.contains("planet-bearing radial clearance 20.0 um") && out.contains("off pin"),
        "{out}"
    );
    let err = fails(&["response", "--bearing-clearance", "20um"]);
    assert!(err.contains("bearing-clearance needs --contact"), "{err}");
    let p = path.to_str().unwrap();
    let err = fails(&[
        "response",
        p,
        "--contact",
        "--model",
        "torsional",
        "--bearing-clearance",
        "20um",
    ]);
    assert!(
        err.contains("--bearing-clearance")
            && err.contains("the torsional model has no planet bearings"),
        "{err}"
    );
    let err = fails(&["response", p, "--contact", "--bearing-clearance", "1m"]);
    assert!(err.contains("at most the smallest module"), "{err}");
    std::fs::remove_file(&path).ok();
}

#[test]
fn bad_carrier_speeds_are_refused_together() {
    let err = fails(&[
        "modes",
        "--carrier-speed",
        "-5rpm",
        "--critical-up-to",
        "0rpm",
    ]);
    assert!(
        err.contains("--carrier-speed -5rpm: the carrier speed must be zero or positive"),
        "{err}"
    );
    assert!(
        err.contains("--critical-up-to 0rpm: the carrier speed must be positive"),
        "{err}"
    );
    let err = fails(&["modes", "--carrier-speed", "1e9rpm"]);
    assert!(err.contains("carrier speeds must be at most"), "{err}");
    let err = fails(&["modes", "--carrier-speed", "3 m"]);
    assert!(err.contains("--carrier-speed 3 m"), "{err}");
}

#[test]
fn modes_of_an_unknown_format_is_a_clap_error() {
    let err = fails(&["modes", "--format", "xml"]);
    assert!(err.contains("xml"), "{err}");
}

// ---------------------------------------------------------------------------------------
// check
// ---------------------------------------------------------------------------------------

#[test]
fn check_prints_the_warnings() {
    let out = ok(&["check"]);
    assert!(out.contains("built-in example 'paper': valid gearbox 'Paper case study (Table 1 as printed)' (3 planets, model paper, 11 DOF)"), "{out}");
    assert!(out.contains("6 consistency warnings:"), "{out}");
    for needle in [
        "  - ring.teeth: Z_r = 73 but Z_s + 2 Z_p = 71",
        "  - ring.pitch_radius: r_r = 149.000 mm but r_s + 2 r_p = 68.850 mm",
        "  - module: the three gears' modules (2 r / Z) differ",
        "  - sun.inertia: sun inertia",
        "  - planet.inertia: planet inertia",
        "  - ring.inertia: ring inertia",
    ] {
        assert!(out.contains(needle), "missing `{needle}` in:\n{out}");
    }
}

#[test]
fn check_of_a_consistent_example_has_no_warnings() {
    let out = ok(&["check", "--example", "lin-parker-4"]);
    assert!(
        out.contains(
            "valid gearbox 'Lin & Parker (1999), N = 4' (4 planets, model planar, 21 DOF)"
        ),
        "{out}"
    );
    assert!(out.contains("no consistency warnings"), "{out}");
}

#[test]
fn check_of_an_assembly_problem_warns() {
    let file = TempFile::new(
        "five.toml",
        PAPER.replace("count = 3", "count = 5").as_bytes(),
    );
    let out = ok(&["check", file.arg()]);
    assert!(
        out.contains("planets.count: (Z_s + Z_r) / n = 96 / 5 is not an integer"),
        "{out}"
    );
}

#[test]
fn check_with_model_override() {
    let out = ok(&["check", "--model", "paper-consistent"]);
    assert!(out.contains("model paper-consistent, 11 DOF"), "{out}");
}

// ---------------------------------------------------------------------------------------
// example
// ---------------------------------------------------------------------------------------

#[test]
fn example_paper_is_the_file_and_reloads() {
    let out = ok(&["example", "paper"]);
    assert_eq!(out, PAPER);
    let file = TempFile::new("paper.toml", out.as_bytes());
    let checked = ok(&["check", file.arg()]);
    assert!(
        checked.starts_with(&format!("{}: valid gearbox", file.arg())),
        "{checked}"
    );
    assert!(checked.contains("6 consistency warnings:"), "{checked}");
}

#[test]
fn every_example_reloads() {
    for name in ["paper", "lin-parker-3", "lin-parker-4", "lin-parker-5"] {
        let out = ok(&["example", name]);
        let file = TempFile::new(&format!("{name}.toml"), out.as_bytes());
        let checked = ok(&["check", file.arg()]);
        assert!(checked.contains("valid gearbox"), "{name}: {checked}");
        ok(&["modes", file.arg()]);
    }
}

#[test]
fn example_without_a_name_lists_the_examples() {
    let out = ok(&["example"]);
    assert!(out.starts_with("built-in examples"), "{out}");
    for name in ["paper", "lin-parker-3", "lin-parker-4", "lin-parker-5"] {
        assert!(
            out.lines()
                .any(|l| l.trim_start().starts_with(&format!("{name} "))),
            "no `{name}` in:\n{out}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// equations
// ---------------------------------------------------------------------------------------

#[test]
fn equations_text_has_the_psi_equation_and_the_typo_notes() {
    let out = ok(&["equations"]);
    assert!(
        out.contains("coordinates (11 DOF): phi, psi, theta_1, x_1, y_1"),
        "{out}"
    );
    let psi = out
        .lines()
        .find(|l| l.trim_start().starts_with("[psi]"))
        .expect("a line for psi");
    assert!(psi.contains("(I_c + 3 m_p r_c^2) psi''"), "{psi}");
    assert!(psi.ends_with("= 0"), "{psi}");
    assert!(out.contains("\nnotes:\n"), "{out}");
    assert!(out.contains("contain typos, corrected here"), "{out}");
    assert!(
        out.contains("eq. (2): 'r_s theta' should be 'r_s phi'"),
        "{out}"
    );
    assert!(out.contains("lacks the factor n"), "{out}");
}

#[test]
fn equations_latex_is_an_align_environment() {
    let out = ok(&["equations", "--format", "latex"]);
    assert!(out.contains("\\begin{align}"), "{out}");
    assert!(out.trim_end().ends_with("\\end{align}"), "{out}");
    assert!(out.contains("\\ddot{\\psi}"), "{out}");
    assert!(out.contains("&= 0 && (\\psi)"), "{out}");
}

#[test]
fn equations_json_parses() {
    let out = ok(&["equations", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("equations --format json is JSON");
    let coords = v["coordinates"].as_array().expect("coordinates");
    assert_eq!(coords.len(), 11);
    assert_eq!(coords[1].as_str(), Some("psi"));
}

// ---------------------------------------------------------------------------------------
// Bad inputs: non-zero exit, "error: ..." on stderr, no panic
// ---------------------------------------------------------------------------------------

#[test]
fn a_nonexistent_file() {
    let path = std::env::temp_dir().join("epicycle-cli-test-does-not-exist.toml");
    let path = path.to_str().unwrap();
    let err = fails(&["modes", path]);
    assert!(
        err.starts_with(&format!("error: cannot read {path}: ")),
        "{err}"
    );
    assert_eq!(epicycle(&["check", path]).code, Some(2));
}

#[test]
fn a_directory_instead_of_a_file() {
    let dir = std::env::temp_dir();
    let err = fails(&["check", dir.to_str().unwrap()]);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn a_file_that_is_not_utf8() {
    let file = TempFile::new("latin1.toml", b"name = \"Getriebe \xe4\"\n");
    let err = fails(&["check", file.arg()]);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn invalid_toml() {
    let file = TempFile::new("syntax.toml", b"schema_version = 1\n[sun\nteeth = 23\n");
    let err = fails(&["check", file.arg()]);
    assert!(
        err.starts_with(&format!("error: {} is not valid TOML: ", file.arg())),
        "{err}"
    );
    assert!(err.contains("line 2"), "{err}");
    assert_eq!(epicycle(&["modes", file.arg()]).code, Some(2));
}

#[test]
fn a_file_with_errors_lists_every_error() {
    let text = PAPER
        .replace("mass = \"309 g\"", "mass = \"0 g\"")
        .replace("damping_ratio = 0.01", "damping_ratio = 1.5")
        .replace("pressure_angle = \"20 deg\"", "pressure_angle = \"60 deg\"");
    let file = TempFile::new("errors.toml", text.as_bytes());
    for command in ["check", "modes", "equations"] {
        let err = fails(&[command, file.arg()]);
        assert!(
            err.starts_with(&format!("error: {}: 3 errors in the gearbox:", file.arg())),
            "{err}"
        );
        assert!(
            err.contains("\n  - sun.mass: must be positive, got \"0 g\""),
            "{err}"
        );
        assert!(
            err.contains("\n  - damping_ratio: must lie in [0, 1), got 1.5"),
            "{err}"
        );
        assert!(
            err.contains(
                "\n  - pressure_angle: must lie strictly between 0 deg and 45 deg, got \"60 deg\""
            ),
            "{err}"
        );
        assert_eq!(epicycle(&[command, file.arg()]).code, Some(2));
    }
}

#[test]
fn a_file_with_schema_errors() {
    let text = PAPER
        .replace("teeth = 23", "teeth = 23\ncolour = \"red\"")
        .replace("\"1816 g\"", "\"1816 furlong\"");
    let file = TempFile::new("schema.toml", text.as_bytes());
    let err = fails(&["check", file.arg()]);
    assert!(err.contains("2 errors in the gearbox:"), "{err}");
    assert!(
        err.contains("sun.colour: unknown key; expected one of:"),
        "{err}"
    );
    assert!(
        err.contains("planet.mass: unknown unit 'furlong', got \"1816 furlong\""),
        "{err}"
    );
}

#[test]
fn an_unknown_example() {
    let err = fails(&["example", "nope"]);
    assert_eq!(err.trim_end(), "error: unknown example 'nope'; the examples are: paper, lin-parker-3, lin-parker-4, lin-parker-5");
    assert_eq!(epicycle(&["example", "nope"]).code, Some(2));
    let err = fails(&["modes", "--example", "nope"]);
    assert!(
        err.starts_with("error: unknown example 'nope'; the examples are: paper,"),
        "{err}"
    );
}

#[test]
fn an_unknown_model() {
    let err = fails(&["modes", "--model", "lumped"]);
    assert_eq!(err.trim_end(), "error: --model: unknown model 'lumped'; expected one of: paper, paper-consistent, planar, torsional");
    assert_eq!(epicycle(&["modes", "--model", "lumped"]).code, Some(2));
}

#[test]
fn an_unknown_subcommand() {
    let err = fails(&["resonate"]);
    assert!(err.contains("unrecognized subcommand 'resonate'"), "{err}");
}

#[test]
fn no_subcommand_prints_the_usage_and_fails() {
    // clap's "subcommand required" prints the help (not an "error:" line) and exits 2.
    let r = epicycle(&[]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("Usage: epicycle <COMMAND>"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
}

#[test]
fn a_file_and_an_example_conflict() {
    let err = fails(&["modes", "examples/paper.toml", "--example", "paper"]);
    assert!(err.contains("cannot be used with"), "{err}");
}

#[test]
fn planar_model_on_the_paper_example_needs_a_carrier_mass() {
    let err = fails(&["modes", "--model", "planar"]);
    assert_eq!(
        err.trim_end(),
        "error: built-in example 'paper' with --model planar: 1 error in the gearbox:\n  - carrier.mass: the planar model needs the carrier's mass, got missing"
    );
    assert_eq!(epicycle(&["modes", "--model", "planar"]).code, Some(2));
    // With a carrier mass, the planar model runs on the paper's data.
    let file = TempFile::new(
        "planar.toml",
        PAPER
            .replace("[carrier]", "[carrier]\nmass = \"5 kg\"")
            .as_bytes(),
    );
    let out = ok(&["modes", file.arg(), "--model", "planar"]);
    assert!(out.contains("model:   planar"), "{out}");
}
