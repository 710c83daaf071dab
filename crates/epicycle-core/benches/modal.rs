//! Modal analysis throughput, beside `scipy.linalg.eigh(K, M)` measured in the same run.
//!
//! Cases: the paper's 11-DOF model (three planets, Table 1 values) and Lin & Parker's
//! (1999) 24-DOF planar model with five planets. For each case it times
//!
//! - the generalized eigen solve a user gets, [`modal::model_eigh`]: from the assembled K
//!   and M and the model's coordinate layout to every eigenvalue (ascending) and the
//!   M-orthonormal eigenvectors in the model's coordinates (what `scipy.linalg.eigh(K, M)`
//!   does). It detects the planet-symmetry layout, verifies it on K and M, solves the
//!   harmonic blocks and maps the vectors back, every call; this is the gated measure;
//! - the dense [`modal::generalized_eigh`] (faer Cholesky + symmetric eigen) on the same
//!   matrices, for information, and
//! - the full [`modal::analyse_with`] (classification, energy shares, participation), for
//!   information,
//!
//! then writes K and M to a temporary JSON file, runs `benches/modal_scipy.py` on it, checks
//! that scipy's eigenvalues agree with ours and prints solves per second and the ratio
//! against the target of 10x scipy's throughput.
//!
//! Run with `cargo bench -p epicycle-core --bench modal`. Without python3, numpy or scipy
//! the Rust numbers are still printed (exit 0); an eigenvalue mismatch exits with 1.
//!
//! Timing: each measurement is calibrated to batches of about 20 ms; the best of fifteen
//! batches is reported (the Python side does the same). The Rust solves are measured
//! before and again after the scipy run and the better of the two rounds is kept, so that
//! a slow spell of a shared machine during one side's turn does not decide the ratio by
//! itself.

mod common;
// The gearboxes of the core's integration tests: the paper's Table 1 (2 + 3 * 3 = 11 DOF)
// and Lin & Parker (1999) with five planets (3 * (5 + 3) = 24 DOF, the gear set of
// `examples/lin_parker_1999_n5.toml`).
#[path = "../tests/common.rs"]
mod gearboxes;

use common::*;
use std::hint::black_box;

use epicycle_core::modal::{self, ModalOptions};
use epicycle_core::model::{Matrices, Model};
use serde_json::{json, Value};

/// Target: Rust solves per second over scipy's.
const TARGET_RATIO: f64 = 10.0;
/// Relative agreement required between our eigenvalues and scipy's.
const EIGENVALUE_TOLERANCE: f64 = 1e-9;
const BATCH_SECONDS: f64 = 0.02;
const BATCHES: usize = 15;

struct Case {
    name: &'static str,
    model: Model,
    matrices: Matrices,
    eigenvalues: Vec<f64>,
    solve_s: f64,
    dense_s: f64,
    analysis_s: f64,
}

/// Seconds per [`modal::model_eigh`] call.
fn time_solve(model: &Model, matrices: &Matrices) -> f64 {
    let (k, m) = (matrices.stiffness.as_ref(), matrices.mass.as_ref());
    seconds_per_call(BATCH_SECONDS, BATCHES, || {
        black_box(modal::model_eigh(black_box(model), black_box(k), black_box(m)).unwrap());
    })
}

fn run_case(name: &'static str, gearbox: gearboxes::Case) -> Case {
    gearbox
        .a
        .validate(&gearbox)
        .expect("bench gearbox is valid");
    let model = gearbox.model();
    let matrices = model.matrices();
    let (k, m) = (matrices.stiffness.as_ref(), matrices.mass.as_ref());
    let eigenvalues = modal::model_eigh(&model, k, m).expect("eigen solve").values;
    let solve_s = time_solve(&model, &matrices);
    let dense_s = seconds_per_call(BATCH_SECONDS, BATCHES, || {
        black_box(modal::generalized_eigh(black_box(k), black_box(m)).unwrap());
    });
    let options = ModalOptions::default();
    let analysis_s = seconds_per_call(BATCH_SECONDS, BATCHES, || {
        black_box(modal::analyse_with(black_box(&model), black_box(&matrices), options).unwrap());
    });
    Case {
        name,
        model,
        matrices,
        eigenvalues,
        solve_s,
        dense_s,
        analysis_s,
    }
}

fn to_rows(a: faer::MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect())
        .collect()
}

/// Runs the scipy script; `Err` explains why there are no scipy numbers.
fn run_scipy(cases: &[Case]) -> Result<Value, String> {
    let input = json!({
        "cases": cases.iter().map(|c| json!({
            "name": c.name,
            "dof": c.model.dof(),
            "stiffness": to_rows(c.matrices.stiffness.as_ref()),
            "mass": to_rows(c.matrices.mass.as_ref()),
        })).collect::<Vec<_>>(),
    });
    run_python("modal_scipy.py", &input)
}

