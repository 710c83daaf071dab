//! CalculiX: the input deck, running `ccx`, and reading its results.
//!
//! The deck includes Gmsh's mesh file (which already carries `*HEADING`, so the deck adds
//! none) and a sets file with the node sets, surfaces and ties epicycle computes. Units
//! are SI throughout (m, kg, s, Pa), so CalculiX's "cycles/time" are Hz.
//!
//! Results: the `.dat` of a `*FREQUENCY` step lists per mode the eigenvalue and frequency,
//! the participation factors and effective modal masses for the three translations and
//! the three rotations about the global axes through the origin, and the total effective
//! mass of the free degrees of freedom; the `.frd` holds the mode shapes (`DISP` blocks,
//! mass-normalised by CalculiX).

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::gmsh::run_program;
use crate::layout::Material;
use crate::FeError;

/// A constraint on a node set.
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    /// Node set name.
    pub nset: String,
    /// First and last fixed degree of freedom (1..3), in the set's coordinate system.
    pub dofs: (u8, u8),
}

/// A bonded contact: slave nodes tied to master element faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Tie {
    /// Name.
    pub name: String,
    /// Slave node numbers (file numbering).
    pub slave_nodes: Vec<u64>,
    /// Master faces: element number and face 1..4.
    pub master_faces: Vec<(u64, usize)>,
    /// Position tolerance, m.
    pub tolerance: f64,
}

/// A frictionless penalty contact between two element-face surfaces
/// (`*CONTACT PAIR, TYPE=SURFACE TO SURFACE`).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPair {
    /// Name.
    pub name: String,
    /// Slave faces: element number and face 1..4.
    pub slave_faces: Vec<(u64, usize)>,
    /// Master faces: element number and face 1..4.
    pub master_faces: Vec<(u64, usize)>,
}

/// A static step before the modes: one degree of freedom of a node set prescribed (for
/// example the sun bore's tangential displacement, a rotation), every contact pair active
/// with a linear pressure-overclosure law; the `*FREQUENCY` step is then a perturbation
/// step about the loaded state, with `fixes` alone as its boundary conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct Preload {
    /// Node set driven.
    pub nset: String,
    /// Degree of freedom driven (1..3, in the set's coordinate system).
    pub dof: u8,
    /// Its prescribed value, m.
    pub value: f64,
    /// Slope of the contacts' pressure-overclosure law, Pa/m.
    pub slope: f64,
    /// Node sets whose reaction forces the static step prints (global axes).
    pub reactions: Vec<String>,
    /// Fixed increments of the static step, as a fraction of the drive (the last one
    /// shortened to end on it); `None`: CalculiX's automatic increments from half the drive.
    /// CalculiX builds its contact elements at the start of each increment, so the state
    /// reached depends a little on the increments: a sweep and the run that follows it
    /// take the same ones.
    pub increment: Option<f64>,
    /// A sweep, not a solution: the deck stops after the static step, without the modes.
    pub sweep: bool,
}

/// Everything the deck says besides the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    /// Element sets (body names) that get the material.
    pub bodies: Vec<String>,
    /// Material.
    pub material: Material,
    /// Node sets: name and node numbers.
    pub nsets: Vec<(String, Vec<u64>)>,
    /// Node sets in a cylindrical system about the z axis (radial, tangential, axial).
    pub cylindrical: Vec<String>,
    /// Constraints.
    pub fixes: Vec<Fix>,
    /// Ties.
    pub ties: Vec<Tie>,
    /// Contact pairs (used only with a [`Preload`]).
    pub contacts: Vec<ContactPair>,
    /// The static step before the modes; `None`: the modes of the unloaded structure.
    pub preload: Option<Preload>,
    /// Number of modes.
    pub modes: usize,
    /// Frequency range to search, Hz (CalculiX shifts to its lower end; needed when the
    /// structure has rigid-body modes). `None`: from zero.
    pub range_hz: Option<(f64, f64)>,
}

fn id_lines(out: &mut String, ids: impl Iterator<Item = String>) {
    let ids: Vec<String> = ids.collect();
    for chunk in ids.chunks(12) {
        let _ = writeln!(out, "{}", chunk.join(", "));
    }
}

