//! Perturbation analysis of the time-varying mesh stiffness: the possible and the
//! realised resonances ("vulnerable frequencies") of each component
//! (docs/resonances-and-stability.md describes the method).
//!
//! With `K(t) = K0 + sum_m k0_m (s_m(t) - s̄_m) e_m e_m^T` and the modes of the mean
//! stiffness (`Phi^T M Phi = I`), the modal equations are
//! `y'' + 2 zeta W y' + W^2 y = -P(t) y` with `P(t) = sum_m k0_m (s_m(t) - s̄_m) b_m b_m^T`,
//! `b_m = Phi^T e_m`. Writing `s_m(t) - s̄_m = sum_{h>=1} Re{G_mh e^{i h Omega_b t}}`
//! (`G_mh = 2 c_mh`, [`crate::stiffness::MeshSchedule::coefficients`]) gives the coupling
//! matrices `D_h = sum_m k0_m G_mh b_m b_m^T` (complex symmetric).
//!
//! First order: with `y0_k = Re{C_k e^{i omega_k t}}`, the forcing of mode j contains the
//! lines `nu = omega_k + h Omega_b` and `nu = h Omega_b - omega_k` with amplitude
//! `|D_h[j,k] C_k| / 2`, answered through `H_j(nu) = 1/(omega_j^2 - nu^2 + 2 i zeta omega_j nu)`.
//! Resonance occurs when a line meets a natural frequency:
//! `h Omega_b = omega_a + omega_b` (sum; principal when a = b) or `|omega_a - omega_b|`
//! (difference). These excitation frequencies are the *possible* resonances (the paper's
//! "sums and differences of modal frequencies"); one is *realisable* when its coupling
//! block `D_h[G_a, G_b]` is non-zero, and *realised* for a component when that
//! component's amplitude there is within `[threshold, 1]` of its largest over all
//! realisable ones (the paper: `[0.8, 1]`).
//!
//! Amplitudes are evaluated at the exact candidate frequencies. Lines from different
//! modes are combined in power (`A_c^2 = sum over lines |x_c|^2`), which makes every
//! result independent of the basis chosen inside a repeated frequency.

mod fast;
mod fmm;
pub mod response;
pub mod study;

use num_complex::Complex64 as C64;
use serde::Serialize;

use crate::error::AnalysisError;
use crate::gearbox::Gearbox;
use crate::geometry::Kinematics;
use crate::modal::{self, Modes};
use crate::model::{Component, EnergyKind, Model};
use crate::settings::{AnalysisSettings, Speed};
pub use crate::settings::{PerturbationSettings, ZerothOrder};
use crate::stiffness::{MeshSchedule, MeshVariation};

pub use fast::{Bounded, AMPLITUDE_TOLERANCE};
pub use response::FrequencyResponse;

const TAU: f64 = std::f64::consts::TAU;

/// The kind of a combination resonance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CombinationKind {
    /// `2 omega_a`.
    Principal,
    /// `omega_a + omega_b`.
    Sum,
    /// `omega_b - omega_a`.
    Difference,
}

impl CombinationKind {
    /// Name in outputs.
    pub fn name(self) -> &'static str {
        match self {
            CombinationKind::Principal => "principal",
            CombinationKind::Sum => "sum",
            CombinationKind::Difference => "difference",
        }
    }
}

/// A response channel: a displacement of a component, as a linear form of the coordinates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// Name (`sun`, `planet 2`, `bearing 1 x`).
    pub name: String,
    /// Component group for the tables (`sun`, `carrier`, `ring`, `planets`, `bearings x`, `bearings y`).
    pub group: String,
    /// `(coordinate, coefficient)`: sun `r_s phi`, carrier `r_c psi`, planets `r_p theta_i`,
    /// bearing `x_i` (tangential) and `y_i` (radial) deflections; all in m.
    pub form: Vec<(usize, f64)>,
}

/// The response channels of a model.
pub fn channels(model: &Model) -> Vec<Channel> {
    let mut out = Vec::new();
    for (i, c) in model.coordinates.iter().enumerate() {
        if !c.rotation {
            continue;
        }
        let group = match c.body {
            Component::Sun => "sun",
            Component::Carrier => "carrier",
            Component::Ring => "ring",
            Component::Planet(_) => "planets",
            _ => continue,
        };
        out.push(Channel {
            name: c.body.label(),
            group: group.into(),
            form: vec![(i, c.radius)],
        });
    }
    for t in &model.terms {
        if let (EnergyKind::Strain, Component::PlanetBearing(i)) = (t.kind, t.component) {
            let (suffix, group) = if t.label.contains("tangential") {
                ("x", "bearings x")
            } else {
                ("y", "bearings y")
            };
            out.push(Channel {
                name: format!("bearing {} {suffix}", i + 1),
                group: group.into(),
                form: model.numeric_form(t),
            });
        }
    }
    out
}

