//! The `[sun]`, `[planet]`, `[ring]`, `[carrier]`, `[mesh]` and `[planets]` sections (with `[planets.bearing]`).

use epicycle_core::gearbox::{
    BearingGeometry, MeshStiffness, PlanetBearing, MAX_PLANETS, PLANETS_RULE,
};
use toml::{Table, Value};

use super::reader::*;
use crate::units::Kind;

impl Reader {
    pub(super) fn gear(&mut self, root: &Table, key: &str, central: bool) -> Option<RawGear> {
        let t = self.table(root, "", key, true)?;
        let mut allowed = vec![
            "teeth",
            "pitch_radius",
            "base_radius",
            "mass",
            "inertia",
            "inertia_over_r2",
        ];
        if central {
            allowed.extend(["bearing_stiffness", "torsional_stiffness"]);
        }
        self.keys(key, t, &allowed);
        let teeth = self.teeth(key, t);
        let size = match self.either(key, t, "pitch_radius", "base_radius") {
            (true, true) => Size::Bad,
            (true, false) => self
                .quantity(key, t, "pitch_radius", Kind::Length, Sign::Positive, true)
                .map_or(Size::Bad, Size::Pitch),
            (false, true) => self
                .quantity(key, t, "base_radius", Kind::Length, Sign::Positive, true)
                .map_or(Size::Bad, Size::Base),
            (false, false) => Size::Absent,
        };
        let mass = self.quantity(key, t, "mass", Kind::Mass, Sign::Positive, true);
        let inertia = self.inertia(key, t);
        let (bearing, torsional) = if central {
            (
                self.quantity(
                    key,
                    t,
                    "bearing_stiffness",
                    Kind::Stiffness,
                    Sign::NonNegative,
                    false,
                ),
                self.torsional(key, t),
            )
        } else {
            (None, None)
        };
        Some(RawGear {
            teeth,
            size,
            mass,
            inertia,
            bearing,
            torsional,
        })
    }

    pub(super) fn mesh(&mut self, t: &Table, key: &str) -> Option<MeshStiffness> {
        let path = join("mesh", key);
        match t.get(key) {
            None => {
                self.err(path, "missing", "required: a stiffness (e.g. \"1e8 N/m\") or a table {body, tooth, contact} (eq. 4)");
                None
            }
            Some(Value::Table(parts)) => {
                self.keys(&path, parts, &["body", "tooth", "contact"]);
                let b = self.quantity(&path, parts, "body", Kind::Stiffness, Sign::Positive, true);
                let to =
                    self.quantity(&path, parts, "tooth", Kind::Stiffness, Sign::Positive, true);
                let c = self.quantity(
                    &path,
                    parts,
                    "contact",
                    Kind::Stiffness,
                    Sign::Positive,
                    true,
                );
                Some(MeshStiffness::series(b?, to?, c?))
            }
            Some(v) => self
                .value(&path, v, Kind::Stiffness, Sign::Positive)
                .map(MeshStiffness::direct),
        }
    }

    pub(super) fn bearing_geometry(&mut self, t: &Table) -> Option<Option<BearingGeometry>> {
        let Some(b) = self.table(t, "planets", "bearing", false) else {
            return Some(None);
        };
        let p = "planets.bearing";
        self.keys(
            p,
            b,
            &[
                "rollers",
                "roller_diameter",
                "pitch_diameter",
                "contact_angle",
            ],
        );
        let rollers = self.integer(p, b, "rollers", true).and_then(|n| {
            if (3..=1000).contains(&n) {
                Some(n as u32)
            } else {
                self.err(
                    "planets.bearing.rollers",
                    n.to_string(),
                    "must be an integer from 3 to 1000",
                );
                None
            }
        });
        let d = self.quantity(p, b, "roller_diameter", Kind::Length, Sign::Positive, true);
        let pd = self.quantity(p, b, "pitch_diameter", Kind::Length, Sign::Positive, true);
        let angle = match b.get("contact_angle") {
            None => Some(0.0),
            Some(v) => match self.value(
                "planets.bearing.contact_angle",
                v,
                Kind::Angle,
                Sign::NonNegative,
            ) {
                Some(a) if a < std::f64::consts::FRAC_PI_2 => Some(a),
                Some(_) => {
                    self.err(
                        "planets.bearing.contact_angle",
                        show(v),
                        "must lie in [0, 90) deg",
                    );
                    None
                }
                None => None,
            },
        };
        if let (Some(d), Some(pd)) = (d, pd) {
            if d >= pd {
                self.err(
                    "planets.bearing.roller_diameter",
                    show(&b["roller_diameter"]),
                    "must be smaller than the pitch diameter",
                );
                return None;
            }
        }
        Some(Some(BearingGeometry {
            rollers: rollers?,
            roller_diameter: d?,
            pitch_diameter: pd?,
            contact_angle: angle?,
        }))
    }

