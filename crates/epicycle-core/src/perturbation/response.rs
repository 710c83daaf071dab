//! First-order response per component on a grid of mesh frequencies: the data of the
//! paper's Figs. 7 to 11.

use serde::Serialize;

use super::Coupling;
use crate::geometry::Kinematics;

/// Amplitudes per component group over a grid of mesh frequencies.
#[derive(Debug, Clone, Serialize)]
pub struct FrequencyResponse {
    /// Component groups, in the order of the amplitude columns.
    pub groups: Vec<String>,
    /// Mesh frequency, Hz.
    pub mesh_hz: Vec<f64>,
    /// Sun speed, rpm.
    pub sun_rpm: Vec<f64>,
    /// `amplitudes[i][g]`: first-order amplitude of group g at grid point i, m.
    pub amplitudes: Vec<Vec<f64>>,
}

/// Evaluates the response on `points` equally spaced mesh frequencies in `(0, max_hz]`.
pub fn grid(
    coupling: &Coupling,
    kin: &Kinematics,
    max_hz: f64,
    points: usize,
) -> FrequencyResponse {
    let mesh_hz = grid_hz(max_hz, points);
    let amplitudes = coupling.group_amplitudes_many(&mesh_hz);
    from_amplitudes(coupling, kin, mesh_hz, amplitudes)
}

/// The mesh frequencies of [`grid`], Hz.
pub fn grid_hz(max_hz: f64, points: usize) -> Vec<f64> {
    (1..=points)
        .map(|i| max_hz * i as f64 / points as f64)
        .collect()
}

/// The response at `mesh_hz` from its group amplitudes (m), evaluated elsewhere.
pub fn from_amplitudes(
    coupling: &Coupling,
    kin: &Kinematics,
    mesh_hz: Vec<f64>,
    amplitudes: Vec<Vec<f64>>,
) -> FrequencyResponse {
    FrequencyResponse {
        groups: coupling.groups.clone(),
        sun_rpm: mesh_hz.iter().map(|&f| kin.sun_rpm(f)).collect(),
        mesh_hz,
        amplitudes,
    }
}