/// One possible resonance.
#[derive(Debug, Clone, Serialize)]
pub struct Resonance {
    /// Excitation frequency `h f_b` at resonance, Hz: the sum or difference of the two
    /// modal frequencies.
    pub excitation_hz: f64,
    /// Harmonic of the base frequency (the mesh frequency without damage).
    pub harmonic: usize,
    /// Mesh order `h / q` (the harmonic of the mesh frequency).
    pub mesh_order: f64,
    /// Mesh frequency at which harmonic `h` reaches it, Hz.
    pub mesh_hz: f64,
    /// Sun (input) speed at which it is reached, rpm.
    pub sun_rpm: f64,
    /// Inside the operating speed range (or within 5 % of the operating speed)?
    /// `None` when the file gives no speed.
    pub in_operating_range: Option<bool>,
    /// Principal, sum or difference.
    pub kind: CombinationKind,
    /// The two mode groups (numbers of `epicycle modes` groups, from 1).
    pub groups: (usize, usize),
    /// Their frequencies, Hz.
    pub mode_frequencies_hz: (f64, f64),
    /// Coupling: largest singular value of the block `D_h[G_a, G_b]`, N/m per unit modal
    /// mass (1/s²).
    pub coupling: f64,
    /// Whether the coupling is non-zero.
    pub realisable: bool,
    /// First-order amplitude per component group (max over its members), m, in the order
    /// of [`ResonanceAnalysis::groups`].
    pub amplitudes: Vec<f64>,
    /// Component groups for which it is realised.
    pub realised_for: Vec<String>,
    /// For sum and principal types: the undamped instability half-width in excitation
    /// frequency, Hz (Lin & Parker 2002 first-order); zero for difference types.
    pub instability_half_width_hz: f64,
    /// For sum and principal types: whether damping suppresses the instability at this eps.
    pub unstable_at_eps: bool,
}

/// Result of the perturbation analysis.
#[derive(Debug, Clone, Serialize)]
pub struct ResonanceAnalysis {
    /// Model that ran.
    pub model: String,
    /// `eps` of the mesh stiffness variation.
    pub eps: f64,
    /// Waveform.
    pub waveform: String,
    /// Base period in mesh periods.
    pub base_period: u32,
    /// Harmonics of the base frequency used.
    pub harmonics: usize,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// Zeroth-order amplitudes.
    pub zeroth_order: String,
    /// Realisation threshold.
    pub threshold: f64,
    /// Component groups, in the order of the amplitudes.
    pub groups: Vec<String>,
    /// Largest amplitude per group over the realisable resonances, m.
    pub max_amplitude: Vec<f64>,
    /// Every candidate, ascending in excitation frequency.
    pub resonances: Vec<Resonance>,
    /// The distinct possible resonance frequencies (Hz), equal values merged.
    pub possible_hz: Vec<f64>,
    /// Realised excitation frequencies (Hz) per group, the analogue of the paper's Table 3.
    pub realised_hz: Vec<(String, Vec<f64>)>,
    /// Natural frequencies of the elastic mode groups, Hz.
    pub natural_hz: Vec<f64>,
    /// Per mesh harmonic `1..=mesh_variation.harmonics`, the planet harmonics of the modes
    /// it drives under a static load (Parker 2000, [`crate::stiffness::phasing::mode_excitation`]);
    /// `None` for unequally spaced planets.
    pub mode_excitation: Option<Vec<crate::stiffness::phasing::HarmonicExcitation>>,
}

impl ResonanceAnalysis {
    /// The default top of a response grid ([`response::grid`]): 10 % above the highest
    /// realisable resonance's excitation frequency, and at least 1.1 Hz.
    pub fn response_max_hz(&self) -> f64 {
        response_top(&self.resonances)
    }
}