    #[allow(clippy::type_complexity)]
    pub(super) fn planets(
        &mut self,
        root: &Table,
    ) -> (
        Option<usize>,
        Option<Option<Vec<f64>>>,
        Option<PlanetBearing>,
        Option<Option<BearingGeometry>>,
    ) {
        let Some(t) = self.table(root, "", "planets", true) else {
            return (None, None, None, Some(None));
        };
        let p = "planets";
        self.keys(
            p,
            t,
            &[
                "count",
                "angles",
                "bearing_stiffness",
                "bearing_stiffness_radial",
                "bearing_stiffness_tangential",
                "bearing",
            ],
        );
        let geometry = self.bearing_geometry(t);
        let count = self.integer(p, t, "count", true).and_then(|n| {
            if n < 1 {
                self.err(
                    "planets.count",
                    n.to_string(),
                    "a planetary gearbox needs at least one planet",
                );
                None
            } else if n > MAX_PLANETS as i64 {
                self.err("planets.count", n.to_string(), PLANETS_RULE);
                None
            } else {
                usize::try_from(n).ok()
            }
        });
        let angles = match t.get("angles") {
            None => Some(None),
            Some(Value::Array(items)) => {
                let list: Vec<Option<f64>> = items
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        self.value(&format!("planets.angles[{i}]"), a, Kind::Angle, Sign::Any)
                    })
                    .collect();
                let mut ok = true;
                if let Some(n) = count {
                    if items.len() != n {
                        self.err(
                            "planets.angles",
                            format!("{} angles", items.len()),
                            format!("must list one angle per planet ({n})"),
                        );
                        ok = false;
                    }
                }
                list.into_iter()
                    .collect::<Option<Vec<f64>>>()
                    .filter(|_| ok)
                    .map(Some)
            }
            Some(other) => {
                self.err(
                    "planets.angles",
                    show(other),
                    "must be a list of angles, e.g. [\"0 deg\", \"120 deg\", \"240 deg\"]",
                );
                None
            }
        };
        let has = |k: &str| t.contains_key(k);
        let (h_both, h_rad, h_tan) = (
            has("bearing_stiffness"),
            has("bearing_stiffness_radial"),
            has("bearing_stiffness_tangential"),
        );
        let bearing = if h_both && (h_rad || h_tan) {
            self.err(
                "planets.bearing_stiffness",
                show(&t["bearing_stiffness"]),
                "give either bearing_stiffness or the radial and tangential pair, not both",
            );
            None
        } else if h_both {
            self.quantity(
                p,
                t,
                "bearing_stiffness",
                Kind::Stiffness,
                Sign::Positive,
                true,
            )
            .map(|k| PlanetBearing {
                radial: k,
                tangential: k,
            })
        } else if !h_rad && !h_tan {
            self.err("planets.bearing_stiffness", "missing", "required: a stiffness (e.g. \"1e9 N/m\"), or bearing_stiffness_radial and bearing_stiffness_tangential");
            None
        } else if h_rad != h_tan {
            let missing = if h_rad {
                "bearing_stiffness_tangential"
            } else {
                "bearing_stiffness_radial"
            };
            self.err(
                format!("planets.{missing}"),
                "missing",
                "the radial and tangential bearing stiffnesses go together",
            );
            None
        } else {
            let radial = self.quantity(
                p,
                t,
                "bearing_stiffness_radial",
                Kind::Stiffness,
                Sign::Positive,
                true,
            );
            let tangential = self.quantity(
                p,
                t,
                "bearing_stiffness_tangential",
                Kind::Stiffness,
                Sign::Positive,
                true,
            );
            radial
                .zip(tangential)
                .map(|(radial, tangential)| PlanetBearing { radial, tangential })
        };
        (count, angles, bearing, geometry)
    }
}
