//! The `[simulation]` section: the defaults of `epicycle simulate`.

use toml::{Table, Value};

use super::reader::*;
use super::SimulationDefaults;
use crate::units::Kind;

impl Reader {
    /// A transmission error's peaks at `p`: one length (the peak at the mesh frequency) or
    /// a list of them (the peaks at mesh harmonics 1, 2, ...), each at least 0.
    fn peaks(&mut self, p: &str, v: &Value) -> Vec<f64> {
        match v {
            Value::Array(items) => items
                .iter()
                .enumerate()
                .filter_map(|(i, it)| {
                    self.value(&format!("{p}[{i}]"), it, Kind::Length, Sign::NonNegative)
                })
                .collect(),
            v => self
                .value(p, v, Kind::Length, Sign::NonNegative)
                .into_iter()
                .collect(),
        }
    }

    /// One planet's own transmission error at `p`: `{ planet = N, sun_planet = ...,
    /// ring_planet = ... }` (a mesh left out has its kind's).
    fn planet_error(
        &mut self,
        p: &str,
        v: &Value,
    ) -> Option<epicycle_core::response::PlanetTransmissionError> {
        let Value::Table(t) = v else {
            self.err(
                p,
                show(v),
                "must be a table: { planet = 2, sun_planet = \"3 um\", ring_planet = \"3 um\" }",
            );
            return None;
        };
        self.keys(p, t, &["planet", "sun_planet", "ring_planet"]);
        let planet = match t.get("planet") {
            Some(Value::Integer(i)) if *i >= 1 => Some(*i as usize),
            Some(other) => {
                self.err(
                    format!("{p}.planet"),
                    show(other),
                    "must be a whole number from 1 (the planet, as the faults name it)",
                );
                None
            }
            None => {
                self.err(
                    format!("{p}.planet"),
                    "missing",
                    "name the planet (planet = 2)",
                );
                None
            }
        };
        let sun_planet = t
            .get("sun_planet")
            .map(|v| self.peaks(&format!("{p}.sun_planet"), v));
        let ring_planet = t
            .get("ring_planet")
            .map(|v| self.peaks(&format!("{p}.ring_planet"), v));
        if sun_planet.is_none() && ring_planet.is_none() {
            self.err(
                p,
                show(v),
                "give the planet's sun_planet, ring_planet or both",
            );
        }
        Some(epicycle_core::response::PlanetTransmissionError {
            planet: planet?,
            sun_planet,
            ring_planet,
        })
    }

