//! The modes as a table, JSON and CSV.

use super::{csv_field, Provenance};

use epicycle_core::gearbox::Warning;
use epicycle_core::modal::rotating::{CarrierSpeedStudy, CriticalSpeeds, Motion, RAD_S_PER_RPM};
use epicycle_core::modal::Modes;
use serde_json::{json, Map, Value};

fn shares_object(pairs: impl Iterator<Item = (String, Option<f64>)>) -> Value {
    let mut m = Map::new();
    for (k, v) in pairs {
        m.insert(
            k.replace([' ', '-'], "_"),
            v.map(Value::from).unwrap_or(Value::Null),
        );
    }
    Value::Object(m)
}

/// The modes as JSON: a top-level `"model"` string and a `"modes"` array whose entries
/// carry `"frequency_hz"` and `"class"`.
pub fn modes_json(p: &Provenance, modes: &Modes, warnings: &[Warning]) -> Value {
    let list: Vec<Value> = modes
        .modes
        .iter()
        .map(|m| {
            json!({
                "number": m.number,
                "frequency_hz": m.frequency_hz,
                "eigenvalue_rad2_per_s2": m.eigenvalue,
                "group": m.group,
                "multiplicity": m.multiplicity,
                "class": m.class.name(),
                "description": m.description,
                "dominant_motion": m.dominant_motion,
                "dominant_strain": m.dominant_strain,
                "participation_factor_sqrt_kg_m": m.participation_factor,
                "effective_mass_ratio": m.effective_mass_ratio,
                "kinetic_energy_share": shares_object(m.shares.iter().map(|s| (s.component.clone(), Some(s.kinetic)))),
                "strain_energy_share": if m.strain_is_defined() {
                    shares_object(m.shares.iter().map(|s| (s.component.clone(), s.strain)))
                } else { Value::Null },
                "shape": m.shape,
            })
        })
        .collect();
    json!({
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "gearbox": p.gearbox,
        "source": p.source,
        "model": p.model,
        "model_description": p.model_description,
        "dof": modes.coordinates.len(),
        "coordinates": modes.coordinates.iter().zip(&modes.coordinate_units).map(|(n, u)| json!({"name": n, "unit": u})).collect::<Vec<_>>(),
        "normalisation": "Phi^T M Phi = I; each mode's largest entry positive",
        "rigid_body_modes": modes.rigid_body_modes,
        "axis_inertia_kg_m2": modes.axis_inertia,
        "effective_mass_ratio_sum": modes.effective_mass_sum,
        "checks": {
            "relative_residual": modes.checks.relative_residual,
            "orthonormality_error": modes.checks.orthonormality_error,
            "stiffness_offdiagonal": modes.checks.stiffness_offdiagonal,
        },
        "groups": modes.groups.iter().map(|g| json!({"group": g.group, "frequency_hz": g.frequency_hz, "modes": g.modes, "class": g.class.name()})).collect::<Vec<_>>(),
        "modes": list,
        "warnings": warnings.iter().map(|w| json!({"path": w.path, "message": w.message})).collect::<Vec<_>>(),
    })
}

