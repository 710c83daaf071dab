//! `epicycle diagnose` end to end: a record simulated by `epicycle simulate`, read back
//! as WAV and as CSV, diagnosed with an exact speed, a tachometer-free estimate and a
//! baseline; every file written; bad input refused with the flag, the value and the rule,
//! and nothing written.

mod common;

use common::{epicycle, ok, temp_dir};

fn simulate(dir: &std::path::Path, fault: Option<&str>, seed: &str) {
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "simulate",
        "--speed",
        "1500rpm",
        "--duration",
        "6s",
        "--sample-rate",
        "25.6kHz",
        "--snr",
        "20",
        "--seed",
        seed,
        "--quiet",
        "-o",
        d,
    ];
    if let Some(f) = fault {
        args.extend(["--fault", f]);
    }
    ok(&args);
}

#[test]
fn a_simulated_sun_tooth_is_diagnosed_on_the_sun_and_every_file_is_written() {
    let root = temp_dir("diagnose", "sun");
    let (sim, healthy, out) = (root.join("sim"), root.join("healthy"), root.join("out"));
    simulate(&sim, Some("sun-tooth:depth=0.3"), "3");
    simulate(&healthy, None, "4");
    let wav = sim.join("signal.wav");
    let o = out.to_str().unwrap();
    let text = ok(&[
        "diagnose",
        wav.to_str().unwrap(),
        "--speed",
        "1500rpm",
        "--exact-speed",
        "--baseline",
        healthy.join("signal.wav").to_str().unwrap(),
        "-o",
        o,
        "--quiet",
    ]);
    assert!(
        text.contains("compared with the baseline recording"),
        "{text}"
    );
    let line = |c: &str| {
        text.lines()
            .find(|l| l.starts_with(c))
            .unwrap_or_else(|| panic!("no {c} row in {text}"))
            .to_string()
    };
    assert!(line("sun ").contains("alarm"), "{text}");
    assert!(line("ring ").contains("ok"), "{text}");
    for f in [
        "diagnosis.json",
        "verdict.csv",
        "families.csv",
        "indicators.csv",
        "spectrum.csv",
        "order_spectrum.csv",
        "envelope_order_spectrum.csv",
        "averages.csv",
        "order_spectrum.png",
        "envelope_order_spectrum.png",
        "averages.png",
        "kurtogram.png",
    ] {
        let p = out.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 100).unwrap_or(false),
            "{f} missing or empty"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    let d = &json["diagnosis"];
    assert_eq!(d["speed"]["source"], "exact");
    assert!(d["baseline"].as_bool().unwrap());
    let sun = d["verdict"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["component"] == "sun")
        .unwrap();
    assert_eq!(sun["status"], "alarm");
    // The same record as CSV (its acceleration column is taken by default), the speed
    // estimated from the signal: the mean speed is found to 0.1 %.
    let csv_out = root.join("csv");
    let text = ok(&[
        "diagnose",
        healthy.join("signal.csv").to_str().unwrap(),
        "--speed",
        "1400rpm..1600rpm",
        "-o",
        csv_out.to_str().unwrap(),
        "--quiet",
    ]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(csv_out.join("diagnosis.json")).unwrap())
            .unwrap();
    let rpm = json["diagnosis"]["speed"]["sun_rpm_mean"].as_f64().unwrap();
    assert!((rpm - 1500.0).abs() < 1.5, "{rpm}\n{text}");
    assert!(text.contains("channel default"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn bad_diagnose_input_is_refused_and_nothing_is_written() {
    let root = temp_dir("diagnose", "bad");
    std::fs::create_dir_all(&root).unwrap();
    let out = root.join("out");
    let o = out.to_str().unwrap();
    // A record too short and silent at once: both reasons.
    let short = root.join("short.csv");
    let mut s = String::from("t,a\n");
    for i in 0..400 {
        s.push_str(&format!("{},{}\n", i as f64 / 25600.0, 0.5));
    }
    std::fs::write(&short, s).unwrap();
    let r = epicycle(&[
        "diagnose",
        short.to_str().unwrap(),
        "--speed",
        "1500rpm",
        "-o",
        o,
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("silent") && r.stderr.contains("too short"),
        "{}",
        r.stderr
    );
    // A sample rate below twice the mesh frequency.
    let slow = root.join("slow.csv");
    let mut s = String::new();
    for i in 0..8000 {
        s.push_str(&format!("{}\n", (i as f64 * 0.7).sin()));
    }
    std::fs::write(&slow, s).unwrap();
    let r = epicycle(&[
        "diagnose",
        slow.to_str().unwrap(),
        "--sample-rate",
        "800Hz",
        "--speed",
        "1500rpm",
        "-o",
        o,
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("below twice the mesh frequency"),
        "{}",
        r.stderr
    );
    // A tacho channel without pulses, and a channel that is not there.
    let two = root.join("two.csv");
    let mut s = String::from("t,a,tacho\n");
    for i in 0..60000 {
        s.push_str(&format!(
            "{},{},1\n",
            i as f64 / 25600.0,
            (i as f64 * 0.3).sin()
        ));
    }
    std::fs::write(&two, s).unwrap();
    let r = epicycle(&[
        "diagnose",
        two.to_str().unwrap(),
        "--tacho",
        "tacho",
        "-o",
        o,
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("tacho") && r.stderr.contains("constant"),
        "{}",
        r.stderr
    );
    let r = epicycle(&[
        "diagnose",
        two.to_str().unwrap(),
        "--channel",
        "b",
        "--speed",
        "1500rpm",
        "-o",
        o,
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("--channel b") && r.stderr.contains("tacho"),
        "{}",
        r.stderr
    );
    // Bad option values, all at once.
    let r = epicycle(&[
        "diagnose",
        two.to_str().unwrap(),
        "--speed",
        "-5rpm",
        "--harmonics",
        "0",
        "-o",
        o,
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("--harmonics 0") && r.stderr.contains("speed"),
        "{}",
        r.stderr
    );
    assert!(!out.exists(), "a refused run wrote {}", out.display());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn report_signal_adds_a_diagnosis_section_with_its_figures() {
    let root = temp_dir("diagnose", "report");
    let sim = root.join("sim");
    simulate(&sim, Some("sun-tooth:depth=0.3"), "6");
    let out = root.join("report");
    let wav = sim.join("signal.wav");
    ok(&[
        "report",
        "-o",
        out.to_str().unwrap(),
        "--grid",
        "8x6",
        "--duration",
        "0.1s",
        "--speed",
        "1500rpm",
        "--signal",
        wav.to_str().unwrap(),
        "--quiet",
    ]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<h2 id=\"diagnosis\">Diagnosis of a recorded signal</h2>"));
    assert!(html.contains("href=\"#diagnosis\""));
    // The sun's row of the verdict says alarm.
    let section = &html[html.find("<h2 id=\"diagnosis\">").unwrap()..];
    let row = section
        .split("<tr>")
        .find(|r| r.starts_with("<td>sun</td>"))
        .unwrap_or_else(|| panic!("no sun row"));
    assert!(row.contains("<td>alarm</td>"), "{row}");
    for f in [
        "order_spectrum",
        "envelope_order_spectrum",
        "averages",
        "kurtogram",
    ] {
        assert!(html.contains(&format!("id=\"fig-diagnosis-{f}\"")), "{f}");
        assert!(
            out.join("figures")
                .join(format!("diagnosis-{f}.png"))
                .exists(),
            "{f}"
        );
    }
    // A recording it cannot read is an input error naming the flag.
    let r = epicycle(&[
        "report",
        "-o",
        root.join("r2").to_str().unwrap(),
        "--signal",
        root.join("missing.wav").to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--signal"), "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&root);
}
