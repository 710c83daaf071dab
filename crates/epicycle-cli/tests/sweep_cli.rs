//! Tests of `epicycle sweep`: a study run into a folder, a restart, a bad study file and
//! a folder of another study.

use std::path::{Path, PathBuf};

mod common;
use common::{epicycle, ok_run, temp_dir};

/// A study of three variants of the Lin & Parker example, two rows per file.
const STUDY: &str = r#"
schema_version = 1
name = "ring mesh"
example = "lin-parker-3"
rows_per_file = 2

[[vary]]
field = "mesh.ring_planet"
values = ["4e8 N/m", "5e8 N/m", "6e8 N/m"]

[analyses]
modes = true
"#;

/// A folder holding `study.toml` with `text`; returns the folder and the study's path.
fn study_dir(name: &str, text: &str) -> (PathBuf, String) {
    let d = temp_dir("sweep-cli", name);
    std::fs::create_dir_all(&d).expect("the test folder");
    let p = d.join("study.toml");
    std::fs::write(&p, text).expect("the study file");
    let s = p.to_str().expect("UTF-8 temp path").to_string();
    (d, s)
}

fn arg(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

/// The Parquet files of a folder, by name.
fn parts(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("the output folder")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|n| n.starts_with("part-") && n.ends_with(".parquet"))
        .collect();
    v.sort();
    v
}

#[test]
fn sweep_writes_the_files_and_a_second_run_skips_them() {
    let (d, study) = study_dir("writes", STUDY);
    let out = d.join("out");
    let r = ok_run(&["sweep", &study, "-o", arg(&out)]);
    assert_eq!(
        parts(&out),
        ["part-0000000000.parquet", "part-0000000002.parquet"]
    );
    for f in ["_study.toml", "_study.json"] {
        assert!(out.join(f).is_file(), "{f} is missing");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("_study.toml")).unwrap(),
        STUDY
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("_study.json")).unwrap())
            .expect("the manifest is JSON");
    assert_eq!(manifest["study"], "ring mesh");
    assert_eq!(manifest["variants"], 3);
    assert_eq!(manifest["files"], 2);
    assert!(
        r.stderr.contains(
            "ring mesh: 3 variants (3 computed, 0 already written), 0 failed; 2 Parquet files in"
        ),
        "{}",
        r.stderr
    );
    assert!(r.stdout.is_empty(), "{}", r.stdout);

    // The same study again: nothing to compute, the files stay.
    let before: Vec<Vec<u8>> = parts(&out)
        .iter()
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect();
    let r = ok_run(&["sweep", &study, "-o", arg(&out)]);
    assert!(
        r.stderr.contains("(0 computed, 3 already written)"),
        "{}",
        r.stderr
    );
    let after: Vec<Vec<u8>> = parts(&out)
        .iter()
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect();
    assert_eq!(before, after);

    // One part lost: only its row is computed. --quiet prints nothing.
    std::fs::remove_file(out.join("part-0000000002.parquet")).unwrap();
    let r = ok_run(&["sweep", &study, "-o", arg(&out), "--quiet"]);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    assert_eq!(parts(&out).len(), 2);
    assert_eq!(
        std::fs::read(out.join("part-0000000002.parquet")).unwrap(),
        before[1]
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_bad_study_exits_2_naming_every_field_path() {
    let (d, study) = study_dir(
        "bad",
        r#"
schema_version = 1
example = "paper"
bogus = 1
samples = 10
[[vary]]
field = "mesh.sun_plant"
values = [1e8]
[[vary]]
field = "mesh.ring_planet"
values = [1e8]
uniform = { low = 1e8, high = 2e8 }
[analyses]
frequencies = true
"#,
    );
    let out = d.join("out");
    let r = epicycle(&["sweep", &study, "-o", arg(&out)]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.starts_with("error:"), "{}", r.stderr);
    assert!(r.stderr.contains("5 errors in the study"), "{}", r.stderr);
    for path in [
        "  - bogus:",
        "  - samples:",
        "  - vary[0].field:",
        "  - vary[1]:",
        "  - analyses.frequencies:",
    ] {
        assert!(
            r.stderr.contains(path),
            "{path} is not named:\n{}",
            r.stderr
        );
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(!out.exists(), "nothing is written for a bad study");

    // A study file that is not TOML, or not there.
    std::fs::write(&study, "vary = [").unwrap();
    let r = epicycle(&["sweep", &study, "-o", arg(&out)]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("is not valid TOML"), "{}", r.stderr);
    let missing = d.join("missing.toml");
    let r = epicycle(&["sweep", arg(&missing), "-o", arg(&out)]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("missing.toml"), "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn another_studys_folder_exits_2_unless_forced() {
    let (d, study) = study_dir("other", STUDY);
    let out = d.join("out");
    ok_run(&["sweep", &study, "-o", arg(&out), "--quiet"]);
    assert_eq!(parts(&out).len(), 2);
    // Another study (one file of three rows) into the same folder.
    std::fs::write(
        &study,
        STUDY.replace("rows_per_file = 2", "rows_per_file = 5"),
    )
    .unwrap();
    let r = epicycle(&["sweep", &study, "-o", arg(&out)]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.starts_with("error:"), "{}", r.stderr);
    assert!(r.stderr.contains("another study"), "{}", r.stderr);
    assert!(r.stderr.contains("--force"), "{}", r.stderr);
    assert_eq!(parts(&out).len(), 2, "a refused run changes nothing");
    let r = ok_run(&["sweep", &study, "-o", arg(&out), "--force"]);
    assert!(
        r.stderr.contains("(3 computed, 0 already written)"),
        "{}",
        r.stderr
    );
    assert_eq!(parts(&out), ["part-0000000000.parquet"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_dry_run_prints_the_manifest_and_writes_nothing() {
    let (d, s) = study_dir("dry-run", STUDY);
    let out = d.join("out");
    let r = epicycle(&["sweep", &s, "-o", arg(&out), "--dry-run"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let m: serde_json::Value = serde_json::from_str(&r.stdout).expect("the manifest is JSON");
    assert_eq!(m["variants"], 3);
    assert_eq!(m["files"], 2);
    assert_eq!(m["parameters"][0]["column"], "mesh.ring_planet");
    assert_eq!(m["parameters"][0]["unit"], "N/m");
    assert_eq!(m["outputs"][0]["column"], "modes.frequencies_hz");
    assert!(!out.exists(), "a dry run writes nothing");
    // A bad study is still refused, exit 2.
    let (_, bad) = study_dir("dry-run-bad", &STUDY.replace("modes = true", "modes = 3"));
    let r = epicycle(&["sweep", &bad, "--dry-run"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("analyses.modes"), "{}", r.stderr);
}
