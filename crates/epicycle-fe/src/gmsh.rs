//! Gmsh: the geometry script (`.geo`, OpenCASCADE kernel) and running `gmsh` on it.
//!
//! Each gear is its transverse outline (splines for the flanks and fillets, arcs for tips
//! and roots) with a circular bore, extruded over the face width from `z = -b/2` to `b/2`.
//! The bodies are not fused: each is meshed on its own and the tooth contacts are bonded
//! later by CalculiX ties. Mesh size is `size` everywhere and `contact_size` inside
//! cylinders around each pitch point (Gmsh `Cylinder` fields combined by `Min`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::layout::FeGeometry;
use crate::profile::{self, Curve, Outline, ProfileError};
use crate::FeError;

/// The axial extent of an extruded body: from `z0` over `height`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slab {
    /// Lower face.
    pub z0: f64,
    /// Thickness.
    pub height: f64,
}

/// Finds an external program on `PATH`, or names the Debian package that provides it.
pub fn find_program(program: &str, package: &str) -> Result<PathBuf, FeError> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let p = dir.join(program);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(FeError::MissingProgram {
        program: program.into(),
        package: package.into(),
    })
}

/// A `.geo` script under construction.
#[derive(Debug, Clone)]
pub struct GeoScript {
    text: String,
    next: usize,
    fields: Vec<usize>,
}

impl GeoScript {
    /// A script with the mesh options: maximum element size `size` (m), element order.
    pub fn new(size: f64, order: u8) -> GeoScript {
        let mut text = String::new();
        let _ = writeln!(text, "// Written by epicycle (epicycle-fe). Units: metres.");
        let _ = writeln!(text, "SetFactory(\"OpenCASCADE\");");
        let _ = writeln!(text, "Mesh.CharacteristicLengthMax = {size:e};");
        let _ = writeln!(text, "Mesh.CharacteristicLengthFromPoints = 0;");
        let _ = writeln!(text, "Mesh.CharacteristicLengthExtendFromBoundary = 0;");
        let _ = writeln!(text, "Mesh.ElementOrder = {order};");
        // Straight-sided quadratic elements: curved ones invert on coarse meshes of teeth.
        let _ = writeln!(text, "Mesh.SecondOrderLinear = 1;");
        let _ = writeln!(text, "Mesh.Optimize = 1;");
        // One thread: Gmsh then repeats a mesh exactly. On two threads two runs of the same
        // script gave the gearbox 66,545 to 67,180 nodes, and its first mode moved by
        // 1.7 %; one thread costs about a second on the 8 mm gearbox mesh.
        let _ = writeln!(text, "General.NumThreads = 1;");
        GeoScript {
            text,
            next: 1,
            fields: Vec::new(),
        }
    }

    fn id(&mut self) -> usize {
        let i = self.next;
        self.next += 1;
        i
    }

    fn point(&mut self, p: [f64; 2], z: f64) -> usize {
        let i = self.id();
        let _ = writeln!(self.text, "Point({i}) = {{{:e}, {:e}, {z:e}}};", p[0], p[1]);
        i
    }

    /// A closed curve loop from an outline placed by `place`; returns the loop id.
    fn outline_loop(
        &mut self,
        o: &Outline,
        place: &dyn Fn([f64; 2]) -> [f64; 2],
        centre: [f64; 2],
        z: f64,
    ) -> usize {
        let c = self.point(centre, z);
        let first = self.point(place(o.curves[0].first()), z);
        let mut start = first;
        let mut curves = Vec::with_capacity(o.curves.len());
        for (k, curve) in o.curves.iter().enumerate() {
            let end = if k + 1 == o.curves.len() {
                first
            } else {
                self.point(place(curve.last()), z)
            };
            let id = self.id();
            match curve {
                Curve::Spline(pts) => {
                    let mut ids = vec![start];
                    for p in &pts[1..pts.len() - 1] {
                        ids.push(self.point(place(*p), z));
                    }
                    ids.push(end);
                    let list: Vec<String> = ids.iter().map(usize::to_string).collect();
                    let _ = writeln!(self.text, "Spline({id}) = {{{}}};", list.join(", "));
                }
                Curve::Arc { .. } => {
                    let _ = writeln!(self.text, "Circle({id}) = {{{start}, {c}, {end}}};");
                }
            }
            curves.push(id.to_string());
            start = end;
        }
        let l = self.id();
        let _ = writeln!(self.text, "Curve Loop({l}) = {{{}}};", curves.join(", "));
        l
    }

