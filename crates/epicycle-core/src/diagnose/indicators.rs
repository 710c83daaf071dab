//! Condition indicators of gear diagnostics: the classical statistics of a
//! time-synchronous average (TSA) and of the signals derived from it, as reviewed by
//! Lebold, McClintic, Campbell, Byington and Maynard (2000), "Review of vibration analysis
//! methods for gearbox diagnostics and prognostics", Proceedings of the 54th Meeting of the
//! Society for Machinery Failure Prevention Technology, 623-634.
//!
//! ## Conventions
//!
//! - A TSA `tsa` holds exactly one revolution of the gear in `L = tsa.len()` samples, so
//!   bin `k` of its DFT is **order** `k` (`k` events per revolution), `k = 0 ..= L/2`.
//!   The gear has `Z` teeth, `mesh_order = Z`: its mesh harmonics are the orders `h Z`.
//! - The amplitude of order `k` is that of [`crate::signal`]'s spectra: `A_k = 2 |X_k| /
//!   L` (`|X_k| / L` at `k = 0` and at `k = L/2` of an even `L`), so that a component `A
//!   cos(2 pi k i / L + phase)` has `A_k = A`.
//! - Statistics are taken about the mean, with the population (`1/N`) variance:
//!   `kurtosis = N sum (x - mean)^4 / (sum (x - mean)^2)^2`, 3 for a Gaussian.
//! - [`regular_parts`] separates the TSA exactly in the DFT domain (chosen bins zeroed,
//!   inverse FFT): it is the shared first step of FM4 and NA4.
//!
//! Indicators are dimensionless except [`rms`] (in the units of the signal).

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use serde::Serialize;

use crate::signal::{check_signal, fft_forward, fft_inverse, single_sided_factor, SignalError};

/// The shaft orders the regular signal keeps besides the mesh harmonics: orders 1 and
/// 2 (the gear's once- and twice-per-revolution components: eccentricity, misalignment).
pub const SHAFT_ORDERS: usize = 2;

/// The sidebands of each mesh harmonic that FM4's difference signal removes: Stewart's
/// first-order sidebands, `h Z ± 1`.
pub const STEWART_SIDEBANDS: usize = 1;

/// The sidebands each side of the mesh order that [`indicators`] sums for the sideband
/// energy ratio: 6, the usual choice.
pub const SER_SIDEBANDS: usize = 6;

/// The root-mean-square value of `x`, `sqrt(sum x^2 / N)` (Lebold et al. 2000), in the
/// units of `x`; `0.0` for an empty slice. The mean is not removed. Same as
/// [`crate::signal::rms`].
pub fn rms(x: &[f64]) -> f64 {
    crate::signal::rms(x)
}

/// The deviations of `x` from its mean divided by their largest magnitude (so that
/// fourth powers stay within double precision), or `None` if `x` is empty, constant or
/// not finite.
fn scaled_deviations(x: &[f64]) -> Option<Vec<f64>> {
    if x.is_empty() {
        return None;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let peak = x.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    (peak > 0.0 && peak.is_finite()).then(|| x.iter().map(|v| (v - mean) / peak).collect())
}

/// The kurtosis of `x`, the normalised fourth central moment `N sum (x - mean)^4 / (sum
/// (x - mean)^2)^2` (Lebold et al. 2000): 3 for a Gaussian, 1.5 for a sinusoid, 1 for a
/// square wave, large for a signal with isolated peaks.
///
/// A constant or empty `x` has no spread and gets `0.0` (never NaN); so does a slice with
/// a non-finite sample, which has no moments (check the samples first, as [`indicators`]
/// does). The result does not depend on the scale of `x`.
pub fn kurtosis(x: &[f64]) -> f64 {
    match scaled_deviations(x) {
        None => 0.0,
        Some(d) => {
            let (s2, s4) = d.iter().fold((0.0, 0.0), |(s2, s4), v| {
                let q = v * v;
                (s2 + q, s4 + q * q)
            });
            d.len() as f64 * s4 / (s2 * s2)
        }
    }
}

/// The crest factor of `x`: the peak deviation from the mean over the root-mean-square
/// deviation, `max |x - mean| / sqrt(sum (x - mean)^2 / N)` (Lebold et al. 2000 define it
/// as peak over RMS; the mean is removed here so that an offset does not change it):
/// `sqrt(2)` for a sinusoid, 1 for a square wave.
///
/// A constant or empty `x` gets `0.0`, as does a slice with a non-finite sample (see
/// [`kurtosis`]).
pub fn crest_factor(x: &[f64]) -> f64 {
    match scaled_deviations(x) {
        None => 0.0,
        Some(d) => {
            // The deviations are scaled to a peak of 1.
            let mean_square = d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64;
            1.0 / mean_square.sqrt()
        }
    }
}

/// A TSA split into its regular part and what is left (see [`regular_parts`]); each
/// vector has the TSA's length and units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Regular {
    /// The regular signal: the mesh harmonics `h Z` and the shaft orders 1 ..=
    /// [`SHAFT_ORDERS`] of the TSA.
    pub regular: Vec<f64>,
    /// The residual signal `tsa - regular` (NA4's signal; it keeps the TSA's mean).
    pub residual: Vec<f64>,
    /// The difference signal: the residual less the sidebands `h Z ± 1 ..= sidebands` of
    /// the mesh harmonics (FM4's signal).
    pub difference: Vec<f64>,
}

