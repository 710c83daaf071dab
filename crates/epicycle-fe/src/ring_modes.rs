//! The ring gear alone, bolted into the housing at a few places on its outer surface: its
//! elastic modes as the path from the ring-planet meshes to an accelerometer on the ring
//! (`epicycle fe --ring-modes`, then `[simulation] housing = "ring_modes.json"`).
//!
//! The ring is meshed with its teeth (the same outline as in the gearbox model) and held in
//! all directions on `bolts` arcs of its outer surface, centred at `offset + 2 pi k /
//! bolts`; the rest of it is free. CalculiX's `*FREQUENCY` gives mass-normalised modes
//! (`phi^T M phi = 1`; [`RingModesReport::modal_mass`] checks it against the mesh's lumped
//! nodal masses). Each mode is then sampled around the ring at `samples` angles:
//!
//! - **mesh gain**: the displacement of the ring's pitch circle along the ring-planet line
//!   of action of a planet at that angle, `(-sin(theta + alpha), cos(theta + alpha))`
//!   (the planar model's ring-mesh direction), a Gaussian-weighted average (in angle,
//!   standard deviation half a tooth pitch) of the nodes within half a module of the pitch
//!   circle (they lie in the teeth, so the average spans the teeth that carry the load);
//! - **sensor gain**: the radial displacement of the outer surface, a Gaussian-weighted
//!   average (standard deviation half an element size over the outer radius, about the
//!   spacing of a quadratic mesh's surface nodes) of its nodes.
//!
//! The modes are one-way coupled: the lumped model's mesh forces drive them, and their
//! deformation does not feed back into the meshes (the ring's rigid-body motion on its
//! supports stays in the lumped model).

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::time::Instant;

use epicycle_core::simulate::housing::{RingMode, RingModes, DEFAULT_HOUSING_DAMPING};
use epicycle_core::Gearbox;
use serde::Serialize;

use crate::calculix::{Deck, Fix};
use crate::compare::nodal_weights;
use crate::gmsh::{self, GeoScript, Slab};
use crate::mesh::MeshStats;
use crate::pipeline::{mesh_script, numbers, on_cylinder, solve};
use crate::{profile, FeError, FeGeometry, FeSettings};

/// How the ring is held and sampled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RingSupport {
    /// Bolted arcs on the outer surface (1 to 64).
    pub bolts: usize,
    /// Angular length of each bolted arc, rad (in (0, 2 pi / bolts)).
    pub arc: f64,
    /// Angle of the first arc's centre, rad.
    pub offset: f64,
    /// Angle samples per turn of the gains (8 to 100,000).
    pub samples: usize,
}

impl Default for RingSupport {
    /// Eight bolts, each on a 10 deg arc, the first at 22.5 deg (so a sensor at 0 deg sits
    /// midway between two), sampled every 0.5 deg.
    fn default() -> Self {
        RingSupport {
            bolts: 8,
            arc: 10f64.to_radians(),
            offset: 22.5f64.to_radians(),
            samples: 720,
        }
    }
}

impl RingSupport {
    /// The rules, as `(field, value, rule)`.
    pub fn validate(&self) -> Vec<(String, String, String)> {
        let mut e = Vec::new();
        if !(1..=64).contains(&self.bolts) {
            e.push((
                "bolts".into(),
                self.bolts.to_string(),
                "must be from 1 to 64".into(),
            ));
        }
        let most = TAU / self.bolts.max(1) as f64;
        if !(self.arc.is_finite() && self.arc > 0.0 && self.arc < most) {
            e.push((
                "bolt-arc".into(),
                format!("{:.3} deg", self.arc.to_degrees()),
                format!(
                    "must be positive and less than the bolt spacing ({:.3} deg)",
                    most.to_degrees()
                ),
            ));
        }
        if !(self.offset.is_finite() && self.offset.abs() <= TAU) {
            e.push((
                "bolt-offset".into(),
                format!("{} rad", self.offset),
                "must lie in [-360, 360] deg".into(),
            ));
        }
        if !(8..=100_000).contains(&self.samples) {
            e.push((
                "samples".into(),
                self.samples.to_string(),
                "must be from 8 to 100000".into(),
            ));
        }
        e
    }
}