/// [`ResonanceAnalysis::response_max_hz`] of these candidates (their realisable flags set).
fn response_top(res: &[Resonance]) -> f64 {
    let top = res
        .iter()
        .filter(|x| x.realisable)
        .map(|x| x.excitation_hz)
        .fold(0.0, f64::max);
    1.1 * top.max(1.0)
}

/// Everything the first-order response needs, in elastic modal coordinates.
#[derive(Debug, Clone)]
pub struct Coupling {
    /// Elastic natural frequencies, rad/s.
    pub omega: Vec<f64>,
    /// Modal damping ratio.
    pub zeta: f64,
    /// `|C_k|`.
    pub c0: Vec<f64>,
    /// `D_h`, h = 1..=H (index h - 1), each N x N row-major.
    pub d: Vec<Vec<C64>>,
    /// Channel output rows in modal coordinates, `channels x N`.
    pub out: Vec<Vec<f64>>,
    /// Channel group index per channel.
    pub channel_group: Vec<usize>,
    /// Group names.
    pub groups: Vec<String>,
    /// Base period in mesh periods.
    pub q: u32,
    /// Elastic mode groups: indices into `omega`, with their frequency (rad/s).
    pub mode_groups: Vec<(Vec<usize>, f64, usize)>,
    /// Per mesh: `(k0, b = Phi_e^T e_m)`.
    pub meshes: Vec<(f64, Vec<f64>)>,
    /// Per harmonic h (index h - 1), per mesh m: the weight `gamma_hm = 2 k0_m c_m[h]` of
    /// `D_h = sum_m gamma_hm b_m b_m^T` (`c_m[h]` the mesh's Fourier coefficient).
    pub weights: Vec<Vec<C64>>,
}

/// Modes of the mean stiffness and the mesh vectors, shared by the perturbation and the
/// Floquet analyses.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Modal analysis of the mean stiffness.
    pub modes: Modes,
    /// Mesh schedule.
    pub schedule: MeshSchedule,
    /// `(k0, e_m)` per schedule mesh.
    pub mesh_forms: Vec<(f64, Vec<(usize, f64)>)>,
}

/// Builds the mean-stiffness modes and the mesh schedule of a gearbox under a mesh
/// variation.
pub fn prepare(
    g: &Gearbox,
    variation: &MeshVariation,
    model: &Model,
) -> Result<Prepared, AnalysisError> {
    let schedule = variation.schedule(g);
    let mut mats = model.checked_matrices()?;
    let mut mesh_forms = Vec::new();
    for (m, sig) in schedule.meshes.iter().enumerate() {
        let term = model
            .terms
            .iter()
            .find(|t| t.component == sig.component)
            .expect("every model has the sun-planet and ring-planet mesh terms");
        let k0 = term.coefficient.eval(&model.symbols);
        let form = model.numeric_form(term);
        let shift = k0 * (schedule.mean(m) - 1.0);
        if shift != 0.0 {
            for &(i, a) in &form {
                for &(j, b) in &form {
                    mats.stiffness[(i, j)] += shift * a * b;
                }
            }
        }
        mesh_forms.push((k0, form));
    }
    let modes = modal::analyse_with(model, &mats, Default::default())?;
    Ok(Prepared {
        modes,
        schedule,
        mesh_forms,
    })
}