    pub(super) fn simulation(
        &mut self,
        root: &Table,
        gearbox: Option<&epicycle_core::Gearbox>,
    ) -> Option<SimulationDefaults> {
        let t = self.table(root, "", "simulation", false)?;
        let p = "simulation";
        self.keys(
            p,
            t,
            &[
                "duration",
                "sample_rate",
                "run_up",
                "torque",
                "faults",
                "snr_db",
                "seed",
                "damping",
                "sensor_angle",
                "sensor_window",
                "sensor_width",
                "housing",
                "extra_sensors",
                "contact",
                "backlash",
                "bearing_clearance",
                "transmission_error",
            ],
        );
        let mut d = SimulationDefaults {
            duration: self.quantity(p, t, "duration", Kind::Time, Sign::Positive, false),
            sample_rate: self.quantity(p, t, "sample_rate", Kind::Frequency, Sign::Positive, false),
            torque: self.quantity(p, t, "torque", Kind::Torque, Sign::Any, false),
            sensor_angle: self.quantity(p, t, "sensor_angle", Kind::Angle, Sign::Any, false),
            sensor_width: self.quantity(p, t, "sensor_width", Kind::Angle, Sign::Positive, false),
            snr_db: self.quantity(p, t, "snr_db", Kind::Number, Sign::Any, false),
            backlash: self.quantity(p, t, "backlash", Kind::Length, Sign::Positive, false),
            bearing_clearance: self.quantity(
                p,
                t,
                "bearing_clearance",
                Kind::Length,
                Sign::Positive,
                false,
            ),
            ..Default::default()
        };
        match t.get("contact") {
            None => {}
            Some(Value::Boolean(b)) => d.contact = Some(*b),
            Some(other) => self.err(
                "simulation.contact",
                show(other),
                "must be true (the teeth may separate) or false",
            ),
        }
        if let Some(b) = d.backlash {
            if d.contact != Some(true) {
                self.err(
                    "simulation.backlash",
                    format!("{b} m"),
                    "needs contact = true (the back flanks meet only when the teeth can separate)",
                );
            }
        }
        // One peak at the mesh frequency, or the peaks at mesh harmonics 1, 2, ..., of every
        // mesh; or a table with each kind of mesh's.
        match t.get("transmission_error") {
            None => {}
            Some(Value::Table(kinds)) => {
                let q = "simulation.transmission_error";
                self.keys(q, kinds, &["sun_planet", "ring_planet", "planets"]);
                if kinds.is_empty() {
                    self.err(
                        q,
                        "{}",
                        "an empty table: give sun_planet, ring_planet, planets or some of them",
                    );
                }
                let mut te = epicycle_core::response::TransmissionError::default();
                if let Some(v) = kinds.get("sun_planet") {
                    te.sun_planet = self.peaks(&format!("{q}.sun_planet"), v);
                }
                if let Some(v) = kinds.get("ring_planet") {
                    te.ring_planet = self.peaks(&format!("{q}.ring_planet"), v);
                }
                match kinds.get("planets") {
                    None => {}
                    Some(Value::Array(items)) => {
                        for (j, it) in items.iter().enumerate() {
                            let pq = format!("{q}.planets[{j}]");
                            if let Some(p) = self.planet_error(&pq, it) {
                                te.planets.push(p);
                            }
                        }
                    }
                    Some(other) => self.err(
                        format!("{q}.planets"),
                        show(other),
                        "must be a list of tables: [{ planet = 2, sun_planet = \"3 um\", ring_planet = \"3 um\" }]",
                    ),
                }
                d.transmission_error = te;
            }
            Some(v) => {
                let peaks = self.peaks("simulation.transmission_error", v);
                d.transmission_error = epicycle_core::response::TransmissionError::uniform(&peaks);
            }
        }
        if let Some(v) = t.get("seed") {
            match v {
                Value::Integer(i) if *i >= 0 => d.seed = Some(*i as u64),
                other => self.err(
                    "simulation.seed",
                    show(other),
                    "must be a non-negative integer",
                ),
            }
        }
        if let Some(Some(name)) =
            self.string(p, t, "sensor_window", &["gaussian", "hann", "distance"])
        {
            d.sensor_window = epicycle_core::simulate::PassWindow::parse(name);
        }
        match t.get("extra_sensors") {
            None => {}
            Some(Value::Array(items)) => {
                for (i, it) in items.iter().enumerate() {
                    let q = format!("simulation.extra_sensors[{i}]");
                    if let Some(a) = self.value(&q, it, Kind::Angle, Sign::Any) {
                        d.extra_sensor_angles.push(a);
                    }
                }
            }
            Some(other) => self.err(
                "simulation.extra_sensors",
                show(other),
                "must be an array of angles: [\"90 deg\", \"180 deg\"]",
            ),
        }
        match t.get("housing") {
            None => {}
            Some(Value::String(file)) => {
                let path = match &self.base {
                    Some(b) => b.join(file),
                    None => std::path::PathBuf::from(file),
                };
                match crate::ring_modes::read(&path) {
                    Ok(r) => {
                        let problems = r.problems("simulation.housing");
                        if problems.is_empty() {
                            d.ring_modes = Some(std::sync::Arc::new(r));
                        } else {
                            self.errors.extend(problems);
                        }
                    }
                    Err(e) => self.err("simulation.housing", show(&Value::String(file.clone())), e),
                }
            }
            Some(Value::Array(items)) => {
                for (i, it) in items.iter().enumerate() {
                    let q = format!("simulation.housing[{i}]");
                    let Value::Table(m) = it else {
                        self.err(
                            q,
                            show(it),
                            "must be a table: { frequency = \"3 kHz\", damping = 0.02, mass = \"5 kg\" }",
                        );
                        continue;
                    };
                    self.keys(&q, m, &["frequency", "damping", "mass"]);
                    let f = self.quantity(&q, m, "frequency", Kind::Frequency, Sign::Positive, true);
                    let z = self.quantity(&q, m, "damping", Kind::Number, Sign::Positive, false);
                    let mass = self.quantity(&q, m, "mass", Kind::Mass, Sign::Positive, false);
                    if let Some(f) = f {
                        d.housing.push((f, z, mass));
                    }
                }
            }
            Some(other) => self.err(
                "simulation.housing",
                show(other),
                "must be an array of modes, [{ frequency = \"3 kHz\", damping = 0.02, mass = \"5 kg\" }], or the ring's modes from `epicycle fe --ring-modes`, \"fe/ring_modes.json\"",
            ),
        }
        if let Some(Some(name)) = self.string(p, t, "damping", &["modal", "rayleigh"]) {
            d.rayleigh = Some(name == "rayleigh");
        }
        match t.get("run_up") {
            None => {}
            Some(Value::Array(items)) if items.len() == 2 => {
                let to_rpm = 60.0 / std::f64::consts::TAU;
                let a = self.value(
                    "simulation.run_up[0]",
                    &items[0],
                    Kind::Speed,
                    Sign::NonNegative,
                );
                let b = self.value(
                    "simulation.run_up[1]",
                    &items[1],
                    Kind::Speed,
                    Sign::Positive,
                );
                if let (Some(a), Some(b)) = (a, b) {
                    let (a, b) = (a * to_rpm, b * to_rpm);
                    for (i, x) in [a, b].into_iter().enumerate() {
                        if !x.is_finite() {
                            self.err(
                                format!("simulation.run_up[{i}]"),
                                show(&items[i]),
                                "must be a finite number: in rpm it overflows the largest double, about 1.8e308",
                            );
                        }
                    }
                    if a.is_finite() && b.is_finite() {
                        d.run_up_rpm = Some((a, b));
                    }
                }
            }
            Some(v) => self.err(
                "simulation.run_up",
                show(v),
                "must be [from, to], e.g. [\"500 rpm\", \"3000 rpm\"]",
            ),
        }
        match t.get("faults") {
            None => {}
            Some(Value::Array(items)) => {
                for (i, it) in items.iter().enumerate() {
                    match it {
                        Value::String(spec) => match crate::faults::parse_for(spec, gearbox) {
                            Ok(f) => d.faults.push(f),
                            Err(e) => self.err(format!("simulation.faults[{i}]"), show(it), e),
                        },
                        other => self.err(
                            format!("simulation.faults[{i}]"),
                            show(other),
                            "must be a fault string, e.g. \"sun-tooth:depth=0.3\"",
                        ),
                    }
                }
            }
            Some(v) => self.err(
                "simulation.faults",
                show(v),
                "must be a list of fault strings",
            ),
        }
        Some(d)
    }
}
