//! Parameters, their values at each variant, and the variant's gearbox: the base file's
//! TOML tree with the varied fields set.

use std::path::Path;

use epicycle_core::simulate::rng::Rng;
use epicycle_core::FieldError;
use epicycle_io::units::{Dim, Kind};
use toml::{Table, Value};

/// A list of values.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Numbers, SI.
    Numbers(Vec<f64>),
    /// Whole numbers (tooth counts, planet counts), as written.
    Integers(Vec<i64>),
    /// Words (`model = "planar"`).
    Text(Vec<String>),
    /// Booleans.
    Flags(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Numbers(v) => v.len(),
            Values::Integers(v) => v.len(),
            Values::Text(v) => v.len(),
            Values::Flags(v) => v.len(),
        }
    }
}

/// A distribution of a Monte Carlo parameter (SI values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal, truncated to `[low, high]` (infinite ends: not truncated).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
        /// Lower end of the truncation.
        low: f64,
        /// Upper end of the truncation.
        high: f64,
    },
}

/// How a parameter takes its values.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterKind {
    /// A list of values (a grid axis).
    Values(Values),
    /// `points` values from `from` to `to`, evenly spaced (geometrically when `log`).
    Grid {
        /// First value, SI.
        from: f64,
        /// Last value, SI.
        to: f64,
        /// Number of points.
        points: usize,
        /// Geometric spacing.
        log: bool,
    },
    /// Random draws.
    Random(Distribution),
}

/// One varied field.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Dotted path of the gearbox field (`mesh.sun_planet`, `planets.angles[1]`).
    pub field: String,
    /// The path's steps ([`parse_path`] of `field`), parsed once.
    pub steps: Vec<Step>,
    /// The unit of its column (`None`: a plain number or a word).
    pub unit: Option<String>,
    /// SI value of one `unit`.
    pub unit_factor: f64,
    /// Its values.
    pub kind: ParameterKind,
    /// Its place in the study file's `[[vary]]` list (from 0).
    pub index: usize,
}

/// A parameter's value at one variant.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number, SI.
    Number(f64),
    /// A whole number.
    Integer(i64),
    /// A word.
    Text(String),
    /// A boolean.
    Flag(bool),
}

impl Parameter {
    /// The number of grid points along this parameter (`None` for a random one).
    pub fn grid_len(&self) -> Option<usize> {
        match &self.kind {
            ParameterKind::Values(v) => Some(v.len()),
            ParameterKind::Grid { points, .. } => Some(*points),
            ParameterKind::Random(_) => None,
        }
    }

    /// Whether it is drawn at random.
    pub fn is_random(&self) -> bool {
        matches!(self.kind, ParameterKind::Random(_))
    }

    /// The value at grid index `j` (a grid or list parameter).
    fn at(&self, j: usize) -> Cell {
        match &self.kind {
            ParameterKind::Values(Values::Numbers(v)) => Cell::Number(v[j]),
            ParameterKind::Values(Values::Integers(v)) => Cell::Integer(v[j]),
            ParameterKind::Values(Values::Text(v)) => Cell::Text(v[j].clone()),
            ParameterKind::Values(Values::Flags(v)) => Cell::Flag(v[j]),
            &ParameterKind::Grid {
                from,
                to,
                points,
                log,
            } => {
                let t = j as f64 / (points - 1) as f64;
                Cell::Number(if j + 1 == points {
                    to
                } else if log {
                    from * (to / from).powf(t)
                } else {
                    from + (to - from) * t
                })
            }
            ParameterKind::Random(_) => unreachable!("a random parameter has no grid index"),
        }
    }

    /// A value the study file's check loads the gearbox with: the first value of a list
    /// or grid, the middle of a uniform, the mean of a normal (within its truncation).
    pub fn representative(&self) -> Cell {
        match &self.kind {
            ParameterKind::Random(Distribution::Uniform { low, high }) => {
                Cell::Number(0.5 * (low + high))
            }
            ParameterKind::Random(Distribution::Normal {
                mean, low, high, ..
            }) => Cell::Number(mean.clamp(*low, *high)),
            _ => self.at(0),
        }
    }

    /// A draw (`rng` is this parameter's stream for this draw).
    fn draw(&self, rng: &mut Rng) -> Cell {
        match self.kind {
            ParameterKind::Random(Distribution::Uniform { low, high }) => {
                Cell::Number(low + (high - low) * rng.uniform())
            }
            ParameterKind::Random(Distribution::Normal {
                mean,
                std,
                low,
                high,
            }) => {
                // Rejection: the study file's check keeps at least
                // MIN_TRUNCATED_PROBABILITY of the distribution, so about 1000 normals
                // at most are expected; the bound is never reached in practice.
                for _ in 0..100_000_000u64 {
                    let x = mean + std * rng.gaussian();
                    if (low..=high).contains(&x) {
                        return Cell::Number(x);
                    }
                }
                Cell::Number(mean.clamp(low, high))
            }
            _ => unreachable!("only random parameters are drawn"),
        }
    }