impl Coupling {
    /// Builds the coupling of a prepared gearbox.
    pub fn new(p: &Prepared, model: &Model, zeta: f64, zeroth: ZerothOrder) -> Coupling {
        let elastic: Vec<usize> = p
            .modes
            .modes
            .iter()
            .enumerate()
            .filter(|(_, m)| m.class != modal::ModeClass::RigidBody)
            .map(|(i, _)| i)
            .collect();
        let n = elastic.len();
        let omega: Vec<f64> = elastic.iter().map(|&i| p.modes.modes[i].omega()).collect();
        let c0 = omega
            .iter()
            .map(|w| match zeroth {
                ZerothOrder::EqualEnergy => 2f64.sqrt() / w,
                ZerothOrder::EqualAmplitude => 1.0,
            })
            .collect();
        let shape = |k: usize| &p.modes.modes[elastic[k]].shape;
        let meshes: Vec<(f64, Vec<f64>)> = p
            .mesh_forms
            .iter()
            .map(|(k0, form)| {
                (
                    *k0,
                    (0..n)
                        .map(|k| form.iter().map(|&(i, a)| a * shape(k)[i]).sum())
                        .collect(),
                )
            })
            .collect();
        let h_max = p.schedule.harmonics;
        let coeffs: Vec<Vec<C64>> = (0..p.schedule.meshes.len())
            .map(|m| p.schedule.coefficients(m))
            .collect();
        let weights: Vec<Vec<C64>> = (1..=h_max)
            .map(|h| {
                meshes
                    .iter()
                    .zip(&coeffs)
                    .map(|((k0, _), c)| 2.0 * c[h] * *k0)
                    .collect()
            })
            .collect();
        let mut d = Vec::with_capacity(h_max);
        for wh in &weights {
            let mut dh = vec![C64::new(0.0, 0.0); n * n];
            for ((_, b), &g) in meshes.iter().zip(wh) {
                for j in 0..n {
                    for k in 0..n {
                        dh[j * n + k] += g * b[j] * b[k];
                    }
                }
            }
            d.push(dh);
        }
        let chans = channels(model);
        let mut groups: Vec<String> = Vec::new();
        let mut channel_group = Vec::new();
        for c in &chans {
            let gi = match groups.iter().position(|g| *g == c.group) {
                Some(i) => i,
                None => {
                    groups.push(c.group.clone());
                    groups.len() - 1
                }
            };
            channel_group.push(gi);
        }
        let out = chans
            .iter()
            .map(|c| {
                (0..n)
                    .map(|k| c.form.iter().map(|&(i, a)| a * shape(k)[i]).sum())
                    .collect()
            })
            .collect();
        let mode_groups = p
            .modes
            .groups
            .iter()
            .filter(|g| g.class != modal::ModeClass::RigidBody)
            .map(|g| {
                let idx: Vec<usize> = g
                    .modes
                    .iter()
                    .map(|&num| elastic.iter().position(|&e| e == num - 1).unwrap())
                    .collect();
                (idx, g.frequency_hz * TAU, g.group)
            })
            .collect();
        Coupling {
            omega,
            zeta,
            c0,
            d,
            out,
            channel_group,
            groups,
            q: p.schedule.period,
            mode_groups,
            meshes,
            weights,
        }
    }

    /// Number of elastic modes.
    pub fn n(&self) -> usize {
        self.omega.len()
    }

    /// Singular values of the block `D_h[rows, cols]` (h from 1), descending.
    pub fn block_singular_values(&self, h: usize, rows: &[usize], cols: &[usize]) -> Vec<f64> {
        let n = self.n();
        let dh = &self.d[h - 1];
        let bhb = faer::Mat::<C64>::from_fn(cols.len(), cols.len(), |a, b| {
            rows.iter()
                .map(|&j| dh[j * n + cols[a]].conj() * dh[j * n + cols[b]])
                .sum()
        });
        let mut s: Vec<f64> = bhb
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .map(|ev| ev.into_iter().map(|l| l.max(0.0).sqrt()).collect())
            .unwrap_or_default();
        s.sort_by(|a, b| b.total_cmp(a));
        s
    }

    /// Largest singular value of the block `D_h[rows, cols]` (h from 1).
    pub fn block_norm(&self, h: usize, rows: &[usize], cols: &[usize]) -> f64 {
        self.block_singular_values(h, rows, cols)
            .first()
            .copied()
            .unwrap_or(0.0)
    }

    /// First-order amplitude per channel at mesh frequency `mesh_hz`, m.
    pub fn channel_amplitudes(&self, mesh_hz: f64) -> Vec<f64> {
        self.channel_powers(mesh_hz, |_| true)
            .into_iter()
            .map(f64::sqrt)
            .collect()
    }

    /// The squared first-order amplitude per channel at `mesh_hz` (m²) from the lines of
    /// the base harmonics `h` (from 1) that `keep` accepts: the dense sum.
    pub(crate) fn channel_powers(&self, mesh_hz: f64, keep: impl Fn(usize) -> bool) -> Vec<f64> {
        let n = self.n();
        let nc = self.out.len();
        let mut acc = vec![0.0; nc];
        let mut x = vec![C64::new(0.0, 0.0); nc];
        let base = TAU * mesh_hz / f64::from(self.q);
        for (hi, dh) in self.d.iter().enumerate() {
            if !keep(hi + 1) {
                continue;
            }
            let wh = base * (hi + 1) as f64;
            for k in 0..n {
                for nu in [self.omega[k] + wh, wh - self.omega[k]] {
                    x.iter_mut().for_each(|v| *v = C64::new(0.0, 0.0));
                    for j in 0..n {
                        let f = dh[j * n + k] * (0.5 * self.c0[k]);
                        if f == C64::new(0.0, 0.0) {
                            continue;
                        }
                        let wj = self.omega[j];
                        let resp = f / C64::new(wj * wj - nu * nu, 2.0 * self.zeta * wj * nu);
                        for (c, xc) in x.iter_mut().enumerate() {
                            *xc += self.out[c][j] * resp;
                        }
                    }
                    for (a, xc) in acc.iter_mut().zip(&x) {
                        *a += xc.norm_sqr();
                    }
                }
            }
        }
        acc
    }

