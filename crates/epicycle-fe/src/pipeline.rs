//! The whole FE analysis of a gearbox, in an output folder that keeps every file:
//! `gearbox.geo` (Gmsh script), `mesh.inp` (Gmsh mesh), `sets.inp` and `deck.inp`
//! (CalculiX input), `deck.dat`, `deck.frd` (results), `gmsh.log`, `ccx.log`, and
//! `lumped.toml`: the planar lumped model of the same geometry as a gearbox file.

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use epicycle_core::gearbox::Gearbox;
use epicycle_core::ModelKind;
use serde::Serialize;

use crate::calculix::{self, ContactPair, DatResults, Deck, Fix, FrdModes, Preload, Tie};
use crate::compare::{self, Comparison};
use crate::gmsh::{self, planet_name};
use crate::layout::{Bond, ContactModel, FeGeometry, FeSettings};
use crate::mesh::{point_triangle_distance, Face, Mesh, MeshStats};
use crate::FeError;
use std::f64::consts::PI;

/// How many nodes each bonded contact ties.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TieStats {
    /// Tie name (`SP1` sun-planet 1, `RP1` ring-planet 1, `PIN1` carrier pin 1).
    pub name: String,
    /// Slave nodes tied.
    pub slave_nodes: usize,
    /// Master faces.
    pub master_faces: usize,
}

/// A contact pair of the loaded-contact model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactStats {
    /// Pair name (`SP1` sun-planet 1, `RP1` ring-planet 1).
    pub name: String,
    /// Slave faces (on the sun or the ring).
    pub slave_faces: usize,
    /// Master faces (on the planet).
    pub master_faces: usize,
}

/// The static step of the loaded-contact model ([`ContactModel::Loaded`]) as solved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadedState {
    /// The torque asked for, N m.
    pub torque_target: f64,
    /// The torque on the sun in the loaded state: the moment of the sun bore's reactions
    /// about the shaft axis, N m.
    pub torque: f64,
    /// The sun's rotation that produced it, rad (counter-clockwise).
    pub rotation: f64,
    /// The moments about the shaft axis of the reactions at the ring's outer surface and at
    /// the carrier's bore (zero without a carrier), N m: with the sun's, they balance.
    pub support_torques: [f64; 2],
    /// The contacts' pressure-overclosure slope, Pa/m.
    pub slope: f64,
    /// The sweep: the sun's rotation (rad) and the torque on it (N m) at each increment.
    pub sweep: Vec<(f64, f64)>,
    /// The contact pairs.
    pub pairs: Vec<ContactStats>,
}

/// The relative miss of the loaded state's torque beyond which the run says so.
pub const TORQUE_TOLERANCE: f64 = 0.1;

/// Wall time per stage, s.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Timings {
    /// Gmsh.
    pub mesh_s: f64,
    /// Sets, ties, deck.
    pub deck_s: f64,
    /// CalculiX.
    pub solve_s: f64,
    /// Reading results and comparing.
    pub compare_s: f64,
}

/// The result of an FE run.
#[derive(Debug, Clone, Serialize)]
pub struct FeReport {
    /// Settings used.
    pub settings: FeSettings,
    /// The solid model's dimensions and the changes made to the file's numbers.
    pub geometry: FeGeometry,
    /// Mesh statistics and quality.
    pub mesh: MeshStats,
    /// Bonded contacts (the pins only, with the loaded contact).
    pub ties: Vec<TieStats>,
    /// The loaded state, with [`ContactModel::Loaded`].
    pub loaded: Option<LoadedState>,
    /// CalculiX's modal results.
    pub results: DatResults,
    /// Comparison with the lumped models.
    pub comparison: Comparison,
    /// Wall times.
    pub timings: Timings,
}

/// Progress messages go to this callback.
pub type Progress<'a> = &'a dyn Fn(&str);

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn xy_dist(p: [f64; 3], c: [f64; 2]) -> f64 {
    (p[0] - c[0]).hypot(p[1] - c[1])
}