    /// The value of the column: a number in the parameter's unit to 15 significant digits
    /// (so that `1500 rpm` reads 1500, not the 1500.0000000000002 of its round trip
    /// through rad/s), or as it is.
    pub fn column_value(&self, c: &Cell) -> Cell {
        match c {
            Cell::Number(x) => Cell::Number(round15(x / self.unit_factor)),
            other => other.clone(),
        }
    }
}

/// `x` to 15 significant digits.
fn round15(x: f64) -> f64 {
    format!("{x:.14e}").parse().unwrap_or(x)
}

/// The probability that a normal `(mean, std)` lies in `[low, high]`.
pub fn normal_probability(mean: f64, std: f64, low: f64, high: f64) -> f64 {
    let z = |x: f64| (x - mean) / (std * std::f64::consts::SQRT_2);
    0.5 * (libm::erfc(z(low)) - libm::erfc(z(high)))
}

/// The SI unit of a dimension, for a column's label: the unit of the gearbox file's kind
/// of that dimension, else the base units' powers.
pub fn si_unit(d: Dim) -> String {
    match Kind::of_dim(d) {
        Some(k) => k.si_unit().to_string(),
        None => [("kg", d.kg), ("m", d.m), ("s", d.s), ("rad", d.rad)]
            .iter()
            .filter(|(_, p)| *p != 0)
            .map(|(u, p)| {
                if *p == 1 {
                    u.to_string()
                } else {
                    format!("{u}^{p}")
                }
            })
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// One step of a field path: a key, or an index into an array.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// A table key.
    Key(String),
    /// An array index (from 0).
    Index(usize),
}

/// Splits a dotted field path (`planets.angles[1]`, `mesh_variation.damage.depth`).
///
/// # Errors
/// The rule it breaks, for messages.
pub fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    let rule = "a dotted path of gearbox keys, with [i] for an array entry (from 0): \"mesh.sun_planet\", \"planets.angles[1]\"";
    let mut steps = Vec::new();
    if path.is_empty() || path.len() > 200 {
        return Err(rule.into());
    }
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let ok = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if key.is_empty() || !key.chars().all(ok) {
            return Err(rule.into());
        }
        steps.push(Step::Key(key.into()));
        while !rest.is_empty() {
            let Some(end) = rest.find(']') else {
                return Err(rule.into());
            };
            let n: usize = rest[1..end].parse().map_err(|_| rule.to_string())?;
            steps.push(Step::Index(n));
            rest = &rest[end + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(rule.into());
            }
        }
    }
    Ok(steps)
}

/// Sets `cell` at `path` in `table`, creating the tables on the way (a field of a section
/// the base file leaves out, such as `mesh_variation.damage.depth`). A number replaces
/// a whole number of the base file by a whole number when it is whole.
///
/// # Errors
/// The rule, when the path runs through a value that is not a table or past an array's end.
pub fn set(table: &mut Table, path: &[Step], cell: &Cell) -> Result<(), String> {
    let mut root = Value::Table(std::mem::take(table));
    let result = set_in(&mut root, path, cell);
    if let Value::Table(t) = root {
        *table = t;
    }
    result
}

/// Keys of the gearbox file whose value is a list of words (written from one word).
const LIST_FIELDS: &[&str] = &["faults"];

fn set_in(root: &mut Value, path: &[Step], cell: &Cell) -> Result<(), String> {
    let (last, head) = path.split_last().ok_or("an empty path")?;
    let past = |n: usize, len: usize| format!("index {n} is past the end of an array of {len}");
    let mut here = root;
    for (i, step) in head.iter().enumerate() {
        here = match (step, here) {
            (Step::Key(k), Value::Table(t)) => {
                let next_is_index = matches!(path.get(i + 1), Some(Step::Index(_)));
                t.entry(k.clone()).or_insert_with(|| {
                    if next_is_index {
                        Value::Array(Vec::new())
                    } else {
                        Value::Table(Table::new())
                    }
                })
            }
            (Step::Index(n), Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*n).ok_or_else(|| past(*n, len))?
            }
            (Step::Key(k), _) => return Err(format!("'{k}' is under a value that is not a table")),
            (Step::Index(n), _) => {
                return Err(format!("[{n}] is under a value that is not an array"))
            }
        };
    }
    match (last, here) {
        (Step::Key(k), Value::Table(t)) => {
            let list = LIST_FIELDS.contains(&k.as_str());
            let v = toml_value(cell, t.get(k), list);
            t.insert(k.clone(), v);
        }
        (Step::Index(n), Value::Array(a)) => {
            let len = a.len();
            let slot = a.get_mut(*n).ok_or_else(|| past(*n, len))?;
            *slot = toml_value(cell, Some(slot), false);
        }
        (Step::Key(k), _) => return Err(format!("'{k}' is under a value that is not a table")),
        (Step::Index(n), _) => return Err(format!("[{n}] is under a value that is not an array")),
    }
    Ok(())
}

