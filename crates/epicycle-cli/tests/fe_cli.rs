//! `epicycle fe` end to end (needs `gmsh` and `ccx`: Debian packages `gmsh` and
//! `calculix-ccx`; without them the run test fails, naming them).

mod common;

use common::{command as epicycle, temp_dir};
use std::process::Output;

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

#[test]
fn fe_writes_its_files_and_the_tables() {
    let dir = temp_dir("fe-cli", "run");
    let o = epicycle()
        .args([
            "fe",
            "--modes",
            "3",
            "--size",
            "10mm",
            "--contact-size",
            "2.5mm",
            "--no-carrier",
            "-o",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("Table 5 analogue") && out.contains("Table 6 analogue"),
        "{out}"
    );
    assert!(
        out.contains("adjusted: Z_r = 73 is not Z_s + 2 Z_p"),
        "{out}"
    );
    assert!(
        err.contains("fe: mesh:") && err.contains("fe: solving 3 modes"),
        "{err}"
    );
    for f in [
        "gearbox.geo",
        "mesh.inp",
        "deck.inp",
        "sets.inp",
        "deck.dat",
        "deck.frd",
        "fe.json",
        "fe.txt",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fe.json")).unwrap()).unwrap();
    assert_eq!(json["results"]["modes"].as_array().unwrap().len(), 3);
    assert!(
        json["comparison"]["rows"][0]["frequency_hz"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // A second run into the same folder needs --force.
    let o = epicycle()
        .args(["fe", "--modes", "3", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--force"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fe_bad_options_are_all_reported() {
    let o = epicycle()
        .args([
            "fe",
            "--size",
            "-2mm",
            "--modes",
            "0",
            "--order",
            "3",
            "--face-width",
            "3 kg",
        ])
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for want in ["--size -2mm", "--modes 0", "--order 3", "--face-width 3 kg"] {
        assert!(err.contains(want), "{want} not in {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn fe_without_the_programs_names_the_packages() {
    let empty = temp_dir("fe-cli", "nopath");
    std::fs::create_dir_all(&empty).unwrap();
    let dir = temp_dir("fe-cli", "nopath-out");
    let o = epicycle()
        .env("PATH", &empty)
        .args(["fe", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("install the Debian package `gmsh`"), "{err}");
    // With gmsh found but not ccx, the message names calculix-ccx.
    let gmsh_only = temp_dir("fe-cli", "gmsh-only");
    std::fs::create_dir_all(&gmsh_only).unwrap();
    std::os::unix::fs::symlink("/usr/bin/gmsh", gmsh_only.join("gmsh")).unwrap();
    let o = epicycle()
        .env("PATH", &gmsh_only)
        .args(["fe", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert!(
        err.contains("install the Debian package `calculix-ccx`"),
        "{err}"
    );
    assert!(
        !dir.exists(),
        "nothing is written before the tools are found"
    );
    for d in [empty, gmsh_only] {
        let _ = std::fs::remove_dir_all(d);
    }
}
