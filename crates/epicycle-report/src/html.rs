//! The HTML page: every section, the figures inline as SVG, no scripts, no external files.

use std::fmt::Write;

use epicycle_core::frequencies::Kind;
use epicycle_core::operating::Speed;

use crate::compute::Results;
use crate::{
    is_paper_case, Figure, Settings, FIGURE_DIR, PAPER_TABLE2_HZ, PAPER_TABLE3_HZ, PAPER_TABLE5,
};

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

const STYLE: &str = "
body { font-family: 'DejaVu Sans', Verdana, sans-serif; margin: 0 auto; max-width: 1000px;
  padding: 0 20px 40px; color: #1a202c; line-height: 1.45; }
h1 { margin-top: 24px; } h2 { border-bottom: 2px solid #cbd5e0; padding-bottom: 4px; margin-top: 36px; }
table { border-collapse: collapse; margin: 10px 0; font-size: 14px; }
th, td { border: 1px solid #cbd5e0; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #edf2f7; } td.n { text-align: right; font-variant-numeric: tabular-nums; }
pre { background: #f7fafc; border: 1px solid #e2e8f0; padding: 8px; overflow-x: auto; font-size: 12.5px; }
figure.plot { margin: 16px 0; } figure.plot svg { max-width: 100%; height: auto; border: 1px solid #e2e8f0; }
figcaption { font-size: 13.5px; color: #2d3748; }
.shapes { display: flex; flex-wrap: wrap; gap: 8px; } .shapes figure.plot { width: 440px; margin: 4px; }
.warn { color: #9c4221; } .paper { background: #fffaf0; } nav ol { columns: 2; font-size: 14px; }
";

fn figure_html(o: &mut String, f: &Figure, number: usize) {
    let _ = write!(
        o,
        "<figure class=\"plot\" id=\"fig-{n}\" data-figure=\"{n}\">\n{svg}\n<figcaption><b>Figure \
         {number}. {t}.</b> {c} Files: <a href=\"{d}/{n}.svg\">{n}.svg</a>, <a \
         href=\"{d}/{n}.png\">{n}.png</a>.</figcaption>\n</figure>\n",
        n = esc(&f.name),
        svg = strip_xml_declaration(&f.svg),
        t = esc(&f.title),
        c = esc(&f.caption),
        d = FIGURE_DIR,
    );
}

fn strip_xml_declaration(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

fn row(o: &mut String, cells: &[String]) {
    o.push_str("<tr>");
    for c in cells {
        if numeric(c) {
            let _ = write!(o, "<td class=\"n\">{}</td>", esc(c));
        } else {
            let _ = write!(o, "<td>{}</td>", esc(c));
        }
    }
    o.push_str("</tr>\n");
}

/// A number, possibly with a unit (`4.35e2`, `22.850 mm`, `0.01 (1)`): right-aligned.
fn numeric(c: &str) -> bool {
    let words: Vec<&str> = c.split_whitespace().collect();
    !words.is_empty() && words.len() <= 3 && words[0].parse::<f64>().is_ok()
}

fn head(o: &mut String, cells: &[&str]) {
    o.push_str("<table>\n<tr>");
    for c in cells {
        let _ = write!(o, "<th>{}</th>", esc(c));
    }
    o.push_str("</tr>\n");
}

fn hz_list(v: &[f64]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.iter()
            .map(|f| format!("{f:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
            + " Hz"
    }
}

/// The whole page.
pub fn page(r: &Results, s: &Settings, figures: &[Figure]) -> String {
    let g = &r.gearbox;
    let paper = is_paper_case(g);
    let fig = |name: &str| figures.iter().position(|f| f.name == name);
    let mut o = String::new();
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<link rel=\"icon\" href=\"data:,\">\n<meta \
         name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>epicycle \
         report: {name}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>epicycle report: \
         {name}</h1>\n<p>Gearbox <b>{name}</b> from {src}; model <b>{model}</b> ({desc}, {dof} \
         DOF); epicycle {ver}. Every figure below is also a file in <code>{FIGURE_DIR}/</code> \
         (SVG and PNG).{paper_note}</p>\n",
        name = esc(&g.name),
        src = esc(&r.source),
        model = esc(r.model.kind.name()),
        desc = esc(r.model.kind.description()),
        dof = r.model.dof(),
        ver = env!("CARGO_PKG_VERSION"),
        paper_note = if paper {
            " This is the paper's case study (Table 1 as printed): the paper's values stand \
             beside epicycle's, shaded."
        } else {
            ""
        }
    );
    // Contents and the list of figures (the browser test counts these).
    o.push_str("<nav id=\"contents\"><h2>Contents</h2><ol>\n");
    for (id, title) in [
        ("gearbox", "The gearbox"),
        ("equations", "Equations of motion"),
        ("modes", "Modes"),
        ("energy", "Energy distribution per mode"),
        ("stiffness", "Mesh stiffness"),
        ("resonances", "Possible and realised resonances"),
        ("responses", "Component responses"),
        ("stability", "Stability map"),
        ("campbell", "Campbell diagram"),
        ("carrier-speed", "Modes against carrier speed"),
        ("forced-response", "Forced response under load"),
        ("load-sharing", "Load sharing with manufacturing errors"),
        ("spectrum", "Simulated spectrum"),
        ("fe", "FE comparison"),
    ] {
        let _ = writeln!(o, "<li><a href=\"#{id}\">{title}</a></li>");
    }
    if s.diagnosis.is_some() {
        o.push_str("<li><a href=\"#diagnosis\">Diagnosis of a recorded signal</a></li>\n");
    }
    o.push_str("</ol></nav>\n");
    let _ = writeln!(
        o,
        "<nav id=\"figure-list\" data-count=\"{}\"><h2>Figures</h2><ol>",
        figures.len()
    );
    for f in figures {
        let _ = writeln!(
            o,
            "<li data-figure=\"{n}\"><a href=\"#fig-{n}\">{t}</a></li>",
            n = esc(&f.name),
            t = esc(&f.title)
        );
    }
    o.push_str("</ol></nav>\n");

    gearbox_section(&mut o, r);
    equations_section(&mut o, r);

    // Modes.
    o.push_str("<h2 id=\"modes\">Modes</h2>\n");
    let m = &r.modes;
    let _ = writeln!(
        o,
        "<p>{} modes in {} groups of equal frequency, {} rigid-body. Self-checks: relative \
         residual {:.2e}, orthonormality error {:.2e}. Shapes are M-normalised \
         (Phi<sup>T</sup> M Phi = I). Participation about the shaft axis: effective-mass \
         ratios sum to {:.6} (axis inertia {:.4} kg m²).</p>",
        m.modes.len(),
        m.groups.len(),
        m.rigid_body_modes,
        m.checks.relative_residual,
        m.checks.orthonormality_error,
        m.effective_mass_sum,
        m.axis_inertia
    );
    let mut cols = vec![
        "group",
        "frequency (Hz)",
        "multiplicity",
        "class",
        "dominant motion",
        "dominant strain",
        "effective-mass ratio (1)",
    ];
    if paper {
        cols.push("paper, Table 2 (Hz)");
    }
    head(&mut o, &cols);
    let mut elastic = 0usize;
    for grp in &m.groups {
        let first = &m.modes[grp.modes[0] - 1];
        let emr: f64 = grp
            .modes
            .iter()
            .map(|&k| m.modes[k - 1].effective_mass_ratio)
            .sum();
        let mut cells = vec![
            grp.group.to_string(),
            format!("{:.2}", grp.frequency_hz),
            grp.modes.len().to_string(),
            grp.class.name().to_string(),
            first.dominant_motion.clone(),
            first
                .dominant_strain
                .clone()
                .unwrap_or_else(|| "none".into()),
            format!("{emr:.3e}"),
        ];
        let paper_value = if paper && grp.class != epicycle_core::modal::ModeClass::RigidBody {
            elastic += 1;
            PAPER_TABLE2_HZ.get(elastic - 1).map(|v| format!("{v:.0}"))
        } else {
            None
        };
        if paper {
            cells.push(paper_value.unwrap_or_default());
        }
        o.push_str("<tr>");
        let last = cells.len() - 1;
        for (i, c) in cells.iter().enumerate() {
            let mut class = Vec::new();
            if numeric(c) {
                class.push("n");
            }
            if paper && i == last {
                class.push("paper");
            }
            let _ = write!(o, "<td class=\"{}\">{}</td>", class.join(" "), esc(c));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</table>\n");
    if paper {
        o.push_str(
            "<p class=\"paper\">The paper's Table 2 lists six modal frequencies (in its order, \
             6688 before 6302 Hz) beside epicycle's elastic groups in ascending order. They \
             differ: no physically consistent reading of Table 1 reproduces them (see the \
             docs/validation.md); epicycle does not tune the model toward them.</p>\n",
        );
    }
    o.push_str("<h3>Mode shapes</h3>\n<div class=\"shapes\">\n");
    for (i, f) in figures.iter().enumerate() {
        if f.name.starts_with("mode-") {
            figure_html(&mut o, f, i + 1);
        }
    }
    o.push_str("</div>\n");

    o.push_str("<h2 id=\"energy\">Energy distribution per mode</h2>\n");
    for name in ["energy-kinetic", "energy-strain"] {
        if let Some(i) = fig(name) {
            figure_html(&mut o, &figures[i], i + 1);
        }
    }

    o.push_str("<h2 id=\"stiffness\">Mesh stiffness, healthy and damaged</h2>\n");
    for name in [
        "mesh-stiffness",
        "mesh-stiffness-detail",
        "mesh-stiffness-geometry",
    ] {
        if let Some(i) = fig(name) {
            figure_html(&mut o, &figures[i], i + 1);
        }
    }

    resonances_section(&mut o, r, paper);
    if let Some(i) = fig("resonances") {
        figure_html(&mut o, &figures[i], i + 1);
    }

    o.push_str(
        "<h2 id=\"responses\">Component responses</h2>\n<p>First-order amplitudes of each \
         component group against the mesh frequency (the paper's Figs. 7 to 11).</p>\n",
    );
    for (i, f) in figures.iter().enumerate() {
        if f.name.starts_with("response-") {
            figure_html(&mut o, f, i + 1);
        }
    }

    o.push_str("<h2 id=\"stability\">Stability map</h2>\n");
    if let Some(i) = fig("stability") {
        figure_html(&mut o, &figures[i], i + 1);
    }

    o.push_str("<h2 id=\"campbell\">Campbell diagram</h2>\n");
    if let Some(i) = fig("campbell") {
        figure_html(&mut o, &figures[i], i + 1);
    }
    campbell_table(&mut o, r);

    o.push_str("<h2 id=\"carrier-speed\">Modes against carrier speed</h2>\n");
    carrier_speed_section(&mut o, r);
    if let Some(i) = fig("carrier-speed") {
        figure_html(&mut o, &figures[i], i + 1);
    }

    o.push_str("<h2 id=\"forced-response\">Forced response under load</h2>\n");
    forced_response_section(&mut o, r);
    for name in ["forced-response", "forced-campbell"] {
        if let Some(i) = fig(name) {
            figure_html(&mut o, &figures[i], i + 1);
        }
    }

    o.push_str("<h2 id=\"load-sharing\">Load sharing with manufacturing errors</h2>\n");
    load_sharing_section(&mut o, r);

    o.push_str("<h2 id=\"spectrum\">Simulated spectrum</h2>\n");
    if let Some(i) = fig("spectrum") {
        figure_html(&mut o, &figures[i], i + 1);
    }
    head(
        &mut o,
        &[
            "peak (Hz)",
            "amplitude (m/s²)",
            "matches",
            "its frequency (Hz)",
        ],
    );
    for p in &r.peaks {
        row(
            &mut o,
            &[
                format!("{:.2}", p.hz),
                format!("{:.4e}", p.amplitude),
                p.label
                    .as_ref()
                    .map(|l| l.0.clone())
                    .unwrap_or_else(|| "(none)".into()),
                p.label
                    .as_ref()
                    .map(|l| format!("{:.2}", l.1))
                    .unwrap_or_default(),
            ],
        );
    }
    o.push_str("</table>\n");
    if let Some(c) = r.simulation_settings.bearing_clearance {
        let _ = writeln!(
            o,
            "<p>The simulation's {}.</p>",
            esc(&epicycle_io::output::signals::bearing_contact_line(
                c,
                &r.simulation.bearing_contact
            ))
        );
    }
    if let Some(i) = fig("sensor-path") {
        figure_html(&mut o, &figures[i], i + 1);
    }

    fe_section(&mut o, s, paper);
    if let Some((source, d)) = &s.diagnosis {
        diagnosis_section(&mut o, source, d);
        for (i, f) in figures.iter().enumerate() {
            if f.name.starts_with("diagnosis-") {
                figure_html(&mut o, f, i + 1);
            }
        }
    }

    let _ = write!(
        o,
        "<h2>Settings</h2>\n<p>Sun speed {:.1} rpm ({}); Campbell range {:.0} to {:.0} rpm; \
         stability map {:.0} to {:.0} rpm x eps {} to {} on {} x {} points; {} mesh \
         harmonics; simulation {} s at {} Hz. Produced by <code>epicycle report</code> \
         {}.</p>\n</body>\n</html>\n",
        s.speed_rpm,
        esc(&s.speed_source),
        s.range_rpm.0,
        s.range_rpm.1,
        s.stability_rpm.0,
        s.stability_rpm.1,
        s.eps.0,
        s.eps.1,
        s.grid.0,
        s.grid.1,
        s.harmonics,
        s.duration,
        s.sample_rate,
        env!("CARGO_PKG_VERSION")
    );
    o
}

fn gearbox_section(o: &mut String, r: &Results) {
    let g = &r.gearbox;
    let mm = |v: f64| format!("{:.3} mm", 1000.0 * v);
    o.push_str("<h2 id=\"gearbox\">The gearbox</h2>\n");
    head(o, &["member", "teeth", "pitch radius", "mass", "inertia"]);
    for (name, gear) in [("sun", &g.sun), ("planet", &g.planet), ("ring", &g.ring)] {
        row(
            o,
            &[
                name.into(),
                gear.teeth.to_string(),
                mm(gear.pitch_radius),
                format!("{} kg", gear.mass),
                format!("{} kg m²", gear.inertia),
            ],
        );
    }
    row(
        o,
        &[
            "carrier".into(),
            String::new(),
            mm(g.carrier.radius),
            g.carrier
                .mass
                .map(|m| format!("{m} kg"))
                .unwrap_or_else(|| "(not used)".into()),
            format!("{} kg m²", g.carrier.inertia),
        ],
    );
    o.push_str("</table>\n");
    let angles: Vec<String> = g
        .planet_angles
        .iter()
        .map(|a| format!("{:.1} deg", a.to_degrees()))
        .collect();
    let speed = match r.settings.speed {
        Some(Speed::Constant { sun }) => format!("{:.1} rpm", sun * 60.0 / std::f64::consts::TAU),
        Some(Speed::Range { min, max }) => format!(
            "{:.1} to {:.1} rpm",
            min * 60.0 / std::f64::consts::TAU,
            max * 60.0 / std::f64::consts::TAU
        ),
        None => "not given".into(),
    };
    head(o, &["quantity", "value"]);
    for (k, v) in [
        (
            "planets",
            format!("{} at {}", g.planet_count(), angles.join(", ")),
        ),
        (
            "pressure angle",
            format!("{:.2} deg", g.pressure_angle.to_degrees()),
        ),
        (
            "sun-planet mesh stiffness k0",
            format!("{:.4e} N/m", g.sun_planet_mesh.value),
        ),
        (
            "ring-planet mesh stiffness k0",
            format!("{:.4e} N/m", g.ring_planet_mesh.value),
        ),
        (
            "planet bearing stiffness",
            format!(
                "radial {:.4e} N/m, tangential {:.4e} N/m",
                g.planet_bearing.radial, g.planet_bearing.tangential
            ),
        ),
        ("damping ratio", format!("{} (1)", g.damping_ratio)),
        ("operating speed (sun)", speed),
        (
            "mesh stiffness variation",
            format!(
                "{} waveform, eps = {} (1), {} harmonics, {:?} phasing",
                r.settings.mesh_variation.waveform.name(),
                r.settings.mesh_variation.amplitude,
                r.settings.mesh_variation.harmonics,
                r.settings.mesh_variation.phasing
            ),
        ),
    ] {
        row(o, &[k.into(), v]);
    }
    o.push_str("</table>\n");
    if r.warnings.is_empty() {
        o.push_str("<p>No consistency warnings.</p>\n");
    } else {
        let _ = writeln!(
            o,
            "<p class=\"warn\">{} consistency warning{} (suspicious but possible; the analyses \
             use the numbers as given):</p>\n<ul class=\"warn\" id=\"warnings\">",
            r.warnings.len(),
            if r.warnings.len() == 1 { "" } else { "s" }
        );
        for w in &r.warnings {
            let _ = writeln!(o, "<li>{}</li>", esc(w));
        }
        o.push_str("</ul>\n");
    }
}

/// The unit of a model parameter, from its symbol's name.
fn parameter_unit(name: &str) -> &'static str {
    if name.starts_with("cos(") || name.starts_with("sin(") {
        "(1)"
    } else if name.starts_with('k') && name.ends_with("theta") {
        "N m/rad"
    } else if name.starts_with("K_") || name.starts_with("k_") {
        "N/m"
    } else if name.starts_with("I_") {
        "kg m²"
    } else if name.starts_with("m_") {
        "kg"
    } else if name.starts_with("r_") {
        "m"
    } else {
        "(SI)"
    }
}

fn equations_section(o: &mut String, r: &Results) {
    let eq = &r.equations;
    o.push_str("<h2 id=\"equations\">Equations of motion</h2>\n");
    let _ = writeln!(
        o,
        "<p>Lagrange's equations d/dt(dT/dq') + dU/dq = 0, derived symbolically from the \
         model's energy terms ({} coordinates: {}; angles in rad, displacements in m).</p>",
        eq.coordinates.len(),
        esc(&eq.coordinates.join(", "))
    );
    let mut text = String::from("kinetic energy T = sum of:\n");
    for t in &eq.kinetic {
        let _ = writeln!(text, "  {t}");
    }
    text.push_str("\nstrain energy U = sum of:\n");
    for t in &eq.strain {
        let _ = writeln!(text, "  {t}");
    }
    text.push_str("\nmesh deflections (positive when the teeth are compressed):\n");
    for t in &eq.deflections {
        let _ = writeln!(text, "  {t}");
    }
    text.push_str("\nequations, one per coordinate [q]:\n");
    for t in &eq.text {
        let _ = writeln!(text, "  {t}");
    }
    text.push_str("\nparameters:\n");
    for (name, v) in &eq.parameters {
        let _ = writeln!(text, "  {name:<14} = {v:.6e} {}", parameter_unit(name));
    }
    if !eq.notes.is_empty() {
        text.push_str("\nnotes:\n");
        for n in &eq.notes {
            let _ = writeln!(text, "  {n}");
        }
    }
    let _ = writeln!(o, "<pre id=\"equations-text\">{}</pre>", esc(&text));
}

fn resonances_section(o: &mut String, r: &Results, paper: bool) {
    let a = &r.resonances;
    o.push_str("<h2 id=\"resonances\">Possible and realised resonances</h2>\n");
    let realisable = a.resonances.iter().filter(|x| x.realisable).count();
    let _ = writeln!(
        o,
        "<p>{} candidate resonances ({} distinct possible frequencies), {} realisable (non-zero \
         coupling); realised per component when its first-order amplitude is within [{}, 1] of \
         its largest. {} waveform, eps = {}, {} harmonics, damping ratio {}, zeroth order \
         {}.</p>",
        a.resonances.len(),
        a.possible_hz.len(),
        realisable,
        a.threshold,
        esc(&a.waveform),
        a.eps,
        a.harmonics,
        a.damping_ratio,
        esc(&a.zeroth_order)
    );
    let mut cols = vec!["component", "epicycle, realised"];
    if paper {
        cols.push("paper, Table 3");
    }
    head(o, &cols);
    for (comp, list) in &a.realised_hz {
        let mut cells = vec![comp.clone(), hz_list(list)];
        if paper {
            let key = if comp.starts_with("bearings") {
                "bearings"
            } else {
                comp.as_str()
            };
            let p = PAPER_TABLE3_HZ
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| hz_list(v))
                .unwrap_or_default();
            cells.push(p);
        }
        o.push_str("<tr>");
        let n = cells.len();
        for (i, c) in cells.iter().enumerate() {
            let class = if paper && i + 1 == n {
                " class=\"paper\""
            } else {
                ""
            };
            let _ = write!(o, "<td{class}>{}</td>", esc(c));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</table>\n");
    if paper {
        o.push_str(
            "<p class=\"paper\">The paper's Table 3 lists the bearings together; epicycle \
             separates their tangential (x) and radial (y) deflections. The values differ \
             because the natural frequencies differ (every resonance is a sum or difference of \
             them) and because the paper does not give its zeroth-order amplitudes, damping or \
             waveform.</p>\n",
        );
    }
}

fn load_sharing_section(o: &mut String, r: &Results) {
    let l = match &r.load_sharing {
        Ok(l) => l,
        Err(why) => {
            let _ = writeln!(o, "<p>{}</p>", esc(why));
            return;
        }
    };
    let _ = writeln!(
        o,
        "<p>The planets' quasi-static mesh loads under {} N m on the sun with the meshes at          their mean stiffness (<code>epicycle load-sharing</code>, docs/load-sharing.md).          The mesh load factor K_gamma is the largest planet's load over the mean (ISO          6336-1). Each error alone:</p>",
        l.torque
    );
    head(o, &["error", "K_gamma sun-planet", "K_gamma ring-planet"]);
    for (label, k, kr) in &l.rows {
        row(o, &[label.clone(), format!("{k:.4}"), format!("{kr:.4}")]);
    }
    o.push_str("</table>\n");
    let t = &l.tolerances;
    let d = &l.distribution;
    let mut what = vec![format!(
        "each pin's centre within a {:.0} um circle",
        t.position * 1e6
    )];
    let runout: Vec<&str> = [
        ("the sun", t.runout_sun),
        ("the ring", t.runout_ring),
        ("each planet", t.runout_planets),
    ]
    .iter()
    .filter(|(_, x)| *x > 0.0)
    .map(|(n, _)| *n)
    .collect();
    if !runout.is_empty() {
        what.push(format!(
            "a radial run-out within {:.0} um for {}",
            t.runout_planets.max(t.runout_sun).max(t.runout_ring) * 1e6,
            runout.join(", ")
        ));
    }
    what.push(format!(
        "each planet's tooth thickness in a {:.0} um band",
        t.thickness * 1e6
    ));
    let _ = writeln!(
        o,
        "<p>Over {} random sets of these errors within illustrative tolerances (not the \
         file's: {}; seed {}), the worst position over the rotation in each: K_gamma mean \
         {:.4}, median {:.4}, 95 % {:.4}, 99 % {:.4}, largest {:.4}; samples with contact \
         loss: {}. <code>epicycle load-sharing --tolerance --runout-tolerance \
         --thickness-tolerance</code> takes the design's own. Beside it, the value a \
         rating without this analysis would assume for {} planets is {:.2} ({}); {:.1} % \
         of the samples exceed it.</p>",
        d.samples,
        what.join(", "),
        d.seed,
        d.mean,
        d.p50,
        d.p95,
        d.p99,
        d.max,
        d.contact_loss_samples,
        d.application.planets,
        d.application.k_gamma,
        esc(d.application.source),
        100.0 * d.application.exceeded_by
    );
}

fn forced_response_section(o: &mut String, r: &Results) {
    let f = match &r.forced {
        Ok(f) => f,
        Err(why) => {
            let _ = writeln!(o, "<p>{}</p>", esc(why));
            return;
        }
    };
    let (lo, hi) = (f.sun_rpm[0], f.sun_rpm[f.sun_rpm.len() - 1]);
    let _ = writeln!(
        o,
        "<p>The steady periodic response under {} N m on the sun, at {} sun speeds from \
         {lo:.0} to {hi:.0} rpm, by harmonic balance of the time-varying mesh stiffness{} \
         ({} mesh harmonics, {} unknowns per speed; <code>epicycle response</code>, \
         docs/forced-response.md). The dynamic factor K_v is the largest dynamic mesh force \
         over the mean static force; the largest truncation estimate is {:.1e}.</p>",
        f.torque_nm,
        f.sun_rpm.len(),
        epicycle_io::output::response::transmission_error_text(&f.transmission_error_m)
            .map(|t| format!(
                " and the simulation's unloaded transmission error ({})",
                esc(&t)
            ))
            .unwrap_or_default(),
        f.harmonics,
        f.unknowns,
        f.truncation.iter().copied().fold(0.0, f64::max)
    );
    let notes = [
        epicycle_io::output::response::unresolved_note(f),
        f.unstable.as_ref().and_then(|u| {
            let n = u.iter().filter(|x| **x).count();
            (n > 0).then(|| {
                format!(
                    "{n} of the speeds are Floquet unstable: the periodic response is not reached there"
                )
            })
        }),
        {
            let n = f.contact_loss.iter().filter(|x| **x).count();
            (n > 0).then(|| {
                format!(
                    "at {n} speeds a mesh force falls below zero: the teeth separate, and the linear result does not hold there"
                )
            })
        },
    ];
    for n in notes.into_iter().flatten() {
        let _ = writeln!(o, "<p><strong>Note:</strong> {}</p>", esc(&n));
    }
    head(
        o,
        &[
            "sun rpm",
            "mesh Hz",
            "K_v",
            "mesh",
            "mode group",
            "mode (Hz)",
            "mesh order",
            "share",
        ],
    );
    if f.peaks.is_empty() {
        o.push_str("<tr><td colspan=\"8\">no peak in the range</td></tr>\n");
    }
    for p in &f.peaks {
        let _ = writeln!(
            o,
            "<tr><td>{:.0}</td><td>{:.1}</td><td>{:.4}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.3}</td><td>{:.0}%</td></tr>",
            p.sun_rpm,
            p.mesh_hz,
            p.dynamic_factor,
            esc(&p.mesh),
            p.mode_group,
            p.mode_hz,
            p.order,
            100.0 * p.share
        );
    }
    o.push_str("</table>\n");
    head(
        o,
        &[
            "bearing",
            "static force (N)",
            "largest force (N)",
            "at sun rpm",
        ],
    );
    for b in &f.bearings {
        let (j, mx) = epicycle_core::response::largest(&b.max_force_n);
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.0}</td></tr>",
            esc(&b.name),
            b.static_force_n,
            mx,
            f.sun_rpm[j]
        );
    }
    o.push_str("</table>\n");
    if let Some(c) = &r.contact {
        contact_section(o, f, c);
    }
}

/// The periodic orbits with tooth contact loss beside the linear response.
fn contact_section(
    o: &mut String,
    linear: &epicycle_core::response::ForcedResponse,
    c: &Result<epicycle_core::response::ContactResponse, String>,
) {
    o.push_str("<h3 id=\"contact\">Tooth contact loss</h3>\n");
    let c = match c {
        Ok(c) => c,
        Err(why) => {
            let _ = writeln!(o, "<p>The contact analysis failed: {}</p>", esc(why));
            return;
        }
    };
    if c.sun_rpm.is_empty() || linear.sun_rpm.is_empty() {
        o.push_str("<p>The continuation gave no orbit.</p>\n");
        return;
    }
    let lost = linear.contact_loss.iter().filter(|x| **x).count();
    let why = if lost > 0 {
        format!(
            "At {lost} of the linear response's speeds a mesh force falls below zero, so the \
             periodic orbits were traced again"
        )
    } else {
        format!(
            "The simulation asks for {}, so the periodic orbits were traced again",
            if c.bearing_clearance_m.is_some() {
                "a planet-bearing clearance"
            } else {
                "contact"
            }
        )
    };
    let clearance = match c.bearing_clearance_m {
        Some(b) => {
            let off = c.bearing_free.iter().filter(|x| **x > 0.0).count();
            let most = c.bearing_force_n.iter().copied().fold(0.0, f64::max);
            format!(
                " Every planet bearing has a radial clearance of {:.1} um (the quasi-static \
                 orbit presses each planet on its pin with up to {:.0} N over a mesh period): \
                 on {off} orbits a planet leaves its pin over part of the period, and the \
                 largest bearing force is {most:.0} N.",
                b * 1e6,
                c.static_bearing_force_n
            )
        }
        None => String::new(),
    };
    let separating = c.separated.iter().filter(|x| **x > 0.0).count();
    let (j, top) = epicycle_core::response::largest(&c.dynamic_factor);
    let worst: Vec<f64> = (0..linear.sun_rpm.len())
        .map(|k| {
            linear
                .meshes
                .iter()
                .map(|m| m.dynamic_factor[k])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let (jl, top_linear) = epicycle_core::response::largest(&worst);
    let _ = writeln!(
        o,
        "<p>{why} with the contact law: a mesh carries force only in compression{} \
         (harmonic balance with arclength continuation from {:.0} to {:.0} rpm, {} samples a \
         period, Floquet stability along the branch; <code>epicycle response --contact</code>, \
         docs/forced-response.md). Of its {} orbits, {separating} have a mesh out of contact \
         over part of the period.{clearance} The largest K_v is {top:.4} at {:.0} rpm; the \
         linear response's is {top_linear:.4} at {:.0} rpm.</p>",
        match c.backlash_m {
            Some(b) => format!(", the back flanks meeting after {:.1} um", b * 1e6),
            None => ", with no back-flank contact".into(),
        },
        // The range asked (the linear response's speeds); a branch that left it says so
        // in its note below.
        linear.sun_rpm[0],
        linear.sun_rpm[linear.sun_rpm.len() - 1],
        c.samples,
        c.sun_rpm.len(),
        c.sun_rpm[j],
        linear.sun_rpm[jl],
    );
    if let Some(n) = epicycle_io::output::response::contact_unresolved_note(c) {
        let _ = writeln!(o, "<p><strong>Note:</strong> {}</p>", esc(&n));
    }
    if let Some(n) = epicycle_io::output::response::contact_branch_note(c) {
        let _ = writeln!(o, "<p><strong>Note:</strong> {}</p>", esc(&n));
    }
    head(o, &["fold at sun rpm", "mesh Hz", "K_v", "the jump of"]);
    if c.folds.is_empty() {
        o.push_str("<tr><td colspan=\"4\">no fold: one orbit at every speed, no jump</td></tr>\n");
    }
    for f in &c.folds {
        let _ = writeln!(
            o,
            "<tr><td>{:.1}</td><td>{:.2}</td><td>{:.4}</td><td>{}</td></tr>",
            f.sun_rpm,
            f.mesh_hz,
            f.dynamic_factor,
            esc(&f.sweep)
        );
    }
    o.push_str("</table>\n");
}

fn carrier_speed_section(o: &mut String, r: &Results) {
    let Some(c) = &r.carrier_sweep else {
        o.push_str(
            "<p>The torsional model has no translations: a turning carrier changes none of \
             its modes. Run the planar or the paper model for the gyroscopic and centripetal \
             effects.</p>\n",
        );
        return;
    };
    let boundaries: Vec<String> = {
        let mut b: Vec<f64> = c.critical.divergence_boundaries_rpm.clone();
        b.dedup_by(|a, x| (*a - *x).abs() <= 1e-6 * *x);
        b.iter().map(|v| format!("{v:.0}")).collect()
    };
    let _ = writeln!(
        o,
        "<p>In the frame that turns with the carrier, the equations gain a Coriolis and a \
         centripetal term (Cooley &amp; Parker 2012). Divergence boundaries (a frequency \
         passes through zero), carrier rpm: {}. Searched from 0 to {:.0} rpm at {} speeds, \
         each change of stability bisected:</p>",
        if boundaries.is_empty() {
            "none".to_string()
        } else {
            boundaries.join(", ")
        },
        c.critical.swept_to / epicycle_core::modal::rotating::RAD_S_PER_RPM,
        c.critical.sweep_points
    );
    head(
        o,
        &[
            "instability",
            "from (carrier rpm)",
            "to (carrier rpm)",
            "frequency (Hz)",
        ],
    );
    if c.critical.instabilities.is_empty() {
        o.push_str("<tr><td colspan=\"4\">none</td></tr>\n");
    }
    for u in &c.critical.instabilities {
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{:.0}</td><td>{}</td><td>{:.1}</td></tr>",
            u.kind.name(),
            u.from_rpm,
            u.to_rpm
                .map_or("beyond the search".to_string(), |t| format!("{t:.0}")),
            u.frequency_hz
        );
    }
    o.push_str("</table>\n");
    let (lo, hi) = c.operating_rpm;
    let first = c
        .critical
        .instabilities
        .first()
        .map(|u| u.from_rpm)
        .unwrap_or(f64::INFINITY);
    let _ = writeln!(
        o,
        "<p>The report's operating range is {lo:.0} to {hi:.0} carrier rpm; {}.</p>",
        if first.is_infinite() {
            "no carrier speed the search reached is unstable".to_string()
        } else if hi < first {
            format!(
                "the first instability lies {:.1} times above its top",
                first / hi.max(1e-9)
            )
        } else {
            "<strong>it reaches an unstable carrier speed</strong>".to_string()
        }
    );
}

fn campbell_table(o: &mut String, r: &Results) {
    let c = &r.campbell;
    let mesh: Vec<_> = c
        .crossings
        .iter()
        .filter(|x| x.excitation_kind == Kind::Mesh)
        .collect();
    let _ =
        writeln!(
        o,
        "<p>The resonances the mesh orders cross between {:.0} and {:.0} rpm: {} crossings{}.</p>",
        c.speed_range_rpm[0],
        c.speed_range_rpm[1],
        mesh.len(),
        if mesh.len() > 80 { " (the first 80 by speed)" } else { "" }
    );
    head(
        o,
        &[
            "excitation",
            "order (per sun revolution)",
            "meets",
            "at (Hz)",
            "sun speed (rpm)",
            "in operating range",
        ],
    );
    for x in mesh.iter().take(80) {
        row(
            o,
            &[
                x.excitation.clone(),
                format!("{:.3}", x.order),
                x.target.clone(),
                format!("{:.1}", x.target_hz),
                format!("{:.0}", x.sun_rpm),
                match x.in_operating_range {
                    Some(true) => "yes".into(),
                    Some(false) => "no".into(),
                    None => "(no operating speed)".into(),
                },
            ],
        );
    }
    o.push_str("</table>\n");
}

/// The diagnosis of `epicycle report --signal`: the speed, the verdict and the family
/// levels (the figures follow it).
fn diagnosis_section(o: &mut String, source: &str, d: &epicycle_core::diagnose::Diagnosis) {
    o.push_str("<h2 id=\"diagnosis\">Diagnosis of a recorded signal</h2>\n");
    let _ = writeln!(
        o,
        "<p>{} ({:.3} s at {} Hz). Speed: {}; mesh frequency {:.2} Hz. {:.1} carrier turns \
         averaged; envelope band {:.0} to {:.0} Hz (fast kurtogram).{} The method and its \
         limits are in docs/diagnose.md.</p>",
        esc(source),
        d.duration_s,
        d.sample_rate,
        esc(&d.speed.method),
        d.speed.mesh_hz,
        d.carrier_turns,
        d.envelope_band.low_hz,
        d.envelope_band.high_hz,
        if d.baseline {
            " Compared with a baseline recording."
        } else {
            ""
        }
    );
    head(o, &["component", "status", "summary", "strongest evidence"]);
    for v in &d.verdict {
        let ev = v
            .evidence
            .first()
            .map(|e| format!("{}: {:.2} (threshold {:.2})", e.what, e.value, e.threshold))
            .unwrap_or_default();
        row(
            o,
            &[v.component.clone(), v.status.clone(), v.summary.clone(), ev],
        );
    }
    o.push_str("</table>\n");
    head(
        o,
        &[
            "family",
            "spectrum",
            "level above the floor (dB)",
            "lines",
            "at least 6 dB",
        ],
    );
    for f in &d.families {
        row(
            o,
            &[
                f.family.clone(),
                f.spectrum.clone(),
                f.level_db
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or_else(|| "-".into()),
                f.lines.len().to_string(),
                f.lines_above.to_string(),
            ],
        );
    }
    o.push_str("</table>\n");
}

fn fe_section(o: &mut String, s: &Settings, paper: bool) {
    o.push_str("<h2 id=\"fe\">FE comparison</h2>\n");
    let Some((path, fe)) = &s.fe else {
        o.push_str(
            "<p>No FE results were given. Run <code>epicycle fe -o fe</code> (Gmsh and \
             CalculiX, minutes) and then <code>epicycle report --fe fe</code> to add the \
             comparison.</p>\n",
        );
        return;
    };
    let rows = fe
        .pointer("/comparison/rows")
        .and_then(|v| v.as_array())
        .cloned()
        .unwrap_or_default();
    let contact = match fe.pointer("/loaded/torque").and_then(|v| v.as_f64()) {
        Some(t) => format!(
            "loaded frictionless contact: the modes about the static state under {t:.1} N m on the sun"
        ),
        None => "bonded tooth contacts (<code>*TIE</code>)".to_string(),
    };
    let _ = writeln!(
        o,
        "<p>From <code>{}</code>: {} FE modes (CalculiX; {contact}), each matched to the mode \
         of largest MAC of the planar lumped model of the same geometry, with the mesh \
         stiffness by ISO 6336-1 and by the potential-energy method from the geometry (PE).</p>",
        esc(&path.display().to_string()),
        rows.len()
    );
    let cols = [
        "FE mode",
        "FE (Hz)",
        "lumped match (Hz)",
        "difference (%)",
        "MAC (1)",
        "PE match (Hz)",
        "PE difference (%)",
        "effective-mass ratio about the axis (1)",
        "description",
    ];
    head(o, &cols);
    let num = |v: Option<&serde_json::Value>, digits: usize| -> String {
        v.and_then(|x| x.as_f64())
            .map(|x| format!("{x:.digits$}"))
            .unwrap_or_default()
    };
    for (i, rw) in rows.iter().enumerate() {
        let bm = rw.get("best_match");
        let pe = rw.get("geometry_match");
        let cells = [
            rw.get("mode")
                .and_then(|v| v.as_u64())
                .map(|v| v.to_string())
                .unwrap_or_else(|| (i + 1).to_string()),
            num(rw.get("frequency_hz"), 2),
            num(bm.and_then(|b| b.get("lumped_hz")), 2),
            num(bm.and_then(|b| b.get("difference_percent")), 1),
            num(bm.and_then(|b| b.get("mac")), 3),
            num(pe.and_then(|b| b.get("lumped_hz")), 2),
            num(pe.and_then(|b| b.get("difference_percent")), 1),
            rw.get("effective_mass_ratio_rz")
                .and_then(|x| x.as_f64())
                .map(|x| format!("{x:.3e}"))
                .unwrap_or_default(),
            rw.get("description")
                .and_then(|x| x.as_str())
                .unwrap_or("")
                .to_string(),
        ];
        row(o, &cells);
    }
    o.push_str("</table>\n");
    if paper {
        paper_table5(o, &rows);
    }
}

/// The paper's Table 5 on its own, with the one correspondence a criterion supports: the
/// mode that carries most of the effective mass about the shaft axis, in the paper's FE
/// and in this one. The paper's FE model is not given, so no other mode can be matched.
fn paper_table5(o: &mut String, rows: &[serde_json::Value]) {
    let ratio = |rw: &serde_json::Value| {
        rw.get("effective_mass_ratio_rz")
            .and_then(|x| x.as_f64())
            .filter(|x| x.is_finite())
    };
    let (paper_mode, paper_row) = PAPER_TABLE5
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .2.total_cmp(&b.1 .2))
        .expect("six rows");
    let others = PAPER_TABLE5
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != paper_mode)
        .map(|(_, r)| r.2)
        .fold(0.0, f64::max);
    let ours = rows
        .iter()
        .enumerate()
        .filter_map(|(i, rw)| ratio(rw).map(|r| (i, r)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    o.push_str(
        "<p>The paper's Table 5 (its FE modes, participation about the shaft axis) is listed \
         apart, not row by row beside the table above: the paper does not give its FE model \
         (mesh, supports, carrier), so its mode shapes cannot be compared with these, and its \
         n-th mode is not this table's n-th mode. ",
    );
    let _ = write!(
        o,
        "The one criterion both tables share is the effective-mass ratio about the shaft \
         axis: the paper's mode {} ({} Hz) carries {} of it (no other paper mode more than \
         {:.2e})",
        paper_mode + 1,
        paper_row.0,
        paper_row.2,
        others
    );
    match ours {
        Some((i, r)) => {
            let rw = &rows[i];
            let mode = rw
                .get("mode")
                .and_then(|v| v.as_u64())
                .map(|v| v.to_string())
                .unwrap_or_else(|| (i + 1).to_string());
            let f = rw
                .get("frequency_hz")
                .and_then(|v| v.as_f64())
                .map(|f| format!("{f:.2}"))
                .unwrap_or_else(|| "?".into());
            let _ = writeln!(
                o,
                ", and here FE mode {} ({} Hz) carries the most, {:.3}: those two are the \
                 shaft-axis torsional mode of each model. No other mode of the paper's table \
                 has a counterpart by any criterion.</p>",
                esc(&mode),
                esc(&f),
                r
            );
        }
        None => o.push_str(
            "; these FE results give no effective-mass ratios, so not even that mode can be \
             matched.</p>\n",
        ),
    }
    head(
        o,
        &[
            "paper's FE mode",
            "frequency (Hz)",
            "participation factor",
            "effective-mass ratio about the axis (1)",
        ],
    );
    for (i, (f, gamma, r)) in PAPER_TABLE5.iter().enumerate() {
        row(
            o,
            &[
                (i + 1).to_string(),
                format!("{f}"),
                format!("{gamma}"),
                format!("{r}"),
            ],
        );
    }
    o.push_str("</table>\n");
}

#[cfg(test)]
mod tests {
    use super::{esc, parameter_unit};

    #[test]
    fn parameters_have_units() {
        assert_eq!(parameter_unit("K_t"), "N/m");
        assert_eq!(parameter_unit("k_rtheta"), "N m/rad");
        assert_eq!(parameter_unit("I_s"), "kg m²");
        assert_eq!(parameter_unit("m_p"), "kg");
        assert_eq!(parameter_unit("r_bs"), "m");
        assert_eq!(parameter_unit("cos(alpha)"), "(1)");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
