//! `epicycle report` end to end: output folders, --force, --quiet, --fe, bad options.

mod common;

use common::{output as run, temp_dir};
use std::process::Output;

const QUICK: [&str; 4] = ["--grid", "8x6", "--duration", "0.1s"];

fn report(out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["report", "-o", out];
    args.extend(QUICK);
    args.extend(extra);
    run(&args)
}

fn fails(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "should fail with status 2: {err}");
    assert!(err.starts_with("error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn creates_nested_folders_prints_the_page_and_is_quiet_off_a_terminal() {
    let dir = temp_dir("report-cli", "nested");
    let out = dir.join("a/b/report");
    let o = report(out.to_str().unwrap(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = out.join("report.html");
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        html.to_str().unwrap()
    );
    assert!(html.is_file());
    assert!(out.join("figures/campbell.svg").is_file());
    assert!(out.join("figures/campbell.png").is_file());
    // Standard error is not a terminal here: a summary line, no progress bar.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("wrote "), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn never_writes_into_a_non_empty_folder_without_force() {
    let dir = temp_dir("report-cli", "force");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("report.html"), "the user's file").unwrap();
    let d = dir.to_str().unwrap();
    let err = fails(&report(d, &[]));
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("report.html")).unwrap(),
        "the user's file"
    );
    let o = report(d, &["--force", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.stderr.is_empty(),
        "--quiet: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(std::fs::read_to_string(dir.join("report.html"))
        .unwrap()
        .starts_with("<!DOCTYPE html>"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_bad_option_is_reported_at_once() {
    let dir = temp_dir("report-cli", "bad");
    let err = fails(&run(&[
        "report",
        "-o",
        dir.to_str().unwrap(),
        "--grid",
        "1x1",
        "--eps",
        "0..2",
        "--duration",
        "soon",
        "--speed",
        "-5rpm",
        "--fault",
        "gear-explodes",
        "--range",
        "10rpm..5rpm",
    ]));
    for part in [
        "--grid 1x1",
        "--eps 0..2",
        "--duration soon",
        "--speed -5rpm",
        "--fault",
        "--range 10rpm..5rpm",
    ] {
        assert!(err.contains(part), "{part} in {err}");
    }
    assert!(!dir.exists(), "nothing written");
}

#[test]
fn fe_results_become_a_table_and_a_missing_fe_folder_is_an_input_error() {
    let dir = temp_dir("report-cli", "fe");
    let fe = dir.join("fe");
    let missing = fails(&report(
        dir.join("out1").to_str().unwrap(),
        &["--fe", fe.to_str().unwrap()],
    ));
    assert!(
        missing.contains("fe.json") && missing.contains("epicycle fe -o"),
        "{missing}"
    );
    std::fs::create_dir_all(&fe).unwrap();
    std::fs::write(fe.join("fe.json"), "{\"comparison\": 3}").unwrap();
    let wrong = fails(&report(
        dir.join("out2").to_str().unwrap(),
        &["--fe", fe.to_str().unwrap()],
    ));
    assert!(wrong.contains("comparison.rows"), "{wrong}");
    std::fs::write(
        fe.join("fe.json"),
        r#"{"comparison": {"rows": [
            {"mode": 1, "frequency_hz": 1234.5678, "effective_mass_ratio_rz": 0.25,
             "best_match": {"lumped_mode": 2, "lumped_hz": 1200.25, "difference_percent": 2.86, "mac": 0.912},
             "geometry_match": {"lumped_mode": 2, "lumped_hz": 1187.5, "difference_percent": 3.96, "mac": 0.91},
             "description": "sun rotation"}
        ]}, "loaded": {"torque": 102.94}}"#,
    )
    .unwrap();
    let out = dir.join("out3");
    let o = report(out.to_str().unwrap(), &["--fe", fe.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for part in [
        "1234.57",
        "1200.25",
        "2.9",
        "0.912",
        "sun rotation",
        "paper&#39;s FE mode",
        "242.06",
        "334.025",
        "0.9795",
        "here FE mode 1 (1234.57 Hz) carries the most, 0.250",
        "1187.50",
        "4.0",
        "under 102.9 N m on the sun",
    ] {
        assert!(html.contains(part), "{part} in the FE table");
    }
    // The paper's Table 5 is not placed beside the FE rows by index (no mode-to-mode match).
    assert!(
        !html.contains("paper, Table 5 FE (Hz)"),
        "a by-index column"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