/// The modes as CSV: one row per mode, units in the headers, energy shares per component.
pub fn modes_csv(p: &Provenance, modes: &Modes) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# epicycle {} modes; gearbox: {}; source: {}; model: {}\n",
        env!("CARGO_PKG_VERSION"),
        p.gearbox,
        p.source,
        p.model
    ));
    let comps: Vec<String> = modes
        .modes
        .first()
        .map(|m| {
            m.shares
                .iter()
                .map(|s| s.component.replace([' ', '-'], "_"))
                .collect()
        })
        .unwrap_or_default();
    let mut header = vec![
        "mode".to_string(),
        "frequency_hz".into(),
        "multiplicity".into(),
        "group".into(),
        "class".into(),
        "dominant_motion".into(),
        "dominant_strain".into(),
        "participation_factor_sqrt_kg_m".into(),
        "effective_mass_ratio".into(),
    ];
    header.extend(comps.iter().map(|c| format!("kinetic_share_{c}")));
    header.extend(comps.iter().map(|c| format!("strain_share_{c}")));
    out.push_str(&header.join(","));
    out.push('\n');
    for m in &modes.modes {
        let mut row = vec![
            m.number.to_string(),
            format!("{:.6}", m.frequency_hz),
            m.multiplicity.to_string(),
            m.group.to_string(),
            m.class.name().to_string(),
            csv_field(&m.dominant_motion),
            csv_field(m.dominant_strain.as_deref().unwrap_or("")),
            format!("{:.6e}", m.participation_factor),
            format!("{:.6e}", m.effective_mass_ratio),
        ];
        row.extend(m.shares.iter().map(|s| format!("{:.6}", s.kinetic)));
        row.extend(
            m.shares
                .iter()
                .map(|s| s.strain.map(|v| format!("{v:.6}")).unwrap_or_default()),
        );
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Groups of components for the readable table: label and the component-label prefix.
const SHARE_GROUPS: [(&str, &str); 9] = [
    ("sun", "sun"),
    ("carr", "carrier"),
    ("ring", "ring"),
    ("planets", "planet "),
    ("bearings", "planet bearing"),
    ("sp mesh", "sun-planet mesh"),
    ("rp mesh", "ring-planet mesh"),
    ("supports", "support"),
    ("", ""),
];

fn group_share(m: &epicycle_core::modal::Mode, prefix: &str, strain: bool) -> Option<f64> {
    let matches = |c: &str| {
        if prefix == "support" {
            c.ends_with("support")
        } else if prefix == "sun" || prefix == "carrier" || prefix == "ring" {
            c == prefix
        } else if prefix == "planet " {
            c.starts_with(prefix) && !c.contains("bearing")
        } else {
            c.starts_with(prefix)
        }
    };
    let vals: Vec<f64> = m
        .shares
        .iter()
        .filter(|s| matches(&s.component))
        .map(|s| {
            if strain {
                s.strain.unwrap_or(0.0)
            } else {
                s.kinetic
            }
        })
        .collect();
    (!vals.is_empty()).then(|| vals.iter().sum())
}

/// Effective-mass ratios below 1e-12 are rounding noise of modes that do not couple to
/// the shaft rotation: shown as 0 in the table (the JSON and CSV keep the computed value).
fn small_as_zero(x: f64) -> String {
    if x.abs() < 1e-12 {
        "0".into()
    } else {
        format!("{x:.3e}")
    }
}

/// The modes as a readable table.
pub fn modes_table(p: &Provenance, modes: &Modes, warnings: &[Warning]) -> String {
    let mut o = p.table_title("modal analysis");
    o.push_str(&format!(
        "DOF: {}   rigid-body modes: {}   distinct frequencies: {}\n",
        modes.coordinates.len(),
        modes.rigid_body_modes,
        modes.groups.len()
    ));
    o.push_str(&format!(
        "checks: residual {:.1e}, |Phi^T M Phi - I| {:.1e}, off-diagonal Phi^T K Phi {:.1e}\n",
        modes.checks.relative_residual,
        modes.checks.orthonormality_error,
        modes.checks.stiffness_offdiagonal
    ));
    if !warnings.is_empty() {
        o.push_str(&format!(
            "consistency warnings: {} (run `epicycle check` for the list)\n",
            warnings.len()
        ));
    }
    o.push('\n');
    o.push_str(&format!(
        "{:>4}  {:>12}  {:>4}  {:<13}  {:<26}  {:<26}  {:>10}\n",
        "mode",
        "freq (Hz)",
        "mult",
        "class",
        "dominant motion (KE)",
        "dominant strain (SE)",
        "eff. mass"
    ));
    for m in &modes.modes {
        let ke = m
            .shares
            .iter()
            .find(|s| s.component == m.dominant_motion)
            .map(|s| s.kinetic)
            .unwrap_or(0.0);
        let strain = match &m.dominant_strain {
            Some(c) => {
                let v = m
                    .shares
                    .iter()
                    .find(|s| &s.component == c)
                    .and_then(|s| s.strain)
                    .unwrap_or(0.0);
                format!("{c} {:.0}%", 100.0 * v)
            }
            None => "-".into(),
        };
        o.push_str(&format!(
            "{:>4}  {:>12.3}  {:>4}  {:<13}  {:<26}  {:<26}  {:>10}\n",
            m.number,
            m.frequency_hz,
            m.multiplicity,
            m.class.name(),
            format!("{} {:.0}%", m.dominant_motion, 100.0 * ke),
            strain,
            small_as_zero(m.effective_mass_ratio)
        ));
    }
    o.push_str(&format!(
        "\neffective mass about the shaft axis: ratios sum to {:.6}; total axis inertia r^T M r = {:.6e} kg m^2\n",
        modes.effective_mass_sum, modes.axis_inertia
    ));
    // Energy shares by component type.
    let groups: Vec<(&str, &str)> = SHARE_GROUPS
        .iter()
        .copied()
        .filter(|(l, pre)| {
            !l.is_empty()
                && modes
                    .modes
                    .first()
                    .map(|m| group_share(m, pre, false).is_some())
                    .unwrap_or(false)
        })
        .collect();
    o.push_str(
        "\nenergy shares (%), kinetic / strain, summed over planets, bearings and meshes:\n",
    );
    o.push_str(&format!("{:>4}", "mode"));
    for (l, _) in &groups {
        o.push_str(&format!("  {:>11}", l));
    }
    o.push('\n');
    for m in &modes.modes {
        o.push_str(&format!("{:>4}", m.number));
        for (_, pre) in &groups {
            let ke = group_share(m, pre, false).unwrap_or(0.0);
            let se = if m.strain_is_defined() {
                group_share(m, pre, true)
            } else {
                None
            };
            let cell = match se {
                Some(se) => format!("{:.0}/{:.0}", 100.0 * ke, 100.0 * se),
                None => format!("{:.0}/-", 100.0 * ke),
            };
            o.push_str(&format!("  {:>11}", cell));
        }
        o.push('\n');
    }
    o
}

/// One speed in rpm for outputs.
fn rpm(v: f64) -> String {
    format!("{v:.0}")
}

/// The critical speeds in words, one line each.
fn critical_lines(c: &CriticalSpeeds) -> Vec<String> {
    let mut lines = Vec::new();
    let b: Vec<String> = c
        .divergence_boundaries_rpm
        .iter()
        .map(|v| rpm(*v))
        .collect();
    lines.push(format!(
        "divergence boundaries (a frequency passes through zero), rpm: {}",
        if b.is_empty() {
            "none".into()
        } else {
            b.join(", ")
        }
    ));
    if c.instabilities.is_empty() {
        lines.push(format!(
            "unstable ranges: none up to {} rpm",
            rpm(c.swept_to / RAD_S_PER_RPM)
        ));
    }
    for u in &c.instabilities {
        let end = match u.to_rpm {
            Some(t) => format!("to {} rpm", rpm(t)),
            None => format!(
                "to beyond {} rpm (the end of the search)",
                rpm(c.swept_to / RAD_S_PER_RPM)
            ),
        };
        let at = if u.kind == Motion::Flutter {
            format!(", at {:.1} Hz", u.frequency_hz)
        } else {
            String::new()
        };
        lines.push(format!(
            "unstable: {} from {} rpm {end}{at}",
            u.kind.name(),
            rpm(u.from_rpm)
        ));
    }
    lines
}

/// The modes at a carrier speed and the critical speeds, as a table.
pub fn rotating_table(p: &Provenance, s: &CarrierSpeedStudy, warnings: &[Warning]) -> String {
    let mut o = p.table_title(&format!(
        "modes at carrier speed {} rpm (carrier frame, gyroscopic and centripetal terms)",
        rpm(s.at.carrier_speed_rpm)
    ));
    o.push_str(&format!(
        "carrier speed {:.4} rad/s; frequencies as seen from the carrier; undamped; growth rates below {:.1e} 1/s count as zero\n",
        s.at.carrier_speed, s.growth_tolerance
    ));
    o.push_str(&format!(
        "{} at this speed; negative eigenvalues of K0 - Omega^2 K_Omega: {}\n",
        if s.at.stable { "stable" } else { "UNSTABLE" },
        s.at.stiffness_index
    ));
    if s.translating_bodies == 0 {
        o.push_str("this model has no translations: the carrier speed changes none of its modes (use --model planar or paper for the gyroscopic effects)\n");
    }
    if !warnings.is_empty() {
        o.push_str(&format!(
            "consistency warnings: {} (run `epicycle check` for the list)\n",
            warnings.len()
        ));
    }
    o.push_str(&format!(
        "\n{:>4}  {:>12}  {:>13}  {:<11}  {:<13}\n",
        "mode", "freq (Hz)", "growth (1/s)", "motion", "class"
    ));
    for m in &s.at.modes {
        o.push_str(&format!(
            "{:>4}  {:>12.3}  {:>13}  {:<11}  {:<13}\n",
            m.number,
            m.frequency_hz,
            if m.motion.is_unstable() {
                format!("{:.4e}", m.growth_rate)
            } else {
                "0".into()
            },
            m.motion.name(),
            m.class.name()
        ));
    }
    o.push_str(&format!(
        "\ncritical speeds, carrier, searched from 0 to {} rpm at {} speeds, each change bisected to 1e-9:\n",
        rpm(s.critical.swept_to / RAD_S_PER_RPM),
        s.critical.sweep_points
    ));
    for l in critical_lines(&s.critical) {
        o.push_str(&format!("  {l}\n"));
    }
    o
}

/// The modes at a carrier speed and the critical speeds, as JSON.
pub fn rotating_json(p: &Provenance, s: &CarrierSpeedStudy, warnings: &[Warning]) -> Value {
    let modes: Vec<Value> =
        s.at.modes
            .iter()
            .map(|m| {
                json!({
                    "number": m.number,
                    "frequency_hz": m.frequency_hz,
                    "growth_rate_per_s": m.growth_rate,
                    "motion": m.motion.name(),
                    "class": m.class.name(),
                })
            })
            .collect();
    let unstable: Vec<Value> = s
        .critical
        .instabilities
        .iter()
        .map(|u| {
            json!({
                "kind": u.kind.name(),
                "from_rpm": u.from_rpm,
                "to_rpm": u.to_rpm,
                "frequency_hz": u.frequency_hz,
            })
        })
        .collect();
    p.document(json!({
        "frame": "carrier",
        "equations": "M q'' + Omega G q' + (K0 - Omega^2 K_Omega) q = 0, undamped",
        "carrier_speed_rpm": s.at.carrier_speed_rpm,
        "carrier_speed_rad_per_s": s.at.carrier_speed,
        "stable": s.at.stable,
        "stiffness_index": s.at.stiffness_index,
        "growth_tolerance_per_s": s.growth_tolerance,
        "translating_bodies": s.translating_bodies,
        "modes": modes,
        "critical_speeds": {
            "searched_to_rpm": s.critical.swept_to / RAD_S_PER_RPM,
            "search_points": s.critical.sweep_points,
            "divergence_boundaries_rpm": s.critical.divergence_boundaries_rpm,
            "unstable_ranges": unstable,
        },
        "warnings": warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    }))
}

/// The modes at a carrier speed as CSV (the critical speeds in the header comments).
pub fn rotating_csv(p: &Provenance, s: &CarrierSpeedStudy) -> String {
    let mut o = p.csv_header("modes at carrier speed");
    o.push_str(&format!(
        "# carrier speed {:.6} rpm, carrier frame, undamped\n",
        s.at.carrier_speed_rpm
    ));
    for l in critical_lines(&s.critical) {
        o.push_str(&format!("# {l}\n"));
    }
    o.push_str("mode,frequency_hz,growth_rate_per_s,motion,class\n");
    for m in &s.at.modes {
        o.push_str(&format!(
            "{},{:.6},{:e},{},{}\n",
            m.number,
            m.frequency_hz,
            m.growth_rate,
            m.motion.name(),
            m.class.name()
        ));
    }
    o
}
