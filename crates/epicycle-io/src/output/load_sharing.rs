//! Load sharing as a table, JSON and CSV.

use epicycle_core::loadsharing::{LoadFactorDistribution, LoadSharing, PinError};
use serde_json::{json, Value};

use super::Provenance;

/// The inputs and results of one load-sharing run.
pub struct LoadSharingRun<'a> {
    /// Input torque on the sun, N m.
    pub torque: f64,
    /// The pin errors.
    pub errors: &'a [PinError],
    /// The loads.
    pub result: &'a LoadSharing,
    /// The Monte Carlo distribution, when asked.
    pub distribution: Option<&'a LoadFactorDistribution>,
}

/// The table of `epicycle load-sharing`.
pub fn load_sharing_table(p: &Provenance, r: &LoadSharingRun) -> String {
    let s = r.result;
    let mut o = p.table_title("quasi-static load sharing with pin position errors");
    o.push_str(&format!(
        "torque {} N m on the sun, balanced by the carrier; linear meshes (no contact loss), mean stiffness\n",
        r.torque
    ));
    let list: Vec<String> = r
        .errors
        .iter()
        .map(|e| {
            format!(
                "planet {}: tangential {:.1} um, radial {:.1} um",
                e.planet + 1,
                e.tangential * 1e6,
                e.radial * 1e6
            )
        })
        .collect();
    o.push_str(&format!(
        "pin errors: {}\n\n",
        if list.is_empty() {
            "none".into()
        } else {
            list.join("; ")
        }
    ));
    o.push_str(&format!(
        "{:>6}  {:>16}  {:>17}\n",
        "planet", "sun-planet (N)", "ring-planet (N)"
    ));
    for (i, (a, b)) in s.sun_planet.iter().zip(&s.ring_planet).enumerate() {
        o.push_str(&format!("{:>6}  {a:>16.2}  {b:>17.2}\n", i + 1));
    }
    o.push_str(&format!(
        "\nmesh load factor K_gamma (max / mean): sun-planet {:.4}, ring-planet {:.4}\n",
        s.k_gamma, s.k_gamma_ring
    ));
    if !s.contact_loss.is_empty() {
        o.push_str(&format!(
            "CONTACT LOSS: {} pulled into tension; real teeth separate there and this linear result does not hold\n",
            s.contact_loss.join(", ")
        ));
    }
    if let Some(d) = r.distribution {
        o.push_str(&format!(
            "\nMonte Carlo: {} samples (seed {}), each pin's centre uniformly in a circle of diameter {:.1} um:\n  K_gamma mean {:.4}, median {:.4}, 95 % {:.4}, 99 % {:.4}, max {:.4}; samples with contact loss: {}\n",
            d.samples, d.seed, d.tolerance * 1e6, d.mean, d.p50, d.p95, d.p99, d.max, d.contact_loss_samples
        ));
    }
    o
}

/// The JSON of `epicycle load-sharing --format json`.
pub fn load_sharing_json(p: &Provenance, r: &LoadSharingRun) -> Value {
    let s = r.result;
    p.document(json!({
        "torque_n_m": r.torque,
        "pin_errors_m": r.errors,
        "sun_planet_load_n": s.sun_planet,
        "ring_planet_load_n": s.ring_planet,
        "k_gamma": s.k_gamma,
        "k_gamma_ring": s.k_gamma_ring,
        "contact_loss": s.contact_loss,
        "monte_carlo": r.distribution.map(|d| json!({
            "tolerance_m": d.tolerance,
            "samples": d.samples,
            "seed": d.seed,
            "mean": d.mean,
            "p50": d.p50,
            "p95": d.p95,
            "p99": d.p99,
            "max": d.max,
            "contact_loss_samples": d.contact_loss_samples,
        })),
    }))
}

/// The CSV of `epicycle load-sharing --format csv`: one row per planet.
pub fn load_sharing_csv(p: &Provenance, r: &LoadSharingRun) -> String {
    let s = r.result;
    let mut o = p.csv_header("load sharing");
    o.push_str(&format!(
        "# torque {} N m; K_gamma {} (sun-planet), {} (ring-planet)\n",
        r.torque, s.k_gamma, s.k_gamma_ring
    ));
    o.push_str("planet,sun_planet_load_n,ring_planet_load_n\n");
    for (i, (a, b)) in s.sun_planet.iter().zip(&s.ring_planet).enumerate() {
        o.push_str(&format!("{},{a},{b}\n", i + 1));
    }
    o
}
