//! The forced response over speed as a table, JSON and CSV.

use epicycle_core::response::{largest, ContactResponse, ForcedResponse, TransmissionError};
use serde_json::{json, Value};

use super::Provenance;

/// Speeds where the kept harmonics miss the highest natural frequency, as a phrase (empty
/// when every speed is resolved).
pub fn unresolved_note(r: &ForcedResponse) -> Option<String> {
    let bad: Vec<f64> = r
        .sun_rpm
        .iter()
        .zip(&r.resolved)
        .filter(|(_, ok)| !**ok)
        .map(|(s, _)| *s)
        .collect();
    let hi = bad.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lowest, lowest_mesh) =
        r.sun_rpm
            .iter()
            .zip(&r.mesh_hz)
            .fold((f64::INFINITY, f64::INFINITY), |a, (&s, &f)| {
                if s < a.0 {
                    (s, f)
                } else {
                    a
                }
            });
    (!bad.is_empty()).then(|| {
        format!(
            "{} of {} speeds (up to {:.0} rpm) keep harmonics below the highest natural frequency ({:.0} Hz): there a stiffness that jumps excites modes the balance leaves out and the truncation estimate is not a bound; raise --harmonics ({:.0} reach it from {:.0} rpm up) or use a smooth waveform",
            bad.len(),
            r.sun_rpm.len(),
            hi,
            r.highest_natural_hz,
            (r.highest_natural_hz / lowest_mesh).ceil(),
            lowest
        )
    })
}

/// The speeds of Floquet instability as a phrase.
fn unstable_note(r: &ForcedResponse) -> Option<String> {
    let u = r.unstable.as_ref()?;
    let speeds: Vec<f64> = r
        .sun_rpm
        .iter()
        .zip(u)
        .filter(|(_, x)| **x)
        .map(|(s, _)| *s)
        .collect();
    (!speeds.is_empty()).then(|| {
        format!(
            "PARAMETRIC INSTABILITY (Floquet) at {} of {} speeds, from {:.0} to {:.0} rpm: the periodic response there is unstable and the gearbox does not settle on it",
            speeds.len(),
            r.sun_rpm.len(),
            speeds[0],
            speeds[speeds.len() - 1]
        )
    })
}

/// `0.500 um (peak) at the mesh frequency` or `2.000, 0.500 um (peaks) at mesh harmonics 1,
/// 2`; `None` without an error.
fn peaks_text(peaks: &[f64]) -> Option<String> {
    if peaks.iter().all(|a| *a == 0.0) {
        return None;
    }
    if peaks.len() == 1 {
        return Some(format!(
            "{:.3} um (peak) at the mesh frequency",
            peaks[0] * 1e6
        ));
    }
    let um: Vec<String> = peaks.iter().map(|a| format!("{:.3}", a * 1e6)).collect();
    let at: Vec<String> = (1..=peaks.len()).map(|l| l.to_string()).collect();
    Some(format!(
        "{} um (peaks) at mesh harmonics {}",
        um.join(", "),
        at.join(", ")
    ))
}

/// The meshes' unloaded transmission error in words: `0.500 um (peak) at the mesh
/// frequency on every mesh`, or each kind of mesh's (`... on the sun-planet meshes, none on
/// the ring-planet meshes`), and each planet's own (`; planet 2: ... on its sun-planet
/// mesh`); `None` without an error.
pub fn transmission_error_text(te: &TransmissionError) -> Option<String> {
    if te.is_zero() {
        return None;
    }
    let each = |peaks: &[f64]| peaks_text(peaks).unwrap_or_else(|| "none".into());
    let (sun_own, ring_own) = (
        te.planets.iter().any(|p| p.sun_planet.is_some()),
        te.planets.iter().any(|p| p.ring_planet.is_some()),
    );
    let other = |own: bool| if own { "other " } else { "" };
    let mut t = if te.sun_planet == te.ring_planet {
        let whom = if te.planets.is_empty() {
            "every mesh"
        } else {
            "the other meshes"
        };
        format!("{} on {whom}", each(&te.sun_planet))
    } else {
        format!(
            "{} on the {}sun-planet meshes, {} on the {}ring-planet meshes",
            each(&te.sun_planet),
            other(sun_own),
            each(&te.ring_planet),
            other(ring_own)
        )
    };
    for p in &te.planets {
        let mut parts = Vec::new();
        if let Some(s) = &p.sun_planet {
            parts.push(format!("{} on its sun-planet mesh", each(s)));
        }
        if let Some(r) = &p.ring_planet {
            parts.push(format!("{} on its ring-planet mesh", each(r)));
        }
        t.push_str(&format!("; planet {}: {}", p.planet, parts.join(", ")));
    }
    Some(t)
}