impl Deck {
    /// Writes `deck.inp` and `sets.inp` into `dir` (the mesh is `mesh.inp` there).
    pub fn write(&self, dir: &Path) -> Result<(), FeError> {
        let mut sets = String::from("** Node sets, surfaces and ties computed by epicycle.\n");
        for (name, ids) in &self.nsets {
            let _ = writeln!(sets, "*NSET, NSET={name}");
            id_lines(&mut sets, ids.iter().map(u64::to_string));
        }
        for t in &self.ties {
            let _ = writeln!(sets, "*NSET, NSET={}_S", t.name);
            id_lines(&mut sets, t.slave_nodes.iter().map(u64::to_string));
            let _ = writeln!(sets, "*SURFACE, NAME={}_SLAVE, TYPE=NODE", t.name);
            let _ = writeln!(sets, "{}_S", t.name);
            let _ = writeln!(sets, "*SURFACE, NAME={}_MASTER, TYPE=ELEMENT", t.name);
            for (e, f) in &t.master_faces {
                let _ = writeln!(sets, "{e}, S{f}");
            }
        }
        for c in &self.contacts {
            for (side, faces) in [("SLAVE", &c.slave_faces), ("MASTER", &c.master_faces)] {
                let _ = writeln!(sets, "*SURFACE, NAME={}_{side}, TYPE=ELEMENT", c.name);
                for (e, f) in faces {
                    let _ = writeln!(sets, "{e}, S{f}");
                }
            }
        }
        let m = &self.material;
        let mut deck =
            String::from("** CalculiX deck written by epicycle (epicycle-fe). SI units.\n");
        deck.push_str("*INCLUDE, INPUT=mesh.inp\n*INCLUDE, INPUT=sets.inp\n");
        let _ = writeln!(
            deck,
            "*MATERIAL, NAME=STEEL\n*ELASTIC\n{:e}, {}\n*DENSITY\n{}",
            m.youngs_modulus, m.poisson_ratio, m.density
        );
        for b in &self.bodies {
            let _ = writeln!(deck, "*SOLID SECTION, ELSET={b}, MATERIAL=STEEL");
        }
        for n in &self.cylindrical {
            let _ = writeln!(deck, "*TRANSFORM, NSET={n}, TYPE=C\n0., 0., 0., 0., 0., 1.");
        }
        // The supports, as the model states them and as the modes' step restates them.
        let mut supports = String::new();
        for f in &self.fixes {
            let _ = writeln!(supports, "{}, {}, {}", f.nset, f.dofs.0, f.dofs.1);
        }
        if !self.fixes.is_empty() {
            let _ = write!(deck, "*BOUNDARY\n{supports}");
        }
        for t in &self.ties {
            let _ = writeln!(
                deck,
                "*TIE, NAME={}, POSITION TOLERANCE={:.4e}, ADJUST=NO\n{}_SLAVE, {}_MASTER",
                t.name, t.tolerance, t.name, t.name
            );
        }
        let range = self
            .range_hz
            .map_or(String::new(), |(lo, hi)| format!(", {lo:e}, {hi:e}"));
        let mut frequency = String::from("*STEP\n");
        if let Some(p) = &self.preload {
            let _ = writeln!(
                deck,
                "*SURFACE INTERACTION, NAME=FLANKS\n*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n{:.10e}",
                p.slope
            );
            for c in &self.contacts {
                let _ = writeln!(
                    deck,
                    "*CONTACT PAIR, INTERACTION=FLANKS, TYPE=SURFACE TO SURFACE\n{n}_SLAVE, {n}_MASTER",
                    n = c.name
                );
            }
            // Half the load first: the contacts close gradually. A sweep takes fixed
            // increments, so that the reactions are printed at known fractions.
            let increments = match p.increment {
                Some(f) => format!("*STATIC, DIRECT\n{:.12e}, 1.0", f.clamp(1e-3, 1.0)),
                None => "*STATIC\n0.5, 1.0, 1e-4, 1.0".to_string(),
            };
            let _ = writeln!(
                deck,
                "*STEP, INC=200\n{increments}\n*BOUNDARY\n{}, {d}, {d}, {:.12e}",
                p.nset,
                p.value,
                d = p.dof
            );
            for r in &p.reactions {
                let _ = writeln!(deck, "*NODE PRINT, NSET={r}, GLOBAL=YES\nRF");
            }
            deck.push_str("*END STEP\n");
            // The modes about the loaded state, with the supports alone (the drive released).
            frequency = format!(
                "*STEP, PERTURBATION\n*FREQUENCY\n{}{range}\n*BOUNDARY, OP=NEW\n{supports}",
                self.modes
            );
        } else {
            let _ = write!(frequency, "*FREQUENCY\n{}{range}\n", self.modes);
        }
        // A sweep stops after its static step.
        if !self.preload.as_ref().is_some_and(|p| p.sweep) {
            let _ = write!(deck, "{frequency}*NODE FILE\nU\n*END STEP\n");
        }
        std::fs::write(dir.join("sets.inp"), sets).map_err(|e| FeError::Io(e.to_string()))?;
        std::fs::write(dir.join("deck.inp"), deck).map_err(|e| FeError::Io(e.to_string()))?;
        Ok(())
    }
}

