//! Values of the options: numbers with units, counts, ranges, grids. Each error names the
//! flag and the text as given.

use anyhow::{bail, Result};
use epicycle_core::response::{PlanetTransmissionError, TransmissionError};
use epicycle_io::units;

use crate::error::InputError;

/// Rad/s to rpm.
pub(crate) const TO_RPM: f64 = 60.0 / std::f64::consts::TAU;

/// Parses one value with units of `kind` for flag `flag`.
pub(crate) fn parse_value(flag: &str, text: &str, kind: units::Kind) -> Result<f64> {
    let q = units::parse(text).map_err(|e| InputError(format!("--{flag} {text}: {e}")))?;
    let v = units::convert(&q, kind).map_err(|e| InputError(format!("--{flag} {text}: {e}")))?;
    if !v.is_finite() {
        bail!(InputError(format!("--{flag} {text}: must be finite")));
    }
    Ok(v)
}

/// The error for a positive sun speed (rad/s) outside the limits every analysis takes
/// ([`epicycle_core::operating::MIN_SUN_RPM`] to [`epicycle_core::operating::MAX_SUN_RPM`]).
pub(crate) fn beyond_limits(flag: &str, text: &str, rad_s: f64) -> Option<InputError> {
    use epicycle_core::operating::{MAX_SUN_RPM, MIN_SUN_RPM};
    let rpm = rad_s * TO_RPM;
    if rpm > MAX_SUN_RPM {
        Some(InputError(format!(
            "--{flag} {text}: sun speeds must be at most {MAX_SUN_RPM:e} rpm (16.7 kHz, faster than any gearbox turns)"
        )))
    } else if rpm < MIN_SUN_RPM {
        Some(InputError(format!(
            "--{flag} {text}: sun speeds must be at least {MIN_SUN_RPM} rpm (one turn in 1000 minutes; slower, the shaft and mesh frequencies underflow)"
        )))
    } else {
        None
    }
}

/// A whole number for `--flag` from `lo` to `hi`.
pub(crate) fn parse_count(flag: &str, text: &str, lo: u64, hi: u64) -> Result<u64> {
    let bad = || {
        InputError(format!(
            "--{flag} {text}: must be a whole number from {lo} to {hi}"
        ))
    };
    let v: u64 = text.trim().parse().map_err(|_| bad())?;
    if !(lo..=hi).contains(&v) {
        return Err(bad().into());
    }
    Ok(v)
}

/// A count that indexes memory (`usize`), from `lo` to `hi`.
pub(crate) fn parse_usize(flag: &str, text: &str, lo: usize, hi: usize) -> Result<usize> {
    // usize is 64 bits on every target this builds for; the bound keeps it exact.
    parse_count(flag, text, lo as u64, hi as u64).map(|v| v as usize)
}

/// Parses `A..B` with units of `kind` (bare numbers SI).
pub(crate) fn parse_range(flag: &str, text: &str, kind: units::Kind) -> Result<(f64, f64)> {
    let bad = |why: String| InputError(format!("--{flag} {text}: {why}"));
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad("write a range as LOW..HIGH".into()))?;
    let conv = |s: &str| -> Result<f64, InputError> {
        let q = units::parse(s).map_err(&bad)?;
        units::convert(&q, kind).map_err(&bad)
    };
    let (lo, hi) = (conv(a)?, conv(b)?);
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Err(bad("must be LOW..HIGH with LOW < HIGH".into()).into());
    }
    Ok((lo, hi))
}

/// A range of sun speeds, rad/s: `0 <= LOW < HIGH <= 1e6 rpm`.
pub(crate) fn speed_range(flag: &str, text: &str) -> Result<(f64, f64)> {
    let (lo, hi) = parse_range(flag, text, units::Kind::Speed)?;
    if lo < 0.0 {
        bail!(InputError(format!(
            "--{flag} {text}: speeds must not be negative"
        )));
    }
    if let Some(e) = beyond_limits(flag, text, hi) {
        bail!(e);
    }
    Ok((lo, hi))
}

