//! Helpers shared by the file-format tests: the paper example as a TOML table, and the
//! field errors of an input that must fail.
#![allow(dead_code)]

use epicycle_core::FieldError;
use epicycle_io::load_str;
use toml::Table;

/// The built-in paper example, as shipped.
pub const PAPER: &str = include_str!("../../../../examples/paper.toml");

/// The paper example as a TOML table.
pub fn paper() -> Table {
    PAPER.parse().expect("paper.toml is valid TOML")
}

/// The field errors of an input that must fail validation.
#[track_caller]
pub fn errors_of_text(text: &str) -> Vec<FieldError> {
    match load_str(text, "test.toml") {
        Ok(l) => panic!("expected field errors, but '{}' loaded", l.gearbox.name),
        Err(e) => {
            let errors = e.field_errors().to_vec();
            assert!(!errors.is_empty(), "expected field errors, got: {e}");
            errors
        }
    }
}

/// The field errors after editing the paper example.
#[track_caller]
pub fn paper_with(edit: impl FnOnce(&mut Table)) -> Vec<FieldError> {
    let mut t = paper();
    edit(&mut t);
    errors_of_text(&toml::to_string(&t).expect("the test input serialises"))
}

/// The errors, one per line, for assertion messages.
pub fn list(errors: &[FieldError]) -> String {
    errors.iter().map(|e| format!("\n  - {e}")).collect()
}