/// Runs `ccx -i deck` in `dir`; returns CalculiX's log.
pub fn run(dir: &Path) -> Result<String, FeError> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .to_string();
    let env = [
        ("OMP_NUM_THREADS", threads.as_str()),
        ("CCX_NPROC_EQUATION_SOLVER", threads.as_str()),
    ];
    run_program(
        "ccx",
        "calculix-ccx",
        dir,
        &["-i", "deck"],
        &env,
        "*ERROR",
        "ERROR",
    )
}

/// One mode from the `.dat` file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatMode {
    /// Mode number (1-based).
    pub mode: usize,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Participation factors: x, y, z, rotation about x, y, z.
    pub participation: [f64; 6],
    /// Effective modal mass (kg; kg m² for rotations), same order.
    pub effective_mass: [f64; 6],
}

/// The `.dat` results of a frequency step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatResults {
    /// Modes, in order.
    pub modes: Vec<DatMode>,
    /// Total effective mass of the free degrees of freedom per direction (the
    /// denominators of the effective-mass ratios).
    pub total_mass: [f64; 6],
}

fn numbers(line: &str) -> Option<Vec<f64>> {
    let v: Result<Vec<f64>, _> = line.split_whitespace().map(str::parse).collect();
    v.ok().filter(|v| !v.is_empty())
}

/// One `forces (fx,fy,fz) for set NAME and time T` block of a `.dat` file: the set, the
/// time and per node its number and the forces in x and y, N.
pub type ForceBlock = (String, f64, Vec<(u64, f64, f64)>);

/// The `forces (fx,fy,fz) for set NAME and time T` blocks of a `.dat` file (`*NODE PRINT`
/// of `RF`), in file order.
pub fn parse_forces(dat: &str) -> Vec<ForceBlock> {
    let mut out: Vec<ForceBlock> = Vec::new();
    let mut cur: Option<ForceBlock> = None;
    for line in dat.lines() {
        let t = line.trim();
        if t.starts_with("forces (fx,fy,fz) for set") {
            if let Some(b) = cur.take() {
                out.push(b);
            }
            let w: Vec<&str> = t.split_whitespace().collect();
            let set = w.get(4).unwrap_or(&"").to_string();
            let time = w.last().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
            cur = Some((set, time, Vec::new()));
            continue;
        }
        if t.is_empty() {
            continue;
        }
        if let Some(b) = cur.as_mut() {
            let w: Vec<&str> = t.split_whitespace().collect();
            let parsed = (w.len() >= 3)
                .then(|| {
                    Some((
                        w[0].parse::<u64>().ok()?,
                        w[1].parse::<f64>().ok()?,
                        w[2].parse::<f64>().ok()?,
                    ))
                })
                .flatten();
            match parsed {
                Some(r) => b.2.push(r),
                None => {
                    if let Some(b) = cur.take() {
                        out.push(b);
                    }
                }
            }
        }
    }
    if let Some(b) = cur {
        out.push(b);
    }
    out
}

