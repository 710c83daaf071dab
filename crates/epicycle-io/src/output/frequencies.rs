//! Characteristic frequencies and the vulnerability (Campbell / interference) data as
//! tables, JSON and CSV, with units in every key and header.

use epicycle_core::frequencies::{
    Campbell, CharacteristicFrequencies, Crossing, OperatingSpeed, TargetKind,
};
use serde_json::{json, Value};

use super::{csv_field, Provenance};

fn header(kind: &str, p: &Provenance) -> String {
    p.csv_header(kind)
}

fn title(kind: &str, p: &Provenance) -> String {
    p.table_title(kind)
}

const NO_BEARING: &str =
    "bearing defect frequencies unavailable: the gearbox gives no planet bearing geometry";

fn speeds_line(c: &CharacteristicFrequencies) -> String {
    let s = &c.speeds;
    format!(
        "sun {:.3} rpm ({:.4} Hz), carrier {:.3} rpm ({:.4} Hz), mesh {:.4} Hz, planet relative to the carrier {:.4} Hz, planet absolute {:.4} Hz ({} the sun), planet pass {:.4} Hz",
        s.sun_rpm,
        s.sun_hz,
        s.carrier_rpm,
        s.carrier_hz,
        s.mesh_hz,
        s.planet_relative_hz,
        s.planet_absolute_hz,
        if s.planet_absolute_hz < 0.0 { "against" } else { "with" },
        s.planet_pass_hz
    )
}

fn gear_line(c: &CharacteristicFrequencies) -> String {
    format!(
        "Z_s {}, Z_p {}, Z_r {}, {} planets; ring fixed, sun input, carrier output",
        c.teeth.sun, c.teeth.planet, c.teeth.ring, c.planets
    )
}