/// Node numbers of the given node indices, sorted and unique.
pub(crate) fn numbers(mesh: &Mesh, idx: impl Iterator<Item = usize>) -> Vec<u64> {
    let mut v: Vec<u64> = idx.map(|i| mesh.node_ids[i]).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Nodes on the given boundary faces.
fn face_node_set(mesh: &Mesh, faces: &[Face]) -> Vec<usize> {
    let mut v: Vec<usize> = faces.iter().flat_map(|&f| mesh.face_nodes(f)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The nodes of the boundary faces whose corners lie on the axis-parallel cylinder of
/// radius `r` about `centre` (mid-side nodes of straight-sided elements lie just inside a
/// curved surface, so faces are selected by their corners).
pub(crate) fn on_cylinder(
    mesh: &Mesh,
    faces: &[Face],
    centre: [f64; 2],
    r: f64,
    tol: f64,
) -> Vec<usize> {
    let sel: Vec<Face> = faces
        .iter()
        .copied()
        .filter(|&f| {
            mesh.face_corners(f)
                .iter()
                .all(|&q| near(xy_dist(q, centre), r, tol))
        })
        .collect();
    face_node_set(mesh, &sel)
}

/// A tie between the slave body's surface nodes and the master body's faces, both inside
/// `zone` (a predicate on points); slave nodes farther than `tol` from every master face
/// (flat corner triangles) are left free, unless `tol` is `None`: then every slave node in
/// the zone is tied, and CalculiX searches within `search`.
fn tie(
    mesh: &Mesh,
    name: String,
    slave: &[Face],
    master: &[Face],
    zone: &dyn Fn([f64; 3]) -> bool,
    tol: Option<f64>,
    search: f64,
) -> Tie {
    let masters: Vec<Face> = master
        .iter()
        .copied()
        .filter(|&f| mesh.face_corners(f).iter().any(|&p| zone(p)))
        .collect();
    let tris: Vec<[[f64; 3]; 3]> = masters.iter().map(|&f| mesh.face_corners(f)).collect();
    let candidates: Vec<usize> = face_node_set(mesh, slave)
        .into_iter()
        .filter(|&n| zone(mesh.coords[n]))
        .collect();
    let slaves = candidates.into_iter().filter(|&n| {
        let p = mesh.coords[n];
        tol.is_none_or(|tol| {
            tris.iter()
                .any(|t| point_triangle_distance(p, t[0], t[1], t[2]) <= tol)
        })
    });
    Tie {
        name,
        slave_nodes: numbers(mesh, slaves),
        master_faces: masters
            .iter()
            .map(|f| (mesh.elements[f.element].id, f.face + 1))
            .collect(),
        // CalculiX's own search only has to find the master face of nodes chosen here.
        tolerance: search,
    }
}

/// The faces of `faces` with a corner in `zone` whose normal lies in the plane of the gears
/// (not the end faces at `z = ±b/2`), as `(element number, face 1..4)`.
fn contact_faces(
    mesh: &Mesh,
    faces: &[Face],
    zone: &dyn Fn([f64; 3]) -> bool,
) -> Vec<(u64, usize)> {
    faces
        .iter()
        .copied()
        .filter(|&f| {
            let [a, b, c] = mesh.face_corners(f);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            len > 0.0 && n[2].abs() < 0.5 * len && [a, b, c].iter().any(|&p| zone(p))
        })
        .map(|f| (mesh.elements[f.element].id, f.face + 1))
        .collect()
}

/// The sun's rotation (rad) that the loaded-contact model starts from: the torque over the
/// torsional stiffness of the sun with ring and carrier held, from the ISO 6336-1 mesh
/// stiffnesses (each planet's sun mesh in series with its ring mesh).
pub fn estimated_rotation(geo: &FeGeometry, torque: f64) -> f64 {
    let [k_sp, k_rp] = geo.iso_mesh_stiffness();
    let k = k_sp * k_rp / (k_sp + k_rp);
    let rb = geo.pitch_radius[0] * geo.pressure_angle.cos();
    torque / (geo.planets.len() as f64 * rb * rb * k)
}

/// The CalculiX deck of a meshed gearbox.
pub fn gearbox_deck(
    mesh: &Mesh,
    geo: &FeGeometry,
    s: &FeSettings,
) -> Result<(Deck, Vec<TieStats>), FeError> {
    let m = geo.module;
    let gtol = 1e-3 * m;
    let body = |name: &str| mesh.require(name);
    let faces = mesh.boundary_faces();
    let nodes = mesh.body_nodes();
    let (sun, ring) = (body("SUN")?, body("RING")?);
    let carrier = geo.carrier.map(|_| body("CARRIER")).transpose()?;
    let mut nsets = Vec::new();
    let sun_bore = on_cylinder(mesh, &faces[sun], [0.0, 0.0], geo.sun_bore, gtol);
    let ring_out = on_cylinder(mesh, &faces[ring], [0.0, 0.0], geo.ring_outer, gtol);
    let mut planets_all = Vec::new();
    let mut ties = Vec::new();
    let mut contacts = Vec::new();
    let tol = s.contact_tolerance * m;
    let zone_r = 3.0 * m;
    for i in 0..geo.planets.len() {
        let p = body(&planet_name(i))?;
        planets_all.extend(nodes[p].iter().copied());
        let [ps, pr] = geo.pitch_points(i);
        // With `Bond::Drive`, only nodes on the counter-clockwise side of their sun or ring
        // tooth (the flank on the lumped line of action).
        let drive = s.bond == Bond::Drive;
        let ccw_side = |q: [f64; 3], teeth: u32, rotation: f64| {
            let pitch = 2.0 * PI / f64::from(teeth);
            let phi = q[1].atan2(q[0]) - rotation;
            phi - pitch * (phi / pitch).round() > 0.0
        };
        let (z_sun, z_ring, rot_ring) = (geo.teeth[0], geo.teeth[2], geo.ring_rotation);
        let zs = move |q: [f64; 3]| xy_dist(q, ps) <= zone_r && (!drive || ccw_side(q, z_sun, 0.0));
        let zr = move |q: [f64; 3]| {
            xy_dist(q, pr) <= zone_r && (!drive || ccw_side(q, z_ring, rot_ring))
        };
        if let ContactModel::Loaded { .. } = s.contact {
            // Every flank face near the mesh, both flanks: the contact decides which touch.
            let near_s = move |q: [f64; 3]| xy_dist(q, ps) <= zone_r;
            let near_r = move |q: [f64; 3]| xy_dist(q, pr) <= zone_r;
            for (name, other, zone) in [
                (
                    format!("SP{}", i + 1),
                    sun,
                    &near_s as &dyn Fn([f64; 3]) -> bool,
                ),
                (format!("RP{}", i + 1), ring, &near_r),
            ] {
                contacts.push(ContactPair {
                    name,
                    slave_faces: contact_faces(mesh, &faces[other], zone),
                    master_faces: contact_faces(mesh, &faces[p], zone),
                });
            }
        } else {
            ties.push(tie(
                mesh,
                format!("SP{}", i + 1),
                &faces[sun],
                &faces[p],
                &zs,
                Some(tol),
                2.0 * tol,
            ));
            ties.push(tie(
                mesh,
                format!("RP{}", i + 1),
                &faces[ring],
                &faces[p],
                &zr,
                Some(tol),
                2.0 * tol,
            ));
        }
        if let Some(c) = carrier {
            let centre = geo.planet_centre(i);
            let on_bore = |f: &Face| {
                mesh.face_corners(*f)
                    .iter()
                    .all(|&q| near(xy_dist(q, centre), geo.planet_bore, gtol))
            };
            let bore_faces: Vec<Face> = faces[p].iter().copied().filter(on_bore).collect();
            let pin_faces: Vec<Face> = faces[c].iter().copied().filter(on_bore).collect();
            let half = 0.5 * geo.face_width + gtol;
            let on_pin = move |q: [f64; 3]| q[2].abs() <= half;
            // Pin and bore are the same cylinder: every pin node on it within the face width is
            // bonded (CalculiX projects onto the curved bore faces; the search radius covers
            // the chord of a coarse face).
            let search = 0.2 * geo.planet_bore;
            ties.push(tie(
                mesh,
                format!("PIN{}", i + 1),
                &pin_faces,
                &bore_faces,
                &on_pin,
                None,
                search,
            ));
        }
    }
    let mut problems = Vec::new();
    for c in &contacts {
        if c.slave_faces.is_empty() || c.master_faces.is_empty() {
            problems.push(format!(
                "contact {} has no faces within {:.2} mm of its pitch point",
                c.name,
                zone_r * 1e3
            ));
        }
    }
    for t in &ties {
        if t.slave_nodes.is_empty() || t.master_faces.is_empty() {
            problems.push(format!(
                "contact {} ties no nodes (contact tolerance {:.4} mm, contact element size {:.3} mm): refine the contact size or raise the tolerance",
                t.name,
                tol * 1e3,
                s.contact_size.unwrap_or(0.0) * 1e3
            ));
        }
    }
    if sun_bore.is_empty() || ring_out.is_empty() {
        problems.push("no nodes found on the sun bore or the ring's outer surface".into());
    }
    let mut fixes = vec![
        Fix {
            nset: "SUNBORE".into(),
            dofs: (1, 1),
        },
        Fix {
            nset: "SUNBORE".into(),
            dofs: (3, 3),
        },
        Fix {
            nset: "RINGOUT".into(),
            dofs: (1, 3),
        },
        Fix {
            nset: "PLANETS".into(),
            dofs: (3, 3),
        },
    ];
    let mut cylindrical = vec!["SUNBORE".to_string()];
    nsets.push(("SUNBORE".to_string(), numbers(mesh, sun_bore.into_iter())));
    nsets.push(("RINGOUT".to_string(), numbers(mesh, ring_out.into_iter())));
    nsets.push((
        "PLANETS".to_string(),
        numbers(mesh, planets_all.into_iter()),
    ));
    if let (Some(c), Some(plate)) = (carrier, &geo.carrier) {
        let bore = on_cylinder(mesh, &faces[c], [0.0, 0.0], plate.inner, gtol);
        if bore.is_empty() {
            problems.push("no nodes found on the carrier bore".into());
        }
        nsets.push(("CARBORE".to_string(), numbers(mesh, bore.into_iter())));
        if s.carrier_free {
            cylindrical.push("CARBORE".into());
            fixes.push(Fix {
                nset: "CARBORE".into(),
                dofs: (1, 1),
            });
            fixes.push(Fix {
                nset: "CARBORE".into(),
                dofs: (3, 3),
            });
        } else {
            fixes.push(Fix {
                nset: "CARBORE".into(),
                dofs: (1, 3),
            });
        }
    }
    if !problems.is_empty() {
        return Err(FeError::Geometry(problems.join("; ")));
    }
    let preload = match s.contact {
        ContactModel::Bonded => None,
        ContactModel::Loaded { torque, penalty } => Some(Preload {
            nset: "SUNBORE".into(),
            dof: 2,
            value: geo.sun_bore * estimated_rotation(geo, torque),
            slope: penalty * s.material.youngs_modulus / contact_size(geo, s),
            reactions: ["SUNBORE", "RINGOUT", "CARBORE"]
                .iter()
                .filter(|n| nsets.iter().any(|(m, _)| m == *n))
                .map(|n| n.to_string())
                .collect(),
            increment: None,
            sweep: false,
        }),
    };
    let stats = ties
        .iter()
        .map(|t| TieStats {
            name: t.name.clone(),
            slave_nodes: t.slave_nodes.len(),
            master_faces: t.master_faces.len(),
        })
        .collect();
    Ok((
        Deck {
            bodies: mesh.bodies.clone(),
            material: s.material,
            nsets,
            cylindrical,
            fixes,
            ties,
            contacts,
            preload,
            modes: s.modes,
            range_hz: None,
        },
        stats,
    ))
}

/// Writes the script, runs Gmsh and reads the mesh back.
pub fn mesh_script(dir: &Path, name: &str, script: &str) -> Result<Mesh, FeError> {
    let file = format!("{name}.geo");
    std::fs::write(dir.join(&file), script).map_err(|e| FeError::Io(e.to_string()))?;
    gmsh::run(dir, &file)?;
    let text =
        std::fs::read_to_string(dir.join("mesh.inp")).map_err(|e| FeError::Io(e.to_string()))?;
    Ok(Mesh::parse_inp(&text)?)
}

/// Writes the deck, runs CalculiX and reads `.dat` and `.frd`.
pub fn solve(dir: &Path, deck: &Deck) -> Result<(DatResults, FrdModes), FeError> {
    deck.write(dir)?;
    calculix::run(dir)?;
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f)).map_err(|e| FeError::Io(format!("{f}: {e}")))
    };
    Ok((
        calculix::parse_dat(&read("deck.dat")?)?,
        calculix::parse_frd(&read("deck.frd")?)?,
    ))
}