/// Reads a `.dat` file of a `*FREQUENCY` step.
pub fn parse_dat(text: &str) -> Result<DatResults, FeError> {
    let bad = |m: &str| FeError::Results(format!(".dat: {m}"));
    let mut section = "";
    let mut freq = Vec::new();
    let mut part = Vec::new();
    let mut eff = Vec::new();
    let mut total = None;
    for line in text.lines() {
        let t = line.trim();
        if t.contains("E I G E N V A L U E   O U T P U T") {
            section = "eig";
            continue;
        } else if t.contains("P A R T I C I P A T I O N") {
            section = "part";
            continue;
        } else if t.contains("T O T A L   E F F E C T I V E") {
            section = "total";
            continue;
        } else if t.contains("E F F E C T I V E   M O D A L") {
            section = "eff";
            continue;
        } else if t.contains("E I G E N") || t.starts_with("S T E P") {
            section = "";
        }
        match section {
            "eig" => {
                if let Some(v) = numbers(t).filter(|v| v.len() == 5) {
                    freq.push((v[0] as usize, v[3]));
                }
            }
            "part" | "eff" => {
                if let Some(v) = numbers(t).filter(|v| v.len() == 7) {
                    let row = (v[0] as usize, [v[1], v[2], v[3], v[4], v[5], v[6]]);
                    if section == "part" {
                        part.push(row);
                    } else {
                        eff.push(row);
                    }
                }
            }
            "total" => {
                if let Some(v) = numbers(t).filter(|v| v.len() == 6) {
                    total = Some([v[0], v[1], v[2], v[3], v[4], v[5]]);
                }
            }
            _ => {}
        }
    }
    if freq.is_empty() {
        return Err(bad("no eigenvalue output"));
    }
    // With a frequency range the eigenvalue table lists only the modes inside it, the other
    // tables every mode: pair them by mode number.
    let find =
        |rows: &[(usize, [f64; 6])], mode: usize| rows.iter().find(|r| r.0 == mode).map(|r| r.1);
    let modes = freq
        .iter()
        .map(|&(mode, f)| {
            Ok(DatMode {
                mode,
                frequency_hz: f,
                participation: find(&part, mode)
                    .ok_or_else(|| bad(&format!("no participation factors for mode {mode}")))?,
                effective_mass: find(&eff, mode)
                    .ok_or_else(|| bad(&format!("no effective mass for mode {mode}")))?,
            })
        })
        .collect::<Result<Vec<_>, FeError>>()?;
    Ok(DatResults {
        modes,
        total_mass: total.ok_or_else(|| bad("no total effective mass"))?,
    })
}

/// Mode shapes from a `.frd` file: per mode, the frequency and the displacement of every
/// node (file numbering).
#[derive(Debug, Clone, PartialEq)]
pub struct FrdModes {
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Node numbers, in the order of the displacement rows.
    pub nodes: Vec<u64>,
    /// Displacements per mode, one `[ux, uy, uz]` per node.
    pub shapes: Vec<Vec<[f64; 3]>>,
}

