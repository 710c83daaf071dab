//! The tetrahedral mesh Gmsh writes: reading its Abaqus-format file, element quality,
//! boundary faces, mass properties, and distances from nodes to faces.
//!
//! Element node order is Abaqus's (and CalculiX's): C3D4 corners 1-4; C3D10 adds the
//! mid-side nodes 5 (1-2), 6 (2-3), 7 (3-1), 8 (1-4), 9 (2-4), 10 (3-4). Faces: S1 = 1-2-3,
//! S2 = 1-4-2, S3 = 2-4-3, S4 = 3-4-1.

use std::collections::HashMap;

use serde::Serialize;

/// Corner nodes of the four faces S1..S4 (0-based).
pub const TET_FACES: [[usize; 3]; 4] = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];

/// A tetrahedral element.
#[derive(Debug, Clone, PartialEq)]
pub struct Tet {
    /// Element number in the file.
    pub id: u64,
    /// Body index.
    pub body: usize,
    /// Node indices (4 or 10), Abaqus order.
    pub nodes: Vec<usize>,
}

/// A mesh of named bodies.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// Node numbers in the file.
    pub node_ids: Vec<u64>,
    /// Node coordinates, m.
    pub coords: Vec<[f64; 3]>,
    /// Elements.
    pub elements: Vec<Tet>,
    /// Body names (the Gmsh physical volumes), in order.
    pub bodies: Vec<String>,
}

/// A face on a body's surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Element index in [`Mesh::elements`].
    pub element: usize,
    /// Face number 0..3 (S1..S4).
    pub face: usize,
}

/// Mesh statistics for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshStats {
    /// Nodes.
    pub nodes: usize,
    /// Elements.
    pub elements: usize,
    /// Degrees of freedom (3 per node).
    pub dofs: usize,
    /// Element type (C3D4 or C3D10).
    pub element_type: String,
    /// Elements per body.
    pub elements_per_body: Vec<(String, usize)>,
    /// Mean-ratio quality `12 (3V)^(2/3) / sum l^2` of the corner tetrahedra (1 for a
    /// regular tetrahedron): minimum.
    pub quality_min: f64,
    /// Mean quality.
    pub quality_mean: f64,
    /// Fraction of elements with quality below 0.3.
    pub quality_below_0_3: f64,
}

