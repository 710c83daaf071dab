//! Structured mutation of the example study files: every value of every key (inside the
//! `[[vary]]` tables and their inline tables too) set to 0, -1, NaN, +-inf, +-1e308, a wrong
//! unit, a word, a boolean, an empty list or removed; and random byte strings. Each case
//! must give either the located errors of a study that breaks a rule (an error whose
//! path belongs to the mutated key) or a study whose first variants compute to rows that
//! are ok with finite outputs or failed with a message: never a panic, never a case over
//! its time limit.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use epicycle_sweep::{analyses::Out, Study, SweepError};
use toml::{Table, Value};

const CASE_LIMIT: Duration = Duration::from_secs(10);

fn studies() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies")
}

/// Every leaf of a TOML tree with its path in the study's error notation.
fn leaves(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, p, out);
            }
        }
        Value::Array(a) if a.iter().all(Value::is_table) && !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{path}[{i}]"), out);
            }
        }
        _ => out.push(path),
    }
}

/// The value at `path` replaced by `new` (removed when `None`).
fn mutate(t: &Table, path: &str, new: Option<Value>) -> Table {
    let mut root = Value::Table(t.clone());
    let parts: Vec<&str> = path.split('.').collect();
    let mut here = &mut root;
    for (j, part) in parts.iter().enumerate() {
        let (key, index) = match part.find('[') {
            Some(i) => (
                &part[..i],
                Some(part[i + 1..part.len() - 1].parse::<usize>().unwrap()),
            ),
            None => (*part, None),
        };
        let last = j + 1 == parts.len();
        let table = here.as_table_mut().unwrap();
        if last && index.is_none() {
            match &new {
                Some(v) => {
                    table.insert(key.into(), v.clone());
                }
                None => {
                    table.remove(key);
                }
            }
            break;
        }
        here = table.get_mut(key).unwrap();
        if let Some(i) = index {
            here = &mut here.as_array_mut().unwrap()[i];
        }
    }
    root.as_table().unwrap().clone()
}

fn values() -> Vec<Option<Value>> {
    vec![
        Some(Value::Integer(0)),
        Some(Value::Integer(-1)),
        Some(Value::Float(f64::NAN)),
        Some(Value::Float(f64::INFINITY)),
        Some(Value::Float(f64::NEG_INFINITY)),
        Some(Value::Float(1e308)),
        Some(Value::Float(-1e308)),
        Some(Value::String("1500 furlong".into())),
        Some(Value::String("abc".into())),
        Some(Value::Boolean(true)),
        Some(Value::Array(vec![])),
        None,
    ]
}

/// Whether an error path belongs to the mutated key: one is a prefix of the other, or
/// they share the parameter (`vary[i]`) or the top-level key.
fn related(error: &str, mutated: &str) -> bool {
    let head = |p: &str| -> String {
        let first = p.split('.').next().unwrap_or("");
        first.to_string()
    };
    error.starts_with(mutated) || mutated.starts_with(error) || head(error) == head(mutated)
}

/// One case: `Ok(())` or why it broke.
fn check(text: &str, dir: &Path, mutated: &str) -> Result<(), String> {
    let started = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        match Study::from_str_in(text, "fuzz.toml", Some(dir)) {
            Err(SweepError::Invalid { errors, .. }) => {
                if errors.is_empty() || errors.iter().any(|e| e.rule.is_empty()) {
                    return Err(format!("an empty error list or rule: {errors:?}"));
                }
                if !mutated.is_empty() && !errors.iter().any(|e| related(&e.path, mutated)) {
                    return Err(format!(
                        "no error names {mutated}: {:?}",
                        errors.iter().map(|e| &e.path).collect::<Vec<_>>()
                    ));
                }
                Ok(())
            }
            Err(SweepError::Syntax { .. }) => Ok(()),
            Err(other) => Err(format!("unexpected error {other}")),
            Ok(study) => {
                let n = study.variants().min(3);
                let tmp = tempfile::tempdir().unwrap();
                std::fs::create_dir_all(tmp.path().join(epicycle_sweep::SIGNALS)).unwrap();
                for r in epicycle_sweep::rows(&study, 0..n, Some(tmp.path()), &|_| {}) {
                    match &r.outputs {
                        Ok(out) => {
                            let finite = out.iter().all(|o| match o {
                                Out::Float(x) => x.is_finite(),
                                Out::FloatList(v) => v.iter().all(|x| x.is_finite()),
                                _ => true,
                            });
                            if !finite {
                                return Err(format!("variant {}: a non-finite output", r.variant));
                            }
                        }
                        Err(e) if e.trim().is_empty() => {
                            return Err(format!("variant {}: an empty error", r.variant))
                        }
                        Err(_) => {}
                    }
                }
                Ok(())
            }
        }
    }));
    let took = started.elapsed();
    match result {
        Err(_) => Err("panicked".into()),
        Ok(_) if took > CASE_LIMIT => Err(format!("took {took:?}")),
        Ok(r) => r,
    }
}

#[test]
fn no_mutation_of_an_example_study_breaks_the_sweep() {
    let dir = studies();
    let mut broken = Vec::new();
    let mut cases = 0;
    for name in ["tolerance.toml", "fault_dataset.toml"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let table: Table = text.parse().unwrap();
        let mut paths = Vec::new();
        leaves(&Value::Table(table.clone()), String::new(), &mut paths);
        assert!(paths.len() > 20, "{name}: {} leaves", paths.len());
        for path in &paths {
            for v in values() {
                let shown = format!("{v:?}");
                let t = mutate(&table, path, v);
                let text = toml::to_string(&t).unwrap();
                cases += 1;
                if let Err(why) = check(&text, &dir, path) {
                    broken.push(format!("{name}: {path} = {shown}: {why}"));
                }
            }
        }
    }
    // Random byte strings and random TOML-looking text.
    let mut state: u64 = 0x5eed;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as u32
    };
    let alphabet = b"[]{}=\".,_-+0123456789eE abcdefghijklmnopqrstuvwxyz\n#";
    for _ in 0..300 {
        let len = (next() % 200) as usize;
        let text: String = (0..len)
            .map(|_| alphabet[(next() as usize) % alphabet.len()] as char)
            .collect();
        cases += 1;
        if let Err(why) = check(&text, &dir, "") {
            broken.push(format!("random {text:?}: {why}"));
        }
    }
    eprintln!("{cases} study cases, {} broken", broken.len());
    assert!(
        broken.is_empty(),
        "{} of {cases} cases broke:\n{}",
        broken.len(),
        broken.join("\n")
    );
}