/// The most tetrahedra a mesh may have, estimated before Gmsh runs
/// ([`FeGeometry::estimated_elements`]): 500,000. CalculiX needed 6.2 GB for the 832,000
/// DOF of 160,369 quadratic elements (docs/fe.md, 3 mm / 1 mm; estimated 208,759); a mesh
/// much finer than the limit makes Gmsh or CalculiX run out of memory on an ordinary
/// machine after minutes of work.
pub const MAX_ELEMENTS: f64 = 500_000.0;

/// The element size at the contacts: the setting, or a quarter of `size`, at most half a
/// module.
pub fn contact_size(geo: &FeGeometry, s: &FeSettings) -> f64 {
    s.contact_size
        .unwrap_or((0.25 * s.size).min(0.5 * geo.module))
}

/// The setting that makes the mesh too fine, if any, as `(field, value, rule)`: the
/// element count estimated from the bodies' volumes and the sizes above [`MAX_ELEMENTS`].
pub fn mesh_size_problem(geo: &FeGeometry, s: &FeSettings) -> Option<(String, String, String)> {
    let contact = contact_size(geo, s);
    let n = geo.estimated_elements(s.size, contact);
    (n.is_nan() || n > MAX_ELEMENTS).then(|| {
        // Name the size that makes most of the elements.
        let coarse_only = geo.estimated_elements(s.size, s.size);
        let field = if s.contact_size.is_some() && coarse_only <= 0.5 * n {
            "contact-size"
        } else {
            "size"
        };
        let value = if field == "size" { s.size } else { contact };
        let mm = |x: f64| {
            let v = x * 1e3;
            if (0.01..1e4).contains(&v) {
                format!("{v:.3} mm")
            } else {
                format!("{v:.1e} mm")
            }
        };
        (
            field.to_string(),
            mm(value),
            format!(
                "the mesh would have about {n:.2e} elements (solid volume {:.0} cm^3, {} in the bodies, {} at the contacts), more than the limit of {MAX_ELEMENTS:.0}: Gmsh and CalculiX would run out of memory; use a larger size",
                geo.volume() * 1e6,
                mm(s.size),
                mm(contact)
            ),
        )
    })
}

