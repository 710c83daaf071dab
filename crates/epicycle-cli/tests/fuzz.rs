//! A structured fuzz of everything a user can hand epicycle, run by `cargo test` with a
//! fixed seed so that every run tries the same cases.
//!
//! - **Files.** Every built-in example, enriched with every optional section, has each of
//!   its fields set in turn to 0, -1, NaN, ±inf, ±1e308, the smallest subnormal, a huge
//!   integer, a wrong unit, a number with an absurd exponent, a wrong type (string, bool,
//!   array, table) or removed; then random combinations of two to four such mutations, and
//!   random byte strings. A third copy of each example also has a damaged tooth, whose
//!   own keys and faults are mutated (see [`DAMAGE`]). Each case is loaded and, when it
//!   loads, run through every analysis the commands run (matrices, modes, equations, mesh
//!   stiffness, resonances, frequencies and Campbell data, a small stability map, a short
//!   simulation), in process. The time per analysis is printed at the end.
//! - **Flags.** Every command of the binary with each of its flags set to hostile values.
//!
//! Every case must end in one of two ways: an accepted result whose every number is finite,
//! or an input error that names the field or flag (exit 2). An analysis may also refuse as
//! ill-conditioned (exit 1) when valid-looking numbers cannot be resolved in double
//! precision, or a simulation fail naming its cause (a response beyond the linear model);
//! such refusals must say so and are counted. A panic, a case over its time
//! limit, a non-finite number or an error without a field fails the test, listing the
//! cases.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use epicycle_core::simulate::{self, Damping, SimulationSettings, SpeedProfile};
use epicycle_core::{finite, frequencies, modal, perturbation, stability, AnalysisError, Model};
use epicycle_io::{examples, LoadError, Loaded};
use toml::{Table, Value};

/// The seed of every random choice: fixed, so every run tries the same cases.
const SEED: u64 = 0x5eed_e91c_c1e5;

/// A case that takes longer than this (in the unoptimised test build) is a failure: a hang
/// or a runaway computation, not a slow machine.
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// splitmix64: a few lines of a well-known generator, so the cases need no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Optional sections added to every example so that their fields are mutated too; the
/// simulation is short so that a case stays fast.
const ENRICHMENT: &str = r#"
[operating]
speed = "1500 rpm"

[mesh_variation]
waveform = "rectangular"
eps = 0.05
harmonics = 3
phasing = "parker-lin"
sun_ring_phase = 0.25
addendum = 1.0
dedendum = 1.25

[planets.bearing]
rollers = 10
roller_diameter = "6 mm"
pitch_diameter = "30 mm"
contact_angle = "0 deg"

[simulation]
duration = "0.02 s"
sample_rate = "10 kHz"
torque = "100 N m"
faults = ["bearing-outer:planet=1,force=500N"]
snr_db = 20
seed = 7
damping = "modal"
sensor_angle = "10 deg"
sensor_window = "hann"
sensor_width = "40 deg"
housing = [{ frequency = "3 kHz", damping = 0.03, mass = "4 kg" }]
contact = true
backlash = "50 um"
transmission_error = ["1 um", "0.3 um"]

[perturbation]
zeroth_order = "equal-energy"
threshold = 0.8
grid_points = 100
"#;

/// A damaged tooth, added on top of [`ENRICHMENT`]: its base period is the damaged gear's
/// tooth count, which makes every analysis of the case several times slower, so only the
/// damage's own keys and the faults are mutated with it (every other key is mutated in the
/// healthy enriched case), with one mesh harmonic (`harmonics x teeth` base harmonics all
/// the same: the damage's own lines are every base harmonic but the teeth's multiples).
const DAMAGE: &str = r#"
[mesh_variation]
harmonics = 1

[mesh_variation.damage]
gear = "sun"
depth = 0.3
extent = 1.0

[simulation]
faults = ["sun-tooth:depth=0.3", "bearing-outer:planet=1,force=500N"]
"#;

/// The keys mutated in the damaged cases.
fn damage_key(path: &str) -> bool {
    path.starts_with("mesh_variation.damage") || path.starts_with("simulation.faults")
}