/// The `--eps` range of a stability map: `0 <= LOW < HIGH < 1`.
pub(crate) fn eps_range(text: &str) -> Result<(f64, f64)> {
    match parse_range("eps", text, units::Kind::Number)? {
        (lo, hi) if lo < 0.0 || hi >= 1.0 => {
            bail!(InputError(format!("--eps {text}: eps must lie in [0, 1)")))
        }
        r => Ok(r),
    }
}

/// The `--grid` of a stability map, `SPEEDSxEPS`, each from 2 to 2000.
pub(crate) fn parse_grid(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        InputError(format!(
            "--grid {text}: write SPEEDSxEPS, e.g. 200x200, each from 2 to 2000"
        ))
    };
    let (a, b) = text.split_once('x').ok_or_else(bad)?;
    let (a, b): (usize, usize) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(2..=2000).contains(&a) || !(2..=2000).contains(&b) {
        return Err(bad().into());
    }
    Ok((a, b))
}

/// The `--torque` of a command: positive and at most [`MAX_TORQUE`] N m, 100 N m when not
/// given; `None` with the problem kept in `pr`.
///
/// [`MAX_TORQUE`]: epicycle_core::loadsharing::MAX_TORQUE
pub(crate) fn torque_flag(pr: &mut crate::error::Problems, text: Option<&str>) -> Option<f64> {
    use epicycle_core::loadsharing::MAX_TORQUE;
    let Some(t) = text else {
        return Some(100.0);
    };
    let v = pr.take(parse_value("torque", t, units::Kind::Torque))?;
    if v > 0.0 && v <= MAX_TORQUE {
        Some(v)
    } else {
        pr.push(format!(
            "--torque {t}: the torque must be positive and at most {MAX_TORQUE:e} N m"
        ));
        None
    }
}