/// The table of `epicycle response`: the settings, the labelled peaks and, per mesh and
/// bearing, the worst value over the speeds.
pub fn response_table(p: &Provenance, r: &ForcedResponse) -> String {
    let mut o = p.table_title("forced response by harmonic balance");
    o.push_str(&format!(
        "torque {} N m on the sun; {} waveform, eps {}; damping ratio {}; {} mesh harmonics (base period {} mesh periods, {} unknowns per speed)\n",
        r.torque_nm, r.waveform, r.eps, r.damping_ratio, r.harmonics, r.period, r.unknowns
    ));
    if let Some(te) = transmission_error_text(&r.transmission_error_m) {
        o.push_str(&format!(
            "unloaded transmission error {te}, each mesh in its own mesh phase\n"
        ));
    }
    let (lo, hi) = (r.sun_rpm[0], r.sun_rpm[r.sun_rpm.len() - 1]);
    o.push_str(&format!(
        "{} sun speeds from {lo:.1} to {hi:.1} rpm (mesh {:.1} to {:.1} Hz); largest truncation estimate {:.2e}\n",
        r.sun_rpm.len(),
        r.mesh_hz[0],
        r.mesh_hz[r.mesh_hz.len() - 1],
        r.truncation.iter().copied().fold(0.0, f64::max)
    ));
    for note in [unresolved_note(r), unstable_note(r)].into_iter().flatten() {
        o.push_str(&format!("note: {note}\n"));
    }
    let lost = r.contact_loss.iter().filter(|x| **x).count();
    if lost > 0 {
        o.push_str(&format!(
            "CONTACT LOSS at {lost} speeds: a mesh force falls below zero, the teeth separate and this linear result does not hold there\n"
        ));
    }
    o.push_str("\npeaks of the largest dynamic factor:\n");
    o.push_str(&format!(
        "{:>10}  {:>10}  {:>7}  {:<20}  {:>5}  {:>10}  {:>6}  {:>6}\n",
        "sun rpm", "mesh Hz", "K_v", "mesh", "mode", "mode Hz", "order", "share"
    ));
    if r.peaks.is_empty() {
        o.push_str("  (none in the range)\n");
    }
    for k in &r.peaks {
        o.push_str(&format!(
            "{:>10.1}  {:>10.2}  {:>7.4}  {:<20}  {:>5}  {:>10.2}  {:>6.3}  {:>5.0}%\n",
            k.sun_rpm,
            k.mesh_hz,
            k.dynamic_factor,
            k.mesh,
            k.mode_group,
            k.mode_hz,
            k.order,
            100.0 * k.share
        ));
    }
    o.push_str("\nmeshes (worst over the speeds):\n");
    o.push_str(&format!(
        "{:<20}  {:>12}  {:>8}  {:>12}  {:>8}  {:>12}  {:>12}\n",
        "mesh", "static (N)", "max K_v", "at rpm", "min (N)", "STE pp (um)", "max DTE (um)"
    ));
    for m in &r.meshes {
        let (j, kv) = largest(&m.dynamic_factor);
        let min = m.min_force_n.iter().copied().fold(f64::INFINITY, f64::min);
        let dte = m.dte_pp_m.iter().copied().fold(0.0, f64::max);
        o.push_str(&format!(
            "{:<20}  {:>12.2}  {:>8.4}  {:>12.1}  {:>8.1}  {:>12.4}  {:>12.4}\n",
            m.name,
            m.static_force_n,
            kv,
            r.sun_rpm[j],
            min,
            m.static_te_pp_m * 1e6,
            dte * 1e6
        ));
    }
    if !r.bearings.is_empty() {
        o.push_str("\nbearings and supports (worst over the speeds; resultant of the translational springs):\n");
        o.push_str(&format!(
            "{:<20}  {:>12}  {:>12}  {:>12}  {:>12}\n",
            "bearing", "static (N)", "max (N)", "at rpm", "dynamic (N)"
        ));
        for b in &r.bearings {
            let (j, mx) = largest(&b.max_force_n);
            let dy = b.dynamic_amplitude_n.iter().copied().fold(0.0, f64::max);
            o.push_str(&format!(
                "{:<20}  {:>12.2}  {:>12.2}  {:>12.1}  {:>12.2}\n",
                b.name, b.static_force_n, mx, r.sun_rpm[j], dy
            ));
        }
    }
    o.push_str("\n(-o FILE --format csv writes every speed; --format json everything)\n");
    o
}

/// The JSON of `epicycle response --format json`.
pub fn response_json(p: &Provenance, r: &ForcedResponse) -> Value {
    p.document(json!({ "response": r }))
}