    /// Amplitude per component group (max over members), m.
    pub fn group_amplitudes(&self, mesh_hz: f64) -> Vec<f64> {
        let ch = self.channel_amplitudes(mesh_hz);
        let mut g = vec![0.0f64; self.groups.len()];
        for (a, &gi) in ch.iter().zip(&self.channel_group) {
            g[gi] = g[gi].max(*a);
        }
        g
    }
}

/// Whether a sun speed (rpm) is in the operating range (the rule of
/// [`crate::frequencies::campbell::OperatingSpeed`]: a constant speed counts within 5 %).
fn in_range(speed: Option<Speed>, rpm: f64) -> Option<bool> {
    speed.map(|s| crate::frequencies::campbell::OperatingSpeed::of(s).contains(rpm))
}

/// Undamped half-width (rad/s, in excitation frequency) and damped instability of a sum
/// or principal combination: unstable when `Gamma^2 > mu_a mu_b`, `Gamma = s / (4 sqrt(w_a w_b))`.
pub fn sum_instability(s: f64, wa: f64, wb: f64, zeta: f64) -> (f64, bool) {
    let gamma = s / (4.0 * (wa * wb).sqrt());
    (2.0 * gamma, gamma * gamma > zeta * zeta * wa * wb)
}

/// Runs the perturbation analysis of a gearbox, checked as [`study::resonances`] checks
/// it (the damping the amplitudes need, every number finite).
pub fn analyse(g: &Gearbox, s: &AnalysisSettings) -> Result<ResonanceAnalysis, AnalysisError> {
    study::resonances(g, s, None).map(|(r, _)| r)
}

/// The perturbation analysis on prepared data.
pub fn analyse_prepared(
    g: &Gearbox,
    s: &AnalysisSettings,
    model: &Model,
    prepared: &Prepared,
    coupling: &Coupling,
) -> ResonanceAnalysis {
    analyse_with(g, s, model, prepared, coupling, |f, _| {
        coupling.bounded_group_amplitudes(f)
    })
}

/// [`analyse_prepared`] and the amplitudes at more mesh frequencies in the same
/// evaluation (one multipole sum of the poles serves both sets of frequencies): `more`
/// receives the top of the default response grid ([`ResonanceAnalysis::response_max_hz`],
/// known before the amplitudes) and returns the frequencies, Hz; their group amplitudes
/// (m) come back in its order, to the same accuracy as the candidates'.
pub fn analyse_prepared_with_more(
    g: &Gearbox,
    s: &AnalysisSettings,
    model: &Model,
    prepared: &Prepared,
    coupling: &Coupling,
    more: impl FnOnce(f64) -> Vec<f64>,
) -> (ResonanceAnalysis, Vec<f64>, Vec<Vec<f64>>) {
    let mut extra = (Vec::new(), Vec::new());
    let r = analyse_with(g, s, model, prepared, coupling, |f, top| {
        let grid = more(top);
        let mut all = f.to_vec();
        all.extend_from_slice(&grid);
        let mut b = coupling.bounded_group_amplitudes(&all);
        let values = b.values.split_off(f.len());
        b.errors.truncate(f.len());
        extra = (grid, values);
        b
    });
    (r, extra.0, extra.1)
}

/// [`analyse_prepared`] with every amplitude from the dense sum
/// ([`Coupling::group_amplitudes`]): the reference of the fast path.
#[doc(hidden)]
pub fn analyse_prepared_dense(
    g: &Gearbox,
    s: &AnalysisSettings,
    model: &Model,
    prepared: &Prepared,
    coupling: &Coupling,
) -> ResonanceAnalysis {
    analyse_with(g, s, model, prepared, coupling, |f, _| {
        Bounded::dense(coupling, f)
    })
}

