//! `epicycle simulate` and `epicycle frequencies` end to end.

mod common;

use common::{output as run, temp_dir};

fn fails(args: &[&str]) -> String {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?} should fail with status 2: {err}"
    );
    assert!(err.starts_with("error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn simulate_writes_every_file_and_labels_the_mesh_family() {
    let dir = temp_dir("sim-test", "files");
    let o = run(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "0.5s",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("model:   paper"), "{out}");
    // The sensor sees no static load: the healthy spectrum is led by the mesh family (the
    // static load passing the sensor no longer makes a planet-pass line). The teeth phase
    // the three planets in sequence, so the ring sensor hears mesh harmonic m at
    // (73 m + k) f_c with 73 m + k a multiple of 3 (McFadden & Smith): f_m - f_c and
    // f_m + 2 f_c, not f_m itself, which comes back at the third harmonic.
    assert!(out.contains("mesh x1 - 1 fc (431.25)"), "{out}");
    assert!(out.contains("mesh x1 + 2 fc (449.22)"), "{out}");
    assert!(out.contains("mesh x3 (1311.72)"), "{out}");
    assert!(!out.contains("mesh x1 (437.24)"), "{out}");
    assert!(!out.contains("planet pass (17.97)"), "{out}");
    for f in [
        "signal.csv",
        "signal.wav",
        "spectrum.csv",
        "welch.csv",
        "envelope_spectrum.csv",
        "spectrogram.csv",
        "peaks.csv",
        "summary.json",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let wav = std::fs::read(dir.join("signal.wav")).unwrap();
    assert_eq!(&wav[0..4], b"RIFF");
    assert_eq!(wav.len(), 44 + 4 * 25_600);
    let csv = std::fs::read_to_string(dir.join("signal.csv")).unwrap();
    let header = csv.lines().find(|l| !l.starts_with('#')).unwrap();
    assert!(
        header.starts_with("time_s,sun_rpm,sun_revolutions,acceleration_m_per_s2"),
        "{header}"
    );
    assert_eq!(
        csv.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 25_600
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["model"], "paper");
    assert_eq!(summary["samples"], 25_600);
    // A second run into the same folder needs --force.
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "0.1s",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(err.contains("--force"), "{err}");
    let o = run(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "0.1s",
        "--quiet",
        "--force",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_up_writes_an_order_spectrum() {
    let dir = temp_dir("sim-test", "runup");
    let o = run(&[
        "simulate",
        "--run-up",
        "600rpm..1800rpm",
        "--duration",
        "1s",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("orders of the sun shaft"), "{out}");
    // The mesh is order Z_r Z_s / (Z_s + Z_r) = 73 * 23 / 96 = 17.49 of the sun; in
    // sequence the ring sensor hears it as f_m - f_c, order 72 * 23 / 96 = 17.25, and
    // f_m + 2 f_c, order 75 * 23 / 96 = 17.97.
    assert!(out.contains("mesh x1 - 1 fc (17.25)"), "{out}");
    assert!(out.contains("mesh x1 + 2 fc (17.97)"), "{out}");
    assert!(!out.contains("mesh x1 (17.49)"), "{out}");
    assert!(dir.join("order_spectrum.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_refuses_bad_inputs_with_the_rule() {
    let dir = temp_dir("sim-test", "bad");
    let d = dir.to_str().unwrap();
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--fault",
        "gear-crack:depth=0.3",
        "-o",
        d,
    ]);
    assert!(err.contains("unknown kind 'gear-crack'"), "{err}");
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--fault",
        "planet-tooth:planet=5,depth=0.3",
        "-o",
        d,
    ]);
    assert!(
        err.contains("planet-tooth on planet 5") && err.contains("3 planets"),
        "{err}"
    );
    let err = fails(&["simulate", "--speed", "1500rpm", "--duration=-1s", "-o", d]);
    assert!(err.contains("--duration -1s: must be positive"), "{err}");
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--sample-rate",
        "5kHz",
        "-o",
        d,
    ]);
    assert!(
        err.contains("at least twice the highest natural frequency"),
        "{err}"
    );
    let err = fails(&["simulate", "-o", d]);
    assert!(err.contains("--speed"), "{err}");
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--fault",
        "bearing-outer:planet=1",
        "-o",
        d,
    ]);
    assert!(err.contains("needs the bearing geometry"), "{err}");
    // Several option errors are reported together.
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "2 kg",
        "--torque",
        "5 m",
        "--fault",
        "x:y=1",
        "-o",
        d,
    ]);
    assert!(
        err.contains("3 errors")
            && err.contains("--duration")
            && err.contains("--torque")
            && err.contains("unknown kind 'x'"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written on error");
}

#[test]
fn a_negative_torque_is_refused_with_the_rule() {
    // The simulation applies the torque in the direction that presses the teeth
    // together: a sign would be dropped, so a negative torque is refused (as in Python).
    let dir = temp_dir("sim-test", "torque");
    let d = dir.to_str().unwrap();
    for flag in ["--torque=-100Nm", "--torque=-1e-3Nm"] {
        let err = fails(&[
            "simulate",
            "--speed",
            "1500rpm",
            "--duration",
            "0.01s",
            flag,
            "--quiet",
            "-o",
            d,
        ]);
        let value = flag.trim_start_matches("--torque=");
        assert!(
            err.contains(&format!("--torque {value}: must not be negative"))
                && err.contains("presses the teeth together"),
            "{err}"
        );
    }
    let mut text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper.toml"),
    )
    .unwrap();
    text.push_str("\n[simulation]\ntorque = \"-100 N m\"\n");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("negative.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let err = fails(&[
        "simulate",
        file.to_str().unwrap(),
        "--speed",
        "1500rpm",
        "--duration",
        "0.01s",
        "--quiet",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("simulation.torque (the file): must not be negative"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written on error");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frequencies_lists_the_kinematics_and_the_vulnerability_table() {
    let o = run(&["frequencies", "--speed", "1500rpm"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    // f_mesh = 25 Hz * 23 * 73 / 96.
    assert!(out.contains("mesh 437.2396 Hz"), "{out}");
    assert!(out.contains("sun tooth fault"), "{out}");
    // The fault families are counted, and listed only with --fault-families.
    assert!(
        out.contains("  sun fault family: 315 lines, 105 passed by the planets' sum"),
        "{out}"
    );
    assert!(!out.contains("sun fault: mesh x1"), "{out}");
    let all = run(&["frequencies", "--speed", "1500rpm", "--fault-families"]);
    let all = String::from_utf8_lossy(&all.stdout);
    assert_eq!(all.matches("\nsun fault: ").count(), 315, "{all}");
    assert!(!all.contains("fault families at a ring sensor"), "{all}");
    let o = run(&["frequencies", "--speed", "1500rpm", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let crossings = v["vulnerability"]["crossings"]
        .as_array()
        .expect("crossings");
    assert!(!crossings.is_empty());
    for c in crossings {
        let (hz, order, rpm) = (
            c["target_hz"].as_f64().unwrap(),
            c["order_per_sun_rev"].as_f64().unwrap(),
            c["sun_rpm"].as_f64().unwrap(),
        );
        assert!((rpm - 60.0 * hz / order).abs() < 1e-6 * rpm, "{c}");
    }
    // Healthy: no fault family among the excitations.
    assert_eq!(v["vulnerability"]["fault_families"], serde_json::json!([]));
    // A damaged ring tooth in the file: its family's passed lines (3, 6, 9 f_c for three
    // planets) join the excitations, named in the table and the JSON.
    let dir = temp_dir("freq-test", "damage");
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from_utf8(run(&["example", "paper"]).stdout).unwrap();
    text.push_str("\n[mesh_variation.damage]\ngear = \"ring\"\ndepth = 0.3\n");
    let file = dir.join("g.toml");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let out = String::from_utf8(run(&["frequencies", f, "--speed", "1500rpm"]).stdout).unwrap();
    assert!(
        out.contains("fault families as excitations (the lines the planets' sum passes, first sideband group): ring fault"),
        "{out}"
    );
    let o = run(&["frequencies", f, "--speed", "1500rpm", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["vulnerability"]["fault_families"],
        serde_json::json!(["ring fault"])
    );
    let fc = 25.0 * 23.0 / 96.0;
    let family: Vec<f64> = v["vulnerability"]["lines"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["excitation"].as_str().unwrap().starts_with("ring fault:"))
        .map(|l| l["order_per_sun_rev"].as_f64().unwrap() * 25.0 / fc)
        .collect();
    assert_eq!(family.len(), 3, "{family:?}");
    for (got, k) in family.iter().zip([3.0, 6.0, 9.0]) {
        assert!((got - k).abs() < 1e-9, "{family:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    let err = fails(&["frequencies"]);
    assert!(err.contains("--speed"), "{err}");
    let err = fails(&["frequencies", "--speed=-5rpm"]);
    assert!(err.contains("positive"), "{err}");
}

#[test]
fn simulation_settings_and_faults_can_come_from_the_file() {
    let dir = temp_dir("sim-test", "file");
    std::fs::create_dir_all(&dir).unwrap();
    let paper = run(&["example", "paper"]).stdout;
    let mut text = String::from_utf8(paper).unwrap();
    text.push_str("\n[operating]\nspeed = \"1500 rpm\"\n\n[simulation]\nduration = \"0.25 s\"\nfaults = [\"sun-tooth:depth=0.3\"]\n");
    let file = dir.join("g.toml");
    std::fs::write(&file, text).unwrap();
    let out_dir = dir.join("out");
    let o = run(&[
        "simulate",
        file.to_str().unwrap(),
        "--quiet",
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("duration 0.25 s") && out.contains("faults: damaged sun tooth: 30.00 %"),
        "{out}"
    );
    // A bad fault in the file is reported at its index, with the other file errors.
    let mut bad = std::fs::read_to_string(&file).unwrap();
    bad = bad.replace("sun-tooth:depth=0.3", "sun-tooth:depth=0.3,planet=2");
    std::fs::write(&file, bad).unwrap();
    let err = fails(&["check", file.to_str().unwrap()]);
    assert!(
        err.contains("simulation.faults[0]") && err.contains("unknown parameter 'planet'"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_sensor_window_is_chosen_and_named() {
    let dir = temp_dir("sim-test", "window");
    let d = dir.to_str().unwrap();
    let o = run(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "0.1s",
        "--quiet",
        "--sensor-window",
        "hann",
        "--sensor-width",
        "40deg",
        "-o",
        d,
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("weighted by a Hann window (40.0 deg either side)"),
        "{out}"
    );
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        summary.contains("Hann window (40.0 deg either side)"),
        "{summary}"
    );
    // From the file, and its default width (a quarter of the 120 deg spacing).
    let file = dir.join("distance.toml");
    let paper = String::from_utf8(run(&["example", "paper"]).stdout).unwrap();
    std::fs::write(
        &file,
        format!("{paper}\n[simulation]\nsensor_window = \"distance\"\n"),
    )
    .unwrap();
    let o = run(&[
        "simulate",
        file.to_str().unwrap(),
        "--speed",
        "1500rpm",
        "--duration",
        "0.1s",
        "--quiet",
        "-o",
        d,
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("the distance weighting 1 / (1 + (chord / (r_r 30.0 deg))^2)"),
        "{out}"
    );
    // A width out of range names the flag and the rule.
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--sensor-width",
        "400deg",
        "-o",
        d,
    ]);
    assert!(
        err.contains("--sensor-width 400deg") && err.contains("at most 360 deg"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_housing_from_the_file_is_named_and_checked() {
    let dir = temp_dir("sim-test", "housing");
    let d = dir.to_str().unwrap();
    let paper = String::from_utf8(run(&["example", "paper"]).stdout).unwrap();
    let file = dir.join("housing.toml");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        &file,
        format!("{paper}\n[simulation]\nhousing = [{{ frequency = \"2 kHz\" }}, {{ frequency = \"5 kHz\", damping = 0.05, mass = \"3 kg\" }}]\n"),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = run(&[
        "simulate",
        f,
        "--speed",
        "1500rpm",
        "--duration",
        "0.1s",
        "--quiet",
        "-o",
        d,
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    // The first mode takes the default damping (0.02) and the ring's mass (Table 1:
    // 1.224 kg).
    assert!(
        out.contains("passed through the housing's modes (frequency, damping, effective mass: 2000 Hz, damping 0.02, 1.224 kg; 5000 Hz, damping 0.05, 3 kg)"),
        "{out}"
    );
    // A mode at or above half the sample rate, and a bad damping, name the file's key.
    std::fs::write(
        &file,
        format!("{paper}\n[simulation]\nhousing = [{{ frequency = \"30 kHz\", damping = 1.5 }}]\n"),
    )
    .unwrap();
    let err = fails(&["simulate", f, "--speed", "1500rpm", "-o", d, "--force"]);
    assert!(err.contains("simulation.housing[0].frequency (the file): must be positive and below half the sample rate (25600 Hz)"), "{err}");
    assert!(
        err.contains("simulation.housing[0].damping (the file): must lie in (0, 1)"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn several_sensors_each_get_a_column() {
    let dir = temp_dir("sim-test", "sensors");
    let d = dir.to_str().unwrap();
    let o = run(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "0.05s",
        "--quiet",
        "--sensor-angle",
        "0deg,90deg,200deg",
        "-o",
        d,
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("; further sensors alike at 90.0, 200.0 deg"),
        "{out}"
    );
    let csv = std::fs::read_to_string(dir.join("signal.csv")).unwrap();
    let header = csv.lines().find(|l| l.starts_with("time_s")).unwrap();
    assert!(
        header.ends_with("acceleration_sensor_2_m_per_s2,acceleration_sensor_3_m_per_s2"),
        "{header}"
    );
    // From the file too; a bad angle names where it came from.
    let paper = String::from_utf8(run(&["example", "paper"]).stdout).unwrap();
    let file = dir.join("sensors.toml");
    std::fs::write(
        &file,
        format!("{paper}\n[simulation]\nextra_sensors = [\"45 deg\"]\n"),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = run(&[
        "simulate",
        f,
        "--speed",
        "1500rpm",
        "--duration",
        "0.05s",
        "--quiet",
        "-o",
        d,
        "--force",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("further sensors alike at 45.0 deg"));
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--sensor-angle",
        "0deg,1000deg",
        "-o",
        d,
        "--force",
    ]);
    assert!(
        err.contains("(sensor 2): must lie in [-360, 360] deg"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `epicycle simulate ARGS --sample-rate 20kHz --quiet -o OUT`: its printout and summary.
fn simulate_summary(out: &std::path::Path, args: &[&str]) -> (String, serde_json::Value) {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&[
        "--sample-rate",
        "20kHz",
        "--quiet",
        "-o",
        out.to_str().unwrap(),
    ]);
    let o = run(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        serde_json::from_str(&s).unwrap(),
    )
}

/// `--contact`: near the softening resonance of the paper's gearbox under a light load
/// (damping 0.02, a cosine variation of 20 %) the teeth separate, and the run says how
/// long each mesh was apart, in the summary and the printout; `--backlash` adds the back
/// flanks. The flags' errors are reported together, naming them.
#[test]
fn simulate_with_contact_loss_reports_the_separation() {
    let dir = temp_dir("sim-test", "contact");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("paper-light.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/paper.toml"
    ))
    .unwrap()
    .replace("damping_ratio = 0.01", "damping_ratio = 0.02")
        + "\n[mesh_variation]\nwaveform = \"cosine\"\neps = 0.2\n";
    std::fs::write(&file, text).unwrap();
    let file_arg = file.to_str().unwrap().to_string();
    let summary = |extra: &[&str], name: &str| {
        let mut args = vec![
            file_arg.as_str(),
            "--speed",
            "237.5rpm",
            "--duration",
            "1s",
            "--torque",
            "100Nm",
        ];
        args.extend_from_slice(extra);
        simulate_summary(&dir.join(name), &args)
    };
    let (out, s) = summary(&["--contact"], "open");
    let sep = s["separation"].as_array().unwrap();
    assert_eq!(sep.len(), 6, "three planets, two meshes each");
    assert!(
        sep.iter().all(|m| m["losses"].as_u64().unwrap() > 0),
        "{sep:?}"
    );
    assert!(sep.iter().all(|m| m["back_contacts"].as_u64() == Some(0)));
    // Some of the second, below the balance's orbit's 5.7 % of the time once settled (the
    // run starts from the static deflection, and its amplitude grows to the orbit's).
    let apart = sep[0]["separated_s"].as_f64().unwrap();
    assert!(apart > 0.005 && apart < 0.057, "{apart}");
    assert_eq!(
        s["settings"]["contact"]["backlash"],
        serde_json::Value::Null
    );
    assert!(
        out.contains("contact loss: sun-planet mesh 1 apart"),
        "{out}"
    );
    let (out, s) = summary(&["--contact", "--backlash", "0.1um"], "backlash");
    let sep = s["separation"].as_array().unwrap();
    assert!(
        sep.iter().all(|m| m["back_contacts"].as_u64().unwrap() > 0),
        "{sep:?}"
    );
    assert!(out.contains("(backlash 0.1 um)"), "{out}");
    // Linear meshes: no separation entry.
    let (out, s) = summary(&[], "linear");
    assert_eq!(s["separation"].as_array().unwrap().len(), 0);
    assert!(!out.contains("contact loss"), "{out}");
    // The flags' errors together.
    let err = fails(&["simulate", "--backlash", "50um", "--seed", "x", "--quiet"]);
    assert!(
        err.contains("--backlash 50um: backlash needs --contact"),
        "{err}"
    );
    assert!(err.contains("--seed"), "{err}");
    let err = fails(&["simulate", "--contact", "--backlash", "-1um", "--quiet"]);
    assert!(
        err.contains("--backlash -1um: the backlash must be positive"),
        "{err}"
    );
    // A backlash beyond the smallest module (the paper's 1.917 mm), the contact analysis's
    // rule too, named by the flag.
    let err = fails(&["simulate", "--contact", "--backlash", "5mm", "--quiet"]);
    assert!(
        err.contains("--backlash 5mm: the backlash must be positive and at most the smallest module (1.917 mm), got 0.005 m"),
        "{err}"
    );
    let err = fails(&["response", "--contact", "--backlash", "5mm"]);
    assert!(
        err.contains("the backlash must be positive and at most the smallest module (1.917 mm)"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--transmission-error`: the settings carry the peaks, the signal changes with them, and
/// a bad peak is refused naming the flag.
#[test]
fn simulate_with_a_transmission_error() {
    let dir = temp_dir("sim-test", "te");
    let run_with = |extra: &[&str], name: &str| {
        let mut args = vec!["--speed", "1500rpm", "--duration", "0.1s"];
        args.extend_from_slice(extra);
        simulate_summary(&dir.join(name), &args).1
    };
    let plain = run_with(&[], "plain");
    let te = run_with(&["--transmission-error", "2um,0.5um"], "te");
    assert_eq!(
        te["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6, 5e-7], "ring_planet": [2e-6, 5e-7]})
    );
    let (a, b) = (
        plain["rms_m_per_s2"].as_f64().unwrap(),
        te["rms_m_per_s2"].as_f64().unwrap(),
    );
    assert!((a - b).abs() > 0.01 * a, "{a} {b}");
    let err = fails(&["simulate", "--transmission-error", "1um,-1um", "--quiet"]);
    assert!(err.contains("transmission"), "{err}");
    // Each kind of mesh its own list: only the ring-planet meshes' error changes the
    // signal from the sun-planet meshes' alone.
    let sun = run_with(&["--transmission-error", "sun-planet:2um,0.5um"], "sun");
    let kinds = run_with(
        &[
            "--transmission-error",
            "sun-planet:2um,0.5um",
            "--transmission-error",
            "ring-planet:1um",
        ],
        "kinds",
    );
    assert_eq!(
        kinds["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6, 5e-7], "ring_planet": [1e-6]})
    );
    assert_eq!(
        sun["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6, 5e-7], "ring_planet": []})
    );
    let (c, d) = (
        sun["rms_m_per_s2"].as_f64().unwrap(),
        kinds["rms_m_per_s2"].as_f64().unwrap(),
    );
    assert!((c - d).abs() > 0.01 * c, "{c} {d}");
    // A planet's own error beside every mesh's: only its ring-planet mesh differs.
    let odd = run_with(
        &[
            "--transmission-error",
            "2um,0.5um",
            "--transmission-error",
            "planet-2/ring-planet:4um",
        ],
        "odd",
    );
    assert_eq!(
        odd["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6, 5e-7], "ring_planet": [2e-6, 5e-7],
            "planets": [{"planet": 2, "ring_planet": [4e-6]}]})
    );
    let e = odd["rms_m_per_s2"].as_f64().unwrap();
    assert!((e - b).abs() > 0.01 * b, "{e} {b}");
    // An unknown kind, and one list for every mesh beside a kind's, are refused; so are a
    // planet's mesh given twice, a planet that is not one, and a number that names none.
    let err = fails(&[
        "simulate",
        "--transmission-error",
        "planet-2:1um",
        "--transmission-error",
        "planet-2/sun-planet:1um",
        "--transmission-error",
        "planet-0:1um",
        "--quiet",
    ]);
    assert!(
        err.contains("planet 2's sun-planet mesh is given twice")
            && err.contains("`planet-0` is not a planet's meshes"),
        "{err}"
    );
    let err = fails(&[
        "simulate",
        "--speed",
        "1500rpm",
        "--transmission-error",
        "planet-4:1um",
        "--quiet",
    ]);
    assert!(
        err.contains("(transmission_error.planets[1].planet): the planet must be from 1 to the planet count (3), got 4"),
        "{err}"
    );
    let err = fails(&["simulate", "--transmission-error", "planet:1um", "--quiet"]);
    assert!(err.contains("unknown kind of mesh `planet`"), "{err}");
    let err = fails(&[
        "simulate",
        "--transmission-error",
        "1um",
        "--transmission-error",
        "ring-planet:1um",
        "--quiet",
    ]);
    assert!(err.contains("give one list for every mesh"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The file's `[simulation]` section takes `contact`, `backlash` and `transmission_error`
/// (one peak or a list), the flags override them, and their errors are located.
#[test]
fn simulate_takes_contact_and_the_transmission_error_from_the_file() {
    let dir = temp_dir("sim-test", "file-contact");
    std::fs::create_dir_all(&dir).unwrap();
    let paper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/paper.toml"
    ))
    .unwrap();
    let write = |name: &str, section: &str| {
        let f = dir.join(name);
        std::fs::write(&f, format!("{paper}\n[simulation]\n{section}")).unwrap();
        f.to_str().unwrap().to_string()
    };
    let file = write(
        "file.toml",
        "contact = true\nbacklash = \"50 um\"\ntransmission_error = [\"2 um\", \"0.5 um\"]\n",
    );
    let args = ["--speed", "1500rpm", "--duration", "0.05s"];
    let (_, s) = simulate_summary(&dir.join("a"), &[&[file.as_str()], &args[..]].concat());
    assert_eq!(s["settings"]["contact"]["backlash"].as_f64(), Some(5e-5));
    assert_eq!(
        s["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6, 5e-7], "ring_planet": [2e-6, 5e-7]})
    );
    assert_eq!(s["separation"].as_array().unwrap().len(), 6);
    // The flag overrides the file's error.
    let over = [&[file.as_str(), "--transmission-error", "1um"], &args[..]].concat();
    let (_, s) = simulate_summary(&dir.join("b"), &over);
    assert_eq!(
        s["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [1e-6], "ring_planet": [1e-6]})
    );
    // One peak; and the errors, located.
    let one = write("one.toml", "transmission_error = \"3 um\"\n");
    let (_, s) = simulate_summary(&dir.join("c"), &[&[one.as_str()], &args[..]].concat());
    assert_eq!(
        s["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [3e-6], "ring_planet": [3e-6]})
    );
    assert_eq!(s["settings"]["contact"], serde_json::Value::Null);
    // Each kind of mesh its own, in a table.
    let kinds = write(
        "kinds.toml",
        "transmission_error = { sun_planet = \"2 um\", ring_planet = [\"1 um\", \"0.5 um\"] }\n",
    );
    let (_, s) = simulate_summary(&dir.join("d"), &[&[kinds.as_str()], &args[..]].concat());
    assert_eq!(
        s["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [2e-6], "ring_planet": [1e-6, 5e-7]})
    );
    let bad = write(
        "bad.toml",
        "contact = \"yes\"\nbacklash = \"50 um\"\ntransmission_error = [\"1 um\", \"-1 um\"]\n",
    );
    let err = fails(&["simulate", &bad, "--speed", "1500rpm", "--quiet"]);
    for key in [
        "simulation.contact",
        "simulation.backlash",
        "simulation.transmission_error[1]",
    ] {
        assert!(err.contains(key), "{key}: {err}");
    }
    let bad = write(
        "bad-kinds.toml",
        "transmission_error = { planet = \"1 um\", ring_planet = [\"-1 um\"] }\n",
    );
    let err = fails(&["simulate", &bad, "--speed", "1500rpm", "--quiet"]);
    for key in [
        "simulation.transmission_error.planet",
        "simulation.transmission_error.ring_planet[0]",
    ] {
        assert!(err.contains(key), "{key}: {err}");
    }
    let own = write(
        "own.toml",
        "transmission_error = { sun_planet = \"1 um\", ring_planet = \"1 um\", planets = [{ planet = 3, sun_planet = [\"3 um\", \"1 um\"] }] }\n",
    );
    let (_, s) = simulate_summary(&dir.join("e"), &[&[own.as_str()], &args[..]].concat());
    assert_eq!(
        s["settings"]["transmission_error"],
        serde_json::json!({"sun_planet": [1e-6], "ring_planet": [1e-6],
            "planets": [{"planet": 3, "sun_planet": [3e-6, 1e-6]}]})
    );
    let bad_own = write(
        "bad-own.toml",
        "transmission_error = { planets = [{ planet = 0 }, 2] }\n",
    );
    let err = fails(&["simulate", &bad_own, "--speed", "1500rpm", "--quiet"]);
    for key in [
        "simulation.transmission_error.planets[0].planet",
        "give the planet's sun_planet, ring_planet or both",
        "simulation.transmission_error.planets[1]: must be a table",
    ] {
        assert!(err.contains(key), "{key}: {err}");
    }
    let empty = write("empty.toml", "transmission_error = {}\n");
    let err = fails(&["simulate", &empty, "--speed", "1500rpm", "--quiet"]);
    assert!(
        err.contains("simulation.transmission_error") && err.contains("an empty table"),
        "{err}"
    );
    let wide = write("wide.toml", "contact = true\nbacklash = \"5 mm\"\n");
    let err = fails(&["simulate", &wide, "--speed", "1500rpm", "--quiet"]);
    assert!(
        err.contains("simulation.backlash (the file): the backlash must be positive and at most the smallest module"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--bearing-clearance`: under load every planet stays pressed on its pin and the run says
/// so, with the bearing's largest force; unloaded, with a transmission error and contact,
/// the planets rattle in the clearance and the run counts the lift-offs. The file's
/// `[simulation] bearing_clearance` does the same, and the refusals name the flag or key.
#[test]
fn simulate_with_a_planet_bearing_clearance() {
    let dir = temp_dir("sim-test", "clearance");
    let args = ["--speed", "1500rpm", "--duration", "0.05s"];
    let (out, s) = simulate_summary(
        &dir.join("loaded"),
        &[&args[..], &["--bearing-clearance", "20um"]].concat(),
    );
    assert_eq!(s["settings"]["bearing_clearance"].as_f64(), Some(2e-5));
    let bearings = s["bearing_contact"].as_array().unwrap();
    assert_eq!(bearings.len(), 3, "{bearings:?}");
    // 100 N m on the paper's sun (pitch radius 22.85 mm, three planets): each planet's two
    // mesh forces, 100 / (3 x 0.02285) = 1459 N along lines of action 20 deg either side of
    // the tangent, add to 2 x 1459 x cos 20 deg = 2742 N on its pin. The largest force of
    // the run is the static one and the vibration about it: at least 2742 N, and not far
    // beyond at this speed.
    let static_force = 2.0 * 100.0 / (3.0 * 0.02285) * 20f64.to_radians().cos();
    for b in bearings {
        assert_eq!(b["lift_offs"].as_u64(), Some(0), "{b}");
        assert_eq!(b["free_s"].as_f64(), Some(0.0), "{b}");
        let f = b["max_force_n"].as_f64().unwrap();
        assert!(f > static_force && f < 1.1 * static_force, "{b}");
    }
    assert!(
        out.contains(
            "planet-bearing clearance 20.0 um: planet 1 on its pin throughout, force up to"
        ),
        "{out}"
    );
    // Without the clearance: no bearing entry.
    let (out, s) = simulate_summary(&dir.join("plain"), &args);
    assert_eq!(s["bearing_contact"].as_array().unwrap().len(), 0);
    assert_eq!(s["settings"]["bearing_clearance"], serde_json::Value::Null);
    assert!(!out.contains("planet-bearing clearance"), "{out}");
    // Unloaded and excited by a transmission error, the planets leave their pins.
    let (out, s) = simulate_summary(
        &dir.join("rattle"),
        &[
            "--speed",
            "1000rpm",
            "--duration",
            "0.02s",
            "--torque",
            "0Nm",
            "--transmission-error",
            "5um",
            "--contact",
            "--bearing-clearance",
            "20um",
        ],
    );
    for b in s["bearing_contact"].as_array().unwrap() {
        assert!(b["lift_offs"].as_u64().unwrap() > 0, "{b}");
        let free = b["free_s"].as_f64().unwrap();
        assert!(free > 0.0 && free <= 0.02, "{b}");
    }
    assert!(out.contains("lift-offs"), "{out}");
    // From the file.
    let paper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/paper.toml"
    ))
    .unwrap();
    let write = |name: &str, value: &str| {
        let f = dir.join(name);
        std::fs::write(
            &f,
            format!("{paper}\n[simulation]\nbearing_clearance = \"{value}\"\n"),
        )
        .unwrap();
        f.to_str().unwrap().to_string()
    };
    let file = write("clearance.toml", "20 um");
    let (_, s) = simulate_summary(&dir.join("file"), &[&[file.as_str()], &args[..]].concat());
    assert_eq!(s["settings"]["bearing_clearance"].as_f64(), Some(2e-5));
    assert_eq!(s["bearing_contact"].as_array().unwrap().len(), 3);
    let bad = write("bad.toml", "-2 um");
    let err = fails(&["simulate", &bad, "--speed", "1500rpm", "--quiet"]);
    assert!(
        err.contains("simulation.bearing_clearance: must be positive"),
        "{err}"
    );
    // The refusals, together with the others.
    let err = fails(&[
        "simulate",
        "--model",
        "torsional",
        "--bearing-clearance",
        "20um",
        "--seed",
        "x",
        "--quiet",
    ]);
    assert!(
        err.contains("--bearing-clearance 20um: the torsional model has no planet bearings"),
        "{err}"
    );
    assert!(err.contains("--seed x"), "{err}");
    let err = fails(&["simulate", "--bearing-clearance", "-1um", "--quiet"]);
    assert!(
        err.contains("--bearing-clearance -1um: the planet-bearing clearance must be positive"),
        "{err}"
    );
    let err = fails(&["simulate", "--bearing-clearance", "5mm", "--quiet"]);
    assert!(
        err.contains("--bearing-clearance 5mm: the planet-bearing clearance must be positive and at most the smallest module (1.917 mm), got 0.005 m"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
