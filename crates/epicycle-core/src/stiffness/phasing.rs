//! What the planets' mesh phasing lets through: the mesh family a sensor on the ring
//! records ([`ring_mesh_family`], the planetary sideband rule of McFadden & Smith 1985) and
//! the mode families each mesh harmonic drives ([`mode_excitation`], Parker 2000). Both
//! rest on one planet sum: every planet's mesh varies alike but for its phase `gamma_i`
//! ([`Phasing::phase`]), and what reaches a sensor or a mode from planet `i` carries
//! `exp(-j (2 pi h gamma_i -+ k psi_i))` for a carrier harmonic or planet harmonic `k`.
//! The characteristic-frequency list ([`crate::frequencies`]) and the resonance analysis
//! state them.

use serde::Serialize;

use super::Phasing;
use crate::gearbox::Gearbox;

/// The planet sum below which a line of the ring-sensor mesh family counts as suppressed
/// (cancelled to rounding; an unequal spacing that weakens a line leaves it well above).
pub const PRESENT_PLANET_SUM: f64 = 1e-6;

/// One line of the mesh family a sensor on the ring records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FamilyLine {
    /// Mesh harmonic `h` (1 = `f_m`).
    pub harmonic: usize,
    /// Carrier-order offset `k`: the line is `h f_m + k f_c`.
    pub offset: i64,
    /// Carrier order of the line, `h Z_r + k`.
    pub carrier_order: i64,
    /// Frequency per sun-speed hertz, i.e. the order per sun revolution,
    /// `(h Z_r + k) Z_s / (Z_s + Z_r)`.
    pub order: f64,
    /// The planet sum `|sum_i exp(-j (2 pi h gamma_i - k psi_i))| / n`, in [0, 1].
    pub planet_sum: f64,
    /// Whether the line gets through: `planet_sum > PRESENT_PLANET_SUM`.
    pub present: bool,
}

/// The planet sum `|sum_i exp(-j (2 pi h gamma_i - k psi_i))| / n`, in [0, 1], of the
/// sun-planet (`ring = false`) or ring-planet meshes' phases `gamma_i` under `phasing`, at
/// mesh harmonic `h` and carrier (or planet) harmonic `k`: the one sum every rule here
/// rests on.
pub fn planet_sum(g: &Gearbox, phasing: &Phasing, ring: bool, h: usize, k: f64) -> f64 {
    sum_over_planets(g, |i| {
        std::f64::consts::TAU * h as f64 * phasing.phase(g, i, ring) - k * g.planet_angles[i]
    })
}

/// `|sum_i exp(-j x_i)| / n` over the gearbox's planets: the planet sum of phases `x_i`.
fn sum_over_planets(g: &Gearbox, x: impl Fn(usize) -> f64) -> f64 {
    let n = g.planet_count();
    (0..n)
        .map(|i| num_complex::Complex64::from_polar(1.0, -x(i)))
        .sum::<num_complex::Complex64>()
        .norm()
        / n.max(1) as f64
}

/// The planet sum of a tooth-fault line at a ring sensor: a damaged tooth on gear `gear`
/// (with `Z` teeth) reaches planet `i` at `e_i` mesh periods ([`Phasing::engagement`]) and
/// recurs every `Z`, so planet `i`'s ring-planet mesh force carries, at
/// `h f_m + j f_m / Z + k f_c`, the phase `-(2 pi h gamma_i + 2 pi j e_i / Z - k psi_i)`
/// (its mesh phase, the fault's delay and the moving sensor path). The sum
/// `|sum_i exp(...)| / n` is in [0, 1]; a planet's own tooth reaches one planet only, whose
/// lines no other planet cancels: 1.
pub fn fault_planet_sum(
    g: &Gearbox,
    phasing: &Phasing,
    gear: super::DamagedGear,
    h: usize,
    j: i64,
    k: i64,
) -> f64 {
    if let super::DamagedGear::Planet(_) = gear {
        return 1.0;
    }
    let z = f64::from(super::teeth_of(gear, g));
    let ring = gear == super::DamagedGear::Ring;
    sum_over_planets(g, |i| {
        let e = phasing.engagement(g, gear, i, ring).unwrap_or(0.0);
        std::f64::consts::TAU * (h as f64 * phasing.phase(g, i, true) + j as f64 * e / z)
            - k as f64 * g.planet_angles[i]
    })
}