/// Validates a TSA and its mesh order; returns `L / 2`, the highest order it holds.
fn check_tsa(tsa: &[f64], mesh_order: usize) -> Result<usize, SignalError> {
    check_signal(tsa)?;
    let nyquist = tsa.len() / 2;
    if mesh_order == 0 {
        return Err(SignalError::ZeroCount { name: "mesh_order" });
    }
    if mesh_order > nyquist {
        return Err(SignalError::MeshOrderAboveNyquist {
            mesh_order,
            len: tsa.len(),
            nyquist,
        });
    }
    Ok(nyquist)
}

/// The one-sided DFT `X_k`, `k = 0 ..= L/2`, of a checked TSA.
fn spectrum(tsa: &[f64]) -> Result<Vec<Complex<f64>>, SignalError> {
    let r2c = RealFftPlanner::<f64>::new().plan_fft_forward(tsa.len());
    let mut input = tsa.to_vec();
    let mut output = r2c.make_output_vec();
    fft_forward(&r2c, &mut input, &mut output)?;
    Ok(output)
}

/// The amplitude `A_k` of order `k` (see the module conventions).
fn amplitude(spectrum: &[Complex<f64>], k: usize, len: usize) -> f64 {
    single_sided_factor(k, len) * spectrum[k].norm() / len as f64
}

/// An amplitude at or below this fraction of the TSA's largest magnitude is rounding
/// (the FFT's errors are near `1e-16` of it) and counts as zero where an indicator
/// divides by it.
const NEGLIGIBLE_AMPLITUDE: f64 = 1e-12;

/// Whether the amplitude `a` counts as zero in the TSA `tsa` (see
/// [`NEGLIGIBLE_AMPLITUDE`]).
fn negligible(a: f64, tsa: &[f64]) -> bool {
    let peak = tsa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.partial_cmp(&(NEGLIGIBLE_AMPLITUDE * peak)) != Some(std::cmp::Ordering::Greater)
}

/// The mesh harmonic orders `h Z`, `h = 1 ..= harmonics`, that the TSA holds (`<= L/2`).
fn mesh_harmonics(
    mesh_order: usize,
    harmonics: usize,
    nyquist: usize,
) -> impl Iterator<Item = usize> {
    (1..=harmonics)
        .map_while(move |h| h.checked_mul(mesh_order))
        .take_while(move |&order| order <= nyquist)
}

/// The signal of the orders `keep` of `spectrum` alone (every other bin zeroed), by
/// inverse FFT.
fn signal_of(
    spectrum: &[Complex<f64>],
    keep: &[bool],
    len: usize,
) -> Result<Vec<f64>, SignalError> {
    let c2r = RealFftPlanner::<f64>::new().plan_fft_inverse(len);
    let mut input: Vec<Complex<f64>> = spectrum
        .iter()
        .zip(keep)
        .map(|(&c, &k)| if k { c } else { Complex::new(0.0, 0.0) })
        .collect();
    let mut output = c2r.make_output_vec();
    fft_inverse(&c2r, &mut input, &mut output)?;
    let scale = 1.0 / len as f64;
    output.iter_mut().for_each(|v| *v *= scale);
    Ok(output)
}