/// The CSV of `epicycle response --format csv`: one row per speed, per mesh its maximum
/// and minimum force, dynamic factor and DTE, per bearing its maximum and dynamic force.
pub fn response_csv(p: &Provenance, r: &ForcedResponse) -> String {
    let mut o = p.csv_header("forced response");
    o.push_str(&format!(
        "# torque {} N m; {} waveform, eps {}; damping ratio {}; {} mesh harmonics; static mesh forces (N): {}\n",
        r.torque_nm,
        r.waveform,
        r.eps,
        r.damping_ratio,
        r.harmonics,
        r.meshes
            .iter()
            .map(|m| format!("{} {}", m.key, m.static_force_n))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut head = vec![
        "sun_rpm".to_string(),
        "mesh_hz".into(),
        "truncation".into(),
        "resolved".into(),
        "contact_loss".into(),
    ];
    if r.growth_rate.is_some() {
        head.push("floquet_growth_rate_per_s".into());
        head.push("floquet_unstable".into());
    }
    for m in &r.meshes {
        for q in ["max_force_n", "min_force_n", "dynamic_factor", "dte_pp_m"] {
            head.push(format!("{}_{q}", m.key));
        }
    }
    for b in &r.bearings {
        for q in ["max_force_n", "dynamic_force_n"] {
            head.push(format!("{}_{q}", b.key));
        }
    }
    o.push_str(&head.join(","));
    o.push('\n');
    for j in 0..r.sun_rpm.len() {
        let mut row = vec![
            r.sun_rpm[j].to_string(),
            r.mesh_hz[j].to_string(),
            r.truncation[j].to_string(),
            r.resolved[j].to_string(),
            r.contact_loss[j].to_string(),
        ];
        if let (Some(g), Some(u)) = (&r.growth_rate, &r.unstable) {
            row.push(g[j].to_string());
            row.push(u[j].to_string());
        }
        for m in &r.meshes {
            row.push(m.max_force_n[j].to_string());
            row.push(m.min_force_n[j].to_string());
            row.push(m.dynamic_factor[j].to_string());
            row.push(m.dte_pp_m[j].to_string());
        }
        for b in &r.bearings {
            row.push(b.max_force_n[j].to_string());
            row.push(b.dynamic_amplitude_n[j].to_string());
        }
        o.push_str(&row.join(","));
        o.push('\n');
    }
    o
}

/// The table of `epicycle response --contact`: the settings, the folds (the jumps of an up-
/// and a down-sweep) and about fifty orbits along the branch.
/// The note on the orbits whose forces kink (a stiffness that jumps, a loss of contact, a
/// planet lifting off its pin) with harmonics below the highest natural frequency
/// (approximate there), if any.
pub fn contact_unresolved_note(r: &ContactResponse) -> Option<String> {
    let unresolved = r.resolved.iter().filter(|x| !**x).count();
    (unresolved > 0).then(|| {
        format!(
            "{unresolved} of {} orbits have kinks in their forces (a stiffness that jumps, a loss of contact, or a planet lifting off its pin) with harmonics below the highest natural frequency ({:.0} Hz): each kink rings every mode, and those orbits are approximate (on the paper's gearbox with 16 harmonics, where the teeth separate, within 0.3 % of the dynamic deflection of a time integration, and 1 to 8 % with 20 um of bearing clearance); raise --harmonics for the exact orbit, at a cost that grows as their cube",
            r.sun_rpm.len(),
            r.highest_natural_hz
        )
    })
}

/// The note on a branch that turned back and left the speed range through its start
/// ([`ContactResponse::left_range_rpm`]), if it did.
pub fn contact_branch_note(r: &ContactResponse) -> Option<String> {
    let at = r.left_range_rpm?;
    let end = r.sun_rpm.first().map_or(0.0, |s| *s);
    Some(format!(
        "the branch turned back and left the speed range through its start (its last orbit at {at:.1} rpm, beyond {end:.1} rpm), so the orbits towards the range's end were not traced; the continuation's longest step is a hundredth of the range, and a long step past a sharp peak can land on the branch below the start: trace a shorter range, or start above the turn, for the rest"
    ))
}

/// The orbits with contact loss as a text table: settings, folds and about fifty orbits.
pub fn contact_table(p: &Provenance, r: &ContactResponse) -> String {
    let mut o = p.table_title(
        "periodic orbits with nonlinear contact (harmonic balance, arclength continuation)",
    );
    o.push_str(&format!(
        "torque {} N m on the sun; {} waveform, eps {}; damping ratio {}; {} mesh harmonics, {} samples a period; contact lost below zero deflection{}\n",
        r.torque_nm,
        r.waveform,
        r.eps,
        r.damping_ratio,
        r.harmonics,
        r.samples,
        match r.backlash_m {
            Some(b) => format!(", back flanks meet after {:.1} um", b * 1e6),
            None => ", no back-flank contact".into(),
        }
    ));
    if let Some(te) = transmission_error_text(&r.transmission_error_m) {
        o.push_str(&format!(
            "unloaded transmission error {te} (contact while the deflection exceeds it)\n"
        ));
    }
    if let Some(c) = r.bearing_clearance_m {
        o.push_str(&format!(
            "planet-bearing radial clearance {:.1} um (a planet flies free while within it); quasi-static bearing force {:.1} N\n",
            c * 1e6,
            r.static_bearing_force_n
        ));
    }
    if let Some(note) = contact_unresolved_note(r) {
        o.push_str(&format!("note: {note}\n"));
    }
    if let Some(note) = contact_branch_note(r) {
        o.push_str(&format!("note: {note}\n"));
    }
    o.push_str("\nfolds (where a sweep jumps to the other stable branch):\n");
    if r.folds.is_empty() {
        o.push_str("  none: one orbit at every speed, no jump\n");
    }
    for f in &r.folds {
        o.push_str(&format!(
            "  {:>10.1} rpm ({:.2} Hz mesh), K_v {:.4}: the {} jumps here\n",
            f.sun_rpm, f.mesh_hz, f.dynamic_factor, f.sweep
        ));
    }
    // About fifty rows, on orbits whose stability was computed where it was.
    let every = r
        .stable
        .iter()
        .skip(1)
        .position(Option::is_some)
        .map_or(1, |i| i + 1);
    let step = (r.sun_rpm.len() / 50).max(1).div_ceil(every) * every;
    let bearings = r.bearing_clearance_m.is_some();
    o.push_str(&format!(
        "\n{} orbits along the branch (every {step}th):\n{:>10}  {:>10}  {:>8}  {:>10}{}  {:>10}\n",
        r.sun_rpm.len(),
        "sun rpm",
        "mesh Hz",
        "K_v",
        "separated",
        if bearings {
            format!("  {:>10}  {:>12}", "off pin", "bearing N")
        } else {
            String::new()
        },
        "stability"
    ));
    for j in (0..r.sun_rpm.len()).step_by(step) {
        o.push_str(&format!(
            "{:>10.2}  {:>10.3}  {:>8.4}  {:>9.1}%{}  {:>10}\n",
            r.sun_rpm[j],
            r.mesh_hz[j],
            r.dynamic_factor[j],
            100.0 * r.separated[j],
            if bearings {
                format!(
                    "  {:>9.1}%  {:>12.1}",
                    100.0 * r.bearing_free[j],
                    r.bearing_force_n[j]
                )
            } else {
                String::new()
            },
            match r.stable[j] {
                Some(true) => "stable",
                Some(false) => "UNSTABLE",
                None => "-",
            }
        ));
    }
    o.push_str("\n(--format csv writes every orbit; --format json everything)\n");
    o
}

/// The JSON of `epicycle response --contact --format json`.
pub fn contact_json(p: &Provenance, r: &ContactResponse) -> Value {
    p.document(json!({ "contact_response": r }))
}

/// The CSV of `epicycle response --contact --format csv`: one row per orbit, in order
/// along the branch.
pub fn contact_csv(p: &Provenance, r: &ContactResponse) -> String {
    let mut o = p.csv_header("periodic orbits with nonlinear contact");
    o.push_str(&format!(
        "# torque {} N m; {} waveform, eps {}; {} mesh harmonics; folds at {} rpm\n",
        r.torque_nm,
        r.waveform,
        r.eps,
        r.harmonics,
        r.folds
            .iter()
            .map(|f| format!("{:.2} ({})", f.sun_rpm, f.sweep))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let bearings = r.bearing_clearance_m.is_some();
    if let Some(c) = r.bearing_clearance_m {
        o.push_str(&format!(
            "# planet-bearing radial clearance {c} m; quasi-static bearing force {} N\n",
            r.static_bearing_force_n
        ));
    }
    if let Some(note) = contact_branch_note(r) {
        o.push_str(&format!("# note: {note}\n"));
    }
    o.push_str("sun_rpm,mesh_hz,dynamic_factor,separated,spectral_radius,stable,resolved");
    o.push_str(if bearings {
        ",bearing_free,bearing_force_n\n"
    } else {
        "\n"
    });
    for j in 0..r.sun_rpm.len() {
        o.push_str(&format!(
            "{},{},{},{},{},{},{}",
            r.sun_rpm[j],
            r.mesh_hz[j],
            r.dynamic_factor[j],
            r.separated[j],
            r.spectral_radius[j].map_or(String::new(), |v| v.to_string()),
            r.stable[j].map_or(String::new(), |v| v.to_string()),
            r.resolved[j]
        ));
        if bearings {
            o.push_str(&format!(",{},{}", r.bearing_free[j], r.bearing_force_n[j]));
        }
        o.push('\n');
    }
    o
}