/// Largest eigenvalue discrepancy: relative for elastic modes, relative to the largest
/// eigenvalue for rigid-body modes (whose computed eigenvalues are rounding noise).
fn eigenvalue_error(ours: &[f64], theirs: &[f64]) -> f64 {
    let lambda_max = ours.iter().cloned().fold(0.0, f64::max);
    let rigid = ModalOptions::default().rigid_tolerance * lambda_max;
    ours.iter()
        .zip(theirs)
        .map(|(a, b)| (a - b).abs() / if a.abs() > rigid { a.abs() } else { lambda_max })
        .fold(0.0, f64::max)
}

fn per_s(s: f64) -> f64 {
    1.0 / s
}

fn main() {
    let mut cases = vec![
        run_case("paper (3 planets)", gearboxes::paper()),
        run_case("planar, Lin & Parker N = 5", gearboxes::lin_parker(5)),
    ];
    for c in &cases {
        let hz: Vec<String> = c
            .eigenvalues
            .iter()
            .map(|&l| format!("{:.1}", l.max(0.0).sqrt() / std::f64::consts::TAU))
            .collect();
        println!(
            "{} ({} DOF) frequencies, Hz: {}",
            c.name,
            c.model.dof(),
            hz.join(", ")
        );
    }
    println!();

    let scipy = run_scipy(&cases);
    // The second round of the Rust solves (see the module docs).
    for c in cases.iter_mut() {
        c.solve_s = c.solve_s.min(time_solve(&c.model, &c.matrices));
    }
    let mut mismatch = false;
    let mut scipy_times: Vec<Option<f64>> = vec![None; cases.len()];
    match &scipy {
        Ok(v) => {
            println!(
                "python {}, numpy {}, scipy {}",
                v["python"].as_str().unwrap_or("?"),
                v["numpy"].as_str().unwrap_or("?"),
                v["scipy"].as_str().unwrap_or("?")
            );
            for lib in v["blas"].as_array().into_iter().flatten() {
                println!("  BLAS: {lib}");
            }
            println!("  env: {}", v["env"]);
            for (i, c) in cases.iter().enumerate() {
                let Some(sc) = v["cases"].get(i) else {
                    continue;
                };
                let theirs: Vec<f64> = sc["eigenvalues"]
                    .as_array()
                    .map(|a| a.iter().filter_map(Value::as_f64).collect())
                    .unwrap_or_default();
                let ok_len = theirs.len() == c.eigenvalues.len();
                let err = if ok_len {
                    eigenvalue_error(&c.eigenvalues, &theirs)
                } else {
                    f64::INFINITY
                };
                let ok = err <= EIGENVALUE_TOLERANCE;
                mismatch |= !ok;
                println!(
                    "  {}: eigenvalues vs scipy, max relative difference {err:.1e} ({})",
                    c.name,
                    if ok { "agree" } else { "MISMATCH" }
                );
                scipy_times[i] = sc["seconds_per_solve"].as_f64();
            }
        }
        Err(e) => {
            println!("scipy reference NOT measured: {e}");
            println!(
                "(install python3 with numpy and scipy for the comparison; Rust numbers follow)"
            );
        }
    }
    println!();

    println!(
        "{:<28} {:>4}  {:<14} {:>9} {:>10}  {:>9} {:>10}  {:>7}  target {TARGET_RATIO}x",
        "case", "DOF", "measure", "Rust us", "Rust /s", "scipy us", "scipy /s", "ratio"
    );
    for (c, sc) in cases.iter().zip(&scipy_times) {
        for (measure, s, gated) in [
            ("eigen solve", c.solve_s, true),
            ("dense solve", c.dense_s, false),
            ("full analysis", c.analysis_s, false),
        ] {
            let (sc_us, sc_rate, ratio, verdict) = match sc {
                Some(t) => {
                    let ratio = t / s;
                    let verdict = match (gated, ratio >= TARGET_RATIO) {
                        (true, true) => "met",
                        (true, false) => "NOT met",
                        (false, _) => "(info)",
                    };
                    (
                        format!("{:.2}", t * 1e6),
                        format!("{:.0}", per_s(*t)),
                        format!("{ratio:.2}x"),
                        verdict,
                    )
                }
                None => ("-".into(), "-".into(), "-".into(), "-"),
            };
            println!(
                "{:<28} {:>4}  {:<14} {:>9.2} {:>10.0}  {:>9} {:>10}  {:>7}  {verdict}",
                c.name,
                c.model.dof(),
                measure,
                s * 1e6,
                per_s(s),
                sc_us,
                sc_rate,
                ratio
            );
        }
    }
    println!();
    println!(
        "(best of {BATCHES} batches of ~{:.0} ms; ratio = Rust solves/s over scipy solves/s)",
        BATCH_SECONDS * 1e3
    );
    if mismatch {
        eprintln!("error: eigenvalues disagree with scipy beyond {EIGENVALUE_TOLERANCE:e}");
        std::process::exit(1);
    }
}
