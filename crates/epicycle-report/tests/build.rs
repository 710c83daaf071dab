//! The report built through the library: every figure listed and inlined, the paper's
//! values only for the paper's case, settings checked.

use epicycle_report::{build, is_paper_case, Settings, PAPER_TABLE2_HZ};

fn quick(loaded: &epicycle_io::Loaded) -> Settings {
    let mut s = Settings::for_loaded(loaded, None);
    s.grid = (8, 6);
    s.duration = 0.1;
    s
}

/// The paper's example file, edited by `edit`, loaded under `name`.
fn paper_file(name: &str, edit: impl FnOnce(String) -> String) -> epicycle_io::Loaded {
    let text = edit(
        epicycle_io::examples::find("paper")
            .unwrap()
            .toml
            .to_string(),
    );
    epicycle_io::load_str(&text, name).unwrap()
}

#[test]
fn the_paper_case_has_every_figure_inline_and_the_papers_values_beside_ours() {
    let loaded = epicycle_io::examples::default_gearbox();
    assert!(is_paper_case(&loaded.gearbox));
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    // 8 mode groups, 2 energy charts, stiffness and its detail, resonances, 5 responses, stability,
    // Campbell, the modes against carrier speed, the forced response and its peaks on the
    // Campbell diagram, spectrum, the sensor path.
    assert_eq!(r.figures.len(), 8 + 2 + 2 + 1 + 5 + 7);
    for name in ["carrier-speed", "forced-response", "forced-campbell"] {
        assert!(r.figures.iter().any(|f| f.name == name), "{name}");
    }
    assert!(r
        .html
        .contains("<h2 id=\"forced-response\">Forced response under load</h2>"));
    // Load sharing: each error's factor, and a Monte Carlo over illustrative tolerances.
    assert!(r
        .html
        .contains("<h2 id=\"load-sharing\">Load sharing with manufacturing errors</h2>"));
    for text in [
        "pin 10 um off tangentially",
        "teeth 10 um thinner",
        "planet 1 eccentric by 10 um (worst over the rotation)",
        "Over 1000 random sets of these errors",
    ] {
        assert!(r.html.contains(text), "{text}");
    }
    assert!(r.html.contains(
        "Divergence boundaries (a frequency passes through zero), carrier rpm: 224085, 243069"
    ));
    assert_eq!(
        r.html.matches("<figure class=\"plot\"").count(),
        r.figures.len()
    );
    assert_eq!(r.html.matches("<svg").count(), r.figures.len());
    for f in &r.figures {
        assert!(r.html.contains(&format!("<li data-figure=\"{}\">", f.name)));
        assert!(r
            .html
            .contains(&format!("data-figure=\"{}\">\n<svg", f.name)));
        assert_eq!(&f.png[1..4], b"PNG", "{}", f.name);
    }
    assert!(r.html.contains("paper, Table 2 (Hz)"));
    assert!(r.html.contains("paper, Table 3"));
    for v in PAPER_TABLE2_HZ {
        assert!(r.html.contains(&format!(">{v:.0}</td>")), "{v} Hz");
    }
    assert!(!r.html.contains("<script"), "no scripts");
    // Nothing to fetch: the only URLs are the SVG namespace declarations.
    assert!(r
        .html
        .match_indices("http")
        .all(|(i, _)| r.html[i..].starts_with("http://www.w3.org/")));
    // The consistency warnings of Table 1 are listed.
    assert!(r.html.contains("ring.teeth: Z_r = 73"));
    // The teeth stay in contact at every speed (eps 1e-3): no contact analysis.
    assert!(!r.html.contains("Tooth contact loss"));
}

/// The report takes the file's `[simulation]` torque, transmission error and contact: the
/// forced response says so, and with contact asked the orbits with contact loss are traced
/// although the linear response keeps contact (one orbit at every speed, no fold).
#[test]
fn the_report_takes_the_files_load_transmission_error_and_contact() {
    let loaded = paper_file("te", |t| {
        t + "\n[simulation]\ntorque = \"200 N m\"\ntransmission_error = \"0.5 um\"\ncontact = true\n"
    });
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    assert!(r.html.contains(
        "and the simulation's unloaded transmission error (0.500 um (peak) at the mesh frequency on every mesh)"
    ));
    assert!(r
        .html
        .contains("The steady periodic response under 200 N m on the sun"));
    assert!(r
        .html
        .contains("The simulation asks for contact, so the periodic orbits were traced again"));
    assert!(r
        .html
        .contains("no fold: one orbit at every speed, no jump"));
    let plain = epicycle_io::examples::default_gearbox();
    let p = build(&plain, &quick(&plain), &|_, _| {}).unwrap();
    assert!(!p.html.contains("unloaded transmission error ("));
}