/// The base cases: each example as shipped, enriched with every optional section, and
/// enriched with a damaged tooth too (`true`: only [`damage_key`]s are mutated).
fn bases() -> Vec<(String, String, bool)> {
    let mut out = Vec::new();
    for e in &examples::EXAMPLES {
        out.push((e.name.to_string(), e.toml.to_string(), false));
        let mut table: Table = e.toml.parse().expect("examples are TOML");
        let extra: Table = ENRICHMENT.parse().expect("the enrichment is TOML");
        merge(&mut table, extra);
        out.push((
            format!("{}+all", e.name),
            toml::to_string(&table).unwrap(),
            false,
        ));
        let damage: Table = DAMAGE.parse().expect("the damage is TOML");
        merge(&mut table, damage);
        out.push((
            format!("{}+damage", e.name),
            toml::to_string(&table).unwrap(),
            true,
        ));
    }
    out
}

fn merge(into: &mut Table, from: Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(Value::Table(a)), Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// A path to a value inside a TOML document: table keys and array indices.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn leaves(v: &Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                leaves(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push(Step::Index(i));
                out.push(prefix.clone());
                leaves(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(root: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut v = root;
    for s in path {
        v = match (s, v) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

/// The mutations applied to a field. `None` removes it.
fn mutations(original: &Value) -> Vec<Option<Value>> {
    let unit = match original {
        Value::String(s) => s
            .trim_start_matches(|c: char| c.is_ascii_digit() || "+-.eE_".contains(c))
            .trim()
            .to_string(),
        _ => String::new(),
    };
    let with_unit = |n: &str| Value::String(format!("{n} {unit}").trim().to_string());
    vec![
        Some(Value::Integer(0)),
        Some(Value::Integer(-1)),
        Some(Value::Integer(i64::MAX)),
        Some(Value::Float(f64::NAN)),
        Some(Value::Float(f64::INFINITY)),
        Some(Value::Float(f64::NEG_INFINITY)),
        Some(Value::Float(1e308)),
        Some(Value::Float(-1e308)),
        Some(Value::Float(5e-324)),
        Some(with_unit("0")),
        Some(with_unit("-1")),
        Some(with_unit("1e308")),
        Some(with_unit("1e-308")),
        Some(with_unit("1e2147483647")),
        Some(with_unit("nan")),
        Some(Value::String("3 furlong".into())),
        Some(Value::String(String::new())),
        Some(Value::Boolean(true)),
        Some(Value::Array(Vec::new())),
        Some(Value::Table(Table::new())),
        None,
    ]
}

/// Applies one mutation at `path`; false when the path no longer exists.
fn apply(doc: &mut Value, path: &[Step], m: Option<Value>) -> bool {
    let Some((last, parent)) = path.split_last() else {
        return false;
    };
    let Some(p) = get_mut(doc, parent) else {
        return false;
    };
    match (last, p, m) {
        (Step::Key(k), Value::Table(t), None) => t.remove(k).is_some(),
        (Step::Key(k), Value::Table(t), Some(v)) => t.insert(k.clone(), v).is_some(),
        (Step::Index(i), Value::Array(a), None) if *i < a.len() => {
            a.remove(*i);
            true
        }
        (Step::Index(i), Value::Array(a), Some(v)) if *i < a.len() => {
            a[*i] = v;
            true
        }
        _ => false,
    }
}

fn render(path: &[Step]) -> String {
    let mut s = String::new();
    for p in path {
        match p {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Every file case: (label, text).
fn file_cases() -> Vec<(String, Vec<u8>)> {
    let mut rng = Rng(SEED);
    let mut out = Vec::new();
    let bases = bases();
    let mut docs = Vec::new();
    for (name, text, damaged) in &bases {
        let doc: Value = Value::Table(text.parse().unwrap());
        let mut paths = Vec::new();
        leaves(&doc, &mut Vec::new(), &mut paths);
        if *damaged {
            paths.retain(|p| damage_key(&render(p)));
        }
        out.push((name.clone(), text.clone().into_bytes()));
        for p in &paths {
            let original = get_mut(&mut doc.clone(), p).unwrap().clone();
            for (i, m) in mutations(&original).into_iter().enumerate() {
                let mut d = doc.clone();
                if apply(&mut d, p, m) {
                    out.push((
                        format!("{name}: {} mutation {i}", render(p)),
                        toml::to_string(&d).unwrap_or_default().into_bytes(),
                    ));
                }
            }
        }
        // Combinations are drawn from the healthy cases (see [`DAMAGE`]).
        if !*damaged {
            docs.push((name.clone(), doc, paths));
        }
    }
    // Combinations of two to four mutations.
    for c in 0..3000 {
        let (name, doc, paths) = &docs[rng.below(docs.len())];
        let mut d = doc.clone();
        let mut label = format!("{name}: combination {c}:");
        for _ in 0..2 + rng.below(3) {
            let p = &paths[rng.below(paths.len())];
            let Some(original) = get_mut(&mut d.clone(), p).cloned() else {
                continue;
            };
            let ms = mutations(&original);
            let i = rng.below(ms.len());
            if apply(&mut d, p, ms[i].clone()) {
                label.push_str(&format!(" {} mutation {i};", render(p)));
            }
        }
        out.push((label, toml::to_string(&d).unwrap_or_default().into_bytes()));
    }
    // Random bytes: pure noise, and an example with a stretch of it spliced in.
    for c in 0..1500 {
        let len = rng.below(600);
        let noise: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        if c % 2 == 0 {
            out.push((format!("random bytes {c}"), noise));
        } else {
            let (_, text, _) = &bases[rng.below(bases.len())];
            let mut bytes = text.clone().into_bytes();
            let at = rng.below(bytes.len());
            let cut = rng.below(20).min(bytes.len() - at);
            bytes.splice(at..at + cut, noise);
            out.push((format!("spliced bytes {c}"), bytes));
        }
    }
    out
}

/// How a case ended.
enum Outcome {
    /// Loaded and every analysis gave finite results (or refused with a named field).
    Accepted,
    /// Refused at load with a located error.
    Refused,
    /// An analysis said the numbers cannot be resolved (exit 1 with the cause).
    IllConditioned,
    /// Something the product must never do.
    Broken(String),
}

/// An analysis error is acceptable when it is an input error with fields or says that
/// the problem is ill-conditioned.
fn judge_analysis(what: &str, e: &AnalysisError) -> Result<bool, String> {
    match e {
        AnalysisError::Invalid(i)
            if !i.errors.is_empty() && i.errors.iter().all(|f| !f.path.is_empty()) =>
        {
            Ok(false)
        }
        AnalysisError::IllConditioned(m) if !m.is_empty() => Ok(true),
        AnalysisError::SimulationFailed { cause } if !cause.is_empty() => Ok(true),
        other => Err(format!(
            "{what}: an error that names no field and no cause: {other}"
        )),
    }
}

fn finite_or<T: serde::Serialize>(what: &str, value: &T) -> Result<(), String> {
    match finite::first_non_finite(value) {
        None => Ok(()),
        Some((path, v)) => Err(format!("{what}: {v} at {path}")),
    }
}

/// Runs every analysis a command runs on a loaded gearbox, in the order the commands
/// would; the first broken result ends the case.
/// Time spent per analysis over all cases, printed at the end (where the harness's time goes).
static TIMES: std::sync::Mutex<std::collections::BTreeMap<&'static str, Duration>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());

fn timed<T>(name: &'static str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    *TIMES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entry(name)
        .or_default() += t.elapsed();
    out
}

fn analyses(loaded: &Loaded) -> Result<bool, String> {
    let g = &loaded.gearbox;
    let a = &loaded.settings;
    let mut ill = false;
    let model = Model::new(g, a.model);
    match timed("matrices", || model.checked_matrices()) {
        Ok(m) => {
            for a in [&m.mass, &m.stiffness, &m.mesh_stiffness] {
                let entries: Vec<f64> = (0..a.ncols())
                    .flat_map(|j| (0..a.nrows()).map(move |i| a[(i, j)]))
                    .collect();
                finite_or("matrices", &entries)?;
            }
        }
        Err(e) => ill |= judge_analysis("matrices", &e)?,
    }
    match timed("modes", || modal::analyse(&model)) {
        Ok(m) => finite_or("modes", &m)?,
        Err(e) => ill |= judge_analysis("modes", &e)?,
    }
    finite_or(
        "equations",
        &timed("equations", || {
            epicycle_core::model::equations::derive(&model)
        }),
    )?;
    finite_or(
        "stiffness",
        &timed("stiffness", || a.mesh_variation.revolution(g, a.speed, 20)),
    )?;
    let resonances = match timed("resonances", || perturbation::analyse(g, a)) {
        Ok(r) => {
            finite_or("resonances", &r)?;
            Some(r)
        }
        Err(e) => {
            ill |= judge_analysis("resonances", &e)?;
            None
        }
    };
    let rpm = a.speed.map_or(1500.0, |s| s.representative_rpm());
    if let Ok(c) = timed("frequencies", || {
        frequencies::characteristic(g, &a.mesh_variation.phasing, rpm, 5, 3)
    }) {
        finite_or("frequencies", &c)?;
    }
    if let Some(r) = &resonances {
        let targets = frequencies::campbell::targets_from_resonances(r);
        if let Ok(c) = timed("campbell", || {
            frequencies::campbell::campbell(g, a.speed, &targets, (0.0, 2.0 * rpm), 5)
        }) {
            finite_or("campbell", &c)?;
        }
    }
    match timed("stability", || {
        stability::stability_map(g, a, &[rpm, 2.0 * rpm], &[0.0, 0.1], &|_| {})
    }) {
        Ok(m) => finite_or("stability", &m)?,
        Err(e) => ill |= judge_analysis("stability", &e)?,
    }
    let file = &loaded.simulation;
    let settings = SimulationSettings {
        duration: file.duration.unwrap_or(0.02),
        sample_rate: file.sample_rate.unwrap_or(10_000.0),
        steps_per_sample: 1,
        speed: match file.run_up_rpm {
            Some((from_rpm, to_rpm)) => SpeedProfile::RunUp { from_rpm, to_rpm },
            None => SpeedProfile::Constant { sun_rpm: rpm },
        },
        input_torque: file.torque.unwrap_or(100.0),
        damping: if file.rayleigh == Some(true) {
            Damping::Rayleigh
        } else {
            Damping::Modal
        },
        faults: file.faults.clone(),
        snr_db: file.snr_db,
        seed: file.seed.unwrap_or(1),
        sensor_angle: file.sensor_angle.unwrap_or(0.0),
        sensor_width: file.sensor_width.unwrap_or(0.0),
        sensor_window: file.sensor_window.unwrap_or_default(),
        housing: file.housing_modes(g),
        ring_modes: file.ring_modes.clone(),
        extra_sensor_angles: file.extra_sensor_angles.clone(),
        keep_coordinates: false,
        contact: (file.contact == Some(true)).then_some(
            epicycle_core::response::nonlinear::Contact {
                backlash: file.backlash,
            },
        ),
        transmission_error: file.transmission_error.clone(),
        bearing_clearance: file.bearing_clearance,
    };
    match timed("simulate", || simulate::simulate(g, a, &settings, &|_| {})) {
        Ok(s) => finite_or("simulate", &s)?,
        Err(e) => ill |= judge_analysis("simulate", &e)?,
    }
    Ok(ill)
}

fn run_file_case(bytes: &[u8]) -> Outcome {
    let loaded = match std::str::from_utf8(bytes) {
        Ok(text) => epicycle_io::load_str(text, "case.toml"),
        // Not UTF-8: the file loader's path, through a real file.
        Err(_) => {
            let dir = std::env::temp_dir().join(format!("epicycle-fuzz-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join(format!("{:?}.toml", std::thread::current().id()));
            std::fs::write(&path, bytes).unwrap();
            epicycle_io::load_file(&path)
        }
    };
    match loaded {
        Err(LoadError::Invalid { invalid, .. }) => {
            if invalid.errors.is_empty() || invalid.errors.iter().any(|e| e.path.is_empty()) {
                Outcome::Broken(format!("a load error without a field: {invalid}"))
            } else {
                Outcome::Refused
            }
        }
        Err(e @ (LoadError::Syntax { .. } | LoadError::Io { .. })) => {
            if e.to_string().len() > 20 {
                Outcome::Refused
            } else {
                Outcome::Broken(format!("an unclear load error: {e}"))
            }
        }
        Ok(l) => match analyses(&l) {
            Ok(false) => Outcome::Accepted,
            Ok(true) => Outcome::IllConditioned,
            Err(e) => Outcome::Broken(e),
        },
    }
}

/// Runs `cases` on two worker threads, each case under a panic guard and the time limit.
fn run_all<C: Send + Sync + 'static>(
    cases: Vec<(String, C)>,
    run: fn(&C) -> Outcome,
) -> (usize, usize, usize, Vec<String>) {
    let cases = std::sync::Arc::new(cases);
    let (tx, rx) = mpsc::channel::<(usize, Outcome, Duration)>();
    let next = std::sync::Arc::new(AtomicUsize::new(0));
    // The case each worker is on, for the report of a hang.
    let current = std::sync::Arc::new([AtomicUsize::new(usize::MAX), AtomicUsize::new(usize::MAX)]);
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for worker in 0..2 {
        let (cases, tx, next, current) = (cases.clone(), tx.clone(), next.clone(), current.clone());
        std::thread::spawn(move || loop {
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some((_, c)) = cases.get(i) else { break };
            current[worker].store(i, Ordering::SeqCst);
            let t = Instant::now();
            let outcome = match catch_unwind(AssertUnwindSafe(|| run(c))) {
                Ok(o) => o,
                Err(p) => Outcome::Broken(format!(
                    "panicked: {}",
                    p.downcast_ref::<String>()
                        .map(String::as_str)
                        .or_else(|| p.downcast_ref::<&str>().copied())
                        .unwrap_or("?")
                )),
            };
            if tx.send((i, outcome, t.elapsed())).is_err() {
                break;
            }
        });
    }
    drop(tx);
    let (mut accepted, mut refused, mut ill) = (0, 0, 0);
    let mut broken = Vec::new();
    let mut done = 0;
    while done < cases.len() {
        match rx.recv_timeout(CASE_LIMIT) {
            Ok((i, outcome, took)) => {
                done += 1;
                let label = &cases[i].0;
                if took > CASE_LIMIT {
                    broken.push(format!("{label}: took {took:?}"));
                }
                match outcome {
                    Outcome::Accepted => accepted += 1,
                    Outcome::Refused => refused += 1,
                    Outcome::IllConditioned => ill += 1,
                    Outcome::Broken(why) => broken.push(format!("{label}: {why}")),
                }
            }
            Err(_) => {
                let running: Vec<&str> = current
                    .iter()
                    .filter_map(|c| cases.get(c.load(Ordering::SeqCst)))
                    .map(|c| c.0.as_str())
                    .collect();
                broken.push(format!(
                    "no case finished within {CASE_LIMIT:?} after {done} of {}: a hang in {running:?}",
                    cases.len()
                ));
                break;
            }
        }
    }
    std::panic::set_hook(hook);
    (accepted, refused, ill, broken)
}

#[test]
fn no_gearbox_file_breaks_the_analyses() {
    let cases = file_cases();
    let n = cases.len();
    assert!(n >= 10_000, "only {n} file cases");
    let started = Instant::now();
    let (accepted, refused, ill, broken) = run_all(cases, |b: &Vec<u8>| run_file_case(b));
    eprintln!(
        "time per analysis: {:?}",
        TIMES.lock().unwrap_or_else(|e| e.into_inner())
    );
    eprintln!(
        "{n} file cases in {:.1?}: {accepted} accepted with finite results, {refused} refused with a located error, {ill} refused as ill-conditioned, {} broken",
        started.elapsed(),
        broken.len()
    );
    assert!(
        broken.is_empty(),
        "{} of {n} cases broke the product:\n{}",
        broken.len(),
        broken
            .iter()
            .take(60)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Hostile values for a flag.
const FLAG_VALUES: &[&str] = &[
    "0",
    "-1",
    "-1500rpm",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e2147483647",
    "abc",
    "",
    "1500 furlong",
    "18446744073709551616",
    "0..0",
    "-5..5",
    "1e308rpm..1e309rpm",
    "3x",
];

/// Every command with its flags that take a value, and the arguments that keep a run short.
fn commands() -> Vec<(&'static str, Vec<&'static str>, Vec<&'static str>)> {
    vec![
        (
            "modes",
            vec!["--format", "--model", "--example", "--carrier-speed"],
            vec![],
        ),
        ("check", vec!["--model", "--example"], vec![]),
        ("equations", vec!["--format", "--model"], vec![]),
        ("stiffness", vec!["--samples", "--format"], vec![]),
        ("resonances", vec!["--format"], vec![]),
        (
            "stability",
            vec!["--speed", "--eps", "--grid"],
            vec!["--grid", "4x3", "--quiet"],
        ),
        (
            "frequencies",
            vec!["--speed", "--range", "--harmonics", "--sidebands"],
            vec!["--speed", "1500rpm"],
        ),
        (
            "simulate",
            vec![
                "--duration",
                "--sample-rate",
                "--speed",
                "--run-up",
                "--torque",
                "--fault",
                "--snr",
                "--seed",
                "--steps-per-sample",
                "--sensor-angle",
                "--peaks",
            ],
            vec![
                "--duration",
                "0.02s",
                "--sample-rate",
                "10kHz",
                "--speed",
                "1500rpm",
                "--quiet",
            ],
        ),
        // With contact loss: the same short run with the teeth free to separate (and the
        // planets, given a clearance, free on their pins).
        (
            "simulate",
            vec![
                "--backlash",
                "--bearing-clearance",
                "--torque",
                "--speed",
                "--run-up",
                "--fault",
                "--transmission-error",
            ],
            vec![
                "--duration",
                "0.02s",
                "--sample-rate",
                "10kHz",
                "--speed",
                "1500rpm",
                "--contact",
                "--quiet",
            ],
        ),
        (
            "load-sharing",
            vec![
                "--torque",
                "--pin-error",
                "--runout",
                "--tooth-thickness",
                "--tolerance",
                "--runout-tolerance",
                "--thickness-tolerance",
                "--samples",
                "--seed",
            ],
            vec!["--samples", "50"],
        ),
        (
            "response",
            vec![
                "--speed",
                "--points",
                "--torque",
                "--harmonics",
                "--transmission-error",
            ],
            vec!["--points", "20", "--no-stability"],
        ),
        // The contact analysis's own lengths (backlash, planet-bearing clearance).
        (
            "response",
            vec!["--backlash", "--bearing-clearance"],
            vec!["--contact", "--speed", "190rpm..195rpm", "--no-stability"],
        ),
        ("example", vec![], vec![]),
    ]
}

#[test]
fn no_flag_value_breaks_a_command() {
    let out = common::temp_dir("fuzz", "flags");
    std::fs::create_dir_all(&out).unwrap();
    let mut broken = Vec::new();
    let mut runs = 0;
    for (command, flags, base) in commands() {
        for flag in &flags {
            for value in FLAG_VALUES {
                let mut args: Vec<String> = vec![command.to_string()];
                // The flag under test replaces the base's value of the same flag.
                let mut i = 0;
                while i < base.len() {
                    if base[i] == *flag {
                        i += 2;
                        continue;
                    }
                    args.push(base[i].to_string());
                    i += 1;
                }
                args.push(flag.to_string());
                args.push(value.to_string());
                if command == "simulate" {
                    args.push("-o".into());
                    args.push(out.join(format!("run{runs}")).display().to_string());
                }
                let refs: Vec<&str> = args.iter().map(String::as_str).collect();
                let t = Instant::now();
                let r = common::epicycle(&refs);
                runs += 1;
                let took = t.elapsed();
                let label = format!("epicycle {}", args.join(" "));
                let bad_token = r
                    .stdout
                    .split(|c: char| !(c.is_alphanumeric() || c == '-'))
                    .any(|t| matches!(t, "NaN" | "inf" | "-inf"));
                let verdict = match r.code {
                    _ if took > CASE_LIMIT => Some(format!("took {took:?}")),
                    _ if r.stderr.contains("panicked") => Some("panicked".into()),
                    Some(0) if bad_token => Some("a non-finite number in the output".into()),
                    Some(0) => None,
                    Some(2) => {
                        let flag_named = r.stderr.contains(flag.trim_start_matches('-'));
                        (!flag_named)
                            .then(|| format!("exit 2 without naming {flag}: {}", r.stderr.trim()))
                    }
                    Some(1) if r.stderr.contains("ill-conditioned") => None,
                    other => Some(format!("exit {other:?}: {}", r.stderr.trim())),
                };
                if let Some(why) = verdict {
                    broken.push(format!("{label}: {why}"));
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    eprintln!("{runs} flag cases, {} broken", broken.len());
    assert!(
        broken.is_empty(),
        "{} of {runs} flag cases broke a command:\n{}",
        broken.len(),
        broken.join("\n")
    );
}