/// Runs the FE modal analysis of `gearbox` in `dir` and compares it with the lumped models
/// (the planar model of the FE geometry and the file's own model `file_model`).
pub fn run(
    gearbox: &Gearbox,
    file_model: ModelKind,
    s: &FeSettings,
    dir: &Path,
    progress: Progress<'_>,
) -> Result<FeReport, FeError> {
    let problems = s.validate();
    if !problems.is_empty() {
        return Err(FeError::Settings(problems));
    }
    // Check the tools and the mesh size first, before any work.
    gmsh::find_program("gmsh", "gmsh")?;
    gmsh::find_program("ccx", "calculix-ccx")?;
    let geo = FeGeometry::of(gearbox, s)?;
    if let Some(p) = mesh_size_problem(&geo, s) {
        return Err(FeError::Settings(vec![p]));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| FeError::Io(format!("cannot create {}: {e}", dir.display())))?;
    for a in &geo.adjustments {
        progress(&format!("geometry: {a}"));
    }
    let contact = contact_size(&geo, s);
    let mut timings = Timings::default();
    let t = Instant::now();
    progress(&format!(
        "meshing with gmsh: size {:.2} mm, {:.2} mm at the contacts, order {}",
        s.size * 1e3,
        contact * 1e3,
        s.order
    ));
    let script = gmsh::gearbox_script(&geo, s.size, contact, s.order)?;
    let mesh = mesh_script(dir, "gearbox", &script)?;
    let stats = mesh.stats();
    timings.mesh_s = t.elapsed().as_secs_f64();
    progress(&format!(
        "mesh: {} nodes, {} {} elements, {} DOF, quality min {:.3} mean {:.3} ({:.1} s)",
        stats.nodes,
        stats.elements,
        stats.element_type,
        stats.dofs,
        stats.quality_min,
        stats.quality_mean,
        timings.mesh_s
    ));
    let t = Instant::now();
    let mut settings = s.clone();
    settings.contact_size = Some(contact);
    let (deck, ties) = gearbox_deck(&mesh, &geo, &settings)?;
    for tstat in &ties {
        progress(&format!(
            "contact {}: {} nodes tied to {} faces",
            tstat.name, tstat.slave_nodes, tstat.master_faces
        ));
    }
    timings.deck_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (dat, frd, loaded) = match s.contact {
        ContactModel::Bonded => {
            progress(&format!("solving {} modes with CalculiX ...", s.modes));
            let (dat, frd) = solve(dir, &deck)?;
            (dat, frd, None)
        }
        ContactModel::Loaded { torque, .. } => {
            let (dat, frd, state) = solve_loaded(dir, deck, &mesh, &geo, torque, progress)?;
            (dat, frd, Some(state))
        }
    };
    timings.solve_s = t.elapsed().as_secs_f64();
    progress(&format!("CalculiX done ({:.1} s)", timings.solve_s));
    let t = Instant::now();
    let comparison = compare::compare(gearbox, file_model, &geo, &settings, &mesh, &dat, &frd)?;
    if let Some(toml) = &comparison.lumped_toml {
        std::fs::write(dir.join("lumped.toml"), toml).map_err(|e| FeError::Io(e.to_string()))?;
        progress(&format!(
            "the lumped model of this geometry: {}",
            dir.join("lumped.toml").display()
        ));
    }
    timings.compare_s = t.elapsed().as_secs_f64();
    Ok(FeReport {
        settings,
        geometry: geo,
        mesh: stats,
        ties,
        loaded,
        results: dat,
        comparison,
        timings,
    })
}