    fn circle_loop(&mut self, centre: [f64; 2], r: f64, z: f64) -> usize {
        let c = self.id();
        let _ = writeln!(
            self.text,
            "Circle({c}) = {{{:e}, {:e}, {z:e}, {r:e}}};",
            centre[0], centre[1]
        );
        let l = self.id();
        let _ = writeln!(self.text, "Curve Loop({l}) = {{{c}}};");
        l
    }

    /// A prism: the region between `outer` and `holes` (loop ids), extruded by `height`
    /// along z; named as a physical volume.
    fn extrude(&mut self, name: &str, outer: usize, holes: &[usize], height: f64) {
        let s = self.id();
        let mut loops = vec![outer.to_string()];
        loops.extend(holes.iter().map(usize::to_string));
        let _ = writeln!(self.text, "Plane Surface({s}) = {{{}}};", loops.join(", "));
        let _ = writeln!(
            self.text,
            "{name}[] = Extrude {{0, 0, {height:e}}} {{ Surface{{{s}}}; }};"
        );
        let _ = writeln!(self.text, "Physical Volume(\"{name}\") = {{{name}[1]}};");
        // Extrude numbers the entities it creates after the highest tags in use; keep our
        // own tags clear of them.
        self.next += 100_000;
    }

    /// An external gear body (bore `bore`) placed by rotation `angle` and centre `centre`,
    /// extruded over `slab`.
    pub fn gear(
        &mut self,
        name: &str,
        o: &Outline,
        centre: [f64; 2],
        angle: f64,
        bore: f64,
        slab: Slab,
    ) {
        let place = move |p: [f64; 2]| {
            let q = profile::rotate(p, angle);
            [q[0] + centre[0], q[1] + centre[1]]
        };
        let outer = self.outline_loop(o, &place, centre, slab.z0);
        let hole = self.circle_loop(centre, bore, slab.z0);
        self.extrude(name, outer, &[hole], slab.height);
    }

    /// The ring: outer circle of radius `outer` around the toothed inner outline.
    pub fn ring(&mut self, name: &str, o: &Outline, angle: f64, outer: f64, slab: Slab) {
        let (z0, height) = (slab.z0, slab.height);
        let place = move |p: [f64; 2]| profile::rotate(p, angle);
        let out = self.circle_loop([0.0, 0.0], outer, z0);
        let inner = self.outline_loop(o, &place, [0.0, 0.0], z0);
        self.extrude(name, out, &[inner], height);
    }

    /// An annulus `r_in..r_out` extruded from `z0` by `height`, named.
    pub fn annulus(&mut self, name: &str, r_in: f64, r_out: f64, slab: Slab) {
        let (z0, height) = (slab.z0, slab.height);
        let out = self.circle_loop([0.0, 0.0], r_out, z0);
        let inner = self.circle_loop([0.0, 0.0], r_in, z0);
        self.extrude(name, out, &[inner], height);
    }

    /// A rectangular box `[0, lx] x [0, ly] x [0, lz]`, named.
    pub fn block(&mut self, name: &str, lx: f64, ly: f64, lz: f64) {
        let v = self.id();
        let _ = writeln!(self.text, "Box({v}) = {{0, 0, 0, {lx:e}, {ly:e}, {lz:e}}};");
        let _ = writeln!(self.text, "Physical Volume(\"{name}\") = {{{v}}};");
    }