/// A transmission error with more harmonics than the forced response keeps by default (12)
/// raises the harmonics the report's balance keeps, rather than failing the report.
#[test]
fn the_report_keeps_every_harmonic_of_the_files_transmission_error() {
    let peaks: Vec<String> = (1..=14)
        .map(|l| format!("\"{} um\"", 0.1 / l as f64))
        .collect();
    let loaded = paper_file("te14", |t| {
        t + &format!(
            "\n[simulation]\ntransmission_error = [{}]\n",
            peaks.join(", ")
        )
    });
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    assert!(r.html.contains("(14 mesh harmonics,"), "harmonics kept");
    assert!(r
        .html
        .contains("at mesh harmonics 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14"));
}

/// A gearbox whose linear response loses contact gets the periodic orbits with the contact
/// law beside it: the paper's gearbox with a cosine variation of eps 0.2 and 2 % damping,
/// whose branch folds at 164.0 rpm (down-sweep) and 211.5 rpm (up-sweep), the folds the
/// contact validation finds on the same setting by its own continuation
/// (`a_slow_sweep_shows_the_hysteresis_of_the_balance` in epicycle-io's validation).
#[test]
fn a_response_that_loses_contact_gets_its_orbits_with_contact_loss() {
    let loaded = paper_file("light", |t| {
        t.replace("damping_ratio = 0.01", "damping_ratio = 0.02")
            + "\n[mesh_variation]\nwaveform = \"cosine\"\neps = 0.2\n"
    });
    let mut s = quick(&loaded);
    s.range_rpm = (0.0, 300.0);
    s.stability_rpm = Settings::stability_range(s.range_rpm);
    let r = build(&loaded, &s, &|_, _| {}).unwrap();
    let h = &r.html;
    assert!(h.contains("<h3 id=\"contact\">Tooth contact loss</h3>"));
    assert!(h.contains("a mesh force falls below zero, so the periodic orbits were traced again"));
    for fold in [
        "<tr><td>211.5</td><td>61.66</td>",
        "<td>up-sweep</td>",
        "<tr><td>164.0</td><td>47.82</td>",
        "<td>down-sweep</td>",
    ] {
        assert!(h.contains(fold), "{fold}");
    }
    let figure = r
        .figures
        .iter()
        .find(|f| f.name == "forced-response")
        .unwrap();
    assert!(figure.caption.contains("The linear response loses contact"));
    assert!(h.contains("with contact loss (largest mesh)"));
}

#[test]
fn another_gearbox_gets_no_paper_columns_and_its_own_components() {
    let loaded = epicycle_io::examples::load("lin-parker-3")
        .unwrap()
        .unwrap();
    assert!(!is_paper_case(&loaded.gearbox));
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    assert!(!r.html.contains("paper, Table"));
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    assert!(names.contains(&"response-ring"), "{names:?}");
    assert!(names.contains(&"campbell"));
}

#[test]
fn a_changed_table_1_is_not_the_paper_case() {
    let mut g = epicycle_core::Gearbox::paper_table1();
    g.planet.mass *= 1.01;
    assert!(!is_paper_case(&g));
}

#[test]
fn bad_settings_are_reported_together() {
    let loaded = epicycle_io::examples::default_gearbox();
    let mut s = quick(&loaded);
    s.grid = (1, 5);
    s.eps = (0.2, 1.5);
    s.duration = -1.0;
    let e = build(&loaded, &s, &|_, _| {}).unwrap_err().to_string();
    for part in ["--grid 1x5", "--eps 0.2..1.5", "--duration -1 s"] {
        assert!(e.contains(part), "{part} in {e}");
    }
}