/// The characteristic frequencies as a readable table; the fault families' lines (many
/// hundred) only with `fault_lines`, else one line per family saying how many it has.
pub fn characteristic_table(
    p: &Provenance,
    c: &CharacteristicFrequencies,
    fault_lines: bool,
) -> String {
    let mut o = title("characteristic frequencies", p);
    o.push_str(&format!("teeth:   {}\n", gear_line(c)));
    o.push_str(&format!("speeds:  {}\n", speeds_line(c)));
    if !c.bearing_geometry {
        o.push_str(&format!("{NO_BEARING}\n"));
    }
    o.push_str(&format!(
        "sidebands: mesh harmonics 1..{} +- k x modulation, k = 1..{}\n\n",
        c.mesh_harmonics, c.sidebands
    ));
    let width = c
        .frequencies
        .iter()
        .map(|x| x.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    o.push_str(&format!(
        "{:<width$}  {:<14}  {:>12}  {:>17}  {}\n",
        "name", "kind", "f (Hz)", "order (/sun rev)", "description"
    ));
    let mut families: Vec<(&str, usize, usize)> = Vec::new();
    for x in &c.frequencies {
        if x.kind == epicycle_core::frequencies::Kind::FaultFamily && !fault_lines {
            let family = x.name.split(':').next().unwrap_or("");
            let passed = usize::from(x.present == Some(true));
            match families.iter_mut().find(|f| f.0 == family) {
                Some(f) => {
                    f.1 += 1;
                    f.2 += passed;
                }
                None => families.push((family, 1, passed)),
            }
            continue;
        }
        o.push_str(&format!(
            "{:<width$}  {:<14}  {:>12.4}  {:>17.5}  {}\n",
            x.name,
            x.kind.name(),
            x.hz,
            x.order,
            x.description
        ));
    }
    if !families.is_empty() {
        o.push_str("\nfault families at a ring sensor (Feng & Zuo; --fault-families lists every line, as the JSON and CSV do):\n");
        for (family, lines, passed) in families {
            o.push_str(&format!(
                "  {family} family: {lines} lines, {passed} passed by the planets' sum\n"
            ));
        }
    }
    o
}

/// The characteristic frequencies as JSON.
pub fn characteristic_json(p: &Provenance, c: &CharacteristicFrequencies) -> Value {
    let s = &c.speeds;
    json!({
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "gearbox": p.gearbox,
        "source": p.source,
        "model": p.model,
        "teeth": {"sun": c.teeth.sun, "planet": c.teeth.planet, "ring": c.teeth.ring},
        "planets": c.planets,
        "speeds": {
            "sun_rpm": s.sun_rpm,
            "sun_hz": s.sun_hz,
            "carrier_rpm": s.carrier_rpm,
            "carrier_hz": s.carrier_hz,
            "mesh_hz": s.mesh_hz,
            "planet_relative_hz": s.planet_relative_hz,
            "planet_absolute_hz": s.planet_absolute_hz,
            "planet_pass_hz": s.planet_pass_hz,
        },
        "mesh_harmonics": c.mesh_harmonics,
        "sidebands": c.sidebands,
        "bearing_geometry_given": c.bearing_geometry,
        "note": if c.bearing_geometry { Value::Null } else { Value::from(NO_BEARING) },
        "frequencies": c.frequencies.iter().map(|x| json!({
            "name": x.name,
            "kind": x.kind.name(),
            "frequency_hz": x.hz,
            "order_per_sun_rev": x.order,
            "description": x.description,
            "present_at_ring_sensor": x.present,
        })).collect::<Vec<_>>(),
        "mode_excitation": c.mode_excitation.as_ref().map(|all| all.iter().map(|e| json!({
            "mesh_harmonic": e.harmonic,
            "planet_harmonics": e.planet_harmonics,
            "families": e.families.iter().map(|f| f.name()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>()),
        "units": {"frequency_hz": "Hz", "order_per_sun_rev": "events per sun revolution (f / f_sun)", "sun_rpm": "rpm", "carrier_rpm": "rpm"},
        "notes": {
            "present_at_ring_sensor": "mesh harmonics, the ring-sensor mesh family (kind mesh_family) and the tooth-fault and planet-bearing families (kind fault_family, Feng & Zuo 2012): whether the planets' phasing and spacing let the line through to a sensor on the ring (null for other kinds)",
            "mode_excitation": "per mesh harmonic, the planet harmonics m of the modes it drives (Parker 2000; m = 0 rotational, 1 translational in the planar model, others planet modes); null for unequally spaced planets",
        },
    })
}

/// The characteristic frequencies as CSV, one row each.
pub fn characteristic_csv(p: &Provenance, c: &CharacteristicFrequencies) -> String {
    let mut o = header("characteristic frequencies", p);
    o.push_str(&format!("# {}\n# {}\n", gear_line(c), speeds_line(c)));
    if !c.bearing_geometry {
        o.push_str(&format!("# {NO_BEARING}\n"));
    }
    o.push_str("name,kind,frequency_hz,order_per_sun_rev,description\n");
    for x in &c.frequencies {
        o.push_str(&format!(
            "{},{},{:.6},{:.6},{}\n",
            csv_field(&x.name),
            x.kind.name(),
            x.hz,
            x.order,
            csv_field(&x.description)
        ));
    }
    o
}

fn operating_text(op: Option<OperatingSpeed>) -> String {
    match op {
        None => "not given (no in-range flags)".into(),
        Some(OperatingSpeed::Constant { rpm }) => {
            let (lo, hi) = OperatingSpeed::Constant { rpm }.window();
            format!(
                "{rpm:.1} rpm (crossings within 5 %, {lo:.1} to {hi:.1} rpm, count as in range)"
            )
        }
        Some(OperatingSpeed::Range { min_rpm, max_rpm }) => {
            format!("{min_rpm:.1} to {max_rpm:.1} rpm")
        }
    }
}

fn flag(x: &Crossing) -> &'static str {
    match x.in_operating_range {
        Some(true) => "yes",
        Some(false) => "no",
        None => "-",
    }
}

/// The crossings as a readable table, with the excitations' orders and the targets.
pub fn vulnerability_table(p: &Provenance, v: &Campbell) -> String {
    let mut o = title(
        "vulnerability: excitations meeting resonances (Campbell / interference diagram)",
        p,
    );
    o.push_str(&format!(
        "sun speed range: {:.1} to {:.1} rpm; operating speed: {}\n",
        v.speed_range_rpm[0],
        v.speed_range_rpm[1],
        operating_text(v.operating)
    ));
    if !v.bearing_geometry {
        o.push_str(&format!("{NO_BEARING}\n"));
    }
    if !v.fault_families.is_empty() {
        o.push_str(&format!(
            "fault families as excitations (the lines the planets' sum passes, first sideband group): {}\n",
            v.fault_families.join(", ")
        ));
    }
    o.push_str("excitations (order per sun rev): ");
    o.push_str(
        &v.lines
            .iter()
            .map(|l| format!("{} {:.4}", l.excitation, l.order))
            .collect::<Vec<_>>()
            .join(", "),
    );
    o.push('\n');
    o.push_str(&format!("targets: {}\n", v.targets.len()));
    let in_range = v
        .crossings
        .iter()
        .filter(|x| x.in_operating_range == Some(true))
        .count();
    o.push_str(&format!(
        "crossings in the speed range: {}{}\n\n",
        v.crossings.len(),
        if v.operating.is_some() {
            format!(", {in_range} in the operating range")
        } else {
            String::new()
        }
    ));
    if v.crossings.is_empty() {
        return o;
    }
    let ew = v
        .crossings
        .iter()
        .map(|x| x.excitation.len())
        .max()
        .unwrap_or(10)
        .max(10);
    let tw = v
        .crossings
        .iter()
        .map(|x| x.target.len())
        .max()
        .unwrap_or(6)
        .max(6);
    o.push_str(&format!(
        "{:>10}  {:<ew$}  {:>17}  {:<tw$}  {:>10}  {:>8}\n",
        "sun (rpm)", "excitation", "order (/sun rev)", "target", "f (Hz)", "in range"
    ));
    for x in &v.crossings {
        o.push_str(&format!(
            "{:>10.1}  {:<ew$}  {:>17.5}  {:<tw$}  {:>10.3}  {:>8}\n",
            x.sun_rpm,
            x.excitation,
            x.order,
            x.target,
            x.target_hz,
            flag(x)
        ));
    }
    o
}

/// The crossings as CSV, one row each.
pub fn vulnerability_csv(p: &Provenance, v: &Campbell) -> String {
    let mut o = header("vulnerability (Campbell crossings)", p);
    o.push_str(&format!(
        "# sun speed range {} to {} rpm; operating speed: {}\n",
        v.speed_range_rpm[0],
        v.speed_range_rpm[1],
        operating_text(v.operating)
    ));
    if !v.bearing_geometry {
        o.push_str(&format!("# {NO_BEARING}\n"));
    }
    o.push_str("sun_rpm,excitation,excitation_kind,order_per_sun_rev,target,target_kind,component,target_hz,in_operating_range\n");
    for x in &v.crossings {
        o.push_str(&format!(
            "{:.4},{},{},{:.6},{},{},{},{:.6},{}\n",
            x.sun_rpm,
            csv_field(&x.excitation),
            x.excitation_kind.name(),
            x.order,
            csv_field(&x.target),
            x.target_kind.name(),
            csv_field(x.target_kind.component().unwrap_or("")),
            x.target_hz,
            x.in_operating_range
                .map(|b| b.to_string())
                .unwrap_or_default()
        ));
    }
    o
}

/// The excitation lines for plotting as CSV: each line's frequency at both ends of the
/// speed range (straight lines through the origin).
pub fn campbell_lines_csv(p: &Provenance, v: &Campbell) -> String {
    let mut o = header("Campbell lines", p);
    o.push_str("excitation,kind,order_per_sun_rev,low_sun_rpm,low_hz,high_sun_rpm,high_hz\n");
    for l in &v.lines {
        o.push_str(&format!(
            "{},{},{:.6},{:.4},{:.6},{:.4},{:.6}\n",
            csv_field(&l.excitation),
            l.kind.name(),
            l.order,
            l.sun_rpm[0],
            l.hz[0],
            l.sun_rpm[1],
            l.hz[1]
        ));
    }
    o
}

fn target_json(kind: &TargetKind) -> (&'static str, Option<&str>) {
    (kind.name(), kind.component())
}

/// The whole Campbell diagram as JSON: speed range, operating speed, excitation lines,
/// targets and crossings.
pub fn vulnerability_json(p: &Provenance, v: &Campbell) -> Value {
    let operating = match v.operating {
        None => Value::Null,
        Some(OperatingSpeed::Constant { rpm }) => {
            let (lo, hi) = OperatingSpeed::Constant { rpm }.window();
            json!({"kind": "constant", "sun_rpm": rpm, "window_rpm": [lo, hi]})
        }
        Some(OperatingSpeed::Range { min_rpm, max_rpm }) => {
            json!({"kind": "range", "min_sun_rpm": min_rpm, "max_sun_rpm": max_rpm, "window_rpm": [min_rpm, max_rpm]})
        }
    };
    json!({
        "epicycle_version": env!("CARGO_PKG_VERSION"),
        "gearbox": p.gearbox,
        "source": p.source,
        "model": p.model,
        "speed_range_sun_rpm": v.speed_range_rpm,
        "operating_speed": operating,
        "mesh_harmonics": v.mesh_harmonics,
        "bearing_geometry_given": v.bearing_geometry,
        "fault_families": v.fault_families,
        "note": if v.bearing_geometry { Value::Null } else { Value::from(NO_BEARING) },
        "lines": v.lines.iter().map(|l| json!({
            "excitation": l.excitation,
            "kind": l.kind.name(),
            "order_per_sun_rev": l.order,
            "sun_rpm": l.sun_rpm,
            "frequency_hz": l.hz,
        })).collect::<Vec<_>>(),
        "targets": v.targets.iter().map(|t| {
            let (kind, component) = target_json(&t.kind);
            json!({"name": t.name, "kind": kind, "component": component, "frequency_hz": t.hz})
        }).collect::<Vec<_>>(),
        "crossings": v.crossings.iter().map(|x| {
            let (kind, component) = target_json(&x.target_kind);
            json!({
                "sun_rpm": x.sun_rpm,
                "excitation": x.excitation,
                "excitation_kind": x.excitation_kind.name(),
                "order_per_sun_rev": x.order,
                "target": x.target,
                "target_kind": kind,
                "component": component,
                "target_hz": x.target_hz,
                "in_operating_range": x.in_operating_range,
            })
        }).collect::<Vec<_>>(),
        "units": {"sun_rpm": "rpm", "frequency_hz": "Hz", "target_hz": "Hz", "order_per_sun_rev": "events per sun revolution (f / f_sun)"},
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use epicycle_core::frequencies::{campbell, characteristic, Target};
    use epicycle_core::gearbox::*;

    fn paper() -> Gearbox {
        Gearbox::paper_table1()
    }

    /// The operating range of the tests, rad/s.
    const RANGE: Option<epicycle_core::operating::Speed> =
        Some(epicycle_core::operating::Speed::Range {
            min: 100.0,
            max: 200.0,
        });

    fn prov() -> Provenance {
        Provenance {
            gearbox: "paper".into(),
            source: "built-in".into(),
            model: "paper".into(),
            model_description: "the paper's model".into(),
        }
    }

    #[test]
    fn characteristic_outputs() {
        let c = characteristic(
            &paper(),
            &epicycle_core::stiffness::Phasing::InPhase,
            1500.0,
            2,
            1,
        )
        .unwrap();
        let csv = characteristic_csv(&prov(), &c);
        let mut lines = csv.lines();
        assert!(lines.next().unwrap().starts_with("# epicycle "));
        assert!(csv.contains("name,kind,frequency_hz,order_per_sun_rev,description\n"));
        assert!(csv.contains("unavailable"));
        let rows = csv.lines().filter(|l| !l.starts_with('#')).count();
        assert_eq!(rows, 1 + c.frequencies.len());
        let j = characteristic_json(&prov(), &c);
        assert_eq!(
            j["frequencies"].as_array().unwrap().len(),
            c.frequencies.len()
        );
        assert!((j["speeds"]["mesh_hz"].as_f64().unwrap() - 437.2395833).abs() < 1e-6);
        let t = characteristic_table(&prov(), &c, false);
        assert!(t.contains("mesh x2") && t.contains("f (Hz)"));
    }

    #[test]
    fn vulnerability_outputs() {
        let g = paper();
        let targets = [
            Target::natural("natural 1", 500.0),
            Target::realised("sun", 437.2),
        ];
        let v = campbell(&g, RANGE, &targets, (0.0, 3000.0), 3).unwrap();
        let csv = vulnerability_csv(&prov(), &v);
        assert!(csv.starts_with("# epicycle "));
        assert!(csv.contains("sun_rpm,excitation,excitation_kind,order_per_sun_rev,target,target_kind,component,target_hz,in_operating_range\n"));
        let rows = csv.lines().filter(|l| !l.starts_with('#')).count();
        assert_eq!(rows, 1 + v.crossings.len());
        let j = vulnerability_json(&prov(), &v);
        assert_eq!(j["crossings"].as_array().unwrap().len(), v.crossings.len());
        assert_eq!(j["operating_speed"]["kind"], "range");
        let t = vulnerability_table(&prov(), &v);
        assert!(t.contains("sun (rpm)") && t.contains("realised sun"));
        let l = campbell_lines_csv(&prov(), &v);
        assert_eq!(l.lines().count(), 2 + v.lines.len());
    }
}