/// The planet sum of the tooth-fault *line* at `h f_m + j f_m / Z + k f_c`: the largest
/// [`fault_planet_sum`] over every `(j', k')` at the same frequency. `f_m / Z = (Z_r / Z)
/// f_c = (p / q) f_c` in lowest terms, so `(j + m q, k - m p)` lands on the same line for
/// every whole `m`, and the planets may cancel one contribution and pass another. A line is
/// suppressed only when every contribution cancels, which for equally spaced planets
/// happens when `p + q` is a multiple of `n` (all contributions then share one residue:
/// the paper's 23 / 73 on three planets, `p + q = 96`). Otherwise (Lin & Parker's 40 / 140
/// on four planets, `p + q = 9`) no line cancels, and how strong each is depends on how
/// much of the farther carrier harmonic the sensor path keeps. The sums repeat with `m`
/// modulo `n` for equally spaced planets; `m` runs over `0..n`.
pub fn fault_line_sum(
    g: &Gearbox,
    phasing: &Phasing,
    gear: super::DamagedGear,
    h: usize,
    j: i64,
    k: i64,
) -> f64 {
    let z = super::teeth_of(gear, g);
    let (p, q) = reduced(i64::from(g.ring.teeth), i64::from(z));
    (0..g.planet_count().max(1) as i64)
        .map(|m| fault_planet_sum(g, phasing, gear, h, j + m * q, k - m * p))
        .fold(0.0, f64::max)
}

/// `a / b` in lowest terms (`b > 0`).
fn reduced(a: i64, b: i64) -> (i64, i64) {
    let (mut x, mut y) = (a.abs(), b.abs());
    while y != 0 {
        (x, y) = (y, x % y);
    }
    let d = x.max(1);
    (a / d, b / d)
}

/// Whether harmonic `h`, `k` gets through either mesh set's planet sum
/// ([`planet_sum`] above [`PRESENT_PLANET_SUM`] for the sun-planet or the ring-planet
/// meshes).
fn passes(g: &Gearbox, phasing: &Phasing, h: usize, k: f64) -> bool {
    [false, true]
        .iter()
        .any(|&ring| planet_sum(g, phasing, ring, h, k) > PRESENT_PLANET_SUM)
}

/// Whether the planets stand at `psi_1 + 2 pi i / n` (to 1e-9 of a turn), the spacing the
/// planet-harmonic rules need.
pub(crate) fn equally_spaced(g: &Gearbox) -> bool {
    let n = g.planet_count();
    if n == 0 {
        return false;
    }
    let step = std::f64::consts::TAU / n as f64;
    let first = g.planet_angles[0];
    g.planet_angles.iter().enumerate().all(|(i, &a)| {
        let d = (a - first - step * i as f64) / std::f64::consts::TAU;
        (d - d.round()).abs() < 1e-9
    })
}

/// The ring-sensor mesh family under mesh phasing `phasing`: for every mesh harmonic
/// `h = 1..=mesh_harmonics`, the lines `h f_m + k f_c`, `k = -span..=span`, above 0 Hz, with
/// their planet sums (see [`crate::frequencies`]'s documentation). The ring-planet mesh
/// phases are those of the mesh stiffness ([`Phasing::phase`]).
pub fn ring_mesh_family(
    g: &Gearbox,
    phasing: &Phasing,
    mesh_harmonics: usize,
    span: usize,
) -> Vec<FamilyLine> {
    let zs = f64::from(g.sun.teeth);
    let zr = i64::from(g.ring.teeth);
    let carrier_order = zs / (zs + zr as f64);
    let span = span as i64;
    let mut out = Vec::new();
    for h in 1..=mesh_harmonics {
        for k in -span..=span {
            let c = h as i64 * zr + k;
            if c <= 0 {
                continue;
            }
            let sum = planet_sum(g, phasing, true, h, k as f64);
            out.push(FamilyLine {
                harmonic: h,
                offset: k,
                carrier_order: c,
                order: c as f64 * carrier_order,
                planet_sum: sum,
                present: sum > PRESENT_PLANET_SUM,
            });
        }
    }
    out
}

