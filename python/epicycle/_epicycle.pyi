"""Type stubs of the native module ``epicycle._epicycle`` (crates/epicycle-py).

Use the package ``epicycle``; this module is its implementation."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from numpy.typing import NDArray

__version__: str

class InputError(ValueError):
    """Bad input. ``errors`` lists every ``(path, value, rule)``; ``field``, ``value`` and
    ``rule`` are the first's."""

    errors: List[Tuple[str, str, str]]
    field: str
    value: str
    rule: str

class AnalysisError(RuntimeError):
    """A numerical analysis failed on a valid input."""

class GearboxCore:
    """A validated gearbox (wrapped by ``epicycle.Gearbox``)."""

    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def planets(self) -> int: ...
    @property
    def dof(self) -> int: ...
    @property
    def coordinates(self) -> List[str]: ...
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...
    def to_json(self) -> str: ...
    def diagnose(
        self,
        x: Any,
        sample_rate: Any,
        speed: Optional[Any] = None,
        speed_range: Optional[Any] = None,
        exact_speed: bool = False,
        tacho: Optional[Any] = None,
        pulses_per_rev: Optional[Any] = None,
        tacho_shaft: Optional[Any] = None,
        baseline: Optional[Any] = None,
        harmonics: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def fields(self) -> Dict[str, Any]: ...
    def natural_frequencies(self) -> NDArray[np.float64]: ...
    def mesh_stiffness(self, samples: Optional[Any] = None, fault: Optional[Any] = None) -> str: ...
    def tooth_damage(self, fault: Any) -> str: ...
    def mesh_pairs(self, samples: Optional[Any] = None) -> str: ...
    def equations(self) -> str: ...
    def report(
        self,
        folder: Any,
        grid: Optional[Any] = None,
        duration: Optional[Any] = None,
        sample_rate: Optional[Any] = None,
        progress: Optional[Any] = None,
    ) -> List[str]: ...
    def peaks(
        self,
        x: Any,
        sample_rate: Any,
        sun_revolutions: Any,
        max_rpm: float,
        run_up: bool,
        count: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def state(self) -> Tuple[str, str, Optional[str]]: ...
    def same_as(self, other: GearboxCore) -> bool: ...
    def with_model(self, model: Any) -> GearboxCore: ...
    def matrices(self) -> Dict[str, NDArray[np.float64]]: ...
    def modes(self) -> Dict[str, Any]: ...
    def load_sharing(
        self,
        torque: Optional[Any] = None,
        pin_errors: Optional[Any] = None,
        tolerance: Optional[Any] = None,
        samples: Optional[Any] = None,
        seed: Optional[Any] = None,
        runout: Optional[Any] = None,
        tooth_thickness: Optional[Any] = None,
        runout_tolerance: Optional[Any] = None,
        thickness_tolerance: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def carrier_speed_modes(
        self, carrier_speed: Any, critical_up_to: Optional[Any] = None
    ) -> Dict[str, Any]: ...
    def contact_response(
        self,
        speeds_rpm: Any,
        torque: Optional[Any],
        harmonics: Optional[Any],
        backlash: Optional[Any],
        stability: bool,
        transmission_error: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def response(
        self,
        speeds_rpm: Any,
        torque: Optional[Any],
        harmonics: Optional[Any],
        stability: bool,
        progress: Optional[Any],
        transmission_error: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def resonances(
        self,
        response_points: Optional[Any] = None,
        response_max_hz: Optional[Any] = None,
        progress: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def stability(
        self, speeds_rpm: Any, eps: Any, progress: Optional[Any] = None
    ) -> Dict[str, Any]: ...
    def frequencies(
        self,
        speed: Optional[Any] = None,
        speed_range: Optional[Any] = None,
        harmonics: Optional[Any] = None,
        sidebands: Optional[Any] = None,
        progress: Optional[Any] = None,
    ) -> Dict[str, Any]: ...
    def simulate(
        self,
        speed: Optional[Any] = None,
        run_up: Optional[Any] = None,
        duration: Optional[Any] = None,
        sample_rate: Optional[Any] = None,
        torque: Optional[Any] = None,
        faults: Optional[Any] = None,
        snr_db: Optional[Any] = None,
        seed: Optional[Any] = None,
        damping: Optional[Any] = None,
        steps_per_sample: Optional[Any] = None,
        sensor_angle: Optional[Any] = None,
        sensor_window: Optional[Any] = None,
        sensor_width: Optional[Any] = None,
        housing: Optional[Any] = None,
        keep_coordinates: Optional[Any] = None,
        progress: Optional[Any] = None,
        contact: Optional[Any] = None,
        backlash: Optional[Any] = None,
        transmission_error: Optional[Any] = None,
        bearing_clearance: Optional[Any] = None,
    ) -> Dict[str, Any]: ...

def load_file(path: Any, model: Optional[Any] = None) -> GearboxCore: ...
def load_str(
    text: Any, source: Optional[Any] = None, model: Optional[Any] = None
) -> GearboxCore: ...
def from_fields(fields: Any) -> GearboxCore: ...
def example(name: Optional[Any] = None, model: Optional[Any] = None) -> GearboxCore: ...
def examples_list() -> List[Tuple[str, str, str]]: ...
def amplitude_spectrum(
    x: Any, sample_rate: Any, window: Optional[Any] = None
) -> Tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def envelope_spectrum(
    x: Any, sample_rate: Any, band: Optional[Any] = None
) -> Tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def welch(
    x: Any, sample_rate: Any, segment: Optional[Any] = None, overlap: Optional[Any] = None
) -> Tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def spectrogram(
    x: Any, sample_rate: Any, segment: Optional[Any] = None, overlap: Optional[Any] = None
) -> Tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def order_spectrum(
    x: Any, sample_rate: Any, shaft_revolutions: Any, samples_per_rev: Optional[Any] = None
) -> Tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def sweep_study(path: Any) -> Dict[str, Any]: ...
def sweep_prepare(path: Any, output: Any, force: bool) -> List[Tuple[int, int]]: ...
def sweep_part(path: Any, output: Any, first: int, end: int) -> int: ...