    /// A carrier: an annular plate `r_in..r_out` from `z0` with thickness `t`, fused with
    /// pins of radius `r_pin` at `pins`, running from `z_pin` into the plate.
    #[allow(clippy::too_many_arguments)]
    pub fn carrier(
        &mut self,
        name: &str,
        r_in: f64,
        r_out: f64,
        z0: f64,
        t: f64,
        pins: &[[f64; 2]],
        r_pin: f64,
        z_pin: f64,
    ) {
        let (a, b) = (self.id(), self.id());
        let _ = writeln!(
            self.text,
            "Cylinder({a}) = {{0, 0, {z0:e}, 0, 0, {t:e}, {r_out:e}}};"
        );
        let _ = writeln!(
            self.text,
            "Cylinder({b}) = {{0, 0, {z0:e}, 0, 0, {t:e}, {r_in:e}}};"
        );
        let plate = self.id();
        let _ = writeln!(self.text, "BooleanDifference({plate}) = {{ Volume{{{a}}}; Delete; }}{{ Volume{{{b}}}; Delete; }};");
        let mut ids = Vec::new();
        let len = z0 + 0.5 * t - z_pin;
        for p in pins {
            let i = self.id();
            let _ = writeln!(
                self.text,
                "Cylinder({i}) = {{{:e}, {:e}, {z_pin:e}, 0, 0, {len:e}, {r_pin:e}}};",
                p[0], p[1]
            );
            ids.push(i.to_string());
        }
        let _ = writeln!(
            self.text,
            "{name}[] = BooleanUnion{{ Volume{{{plate}}}; Delete; }}{{ Volume{{{}}}; Delete; }};",
            ids.join(", ")
        );
        let _ = writeln!(self.text, "Physical Volume(\"{name}\") = {{{name}[]}};");
    }

    /// Finer elements (`size`) within `radius` of the axis-parallel line through `centre`.
    pub fn refine(&mut self, centre: [f64; 2], radius: f64, size: f64, coarse: f64, length: f64) {
        let f = self.fields.len() + 1;
        let _ = writeln!(self.text, "Field[{f}] = Cylinder;");
        let _ = writeln!(self.text, "Field[{f}].Radius = {radius:e};");
        let _ = writeln!(self.text, "Field[{f}].VIn = {size:e};");
        let _ = writeln!(self.text, "Field[{f}].VOut = {coarse:e};");
        let _ = writeln!(self.text, "Field[{f}].XCenter = {:e};", centre[0]);
        let _ = writeln!(self.text, "Field[{f}].YCenter = {:e};", centre[1]);
        let _ = writeln!(self.text, "Field[{f}].ZCenter = 0;");
        let _ = writeln!(self.text, "Field[{f}].XAxis = 0;");
        let _ = writeln!(self.text, "Field[{f}].YAxis = 0;");
        let _ = writeln!(self.text, "Field[{f}].ZAxis = {length:e};");
        self.fields.push(f);
    }

    /// The finished script.
    pub fn finish(mut self) -> String {
        if !self.fields.is_empty() {
            let f = self.fields.len() + 1;
            let list: Vec<String> = self.fields.iter().map(usize::to_string).collect();
            let _ = writeln!(self.text, "Field[{f}] = Min;");
            let _ = writeln!(
                self.text,
                "Field[{f}].FieldsList = {{{}}};",
                list.join(", ")
            );
            let _ = writeln!(self.text, "Background Field = {f};");
        }
        self.text
    }
}

/// Body names in the gearbox mesh: `SUN`, `RING`, `PLANET1..n`, `CARRIER`.
pub fn planet_name(i: usize) -> String {
    format!("PLANET{}", i + 1)
}