#[test]
fn progress_reaches_the_end() {
    let loaded = epicycle_io::examples::default_gearbox();
    let last = std::sync::Mutex::new(0.0f64);
    build(&loaded, &quick(&loaded), &|_, f| {
        let mut l = last.lock().unwrap();
        *l = l.max(f);
    })
    .unwrap();
    assert_eq!(*last.lock().unwrap(), 1.0);
}

/// With a simulated fault the spectrum marks that fault's family (Feng & Zuo's lines, from
/// the same list as `epicycle frequencies`), passed and cancelled; without one it does not.
#[test]
fn the_spectrum_marks_the_family_of_the_simulated_fault() {
    // The paper's file with its planet bearings' geometry, for a bearing fault.
    let text = epicycle_io::examples::find("paper")
        .unwrap()
        .toml
        .replace("# [planets.bearing]", "[planets.bearing]")
        .replace("# rollers", "rollers")
        .replace("# roller_diameter", "roller_diameter")
        .replace("# pitch_diameter", "pitch_diameter");
    let loaded = epicycle_io::load_str(&text, "paper with bearings").unwrap();
    // The spectrum figure of `loaded` with the faults `a;b;...`.
    let spectrum_of = |loaded: &epicycle_io::Loaded, faults: &str| {
        let mut s = quick(loaded);
        s.faults = faults
            .split(';')
            .filter(|f| !f.is_empty())
            .map(|f| epicycle_io::faults::parse(f).unwrap())
            .collect();
        let r = build(loaded, &s, &|_, _| {}).unwrap();
        r.figures
            .into_iter()
            .find(|f| f.name == "spectrum")
            .unwrap()
    };
    let spectrum = |faults: &str| spectrum_of(&loaded, faults);
    let healthy = spectrum("");
    assert!(!healthy.svg.contains("fault family"));
    assert!(
        !healthy.caption.contains("Further dots"),
        "{}",
        healthy.caption
    );
    let faulty = spectrum("sun-tooth:depth=0.3");
    assert!(faulty.svg.contains("fault family: passed"));
    assert!(faulty.svg.contains("fault family: cancelled"));
    assert!(
        faulty.caption.contains("the sun fault family"),
        "{}",
        faulty.caption
    );
    let two = spectrum("ring-tooth:depth=0.3;bearing-outer:planet=1,force=50N");
    assert!(
        two.caption
            .contains("the ring fault, outer race fault families"),
        "{}",
        two.caption
    );
    // The file's own damaged tooth is simulated, and its family marked, unless a simulated
    // tooth fault replaces it.
    let damaged = epicycle_io::load_str(
        &format!("{text}\n[mesh_variation.damage]\ngear = \"planet\"\nplanet = 2\ndepth = 0.3\n"),
        "paper with a damaged planet tooth",
    )
    .unwrap();
    let of = |faults: &str| spectrum_of(&damaged, faults).caption;
    let own = of("");
    assert!(own.contains("the planet fault family"), "{own}");
    assert!(
        own.contains("faults: the file's damaged tooth of planet 2"),
        "{own}"
    );
    let replaced = of("sun-tooth:depth=0.3");
    assert!(replaced.contains("the sun fault family"), "{replaced}");
    assert!(
        !replaced.contains("planet fault") && !replaced.contains("the file's damaged"),
        "{replaced}"
    );
    let with_bearing = of("bearing-outer:planet=1,force=50N");
    assert!(
        with_bearing.contains("the planet fault, outer race fault families"),
        "{with_bearing}"
    );
}

/// The paper's gearbox with the tooth geometry (`[gears]`).
fn geared() -> epicycle_io::Loaded {
    paper_file("geared", |t| {
        t + "\n[gears]\nface_width = \"20 mm\"\n[gears.ring]\ntip_shortening = 0.15\n"
    })
}

/// The stiffness figure's illustrative damage: with the tooth geometry a 1 mm root crack
/// (its equivalent window from the potential-energy method), without it 30 % of a sun
/// tooth's stiffness.
#[test]
fn the_illustrative_damage_is_a_crack_when_the_geometry_is_given() {
    let caption = |loaded: &epicycle_io::Loaded| {
        build(loaded, &quick(loaded), &|_, _| {})
            .unwrap()
            .figures
            .into_iter()
            .find(|f| f.name == "mesh-stiffness")
            .unwrap()
            .caption
    };
    let plain = caption(&epicycle_io::examples::default_gearbox());
    assert!(
        plain.contains("30.00 % of the stiffness lost over 1 mesh period"),
        "{plain}"
    );
    let geared = geared();
    let c = caption(&geared);
    assert!(
        c.contains("a 1 mm root crack at 45 deg on a sun tooth"),
        "{c}"
    );
    assert!(c.contains("over 2 mesh periods"), "{c}");
}

