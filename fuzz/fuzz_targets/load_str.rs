//! The gearbox file loader on arbitrary text: it must never panic, and whatever it
//! accepts must be a gearbox that validates and that the modal analysis can take
//! (a result with finite numbers, or a typed error).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(loaded) = epicycle_io::load_str(text, "fuzz.toml") {
        let g = &loaded.gearbox;
        assert!(g.validate().is_ok(), "an accepted gearbox must validate");
        let model = epicycle_core::Model::new(g);
        if let Ok(modes) = epicycle_core::modal::analyse(&model) {
            assert!(
                epicycle_core::finite::first_non_finite(&modes).is_none(),
                "accepted modes must be finite"
            );
        }
    }
});