/// [`analyse_prepared`] with the amplitudes from the fast path whatever the dense work
/// ([`Coupling::bounded_group_amplitudes_fast`]), for the tests.
#[doc(hidden)]
pub fn analyse_prepared_fast(
    g: &Gearbox,
    s: &AnalysisSettings,
    model: &Model,
    prepared: &Prepared,
    coupling: &Coupling,
) -> ResonanceAnalysis {
    analyse_with(g, s, model, prepared, coupling, |f, _| {
        coupling.bounded_group_amplitudes_fast(f)
    })
}

fn analyse_with(
    g: &Gearbox,
    settings: &AnalysisSettings,
    model: &Model,
    prepared: &Prepared,
    coupling: &Coupling,
    amplitudes: impl FnOnce(&[f64], f64) -> Bounded,
) -> ResonanceAnalysis {
    let kin = Kinematics::of(g);
    let q = coupling.q;
    let mg = &coupling.mode_groups;
    let mut res = Vec::new();
    let mut max_coupling: f64 = 0.0;
    for h in 1..=coupling.d.len() {
        for a in 0..mg.len() {
            for b in a..mg.len() {
                let (wa, wb) = (mg[a].1, mg[b].1);
                let s = coupling.block_norm(h, &mg[a].0, &mg[b].0);
                max_coupling = max_coupling.max(s);
                let kinds: &[CombinationKind] = if a == b {
                    &[CombinationKind::Principal]
                } else {
                    &[CombinationKind::Sum, CombinationKind::Difference]
                };
                for &kind in kinds {
                    let exc = match kind {
                        CombinationKind::Difference => (wb - wa).abs(),
                        _ => wa + wb,
                    } / TAU;
                    if exc <= 0.0 {
                        continue;
                    }
                    let mesh_hz = exc * f64::from(q) / h as f64;
                    let sun_rpm = kin.sun_rpm(mesh_hz);
                    let (half, unstable) = match kind {
                        CombinationKind::Difference => (0.0, false),
                        _ => sum_instability(s, wa, wb, g.damping_ratio),
                    };
                    res.push(Resonance {
                        excitation_hz: exc,
                        harmonic: h,
                        mesh_order: h as f64 / f64::from(q),
                        mesh_hz,
                        sun_rpm,
                        in_operating_range: in_range(settings.speed, sun_rpm),
                        kind,
                        groups: (mg[a].2, mg[b].2),
                        mode_frequencies_hz: (wa / TAU, wb / TAU),
                        coupling: s,
                        realisable: true,
                        amplitudes: Vec::new(),
                        realised_for: Vec::new(),
                        instability_half_width_hz: half / TAU,
                        unstable_at_eps: unstable,
                    });
                }
            }
        }
    }
    let tol = 1e-9 * max_coupling;
    for r in &mut res {
        r.realisable = r.coupling > tol && max_coupling > 0.0;
        if !r.realisable {
            r.unstable_at_eps = false;
        }
    }
    let frequencies: Vec<f64> = res.iter().map(|r| r.mesh_hz).collect();
    let top = response_top(&res);
    let Bounded { values, mut errors } = amplitudes(&frequencies, top);
    for (r, v) in res.iter_mut().zip(values) {
        r.amplitudes = v;
    }
    let mut order: Vec<usize> = (0..res.len()).collect();
    order.sort_by(|&i, &j| {
        let (x, y) = (&res[i], &res[j]);
        x.excitation_hz
            .total_cmp(&y.excitation_hz)
            .then(x.harmonic.cmp(&y.harmonic))
    });
    let mut slots: Vec<Option<Resonance>> = res.into_iter().map(Some).collect();
    let mut res: Vec<Resonance> = order.iter().map(|&i| slots[i].take().unwrap()).collect();
    let mut taken: Vec<Vec<f64>> = order
        .iter()
        .map(|&i| std::mem::take(&mut errors[i]))
        .collect();
    let ng = coupling.groups.len();
    let threshold = settings.perturbation.threshold;
    let max_amplitude = certify(coupling, &mut res, &mut taken, ng, threshold);
    for r in res.iter_mut().filter(|r| r.realisable) {
        for (gi, name) in coupling.groups.iter().enumerate() {
            if max_amplitude[gi] > 0.0 && r.amplitudes[gi] >= threshold * max_amplitude[gi] {
                r.realised_for.push(name.clone());
            }
        }
    }
    let mut possible_hz: Vec<f64> = res
        .iter()
        .filter(|r| r.harmonic == q as usize)
        .map(|r| r.excitation_hz)
        .collect();
    if possible_hz.is_empty() {
        possible_hz = res.iter().map(|r| r.excitation_hz).collect();
    }
    possible_hz.sort_by(f64::total_cmp);
    possible_hz.dedup_by(|a, b| (*a - *b).abs() <= 1e-6 * b.abs().max(1e-9));
    let realised_hz = coupling
        .groups
        .iter()
        .map(|name| {
            let mut v: Vec<f64> = res
                .iter()
                .filter(|r| r.realised_for.contains(name))
                .map(|r| r.excitation_hz)
                .collect();
            v.dedup_by(|a, b| (*a - *b).abs() <= 1e-6 * b.abs());
            (name.clone(), v)
        })
        .collect();
    ResonanceAnalysis {
        model: model.kind.name().into(),
        eps: settings.mesh_variation.amplitude,
        waveform: prepared.schedule.waveform.name().into(),
        base_period: q,
        harmonics: coupling.d.len(),
        damping_ratio: g.damping_ratio,
        zeroth_order: settings.perturbation.zeroth_order.name().into(),
        threshold,
        groups: coupling.groups.clone(),
        max_amplitude,
        resonances: res,
        possible_hz,
        realised_hz,
        natural_hz: mg.iter().map(|x| x.1 / TAU).collect(),
        mode_excitation: (1..=settings.mesh_variation.harmonics)
            .map(|l| {
                crate::stiffness::phasing::mode_excitation(g, &settings.mesh_variation.phasing, l)
            })
            .collect(),
    }
}