/// With the tooth geometry the report draws the sun-planet mesh over a damaged tooth's
/// engagement in physical units, with a crack and a spall; its losses are those of the
/// windows the analyses use; without `[gears]` there is no such figure.
#[test]
fn the_geometry_figure_draws_a_crack_and_a_spall() {
    let figures =
        |loaded: &epicycle_io::Loaded| build(loaded, &quick(loaded), &|_, _| {}).unwrap().figures;
    let plain = figures(&epicycle_io::examples::default_gearbox());
    assert!(plain.iter().all(|f| f.name != "mesh-stiffness-geometry"));
    let geared = geared();
    let all = figures(&geared);
    let f = all
        .iter()
        .find(|f| f.name == "mesh-stiffness-geometry")
        .expect("the geometry figure");
    assert!(
        f.caption.contains("1 mm root crack") && f.caption.contains("spall"),
        "{}",
        f.caption
    );
    // The crack's loss here is the depth of the window the stiffness figure draws.
    let stiffness = &all
        .iter()
        .find(|f| f.name == "mesh-stiffness")
        .unwrap()
        .caption;
    let depth = stiffness
        .split("sun tooth: ")
        .nth(1)
        .and_then(|t| t.split(" %").next())
        .unwrap();
    assert!(
        f.caption.contains(&format!("root crack at 45 deg (mouth halfway up the fillet, through the face): {depth} % of the stiffness-time integral lost")),
        "{depth}: {}",
        f.caption
    );
    for name in [
        "healthy",
        "1 mm root crack at 45 deg",
        "2 mm x 2 mm spall, 0.2 mm deep, at the pitch circle",
    ] {
        assert!(f.svg.contains(name), "{name} not in the legend");
    }
}

#[test]
fn the_torsional_model_has_no_carrier_speed_figure_and_says_why() {
    let mut loaded = epicycle_io::examples::default_gearbox();
    loaded.settings.model = epicycle_core::ModelKind::Torsional;
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    assert!(!r.figures.iter().any(|f| f.name == "carrier-speed"));
    assert!(r.html.contains("The torsional model has no translations"));
}

/// The file's `[simulation] bearing_clearance` reaches the report's simulation and its
/// contact analysis: the orbits are traced although the linear response keeps contact, the
/// clearance and its bearing forces are stated, and the simulation says each planet stayed
/// on its pin (100 N m presses it there with about 2742 N).
#[test]
fn the_report_takes_the_files_bearing_clearance() {
    let loaded = paper_file("clearance", |t| {
        t + "\n[simulation]\nbearing_clearance = \"20 um\"\n"
    });
    let r = build(&loaded, &quick(&loaded), &|_, _| {}).unwrap();
    assert!(
        r.html
            .contains("The simulation asks for a planet-bearing clearance, so the periodic orbits were traced again"),
        "contact analysis traced"
    );
    assert!(r
        .html
        .contains("Every planet bearing has a radial clearance of 20.0 um"));
    // From the map's first speed (100 rpm) the continuation's first trace turns back at
    // 108 rpm, a long step landing below the start; the finer trace that follows reaches
    // the range's end (`a_branch_that_leaves_the_range_through_its_start_stops_there`),
    // so there is no note of a branch that left the range.
    assert!(r
        .html
        .contains("arclength continuation from 100 to 6000 rpm"));
    assert!(!r.html.contains("left the speed range through its start"));
    assert!(r
        .html
        .contains("no fold: one orbit at every speed, no jump"));
    assert!(r.html.contains(
        "The simulation's planet-bearing clearance 20.0 um: planet 1 on its pin throughout, force up to"
    ));
    let plain = epicycle_io::examples::default_gearbox();
    let p = build(&plain, &quick(&plain), &|_, _| {}).unwrap();
    assert!(!p.html.contains("planet-bearing clearance"));
}
