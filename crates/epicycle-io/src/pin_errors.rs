//! Planet pin position errors in the syntax of `--pin-error`: `PLANET:tangential=20um,radial=-5um`.

use epicycle_core::loadsharing::PinError;

use crate::units;

/// The largest pin error taken, m.
pub const MAX_PIN_ERROR: f64 = 1e-2;

/// Parses `PLANET:tangential=20um,radial=-5um` (planets from 1; tangential positive in the
/// sense the carrier angle grows, radial outward; a bare number in m) for a gearbox of
/// `planets` planets. The message names the value and the rule.
pub fn parse(spec: &str, planets: usize) -> Result<PinError, String> {
    let rule = "the form is PLANET:tangential=20um,radial=-5um (planets from 1)";
    let Some((p, rest)) = spec.split_once(':') else {
        return Err(format!("'{spec}': {rule}"));
    };
    let planet = match p.trim().parse::<usize>() {
        Ok(k) if k >= 1 && k <= planets => k - 1,
        _ => return Err(format!("'{spec}': the planet must be 1 to {planets}")),
    };
    let mut e = PinError {
        planet,
        radial: 0.0,
        tangential: 0.0,
    };
    for part in rest.split(',') {
        let Some((k, v)) = part.split_once('=') else {
            return Err(format!("'{spec}': {rule}"));
        };
        let q = units::parse(v.trim()).map_err(|err| format!("'{spec}': {err}"))?;
        let value =
            units::convert(&q, units::Kind::Length).map_err(|err| format!("'{spec}': {err}"))?;
        if !(value.is_finite() && value.abs() <= MAX_PIN_ERROR) {
            return Err(format!(
                "'{spec}': a pin error must be finite and at most 10 mm"
            ));
        }
        match k.trim() {
            "tangential" => e.tangential = value,
            "radial" => e.radial = value,
            other => return Err(format!("'{spec}': unknown direction '{other}' ({rule})")),
        }
    }
    Ok(e)
}