/// Splits a TSA into its regular, residual and difference signals, exactly in the DFT
/// domain (the orders named are kept or zeroed, the rest untouched; inverse FFT).
///
/// - **regular**: the mesh harmonics `h Z` for `h = 1 ..= harmonics` (those at or below
///   `L/2`; higher ones are not in the TSA) and the shaft orders 1 ..= [`SHAFT_ORDERS`]
///   (orders 1 and 2).
/// - **residual** = `tsa - regular`: the TSA without its mesh harmonics and shaft orders
///   (Zakrajsek's NA4 signal, Lebold et al. 2000). It keeps the TSA's mean (order 0),
///   which the statistics remove anyway.
/// - **difference** = `residual -` the sidebands `h Z ± j`, `j = 1 ..= sidebands`, of
///   those mesh harmonics (orders within `1 ..= L/2`): Stewart's difference signal of
///   FM4, which removes the first-order sidebands, `sidebands = 1`
///   ([`STEWART_SIDEBANDS`]); 0 leaves the difference equal to the residual.
///
/// `tsa = regular + residual` holds to rounding.
///
/// # Errors
/// An empty or non-finite TSA, `mesh_order` 0 or above `L/2`, `harmonics` 0.
pub fn regular_parts(
    tsa: &[f64],
    mesh_order: usize,
    harmonics: usize,
    sidebands: usize,
) -> Result<Regular, SignalError> {
    let nyquist = check_tsa(tsa, mesh_order)?;
    if harmonics == 0 {
        return Err(SignalError::ZeroCount { name: "harmonics" });
    }
    let len = tsa.len();
    let x = spectrum(tsa)?;
    let mut regular_bins = vec![false; nyquist + 1];
    let mut sideband_bins = vec![false; nyquist + 1];
    regular_bins
        .iter_mut()
        .take(SHAFT_ORDERS.min(nyquist) + 1)
        .skip(1)
        .for_each(|b| *b = true);
    for order in mesh_harmonics(mesh_order, harmonics, nyquist) {
        regular_bins[order] = true;
        for j in 1..=sidebands.min(nyquist) {
            if order > j {
                sideband_bins[order - j] = true;
            }
            if order + j <= nyquist {
                sideband_bins[order + j] = true;
            }
        }
    }
    // The sidebands removed from the residual are those not already in the regular part.
    for (s, &r) in sideband_bins.iter_mut().zip(&regular_bins) {
        *s &= !r;
    }
    let regular = signal_of(&x, &regular_bins, len)?;
    let sideband_signal = signal_of(&x, &sideband_bins, len)?;
    let residual: Vec<f64> = tsa.iter().zip(&regular).map(|(t, r)| t - r).collect();
    let difference = residual
        .iter()
        .zip(&sideband_signal)
        .map(|(r, s)| r - s)
        .collect();
    Ok(Regular {
        regular,
        residual,
        difference,
    })
}

/// FM0 (Stewart 1977; Lebold et al. 2000): the peak-to-peak value of the TSA over the sum
/// of the amplitudes of its mesh harmonics,
/// `FM0 = (max tsa - min tsa) / sum_(h = 1 ..= harmonics) A_(h Z)`
/// (harmonics above `L/2` are not in the TSA and left out). A single mesh cosine of
/// amplitude `A` gives `2 A / A = 2`; FM0 rises when a heavy fault adds peaks that leave
/// the mesh amplitudes unchanged.
///
/// # Errors
/// An empty or non-finite TSA, `mesh_order` 0 or above `L/2`, `harmonics` 0, or mesh
/// harmonics of zero amplitude (their sum at most `1e-12` of the TSA's largest
/// magnitude: rounding).
pub fn fm0(tsa: &[f64], mesh_order: usize, harmonics: usize) -> Result<f64, SignalError> {
    let nyquist = check_tsa(tsa, mesh_order)?;
    if harmonics == 0 {
        return Err(SignalError::ZeroCount { name: "harmonics" });
    }
    let x = spectrum(tsa)?;
    fm0_of(tsa, &x, mesh_order, harmonics, nyquist)
}

fn fm0_of(
    tsa: &[f64],
    x: &[Complex<f64>],
    mesh_order: usize,
    harmonics: usize,
    nyquist: usize,
) -> Result<f64, SignalError> {
    let sum: f64 = mesh_harmonics(mesh_order, harmonics, nyquist)
        .map(|order| amplitude(x, order, tsa.len()))
        .sum();
    if negligible(sum, tsa) {
        return Err(SignalError::ZeroMeshAmplitude {
            order: mesh_order,
            indicator: "FM0",
        });
    }
    let (lo, hi) = tsa
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Ok((hi - lo) / sum)
}

/// FM4 (Stewart 1977; Lebold et al. 2000): the kurtosis of the difference signal `d`
/// ([`Regular::difference`]), `FM4 = N sum (d - mean)^4 / (sum (d - mean)^2)^2`. About 3
/// for a healthy gear (what is left is near-Gaussian noise), well above 3 when a
/// localised tooth fault leaves one or two isolated peaks. Conventions as [`kurtosis`]
/// (0 for a constant or empty signal).
pub fn fm4(difference: &[f64]) -> f64 {
    kurtosis(difference)
}

