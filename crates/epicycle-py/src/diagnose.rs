//! `Gearbox.diagnose`: a record (numpy arrays) diagnosed as `epicycle diagnose` does.

use epicycle_core::diagnose::{self, DiagnoseSettings, SpeedInput, TachoShaft};
use epicycle_core::FieldError;
use epicycle_io::units;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{
    arr1, array1, check, given, range, real, signal_args, text, AnalysisError, GearboxCore, TO_RPM,
};

/// The arguments of a diagnosis, checked together.
pub(crate) struct Args<'a, 'py> {
    pub x: &'a Bound<'py, PyAny>,
    pub sample_rate: &'a Bound<'py, PyAny>,
    pub speed: Option<&'a Bound<'py, PyAny>>,
    pub speed_range: Option<&'a Bound<'py, PyAny>>,
    pub exact_speed: bool,
    pub tacho: Option<&'a Bound<'py, PyAny>>,
    pub pulses_per_rev: Option<&'a Bound<'py, PyAny>>,
    pub tacho_shaft: Option<&'a Bound<'py, PyAny>>,
    pub baseline: Option<&'a Bound<'py, PyAny>>,
    pub harmonics: Option<&'a Bound<'py, PyAny>>,
}

/// The speed source of a diagnosis, without the tachometer samples.
#[derive(Clone, Copy)]
struct Source {
    pulses: f64,
    shaft: TachoShaft,
    exact: bool,
    band: (f64, f64),
    sun_hz: f64,
}

impl Source {
    fn input(self, tacho: Option<&[f64]>) -> SpeedInput<'_> {
        match tacho {
            Some(signal) => SpeedInput::Tacho {
                signal,
                pulses_per_rev: self.pulses,
                shaft: self.shaft,
            },
            None if self.exact => SpeedInput::Exact {
                sun_hz: self.sun_hz,
            },
            None => SpeedInput::Estimate {
                low_hz: self.band.0,
                high_hz: self.band.1,
            },
        }
    }
}