/// Reads the `DISP` blocks of a `.frd` file (ASCII, fixed columns: a 3-character key,
/// the node number in 10 columns, values in 12 columns each).
pub fn parse_frd(text: &str) -> Result<FrdModes, FeError> {
    let bad = |m: String| FeError::Results(format!(".frd: {m}"));
    let mut out = FrdModes {
        frequency_hz: Vec::new(),
        nodes: Vec::new(),
        shapes: Vec::new(),
    };
    let mut pending_freq = None;
    let mut in_disp = false;
    let mut current: Vec<[f64; 3]> = Vec::new();
    let mut ids: Vec<u64> = Vec::new();
    for line in text.lines() {
        if line.starts_with("  100CL") {
            let f = line.get(12..24).and_then(|s| s.trim().parse::<f64>().ok());
            pending_freq =
                Some(f.ok_or_else(|| bad(format!("cannot read the frequency in {line:?}")))?);
            continue;
        }
        if line.starts_with(" -4") {
            in_disp = line.get(5..9) == Some("DISP");
            current.clear();
            ids.clear();
            continue;
        }
        if !in_disp {
            continue;
        }
        if line.starts_with(" -1") {
            let field = |a: usize, b: usize| line.get(a..b).map(str::trim);
            let node = field(3, 13).and_then(|s| s.parse::<u64>().ok());
            let vals: Option<Vec<f64>> = (0..3)
                .map(|k| field(13 + 12 * k, 25 + 12 * k).and_then(|s| s.parse::<f64>().ok()))
                .collect();
            match (node, vals) {
                (Some(n), Some(v)) => {
                    ids.push(n);
                    current.push([v[0], v[1], v[2]]);
                }
                _ => return Err(bad(format!("cannot read the displacement row {line:?}"))),
            }
        } else if line.starts_with(" -3") {
            in_disp = false;
            let f = pending_freq
                .take()
                .ok_or_else(|| bad("a DISP block without a mode header".into()))?;
            if out.nodes.is_empty() {
                out.nodes = ids.clone();
            } else if out.nodes != ids {
                return Err(bad("modes list different nodes".into()));
            }
            out.frequency_hz.push(f);
            out.shapes.push(std::mem::take(&mut current));
        }
    }
    if out.shapes.is_empty() {
        return Err(bad("no displacement blocks".into()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DAT: &str = "
     E I G E N V A L U E   O U T P U T

 MODE NO    EIGENVALUE                       FREQUENCY
                                     REAL PART            IMAGINARY PART
                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)

      1   0.1651549E+07   0.1285126E+04   0.2045342E+03   0.0000000E+00
      2   0.6505897E+07   0.2550666E+04   0.4059511E+03   0.0000000E+00

     P A R T I C I P A T I O N   F A C T O R S

MODE NO.   X-COMPONENT     Y-COMPONENT     Z-COMPONENT     X-ROTATION      Y-ROTATION      Z-ROTATION

      1   0.1916311E-06  -0.4382271E+00  -0.9313442E-06   0.4382267E-02   0.1142435E-06  -0.6375334E-01
      2   0.1300653E-05  -0.4650093E-06  -0.4384495E+00  -0.2192231E-02   0.6383244E-01   0.6285114E-07

     E F F E C T I V E   M O D A L   M A S S

MODE NO.   X-COMPONENT     Y-COMPONENT     Z-COMPONENT     X-ROTATION      Y-ROTATION      Z-ROTATION

      1   0.3672248E-13   0.1920430E+00   0.8674021E-12   0.1920427E-04   0.1305158E-13   0.4064488E-02
      2   0.1691697E-11   0.2162337E-12   0.1922380E+00   0.4805878E-05   0.4074581E-02   0.3950266E-14
TOTAL     0.1527696E-09   0.2720242E+00   0.2526923E+00   0.4402025E-04   0.4178740E-02   0.4183173E-02

     T O T A L   E F F E C T I V E   M A S S

MODE NO.   X-COMPONENT     Y-COMPONENT     Z-COMPONENT     X-ROTATION      Y-ROTATION      Z-ROTATION

          0.3126849E+00   0.3126849E+00   0.3126849E+00   0.5212172E-04   0.4228366E-02   0.4197089E-02
";

    #[test]
    fn reads_the_dat_tables() {
        let d = parse_dat(DAT).unwrap();
        assert_eq!(d.modes.len(), 2);
        assert!((d.modes[1].frequency_hz - 405.9511).abs() < 1e-4);
        assert!((d.modes[0].participation[1] + 0.4382271).abs() < 1e-7);
        assert!((d.modes[1].effective_mass[2] - 0.1922380).abs() < 1e-7);
        assert!((d.total_mass[0] - 0.3126849).abs() < 1e-7);
    }

    #[test]
    fn reads_frd_displacements() {
        let frd = "    1C\n  100CL  101 204.5341820        2                     2    1MODAL      1\n -4  DISP        4    1\n -5  D1          1    2    1    0\n -1         1 1.00000E+00-2.50000E-01 0.00000E+00\n -1        12 3.00000E-03 4.00000E+00-5.00000E+01\n -3\n";
        let m = parse_frd(frd).unwrap();
        assert_eq!(m.nodes, vec![1, 12]);
        assert!((m.frequency_hz[0] - 204.534182).abs() < 1e-6);
        assert_eq!(m.shapes[0][1], [3e-3, 4.0, -50.0]);
        assert_eq!(m.shapes[0][0][1], -0.25);
    }

    #[test]
    fn the_loaded_deck_turns_the_sun_then_frees_it_for_the_modes() {
        let dir = std::env::temp_dir().join(format!("epicycle-deck-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let deck = Deck {
            bodies: vec!["SUN".into(), "PLANET1".into()],
            material: Material::STRUCTURAL_STEEL,
            nsets: vec![("SUNBORE".into(), vec![1, 2]), ("OUT".into(), vec![3])],
            cylindrical: vec!["SUNBORE".into()],
            fixes: vec![
                Fix {
                    nset: "SUNBORE".into(),
                    dofs: (1, 1),
                },
                Fix {
                    nset: "OUT".into(),
                    dofs: (1, 3),
                },
            ],
            ties: Vec::new(),
            contacts: vec![ContactPair {
                name: "SP1".into(),
                slave_faces: vec![(7, 2)],
                master_faces: vec![(9, 4), (10, 1)],
            }],
            preload: Some(Preload {
                nset: "SUNBORE".into(),
                dof: 2,
                value: 2.5e-6,
                slope: 2e15,
                reactions: vec!["SUNBORE".into(), "OUT".into()],
                increment: None,
                sweep: false,
            }),
            modes: 4,
            range_hz: None,
        };
        deck.write(&dir).unwrap();
        let d = std::fs::read_to_string(dir.join("deck.inp")).unwrap();
        let sets = std::fs::read_to_string(dir.join("sets.inp")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(sets.contains("*SURFACE, NAME=SP1_SLAVE, TYPE=ELEMENT\n7, S2\n"));
        assert!(sets.contains("*SURFACE, NAME=SP1_MASTER, TYPE=ELEMENT\n9, S4\n10, S1\n"));
        assert!(d.contains(
            "*CONTACT PAIR, INTERACTION=FLANKS, TYPE=SURFACE TO SURFACE\nSP1_SLAVE, SP1_MASTER\n"
        ));
        assert!(
            d.contains("PRESSURE-OVERCLOSURE=LINEAR\n2.0000000000e15\n"),
            "{d}"
        );
        // The static step: the drive prescribed, the reactions printed.
        let (stat, freq) = d
            .split_once("*STEP, PERTURBATION")
            .expect("a perturbation step");
        assert!(
            stat.contains("*STATIC") && stat.contains("SUNBORE, 2, 2, 2.5"),
            "{stat}"
        );
        assert!(stat.contains("*NODE PRINT, NSET=OUT, GLOBAL=YES\nRF"));
        // The modes: every support again, the drive released.
        assert!(
            freq.contains("*FREQUENCY\n4\n*BOUNDARY, OP=NEW\nSUNBORE, 1, 1\nOUT, 1, 3\n"),
            "{freq}"
        );
        assert!(!freq.contains("SUNBORE, 2, 2"), "{freq}");
    }

    #[test]
    fn reads_reaction_forces_per_set_and_time() {
        let dat = "\n forces (fx,fy,fz) for set SUNBORE and time  0.5000000E+00\n\n         3  1.000000E+00 -2.000000E+00  0.000000E+00\n         4  3.5E+00  4.0E+00  1.0E+00\n\n forces (fx,fy,fz) for set RINGOUT and time  0.1000000E+01\n\n         9  -1.0E+00  2.0E+00  0.0E+00\n";
        let f = parse_forces(dat);
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].0, "SUNBORE");
        assert!((f[0].1 - 0.5).abs() < 1e-12 && (f[1].1 - 1.0).abs() < 1e-12);
        assert_eq!(f[0].2, vec![(3, 1.0, -2.0), (4, 3.5, 4.0)]);
        assert_eq!(f[1].2, vec![(9, -1.0, 2.0)]);
    }

    #[test]
    fn truncated_dat_is_an_error() {
        let cut = DAT.split("P A R T I C").next().unwrap();
        assert!(parse_dat(cut).is_err());
    }
}
