//! The unit parser on arbitrary text: it must never panic (no integer overflow, no
//! slicing inside a character), and a value it converts for a field must be a number.
#![no_main]

use epicycle_io::units::{self, Kind};
use libfuzzer_sys::fuzz_target;

const KINDS: [Kind; 12] = [
    Kind::Length,
    Kind::Mass,
    Kind::Inertia,
    Kind::Stiffness,
    Kind::Force,
    Kind::Torque,
    Kind::Time,
    Kind::Frequency,
    Kind::TorsionalStiffness,
    Kind::Angle,
    Kind::Speed,
    Kind::Number,
];

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(q) = units::parse(text) {
        for kind in KINDS {
            if let Ok(v) = units::convert(&q, kind) {
                assert!(!v.is_nan(), "{text:?} as {kind:?} converted to NaN");
            }
        }
    }
});