/// The reaction forces a `.dat` file prints (`*NODE PRINT` of `RF`), read once, with the
/// mesh's node positions to take their moments.
struct Reactions<'a> {
    blocks: Vec<calculix::ForceBlock>,
    mesh: &'a Mesh,
    index: &'a HashMap<u64, usize>,
    log: std::path::PathBuf,
}

impl<'a> Reactions<'a> {
    /// Reads `dir/file`.
    fn read(
        dir: &Path,
        file: &str,
        mesh: &'a Mesh,
        index: &'a HashMap<u64, usize>,
    ) -> Result<Self, FeError> {
        let dat = std::fs::read_to_string(dir.join(file))
            .map_err(|e| FeError::Io(format!("{file}: {e}")))?;
        Ok(Reactions {
            blocks: calculix::parse_forces(&dat),
            mesh,
            index,
            log: dir.join("ccx.log"),
        })
    }

    /// The moment about the shaft axis of the reactions of node set `nset` at time `time`,
    /// N m.
    fn torque(&self, nset: &str, time: f64) -> Result<f64, FeError> {
        let block = self
            .blocks
            .iter()
            .find(|(s, t, _)| s == nset && (t - time).abs() < 1e-6)
            .ok_or_else(|| {
                FeError::Results(format!(
                    "no reaction forces of {nset} at the end of the static step (did it converge? see {})",
                    self.log.display()
                ))
            })?;
        let mut torque = 0.0;
        for &(n, fx, fy) in &block.2 {
            let i = *self
                .index
                .get(&n)
                .ok_or_else(|| FeError::Results(format!("reaction at unknown node {n}")))?;
            let p = self.mesh.coords[i];
            torque += p[0] * fy - p[1] * fx;
        }
        Ok(torque)
    }
}

/// The loaded-contact model's sweep: the sun turned up to this many times the rotation the
/// ISO 6336-1 stiffness predicts for the torque asked for, in [`SWEEP_STEPS`] increments.
/// (On the paper's gear set the FE is 2.3 to 2.8 times softer than that estimate at 100 N m:
/// the contacts close gradually.)
pub const SWEEP_SPAN: f64 = 4.0;
/// Fixed increments of the sweep.
pub const SWEEP_STEPS: usize = 4;