/// NA4 (Zakrajsek, Townsend and Decker 1993; Lebold et al. 2000): the fourth central
/// moment of the residual signal `r` ([`Regular::residual`]) over a squared variance,
///
/// `NA4 = N sum (r_i - mean)^4 / (sum (r_i - mean)^2)^2`
///
/// with the residual's own variance (`baseline_residual_variance = None`: then NA4 is the
/// residual's kurtosis, 3 for Gaussian noise), or, in the trended form,
///
/// `NA4 = (sum (r_i - mean)^4 / N) / V^2`
///
/// with `V = baseline_residual_variance` the variance of the residual of a reference: in
/// Zakrajsek's definition the mean of the residual variances (each `sum (r - mean)^2 /
/// N`) of the records so far, or that of the healthy gear. With a fixed baseline NA4 keeps
/// growing with the damage, where the plain kurtosis falls back towards 3 as the damage
/// spreads over every tooth. The variance is in the squared units of the residual.
///
/// # Errors
/// An empty or non-finite residual, or a baseline variance that is not positive and
/// finite. A constant residual has NA4 0 (as [`kurtosis`]).
pub fn na4(residual: &[f64], baseline_residual_variance: Option<f64>) -> Result<f64, SignalError> {
    check_signal(residual)?;
    match baseline_residual_variance {
        None => Ok(kurtosis(residual)),
        Some(v) if v > 0.0 && v.is_finite() => {
            let n = residual.len() as f64;
            let mean = residual.iter().sum::<f64>() / n;
            // (r - mean)^2 / V first, so that the fourth power stays in range.
            let m4 = residual
                .iter()
                .map(|r| {
                    let q = (r - mean) * (r - mean) / v;
                    q * q
                })
                .sum::<f64>()
                / n;
            Ok(m4)
        }
        Some(v) => Err(SignalError::InvalidBaselineVariance(v)),
    }
}

/// The sideband energy ratio (SER; Hanna, Hatch, Kalb, Weiss and Luo 2011, Bently
/// Nevada): the sum of the amplitudes of the first `sidebands` sidebands each side of the
/// mesh harmonic `c = harmonic · Z`, over the amplitude of that harmonic,
///
/// `SER = sum_(j = 1 ..= sidebands) (A_(c - j) + A_(c + j)) / A_c`.
///
/// The usual choice is 6 sidebands of the first harmonic ([`SER_SIDEBANDS`], `harmonic
/// = 1`). Modulation of the mesh by a damaged tooth (once per revolution: order 1
/// sidebands and their harmonics) raises it; a healthy gear gives a small value.
///
/// # Errors
/// An empty or non-finite TSA, `mesh_order`, `sidebands` or `harmonic` 0, `mesh_order`
/// above `L/2`, a sideband order outside `1 ..= L/2` (`c - sidebands < 1` or `c +
/// sidebands > L/2`), or a zero amplitude at `c` (at most `1e-12` of the TSA's largest
/// magnitude: rounding).
pub fn sideband_energy_ratio(
    tsa: &[f64],
    mesh_order: usize,
    sidebands: usize,
    harmonic: usize,
) -> Result<f64, SignalError> {
    let nyquist = check_tsa(tsa, mesh_order)?;
    if sidebands == 0 {
        return Err(SignalError::ZeroCount { name: "sidebands" });
    }
    if harmonic == 0 {
        return Err(SignalError::ZeroCount { name: "harmonic" });
    }
    let x = spectrum(tsa)?;
    ser_of(tsa, &x, mesh_order, sidebands, harmonic, nyquist)
}

fn ser_of(
    tsa: &[f64],
    x: &[Complex<f64>],
    mesh_order: usize,
    sidebands: usize,
    harmonic: usize,
    nyquist: usize,
) -> Result<f64, SignalError> {
    let len = tsa.len();
    let signed = |v: usize| i64::try_from(v).unwrap_or(i64::MAX);
    let out_of_range = |order: i64| SignalError::OrderOutOfRange {
        order,
        len,
        nyquist,
    };
    let centre = harmonic
        .checked_mul(mesh_order)
        .filter(|&c| c <= nyquist)
        .ok_or_else(|| out_of_range(signed(harmonic).saturating_mul(signed(mesh_order))))?;
    if sidebands >= centre {
        return Err(out_of_range(signed(centre) - signed(sidebands)));
    }
    if centre + sidebands > nyquist {
        return Err(out_of_range(signed(centre) + signed(sidebands)));
    }
    let a_centre = amplitude(x, centre, len);
    if negligible(a_centre, tsa) {
        return Err(SignalError::ZeroMeshAmplitude {
            order: centre,
            indicator: "the sideband energy ratio",
        });
    }
    let sum: f64 = (1..=sidebands)
        .map(|j| amplitude(x, centre - j, len) + amplitude(x, centre + j, len))
        .sum();
    Ok(sum / a_centre)
}