/// The TOML value of `cell` in place of `old`: a whole number stays whole, and a word in
/// place of a list (`simulation.faults`) is that list's one entry (`"none"`: the empty
/// list; several entries joined by `+`: `"sun-tooth:depth=0.3+bearing-outer:planet=1"`).
fn toml_value(cell: &Cell, old: Option<&Value>, list: bool) -> Value {
    match cell {
        Cell::Text(s) if list || matches!(old, Some(Value::Array(_))) => Value::Array(
            s.split('+')
                .map(str::trim)
                .filter(|e| !e.is_empty() && *e != "none")
                .map(|e| Value::String(e.to_string()))
                .collect(),
        ),
        Cell::Number(x)
            if matches!(old, Some(Value::Integer(_))) && x.fract() == 0.0 && x.abs() < 9e15 =>
        {
            Value::Integer(*x as i64)
        }
        Cell::Number(x) => Value::Float(*x),
        Cell::Integer(n) => Value::Integer(*n),
        Cell::Text(s) => Value::String(s.clone()),
        Cell::Flag(b) => Value::Boolean(*b),
    }
}

/// The values of every parameter at variant `v` of a study with `samples` draws per grid
/// point. Grid and list parameters follow the file's order, the last varying fastest;
/// draw `d = v mod samples` of every random parameter comes from the stream of
/// `(seed, d, parameter)`, so each grid point sees the same draws (common random numbers:
/// designs compared under the same tolerances).
pub fn cells(parameters: &[Parameter], seed: u64, samples: u64, v: u64) -> Vec<Cell> {
    let draw = v % samples;
    let mut g = v / samples;
    let mut grid_index = vec![0usize; parameters.len()];
    for (i, p) in parameters.iter().enumerate().rev() {
        if let Some(n) = p.grid_len() {
            grid_index[i] = (g % n as u64) as usize;
            g /= n as u64;
        }
    }
    parameters
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.is_random() {
                p.draw(&mut stream(seed, draw, i as u64))
            } else {
                p.at(grid_index[i])
            }
        })
        .collect()
}

/// The noise seed of variant `v` of a study with seed `seed`, for a simulation whose
/// gearbox gives none: every variant's noise differs, and depends on the two alone. It is
/// below 2^63, so that the row's signed 64-bit column holds it as it is.
pub fn noise_seed(seed: u64, v: u64) -> u64 {
    stream(seed, v, u64::MAX).next_u64() >> 1
}

/// The random stream of draw `draw` of parameter `k`: the seed, draw and parameter mixed
/// through SplitMix64's finaliser, so that neighbouring draws are unrelated.
fn stream(seed: u64, draw: u64, k: u64) -> Rng {
    let mut h = Rng::new(seed).next_u64();
    h = Rng::new(h ^ draw).next_u64();
    h = Rng::new(h ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15)).next_u64();
    Rng::new(h)
}

/// The study-file errors of parameter `i`: a field the gearbox file does not have, or a
/// representative value it refuses (every variant would fail alike).
pub fn check_field(i: usize, p: &Parameter, base: &Table, dir: Option<&Path>) -> Vec<FieldError> {
    let at = format!("vary[{i}].field");
    let mut t = base.clone();
    if let Err(rule) = set(&mut t, &p.steps, &p.representative()) {
        return vec![FieldError::new(at, format!("\"{}\"", p.field), rule)];
    }
    match epicycle_io::load_table_in(&t, "the base gearbox", dir) {
        Ok(_) => Vec::new(),
        Err(e) => {
            // Only the errors of this field (or of a section it created) are the study's;
            // a representative value may break a rule with another field, which is the
            // variants' business.
            let top = |path: &str| {
                p.field == path
                    || p.field.starts_with(&format!("{path}."))
                    || p.field.starts_with(&format!("{path}["))
            };
            e.field_errors()
                .iter()
                .filter(|f| top(&f.path))
                .map(|f| {
                    FieldError::new(
                        at.clone(),
                        format!("\"{}\"", p.field),
                        format!(
                            "with this field set to {}, the base gearbox breaks a rule at {} = {}: {}",
                            describe(p, &p.representative()),
                            f.path,
                            f.value,
                            f.rule
                        ),
                    )
                })
                .collect()
        }
    }
}

/// A value as messages show it, in the parameter's unit.
pub fn describe(p: &Parameter, c: &Cell) -> String {
    match (p.column_value(c), &p.unit) {
        (Cell::Number(x), Some(u)) => format!("{x} {u}"),
        (Cell::Number(x), None) => format!("{x}"),
        (Cell::Integer(n), _) => n.to_string(),
        (Cell::Text(s), _) => format!("\"{s}\""),
        (Cell::Flag(b), _) => b.to_string(),
    }
}