/// Solves the loaded-contact model in two CalculiX runs. The first, a sweep, turns the sun
/// in [`SWEEP_STEPS`] increments up to [`SWEEP_SPAN`] times the rotation the ISO stiffness
/// predicts for `torque`, and records the torque at each (`sweep.dat`). The rotation that
/// gives `torque` is interpolated on that curve (extrapolated along its last secant beyond
/// it), and the second run turns the sun by it in the sweep's increments and solves the
/// modes about that state. The torque that run reaches is reported; a miss above
/// [`TORQUE_TOLERANCE`] is said.
fn solve_loaded(
    dir: &Path,
    mut deck: Deck,
    mesh: &Mesh,
    geo: &FeGeometry,
    torque: f64,
    progress: Progress<'_>,
) -> Result<(DatResults, FrdModes, LoadedState), FeError> {
    let r = geo.sun_bore;
    let Some(p) = deck.preload.as_mut() else {
        return Err(FeError::Geometry(
            "the loaded contact needs a static step".into(),
        ));
    };
    let estimate = estimated_rotation(geo, torque);
    let slope = p.slope;
    p.value = SWEEP_SPAN * estimate * r;
    p.increment = Some(1.0 / SWEEP_STEPS as f64);
    p.sweep = true;
    progress(&format!(
        "loaded contact, run 1 of 2 (CalculiX): the sun turned in {SWEEP_STEPS} steps up to {:.3e} rad, {SWEEP_SPAN} times the rotation ISO 6336-1 predicts for {torque} N m ...",
        SWEEP_SPAN * estimate
    ));
    deck.write(dir)?;
    calculix::run(dir)?;
    std::fs::rename(dir.join("deck.dat"), dir.join("sweep.dat"))
        .map_err(|e| FeError::Io(format!("deck.dat: {e}")))?;
    let index = mesh.node_index();
    let sweep = Reactions::read(dir, "sweep.dat", mesh, &index)?;
    let mut curve = vec![(0.0, 0.0)];
    for k in 1..=SWEEP_STEPS {
        let f = k as f64 / SWEEP_STEPS as f64;
        curve.push((f * SWEEP_SPAN * estimate, sweep.torque("SUNBORE", f)?));
    }
    let points: Vec<String> = curve[1..]
        .iter()
        .map(|(a, t)| format!("{t:.2} N m at {a:.3e} rad"))
        .collect();
    progress(&format!("torque on the sun: {}", points.join(", ")));
    // The first point at or above the torque, interpolated from the one before; beyond the
    // sweep, the last secant.
    let k = curve
        .iter()
        .position(|&(_, t)| t >= torque)
        .unwrap_or(curve.len() - 1)
        .max(1);
    let ((a0, t0), (a1, t1)) = (curve[k - 1], curve[k]);
    if !(t1 > t0 && t1.is_finite()) {
        return Err(FeError::Results(format!(
            "the loaded contact's torque does not rise as the sun turns ({}): the flanks do not touch",
            points.join(", ")
        )));
    }
    let rotation = a0 + (torque - t0) * (a1 - a0) / (t1 - t0);
    let p = deck.preload.as_mut().expect("checked above");
    p.value = rotation * r;
    // The sweep's increments (one ISO rotation each), the last one shortened.
    p.increment = Some((SWEEP_SPAN * estimate / SWEEP_STEPS as f64 / rotation).min(1.0));
    p.sweep = false;
    progress(&format!(
        "loaded contact, run 2 of 2 (CalculiX): the sun turned by {rotation:.4e} rad, then {} modes about that state ...",
        deck.modes
    ));
    let (dat, frd) = solve(dir, &deck)?;
    let loaded = Reactions::read(dir, "deck.dat", mesh, &index)?;
    let reached = loaded.torque("SUNBORE", 1.0)?;
    let miss = reached / torque - 1.0;
    progress(&format!(
        "static step: torque on the sun {reached:.2} N m ({:+.1} % of the {torque} N m asked{})",
        100.0 * miss,
        if miss.abs() > TORQUE_TOLERANCE {
            "; the torque-rotation curve bends between the sweep's points"
        } else {
            ""
        }
    ));
    let carrier = if deck.nsets.iter().any(|(n, _)| n == "CARBORE") {
        loaded.torque("CARBORE", 1.0)?
    } else {
        0.0
    };
    let support_torques = [loaded.torque("RINGOUT", 1.0)?, carrier];
    let pairs = deck
        .contacts
        .iter()
        .map(|c| ContactStats {
            name: c.name.clone(),
            slave_faces: c.slave_faces.len(),
            master_faces: c.master_faces.len(),
        })
        .collect();
    let state = LoadedState {
        torque_target: torque,
        torque: reached,
        rotation,
        support_torques,
        slope,
        sweep: curve[1..].to_vec(),
        pairs,
    };
    Ok((dat, frd, state))
}