/// The condition indicators of one TSA (see [`indicators`]); all dimensionless but
/// `rms`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Indicators {
    /// RMS of the TSA, in its units ([`rms`]).
    pub rms: f64,
    /// Kurtosis of the TSA ([`kurtosis`]).
    pub kurtosis: f64,
    /// Crest factor of the TSA ([`crest_factor`]).
    pub crest_factor: f64,
    /// FM0 ([`fm0`]).
    pub fm0: f64,
    /// FM4: kurtosis of the difference signal with Stewart's first-order sidebands
    /// removed ([`fm4`], [`STEWART_SIDEBANDS`]).
    pub fm4: f64,
    /// NA4 of the residual signal ([`na4`]), trended when a baseline variance is given.
    pub na4: f64,
    /// Sideband energy ratio of the first mesh harmonic ([`sideband_energy_ratio`]) over
    /// `min(6, Z - 1, L/2 - Z)` sidebands each side (fewer than [`SER_SIDEBANDS`] only
    /// when the gear has fewer than 7 teeth or the TSA's highest order is near the mesh
    /// order); 0 when no sideband fits (`Z = 1` or `Z = L/2`).
    pub ser: f64,
}

/// Every condition indicator of a TSA of one revolution of a gear of `mesh_order` teeth:
/// RMS, kurtosis and crest factor of the TSA; FM0 over `harmonics` mesh harmonics; FM4 of
/// the difference signal and NA4 of the residual from [`regular_parts`]`(tsa, mesh_order,
/// harmonics, 1)`; the sideband energy ratio of the first harmonic (see
/// [`Indicators::ser`]). `baseline_residual_variance` makes NA4 the trended form (see
/// [`na4`]).
///
/// # Errors
/// An empty or non-finite TSA, `mesh_order` 0 or above `L/2`, `harmonics` 0, mesh
/// harmonics of zero amplitude, or an invalid baseline variance.
pub fn indicators(
    tsa: &[f64],
    mesh_order: usize,
    harmonics: usize,
    baseline_residual_variance: Option<f64>,
) -> Result<Indicators, SignalError> {
    let parts = regular_parts(tsa, mesh_order, harmonics, STEWART_SIDEBANDS)?;
    let nyquist = tsa.len() / 2;
    let x = spectrum(tsa)?;
    let fm0 = fm0_of(tsa, &x, mesh_order, harmonics, nyquist)?;
    let na4 = na4(&parts.residual, baseline_residual_variance)?;
    let ser_sidebands = SER_SIDEBANDS.min(mesh_order - 1).min(nyquist - mesh_order);
    let ser = if ser_sidebands == 0 {
        0.0
    } else {
        ser_of(tsa, &x, mesh_order, ser_sidebands, 1, nyquist)?
    };
    Ok(Indicators {
        rms: rms(tsa),
        kurtosis: kurtosis(tsa),
        crest_factor: crest_factor(tsa),
        fm0,
        fm4: fm4(&parts.difference),
        na4,
        ser,
    })
}

#[cfg(test)]
mod tests {
    use super::super::kurtogram::test_noise::gaussian;
    use super::*;
    use std::f64::consts::{SQRT_2, TAU};

    /// `sum amplitude cos(2 pi order i / len + phase)` over `(order, amplitude, phase)`.
    fn orders(len: usize, parts: &[(usize, f64, f64)]) -> Vec<f64> {
        (0..len)
            .map(|i| {
                parts
                    .iter()
                    .map(|&(k, a, p)| a * (TAU * (k * i) as f64 / len as f64 + p).cos())
                    .sum()
            })
            .collect()
    }