/// The mode families of Parker (2000) for equally spaced planets, by the planet harmonic
/// `m` of a mode (its planets moving as `exp(j m psi_i)`): rotational `m = 0`,
/// translational `m = +-1` (in the paper and torsional models, whose central members do
/// not translate, the `m = +-1` modes are planet modes), planet modes otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeFamily {
    /// `m = 0`: the central members rotate, the planets move alike.
    Rotational,
    /// `m = +-1`: the central members translate (planar model).
    Translational,
    /// Any other `m`: the central members stay at rest.
    Planet,
}

impl ModeFamily {
    /// The family of planet harmonic `m` (`0 <= m <= n / 2`).
    pub fn of(m: usize) -> ModeFamily {
        match m {
            0 => ModeFamily::Rotational,
            1 => ModeFamily::Translational,
            _ => ModeFamily::Planet,
        }
    }

    /// Name in outputs.
    pub fn name(self) -> &'static str {
        match self {
            ModeFamily::Rotational => "rotational",
            ModeFamily::Translational => "translational",
            ModeFamily::Planet => "planet",
        }
    }
}

/// Which modes one mesh harmonic drives through the mesh-stiffness variation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicExcitation {
    /// Mesh harmonic `l` (1 = `f_m`).
    pub harmonic: usize,
    /// The planet harmonics `m` (`0 <= m <= n / 2`) it drives.
    pub planet_harmonics: Vec<usize>,
    /// Their mode families, in the same order.
    pub families: Vec<ModeFamily>,
}

/// The planet harmonics that mesh harmonic `l` drives under `phasing`, for equally spaced
/// planets (`None` otherwise: the modes then have no single planet harmonic).
///
/// Every sun-planet (and ring-planet) mesh varies alike but for its phase `gamma_i`, and
/// under a symmetric static load each carries the same deflection, so the modal force of
/// harmonic `l` on a mode of planet harmonic `m` holds the planet sum
/// `sum_i exp(-j (2 pi l gamma_i -+ m psi_i))`. With Parker & Lin's phasing
/// (`gamma_i = Z_s psi_i / 2 pi`) it is nonzero only when `l Z_s -+ m` is a multiple of
/// `n`: rotational modes when `l Z_s / n` is whole, translational when `(l Z_s +- 1) / n`
/// is, planet modes otherwise (Parker 2000, J. Sound Vib. 236). In phase every harmonic
/// drives the rotational modes alone.
pub fn mode_excitation(g: &Gearbox, phasing: &Phasing, l: usize) -> Option<HarmonicExcitation> {
    if !equally_spaced(g) {
        return None;
    }
    let planet_harmonics: Vec<usize> = (0..=g.planet_count() / 2)
        .filter(|&m| {
            let m = m as f64;
            passes(g, phasing, l, m) || passes(g, phasing, l, -m)
        })
        .collect();
    Some(HarmonicExcitation {
        harmonic: l,
        families: planet_harmonics
            .iter()
            .map(|&m| ModeFamily::of(m))
            .collect(),
        planet_harmonics,
    })
}

/// Whether mesh harmonic `l` couples a mode of planet harmonic `m1` with one of planet
/// harmonic `m2` in the parametric coupling `D_l = sum_meshes 2 c_l k0 b b^T` of the
/// perturbation analysis, for equally spaced planets (`None` otherwise).
///
/// A mesh of planet `i` enters `D_l` with its phase factor `exp(-j 2 pi l gamma_i)` and the
/// product of the two modes' planet patterns, `exp(j (+-m1 +- m2) psi_i)`, so the block is
/// nonzero only when one of the planet sums `sum_i exp(-j (2 pi l gamma_i - k psi_i))`,
/// `k = +-m1 +- m2`, of the sun-planet or the ring-planet meshes is. With Parker & Lin's
/// phasing: when `l Z_s -+ m1 -+ m2` is a multiple of `n` for some choice of the signs.
pub fn couples(g: &Gearbox, phasing: &Phasing, l: usize, m1: usize, m2: usize) -> Option<bool> {
    if !equally_spaced(g) {
        return None;
    }
    let (a, b) = (m1 as f64, m2 as f64);
    Some(
        [a + b, a - b, -a + b, -a - b]
            .iter()
            .any(|&k| passes(g, phasing, l, k)),
    )
}