/// `--transmission-error 2um` (the peak at the mesh frequency) or `2um,0.5um,...` (the peaks
/// at mesh harmonics 1, 2, ...) of every mesh; or, repeated, each kind of mesh's
/// (`sun-planet:2um`, `ring-planet:3um,1um`; a kind not given has none); and, beside
/// either, a planet's own (`planet-2:3um` for both its meshes, `planet-2/sun-planet:3um`
/// or `planet-2/ring-planet:3um` for one, the other keeping its kind's): none without the
/// flag; `None` with the problems kept in `pr`.
pub(crate) fn transmission_error_flag(
    pr: &mut crate::error::Problems,
    texts: &[String],
) -> Option<TransmissionError> {
    let mut te = TransmissionError::default();
    let (mut every, mut sun, mut ring) = (0, 0, 0);
    let mut own: Vec<(usize, bool)> = Vec::new();
    let mut ok = true;
    for t in texts {
        let (kind, list) = match t.split_once(':') {
            Some((k, list)) => (Some(k.trim()), list),
            None => (None, t.as_str()),
        };
        let peaks: Option<Vec<f64>> = list
            .split(',')
            .map(|part| {
                pr.take(parse_value(
                    "transmission-error",
                    part.trim(),
                    units::Kind::Length,
                ))
            })
            .collect();
        let Some(p) = peaks else {
            ok = false;
            continue;
        };
        match kind {
            None => {
                every += 1;
                te.sun_planet = p.clone();
                te.ring_planet = p;
            }
            Some("sun-planet") => {
                sun += 1;
                te.sun_planet = p;
            }
            Some("ring-planet") => {
                ring += 1;
                te.ring_planet = p;
            }
            Some(k) if k.starts_with("planet-") => {
                let (number, mesh) = match k["planet-".len()..].split_once('/') {
                    Some((n, m)) => (n, Some(m)),
                    None => (&k["planet-".len()..], None),
                };
                let meshes: &[bool] = match mesh {
                    None => &[false, true],
                    Some("sun-planet") => &[false],
                    Some("ring-planet") => &[true],
                    Some(_) => &[],
                };
                match (number.parse::<usize>(), meshes.is_empty()) {
                    (Ok(i), false) if i >= 1 => {
                        let entry = match te.planets.iter().position(|q| q.planet == i) {
                            Some(j) => &mut te.planets[j],
                            None => {
                                te.planets.push(PlanetTransmissionError {
                                    planet: i,
                                    ..Default::default()
                                });
                                te.planets.last_mut().expect("pushed")
                            }
                        };
                        for &r in meshes {
                            if own.contains(&(i, r)) {
                                pr.push(format!(
                                    "--transmission-error {t}: planet {i}'s {} mesh is given twice",
                                    if r { "ring-planet" } else { "sun-planet" }
                                ));
                                ok = false;
                            }
                            own.push((i, r));
                            if r {
                                entry.ring_planet = Some(p.clone());
                            } else {
                                entry.sun_planet = Some(p.clone());
                            }
                        }
                    }
                    _ => {
                        pr.push(format!(
                            "--transmission-error {t}: `{k}` is not a planet's meshes; expected planet-N, planet-N/sun-planet or planet-N/ring-planet, N from 1"
                        ));
                        ok = false;
                    }
                }
            }
            Some(k) => {
                pr.push(format!(
                    "--transmission-error {t}: unknown kind of mesh `{k}`; expected sun-planet, ring-planet or planet-N (or no kind: every mesh)"
                ));
                ok = false;
            }
        }
    }
    if every > 0 && sun + ring > 0 || every > 1 || sun > 1 || ring > 1 {
        pr.push(format!(
            "--transmission-error {}: give one list for every mesh, or at most one for each kind of mesh (sun-planet:..., ring-planet:...)",
            texts.join(" --transmission-error ")
        ));
        ok = false;
    }
    ok.then_some(te)
}

/// `--backlash` beside `--contact`: `Some(None)` without it, `Some(Some(b))` with a
/// positive length; `None` with the problem kept in `pr` (it needs `--contact`, and a
/// positive finite length).
pub(crate) fn backlash_flag(
    pr: &mut crate::error::Problems,
    contact: bool,
    text: Option<&str>,
) -> Option<Option<f64>> {
    contact_length_flag(pr, contact, "backlash", "the backlash", text)
}

/// `--bearing-clearance`: a positive length; where `contact` is false (the response
/// without `--contact`, whose linear balance cannot take it), refused as needing
/// `--contact` (as [`backlash_flag`]). The simulation passes `true`: its bearings can be
/// loose with linear meshes.
pub(crate) fn bearing_clearance_flag(
    pr: &mut crate::error::Problems,
    contact: bool,
    text: Option<&str>,
) -> Option<Option<f64>> {
    contact_length_flag(
        pr,
        contact,
        "bearing-clearance",
        "the planet-bearing clearance",
        text,
    )
}

/// A length flag of the contact analysis: `Some(None)` when absent, `Some(Some(v))` when
/// positive and given with `--contact`, `None` after pushing the problem.
fn contact_length_flag(
    pr: &mut crate::error::Problems,
    contact: bool,
    flag: &str,
    what: &str,
    text: Option<&str>,
) -> Option<Option<f64>> {
    let Some(t) = text else {
        return Some(None);
    };
    if !contact {
        pr.push(format!("--{flag} {t}: {flag} needs --contact"));
        return None;
    }
    // (Its bound, the gearbox's smallest module, is the core's rule, checked with the
    // gearbox.)
    let v = pr.take(parse_value(flag, t, units::Kind::Length))?;
    if v > 0.0 && v.is_finite() {
        Some(Some(v))
    } else {
        pr.push(format!("--{flag} {t}: {what} must be positive"));
        None
    }
}