/// Why a mesh file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("mesh file line {line}: {message}")]
pub struct MeshError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Distance from `p` to the triangle `a b c`.
pub fn point_triangle_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    // Closest point by Voronoi regions of the triangle (vertices, edges, face).
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let at = |q: [f64; 3]| {
        let d = sub(p, q);
        dot(d, d).sqrt()
    };
    let lerp = |x: [f64; 3], y: [f64; 3], t: f64| {
        [
            x[0] + t * (y[0] - x[0]),
            x[1] + t * (y[1] - x[1]),
            x[2] + t * (y[2] - x[2]),
        ]
    };
    if d1 <= 0.0 && d2 <= 0.0 {
        return at(a);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return at(b);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return at(lerp(a, b, d1 / (d1 - d3)));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return at(c);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return at(lerp(a, c, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return at(lerp(b, c, (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    at([
        a[0] + ab[0] * v + ac[0] * w,
        a[1] + ab[1] * v + ac[1] * w,
        a[2] + ab[2] * v + ac[2] * w,
    ])
}

/// Mass properties of one body: volume, centroid and the second moments
/// `integral (x^2 + y^2) dV` about the body's centroid axis and about the shaft axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BodyProperties {
    /// Volume, m³.
    pub volume: f64,
    /// Centroid, m.
    pub centroid: [f64; 3],
    /// `integral ((x - x_c)^2 + (y - y_c)^2) dV`, m⁵.
    pub polar_about_centroid: f64,
    /// `integral (x^2 + y^2) dV`, m⁵.
    pub polar_about_axis: f64,
}

impl Mesh {
    /// Reads the Abaqus-format file Gmsh writes (`-format inp`): `*NODE`, `*ELEMENT`
    /// blocks of C3D4 or C3D10, and `*ELSET` lists named after the physical volumes.
    /// Elements of other types (points, lines, faces) are skipped.
    pub fn parse_inp(text: &str) -> Result<Mesh, MeshError> {
        enum Block {
            None,
            Nodes,
            Elements(bool),
            Elset,
        }
        let mut mesh = Mesh::default();
        let mut node_index: HashMap<u64, usize> = HashMap::new();
        let mut raw: Vec<(u64, Vec<u64>)> = Vec::new();
        let mut elsets: Vec<(String, Vec<u64>)> = Vec::new();
        let mut block = Block::None;
        let err = |line: usize, message: String| MeshError {
            line: line + 1,
            message,
        };
        for (ln, line) in text.lines().enumerate() {
            let t = line.trim();
            if t.is_empty() || t.starts_with("**") {
                continue;
            }
            if let Some(kw) = t.strip_prefix('*') {
                let upper = kw.to_ascii_uppercase();
                block = if upper.starts_with("NODE") {
                    Block::Nodes
                } else if upper.starts_with("ELEMENT") {
                    let ty = upper
                        .split(',')
                        .find_map(|p| p.trim().strip_prefix("TYPE="))
                        .unwrap_or("")
                        .to_string();
                    Block::Elements(ty == "C3D4" || ty == "C3D10")
                } else if upper.starts_with("ELSET") {
                    let name = kw
                        .split(',')
                        .find_map(|p| {
                            let p = p.trim();
                            p.to_ascii_uppercase()
                                .starts_with("ELSET=")
                                .then(|| p[6..].trim().to_string())
                        })
                        .unwrap_or_default();
                    elsets.push((name.clone(), Vec::new()));
                    Block::Elset
                } else {
                    Block::None
                };
                continue;
            }
            let nums = || t.split(',').map(str::trim).filter(|s| !s.is_empty());
            match &block {
                Block::Nodes => {
                    let v: Vec<&str> = nums().collect();
                    if v.len() < 4 {
                        return Err(err(ln, format!("node line needs id, x, y, z: {t:?}")));
                    }
                    let id: u64 = v[0]
                        .parse()
                        .map_err(|_| err(ln, format!("bad node id {:?}", v[0])))?;
                    let mut c = [0.0; 3];
                    for k in 0..3 {
                        c[k] = v[k + 1]
                            .parse()
                            .map_err(|_| err(ln, format!("bad coordinate {:?}", v[k + 1])))?;
                    }
                    node_index.insert(id, mesh.coords.len());
                    mesh.node_ids.push(id);
                    mesh.coords.push(c);
                }
                Block::Elements(true) => {
                    let v: Result<Vec<u64>, _> = nums().map(str::parse).collect();
                    let v = v.map_err(|_| err(ln, format!("bad element line {t:?}")))?;
                    if let Some(last) = raw.last_mut().filter(|(_, n)| n.len() < 10 && n.len() != 4)
                    {
                        // Continuation line of a C3D10.
                        last.1.extend(v);
                    } else {
                        raw.push((v[0], v[1..].to_vec()));
                    }
                }
                Block::Elset => {
                    let v: Result<Vec<u64>, _> = nums().map(str::parse).collect();
                    let v = v.map_err(|_| err(ln, format!("bad element set line {t:?}")))?;
                    elsets.last_mut().expect("elset opened").1.extend(v);
                }
                _ => {}
            }
        }
        let mut body_of: HashMap<u64, usize> = HashMap::new();
        for (name, ids) in elsets {
            let b = mesh.bodies.len();
            mesh.bodies.push(name);
            for id in ids {
                body_of.insert(id, b);
            }
        }
        for (id, nodes) in raw {
            let Some(&body) = body_of.get(&id) else {
                continue;
            };
            if nodes.len() != 4 && nodes.len() != 10 {
                return Err(err(0, format!("element {id} has {} nodes", nodes.len())));
            }
            let nodes: Option<Vec<usize>> =
                nodes.iter().map(|n| node_index.get(n).copied()).collect();
            let nodes =
                nodes.ok_or_else(|| err(0, format!("element {id} uses an undefined node")))?;
            mesh.elements.push(Tet { id, body, nodes });
        }
        if mesh.elements.is_empty() {
            return Err(err(0, "no tetrahedra in named element sets".into()));
        }
        Ok(mesh)
    }

    /// Node index in [`Mesh::coords`] by file node number.
    pub fn node_index(&self) -> HashMap<u64, usize> {
        self.node_ids
            .iter()
            .enumerate()
            .map(|(i, &id)| (id, i))
            .collect()
    }

    /// Index of a body by name.
    pub fn body(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b == name)
    }

    /// Index of a body the analysis needs, or the error naming it.
    pub fn require(&self, name: &str) -> Result<usize, crate::FeError> {
        self.body(name)
            .ok_or_else(|| crate::FeError::Results(format!("the mesh has no body {name}")))
    }

    /// Volume of element `e` from its corners.
    pub fn tet_volume(&self, e: &Tet) -> f64 {
        let p: Vec<[f64; 3]> = e.nodes[..4].iter().map(|&n| self.coords[n]).collect();
        dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0]))) / 6.0
    }

    /// Statistics and quality.
    pub fn stats(&self) -> MeshStats {
        let mut per = vec![0usize; self.bodies.len()];
        let (mut qmin, mut qsum, mut bad) = (f64::INFINITY, 0.0, 0usize);
        for e in &self.elements {
            per[e.body] += 1;
            let p: Vec<[f64; 3]> = e.nodes[..4].iter().map(|&n| self.coords[n]).collect();
            let v = self.tet_volume(e).abs();
            let mut l2 = 0.0;
            for i in 0..4 {
                for j in i + 1..4 {
                    let d = sub(p[i], p[j]);
                    l2 += dot(d, d);
                }
            }
            let q = 12.0 * (3.0 * v).powf(2.0 / 3.0) / l2;
            qmin = qmin.min(q);
            qsum += q;
            if q < 0.3 {
                bad += 1;
            }
        }
        let n = self.elements.len().max(1) as f64;
        let used: std::collections::HashSet<usize> = self
            .elements
            .iter()
            .flat_map(|e| e.nodes.iter().copied())
            .collect();
        MeshStats {
            nodes: used.len(),
            elements: self.elements.len(),
            dofs: 3 * used.len(),
            element_type: if self.elements[0].nodes.len() == 10 {
                "C3D10"
            } else {
                "C3D4"
            }
            .into(),
            elements_per_body: self.bodies.iter().cloned().zip(per).collect(),
            quality_min: qmin,
            quality_mean: qsum / n,
            quality_below_0_3: bad as f64 / n,
        }
    }

    /// The faces on the surface of each body (faces of exactly one element of the body).
    pub fn boundary_faces(&self) -> Vec<Vec<Face>> {
        let mut count: HashMap<(usize, [usize; 3]), (usize, Face)> = HashMap::new();
        for (ei, e) in self.elements.iter().enumerate() {
            for (fi, f) in TET_FACES.iter().enumerate() {
                let mut key = [e.nodes[f[0]], e.nodes[f[1]], e.nodes[f[2]]];
                key.sort_unstable();
                count
                    .entry((e.body, key))
                    .and_modify(|c| c.0 += 1)
                    .or_insert((
                        1,
                        Face {
                            element: ei,
                            face: fi,
                        },
                    ));
            }
        }
        let mut out = vec![Vec::new(); self.bodies.len()];
        for ((body, _), (c, f)) in count {
            if c == 1 {
                out[body].push(f);
            }
        }
        for v in &mut out {
            v.sort_by_key(|f| (f.element, f.face));
        }
        out
    }

    /// Corner coordinates of a face.
    pub fn face_corners(&self, f: Face) -> [[f64; 3]; 3] {
        let e = &self.elements[f.element];
        TET_FACES[f.face].map(|k| self.coords[e.nodes[k]])
    }

    /// All nodes of a face (3 corners, plus 3 mid-side nodes for C3D10).
    pub fn face_nodes(&self, f: Face) -> Vec<usize> {
        const MID: [[usize; 3]; 4] = [[4, 5, 6], [7, 8, 4], [8, 9, 5], [9, 7, 6]];
        let e = &self.elements[f.element];
        let mut v: Vec<usize> = TET_FACES[f.face].iter().map(|&k| e.nodes[k]).collect();
        if e.nodes.len() == 10 {
            v.extend(MID[f.face].iter().map(|&k| e.nodes[k]));
        }
        v
    }

    /// Nodes of each body (sorted, unique).
    pub fn body_nodes(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.bodies.len()];
        for e in &self.elements {
            out[e.body].extend(e.nodes.iter().copied());
        }
        for v in &mut out {
            v.sort_unstable();
            v.dedup();
        }
        out
    }

    /// Mass properties of each body (from the corner tetrahedra).
    pub fn body_properties(&self) -> Vec<BodyProperties> {
        let nb = self.bodies.len();
        let mut vol = vec![0.0; nb];
        let mut first = vec![[0.0; 3]; nb];
        let mut second = vec![[0.0; 3]; nb]; // integral x^2, y^2, xy-free
        for e in &self.elements {
            let v = self.tet_volume(e).abs();
            let p: Vec<[f64; 3]> = e.nodes[..4].iter().map(|&n| self.coords[n]).collect();
            vol[e.body] += v;
            for k in 0..3 {
                let s: f64 = p.iter().map(|q| q[k]).sum();
                let s2: f64 = p.iter().map(|q| q[k] * q[k]).sum();
                first[e.body][k] += v * s / 4.0;
                second[e.body][k] += v * (s2 + s * s) / 20.0;
            }
        }
        (0..nb)
            .map(|b| {
                let c = first[b].map(|f| f / vol[b]);
                let axis = second[b][0] + second[b][1];
                BodyProperties {
                    volume: vol[b],
                    centroid: c,
                    polar_about_axis: axis,
                    polar_about_centroid: axis - vol[b] * (c[0] * c[0] + c[1] * c[1]),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_triangle_in_each_region() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let d = |p| point_triangle_distance(p, a, b, c);
        assert!((d([0.2, 0.2, 0.5]) - 0.5).abs() < 1e-15); // face
        assert!((d([-1.0, -1.0, 0.0]) - 2f64.sqrt()).abs() < 1e-15); // vertex a
        assert!((d([0.5, -2.0, 0.0]) - 2.0).abs() < 1e-15); // edge ab
        assert!((d([1.0, 1.0, 0.0]) - 0.5f64.sqrt()).abs() < 1e-15); // edge bc
        assert!((d([2.0, 0.0, 0.0]) - 1.0).abs() < 1e-15); // vertex b
    }

    const TWO_TETS: &str = "*Heading\n x\n*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n*ELEMENT, type=C3D4, ELSET=Volume1\n1, 1, 2, 3, 4\n*ELEMENT, type=C3D4, ELSET=Volume2\n2, 2, 3, 4, 5\n*ELSET,ELSET=A\n1\n*ELSET,ELSET=B\n2\n";

    #[test]
    fn reads_gmsh_inp_with_named_bodies() {
        let m = Mesh::parse_inp(TWO_TETS).unwrap();
        assert_eq!(m.bodies, vec!["A", "B"]);
        assert_eq!(m.elements.len(), 2);
        assert!((m.tet_volume(&m.elements[0]) - 1.0 / 6.0).abs() < 1e-15);
        let faces = m.boundary_faces();
        assert_eq!(faces[0].len(), 4);
        let p = m.body_properties();
        // Unit corner tetrahedron: integral of x^2 = 1/60.
        assert!((p[0].polar_about_axis - 2.0 / 60.0).abs() < 1e-15);
        assert!((p[0].centroid[0] - 0.25).abs() < 1e-15);
        let s = m.stats();
        assert_eq!(s.dofs, 15);
        assert!(s.quality_min > 0.0 && s.quality_min <= 1.0);
    }

    #[test]
    fn bad_node_line_names_the_line() {
        let e = Mesh::parse_inp("*NODE\n1, 0, zero, 0\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("zero"), "{e}");
    }
}