    fn max_abs(x: &[f64]) -> f64 {
        x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn a_mesh_harmonic_tsa_has_no_residual() {
        let (len, z) = (512, 23);
        let tsa = orders(
            len,
            &[
                (z, 1.3, 0.2),
                (2 * z, 0.4, -1.0),
                (1, 0.2, 0.5),
                (2, 0.1, 0.0),
            ],
        );
        let parts = regular_parts(&tsa, z, 3, 1).unwrap();
        assert!(
            max_abs(&parts.residual) < 1e-12,
            "{}",
            max_abs(&parts.residual)
        );
        assert!(max_abs(&parts.difference) < 1e-12);
        let back: Vec<f64> = parts
            .regular
            .iter()
            .zip(&parts.residual)
            .map(|(a, b)| a + b)
            .collect();
        assert!(back.iter().zip(&tsa).all(|(a, b)| (a - b).abs() < 1e-14));
    }

    #[test]
    fn residual_and_difference_remove_exactly_their_orders() {
        let (len, z) = (256, 20);
        // Order 7 stays in both; 21 = Z + 1 is a first-order sideband (in the residual,
        // out of the difference); 60 = 3 Z is beyond `harmonics = 2` (stays in both);
        // 42 = 2 Z + 2 is a second-order sideband (stays with sidebands = 1).
        let kept = [(7, 0.3, 0.1), (60, 0.2, 0.0), (42, 0.15, 0.3)];
        let sideband = [(21, 0.25, 0.7)];
        let removed = [(20, 1.0, 0.0), (40, 0.5, 1.0), (1, 0.4, 0.0), (2, 0.3, 0.2)];
        let all: Vec<_> = kept
            .iter()
            .chain(&sideband)
            .chain(&removed)
            .copied()
            .collect();
        let tsa: Vec<f64> = orders(len, &all).iter().map(|v| v + 0.8).collect();
        let parts = regular_parts(&tsa, z, 2, 1).unwrap();
        let want_regular = orders(len, &removed);
        let want_residual: Vec<f64> = orders(len, &[kept[0], kept[1], kept[2], sideband[0]])
            .iter()
            .map(|v| v + 0.8)
            .collect();
        let want_difference: Vec<f64> = orders(len, &kept).iter().map(|v| v + 0.8).collect();
        for (got, want) in [
            (&parts.regular, &want_regular),
            (&parts.residual, &want_residual),
            (&parts.difference, &want_difference),
        ] {
            assert!(got.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12));
        }
        // Two sidebands each side also take 42 = 2 Z + 2 out of the difference.
        let wide = regular_parts(&tsa, z, 2, 2).unwrap();
        let want: Vec<f64> = orders(len, &kept[..2]).iter().map(|v| v + 0.8).collect();
        assert!(wide
            .difference
            .iter()
            .zip(&want)
            .all(|(a, b)| (a - b).abs() < 1e-12));
    }

    #[test]
    fn fm0_of_closed_forms() {
        // A single cosine of amplitude A at the mesh order, sampled at its peaks: pp = 2A.
        let (len, z) = (256, 16);
        let tsa = orders(len, &[(z, 2.5, 0.0)]);
        assert!((fm0(&tsa, z, 3).unwrap() - 2.0).abs() < 1e-12);
        // Two harmonics in phase, cos(t) + 0.5 cos(2t): the maximum 1.5 at t = 0, the
        // minimum -0.75 where cos(t) = -1/2 (t = 2 pi / 3, sampled since 3 Z divides L):
        // pp = 2.25 over A = 1 + 0.5.
        let (len, z) = (384, 16);
        let tsa = orders(len, &[(z, 1.0, 0.0), (2 * z, 0.5, 0.0)]);
        assert!((fm0(&tsa, z, 2).unwrap() - 2.25 / 1.5).abs() < 1e-12);
        // Harmonics above L/2 = 192 (h > 12) are not in the TSA and not counted; those
        // up to 12 hold nothing.
        assert!((fm0(&tsa, z, 20).unwrap() - 2.25 / 1.5).abs() < 1e-12);
    }

