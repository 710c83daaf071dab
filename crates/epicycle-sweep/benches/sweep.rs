//! `epicycle sweep` throughput: 100,000 modal analyses of the paper's gearbox (the sun-planet
//! mesh stiffness drawn uniformly from 4e8 to 6e8 N/m), through the whole study (the study
//! file read, each variant's gearbox built from the base file's tree with the field set and
//! validated, the modal analysis, the Parquet files written), beside two references
//! measured in the same run on the same variants:
//!
//! - the rows without the Parquet files ([`epicycle_sweep::rows`]): what the files cost;
//! - a hand-written loop over the library, in parallel with rayon: the base gearbox loaded
//!   once, the stiffness set in the struct, `modal::analyse` per variant. This is the
//!   floor of the modal work itself; the ratio is what the study's bookkeeping (its
//!   located errors, its provenance and its restartable files) costs over it.
//!
//! The target (issue 17): the whole study in under 10 s on this 2-core machine. The
//! natural frequencies of the sweep and of the loop are checked equal (exit 1 otherwise).
//!
//! Run with `cargo bench -p epicycle-sweep --bench sweep`.

use std::time::Instant;

use epicycle_core::{modal, Model};
use rayon::prelude::*;

const VARIANTS: u64 = 100_000;
const TARGET_SECONDS: f64 = 10.0;

fn main() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let study_path = dir.path().join("study.toml");
    std::fs::write(
        &study_path,
        format!(
            "schema_version = 1\nname = \"100k modal analyses\"\nexample = \"paper\"\nseed = 1\nsamples = {VARIANTS}\n\
             rows_per_file = 10000\n[[vary]]\nfield = \"mesh.sun_planet\"\nuniform = {{ low = \"4e8 N/m\", high = \"6e8 N/m\" }}\n\
             [analyses]\nmodes = true\n"
        ),
    )
    .expect("write the study");

    // The whole study, as `epicycle sweep` runs it.
    let t0 = Instant::now();
    let study = epicycle_sweep::Study::load(&study_path).expect("the study loads");
    let out = dir.path().join("out");
    let summary = epicycle_sweep::run(&study, &out, false, &|_, _| {}).expect("the study runs");
    let sweep_s = t0.elapsed().as_secs_f64();
    assert_eq!(summary.computed, VARIANTS);
    assert_eq!(summary.failed, 0, "every variant must succeed");

    // The rows alone.
    let t0 = Instant::now();
    let rows = epicycle_sweep::rows(&study, 0..VARIANTS, None, &|_| {});
    let rows_s = t0.elapsed().as_secs_f64();

    // The hand-written library loop.
    let base = epicycle_io::examples::default_gearbox();
    let t0 = Instant::now();
    let direct: Vec<Vec<f64>> = (0..VARIANTS)
        .into_par_iter()
        .map(|v| {
            let epicycle_sweep::variant::Cell::Number(k) = &rows[v as usize].cells[0] else {
                unreachable!("a number")
            };
            let mut g = base.gearbox.clone();
            g.sun_planet_mesh = epicycle_core::gearbox::MeshStiffness::direct(*k);
            let m = modal::analyse(&Model::new(&g, base.settings.model)).expect("modes");
            m.groups
                .iter()
                .map(|gr| gr.frequency_hz)
                .filter(|&f| f > 0.0)
                .collect()
        })
        .collect();
    let direct_s = t0.elapsed().as_secs_f64();

    // The same frequencies both ways.
    let mut worst = 0.0f64;
    for (r, d) in rows.iter().zip(&direct) {
        let Ok(out) = &r.outputs else {
            panic!("a failed row")
        };
        let epicycle_sweep::analyses::Out::FloatList(f) = &out[0] else {
            panic!("a list")
        };
        if f.len() != d.len() {
            eprintln!(
                "variant {}: {} frequencies against {}",
                r.variant,
                f.len(),
                d.len()
            );
            std::process::exit(1);
        }
        for (a, b) in f.iter().zip(d) {
            worst = worst.max((a - b).abs() / b);
        }
    }
    if worst > 1e-12 {
        eprintln!("the sweep's frequencies differ from the loop's by {worst:e} (relative)");
        std::process::exit(1);
    }

    println!(
        "epicycle sweep, {VARIANTS} modal analyses of the paper's gearbox ({} threads):",
        rayon::current_num_threads()
    );
    println!("  whole study (read, build, validate, analyse, write {} Parquet files): {sweep_s:.2} s ({:.1} us per variant)", summary.files, 1e6 * sweep_s / VARIANTS as f64);
    println!("  rows without the files:                                       {rows_s:.2} s");
    println!("  hand-written library loop (struct edited, modal::analyse):    {direct_s:.2} s");
    println!(
        "  study / loop: {:.2}x; files: {:.0} % of the study",
        sweep_s / direct_s,
        100.0 * (sweep_s - rows_s).max(0.0) / sweep_s
    );
    println!("  frequencies equal to {worst:.1e}");
    println!(
        "  target: the whole study under {TARGET_SECONDS} s: {}",
        if sweep_s < TARGET_SECONDS {
            "met"
        } else {
            "NOT met"
        }
    );
}