/// Makes the realised sets those of the dense sum: candidates whose amplitude bound
/// (`errors`, zero for dense values) leaves open whether they are a group's largest, or on
/// which side of `threshold` times the largest they lie, are evaluated by the dense sum.
/// Returns the largest amplitude per group over the realisable candidates (always from
/// dense values).
fn certify(
    coupling: &Coupling,
    res: &mut [Resonance],
    errors: &mut [Vec<f64>],
    ng: usize,
    threshold: f64,
) -> Vec<f64> {
    // The dense sum's own rounding, a margin on every comparison.
    const MARGIN: f64 = 1e-12;
    let redo = |which: &[usize], res: &mut [Resonance], errors: &mut [Vec<f64>]| {
        let f: Vec<f64> = which.iter().map(|&i| res[i].mesh_hz).collect();
        let mut b = Bounded::dense(coupling, &f);
        for (k, &i) in which.iter().enumerate() {
            res[i].amplitudes = std::mem::take(&mut b.values[k]);
            errors[i] = vec![0.0; ng];
        }
    };
    let inexact = |e: &Vec<f64>, gi: usize| e.get(gi).is_some_and(|x| *x > 0.0);
    loop {
        let mut which = Vec::new();
        for gi in 0..ng {
            let lower = res
                .iter()
                .zip(errors.iter())
                .filter(|(r, _)| r.realisable)
                .map(|(r, e)| r.amplitudes[gi] - e.get(gi).copied().unwrap_or(0.0))
                .fold(0.0, f64::max);
            for (i, (r, e)) in res.iter().zip(errors.iter()).enumerate() {
                if r.realisable
                    && inexact(e, gi)
                    && r.amplitudes[gi] + e[gi] + MARGIN * r.amplitudes[gi] >= lower
                {
                    which.push(i);
                }
            }
        }
        which.sort_unstable();
        which.dedup();
        if which.is_empty() {
            break;
        }
        redo(&which, res, errors);
    }
    let mut max_amplitude = vec![0.0f64; ng];
    for r in res.iter().filter(|r| r.realisable) {
        for (m, a) in max_amplitude.iter_mut().zip(&r.amplitudes) {
            *m = m.max(*a);
        }
    }
    let mut which = Vec::new();
    for (i, (r, e)) in res.iter().zip(errors.iter()).enumerate() {
        if !r.realisable {
            continue;
        }
        for gi in 0..ng {
            let edge = threshold * max_amplitude[gi];
            if inexact(e, gi) && (r.amplitudes[gi] - edge).abs() <= e[gi] + MARGIN * edge {
                which.push(i);
                break;
            }
        }
    }
    redo(&which, res, errors);
    max_amplitude
}