    #[test]
    fn kurtosis_and_crest_factor_of_closed_forms() {
        let len = 1000;
        let sine = orders(len, &[(7, 3.0, 0.0)]);
        assert!((kurtosis(&sine) - 1.5).abs() < 1e-12, "{}", kurtosis(&sine));
        // The cosine is sampled at its peak (i = 0): crest factor sqrt(2) exactly.
        assert!((crest_factor(&sine) - SQRT_2).abs() < 1e-12);
        let square: Vec<f64> = (0..len)
            .map(|i| if (i / 50) % 2 == 0 { 2.0 } else { -2.0 })
            .collect();
        assert!((kurtosis(&square) - 1.0).abs() < 1e-12);
        assert!((crest_factor(&square) - 1.0).abs() < 1e-12);
        // An offset changes neither.
        let shifted: Vec<f64> = sine.iter().map(|v| v + 10.0).collect();
        assert!((kurtosis(&shifted) - 1.5).abs() < 1e-10);
        assert!((crest_factor(&shifted) - SQRT_2).abs() < 1e-10);
        // A sampled Gaussian: the sample kurtosis has a standard deviation of about
        // sqrt(24 / n) = 0.019 for n = 2^16; allow 5 of them.
        let g = gaussian(1 << 16, 4);
        assert!((kurtosis(&g) - 3.0).abs() < 0.1, "{}", kurtosis(&g));
        // Constant and empty signals have no spread: 0, not NaN.
        assert_eq!(kurtosis(&[4.0; 10]), 0.0);
        assert_eq!(kurtosis(&[]), 0.0);
        assert_eq!(crest_factor(&[4.0; 10]), 0.0);
        assert_eq!(crest_factor(&[]), 0.0);
        assert_eq!(rms(&[]), 0.0);
        assert_eq!(kurtosis(&[1.0, f64::NAN, 2.0]), 0.0);
        assert_eq!(crest_factor(&[1.0, f64::INFINITY]), 0.0);
        assert!((rms(&sine) - 3.0 / SQRT_2).abs() < 1e-12);
        // Scale-free at the edges of double precision.
        let big: Vec<f64> = g.iter().map(|v| v * 1e150).collect();
        assert!((kurtosis(&big) - kurtosis(&g)).abs() < 1e-9);
    }

    /// A healthy gear's TSA (mesh harmonics, weak first-order sidebands, a shaft order)
    /// plus Gaussian noise of standard deviation `noise`.
    fn healthy(len: usize, z: usize, noise: f64, seed: u64) -> Vec<f64> {
        let clean = orders(
            len,
            &[
                (z, 1.0, 0.0),
                (2 * z, 0.4, 0.5),
                (3 * z, 0.15, 1.0),
                (z - 1, 0.02, 0.3),
                (z + 1, 0.02, -0.3),
                (1, 0.2, 0.0),
            ],
        );
        let e = gaussian(len, seed);
        clean.iter().zip(&e).map(|(c, e)| c + noise * e).collect()
    }

    #[test]
    fn a_tooth_impulse_raises_fm4_and_na4() {
        let (len, z) = (4096, 32);
        let tsa = healthy(len, z, 0.05, 8);
        let good = indicators(&tsa, z, 3, None).unwrap();
        // FM4 and NA4 of Gaussian noise: 3 within the sampling error (sd about
        // sqrt(24 / 4096) = 0.08).
        assert!((good.fm4 - 3.0).abs() < 0.4, "{good:?}");
        assert!((good.na4 - 3.0).abs() < 0.4, "{good:?}");
        // One damaged tooth: a short decaying ring (a few samples of one tooth's 128).
        let mut damaged = tsa.clone();
        for j in 0..24 {
            let t = j as f64;
            damaged[1000 + j] += 1.5 * (-t / 5.0).exp() * (TAU * t / 6.0).cos();
        }
        let bad = indicators(&damaged, z, 3, None).unwrap();
        assert!(bad.fm4 > 10.0, "{bad:?}");
        assert!(bad.na4 > 10.0, "{bad:?}");
        // The trended NA4 with the healthy residual's variance as the baseline rises
        // above the plain one (the damage also raised the variance).
        let parts = regular_parts(&tsa, z, 3, 1).unwrap();
        let mean = parts.residual.iter().sum::<f64>() / len as f64;
        let variance = parts
            .residual
            .iter()
            .map(|r| (r - mean).powi(2))
            .sum::<f64>()
            / len as f64;
        let trended = indicators(&damaged, z, 3, Some(variance)).unwrap();
        assert!(trended.na4 > bad.na4, "{} vs {}", trended.na4, bad.na4);
        // The other indicators are computed on the same TSA.
        assert_eq!(trended.fm4, bad.fm4);
        assert_eq!(good.rms, rms(&tsa));
        assert_eq!(good.kurtosis, kurtosis(&tsa));
    }

    #[test]
    fn na4_with_its_own_variance_is_the_kurtosis() {
        let r = gaussian(3000, 12);
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        let variance = r.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / r.len() as f64;
        let trended = na4(&r, Some(variance)).unwrap();
        assert!(
            (trended - kurtosis(&r)).abs() < 1e-12,
            "{trended} {}",
            kurtosis(&r)
        );
        assert_eq!(na4(&r, None).unwrap(), kurtosis(&r));
        // Half the variance: four times the value.
        let quarter = na4(&r, Some(2.0 * variance)).unwrap();
        assert!((4.0 * quarter - trended).abs() < 1e-12);
    }