impl FeReport {
    /// The report as readable text: geometry changes, mesh, contacts, the analogue of the
    /// paper's Table 5 (participation about the shaft axis) and of Table 6 (matching modes).
    pub fn table(&self, gearbox_name: &str) -> String {
        use std::fmt::Write as _;
        let mut t = String::new();
        let g = &self.geometry;
        let s = &self.settings;
        let _ = writeln!(
            t,
            "# FE modal analysis (Gmsh + CalculiX) of: {gearbox_name}"
        );
        let _ = writeln!(
            t,
            "# material: {} (E = {} GPa, nu = {}, rho = {} kg/m^3); ring fixed; sun free to turn; carrier {}; planets held axially; {} tooth contacts",
            s.material.name,
            s.material.youngs_modulus / 1e9,
            s.material.poisson_ratio,
            s.material.density,
            match (g.carrier.is_some(), s.carrier_free) {
                (false, _) => "absent",
                (true, true) => "free to turn",
                (true, false) => "fixed at its bore (paper Section C)",
            },
            if self.loaded.is_some() { "loaded" } else { "bonded" }
        );
        let _ = writeln!(
            t,
            "# gear set: Z = {}/{}/{}, module {:.4} mm, pressure angle {:.1} deg, face width {:.2} mm, {} planets, carrier {}",
            g.teeth[0],
            g.teeth[1],
            g.teeth[2],
            g.module * 1e3,
            g.pressure_angle.to_degrees(),
            g.face_width * 1e3,
            g.planets.len(),
            if g.carrier.is_some() { "plate with pins" } else { "none" }
        );
        for a in &g.adjustments {
            let _ = writeln!(t, "# adjusted: {a}");
        }
        let m = &self.mesh;
        let _ = writeln!(
            t,
            "# mesh: {} {} elements, {} nodes, {} DOF; size {:.2} mm, {:.2} mm at contacts; quality (mean ratio) min {:.3}, mean {:.3}, {:.2} % below 0.3",
            m.elements,
            m.element_type,
            m.nodes,
            m.dofs,
            s.size * 1e3,
            s.contact_size.unwrap_or(s.size) * 1e3,
            m.quality_min,
            m.quality_mean,
            100.0 * m.quality_below_0_3
        );
        let ties: Vec<String> = self
            .ties
            .iter()
            .map(|x| format!("{} {}", x.name, x.slave_nodes))
            .collect();
        match &self.loaded {
            None => {
                let _ = writeln!(
                    t,
                    "# bonded nodes per contact ({} flanks, tolerance {:.3} mm): {}",
                    match s.bond {
                        crate::layout::Bond::Both => "both",
                        crate::layout::Bond::Drive => "drive (lumped line of action)",
                    },
                    s.contact_tolerance * g.module * 1e3,
                    ties.join(", ")
                );
            }
            Some(l) => {
                let pairs: Vec<String> = l
                    .pairs
                    .iter()
                    .map(|p| format!("{} {}/{}", p.name, p.slave_faces, p.master_faces))
                    .collect();
                let _ = writeln!(
                    t,
                    "# loaded contact: frictionless penalty contact, surface to surface, slope {:.3e} Pa/m (penalty {} x E / contact size); the sun turned by {:.4e} rad carries {:.2} N m (asked {} N m, the rotation interpolated on a sweep of {} points; the ring's supports react {:.2} N m, the carrier's {:.2} N m); the modes are a perturbation step about that state",
                    l.slope,
                    match s.contact {
                        ContactModel::Loaded { penalty, .. } => penalty,
                        ContactModel::Bonded => f64::NAN,
                    },
                    l.rotation,
                    l.torque,
                    l.torque_target,
                    l.sweep.len(),
                    l.support_torques[0],
                    l.support_torques[1]
                );
                let _ = writeln!(
                    t,
                    "# contact faces (slave/master): {}; bonded pin nodes: {}",
                    pairs.join(", "),
                    ties.join(", ")
                );
            }
        }
        let tm = &self.timings;
        let _ = writeln!(
            t,
            "# time: mesh {:.1} s, deck {:.1} s, CalculiX {:.1} s, comparison {:.1} s",
            tm.mesh_s, tm.deck_s, tm.solve_s, tm.compare_s
        );
        let c = &self.comparison;
        let lp = &c.lumped_parameters;
        let _ = writeln!(
            t,
            "# lumped model of this geometry (planar): m_s {:.3} kg, m_p {:.3} kg, m_c {:.3} kg; I_s {:.3e}, I_p {:.3e}, I_c {:.3e} kg m^2; k_sp {:.3e}, k_rp {:.3e} N/m (ISO 6336-1, contact ratios {:.3}, {:.3}); k_bearing {:.3e} N/m",
            lp.mass_kg[0], lp.mass_kg[1], lp.mass_kg[3],
            lp.inertia_kg_m2[0], lp.inertia_kg_m2[1], lp.inertia_kg_m2[3],
            lp.mesh_stiffness_n_per_m[0], lp.mesh_stiffness_n_per_m[1],
            lp.contact_ratio[0], lp.contact_ratio[1],
            lp.bearing_stiffness_n_per_m
        );
        let _ = writeln!(t);
        let _ = writeln!(
            t,
            "Table 5 analogue: participation about the shaft axis (z rotation)"
        );
        let _ = writeln!(
            t,
            "{:>4}  {:>10}  {:>11}  {:>13}  {:>11}  {:>11}",
            "mode", "freq_Hz", "period_s", "particip_rz", "eff_mass_rz", "eff_mass_xy"
        );
        for r in &c.rows {
            let _ = writeln!(
                t,
                "{:>4}  {:>10.2}  {:>11.4e}  {:>13.3e}  {:>11.3e}  {:>11.3e}",
                r.mode,
                r.frequency_hz,
                1.0 / r.frequency_hz,
                r.participation_rz,
                r.effective_mass_ratio_rz,
                r.effective_mass_ratio_xy[0] + r.effective_mass_ratio_xy[1]
            );
        }
        let sum: f64 = c.rows.iter().map(|r| r.effective_mass_ratio_rz).sum();
        let _ = writeln!(
            t,
            "{:>4}  {:>10}  {:>11}  {:>13}  {:>11.3e}",
            "sum", "", "", "", sum
        );
        let _ = writeln!(t);
        let _ = writeln!(t, "Table 6 analogue: FE modes against the lumped model of the same geometry (planar, MAC; mesh stiffness by ISO 6336-1, and by the potential-energy method from the geometry: PE) and against the file's {} model (nearest frequency)", c.file_model.0);
        let _ = writeln!(
            t,
            "{:>4}  {:>10}  {:>6}  {:>10}  {:>8}  {:>5}  {:>10}  {:>8}  {:>5}  {:>10}  {:>8}  description",
            "mode", "FE_Hz", "rigid%", "lumped_Hz", "diff_%", "MAC", "PE_Hz", "diff_%", "MAC", "file_Hz", "diff_%"
        );
        let matched = |m: &Option<compare::Match>| match m {
            Some(b) => (
                format!("{:.2}", b.lumped_hz),
                format!("{:+.1}", b.difference_percent),
                format!("{:.2}", b.mac),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        for r in &c.rows {
            let (lf, ld, mac) = matched(&r.best_match);
            let (pf, pd, pmac) = matched(&r.geometry_match);
            let (ff, fd) = match r.file_model_nearest {
                Some((f, d)) => (format!("{f:.2}"), format!("{d:+.1}")),
                None => ("-".into(), "-".into()),
            };
            let _ = writeln!(
                t,
                "{:>4}  {:>10.2}  {:>6.0}  {:>10}  {:>8}  {:>5}  {:>10}  {:>8}  {:>5}  {:>10}  {:>8}  {}",
                r.mode,
                r.frequency_hz,
                100.0 * r.rigid_fraction,
                lf,
                ld,
                mac,
                pf,
                pd,
                pmac,
                ff,
                fd,
                r.description
            );
        }
        // Frequencies as the table lists them: one decimal, at most `n`.
        let hz = |v: &[f64], n: usize| {
            v.iter()
                .take(n)
                .map(|f| format!("{f:.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            t,
            "\n# lumped (same geometry) elastic frequencies, Hz: {}",
            hz(&c.lumped_frequencies_hz, 24)
        );
        match (&c.geometry_stiffness, &c.geometry_stiffness_error) {
            (Some(pe), _) => {
                let tips: Vec<String> = ["sun", "planet", "ring"]
                    .iter()
                    .zip(pe.tip_shortening)
                    .filter(|(_, k)| *k > 0.0)
                    .map(|(n, k)| {
                        format!(
                            "; the {n}'s tip shortened by {k:.4} modules ({:.1} um) for the PE method, which has no involute below the mating form circle",
                            k * g.module * 1e6
                        )
                    })
                    .collect();
                let _ = writeln!(
                    t,
                    "# lumped (same geometry, PE mesh stiffness k_sp {:.3e}, k_rp {:.3e} N/m{}) elastic frequencies, Hz: {}",
                    pe.mesh_stiffness_n_per_m[0],
                    pe.mesh_stiffness_n_per_m[1],
                    tips.concat(),
                    hz(&pe.frequencies_hz, 24)
                );
            }
            (None, e) => {
                let _ = writeln!(
                    t,
                    "# no PE mesh stiffness for these gears: {}",
                    e.as_deref().unwrap_or("-")
                );
            }
        }
        let _ = writeln!(
            t,
            "# file model ({}) elastic frequencies, Hz: {}",
            c.file_model.0,
            hz(&c.file_model.1, usize::MAX)
        );
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(size: f64, contact: Option<f64>) -> (FeGeometry, FeSettings) {
        let g = Gearbox::paper_table1();
        let s = FeSettings {
            size,
            contact_size: contact,
            ..Default::default()
        };
        (FeGeometry::of(&g, &s).unwrap(), s)
    }

    #[test]
    fn the_element_estimate_follows_gmsh() {
        // Gmsh 4 on Table 1 (quadratic tetrahedra): 32,197 elements at 8 mm / 2 mm and
        // 160,369 at 3 mm / 1 mm (`epicycle fe`'s mesh line). The estimate from the volumes
        // is below at coarse sizes (the teeth's surfaces add elements) and closer at fine
        // ones; it is meant for refusing meshes far too fine.
        for (size, contact, gmsh) in [(8e-3, 2e-3, 32_197.0), (3e-3, 1e-3, 160_369.0)] {
            let (geo, _) = paper(size, Some(contact));
            let n = geo.estimated_elements(size, contact);
            println!("{size} / {contact}: estimate {n:.0}, Gmsh {gmsh}");
            assert!(n > 0.4 * gmsh && n < 2.0 * gmsh, "{n} vs {gmsh}");
        }
    }

    #[test]
    fn a_mesh_far_too_fine_is_refused_before_gmsh_runs() {
        // The default (3 mm, contacts 0.75 mm) and the meshes of docs/fe.md pass.
        for (size, contact) in [(3e-3, None), (3e-3, Some(1e-3)), (8e-3, Some(2e-3))] {
            let (geo, s) = paper(size, contact);
            assert!(mesh_size_problem(&geo, &s).is_none(), "{size} {contact:?}");
        }
        let (geo, s) = paper(1e-6, None);
        let (field, _, rule) = mesh_size_problem(&geo, &s).expect("1 um is refused");
        assert_eq!(field, "size");
        assert!(
            rule.contains("more than the limit of 500000") && rule.contains("e15 elements"),
            "{rule}"
        );
        let (geo, s) = paper(3e-3, Some(1e-6));
        let (field, _, _) = mesh_size_problem(&geo, &s).expect("1 um contacts are refused");
        assert_eq!(field, "contact-size");
        // The pipeline refuses it too, before creating the folder or running Gmsh.
        let dir = std::env::temp_dir().join(format!("epicycle-fe-too-fine-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (_, s) = paper(1e-6, None);
        match run(
            &Gearbox::paper_table1(),
            ModelKind::Paper,
            &s,
            &dir,
            &|_| {},
        ) {
            Err(FeError::Settings(p)) => assert_eq!(p[0].0, "size"),
            Err(FeError::MissingProgram { .. }) => {}
            other => panic!("{other:?}"),
        }
        assert!(!dir.exists());
    }
}