/// The gearbox script.
pub fn gearbox_script(
    geo: &FeGeometry,
    size: f64,
    contact_size: f64,
    order: u8,
) -> Result<String, ProfileError> {
    let [zs, zp, zr] = geo.teeth;
    let (m, a) = (geo.module, geo.pressure_angle);
    let [x_s, x_p, x_r] = geo.shift;
    let sun = profile::external(zs, m, a, x_s, geo.rack, geo.backlash)?;
    let planet = profile::external(zp, m, a, x_p, geo.rack, 0.0)?;
    let ring = profile::internal(
        zr,
        m,
        a,
        x_r,
        geo.rack,
        geo.ring_tip_shortening,
        geo.backlash,
    )?;
    let b = geo.face_width;
    let z0 = -0.5 * b;
    let slab = Slab { z0, height: b };
    let mut s = GeoScript::new(size, order);
    s.gear("SUN", &sun, [0.0, 0.0], 0.0, geo.sun_bore, slab);
    for (i, p) in geo.planets.iter().enumerate() {
        let centre = geo.planet_centre(i);
        s.gear(
            &planet_name(i),
            &planet,
            centre,
            p.rotation,
            geo.planet_bore,
            slab,
        );
    }
    s.ring("RING", &ring, geo.ring_rotation, geo.ring_outer, slab);
    if let Some(c) = &geo.carrier {
        let pins: Vec<[f64; 2]> = (0..geo.planets.len())
            .map(|i| geo.planet_centre(i))
            .collect();
        s.carrier(
            "CARRIER",
            c.inner,
            c.outer,
            0.5 * b + c.gap,
            c.thickness,
            &pins,
            geo.planet_bore,
            z0,
        );
    }
    for i in 0..geo.planets.len() {
        for p in geo.pitch_points(i) {
            s.refine(p, 3.0 * m, contact_size, size, 2.0 * b);
        }
    }
    Ok(s.finish())
}

/// Runs `gmsh` on `dir/name.geo`, writing the 3D mesh `dir/mesh.inp`. Returns Gmsh's log.
pub fn run(dir: &Path, geo_file: &str) -> Result<String, FeError> {
    let args = [geo_file, "-3", "-format", "inp", "-o", "mesh.inp"];
    run_program("gmsh", "gmsh", dir, &args, &[], "Error   :", "Error")
}

/// Why a program failed, for its error: how it ended (its exit code, or the signal that
/// killed it, as the kernel's out-of-memory killer does), the first lines of its log
/// containing `marker`, and the last lines of the log when none does.
fn failure_reason(status: &std::process::ExitStatus, log: &str, marker: &str) -> String {
    let ended = match status.code() {
        Some(0) => "it reported an error".to_string(),
        Some(c) => format!("exit status {c}"),
        None => {
            #[cfg(unix)]
            {
                use std::os::unix::process::ExitStatusExt;
                match status.signal() {
                    Some(9) => "killed by signal 9 (SIGKILL: the system was out of memory, or it was stopped)".to_string(),
                    Some(sig) => format!("killed by signal {sig}"),
                    None => "ended without an exit status".to_string(),
                }
            }
            #[cfg(not(unix))]
            {
                "ended without an exit status".to_string()
            }
        }
    };
    let marked: Vec<&str> = log
        .lines()
        .filter(|l| l.contains(marker))
        .map(str::trim)
        .take(5)
        .collect();
    let said = if marked.is_empty() {
        let tail: Vec<&str> = log
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let tail = &tail[tail.len().saturating_sub(5)..];
        if tail.is_empty() {
            "it wrote nothing".to_string()
        } else {
            format!("the end of its log: {}", tail.join(" | "))
        }
    } else {
        marked.join("; ")
    };
    format!("{ended}; {said}")
}

/// Runs `program` (from the Debian package `package`) in `dir` with `args` and `env`,
/// keeps its combined output as `dir/<program>.log`, and fails when it exits non-zero or
/// its log contains `failure`; the error says how it ended and quotes the first lines
/// containing `marker` (or, when there are none, the last lines of the log).
pub fn run_program(
    program: &str,
    package: &str,
    dir: &Path,
    args: &[&str],
    env: &[(&str, &str)],
    failure: &str,
    marker: &str,
) -> Result<String, FeError> {
    let path = find_program(program, package)?;
    let out = Command::new(&path)
        .current_dir(dir)
        .args(args)
        .envs(env.iter().copied())
        .output()
        .map_err(|e| FeError::Io(format!("cannot start {}: {e}", path.display())))?;
    let log =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let log_file = dir.join(format!("{program}.log"));
    std::fs::write(&log_file, &log).map_err(|e| FeError::Io(e.to_string()))?;
    if !out.status.success() || log.contains(failure) {
        return Err(FeError::Tool {
            program: program.into(),
            message: format!(
                "{} (log: {})",
                failure_reason(&out.status, &log, marker),
                log_file.display()
            ),
        });
    }
    Ok(log)
}