/// What `epicycle fe --ring-modes` found, beside the modes it writes.
#[derive(Debug, Clone, Serialize)]
pub struct RingModesReport {
    /// The FE settings (size, order, material, face width, module).
    pub settings: FeSettings,
    /// The supports and sampling.
    pub support: RingSupport,
    /// Ring pitch radius, outer radius, m.
    pub pitch_radius: f64,
    /// Outer radius, m.
    pub outer_radius: f64,
    /// The mesh.
    pub mesh: MeshStats,
    /// Bolted nodes.
    pub bolted_nodes: usize,
    /// Per mode, `phi^T M phi` with the mesh's volume-lumped nodal masses (CalculiX's
    /// consistent mass gives 1; the lumped estimate is within a few per cent of it).
    pub modal_mass: Vec<f64>,
    /// Seconds spent meshing and solving.
    pub seconds: f64,
    /// The modes, as the simulation reads them.
    pub modes: RingModes,
}

/// The ring's Gmsh script: the toothed ring alone.
fn ring_script(geo: &FeGeometry, size: f64, order: u8) -> Result<String, FeError> {
    let ring = profile::internal(
        geo.teeth[2],
        geo.module,
        geo.pressure_angle,
        geo.shift[2],
        geo.rack,
        geo.ring_tip_shortening,
        geo.backlash,
    )?;
    let b = geo.face_width;
    let mut s = GeoScript::new(size, order);
    s.ring(
        "RING",
        &ring,
        geo.ring_rotation,
        geo.ring_outer,
        Slab {
            z0: -0.5 * b,
            height: b,
        },
    );
    Ok(s.finish())
}

/// The angular distance from `a` to `b`, in (-pi, pi].
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(TAU);
    if d > PI {
        d - TAU
    } else {
        d
    }
}

/// Gaussian-weighted averages, at `samples` angles, of `value(node, theta)` over `nodes`
/// (each at its angle), standard deviation `sigma` rad (weights beyond 4 sigma dropped).
fn sampled(
    nodes: &[(f64, usize)],
    samples: usize,
    sigma: f64,
    value: impl Fn(usize, f64) -> f64,
) -> Vec<f64> {
    (0..samples)
        .map(|j| {
            let theta = TAU * j as f64 / samples as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for &(phi, n) in nodes {
                let d = angle_between(theta, phi) / sigma;
                if d.abs() < 4.0 {
                    let w = (-0.5 * d * d).exp();
                    num += w * value(n, theta);
                    den += w;
                }
            }
            if den > 0.0 {
                num / den
            } else {
                0.0
            }
        })
        .collect()
}