    #[test]
    fn ser_of_known_sidebands() {
        let (len, z) = (1024, 40);
        let amplitudes = [0.3, 0.2, 0.1, 0.05, 0.04, 0.02];
        let mut parts = vec![(z, 2.0, 0.4), (2 * z, 0.7, 0.0), (3, 0.5, 0.0)];
        for (j, &a) in amplitudes.iter().enumerate() {
            parts.push((z - j - 1, a, 0.1 * j as f64));
            parts.push((z + j + 1, 0.5 * a, -0.2));
        }
        // A sideband beyond the sixth is not counted.
        parts.push((z + 7, 0.9, 0.0));
        let tsa = orders(len, &parts);
        let want = 1.5 * amplitudes.iter().sum::<f64>() / 2.0;
        let got = sideband_energy_ratio(&tsa, z, 6, 1).unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        let first = sideband_energy_ratio(&tsa, z, 1, 1).unwrap();
        assert!((first - 1.5 * 0.3 / 2.0).abs() < 1e-12);
        // The second harmonic has no sidebands.
        assert!(sideband_energy_ratio(&tsa, z, 6, 2).unwrap() < 1e-12);
        assert!((indicators(&tsa, z, 2, None).unwrap().ser - want).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_problem() {
        let tsa = orders(64, &[(8, 1.0, 0.0)]);
        let msg = |e: SignalError| e.to_string();
        assert_eq!(
            msg(regular_parts(&tsa, 0, 2, 1).unwrap_err()),
            "mesh_order must be at least 1, got 0"
        );
        assert_eq!(
            msg(indicators(&tsa, 33, 2, None).unwrap_err()),
            "mesh_order 33 is above 32, the highest order (L/2) a time-synchronous average of L = 64 samples holds"
        );
        // Z = L/2 is allowed (the Nyquist order); no sideband fits above it.
        let nyquist_tone = orders(64, &[(32, 1.0, 0.0), (5, 0.1, 0.0)]);
        let at_nyquist = indicators(&nyquist_tone, 32, 1, None).unwrap();
        assert_eq!(at_nyquist.ser, 0.0);
        assert!((at_nyquist.fm0 - 2.2 / 1.0).abs() < 0.05, "{at_nyquist:?}");
        assert_eq!(
            msg(indicators(&[], 8, 2, None).unwrap_err()),
            "the signal is empty: it has no samples"
        );
        assert_eq!(
            msg(fm0(&tsa, 8, 0).unwrap_err()),
            "harmonics must be at least 1, got 0"
        );
        assert_eq!(
            msg(fm0(&[1.0; 64], 8, 2).unwrap_err()),
            "the time-synchronous average has zero amplitude at mesh order 8 (and the harmonics counted): FM0 divides by it"
        );
        let mut bad = tsa.clone();
        bad[3] = f64::INFINITY;
        assert!(msg(fm0(&bad, 8, 2).unwrap_err()).contains("sample 3 of the signal is not finite"));
        assert_eq!(
            msg(na4(&tsa, Some(0.0)).unwrap_err()),
            "the baseline residual variance must be positive and finite, got 0"
        );
        assert_eq!(
            msg(indicators(&tsa, 8, 2, Some(f64::NAN)).unwrap_err()),
            "the baseline residual variance must be positive and finite, got NaN"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&tsa, 8, 8, 1).unwrap_err()),
            "order 0 is outside the orders 1..=32 that a time-synchronous average of 64 samples holds"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&tsa, 8, 6, 4).unwrap_err()),
            "order 38 is outside the orders 1..=32 that a time-synchronous average of 64 samples holds"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&tsa, 8, 6, 5).unwrap_err()),
            "order 40 is outside the orders 1..=32 that a time-synchronous average of 64 samples holds"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&tsa, 8, 0, 1).unwrap_err()),
            "sidebands must be at least 1, got 0"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&tsa, 8, 2, 0).unwrap_err()),
            "harmonic must be at least 1, got 0"
        );
        assert_eq!(
            msg(sideband_energy_ratio(&orders(64, &[(9, 1.0, 0.0)]), 8, 2, 1).unwrap_err()),
            "the time-synchronous average has zero amplitude at mesh order 8 (and the harmonics counted): the sideband energy ratio divides by it"
        );
    }
}