/// Runs the diagnosis: a dict with `document` (the JSON of `epicycle diagnose`'s
/// `diagnosis.json`) and the spectra and averages as arrays.
pub(crate) fn run<'py>(
    core: &GearboxCore,
    py: Python<'py>,
    a: Args<'_, 'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut errors: Vec<FieldError> = Vec::new();
    let (x, fs) = signal_args(a.x, a.sample_rate, &mut errors);
    let tacho = given(a.tacho).and_then(|t| array1(t, "tacho", &mut errors));
    let baseline = given(a.baseline).and_then(|b| array1(b, "baseline", &mut errors));
    let pulses = real(
        a.pulses_per_rev,
        "pulses_per_rev",
        "pulses per turn",
        &mut errors,
    )
    .map(|p| p.unwrap_or(1.0));
    if let Some(p) = pulses {
        if !(p > 0.0 && p <= 1e6) {
            errors.push(FieldError::new(
                "pulses_per_rev",
                p.to_string(),
                "must be positive and at most 1e6",
            ));
        }
    }
    let shaft = match text(
        a.tacho_shaft,
        "tacho_shaft",
        ": \"sun\" or \"carrier\"",
        &mut errors,
    ) {
        Some(None) => Some(TachoShaft::Sun),
        Some(Some(s)) if s == "sun" => Some(TachoShaft::Sun),
        Some(Some(s)) if s == "carrier" => Some(TachoShaft::Carrier),
        Some(Some(s)) => {
            errors.push(FieldError::new(
                "tacho_shaft",
                format!("\"{s}\""),
                "must be \"sun\" or \"carrier\"",
            ));
            None
        }
        None => None,
    };
    let harmonics = real(
        a.harmonics,
        "harmonics",
        "a whole number from 1 to 10",
        &mut errors,
    )
    .map(|h| h.unwrap_or(3.0));
    if let Some(h) = harmonics {
        if !(h.fract() == 0.0 && (1.0..=10.0).contains(&h)) {
            errors.push(FieldError::new(
                "harmonics",
                h.to_string(),
                "must be a whole number from 1 to 10",
            ));
        }
    }
    // The speed: a range to search, a nominal speed searched within +-20 %, or exact.
    let span = match (given(a.speed_range), tacho.is_some()) {
        (Some(r), _) => range(r, "speed_range", units::Kind::Speed, &mut errors)
            .map(|(lo, hi)| (lo * TO_RPM, hi * TO_RPM)),
        (None, true) => Some((0.0, 0.0)),
        (None, false) => core.sun_rpm(a.speed, &mut errors).map(|r| (r, r)),
    };
    if let (Some((lo, _)), false) = (span, tacho.is_some()) {
        if lo <= 0.0 {
            errors.push(FieldError::new(
                "speed_range",
                format!("{lo} rpm"),
                "the low end must be positive",
            ));
        }
    }
    check(py, "the diagnosis's arguments", errors)?;
    let (x, fs, span) = (
        x.expect("checked"),
        fs.expect("checked"),
        span.expect("checked"),
    );
    // The speed source, decided here (the worker thread holds no Python object).
    let source = Source {
        pulses: pulses.expect("checked"),
        shaft: shaft.expect("checked"),
        exact: a.exact_speed && given(a.speed_range).is_none(),
        band: if given(a.speed_range).is_some() {
            (span.0 / 60.0, span.1 / 60.0)
        } else {
            (0.8 * span.0 / 60.0, 1.2 * span.0 / 60.0)
        },
        sun_hz: span.0 / 60.0,
    };
    let speed_of = |t| source.input(t);
    let settings = DiagnoseSettings {
        phasing: core.a().mesh_variation.phasing,
        mesh_harmonics: harmonics.expect("checked") as usize,
    };
    let g = core.g().clone();
    let fail = |e: diagnose::DiagnoseError| match e {
        diagnose::DiagnoseError::Invalid { errors } => {
            crate::InputError::new_err(errors.join("\n"))
        }
        other => AnalysisError::new_err(other.to_string()),
    };
    let t = tacho.as_deref();
    let (d, base) = py
        .detach(|| -> Result<_, diagnose::DiagnoseError> {
            let base = match &baseline {
                // The baseline is read like the record (its tacho, if any, is the
                // record's: give one of the same length, or an exact speed).
                Some(b) => Some(diagnose::diagnose(
                    &g,
                    b,
                    fs,
                    speed_of(t.filter(|t| t.len() == b.len())),
                    &settings,
                    None,
                )?),
                None => None,
            };
            let d = diagnose::diagnose(&g, &x, fs, speed_of(t), &settings, base.as_ref())?;
            Ok((d, base.is_some()))
        })
        .map_err(fail)?;
    let _ = base;
    let out = PyDict::new(py);
    out.set_item(
        "document",
        serde_json::to_string(&d).map_err(|e| AnalysisError::new_err(e.to_string()))?,
    )?;
    let s = &d.spectra;
    out.set_item("spectrum_hz", arr1(py, s.spectrum.0.clone()))?;
    out.set_item("spectrum", arr1(py, s.spectrum.1.clone()))?;
    out.set_item("order", arr1(py, s.order.0.clone()))?;
    out.set_item("order_spectrum", arr1(py, s.order.1.clone()))?;
    out.set_item("envelope_order", arr1(py, s.envelope_order.0.clone()))?;
    out.set_item(
        "envelope_order_spectrum",
        arr1(py, s.envelope_order.1.clone()),
    )?;
    if let Some(av) = &s.averages {
        out.set_item("carrier_average", arr1(py, av.carrier.clone()))?;
        out.set_item("sun_average", arr1(py, av.sun.clone()))?;
        let planets: Vec<_> = av.planets.iter().map(|p| arr1(py, p.clone())).collect();
        out.set_item("planet_averages", planets)?;
    }
    Ok(out)
}