/// Meshes the ring of gearbox `g`, holds it on its bolts, solves `s.modes` modes with
/// CalculiX in `dir` and samples them ([`RingModes`]).
pub fn ring_modes(
    g: &Gearbox,
    s: &FeSettings,
    support: &RingSupport,
    dir: &Path,
    progress: crate::pipeline::Progress<'_>,
) -> Result<RingModesReport, FeError> {
    let mut problems = s.validate();
    problems.extend(support.validate());
    if !problems.is_empty() {
        return Err(FeError::Settings(problems));
    }
    gmsh::find_program("gmsh", "gmsh")?;
    gmsh::find_program("ccx", "calculix-ccx")?;
    let geo = FeGeometry::of(g, s)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| FeError::Io(format!("cannot create {}: {e}", dir.display())))?;
    let t = Instant::now();
    progress(&format!(
        "meshing the ring alone with gmsh: size {:.2} mm, order {}",
        s.size * 1e3,
        s.order
    ));
    let mesh = mesh_script(dir, "ring", &ring_script(&geo, s.size, s.order)?)?;
    let stats = mesh.stats();
    progress(&format!(
        "mesh: {} nodes, {} {} elements, {} DOF",
        stats.nodes, stats.elements, stats.element_type, stats.dofs
    ));
    let ring = mesh.require("RING")?;
    let faces = mesh.boundary_faces();
    let gtol = 1e-3 * geo.module;
    let outer = on_cylinder(&mesh, &faces[ring], [0.0, 0.0], geo.ring_outer, gtol);
    let angle = |n: usize| mesh.coords[n][1].atan2(mesh.coords[n][0]);
    let bolt_centres: Vec<f64> = (0..support.bolts)
        .map(|k| support.offset + TAU * k as f64 / support.bolts as f64)
        .collect();
    let bolted: Vec<usize> = outer
        .iter()
        .copied()
        .filter(|&n| {
            bolt_centres
                .iter()
                .any(|&c| angle_between(c, angle(n)).abs() <= 0.5 * support.arc)
        })
        .collect();
    if bolted.is_empty() {
        return Err(FeError::Geometry(format!(
            "no node of the ring's outer surface lies on a bolted arc ({:.2} deg): refine the mesh or widen --bolt-arc",
            support.arc.to_degrees()
        )));
    }
    let deck = Deck {
        bodies: mesh.bodies.clone(),
        material: s.material,
        nsets: vec![("BOLTS".to_string(), numbers(&mesh, bolted.iter().copied()))],
        cylindrical: Vec::new(),
        fixes: vec![Fix {
            nset: "BOLTS".into(),
            dofs: (1, 3),
        }],
        ties: Vec::new(),
        modes: s.modes,
        contacts: Vec::new(),
        preload: None,
        range_hz: None,
    };
    progress(&format!(
        "solving {} modes of the ring on {} bolts with CalculiX ...",
        s.modes, support.bolts
    ));
    let (_, frd) = solve(dir, &deck)?;
    // Shapes by mesh node index.
    let index: HashMap<u64, usize> = frd
        .nodes
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i))
        .collect();
    let row: Vec<Option<usize>> = mesh
        .node_ids
        .iter()
        .map(|id| index.get(id).copied())
        .collect();
    let shape = |r: usize, n: usize| row[n].map_or([0.0; 3], |i| frd.shapes[r][i]);
    let weights = nodal_weights(&mesh);
    let density = s.material.density;
    let r_pitch = geo.pitch_radius[2];
    let pitch_nodes: Vec<(f64, usize)> = (0..mesh.coords.len())
        .filter(|&n| {
            let c = mesh.coords[n];
            (c[0].hypot(c[1]) - r_pitch).abs() <= 0.5 * geo.module
        })
        .map(|n| (angle(n), n))
        .collect();
    let outer_nodes: Vec<(f64, usize)> = outer.iter().map(|&n| (angle(n), n)).collect();
    let alpha = geo.pressure_angle;
    let sigma_mesh = 0.5 * TAU / f64::from(geo.teeth[2]);
    // About the spacing of a quadratic mesh's surface nodes (half an element).
    let sigma_sensor = (0.5 * s.size / geo.ring_outer).max(TAU / support.samples as f64);
    let mut modes = Vec::new();
    let mut modal_mass = Vec::new();
    for (r, &f) in frd.frequency_hz.iter().enumerate() {
        if r >= frd.shapes.len() {
            break;
        }
        let m: f64 = (0..mesh.coords.len())
            .map(|n| {
                let u = shape(r, n);
                density * weights[n] * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
            })
            .sum();
        modal_mass.push(m);
        let mesh_gain = sampled(&pitch_nodes, support.samples, sigma_mesh, |n, th| {
            let u = shape(r, n);
            -u[0] * (th + alpha).sin() + u[1] * (th + alpha).cos()
        });
        let sensor_gain = sampled(&outer_nodes, support.samples, sigma_sensor, |n, th| {
            let u = shape(r, n);
            u[0] * th.cos() + u[1] * th.sin()
        });
        modes.push(RingMode {
            frequency_hz: f,
            damping: DEFAULT_HOUSING_DAMPING,
            mesh: mesh_gain,
            sensor: sensor_gain,
        });
    }
    let ring_modes = RingModes {
        source: format!(
            "FE ring modes of {}: the toothed ring alone ({} {} elements, size {:.2} mm), bolted on {} arcs of {:.1} deg from {:.1} deg, damping {} each",
            g.name,
            stats.elements,
            stats.element_type,
            s.size * 1e3,
            support.bolts,
            support.arc.to_degrees(),
            support.offset.to_degrees(),
            DEFAULT_HOUSING_DAMPING
        ),
        samples: support.samples,
        modes,
    };
    let problems = ring_modes.problems("ring_modes");
    if !problems.is_empty() {
        let text: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        return Err(FeError::Results(format!(
            "the ring's modes are not usable: {}",
            text.join("; ")
        )));
    }
    Ok(RingModesReport {
        settings: s.clone(),
        support: *support,
        pitch_radius: r_pitch,
        outer_radius: geo.ring_outer,
        mesh: stats,
        bolted_nodes: bolted.len(),
        modal_mass,
        seconds: t.elapsed().as_secs_f64(),
        modes: ring_modes,
    })
}
